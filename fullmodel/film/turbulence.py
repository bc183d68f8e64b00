"""Turbulent thin-film lubrication coefficients, switched on by the local Reynolds number.

Bulk-flow (linearised) turbulent lubrication in the form of Taylor & Dowson (1974,
"Turbulent lubrication theory - application to design", ASME J. Lubr. Technol. 96, 36-46):
the film flux per unit width and the journal shear stress are the laminar ones with factors::

    q_x = -G_x h^3/(12 mu) dp/dx + U h/2,   q_z = -G_z h^3/(12 mu) dp/dz,
    tau = C_f mu U / h,                      G = 12 / k   (laminar: k = 12, G = C_f = 1)

with the local Reynolds number ``Re = rho U h / mu`` (U the journal surface speed, h the local
film thickness; SI units, Re dimensionless).  Models (k_x, k_z as published; C_f the
Couette shear factor):

* ``ng_pan`` - Ng & Pan (1965, ASME J. Basic Eng. 87, 675-688), linearised theory on
  Reichardt's eddy-viscosity law, in the curve-fitted form of Taylor & Dowson (1974):
  ``k_x = 12 + 0.0136 Re^0.90``, ``k_z = 12 + 0.0043 Re^0.96``.
* ``constantinescu`` - Constantinescu (1962, ASME J. Basic Eng. 84, 139-151), Prandtl
  mixing length: ``k_x = 12 + 0.53 (k^2 Re)^0.725``, ``k_z = 12 + 0.296 (k^2 Re)^0.65`` with
  the Reynolds-dependent mixing-length coefficient ``k = 0.125 Re^0.07`` that Constantinescu
  fitted to Couette-flow data (the constant k = 0.4 of pipe flow roughly doubles the
  turbulent increment and disagrees with both Ng-Pan and Hirs's bulk-flow law).
* Both use the Couette shear factor ``C_f = 1 + 0.0012 Re^0.94`` (Taylor & Dowson 1974).

Laminar-turbulent transition.  A journal film becomes unstable through Taylor vortices at
``Re_c = 41.3 sqrt(R/C)`` (Taylor 1923; R journal radius, C radial clearance), and the
literature places fully turbulent flow at about twice that (the 1000-2000 band commonly
quoted for bearing films).  The turbulent increments ``k - 12`` and ``C_f - 1`` are scaled
by the cubic smoothstep ``w(s) = 3 s^2 - 2 s^3``, ``s = (Re - re_lo)/(re_hi - re_lo)``
clipped to [0, 1]: exactly laminar for Re <= re_lo, exactly turbulent for Re >= re_hi and
C1 in between, which the exact Newton tangent of the film solver needs.  Defaults:
``re_lo = Re_c``, ``re_hi = 2 re_lo``.

The Newton tangent needs the film-thickness derivative ``dG/dh = dG/dRe * Re/h``; the
coefficients therefore come with their analytic Reynolds-number derivatives.

Resolved across the film (``[thermal] film_profile = "layers"`` or ``"modes"``), a turbulent
film carries Ng & Pan's eddy viscosity itself instead of the bulk factors: Reichardt's wall
law (Reichardt 1951, ZAMM 31, 208-219) with the constants Ng & Pan (1965) used,
``eps_m / nu = kappa (y+ - delta+ tanh(y+ / delta+))``, ``kappa = 0.4``, ``delta+ = 10.7``,
``y+`` counted from the nearer wall in the wall units of the film's Couette wall shear
(``couette_wall_units``); the eddy diffusivity of heat is ``eps_m / Pr_t`` with
``Pr_t = 0.85`` (Kays 1994, ASME J. Heat Transfer 116, 284-295). The increment is blended in
by the same ``w(Re)``, so that below ``re_lo`` the film is the laminar one exactly
(``film.profile``, ``EddyViscosity``).
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass, replace

import numpy as np

from tpjb.errors import ConfigError
from tpjb.schema import check_number as _real, unknown_key

MODELS = ("laminar", "ng_pan", "constantinescu")
RESOLVED_MODELS = ("laminar", "ng_pan")  # the models a film resolved across its thickness takes
KAPPA, DELTA_PLUS = 0.4, 10.7  # Reichardt's wall law as Ng & Pan (1965) used it
TURBULENT_PRANDTL = 0.85  # Kays (1994)
TAYLOR_CONSTANT = 41.3
RE_HI_FACTOR = 2.0  # default re_hi / re_lo

# Constantinescu's k^2 Re with k = 0.125 Re^0.07 is 0.125^2 Re^1.14, so both of his laws are
# again power laws a Re^n; all models are tabulated as (a, n) for k_x - 12, k_z - 12, C_f - 1.
_MIX2, _MIX_EXP = 0.125**2, 1.0 + 2 * 0.07
_COUETTE = (0.0012, 0.94)
_LAWS = {
    "ng_pan": ((0.0136, 0.90), (0.0043, 0.96), _COUETTE),
    "constantinescu": ((0.53 * _MIX2**0.725, 0.725 * _MIX_EXP),
                       (0.296 * _MIX2**0.65, 0.65 * _MIX_EXP), _COUETTE),
}


@dataclass(frozen=True)
class Coefficients:
    """Turbulence factors at given Reynolds numbers (arrays of their shape, floats for a
    scalar): flow factors ``G_x`` (circumferential), ``G_z`` (axial), shear factor ``C_f``,
    and their derivatives with respect to Re (``dG_x = dG_x/dRe`` etc.)."""

    G_x: np.ndarray | float
    G_z: np.ndarray | float
    C_f: np.ndarray | float
    dG_x: np.ndarray | float
    dG_z: np.ndarray | float
    dC_f: np.ndarray | float


def taylor_critical_reynolds(radius_m: float, clearance_m: float) -> float:
    """Taylor-vortex critical Reynolds number ``41.3 sqrt(R/C)`` of a journal film."""
    R = _real(radius_m, "turbulence.radius_m", lo=0.0)
    C = _real(clearance_m, "turbulence.clearance_m", lo=0.0, hi=R)
    return TAYLOR_CONSTANT * math.sqrt(R / C)


def _positive(value, field: str, lo_ok: bool = False):
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{field}: must be numeric, got {value!r}") from None
    bad = ~(np.isfinite(a) & ((a >= 0.0) if lo_ok else (a > 0.0)))
    if np.any(bad):
        raise ConfigError(f"{field}: must be finite and {'>=' if lo_ok else '>'} 0, "
                          f"got {float(a[bad].flat[0])!r}")
    return a


def reynolds_number(density, speed_m_s, film_m, viscosity):
    """Local film Reynolds number ``rho |U| h / mu`` (broadcast; float for scalar inputs).

    The sign of the surface speed is ignored: Re measures the strength of the shear flow."""
    rho = _positive(density, "turbulence.density_kg_m3")
    try:
        U = np.abs(np.asarray(speed_m_s, dtype=float))
    except (TypeError, ValueError):
        raise ConfigError(f"turbulence.speed_m_s: must be numeric, got {speed_m_s!r}") from None
    if not np.all(np.isfinite(U)):
        raise ConfigError(f"turbulence.speed_m_s: must be finite, got {speed_m_s!r}")
    h = _positive(film_m, "turbulence.film_m")
    mu = _positive(viscosity, "turbulence.viscosity_Pa_s")
    re = rho * U * h / mu
    return float(re) if re.ndim == 0 else re


def _smoothstep(re, lo: float, hi: float):
    """Blend weight w(Re) and dw/dRe: 0 up to lo, 1 from hi on, C1 cubic in between."""
    s = np.clip((re - lo) / (hi - lo), 0.0, 1.0)
    return s * s * (3.0 - 2.0 * s), 6.0 * s * (1.0 - s) / (hi - lo)


def eddy_ratio(y_plus):
    """Reichardt's eddy viscosity over the molecular one, ``kappa (y+ - delta+ tanh(y+ /
    delta+))`` (0 at the wall, ~ kappa y+^3 / (3 delta+^2) near it, kappa y+ far from it)."""
    y = np.asarray(y_plus, float)
    return KAPPA * (y - DELTA_PLUS * np.tanh(y / DELTA_PLUS))


@functools.cache
def _couette_table():
    """Plane Couette flow of Reichardt's eddy viscosity: log h+ and log Re = log(U+ h+) on a
    grid of half-widths. The velocity rises by ``int_0^{h+/2} dy+ / (1 + eps+)`` from each wall
    to the middle (constant shear stress); the integral by the trapezoidal rule on a
    geometric grid of 12 000 points (relative error below 1e-6)."""
    y = np.geomspace(1e-4, 1e6, 12001)
    f = 1.0 / (1.0 + eddy_ratio(y))
    half = y[0] + np.concatenate([[0.0], np.cumsum(0.5 * (f[1:] + f[:-1]) * np.diff(y))])
    return np.log(2 * y), np.log(4 * y * half)


def couette_wall_units(re):
    """The film thickness in wall units, ``h+ = h u_tau / nu``, of a plane turbulent Couette
    flow at Reynolds number ``re = U h / nu`` (Reichardt's eddy viscosity throughout; laminar,
    ``h+ = sqrt(Re)``, as Re -> 0). Its shear factor is ``C_f = tau h / (mu U) = h+^2 / Re``."""
    log_h, log_re = _couette_table()
    Re = np.maximum(np.asarray(re, float), np.exp(log_re[0]))
    if np.any(Re > np.exp(log_re[-1])):
        raise ConfigError(f"turbulence.re: must be <= {np.exp(log_re[-1]):.3g} for the eddy "
                          f"viscosity, got {float(np.max(Re)):.3g}")
    return np.exp(np.interp(np.log(Re), log_re, log_h))


@dataclass(frozen=True)
class EddyViscosity:
    """A turbulent film's eddy viscosity across its thickness, per cell (n,):
    ``mu_t(eta) = weight mu eps+(y+)`` with ``y+ = min(eta, 1 - eta) wall_units``, ``weight``
    the transition blend ``w(Re)``, ``wall_units`` the film's Couette ``h+``
    (``couette_wall_units``) and ``mu`` = ``molecular_Pa_s``, the laminar film viscosity the
    wall units are counted in (the film's Couette viscosity)."""

    weight: np.ndarray
    wall_units: np.ndarray
    molecular_Pa_s: np.ndarray

    @classmethod
    def of_film(cls, model: "TurbulenceModel", density_kg_m3: float, speed_m_s: float,
                film_m, viscosity_Pa_s) -> "EddyViscosity | None":
        """The eddy viscosity of films ``film_m`` (n,) with the laminar Couette viscosities
        ``viscosity_Pa_s`` (n,) at the journal speed, or None where every cell is laminar."""
        re = reynolds_number(density_kg_m3, speed_m_s, film_m, viscosity_Pa_s)
        w = model.weight(re)
        if not np.any(w > 0):
            return None
        return cls(w, couette_wall_units(re), np.asarray(viscosity_Pa_s, float))

    def ratio(self, eta: np.ndarray) -> np.ndarray:
        """``mu_t / mu`` (n, len(eta)) at the film positions ``eta`` (0 journal, 1 pad)."""
        eta = np.asarray(eta, float)
        y = np.minimum(eta, 1.0 - eta)[None, :] * self.wall_units[:, None]
        return self.weight[:, None] * eddy_ratio(y)


@dataclass(frozen=True)
class TurbulenceModel:
    """Turbulence model ``model`` (one of MODELS) with the transition band [re_lo, re_hi].

    ``re_lo = None`` stands for the Taylor critical number of the bearing and ``re_hi = None``
    for ``2 re_lo``; ``for_bearing`` fills them in.  ``'laminar'`` ignores the band."""

    model: str = "laminar"
    re_lo: float | None = None
    re_hi: float | None = None

    def __post_init__(self):
        if self.model not in MODELS:
            raise ConfigError(f"turbulence.model: must be {'|'.join(MODELS)}, got {self.model!r}")
        lo = None if self.re_lo is None else _real(self.re_lo, "turbulence.re_lo", lo=0.0)
        hi = None if self.re_hi is None else _real(self.re_hi, "turbulence.re_hi", lo=0.0)
        if lo is not None and hi is not None and not hi > lo:
            raise ConfigError(f"turbulence.re_hi: must be > re_lo = {lo!r}, got {hi!r}")

    def for_bearing(self, radius_m: float, clearance_m: float) -> TurbulenceModel:
        """This model with unset limits filled in for journal radius R and clearance C [m]."""
        lo = self.re_lo if self.re_lo is not None else taylor_critical_reynolds(radius_m, clearance_m)
        hi = self.re_hi if self.re_hi is not None else RE_HI_FACTOR * lo
        return replace(self, re_lo=lo, re_hi=hi)

    def _band(self) -> tuple[float, float]:
        """(re_lo, re_hi) of a turbulent model, re_hi defaulting to RE_HI_FACTOR re_lo."""
        if self.re_lo is None:
            raise ConfigError("turbulence.re_lo: not set; give it or call "
                              "for_bearing(radius_m, clearance_m) first")
        return self.re_lo, self.re_hi if self.re_hi is not None else RE_HI_FACTOR * self.re_lo

    def weight(self, re) -> np.ndarray:
        """The turbulent share ``w(Re)`` (0 laminar, 1 fully turbulent) at ``re``."""
        Re = _positive(re, "turbulence.re", lo_ok=True)
        if self.model == "laminar":
            return np.zeros_like(Re)
        return _smoothstep(Re, *self._band())[0]

    def coefficients(self, re) -> Coefficients:
        """Factors G_x, G_z, C_f and their Re-derivatives at Reynolds numbers ``re`` (>= 0)."""
        Re = _positive(re, "turbulence.re", lo_ok=True)
        scalar = Re.ndim == 0
        if self.model == "laminar":
            one, zero = np.ones_like(Re), np.zeros_like(Re)
            return _pack(one, one, one, zero, zero, zero, scalar)
        lo, hi = self._band()
        w, dw = _smoothstep(Re, lo, hi)
        # The power laws are evaluated at Re >= re_lo > 0 only: below re_lo w = dw = 0, and
        # Re^(n-1) would be infinite at Re = 0.
        r = np.maximum(Re, lo)
        out = []
        for a, n in _LAWS[self.model]:
            inc = a * r**n
            out.append((w * inc, dw * inc + w * n * inc / r))  # increment and its Re-derivative
        (ix, dix), (iz, diz), (ic, dic) = out
        kx, kz = 12.0 + ix, 12.0 + iz
        return _pack(12.0 / kx, 12.0 / kz, 1.0 + ic,
                     -12.0 * dix / kx**2, -12.0 * diz / kz**2, dic, scalar)


def _pack(gx, gz, cf, dgx, dgz, dcf, scalar: bool) -> Coefficients:
    vals = (gx, gz, cf, dgx, dgz, dcf)
    return Coefficients(*(float(v) if scalar else v for v in vals))


_KEYS = ("model", "re_lo", "re_hi")


def make_turbulence(table: dict) -> TurbulenceModel:
    """Build a TurbulenceModel from the ``[turbulence]`` config table (a dict)."""
    if not isinstance(table, dict):
        raise ConfigError(f"turbulence: must be a table, got {type(table).__name__}")
    for key in table:
        if key not in _KEYS:
            unknown_key("turbulence", key, _KEYS)
    model = table.get("model", "laminar")
    if not isinstance(model, str):
        raise ConfigError(f"turbulence.model: must be a string ({'|'.join(MODELS)}), got {model!r}")
    limits = {k: _real(table[k], f"turbulence.{k}", lo=0.0) for k in ("re_lo", "re_hi") if k in table}
    return TurbulenceModel(model=model, **limits)
