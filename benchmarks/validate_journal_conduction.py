"""Seed test rig at 8000 rpm: the adiabatic journal against one conducting into the shaft.

examples/test_rig_tehd.toml (Cb = 0.124 mm, Cp = 0.194 mm) with ``[thermal] journal =
"conduction"`` (fullmodel/thermal/journal_heat.py, seed eqs 5.72-5.73): the seed's rotor fraction (the
bearing width, no overhang), its steel at 44.5 W/(m K) (seed Table 6.2, rotor), the
environment at the supply temperature, and d_A (which the seed does not give) swept. Prints,
per journal model: the fraction's conductance G and section/surface ratio kappa, the journal
temperature, its growth, the effective bearing clearance (mean over the pads, seed Fig 7.35),
the maximum pad temperature and the heat the shaft takes. Then the other clearance reading,
Cb = 0.070 mm (preload 0.44, docs/physics.md "Seed data choices"): does it still run away,
and from which d_A on?
Run: python benchmarks/validate_journal_conduction.py [--quick]  (--quick: coarse film mesh)
"""

import argparse
import os
import time
import tomllib
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from tpjb.errors import ConvergenceError  # noqa: E402
from tpjb.fullmodel import make_case, solve_static  # noqa: E402
from tpjb.fullmodel.thermal.journal_heat import journal_path  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "examples" / "test_rig_tehd.toml"
D_A_M = (0.01, 0.05, 0.2, 1.0)     # ASSUMED: the seed gives no d_A
ROTOR_K = 44.5                     # seed Table 6.2, rotor thermal conductivity [W/(m K)]


def case_dict(d_A=None, narrow=False, quick=False):
    d = tomllib.loads(CASE.read_text())
    if quick:
        d["solver"].update(n_theta=12, n_z=4)
    if d_A is not None:
        d["thermal"].update(journal="conduction", journal_environment_distance_m=d_A,
                            journal_conductivity_W_mK=ROTOR_K)
    if narrow:  # Table 6.2 read as Cb = 0.070 mm, Cp = 0.125 mm (examples/test_rig_5pad_lop.toml)
        b = d["bearing"]
        b.pop("pad_clearance_m")
        b.update(bearing_clearance_m=7.0e-5, preload=0.44)
    return d


def label(d_A):
    return "adiabatic" if d_A is None else f"d_A {d_A:g} m"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="coarse film mesh (12 x 4)")
    args = ap.parse_args()
    print(f"test rig at 8000 rpm, {CASE.relative_to(ROOT)}; conducting journal: seed rotor "
          f"fraction (bearing width), k = {ROTOR_K} W/mK, T_env = supply 40 C")
    print(f"{'journal':16s} {'G W/K':>7s} {'kappa':>6s} {'T_j C':>7s} {'growth um':>9s} "
          f"{'Cb_eff um':>9s} {'T_pad,max C':>11s} {'shaft W':>8s} {'ecc':>6s} {'its':>4s} "
          f"{'s':>5s}")
    for d_A in (None, *D_A_M):
        case = make_case(case_dict(d_A, quick=args.quick))
        t = time.perf_counter()
        r = solve_static(case)
        g = case.geometry
        G = kappa = float("nan")
        if d_A is not None:
            p = journal_path(g.radius_m, g.length_m, case.physics.thermal.journal_conduction)
            G, kappa = p.conductance_W_K, p.mean_ratio
        shaft = r.coupled.heat.journal_loss_W or 0.0
        print(f"{label(d_A):16s} {G:7.2f} {kappa:6.3f} {r.journal_temperature_C:7.2f} "
              f"{r.journal_growth_m * 1e6:9.2f} {r.effective_clearance_m * 1e6:9.2f} "
              f"{r.max_pad_temperature_C:11.2f} {shaft:8.1f} {r.eccentricity_ratio:6.3f} "
              f"{r.outer_iterations:4d} {time.perf_counter() - t:5.1f}")
    print("\nthe other clearance reading, Cb = 0.070 mm (preload 0.44):")
    for d_A in (None, *D_A_M):
        case = make_case(case_dict(d_A, narrow=True, quick=args.quick))
        t = time.perf_counter()
        try:
            r = solve_static(case)
        except ConvergenceError as e:
            print(f"{label(d_A):16s} no steady state ({time.perf_counter() - t:.0f} s): "
                  f"{str(e)[:150]}...")
            continue
        print(f"{label(d_A):16s} steady: T_j {r.journal_temperature_C:.2f} C, growth "
              f"{r.journal_growth_m * 1e6:.2f} um, Cb_eff {r.effective_clearance_m * 1e6:.2f} um, "
              f"T_pad,max {r.max_pad_temperature_C:.2f} C, h_min "
              f"{r.min_film_thickness_m * 1e6:.2f} um ({time.perf_counter() - t:.0f} s)")
    lo, hi, r = _threshold(args.quick)
    if r is None:
        print("Cb = 0.070 mm: the sweep's first two d_A do not bracket the runaway")
        return
    c = make_case(case_dict(lo, narrow=True))
    g = journal_path(c.geometry.radius_m, c.geometry.length_m, c.physics.thermal.journal_conduction)
    print(f"Cb = 0.070 mm: steady for d_A <= {lo:.4g} m (G >= {g.conductance_W_K:.2f} W/K), no "
          f"steady state from {hi:.4g} m (bisection in log d_A); the last steady one: T_j "
          f"{r.journal_temperature_C:.2f} C, growth {r.journal_growth_m * 1e6:.2f} um, Cb_eff "
          f"{r.effective_clearance_m * 1e6:.2f} um, T_pad,max {r.max_pad_temperature_C:.2f} C")


def _threshold(quick, steps=6):
    """The d_A [m] bracket where the Cb = 0.070 mm reading stops having a steady state, and
    the steady result at its lower end (None if the sweep's first two d_A do not bracket)."""
    def steady(d_A):
        try:
            return solve_static(make_case(case_dict(d_A, narrow=True, quick=quick)))
        except ConvergenceError:
            return None
    lo, hi = D_A_M[0], D_A_M[1]
    r = steady(lo)
    if r is None or steady(hi) is not None:
        return lo, hi, None
    for _ in range(steps):
        mid = (lo * hi) ** 0.5
        m = steady(mid)
        if m is not None:
            lo, r = mid, m
        else:
            hi = mid
    return lo, hi, r


if __name__ == "__main__":
    main()
