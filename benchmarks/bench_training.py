"""Training runner throughput and overhead, and the memory of a 10,000-sample store.

1. The example space (examples/test_rig_space.toml: test-rig bearing with sumps, default
   mesh), a Sobol design: samples/s with 1 worker, 2 local workers and a 2-worker Dask
   LocalCluster. The overhead per sample is the marginal wall time per sample (from runs of
   N and 2N samples, so pool start-up cancels) times the workers, over the model's own mean
   time, minus one (target <= 5 % on 2 workers).
2. 10,000 small samples (6 x 3 cells per pad, no sumps) into one store, 2 workers: the
   coordinator's peak RSS after 1,000, 5,000 and 10,000 samples (flat memory use).
Run: python benchmarks/bench_training.py [--n 128] [--small 10000]  (about 4 minutes)
"""

import argparse
import copy
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(v, "1")


from tpjb.training.design import make_design  # noqa: E402
from tpjb.training.runner import run  # noqa: E402
from tpjb.training.space import load_space, make_space  # noqa: E402
from tpjb.training.store import Store  # noqa: E402

SPACE = Path(__file__).resolve().parents[1] / "examples" / "test_rig_space.toml"


def timed(design, root, **kw):
    """Wall time of a run and the sum of the model's own times inside it."""
    store = Store(tempfile.mkdtemp(dir=root))
    t0 = time.perf_counter()
    run(design, store, progress=False, **kw)
    wall = time.perf_counter() - t0
    st = store.status()
    assert st["ok"] + st["failed"] == len(design)
    return wall, st["wall_s_sum"]


def rss_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=128)
    ap.add_argument("--small", type=int, default=10000)
    args = ap.parse_args()
    space = load_space(SPACE)
    root = tempfile.mkdtemp()
    n = args.n
    d1, d2 = make_design(space, n, "sobol", seed=0), make_design(space, 2 * n, "sobol", seed=1)
    print(f"space: {SPACE.name}, {', '.join(space.names)}; runs of {n} and {2 * n} samples")
    modes = [("1 worker", {"workers": 1}), ("2 workers (local pool)", {"workers": 2})]
    cluster = None
    try:
        from distributed import LocalCluster

        cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        modes.append(("2-worker Dask LocalCluster", {"scheduler": cluster.scheduler_address}))
    except ImportError:
        print("distributed not installed: LocalCluster skipped")
    for name, kw in modes:
        workers = 1 if kw.get("workers") == 1 else 2
        w1, m1 = timed(d1, root, **kw)
        w2, m2 = timed(d2, root, **kw)
        # idle capacity beyond the model's own time; the difference of the two runs removes
        # the start-up, what is left is the overhead of the extra n samples
        over = ((w2 * workers - m2) - (w1 * workers - m1)) / n
        model = m2 / (2 * n)
        print(f"  {name:28s} {2 * n / w2:6.2f} samples/s over {2 * n}, model {model * 1e3:.1f} ms "
              f"per sample, overhead per sample {100 * over / model:+.1f} % "
              f"(start-up and tail {w1 * workers - m1 - n * over:.2f} worker-s)")
    if cluster is not None:
        cluster.close()

    base = copy.deepcopy(space.base)
    base.pop("supply", None)
    base["solver"] = {"n_theta": 6, "n_z": 3}
    small = make_space({"base": base, "parameters": {
        "speed_rpm": {"low": 8000.0, "high": 20000.0}, "load_N": {"low": 1000.0, "high": 4000.0}}})
    store = Store(tempfile.mkdtemp(dir=root))
    t0, marks = time.perf_counter(), []
    done = 0
    for m in (1000, 5000, args.small):
        if m > args.small:
            break
        design = make_design(small, m, "sobol", seed=0)
        run(design, store, workers=2, progress=False)
        done = m
        marks.append(f"{m}: {rss_mb():.0f} MB")
    st = store.status()
    print(f"{done} small samples ({st['ok']} ok) in {time.perf_counter() - t0:.1f} s; coordinator "
          f"peak RSS after {', '.join(marks)}; workers' peak RSS "
          f"{resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024:.0f} MB; store "
          f"{sum(p.stat().st_size for p in store.samples_dir.glob('*.npz')) / 1e6:.1f} MB")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
