"""Full (reference) model of tilting-pad and fixed-geometry journal bearings.

Reynolds films with mass-conserving cavitation (isothermal, THD or TEHD: film energy, sump
mixing, 3D thermo-elastic pads, journal growth), pad and journal equilibrium, supply sumps,
frequency-reduced dynamic coefficients, stiff transients and a finite-element rotor. Entry
points: ``load_case`` / ``make_case`` (config), ``solve_static`` and ``solve_at_position``
(results as ``StaticResult``). SI units throughout, temperatures in degC.
"""

from .config import Case, load_case, make_case
from .errors import ConfigError, ConvergenceError
from .equilibrium import EquilibriumError
from .static import StaticResult, solve_at_position, solve_static

__all__ = ["Case", "ConfigError", "ConvergenceError", "EquilibriumError", "StaticResult",
           "load_case", "make_case", "solve_at_position", "solve_static"]
