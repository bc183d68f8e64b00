"""Parameter spaces: named physical parameters with units, bounds and scales over a base case.

A space is read from TOML::

    [base]                       # a bearing case, as for `tpjb solve` (path relative to the
    case = "test_rig_5pad_lop.toml"   # space file), or the case tables inline under [base.*]

    [parameters.speed_rpm]       # one table per varied parameter
    low = 4000.0
    high = 12000.0
    scale = "log"                # "linear" (default) or "log"

    [fixed]                      # parameters held at a value (override the base case)
    supply_temperature_C = 50.0

The parameter names are a fixed physical vocabulary (``PARAMETERS``: operating point and
geometry on the same footing), each with its unit and the case key it sets, so a space file
cannot silently address a key that does not exist. The Sommerfeld number is a derived group:
as a parameter it sets the load from the other values (design in S instead of W); it is
also computed per sample by the runner and stored with the outputs.
"""

from __future__ import annotations

import copy
import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tpjb.errors import ConfigError
from tpjb.fullmodel.config import make_case
from tpjb.schema import Map, Num, Obj, Rule, Str, in_file, read_toml


@dataclass(frozen=True)
class ParameterInfo:
    unit: str
    description: str
    integer: bool = False


PARAMETERS = {
    "speed_rpm": ParameterInfo("rpm", "journal speed"),
    "load_N": ParameterInfo("N", "static load magnitude, along the base case's load direction"),
    "supply_pressure_Pa": ParameterInfo("Pa", "gauge supply pressure (needs [supply])"),
    "supply_temperature_C": ParameterInfo("C", "supply temperature (an isothermal film: the "
                                               "film temperature)"),
    "clearance_m": ParameterInfo("m", "bearing radial clearance Cb"),
    "preload": ParameterInfo("-", "preload m = 1 - Cb / Cp"),
    "L_over_D": ParameterInfo("-", "length over diameter"),
    "pad_arc_deg": ParameterInfo("deg", "pad arc"),
    "pivot_offset": ParameterInfo("-", "pivot offset (pivot - leading edge) / arc"),
    "n_pads": ParameterInfo("-", "number of pads", integer=True),
    "sommerfeld_number": ParameterInfo("-", "S = mu N L D / W (R / C)^2, N in rev/s: sets the "
                                            "load magnitude from the other parameters"),
}


@dataclass(frozen=True)
class Parameter:
    """One varied parameter: bounds in its unit, linear or log scale."""

    name: str
    low: float
    high: float
    scale: str = "linear"

    @property
    def unit(self) -> str:
        return PARAMETERS[self.name].unit

    def from_unit(self, u: np.ndarray) -> np.ndarray:
        """Map [0, 1] to the parameter's range (integers rounded to the nearest level)."""
        if self.scale == "log":
            x = self.low * (self.high / self.low) ** u
        else:
            x = self.low + (self.high - self.low) * u
        return np.round(x) if PARAMETERS[self.name].integer else x


@dataclass(frozen=True)
class Space:
    base: dict  # the base case as a config mapping
    parameters: tuple[Parameter, ...]
    fixed: dict

    @property
    def names(self) -> list[str]:
        return [p.name for p in self.parameters]

    def to_dict(self) -> dict:
        return {"base": self.base, "fixed": self.fixed,
                "parameters": {p.name: {"low": p.low, "high": p.high, "scale": p.scale}
                               for p in self.parameters}}

    def hash(self) -> str:
        """SHA-256 of the canonical JSON of the space: the config hash of its datasets."""
        return hashlib.sha256(json.dumps(self.to_dict(), sort_keys=True).encode()).hexdigest()

    def base_hash(self) -> str:
        """SHA-256 of the base case and fixed values alone: two spaces with the same base hash
        describe the same bearing, whatever their parameter boxes (a test store may span
        another box than the training store, never another bearing)."""
        return hashlib.sha256(json.dumps({"base": self.base, "fixed": self.fixed},
                                         sort_keys=True).encode()).hexdigest()

    def case_dict(self, values: dict) -> dict:
        """The base case with the fixed and the given parameter values applied (a Sommerfeld
        number last: it sets the load from the speed, viscosity and geometry so applied)."""
        d = copy.deepcopy(self.base)
        merged = {**self.fixed, **values}
        S = merged.pop("sommerfeld_number", None)
        for name, v in merged.items():
            apply_parameter(d, name, float(v))
        if S is not None:
            c = make_case(d)
            g = c.geometry
            W = (c.viscosity * c.operating.speed_rpm / 60.0 * g.length_m * 2 * g.radius_m
                 * (g.radius_m / g.clearance_m) ** 2 / float(S))
            apply_parameter(d, "load_N", W)
        return d


def apply_parameter(d: dict, name: str, v: float) -> None:
    """Set parameter ``name`` to ``v`` in the case mapping ``d`` (in place)."""
    b, op = d.setdefault("bearing", {}), d.setdefault("operating", {})
    if name == "speed_rpm":
        op["speed_rpm"] = v
    elif name == "load_N":
        direction = np.asarray(op.get("load_N", [0.0, -1.0]), float)
        norm = np.linalg.norm(direction)
        direction = direction / norm if norm > 0 else np.array([0.0, -1.0])
        op["load_N"] = (v * direction).tolist()
    elif name == "supply_pressure_Pa":
        if "supply" not in d:
            raise ConfigError("space: supply_pressure_Pa needs a [supply] section in the base case")
        d["supply"]["supply_pressure_Pa"] = v
    elif name == "supply_temperature_C":
        thermal = d.get("model", {}).get("physics", "isothermal") != "isothermal"
        op["supply_temperature_C" if thermal else "temperature_C"] = v
    elif name == "clearance_m":
        if "pad_clearance_m" in b:  # keep the preload, not the pad clearance
            b["preload"] = 1.0 - b["bearing_clearance_m"] / b.pop("pad_clearance_m")
        b["bearing_clearance_m"] = v
    elif name == "preload":
        b.pop("pad_clearance_m", None)
        b["preload"] = v
    elif name == "L_over_D":
        b["length_m"] = v * 2.0 * b["journal_radius_m"]
    elif name == "pad_arc_deg":
        b["pad_arc_deg"] = v
    elif name == "pivot_offset":
        b["pivot_offset"] = v
    elif name == "sommerfeld_number":
        raise ConfigError("space: sommerfeld_number is applied by Space.case_dict (it needs the case)")
    elif name == "n_pads":
        b["n_pads"] = int(v)
        b.pop("pivot_angles_deg", None)
    else:
        raise ConfigError(f"space: unknown parameter {name!r} (admissible: {', '.join(PARAMETERS)})")


PARAMETER = Obj({"low": Num(), "high": Num(), "scale": Str(("linear", "log"))},
                defaults={"scale": "linear"},
                docs={"low": "the box's lower bound, in the parameter's unit",
                      "high": "its upper bound", "scale": "of the design"},
                rules=[Rule("high", "be > low", lambda t: t["low"] < t["high"],
                            lambda t: f"{t['high']:g} for low = {t['low']:g}"),
                       Rule("low", "be > 0 on a log scale",
                            lambda t: t["scale"] != "log" or t["low"] > 0,
                            lambda t: f"{t['low']:g}")])
SPACE = Obj({"base": Map(lambda v, where: v), "parameters": Map(PARAMETER, tuple(PARAMETERS)),
             "fixed": Map(Num(), tuple(PARAMETERS))},
            defaults={"base": {}, "parameters": {}, "fixed": {}},
            docs={"base": "the base case: case = FILE (relative to the space file) and/or the "
                          "case tables inline under [base.*]",
                  "parameters": "one [parameters.NAME] table per varied parameter (names: "
                                + ", ".join(PARAMETERS) + ")",
                  "fixed": "parameters held at a value (they override the base case)"})


def load_space(path) -> Space:
    path = Path(path)
    data = read_toml(path, "space")
    with in_file(path):
        return make_space(data, path.parent)


def make_space(data: dict, root: Path = Path(".")) -> Space:
    d = SPACE(data, "")
    base = dict(d["base"])
    if "case" in base:
        case = Str()(base.pop("case"), "base.case")
        base = {**read_toml(root / case, "base.case"), **base}
    if not base:
        raise ConfigError("space: missing [base] (a case file or inline case tables)")
    params = [Parameter(name, t["low"], t["high"], t["scale"])
              for name, t in d["parameters"].items()]
    if not params:
        raise ConfigError("space: no [parameters.*] to vary")
    space = Space(base, tuple(params), d["fixed"])
    # both corners of the box must give valid cases: bad bounds fail here, not mid-run
    for u in (0.0, 1.0):
        make_case(space.case_dict({p.name: float(p.from_unit(np.array(u))) for p in params}))
    return space


def points_array(points, names: list[str], what: str) -> np.ndarray:
    """(n, d) array of operating points in the order of ``names`` from an (n, d) array or a
    dict of arrays keyed by parameter name; ConfigError (naming ``what``) otherwise."""
    if isinstance(points, dict):
        missing = [k for k in names if k not in points]
        if missing:
            raise ConfigError(f"{what}: missing parameter(s) {missing} (inputs: {', '.join(names)})")
        X = np.column_stack([np.atleast_1d(np.asarray(points[k], float)) for k in names])
    else:
        X = np.atleast_2d(np.asarray(points, float))
    if X.ndim != 2 or X.shape[1] != len(names) or not np.all(np.isfinite(X)):
        raise ConfigError(f"{what}: points must be finite with {len(names)} columns "
                          f"({', '.join(names)}), got shape {X.shape}")
    return X
