"""Seed test rig bearing (Table 6.2) from 8000 to 20000 rpm: isothermal, THD and TEHD.

Eccentricity vs speed (seed Fig 7.28), maximum pad temperature, bearing clearance vs speed
(Fig 7.35, the mean over the pads of the deformed profile's clearance), minimum film and
power loss, for examples/test_rig_tehd.toml (Cb = 0.124 mm, Cp = 0.194 mm; see its header).
Writes speed_sweep.png / .json and the 8000 rpm TEHD field plots (seed Figs 7.30-7.32) into
--out. The isothermal curve is the film at the supply temperature (40 C); "tehd-layers" is
TEHD with the temperature resolved across the film (``[thermal] film_profile = "layers"``).
Run: python benchmarks/validate_test_rig_tehd.py [--out docs/test_rig_tehd]
"""

import argparse
import json
import os
import time
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from tpjb.errors import ConvergenceError  # noqa: E402
from tpjb.fullmodel import load_case, solve_static  # noqa: E402
from tpjb.fullmodel.plots import plot_fields  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CASE = ROOT / "examples" / "test_rig_tehd.toml"
SPEEDS = [8000, 10000, 12000, 14000, 16000, 18000, 20000]


def at(case, physics, rpm):
    """The case at ``rpm`` with ``physics``: isothermal, thd, tehd, or "tehd-layers" (TEHD
    with the film temperature resolved on the default 10 layers)."""
    op = case.operating
    if physics == "isothermal":
        op = replace(op, temperature_C=case.physics.supply_temperature_C)
    ph = replace(case.physics, physics=physics.split("-")[0])
    if physics == "tehd-layers":
        ph = replace(ph, thermal=replace(ph.thermal, film_profile="layers"))
    return replace(case, operating=replace(op, speed_rpm=float(rpm)), physics=ph)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=str(ROOT / "docs" / "test_rig_tehd"))
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    base = load_case(CASE)
    rows = {}
    print(f"{'physics':11s} {'rpm':>6s} {'ecc':>7s} {'h_min um':>9s} {'T_pad,max C':>11s} "
          f"{'T_out,max C':>11s} {'Cb_eff um':>9s} {'power kW':>8s} {'s':>5s}")
    for physics in ("isothermal", "thd", "tehd", "tehd-layers"):
        rows[physics] = []
        for rpm in SPEEDS:
            t = time.perf_counter()
            try:
                r = solve_static(at(base, physics, rpm))
            except ConvergenceError as e:
                print(f"{physics:11s} {rpm:6d} no solution: {e}")
                rows[physics].append({"speed_rpm": rpm, "error": str(e)})
                continue
            row = {"speed_rpm": rpm, "eccentricity_ratio": r.eccentricity_ratio,
                   "min_film_thickness_m": r.min_film_thickness_m, "power_loss_W": r.power_loss_W,
                   "max_pad_temperature_C": r.max_pad_temperature_C,
                   "outlet_temperature_C": r.outlet_temperature_C,
                   "journal_temperature_C": r.journal_temperature_C,
                   "effective_clearance_m": (r.effective_clearance_m if r.effective_clearance_m
                                             is not None else base.geometry.clearance_m),
                   "effective_preload": r.effective_preload,
                   "journal_growth_m": r.journal_growth_m, "outer_iterations": r.outer_iterations,
                   "solve_s": time.perf_counter() - t}
            rows[physics].append(row)
            tp = "-" if r.max_pad_temperature_C is None else f"{r.max_pad_temperature_C:.1f}"
            to = "-" if r.outlet_temperature_C is None else f"{max(r.outlet_temperature_C):.1f}"
            print(f"{physics:11s} {rpm:6d} {r.eccentricity_ratio:7.4f} "
                  f"{r.min_film_thickness_m * 1e6:9.2f} {tp:>11s} {to:>11s} "
                  f"{row['effective_clearance_m'] * 1e6:9.2f} {r.power_loss_W / 1e3:8.2f} "
                  f"{row['solve_s']:5.2f}")
    (out / "speed_sweep.json").write_text(json.dumps(
        {"case": str(CASE.relative_to(ROOT)), "supply_temperature_C": base.physics.supply_temperature_C,
         "load_N": list(base.operating.load_N), "rows": rows}, indent=2))
    _plot(rows, out / "speed_sweep.png", base.geometry.clearance_m)
    for p in plot_fields(solve_static(at(base, "tehd", 8000)), out):
        print(f"wrote {p}")
    print(f"wrote {out / 'speed_sweep.json'}, {out / 'speed_sweep.png'}")


def _plot(rows, path, clearance):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 2, figsize=(10, 7), constrained_layout=True)
    style = {"isothermal": ("k", "s", "isothermal at 40 C"), "thd": ("tab:orange", "o", "THD"),
             "tehd": ("tab:red", "^", "TEHD"),
             "tehd-layers": ("tab:purple", "v", "TEHD, film resolved on 10 layers")}
    for physics, rs in rows.items():
        ok = [r for r in rs if "error" not in r]
        c, m, lab = style[physics]
        rpm = np.array([r["speed_rpm"] for r in ok])
        kw = dict(color=c, marker=m, label=lab)
        ax[0, 0].plot(rpm, [r["eccentricity_ratio"] for r in ok], **kw)
        ax[0, 1].plot(rpm, [r["min_film_thickness_m"] * 1e6 for r in ok], **kw)
        if physics != "isothermal":
            ax[1, 0].plot(rpm, [r["max_pad_temperature_C"] for r in ok], **kw)
        ax[1, 1].plot(rpm, [r["effective_clearance_m"] * 1e6 for r in ok], **kw)
    ax[0, 0].set_ylabel("eccentricity ratio (of the cold Cb) [-]")
    ax[0, 1].set_ylabel("minimum film [um]")
    ax[1, 0].set_ylabel("maximum pad temperature [C]")
    ax[1, 1].set_ylabel("bearing radial clearance [um]")
    ax[1, 1].axhline(clearance * 1e6, color="grey", lw=0.8, ls=":")
    for a in ax.ravel():
        a.set_xlabel("speed [rpm]")
        a.grid(alpha=0.3)
    ax[0, 0].legend()
    fig.suptitle("seed test rig bearing (5 pads LOP, 2207 N, ISO VG46 at 40 C)")
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main()
