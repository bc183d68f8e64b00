"""Cost of a TEHD training run of the Step-1 bearing (issue 30 item 7: at most 1 s median on
one core).

N Sobol points of examples/gejb200m05_tehd_space.toml (the calibrated GEJB200M-05 with film
energy, sump mixing and thermo-elastic pads, its default mesh) run with one worker on one
BLAS thread into a fresh store; the pad operators' cache is built first (one solve, not
counted: it is built once per mesh and pad, then read from disk). Prints the median, mean
and largest wall time of a run as the store records it, and the runs' wall time.

    python benchmarks/bench_tehd_training.py [--n 32]
"""

import argparse
import os
import tempfile
import time
from pathlib import Path

for v in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(v, "1")

from tpjb import solve  # noqa: E402
from tpjb.examples import path as example  # noqa: E402
from tpjb.fullmodel.config import make_case  # noqa: E402
from tpjb.training.design import make_design  # noqa: E402
from tpjb.training.runner import run  # noqa: E402
from tpjb.training.space import load_space  # noqa: E402
from tpjb.training.store import Store  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=32)
    args = ap.parse_args()
    space = load_space(example("gejb200m05_tehd_space.toml"))
    solve(make_case(space.case_dict({})))  # the pad operators' cache, once per mesh
    with tempfile.TemporaryDirectory() as d:
        store = Store(Path(d) / "store")
        t0 = time.perf_counter()
        run(make_design(space, args.n, "sobol", seed=3), store, workers=1, progress=False)
        wall = time.perf_counter() - t0
        s = store.status()
    print(f"TEHD Step-1 training runs (examples/gejb200m05_tehd_space.toml), 1 worker, 1 thread: "
          f"{s['ok']} ok, {s['failed']} failed in {wall:.1f} s")
    print(f"  per run: median {s['wall_s_median']:.3f} s, mean {s['wall_s_mean']:.3f} s, max "
          f"{s['wall_s_max']:.3f} s (target: median <= 1 s)")


if __name__ == "__main__":
    main()
