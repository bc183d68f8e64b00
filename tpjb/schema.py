"""Checks of configuration values: one message shape for every field of every file kind.

``check_number`` and ``check_integer`` admit a value or raise a one-line ``ConfigError``
naming the field, its admissible range and the value given; ``read_toml`` parses a TOML file
with the same one-line errors for a missing, unreadable or malformed file.

A file's schema is written with the combinators below (``Num``, ``Int``, ``Bool``, ``Str``,
``Maybe``, ``List``, ``Vec``, ``Pair``, ``Obj``, ``Map`` and the cross-key ``Rule``): each spec
checks a value at a key path and returns it converted (numbers to float, number lists to
arrays); the first problem is one ConfigError line naming the key path (``validated``).
"""

import math
import operator
from numbers import Real

from tpjb.errors import ConfigError, MissingFile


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
        raise MissingFile(what, path) from None
    except IsADirectoryError:
        raise ConfigError(f"{what}: {path} is a folder, expected a TOML file") from None
    except OSError as e:
        raise ConfigError(f"{what}: cannot read {path} ({e.strerror})") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise ConfigError(f"{what}: not valid TOML ({e})") from None


def short_repr(v) -> str:
    if isinstance(v, (list, dict)):
        return f"a {type(v).__name__} of {len(v)}"
    if isinstance(v, int) and not isinstance(v, bool) and v.bit_length() > 64:
        return f"an integer of {v.bit_length()} bits"
    r = repr(v)
    return r if len(r) <= 40 else r[:37] + "..."


def key_path(where, key) -> str:
    return f"{where}{key}" if key.startswith("[") or not where else f"{where}.{key}"


def refuse(where, must, v=None, show=True):
    got = f", got {short_repr(v)}" if show else ""
    raise ConfigError(f"{where or 'file'}: must {must}{got}")


class Num:
    """A finite real number (not a bool) within the bounds given; ``nan_ok``: NaN stands for
    a coefficient the lubricant's law does not use."""

    types = (int, float)

    def __init__(self, gt=None, ge=None, lt=None, le=None, nan_ok=False):
        ops = {">": operator.gt, ">=": operator.ge, "<": operator.lt, "<=": operator.le}
        self.bounds = [(ops[op], b) for b, op in ((gt, ">"), (ge, ">="), (lt, "<"), (le, "<="))
                       if b is not None]
        self.nan_ok = nan_ok
        self.text = " and ".join(f"{op} {b:g}" for b, op in ((gt, ">"), (ge, ">="), (lt, "<"),
                                                             (le, "<=")) if b is not None)

    def __call__(self, v, where):
        if type(v) not in self.types:  # bool is not a number here
            refuse(where, "be an integer" if self.types == (int,) else "be a number", v)
        try:
            x = float(v)
        except OverflowError:
            refuse(where, "be a finite number", v)
        if math.isnan(x) and self.nan_ok:
            return v
        if not math.isfinite(x):
            refuse(where, "be a finite number", v)
        if not all(op(x, b) for op, b in self.bounds):
            refuse(where, f"be {self.text}", x)
        return x if self.types != (int,) else v

    def all_ok(self, v) -> bool:
        """Whether every entry of the list ``v`` passes, at numpy speed (coefficient tables)."""
        import numpy as np

        if not all(type(x) in self.types for x in v):
            return False
        try:
            a = np.array(v, float)
        except OverflowError:
            return False
        ok = np.isfinite(a)
        for op, b in self.bounds:
            ok &= op(a, b)
        return bool(np.all(ok | np.isnan(a))) if self.nan_ok else bool(np.all(ok))


class Int(Num):
    types = (int,)


class Bool:
    def __call__(self, v, where):
        if not isinstance(v, bool):
            refuse(where, "be true or false", v)
        return v


class Str:
    def __init__(self, one_of=None, hex_digits=None):
        self.one_of, self.hex_digits = one_of, hex_digits

    def __call__(self, v, where):
        if not isinstance(v, str):
            refuse(where, "be a string", v)
        if self.one_of is not None and v not in self.one_of:
            refuse(where, f"be one of {', '.join(self.one_of)}", v)
        if self.hex_digits and (len(v) != self.hex_digits
                                or not all(c in "0123456789abcdef" for c in v)):
            refuse(where, f"be {self.hex_digits} hexadecimal digits", v)
        return v


class Maybe:
    """null or the spec's value."""

    def __init__(self, spec):
        self.spec = spec

    def __call__(self, v, where):
        return None if v is None else self.spec(v, where)


class List:
    """A list of ``item``s (at least ``min_len``, distinct if ``unique``); ``array``: returned
    as a float array."""

    def __init__(self, item, min_len=0, unique=False, array=False):
        self.item, self.min_len, self.unique, self.array = item, min_len, unique, array

    def __call__(self, v, where):
        if not isinstance(v, list):
            refuse(where, "be a list", v)
        if len(v) < self.min_len:
            refuse(where, "not be empty" if self.min_len == 1 else
                 f"have at least {self.min_len} entries", v)
        if isinstance(self.item, Num) and self.item.all_ok(v):
            out = v
        else:  # entry by entry, to name the first bad one
            out = [self.item(x, key_path(where, f"[{i}]")) for i, x in enumerate(v)]
        if self.unique and len(set(out)) < len(out):
            refuse(where, "have distinct entries", v)
        if self.array:
            import numpy as np

            return np.array(out, float)
        return out


def Vec(item=None, min_len=1):
    """A non-empty list of finite numbers, as a float array."""
    return List(item or Num(), min_len, array=True)


class Pair:
    """[lo, hi] with lo < hi (``strict``) or lo <= hi."""

    def __init__(self, strict=True):
        self.strict = strict

    def __call__(self, v, where):
        if not isinstance(v, list) or len(v) != 2:
            refuse(where, "be a pair [low, high]", v)
        lo, hi = (Num()(x, key_path(where, f"[{i}]")) for i, x in enumerate(v))
        if not (lo < hi if self.strict else lo <= hi):
            refuse(where, f"be [low, high] with low {'<' if self.strict else '<='} high", v)
        return [lo, hi]


class Rule:
    """A relation between the keys of one object: ``ok(d)`` must hold, else the line
    ``WHERE.key: must MUST`` (``got(d)``: what was found instead)."""

    def __init__(self, key, must, ok, got=None):
        self.key, self.must, self.ok, self.got = key, must, ok, got

    def check(self, d, where):
        if not self.ok(d):
            got = f", got {self.got(d)}" if self.got else ""
            raise ConfigError(f"{key_path(where, self.key)}: must {self.must}{got}")


class Obj:
    """A JSON object with exactly the keys of ``fields`` (those in ``optional`` may be absent),
    then its ``rules``."""

    def __init__(self, fields, optional=(), rules=()):
        self.fields, self.optional, self.rules = fields, set(optional), rules

    def __call__(self, v, where):
        if not isinstance(v, dict):
            refuse(where, "be an object", v)
        extra = [k for k in v if k not in self.fields]
        if extra:
            refuse(key_path(where, extra[0]), f"not be there (known keys: {', '.join(self.fields)})",
                 show=False)
        missing = [k for k in self.fields if k not in v and k not in self.optional]
        if missing:
            raise ConfigError(f"{where or 'file'}: missing key {missing[0]!r}")
        out = {k: self.fields[k](x, key_path(where, k)) for k, x in v.items()}  # the file's order
        for r in self.rules:
            r.check(out, where)
        return out


class Map:
    """A JSON object of any keys (each one of ``keys`` when given), values all of ``value``."""

    def __init__(self, value, keys=None):
        self.value, self.keys = value, keys

    def __call__(self, v, where):
        if not isinstance(v, dict):
            refuse(where, "be an object", v)
        bad = [k for k in v if self.keys is not None and k not in self.keys]
        if bad:
            refuse(key_path(where, bad[0]), f"be one of {', '.join(self.keys)}", show=False)
        return {k: self.value(x, key_path(where, k)) for k, x in v.items()}


def validated(spec, d, what):
    """``d`` checked against ``spec``; a problem is one ConfigError line starting ``what``."""
    try:
        return spec(d, "")
    except ConfigError as e:
        raise ConfigError(f"{what}: {e}") from None
