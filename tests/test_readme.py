"""The README keeps its promises: its Python example runs as a doctest, its shell blocks run
as pasted and print or write what the text says, its CLI synopsis is what the parsers'
``--help`` prints, and its links (and those of docs/) lead somewhere."""

import doctest
import io
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

import tpjb
from tpjb.cli import COMMANDS, synopsis

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()

# Installs and long runs: .ci/run runs these, not the suite.
LONG = (
    "python3 -m venv .venv && . .venv/bin/activate",
    'pip install torch==2.13.0 && pip install -e ".[test]"',
    "pip install torch==2.13.0 && pip install .",
    "cd ~ && tpjb demo",
    "tpjb demo",
    "python -m pytest -q",
)


CLI_MD = (ROOT / "docs" / "cli.md").read_text()


def blocks(lang: str, text: str = README) -> list[str]:
    return re.findall(rf"^```{lang}\n(.*?)^```$", text, re.S | re.M)


def cli_md_example(command: str) -> tuple[str, str]:
    """(command line, the text block after it) of docs/cli.md's example of ``command``."""
    m = re.search(rf"^```sh\n({re.escape(command)} .*?)\n```\n\n```text\n(.*?)^```$", CLI_MD,
                  re.S | re.M)
    return m.group(1), m.group(2)


def shell_blocks() -> list[list[str]]:
    """The README's ```sh blocks as lists of commands, the long ones left out (blocks with
    nothing left are dropped)."""
    out = []
    for b in blocks("sh"):
        cmds = [c for c in b.splitlines() if c.strip() and c not in LONG]
        if cmds:
            out.append(cmds)
    return out


def bash(cmd: str, cwd: Path) -> subprocess.CompletedProcess:
    """``cmd`` run in bash, as pasted, with this Python's ``tpjb`` first on the PATH."""
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}")
    return subprocess.run(["bash", "-c", cmd], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=300)


def run_shell(cmds: list[str], cwd: Path) -> str:
    """Run ``cmds`` one after the other in bash, as pasted, with this Python's ``tpjb`` first
    on the PATH; each must exit 0. Returns the output of them all."""
    text = []
    for cmd in cmds:
        p = bash(cmd, cwd)
        assert p.returncode == 0, f"{cmd!r} exited {p.returncode}:\n{p.stderr[-2000:]}"
        text.append(p.stdout)
    return "\n".join(text)


@pytest.fixture
def workdir(tmp_path):
    """An empty folder with the bundled ``examples/`` beside it, as in a checkout."""
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    return tmp_path


def test_long_commands_are_in_the_readme():
    # the list above is what the report hands to .ci/run: it must not go stale
    commands = {c for b in blocks("sh") for c in b.splitlines()}
    assert set(LONG) <= commands, set(LONG) - commands


def test_readme_is_short():
    assert len(README.splitlines()) <= 250


def test_python_example(tmp_path, monkeypatch):
    (block,) = blocks("pycon")
    monkeypatch.chdir(tmp_path)
    test = doctest.DocTestParser().get_doctest(block, {}, "README", "README.md", 0)
    assert len(test.examples) >= 10
    report = io.StringIO()
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    runner.run(test, out=report.write)
    assert runner.failures == 0, report.getvalue()
    # it fitted on the store it made, in the folder it was run in
    assert len(list((tmp_path / "step1_store" / "samples").glob("*.npz"))) == 24


def test_cli_synopsis_is_what_help_prints():
    section = README.split("\n## CLI\n", 1)[1]
    text = re.search(r"^```text\n(.*?)^```$", section, re.S | re.M).group(1)
    assert text.rstrip("\n") == synopsis(), (
        "the README's synopsis is stale: paste in what "
        "python -c 'import tpjb.cli as c; print(c.synopsis())' prints")
    # one usage line for each command and sub-command of the real parsers
    assert {line.split()[1] for line in text.splitlines()} == set(COMMANDS)


def test_help_lists_every_command(workdir):
    assert ["tpjb --help", "tpjb solve --help"] in shell_blocks()
    out = run_shell(["tpjb --help"], workdir)
    for name in COMMANDS:
        assert re.search(rf"^\s+{name}\b", out, re.M), name


def test_solve_prints_the_table_and_writes_the_plots(workdir):
    cmd = "tpjb solve examples/test_rig_5pad_lop.toml --plot out/"
    assert [cmd] in shell_blocks()
    out = run_shell([cmd], workdir)
    for promised in ("eccentricity ratio", "attitude angle", "minimum film", "maximum pressure",
                     "power loss", "flow in", "Kxx", "Cyy"):
        assert promised in out, promised
    assert re.search(r"^\s+5\s+198\.00\s", out, re.M)  # the per-pad table, pad 5 of 5
    for png in ("pressure.png", "film_thickness.png", "film_fraction.png"):
        assert (workdir / "out" / png).stat().st_size > 10_000, png


def test_validate_flow_rates_prints_the_readme_figures(workdir):
    row = next(line for line in README.splitlines() if "`tpjb validate flow-rates`" in line
               and line.startswith("|"))
    model, orifice, ge = re.search(r"full model ([\d.]+) % mean error, ideal orifice ([\d.]+) %,"
                                   r" GE formula ([\d.]+) %", row).groups()
    out = run_shell(["tpjb validate flow-rates"], workdir)
    assert f"mean |rel err|: model {model} %, ideal orifice {orifice} %, GE formula {ge} %" in out


def test_small_workflow_end_to_end(workdir):
    import casadi

    (cmds,) = [b for b in shell_blocks() if b[0].startswith("tpjb train design")]
    out = run_shell(cmds, workdir)
    assert "32 points" in out and "ok 32, failed 0" in out
    f = casadi.Function.load(str(workdir / "geo_laws.casadi"))  # written by this test
    assert f.name_in() == ["speed_rpm", "load_N", "clearance_m", "preload", "L_over_D",
                           "pivot_offset"]
    assert f.name_out() == ["Kxx_N_m", "Kyy_N_m"]
    # the laws and the reduced model at the test-rig point, against the full model there:
    # within 20 % after 32 runs over the six-parameter box (degree-1 laws, 32-point RBF)
    full = tpjb.solve(tpjb.load_case(ROOT / "examples" / "test_rig_5pad_lop.toml"))
    kxx_full = full.stiffness_N_m[0][0]
    kxx_rom = float(re.search(r"^\s+Kxx_N_m\s+(\S+)", out, re.M).group(1))
    kxx_law = float(f(speed_rpm=8000, load_N=2200, clearance_m=7e-5, preload=0.44,
                      L_over_D=0.4, pivot_offset=0.5)["Kxx_N_m"])
    assert abs(kxx_rom / kxx_full - 1) < 0.2 and abs(kxx_law / kxx_full - 1) < 0.2
    # docs/cli.md's slip of units on this model: refused in the one line it shows
    cmd, shown = cli_md_example("tpjb rom predict")
    p = bash(cmd, workdir)
    assert (p.returncode, p.stdout, p.stderr) == (2, "", shown)


def test_cli_md_laws_predict_prints_what_the_page_shows(workdir):
    cmd, shown = cli_md_example("tpjb laws predict")
    assert run_shell([cmd], workdir) == shown


def test_cli_md_commands_parse():
    """Every command docs/cli.md shows is one the parsers take (options and arguments)."""
    from tpjb.cli import build_parser

    lines = [c for b in blocks("sh", CLI_MD) for c in b.splitlines() if c.startswith("tpjb ")]
    assert len(lines) >= 2
    for line in lines:
        argv = line.split()[1:]
        build_parser(argv[0]).parse_args(argv)  # argparse exits 2 on a stale option


def test_network_optimum_is_the_readme_figure(workdir):
    """The README's optimum, and the full model confirms it (exit 0, not 4)."""
    cmd = "tpjb network optimise examples/network_test_plant_laws.toml"
    assert [cmd] in shell_blocks()
    start, best = re.search(r"pump flow ([\d.]+) → ([\d.]+) l/min", README).groups()
    out = run_shell([cmd], workdir)
    a, b = map(float, re.search(r"objective \(pump_flow.*?\): ([\d.]+) -> ([\d.]+) l/min",
                                out).groups())
    assert f"{a:.2f}" == start and f"{b:.2f}" == best
    assert out.rstrip().endswith("confirmed by the full model")


CALIBRATE = ["tpjb calibrate flow-rates --out cal.toml",
             "tpjb validate flow-rates --case cal.toml"]


@pytest.mark.slow  # about a minute: .ci/run runs it (pytest -m slow tests/test_readme.py)
def test_calibration_is_the_readme_figures(workdir):
    """The README's calibration block prints the errors and temperature effects its text
    states, calibrated and not."""
    assert CALIBRATE in shell_blocks()
    text = " ".join(README[README.index("## Calibrate on your own rig data"):].split())
    out = run_shell(CALIBRATE, workdir)
    loo = re.search(r"errs by ([\d.]+) % on average, ([\d.]+) % at worst", text).groups()
    assert f"leave-one-out: mean |rel err| {loo[0]} %, max {loo[1]} %" in out, out
    te = re.search(r"follows the temperature \(([+\d.]+) %\)", text).group(1)
    assert re.search(rf"measured \+4\.30 %, model \{te} %", out), out
    plain = run_shell(["tpjb validate flow-rates"], workdir)
    mean, worst, flat = re.search(r"by ([\d.]+) % on average \(([\d.]+) % at worst\) and barely "
                                  r"sees the oil temperature \(([+\d.]+) %", text).groups()
    assert f"mean |rel err|: model {mean} %" in plain and f"max  |rel err|: model {worst} %" in plain
    assert re.search(rf"measured \+4\.30 %, model \{flat} %", plain), plain


def test_every_shell_block_is_tested():
    tested = [["tpjb --help", "tpjb solve --help"],
              ["tpjb solve examples/test_rig_5pad_lop.toml --plot out/"],
              ["tpjb network optimise examples/network_test_plant_laws.toml"], CALIBRATE]
    rest = [b for b in shell_blocks() if b not in tested]
    assert len(rest) == 1 and rest[0][0].startswith("tpjb train design"), rest


def _slug(heading: str) -> str:
    """GitHub's anchor of a heading."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


@pytest.mark.parametrize("page", ["README.md", *sorted(
    str(p.relative_to(ROOT)) for p in (ROOT / "docs").glob("*.md"))])
def test_links_lead_somewhere(page):
    path = ROOT / page
    text = path.read_text()
    assert not re.search(r"^\s*(from|import) (fullmodel|training|rom|surrogates)\b", text, re.M)
    for target in re.findall(r"\]\(([^)\s]+)\)", text):
        if target.startswith(("http://", "https://")):
            continue
        file, _, anchor = target.partition("#")
        dest = (path.parent / file).resolve() if file else path
        assert dest.exists(), f"{page}: {target}"
        if anchor and dest.suffix == ".md":
            slugs = {_slug(h) for h in re.findall(r"^#+ (.*)$", dest.read_text(), re.M)}
            assert anchor in slugs, f"{page}: {target}"
