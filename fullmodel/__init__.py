"""Full (reference) model of tilting-pad and fixed-geometry journal bearings.

Reynolds films with mass-conserving cavitation (isothermal, THD or TEHD: film energy, sump
mixing, 3D thermo-elastic pads, journal growth), pad and journal equilibrium, supply sumps,
frequency-reduced dynamic coefficients, stiff transients and a finite-element rotor. Entry
points: ``load_case`` / ``make_case`` (config), ``solve_static`` and ``solve_at_position``
(results as ``StaticResult``). SI units throughout, temperatures in degC.

Where each thing lives (each subpackage imports only those above it in this table, and the
root leaves ``tpjb.errors``, ``tpjb.schema``, ``tpjb.io``, ``tpjb.budget``, ``tpjb.threads``):

=================  ==========================================================================
``film/``          geometry, lubricant, Reynolds films with cavitation, the viscosity across
                   a film (generalised Reynolds), turbulence, pivots, supply sumps,
                   equilibrium of journal and pads, K and C, equations of motion
``thermal/``       film energy (film-averaged, layered or modal), heat balance, pad FE and its
                   cache, journal heat path, the coupled TEHD solve
(top level)        the case (``config``), the static solve (``static``, ``selfcheck``,
                   ``resources``), the mechanical and thermal transients, the plots
``rotor/``         FE rotor, linear rotordynamics, nonlinear transients, Morton effect (the
                   journal's ``hot_spot``), the rotor TOML, the ROSS bridge
``validation/``    closed forms, lumped flow formulas, measured Table 6.1 flows, calibration
                   and its intervals, the published tables compared one source at a time
=================  ==========================================================================

The names below are imported when first used, so that importing one module of the model (or
an exception from ``tpjb.errors``) does not load the whole solver.
"""

from importlib import import_module

_LAZY = {
    "Case": "tpjb.fullmodel.config",
    "load_case": "tpjb.fullmodel.config",
    "make_case": "tpjb.fullmodel.config",
    "StaticResult": "tpjb.fullmodel.static",
    "solve_at_position": "tpjb.fullmodel.static",
    "solve_static": "tpjb.fullmodel.static",
    "ConfigError": "tpjb.errors",
    "ConvergenceError": "tpjb.errors",
    "EquilibriumError": "tpjb.errors",
}

__all__ = sorted(_LAZY)


def __getattr__(name):
    if name in _LAZY:
        return getattr(import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'tpjb.fullmodel' has no attribute {name!r}")


def __dir__():
    return sorted(__all__)
