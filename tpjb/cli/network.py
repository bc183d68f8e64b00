"""``tpjb network``: steady solve, transient and design optimisation of a lube-oil network.

    tpjb network solve NET.toml [--case NAME] [--json]
    tpjb network simulate NET.toml [--csv FILE] [--plot DIR]
    tpjb network optimise NET.toml [--no-verify] [--json] [--plot DIR] [--out FILE] [--verbose]
    tpjb network refine NET.toml --space SPACE.toml --store DIR [--start 32] [--budget 128]
                        [--per-iteration 8] [--laws-out FILE] [--workers N | --scheduler ADDR]
                        [--json]

Exit codes (set by the caller's ``main``): 0 done, 2 bad input (ConfigError, one line),
3 no solution (ConvergenceError; ``refine``: also a worker or the scheduler lost), 4 an
optimum that the full model does not confirm (``optimise``, which checks every surrogate
bearing's optimum with the full model unless ``--no-verify``: the table and JSON are printed,
then one line naming the worst failure; ``refine``: the run budget spent before the full
model confirmed the optimum), 130 interrupted, 143 terminated (SIGTERM) (``refine``: the
finished runs are kept; run it again to resume).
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
    from tpjb.surrogates.network.network import load_network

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
    from tpjb.surrogates.network.dynamics import simulate
    from tpjb.surrogates.network.network import load_network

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

    from tpjb.io import check_output_dir, check_output_file, read_text, write_text
    from tpjb.surrogates.network.network import load_network
    from tpjb.surrogates.network.optimise import (
        check_writable_optimum, optimise, optimum_header, optimum_toml,
    )
    from tpjb.surrogates.network.report import format_optimum, plot_optimum

    net = load_network(args.network)
    if args.plot:
        check_output_dir(args.plot, "--plot")
    if args.out:
        check_output_file(args.out, "--out")
        check_writable_optimum(net, None)
    res = optimise(net)
    if not args.no_verify:
        from tpjb.workflows.verify import verify_optimum

        res.full_model = verify_optimum(net, res, progress=lambda m: print(m, file=sys.stderr))
    print(json.dumps(res.to_dict(), indent=2) if args.json else format_optimum(res, args.verbose))
    if args.plot:
        print(f"wrote {plot_optimum(res, net, args.plot)}", file=sys.stderr)
    if args.out:
        text = optimum_toml(read_text(args.network, "network"),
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
    from tpjb.surrogates.network.report import format_verification
    from tpjb.training.space import load_space
    from tpjb.training.store import Store
    from tpjb.workflows.refine import default_laws_path, refine

    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers: must be >= 1, got {args.workers}")
    for name in ("start", "budget", "per_iteration"):
        v = getattr(args, name)
        if v < 1:
            raise ConfigError(f"--{name.replace('_', '-')}: must be >= 1, got {v}")
    space = load_space(args.space)
    store = Store(check_output_dir(args.store, "--store", create=False))  # created once it runs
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
    if res.early:  # as `tpjb train run`: 130 interrupted, 143 terminated, 3 a worker or the scheduler lost
        print(f"tpjb: refine stopped: {res.stopped}", file=sys.stderr)
        from tpjb.cli.train import stop_code

        return stop_code(res.stopped)
    last = res.history[-1]["failures"] if res.history else []
    print(f"tpjb: not confirmed by the full model: {res.stopped}"
          + (f"; last: {last[0]}" if last else ""), file=sys.stderr)
    return 4
