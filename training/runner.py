"""Run a design through the full model: a local process pool or a Dask cluster.

``evaluate`` is the one sample task: a pure function of (space, index, parameter values)
returning a record (inputs, scalar outputs, fields on the pad mesh, status, error and
traceback on failure, wall time, provenance). Workers only compute; the coordinating process
writes each record as it arrives (``Store.write``, atomic), so finished samples survive a
crash, Ctrl-C or a killed worker, and a rerun computes only what is missing (and, on
request, what failed). One run at a time holds the store (``Store.lock``). Each local worker
runs one BLAS thread and ends with the coordinator, even when that is killed with ``kill -9``.
"""

from __future__ import annotations

import ctypes
import math
import os
import signal
import sys
import threading
import time
import traceback
from functools import lru_cache

import numpy as np

from tpjb.threads import THREAD_VARS

from .design import Design
from .provenance import provenance
from .space import make_space
from .store import Store


@lru_cache(maxsize=4)
def _space(space_json: str):
    import json

    return make_space(json.loads(space_json))


def evaluate(space_json: str, index: int, values: dict) -> dict:
    """One sample: static solve of the space's case at ``values`` (never raises)."""
    from tpjb.fullmodel.config import make_case
    from tpjb.fullmodel.static import solve_static

    t0 = time.perf_counter()
    space = _space(space_json)
    rec = {"index": index, "inputs": values, "status": "ok", "error": "", "traceback": "",
           "outputs": {}, "fields": {}, "provenance": provenance(), "config_hash": space.hash(),
           "solver": {}}
    try:
        case = make_case(space.case_dict(values))
        rec["solver"] = {"n_theta": case.solver.n_theta, "n_z": case.solver.n_z,
                         "cavitation": case.solver.cavitation, "tol": case.solver.tol}
        r = solve_static(case)
        rec["outputs"] = scalar_outputs(case, r)
        sols = r.equilibrium.films
        rec["fields"] = {
            "pressure_Pa": np.stack([s.pressure_Pa for s in sols]).astype(np.float32),
            "film_thickness_m": np.stack([s.film_thickness_m for s in sols]).astype(np.float32),
            "film_fraction": np.stack([s.film_fraction for s in sols]).astype(np.float32)}
        st = r.coupled
        if st is not None and st.heat is not None:
            rec["fields"]["film_temperature_C"] = np.stack(
                [p.film_C for p in st.heat.pads]).astype(np.float32)
            rec["fields"]["pad_temperature_C"] = np.stack(
                [p.pad_face_C for p in st.heat.pads]).astype(np.float32)
        if st is not None and st.deformation_m is not None:
            rec["fields"]["deformation_m"] = np.stack(
                [d.reshape(s.pressure_Pa.shape) for d, s in zip(st.deformation_m, sols)]
            ).astype(np.float32)
    except Exception as e:  # a failed sample is data too: recorded with its error
        rec.update(status="failed", error=f"{type(e).__name__}: {e}", traceback=traceback.format_exc())
    rec["wall_s"] = time.perf_counter() - t0
    return rec


# the stiffness and damping outputs [N/m, N s/m], in the order the rotor models take them
COEFFICIENTS = tuple(f"{m}{a}{b}_{u}" for m, u in (("K", "N_m"), ("C", "N_s_m"))
                     for a in "xy" for b in "xy")


def scalar_outputs(case, r) -> dict:
    g, op = case.geometry, case.operating
    W = float(np.hypot(*r.load_N))
    N = op.speed_rpm / 60.0
    S = (case.viscosity * N * g.length_m * 2 * g.radius_m / W * (g.radius_m / g.clearance_m) ** 2
         if W > 0 else math.inf)
    K, C = np.array(r.stiffness_N_m), np.array(r.damping_N_s_m)
    out = {"sommerfeld_number": S, "eccentricity_ratio": r.eccentricity_ratio,
           "attitude_angle_deg": np.nan if r.attitude_angle_deg is None else r.attitude_angle_deg,
           "min_film_thickness_m": r.min_film_thickness_m, "max_pressure_Pa": r.max_pressure_Pa,
           "power_loss_W": r.power_loss_W, "flow_in_m3_s": r.flow_in_m3_s,
           "flow_side_m3_s": r.flow_side_m3_s, "viscosity_Pa_s": r.viscosity_Pa_s,
           "pad_tilt_rad": r.pad_tilt_rad}
    for i, a in enumerate("xy"):
        for j, b in enumerate("xy"):
            out[f"K{a}{b}_N_m"] = K[i, j]
            out[f"C{a}{b}_N_s_m"] = C[i, j]
    if r.max_pad_temperature_C is not None:
        out.update(max_pad_temperature_C=r.max_pad_temperature_C,
                   max_film_temperature_C=r.max_film_temperature_C,
                   outlet_temperature_C=r.outlet_temperature_C,
                   journal_temperature_C=r.journal_temperature_C,
                   oil_heat_W=r.heat_balance_W["convected_by_oil"])
        if r.drain_temperature_C is not None:
            out["drain_temperature_C"] = r.drain_temperature_C
    if r.effective_clearance_m is not None:
        out.update(effective_clearance_m=r.effective_clearance_m,
                   effective_preload=r.effective_preload)
    if r.supply_flow_m3_s is not None:
        out.update(supply_flow_m3_s=r.supply_flow_m3_s, leakage_flow_m3_s=r.leakage_flow_m3_s,
                   sump_pressure_Pa=r.sump_pressure_Pa)
    return out


class Progress:
    """One-line progress on stderr: done / total, failures, rate, ETA."""

    def __init__(self, total: int, already: int = 0, stream=None):
        # the terminal's stderr: the one bound at import may have been closed since (a test
        # harness's capture)
        stream = sys.__stderr__ if stream is None else stream
        self.total, self.done, self.failed, self.stream = total, already, 0, stream
        self.start, self.t0_done, self.last = time.perf_counter(), already, 0.0
        self.tty = getattr(stream, "isatty", lambda: False)()

    def update(self, ok: bool) -> None:
        self.done += 1
        self.failed += not ok
        now = time.perf_counter()
        if not self.tty and now - self.last < 5.0 and self.done < self.total:
            return
        self.last = now
        rate = (self.done - self.t0_done) / max(now - self.start, 1e-9)
        eta = (self.total - self.done) / rate if rate > 0 else math.inf
        frac = self.done / self.total if self.total else 1.0
        bar = "#" * int(30 * frac) + "." * (30 - int(30 * frac))
        line = (f"[{bar}] {self.done}/{self.total}  failed {self.failed}  {rate:.2f} samples/s  "
                f"ETA {eta:.0f} s")
        print(("\r" if self.tty else "") + line, end="" if self.tty else "\n", file=self.stream,
              flush=True)

    def close(self) -> None:
        if self.tty:
            print(file=self.stream)


def pending(design: Design, store: Store, retry_failed: bool = False) -> list[int]:
    """Samples still to run: those without a record (and the failed ones on request)."""
    done = {i: h["status"] for i, h in store.headers().items()}
    return [i for i in range(len(design))
            if i not in done or (retry_failed and done[i] != "ok")]


def run(design: Design, store: Store, *, workers: int | None = None, scheduler: str | None = None,
        retry_failed: bool = False, progress: bool = True) -> dict:
    """Run the missing samples of ``design`` into ``store``. Returns a summary with
    ``computed`` and ``stopped`` ("" when every sample ran, else why it stopped early).
    Another run holding the store, or a record that cannot be written (a full disk), is a
    one-line ConfigError; every record already written is kept."""
    client = None if scheduler is None else connect(scheduler)  # fail before touching the store
    try:
        with store.lock():
            return _run_locked(design, store, client, workers, retry_failed, progress)
    finally:
        if client is not None:
            client.close()


def _run_locked(design, store, client, workers, retry_failed, progress) -> dict:
    import json

    from tpjb.errors import ConfigError

    store.attach(design)
    todo = pending(design, store, retry_failed)
    space_json = json.dumps(design.space.to_dict(), sort_keys=True)
    samples = design.samples()
    bar = Progress(len(design), len(design) - len(todo)) if progress else None
    summary = {"computed": 0, "stopped": "", "pending_before": len(todo), "rerun": 0}

    def record(rec):
        try:
            store.write(rec)
        except ConfigError as e:  # a full disk & co.: stop, keeping every record written
            raise ConfigError(f"{e}: the run stopped; the {summary['computed']} samples it "
                              "finished are kept (run again to resume)") from None
        summary["computed"] += 1
        if bar:
            bar.update(rec["status"] == "ok")

    try:
        if not todo:
            return summary
        if client is not None:
            _run_dask(client, space_json, samples, todo, record, summary, len(design))
        else:
            _run_local(workers or default_workers(), space_json, samples, todo, record, summary)
    except KeyboardInterrupt as e:
        from tpjb.errors import Terminated

        summary["stopped"] = ("terminated (SIGTERM): finished samples are kept"
                              if isinstance(e, Terminated) else
                              "interrupted (Ctrl-C): finished samples are kept")
    finally:
        if bar:
            bar.close()
    return summary


def default_workers() -> int:
    return max(1, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count())


def _run_local(workers, space_json, samples, todo, record, summary):
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool
    import multiprocessing as mp

    for v in THREAD_VARS:  # spawned workers inherit this before they import numpy
        os.environ[v] = "1"
    if workers == 1:
        for i in todo:
            record(evaluate(space_json, i, samples[i]))
        return
    # Ctrl-C is the coordinator's to handle: a worker that took it mid-sample could leave the
    # pool waiting on it at exit. Workers ignore it once started; on an interrupt the
    # coordinator terminates them (one still starting up is caught there too).
    ex = ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn"), initializer=_worker_start,
                             initargs=(os.getpid(),))
    try:
        # keep a bounded window in flight: flat memory for any design size
        queue, running = list(reversed(todo)), set()
        while queue or running:
            while queue and len(running) < 4 * workers:
                i = queue.pop()
                running.add(ex.submit(evaluate, space_json, i, samples[i]))
            finished, running = wait(running, return_when=FIRST_COMPLETED)
            for f in finished:
                record(f.result())
    except BrokenProcessPool:
        summary["stopped"] = ("a worker process died (killed or out of memory): finished samples "
                              "are kept; run again to compute the rest")
    except BaseException:
        # Ctrl-C, or a record that cannot be written: stop now, not after the samples in
        # flight; they are abandoned (a rerun computes them)
        for proc in list((getattr(ex, "_processes", None) or {}).values()):
            proc.terminate()
        raise
    finally:
        ex.shutdown(wait=False, cancel_futures=True)


PR_SET_PDEATHSIG = 1  # linux/prctl.h


def _worker_start(coordinator: int) -> None:
    """Pool worker set-up: ignore Ctrl-C (see _run_local) and end when the coordinator
    process dies. On Linux the kernel sends SIGKILL then (PR_SET_PDEATHSIG; it fires when the
    thread that started the worker ends, and ``run`` starts them from its own thread and
    outlives them); elsewhere a thread watches the parent pid. Either way, no worker, nor the
    resource tracker that waits for them, outlives a killed coordinator."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if not os.environ.get("TPJB_DEBUG"):  # numpy's noise far from an answer: the record says it
        import warnings

        warnings.simplefilter("ignore", RuntimeWarning)
    try:
        armed = sys.platform.startswith("linux") and \
            ctypes.CDLL(None).prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0
    except (OSError, AttributeError):
        armed = False
    if not armed:
        threading.Thread(target=_watch_parent, args=(coordinator,), daemon=True).start()
    if os.getppid() != coordinator:  # it died before the watch was set
        os._exit(1)


def _watch_parent(coordinator: int, every_s: float = 0.5) -> None:
    while os.getppid() == coordinator:
        time.sleep(every_s)
    os._exit(1)


def connect(address: str):
    """A Dask client for the scheduler at ``address`` (SchedulerUnreachable, a ConfigError,
    if none answers). Dask's own log lines are kept off the terminal (a lost scheduler is one
    line of ours; TPJB_DEBUG shows them)."""
    import logging

    from distributed import Client

    from tpjb.errors import SchedulerUnreachable

    if not os.environ.get("TPJB_DEBUG"):  # each module's logger: Dask's config sets their levels
        for name in [n for n in logging.Logger.manager.loggerDict
                     if n.split(".")[0] in ("distributed", "tornado")]:
            logging.getLogger(name).setLevel(logging.CRITICAL + 1)
    try:
        return Client(address, timeout="10s")
    except (OSError, TimeoutError, ValueError) as e:
        raise SchedulerUnreachable(f"--scheduler: cannot reach a Dask scheduler at {address!r} "
                                   f"({e})") from None


RETRIES = 2  # Dask reruns of a task that raised on its worker (beyond evaluate's own records)


def _run_dask(client, space_json, samples, todo, record, summary, total):
    """The samples on the cluster, each record written as it arrives. A task lost with its
    worker is rerun by the scheduler (up to its ``allowed-failures``), one that raised there up
    to ``RETRIES`` times (``summary["rerun"]`` counts both); a scheduler or connection lost, or a task that killed worker after worker
    (KilledWorker), stops the run with ``summary["stopped"]`` saying so, every finished record
    kept."""
    from concurrent.futures import CancelledError  # FutureCancelledError's base

    from distributed import KilledWorker, as_completed
    from distributed.comm import CommClosedError

    address = client.scheduler.address
    futures = [client.submit(evaluate, space_json, i, samples[i], pure=False, retries=RETRIES)
               for i in todo]
    keys = [f.key for f in futures]

    def done():
        return total - len(todo) + summary["computed"]

    try:
        for f in as_completed(futures):
            record(f.result())
        summary["rerun"] = _rerun_count(client, keys)
    except KilledWorker as e:
        summary["stopped"] = (f"a task was lost with every worker that ran it (Dask's KilledWorker, "
                              f"task {getattr(e, 'task', '?')}) {kept(done(), total)}")
    except (CancelledError, CommClosedError, OSError, TimeoutError):
        summary["stopped"] = lost_scheduler(address, done(), total)
    finally:
        for f in futures:
            f.release()


def kept(done: int, total: int) -> str:
    """How a run stopped early ends its reason: the runs finished and kept."""
    return f"after {done} of {total} runs; the {done} finished runs are kept; rerun to resume"


def lost_scheduler(address: str, done: int, total: int) -> str:
    """The reason of a run stopped by its lost scheduler, ``done`` of ``total`` runs in."""
    return f"the scheduler at {address} was lost {kept(done, total)}"


def _rerun_count(client, keys) -> int:
    """How many times the scheduler reran the tasks ``keys``: after losing their worker
    (``suspicious``) or after they raised on it (``retries`` spent)."""
    def count(dask_scheduler, keys):
        return sum(ts.suspicious + RETRIES - ts.retries
                   for k in keys if (ts := dask_scheduler.tasks.get(k)))

    try:
        return int(client.run_on_scheduler(count, keys=keys))
    except Exception:  # a count for the summary: never a reason to fail a finished run
        return 0
