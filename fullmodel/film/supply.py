"""Lubricant supply sumps between the pads (seed section 3.4, eqs 3.74-3.76).

One sump sits in the cavity upstream of each pad's leading edge: sump ``i`` feeds pad ``i``
and receives the trailing-edge outflow of the pad before it in the direction of rotation.
Its pressure is the Reynolds boundary value on both of those edges. Flows [m3/s] into sump
``i`` (gauge pressures [Pa], relative to the environment)::

    Q_orif  = Cd_o A_o sqrt(2 (p_supply - p_i) / rho)      supply orifices (eq 3.74)
    Q_leak  = Cd_l A_l sqrt(2 p_i / rho)  if p_i > 0, else 0  leakage to the environment (3.75)
    V / beta dp_i/dt = Q_out,prev - Q_in,i + Q_orif - Q_leak  capacitance (eq 3.76)

A sump cannot be drawn below the cavitation pressure: when the films take more oil than the
orifice delivers, the sump fills with gas (air enters through the leakage section) and the
downstream pad runs starved. The sump state ``s`` is therefore a universal variable: above
the cavitation pressure it is the pressure, below it the oil fraction of the sump is
``1 - (p_cav - s) / beta`` at pressure ``p_cav``. Then ``V / beta ds/dt`` is the net oil
inflow on both branches, and the downstream pad's Couette inflow carries that oil fraction.

The square roots are regularised over ``smoothing_Pa`` so Newton and the stiff integrator
see finite derivatives at zero pressure difference: the orifice law is odd and smooth
(``dp / (dp^2 + d^2)^(1/4)``), the leakage law is exactly zero at and below the environment
pressure and C1 above it (``dp^2 / (dp^2 + d^2)^(3/4)``). Both are within 3e-6 of the
square root once the difference exceeds 500 ``smoothing_Pa`` (0.05 MPa at the default).

Two viscous laws can replace them (``[supply]`` options, off by default), with the oil
viscosity ``mu`` at the supply temperature:

* ``orifice_Cd_law = "lichtarowicz"``: the discharge coefficient of a long orifice of length
  ``l`` and bore ``d`` falls with the Reynolds number of the ideal jet,
  ``Re_t = d sqrt(2 dp / rho) / nu``, as Lichtarowicz, Duggins & Markland (1965, "Discharge
  coefficients for incompressible non-cavitating flow through long orifices", J. Mech. Eng.
  Sci. 7(2) 210-219, eq. 13; valid 2 <= l/d <= 10)::

      1/Cd = 1/Cd_u + 20 (1 + 2.25 l/d) / Re_t - 0.005 (l/d) / (1 + 7.5 log10(0.00015 Re_t)^2)

  ``Cd_u`` is the high-Re limit (their fit to reattached long orifices: 0.827 - 0.0085 l/d).
  With ``Q = Cd A u_t`` the law reads ``Q = A u_t^2 / (u_t (1/Cd_u - eps) + 20 (1 + 2.25 l/d)
  nu / d)``: it tends to the square root at high Re and to the viscous, linear
  ``Q = A d dp / (10 (1 + 2.25 l/d) mu)`` at low Re. ``u_t^2 = 2 dp / rho`` keeps its sign
  and the ``u_t`` of the denominator is regularised as ``sqrt(2/rho) (dp^2 + d^2)^(1/4)``, so
  the high-Re limit is the smoothed orifice law above.
* ``leakage_law = "laminar"``: the sump leaks through viscous gaps, ``Q = G p / mu`` above
  the environment pressure (G [m3] the gap conductance, w h^3 / (12 l) for a slot), blended
  C1 into zero below it as ``p^2 / (p^2 + d^2)^(1/2)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .bearing import Bearing, BearingTangent
from .reynolds import PadSolution


@dataclass(frozen=True)
class Supply:
    """Supply plant seen by one bearing: orifices into each sump, leakage out of each sump.

    Per sump: ``orifices_per_sump`` holes of ``orifice_diameter_m``, a leakage section
    ``leakage_area_m2`` with ``leakage_Cd``, volume ``sump_volume_m3``. Pressures gauge [Pa].
    ``bulk_modulus_Pa`` sets only the sump dynamics, not the steady state. The laws are
    chosen by ``orifice_Cd_law`` (``orifice_Cd`` is then the high-Re limit Cd_u, and the holes
    are ``orifice_length_m`` long) and ``leakage_law`` (conductance
    ``leakage_conductance_m3``); ``viscosity_Pa_s`` is the oil's in the holes and gaps.
    """

    supply_pressure_Pa: float
    orifice_diameter_m: float
    orifice_Cd: float
    leakage_area_m2: float
    leakage_Cd: float
    sump_volume_m3: float
    bulk_modulus_Pa: float
    density_kg_m3: float
    orifices_per_sump: int = 1
    smoothing_Pa: float = 100.0
    orifice_Cd_law: str = "constant"
    orifice_length_m: float = 0.0
    leakage_law: str = "orifice"
    leakage_conductance_m3: float = 0.0
    viscosity_Pa_s: float = 0.0

    @property
    def orifice_CdA(self) -> float:
        return self.orifice_Cd * self.orifices_per_sump * math.pi * self.orifice_diameter_m**2 / 4

    @property
    def leakage_CdA(self) -> float:
        return self.leakage_Cd * self.leakage_area_m2

    @property
    def capacitance_m3_Pa(self) -> float:
        """Fluid capacitance V / beta of one sump (eq 3.64)."""
        return self.sump_volume_m3 / self.bulk_modulus_Pa

    def orifice(self, dp):
        """Flow into a sump through its holes at pressure drop ``dp`` and its derivative."""
        if self.orifice_Cd_law == "lichtarowicz":
            area = self.orifice_CdA / self.orifice_Cd
            return lichtarowicz_flow(dp, area, self.orifice_diameter_m, self.orifice_length_m,
                                     self.orifice_Cd, self.density_kg_m3, self.viscosity_Pa_s,
                                     self.smoothing_Pa)
        return orifice_flow(dp, self.orifice_CdA, self.density_kg_m3, self.smoothing_Pa)

    def leakage(self, p):
        """Leakage out of a sump at gauge pressure ``p`` and its derivative."""
        if self.leakage_law == "laminar":
            return laminar_leakage_flow(p, self.leakage_conductance_m3, self.viscosity_Pa_s,
                                        self.smoothing_Pa)
        return leakage_flow(p, self.leakage_CdA, self.density_kg_m3, self.smoothing_Pa)


ORIFICE_CD_LAWS = ("constant", "lichtarowicz")
LEAKAGE_LAWS = ("orifice", "laminar")
LICHTAROWICZ_LD = (2.0, 10.0)  # range of l/d the correlation was fitted on


def lichtarowicz_cd_u(l_over_d: float) -> float:
    """High-Re discharge coefficient of a reattached long orifice (Lichtarowicz et al. 1965)."""
    return 0.827 - 0.0085 * l_over_d


def orifice_flow(dp, CdA, rho, smoothing):
    """Signed, smooth orifice flow Cd A sqrt(2 |dp| / rho) sign(dp) and its derivative.

    Relative deviation from the square root: (1 + (d/dp)^2)^(-1/4) - 1, i.e. -2.5e-5 at
    dp = 100 d and negligible for the sump pressure differences of a running bearing.
    """
    dp = np.asarray(dp, float)
    k = CdA * math.sqrt(2.0 / rho)
    s = dp * dp + smoothing * smoothing
    q = k * dp * s**-0.25
    return q, k * s**-0.25 * (1.0 - 0.5 * dp * dp / s)


def leakage_flow(dp, CdA, rho, smoothing):
    """Leakage through the sump sides: zero for dp <= 0, C1 and tending to the square-root
    law above (relative deviation -7.5e-5 at dp = 100 d). Returns (flow, derivative)."""
    dp = np.asarray(dp, float)
    k = CdA * math.sqrt(2.0 / rho)
    pos = np.maximum(dp, 0.0)
    s = pos * pos + smoothing * smoothing
    q = k * pos * pos * s**-0.75
    dq = k * pos * s**-0.75 * (2.0 - 1.5 * pos * pos / s)
    return q, dq


def lichtarowicz_terms(re, l_over_d, log=np.log):
    """The terms of Lichtarowicz et al. (1965, eq. 13) at the jet Reynolds number ``re``:
    ``1/Cd = 1/Cd_u + viscous / Re_t - eps``, returned as (viscous, eps, lg) with
    ``viscous = 20 (1 + 2.25 l/d)``, ``eps = 0.005 (l/d) / (1 + 7.5 lg^2)`` and
    ``lg = log10(1.5e-4 Re_t)``; ``log`` the natural log of numpy or casadi."""
    lg = log(1.5e-4 * re) / math.log(10.0)
    return 20.0 * (1.0 + 2.25 * l_over_d), 0.005 * l_over_d / (1.0 + 7.5 * lg * lg), lg


def lichtarowicz_flow(dp, area, diameter, length, Cd_u, rho, mu, smoothing):
    """Signed orifice flow with the Reynolds-dependent Cd of Lichtarowicz et al. (1965, eq.
    13; see the module docstring) and its derivative by ``dp``. ``area`` of the holes [m2],
    bore ``diameter`` and ``length`` [m], ``Cd_u`` the high-Re limit, ``mu`` [Pa s]."""
    dp = np.asarray(dp, float)
    ld, nu = length / diameter, mu / rho
    s = dp * dp + smoothing * smoothing
    u = math.sqrt(2.0 / rho) * s**0.25  # |ideal jet velocity|, regularised
    du = math.sqrt(2.0 / rho) * 0.5 * dp * s**-0.75
    viscous, eps, lg = lichtarowicz_terms(diameter * u / nu, ld)
    den = 1.0 + 7.5 * lg * lg
    deps_du = -eps * 15.0 * lg / (den * math.log(10.0) * u)
    D = u * (1.0 / Cd_u - eps) + viscous * nu / diameter
    dD = (1.0 / Cd_u - eps - u * deps_du) * du
    q = area * (2.0 / rho) * dp / D
    return q, (area * 2.0 / rho - q * dD) / D


def laminar_leakage_flow(dp, conductance, mu, smoothing):
    """Viscous gap leakage ``G dp / mu`` for dp > 0, zero at and below zero, C1 (relative
    deviation -5e-5 at dp = 100 d). Returns (flow, derivative)."""
    dp = np.asarray(dp, float)
    k = conductance / mu
    pos = np.maximum(dp, 0.0)
    s = pos * pos + smoothing * smoothing
    return k * pos * pos * s**-0.5, k * pos * (pos * pos + 2 * smoothing**2) * s**-1.5


def smooth_ramp(d, width):
    """max(d, 0), blended quadratically (C1) over |d| < width. Returns (value, derivative)."""
    d = np.asarray(d, float)
    blend = np.abs(d) < width
    val = np.where(d >= width, d, np.where(blend, (d + width)**2 / (4 * width), 0.0))
    der = np.where(d >= width, 1.0, np.where(blend, (d + width) / (2 * width), 0.0))
    return val, der


@dataclass
class SumpFlows:
    """Sump pressures [Pa], oil fractions and flows into each sump [m3/s] (arrays over
    sumps); ``net`` is
    ``from_pad + orifice - to_pad - leakage``, the capacitive term V/beta ds/dt."""

    pressure: np.ndarray
    oil_fraction: np.ndarray
    orifice: np.ndarray
    leakage: np.ndarray
    from_pad: np.ndarray
    to_pad: np.ndarray
    net: np.ndarray


def upstream_pads(geometry) -> np.ndarray:
    """Sump i sits at the leading edge of pad i; entry i is the pad whose trailing edge
    drains into it (the previous pad in the direction of rotation)."""
    order = np.argsort([p.leading_rad % (2 * math.pi) for p in geometry.pads])
    up = np.empty(geometry.n_pads, int)
    up[order] = np.roll(order, 1)
    return up


class SumpNetwork:
    """The sumps of one bearing and how they connect to its pad edges."""

    def __init__(self, bearing: Bearing, supply: Supply):
        g = bearing.geometry
        if any(p.periodic for p in g.pads):
            raise ValueError("a periodic (groove-less) film has no edges to feed from sumps")
        self.bearing, self.supply = bearing, supply
        self.n = g.n_pads
        self.upstream = upstream_pads(g)  # pad whose trailing edge feeds sump i
        self.p_cav = bearing.films[0].cond.p_cavitation_Pa

    def pressure(self, s: np.ndarray):
        """Physical sump pressure [Pa] from the sump state and its derivative."""
        r, dr = smooth_ramp(np.asarray(s) - self.p_cav, self.supply.smoothing_Pa)
        return self.p_cav + r, dr

    def oil_fraction(self, s: np.ndarray):
        """Oil fraction of each sump from the sump state and its derivative."""
        r, dr = smooth_ramp(self.p_cav - np.asarray(s), self.supply.smoothing_Pa)
        return 1.0 - r / self.supply.bulk_modulus_Pa, dr / self.supply.bulk_modulus_Pa

    def initial_pressures(self, p_supply: float) -> np.ndarray:
        """Orifice-leakage balance with the films ignored: the cold-start guess (closed form
        for two square-root laws, else bisection: the balance falls monotonically in p)."""
        sup = self.supply
        if sup.orifice_Cd_law == "constant" and sup.leakage_law == "orifice":
            r2 = (sup.orifice_CdA / sup.leakage_CdA)**2
            return np.full(self.n, p_supply * r2 / (1 + r2))
        lo, hi = 0.0, max(p_supply, 0.0)
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if sup.orifice(p_supply - mid)[0] > sup.leakage(mid)[0]:
                lo = mid
            else:
                hi = mid
        return np.full(self.n, 0.5 * (lo + hi))

    def edges(self, s: np.ndarray):
        """Per-pad edge conditions (n_pads, 3): leading and trailing pressure [Pa], inlet oil
        fraction; and the derivative of their flattened form by the sump states (3 n, n)."""
        p, dp = self.pressure(s)
        th, dth = self.oil_fraction(s)
        idx = np.arange(self.n)
        down = np.empty(self.n, int)  # sump at the trailing edge of each pad
        down[self.upstream] = idx
        E = np.c_[p, p[down], th]
        D = np.zeros((3 * self.n, self.n))
        D[3 * idx, idx] = dp
        D[3 * idx + 1, down] = dp[down]
        D[3 * idx + 2, idx] = dth
        return E, D

    def flows(self, sols: list[PadSolution], s: np.ndarray, p_supply: float) -> SumpFlows:
        sup = self.supply
        p, _ = self.pressure(s)
        q_or, _ = sup.orifice(p_supply - p)
        q_lk, _ = sup.leakage(p)
        from_pad = np.array([sols[j].flow_out_m3_s for j in self.upstream])
        to_pad = np.array([x.flow_in_m3_s for x in sols])
        return SumpFlows(p, self.oil_fraction(s)[0], q_or, q_lk, from_pad, to_pad,
                         from_pad + q_or - to_pad - q_lk)

    def net_derivatives(self, tangent: BearingTangent, s: np.ndarray, p_supply: float):
        """d(net)/d(coords), d(net)/d(rates), d(net)/ds (sump states), d(net)/dp_supply."""
        sup = self.supply
        p, dp = self.pressure(s)
        _, dor = sup.orifice(p_supply - p)
        _, dlk = sup.leakage(p)
        _, D = self.edges(s)
        rows_out = 5 * self.upstream + 1  # Q_out of the upstream pad
        rows_in = 5 * np.arange(self.n)  # Q_in of the pad fed
        sel = lambda A: A[rows_out] - A[rows_in]  # noqa: E731
        d_s = sel(tangent.W_e) @ D - np.diag((dor + dlk) * dp)
        return sel(tangent.W_q), sel(tangent.W_v), d_s, dor
