"""The one declarative reader of the toolkit's files: every key's check in one vocabulary, one
message shape for every error.

A file's schema is written with the specs below (``Num``, ``Int``, ``Bool``, ``Str``, ``Maybe``,
``List``, ``Vec``, ``Pair``, ``Either``, ``Obj``, ``Map`` and the cross-key ``Rule``): each spec
checks a value at a key path and returns it converted (numbers to float, number lists to
arrays). A table (``Obj``) admits exactly its keys: an unknown key is refused first, named as
the user typed it with the closest admissible key suggested; then a missing required key; then
each value, in the file's order. Every problem is one ``ConfigError`` line::

    FILE: SECTION.KEY: must WHAT IS ADMISSIBLE, got VALUE
    FILE: SECTION: unknown key 'KEY'; did you mean 'NEAREST'?
    FILE: SECTION.KEY: required (WHAT IS ADMISSIBLE)

(``FILE: `` where the values came from a file: ``in_file``). A table may be built from a
dataclass (``table_of``): its keys and defaults are the dataclass's fields that carry a spec
(``param``), so the range of a field is declared once, beside the field, and every entry that
sets the field (its file, an event, an optimiser's bound, a command-line option) checks it with
that spec (``field_spec``). ``markdown`` renders tables of the keys for the documentation.

``check_number`` and ``check_integer`` are the short forms of ``Num`` and ``Int`` for a value
computed or given outside a file; ``read_toml`` parses a TOML file with the same one-line
errors for a missing, unreadable or malformed file.
"""

import dataclasses
import difflib
import math
import operator
from contextlib import contextmanager
from numbers import Integral, Real

from tpjb.errors import ConfigError, MissingFile

MISSING = dataclasses.MISSING  # the default of a required key


def read_toml(path, what: str) -> dict:
    """Parse a TOML file (read by ``tpjb.io.read_text``: a regular file of at most 16 MiB); a
    missing, special or oversized file or bad syntax is a one-line ``ConfigError``."""
    import tomllib

    from tpjb.io import read_text

    text = read_text(path, what)
    try:
        return tomllib.loads(text)
    except (tomllib.TOMLDecodeError, RecursionError) as e:
        raise ConfigError(f"{what}: not valid TOML ({e})") from None


@contextmanager
def in_file(path):
    """Prefix the ConfigErrors raised inside with the file ``path`` they are about."""
    try:
        yield
    except MissingFile:
        raise
    except ConfigError as e:
        raise ConfigError(f"{path}: {e}") from None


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


def _g(b) -> str:
    return f"{b:g}"


class Num:
    """A finite real number (not a bool) within the bounds given; ``nan_ok``: NaN stands for
    a coefficient the lubricant's law does not use."""

    kind = "a number"

    def __init__(self, gt=None, ge=None, lt=None, le=None, nan_ok=False):
        ops = (("gt", ">", operator.gt, gt), ("ge", ">=", operator.ge, ge),
               ("lt", "<", operator.lt, lt), ("le", "<=", operator.le, le))
        finite = [(s, op, b) for _, s, op, b in ops if b is not None and math.isfinite(b)]
        self.bounds = [(op, b) for _, op, b in finite]
        self.gt, self.ge, self.lt, self.le = gt, ge, lt, le
        self.nan_ok = nan_ok
        self.text = " and ".join(f"{s} {_g(b)}" for s, _, b in finite)

    def admits(self) -> str:
        """What is admissible, for the documentation."""
        return f"{self.kind} {self.text}" if self.text else self.kind

    def _type_ok(self, v) -> bool:
        return isinstance(v, Real) and not isinstance(v, bool)

    def __call__(self, v, where):
        if not self._type_ok(v):  # bool is not a number here
            refuse(where, f"be {self.kind}", v)
        try:
            x = float(v)
        except OverflowError:
            refuse(where, "be a finite number", v)
        if math.isnan(x) and self.nan_ok:
            return x
        if not math.isfinite(x):
            refuse(where, "be a finite number", v)
        if not all(op(x, b) for op, b in self.bounds):
            refuse(where, f"be {self.text}", x)
        return x

    def all_ok(self, v) -> bool:
        """Whether every entry of the list ``v`` passes, at numpy speed (coefficient tables)."""
        import numpy as np

        if not all(self._type_ok(x) for x in v):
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
    """An integer (not a bool) within the bounds given."""

    kind = "an integer"

    def __init__(self, gt=None, ge=None, lt=None, le=None):
        super().__init__(gt, ge, lt, le)
        if ge is not None and le is not None and gt is None and lt is None:
            self.text = f"in [{ge}, {le}]"

    def _type_ok(self, v) -> bool:
        return isinstance(v, Integral) and not isinstance(v, bool)

    def __call__(self, v, where):
        if not self._type_ok(v) or not all(op(v, b) for op, b in self.bounds):
            refuse(where, f"be {self.admits()}", v)
        return int(v)


def check_number(value, field: str, lo: float = -math.inf, hi: float = math.inf,
                 lo_ok: bool = False) -> float:
    """``value`` as a finite float with lo < value < hi (lo <= value if lo_ok), else ConfigError."""
    return (Num(ge=lo, lt=hi) if lo_ok else Num(gt=lo, lt=hi))(value, field)


def check_integer(value, field: str, lo: int, hi: int) -> int:
    """``value`` as an integer (not a bool) with lo <= value <= hi, else ConfigError."""
    return Int(ge=lo, le=hi)(value, field)


class Bool:
    def admits(self) -> str:
        return "true or false"

    def __call__(self, v, where):
        if not isinstance(v, bool):
            refuse(where, "be true or false", v)
        return v


class Str:
    def __init__(self, one_of=None, hex_digits=None):
        self.one_of, self.hex_digits = one_of, hex_digits

    def admits(self) -> str:
        if self.one_of is not None:
            return ", ".join(f'"{s}"' for s in self.one_of)
        return f"{self.hex_digits} hexadecimal digits" if self.hex_digits else "a string"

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

    def admits(self) -> str:
        return f"null or {admits(self.spec)}"

    def __call__(self, v, where):
        return None if v is None else self.spec(v, where)


class Either:
    """The first spec's value, else the second's (``Str(("adiabatic",))`` or a number)."""

    def __init__(self, first, second):
        self.first, self.second = first, second

    def admits(self) -> str:
        return f"{admits(self.first)} or {admits(self.second)}"

    def __call__(self, v, where):
        try:
            return self.first(v, where)
        except ConfigError:
            pass
        try:
            return self.second(v, where)
        except ConfigError:
            refuse(where, f"be {self.admits()}", v)


class List:
    """A list of ``item``s (at least ``min_len``, at most ``max_len``, distinct if ``unique``);
    ``array``: returned as a float array."""

    def __init__(self, item, min_len=0, unique=False, array=False, max_len=None):
        self.item, self.min_len, self.unique, self.array = item, min_len, unique, array
        self.max_len = max_len

    def admits(self) -> str:
        n = (f" of {self.min_len}" if self.max_len == self.min_len else
             f" of {self.min_len} to {self.max_len}" if self.max_len else
             f" of at least {self.min_len}" if self.min_len > 1 else "")
        return f"a {'non-empty ' if self.min_len == 1 and not self.max_len else ''}list{n}, " \
               f"each {admits(self.item)}"

    def __call__(self, v, where):
        if not isinstance(v, list):
            refuse(where, "be a list" if self.max_len is None else f"be {self.admits()}", v)
        if len(v) < self.min_len or (self.max_len is not None and len(v) > self.max_len):
            refuse(where, "not be empty" if self.min_len == 1 and self.max_len is None else
                   f"be {self.admits()}", v)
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
    """[lo, hi] with lo < hi (``strict``) or lo <= hi, each entry an ``item`` (a number)."""

    def __init__(self, strict=True, item=None):
        self.strict, self.item = strict, item or Num()

    def admits(self) -> str:
        return f"[low, high] with low {'<' if self.strict else '<='} high, each {admits(self.item)}"

    def __call__(self, v, where):
        if not isinstance(v, list) or len(v) != 2:
            refuse(where, "be a pair [low, high]", v)
        lo, hi = (self.item(x, key_path(where, f"[{i}]")) for i, x in enumerate(v))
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


def unknown_key(where, key, admissible, what="key"):
    """The one line refusing ``key`` (named as typed) with the closest of ``admissible``."""
    admissible = [str(a) for a in admissible]
    near = difflib.get_close_matches(str(key), admissible, 1, 0.6) or \
        [a for a in admissible if a.lower().startswith(str(key).lower())][:1]
    hint = (f"; did you mean {near[0]!r}?" if near else
            f" (admissible: {', '.join(admissible)})" if admissible else " (none admissible)")
    raise ConfigError(f"{key_path(where, str(key))}: unknown {what}{hint}")


def admits(spec) -> str:
    return spec.admits() if hasattr(spec, "admits") else "see the text"


class Obj:
    """A table with exactly the keys of ``fields`` (key: spec). A key is required unless it is
    in ``optional`` (then absent if not given) or has a default in ``defaults`` (then filled
    in); ``docs`` (key: text) and ``attrs`` (key: dataclass field name) serve the
    documentation and ``build``. After the keys, the ``rules``."""

    def __init__(self, fields, optional=(), rules=(), defaults=None, docs=None, attrs=None):
        self.fields, self.optional, self.rules = dict(fields), set(optional), list(rules)
        self.defaults, self.docs = dict(defaults or {}), dict(docs or {})
        self.attrs = dict(attrs or {})

    def __call__(self, v, where):
        if not isinstance(v, dict):
            refuse(where, "be a table" if self.defaults else "be an object", v)
        for k in v:
            if k not in self.fields:
                unknown_key(where, k, self.fields)
        for k in self.fields:
            if k not in v and k not in self.optional and k not in self.defaults:
                raise ConfigError(f"{key_path(where, k)}: required ({admits(self.fields[k])})")
        out = {k: self.fields[k](x, key_path(where, k)) for k, x in v.items()}  # the file's order
        for k, d in self.defaults.items():
            out.setdefault(k, d)
        for r in self.rules:
            r.check(out, where)
        return out

    def admits(self) -> str:
        return f"a table ({', '.join(self.fields)})"

    def read(self, v, where, **defaults):
        """``v`` checked (``defaults`` override the table's, e.g. one that depends on another
        section); a missing table is an empty one."""
        if defaults:
            spec = Obj(self.fields, self.optional, self.rules, {**self.defaults, **defaults})
            return spec({} if v is None else v, where)
        return self({} if v is None else v, where)

    def build(self, cls, values: dict, **extra):
        """``cls(...)`` of the checked ``values`` (keys mapped onto its fields) and ``extra``."""
        kw = {self.attrs.get(k, k): x for k, x in values.items() if k in self.attrs or
              k in _field_names(cls)}
        return cls(**kw, **extra)

    def check(self, key, value, where):
        """One key's value checked with the table's spec (another entry that sets it)."""
        if key not in self.fields:
            unknown_key(where.rsplit(".", 1)[0], key, self.fields)
        return self.fields[key](value, where)


class Map:
    """A JSON object of any keys (each one of ``keys`` when given), values all of ``value``."""

    def __init__(self, value, keys=None):
        self.value, self.keys = value, keys

    def admits(self) -> str:
        return f"a table of {admits(self.value)}"

    def __call__(self, v, where):
        if not isinstance(v, dict):
            refuse(where, "be an object", v)
        for k in v:
            if self.keys is not None and k not in self.keys:
                unknown_key(where, k, self.keys)
        return {k: self.value(x, key_path(where, k)) for k, x in v.items()}


class Json:
    """Any JSON value of one type (``dict``, ``list``): its contents are checked where they are
    used (a fitted estimator's state, a space)."""

    def __init__(self, kind, text):
        self.kind, self.text = kind, text

    def admits(self) -> str:
        return self.text

    def __call__(self, v, where):
        if not isinstance(v, self.kind):
            refuse(where, f"be {self.text}", v)
        return v


def validated(spec, d, what):
    """``d`` checked against ``spec``; a problem is one ConfigError line starting ``what``."""
    try:
        return spec(d, "")
    except ConfigError as e:
        raise ConfigError(f"{what}: {e}") from None


# -- tables from dataclasses -----------------------------------------------------------------
def param(default=MISSING, spec=None, doc: str = "", key: str | None = None, required=False):
    """A dataclass field whose range is ``spec``, its TOML ``key`` (default: the field name)
    and its ``doc``: the one place the field's admissible values are declared. ``required``:
    a key the file must give though the field has a default (for the Python API)."""
    return dataclasses.field(default=default, metadata={"spec": spec, "doc": doc, "key": key,
                                                        "required": required})


def _field_names(cls):
    return {f.name for f in dataclasses.fields(cls)}


def _specced(cls):
    return [f for f in dataclasses.fields(cls) if f.metadata.get("spec") is not None]


def field_spec(cls, name: str):
    """The spec of the dataclass field ``name`` (its TOML key or its field name)."""
    for f in _specced(cls):
        if name in (f.name, f.metadata["key"]):
            return f.metadata["spec"]
    return None


def table_of(cls, extra=None, optional=(), rules=(), defaults=None, skip=()) -> Obj:
    """The table of the dataclass ``cls`` (or of a tuple of them): one key per field with a
    spec (``param``), its default the field's; ``extra`` keys (key: spec) that are no field;
    ``optional`` keys that may be absent; ``defaults`` that override the fields' (None: no
    default, i.e. optional)."""
    fields, dflt, docs, attrs, opt = {}, {}, {}, {}, set(optional)
    for f in [f for c in (cls if isinstance(cls, tuple) else (cls,)) for f in _specced(c)]:
        if f.name in skip:
            continue
        key = f.metadata["key"] or f.name
        fields[key], docs[key], attrs[key] = f.metadata["spec"], f.metadata["doc"], f.name
        if f.default is not MISSING and not f.metadata["required"]:
            dflt[key] = f.default
    for k, d in (defaults or {}).items():
        if d is None:
            dflt.pop(k, None)
            opt.add(k)
        else:
            dflt[k] = d
    for k, s in (extra or {}).items():
        fields[k] = s
    return Obj(fields, opt, rules, dflt, docs, attrs)


# -- documentation ---------------------------------------------------------------------------
def _default_text(obj: Obj, k) -> str:
    if k in obj.defaults:
        d = obj.defaults[k]
        if d is None:
            return "none"
        if isinstance(d, (tuple, list)):
            return "[" + ", ".join(_default_one(x) for x in d) + "]"
        return _default_one(d)
    return "optional" if k in obj.optional else "required"


def _default_one(d) -> str:
    if isinstance(d, bool):
        return "true" if d else "false"
    if isinstance(d, float):
        return _g(d)
    return f'"{d}"' if isinstance(d, str) else str(d)


def markdown(tables) -> str:
    """Markdown tables of the keys of ``tables`` ((heading, Obj) pairs): key, default (or
    "required" / "optional"), what is admissible, and the key's doc where it has one."""
    out = []
    for heading, obj in tables:
        out += [f"#### {heading}", "", "| key | default | admissible | meaning |",
                "|---|---|---|---|"]
        for k, spec in obj.fields.items():
            text = admits(spec).replace("|", "\\|")
            out.append(f"| `{k}` | {_default_text(obj, k)} | {text} | {obj.docs.get(k, '')} |")
        out.append("")
    return "\n".join(out).rstrip() + "\n"
