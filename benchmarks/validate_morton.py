"""Morton-effect loop on the seed test rig (examples/test_rig_rotor.toml, W1: 20 kg overhung
disk, API 684 test unbalance): loop gain G against speed, onset speed, steady state.

The non-drive-end bearing (z = 0.40 m, next to the overhung disk) is the one that heats: its
case (test_rig_5pad_lop.toml, Cb = 0.070 mm) solved with model.physics = "thd" and a 40 C
supply (seed section 6.2) gives its K, C and hot spot; the drive-end bearing keeps its
isothermal K, C. Journal: steel, k = 44.5 W/mK, alpha = 1.23e-5 1/K (seed Table 6.2).
No published Morton case with fully stated inputs was found to compare with (docs/rotor.md,
"Morton effect").
Run: python benchmarks/validate_morton.py [--n-speeds 22] [--steady-rpm 8000] [--json FILE]
"""

import argparse
import json
import math
import time
from pathlib import Path

import numpy as np

from tpjb.errors import ConvergenceError
from tpjb.fullmodel.rotor.config import make_rotor
from tpjb.fullmodel.rotor.morton import steady, threshold
from tpjb.fullmodel.rotor.rotordynamics import major_semi_axis
from tpjb.schema import read_toml

ROOT = Path(__file__).resolve().parents[1]
RPM = 30 / math.pi


def test_rig(n_speeds: int):
    path = ROOT / "examples" / "test_rig_rotor.toml"
    d = read_toml(path, "rotor config")
    d["morton"] = {"z_m": 0.40, "physics": "thd", "supply_temperature_C": 40.0,
                   "speeds_rpm": [1000.0, 22000.0], "n_speeds": n_speeds}
    return make_rotor(d, path.parent)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-speeds", type=int, default=22)
    ap.add_argument("--steady-rpm", type=float, default=8000.0)
    ap.add_argument("--json", metavar="FILE")
    args = ap.parse_args()
    t0 = time.perf_counter()
    s = test_rig(args.n_speeds)
    th = threshold(s.rotor, s.bearings, s.morton)
    t1 = time.perf_counter()
    print("Seed test rig W1, NDE bearing (THD, 40 C supply): Morton loop")
    print("  speed [rpm]  dT/orbit [K/um]  hot-spot lag [deg]  |G|        phase G [deg]")
    for lk in th.links:
        A, G = lk.forward_hot_spot_K_m, lk.gain
        print(f"  {lk.speed_rad_s * RPM:11.0f}  {abs(A) * 1e-6:15.4f}  "
              f"{-math.degrees(np.angle(A)):18.1f}  {abs(G):.4e}  "
              f"{math.degrees(np.angle(G)):13.1f}")
    for w, g in th.peaks:
        print(f"  resonance peak between the speeds: |G| = {g:.3f} at {w * RPM:.0f} rpm")
    on, lag = th.onset_rad_s, th.onset_lag_rad_s
    print("  onset, |G| >= 1: " + (f"{on * RPM:.0f} rpm" if on else "none below 22000 rpm"))
    print("  onset, Re G >= 1 (first-order thermal lag): "
          + (f"{lag * RPM:.0f} rpm" if lag else "none below 22000 rpm"))
    print(f"  ({len(th.links)} speeds and the bisections in {t1 - t0:.1f} s)")
    out = {"threshold": th.to_dict()}
    try:
        st = steady(s.rotor, s.bearings, s.morton, args.steady_rpm / RPM)
        q, q0 = st.orbit_m, st.mechanical_orbit_m
        lin = st.links.linear_steady_orbit()
        print(f"Steady state at {args.steady_rpm:.0f} rpm: |G| = {abs(st.links.gain):.4f}, "
              f"{st.iterations} iterations, last change {st.residual:.1e}")
        a0, a = (major_semi_axis(v[:1], v[1:])[0] * 1e6 for v in (q0, q))
        print(f"  NDE journal orbit (major semi-axis) {a0:.4f} um (unbalance alone) -> "
              f"{a:.4f} um; "
              f"hot spot dT {abs(st.hot_spot):.4f} K")
        print(f"  iterated against the geometric series q0 + r kappa0/(1 - G): "
              f"{np.linalg.norm(q - lin) / np.linalg.norm(q - q0):.2e} of the thermal part")
        out["steady"] = st.to_dict()
    except ConvergenceError as e:
        print(f"Steady state at {args.steady_rpm:.0f} rpm: {e}")
    print("Published case: none reproduced (no source with rotor, bearing, oil and overhung mass "
          "all stated was found; see docs/rotor.md, 'Morton effect')")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
