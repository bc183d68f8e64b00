"""Training data: reproducible, space-filling designs; a crash-safe store; local and Dask runs."""

import hashlib
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from conftest import TEST_RIG, case_dict
from scipy.stats import qmc

from tpjb.cli import main
from tpjb.training.design import design_from_csv, extend, load_design, make_design
from tpjb.training.runner import run
from tpjb.training.space import make_space
from tpjb.training.store import Store

BASE = case_dict(TEST_RIG, solver={"n_theta": 12, "n_z": 4})
SPACE = {"base": BASE,
         "parameters": {"speed_rpm": {"low": 6000.0, "high": 16000.0, "scale": "log"},
                        "load_N": {"low": 1000.0, "high": 4000.0},
                        "supply_temperature_C": {"low": 35.0, "high": 60.0},
                        "preload": {"low": 0.2, "high": 0.5}}}


def test_designs_are_reproducible_and_space_filling():
    space = make_space(SPACE)
    a, b = make_design(space, 128, "sobol", seed=3), make_design(space, 128, "sobol", seed=3)
    assert np.array_equal(a.points, b.points)
    assert not np.array_equal(a.points, make_design(space, 128, "sobol", seed=4).points)
    lhs = [qmc.discrepancy(make_design(space, 128, "lhs", seed=s).unit) for s in range(5)]
    rnd = [qmc.discrepancy(np.random.default_rng(s).random((128, 4))) for s in range(5)]
    assert qmc.discrepancy(a.unit) < min(lhs) and max(lhs) < min(rnd)
    # physical bounds and log scale: the median speed of a log axis is the geometric mean
    sp = a.points[:, 0]
    assert sp.min() >= 6000 and sp.max() <= 16000
    assert np.median(sp) == pytest.approx(np.sqrt(6000 * 16000), rel=0.05)


def test_extension_keeps_the_earlier_points(tmp_path):
    space = make_space(SPACE)
    for method in ("sobol", "lhs"):
        d = make_design(space, 16, method, seed=1)
        e = extend(d, 16)
        assert len(e) == 32 and np.array_equal(e.points[:16], d.points)
        assert not np.any(np.all(e.unit[16:, None] == e.unit[None, :16], axis=2))
    sob = extend(make_design(space, 16, "sobol", seed=1), 16)
    np.testing.assert_array_equal(sob.unit, make_design(space, 32, "sobol", seed=1).unit)
    path = sob.save(tmp_path / "d.json")
    np.testing.assert_array_equal(load_design(path).points, sob.points)
    g = make_design(space, 1, "grid", levels=3)
    assert len(g) == 81 and {6000.0, 16000.0} <= set(np.round(g.points[:, 0], 6))
    csv = tmp_path / "p.csv"
    csv.write_text("speed_rpm,load_N,supply_temperature_C,preload\n8000,2000,40,0.3\n")
    assert design_from_csv(space, csv).samples() == [
        {"speed_rpm": 8000.0, "load_N": 2000.0, "supply_temperature_C": 40.0, "preload": 0.3}]


@pytest.mark.parametrize("edit, what", [
    (lambda d: d.pop("space"), "missing key(s) space"),
    (lambda d: d.update(points=d["points"][:-1]), "same number of rows"),
    (lambda d: d["unit"][0].__setitem__(0, float("nan")), "unit: must be finite"),
    (lambda d: d["points"][1].pop(), "points: must be a list of rows"),
    (lambda d: d.update(points=[row[:3] for row in d["points"]]), "points: must be rows of 4"),
    (lambda d: d["space"]["parameters"]["load_N"].__setitem__("high", 5000.0), "space_hash"),
    (lambda d: d.update(method="magic"), "method: must be one of"),
    (lambda d: d.update(seed="0"), "seed: must be an integer"),
])
def test_a_damaged_design_file_is_one_line_exit_2(tmp_path, capsys, edit, what):
    d = make_design(make_space(SPACE), 4, "sobol", seed=0).to_dict()
    edit(d)
    path = tmp_path / "d.json"
    path.write_text(json.dumps(d))
    for argv in (["train", "run", str(path), "--out", str(tmp_path / "st")],
                 ["train", "extend", str(path), "-n", "4"]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert what in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "st").exists()


def test_a_folder_given_as_a_file_is_one_line_exit_2(tmp_path, capsys):
    assert main(["solve", str(tmp_path)]) == 2
    assert main(["train", "run", str(tmp_path), "--out", str(tmp_path / "st")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all("is a folder" in line for line in err)


def test_failed_samples_are_recorded_with_their_error_and_provenance(tmp_path):
    sp = json.loads(json.dumps(SPACE))
    sp["parameters"]["load_N"] = {"low": 1e3, "high": 1e8, "scale": "log"}  # the top overloads
    space = make_space(sp)
    d = make_design(space, 8, "sobol", seed=0)
    store = Store(tmp_path / "st")
    summary = run(d, store, workers=1, progress=False)
    assert summary["computed"] == 8 and not summary["stopped"]
    st = store.status()
    assert st["ok"] + st["failed"] == 8 and st["failed"] >= 1 and st["pending"] == 0
    for rec in store.records():
        assert rec["provenance"]["version"] and rec["provenance"]["git_revision"]
        assert rec["config_hash"] == space.hash() and rec["solver"]["n_theta"] == 12
        if rec["status"] == "failed":
            assert rec["error"] and "Traceback" in rec["traceback"]
            assert rec["inputs"]["load_N"] > 1e5
        else:
            assert rec["fields"]["pressure_Pa"].shape == (5, 12, 4)
            assert rec["outputs"]["Kyy_N_m"] > 0
    arr = store.to_arrays()
    assert arr["inputs"].shape == (st["ok"], 4) and arr["fields"]["pressure_Pa"].shape[0] == st["ok"]
    df = store.to_pandas()
    assert len(df) == 8 and set(df["status"]) == {"ok", "failed"} and "pad_tilt_rad_5" in df
    # a rerun computes nothing, unless the failed ones are asked for
    assert run(d, store, workers=1, progress=False)["computed"] == 0
    assert run(d, store, workers=1, progress=False, retry_failed=True)["computed"] == st["failed"]


def _digests(store):
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest()
            for p in store.samples_dir.glob("[0-9]*.npz")}


def _run_in_background(tmp_path, seed):
    """`tpjb train run` of 128 samples on 2 workers in its own session, returned once six
    records exist (so that it can be killed or interrupted mid-run)."""
    design = make_design(make_space(SPACE), 128, "sobol", seed=seed)
    path = design.save(tmp_path / "d.json")
    store = Store(tmp_path / "st")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    # SIGINT at its default disposition, as on a terminal: a shell starting the test suite in
    # the background (`cmd &`) passes SIGINT on as ignored, and Python then never sees Ctrl-C
    proc = subprocess.Popen([sys.executable, "-m", "tpjb", "train", "run", str(path),
                             "--out", str(store.path), "--workers", "2"], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.time() + 120
    while len(store.indices()) < 6 and time.time() < deadline and proc.poll() is None:
        time.sleep(0.05)
    assert proc.poll() is None, f"the run ended too early: {proc.communicate()}"
    return design, store, proc


@pytest.mark.parametrize("victim", ["worker", "coordinator"])
def test_resume_after_a_kill_recomputes_nothing_finished_and_loses_nothing(tmp_path, victim):
    psutil = pytest.importorskip("psutil")
    design, store, proc = _run_in_background(tmp_path, seed=2)
    parent = psutil.Process(proc.pid)
    if victim == "worker":
        workers = [c for c in parent.children(recursive=True) if "spawn" in " ".join(c.cmdline())]
        os.kill(workers[0].pid, signal.SIGKILL)
        out, _ = proc.communicate(timeout=120)
        assert proc.returncode == 3 and b"worker process died" in out
    else:
        kids = parent.children(recursive=True)
        names = [" ".join(k.cmdline()) for k in kids]
        assert sum("spawn_main" in n for n in names) == 2 and any("resource_tracker" in n for n in names)
        os.kill(proc.pid, signal.SIGKILL)
        t0 = time.time()
        # within 5 s no worker, nor the resource tracker, is left, and so nothing holds the
        # killed run's stdout open (communicate returns)
        proc.communicate(timeout=5)
        while _alive(psutil, kids) and time.time() < t0 + 5:
            time.sleep(0.1)
        assert not _alive(psutil, kids), _alive(psutil, kids)
    before = _digests(store)
    assert 6 <= len(before) < 128
    assert all(rec["status"] == "ok" for rec in store.records())  # every record is whole
    summary = run(design, store, workers=2, progress=False)
    assert not list(store.samples_dir.glob(".*"))  # a killed writer's leftovers go
    assert summary["computed"] == 128 - len(before) and not summary["stopped"]
    after = _digests(store)
    assert len(after) == 128 and all(after[k] == v for k, v in before.items())
    assert store.status()["ok"] == 128


def _alive(psutil, procs):
    alive = []
    for p in procs:
        try:
            if p.is_running() and p.status() != psutil.STATUS_ZOMBIE:
                alive.append(p)
        except psutil.NoSuchProcess:
            pass
    return alive


def test_local_cluster_gives_bit_identical_results(tmp_path):
    distributed = pytest.importorskip("distributed")
    space = make_space(SPACE)
    design = make_design(space, 6, "lhs", seed=5)
    local = Store(tmp_path / "local")
    run(design, local, workers=2, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        dask = Store(tmp_path / "dask")
        run(design, dask, scheduler=cluster.scheduler_address, progress=False)
    a, b = local.to_arrays(), dask.to_arrays()
    assert np.array_equal(a["index"], b["index"]) and len(a["index"]) == 6
    for group in ("outputs", "fields"):
        for k in a[group]:
            assert np.array_equal(a[group][k], b[group][k], equal_nan=True), k


def test_cli_design_run_status(tmp_path, capsys):
    space = tmp_path / "space.toml"
    lines = []
    for sec, table in BASE.items():
        lines.append(f"[base.{sec}]")
        lines += [f"{k} = {json.dumps(v)}" for k, v in table.items()]
    lines += ["[parameters.speed_rpm]", "low = 6000.0", "high = 12000.0"]
    space.write_text("\n".join(lines))
    design = tmp_path / "d.json"
    assert main(["train", "design", str(space), "-n", "3", "--out", str(design)]) == 0
    assert main(["train", "run", str(design), "--out", str(tmp_path / "st"), "--workers", "1"]) == 0
    capsys.readouterr()
    assert main(["train", "status", str(tmp_path / "st"), "--json"]) == 0
    st = json.loads(capsys.readouterr().out)
    assert (st["ok"], st["failed"], st["pending"]) == (3, 0, 0)
    space.write_text(space.read_text().replace("speed_rpm]", "spin_rpm]"))
    assert main(["train", "design", str(space), "-n", "3", "--out", str(design)]) == 2
    err = capsys.readouterr().err
    assert "spin_rpm" in err and "speed_rpm" in err and len(err.strip().splitlines()) == 1


def test_bundled_example_space_runs_end_to_end(tmp_path, capsys):
    from pathlib import Path

    space = Path(__file__).resolve().parents[1] / "examples" / "test_rig_space.toml"
    design = tmp_path / "d.json"
    assert main(["train", "design", str(space), "-n", "4", "--out", str(design)]) == 0
    assert main(["train", "run", str(design), "--out", str(tmp_path / "st"), "--workers", "2"]) == 0
    capsys.readouterr()
    assert main(["train", "status", str(tmp_path / "st"), "--json"]) == 0
    st = json.loads(capsys.readouterr().out)
    assert (st["ok"], st["failed"], st["pending"]) == (4, 0, 0)
    arr = Store(tmp_path / "st").to_arrays()
    # the example varies the supply pressure: the supply flow follows it
    k = arr["names"].index("supply_pressure_Pa")
    order = np.argsort(arr["inputs"][:, k])
    q = arr["outputs"]["supply_flow_m3_s"][order]
    assert np.all(q > 0) and q[-1] > q[0]


def test_sommerfeld_number_as_a_design_parameter_sets_the_load():
    sp = json.loads(json.dumps(SPACE))
    del sp["parameters"]["load_N"]
    sp["parameters"]["sommerfeld_number"] = {"low": 0.1, "high": 2.0, "scale": "log"}
    space = make_space(sp)
    d = make_design(space, 4, "sobol", seed=0)
    from tpjb.training.runner import evaluate

    for i, values in enumerate(d.samples()):
        rec = evaluate(json.dumps(space.to_dict(), sort_keys=True), i, values)
        assert rec["status"] == "ok"
        # S of the solved load: equal within the Newton tolerance on the force (1e-9 relative)
        assert rec["outputs"]["sommerfeld_number"] == pytest.approx(values["sommerfeld_number"],
                                                                    rel=1e-7)


def test_ctrl_c_stops_cleanly_and_keeps_finished_samples(tmp_path, capsys):
    design, store, proc = _run_in_background(tmp_path, seed=7)
    # meanwhile a second run into the store is refused, naming the first
    assert main(["train", "run", str(tmp_path / "d.json"), "--out", str(store.path)]) == 2
    err = capsys.readouterr().err.strip()
    assert f"is in use by another run (pid {proc.pid} on host" in err and "\n" not in err
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C reaches the whole foreground process group
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130 and b"interrupted" in out, (out, err)
    kept = store.indices()
    assert 6 <= len(kept) < 128 and all(r["status"] == "ok" for r in store.records())
    assert run(design, store, workers=2, progress=False)["computed"] == 128 - len(kept)
