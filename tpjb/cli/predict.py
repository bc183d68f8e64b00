"""What ``tpjb rom predict`` and ``tpjb laws predict`` share: the ``--at`` point, the refusal
of a point far outside the training box, and the printing of outputs with their units.

The unit of an output is read off its name's suffix (``Kxx_N_m`` is in N/m), the one table
below; a name without a unit suffix is a ratio.
"""

from __future__ import annotations

import json
import re

# name suffix -> unit, longest suffix wins (``Cxx_N_s_m`` is N s/m, not N/m or m)
UNITS = {"_m3_s": "m3/s", "_Pa_s": "Pa s", "_Pa": "Pa", "_N_s_m": "N s/m", "_N_m": "N/m",
         "_Nm": "N m", "_N": "N", "_W": "W", "_C": "degC", "_m": "m", "_deg": "deg",
         "_rad": "rad", "_rpm": "rpm"}
L_MIN_PER_M3_S = 6e4  # flows are also shown in l/min, the unit plant engineers read


def unit(name: str) -> str:
    """The unit of the output ``name`` from its suffix; "" for a ratio."""
    hits = [s for s in UNITS if name.endswith(s)]
    return UNITS[max(hits, key=len)] if hits else ""


def add_point_arguments(p) -> None:
    p.add_argument("--at", nargs="+", action="extend", required=True, metavar="NAME=VALUE",
                   help="parameter values, one pair each (repeat --at or list several)")
    p.add_argument("--extrapolate", action="store_true",
                   help="evaluate a point more than one span of the training box outside it "
                        "(refused otherwise)")
    p.add_argument("--json", action="store_true", help="the outputs as JSON, full precision")


def point(items: list[str], names: list[str], low, high, extrapolate: bool) -> dict:
    """The ``--at NAME=VALUE`` items as {name: value} over the inputs ``names``, each checked:
    a number, given once, a parameter of the model and, unless ``extrapolate``, less than one
    span of the training box [low, high] outside it: a slip of units (``clearance_m=70``
    for 70 um) is refused rather than extrapolated into a number that looks like an answer."""
    from tpjb.errors import ConfigError

    values = {}
    for item in items:
        name, sep, v = item.partition("=")
        if not sep:
            raise ConfigError(f"--at: expected NAME=VALUE, got {item!r}")
        if name in values:
            raise ConfigError(f"--at {name}: given more than once")
        if name not in names:
            raise ConfigError(f"--at {name}: not a parameter of the model (inputs: "
                              f"{', '.join(names)})")
        try:
            values[name] = float(v)
        except ValueError:
            raise ConfigError(f"--at {name}: not a number: {v!r}") from None
    missing = [k for k in names if k not in values]
    if missing:
        raise ConfigError(f"--at: missing {', '.join(missing)} (inputs: {', '.join(names)})")
    for k, lo, hi in zip(names, low, high):
        if not extrapolate and not 2 * lo - hi <= values[k] <= 2 * hi - lo:
            raise ConfigError(f"--at {k}={values[k]:g}: more than one span outside the training "
                              f"box [{lo:g}, {hi:g}]; --extrapolate evaluates it anyway")
    return values


def _number(v) -> str:
    return "[" + ", ".join(_number(x) for x in v) + "]" if isinstance(v, list) else f"{v:.5g}"


def _value(name: str, v) -> str:
    """``v`` to 5 significant digits with its unit (flows in l/min too)."""
    u = unit(name)
    text = f"{_number(v)} {u}".rstrip()
    if u == "m3/s":
        scaled = [x * L_MIN_PER_M3_S for x in v] if isinstance(v, list) else v * L_MIN_PER_M3_S
        text += f" ({_number(scaled)} l/min)"
    return text


def drained_sumps(outputs: dict) -> list[str]:
    """The ``sump<i>_fraction`` outputs at or below 0: sumps the films drain."""
    return [k for k, v in outputs.items() if re.fullmatch(r"sump\d+_fraction", k) and v <= 0]


def report(title: str, values: dict, outputs: dict, out_of_domain: bool, as_json: bool,
           extra: dict | None = None) -> str:
    """The prediction as text (one flag line each for an extrapolated point and drained sumps,
    then one line per output) or JSON (full precision; ``extra``: more keys, e.g. ``std``)."""
    drained = drained_sumps(outputs)
    if as_json:
        return json.dumps({"at": values, "outputs": outputs, **(extra or {}),
                           "out_of_domain": out_of_domain, "drained_sumps": drained}, indent=2)
    lines = [f"{title} at " + ", ".join(f"{k}={v:g}" for k, v in values.items())]
    if out_of_domain:
        lines.append("  EXTRAPOLATED: the point lies outside the training box")
    if drained:
        lines.append(f"  DRAINED SUMPS: {', '.join(k.removesuffix('_fraction') for k in drained)}"
                     " (a regime the other outputs may not have been fitted on)")
    width = max(map(len, outputs))
    lines += [f"  {k:{width}s}  {_value(k, v)}" for k, v in outputs.items()]
    return "\n".join(lines)
