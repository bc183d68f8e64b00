"""Every exception and warning category of the toolkit, in one place.

Two kinds of failure, each with its exit code at the CLI: bad input (``ConfigError``, exit 2:
the message names the field and its admissible range, on one line) and numerical failure
(``ConvergenceError``, exit 3: the message carries the last residual). The warning categories
let a caller filter what it expects (``warnings.simplefilter("ignore", ExtrapolationWarning)``);
the CLI prints each as one ``warning: ...`` line.
"""

from pathlib import PurePath


class ConfigError(ValueError):
    """Bad input: the message names the field and its admissible range, on one line."""


class ConvergenceError(RuntimeError):
    """A solver did not converge; the message carries the last residual."""

    def __init__(self, message: str, residual: float = float("nan")):
        super().__init__(message)
        self.residual = residual


class BudgetExceeded(ConvergenceError):
    """A solve ran past its wall-time budget (``tpjb.budget``)."""


class MissingFile(ConfigError):
    """An input file that is not there. A relative path under ``examples/`` is most likely a
    command copied from the documentation, run outside a checkout: the message says how to
    get the bundled cases (they ship inside the package, not in the working folder)."""

    def __init__(self, what: str, path):
        hint = ("; the bundled cases: `tpjb examples --copy examples`"
                if PurePath(path).parts[:1] == ("examples",) else "")
        super().__init__(f"{what}: file not found: {path}{hint}")


class FileTooLarge(ConfigError):
    """An input file or store record over its size cap (counted as it is read)."""


class SchedulerUnreachable(ConfigError):
    """No Dask scheduler answers at ``--scheduler``: bad input where a command starts on it
    (exit 2), a lost scheduler where a command that already ran batches on it connects for
    the next one (``network refine``: exit 3, the finished runs kept)."""


class InputTypeError(ConfigError, TypeError):
    """Input of a wrong type (text, a mapping, a sparse matrix): bad input for the toolkit (a
    ConfigError, exit 2 at the CLI) and a TypeError as scikit-learn's conventions ask."""


class EquilibriumError(ConvergenceError):
    """No static equilibrium was found (or it needs the journal to touch a pad)."""


class SelfCheckError(EquilibriumError):
    """A converged-looking answer fails one of its own balances."""


class Terminated(KeyboardInterrupt):
    """SIGTERM, taken as Ctrl-C is (``tpjb`` raises it from its handler): a run stops as it
    does on an interrupt, its finished work kept, and the command ends with exit 143."""


class DamagedRecord(Exception):
    """A store record that cannot be read back whole (reason in the message); the store skips
    it and ``tpjb train run`` recomputes it."""


class ExtrapolationWarning(UserWarning):
    """A surrogate was asked outside the box it was fitted on: its answer is an extrapolation."""


class DrainedSumpWarning(UserWarning):
    """A surrogate's answer lies where a supply sump drains, a regime it may not have been
    fitted on."""


class FewRunsWarning(UserWarning):
    """A fit has fewer runs than its terms need for a trustworthy result."""


class StoreWarning(UserWarning):
    """A dataset store could not be locked, or holds damaged records that were skipped."""


class ResolutionWarning(UserWarning):
    """A result is limited by its sampling: e.g. an unbalance-response peak at the speed
    grid's end, or not resolved within the refinement's budget of speeds."""
