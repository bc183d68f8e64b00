"""Time and peak memory of one isothermal static solve with K and C, cold start.

Case: the five-pad load-on-pivot test-rig bearing of seed Table 6.2 (examples/
test_rig_5pad_lop.toml), default mesh (30 x 12 cells per pad), JFO cavitation. One thread.
Run: python benchmarks/bench_static.py [--repeat N]
"""

import argparse
import os
import resource
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from tpjb.fullmodel import load_case, solve_static  # noqa: E402

CASE = Path(__file__).resolve().parents[1] / "examples" / "test_rig_5pad_lop.toml"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=20)
    args = ap.parse_args()
    case = load_case(CASE)
    solve_static(case)  # imports and first-call caches out of the timing
    times = []
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        r = solve_static(case)  # builds grids, cold-start equilibrium, K and C
        times.append(time.perf_counter() - t0)
    times.sort()
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"case: {CASE.name}, mesh {case.solver.n_theta} x {case.solver.n_z} per pad, "
          f"{case.geometry.n_pads} pads, cavitation {case.solver.cavitation}")
    print(f"eccentricity {r.eccentricity_ratio:.4f}, Newton iterations {r.iterations}, "
          f"Kyy {r.stiffness_N_m[1][1]:.4e} N/m")
    print(f"static solve incl. K, C: median {times[len(times) // 2] * 1e3:.1f} ms, "
          f"min {times[0] * 1e3:.1f} ms over {args.repeat} cold starts (target <= 50 ms)")
    print(f"peak memory (max RSS of the process): {peak_mb:.0f} MB (target <= 300 MB)")


if __name__ == "__main__":
    main()
