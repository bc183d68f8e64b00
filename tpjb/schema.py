"""Checks of configuration values: one message shape for every field of every file kind.

``check_number`` and ``check_integer`` admit a value or raise a one-line ``ConfigError``
naming the field, its admissible range and the value given; ``read_toml`` parses a TOML file
with the same one-line errors for a missing, unreadable or malformed file.
"""

import math
from numbers import Real

from tpjb.errors import ConfigError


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
