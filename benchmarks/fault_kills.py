"""Faults on the cluster (issue 32): `tpjb train run --scheduler` and `tpjb network refine
--scheduler` with their scheduler, a worker or the coordinator itself killed at random points,
then resumed (the same command rerun) until the command finishes.

Each round starts a Dask scheduler and one worker (a nanny and its worker process) on this
machine, runs the command into one store, and kills one victim at a random point: the
scheduler (SIGKILL), the worker process (SIGKILL: its nanny starts another and the scheduler
reruns the lost task; the command goes on, and the round kills again), or the coordinator
(SIGKILL or SIGTERM).

* ``train``: a 96-sample design of the test rig (``examples/test_rig_5pad_lop.toml``); a
  kill comes once 1 to 4 new records are in.
* ``refine``: the test plant on the isothermal Step-1 laws, its bearings' full-model case on
  a coarse 12 x 4 mesh (a run takes about 0.1 s; the plant of tests/test_refine.py), K and C
  held to 0.1 %: from 12 Sobol runs, 4 new runs an iteration, it is confirmed after 6
  iterations at 32 runs. Its events are the new records and the rewrites of the laws file
  (one an iteration, after the fit): a kill comes 0 to 1 s after 1 to 3 new events, so that
  it falls in a batch of runs as well as in a fit, an optimisation or a verification.

Every exit must be 0, 3 or the signal's (-9, 143; 143 where the round ended with SIGTERM),
with exactly one ``tpjb:`` line on stderr for 3 and 143 (progress lines aside) and no
traceback; no process of a round may be left.
Once a command exits 0 its store must equal, array for array (the design's points, the
indices, inputs, outputs and fields), a clean local run of the same command, and for
``refine`` its laws file must equal the clean run's (the whole JSON: the two stores have the
same folder name; its provenance also names the checkout's git revision, so a tree changed
during the run reads as a difference). Where a command finished with fewer kills than asked,
it starts again on a new store (a pass).

    python benchmarks/fault_kills.py [--command train|refine|both] [--kills 20] [--seed 0]
                                     [--samples 96]

Prints one line per kill and, per command, the counts per victim and exit code; exits 1 on a
violation.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import re
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
TRAIN_SPACE = """[base]
case = "{case}"
[parameters.speed_rpm]
low = 6000.0
high = 12000.0
[parameters.load_N]
low = 1000.0
high = 3000.0
"""
REFINE_SPACE = """[base]
case = {case}
[parameters.supply_pressure_Pa]
low = 3.0e5
high = 1.2e6
[parameters.supply_temperature_C]
low = 40.0
high = 70.0
"""
REFINE_ARGS = ("--start", "12", "--per-iteration", "4", "--budget", "60")
ENV = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1",
       "PYTHONPATH": str(ROOT)}
HANG_S = 300   # a coordinator still running after this long has hung
VICTIMS = ["scheduler", "worker", "coordinator", "coordinator-term"]


def tpjb(*args, **kw):
    return subprocess.Popen([sys.executable, "-m", "tpjb", *args], cwd=ROOT, env=ENV,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True, **kw)


def clean(*args) -> None:
    p = tpjb(*args)
    out, err = p.communicate()
    assert p.returncode == 0, err.decode()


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
        return f"exit {code} with stderr {lines[-1:]!r}"
    ours = [ln for ln in lines if ln.startswith("tpjb: ")]
    if code in (3, 143) and (len(lines) != 1 or len(ours) != 1):
        return f"exit {code} with stderr {lines!r}"
    if code == 0 and lines:
        return f"exit 0 with stderr {lines!r}"
    return ""


def same_store(a: Path, b: Path) -> bool:
    """The two stores hold the same design points and, array for array, the same records."""
    from tpjb.training.store import Store

    if not np.array_equal(Store(a).design().points, Store(b).design().points):
        return False
    x, y = Store(a).to_arrays(), Store(b).to_arrays()
    return all(np.array_equal(x[k], y[k]) for k in ("index", "inputs")) and all(
        np.array_equal(x[g][k], y[g][k], equal_nan=True) for g in ("outputs", "fields")
        for k in x[g]) and all(set(x[g]) == set(y[g]) for g in ("outputs", "fields"))


class Train:
    """`tpjb train run DESIGN --out STORE --scheduler ADDR` on a design of ``samples``."""

    name = "train"

    def __init__(self, folder: Path, samples: int):
        self.folder, self.samples = folder, samples
        (folder / "space.toml").write_text(TRAIN_SPACE.format(
            case=(ROOT / "examples" / "test_rig_5pad_lop.toml").as_posix()))
        self.design = folder / "d.json"
        clean("train", "design", str(folder / "space.toml"), "-n", str(samples),
              "--out", str(self.design))
        self.reference = folder / "clean"
        clean("train", "run", str(self.design), "--out", str(self.reference), "--workers", "1")

    def argv(self, store: Path, address: str) -> list[str]:
        return ["train", "run", str(self.design), "--out", str(store), "--scheduler", address]

    def events(self, store: Path):
        """A count of the command's progress so far: the records in the store."""
        return lambda: records(store)

    def kill_point(self, rng: random.Random) -> tuple[int, float]:
        """(new events, then seconds) before the next kill."""
        return rng.randint(1, 4), 0.0

    def progress(self, store: Path) -> str:
        return f"records {records(store):3d}/{self.samples}"

    def same(self, store: Path) -> str:
        """'' if the finished store is the clean run's, else what differs."""
        return "" if same_store(self.reference, store) else "the store"


class Refine:
    """`tpjb network refine PLANT --space SPACE --store STORE --scheduler ADDR ...` on the
    test plant of the module docstring."""

    name = "refine"

    def __init__(self, folder: Path):
        from tpjb.examples import LAWS_PLANT_BEARINGS, path

        self.folder = folder
        case = folder / "step1_coarse.toml"
        case.write_text(path("gejb200m05_step1.toml").read_text()
                        + "\n[solver]\nn_theta = 12\nn_z = 4\n")
        text = path("network_test_plant_laws.toml").read_text()
        for tehd, iso in zip(LAWS_PLANT_BEARINGS["tehd"], (path(LAWS_PLANT_BEARINGS[
                "isothermal"][0]), case)):
            assert f'"{tehd}"' in text
            text = text.replace(f'"{tehd}"', json.dumps(str(iso)))
        text, n = re.subn(r"(?m)^\[optimise\].*$",
                          "[optimise]\nverify_coefficient_tolerance = 0.001", text)
        assert n == 1
        self.plant, self.space = folder / "plant.toml", folder / "space.toml"
        self.plant.write_text(text)
        self.space.write_text(REFINE_SPACE.format(case=json.dumps(str(case))))
        (folder / "clean").mkdir()
        self.reference = folder / "clean" / "store"
        clean(*self.argv(self.reference, None))
        self.runs = len(json.loads((self.reference / "design.json").read_text())["points"])

    def argv(self, store: Path, address: str | None) -> list[str]:
        return ["network", "refine", str(self.plant), "--space", str(self.space), "--store",
                str(store), *REFINE_ARGS,
                *(["--scheduler", address] if address else ["--workers", "1"])]

    def events(self, store: Path):
        """A count of the command's progress so far: the records in the store and the
        rewrites of its laws file seen."""
        laws, seen = self.laws(store), set()

        def count():
            try:
                seen.add(laws.stat().st_mtime_ns)
            except FileNotFoundError:
                pass
            return records(store) + len(seen)

        return count

    def kill_point(self, rng: random.Random) -> tuple[int, float]:
        return rng.randint(1, 3), rng.uniform(0.0, 1.0)

    def progress(self, store: Path) -> str:
        return f"records {records(store):3d}/{self.runs}"

    @staticmethod
    def laws(store: Path) -> Path:
        return store.with_name(store.name + ".laws.json")

    def same(self, store: Path) -> str:
        differ = [] if same_store(self.reference, store) else ["the store"]
        if json.loads(self.laws(store).read_text()) != json.loads(
                self.laws(self.reference).read_text()):
            differ.append("the laws file")
        return " and ".join(differ)


def kill_worker(worker) -> None:
    """SIGKILL the nanny's worker process (not the resource tracker beside it)."""
    import psutil

    procs = [c for c in psutil.Process(worker.pid).children(recursive=True)
             if "spawn_main" in " ".join(c.cmdline())]
    os.kill((procs or [psutil.Process(worker.pid)])[0].pid, signal.SIGKILL)


def faults(cmd, kills_asked: int, rng: random.Random) -> int:
    """Kill rounds of ``cmd`` until ``kills_asked`` kills are done and the command has
    finished; prints a line per kill and the summary. The number of problems."""
    victims, codes, problems, kills, differ, passes = Counter(), Counter(), [], 0, [], 0
    while kills < kills_asked:  # a pass: one store, killed and resumed until exit 0
        passes += 1
        (cmd.folder / f"pass{passes}").mkdir()
        store, code = cmd.folder / f"pass{passes}" / "store", None
        while code != 0:  # a round per kill that ends the command, then one to finish
            sched, worker, address = cluster(cmd.folder)
            run = tpjb(*cmd.argv(store, address))
            events = cmd.events(store)
            pids = family(sched) + family(worker)
            victim = None
            # kills in this round until one ends the run (a killed worker is replaced by its
            # nanny and the run goes on)
            while kills < kills_asked and victim in (None, "worker") and run.poll() is None:
                chosen = rng.choice(VICTIMS)
                more, delay = cmd.kill_point(rng)
                target = events() + more
                while events() < target and run.poll() is None:
                    time.sleep(0.02)
                end = time.time() + delay
                while time.time() < end and run.poll() is None:
                    time.sleep(0.02)
                pids += family(run) + family(worker)
                if run.poll() is not None:
                    break
                victim = chosen
                if victim == "scheduler":
                    os.kill(sched.pid, signal.SIGKILL)
                elif victim == "worker":
                    kill_worker(worker)
                    print(f"{cmd.name} kill {kills + 1:3d} worker            (run goes on)  "
                          f"{cmd.progress(store)}", flush=True)
                else:
                    os.kill(run.pid, signal.SIGTERM if victim.endswith("term") else signal.SIGKILL)
                kills += 1
                victims[victim] += 1
            try:
                out, err = run.communicate(timeout=HANG_S)
                why = check_exit(run.returncode, err.decode())
            except subprocess.TimeoutExpired:
                stop(run)
                out, why = b"", f"no exit after {HANG_S} s (killed)"
            code = run.returncode
            if not why and victim == "coordinator-term" and code != 143:
                why = f"exit {code} after SIGTERM: the signal was lost"
            codes[code] += 1
            said = out.decode().splitlines()[-1:] if code == 0 else []
            print(f"{cmd.name} kill {kills:3d} {victim or 'none':17s} exit {code:4d}  "
                  f"{cmd.progress(store)}" + (f"  PROBLEM: {why}" if why else "")
                  + "".join(f"  ({s})" for s in said), flush=True)
            if why:
                problems.append(why)
            pids += family(worker)  # the worker process its nanny started last
            stop(run, worker, sched)
            time.sleep(0.5)
            alive = left_over(pids)
            if alive:
                problems.append(f"processes left: {alive}")
                for pid in alive:
                    os.kill(pid, signal.SIGKILL)
            if why and code not in (0, 3, 143):
                break  # a command that failed or hung is not resumed: its problem is said
        if code != 0:
            break
        if what := cmd.same(store):
            differ.append(f"pass {passes}: {what}")
    problems += [f"{d} differs from the clean run" for d in differ]
    compared = "store and laws" if cmd.name == "refine" else "store"
    outcome = ("NOT COMPARED (the command did not finish)" if code != 0 else
               f"{'DIFFERENT from' if differ else 'equal to'} the clean run")
    print(f"{cmd.name}: {kills} kills: {dict(victims)}; exits {dict(codes)}; resumed "
          f"{compared} {outcome}" + (f" ({passes} passes)" if passes > 1 else "")
          + f"; {len(problems)} problems", flush=True)
    return len(problems)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--command", choices=["train", "refine", "both"], default="both")
    ap.add_argument("--kills", type=int, default=20, help="at least this many kills a command")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--samples", type=int, default=96, help="train: the design's size")
    a = ap.parse_args()
    problems = 0
    for name in (["train", "refine"] if a.command == "both" else [a.command]):
        folder = Path(tempfile.mkdtemp(prefix=f"tpjb-faults-{name}-"))
        cmd = Train(folder, a.samples) if name == "train" else Refine(folder)
        problems += faults(cmd, a.kills, random.Random(a.seed))
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
