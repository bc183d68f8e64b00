"""Turbulent films resolved across their thickness (issue 31 item 3): the eddy-viscosity law
against the published bulk law, and the test rig at high speed.

1. Plane Couette flow of Ng & Pan's eddy viscosity (Reichardt's wall law, kappa = 0.4,
   delta+ = 10.7; ``fullmodel/film/turbulence.py``): its shear factor C_f = tau h / (mu U)
   exactly (``couette_wall_units``) and on 10 layers (``film.profile.FilmProfile``), beside
   the Couette shear factor Taylor & Dowson (1974) fitted to the published Ng & Pan results,
   C_f = 1 + 0.0012 Re^0.94 (the parabolic film's bulk law), with the difference and the
   2 % of issue 31.
2. The seed test rig (examples/test_rig_tehd.toml, TEHD) at ``--rpm`` (default 16000 18000
   20000): the maximum pad temperature, the power loss, the minimum film and the vertical
   stiffness K_yy of the parabolic film, 10 layers and 7 modes, laminar and with
   ``[turbulence] model = "ng_pan"`` (the bulk factors on the parabola, the eddy viscosity
   across the resolved films), with the share of the film in the transition band (w > 0)
   and the outer iterations and time of each.

Run: python benchmarks/turbulent_films.py [--rpm 20000] [--skip-rig]
"""

import argparse
import os
import time
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from tpjb.errors import ConvergenceError  # noqa: E402
from tpjb.fullmodel import load_case, solve_static  # noqa: E402
from tpjb.fullmodel.film.profile import FilmProfile  # noqa: E402
from tpjb.fullmodel.film.turbulence import (  # noqa: E402
    EddyViscosity, TurbulenceModel, couette_wall_units,
)

RIG = Path(__file__).resolve().parents[1] / "examples" / "test_rig_tehd.toml"
RE = (300.0, 500.0, 1000.0, 2000.0, 3000.0, 5000.0, 1e4, 2e4, 5e4, 1e5)


def couette_table():
    re = np.array(RE)
    exact = couette_wall_units(re) ** 2 / re
    eddy = EddyViscosity(np.ones(re.size), couette_wall_units(re), np.ones(re.size))
    layered = FilmProfile.from_viscosity(np.ones((re.size, 10)), eddy).couette_viscosity
    fit = 1 + 0.0012 * re ** 0.94
    print("plane Couette shear factor C_f = tau h / (mu U)")
    print(f"{'Re':>8s} {'law':>8s} {'10 layers':>9s} {'T&D fit':>8s} {'law/fit-1':>9s}  within 2 %")
    for r, e, lay, f in zip(re, exact, layered, fit):
        d = e / f - 1
        ok = "yes" if abs(d) <= 0.02 else "NO"
        print(f"{r:8.0f} {e:8.3f} {lay:9.3f} {f:8.3f} {100 * d:+8.2f}%  {ok}")
    inside = [abs(e / f - 1) <= 0.02 for e, f in zip(exact, fit)]
    print(f"within 2 % of the fit at {sum(inside)} of {len(RE)} Reynolds numbers\n")


def variant(case, rpm, profile, turbulent):
    th = replace(case.physics.thermal, film_profile=profile)
    th = replace(th, film_layers=10) if profile == "layers" else th
    th = replace(th, film_modes=7) if profile == "modes" else th
    return replace(case, physics=replace(case.physics, thermal=th),
                   operating=replace(case.operating, speed_rpm=float(rpm)),
                   turbulence=TurbulenceModel("ng_pan" if turbulent else "laminar"))


def rig(rpms):
    base = load_case(RIG)
    print(f"test rig (TEHD): max pad temperature, power loss, min film")
    print(f"{'rpm':>6s} {'film':10s} {'turbulence':10s} {'T_pad[C]':>9s} {'loss[kW]':>9s} "
          f"{'h_min[um]':>9s} {'Kyy[MN/m]':>9s} {'w>0':>6s} {'outer':>5s} {'time[s]':>7s}")
    for rpm in rpms:
        for turbulent in (False, True):
            for profile in ("parabolic", "layers", "modes"):
                t = time.perf_counter()
                try:
                    r = solve_static(variant(base, rpm, profile, turbulent))
                except ConvergenceError as e:
                    print(f"{rpm:6.0f} {profile:10s} {'ng_pan' if turbulent else 'laminar':10s} "
                          f"FAILED: {e}", flush=True)
                    continue
                # the share of the resolved films' cells in the transition band or beyond
                eddy = [s.profile.eddy for s in r.equilibrium.films if s.profile is not None]
                share = "bulk" if turbulent and profile == "parabolic" else "0.00" \
                    if not any(e is not None for e in eddy) else \
                    f"{np.mean(np.concatenate([e.weight > 0 for e in eddy if e is not None])):.2f}"
                print(f"{rpm:6.0f} {profile:10s} {'ng_pan' if turbulent else 'laminar':10s} "
                      f"{r.max_pad_temperature_C:9.2f} {r.power_loss_W / 1e3:9.2f} "
                      f"{r.min_film_thickness_m * 1e6:9.2f} "
                      f"{np.asarray(r.stiffness_N_m)[1, 1] / 1e6:9.1f} "
                      f"{share:>6s} {r.outer_iterations:5d} "
                      f"{time.perf_counter() - t:7.1f}", flush=True)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--rpm", type=float, nargs="+", default=[16000.0, 18000.0, 20000.0])
    ap.add_argument("--skip-rig", action="store_true")
    args = ap.parse_args()
    couette_table()
    if not args.skip_rig:
        rig(args.rpm)


if __name__ == "__main__":
    main()
