"""Oil properties versus temperature as expressions for numpy arrays or CasADi symbols.

The same correlations as ``fullmodel.lubricant.Lubricant`` (whose fitted coefficients are
reused), written once over a small operation set (``Ops``: numpy or casadi), so that the
heuristic laws evaluate them vectorised in numpy and the CasADi plant models differentiate
them with respect to temperature:

* density ``rho = rho15 (1 - alpha (T - 15))`` [kg/m3];
* kinematic viscosity by the Walther (ASTM D341) law
  ``log10(log10(nu + 0.7)) = A - B log10(T + 273.15)`` [cSt], dynamic viscosity
  ``mu = nu 1e-6 rho`` [Pa s]; or the exponential law ``mu0 exp(-beta (T - T0))``;
* specific heat (Cragoe) ``cp = (1684 + 3.39 T) / sqrt(rho15 / 1000)`` [J/(kg K)].

Temperatures in degC.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from tpjb.fullmodel.film.lubricant import Lubricant, make_lubricant

KELVIN = 273.15
LN10 = math.log(10.0)


class Ops:
    """The few functions the expressions need, from numpy or casadi."""

    def __init__(self, casadi: bool = False):
        if casadi:
            import casadi as ca

            self.log, self.exp, self.sqrt, self.tanh = ca.log, ca.exp, ca.sqrt, ca.tanh
            self.fmax, self.fmin = ca.fmax, ca.fmin
        else:
            self.log, self.exp, self.sqrt, self.tanh = np.log, np.exp, np.sqrt, np.tanh
            self.fmax, self.fmin = np.maximum, np.minimum


NP = Ops()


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
    def from_lubricant(cls, lub: Lubricant):
        return cls(lub.name, lub.law, lub.density15_kg_m3, lub.expansion_1_K, lub.walther_A,
                   lub.walther_B, lub.mu0_Pa_s, lub.beta_1_K, lub.T0_C)

    @classmethod
    def from_table(cls, table):
        """From a grade string ("ISO VG32") or a ``[lubricant]``-style table."""
        if isinstance(table, str):
            return cls.from_lubricant(Lubricant.from_grade(table))
        return cls.from_lubricant(make_lubricant(table))

    def to_dict(self) -> dict:
        return asdict(self)

    def _rho(self, T_C):
        return self.density15_kg_m3 * (1.0 - self.expansion_1_K * (T_C - 15.0))

    def _mu(self, T_C, ops):
        if self.law == "walther":
            loglog = self.walther_A - self.walther_B * ops.log(T_C + KELVIN) / LN10
            return (ops.exp(LN10 * ops.exp(LN10 * loglog)) - 0.7) * 1e-6 * self._rho(T_C)
        return self.mu0_Pa_s * ops.exp(-self.beta_1_K * (T_C - self.T0_C))

    def density(self, T_C, ops=NP):
        """Density [kg/m3] at T_C [degC]."""
        return self._rho(T_C)

    def viscosity(self, T_C, ops=NP):
        """Dynamic viscosity [Pa s] at T_C [degC]."""
        return self._mu(T_C, ops)

    def specific_heat(self, T_C, ops=NP):
        """Specific heat [J/(kg K)] at T_C [degC]."""
        return (1684.0 + 3.39 * T_C) / math.sqrt(self.density15_kg_m3 / 1000.0)
