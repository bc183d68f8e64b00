"""What the physics changes: the test plant optimised on the isothermal Step-1 laws and on the
TEHD ones, BOTH optima checked on the TEHD full model (issue 30 item 5, the plant half).

The same plant (examples/network_test_plant_laws.toml), once with its bearings on the
isothermal laws (examples/gejb200m05_laws.json: the film at the supply temperature, the
seed's Step-1 setting) and once on the TEHD laws (examples/gejb200m05_tehd_laws.json). Each
optimum's design (restrictors, PCV set-point) is then solved in the TEHD plant and every
bearing re-solved with the TEHD full model (examples/gejb200m05_step1_tehd.toml): the table
prints the design, the mean pump flow, and per case the full model's power, drain and pad
temperatures, Kyy, Cyy and weakest sump, and whether the design holds the plant's limits
(sump margin, pad temperature, film) in TEHD.

    python benchmarks/physics_side_by_side.py [--json FILE]
"""

import argparse
import json
import os
import sys
import time
from pathlib import Path
from types import SimpleNamespace

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from tpjb.examples import FOLDER, laws_plant  # noqa: E402
from tpjb.surrogates.network.network import make_network  # noqa: E402
from tpjb.surrogates.network.optimise import optimise  # noqa: E402
from tpjb.workflows.verify import verify_optimum  # noqa: E402



def plant(physics: str):
    return make_network(laws_plant(physics.lower()), FOLDER)


def in_tehd(design: dict, validity: dict):
    """The TEHD plant at ``design``: its steady cases and their TEHD full-model check."""
    net = plant("TEHD")
    cases = validity["cases"]
    steady = [net.solve(c, **design) for c in cases]
    v = verify_optimum(net, SimpleNamespace(steady=steady, validity=validity["validity"]))
    flow = sum(r.values["total.pump_flow_m3_s"] for r in steady) / len(steady) * 6e4
    return flow, v


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--json", help="write the comparison as JSON")
    args = ap.parse_args()
    t0 = time.perf_counter()
    rows = {}
    tehd_validity = None
    for physics in ("TEHD", "isothermal"):
        res = optimise(plant(physics))
        if physics == "TEHD":
            # the TEHD plant's own limits and margin judge both designs
            tehd_validity = {"cases": res.cases, "validity": res.validity}
        design = {k: v["optimum"] for k, v in res.variables.items()}
        flow, v = in_tehd(design, tehd_validity)
        rows[physics] = {"design": design, "objective_surrogate_l_min": res.objective_optimum,
                         "pump_flow_in_tehd_l_min": flow, "tehd": v}
    print(f"The test plant optimised on each set of laws; both designs solved in the TEHD plant "
          f"and checked on the TEHD full model ({time.perf_counter() - t0:.1f} s)")
    names = list(rows["TEHD"]["design"])
    print(f"  {'':38s} {'isothermal laws':>18s} {'TEHD laws':>18s}")
    for k in names:
        print(f"  {k:38s} {rows['isothermal']['design'][k]:18.6g} {rows['TEHD']['design'][k]:18.6g}")
    for key, label in (("objective_surrogate_l_min", "pump flow, its own laws [l/min]"),
                       ("pump_flow_in_tehd_l_min", "pump flow, TEHD plant [l/min]")):
        print(f"  {label:38s} {rows['isothermal'][key]:18.2f} {rows['TEHD'][key]:18.2f}")
    cases = rows["TEHD"]["tehd"]["cases"]
    for case in cases:
        for b in cases[case]:
            print(f"  {b} [{case}], TEHD full model:")
            for k, label, scale in (("power_loss_W", "power [W]", 1.0),
                                    ("drain_temperature_C", "drain temperature [C]", 1.0),
                                    ("max_pad_temperature_C", "max pad temperature [C]", 1.0),
                                    ("min_film_thickness_m", "min film [um]", 1e6),
                                    ("Kyy_N_m", "Kyy [N/m]", 1.0), ("Cyy_N_s_m", "Cyy [N s/m]", 1.0)):
                vals = [rows[p]["tehd"]["cases"][case][b]["full_model"].get(k) for p in
                        ("isothermal", "TEHD")]
                print(f"    {label:36s} " + " ".join(
                    f"{'-' if x is None else f'{scale * x:.6g}':>18s}" for x in vals))
            weakest = [min(rows[p]["tehd"]["cases"][case][b]["full_model"].get("sump_fractions", [1.0]))
                       for p in ("isothermal", "TEHD")]
            print(f"    {'weakest sump [% of supply]':36s} " + " ".join(f"{100 * x:18.3f}" for x in weakest))
    for p in ("isothermal", "TEHD"):
        v = rows[p]["tehd"]
        print(f"  the {p} optimum in TEHD: " + ("holds every limit and matches the TEHD laws"
              if v["passed"] else f"{len(v['failures'])} failure(s): " + "; ".join(v["failures"])))
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1, default=float))


if __name__ == "__main__":
    sys.exit(main())
