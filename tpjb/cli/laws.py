"""``tpjb laws``: fit the heuristic bearing laws on a training store, print and validate them.

    tpjb laws fit STORE --out LAWS.json [--degree D] [--flow-degree F]
    tpjb laws show LAWS.json [--json]
    tpjb laws report LAWS.json [--test STORE2] [--measured [CSV]] [--json] [--plot DIR]
    tpjb laws export LAWS.json --out F.casadi [--outputs a,b,..]
    tpjb laws predict LAWS.json --at NAME=VALUE [NAME=VALUE ...] [--at ...] [--extrapolate] [--json]
    tpjb demo [--out DIR] [--samples N] [--test-samples M] [--workers K]

Exit codes: 0 done, 2 bad input (one line naming what is wrong).
"""

from __future__ import annotations

import json
import sys

from tpjb.cli.predict import add_point_arguments


def register(pl) -> None:
    ls = pl.add_subparsers(dest="laws_command", required=True)
    f = ls.add_parser("fit", help="fit every law the store supports")
    f.add_argument("store", metavar="STORE")
    f.add_argument("--out", required=True, metavar="LAWS.json", help="laws file to write (JSON)")
    f.add_argument("--degree", type=int, default=3, metavar="D",
                   help="total degree of the response-surface laws (default 3)")
    f.add_argument("--flow-degree", type=int, default=2, metavar="F",
                   help="total degree of the flow law's pad-draw exponent (default 2; 1 is a "
                        "power law in the groups)")
    f.set_defaults(run=_fit)
    s = ls.add_parser("show", help="print the laws: formulas, coefficients, range of validity")
    s.add_argument("laws", metavar="LAWS.json")
    s.add_argument("--json", action="store_true")
    s.set_defaults(run=_show)
    r = ls.add_parser("report", help="errors against held-out runs and the measured flows")
    r.add_argument("laws", metavar="LAWS.json")
    r.add_argument("--test", metavar="STORE", help="store of full-model runs not used to fit")
    r.add_argument("--measured", nargs="?", const="", metavar="CSV",
                   help="measured flows (default: the bundled Table 6.1 rows)")
    r.add_argument("--case", metavar="CASE.toml",
                   help="full-model case of the --measured comparison: the base case of the laws' "
                        "space (default: the bundled Step-1 case)")
    r.add_argument("--json", action="store_true")
    r.add_argument("--plot", metavar="DIR", help="write laws_parity.png, laws_flow_measured.png")
    r.set_defaults(run=_report)
    e = ls.add_parser("export", help="write the laws as a casadi.Function file")
    e.add_argument("laws", metavar="LAWS.json")
    e.add_argument("--out", required=True, metavar="F.casadi", help="file for casadi.Function.save")
    e.add_argument("--outputs", metavar="a,b,..", help="comma-separated outputs (default: all)")
    e.set_defaults(run=_export)
    p = ls.add_parser("predict", help="outputs at one operating point")
    p.add_argument("laws", metavar="LAWS.json")
    add_point_arguments(p)
    p.set_defaults(run=_predict)


def _fit(args) -> int:
    from tpjb.errors import ConfigError
    from tpjb.io import check_output_file
    from tpjb.surrogates.laws.bearing import FLOW_STD, BearingLaws

    for name, v in (("--degree", args.degree), ("--flow-degree", args.flow_degree)):
        if not 1 <= v <= 6:
            raise ConfigError(f"{name}: must be an integer in [1, 6], got {v}")
    check_output_file(args.out, "--out")
    laws = BearingLaws(degree=args.degree, flow_degree=args.flow_degree).fit(args.store)
    path = laws.save(args.out)
    n = laws.provenance_["n_samples"]
    fed = "" if laws.n_fed_ == n else (f"; response surfaces on the {laws.n_fed_} with every sump "
                                       f"pressurised, groups {', '.join(laws.surface_features_)}")
    std = FLOW_STD in laws.outputs_
    n_laws = len(laws.outputs_) - len(laws.validity_outputs_) - std
    cal = f"; {FLOW_STD} from the base case's [calibration]" if std else ""
    print(f"fitted {n_laws} laws on {n} samples over {', '.join(laws.names_)} "
          f"(groups {', '.join(laws.features_)}{fed}{cal}) -> {path}")
    return 0


def _show(args) -> int:
    from tpjb.surrogates.laws.bearing import load

    laws = load(args.laws)
    print(json.dumps(laws.to_state()[0], indent=1) if args.json else laws.describe())
    return 0


def _report(args) -> int:
    from tpjb.errors import ConfigError
    from tpjb.fullmodel.validation.flow_rates import default_data, flow_case, read_rows
    from tpjb.io import check_output_dir
    from tpjb.surrogates.laws.bearing import load
    from tpjb.surrogates.laws.report import format_report, held_out, measured, plot
    from tpjb.training.store import Store

    if args.test is None and args.measured is None:
        raise ConfigError("laws report: give --test STORE and/or --measured [CSV]")
    laws = load(args.laws)
    if args.plot:
        check_output_dir(args.plot, "--plot")
    arrays = None
    if args.test:
        test = Store(args.test)
        if test.design().space.base_hash() != laws.base_hash_:
            raise ConfigError(f"--test: the store {args.test} was run on another bearing case "
                              "than the laws were fitted on")
        arrays = test.to_arrays()
    h = held_out(laws, arrays) if arrays is not None else None
    if args.case is not None and args.measured is None:
        raise ConfigError("laws report: --case is the full-model case of --measured; give "
                          "--measured too")
    m = measured(laws, read_rows(args.measured or default_data()), case=flow_case(args.case),
                 case_name=args.case) if args.measured is not None else None
    if args.json:
        public = {"held_out": None if h is None else {k: v for k, v in h.items()
                                                      if k != "predictions"},
                  "measured": m}
        print(json.dumps(public, indent=2))
    else:
        print(format_report(h, m))
    if args.plot:
        for p in plot(laws, h, m, arrays, args.plot):
            print(f"wrote {p}", file=sys.stderr)
    return 0


def _export(args) -> int:
    from tpjb.io import check_output_file
    from tpjb.surrogates.casadi_files import save_function
    from tpjb.surrogates.laws.bearing import load

    laws = load(args.laws)
    check_output_file(args.out, "--out")
    outputs = None if not args.outputs else [k.strip() for k in args.outputs.split(",")]
    f = laws.to_casadi(outputs)
    save_function(f, args.out, "--out")
    print(f"wrote {args.out}: casadi.Function {f.name()} inputs {', '.join(f.name_in())}; "
          f"outputs {', '.join(f.name_out())}")
    return 0


def _predict(args) -> int:
    from tpjb.cli.predict import point, report
    from tpjb.surrogates.laws.bearing import load

    laws = load(args.laws)
    values = point(args.at, laws.names_, laws.low_, laws.high_, args.extrapolate)
    X = laws.inputs({k: [v] for k, v in values.items()})
    out = {k: v[0].item() for k, v in laws.predict(X).items()}
    print(report(f"laws {args.laws}", values, out, bool(laws.out_of_domain(X)[0]), args.json))
    return 0


def register_demo(d) -> None:
    d.add_argument("--out", default="tpjb_demo", metavar="DIR", help="folder for every result (default "
                                                      "tpjb_demo; a rerun resumes its stores)")
    d.add_argument("--samples", type=int, default=128, metavar="N", help="training runs (default 128)")
    d.add_argument("--test-samples", type=int, default=32, metavar="M", help="held-out runs (default 32)")
    d.add_argument("--workers", type=int, default=None, metavar="K", help="processes (default: CPUs)")
    d.set_defaults(run=_demo)


def _demo(args) -> int:
    from tpjb.workflows.demo import format_summary, run_demo

    s = run_demo(args.out, args.samples, args.test_samples, args.workers)
    print(format_summary(s, args.out))
    return 0
