"""``tpjb rom``: fit reduced bearing models on a training store and validate them.

    tpjb rom fit STORE --out MODEL.pkl [--method rbf|gp|mlp] [--energy E] [--no-fields]
    tpjb rom report MODEL.pkl --test STORE2 [--json] [--plot DIR]
    tpjb rom predict MODEL.pkl --at name=value [name=value ...] [--json]

Exit codes: 0 done, 2 bad input (one line naming what is wrong).
"""

from __future__ import annotations

import json
import sys


def register(pr) -> None:
    rs = pr.add_subparsers(dest="rom_command", required=True)
    f = rs.add_parser("fit", help="fit a reduced model on a training store")
    f.add_argument("store")
    f.add_argument("--out", required=True, help="model file to write (one pickle)")
    f.add_argument("--method", default="rbf", choices=["gp", "rbf", "mlp"],
                   help="rbf (default: fast, interpolating), gp (most accurate, with an error "
                        "indicator, slower), mlp (torch)")
    f.add_argument("--energy", type=float, default=0.99999, help="POD energy kept per field")
    f.add_argument("--no-fields", action="store_true", help="scalar outputs only")
    f.set_defaults(run=_fit)
    r = rs.add_parser("report", help="held-out errors against a test store")
    r.add_argument("model")
    r.add_argument("--test", required=True, help="store of full-model runs not used to fit")
    r.add_argument("--json", action="store_true")
    r.add_argument("--plot", metavar="DIR", help="write predicted_vs_true.png, error_vs_parameters.png")
    r.set_defaults(run=_report)
    p = rs.add_parser("predict", help="outputs at one operating point")
    p.add_argument("model")
    p.add_argument("--at", nargs="+", required=True, metavar="NAME=VALUE")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=_predict)


def _fit(args) -> int:
    from tpjb.fullmodel.errors import ConfigError

    from .reduced import ReducedBearing

    if not 0 < args.energy <= 1:
        raise ConfigError(f"--energy: must be in (0, 1], got {args.energy:g}")
    m = ReducedBearing(method=args.method, energy=args.energy, fields=not args.no_fields)
    m.fit(args.store)
    path = m.save(args.out)
    modes = ", ".join(f"{k} {p.n_modes_}" for k, p in m.pods_.items())
    print(f"fitted {args.method} on {m.provenance_['n_samples']} samples over "
          f"{', '.join(m.names_)} in {m.fit_time_s_:.1f} s; {len(m.columns_)} outputs"
          + (f"; POD modes: {modes}" if modes else "") + f" -> {path}")
    return 0


def _report(args) -> int:
    from tpjb.training.store import Store

    from .reduced import load
    from .report import format_report, held_out, plot_report

    from tpjb.fullmodel.errors import ConfigError

    model = load(args.model)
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
    from tpjb.fullmodel.errors import ConfigError

    from .reduced import load

    model = load(args.model)
    values = {}
    for item in args.at:
        name, sep, v = item.partition("=")
        if not sep:
            raise ConfigError(f"--at: expected NAME=VALUE, got {item!r}")
        try:
            values[name] = float(v)
        except ValueError:
            raise ConfigError(f"--at {name}: not a number: {v!r}") from None
    pred = model.predict(values)
    out = {k: v[0].tolist() for k, v in pred.outputs.items()}
    std = {k: v[0].tolist() for k, v in pred.std.items()}
    if args.json:
        print(json.dumps({"outputs": out, "std": std,
                          "out_of_domain": bool(pred.out_of_domain[0])}, indent=2))
    else:
        flag = "  OUT OF THE TRAINING DOMAIN (extrapolated)" if pred.out_of_domain[0] else ""
        print(f"reduced model at {values}{flag}")
        for k, v in out.items():
            print(f"  {k:28s} {v}")
    return 0
