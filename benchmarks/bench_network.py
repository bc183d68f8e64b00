"""Speed of the lube-oil network model on the 10-bearing plant (examples/network_10_bearings.toml).

The bearings are, by default, the committed heuristic laws of the seed's GEJB200M-05 bearing
(examples/gejb200m05_laws.json); with --bearings rom, an RBF reduced model fitted here on 24
isothermal full-model runs over speed, supply pressure and supply temperature; either behind
a 10 mm supply restrictor; with --bearings orifice, the TOML's orifice bearings. Prints, on one thread: the time to fit the ROM, to
build the network's CasADi functions, one steady solve from the default start and warm
(restarted from the previous solution; targets <= 10 ms), and the restrictor-and-set-point
optimisation over the plant's 3 operating cases (target <= 2 s, build included).
Run: python benchmarks/bench_network.py [--bearings laws|rom|orifice]
"""

import argparse
import os
import tempfile
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from pathlib import Path  # noqa: E402

from bench_rom import best  # noqa: E402  (the benchmarks folder is the script's path)
from tpjb.schema import read_toml  # noqa: E402
from tpjb.surrogates.network import make_network  # noqa: E402
from tpjb.surrogates.network.components import Q_SCALE  # noqa: E402
from tpjb.surrogates.network.optimise import optimise  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def fit_rom(out: Path) -> Path:
    from tpjb.rom.reduced import ReducedBearing
    from tpjb.rom.regression import RBFInterpolant
    from tpjb.training.design import make_design
    from tpjb.training.runner import run
    from tpjb.training.space import make_space
    from tpjb.training.store import Store

    base = read_toml(ROOT / "examples" / "gejb200m05_step1.toml", "case")
    for k in ("transient", "rotor_fraction"):
        base.pop(k)
    base["solver"] = {"n_theta": 12, "n_z": 4}
    space = make_space({"base": base, "parameters": {
        "speed_rpm": {"low": 2900.0, "high": 4600.0},
        "supply_pressure_Pa": {"low": 1.0e5, "high": 6.0e5},
        "supply_temperature_C": {"low": 38.0, "high": 62.0}}})
    store = Store(out / "store")
    run(make_design(space, 24, "sobol", seed=0), store, workers=1, progress=False)
    return ReducedBearing(RBFInterpolant(), fields=False).fit(store).save(out / "gejb200m05.npz")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bearings", choices=["laws", "rom", "orifice"], default="laws")
    args = ap.parse_args()
    data = read_toml(ROOT / "examples" / "network_10_bearings.toml", "network")
    with tempfile.TemporaryDirectory() as tmp:
        if args.bearings != "orifice":
            if args.bearings == "rom":
                t0 = time.perf_counter()
                model = fit_rom(Path(tmp))
                print(f"ROM: RBF on 24 full-model runs (GEJB200M-05, isothermal), fitted in "
                      f"{time.perf_counter() - t0:.2f} s")
            else:
                model = ROOT / "examples" / "gejb200m05_laws.json"
                print(f"bearings: heuristic laws {model.relative_to(ROOT)}")
            for b in data["bearing"]:
                for k in ("diameter_m", "n_holes", "Cd"):
                    b.pop(k)
                b.update(model="surrogate", file=str(model), restrictor_diameter_m=0.010,
                         load_N=981.0)
            data["optimise"]["diameter_bounds_m"] = [4.0e-3, 1.6e-2]
            # a timing of the NLP, not a design: the hot case has no design with every sump
            # of these bearings held (benchmarks/bench_verify.py), so the margin is relaxed
            data["optimise"]["min_sump_pressure_fraction"] = 0.0
        t0 = time.perf_counter()
        net = make_network(data, ROOT / "examples")
        asm = net.assembly
        build = time.perf_counter() - t0
        kind = {"orifice": "orifice", "rom": "surrogate (ROM behind a restrictor)",
                "laws": "surrogate (heuristic laws behind a restrictor)"}[args.bearings]
        print(f"network: {len(net.nodes)} nodes, {len(net.branches)} branches, {len(net.bearings)} "
              f"{kind} bearings, {asm.nz} unknowns; build {build * 1e3:.0f} ms")
        p = net.parameter_vector("design")
        first = net.solve("design")
        cold = best(lambda: asm.solve(p), 5)
        warm = best(lambda: asm.solve(p, first), 20)
        print(f"steady solve (design case): {cold * 1e3:.2f} ms from the default start "
              f"({first.iterations} Newton iterations), {warm * 1e3:.2f} ms warm (target <= 10 ms); "
              f"pump flow {first['total.pump_flow_m3_s'] / Q_SCALE:.1f} l/min")
        for w in first.warnings:
            print(f"  warning: {w}")
        net._asm = None   # the optimisation timing includes the network's build
        t0 = time.perf_counter()
        res = optimise(net)
        total = time.perf_counter() - t0
        print(f"optimisation over {len(res.cases)} cases ({', '.join(res.cases)}), {len(res.variables)} "
              f"variables: {total:.2f} s in all (target <= 2 s; NLP build {res.build_time_s:.2f} s, "
              f"IPOPT {res.solve_time_s:.2f} s, {res.iterations} iterations, {res.ipopt_status})")
        if res.validity.get("relaxed") or res.validity.get("unconstrained"):
            print(f"  validity constraints relaxed: {res.validity['relaxed']}, not applied: "
                  f"{res.validity['unconstrained']} (a timing, not a confirmed design)")
        print(f"  mean pump flow {res.objective_start:.1f} -> {res.objective_optimum:.1f} l/min; "
              f"{len(res.active)} active: {'; '.join(res.active[:4])}{' ...' if len(res.active) > 4 else ''}")
        print(f"  re-solved at the optimum: max state difference "
              f"{res.verification['max_state_difference_scaled']:.1e}, max constraint violation "
              f"{res.verification['max_constraint_violation']:.1e}")


if __name__ == "__main__":
    main()
