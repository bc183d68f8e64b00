"""Seed test rig (Tables 6.2, 6.4): critical speeds of configurations W1, W2, W3 on two
full-model test-rig bearings, against the printed values; Campbell and Bode plots.

The seed prints the rotor's totals only (450 kg, 2.5 m, steel). Two geometries, both
assumptions, show how far the printed data pin the critical speeds down:
  A (examples/test_rig_rotor.toml): uniform solid shaft carrying the 450 kg (D = 170.8 mm),
  B: shaft of the journal diameter (140 mm, 302 kg) plus four 37 kg impeller disks spread
     over the span (the rig's "series of disks"), same bearing positions.
Bearings 0.40 m in from each end; the overhung disk (W1 20 kg, W2 10 kg, W3 none) at its
printed distance from the non-drive end; bearing K, C from the full model at each speed
(synchronous whirl) under the static reactions. Critical speeds: peaks of the unbalance
response (0.26 kg mm at the overhung disk, API 684) at the NDE bearing and at midspan.
Run: python benchmarks/validate_test_rig_rotor.py [--out docs/test_rig_rotor]
"""

import argparse
import json
import math
import sys
import tomllib
from pathlib import Path

import numpy as np

from tpjb.fullmodel.rotor.config import make_rotor
from tpjb.fullmodel.rotor.plots import plot_campbell
from tpjb.fullmodel.rotor.rotordynamics import (
    amplification_factor, campbell, major_semi_axis, unbalance_response,
)

ROOT = Path(__file__).resolve().parents[1]
PRINTED = {"W3": (5000, 15000), "W2": (5000, 13000), "W1": (5000, 8000)}
DISKS = {"W1": (0.301, 20.0), "W2": (0.249, 10.0), "W3": (0.215, 0.0)}


def config(geometry: str, name: str) -> dict:
    with open(ROOT / "examples" / "test_rig_rotor.toml", "rb") as fh:
        d = tomllib.load(fh)
    z, m = DISKS[name]
    # stations: end .. disk .. NDE bearing (0.40) .. span .. DE bearing (2.10) .. end (2.50)
    D = 0.1708 if geometry == "A" else 0.140
    st = [(z, 3), (0.40 - z, 1), (0.85, 6), (0.85, 6), (0.40, 3)]
    d["shaft"] = [{"length_m": L, "outer_diameter_m": D, "n_elements": n} for L, n in st]
    r, t = 0.5 * math.sqrt(m / (7850 * math.pi * 0.025)) if m else 0.0, 0.025
    d["disk"] = [{"z_m": z, "mass_kg": m, "polar_inertia_kg_m2": 0.5 * m * r * r,
                  "transverse_inertia_kg_m2": m * (3 * r * r + t * t) / 12}] if m else []
    if geometry == "B":
        d["shaft"][2:4] = [{"length_m": 0.34, "outer_diameter_m": D, "n_elements": 2}] * 5
        for k in range(1, 5):
            d["disk"].append({"z_m": 0.40 + 0.34 * k, "mass_kg": 37.0, "polar_inertia_kg_m2": 0.60,
                              "transverse_inertia_kg_m2": 0.31})
    d["unbalance"] = [{"z_m": z, "mass_eccentricity_kg_m": 2.6e-4}]
    d["analysis"]["response_z_m"] = [0.40, 1.25]
    for b in d["bearing"]:
        b["case"] = str(ROOT / "examples" / b["case"])
    return d


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=str(ROOT / "docs" / "test_rig_rotor"))
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = []
    fig, axes = plt.subplots(2, 3, figsize=(15, 8))
    for gi, geo in enumerate("AB"):
        for ci, name in enumerate(("W1", "W2", "W3")):
            s = make_rotor(config(geo, name))
            speeds = np.linspace(1000, 22000, 211) * math.pi / 30
            resp = unbalance_response(s.rotor, s.bearings, speeds)
            peaks = []
            ax = axes[gi, ci]
            for node, label in zip(s.response_nodes, ("NDE bearing", "midspan")):
                a = major_semi_axis(resp[:, 4 * node], resp[:, 4 * node + 1])
                ax.semilogy(speeds * 30 / math.pi, a * 1e6, label=label)
                peaks += [p for p in amplification_factor(speeds, a)]
            crit = sorted({round(p["critical_rad_s"] * 30 / math.pi, -1) for p in peaks})
            ax.set_title(f"geometry {geo}, {name}: peaks {', '.join(f'{c:.0f}' for c in crit)} rpm")
            ax.set_xlabel("speed [rpm]")
            ax.set_ylabel("unbalance response, major semi-axis [um]")
            for c in PRINTED[name]:
                ax.axvline(c, color="k", ls=":", lw=1)
            ax.grid(True, alpha=0.3)
            ax.legend()
            rows.append({"geometry": geo, "config": name, "rotor_mass_kg": s.rotor.mass_kg,
                         "bearing_loads_N": s.reactions_N.tolist(), "model_peaks_rpm": crit,
                         "printed_rpm": PRINTED[name],
                         "amplification_factors": [round(p["amplification_factor"], 2) for p in peaks]})
            if geo == "A" and name == "W1":
                cb = campbell(s.rotor, s.bearings, speeds[::5], n_modes=8)
                print("wrote", plot_campbell(cb, out / "campbell_A_W1.png", "Campbell, geometry A, "
                                             "W1 (blue forward, orange backward)"), file=sys.stderr)
    fig.tight_layout()
    fig.savefig(out / "bode.png", dpi=110)
    print("Test rig critical speeds [rpm]: model (unbalance-response peaks) vs printed Table 6.4")
    print("  geom  conf  rotor kg  bearing loads N     model peaks           printed")
    for r in rows:
        print(f"  {r['geometry']:>4}  {r['config']:>4}  {r['rotor_mass_kg']:8.1f}  "
              f"{r['bearing_loads_N'][0]:7.0f} {r['bearing_loads_N'][1]:7.0f}    "
              f"{', '.join(f'{c:.0f}' for c in r['model_peaks_rpm']):20s}  "
              f"{r['printed_rpm'][0]}, {r['printed_rpm'][1]}")
    (out / "critical_speeds.json").write_text(json.dumps(rows, indent=1))
    print(f"wrote {out / 'bode.png'}, {out / 'campbell_A_W1.png'}, {out / 'critical_speeds.json'}")


if __name__ == "__main__":
    main()
