"""Designs of experiments over a ``Space``: Sobol, Latin hypercube, full factorial, CSV.

A design is the list of points in the unit cube and in physical units, with the method, seed
and the space it belongs to, saved as one JSON file. Designs are reproducible by seed and
extendable: ``extend`` appends points without changing the earlier ones (the next points of
the same scrambled Sobol sequence; for LHS a new, independently seeded hypercube batch).
``append`` adds explicit points instead (adaptive refinement: where an optimiser went, where
a surrogate is least sure); the design becomes "adaptive", and a sequence can no longer
extend it (its next points would not follow the earlier ones).
"""

from __future__ import annotations

import csv
import io
import json
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.stats import qmc

from tpjb.errors import ConfigError
from tpjb.io import loads_json, read_text, write_text

from .provenance import provenance
from .space import PARAMETERS, Space, make_space, points_array

METHODS = ("sobol", "lhs", "grid", "csv", "adaptive")
DESIGN_MAX_BYTES = 256 << 20  # 1e5 points (the store's scale) of 10 parameters: about 40 MB


@dataclass
class Design:
    space: Space
    method: str
    seed: int
    unit: np.ndarray  # (n, d) in [0, 1]
    points: np.ndarray  # (n, d) physical values, columns = space.names
    batches: int = 1
    provenance: dict | None = None

    def __len__(self):
        return len(self.points)

    def samples(self) -> list[dict]:
        return [dict(zip(self.space.names, map(float, row))) for row in self.points]

    def to_dict(self) -> dict:
        return {"space": self.space.to_dict(), "space_hash": self.space.hash(),
                "method": self.method, "seed": self.seed, "batches": self.batches,
                "names": self.space.names, "unit": self.unit.tolist(),
                "points": self.points.tolist(), "provenance": self.provenance or provenance()}

    def save(self, path) -> Path:
        """One JSON file, written atomically (a crash leaves the old design or the new)."""
        return write_text(path, json.dumps(self.to_dict(), indent=1), "design")


def load_design(path, follow_links: bool = True) -> Design:
    """A design file written by ``Design.save``, checked whole: a damaged or foreign file is
    a one-line ConfigError naming what is wrong. ``follow_links=False`` for a store's own copy
    (``tpjb.io.read_input``: a link there is refused)."""
    text = read_text(path, "design", DESIGN_MAX_BYTES, follow_links=follow_links)
    try:
        d = loads_json(text, f"design: {path}")
    except ConfigError as e:
        raise ConfigError(f"{e} (not a design file)") from None

    def bad(what):
        return ConfigError(f"design: {path}: {what}")

    if not isinstance(d, dict):
        raise bad("must be a JSON object")
    missing = [k for k in ("space", "method", "seed", "unit", "points") if k not in d]
    if missing:
        raise bad(f"missing key(s) {', '.join(missing)}")
    sp = d["space"]
    if not isinstance(sp, dict) or any(k not in sp for k in ("base", "fixed", "parameters")):
        raise bad("space: must hold base, fixed and parameters")
    space = make_space({"base": sp["base"], "fixed": sp["fixed"], "parameters": sp["parameters"]})
    if d.get("space_hash") not in (None, space.hash()):
        raise bad("space_hash does not match its space (the file was edited)")
    if d["method"] not in METHODS:
        raise bad(f"method: must be one of {', '.join(METHODS)}, got {d['method']!r}")
    if isinstance(d["seed"], bool) or not isinstance(d["seed"], int):
        raise bad(f"seed: must be an integer, got {d['seed']!r}")
    batches = d.get("batches", 1)
    if isinstance(batches, bool) or not isinstance(batches, int) or batches < 1:
        raise bad(f"batches: must be an integer >= 1, got {batches!r}")
    arrays = {}
    for key in ("unit", "points"):
        try:
            a = np.array(d[key], dtype=float)
        except (TypeError, ValueError, OverflowError):
            raise bad(f"{key}: must be a list of rows of numbers") from None
        if a.ndim != 2 or a.shape[1] != len(space.parameters) or not len(a):
            raise bad(f"{key}: must be rows of {len(space.parameters)} values, got shape {a.shape}")
        if not np.isfinite(a).all():
            raise bad(f"{key}: must be finite")
        arrays[key] = a
    if arrays["unit"].shape != arrays["points"].shape:
        raise bad("unit and points must have the same number of rows")
    if (arrays["unit"] < 0).any() or (arrays["unit"] > 1).any():
        raise bad("unit: must lie in [0, 1]")
    return Design(space, d["method"], d["seed"], arrays["unit"], arrays["points"], batches,
                  d.get("provenance"))


def _unit_points(method: str, d: int, n: int, seed: int, skip: int = 0, batch: int = 0,
                 levels: int | None = None) -> np.ndarray:
    if method == "sobol":  # balance is best for powers of 2; other sizes are allowed
        s = qmc.Sobol(d, scramble=True, seed=seed)
        if skip:
            s.fast_forward(skip)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            return s.random(n)
    if method == "lhs":
        return qmc.LatinHypercube(d, seed=np.random.default_rng([seed, batch])).random(n)
    if method == "grid":
        k = levels or max(2, round(n ** (1.0 / d)))
        axes = [np.linspace(0.0, 1.0, k) for _ in range(d)]
        return np.array(np.meshgrid(*axes, indexing="ij")).reshape(d, -1).T
    raise ConfigError(f"design method: must be one of sobol, lhs, grid, got {method!r}")


def _physical(space: Space, unit: np.ndarray) -> np.ndarray:
    return np.column_stack([p.from_unit(unit[:, k]) for k, p in enumerate(space.parameters)])


def make_design(space: Space, n: int, method: str = "sobol", seed: int = 0,
                levels: int | None = None) -> Design:
    """``n`` points (for "grid", ``levels`` per axis, default round(n^(1/d)), giving
    levels^d points including the corners)."""
    if n < 1:
        raise ConfigError(f"-n: must be >= 1, got {n}")
    unit = _unit_points(method, len(space.parameters), n, seed, levels=levels)
    return Design(space, method, seed, unit, _physical(space, unit))


def extend(design: Design, n: int) -> Design:
    """The design with ``n`` more points; the first ``len(design)`` are unchanged."""
    if design.method == "adaptive":
        raise ConfigError("design: an adaptive design (explicit points appended, e.g. by `tpjb "
                          "network refine`) cannot be extended by a sequence; append points to it")
    if design.method not in ("sobol", "lhs"):
        raise ConfigError(f"design: a {design.method} design cannot be extended (sobol, lhs can)")
    d = len(design.space.parameters)
    more = _unit_points(design.method, d, n, design.seed, skip=len(design), batch=design.batches)
    unit = np.vstack([design.unit, more])
    return Design(design.space, design.method, design.seed, unit,
                  np.vstack([design.points, _physical(design.space, more)]), design.batches + 1)


def append(design: Design, points) -> Design:
    """The design with the explicit ``points`` appended, the first ``len(design)`` unchanged:
    an (n, d) array in the order of ``design.space.names`` or a list of dicts keyed by those
    names, physical units. Every point must lie in the space's box (integer parameters at
    integer values); anything else is a ConfigError naming the parameter and its range."""
    space = design.space
    if isinstance(points, (list, tuple)) and points and all(isinstance(p, dict) for p in points):
        for i, p in enumerate(points):
            if set(p) != set(space.names):
                raise ConfigError(f"append: point {i} has parameters {', '.join(sorted(p))}; the "
                                  f"space's are {', '.join(space.names)}")
        points = {k: [p[k] for p in points] for k in space.names}
    pts = points_array(points, space.names, "append")
    if not len(pts):
        raise ConfigError("append: no points to append")
    for k, p in enumerate(space.parameters):
        if PARAMETERS[p.name].integer and np.any(pts[:, k] != np.round(pts[:, k])):
            raise ConfigError(f"append: {p.name} must be an integer, got {pts[:, k].tolist()}")
    unit = to_unit(space, pts, "append")
    return Design(space, "adaptive", design.seed, np.vstack([design.unit, unit]),
                  np.vstack([design.points, pts]), design.batches + 1)


def to_unit(space: Space, pts: np.ndarray, what: str) -> np.ndarray:
    """The unit-cube coordinates of physical points (n, d); ConfigError outside the box."""
    unit = np.empty_like(pts)
    for k, p in enumerate(space.parameters):
        x = pts[:, k]
        if np.any(x < p.low) or np.any(x > p.high):
            raise ConfigError(f"{what}: {p.name} outside [{p.low:g}, {p.high:g}] {p.unit}")
        unit[:, k] = (np.log(x / p.low) / np.log(p.high / p.low) if p.scale == "log"
                      else (x - p.low) / (p.high - p.low))
    return unit


def design_from_csv(space: Space, path) -> Design:
    """User points: a CSV whose header names the space's parameters (physical units)."""
    rows = list(csv.DictReader(io.StringIO(read_text(path, "design csv"))))
    missing = [nm for nm in space.names if rows and nm not in rows[0]]
    if not rows or missing:
        raise ConfigError(f"design csv: needs columns {', '.join(space.names)}"
                          + (f" (missing {', '.join(missing)})" if missing else " and rows"))
    pts = np.array([[float(r[nm]) for nm in space.names] for r in rows])
    return Design(space, "csv", 0, to_unit(space, pts, "design csv"), pts)
