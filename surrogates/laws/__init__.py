"""Heuristic bearing laws: closed forms with few coefficients, fitted on full-model data.

Two kinds of law, both in dimensionless groups (SI units in and out):

* ``FlowLaw``, the supply flow and mean sump pressure of a bearing fed through orifices into
  sumps (seed eqs 1.9, 3.74-3.75, 6.1). Per sump, the orifice delivers what the sump leaks
  to the environment plus what the pads draw from it::

      sqrt(1 - s^2) = s / (e kappa) + lambda,   lambda = Lambda exp(D(xi))
      Q = Q0 sqrt(1 - s^2),   p_sump = s^2 p_s

  with ``Q0 = n_sumps Cd_o A_o sqrt(2 p_s / rho)`` the ideal orifice flow at the whole supply
  pressure, ``kappa = Cd_o A_o / (Cd_l A_l)`` the orifice-to-leakage ratio of a sump,
  ``Lambda = n_pads omega R L Cb / (2 Q0)`` the pads' Couette draw over Q0, ``Pi = p_s Cb^2 /
  (mu omega R^2)`` the supply over the hydrodynamic pressure and ``S`` the Sommerfeld number.
  The draw's exponent D is a low-degree polynomial in the logarithms of the groups (and the
  geometry parameters the data vary; see ``GroupLaw``): degree 1 is the power law
  ``lambda = a Lambda Pi^b S^c ...``. The balance is a quadratic in s, solved in closed form
  (``flow_ratio``). It reduces to the ideal orifice law Q = Q0 as the sump vents freely
  (kappa -> 0) without draw; a pad draw above the orifice's delivery (lambda >= 1) starves the
  sump (s = 0, Q = Q0). e and D's coefficients are fitted; e = 1 is the exact orifice-leakage
  algebra of one uniform sump.
* ``GroupLaw``, a response surface: a dimensionless output (K Cb / W, C Cb omega / W,
  eccentricity, power P Cb / (mu omega^2 R^3 L), h_min / Cb, pad temperature rise rho cp dT
  Cb^2 / (mu omega R^2)) as exp of a polynomial (or the polynomial itself, for cross terms that
  change sign) of the logarithms of the groups (S, omega, Pi) and of the geometry parameters
  the data vary, each mapped to [-1, 1] over the fitted range.

``BearingLaws.fit(store)`` fits every law a training store supports and carries the groups'
definitions, the base case's constants, the fitted range and the provenance. ``predict``
is vectorised numpy; ``to_casadi`` gives the same map as a ``casadi.Function`` with named
inputs and outputs (one expression, written once for both backends through ``oil.Ops``).
Both carry the domain as outputs (``validity_outputs_``): ``out_of_box``, the L1 distance
outside the fitted box in spans of each input (0 inside), and ``sump<i>_fraction``, each
sump's pressure over the supply pressure; and both are finite at any input (the guards of
``rom.guards``, the identity inside the box).
Viscosity is the lubricant's law at the supply temperature; mu, rho and cp at the supply
temperature enter the groups. Files are JSON, readable and spreadsheet-friendly, and checked
on load against one schema (``LAWS_FILE``: keys, types, physical bounds, sizes, relations)
and by evaluating the laws over their box; a bad file is one ConfigError line.

Modules: ``forms`` (the laws' algebra), ``bearing`` (``BearingLaws`` and ``load``, the name
of ``BearingLaws.load``), ``file``
(the file's format and schema), ``report`` (held-out and measured errors). ``BearingLaws``
and ``load`` are imported from here when first used.
"""

from importlib import import_module

_LAZY = {"BearingLaws": "tpjb.surrogates.laws.bearing", "load": "tpjb.surrogates.laws.bearing"}

__all__ = sorted(_LAZY)


def __getattr__(name):
    if name in _LAZY:
        return getattr(import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'tpjb.surrogates.laws' has no attribute {name!r}")


def __dir__():
    return sorted(__all__)
