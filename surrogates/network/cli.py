"""``tpjb network``: steady solve, transient and design optimisation of a lube-oil network.

    tpjb network solve NET.toml [--case NAME] [--json]
    tpjb network simulate NET.toml [--csv FILE] [--plot DIR]
    tpjb network optimise NET.toml [--no-verify] [--json] [--plot DIR] [--out FILE] [--verbose]
    tpjb network refine NET.toml --space SPACE.toml --store DIR [--start 32] [--budget 128]
                        [--per-iteration 8] [--laws-out FILE] [--workers N | --scheduler ADDR]
                        [--json]

Exit codes (set by the caller's ``main``): 0 done, 2 bad input (ConfigError, one line),
3 no solution (ConvergenceError; ``refine``: also a worker died), 4 an optimum that the full
model does not confirm (``optimise``, which checks every surrogate bearing's optimum with the
full model unless ``--no-verify``: the table and JSON are printed, then one line naming the
worst failure; ``refine``: the run budget spent before the full model confirmed the optimum),
130 interrupted (``refine``: the finished runs are kept; run it again to resume).
"""

from __future__ import annotations

import json
import sys


def register(pn) -> None:
    ns = pn.add_subparsers(dest="network_command", required=True)
    s = ns.add_parser("solve", help="steady state of every operating case")
    s.add_argument("network", metavar="NET.toml", help="network file (TOML)")
    s.add_argument("--case", metavar="C", help="one case only (default: all)")
    s.add_argument("--json", action="store_true", help="print every output (SI) as JSON")
    s.set_defaults(run=_solve)
    d = ns.add_parser("simulate", help="transient through the [simulate] events (IDAS)")
    d.add_argument("network", metavar="NET.toml")
    d.add_argument("--csv", metavar="FILE", help="write every output step (SI) as CSV")
    d.add_argument("--plot", metavar="DIR", help="write network_transient.png into DIR")
    d.set_defaults(run=_simulate)
    o = ns.add_parser("optimise", help="size the restrictors and set-points with IPOPT ([optimise])")
    o.add_argument("network", metavar="NET.toml")
    o.add_argument("--no-verify", action="store_true",
                   help="skip re-solving every surrogate bearing at the optimum with the full "
                        "model (by default done, exit 4 where it disagrees): the optimum is "
                        "then printed as not confirmed")
    o.add_argument("--json", action="store_true")
    o.add_argument("--plot", metavar="DIR", help="write network_optimum.png into DIR")
    o.add_argument("--out", metavar="FILE",
                   help="write the plant file with the optimum in place (comments and layout "
                        "kept, a header with the objective and the full-model verification)")
    o.add_argument("--verbose", action="store_true",
                   help="list the inactive constraints too (the JSON always has them all)")
    o.set_defaults(run=_optimise)
    r = ns.add_parser("refine", help="refit the bearing laws with full-model runs where the "
                                     "optimum goes, until the full model confirms it")
    r.add_argument("network", metavar="NET.toml")
    r.add_argument("--space", required=True, metavar="SPACE.toml",
                   help="training space of the laws (its base case: the bearings' full-model case)")
    r.add_argument("--store", required=True, metavar="DIR",
                   help="dataset store (created, or resumed where it exists)")
    r.add_argument("--start", type=int, default=32, metavar="N",
                   help="Sobol runs of a new store (seed 0; default 32)")
    r.add_argument("--budget", type=int, default=128, metavar="N",
                   help="most full-model runs in the store (default 128)")
    r.add_argument("--per-iteration", type=int, default=8, metavar="N",
                   help="most new runs per iteration (default 8)")
    r.add_argument("--laws-out", metavar="FILE",
                   help="fitted laws, rewritten each iteration (default: DIR.laws.json)")
    g = r.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, metavar="N",
                   help="local worker processes (default: the CPUs)")
    g.add_argument("--scheduler", metavar="ADDR", help="Dask scheduler, e.g. tcp://host:8786")
    r.add_argument("--json", action="store_true",
                   help="print the history and the last verification as JSON (iterations on "
                        "stderr)")
    r.set_defaults(run=_refine)


def _solve(args) -> int:
    from .network import load_network

    net = load_network(args.network)
    cases = [net.case(args.case)] if args.case else (net.cases or [net.case()])
    results = [net.solve(c) for c in cases]
    if args.json:
        print(json.dumps([r.to_dict() for r in results], indent=2))
        return 0
    for r in results:
        v = r.values
        print(f"case {r.case!r}: {r.iterations} Newton iterations, max scaled residual "
              f"{r.max_residual:.1e}; pump flow {v['total.pump_flow_m3_s'] * 6e4:.2f} l/min, "
              f"pump power {v['total.pump_power_W'] / 1e3:.2f} kW")
        for n in net.nodes:
            print(f"  node {n.name:16s} {v[n.name + '.pressure_Pa'] / 1e5:9.4f} bar g "
                  f"{v[n.name + '.temperature_C']:8.2f} C")
        for b in net.bearings:
            print(f"  bearing {b.name:13s} {v[b.name + '.flow_l_min']:9.3f} l/min at "
                  f"{v[b.name + '.supply_pressure_Pa'] / 1e5:.4f} bar g, "
                  f"{v[b.name + '.supply_temperature_C']:.2f} C (min {b.element.min_flow_l_min:g} l/min)")
        for w in r.warnings:
            print(f"  warning: {w}")
    return 0


def _simulate(args) -> int:
    from tpjb.io import check_output_dir, check_output_file

    from .dynamics import simulate
    from .network import load_network

    net = load_network(args.network)
    if args.csv:
        check_output_file(args.csv, "--csv")
    if args.plot:
        check_output_dir(args.plot, "--plot")
    res = simulate(net)
    print(f"simulated {res.t[-1]:g} s in {len(res.t) - 1} output steps; events: "
          + (", ".join(f"{e.action} {e.target} at {e.t_s:g} s" for e in res.events) or "none"))
    for name, rep in res.bearings.items():
        first = rep["first_below_min_s"]
        print(f"  bearing {name:13s} min flow {rep['min_flow_l_min']:.3f} l/min at {rep['t_min_flow_s']:.3f} s; "
              + (f"below {rep['min_flow_limit_l_min']:g} l/min from {first:.3f} s "
                 f"({rep['time_above_min_after_first_event_s']:.3f} s after the first event), "
                 f"{rep['time_below_min_s']:.3f} s in all" if first is not None
                 else f"never below {rep['min_flow_limit_l_min']:g} l/min"))
    if args.csv:
        print(f"wrote {res.to_csv(args.csv)}", file=sys.stderr)
    if args.plot:
        for p in res.plot(args.plot, net):
            print(f"wrote {p}", file=sys.stderr)
    return 0


def _optimise(args) -> int:
    from pathlib import Path

    from tpjb.io import check_output_dir, check_output_file, write_text

    from .network import load_network
    from .optimise import check_writable_optimum, optimise, optimum_header, optimum_toml

    net = load_network(args.network)
    if args.plot:
        check_output_dir(args.plot, "--plot")
    if args.out:
        check_output_file(args.out, "--out")
        check_writable_optimum(net, None)
    res = optimise(net)
    if not args.no_verify:
        from .verify import verify_optimum

        res.full_model = verify_optimum(net, res, progress=lambda m: print(m, file=sys.stderr))
    print(json.dumps(res.to_dict(), indent=2) if args.json else format_optimum(res, args.verbose))
    if args.plot:
        print(f"wrote {plot_optimum(res, net, args.plot)}", file=sys.stderr)
    if args.out:
        text = optimum_toml(Path(args.network).read_text(),
                            {k: v["optimum"] for k, v in res.variables.items()},
                            optimum_header(res, args.network), Path(args.network).parent,
                            Path(args.out).parent)
        print(f"wrote {write_text(args.out, text, '--out')}", file=sys.stderr)
    if res.full_model is not None and not res.full_model["passed"]:
        fails = res.full_model["failures"]
        print(f"tpjb: not confirmed by the full model: {fails[0]}"
              + (f" (and {len(fails) - 1} more)" if len(fails) > 1 else ""), file=sys.stderr)
        return 4
    return 0


def _refine(args) -> int:
    from tpjb.errors import ConfigError
    from tpjb.io import check_output_dir, check_output_file
    from tpjb.surrogates.refine import default_laws_path, refine
    from tpjb.training.space import load_space
    from tpjb.training.store import Store

    from .verify import format_verification

    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers: must be >= 1, got {args.workers}")
    for name in ("start", "budget", "per_iteration"):
        v = getattr(args, name)
        if v < 1:
            raise ConfigError(f"--{name.replace('_', '-')}: must be >= 1, got {v}")
    space = load_space(args.space)
    store = Store(check_output_dir(args.store, "--store"))
    laws_out = check_output_file(args.laws_out or default_laws_path(store.path), "--laws-out")
    out = sys.stderr if args.json else sys.stdout
    res = refine(args.network, space, store, start=args.start, budget=args.budget,
                 per_iteration=args.per_iteration, laws_out=laws_out, workers=args.workers,
                 scheduler=args.scheduler, report=lambda line: print(line, file=out, flush=True))
    if args.json:
        print(json.dumps(res.to_dict(), indent=2))
    else:
        if res.full_model is not None:
            print(format_verification(res.full_model))
        print(f"{res.runs} full-model runs in the store ({res.verification_runs} more to verify), "
              f"{res.wall_s:.0f} s; laws: {res.laws}")
    if res.passed:
        return 0
    if res.early:  # as `tpjb train run`: 130 interrupted, 3 a worker died
        print(f"tpjb: refine stopped: {res.stopped}", file=sys.stderr)
        return 130 if res.stopped.startswith("interrupted") else 3
    last = res.history[-1]["failures"] if res.history else []
    print(f"tpjb: not confirmed by the full model: {res.stopped}"
          + (f"; last: {last[0]}" if last else ""), file=sys.stderr)
    return 4


def format_optimum(res, verbose=False) -> str:
    """The optimisation result as text: objective, the constraints the start breaks (why the
    objective may have to rise), variables, the active constraints (with ``verbose`` the
    inactive ones too), re-solve."""
    lines = [f"IPOPT {res.ipopt_status} in {res.iterations} iterations ({res.solve_time_s:.3f} s, "
             f"build {res.build_time_s:.3f} s) over cases {', '.join(res.cases)}",
             f"  objective ({res.objective}, mean over cases): {res.objective_start:.4f} -> "
             f"{res.objective_optimum:.4f} {res.objective_unit}"]
    if res.start_violations:
        lines.append(f"  the start breaks {len(res.start_violations)} constraint(s), which the "
                     "optimum meets:")
        lines += [f"    {v['name']:52s} value {v['value']:.6g} {v['unit']}, violated by "
                  f"{v['violation']:.3g} {v['unit']}" for v in res.start_violations]
    else:
        lines.append("  the start meets every constraint")
    for k, v in res.variables.items():
        lines.append(f"  {k:32s} {v['start']:.6g} -> {v['optimum']:.6g}   [{v['low']:g}, {v['high']:g}]")
    active = set(res.active)
    bounds = [a for a in res.active if a not in {c["name"] for c in res.constraints}]
    lines.append(f"  active at the optimum: {len(active) - len(bounds)} of {len(res.constraints)} "
                 f"constraints, {len(bounds)} of the variables' bounds")
    shown = [c for c in res.constraints if verbose or c["name"] in active]
    for c in shown:
        tag = "" if c["name"] in active else "  (inactive)"
        lines.append(f"    {c['name']:52s} value {c['value']:.6g} {c['unit']}, slack {c['slack']:.3g}, "
                     f"multiplier {c['multiplier']:.3g}{tag}")
    lines += [f"    {b}" for b in bounds]
    if not verbose and len(shown) < len(res.constraints):
        lines.append(f"  {len(res.constraints) - len(shown)} inactive constraints not listed "
                     "(--verbose lists them; --json has them all)")
    ver = res.verification
    lines.append(f"  re-solved at the optimum by the rootfinder: max state difference "
                 f"{ver['max_state_difference_scaled']:.1e} (scaled), max constraint violation "
                 f"{ver['max_constraint_violation']:.1e}")
    lines += [f"  warning: {w}" for w in ver.get("warnings", [])]
    val = res.validity
    if val.get("surrogate_bearings"):
        m = val["min_sump_pressure_fraction"]
        lines.append("  validity: " + (f"every sump >= {100 * m:g} % of its supply pressure"
                                       if m > 0 else "no sump margin")
                     + ("; surrogate inputs inside their training box" if val["inside_box"]
                        else "; surrogates may extrapolate outside their box")
                     + (f"; RELAXED: {', '.join(val['relaxed'])}" if val["relaxed"] else "")
                     + (f"; NOT APPLIED ({'; '.join(val['unconstrained'])})"
                        if val["unconstrained"] else ""))
    if res.full_model is not None:
        from .verify import format_verification

        lines.append(format_verification(res.full_model))
    elif val.get("surrogate_bearings"):
        lines.append("  NOT CONFIRMED by the full model (--no-verify): the surrogates' optimum "
                     "is unchecked")
    return "\n".join(lines)


def plot_optimum(res, net, out_dir):
    """``network_optimum.png``: design variables (start, optimum) and bearing flows per case."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from tpjb.io import check_output_dir, save_figure

    out = check_output_dir(out_dir, "plot")
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    names = list(res.variables)
    x = np.arange(len(names))
    rel = lambda key: [res.variables[k][key] / res.variables[k]["high"] for k in names]  # noqa: E731
    ax[0].bar(x - 0.2, rel("start"), 0.4, label="start")
    ax[0].bar(x + 0.2, rel("optimum"), 0.4, label="optimum")
    ax[0].set_xticks(x, names, rotation=60, ha="right", fontsize=7)
    ax[0].set_ylabel("value / upper bound")
    ax[0].legend()
    bearings = [b.name for b in net.bearings]
    xb = np.arange(len(bearings))
    for i, r in enumerate(res.steady):
        ax[1].bar(xb + (i - len(res.steady) / 2 + 0.5) * 0.8 / len(res.steady),
                  [r.values[f"{b}.flow_l_min"] for b in bearings], 0.8 / len(res.steady), label=r.case)
    for j, b in enumerate(net.bearings):
        ax[1].hlines(b.element.min_flow_l_min, j - 0.45, j + 0.45, color="k", lw=1)
    ax[1].set_xticks(xb, bearings, rotation=60, ha="right", fontsize=7)
    ax[1].set_ylabel("bearing flow at the optimum [l/min] (bars: minimum)")
    ax[1].legend(fontsize=7)
    fig.tight_layout()
    return save_figure(fig, out / "network_optimum.png", "plot", dpi=120)
