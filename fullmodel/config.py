"""Read and validate a bearing case from TOML (SI units, angles in degrees, temperatures in C).

Every check names the offending field and its admissible range in a one-line
``ConfigError``; nothing is computed from a case that fails. See README "Config reference".
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import ConfigError, check_number
from .geometry import BearingGeometry, build_geometry
from .lubricant import Lubricant, make_lubricant
from .reynolds import CAVITATION_MODELS

KINDS = ("tilting_pad", "fixed_pad", "plain")
SECTIONS = {
    "bearing": ("kind", "n_pads", "journal_radius_m", "length_m", "bearing_clearance_m", "preload",
                "pad_clearance_m", "pad_arc_deg", "pivot_offset", "load_on", "pivot_angles_deg",
                "pad_thickness_m", "pivot", "pad_inertia_kg_m2", "groove_angle_deg", "feed"),
    "lubricant": None,  # checked by lubricant.make_lubricant
    "operating": ("speed_rpm", "load_N", "moment_Nm", "temperature_C", "sump_pressure_Pa"),
    "solver": ("cavitation", "n_theta", "n_z", "cavitation_pressure_Pa", "whirl_ratio", "tol",
               "max_iter", "min_film_m"),
}


@dataclass(frozen=True)
class Operating:
    speed_rpm: float
    load_N: tuple[float, float]
    moment_Nm: tuple[float, float] | None
    temperature_C: float
    sump_pressure_Pa: float

    @property
    def omega(self) -> float:
        return self.speed_rpm * math.pi / 30


@dataclass(frozen=True)
class Solver:
    cavitation: str = "jfo"
    n_theta: int = 30
    n_z: int = 12
    cavitation_pressure_Pa: float = 0.0
    whirl_ratio: float = 1.0
    tol: float = 1e-9
    max_iter: int = 60
    min_film_m: float = 1e-6


@dataclass(frozen=True)
class Case:
    """A validated bearing case: geometry, lubricant, operating point, solver settings."""

    geometry: BearingGeometry
    lubricant: Lubricant
    operating: Operating
    solver: Solver
    pad_inertia_kg_m2: tuple[float, float] | None = None

    @property
    def viscosity(self) -> float:
        return float(self.lubricant.viscosity(self.operating.temperature_C))


def load_case(path: str | Path) -> Case:
    """Parse and validate a TOML case file."""
    try:
        with open(path, "rb") as fh:
            data = tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"config: file not found: {path}") from None
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"config: not valid TOML ({e})") from None
    return make_case(data)


def _choice(table, key, section, options, default):
    v = table.get(key, default)
    if v not in options:
        raise ConfigError(f"{section}.{key}: must be one of {', '.join(map(str, options))}, got {v!r}")
    return v


def _int(table, key, section, lo, hi, default=None):
    v = table.get(key, default)
    if v is None:
        raise ConfigError(f"{section}.{key}: required (integer in [{lo}, {hi}])")
    if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
        raise ConfigError(f"{section}.{key}: must be an integer in [{lo}, {hi}], got {v!r}")
    return v


def _num(table, key, section, lo=-math.inf, hi=math.inf, lo_ok=False, default=None):
    v = table.get(key, default)
    if v is None:
        raise ConfigError(f"{section}.{key}: required")
    return check_number(v, f"{section}.{key}", lo, hi, lo_ok)


def _vector(table, key, section, n, default=None):
    v = table.get(key, default)
    if v is None:
        return None
    if not isinstance(v, list) or len(v) != n:
        raise ConfigError(f"{section}.{key}: must be a list of {n} numbers, got {v!r}")
    return tuple(check_number(x, f"{section}.{key}[{i}]") for i, x in enumerate(v))


def make_case(data: dict) -> Case:
    """Validate a config mapping (as parsed from TOML) into a ``Case``."""
    for sec, table in data.items():
        if sec not in SECTIONS:
            raise ConfigError(f"config: unknown section [{sec}] (admissible: {', '.join(SECTIONS)})")
        if not isinstance(table, dict):
            raise ConfigError(f"config: [{sec}] must be a table")
        keys = SECTIONS[sec]
        for key in table if keys else ():
            if key not in keys:
                raise ConfigError(f"{sec}: unknown key {key!r} (admissible: {', '.join(keys)})")
    for sec in ("bearing", "lubricant", "operating"):
        if sec not in data:
            raise ConfigError(f"config: missing section [{sec}]")
    geometry, inertia = _bearing(data["bearing"])
    lubricant = make_lubricant(data["lubricant"])
    op = data["operating"]
    operating = Operating(
        speed_rpm=_num(op, "speed_rpm", "operating", 0.0, 1e6),
        load_N=_vector(op, "load_N", "operating", 2, [0.0, 0.0]),
        moment_Nm=_vector(op, "moment_Nm", "operating", 2),
        temperature_C=_num(op, "temperature_C", "operating", -50.0, 300.0, default=40.0),
        sump_pressure_Pa=_num(op, "sump_pressure_Pa", "operating", 0.0, 1e8, lo_ok=True, default=0.0))
    sv = data.get("solver", {})
    d = Solver()
    solver = Solver(
        cavitation=_choice(sv, "cavitation", "solver", CAVITATION_MODELS, d.cavitation),
        n_theta=_int(sv, "n_theta", "solver", 4, 2000, 120 if geometry.kind == "plain" else d.n_theta),
        n_z=_int(sv, "n_z", "solver", 2, 1000, d.n_z),
        cavitation_pressure_Pa=_num(sv, "cavitation_pressure_Pa", "solver", -1e5, lo_ok=True,
                                    default=0.0),
        whirl_ratio=_num(sv, "whirl_ratio", "solver", 0.0, 100.0, default=d.whirl_ratio),
        tol=_num(sv, "tol", "solver", 0.0, 1e-2, default=d.tol),
        max_iter=_int(sv, "max_iter", "solver", 1, 1000, d.max_iter),
        min_film_m=_num(sv, "min_film_m", "solver", 0.0, geometry.clearance_m, lo_ok=True,
                        default=d.min_film_m))
    if solver.cavitation_pressure_Pa > operating.sump_pressure_Pa:
        raise ConfigError(f"solver.cavitation_pressure_Pa: must be <= operating.sump_pressure_Pa "
                          f"= {operating.sump_pressure_Pa:g}, got {solver.cavitation_pressure_Pa:g}")
    lubricant.viscosity(operating.temperature_C)  # range check of the film temperature
    return Case(geometry, lubricant, operating, solver, inertia)


def _bearing(b: dict):
    s = "bearing"
    kind = _choice(b, "kind", s, KINDS, "tilting_pad")
    R = _num(b, "journal_radius_m", s, 0.0, 10.0)
    L = _num(b, "length_m", s, 0.0, 10.0)
    Cb = _num(b, "bearing_clearance_m", s, 0.0, 0.05 * R)
    if kind == "plain":
        for key in ("n_pads", "preload", "pad_clearance_m", "pad_arc_deg", "pivot_offset",
                    "pivot_angles_deg", "pivot", "pad_thickness_m", "pad_inertia_kg_m2", "load_on"):
            if key in b:
                raise ConfigError(f"bearing.{key}: not used by kind = 'plain' (remove it)")
        feed = _choice(b, "feed", s, ("groove", "sides"), "groove")
        groove = math.radians(_num(b, "groove_angle_deg", s, -360.0, 360.0, lo_ok=True, default=90.0))
        return build_geometry("plain", R, L, Cb, groove=groove if feed == "groove" else None), None
    for key in ("groove_angle_deg", "feed"):
        if key in b:
            raise ConfigError(f"bearing.{key}: only for kind = 'plain'")
    n = _int(b, "n_pads", s, 1, 64)
    if "preload" in b and "pad_clearance_m" in b:
        raise ConfigError("bearing: give preload or pad_clearance_m, not both")
    if "pad_clearance_m" in b:
        Cp = _num(b, "pad_clearance_m", s, 0.0, 0.05 * R)
        if Cp < Cb:
            raise ConfigError(f"bearing.pad_clearance_m: must be >= bearing_clearance_m = {Cb:g} "
                              f"(preload in [0, 1)), got {Cp:g}")
    else:
        m = _num(b, "preload", s, 0.0, 1.0, lo_ok=True, default=0.0)
        Cp = Cb / (1.0 - m)
    if "pad_arc_deg" not in b:
        raise ConfigError(f"bearing.pad_arc_deg: required (in (0, {360.0 / n:g}] for {n} pads)")
    arc = _num(b, "pad_arc_deg", s, 0.0)
    if arc > 360.0 / n + 1e-9:
        raise ConfigError(f"bearing.pad_arc_deg: {n} pads of {arc:g} deg overlap (max {360 / n:g})")
    offset = _num(b, "pivot_offset", s, 0.0, 1.0, default=0.5)
    load_on = _choice(b, "load_on", s, ("pivot", "between"), "pivot")
    pivots = _vector(b, "pivot_angles_deg", s, n)
    if pivots is not None:
        order = np.sort(np.mod(pivots, 360.0))
        gaps = np.diff(np.r_[order, order[0] + 360.0])
        if gaps.min() < arc - 1e-9:
            raise ConfigError(f"bearing.pivot_angles_deg: pads of {arc:g} deg overlap "
                              f"(pivots only {gaps.min():g} deg apart)")
        pivots = np.radians(pivots)
    t = _num(b, "pad_thickness_m", s, 0.0, R, lo_ok=True, default=0.0)
    pivot = _choice(b, "pivot", s, ("rocker", "spherical"), "rocker")
    inertia = _vector(b, "pad_inertia_kg_m2", s, 2)
    if inertia is not None and min(inertia) < 0:
        raise ConfigError(f"bearing.pad_inertia_kg_m2: must be >= 0, got {list(inertia)}")
    geo = build_geometry(kind, R, L, Cb, n_pads=n, pad_clearance=Cp, pad_arc=math.radians(arc),
                         pivot_offset=offset, pivots=pivots, load_on=load_on, pad_thickness=t,
                         pitching=pivot == "spherical")
    return geo, inertia
