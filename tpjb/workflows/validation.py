"""Every published comparison the project has, run as one report (``tpjb validate all``).

The bearing comparisons are in ``fullmodel/validation/published.py``; the rotor's (beams,
the Jeffcott rotor, ROSS) are here, because the report spans both. Each comparison lists,
per compared number, the reference, the model's value, the error and the target; the report
is Markdown (tables and one error plot per comparison) and JSON. ``quick`` runs the
comparisons marked quick, each on a subset of its rows, with the same computation as the
full report, so a quick run's numbers are the full report's for the rows it has.
"""

from __future__ import annotations

import json
import math
import os
import re
import sys
import time
import warnings
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from tpjb.fullmodel.validation import published
from tpjb.fullmodel.validation.checks import Comparison, overshoot, within

REPORT_MD, REPORT_JSON = "report.md", "report.json"


def rotor_closed_forms(quick: bool = False) -> Comparison:
    """The FE rotor against Euler-Bernoulli beams (free-free and pinned, L/D = 40, 20
    elements) and the Jeffcott rotor on isotropic springs."""
    from tpjb.fullmodel.rotor.fe_rotor import (
        NODE_DOF, Disk, Material, Rotor, ShaftElement, uniform_rotor,
    )
    from tpjb.fullmodel.rotor.rotordynamics import (
        constant_bearing, damped_modes, undamped_frequencies,
    )

    cmp = Comparison("rotor_closed_forms", "Rotor: beams and the Jeffcott rotor",
                     "Euler-Bernoulli beam frequencies (beta L = 4.730, 7.853, 10.996 free-free; "
                     "n pi pinned); Jeffcott rotor w^2 = k_eff / m",
                     "beam frequencies within 0.5 % at 20 elements; Jeffcott within 0.1 %",
                     "python -m pytest tests/test_rotor.py")
    steel = Material(2.1e11, 0.3, 7850.0)
    length, diameter, n_el = 2.0, 0.05, 20
    ei = steel.E_Pa * math.pi * diameter**4 / 64
    rho_a = steel.density_kg_m3 * math.pi * diameter**2 / 4

    def euler_bernoulli(beta_l):
        return beta_l**2 * math.sqrt(ei / (rho_a * length**4))

    r = uniform_rotor(length, diameter, n_el, steel, shear=False)
    w = undamped_frequencies(r)
    flexible = np.unique(np.round(w[w > 1.0], 6))[:3]  # each twice (two planes)
    for k, (bl, wk) in enumerate(zip((4.730041, 7.853205, 10.995608), flexible), start=1):
        cmp.add(f"free-free/{k}", f"free-free beam, mode {k}", "rad/s", euler_bernoulli(bl), wk,
                within(0.005))
    last = NODE_DOF * n_el
    w = np.unique(np.round(undamped_frequencies(r, fixed_dofs=[0, 1, last, last + 1]), 6))[:3]
    for k, wk in enumerate(w, start=1):
        cmp.add(f"pinned/{k}", f"pinned beam, mode {k}", "rad/s", euler_bernoulli(k * math.pi),
                wk, within(0.005))
    light = Material(2.1e11, 0.3, 1e-3)
    jeff = Rotor([ShaftElement(0.25, 0.04, material=light, shear=False)] * 4, [Disk(2, 20.0)])
    k_spring = 2e6
    k_shaft = 48 * light.E_Pa * math.pi * 0.04**4 / 64 / 1.0**3
    k_eff = 1 / (1 / k_shaft + 1 / (2 * k_spring))
    bearings = [constant_bearing(0, k_spring), constant_bearing(4, k_spring)]
    for omega in (0.0, 300.0):
        m = damped_modes(jeff, bearings, omega, n_modes=1)
        cmp.add(f"jeffcott/{omega:g}", f"Jeffcott rotor at {omega:g} rad/s: first frequency",
                "rad/s", math.sqrt(k_eff / 20.0), float(m.frequency_rad_s[0]), within(1e-3))
    return cmp


@contextmanager
def _silenced():
    """Python warnings off and file descriptors 1 and 2 onto /dev/null for the block."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    null = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 1)
        os.dup2(null, 2)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            yield
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, null):
            os.close(fd)


def rotor_ross(quick: bool = False) -> Comparison:
    """The same shaft, disk and bearings in ROSS (optional package): damped frequencies at 0
    and 1000 rad/s and unbalance amplitudes."""
    cmp = Comparison("rotor_ross", "Rotor: the same model in ROSS",
                     "ROSS rotordynamics (petrobras/ross), run on the same shaft, disk and "
                     "bearings", "frequencies and amplitudes within 1e-6 (relative)",
                     "python -m pytest tests/test_ross.py")
    try:
        with _silenced():  # ross's dependencies print REFPROP notes on import, from C too
            import ross  # noqa: F401
    except Exception:  # noqa: BLE001 - any failure to import an optional package skips it
        cmp.skipped = "the optional ross-rotordynamics package is not installed"
        return cmp
    from tpjb.fullmodel.rotor.fe_rotor import Disk, Material, Rotor, ShaftElement, Unbalance
    from tpjb.fullmodel.rotor.ross_export import to_ross_rotor
    from tpjb.fullmodel.rotor.rotordynamics import (
        constant_bearing, damped_modes, unbalance_response,
    )

    rotor = Rotor([ShaftElement(0.15, 0.10, material=Material(2.1e11, 0.3, 7850.0))] * 8,
                  [Disk(4, 40.0, 0.5, 0.26)], [Unbalance(4, 2e-5)])
    bearings = [constant_bearing(1, 1e8, 1e4), constant_bearing(7, 1e8, 1e4)]
    speeds, w = (0.0, 1000.0), np.array([500.0, 800.0, 1200.0])
    with _silenced():  # its unbalance run warns of extrapolated bearing coefficients
        theirs_rotor = to_ross_rotor(rotor, bearings)
        modes = [np.sort(theirs_rotor.run_modal(speed=v).wd)[:6] for v in speeds]
        ndof = theirs_rotor.number_dof
        forced = theirs_rotor.run_unbalance_response(node=4, unbalance_magnitude=2e-5,
                                                     unbalance_phase=0.0, frequency=w)
        forced = np.abs(forced.forced_resp[4 * ndof:4 * ndof + 2])
    for speed, theirs in zip(speeds, modes):
        ours = np.sort(damped_modes(rotor, bearings, speed, 6).frequency_rad_s)
        for k, (a, b) in enumerate(zip(ours, theirs), start=1):
            cmp.add(f"modes {speed:g}/{k}", f"{speed:g} rad/s: damped frequency {k}", "rad/s",
                    float(b), float(a), within(1e-6))
    ours = np.abs(unbalance_response(rotor, bearings, w)[:, 16:18]).T
    for i, axis in enumerate("xy"):
        for j, wj in enumerate(w):
            cmp.add(f"unbalance/{axis}/{wj:g}", f"disk {axis} amplitude at {wj:g} rad/s", "m",
                    float(forced[i, j]), float(ours[i, j]), within(1e-6))
    return cmp


# (function, part of --quick); the order of the report
COMPARISONS = (
    (published.closed_forms, True),
    (published.someya, True),
    (published.lund_thomsen, True),
    (published.flow_rates, True),
    (published.step3_test_rig, True),
    (published.pad_temperatures, False),
    (rotor_closed_forms, True),
    (rotor_ross, True),
)


def run_all(quick: bool = False, progress=None) -> dict:
    """Run the comparisons; the report as a JSON-ready dict. ``progress(comparison)`` is
    called after each."""
    from tpjb.training.provenance import provenance

    t0 = time.perf_counter()
    done = []
    for fn, in_quick in COMPARISONS:
        if quick and not in_quick:
            continue
        t = time.perf_counter()
        cmp = fn(quick=quick)
        cmp.seconds = time.perf_counter() - t
        done.append(cmp)
        if progress is not None:
            progress(cmp)
    return {"quick": quick, "seconds": time.perf_counter() - t0, "provenance": provenance(),
            "comparisons": [c.to_dict() for c in done]}


def _num(x) -> str:
    if x is None:
        return "-"
    if x == 0 or 1e-3 <= abs(x) < 1e5:
        return f"{x:.4g}"
    return f"{x:.3e}"


def _unit(unit: str) -> str:
    return "" if unit == "-" else f" {unit}"


def _cell(text: str) -> str:
    """Text for a Markdown table cell (a '|' would end the cell)."""
    return str(text).replace("|", "\\|")


def summary_table(report: dict) -> str:
    """One row per comparison: checks, passed, the worst check against its tolerance, time."""
    lines = ["| comparison | checks with a target | within target | worst (model vs reference, "
             "tolerance) | time [s] |", "|---|---|---|---|---|"]
    for c in report["comparisons"]:
        if c["skipped"]:
            lines.append(f"| {_cell(c['title'])} | skipped: {_cell(c['skipped'])} | | | |")
            continue
        scored = [k for k in c["checks"] if k["tolerance"] is not None]
        worst = "no target" if not scored else max(
            scored, key=lambda k: overshoot(k["model"], k["error"], k["tolerance"]))
        if isinstance(worst, dict):
            worst = (f"{worst['label']}: {_num(worst['model'])} vs {_num(worst['reference'])}"
                     f"{_unit(worst['unit'])}, ± {_num(worst['tolerance'])}")
        elif not c["checks"]:
            worst = "no check"
        else:
            worst = f"information only ({len(c['checks'])} checks)"
        lines.append(f"| {_cell(c['title'])} | {c['n_targets']} | {c['n_passed']} | "
                     f"{_cell(worst)} | {c['seconds']:.1f} |")
    return "\n".join(lines)


def to_markdown(report: dict, plots: dict | None = None) -> str:
    """The report in Markdown; ``plots`` maps a comparison key to its plot's file name."""
    plots = plots or {}
    prov = report["provenance"]
    kind = "quick (`--quick`: a subset of rows)" if report["quick"] else "full"
    out = ["# Validation report", "",
           f"Written by `tpjb validate all` ({kind}) in {report['seconds']:.0f} s; tpjb "
           f"{prov['version']}, git {prov['git_revision']}. Every number below is the model "
           "against a published reference; a check without a tolerance is information only.",
           "", summary_table(report), ""]
    for c in report["comparisons"]:
        out += [f"## {c['title']}", "", f"- **Source:** {c['source']}",
                f"- **Target:** {c['target']}", f"- **More detail:** `{c['detail']}`"]
        out += [f"- {n}" for n in c["notes"]]
        if c["skipped"]:
            out += ["", f"Skipped: {c['skipped']}.", ""]
            continue
        out += ["", (f"{c['n_passed']} of {c['n_targets']} checks within target"
                     if c["n_targets"] else "Information only (no target)")
                + f" ({c['seconds']:.1f} s).", ""]
        if c["key"] in plots:
            out += [f"![{c['title']}]({plots[c['key']]})", ""]
        out += [checks_table(c), ""]
    return "\n".join(out)


def checks_table(comparison: dict) -> str:
    """The checks of one comparison: reference, model, error, tolerance, within."""
    lines = ["| check | unit | reference | model | error | tolerance | within |",
             "|---|---|---|---|---|---|---|"]
    for k in comparison["checks"]:
        ok = {True: "yes", False: "**NO**", None: "-"}[k["passed"]]
        model = _num(k["model"]) if k["model"] is not None else f"no answer ({k['note']})"
        lines.append(f"| {_cell(k['label'])} | {k['unit']} | {_num(k['reference'])} | "
                     f"{_cell(model)} | {_num(k['error'])} | {_num(k['tolerance'])} | {ok} |")
    return "\n".join(lines)


def plot_errors(comparison: dict, path) -> Path | None:
    """Each check's error over its tolerance, in the order of the report: inside the grey
    band is within target, checks outside it are red crosses (the report's table names
    them). None when no check has a target and an answer."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from tpjb.io import save_figure

    checks = [k for k in comparison["checks"]
              if k["tolerance"] is not None and k["tolerance"] > 0 and k["model"] is not None]
    if not checks:
        return None
    score = np.array([k["error"] / k["tolerance"] for k in checks])
    bad = np.abs(score) > 1.0
    idx = np.arange(len(checks))
    fig, ax = plt.subplots(figsize=(7.5, 3.6))
    ax.axhspan(-1.0, 1.0, color="0.9", label="within target")
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.scatter(idx[~bad], score[~bad], s=12, color="tab:blue", label="check")
    if bad.any():
        ax.scatter(idx[bad], score[bad], s=20, color="tab:red", marker="x", label="outside target")
    lim = max(1.5, min(float(np.abs(score).max()) * 1.15, 50.0))
    ax.set_ylim(-lim, lim)
    ax.set_xlim(-1, len(checks))
    ax.set_xlabel("check (in the order of the report's table)")
    ax.set_ylabel("(model - reference) / tolerance")
    ax.set_title(comparison["title"], fontsize=10)
    ax.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    return save_figure(fig, path)


def write_report(report: dict, out) -> list[Path]:
    """report.json, one error plot per comparison and report.md into the folder ``out``."""
    from tpjb.io import write_text

    out = Path(out)
    written, plots = [], {}
    for c in report["comparisons"]:
        p = plot_errors(c, out / f"{c['key']}.png")
        if p is not None:
            plots[c["key"]] = p.name
            written.append(p)
    written.append(write_text(out / REPORT_JSON, json.dumps(report, indent=1) + "\n", "--out"))
    written.append(write_text(out / REPORT_MD, to_markdown(report, plots) + "\n", "--out"))
    return written


DOCS_BEGIN, DOCS_END = "<!-- validate-all:begin -->", "<!-- validate-all:end -->"
_BLOCK = re.compile(r"<!-- validate-all(?::(\w+))?:begin -->.*?<!-- validate-all(?::\1)?:end -->",
                    re.S)


def docs_blocks(report: dict, text: str) -> str:
    """``text`` with every generated block filled from the report: the summary table between
    ``<!-- validate-all:begin -->`` and ``<!-- validate-all:end -->``, one comparison's
    checks between ``<!-- validate-all:KEY:begin -->`` and ``<!-- validate-all:KEY:end -->``."""
    from tpjb.errors import ConfigError

    by_key = {c["key"]: c for c in report["comparisons"]}

    def fill(m):
        key = m.group(1)
        if key is None:
            return f"{DOCS_BEGIN}\n{summary_table(report)}\n{DOCS_END}"
        if key not in by_key:
            raise ConfigError(f"docs block validate-all:{key}: no such comparison in the report "
                              f"(admissible: {', '.join(by_key)})")
        return (f"<!-- validate-all:{key}:begin -->\n{checks_table(by_key[key])}\n"
                f"<!-- validate-all:{key}:end -->")

    return _BLOCK.sub(fill, text)


def fill_docs(report: dict, page) -> Path:
    """Rewrite the Markdown file ``page`` with its generated blocks filled (``docs_blocks``)."""
    from tpjb.io import write_text

    page = Path(page)
    return write_text(page, docs_blocks(report, page.read_text()), str(page))


if __name__ == "__main__":  # python -m tpjb.workflows.validation REPORT.json PAGE.md
    fill_docs(json.loads(Path(sys.argv[1]).read_text()), sys.argv[2])
