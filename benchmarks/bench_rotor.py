"""Rotordynamics speed: a 200-speed unbalance sweep with linearised full-model bearings, and
the nonlinear run-up of the test-rig rotor (examples/test_rig_rotor.toml). One thread.

Seed Step 2: 90 s for a 20-100 Hz sweep (lumped reference 40 s), 2 h for a 10 s nonlinear
run-up. Targets: sweep of 200 speeds <= 5 s with the bearing coefficients cached per speed;
10 s run-up <= 10 min. The run-up is timed over --runup-time seconds of simulated time
(default 0.2 s) and extrapolated linearly to 10 s unless --runup-time 10 is given.
Run: python benchmarks/bench_rotor.py [--runup-time S]
"""

import argparse
import math
import os
import resource
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from tpjb.fullmodel.rotor.transient import runup  # noqa: E402
from tpjb.fullmodel.rotor.config import load_rotor  # noqa: E402
from tpjb.fullmodel.rotor.rotordynamics import unbalance_response  # noqa: E402

CASE = Path(__file__).resolve().parents[1] / "examples" / "test_rig_rotor.toml"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runup-time", type=float, default=0.2)
    args = ap.parse_args()
    s = load_rotor(CASE)
    speeds = np.linspace(1000, 22000, 200) * math.pi / 30
    t0 = time.perf_counter()
    unbalance_response(s.rotor, s.bearings, speeds)
    first = time.perf_counter() - t0
    t0 = time.perf_counter()
    unbalance_response(s.rotor, s.bearings, speeds)
    cached = time.perf_counter() - t0
    print(f"case {CASE.name}: {s.rotor.n_nodes} nodes, {s.rotor.n_dof} DOF, 2 full-model bearings")
    print(f"unbalance sweep, 200 speeds: {cached:.3f} s with cached bearing coefficients "
          f"(target <= 5 s); {first:.1f} s including the 400 full-model bearing solves")
    tr = runup(s, args.runup_time)
    rate = tr.wall_s / tr.t_s[-1]
    est = "measured" if args.runup_time >= 10 else "extrapolated"
    print(f"nonlinear run-up {s.runup_rpm[0]:.0f}-{s.runup_rpm[1]:.0f} rpm over {tr.t_s[-1]:g} s: "
          f"{tr.status}, {tr.wall_s:.1f} s wall ({tr.t_s.size - 1} steps, {tr.n_rhs} right-hand "
          f"sides); 10 s run-up {est}: {10 * rate:.0f} s (target <= 600 s; seed 7200 s)")
    print(f"peak memory (max RSS): {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB")


if __name__ == "__main__":
    main()
