"""Robustness of the coupled static TEHD solve (issue 31 item 2): does it converge?

Sweeps, each case a cold start through ``solve_static``:

* Fillon, Bligoud & Frene 1992 (examples/fillon1992_4pad_lbp.toml), 1000-4000 rpm in
  1000 rpm steps x cavitation {reynolds, jfo} x viscosity {the ISO VG32 grade's Walther law,
  the file's exponential fit, a constant viscosity} x film profile {layers (10), parabolic
  (reference)}; and at 4000 rpm on 60 x 24 cells per pad ("fillon2"), layered;
* the seed test rig (examples/test_rig_tehd.toml, its nu40/nu100 Walther law) 4000-20000 rpm
  in 2000 rpm steps x cavitation {jfo, reynolds} x {laminar, ``[turbulence] model =
  "ng_pan"``}, layered (and parabolic for reference): the layers carry the eddy viscosity
  across the film, the parabola the bulk factors;
* 64 Sobol points of the TEHD Step-1 box (examples/gejb200m05_tehd_space.toml: speed, load,
  supply pressure and temperature of the calibrated GEJB200M-05 on its sumps), layered.

Per case: converged or not (with the solver's message and last change when not), outer
iterations, wall time, the maximum pad temperature, and three checks of the answer: the heat
balance of the converged fields (|dissipation - convected - into pads - into journal| over
the dissipation) and the worst complementarity violation of the cavitation sets (scaled
pressure below p_cav, film fraction outside [0, 1], or both p > p_cav and theta < 1) and the
scaled residual of the final equilibrium (force / load; inside the outer iteration a Newton
stalled by the cavitation sets is accepted up to ``tehd.OUTER_STALL_TOL`` = 1e-3). At the
end: the count of failures, the count of solves accepted while cycling (an answer whose last
outer change is not below the tolerances tol_K, tol_m; must be 0), and the slowest case.

Run: python benchmarks/thermal_robustness.py [--quick] [--match TEXT]
``--quick``: the formerly failing Fillon 4000 rpm ISO VG32 cases (layers, both cavitation
models) and the rig at 8000 rpm, for a test or CI. ``--match``: only the cases whose label
contains TEXT (e.g. ``ngpan``, the rig's turbulent cases).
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
from tpjb.fullmodel.config import make_case  # noqa: E402
from tpjb.fullmodel.film.lubricant import Lubricant  # noqa: E402
from tpjb.fullmodel.film.turbulence import TurbulenceModel  # noqa: E402
from tpjb.training.design import make_design  # noqa: E402
from tpjb.training.space import load_space  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
FILLON = ROOT / "examples" / "fillon1992_4pad_lbp.toml"
RIG = ROOT / "examples" / "test_rig_tehd.toml"
STEP1_TEHD = ROOT / "examples" / "gejb200m05_tehd_space.toml"
VG32 = Lubricant.from_grade("ISO VG32")  # Walther's law of the grade, its density and heat


def variant(case, rpm, cavitation, profile, lubricant=None):
    """``case`` at ``rpm`` with the cavitation model, the film profile and optionally another
    ``lubricant``."""
    out = replace(case, operating=replace(case.operating, speed_rpm=float(rpm)),
                  solver=replace(case.solver, cavitation=cavitation))
    th = replace(out.physics.thermal, film_profile=profile)
    out = replace(out, physics=replace(out.physics, thermal=th))
    if lubricant is not None:
        out = replace(out, lubricant=lubricant)
    return out


def cases(quick=False):
    """(label, case) of the sweep."""
    fillon, rig = load_case(FILLON), load_case(RIG)
    out = []
    if quick:
        for cav in ("reynolds", "jfo"):
            out.append((f"fillon 4000 {cav:8s} VG32  layers",
                        variant(fillon, 4000, cav, "layers", VG32)))
        out.append(("rig     8000 jfo      lam   layers   ", variant(rig, 8000, "jfo", "layers")))
        return out
    # the file's fit is the exponential law; the constant law (its 40 C value) couples the
    # temperatures only through the solids' deformation
    # (an extra beyond issue 31's sweep, counted apart: with nothing to thin the oil as it
    # heats, the journal's growth closes the clearance above about 3000 rpm, 50 of 78 um left
    # at 3000 rpm, and neither film profile has a steady state at 4000 rpm)
    laws = {"VG32": VG32, "file": None,
            "const": Lubricant.constant(float(fillon.lubricant.viscosity(40.0)), 860.0)}
    for profile in ("layers", "parabolic"):
        for visc, lub in laws.items():
            for cav in ("reynolds", "jfo"):
                for rpm in (1000, 2000, 3000, 4000):
                    out.append((f"fillon {rpm:5d} {cav:8s} {visc:5s} {profile:9s}",
                                variant(fillon, rpm, cav, profile, lub)))
    # the doubled mesh at the highest speed, where the bundled file used to end on a cycle
    for visc, lub in (("VG32", VG32), ("file", None)):
        for cav in ("reynolds", "jfo"):
            fine = replace(fillon, solver=replace(fillon.solver, n_theta=60, n_z=24))
            out.append((f"fillon2 4000 {cav:8s} {visc:5s} layers   ",
                        variant(fine, 4000, cav, "layers", lub)))
    for profile in ("layers", "parabolic"):
        for turb in ("laminar", "ng_pan"):
            for cav in ("jfo", "reynolds"):
                for rpm in range(4000, 20001, 2000):
                    c = replace(variant(rig, rpm, cav, profile), turbulence=TurbulenceModel(turb))
                    tag = "ngpan" if turb == "ng_pan" else "lam"
                    out.append((f"rig    {rpm:5d} {cav:8s} {tag:5s} {profile:9s}", c))
    space = load_space(STEP1_TEHD)
    for i, point in enumerate(make_design(space, 64, "sobol", seed=0).points):
        d = space.case_dict(dict(zip(space.names, point)))
        d.setdefault("thermal", {})["film_profile"] = "layers"
        out.append((f"step1 {i:3d}  {d['operating']['speed_rpm']:5.0f} rpm layers   ", make_case(d)))
    return out


def heat_balance_error(r) -> float:
    """|dissipation - (convected + into pads + into journal)| / dissipation of a result."""
    h = r.heat_balance_W
    if not h:
        return float("nan")
    return abs(h["dissipation"] - h["convected_by_oil"] - h["into_pads"]
               - h["into_journal"]) / h["dissipation"]


def complementarity(r, case) -> float:
    """Worst violation of p >= p_cav, 0 <= theta <= 1, (p - p_cav)(1 - theta) = 0 over the
    films of a result, pressures scaled by the film's largest pressure."""
    pc = case.solver.cavitation_pressure_Pa
    worst = 0.0
    for s in r.equilibrium.films:
        p = (s.pressure_Pa - pc) / max(s.max_pressure_Pa - pc, 1.0)
        th = s.film_fraction
        worst = max(worst, float(max(0.0, -p.min())), float(max(0.0, th.max() - 1.0)),
                    float(max(0.0, -th.min())), float(np.max(np.maximum(p, 0.0) * (1.0 - th))))
    return worst


def run(label, case):
    t0 = time.perf_counter()
    try:
        r = solve_static(case)
    except ConvergenceError as e:
        return dict(label=label, ok=False, time=time.perf_counter() - t0, msg=str(e))
    # an answer accepted above the outer tolerances (the cycle rule removed in issue 31 did
    # that, with a warning) counts as an accepted cycle
    th, st = case.physics.thermal, r.coupled
    cyc = st is not None and not (st.change_K < th.tol_K and st.change_m < th.tol_m)
    return dict(label=label, ok=True, time=time.perf_counter() - t0, it=r.outer_iterations,
                T=r.max_pad_temperature_C, heat=heat_balance_error(r),
                comp=complementarity(r, case), res=r.residual, cycle=cyc, msg="; ".join(r.warnings))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--match", default="")
    args = ap.parse_args()
    t0 = time.perf_counter()
    rows = []
    print(f"{'case':34s} {'status':>9s} {'outer':>5s} {'time[s]':>8s} {'T_max[C]':>9s} "
          f"{'heat bal.':>9s} {'compl.':>8s} {'eq. res.':>8s}")
    for label, case in ((lb, c) for lb, c in cases(args.quick) if args.match in lb):
        row = run(label, case)
        rows.append(row)
        if row["ok"]:
            status = "CYCLE" if row["cycle"] else "converged"
            print(f"{label:34s} {status:>9s} {row['it']:5d} {row['time']:8.1f} {row['T']:9.2f} "
                  f"{row['heat']:9.1e} {row['comp']:8.1e} {row['res']:8.1e}" + (f"  ({row['msg']})" if row["msg"]
                                                               else ""), flush=True)
        else:
            print(f"{label:34s} {'FAILED':>9s} {'':5s} {row['time']:8.1f}  {row['msg']}",
                  flush=True)
    extra = [r for r in rows if " const " in r["label"]]
    brief = [r for r in rows if " const " not in r["label"]]
    failed = [r for r in brief if not r["ok"]]
    cycles = [r for r in rows if r["ok"] and r["cycle"]]
    slow = max(rows, key=lambda r: r["time"])
    print(f"\n{len(brief)} cases of the sweep: {len(failed)} failed; {len(rows)} cases in all: "
          f"{len(cycles)} accepted while cycling; slowest: {slow['label'].strip()} "
          f"({slow['time']:.1f} s); total {time.perf_counter() - t0:.0f} s")
    if extra:
        ok = {r["label"]: r["ok"] for r in extra}
        bad = [r for r in extra if not r["ok"]]
        layers_only = [r for r in bad if "layers" in r["label"]
                       and ok[r["label"].replace("layers   ", "parabolic")]]
        print(f"extra, constant viscosity: {len(extra)} cases, {len(bad)} without a steady state "
              f"(layers failing where the parabola converges: {len(layers_only)})")
    return 1 if failed or cycles else 0


if __name__ == "__main__":
    raise SystemExit(main())
