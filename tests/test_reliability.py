"""Issue 32's defects, one representative of each kind: the command's exit code, exactly one
``tpjb`` line on stderr and, where a file is involved, nothing read or written outside the
store or past the file's cap."""

import json
import os
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest
from conftest import TEST_RIG

from tpjb.cli import main

ROOT = Path(__file__).resolve().parents[1]
SPACE = {"base": TEST_RIG, "parameters": {"speed_rpm": {"low": 6000.0, "high": 12000.0}}}


def one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("tpjb: "), err
    return err[0]


@pytest.fixture(scope="module")
def store_master(tmp_path_factory):
    """A finished store of 3 samples (and its design file), copied by ``store``."""
    from tpjb.training.design import make_design
    from tpjb.training.runner import run
    from tpjb.training.space import make_space
    from tpjb.training.store import Store

    root = tmp_path_factory.mktemp("master")
    d = make_design(make_space(SPACE), 3, "sobol", seed=0)
    d.save(root / "d.json")
    run(d, Store(root / "st"), workers=1, progress=False)
    return root


@pytest.fixture
def store(store_master, tmp_path):
    shutil.copytree(store_master, tmp_path / "w", symlinks=True)
    return tmp_path / "w" / "st", tmp_path / "w" / "d.json"


@pytest.fixture
def opened(monkeypatch):
    """Every path opened by ``os.open`` (the one safe opener) or ``open`` while a test runs."""
    seen = []
    real_os_open, real_open = os.open, open

    def os_open(path, *a, **k):
        seen.append(Path(path))
        return real_os_open(path, *a, **k)

    def py_open(path, *a, **k):
        if isinstance(path, (str, Path)):
            seen.append(Path(path))
        return real_open(path, *a, **k)

    monkeypatch.setattr(os, "open", os_open)
    monkeypatch.setattr("builtins.open", py_open)
    return seen


# -- item 3: one safe file opener -----------------------------------------------------------
@pytest.mark.parametrize("kind", ["fifo", "dev_zero", "folder"])
@pytest.mark.parametrize("command", ["solve", "laws show", "train run", "validate --data"])
def test_an_input_that_is_no_regular_file_is_refused_in_one_line(tmp_path, capsys, kind, command):
    """A FIFO (which would block a plain read), a link to /dev/zero (which streams forever,
    and whose st_size is 0) or a folder, given as a case TOML, a laws JSON, a design JSON or a
    --data CSV: exit 2, one line naming the file; nothing blocks."""
    path = tmp_path / "input"
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "dev_zero":
        path.symlink_to("/dev/zero")
    else:
        path.mkdir()
    argv = {"solve": ["solve", str(path)], "laws show": ["laws", "show", str(path)],
            "train run": ["train", "run", str(path), "--out", str(tmp_path / "st")],
            "validate --data": ["validate", "flow-rates", "--data", str(path)]}[command]
    assert main(argv) == 2
    line = one_line(capsys)
    assert str(path) in line and ("FIFO" in line or "device" in line or "folder" in line), line
    assert not (tmp_path / "st").exists()


def test_an_input_over_its_cap_is_refused_while_it_streams(tmp_path, capsys, monkeypatch):
    """The cap counts the bytes read, not st_size: a file that grows past it is refused."""
    import tpjb.io

    path = tmp_path / "case.toml"
    path.write_text("# a comment\n" * 200)
    with pytest.raises(tpjb.io.ConfigError, match="larger than 1000 bytes"):
        tpjb.io.read_text(path, "config", 1000)
    reads = []
    real = os.read
    monkeypatch.setattr(os, "read", lambda fd, n: reads.append(n) or real(fd, n))
    with pytest.raises(tpjb.io.ConfigError, match=f"config: {path} is larger than"):
        tpjb.io.read_input(path, "config", 100)
    assert sum(reads) <= 101  # never read past the cap


def test_a_user_input_may_be_a_link_to_a_regular_file(tmp_path, capsys):
    case = tmp_path / "real.toml"
    case.write_text((ROOT / "examples" / "test_rig_5pad_lop.toml").read_text())
    (tmp_path / "link.toml").symlink_to(case)
    from tpjb.io import read_text

    assert read_text(tmp_path / "link.toml", "config") == case.read_text()
    with pytest.raises(Exception, match="symbolic link, refused"):
        read_text(tmp_path / "link.toml", "store record", follow_links=False)


def test_a_store_whose_samples_folder_is_a_link_is_refused(store, tmp_path, capsys):
    """`train run` would write every record into the link's target and delete its `.*.tmp`
    files: refused (exit 2, one line), the target untouched."""
    st, dpath = store
    target = tmp_path / "elsewhere"
    shutil.move(st / "samples", target)
    (target / ".keep.tmp").write_text("not the store's")
    (st / "samples").symlink_to(target)
    before = sorted(p.name for p in target.iterdir())
    for argv in (["train", "run", str(dpath), "--out", str(st), "--workers", "1"],
                 ["train", "status", str(st)]):
        assert main(argv) == 2
        assert "samples is a symbolic link, refused" in one_line(capsys)
    assert sorted(p.name for p in target.iterdir()) == before


@pytest.mark.parametrize("kind", ["outside_link", "fifo", "dev_zero"])
def test_a_record_that_is_a_link_or_special_file_is_refused(store, tmp_path, capsys, opened, kind):
    """`train status`, the resume of `train run` and `rom fit` read no record through a link
    (a record linked out of the store is not read) and never block on a FIFO."""
    st, dpath = store
    rec = st / "samples" / "000001.npz"
    outside = tmp_path / "outside.npz"
    shutil.copy(rec, outside)
    rec.unlink()
    if kind == "outside_link":
        rec.symlink_to(outside)
    elif kind == "fifo":
        os.mkfifo(rec)
    else:
        rec.symlink_to("/dev/zero")
    opened.clear()
    for argv in (["train", "status", str(st)],
                 ["train", "run", str(dpath), "--out", str(st), "--workers", "1"],
                 ["rom", "fit", str(st), "--out", str(tmp_path / "m.npz")]):
        assert main(argv) == 2, argv
        line = one_line(capsys)
        assert str(rec) in line and "refused" in line, line
    assert not {rec, outside, Path("/dev/zero")} & set(opened)
    assert not (tmp_path / "m.npz").exists()


# -- item 2: memory bounded before work (file readers) --------------------------------------
def _model_with(tmp_path, members: dict) -> Path:
    """The bundled reduced model with ``members`` (name -> bytes) added."""
    path = tmp_path / "model.npz"
    shutil.copy(ROOT / "examples" / "gejb200m05_tehd_rom.npz", path)
    with zipfile.ZipFile(path, "a", zipfile.ZIP_DEFLATED) as zf:
        for name, data in members.items():
            zf.writestr(name, data)
    return path


def test_a_model_file_with_an_oversized_member_is_refused_before_inflating(tmp_path, capsys,
                                                                          monkeypatch):
    import tpjb.rom.model_file as mf

    monkeypatch.setattr(mf, "MEMBER_MAX_BYTES", 1 << 20)
    path = _model_with(tmp_path, {"zeros.npy": b"\0" * (4 << 20)})
    inflated = []
    real = zipfile.ZipFile.open
    monkeypatch.setattr(zipfile.ZipFile, "open",
                        lambda self, name, *a, **k: inflated.append(getattr(name, "filename", name))
                        or real(self, name, *a, **k))
    assert main(["rom", "predict", str(path), "--at", "speed_rpm=8000"]) == 2
    line = one_line(capsys)
    assert "'zeros.npy' inflates to 4194304 bytes, over the cap of 1 MiB" in line, line
    assert not inflated


def test_a_model_file_whose_members_inflate_past_the_total_cap_is_refused(tmp_path, capsys,
                                                                        monkeypatch):
    import tpjb.rom.model_file as mf

    monkeypatch.setattr(mf, "TOTAL_MAX_BYTES", 2 << 20)
    path = _model_with(tmp_path, {f"z{i}.npy": b"\0" * (1 << 20) for i in range(3)})
    assert main(["rom", "predict", str(path), "--at", "speed_rpm=8000"]) == 2
    assert "over the cap of 2 MiB" in one_line(capsys)


def test_a_declared_shape_beyond_memory_is_refused(tmp_path, capsys):
    head = np.lib.format.header_data_from_array_1_0(np.zeros(1))
    head["shape"] = (10 ** 7, 10 ** 7)
    import io

    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, head)
    path = _model_with(tmp_path, {"huge.npy": buf.getvalue() + b"\0" * 8})
    assert main(["rom", "predict", str(path), "--at", "speed_rpm=8000"]) == 2
    assert "declares a shape (10000000, 10000000)" in one_line(capsys)


def test_a_deeply_nested_json_header_is_refused(tmp_path, capsys):
    deep = "[" * 10 ** 6 + "]" * 10 ** 6
    path = tmp_path / "model.npz"
    with open(path, "wb") as fh:
        np.savez(fh, header=np.array(deep))
    assert main(["rom", "predict", str(path), "--at", "speed_rpm=8000"]) == 2
    assert "nested deeper than 64 levels" in one_line(capsys)
    laws = tmp_path / "laws.json"
    laws.write_text(deep)
    assert main(["laws", "show", str(laws)]) == 2
    assert "nested too deeply" in one_line(capsys)
    design = tmp_path / "d.json"
    design.write_text(json.dumps({"a": 1})[:-1] + ', "b": ' + deep + "}")
    assert main(["train", "status", str(tmp_path)]) == 2  # no design.json: not a store
    capsys.readouterr()
    assert main(["train", "run", str(design), "--out", str(tmp_path / "st")]) == 2
    assert "nested deeper than" in one_line(capsys)


def _plant(tmp_path, network: str = "", simulate: str = "") -> Path:
    """The bundled test plant with lines added to its [network] and [simulate] tables."""
    from tpjb import examples

    src = examples.path("network_test_plant.toml").read_text()
    src = src.replace("[network]\n", f"[network]\n{network}\n", 1)
    src = src.replace("[simulate]", "[simulate]\n" + simulate, 1) if simulate else src
    cfg = tmp_path / "net.toml"
    cfg.write_text(src)
    return cfg


def _simulate_keys(tmp_path, **keys) -> Path:
    cfg = _plant(tmp_path)
    text = cfg.read_text()
    for k, v in keys.items():
        text = text.replace(f"\n{k} = ", f"\n{k} = {v}\n# was: ", 1) if f"\n{k} = " in text \
            else text.replace("[simulate]", f"[simulate]\n{k} = {v}", 1)
    cfg.write_text(text)
    return cfg


def test_a_network_output_grid_beyond_the_cap_is_refused_before_any_work(tmp_path, capsys,
                                                                        monkeypatch):
    from tpjb.surrogates.network.network import Network

    monkeypatch.setattr(Network, "solve", lambda *a, **k: pytest.fail("solved first"))
    # a horizon and step inside their keys' ranges, whose grid is still beyond the cap
    cfg = _simulate_keys(tmp_path, t_end_s="1e6", dt_s="1e-3")
    assert main(["network", "simulate", str(cfg)]) == 2
    assert "are 1e+09 output times, more than 2e+05" in one_line(capsys)


def test_a_plant_with_no_pump_running_is_no_solution_not_a_state_of_boiling_oil(tmp_path,
                                                                                  capsys):
    """The TEHD laws plant with both pumps stopped: the equations still have a root, with the
    oil's properties held at the edge of their range (the drain above 2000 C, the bearings
    fed backwards). That is no oil at all: exit 3, one line naming the hottest node and the
    cause, never an answer with warnings."""
    import re

    from tpjb import examples

    text = examples.path("network_test_plant_laws.toml").read_text()
    text = text.replace("rated_speed_rpm = 2950.0           # ASSUMED 2-pole asynchronous motor",
                        "rated_speed_rpm = 2950.0\nspeed_rpm = 0.0", 1)
    for name in ("gejb200m05_tehd_laws.json", "gejb200m05_step1_tehd.toml"):
        text = text.replace(f'"{name}"', json.dumps(str(examples.path(name))))
    cfg = tmp_path / "no_pump.toml"
    cfg.write_text(text)
    assert main(["network", "solve", str(cfg)]) == 3
    line = one_line(capsys)
    assert re.search(r"case 'design': no physical steady state: node '\w+' at [\d.]+ C, "
                     r"outside the oil's property range \[-30, 250\] C", line), line
    assert "no pump runs in this case (pump_A, pump_B at 0 rpm)" in line, line


def test_rotor_modes_are_bounded_by_the_rotors_degrees_of_freedom(tmp_path, capsys):
    from conftest import disk_rotor_file

    cfg = disk_rotor_file(tmp_path, "n_speeds = 3")
    for bad in ("1000000000000", "0", "-2"):
        assert main(["rotor", str(cfg), "--modes", bad]) == 2
        assert "--modes: must be an integer in [1, 44]" in one_line(capsys)
    assert main(["rotor", str(cfg), "--modes", "44", "--json"]) == 0
    cb = json.loads(capsys.readouterr().out)["campbell"]
    ld = np.array(cb["log_decrement"], dtype=float)  # null -> nan: a mode not present there
    f = np.array(cb["frequency_rad_s"], dtype=float)
    assert ld.shape == (3, 44) and not np.any(f == 0.0) and not np.any(ld == 0.0)
    assert main(["rotor", str(cfg)]) == 0
    out = capsys.readouterr().out
    assert "smallest log decrement 0.000" not in out


# -- item 1: budgets that bound the whole command -------------------------------------------
MARGIN_S = 0.5  # interpreter start, imports and the result's printing, on top of the budget


def test_a_network_simulation_ends_within_its_budget(tmp_path, capsys):
    """Each IDAS call takes only the steps that the budget left pays for (at the step rate
    measured so far): the budget bounds the integration, not just the gaps between calls."""
    import time

    cfg = _simulate_keys(tmp_path, t_end_s="1900.0", rtol="1e-10")
    text = cfg.read_text().replace("[network]\n", "[network]\nmax_time_s = 1.0\n", 1)
    cfg.write_text(text)
    t0 = time.perf_counter()
    assert main(["network", "simulate", str(cfg)]) == 3
    wall = time.perf_counter() - t0
    line = one_line(capsys)
    assert "stopped at the wall-time budget of 1 s ([network] max_time_s)" in line, line
    assert wall < 1.0 * 1.1 + MARGIN_S, wall


def test_a_network_tolerance_below_what_idas_can_meet_is_refused(tmp_path, capsys):
    cfg = _simulate_keys(tmp_path, rtol="1e-300")
    assert main(["network", "simulate", str(cfg)]) == 2
    assert "simulate.rtol: must be >= 1e-14" in one_line(capsys)


# -- item 6: one line per failure ----------------------------------------------------------
def test_sigterm_stops_a_run_like_ctrl_c_with_its_own_line_and_exit_143(tmp_path):
    """`kill PID` of `tpjb train run`: the finished records kept, exit 143, one tpjb line on
    stderr (no traceback, no resource_tracker warning), and a resume has only the rest to
    compute."""
    import signal
    from test_training import _run_in_background

    from tpjb.training.runner import pending

    design, store, proc = _run_in_background(tmp_path, seed=5)
    os.kill(proc.pid, signal.SIGTERM)
    out, err = proc.communicate(timeout=120)
    lines = [ln for ln in err.decode().splitlines() if not ln.startswith("[")]  # progress
    assert proc.returncode == 143, (out, err)
    assert lines == ["tpjb: stopped: terminated (SIGTERM): finished samples are kept"], err
    kept = store.indices()
    assert 6 <= len(kept) < 128
    assert all(r["status"] == "ok" for r in store.records())
    assert pending(design, store) == sorted(set(range(128)) - set(kept))


def test_numpy_noise_is_held_back_on_a_failure(tmp_path, capsys, monkeypatch):
    """A command that fails after numpy warned (overflow far from the answer) prints its one
    line; the same warning on a success is printed once, as a tpjb line."""
    import warnings

    import tpjb.cli.examples as ex

    def noisy(fail):
        def run(args):
            for _ in range(5):
                warnings.warn("overflow encountered in exp", RuntimeWarning)
            if fail:
                from tpjb.errors import ConvergenceError

                raise ConvergenceError("no equilibrium (last residual 1e3)")
            return 0
        return run

    real = ex.register
    for fail, code, want in ((True, 3, ["tpjb: no solution: no equilibrium (last residual 1e3)"]),
                             (False, 0, ["tpjb: warning: overflow encountered in exp"])):
        monkeypatch.setattr(ex, "register", lambda p, f=fail: (real(p), p.set_defaults(run=noisy(f))))
        assert main(["examples"]) == code
        assert capsys.readouterr().err.strip().splitlines() == want


@pytest.mark.parametrize("where, line, option", [
    ("transient.t_end_s", "t_end_s = 1e-300", []),
    ("transient.initial_step_s", "initial_step_s = 1e-300", []),
    ("transient.max_step_s", "max_step_s = 1e-300", []),
    ("--t-end", "", ["--t-end", "1e-300"])])
def test_a_thermal_transient_of_a_step_below_its_resolution_names_the_users_key(
        tmp_path, capsys, where, line, option):
    """Admitted before, these ended naming an internal variable ("T_C: must be finite and in
    (-50, 300) degC"): the journal's capacity per step overflowed the heat balance."""
    from tpjb import examples

    cfg = tmp_path / "cold.toml"
    cfg.write_text(examples.path("test_rig_tehd.toml").read_text()
                   + f'\n[transient]\nstart = "cold"\n{line}\n')
    assert main(["transient", str(cfg), *option]) == 2
    assert one_line(capsys) == (f"tpjb: error: {where}: must be >= 1e-06 s in a thermal "
                                "transient (start = 'cold'), got 1e-300")


@pytest.mark.parametrize("argv, message", [
    (["rotor", "r.toml", "--modes", "1e12"],
     "argument --modes: invalid int value: '1e12' (see `tpjb rotor --help`)"),
    (["solve"], "the following arguments are required: CONFIG.toml (see `tpjb solve --help`)"),
    (["network", "solve", "a.toml", "b.toml"],
     "unrecognized arguments: b.toml (see `tpjb --help`)")])
def test_a_misused_option_is_bad_input_in_one_line(capsys, argv, message):
    """argparse's own errors take the CLI's shape too: no usage block, one line, exit 2."""
    assert main(argv) == 2
    assert one_line(capsys) == f"tpjb: error: {message}"


def test_a_transient_stopped_early_prints_its_one_line(tmp_path, capsys):
    from test_budgets import _step1_transient
    from conftest import transient_cli

    code, _ = transient_cli(tmp_path, _step1_transient(max_steps=3))
    assert code == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert err[0].startswith("wrote ") and len(err) == 2  # the series up to there, kept
    assert err[1].startswith("tpjb: no solution: transient: stopped at the step budget of 3 "
                             "steps")


def test_a_rotor_sweep_on_full_model_bearings_ends_within_its_budget(tmp_path, capsys):
    """2000 speeds of the test rig's full-model bearings (minutes) under [analysis]
    max_time_s = 0.5: exit 3, one line naming the budget, within the budget plus the
    rotor's set-up (two static solves for the reactions) and the margin."""
    import time

    for name in ("test_rig_rotor.toml", "test_rig_5pad_lop.toml"):
        shutil.copy(ROOT / "examples" / name, tmp_path / name)
    cfg = tmp_path / "test_rig_rotor.toml"
    cfg.write_text(cfg.read_text().replace("n_speeds = 22", "n_speeds = 2000\nmax_time_s = 0.5"))
    t0 = time.perf_counter()
    assert main(["rotor", str(cfg), "--unbalance"]) == 3
    wall = time.perf_counter() - t0
    assert "stopped at the wall-time budget of 0.5 s ([analysis] max_time_s)" in one_line(capsys)
    assert wall < 0.5 * 1.1 + MARGIN_S + 1.5, wall  # 1.5 s: the set-up's static solves


# -- item 5: cluster faults as results -------------------------------------------------------
@pytest.fixture
def dask_cluster():
    import contextlib

    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                       dashboard_address=None)
    yield cluster
    with contextlib.suppress(Exception):  # its scheduler may be gone: do not wait on it
        cluster.sync(cluster.workers[0].close, timeout=1, executor_wait=False)
    with contextlib.suppress(Exception):
        cluster.close(timeout=1)


def test_a_lost_scheduler_ends_the_run_with_exit_3_and_one_line(tmp_path, capsys, monkeypatch,
                                                                 dask_cluster):
    """The scheduler dies after the third record: exit 3, one tpjb line (no traceback, none
    of Dask's log lines), the finished records kept, and a rerun on a cluster resumes."""
    from tpjb.training.design import make_design
    from tpjb.training.space import make_space
    from tpjb.training.store import Store

    d = make_design(make_space(SPACE), 12, "sobol", seed=0)
    dpath = d.save(tmp_path / "d.json")
    real, n = Store.write, []

    def write(self, rec):
        n.append(rec["index"])
        if len(n) == 3:
            dask_cluster.sync(dask_cluster.scheduler.close)
        return real(self, rec)

    monkeypatch.setattr(Store, "write", write)
    address = dask_cluster.scheduler_address
    argv = ["train", "run", str(dpath), "--out", str(tmp_path / "st"), "--scheduler", address]
    assert main(argv) == 3
    err = [ln for ln in capsys.readouterr().err.splitlines() if not ln.startswith("[")]
    assert err == [f"tpjb: stopped: the scheduler at {address} was lost after 3 of 12 runs; "
                   "the 3 finished runs are kept; rerun to resume"], err
    assert len(Store(tmp_path / "st").indices()) == 3


def test_refine_with_its_scheduler_lost_during_a_fit_is_exit_3_and_one_line(
        tmp_path, capsys, monkeypatch, dask_cluster):
    """`network refine --scheduler`: the scheduler dies during the first fit, so that the next
    batch finds none: exit 3 and one tpjb line, as a scheduler lost during a batch (not exit 2,
    as one unreachable at the start), the finished runs kept; a rerun resumes from them."""
    import distributed

    import tpjb.workflows.refine as refine
    from test_refine import STEP1, plant_files
    from tpjb.training.store import Store

    case = tmp_path / "step1_coarse.toml"
    case.write_text(STEP1.read_text() + "\n[solver]\nn_theta = 12\nn_z = 4\n")
    net_file, space_file = plant_files(tmp_path, case)
    real_fit, real_client = refine.fit_and_verify, distributed.Client

    def fit_and_verify(*args):
        out = real_fit(*args)
        dask_cluster.sync(dask_cluster.scheduler.close)
        return out

    monkeypatch.setattr(refine, "fit_and_verify", fit_and_verify)
    # the connection refused for real, given up on after 1 s instead of 10
    monkeypatch.setattr(distributed, "Client", lambda address, timeout: real_client(
        address, timeout="1s"))
    address, store = dask_cluster.scheduler_address, tmp_path / "st"
    argv = ["network", "refine", str(net_file), "--space", str(space_file), "--store",
            str(store), "--start", "12", "--budget", "16", "--per-iteration", "4"]
    assert main([*argv, "--scheduler", address]) == 3
    err = [ln for ln in capsys.readouterr().err.splitlines() if not ln.startswith("[")]
    assert err == [f"tpjb: refine stopped: the scheduler at {address} was lost after 12 of 16 "
                   "runs; the 12 finished runs are kept; rerun to resume"], err
    assert len(Store(store).indices()) == 12
    monkeypatch.setattr(refine, "fit_and_verify", real_fit)
    assert main([*argv, "--workers", "1"]) == 4   # resumed: the budget of 16 spent
    assert len(Store(store).indices()) == 16


def test_a_sigterm_inside_a_casadi_solver_is_held_until_it_returns():
    """CasADi takes what a signal handler raises inside its solvers for a failure (IPOPT ends
    not converged, the rootfinder raises a RuntimeError): held by ``interruptible``, the
    SIGTERM that arrives in IPOPT's third evaluation reaches the CLI's handler once the solve
    has converged, and ends the command as terminated."""
    import signal

    import casadi as ca

    from tpjb.errors import Terminated
    from tpjb.interrupts import interruptible

    class Signalling(ca.Callback):
        """(x - 2)^2, SIGTERM sent to this process in its third evaluation."""

        def __init__(self):
            ca.Callback.__init__(self)
            self.calls = 0
            self.construct("signalling", {"enable_fd": True})

        def eval(self, arg):
            self.calls += 1
            if self.calls == 3:
                signal.raise_signal(signal.SIGTERM)
            return [(arg[0] - 2.0) ** 2]

    f, x = Signalling(), ca.MX.sym("x")
    solver = ca.nlpsol("s", "ipopt", {"x": x, "f": f(x)}, {
        "ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
        "ipopt.hessian_approximation": "limited-memory"})

    def terminate(signum, frame):
        raise Terminated()

    old = signal.signal(signal.SIGTERM, terminate)
    try:
        with pytest.raises(Terminated):
            with interruptible():
                sol = solver(x0=0.0)
                stats = solver.stats()
    finally:
        signal.signal(signal.SIGTERM, old)
    assert f.calls > 3 and stats["success"] and float(sol["x"]) == pytest.approx(2.0)
    assert signal.getsignal(signal.SIGTERM) is old


def test_no_scheduler_is_exit_2_and_creates_nothing(tmp_path, capsys, monkeypatch):
    import distributed

    def refused(address, timeout=None):
        raise OSError(f"Timed out trying to connect to {address} after 10 s")

    monkeypatch.setattr(distributed, "Client", refused)
    from tpjb.training.design import make_design
    from tpjb.training.space import make_space

    dpath = make_design(make_space(SPACE), 2, "sobol", seed=0).save(tmp_path / "d.json")
    out = tmp_path / "new" / "st"
    assert main(["train", "run", str(dpath), "--out", str(out), "--scheduler",
                 "tcp://127.0.0.1:9"]) == 2
    assert "--scheduler: cannot reach a Dask scheduler at 'tcp://127.0.0.1:9'" in one_line(capsys)
    assert not (tmp_path / "new").exists()


def _cluster_run(tmp_path, monkeypatch, dask_cluster, evaluate):
    from tpjb.training import runner
    from tpjb.training.design import make_design
    from tpjb.training.space import make_space

    monkeypatch.setattr(runner, "evaluate", evaluate)  # the workers are threads here
    dpath = make_design(make_space(SPACE), 6, "sobol", seed=0).save(tmp_path / "d.json")
    return main(["train", "run", str(dpath), "--out", str(tmp_path / "st"), "--scheduler",
                 dask_cluster.scheduler_address])


def test_a_task_that_failed_on_its_worker_is_rerun_and_counted(tmp_path, capsys, monkeypatch,
                                                               dask_cluster):
    from tpjb.training import runner

    real, tries = runner.evaluate, []

    def flaky(space_json, index, values):
        tries.append(index)
        if index == 4 and tries.count(4) == 1:
            raise MemoryError("the worker ran out of memory")  # outside evaluate's records
        return real(space_json, index, values)

    assert _cluster_run(tmp_path, monkeypatch, dask_cluster, flaky) == 0
    assert "computed 6 samples (1 task(s) rerun by Dask" in capsys.readouterr().out


def test_a_killed_worker_ends_the_run_with_exit_3_and_one_line(tmp_path, capsys, monkeypatch,
                                                               dask_cluster):
    from distributed import KilledWorker

    from tpjb.training import runner

    real = runner.evaluate

    def deadly(space_json, index, values):
        if index == 4:
            from types import SimpleNamespace

            raise KilledWorker(task="evaluate-4", allowed_failures=3,
                               last_worker=SimpleNamespace(address="tcp://10.0.0.9:4000"))
        return real(space_json, index, values)

    assert _cluster_run(tmp_path, monkeypatch, dask_cluster, deadly) == 3
    err = [ln for ln in capsys.readouterr().err.splitlines() if not ln.startswith("[")]
    assert len(err) == 1 and err[0].startswith("tpjb: stopped: a task was lost with every "
                                               "worker that ran it (Dask's KilledWorker"), err
    assert err[0].endswith("finished runs are kept; rerun to resume")


def test_a_transient_ends_within_its_budget_with_its_post_processing(tmp_path, capsys):
    """An orbit transient of 10 s (minutes) under [transient] max_time_s = 1: the films of
    the kept steps, solved again for the series, fit in the budget too. The margin is the
    command's set-up before the integration (the bearing built, its first Jacobian), measured
    on the same case stopped after one step."""
    import time

    from test_budgets import _step1_transient
    from conftest import transient_cli

    orbit = dict(t_end_s=10.0, journal="orbit", orbit_center_m=[0.0, -2e-5],
                 orbit_amplitude_m=[1e-5, 1e-5], orbit_frequency_Hz=100.0)
    t0 = time.perf_counter()
    assert transient_cli(tmp_path, _step1_transient(max_steps=1, **orbit))[0] == 3
    setup = time.perf_counter() - t0
    capsys.readouterr()
    t0 = time.perf_counter()
    code, _ = transient_cli(tmp_path, _step1_transient(max_time_s=1.0, **orbit))
    wall = time.perf_counter() - t0
    assert code == 3
    cap = capsys.readouterr()
    err = cap.err.strip().splitlines()
    assert "stopped at the wall-time budget of 1 s ([transient] max_time_s)" in err[-1]
    assert wall < 1.0 * 1.1 + setup, (wall, setup, cap.out.splitlines()[0])


def test_a_model_file_of_millions_of_entries_is_refused_before_its_directory_is_read(
        tmp_path, capsys, monkeypatch):
    path = _model_with(tmp_path, {f"e{i}.npy": b"" for i in range(20)})
    import tpjb.rom.model_file as mf

    monkeypatch.setattr(mf, "MAX_ENTRIES", 100)
    monkeypatch.setattr(zipfile.ZipFile, "__init__", lambda *a, **k: pytest.fail("parsed"))
    assert main(["rom", "predict", str(path), "--at", "speed_rpm=8000"]) == 2
    assert "declares 108 entries, more than the 100" in one_line(capsys)
