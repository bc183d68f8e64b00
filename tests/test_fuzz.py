"""Fuzzing the bundled cases: one numeric value of a case file replaced by an absurd one (0,
its negative, 1e-300 .. 1e300 times it, NaN, infinity, a 400-digit integer), solved through
the CLI. Every mutant must end in bad input (exit 2, one line), no solution (exit 3, one
line) or an answer (exit 0, which ``solve`` gives only when the answer balances its own
load), within its wall-time budget; never in a traceback.

The default profile (CI) draws ``CI_EXAMPLES`` mutants; ``TPJB_FUZZ=long`` draws
``LONG_EXAMPLES`` and prints the counts (``python benchmarks/fuzz_configs.py`` runs it).
"""

import collections
import copy
import json
import math
import os
import time
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tpjb.cli import main
from tpjb.fullmodel.errors import read_toml

ROOT = Path(__file__).resolve().parents[1]
CASES = ["test_rig_5pad_lop.toml", "gejb200m05_step1.toml"]
CI_EXAMPLES, LONG_EXAMPLES = 12, 500
BUDGET_S = 5.0   # [solver] max_time_s of every mutant (unless the mutant is that key)
SLACK_S = 15.0   # what a solve may take past its budget: K, C and the output after it, on a busy machine
FACTORS = [0.0, -1.0, 1e-300, 1e-30, 1e-3, 1e3, 1e30, 1e300]
SPECIAL = [math.nan, math.inf, -math.inf, 10**400]
COUNTS = collections.Counter()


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


def _toml(d, prefix="") -> str:
    """A case mapping as TOML (tables of scalars, lists and sub-tables)."""
    scalars = [f"{k} = {_toml_value(v)}" for k, v in d.items() if not isinstance(v, dict)]
    out = ([f"[{prefix}]"] if prefix and scalars else []) + scalars
    for k, v in d.items():
        if isinstance(v, dict):
            out.append(_toml(v, f"{prefix}.{k}" if prefix else k))
    return "\n".join(out)


@st.composite
def mutants(draw):
    name, path = draw(st.sampled_from(LEAVES))
    d = copy.deepcopy(BASES[name])
    old = _get(d, path)
    kind = draw(st.sampled_from(["factor", "special"]))
    new = old * draw(st.sampled_from(FACTORS)) if kind == "factor" else draw(
        st.sampled_from(SPECIAL))
    _set(d, path, new)
    if path != ("solver", "max_time_s"):
        d.setdefault("solver", {})["max_time_s"] = BUDGET_S
    return name, path, new, d


PROFILE = settings(max_examples=LONG_EXAMPLES if os.environ.get("TPJB_FUZZ") == "long"
                   else CI_EXAMPLES, deadline=None, derandomize=True, database=None,
                   suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])


@PROFILE
@given(mutants())
def test_a_mutated_case_is_bad_input_no_solution_or_a_balanced_answer(tmp_path_factory, m):
    name, path, new, d = m
    where = f"{name} {'.'.join(map(str, path))} = {new!r}"[:200]
    cfg = tmp_path_factory.mktemp("fuzz") / "case.toml"
    cfg.write_text(_toml(d))
    capture = pytest.MonkeyPatch()
    import io
    import sys

    err = io.StringIO()
    capture.setattr(sys, "stderr", err)
    capture.setattr(sys, "stdout", io.StringIO())
    t0 = time.perf_counter()
    try:
        rc = main(["solve", str(cfg)])
    except BaseException as e:  # a traceback: the defect this test exists to find
        COUNTS["traceback"] += 1
        raise AssertionError(f"{where}: {type(e).__name__}: {e}") from None
    finally:
        capture.undo()
    wall = time.perf_counter() - t0
    COUNTS[{0: "answer", 2: "bad input", 3: "no solution"}.get(rc, f"exit {rc}")] += 1
    assert rc in (0, 2, 3), where
    budget = d.get("solver", {}).get("max_time_s", BUDGET_S)
    budget = budget if isinstance(budget, (int, float)) and 0 < budget < 1e6 else 120.0
    if wall > budget + SLACK_S:
        COUNTS["past its budget"] += 1
    assert wall <= budget + SLACK_S, f"{where}: {wall:.1f} s"
    lines = err.getvalue().strip().splitlines()
    if rc in (2, 3):
        assert len(lines) == 1 and lines[0].startswith(("tpjb: error: ", "tpjb: no solution: ")), \
            (where, lines)


def test_zz_print_the_counts(capsys):
    """Last in the file: the counts of the mutants drawn above (shown with -s)."""
    with capsys.disabled():
        print(f"\nfuzzed case mutants: {sum(v for k, v in COUNTS.items())} "
              + ", ".join(f"{k} {v}" for k, v in sorted(COUNTS.items())))
