"""``tpjb demo``: the toolkit's main job end to end on the bundled Step-1 bearing and plant.

1. full-model sweep: a Sobol training design and an LHS test design over
   ``examples/gejb200m05_tehd_space.toml`` (the seed's GEJB200M-05 on its sumps with the full
   TEHD physics: speed, load, supply pressure and temperature), run into crash-safe stores
   with a progress bar;
2. reduced model: POD of the fields and RBF regressions (``rom.ReducedBearing``), checked
   on the test runs;
3. heuristic laws (``surrogates.laws``): fitted, checked on the test runs and against the
   measured Table 6.1 flows next to the full model and the lumped formulas;
4. plant: the seed's test plant (``examples/network_test_plant_laws.toml``) with both
   bearings as the laws just fitted, solved at every case, simulated through a pump trip, and
   its supply restrictors and pressure set-point optimised with IPOPT, every sump held above
   its margin and every bearing inside its pad-temperature and film limits, and the optimum
   re-solved with the TEHD full model (``workflows.verify``).

Everything is written into one folder (stores, models, reports, plots, ``summary.json``);
a run into an existing folder resumes its stores.
"""

from __future__ import annotations

import json
import sys
import time

from tpjb.errors import ConfigError, ConvergenceError
from tpjb.examples import path as example
from tpjb.io import check_output_dir, write_text
from tpjb.schema import read_toml


def _say(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def run_demo(out, n_train: int = 128, n_test: int = 32, workers: int | None = None,
             progress: bool = True) -> dict:
    from tpjb.fullmodel.validation.flow_rates import default_data, read_rows
    from tpjb.rom.reduced import ReducedBearing
    from tpjb.rom.regression import RBFInterpolant
    from tpjb.rom.report import format_report as format_rom
    from tpjb.rom.report import held_out as rom_held_out
    from tpjb.surrogates.laws.bearing import BearingLaws
    from tpjb.surrogates.laws.report import format_report, held_out, measured, plot
    from tpjb.surrogates.network.dynamics import simulate
    from tpjb.surrogates.network.network import make_network
    from tpjb.surrogates.network.optimise import optimise
    from tpjb.surrogates.network.report import format_optimum, plot_optimum
    from tpjb.training.design import make_design
    from tpjb.training.runner import run
    from tpjb.training.space import load_space
    from tpjb.training.store import Store
    from .verify import verify_optimum

    # the TEHD box drains a sump in about a fifth of its runs, and the response surfaces need
    # 14 with every sump pressurised: 24 Sobol runs (seed 0) have them, 16 do not
    if n_train < 24 or n_test < 4:
        raise ConfigError(f"demo: --samples must be >= 24 (got {n_train}) and the test runs "
                          f">= 4 (got {n_test})")
    out = check_output_dir(out, "demo --out")
    t0 = time.perf_counter()
    summary = {}

    _say(f"[1/4] full-model sweep: {n_train} training + {n_test} TEHD runs of the GEJB200M-05")
    space = load_space(example("gejb200m05_tehd_space.toml"))
    stores = []
    for name, n, method, seed in (("train", n_train, "sobol", 0), ("test", n_test, "lhs", 7)):
        st = Store(out / f"store_{name}")
        run(make_design(space, n, method, seed=seed), st, workers=workers, progress=progress)
        stores.append(st)
    status = stores[0].status()
    summary["sweep"] = {"train": status, "test": stores[1].status(),
                        "wall_s": time.perf_counter() - t0}
    test_arrays = stores[1].to_arrays()

    _say("[2/4] reduced model: POD of the fields + RBF regressions")
    rom = ReducedBearing(RBFInterpolant()).fit(stores[0])
    rom.save(out / "rom.npz")
    rep = rom_held_out(rom, test_arrays)
    write_text(out / "rom_report.txt", format_rom(rep) + "\n", "demo")
    # the claimed region (every sump pressurised in the full model), as for the laws
    reg = rep.get("by_regime", {}).get("regions", {}).get("pressurised")
    claimed = reg["outputs"] if reg and reg["n"] else rep["outputs"]
    summary["rom"] = {k: claimed[k]["rel"]["max"] for k in
                      ("supply_flow_m3_s", "eccentricity_ratio", "power_loss_W", "Kxx_N_m")
                      if k in claimed}
    summary["rom_claimed"] = {"n": reg["n"] if reg else rep["n_test"], "n_test": rep["n_test"]}

    _say("[3/4] heuristic laws: fit, held-out runs, measured flows (Table 6.1)")
    laws = BearingLaws().fit(stores[0])
    laws.save(out / "laws.json")
    write_text(out / "laws.txt", laws.describe() + "\n", "demo")
    h = held_out(laws, test_arrays)
    m = measured(laws, read_rows(default_data()), case=space.case_dict({}),
                 case_name="the TEHD Step-1 case (examples/gejb200m05_step1_tehd.toml)")
    write_text(out / "laws_report.txt", format_report(h, m) + "\n", "demo")
    plot(laws, h, m, test_arrays, out)
    summary["laws"] = {"held_out_max": {k: v["max"] for k, v in h["outputs"].items()},
                       "n_test": h["n_test"], "n_in_range": h["n_in_range"],
                       "measured": {k: m[k] for k in ("law", "model", "ideal_orifice",
                                                      "ge_formula")}}

    _say("[4/4] plant: the seed's test plant with the fitted laws as its bearings")
    data = read_toml(example("network_test_plant_laws.toml"), "network")
    for b in data["bearing"]:
        b["file"] = str((out / "laws.json").resolve())
    net = make_network(data, example("network_test_plant_laws.toml").parent)
    cases = [net.solve(c.name) for c in net.cases]
    write_text(out / "network_steady.json", json.dumps([r.to_dict() for r in cases], indent=1),
               "demo")
    sim = simulate(net)
    sim.to_csv(out / "network_transient.csv")
    sim.plot(out, net)
    summary["plant"] = {
        "steady": {r.case: {b.name: r.values[f"{b.name}.flow_l_min"] for b in net.bearings}
                   | {"pump_flow_l_min": r.values["total.pump_flow_m3_s"] * 6e4}
                   for r in cases},
        "trip": sim.bearings}
    try:
        opt = optimise(net)
    except ConvergenceError as e:  # an answer too: laws from few runs may see no valid design
        write_text(out / "network_optimum.txt", f"no optimum: {e}\n", "demo")
        summary["plant"]["optimum"] = {"status": "no optimum", "message": str(e)}
    else:
        _say(f"      verifying the optimum with the full model ({len(opt.cases)} cases)")
        opt.full_model = verify_optimum(net, opt)
        write_text(out / "network_optimum.txt", format_optimum(opt) + "\n", "demo")
        write_text(out / "network_optimum.json", json.dumps(opt.to_dict(), indent=1), "demo")
        plot_optimum(opt, net, out)
        summary["plant"]["optimum"] = {
            "objective": opt.objective, "start": opt.objective_start,
            "optimum": opt.objective_optimum, "unit": opt.objective_unit, "active": opt.active,
            "status": opt.ipopt_status, "validity": opt.validity,
            "full_model": {k: opt.full_model[k] for k in ("passed", "failures", "runs", "wall_s")},
            "bearing_limits": _limits_in_the_full_model(opt.full_model)}
    summary["wall_s"] = time.perf_counter() - t0
    write_text(out / "summary.json", json.dumps(summary, indent=1, default=float), "demo")
    return summary


def _limits_in_the_full_model(v: dict) -> dict:
    """Per bearing limit: the limit and the full model's worst value over the optimised cases
    (the hottest pad, the thinnest film)."""
    out = {}
    for bearings in v["cases"].values():
        for e in bearings.values():
            for k, limit in e.get("limits", {}).items():
                worst = max if k.startswith("max") else min
                x = e["full_model"][k]
                out[k] = {"limit": limit, "full_model": worst(out.get(k, {}).get("full_model", x), x)}
    return out


def format_summary(s: dict, out) -> str:
    sw, laws, plant = s["sweep"], s["laws"], s["plant"]
    lines = [f"tpjb demo: done in {s['wall_s']:.1f} s; everything is in {out}/",
             f"  full model: {sw['train']['ok']} training + {sw['test']['ok']} test runs "
             f"(failed {sw['train']['failed'] + sw['test']['failed']})",
             "  reduced model (RBF + POD), max held-out error: " + ", ".join(
                 f"{k} {100 * v:.2f} %" for k, v in s["rom"].items())
             + f" (over the {s['rom_claimed']['n']} of {s['rom_claimed']['n_test']} runs with "
               "every sump pressurised)",
             "  heuristic laws, max held-out error: " + ", ".join(
                 f"{k} {100 * v:.2f} %" for k, v in laws["held_out_max"].items()
                 if k in ("supply_flow_m3_s", "power_loss_W", "max_pad_temperature_C",
                          "Kxx_N_m", "Cxx_N_s_m"))
             + f" (power, pad temperature (of its rise), K, C over the {laws['n_in_range']} of "
               f"{laws['n_test']} runs with every sump pressurised)",
             "  supply flow vs measured (Table 6.1), mean |rel err|: " + ", ".join(
                 f"{k} {100 * v['mean_abs_rel_error']:.2f} %" for k, v in laws["measured"].items())]
    for case, v in plant["steady"].items():
        lines.append(f"  plant, case {case}: " + ", ".join(f"{k} {x:.1f} l/min" for k, x in
                                                           v.items()))
    for name, r in plant["trip"].items():
        lines.append(f"  pump trip: {name} min flow {r['min_flow_l_min']:.1f} l/min at "
                     f"{r['t_min_flow_s']:.2f} s, below its minimum for "
                     f"{r['time_below_min_s']:.2f} s")
    o = plant["optimum"]
    if "message" in o:
        lines.append(f"  {o['message']}")
        return "\n".join(lines)
    lines.append(f"  optimum ({o['status']}): {o['objective']} {o['start']:.2f} -> "
                 f"{o['optimum']:.2f} {o['unit']}; active: {'; '.join(o['active'])}")
    fm = o["full_model"]
    lines.append(f"  optimum in the TEHD full model ({fm['runs']} runs, network_optimum.txt): "
                 + ("confirmed" if fm["passed"] else f"NOT confirmed, {len(fm['failures'])} "
                    f"failure(s), first: {fm['failures'][0]}"))
    lim = o.get("bearing_limits", {})
    if lim:
        shown = []
        if "max_pad_temperature_C" in lim:
            x = lim["max_pad_temperature_C"]
            shown.append(f"hottest pad {x['full_model']:.1f} C (limit {x['limit']:g} C)")
        if "min_film_thickness_m" in lim:
            x = lim["min_film_thickness_m"]
            shown.append(f"thinnest film {1e6 * x['full_model']:.1f} um (limit "
                         f"{1e6 * x['limit']:g} um)")
        lines.append("  the bearings' limits at the optimum, full model: " + ", ".join(shown))
    return "\n".join(lines)
