"""The package's shape: one ``tpjb`` import package, layers that never import upward, a CLI
whose help loads no numerical library, and the version written once."""

import ast
import subprocess
import sys
import tomllib
from importlib import metadata
from pathlib import Path

import pytest

import tpjb

ROOT = Path(__file__).resolve().parents[1]
# each layer may import itself and the layers before it
LAYERS = ["fullmodel", "training", "rom", "surrogates"]


def _imported(path: Path):
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            yield node.module


@pytest.mark.parametrize("layer", LAYERS)
def test_no_layer_imports_upward(layer):
    above = {f"tpjb.{name}" for name in LAYERS[LAYERS.index(layer) + 1:]} | {"tpjb.cli"}
    bad = [f"{p.relative_to(ROOT)} imports {m}" for p in sorted((ROOT / layer).rglob("*.py"))
           for m in _imported(p) if any(m == a or m.startswith(a + ".") for a in above)]
    bad += [f"{p.relative_to(ROOT)} imports {m} (not through tpjb)"
            for p in sorted((ROOT / layer).rglob("*.py")) for m in _imported(p)
            if m.split(".")[0] in LAYERS]
    assert not bad, bad


def _modules_after(code: str) -> set:
    out = subprocess.run([sys.executable, "-c", code + "; import sys; print(' '.join(sys.modules))"],
                         capture_output=True, text=True, check=True, cwd=ROOT).stdout
    return set(out.split())


def test_import_and_help_load_no_numerical_library():
    heavy = {"numpy", "scipy", "casadi", "torch", "skfem", "matplotlib", "sklearn"}
    assert not heavy & _modules_after("import tpjb")
    assert not heavy & _modules_after(
        "import contextlib, io, tpjb.cli\n"
        "with contextlib.redirect_stdout(io.StringIO()), contextlib.suppress(SystemExit):\n"
        "    tpjb.cli.main(['--help'])")


def test_an_isothermal_solve_loads_no_plant_or_fem_library():
    """Nor scipy.sparse: the banded LAPACK LU and a numpy incidence are all a pad's film
    needs (the start-up is most of an isothermal solve, benchmarks/bench_cli.py)."""
    mods = _modules_after("import tpjb; tpjb.solve(tpjb.load_case(tpjb.examples.path("
                          "'test_rig_5pad_lop.toml')))")
    assert "numpy" in mods
    assert not {"casadi", "torch", "skfem", "matplotlib", "sklearn", "scipy.integrate",
                "scipy.sparse"} & mods


def test_the_root_leaves_load_no_model():
    """An exception or a layer's package imports no solver: ``tpjb.errors`` and the other root
    leaves stand on the standard library, and every package's ``__init__`` is lazy."""
    for code in ("from tpjb.errors import ConfigError", "import tpjb.schema, tpjb.io, tpjb.budget",
                 "import tpjb.fullmodel", "import tpjb.training", "import tpjb.rom",
                 "import tpjb.surrogates"):
        mods = _modules_after(code)
        assert not {m for m in mods if m.startswith("tpjb.fullmodel.")}, code
        assert "numpy" not in mods, code


def test_every_exception_lives_in_tpjb_errors():
    """One home for the failure vocabulary: no other module defines an exception or a warning
    category (private control-flow signals excepted)."""
    bad = []
    for p in sorted(ROOT.rglob("*.py")):
        if ".venv" in p.parts or p == ROOT / "tpjb" / "errors.py":
            continue
        for node in ast.walk(ast.parse(p.read_text(), filename=str(p))):
            if isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
                bases = {ast.unparse(b).split(".")[-1] for b in node.bases}
                if any(b.endswith(("Error", "Exception", "Warning", "Exceeded")) for b in bases):
                    bad.append(f"{p.relative_to(ROOT)}: {node.name}")
    assert not bad, bad


def test_version_is_written_once():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert "version" not in project and "version" in project["dynamic"]
    assert metadata.version("tpjb") == tpjb.__version__
