"""`tpjb validate all`: the published comparisons as one report. The bundled report
(docs/validation/) is the full run; the docs' table is generated from it, and the cheap
comparisons recomputed here give the report's numbers. Dimensionless unless a unit says."""

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from tpjb.fullmodel.validation import published
from tpjb.fullmodel.validation.checks import Check, Comparison
from tpjb.workflows import validation

ROOT = Path(__file__).resolve().parents[1]
REPORT = ROOT / "docs" / "validation" / "report.json"
BEGIN, END = validation.DOCS_BEGIN, validation.DOCS_END


@pytest.fixture(scope="module")
def report():
    return json.loads(REPORT.read_text())


def test_bundled_report_is_a_full_run_of_every_comparison(report):
    assert report["quick"] is False
    assert [c["key"] for c in report["comparisons"]] == [
        "closed_forms", "someya", "lund_thomsen", "flow_rates", "step3_test_rig",
        "pad_temperatures", "rotor_closed_forms", "rotor_ross"]
    assert len(report["comparisons"]) == len(validation.COMPARISONS)
    for c in report["comparisons"]:
        assert c["skipped"] or c["checks"], c["key"]


def test_docs_table_and_report_page_are_generated_from_the_report(report):
    text = (ROOT / "docs" / "validation.md").read_text()
    assert validation.docs_blocks(report, text) == text  # every generated block up to date
    assert text.count(":begin -->") >= 5  # the summary and four comparisons' tables
    block = text[text.index(BEGIN) + len(BEGIN):text.index(END)].strip()
    assert block == validation.summary_table(report)
    cells = [len(re.findall(r"(?<!\\)\|", line)) for line in block.splitlines()]
    assert len(set(cells)) == 1, cells  # one column count: no '|' left unescaped in a cell
    page = (ROOT / "docs" / "validation" / "report.md").read_text()
    plots = {c["key"]: f"{c['key']}.png" for c in report["comparisons"]
             if (ROOT / "docs" / "validation" / f"{c['key']}.png").exists()}
    assert page.strip() == validation.to_markdown(report, plots).strip()


@pytest.mark.parametrize("fn", [published.lund_thomsen, published.flow_rates,
                                validation.rotor_closed_forms])
def test_quick_comparisons_reproduce_the_bundled_numbers(report, fn):
    """The quick run computes its rows as the full one: the same ids give the same values."""
    fresh = fn(quick=True)
    saved = {k["id"]: k for c in report["comparisons"] if c["key"] == fresh.key
             for k in c["checks"]}
    assert fresh.checks
    for k in fresh.checks:
        ref = saved[k.id]
        assert k.reference == ref["reference"]
        assert k.model == pytest.approx(ref["model"], rel=1e-6, abs=1e-12), k.label


def test_lund_thomsen_tables_are_met_by_the_fixed_pad_film():
    """Isoviscous Swift-Stieber film of two 160 deg pads against the published table:
    eccentricity within 0.01, attitude within 0.5 deg, K and B within 5 % (or 0.06)."""
    c = published.lund_thomsen(quick=True)
    assert c.n_targets == len(c.checks) == 4 * 9
    assert c.n_passed == c.n_targets, [k.label for k in c.checks if not k.passed]


def test_someya_preloaded_tilting_pads_within_five_percent():
    """Someya's 4-pad, preload 0.5, L/D 0.5 table at moderate load (S = 0.208, eps 0.4):
    the synchronous K, C of massless pads on rigid pivots within 5 %."""
    c = published.someya(quick=True, calculations=("25",))
    row = [k for k in c.checks if " S 0.208/" in k.id]
    assert len(row) == 5
    assert all(k.passed for k in row), [(k.label, k.model, k.reference) for k in row]


def test_check_semantics():
    assert Check("a", "a", "-", 1.0, 1.04, 0.05).passed is True
    assert Check("a", "a", "-", 1.0, 0.9, 0.05).passed is False
    assert Check("a", "a", "-", 1.0, None, 0.05).passed is False  # no answer is a failure
    assert Check("a", "a", "-", 1.0, 2.0, None).passed is None  # information only
    c = Comparison("k", "t", "s", "target", "cmd")
    c.add("x", "x", "-", 2.0, float("nan"), 0.1)
    assert c.checks[0].model is None and c.worst is c.checks[0]


def run(*args):
    return subprocess.run([sys.executable, "-m", "tpjb", *args], capture_output=True, text=True,
                          cwd=ROOT, timeout=120)


def test_cli_refuses_report_options_without_all(tmp_path):
    p = run("validate", "flow-rates", "--quick")
    assert p.returncode == 2
    assert len(p.stderr.strip().splitlines()) == 1 and "--quick" in p.stderr
    f = tmp_path / "a_file"
    f.write_text("")
    p = run("validate", "all", "--quick", "--out", str(f))
    assert p.returncode == 2 and re.search(r"--out: .* not a folder", p.stderr)
