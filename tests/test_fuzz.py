"""Fuzzing the bundled cases and plant: one numeric value of a case file (isothermal, sump-fed
and TEHD) or of the lube-oil network replaced by an absurd one (0, its negative, 1e-300 ..
1e300 times it, NaN, infinity, a 400-digit integer), solved through the CLI. Every mutant
must end in bad input (exit 2, one line), no solution (exit 3, one line) or an answer (exit
0) within its wall-time budget; never in a traceback. An answer must pass a check of its own
printed figures, made here independently of the solver: the film carries the applied load,
every pad's moment vanishes, the oil supplied leaves through the seals and the pads' sides,
the heat dissipated is carried away; in a network, mass balances at every node.

Further kinds, each through its own command: the plant's simulation (`network simulate`) and
optimisation (`network optimise`), mutated by more operators (a number made absurd, one or
two at once, a value of the wrong type, a key removed or unknown, the events reordered,
retimed or retargeted, the optimisation's variables, cases, objective or bounds replaced);
the test rig's rotor (`rotor`: a value of its file, the speed lists included, or an option
made absurd); the mechanical and the thermal transient (`transient`: a value of [transient],
[operating], [rotor_fraction], [supply] or [thermal], or --t-end, made absurd). An answer is
the whole series (times from 0 to the horizon, finite values) with the journal short of
every pivot (mechanical) or the heat dissipated carried away at every instant and no solid
colder than its supply oil (thermal), a feasible optimum that, re-solved, balances mass and
keeps every bearing's least flow, a Campbell diagram of positive frequencies.

The default profile (CI) draws ``CI_EXAMPLES`` case and ``CI_NETWORK`` network mutants and
2-4 of each further kind (``CI_SIMULATE`` .. ``CI_THERMAL``); ``TPJB_FUZZ=long`` draws the
``LONG_`` numbers and prints the counts per kind, with how many mutants were distinct
(``python benchmarks/fuzz_configs.py`` runs it).
"""

import collections
import contextlib
import copy
import io
import json
import math
import os
import re
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, reject, settings
from hypothesis import strategies as st

from tpjb.cli import main
from tpjb.schema import read_toml

ROOT = Path(__file__).resolve().parents[1]
CASES = ["test_rig_5pad_lop.toml", "gejb200m05_step1.toml", "test_rig_tehd.toml"]
NETWORK = "network_test_plant.toml"
CI_EXAMPLES, LONG_EXAMPLES = 12, 500
CI_NETWORK, LONG_NETWORK = 6, 200
CI_SIMULATE, LONG_SIMULATE = 4, 500
CI_ROTOR, LONG_ROTOR = 4, 500
CI_TRANSIENT, LONG_TRANSIENT = 3, 500
CI_THERMAL, LONG_THERMAL = 2, 500
CI_OPTIMISE, LONG_OPTIMISE = 3, 500
ROTOR = "test_rig_rotor.toml"
TRANSIENT = "gejb200m05_step1.toml"  # the mechanical transient: journal, pads and sumps
THERMAL = "test_rig_tehd.toml"       # the thermal transient (TEHD, cold start)
TRANSIENT_BUDGET_S = 3.0  # [transient] max_time_s of every transient mutant (unless mutated)
BUDGET_S = 5.0   # [solver] max_time_s of every mutant (unless the mutant is that key)
SLACK_S = 15.0   # what a solve may take past its budget: K, C and the output after it, on a busy machine
FACTORS = [0.0, -1.0, 1e-300, 1e-30, 1e-3, 1e3, 1e30, 1e300]
SPECIAL = [math.nan, math.inf, -math.inf, 10**400]
OPTION_FLOATS = [math.inf, math.nan, -math.inf, 0.0, -1.0, 1e300, 1e-300]  # a CLI option's value
# a value of the wrong type, a key nobody reads
WRONG_TYPES = ["text", True, [1.0, 2.0], {"x": 1.0}, [], 1]
KINDS = ("case", "network", "simulate", "optimise", "rotor", "transient", "thermal transient")
COUNTS = {k: collections.Counter() for k in KINDS}
DISTINCT = {k: set() for k in KINDS}  # the mutants (file and options) each kind ran
LAST = dict.fromkeys(KINDS)  # the last mutant of each kind run
OVERRUN = {k: (-math.inf, 0.0, "") for k in KINDS}  # the most a mutant ran past its budget [s]
LONG = os.environ.get("TPJB_FUZZ") == "long"


def _leaves(d, path=()):
    """Paths to every number of a case mapping (list entries included)."""
    if isinstance(d, dict):
        for k, v in d.items():
            yield from _leaves(v, path + (k,))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            yield from _leaves(v, path + (i,))
    elif isinstance(d, (int, float)) and not isinstance(d, bool):
        yield path


BASES = {name: read_toml(ROOT / "examples" / name, "case") for name in CASES}
for base in BASES.values():
    base.pop("transient", None)  # the static solve is fuzzed here
LEAVES = [(name, p) for name, base in BASES.items() for p in _leaves(base)]
NET_BASE = read_toml(ROOT / "examples" / NETWORK, "network")
for key in ("simulate", "optimise"):
    NET_BASE.pop(key, None)  # the steady solve is fuzzed here
NET_LEAVES = list(_leaves(NET_BASE))
# the simulation: its [simulate] table (horizon, step, tolerance, events) and [network] budget
SIM_BASE = read_toml(ROOT / "examples" / NETWORK, "network")
SIM_BASE.pop("optimise", None)
SIM_BASE["network"]["max_time_s"] = BUDGET_S
SIM_BASE["simulate"]["rtol"] = 1e-8  # the default, written so that it is mutated too
SIM_LEAVES = [p for p in _leaves(SIM_BASE) if p[0] in ("simulate", "network")]
# the optimisation: its [optimise] table (bounds, cases, objective, back-offs, tolerances,
# limits; the defaults written out), the bearings' least flows it must keep, [network] budget
OPT_BASE = read_toml(ROOT / "examples" / NETWORK, "network")
OPT_BASE.pop("simulate", None)
OPT_BASE["network"]["max_time_s"] = BUDGET_S
OPT_BASE["optimise"].update(
    diameter_bounds_m=[1e-3, 1e-2], min_sump_pressure_fraction=0.02, sump_backoff_fraction=0.0025,
    pad_temperature_backoff_K=1.0, film_backoff_fraction=0.02, inside_box=True,
    verify_flow_tolerance=0.02, verify_coefficient_tolerance=0.05,
    limits={"max_pad_temperature_C": 110.0, "min_film_thickness_m": 2e-5, "relax": []})
OPT_LEAVES = [p for p in _leaves(OPT_BASE) if p[0] in ("optimise", "network")
              or p[0] == "bearing" and p[2] in ("min_flow_l_min", "diameter_m")]
# the rotor on its full-model bearings: Campbell over 4 speeds (a short sweep, so that the
# budget of 5 s bounds what a mutant makes of it), a run-up of 2 ms under its own 5 s
ROTOR_BASE = read_toml(ROOT / "examples" / ROTOR, "rotor")
ROTOR_BASE.pop("morton", None)
ROTOR_BASE["analysis"].update(n_speeds=4, max_time_s=BUDGET_S, runup_time_s=0.002,
                              runup_max_time_s=BUDGET_S)
ROTOR_LEAVES = list(_leaves(ROTOR_BASE))
# `tpjb rotor` options: none (Campbell), or one of them with an absurd value
ROTOR_OPTIONS = [(), ("--unbalance",), ("--runup",), ("--campbell", "--unbalance")] + [
    (opt, repr(v)) for opt in ("--static", "--morton-steady", "--morton-transient",
                               "--runup-time") for v in OPTION_FLOATS + [8000.0]] + [
    ("--modes", str(n)) for n in (0, -1, 1, 2, 80, 81, 10**400)] + [
    ("--runup", "--runup-time", repr(v)) for v in OPTION_FLOATS + [1e-3]]
# the transients: a few milliseconds of the Step-1 bearing on its sumps from a cold start
# (mechanical) and a few hundredths of a second of the test rig's TEHD bearing heating up
# (thermal), each under [transient] max_time_s = 3 s; one value of [transient] (the defaults
# written out), [operating], [rotor_fraction] or [supply] made absurd, or --t-end
TRANSIENT_BASE = read_toml(ROOT / "examples" / TRANSIENT, "case")
TRANSIENT_BASE["transient"].update(t_end_s=0.005, rtol=1e-4, max_step_s=1e-3,
                                   max_time_s=TRANSIENT_BUDGET_S, max_steps=1_000_000)
THERMAL_BASE = read_toml(ROOT / "examples" / THERMAL, "case")
THERMAL_BASE["transient"] = dict(t_end_s=0.03, start="cold", journal="free", step_K=1.0,
                                 initial_step_s=0.01, max_step_s=1.0,
                                 max_time_s=TRANSIENT_BUDGET_S, max_steps=1_000_000)
TRANSIENT_LEAVES = {
    name: [p for p in _leaves(base) if p[0] in ("transient", "operating", "rotor_fraction",
                                                 "supply", "thermal")]
    for name, base in (("transient", TRANSIENT_BASE), ("thermal transient", THERMAL_BASE))}
TRANSIENT_OPTIONS = [()] * 4 + [("--t-end", repr(v)) for v in OPTION_FLOATS + [1e6, 2e-3]]
# (the first four: none, where a mutant has no option)


def _set(d, path, v):
    for k in path[:-1]:
        d = d[k]
    d[path[-1]] = v


def _get(d, path):
    for k in path:
        d = d[k]
    return d


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):  # an inline table
        return "{" + ", ".join(f"{_key(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    return str(v)


def _key(k) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else json.dumps(k)


def _tables(v) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)


def _toml(d, prefix="", header=None) -> str:
    """A mapping as TOML (tables of scalars, lists, sub-tables and arrays of tables)."""
    scalars = [f"{_key(k)} = {_toml_value(v)}" for k, v in d.items()
               if not isinstance(v, dict) and not _tables(v)]
    head = header or (f"[{prefix}]" if prefix and scalars else None)
    out = ([head] if head else []) + scalars
    for k, v in d.items():
        name = f"{prefix}.{_key(k)}" if prefix else _key(k)
        if isinstance(v, dict):
            out.append(_toml(v, name))
        elif _tables(v):
            out += [_toml(x, name, f"[[{name}]]") for x in v]
    return "\n".join(out)


def _mutate(draw, base, path):
    d = copy.deepcopy(base)
    old = _get(d, path)
    kind = draw(st.sampled_from(["factor", "special"]))
    new = old * draw(st.sampled_from(FACTORS)) if kind == "factor" else draw(
        st.sampled_from(SPECIAL))
    _set(d, path, new)
    return d, new


@st.composite
def mutants(draw):
    name, path = draw(st.sampled_from(LEAVES))
    d, new = _mutate(draw, BASES[name], path)
    if path != ("solver", "max_time_s"):
        d.setdefault("solver", {})["max_time_s"] = BUDGET_S
    return name, path, new, d


@st.composite
def network_mutants(draw):
    path = draw(st.sampled_from(NET_LEAVES))
    d, new = _mutate(draw, NET_BASE, path)
    if path != ("network", "max_time_s"):
        d.setdefault("network", {})["max_time_s"] = BUDGET_S
    return NETWORK, path, new, d


def _keys(d, path=()):
    """Paths to every key of a mapping (list entries and sub-tables included)."""
    items = d.items() if isinstance(d, dict) else enumerate(d) if isinstance(d, list) else ()
    for k, v in items:
        yield path + (k,)
        yield from _keys(v, path + (k,))


def _remove(d, path):
    parent = _get(d, path[:-1])
    del parent[path[-1]]


def _one_op(draw, d, numbers, scope):
    """One operator on the mutant ``d`` (in place), in the tables named in ``scope``: a
    number made absurd, a value of the wrong type, a key removed or an unknown key added.
    Returns (where, what)."""
    keys = [p for p in _keys(d) if p[0] in scope]
    numbers = [p for p in numbers if p in set(_leaves(d))]  # those an earlier op left
    tables = [()] + [p for p in keys if isinstance(_get(d, p), dict)]
    op = draw(st.sampled_from(["number", "number", "wrong type", "removed", "unknown key"]))
    if op == "number" and numbers:
        path = draw(st.sampled_from(numbers))
        old = _get(d, path)
        new = old * draw(st.sampled_from(FACTORS)) if draw(st.booleans()) else draw(
            st.sampled_from(SPECIAL))
        _set(d, path, new)
        return path, new
    if op == "wrong type" and keys:
        path = draw(st.sampled_from(keys))
        new = copy.deepcopy(draw(st.sampled_from(  # a copy: a later op may change it in place
            [v for v in WRONG_TYPES if type(v) is not type(_get(d, path))])))
        _set(d, path, new)
        return path, new
    if op == "removed" and keys:
        path = draw(st.sampled_from(keys))
        _remove(d, path)
        return path, "removed"
    path = draw(st.sampled_from(tables))
    key = draw(st.sampled_from(["unknown_key", "max_time", "T_END_S", "case "]))
    _get(d, path)[key] = copy.deepcopy(draw(st.sampled_from([1.0, "text", [1.0]])))
    return path + (key,), "added"


def _mutate_more(draw, base, numbers, scope):
    """One operator (_one_op) on ``base``, or two at once. Returns (where, what, the
    mutant)."""
    d = copy.deepcopy(base)
    path, new = _one_op(draw, d, numbers, scope)
    if draw(st.integers(0, 2)) > 0:
        p2, v2 = _one_op(draw, d, numbers, scope)
        path, new = path + ("&",) + p2, (new, v2)
    return path, new, d


SIM_PARAMETERS = ["pcv.setpoint_Pa", "tank.temperature_C", "bearing_NDE.diameter_m",
                  "pump_A.speed_rpm", "filter.clogging", "no_such.parameter", "pcv"]


@st.composite
def simulate_mutants(draw):
    """One value of [simulate] or [network] mutated (_mutate_more), or the events: their
    order reversed, one's time, pump or action replaced, or a `set` event added."""
    if draw(st.integers(0, 3)) > 0:
        return ("simulate",) + _mutate_more(draw, SIM_BASE, SIM_LEAVES, ("simulate", "network"))
    d = copy.deepcopy(SIM_BASE)
    ev = d["simulate"]["event"]
    op = draw(st.sampled_from(["reversed", "time", "pump", "action", "set"]))
    k = draw(st.integers(0, len(ev) - 1))
    if op == "reversed":
        ev.reverse()
        return "simulate", ("simulate", "event"), "reversed", d
    if op == "time":
        new = draw(st.sampled_from([0.0, 1e-300, 4.0, 12.0, 12.0 + 1e-9, 9.99e6] + SPECIAL))
        ev[k]["t_s"] = new
    elif op == "pump":
        new = draw(st.sampled_from(["pump_A", "pump_B", "relief", "tank", "no_such_pump", ""]))
        ev[k]["pump"] = new
    elif op == "action":
        new = draw(st.sampled_from(["trip", "start", "set", "stop"]))
        ev[k]["action"] = new
    else:
        new = {"t_s": draw(st.sampled_from([0.0, 2.0, 12.0])), "action": "set",
               "parameter": draw(st.sampled_from(SIM_PARAMETERS)),
               "value": draw(st.sampled_from([0.0, -1.0, 1e-300, 0.5, 5e5, 1e300] + SPECIAL))}
        ev.append(new)
        k = len(ev) - 1
    return "simulate", ("simulate", "event", k, op), new, d


@st.composite
def optimise_mutants(draw):
    """One value of [optimise], [network] or a bearing's least flow or hole mutated
    (_mutate_more), or the optimisation's names: a variable, case or objective replaced."""
    if draw(st.integers(0, 4)) > 0:
        return ("optimise",) + _mutate_more(draw, OPT_BASE, OPT_LEAVES, ("optimise", "network"))
    d = copy.deepcopy(OPT_BASE)
    o = d["optimise"]
    op = draw(st.sampled_from(["variable", "case", "objective", "bounds"]))
    if op == "variable":
        new = draw(st.sampled_from(["relief.set_pressure_Pa", "tank.temperature_C", "no_such.x",
                                    "riser.length_m", "bearing_NDE.n_holes", "pump_A.a0_m",
                                    "bearing_DE.diameter_m", "pcv"]))
        o["variables"][new] = draw(st.sampled_from([[0.0, 1.0], [1e-3, 1e-2], [1e5, 9e5],
                                                    [-1e300, 1e300], [2.0, 1.0]]))
    elif op == "case":
        new = draw(st.sampled_from([[], ["design", "design"], ["no_such_case"], ["standby_pump"],
                                    ["design", "high_temperature", "standby_pump"]]))
        o["cases"] = new
    elif op == "objective":
        new = draw(st.sampled_from(["pump_power", "pump_flow ", "cost", ""]))
        o["objective"] = new
    else:  # one variable's bounds equal, swapped or outside the plant's range
        name = draw(st.sampled_from(sorted(o["variables"])))
        lo, hi = o["variables"][name]
        new = draw(st.sampled_from([[hi, lo], [lo, lo], [-hi, hi], [lo * 1e-300, hi],
                                    [lo, hi * 1e300], [hi, 2 * hi]]))
        o["variables"][name] = new
        op = name
    return "optimise", ("optimise", op), new, d


@st.composite
def rotor_mutants(draw):
    """One value of the rotor file made absurd (the speed lists included), a `tpjb rotor`
    option with an absurd value, or both."""
    what = draw(st.sampled_from(["file", "option", "both"]))
    d, path, new = copy.deepcopy(ROTOR_BASE), (), None
    if what != "option":
        path = draw(st.sampled_from(ROTOR_LEAVES))
        d, new = _mutate(draw, ROTOR_BASE, path)
    opts = draw(st.sampled_from(ROTOR_OPTIONS[1:] if what != "file" else [()]))
    for b in d["bearing"]:  # the bearings' case beside the mutant
        b["case"] = str(ROOT / "examples" / b["case"])
    return "rotor", path + opts, new, d, opts


@st.composite
def transient_mutants(draw, kind):
    """`tpjb transient` of the mechanical (``kind`` "transient") or thermal transient with
    one value of its case made absurd, two at once, --t-end absurd, or both."""
    base = TRANSIENT_BASE if kind == "transient" else THERMAL_BASE
    what = draw(st.sampled_from(["file", "two values", "both", "option"]))
    d, path, new = copy.deepcopy(base), (), None
    if what != "option":
        path = draw(st.sampled_from(TRANSIENT_LEAVES[kind]))
        d, new = _mutate(draw, base, path)
    if what == "two values":
        p2 = draw(st.sampled_from([p for p in TRANSIENT_LEAVES[kind] if p != path]))
        d, v2 = _mutate(draw, d, p2)
        path, new = path + ("&",) + p2, (new, v2)
    opts = draw(st.sampled_from(TRANSIENT_OPTIONS[4:] if what in ("both", "option") else [()]))
    return kind, path + opts, new, d, opts


def _profile(ci, long):
    return settings(max_examples=long if LONG else ci, deadline=None, derandomize=True,
                    database=None, suppress_health_check=[HealthCheck.too_slow,
                                                          HealthCheck.filter_too_much,
                                                          HealthCheck.function_scoped_fixture])


def _at(d, *path, default=None):
    """The value at ``path`` of a mutant (a budget [s], a horizon): ``default`` where the
    mutant removed it, None where a table on the way is not one."""
    for k in path:
        if not isinstance(d, dict):
            return None
        if k not in d:
            return default
        d = d[k]
    return d


def _run(tmp_path_factory, m, argv, budget_of, flags=("--json",)):
    """Run one mutant (name, path, new value, mapping and, optionally, its CLI options)
    through the CLI: (exit code, stdout, where); asserts every property but the answer's
    own check."""
    name, path, new, d = m[:4]
    opts = tuple(m[4]) if len(m) > 4 else ()
    where = f"{name} {'.'.join(map(str, path))} = {new!r}"[:200]
    kind = "network" if name == NETWORK else name if name in COUNTS else "case"
    counts = COUNTS[kind]
    cfg = tmp_path_factory.mktemp("fuzz") / "mutant.toml"
    text = _toml(d)
    key = (text, tuple(argv), opts)
    if key in DISTINCT[kind]:
        reject()  # drawn before (by other choices): every mutant counted is a distinct one
    cfg.write_text(text)
    flags = tuple(flags) + opts
    capture = pytest.MonkeyPatch()
    import io
    import sys

    err, out = io.StringIO(), io.StringIO()
    capture.setattr(sys, "stderr", err)
    capture.setattr(sys, "stdout", out)
    t0 = time.perf_counter()
    try:
        rc = main(argv + [str(cfg), *flags])
    except BaseException as e:  # a traceback: the defect this test exists to find
        counts["traceback"] += 1
        raise AssertionError(f"{where}: {type(e).__name__}: {e}") from None
    finally:
        capture.undo()
    wall = time.perf_counter() - t0
    counts[{0: "answer", 2: "bad input", 3: "no solution"}.get(rc, f"exit {rc}")] += 1
    assert rc in (0, 2, 3), where
    budget = budget_of(d)
    budget = budget if isinstance(budget, (int, float)) and not isinstance(budget, bool) and \
        0 < budget < 1e6 else 120.0
    OVERRUN[kind] = max(OVERRUN[kind], (wall - budget, budget, where))
    if wall > budget + SLACK_S:
        counts["past its budget"] += 1
    assert wall <= budget + SLACK_S, f"{where}: {wall:.1f} s"
    lines = [ln for ln in err.getvalue().strip().splitlines() if not ln.startswith("wrote ")]
    if rc in (2, 3):
        assert len(lines) == 1 and lines[0].startswith(("tpjb: error: ", "tpjb: no solution: ")), \
            (where, lines)
    DISTINCT[kind].add(key)  # a failing mutant is not: hypothesis replays it
    LAST[kind] = key
    return rc, out.getvalue(), where


def _failed_check(kind, where, problems):
    if problems:
        COUNTS[kind]["answer failing its own check"] += 1
        DISTINCT[kind].discard(LAST[kind])
    assert not problems, f"{where}: {'; '.join(problems)}"


def _case_problems(d, a) -> list:
    """What an exit-0 static answer ``a`` (its JSON) gets wrong against its own case ``d``."""
    out = []
    b = d["bearing"]
    load = [float(v) for v in d["operating"]["load_N"]]
    W = math.hypot(*load)
    R, L = float(b["journal_radius_m"]), float(b["length_m"])
    # round-off floor: 1e-9 of the film's force scale mu omega (R / c)^2 R L (at no load the
    # balance is only as close as the pads' own forces allow)
    floor = 1e-9 * a["viscosity_Pa_s"] * a["speed_rpm"] * math.pi / 30 * (
        R / float(b["bearing_clearance_m"])) ** 2 * R * L
    if not math.hypot(a["load_N"][0] - load[0], a["load_N"][1] - load[1]) <= max(1e-2 * W, floor):
        out.append(f"film load {a['load_N']} N against {load} N applied")
    for k, pad in enumerate(a["pads"]):  # the journal radius: shorter than any pivot radius
        if not abs(pad["tilt_moment_Nm"]) <= max(1e-3 * W, floor) * R:
            out.append(f"pad {k + 1} tilt moment {pad['tilt_moment_Nm']:.3g} N m")
    if a.get("supply_flow_m3_s") is not None and a["cavitation"] == "jfo":
        q_in, q_out = a["supply_flow_m3_s"], a["leakage_flow_m3_s"] + a["flow_side_m3_s"]
        if not abs(q_in - q_out) <= 1e-3 * abs(q_in):
            out.append(f"oil supplied {q_in:.4g} m3/s, leaving {q_out:.4g} m3/s")
    h = a.get("heat_balance_W")
    if h is not None:
        rest = h["convected_by_oil"] + h["into_pads"] + h["into_journal"]
        if not abs(h["dissipation"] - rest) <= 1e-3 * abs(h["dissipation"]):
            out.append(f"{h['dissipation']:.4g} W dissipated, {rest:.4g} W carried away")
    return out


def _network_problems(d, answers) -> list:
    """Mass balance [kg/s] at every node of no fixed pressure, from the printed branch flows
    (a TCV's cooler and bypass paths summed) and the accumulators' flows."""
    out = []
    fixed = {n["name"] for n in d["node"] if "pressure_Pa" in n}
    branches = d.get("branch", []) + d.get("bearing", [])
    for a in answers:
        v = a["values"]
        net = {n["name"]: 0.0 for n in d["node"] if n["name"] not in fixed}
        scale = {n: 0.0 for n in net}
        for b in branches:
            m = v.get(f"{b['name']}.mass_flow_kg_s")
            if m is None:
                m = sum(x for k, x in v.items() if k.startswith(f"{b['name']}.")
                        and k.endswith(".mass_flow_kg_s"))
            for node, sign in ((b["from"], -1.0), (b["to"], 1.0)):
                if node in net:
                    net[node] += sign * m
                    scale[node] += abs(m)
        for acc in d.get("accumulator", []):
            q = v[f"{acc['name']}.flow_m3_s"]
            net[acc["node"]] -= q * 850.0   # the oil's density to 2 %: a flow of ~0 at steady state
            scale[acc["node"]] += abs(q) * 850.0
        for node, r in net.items():
            if not abs(r) <= 1e-6 * max(scale[node], 1e-6):
                out.append(f"case {a['case']!r}: mass balance at node {node!r} off by {r:.3g} kg/s")
    return out


@_profile(CI_EXAMPLES, LONG_EXAMPLES)
@given(mutants())
def test_a_mutated_case_is_bad_input_no_solution_or_a_balanced_answer(tmp_path_factory, m):
    rc, out, where = _run(tmp_path_factory, m, ["solve"],
                          lambda d: d.get("solver", {}).get("max_time_s", BUDGET_S))
    if rc == 0:
        _failed_check("case", where, _case_problems(m[3], json.loads(out)))


@_profile(CI_NETWORK, LONG_NETWORK)
@given(network_mutants())
def test_a_mutated_network_is_bad_input_no_solution_or_a_balanced_answer(tmp_path_factory, m):
    rc, out, where = _run(tmp_path_factory, m, ["network", "solve"],
                          lambda d: d.get("network", {}).get("max_time_s", BUDGET_S))
    if rc == 0:
        _failed_check("network", where, _network_problems(m[3], json.loads(out)))


def _series_problems(t, values, t_end) -> list:
    """A whole series: times increasing from 0 to ``t_end``, every value finite."""
    out = [] if t and t[0] == 0.0 and all(b > a for a, b in zip(t, t[1:])) and \
        math.isclose(t[-1], t_end, rel_tol=1e-9) else [f"times {t[:1]} .. {t[-1:]} of {t_end}"]
    return out + ([] if all(map(math.isfinite, values)) else ["a value not finite"])


def _numbers(v):
    """Every number of a JSON answer (None: a value the answer says it has not)."""
    if isinstance(v, dict):
        for x in v.values():
            yield from _numbers(x)
    elif isinstance(v, list):
        for x in v:
            yield from _numbers(x)
    elif isinstance(v, (int, float)) and not isinstance(v, bool):
        yield v


@_profile(CI_SIMULATE, LONG_SIMULATE)
@given(simulate_mutants())
def test_a_mutated_simulation_is_bad_input_no_solution_or_a_whole_series(tmp_path_factory, m):
    """`tpjb network simulate` of the plant with [simulate] or [network] mutated (a number
    made absurd, one or two at once, a value of the wrong type, a key removed or unknown, the
    events reordered, retimed, retargeted or a `set` event added): within its budget, and an
    answer is the whole series: increasing times from 0 to t_end_s, finite values."""
    import csv

    out = tmp_path_factory.mktemp("sim") / "series.csv"
    rc, _, where = _run(tmp_path_factory, m, ["network", "simulate"],
                        lambda d: _at(d, "network", "max_time_s", default=120.0),
                        ("--csv", str(out)))
    if rc == 0:
        rows = list(csv.reader(out.open()))
        t = [float(r[0]) for r in rows[1:]]
        vals = [float(x) for r in rows[1:] for x in r[1:]]
        _failed_check("simulate", where,
                      _series_problems(t, vals, _at(m[3], "simulate", "t_end_s", default=10.0)))


def _optimise_problems(tmp_path_factory, d, a) -> list:
    """What an exit-0 optimum ``a`` (its JSON) gets wrong against its own plant ``d``: every
    variable inside the bounds the plant gives it, every constraint held (to 1e-6 of its
    limit, the optimiser's tolerance), the least flows the plant's bearings state among them;
    and the plant re-solved by `tpjb network solve` with the optimum in place balances mass
    at every node and keeps every bearing's least flow in the optimised cases."""
    out = []
    o = d.get("optimise", {})
    # the variables: every bearing's hole within diameter_bounds_m where that is given or
    # no [optimise.variables] is (default [5e-4, 5e-2] m), then [optimise.variables]
    bounds = {}
    if "variables" not in o or "diameter_bounds_m" in o:
        bounds = {f"{b['name']}.diameter_m": o.get("diameter_bounds_m", [5e-4, 5e-2])
                  for b in d["bearing"]}
    bounds.update(o.get("variables", {}))
    if set(a["variables"]) != set(bounds):
        out.append(f"variables {sorted(a['variables'])}, the plant's {sorted(bounds)}")
    for name, v in a["variables"].items():
        lo, hi = bounds.get(name, (math.nan, math.nan))
        if not (lo <= v["optimum"] <= hi and [v["low"], v["high"]] == [lo, hi]):
            out.append(f"{name} = {v['optimum']!r} outside [{lo}, {hi}] (printed "
                       f"[{v['low']}, {v['high']}])")
    for c in a["constraints"]:
        tol = 1e-6 * max(1.0, abs(c["limit"]))
        held = c["value"] >= c["limit"] - tol if ">=" in c["name"] else \
            c["value"] <= c["limit"] + tol
        if not (held and math.isfinite(c["value"])):
            out.append(f"constraint {c['name']}: {c['value']!r}")
    least = {b["name"]: b.get("min_flow_l_min", 0.0) for b in d["bearing"]}
    for name, q in least.items():
        stated = [c for c in a["constraints"] if c["name"].startswith(f"{name}.flow_l_min >=")]
        if q > 0 and not (stated and all(c["limit"] == q for c in stated)):
            out.append(f"{name}: least flow {q} l/min not among the constraints as stated")
    if out:
        return out
    plant = copy.deepcopy(d)
    plant.pop("optimise", None)
    parts = {x["name"]: x for table in ("node", "branch", "bearing", "accumulator")
             for x in plant.get(table, [])}
    for name, v in a["variables"].items():  # "part.key" or "part.table.key"
        *tables, key = name.split(".")
        _at(parts, *tables)[key] = v["optimum"]
    cfg = tmp_path_factory.mktemp("optimum") / "optimum.toml"
    cfg.write_text(_toml(plant))
    res, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(res), contextlib.redirect_stderr(err):
        rc = main(["network", "solve", str(cfg), "--json"])
    if rc != 0:
        return [f"the optimum re-solved: exit {rc}: {err.getvalue().strip()[-300:]}"]
    answers = [x for x in json.loads(res.getvalue()) if x["case"] in a["cases"]]
    out += _network_problems(plant, answers)
    for x in answers:
        for name, q in least.items():
            if not x["values"][f"{name}.flow_l_min"] >= q * (1 - 1e-6):
                out.append(f"case {x['case']!r}: {name} {x['values'][f'{name}.flow_l_min']!r}"
                           f" l/min, under its {q}")
    return out


@_profile(CI_OPTIMISE, LONG_OPTIMISE)
@given(optimise_mutants())
def test_a_mutated_optimisation_is_bad_input_no_solution_or_a_feasible_optimum(
        tmp_path_factory, m):
    """`tpjb network optimise` of the plant with [optimise], [network] or a bearing's least
    flow or hole mutated (as the simulation, plus a variable, case, objective or bounds
    replaced): within its budget, and an answer is feasible (_optimise_problems)."""
    rc, out, where = _run(tmp_path_factory, m, ["network", "optimise"],
                          lambda d: _at(d, "network", "max_time_s", default=120.0))
    if rc == 0:
        _failed_check("optimise", where, _optimise_problems(tmp_path_factory, m[3],
                                                            json.loads(out)))


def _rotor_problems(d, opts, a) -> list:
    """What an exit-0 `tpjb rotor` answer gets wrong: every number finite; a Campbell diagram
    has a positive frequency (or none: an overdamped mode) for every mode at every speed; an
    unbalance response non-negative semi-axes; a run-up the whole series from 0 to its
    duration."""
    out = [] if all(map(math.isfinite, _numbers(a))) else ["a number not finite"]
    if "campbell" in a:
        cb = a["campbell"]
        f = [v for row in cb["frequency_rad_s"] for v in row]
        if not all(v is None or v > 0 for v in f):
            out.append("a damped frequency not positive")
    if "unbalance" in a:
        axes = [v for n in a["unbalance"]["nodes"] for v in n["major_semi_axis_m"]]
        if not (axes and all(v >= 0 for v in axes)):
            out.append("an unbalance semi-axis negative (or none)")
    if "runup" in a:
        r = a["runup"]
        t_end = float(opts[opts.index("--runup-time") + 1]) if "--runup-time" in opts else \
            d["analysis"].get("runup_time_s", 10.0)
        out += _series_problems(r["t_s"], list(_numbers(r["nodes"])), t_end)
    return out


@_profile(CI_ROTOR, LONG_ROTOR)
@given(rotor_mutants())
def test_a_mutated_rotor_is_bad_input_no_solution_or_a_campbell_diagram(tmp_path_factory, m):
    """`tpjb rotor` of the test rig on its full-model bearings with one value of the rotor
    file made absurd (its speed lists included), an option made absurd (--modes, --static,
    --runup-time, the Morton speeds; --unbalance, --runup), or both: within [analysis]
    max_time_s (plus runup_max_time_s with --runup), and an answer passes _rotor_problems."""
    opts = m[4]

    def budget(d):
        b = [_at(d, "analysis", "max_time_s", default=3600.0)]
        b += [_at(d, "analysis", "runup_max_time_s", default=3600.0)] if "--runup" in opts \
            else []
        return sum(b) if all(isinstance(x, (int, float)) and 0 < x < 1e6 for x in b) else None

    rc, out, where = _run(tmp_path_factory, m, ["rotor"], budget)
    if rc == 0:
        _failed_check("rotor", where, _rotor_problems(m[3], opts, json.loads(out)))


def _transient_problems(kind, d, opts, a) -> list:
    """What an exit-0 transient (its JSON) gets wrong against its case ``d``: the whole
    series (times from 0 to the horizon, finite values), a positive film everywhere. The
    mechanical one: the journal never passes a pad's pivot (the film there, Cb - e.n, stays
    positive; the pivots are rigid). The thermal one: at every instant the heat dissipated
    in the films is carried away by the oil, into the pads and into the journal (within
    1e-3), and no solid is colder than the supply oil it starts at (every heat source is
    the film's dissipation)."""
    s = a["series"]
    t_end = float(opts[1]) if opts else d["transient"].get("t_end_s", 1.0)
    out = _series_problems(s["t_s"], [v for col in s.values() for v in col], t_end)
    if out:
        return out
    if not all(h > 0 for h in s["min_film_m"]):
        out.append(f"least film {min(s['min_film_m'])!r} m")
    if kind == "transient":
        b = d["bearing"]
        cb = float(b["bearing_clearance_m"])
        n = [(math.cos(math.radians(p)), math.sin(math.radians(p))) for p in b["pivot_angles_deg"]]
        worst = max(x * c + y * s_ for x, y in zip(s["x_m"], s["y_m"]) for c, s_ in n)
        if not worst < cb:
            out.append(f"the journal {worst!r} m towards a pivot, past the clearance {cb}")
        return out
    ts = float(d["operating"]["supply_temperature_C"])
    for k, diss in enumerate(s["dissipation_W"]):
        rest = s["convected_W"][k] + s["into_pads_W"][k] + s["into_journal_W"][k]
        if not abs(diss - rest) <= 1e-3 * abs(diss):
            out.append(f"t = {s['t_s'][k]:.4g} s: {diss:.6g} W dissipated, {rest:.6g} W away")
            break
    for col in ("max_pad_temperature_C", "journal_temperature_C", "max_film_temperature_C"):
        if not min(s[col]) >= ts - 1e-6:
            out.append(f"{col} {min(s[col])!r} under the supply's {ts}")
    return out


def _transient_test(tmp_path_factory, m):
    rc, out, where = _run(tmp_path_factory, m, ["transient"],
                          lambda d: _at(d, "transient", "max_time_s", default=3600.0))
    if rc == 0:
        _failed_check(m[0], where, _transient_problems(m[0], m[3], m[4], json.loads(out)))


@_profile(CI_TRANSIENT, LONG_TRANSIENT)
@given(transient_mutants("transient"))
def test_a_mutated_mechanical_transient_is_bad_input_no_solution_or_a_whole_series(
        tmp_path_factory, m):
    """`tpjb transient` of the Step-1 bearing on its sumps (cold start, free journal) with one
    value of [transient], [operating], [rotor_fraction] or [supply] made absurd, --t-end
    absurd, or both: within [transient] max_time_s, and an answer passes
    _transient_problems."""
    _transient_test(tmp_path_factory, m)


@_profile(CI_THERMAL, LONG_THERMAL)
@given(transient_mutants("thermal transient"))
def test_a_mutated_thermal_transient_is_bad_input_no_solution_or_a_whole_series(
        tmp_path_factory, m):
    """`tpjb transient` of the test rig's TEHD bearing from a cold start (the thermal
    transient) with one value of [transient], [operating] or [thermal] made absurd, --t-end
    absurd, or both: as the mechanical one, its answer's heat balanced."""
    _transient_test(tmp_path_factory, m)


def test_zz_print_the_counts(capsys):
    """Last in the file: the counts of the mutants drawn above (shown with -s)."""
    with capsys.disabled():
        for kind, counts in COUNTS.items():
            print(f"\nfuzzed {kind} mutants: {sum(counts.values())} "
                  + ", ".join(f"{k} {v}" for k, v in sorted(counts.items()))
                  + f" ({len(DISTINCT[kind])} distinct; the most past its budget "
                  f"{OVERRUN[kind][0]:+.2f} s of {OVERRUN[kind][1]:g} s, {OVERRUN[kind][2]})",
                  end="")
        print()
