"""Pivot flexibility of a tilting pad: the radial deflection of its pivot under the film load.

The pad is carried by a spherical pivot: a ball or crowned pad back of radius R1 in a concave
seat of radius R2 > R1 (R2 = inf: a flat seat).  Under the pad's radial film load F [N]
(F >= 0 presses the pad onto its pivot) the pad moves radially outward along its pivot line by
the contact approach delta(F) [m], in series with the film.  SI units throughout: lengths in m,
forces in N, moduli in Pa, stiffnesses in N/m.

Kinds
-----
* ``rigid``: delta = 0, stiffness inf.
* ``linear``: a spring of user stiffness k (a flexure pivot or a measured value),
  delta = F / k for either sign of F.
* ``hertz``: Hertz point contact of two spheres (Johnson, Contact Mechanics, 1985, sec. 4.2)::

      1/R = 1/R1 - 1/R2,   1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2,
      F = (4/3) E* sqrt(R) delta^(3/2)   <=>   delta = (9 F^2 / (16 R E*^2))^(1/3),
      k = dF/d delta = 2 E* sqrt(R delta) = (6 F R E*^2)^(1/3),  contact radius a = sqrt(R delta).

Regularisation at small load.  The Hertz compliance d delta/dF = 1/k grows without bound as
F -> 0 and the contact cannot carry tension (F < 0 lifts the pad off its pivot).  Below the
smoothing load F0 (``smoothing_load_N``) the law is replaced by the cubic
``delta = delta_H(F0) (7 x^2 - 4 x^3) / 3``, x = F / F0, which matches the Hertz deflection and
its slope at F0, starts from delta(0) = 0 with zero slope and increases monotonically; for
F <= 0 (lift-off) delta = 0.  delta(F) is thus C1 everywhere with a finite, continuous
compliance, and ``stiffness`` is always exactly the inverse of d delta/dF.  A lifted-off pad is
held at its seat (stiffness inf) instead of being left free (stiffness 0): that keeps the series
film-pivot tangent regular, and is where the pad retainer puts it anyway.  The cubic is stiffer
than Hertz below F0, so F0 should be small against the pad loads of interest (default 10 N).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from tpjb.errors import ConfigError
from tpjb.schema import check_number as _real, unknown_key

if TYPE_CHECKING:  # the annotation only: the bearing holds its pivots
    from .bearing import Bearing

KINDS = ("rigid", "hertz", "linear")
STEEL_E_PA, STEEL_POISSON = 2.1e11, 0.3
SMOOTHING_LOAD_N = 10.0


def _load(load_N):
    """Validated load array (float64) and whether the input was scalar."""
    try:
        F = np.asarray(load_N, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"pivot.load_N: must be numeric, got {load_N!r}") from None
    if not np.all(np.isfinite(F)):
        raise ConfigError(f"pivot.load_N: must be finite, got {float(F[~np.isfinite(F)].flat[0])!r}")
    return F, F.ndim == 0


def _out(x, scalar: bool):
    return float(x) if scalar else x


@dataclass(frozen=True)
class Pivot:
    """A pad pivot of ``kind`` (one of KINDS); build it with ``make_pivot`` from a config table
    or directly.  ``stiffness_N_m`` is used by ``'linear'`` only; the radii, moduli, Poisson
    ratios and ``smoothing_load_N`` by ``'hertz'`` only (``seat_radius_m = inf``: flat seat)."""

    kind: str = "rigid"
    stiffness_N_m: float | None = None
    pad_radius_m: float | None = None
    seat_radius_m: float = math.inf
    pad_E_Pa: float = STEEL_E_PA
    pad_poisson: float = STEEL_POISSON
    seat_E_Pa: float = STEEL_E_PA
    seat_poisson: float = STEEL_POISSON
    smoothing_load_N: float = SMOOTHING_LOAD_N

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ConfigError(f"pivot.kind: must be {'|'.join(KINDS)}, got {self.kind!r}")
        if self.kind == "linear":
            if self.stiffness_N_m is None:
                raise ConfigError("pivot.stiffness_N_m: required with kind = 'linear' (> 0 N/m)")
            _real(self.stiffness_N_m, "pivot.stiffness_N_m", lo=0.0)
        if self.kind != "hertz":
            return
        if self.pad_radius_m is None:
            raise ConfigError("pivot.pad_radius_m: required with kind = 'hertz' (> 0 m)")
        R1 = _real(self.pad_radius_m, "pivot.pad_radius_m", lo=0.0)
        if self.seat_radius_m != math.inf:
            R2 = _real(self.seat_radius_m, "pivot.seat_radius_m", lo=0.0)
            if not R2 > R1:
                raise ConfigError(f"pivot.seat_radius_m: must be > pad_radius_m = {R1!r} "
                                  f"(concave seat) or inf (flat seat), got {R2!r}")
        _real(self.pad_E_Pa, "pivot.pad_E_Pa", lo=0.0)
        _real(self.seat_E_Pa, "pivot.seat_E_Pa", lo=0.0)
        _real(self.pad_poisson, "pivot.pad_poisson", -1.0, 0.5)
        _real(self.seat_poisson, "pivot.seat_poisson", -1.0, 0.5)
        _real(self.smoothing_load_N, "pivot.smoothing_load_N", lo=0.0)

    @property
    def effective_radius_m(self) -> float:
        """Hertz relative radius R with 1/R = 1/R1 - 1/R2 [m]."""
        return 1.0 / (1.0 / self.pad_radius_m - 1.0 / self.seat_radius_m)

    @property
    def contact_modulus_Pa(self) -> float:
        """Hertz contact modulus E* [Pa]."""
        return 1.0 / ((1.0 - self.pad_poisson**2) / self.pad_E_Pa
                      + (1.0 - self.seat_poisson**2) / self.seat_E_Pa)

    def _hertz_deflection(self, F):
        return np.cbrt(9.0 * F * F / (16.0 * self.effective_radius_m * self.contact_modulus_Pa**2))

    def _hertz(self, F):
        """Regularised Hertz deflection and compliance d delta/dF at loads F (array)."""
        F0 = self.smoothing_load_N
        d0 = self._hertz_deflection(F0)
        Fh = np.maximum(F, F0)  # the Hertz branch, evaluated where it is finite
        dh = self._hertz_deflection(Fh)
        x = np.clip(F / F0, 0.0, 1.0)
        small = F < F0
        delta = np.where(small, d0 * x * x * (7.0 - 4.0 * x) / 3.0, dh)
        compliance = np.where(small, d0 * x * (14.0 - 12.0 * x) / (3.0 * F0), 2.0 * dh / (3.0 * Fh))
        return delta, compliance

    def deflection(self, load_N):
        """Radial pivot deflection delta [m] (outward, away from the journal) under the film
        load ``load_N`` [N] (float or array; >= 0 compressive)."""
        F, s = _load(load_N)
        if self.kind == "rigid":
            return _out(np.zeros_like(F), s)
        if self.kind == "linear":
            return _out(F / self.stiffness_N_m, s)
        return _out(self._hertz(F)[0], s)

    def stiffness(self, load_N):
        """Tangent pivot stiffness dF/d delta [N/m] at ``load_N``; inf where the pivot does not
        give (rigid kind, lifted-off Hertz contact)."""
        F, s = _load(load_N)
        if self.kind == "rigid":
            return _out(np.full_like(F, math.inf), s)
        if self.kind == "linear":
            return _out(np.full_like(F, self.stiffness_N_m), s)
        compliance = self._hertz(F)[1]
        with np.errstate(divide="ignore"):
            return _out(np.where(compliance > 0.0, 1.0 / compliance, math.inf), s)


_KIND_KEYS = {  # kind: admissible keys besides 'kind'
    "rigid": (),
    "linear": ("stiffness_N_m",),
    "hertz": ("pad_radius_m", "seat_radius_m", "pad_E_Pa", "pad_poisson", "seat_E_Pa",
              "seat_poisson", "smoothing_load_N"),
}


def make_pivot(table: dict) -> Pivot:
    """Build a Pivot from the ``[pivot]`` config table (a dict); ``kind`` defaults to rigid."""
    if not isinstance(table, dict):
        raise ConfigError(f"pivot: must be a table, got {type(table).__name__}")
    kind = table.get("kind", "rigid")
    if not isinstance(kind, str) or kind not in KINDS:
        raise ConfigError(f"pivot.kind: must be {'|'.join(KINDS)}, got {kind!r}")
    allowed = _KIND_KEYS[kind]
    for key in table:
        if key != "kind" and not any(key in keys for keys in _KIND_KEYS.values()):
            unknown_key("pivot", key, ("kind", *(k for keys in _KIND_KEYS.values() for k in keys)))
        if key != "kind" and key not in allowed:
            raise ConfigError(f"pivot.{key}: not admissible with kind = {kind!r} "
                              f"(admissible: {', '.join(('kind',) + allowed)})")
    num = {}
    for key, value in table.items():
        if key == "kind":
            continue
        if key == "seat_radius_m" and isinstance(value, float) and value == math.inf:
            num[key] = value  # TOML 'inf': a flat seat
        else:
            num[key] = _real(value, f"pivot.{key}")
    return Pivot(kind=kind, **num)


def radial_pad_loads(bearing: Bearing, films) -> np.ndarray:
    """Film load of each pad along its pivot line [N] (positive pressing it onto the pivot)."""
    out = []
    for pad, s in zip(bearing.geometry.pads, films):
        fx, fy = -s.generalized_force[0], -s.generalized_force[1]  # force on the pad
        out.append(fx * math.cos(pad.pivot_rad) + fy * math.sin(pad.pivot_rad))
    return np.array(out)
