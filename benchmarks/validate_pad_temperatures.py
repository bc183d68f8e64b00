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
from dataclasses import dataclass, replace
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from tpjb.errors import ConvergenceError  # noqa: E402
from tpjb.fullmodel import load_case, solve_static  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
TOL_C = 4.0
TOL_SLOPE = 0.15


@dataclass(frozen=True)
class Measurement:
    """One published speed sweep: speeds [rpm], measured T_max [C] and its source."""

    name: str
    case_file: str
    speeds_rpm: tuple
    measured_C: tuple
    reading_uncertainty_C: float
    source: str
    published_model_C: tuple | None = None


CASES = [
    Measurement(
        name="Fillon, Bligoud & Frene 1992, 4 pads LBP, 10 kN",
        case_file="fillon1992_4pad_lbp.toml",
        speeds_rpm=(1000.0, 2000.0, 3000.0, 4000.0),
        # Read from a figure: digitized (+-1 C) from Fig. 20 of Kim, Palazzolo & Gadangi
        # (1994, Tribol. Trans. 37(4)), which replots the 1992 measurements; transcribed
        # with that citation in the ROSS fluid-film engine's literature tests.
        measured_C=(49.5, 59.5, 67.5, 76.5),
        reading_uncertainty_C=1.0,
        source="ASME J. Tribol. 114 (1992) 579-588, via Kim et al. 1994 Fig. 20",
        # Fillon's own TEHD prediction, same figure and transcription.
        published_model_C=(43.7, 53.4, 63.2, 72.9),
    ),
]


def at(case, rpm, profile="layers", layers=10, mesh=None):
    """The case at speed rpm with the film profile ``profile`` (on ``layers`` layers) and
    optionally the mesh (n_theta, n_z)."""
    out = replace(case, operating=replace(case.operating, speed_rpm=float(rpm)))
    th = replace(out.physics.thermal, film_profile=profile, film_layers=layers)
    out = replace(out, physics=replace(out.physics, thermal=th))
    if mesh is not None:
        out = replace(out, solver=replace(out.solver, n_theta=mesh[0], n_z=mesh[1]))
    return out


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


def slope_per_krpm(speeds, temps):
    """Least-squares slope of temps against speed, C per 1000 rpm."""
    return 1000.0 * np.polyfit(np.asarray(speeds), np.asarray(temps), 1)[0]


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
