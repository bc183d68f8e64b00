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
def test_every_layer_is_imported_through_tpjb(layer):
    """The folders are the ``tpjb`` package's layers, never top-level packages of their own."""
    bad = [f"{p.relative_to(ROOT)} imports {m} (not through tpjb)"
           for p in sorted((ROOT / layer).rglob("*.py")) for m in _imported(p)
           if m.split(".")[0] in LAYERS]
    assert not bad, bad


# the floors of the house, lowest first, with their rank: a module imports only its own
# floor and those of lower rank (lazy imports inside functions included); two floors of one
# rank are peers that do not import each other
FLOORS = [(0, "root leaves", ("tpjb.errors", "tpjb.schema", "tpjb.io", "tpjb.budget",
                              "tpjb.threads", "tpjb.interrupts", "tpjb.examples")),
          (1, "film", ("tpjb.fullmodel.film",)),
          (2, "thermal", ("tpjb.fullmodel.thermal",)),
          (3, "fullmodel", ("tpjb.fullmodel",)),
          (4, "rotor", ("tpjb.fullmodel.rotor",)),
          (4, "validation", ("tpjb.fullmodel.validation",)),
          (5, "training", ("tpjb.training",)),
          (6, "rom", ("tpjb.rom",)),
          (7, "surrogates", ("tpjb.surrogates",)),
          (8, "workflows", ("tpjb.workflows",)),
          (9, "cli", ("tpjb.cli", "tpjb.__main__"))]
FOLDERS = {"tpjb.fullmodel": "fullmodel", "tpjb.training": "training", "tpjb.rom": "rom",
           "tpjb.surrogates": "surrogates", "tpjb.examples": "examples", "tpjb": "tpjb"}


def _floor(module: str):
    """(rank, floor name) of a module: the floor of the longest prefix it falls under."""
    hits = [(len(pre), rank, name) for rank, name, prefixes in FLOORS for pre in prefixes
            if module == pre or module.startswith(pre + ".")]
    return max(hits)[1:] if hits else None


def _path_of(module: str) -> Path:
    pkg = next(p for p in FOLDERS if module == p or module.startswith(p + "."))
    return ROOT / FOLDERS[pkg] / Path(*module[len(pkg):].split(".")[1:])


def _is_module(module: str) -> bool:
    p = _path_of(module)
    return p.with_suffix(".py").is_file() or (p / "__init__.py").is_file()


def _imports_of(path: Path, module: str):
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names if a.name.startswith("tpjb"))
        elif isinstance(node, ast.ImportFrom):
            parts = package.split(".")[: len(package.split(".")) - node.level + 1]
            mod = ".".join(parts + [node.module or ""]).strip(".") if node.level else node.module
            if mod and mod.startswith("tpjb"):
                yield from (f"{mod}.{a.name}" if _is_module(f"{mod}.{a.name}") else mod
                            for a in node.names)


def test_every_import_runs_down_the_floors():
    """fullmodel.film <- fullmodel.thermal <- fullmodel <- fullmodel.rotor / fullmodel.validation
    <- training <- rom <- surrogates <- workflows <- cli, the root leaves under all: absolute,
    relative and lazy (in-function) imports alike. ``tpjb/__init__`` is the lazy facade over
    every floor and is not one."""
    bad = []
    for folder in FOLDERS.values():
        for path in sorted((ROOT / folder).rglob("*.py")):
            parts = path.relative_to(ROOT / folder).with_suffix("").parts
            pkg = next(p for p, f in FOLDERS.items() if f == folder)
            module = ".".join([pkg, *parts]).removesuffix(".__init__")
            if module == "tpjb":
                continue
            rank, floor = _floor(module)
            for target in _imports_of(path, module):
                theirs = _floor(target)
                if theirs and (theirs[0] > rank or (theirs[0] == rank and theirs[1] != floor)):
                    bad.append(f"{module} imports {target}")
    assert not bad, sorted(set(bad))


def _import_graph() -> dict:
    """Module -> the package's modules it imports (module level and lazy alike), over every
    folder; ``tpjb/__init__``, the lazy facade over every floor, left out as above."""
    graph = {}
    for folder in FOLDERS.values():
        for path in sorted((ROOT / folder).rglob("*.py")):
            parts = path.relative_to(ROOT / folder).with_suffix("").parts
            pkg = next(p for p, f in FOLDERS.items() if f == folder)
            module = ".".join([pkg, *parts]).removesuffix(".__init__")
            if module != "tpjb":
                graph[module] = {t for t in _imports_of(path, module) if t not in ("tpjb", module)}
    return graph


def test_the_import_graph_has_no_cycle():
    """No two modules import each other, directly or round a loop: each is read, tested and
    understood from what lies below it (depth-first search; a loop is named in full)."""
    graph = _import_graph()
    done, path = set(), []

    def visit(m):
        if m in path:
            return path[path.index(m):] + [m]
        if m in done or m not in graph:
            return None
        path.append(m)
        for t in sorted(graph[m]):
            if (loop := visit(t)) is not None:
                return loop
        path.pop()
        done.add(m)
        return None

    loops = [loop for m in sorted(graph) if (loop := visit(m)) is not None]
    assert not loops, " -> ".join(loops[0])


def test_no_benchmark_or_library_module_imports_a_command_module():
    """The command modules (``tpjb/cli/``) parse arguments and print; what a script or a
    library needs lives below them."""
    bad = [f"{p.relative_to(ROOT)} imports {m}"
           for folder in ("benchmarks", "fullmodel", "training", "rom", "surrogates",
                          "tpjb/workflows", "examples")
           for p in sorted((ROOT / folder).rglob("*.py"))
           for m in _imported(p) if m == "tpjb.cli" or m.startswith("tpjb.cli.")]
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
    """Nor scipy.sparse, nor scipy.linalg's package: the banded LAPACK LU and a numpy
    incidence are all a pad's film needs (the start-up is most of an isothermal solve,
    benchmarks/bench_cli.py)."""
    mods = _modules_after("import tpjb; tpjb.solve(tpjb.load_case(tpjb.examples.path("
                          "'test_rig_5pad_lop.toml')))")
    assert "numpy" in mods
    assert not {"casadi", "torch", "skfem", "matplotlib", "sklearn", "scipy.integrate",
                "scipy.sparse", "scipy.linalg"} & mods
    # nor the thermal solver: a case reads its [thermal] settings from a leaf of their own
    thermal = {m for m in mods if m.startswith("tpjb.fullmodel.thermal.")}
    assert thermal == {"tpjb.fullmodel.thermal.settings"}, thermal


def test_the_films_lapack_is_scipys_own(monkeypatch):
    """The routines loaded from scipy's extension file are the ones ``scipy.linalg.lapack``
    exports, and a scipy laid out otherwise gets the public module."""
    import importlib.machinery

    import scipy.linalg.lapack

    from tpjb.fullmodel.film import banded

    lapack = banded._lapack.__wrapped__
    assert lapack().dgbtrf is scipy.linalg.lapack.dgbtrf
    monkeypatch.delitem(sys.modules, "scipy.linalg._flapack")
    assert lapack().zgbtrs is scipy.linalg.lapack.zgbtrs
    monkeypatch.setattr(importlib.machinery, "EXTENSION_SUFFIXES", [])
    assert lapack() is scipy.linalg.lapack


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
    for p in (p for folder in FOLDERS.values() for p in sorted((ROOT / folder).rglob("*.py"))):
        if p == ROOT / "tpjb" / "errors.py":
            continue
        for node in ast.walk(ast.parse(p.read_text(), filename=str(p))):
            if isinstance(node, ast.ClassDef) and not node.name.startswith("_"):
                bases = {ast.unparse(b).split(".")[-1] for b in node.bases}
                if any(b.endswith(("Error", "Exception", "Warning", "Exceeded")) for b in bases):
                    bad.append(f"{p.relative_to(ROOT)}: {node.name}")
    assert not bad, bad


def test_every_package_folder_ships():
    """``packages`` lists every folder with an ``__init__.py`` (an unlisted one imports from a
    checkout and is missing from the wheel), and each layer's folder is mapped once."""
    tool = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    folders = {"tpjb": "tpjb", **tool["package-dir"]}
    listed = set(tool["packages"])
    on_disk = set()
    for package, folder in folders.items():
        for init in (ROOT / folder).rglob("__init__.py"):
            rel = init.parent.relative_to(ROOT / folder).parts
            on_disk.add(".".join([package, *rel]))
    data = {p for p in listed if p.endswith(".data")}  # folders of package data, no code
    assert on_disk == listed - data, (sorted(on_disk - listed), sorted(listed - data - on_disk))
    redundant = [p for p, f in tool["package-dir"].items()
                 if any(p.startswith(q + ".") and f == folders[q] + p[len(q):].replace(".", "/")
                        for q in folders if q != p)]
    assert not redundant, redundant


def test_no_module_is_over_800_lines():
    """Small modules, each named after what it holds."""
    long = [f"{p.relative_to(ROOT)}: {n}" for folder in ("tpjb", "fullmodel", "training", "rom",
                                                         "surrogates", "examples")
            for p in sorted((ROOT / folder).rglob("*.py"))
            if (n := len(p.read_text().splitlines())) > 800]
    assert not long, long


def test_version_is_written_once():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert "version" not in project and "version" in project["dynamic"]
    assert metadata.version("tpjb") == tpjb.__version__
