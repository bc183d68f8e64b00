"""Output files are written whole or not at all, and ``.casadi`` files run no code.

Writes: a unique temporary name in the target's folder, renamed over the target; a symlink
at a temporary name is never followed; a bad target is exit 2 before any work; a full disk
leaves the old file. ``.casadi``: a file with an external (compiled) function is refused
before CasADi sees it, proven by a shared library whose constructor would leave a marker.
The film-fraction plot colours equal values equally on every pad.
"""

import errno
import json
import os
import shutil
import subprocess
import sys
import tempfile
import textwrap

import casadi as ca
import numpy as np
import pytest

from tpjb.cli import main
from tpjb.errors import ConfigError
from tpjb.examples import path as example
from tpjb.io import write_text
from tpjb.surrogates.casadi_files import load_function, save_function
from tpjb.training.design import load_design, make_design
from tpjb.training.space import load_space

LAWS = example("gejb200m05_laws.json")


def _design():
    return make_design(load_space(example("test_rig_space.toml")), 4, "sobol", seed=1)


def _one_line_exit_2(capsys, argv, *words):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    for w in words:
        assert w in err
    return err


def _no_disk_space(*args, **kwargs):
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


# -- atomic writes -----------------------------------------------------------------------------
def test_a_write_replaces_the_target_whole_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "d.json"
    target.write_text("x" * 100_000)  # longer than the design: nothing of it may remain
    _design().save(target)
    assert len(load_design(target)) == 4 and json.loads(target.read_text())["method"] == "sobol"
    assert [p.name for p in tmp_path.iterdir()] == ["d.json"]


@pytest.mark.parametrize("where", ["replace", "write"])
def test_a_full_disk_is_one_line_and_keeps_the_old_file(tmp_path, monkeypatch, where):
    target = tmp_path / "laws.json"
    target.write_text("old")
    if where == "replace":
        monkeypatch.setattr(os, "replace", _no_disk_space)
    else:  # the disk fills half way through the temporary file
        real = type(target).write_text

        def half(self, text, *a, **k):
            real(self, text[: len(text) // 2])
            _no_disk_space()

        monkeypatch.setattr(type(target), "write_text", half)
    with pytest.raises(ConfigError, match="No space left on device") as e:
        write_text(target, "new" * 1000, "laws")
    assert "\n" not in str(e.value) and "laws.json" in str(e.value)
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["laws.json"]


def test_a_symlink_at_a_temporary_name_is_not_followed(tmp_path, monkeypatch):
    victim = tmp_path / "victim.txt"
    victim.write_text("keep me")
    out = tmp_path / "out"
    out.mkdir()
    # the fixed names the earlier writers used (design: d.json.tmp, laws: laws.json.PID.tmp)
    (out / "d.json.tmp").symlink_to(victim)
    (out / f"laws.json.{os.getpid()}.tmp").symlink_to(victim)
    # and the first name the temporary-file generator will try
    names = iter(["planted", "fresh", "fresh2", "fresh3"])
    monkeypatch.setattr(tempfile, "_get_candidate_names", lambda: names)
    (out / ".d.json.planted.tmp").symlink_to(victim)
    _design().save(out / "d.json")
    write_text(out / "laws.json", "{}", "laws")
    assert victim.read_text() == "keep me"
    assert len(load_design(out / "d.json")) == 4 and (out / "laws.json").read_text() == "{}"
    assert not (out / "d.json").is_symlink()
    assert sorted(p.name for p in out.iterdir() if not p.is_symlink()) == ["d.json", "laws.json"]


def test_a_bad_target_is_exit_2_before_any_work(tmp_path, capsys, monkeypatch):
    import tpjb.fullmodel.static as static
    import tpjb.fullmodel.transient as transient

    def no_work(*a, **k):
        raise AssertionError("the computation started")

    monkeypatch.setattr(transient, "simulate_case", no_work)
    monkeypatch.setattr(static, "solve_static", no_work)
    case = str(example("test_rig_5pad_lop.toml"))
    missing = tmp_path / "missing" / "x.csv"
    _one_line_exit_2(capsys, ["transient", case, "--csv", str(missing)], "--csv", "missing")
    _one_line_exit_2(capsys, ["transient", case, "--csv", str(tmp_path)], "--csv", "folder")
    afile = tmp_path / "a_file"
    afile.write_text("")
    _one_line_exit_2(capsys, ["solve", case, "--plot", str(afile)], "--plot", "not a folder")
    _one_line_exit_2(capsys, ["train", "design", str(example("test_rig_space.toml")), "-n", "4",
                              "--out", str(tmp_path / "no" / "d.json")], "--out")
    _one_line_exit_2(capsys, ["laws", "export", str(LAWS), "--out", str(tmp_path)], "--out")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


def test_laws_export_on_a_full_disk_is_exit_2_and_keeps_the_old_file(tmp_path, capsys,
                                                                    monkeypatch):
    out = tmp_path / "f.casadi"
    assert main(["laws", "export", str(LAWS), "--out", str(out)]) == 0
    before = out.read_bytes()
    monkeypatch.setattr(os, "replace", _no_disk_space)
    _one_line_exit_2(capsys, ["laws", "export", str(LAWS), "--out", str(out), "--outputs",
                              "supply_flow_m3_s"], "No space left on device")
    assert out.read_bytes() == before and [p.name for p in tmp_path.iterdir()] == ["f.casadi"]


# -- .casadi files -----------------------------------------------------------------------------
MARKER_C = r"""
#include <stdio.h>
#include <stdlib.h>
/* runs when the library is loaded: the marker proves that code from the file ran */
__attribute__((constructor)) static void tpjb_marker(void) {
    const char *p = getenv("TPJB_TEST_MARKER");
    if (p) { FILE *f = fopen(p, "w"); if (f) { fputs("code ran\n", f); fclose(f); } }
}
"""

BUILD = textwrap.dedent("""
    import casadi as ca, os, subprocess
    p = ca.SX.sym("supply_pressure_Pa")
    g = ca.Function("g", [p], [1e-8 * ca.sqrt(p)], ["supply_pressure_Pa"], ["supply_flow_m3_s"])
    g.generate("g.c")
    subprocess.run(["gcc", "-shared", "-fPIC", "g.c", "marker.c", "-o", "libg.so"], check=True)
    e = ca.external("g", os.path.abspath("libg.so"))
    e.save("external.casadi")
    q = ca.MX.sym("supply_pressure_Pa")
    ca.Function("w", [q], [e(q)], ["supply_pressure_Pa"], ["supply_flow_m3_s"]).save(
        "wrapped.casadi")
""")

NETWORK = """
[network]
name = "one surrogate bearing"
[lubricant]
grade = "ISO VG32"
[[node]]
name = "supply"
pressure_Pa = 5e5
temperature_C = 50.0
[[node]]
name = "drain"
pressure_Pa = 0.0
[[bearing]]
name = "B"
model = "surrogate"
file = "{file}"
from = "supply"
to = "drain"
restrictor_diameter_m = 0.01
speed_rpm = 3790.0
{extra}
"""


@pytest.fixture(scope="module")
def crafted(tmp_path_factory):
    """external.casadi (an External function) and wrapped.casadi (an MXFunction calling it),
    both naming a shared library that leaves a marker file when it is loaded. Built in a
    child process, so that this one never loads the library."""
    if shutil.which("gcc") is None:
        pytest.skip("needs gcc to build the shared library")
    root = tmp_path_factory.mktemp("crafted")
    (root / "marker.c").write_text(MARKER_C)
    env = {k: v for k, v in os.environ.items() if k != "TPJB_TEST_MARKER"}
    subprocess.run([sys.executable, "-c", BUILD], cwd=root, env=env, check=True)
    return root


@pytest.mark.parametrize("name", ["external.casadi", "wrapped.casadi"])
def test_an_external_function_file_as_a_network_bearing_runs_no_code(crafted, name, tmp_path,
                                                                     capsys, monkeypatch):
    marker = tmp_path / "marker"
    monkeypatch.setenv("TPJB_TEST_MARKER", str(marker))
    net = tmp_path / "net.toml"
    net.write_text(NETWORK.format(file=(crafted / name).as_posix(), extra=""))
    err = _one_line_exit_2(capsys, ["network", "solve", str(net)], name, "refused",
                           "allow_external_code")
    assert ("External" if name == "external.casadi" else "MXFunction") in err
    with pytest.raises(ConfigError, match="refused"):
        load_function(crafted / name, "test")
    assert not marker.exists()


def test_the_crafted_file_does_run_code_when_external_code_is_allowed(crafted, tmp_path):
    """The control: the same file, opted in, makes CasADi load the library."""
    for opt_in in ("load_function(f, 'x', allow_external=True)",
                   "make_network(read_toml(net, 'network'), net.parent)"):
        marker = tmp_path / "marker"
        net = tmp_path / "net.toml"
        net.write_text(NETWORK.format(file=(crafted / "external.casadi").as_posix(),
                                      extra="allow_external_code = true"))
        code = ("from pathlib import Path\n"
                "from tpjb.schema import read_toml\n"
                "from tpjb.surrogates.casadi_files import load_function\n"
                "from tpjb.surrogates.network import make_network\n"
                f"f, net = Path({str(crafted / 'external.casadi')!r}), Path({str(net)!r})\n"
                f"try:\n    {opt_in}\nexcept Exception:\n    pass\n")
        env = dict(os.environ, TPJB_TEST_MARKER=str(marker))
        subprocess.run([sys.executable, "-c", code], env=env, check=True, capture_output=True)
        assert marker.read_text() == "code ran\n"
        marker.unlink()


def test_an_exported_laws_file_loads_and_computes_what_the_laws_do(tmp_path):
    from tpjb.surrogates.laws.bearing import load

    out = tmp_path / "laws.casadi"
    assert main(["laws", "export", str(LAWS), "--out", str(out)]) == 0
    laws = load(LAWS)
    f = load_function(out, "test")
    assert f.name_in() == laws.names_ and f.name_out() == list(laws.outputs_)
    lo, hi = laws.low_, laws.high_
    x = {k: np.array([a + 0.3 * (b - a)]) for k, a, b in zip(laws.names_, lo, hi)}
    got = f.call({k: v[0] for k, v in x.items()})
    ref = laws.predict(x)
    for k in f.name_out():
        assert float(got[k]) == pytest.approx(float(np.ravel(ref[k])[0]), rel=1e-12)


def test_plain_expressions_rebuild_exactly_what_casadi_loads(tmp_path):
    x, y = ca.SX.sym("x"), ca.SX.sym("y", ca.Sparsity.lower(3))
    f = ca.Function("f", [x, y], [ca.mtimes(y, y.T) * ca.sin(x) + 2.5, ca.if_else(x > 0, x, -x),
                                  ca.fmin(x, 4) + ca.inf * 0 + ca.DM([1, 2, 3]) * x, ca.SX(2, 2)],
                    ["x", "y"], ["a", "b", "c", "d"], {"cse": True})
    save_function(f, tmp_path / "f.casadi")
    g, ref = load_function(tmp_path / "f.casadi", "test"), ca.Function.load(
        str(tmp_path / "f.casadi"))
    assert g.name_in() == ["x", "y"] and g.name_out() == ["a", "b", "c", "d"]
    args = [ca.DM(0.7), ca.DM(ca.Sparsity.lower(3), np.arange(1.0, 7.0))]
    for a, b in zip(g.call(args), ref.call(args)):
        assert a.sparsity() == b.sparsity()
        assert np.array_equal(np.array(a), np.array(b), equal_nan=True)


def _plain(root):
    x = ca.SX.sym("x")
    path = root / "f.casadi"
    ca.Function("f", [x], [2 * x]).save(str(path))
    return path


def _mx(root):
    a = ca.MX.sym("a")
    ca.Function("f", [a], [2 * a]).save(str(root / "f.casadi"))
    return root / "f.casadi"


def _call(root):
    x, z = ca.SX.sym("x"), ca.SX.sym("z")
    h = ca.Function("h", [z], [z ** 2], {"never_inline": True})
    ca.Function("f", [x], [h(x) + 1]).save(str(root / "f.casadi"))
    return root / "f.casadi"


def _cut(root):
    path = _plain(root)
    path.write_bytes(path.read_bytes()[:-40])
    return path


def _extra(root):
    path = _plain(root)
    path.write_bytes(path.read_bytes() + b"aa")
    return path


def _text(root):
    path = root / "f.casadi"
    path.write_text("import os\n")
    return path


@pytest.mark.parametrize("make, reason", [
    (_mx, "'MXFunction' function"), (_call, "calls another function"), (_cut, "truncated"),
    (_extra, "data after the function"), (_text, "not a casadi.Function.save file")])
def test_anything_but_a_plain_expression_graph_is_refused_in_one_line(tmp_path, make, reason):
    with pytest.raises(ConfigError, match=reason) as e:
        load_function(make(tmp_path), "bearing 'B'.file")
    assert "\n" not in str(e.value) and str(e.value).startswith("bearing 'B'.file: f")


# -- the film-fraction plot --------------------------------------------------------------------
def test_a_flooded_film_has_one_colour_on_every_pad():
    import matplotlib.pyplot as plt
    from matplotlib import colormaps

    from tpjb.fullmodel.config import load_case
    from tpjb.fullmodel.plots import field_figures
    from tpjb.fullmodel.static import solve_static

    result = solve_static(load_case(example("test_rig_5pad_lop.toml")))
    for name, fig, meshes in field_figures(result):
        fig.canvas.draw()  # the colour bar adjusts its scale while drawing
        assert len(meshes) == 5 and len({id(m.norm) for m in meshes}) == 1
        if name == "film_fraction":
            assert all(np.all(m.get_array() == 1.0) for m in meshes)  # fully flooded
            assert (meshes[0].norm.vmin, meshes[0].norm.vmax) == (0.0, 1.0)
            full = np.array(colormaps["Blues"](1.0))
            for m in meshes:
                assert np.array_equal(m.get_facecolors(), np.tile(full, (m.get_array().size, 1)))
        else:  # the colour of a cell is its value's on the shared scale, on every pad
            for m in meshes:
                want = m.cmap(m.norm(np.asarray(m.get_array()).ravel()))
                assert np.allclose(m.get_facecolors(), want)
        plt.close(fig)
