"""Oil properties of the network: ``surrogates.oil.Oil`` in CasADi operations, with the
temperature guarded.

The properties are evaluated at the temperature itself inside [-30, 250] degC and at a
temperature bent smoothly (C2) into (-50, 270) degC outside it, so that a Newton step to an
absurd temperature gives finite properties (the double exponential of the Walther law
overflows below about -190 degC). Units as in ``surrogates.oil``.
"""

from __future__ import annotations

import casadi as ca

from ..oil import Oil as _Oil
from ..oil import Ops

_T_LO, _T_HI, _T_BEND = -30.0, 250.0, 20.0
VALID_C = (_T_LO, _T_HI)  # where the properties are the oil's own: a state outside is not physical
_CA = Ops(casadi=True)


def _guard(T):
    """T inside [_T_LO, _T_HI]; outside, bent by a tanh into a band of _T_BEND (C2)."""
    hi = _T_HI + _T_BEND * ca.tanh((T - _T_HI) / _T_BEND)
    lo = _T_LO + _T_BEND * ca.tanh((T - _T_LO) / _T_BEND)
    return ca.if_else(T > _T_HI, hi, ca.if_else(T < _T_LO, lo, T))


class Oil(_Oil):
    """The property laws at the guarded temperature, as CasADi expressions."""

    def density(self, T_C, ops=_CA):
        return self._rho(_guard(T_C))

    def viscosity(self, T_C, ops=_CA):
        return self._mu(_guard(T_C), _CA)

    def specific_heat(self, T_C, ops=_CA):
        return super().specific_heat(_guard(T_C))
