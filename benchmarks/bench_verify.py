"""Cost and outcome of the full-model verification of network optima (``tpjb network optimise``).

Two plants, their bearings the committed heuristic laws of the seed's GEJB200M-05
(examples/gejb200m05_laws.json, full-model case examples/gejb200m05_step1.toml):

* the test plant examples/network_test_plant_laws.toml (two bearings, two cases) on those
  isothermal laws (``tpjb.examples.laws_plant("isothermal")``; its bundled TEHD bearings are
  benchmarks/physics_side_by_side.py's);
* the 10-bearing plant examples/network_10_bearings.toml with its orifice bearings swapped
  for the laws behind a 10 mm restrictor at 981 N (as benchmarks/bench_network.py does).

For each: the optimisation time, the full-model runs and wall time of the verification, and
its outcome (worst flow and K/C errors, least full-model sump fraction, failures). One core.
Run: python benchmarks/bench_verify.py
"""

import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from pathlib import Path  # noqa: E402

from tpjb.errors import ConvergenceError  # noqa: E402
from tpjb.examples import laws_plant  # noqa: E402
from tpjb.schema import read_toml  # noqa: E402
from tpjb.surrogates.network import make_network  # noqa: E402
from tpjb.surrogates.network.optimise import optimise  # noqa: E402
from tpjb.workflows.verify import COEFFICIENTS, verify_optimum  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def ten_bearings() -> dict:
    data = read_toml(EXAMPLES / "network_10_bearings.toml", "network")
    for b in data["bearing"]:
        for k in ("diameter_m", "n_holes", "Cd"):
            b.pop(k)
        b.update(model="surrogate", file="gejb200m05_laws.json", case="gejb200m05_step1.toml",
                 restrictor_diameter_m=0.010, load_N=981.0)
    data["optimise"]["diameter_bounds_m"] = [4.0e-3, 1.6e-2]
    # the same bearing as the test plant's, whose top sump cannot hold the default 2 %
    # (examples/network_test_plant_laws.toml says why): the same explicit relaxation
    data["optimise"]["min_sump_pressure_fraction"] = 0.005
    return data


def report(name: str, data: dict) -> None:
    net = make_network(data, EXAMPLES)
    t0 = time.perf_counter()
    try:
        res = optimise(net)
    except ConvergenceError as e:
        print(f"{name}: optimisation {time.perf_counter() - t0:.2f} s, no optimum: {e}")
        return
    t_opt = time.perf_counter() - t0
    v = verify_optimum(net, res)
    entries = [e for bs in v["cases"].values() for e in bs.values() if e["errors"]]
    flow = max(abs(e["errors"]["supply_flow_m3_s"]) for e in entries)
    kc = max(abs(e["errors"][k]) for e in entries for k in COEFFICIENTS if k in e["errors"])
    sump = min(min(e["full_model"]["sump_fractions"]) for e in entries)
    print(f"{name}: {len(net.bearings)} bearings x {len(res.cases)} cases; optimisation "
          f"{t_opt:.2f} s ({res.ipopt_status}), objective {res.objective_start:.2f} -> "
          f"{res.objective_optimum:.2f} {res.objective_unit}")
    print(f"  verification: {v['runs']} full-model runs in {v['wall_s']:.1f} s "
          f"({v['wall_s'] / max(v['runs'], 1):.2f} s a run); worst flow error {100 * flow:.2f} %, "
          f"worst K/C error {100 * kc:.2f} % of the direct term, least full-model sump "
          f"{100 * sump:.2f} % of supply (margin {100 * v['min_sump_pressure_fraction']:g} %): "
          + ("confirmed" if v["passed"] else f"NOT confirmed ({len(v['failures'])} failures; "
                                             f"first: {v['failures'][0]})"))


def main():
    report("test plant", laws_plant("isothermal"))
    report("10-bearing plant (laws)", ten_bearings())


if __name__ == "__main__":
    main()
