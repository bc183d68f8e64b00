"""``tpjb rom``: fit reduced bearing models on a training store and validate them.

    tpjb rom fit STORE --out MODEL.npz [--method rbf|gp|mlp] [--energy E] [--no-fields]
    tpjb rom report MODEL.npz --test STORE2 [--json] [--plot DIR]
    tpjb rom predict MODEL.npz --at NAME=VALUE [NAME=VALUE ...] [--at ...] [--extrapolate] [--json]

The model file is one .npz of arrays with a JSON header (``rom.model_file``); a pickle is
refused. Exit codes: 0 done, 2 bad input (one line naming what is wrong).
"""

from __future__ import annotations

import json
import sys

from tpjb.cli.predict import add_point_arguments


# --method names -> the regressions of rom.regression they stand for (the one place the names
# are mapped; by class name, so that the parser is built without importing scikit-learn)
METHODS = {"rbf": "RBFInterpolant", "gp": "GaussianProcess", "mlp": "MLP"}


def estimator_of(method: str):
    """A default instance of the regression ``--method`` names."""
    from tpjb.rom import regression

    return getattr(regression, METHODS[method])()


def register(pr) -> None:
    rs = pr.add_subparsers(dest="rom_command", required=True)
    f = rs.add_parser("fit", help="fit a reduced model on a training store")
    f.add_argument("store", metavar="STORE")
    f.add_argument("--out", required=True, metavar="MODEL.npz",
                   help="model file to write (.npz: arrays and a JSON header)")
    f.add_argument("--method", default="rbf", choices=list(METHODS),
                   help="rbf (default: fast, interpolating), gp (most accurate, with an error "
                        "indicator, slower), mlp (torch)")
    f.add_argument("--energy", type=float, default=0.99999, metavar="E", help="POD energy kept per field")
    f.add_argument("--no-fields", action="store_true", help="scalar outputs only")
    f.set_defaults(run=_fit)
    r = rs.add_parser("report", help="held-out errors against a test store")
    r.add_argument("model", metavar="MODEL.npz")
    r.add_argument("--test", required=True, metavar="STORE2", help="store of full-model runs not used to fit")
    r.add_argument("--json", action="store_true")
    r.add_argument("--plot", metavar="DIR", help="write predicted_vs_true.png, error_vs_parameters.png")
    r.set_defaults(run=_report)
    p = rs.add_parser("predict", help="outputs at one operating point")
    p.add_argument("model", metavar="MODEL.npz")
    add_point_arguments(p)
    p.set_defaults(run=_predict)


def _fit(args) -> int:
    from tpjb.errors import ConfigError
    from tpjb.io import check_output_file

    from tpjb.rom.reduced import ReducedBearing

    if not 0 < args.energy <= 1:
        raise ConfigError(f"--energy: must be in (0, 1], got {args.energy:g}")
    out = check_output_file(args.out, "--out")
    if out.suffix.lower() != ".npz":
        raise ConfigError(f"--out: the model file must end in .npz, got {out.name!r}")
    m = ReducedBearing(estimator_of(args.method), energy=args.energy, fields=not args.no_fields)
    m.fit(args.store)
    path = m.save(out)
    modes = ", ".join(f"{k} {p.n_modes_}" for k, p in m.pods_.items())
    print(f"fitted {args.method} on {m.provenance_['n_samples']} samples over "
          f"{', '.join(m.names_)} in {m.fit_time_s_:.1f} s; {len(m.columns_)} outputs"
          + (f"; POD modes: {modes}" if modes else "") + f" -> {path}")
    return 0


def _report(args) -> int:
    from tpjb.errors import ConfigError
    from tpjb.io import check_output_dir
    from tpjb.training.store import Store

    from tpjb.rom.reduced import ReducedBearing
    from tpjb.rom.report import format_report, held_out, plot_report

    if args.plot:
        check_output_dir(args.plot, "--plot")
    model = ReducedBearing.load(args.model)
    test = Store(args.test)
    if test.design().space.base_hash() != model.space_.base_hash():
        raise ConfigError(f"--test: the store {args.test} was run on another bearing case than "
                          "the model was fitted on")
    arrays = test.to_arrays()
    rep = held_out(model, arrays)
    public = {k: v for k, v in rep.items() if not k.startswith("_")}
    print(json.dumps(public, indent=2) if args.json else format_report(rep))
    if args.plot:
        for p in plot_report(rep, arrays, args.plot):
            print(f"wrote {p}", file=sys.stderr)
    return 0


def _predict(args) -> int:
    from tpjb.cli.predict import point, report
    from tpjb.rom.reduced import ReducedBearing

    model = ReducedBearing.load(args.model)
    values = point(args.at, model.names_, model.low_, model.high_, args.extrapolate)
    pred = model.predict({k: [v] for k, v in values.items()})
    out = {k: v[0].tolist() for k, v in pred.outputs.items()}
    std = {k: v[0].tolist() for k, v in pred.std.items()}
    print(report(f"reduced model {args.model}", values, out, bool(pred.out_of_domain[0]),
                 args.json, {"std": std}))
    return 0
