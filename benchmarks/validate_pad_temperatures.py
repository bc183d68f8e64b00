"""Maximum pad temperature against published tilting-pad journal bearing measurements.

For each case, runs the case file over its measured speeds (TEHD) with the temperature
resolved across the film (``[thermal] film_profile = "layers"``, its default 10 layers) and
with the default parabolic profile, and prints per speed the measured maximum pad (babbitt)
temperature, each model's and its error, and per case the slope d(T_max)/d(speed) of a
least-squares line through each, measured against model. The targets of issue 18 item 3:
every speed within 4 C, slope within 15 %. Last, at the highest speed of each case: the
layers' convergence (5, 10, 20 layers) and the mesh effect (30 x 12 cells per pad against
60 x 24).

Temperatures in C, speeds in rpm, slopes in C per 1000 rpm.
Run: python benchmarks/validate_pad_temperatures.py
"""

import os
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from tpjb.errors import ConvergenceError  # noqa: E402
from tpjb.fullmodel import load_case, solve_static  # noqa: E402
from tpjb.fullmodel.validation.published import (  # noqa: E402
    PAD_TEMPERATURES as CASES, PAD_TOL_C as TOL_C, PAD_TOL_SLOPE as TOL_SLOPE, slope_per_krpm,
    with_profile as at,
)

ROOT = Path(__file__).resolve().parents[1]


def t_max(case):
    """Maximum pad temperature [C], or None with the reason when the solve fails; the
    solve's warnings (plausibility, unloaded pads) are printed."""
    try:
        r = solve_static(case)
    except ConvergenceError as e:
        return None, str(e)
    for w in r.warnings:
        print(f"  ({case.operating.speed_rpm:g} rpm, {case.physics.thermal.film_profile}, "
              f"{case.solver.n_theta} x {case.solver.n_z}: WARNING: {w})")
    return r.max_pad_temperature_C, None


def run_case(m):
    case = load_case(ROOT / "examples" / m.case_file)
    print(f"\n{m.name}  ({m.case_file}; physics {case.physics.physics})")
    print(f"  source: {m.source}; read from a figure, +-{m.reading_uncertainty_C:.1f} C")
    print(f"  {'rpm':>6s} {'measured':>9s} {'layers':>7s} {'error':>6s} {'parabolic':>9s} "
          f"{'error':>6s} {'publ. TEHD':>10s}")
    model = {"layers": [], "parabolic": []}
    for i, (rpm, meas) in enumerate(zip(m.speeds_rpm, m.measured_C)):
        row = f"  {rpm:6.0f} {meas:9.1f}"
        for profile, width in (("layers", 7), ("parabolic", 9)):
            t, err = t_max(at(case, rpm, profile))
            model[profile].append(np.nan if t is None else t)
            row += (f" {'failed':>{width}s} {'':6s}" if t is None
                    else f" {t:{width}.1f} {t - meas:+6.1f}")
            if t is None:
                print(f"  {rpm:6.0f} {profile}: no solution: {err}")
        pub = "-" if m.published_model_C is None else f"{m.published_model_C[i]:.1f}"
        print(row + f" {pub:>10s}")
    s_meas = slope_per_krpm(m.speeds_rpm, m.measured_C)
    print(f"  slope dT_max/dN [C/1000 rpm]: measured {s_meas:.2f}")
    for profile, temps in model.items():
        temps = np.array(temps)
        if not np.all(np.isfinite(temps)):
            print(f"  {profile}: targets not evaluated (a speed has no solution)")
            continue
        s_model = slope_per_krpm(m.speeds_rpm, temps)
        rel = s_model / s_meas - 1.0
        worst = np.max(np.abs(temps - np.array(m.measured_C)))
        within = bool(np.all(np.abs(temps - np.array(m.measured_C)) <= TOL_C))
        print(f"  {profile}: slope {s_model:.2f} ({rel:+.1%}); every speed within {TOL_C:.0f} C: "
              f"{'yes' if within else 'NO'} (worst {worst:.1f} C); slope within "
              f"{TOL_SLOPE:.0%}: {'yes' if abs(rel) <= TOL_SLOPE else 'NO'}")
    return case


def refinement(case, rpm):
    """T_max at ``rpm`` for 5, 10 and 20 layers, and on the doubled mesh."""
    rows = []
    for label, kw in (("5 layers", dict(layers=5)), ("10 layers", dict(layers=10)),
                      ("20 layers", dict(layers=20)),
                      ("10 layers, 60 x 24 cells", dict(mesh=(2 * case.solver.n_theta,
                                                              2 * case.solver.n_z)))):
        t0 = time.perf_counter()
        t, err = t_max(at(case, rpm, **kw))
        rows.append(f"{label}: " + (f"{t:.2f} C ({time.perf_counter() - t0:.1f} s)"
                                    if t is not None else f"failed: {err}"))
    print(f"  refinement at {rpm:.0f} rpm: " + "; ".join(rows))


def main():
    t0 = time.perf_counter()
    for m in CASES:
        case = run_case(m)
        refinement(case, max(m.speeds_rpm))
    print(f"\ntotal {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
