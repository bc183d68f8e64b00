"""Faults on the cluster (issue 32): `tpjb train run --scheduler` with its scheduler, a worker
or the coordinator itself killed at random points, then resumed until the store is whole.

Each round starts a Dask scheduler and one worker (a nanny and its worker process) on this
machine, runs the design into one store, and kills one victim once a random number of new
records are in: the scheduler (SIGKILL), the worker process (SIGKILL: its nanny starts
another and the scheduler reruns the lost task), or the coordinator (SIGKILL or SIGTERM).
Every exit must be 0, 3 or the signal's (-9, 143), with exactly one ``tpjb:`` line on stderr
for 3 and 143 (progress lines aside) and no traceback; no process of the round may be left.
At the end the store must equal, array for array, a clean local run of the same design.

    python benchmarks/fault_kills.py [--kills 20] [--seed 0] [--samples 96]

Prints one line per kill and the counts per victim and exit code; exits 1 on a violation.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SPACE = """[base]
case = "{case}"
[parameters.speed_rpm]
low = 6000.0
high = 12000.0
[parameters.load_N]
low = 1000.0
high = 3000.0
"""
ENV = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
       "PYTHONPATH": str(ROOT)}


def tpjb(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "tpjb", *args], cwd=ROOT, env=ENV,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True, **kw)


def cluster(folder: Path):
    """(scheduler, worker) processes and the scheduler's address."""
    sfile = folder / "scheduler.json"
    sfile.unlink(missing_ok=True)
    quiet = dict(cwd=ROOT, env=ENV, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                 start_new_session=True)
    sched = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_scheduler",
                              "--scheduler-file", str(sfile), "--port", "0",
                              "--dashboard-address", ":0"], **quiet)
    deadline = time.time() + 60
    while not sfile.exists() and time.time() < deadline:
        time.sleep(0.1)
    address = json.loads(sfile.read_text())["address"]
    worker = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", address,
                               "--nworkers", "1", "--nthreads", "1", "--dashboard-address",
                               ":0"], **quiet)
    return sched, worker, address


def stop(*procs) -> None:
    for p in procs:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
        p.wait()


def left_over(pids: list[int]) -> list[int]:
    import psutil

    return [p for p in pids if psutil.pid_exists(p)
            and psutil.Process(p).status() != psutil.STATUS_ZOMBIE]


def family(proc) -> list[int]:
    import psutil

    try:
        return [proc.pid] + [c.pid for c in psutil.Process(proc.pid).children(recursive=True)]
    except psutil.NoSuchProcess:
        return [proc.pid]


def records(store: Path) -> int:
    return len(list((store / "samples").glob("[0-9]*.npz"))) if (store / "samples").is_dir() else 0


def check_exit(code: int, err: str) -> str:
    """'' if the coordinator's exit and stderr are as they must be, else why not."""
    lines = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith("[")]
    if "Traceback" in err:
        return f"a traceback: {err[-400:]}"
    if code not in (0, 3, -9, 143):
        return f"exit {code}"
    ours = [ln for ln in lines if ln.startswith("tpjb: ")]
    if code in (3, 143) and (len(lines) != 1 or len(ours) != 1):
        return f"exit {code} with stderr {lines!r}"
    if code == 0 and lines:
        return f"exit 0 with stderr {lines!r}"
    return ""


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--kills", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--samples", type=int, default=96)
    a = ap.parse_args()
    rng = random.Random(a.seed)
    folder = Path(tempfile.mkdtemp(prefix="tpjb-faults-"))
    (folder / "space.toml").write_text(SPACE.format(
        case=(ROOT / "examples" / "test_rig_5pad_lop.toml").as_posix()))
    design = folder / "d.json"
    for args in (("train", "design", str(folder / "space.toml"), "-n", str(a.samples),
                  "--out", str(design)),
                 ("train", "run", str(design), "--out", str(folder / "clean"), "--workers", "1")):
        p = tpjb(*args)
        out, err = p.communicate()
        assert p.returncode == 0, err.decode()
    store, victims, codes, problems, kills = folder / "st", Counter(), Counter(), [], 0
    while records(store) < a.samples:  # a round per kill, then one to finish
        sched, worker, address = cluster(folder)
        run = tpjb("train", "run", str(design), "--out", str(store), "--scheduler", address)
        pids = family(sched) + family(worker)
        victim = None
        # kills in this round until one ends the run (a killed worker is replaced by its nanny
        # and the run goes on)
        while kills < a.kills and records(store) < a.samples - 2 and victim in (None, "worker"):
            victim = rng.choice(["scheduler", "worker", "coordinator", "coordinator-term"])
            target = records(store) + rng.randint(1, 4)
            while records(store) < target and run.poll() is None:
                time.sleep(0.02)
            pids += family(run) + family(worker)
            if run.poll() is not None:
                break
            if victim == "scheduler":
                os.kill(sched.pid, signal.SIGKILL)
            elif victim == "worker":
                import psutil

                procs = [c for c in psutil.Process(worker.pid).children(recursive=True)
                         if "spawn_main" in " ".join(c.cmdline())]  # not the resource tracker
                os.kill((procs or [psutil.Process(worker.pid)])[0].pid, signal.SIGKILL)
                print(f"kill {kills + 1:3d} worker            (run goes on)  records "
                      f"{records(store):3d}/{a.samples}", flush=True)
            else:
                os.kill(run.pid, signal.SIGTERM if victim.endswith("term") else signal.SIGKILL)
            kills += 1
            victims[victim] += 1
        try:
            out, err = run.communicate(timeout=300)
        except subprocess.TimeoutExpired:
            stop(run)
            out, err = b"", b"hung"
        codes[run.returncode] += 1
        why = check_exit(run.returncode, err.decode())
        said = out.decode().splitlines()[:1] if run.returncode == 0 else []
        print(f"kill {kills:3d} {victim or 'none':17s} exit {run.returncode:4d}  "
              f"records {records(store):3d}/{a.samples}" + (f"  PROBLEM: {why}" if why else "")
              + "".join(f"  ({s})" for s in said), flush=True)
        if why:
            problems.append(why)
        stop(run, worker, sched)
        time.sleep(0.5)
        alive = left_over(pids)
        if alive:
            problems.append(f"processes left: {alive}")
            for pid in alive:
                os.kill(pid, signal.SIGKILL)
    from tpjb.training.store import Store

    x, y = Store(folder / "clean").to_arrays(), Store(store).to_arrays()
    same = np.array_equal(x["index"], y["index"]) and all(
        np.array_equal(x[g][k], y[g][k], equal_nan=True) for g in ("outputs", "fields")
        for k in x[g])
    if not same:
        problems.append("the resumed store differs from the clean run")
    print(f"{kills} kills: {dict(victims)}; exits {dict(codes)}; resumed store "
          f"{'equal to' if same else 'DIFFERENT from'} the clean run; {len(problems)} problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
