"""Lumped ("resistive element") references for the lubricant flow rate of a tilting-pad bearing.

The seed thesis (eqs 1.7-1.13, section 7.1) models the whole bearing as one orifice between the
supply and the environment: the flow depends only on the pressure drop dp = p_supply - p_env and
on the supply holes, not on speed or eccentricity. Two forms are given here:

* ``ideal_orifice_flow``: Q = Cd A sqrt(2 dp / rho) (eqs 1.7-1.9);
* ``ge_orifice_flow``: the General Electric Oil & Gas formula (eqs 1.11-1.13), an orifice-meter
  equation whose coefficient k is a corner-tap flow-coefficient correlation (see ``GE_FORMULA_READING``).

SI units in and out (Pa, m, m2, kg/m3, m3/s), except ``ge_flow_coefficient``, whose correlation takes
the duct diameter in inches. Both formulas describe a bearing discharging to the environment, so a
negative pressure drop is rejected. Numbers of both against the 12 rows of Table 6.1
(data/table61_flow_rates.csv, Table 7.2 parameters) are quoted in tests/test_lumped.py.
"""

from __future__ import annotations

import math

import numpy as np

from tpjb.errors import ConfigError  # a ValueError subclass

INCH_M = 0.0254

GE_FORMULA_READING = (
    "GE Oil & Gas lumped formula (seed eqs 1.11-1.13). The OCR of eq 1.11 reads 'Q = 1,265 D k n b L / "
    "1-52 P_inlet'; eq 1.12 (k_GENP) is legible; eq 1.13 (laminar term) is garbled before its bracket. "
    "Reading taken: Q = n (pi/4) sqrt(2) (beta D)^2 k / sqrt(1 - beta^4) sqrt(dp / rho), the "
    "orifice-meter equation for n holes of bore beta D. 1.265 is then its unit constant (pi/4) sqrt(2) "
    "3600 sqrt(1e5) 1e-6 = 1.2645 for Q in m3/h, D in mm, dp in bar, rho in kg/m3 (our inference: the "
    "seed says D in inches, which fits k but not the constant); this code works in SI. "
    "k = (0.6014 - 0.01352 D^-0.25) + (0.376 + 0.07257 D^-0.25)(0.00025/(D^2 beta^4 + 0.0025 D) + "
    "beta^4 + 1.5 beta^16), D in inches, which we recognise as the ASME Fluid Meters (1971) corner-tap "
    "flow coefficient at infinite Reynolds number; no copy of that source could be retrieved, so the "
    "identification rests on memory and on a check: it agrees with the ISO 5167-2 corner-tap flow "
    "coefficient to < 1 % for beta 0.2-0.6. Section 7.1 prints the formula without 1.265 and n and with "
    "sqrt(1 - beta^2); we keep sqrt(1 - beta^4) (0.7 % apart at beta = 0.121). Table 7.2: D printed "
    "1.25e-1 m, read as 1.25 in; beta 0.121, so the bore is beta D = 3.84 mm (the supply holes are 4 mm). "
    "Left out: the laminar term k_LAM = F [(0.0002 + 0.0011/D) + (0.0038 + 0.0004/D)(beta^2 + (16.5 + "
    "5D) beta^16)]. Its bracket is implemented, but its Reynolds factor F is illegible in the OCR (the "
    "ASME form is, from memory, (1e6/Re_D)^0.5), so k_LAM is added only when the caller passes F."
)


def _checked(name: str, value, lo: float = 0.0, hi: float = math.inf, lo_ok: bool = False,
             hi_ok: bool = False, note: str = "") -> np.ndarray:
    """``value`` as a float array, all finite and in (lo, hi) (ends closed by lo_ok/hi_ok), else ConfigError."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{name}: must be a finite number or array of numbers, got {value!r}") from None
    ok = np.isfinite(a) & ((a >= lo) if lo_ok else (a > lo)) & ((a <= hi) if hi_ok else (a < hi))
    if a.size == 0 or not ok.all():
        bad = float(a[~ok].flat[0]) if a.size else "empty array"
        rng = f"{'>=' if lo_ok else '>'} {lo:g}" + (f" and {'<=' if hi_ok else '<'} {hi:g}" if hi < math.inf else "")
        raise ConfigError(f"{name}: must be finite and {rng}{note}, got {bad!r}")
    return a


def _out(q: np.ndarray):
    return q if q.ndim else float(q)


_DP_NOTE = " (pressure drop supply -> environment)"


def ideal_orifice_flow(dp_Pa, area_m2, Cd, density_kg_m3):
    """Ideal-orifice flow Q = Cd A sqrt(2 dp / rho) [m3/s] (seed eqs 1.7/1.9), vectorised.

    ``area_m2`` is the total supply area (n pi d^2 / 4 for n round holes); ``Cd`` in (0, 1],
    0.61 in the absence of better data (seed), 0.6689 in seed Table 7.2.
    """
    dp = _checked("dp_Pa", dp_Pa, lo_ok=True, note=_DP_NOTE)
    a = _checked("area_m2", area_m2)
    cd = _checked("Cd", Cd, hi=1.0, hi_ok=True)
    rho = _checked("density_kg_m3", density_kg_m3)
    return _out(cd * a * np.sqrt(2.0 * dp / rho))


def ge_laminar_bracket(duct_diameter_in, beta):
    """Bracket of the GE laminar term (eq 1.13), D in inches; k_LAM = F * bracket, F not recovered."""
    D = _checked("duct_diameter_in", duct_diameter_in)
    b = _checked("beta", beta, hi=1.0)
    return _out((0.0002 + 0.0011 / D) + (0.0038 + 0.0004 / D) * (b**2 + (16.5 + 5.0 * D) * b**16))


def ge_flow_coefficient(duct_diameter_in, beta, laminar_factor=None):
    """GE coefficient k_GENP (eq 1.12): corner-tap orifice flow coefficient, D in inches, 0 < beta < 1.

    Without ``laminar_factor`` (default) this is the turbulent (infinite-Reynolds) coefficient; with it,
    ``laminar_factor * ge_laminar_bracket(D, beta)`` is added (eq 1.13). The factor is the caller's: the
    seed's Reynolds factor is illegible (see ``GE_FORMULA_READING``). The seed states no validity range.
    """
    D = _checked("duct_diameter_in", duct_diameter_in)
    b = _checked("beta", beta, hi=1.0)
    s = D**-0.25
    k = (0.6014 - 0.01352 * s) + (0.376 + 0.07257 * s) * (
        0.00025 / (D**2 * b**4 + 0.0025 * D) + b**4 + 1.5 * b**16)
    if laminar_factor is not None:
        k = k + _checked("laminar_factor", laminar_factor, lo_ok=True) * ge_laminar_bracket(D, b)
    return _out(k)


def ge_orifice_flow(dp_Pa, duct_diameter_m, beta, density_kg_m3, n_orifices=1, laminar_factor=None):
    """GE Oil & Gas lumped flow [m3/s] of ``n_orifices`` holes of bore beta * D fed by a duct of
    diameter D (eq 1.11, SI form): Q = n (pi/4) sqrt(2) (beta D)^2 k / sqrt(1 - beta^4) sqrt(dp/rho).

    k = ``ge_flow_coefficient(D / 0.0254, beta, laminar_factor)``. With ``laminar_factor`` None (the
    default; the laminar Reynolds factor was not recovered) Q is exactly proportional to sqrt(dp).
    """
    dp = _checked("dp_Pa", dp_Pa, lo_ok=True, note=_DP_NOTE)
    D = _checked("duct_diameter_m", duct_diameter_m)
    b = _checked("beta", beta, hi=1.0)
    rho = _checked("density_kg_m3", density_kg_m3)
    if isinstance(n_orifices, bool) or not isinstance(n_orifices, (int, np.integer)) or n_orifices < 1:
        raise ConfigError(f"n_orifices: must be an integer >= 1, got {n_orifices!r}")
    k = np.asarray(ge_flow_coefficient(D / INCH_M, b, laminar_factor))
    area = n_orifices * math.pi / 4.0 * (b * D) ** 2
    return _out(area * k / np.sqrt(1.0 - b**4) * np.sqrt(2.0 * dp / rho))
