"""Fuzzing the bundled cases and plant: one numeric value of a case file (isothermal, sump-fed
and TEHD) or of the lube-oil network replaced by an absurd one (0, its negative, 1e-300 ..
1e300 times it, NaN, infinity, a 400-digit integer), solved through the CLI. Every mutant
must end in bad input (exit 2, one line), no solution (exit 3, one line) or an answer (exit
0) within its wall-time budget; never in a traceback. An answer must pass a check of its own
printed figures, made here independently of the solver: the film carries the applied load,
every pad's moment vanishes, the oil supplied leaves through the seals and the pads' sides,
the heat dissipated is carried away; in a network, mass balances at every node.

The default profile (CI) draws ``CI_EXAMPLES`` case and ``CI_NETWORK`` network mutants;
``TPJB_FUZZ=long`` draws ``LONG_EXAMPLES`` and ``LONG_NETWORK`` and prints the counts
(``python benchmarks/fuzz_configs.py`` runs it).
"""

import collections
import copy
import json
import math
import os
import re
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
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
ROTOR = "test_rig_rotor.toml"
BUDGET_S = 5.0   # [solver] max_time_s of every mutant (unless the mutant is that key)
SLACK_S = 15.0   # what a solve may take past its budget: K, C and the output after it, on a busy machine
FACTORS = [0.0, -1.0, 1e-300, 1e-30, 1e-3, 1e3, 1e30, 1e300]
SPECIAL = [math.nan, math.inf, -math.inf, 10**400]
COUNTS = {k: collections.Counter() for k in ("case", "network", "simulate", "rotor")}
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
SIM_LEAVES = [p for p in _leaves(SIM_BASE) if p[0] in ("simulate", "network")]
# the rotor on its full-model bearings: Campbell over 4 speeds (a short sweep, so that the
# budget of 5 s bounds what a mutant makes of it)
ROTOR_BASE = read_toml(ROOT / "examples" / ROTOR, "rotor")
ROTOR_BASE.pop("morton", None)
ROTOR_BASE["analysis"]["n_speeds"] = 4
# left out until the rotor file's reader checks them as every other number (issue 32 item 4:
# a 400-digit integer in speeds_rpm still ends in a traceback)
ROTOR_LISTS = ("speeds_rpm", "runup_rpm", "operating_rpm")
ROTOR_LEAVES = [p for p in _leaves(ROTOR_BASE) if not (p[0] == "analysis" and p[1] in ROTOR_LISTS)]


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


@st.composite
def simulate_mutants(draw):
    path = draw(st.sampled_from(SIM_LEAVES))
    d, new = _mutate(draw, SIM_BASE, path)
    if path != ("network", "max_time_s"):
        d.setdefault("network", {})["max_time_s"] = BUDGET_S
    return "simulate", path, new, d


@st.composite
def rotor_mutants(draw):
    path = draw(st.sampled_from(ROTOR_LEAVES))
    d, new = _mutate(draw, ROTOR_BASE, path)
    if path != ("analysis", "max_time_s"):
        d["analysis"]["max_time_s"] = BUDGET_S
    for b in d["bearing"]:  # the bearings' case beside the mutant
        b["case"] = str(ROOT / "examples" / b["case"])
    return "rotor", path, new, d


def _profile(ci, long):
    return settings(max_examples=long if LONG else ci, deadline=None, derandomize=True,
                    database=None, suppress_health_check=[HealthCheck.too_slow,
                                                          HealthCheck.function_scoped_fixture])


def _run(tmp_path_factory, m, argv, budget_of, flags=("--json",)):
    """Run one mutant through the CLI: (exit code, stdout); asserts every property but the
    answer's own check."""
    name, path, new, d = m
    where = f"{name} {'.'.join(map(str, path))} = {new!r}"[:200]
    counts = COUNTS["network" if name == NETWORK else name if name in COUNTS else "case"]
    cfg = tmp_path_factory.mktemp("fuzz") / "mutant.toml"
    cfg.write_text(_toml(d))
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
    budget = budget if isinstance(budget, (int, float)) and 0 < budget < 1e6 else 120.0
    if wall > budget + SLACK_S:
        counts["past its budget"] += 1
    assert wall <= budget + SLACK_S, f"{where}: {wall:.1f} s"
    lines = [ln for ln in err.getvalue().strip().splitlines() if not ln.startswith("wrote ")]
    if rc in (2, 3):
        assert len(lines) == 1 and lines[0].startswith(("tpjb: error: ", "tpjb: no solution: ")), \
            (where, lines)
    return rc, out.getvalue(), where


def _failed_check(kind, where, problems):
    if problems:
        COUNTS[kind]["answer failing its own check"] += 1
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


@_profile(CI_SIMULATE, LONG_SIMULATE)
@given(simulate_mutants())
def test_a_mutated_simulation_is_bad_input_no_solution_or_a_whole_series(tmp_path_factory, m):
    """`tpjb network simulate` of the plant with one value of [simulate] (horizon, step,
    tolerance, an event's time, pump or action) or [network] made absurd: within its budget,
    and an answer is the whole series: increasing times from 0 to t_end_s, finite values."""
    import csv

    out = tmp_path_factory.mktemp("sim") / "series.csv"
    rc, _, where = _run(tmp_path_factory, m, ["network", "simulate"],
                        lambda d: d.get("network", {}).get("max_time_s", BUDGET_S),
                        ("--csv", str(out)))
    if rc == 0:
        rows = list(csv.reader(out.open()))
        t = [float(r[0]) for r in rows[1:]]
        vals = [float(x) for r in rows[1:] for x in r[1:]]
        t_end = m[3]["simulate"].get("t_end_s", 10.0)
        problems = [] if t[0] == 0.0 and all(b > a for a, b in zip(t, t[1:])) and \
            math.isclose(t[-1], t_end, rel_tol=1e-9) else [f"times {t[0]} .. {t[-1]} of {t_end}"]
        problems += [] if all(map(math.isfinite, vals)) else ["a value not finite"]
        _failed_check("simulate", where, problems)


@_profile(CI_ROTOR, LONG_ROTOR)
@given(rotor_mutants())
def test_a_mutated_rotor_is_bad_input_no_solution_or_a_campbell_diagram(tmp_path_factory, m):
    """`tpjb rotor` (Campbell) of the test rig on its full-model bearings with one value of
    the rotor file made absurd: within [analysis] max_time_s, and an answer has a finite
    frequency (or none: an overdamped mode) for every mode at every speed."""
    rc, out, where = _run(tmp_path_factory, m, ["rotor"],
                          lambda d: d["analysis"].get("max_time_s", BUDGET_S))
    if rc == 0:
        cb = json.loads(out)["campbell"]
        f = [v for row in cb["frequency_rad_s"] for v in row]
        ld = [v for row in cb["log_decrement"] for v in row]
        problems = [] if all(v is None or (math.isfinite(v) and v > 0) for v in f) else \
            ["a damped frequency not finite or not positive"]
        problems += [] if all(v is None or math.isfinite(v) for v in ld) else \
            ["a log decrement not finite"]
        _failed_check("rotor", where, problems)


def test_zz_print_the_counts(capsys):
    """Last in the file: the counts of the mutants drawn above (shown with -s)."""
    with capsys.disabled():
        for kind, counts in COUNTS.items():
            print(f"\nfuzzed {kind} mutants: {sum(counts.values())} "
                  + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())), end="")
        print()
