"""Exceptions of the bearing model (bad input versus numerical failure) and the number check."""

import math
from numbers import Real


class ConfigError(ValueError):
    """Bad input: the message names the field and its admissible range, on one line."""


class ConvergenceError(RuntimeError):
    """A solver did not converge; the message carries the last residual."""

    def __init__(self, message: str, residual: float = float("nan")):
        super().__init__(message)
        self.residual = residual


class BudgetExceeded(ConvergenceError):
    """A solve ran past its wall-time budget (``fullmodel.budget``)."""


def check_integer(value, field: str, lo: int, hi: int) -> int:
    """``value`` as an integer (not a bool) with lo <= value <= hi, else ConfigError."""
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise ConfigError(f"{field}: must be an integer in [{lo}, {hi}], got {value!r}")
    return value


def check_number(value, field: str, lo: float = -math.inf, hi: float = math.inf, lo_ok: bool = False) -> float:
    """``value`` as a finite float with lo < value < hi (lo <= value if lo_ok), else ConfigError."""
    try:
        v = float(value) if isinstance(value, Real) and not isinstance(value, bool) else math.nan
    except OverflowError:  # a 400-digit integer
        raise ConfigError(f"{field}: must be a finite number, got an integer too large for a "
                          "float") from None
    if not math.isfinite(v):
        raise ConfigError(f"{field}: must be a finite number, got {value!r}")
    if not ((v >= lo) if lo_ok else (v > lo)) or not v < hi:
        rng = f"{'>=' if lo_ok else '>'} {lo:g}" + (f" and < {hi:g}" if hi < math.inf else "")
        raise ConfigError(f"{field}: must be {rng}, got {v!r}")
    return v


def read_toml(path, what: str) -> dict:
    """Parse a TOML file; a missing file or bad syntax is a one-line ``ConfigError``."""
    import tomllib

    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"{what}: file not found: {path}") from None
    except IsADirectoryError:
        raise ConfigError(f"{what}: {path} is a folder, expected a TOML file") from None
    except OSError as e:
        raise ConfigError(f"{what}: cannot read {path} ({e.strerror})") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise ConfigError(f"{what}: not valid TOML ({e})") from None
