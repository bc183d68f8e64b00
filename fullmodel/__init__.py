"""Full (reference) model of tilting-pad and fixed-geometry journal bearings.

Isothermal Reynolds films with mass-conserving cavitation, pad and journal equilibrium and
frequency-reduced dynamic coefficients. Entry points: ``load_case`` / ``make_case`` (config),
``solve_static`` and ``solve_at_position`` (results as ``StaticResult``).
"""

from .config import Case, load_case, make_case
from .errors import ConfigError, ConvergenceError
from .equilibrium import EquilibriumError
from .static import StaticResult, solve_at_position, solve_static

__version__ = "0.1.0"

__all__ = ["Case", "ConfigError", "ConvergenceError", "EquilibriumError", "StaticResult",
           "load_case", "make_case", "solve_at_position", "solve_static", "__version__"]
