"""End-to-end wall time of the ``tpjb`` command line, as a user runs it.

Every figure is a fresh process of the ``tpjb`` script beside this Python (``python -m
tpjb`` where there is none), started with this process's environment minus the thread
variables OMP_NUM_THREADS, OPENBLAS_NUM_THREADS and MKL_NUM_THREADS, i.e. the user's default
threading; the toolkit sets its own (``tpjb.threads``). PYTHONDONTWRITEBYTECODE and
TPJB_NO_CACHE are dropped too, and each command runs once unmeasured first: a user's Python
keeps bytecode caches, so from the second run on no process recompiles the toolkit's sources.
Printed, median (min, max) of ``--repeat`` runs each, with the CPU time (user + system) the
process used beside it, which a busy machine does not inflate as much as the wall time:

* ``tpjb --help``, ``tpjb solve examples/test_rig_5pad_lop.toml --json`` (isothermal) and
  ``tpjb solve examples/test_rig_tehd.toml --json`` (TEHD), each beside its target. The TEHD
  case is timed with the pad-operator cache (``fullmodel.pad_cache``) warm, i.e. every run
  after the first for a pad geometry, and cold (an empty cache folder per run), the first
  run's cost;
* the warm TEHD solve again with the thread variables set to 1, interleaved run by run with
  the default one so that both see the same machine load: the default must not be slower
  (the median ratio of the back-to-back pairs);
* the import floor, ``python -c "import numpy, scipy"`` (the libraries an isothermal solve
  imports: its films need scipy's banded LAPACK LU, loaded from its extension file without
  scipy.linalg's package, and not scipy.sparse), interleaved with the isothermal solve: the
  part of each solve that is the interpreter and numpy / scipy, not the toolkit.

The machine (CPU model, cores, load average, Python, numpy, scipy) is printed first: the
figures are only comparable on the same machine.
Run: python benchmarks/bench_cli.py [--repeat N]
"""

import argparse
import os
import platform
import statistics
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
FLOOR = "import numpy, scipy"


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


DROPPED = THREAD_VARS + ("PYTHONDONTWRITEBYTECODE", "TPJB_NO_CACHE", "TPJB_CACHE_DIR")


def environment(cache: str | None = None, threads: str | None = None) -> dict:
    env = {k: v for k, v in os.environ.items() if k not in DROPPED}
    if cache is not None:
        env["TPJB_CACHE_DIR"] = cache
    if threads is not None:
        env.update({k: threads for k in THREAD_VARS})
    return env


def run_once(argv, env) -> tuple[float, float]:
    """Wall and CPU (user + system) time [s] of one run of ``argv``."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run(argv, cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                          stderr=subprocess.PIPE, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        sys.exit(f"bench_cli: {' '.join(argv[1:])} failed (exit {done.returncode}): "
                 f"{done.stderr.strip().splitlines()[-1:]}")
    return wall, after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime


def runs(argv, env, repeat):
    run_once(argv, env)  # unmeasured: bytecode (and pad-operator) caches as a user has them
    return [run_once(argv, env) for _ in range(repeat)]


def paired(argv_a, env_a, argv_b, env_b, repeat):
    """Runs of a and b back to back, in alternating order, after one unmeasured run each."""
    run_once(argv_a, env_a)
    run_once(argv_b, env_b)
    a, b = [], []
    for i in range(repeat):
        for argv, env, out in ((argv_a, env_a, a), (argv_b, env_b, b))[::1 - 2 * (i % 2)]:
            out.append(run_once(argv, env))
    return a, b


def line(label, timed, target=None):
    wall = [w for w, _ in timed]
    med = statistics.median(wall)
    text = (f"{label:<44} median {med:5.2f} s (min {min(wall):.2f}, max {max(wall):.2f}; "
            f"cpu {statistics.median(c for _, c in timed):.2f} s)")
    if target is not None:
        text += f"  target <= {target:g} s: {'MET' if med <= target else 'NOT MET'}"
    print(text, flush=True)
    return med


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=10)
    args = ap.parse_args()
    import numpy
    import scipy

    py, n = sys.executable, args.repeat
    print(f"machine: {cpu_model()}, {os.cpu_count()} cores, load average "
          f"{os.getloadavg()[0]:.2f} at the start; Python {platform.python_version()}, "
          f"numpy {numpy.__version__}, scipy {scipy.__version__}")
    print(f"each figure: {n} fresh processes, thread variables unset unless stated")
    script = Path(py).with_name("tpjb")
    tpjb = [str(script)] if script.exists() else [py, "-m", "tpjb"]
    iso = tpjb + ["solve", "examples/test_rig_5pad_lop.toml", "--json"]
    tehd = tpjb + ["solve", "examples/test_rig_tehd.toml", "--json"]
    with tempfile.TemporaryDirectory(prefix="tpjb-bench-cache-") as cache:
        default, one = environment(cache), environment(cache, "1")
        line("tpjb --help", runs(tpjb + ["--help"], default, n), 0.1)
        floor = [py, "-c", FLOOR]
        t_iso, t_floor = paired(iso, default, floor, environment(), n)
        line("tpjb solve test_rig_5pad_lop.toml --json", t_iso, 0.5)
        line(f'  import floor: python -c "{FLOOR}"', t_floor)
        t_default, t_one = paired(tehd, default, tehd, one, n)
        m_default = line("tpjb solve test_rig_tehd.toml --json", t_default, 1.5)
        m_one = line("  the same, OMP/OPENBLAS/MKL_NUM_THREADS=1", t_one)
        # each pair ran back to back, so the median of the pair ratios sees the least of the
        # changing machine load
        ratio = statistics.median(d / o for (d, _), (o, _) in zip(t_default, t_one))
        print(f"{'  default threading / one thread, paired':<44} median {ratio:5.2f} (medians "
              f"{m_default / m_one:.2f})  target <= 1 (5 % run-to-run noise allowed): "
              f"{'MET' if ratio <= 1.05 else 'NOT MET'}", flush=True)
    cold = []
    for _ in range(n):
        with tempfile.TemporaryDirectory(prefix="tpjb-bench-cache-") as empty:
            cold.append(run_once(tehd, environment(empty)))
    line("  the same, pad-operator cache cold", cold, 1.5)


if __name__ == "__main__":
    main()
