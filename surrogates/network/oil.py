"""Oil properties versus temperature, written with CasADi operations.

The same correlations as ``fullmodel.lubricant.Lubricant`` (whose fitted coefficients are
reused), but as expressions that accept a float or a CasADi SX/MX symbol, so that the
network's flow laws can be differentiated with respect to temperature:

* density ``rho = rho15 (1 - alpha (T - 15))`` [kg/m3];
* kinematic viscosity by the Walther (ASTM D341) law
  ``log10(log10(nu + 0.7)) = A - B log10(T + 273.15)`` [cSt], dynamic viscosity
  ``mu = nu 1e-6 rho`` [Pa s]; or the exponential law ``mu0 exp(-beta (T - T0))``;
* specific heat (Cragoe) ``cp = (1684 + 3.39 T) / sqrt(rho15 / 1000)`` [J/(kg K)].

Temperatures are in degC. The properties are evaluated at the temperature itself inside
[-30, 250] degC and at a temperature bent smoothly (C2) into (-50, 270) degC outside it, so
that a Newton step to an absurd temperature gives finite properties (the double exponential
of the Walther law overflows below about -190 degC).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca

from fullmodel.lubricant import Lubricant, make_lubricant

_KELVIN = 273.15
_LN10 = math.log(10.0)
_T_LO, _T_HI, _T_BEND = -30.0, 250.0, 20.0


def _guard(T):
    """T inside [_T_LO, _T_HI]; outside, bent by a tanh into a band of _T_BEND (C2)."""
    hi = _T_HI + _T_BEND * ca.tanh((T - _T_HI) / _T_BEND)
    lo = _T_LO + _T_BEND * ca.tanh((T - _T_LO) / _T_BEND)
    return ca.if_else(T > _T_HI, hi, ca.if_else(T < _T_LO, lo, T))


@dataclass(frozen=True)
class Oil:
    """A lubricant's property laws; build it with ``from_lubricant`` or ``from_table``."""

    name: str
    law: str                    # "walther", "exponential" or "constant"
    density15_kg_m3: float
    expansion_1_K: float
    walther_A: float = math.nan
    walther_B: float = math.nan
    mu0_Pa_s: float = math.nan
    beta_1_K: float = 0.0
    T0_C: float = 40.0

    @classmethod
    def from_lubricant(cls, lub: Lubricant) -> Oil:
        return cls(lub.name, lub.law, lub.density15_kg_m3, lub.expansion_1_K, lub.walther_A,
                   lub.walther_B, lub.mu0_Pa_s, lub.beta_1_K, lub.T0_C)

    @classmethod
    def from_table(cls, table) -> Oil:
        """From a grade string ("ISO VG32") or a ``[lubricant]``-style table."""
        if isinstance(table, str):
            return cls.from_lubricant(Lubricant.from_grade(table))
        return cls.from_lubricant(make_lubricant(table))

    def density(self, T_C):
        """Density [kg/m3] at T_C [degC]."""
        return self.density15_kg_m3 * (1.0 - self.expansion_1_K * (_guard(T_C) - 15.0))

    def viscosity(self, T_C):
        """Dynamic viscosity [Pa s] at T_C [degC]."""
        T_C = _guard(T_C)
        if self.law == "walther":
            log_nu = self.walther_A - self.walther_B * ca.log10(T_C + _KELVIN)
            nu_cSt = ca.exp(_LN10 * ca.exp(_LN10 * log_nu)) - 0.7
            return nu_cSt * 1e-6 * self.density(T_C)
        return self.mu0_Pa_s * ca.exp(-self.beta_1_K * (T_C - self.T0_C))

    def specific_heat(self, T_C):
        """Specific heat [J/(kg K)] at T_C [degC]."""
        return (1684.0 + 3.39 * _guard(T_C)) / math.sqrt(self.density15_kg_m3 / 1000.0)
