"""Time of the seed Step-1 start-up transient: 1000 s of the GEJB200M-05 bearing on its sumps.

Seed Table 7.5: 5400 s of computing for this 1000 s transient (COMSOL/MATLAB, i7 2.2 GHz).
Case: examples/gejb200m05_step1.toml (cold start: journal centred, pads on a converging
wedge, sumps at environment; free rotor fraction, 4 pads, 4 sumps), default mesh 30 x 12 per
pad, BDF at rtol 1e-4 with the exact Jacobian. One thread. Also times the static solve with
the sump pressures as unknowns, which the transient must settle on.
Run: python benchmarks/bench_transient.py [--t-end S]
"""

import argparse
import os
import resource
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from tpjb.fullmodel import load_case, solve_static  # noqa: E402
from tpjb.fullmodel.transient import simulate_case  # noqa: E402

CASE = Path(__file__).resolve().parents[1] / "examples" / "gejb200m05_step1.toml"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--t-end", type=float, default=1000.0)
    args = ap.parse_args()
    case = load_case(CASE)
    solve_static(case)  # imports and first-call caches out of the timing
    t0 = time.perf_counter()
    st = solve_static(case)
    t_static = time.perf_counter() - t0
    r = simulate_case(case, args.t_end)
    Cb = case.geometry.clearance_m
    dpos = np.abs(r.coords[-1, :2] - st.journal_position_m).max() / Cb
    dq = abs(r.supply_flow_m3_s[-1] / st.supply_flow_m3_s - 1)
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    n = case.geometry.n_pads
    print(f"case: {CASE.name}, mesh {case.solver.n_theta} x {case.solver.n_z} per pad, "
          f"{n} pads + {n} sumps, {r.n_states} states")
    print(f"static solve with sumps: {t_static * 1e3:.1f} ms, supply flow "
          f"{st.supply_flow_m3_s * 6e4:.3f} l/min")
    print(f"transient {args.t_end:g} s from a cold start: {r.status}, wall {r.wall_s:.2f} s "
          f"(target <= 60 s; seed 5400 s), {r.t_s.size - 1} steps, {r.n_rhs} right-hand sides, "
          f"{r.n_jac} Jacobians")
    print(f"end state vs static: journal {dpos:.1e} of the clearance, supply flow {dq:.1e}")
    print(f"peak memory (max RSS of the process): {peak_mb:.0f} MB")


if __name__ == "__main__":
    main()
