"""Does the unbalance response resolve the first critical? examples/test_rig_rotor.toml's
API 617 figures of its first critical at each response node: the default settings (the
22-speed grid refined by ``resolve_unbalance``, af_tolerance 2 %) and the plain 22-speed grid,
against a 10 rpm reference grid on the same full-model bearings (solved at every speed).

Target: the default settings' amplification factor and peak within 2 % of the reference.
The reference spans 3000-10000 rpm (the first critical's half-power bands lie inside it at
every node; --full: the whole 1000-22000 rpm sweep). One thread.
Run: python benchmarks/bench_unbalance_resolution.py [--full]
"""

import argparse
import math
import os
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from tpjb.fullmodel.rotor.config import load_rotor  # noqa: E402
from tpjb.fullmodel.rotor.rotordynamics import (  # noqa: E402
    NODE_DOF, amplification_factor, bearing_solves, campbell, major_semi_axis,
    unbalance_response,
)

CASE = Path(__file__).resolve().parents[1] / "examples" / "test_rig_rotor.toml"
RPM = 30 / math.pi


def first(peaks, wc):
    """The peak nearest the first damped critical speed ``wc`` (None without one)."""
    return min(peaks, key=lambda p: abs(p["critical_rad_s"] - wc)) if peaks else None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--full", action="store_true", help="reference over 1000-22000 rpm")
    args = ap.parse_args()

    s = load_rotor(CASE)  # each load has its own bearing caches: solves are counted apart
    t0 = time.perf_counter()
    crit = campbell(s.rotor, s.bearings, s.speeds_rad_s).critical_speeds()
    sw = s.unbalance(crit)
    t_def = time.perf_counter() - t0
    n_def, solves_def = sw.speeds_rad_s.size, bearing_solves(s.bearings)
    plain = unbalance_response(s.rotor, s.bearings, s.speeds_rad_s)  # cached: no new solves

    r = load_rotor(CASE)
    lo, hi = (1000.0, 22000.0) if args.full else (3000.0, 10000.0)
    ref_speeds = np.arange(lo, hi + 5, 10.0) / RPM
    t0 = time.perf_counter()
    ref = unbalance_response(r.rotor, r.bearings, ref_speeds)
    t_ref = time.perf_counter() - t0

    print(f"{CASE.name}: first damped critical {crit[0] * RPM:.0f} rpm (Campbell, "
          f"{s.speeds_rad_s.size}-speed grid)")
    print(f"default: {s.speeds_rad_s.size} speeds + {sw.n_added} added = {n_def} speeds, "
          f"{solves_def} bearing solves, {t_def:.1f} s (Campbell + response)")
    print(f"reference: 10 rpm grid {lo:.0f}-{hi:.0f} rpm, {ref_speeds.size} speeds, "
          f"{bearing_solves(r.bearings)} bearing solves, {t_ref:.1f} s")
    print("node  z [m]   grid        critical [rpm]  peak [um]  AF      d AF    d peak")
    worst = 0.0
    for n in s.response_nodes:
        a_ref = major_semi_axis(ref[:, NODE_DOF * n], ref[:, NODE_DOF * n + 1])
        pr = first(amplification_factor(ref_speeds, a_ref), crit[0])
        a_pl = major_semi_axis(plain[:, NODE_DOF * n], plain[:, NODE_DOF * n + 1])
        rows = [("reference", pr), ("default", first(sw.peaks[n], crit[0])),
                ("plain 22", first(amplification_factor(s.speeds_rad_s, a_pl), crit[0]))]
        for name, p in rows:
            if p is None:
                print(f"{n:4d}  {s.rotor.node_z[n]:.3f}  {name:10s}  no peak")
                continue
            d_af = p["amplification_factor"] / pr["amplification_factor"] - 1
            d_pk = p["peak_m"] / pr["peak_m"] - 1
            if name == "default":
                worst = max(worst, abs(d_af), abs(d_pk))
            print(f"{n:4d}  {s.rotor.node_z[n]:.3f}  {name:10s}  {p['critical_rad_s'] * RPM:14.0f}"
                  f"  {p['peak_m'] * 1e6:9.3f}  {p['amplification_factor']:6.2f}  "
                  f"{100 * d_af:+5.1f} %  {100 * d_pk:+5.1f} %")
    print(f"largest difference of the default settings from the reference: {100 * worst:.2f} % "
          f"(target 2 %): {'met' if worst < 0.02 else 'NOT MET'}")


if __name__ == "__main__":
    main()
