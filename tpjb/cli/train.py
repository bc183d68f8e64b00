"""``tpjb train``: designs, runs and status of training datasets.

    tpjb train design SPACE.toml -n N --out DESIGN.json [--method sobol|lhs|grid] [--seed S]
                      [--levels K] [--csv POINTS.csv]
    tpjb train extend DESIGN.json -n N [--out DESIGN2.json]
    tpjb train run DESIGN.json --out STORE [--workers K | --scheduler ADDRESS] [--retry-failed]
    tpjb train status STORE [--json]

A run into an existing store resumes it: only samples without a record that reads back whole
are computed (and the failed ones with ``--retry-failed``); one run at a time. Exit codes: 0
done, 2 bad input (also: the store is in use, a record cannot be written), 3 stopped early (a
worker died, the scheduler lost), 130 interrupted, 143 terminated (SIGTERM).
"""

from __future__ import annotations

import json
import sys


def stop_code(stopped: str) -> int:
    """The exit code of a run stopped early: 130 Ctrl-C, 143 SIGTERM, 3 otherwise (a worker
    or the scheduler lost)."""
    return 130 if stopped.startswith("interrupted") else 143 if stopped.startswith(
        "terminated") else 3


def register(pt) -> None:
    tsub = pt.add_subparsers(dest="train_command", required=True)
    d = tsub.add_parser("design", help="a design of experiments over a parameter space")
    d.add_argument("space", metavar="SPACE.toml", help="parameter space (TOML)")
    d.add_argument("-n", type=int, metavar="N",
                   help="number of points (without --csv; grid: see --levels)")
    d.add_argument("--out", required=True, metavar="DESIGN.json", help="design file to write (JSON)")
    d.add_argument("--method", default="sobol", choices=["sobol", "lhs", "grid"])
    d.add_argument("--seed", type=int, default=0, metavar="S",
                   help="random seed (reproducible designs)")
    d.add_argument("--levels", type=int, metavar="L", help="grid: levels per parameter")
    d.add_argument("--csv", metavar="POINTS", help="take the points from a CSV instead")
    d.set_defaults(run=_design)
    e = tsub.add_parser("extend", help="add points to a Sobol / LHS design, earlier ones unchanged")
    e.add_argument("design", metavar="DESIGN.json")
    e.add_argument("-n", type=int, required=True, metavar="N", help="points to add")
    e.add_argument("--out", metavar="DESIGN2.json", help="write here instead of in place")
    e.set_defaults(run=_extend)
    r = tsub.add_parser("run", help="run (or resume) a design into a dataset store")
    r.add_argument("design", metavar="DESIGN.json")
    r.add_argument("--out", required=True, metavar="STORE", help="store directory")
    g = r.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, metavar="K", help="local worker processes (default: the CPUs)")
    g.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler, e.g. tcp://host:8786")
    r.add_argument("--retry-failed", action="store_true", help="rerun failed samples too")
    r.set_defaults(run=_run)
    s = tsub.add_parser("status", help="counts, failures and timings of a store")
    s.add_argument("store", metavar="STORE")
    s.add_argument("--json", action="store_true")
    s.set_defaults(run=_status)


def _design(args) -> int:
    from tpjb.errors import ConfigError
    from tpjb.io import check_output_file

    from tpjb.training.design import design_from_csv, make_design
    from tpjb.training.space import load_space

    if (args.n is None) == (args.csv is None):
        raise ConfigError("-n / --csv: give the number of points or a CSV of points, not both")
    space = load_space(args.space)
    check_output_file(args.out, "--out")
    if args.csv:
        design = design_from_csv(space, args.csv)
    else:
        design = make_design(space, args.n, args.method, args.seed, args.levels)
    design.save(args.out)
    print(f"{len(design)} points ({design.method}, seed {design.seed}) over "
          f"{', '.join(space.names)} -> {args.out}")
    return 0


def _extend(args) -> int:
    from tpjb.errors import ConfigError
    from tpjb.io import check_output_file

    from tpjb.training.design import extend, load_design

    if args.n < 1:
        raise ConfigError(f"-n: must be >= 1, got {args.n}")
    design = load_design(args.design)
    check_output_file(args.out or args.design, "--out")
    design = extend(design, args.n)
    design.save(args.out or args.design)
    print(f"{len(design)} points -> {args.out or args.design}")
    return 0


def _run(args) -> int:
    from tpjb.errors import ConfigError
    from tpjb.io import check_output_dir

    from tpjb.training.design import load_design
    from tpjb.training.runner import run
    from tpjb.training.store import Store

    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers: must be >= 1, got {args.workers}")
    design = load_design(args.design)
    store = Store(check_output_dir(args.out, "--out", create=False))  # created once it runs
    summary = run(design, store, workers=args.workers, scheduler=args.scheduler,
                  retry_failed=args.retry_failed)
    st = store.status()
    rerun = (f" ({summary['rerun']} task(s) rerun by Dask: lost with a worker or failed on it)"
             if summary.get("rerun") else "")
    print(f"computed {summary['computed']} samples{rerun}; store: ok {st['ok']}, failed {st['failed']}, "
          f"pending {st['pending']}")
    if summary["stopped"]:
        print(f"stopped: {summary['stopped']}")
        print(f"tpjb: stopped: {summary['stopped']}", file=sys.stderr)
        return stop_code(summary["stopped"])
    return 0


def _status(args) -> int:
    from tpjb.training.store import Store

    st = Store(args.store).status()
    if args.json:
        print(json.dumps(st, indent=2))
        return 0
    damaged = f" (damaged {st['damaged']}: the next run recomputes them)" if st["damaged"] else ""
    print(f"total {st['total']}: ok {st['ok']}, failed {st['failed']}, pending {st['pending']}"
          + damaged)
    print(f"wall time per sample: mean {st['wall_s_mean'] * 1e3:.1f} ms, median "
          f"{st['wall_s_median'] * 1e3:.1f} ms, max {st['wall_s_max'] * 1e3:.1f} ms")
    for f in st["failures"][:20]:
        print(f"  sample {f['index']}: {f['error']}")
    if len(st["failures"]) > 20:
        print(f"  ... {len(st['failures']) - 20} more failures (see --json)")
    return 0
