"""Speed of the heuristic laws against their targets (one thread).

Prints, for a fitted laws file: numpy evaluation per operating point in a vectorised batch of
10,000 points, for the flow law alone and for every law together (target <= 5 us); the
CasADi function of the flow law and of every law, one call from Python with named scalar
arguments and packed as one input and one output vector (target <= 50 us); and one call of
the packed function's Jacobian with respect to the inputs (target <= 100 us); and, for
scale, the named call of a function with the same inputs and outputs that computes nothing
(the cost of CasADi's Python call itself). Medians and minima over repeated calls.
Run: python benchmarks/bench_laws.py LAWS.json
"""

import argparse
import os
import time
import warnings

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import casadi as ca  # noqa: E402
import numpy as np  # noqa: E402

from tpjb.surrogates.laws.bearing import load  # noqa: E402


def timings(f, repeat):
    t = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        t.append(time.perf_counter() - t0)
    return np.median(t), np.min(t)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("laws")
    args = ap.parse_args()
    laws = load(args.laws)
    # random points of the box: some drain a sump, which predict warns about; speed only here
    warnings.filterwarnings("ignore", "laws.predict: at .* drain a sump")
    rng = np.random.default_rng(0)
    X = laws.low_ + (laws.high_ - laws.low_) * rng.random((10_000, len(laws.names_)))
    print(f"laws {args.laws}: {len(laws.outputs_)} outputs ({len(laws.validity_outputs_)} of "
          f"them validity outputs) over {', '.join(laws.names_)}")
    sets = [("flow law", ["supply_flow_m3_s", "sump_pressure_Pa"]), ("every law", laws.outputs_)]
    for label, outs in sets:
        if laws.flow_ is None and label == "flow law":
            continue
        laws.predict(X[:10], outs)
        med, mn = timings(lambda: laws.predict(X, outs), 7)
        print(f"  numpy, {label:9s} ({len(outs):2d} outputs): {med / len(X) * 1e6:6.2f} us/point "
              f"median, {mn / len(X) * 1e6:6.2f} min (batch of {len(X)}; target <= 5 us)")
    x0 = [float(v) for v in X[0]]
    for label, outs in sets:
        if laws.flow_ is None and label == "flow law":
            continue
        f = laws.to_casadi(outs)
        # the same function packed as one input vector and one output vector, as an optimiser
        # or a plant model sees it: no per-argument Python conversion
        x = ca.SX.sym("x", len(x0))
        packed = ca.Function("packed", [x], [ca.vertcat(*f(*ca.vertsplit(x)))], {"cse": True})
        jac = ca.Function("jacobian_packed", [x], [ca.jacobian(packed(x), x)], {"cse": True})
        xd = ca.DM(x0)
        np.testing.assert_allclose(np.array(packed(xd)).ravel(),
                                   [float(v) for v in f(*x0)] if len(outs) > 1 else [float(f(*x0))],
                                   rtol=1e-14)
        # the same inputs and outputs around no expression: what CasADi's Python call itself
        # costs (one conversion per scalar argument and per output)
        ys = [ca.SX.sym(k) for k in laws.names_]
        trivial = ca.Function("trivial", ys, [ys[i % len(ys)] for i in range(len(outs))])
        for name, g in (("named call", lambda: f(*x0)),
                        ("packed call", lambda: packed(xd)),
                        (f"Jacobian {len(outs)}x{len(x0)}", lambda: jac(xd)),
                        ("named call of a function computing nothing", lambda: trivial(*x0))):
            med, mn = timings(g, 3000)
            target = ("" if "nothing" in name else
                      f" (target <= {100 if name.startswith('Jacobian') else 50} us)")
            print(f"  casadi, {label:9s} {name:15s} {med * 1e6:6.1f} us median, {mn * 1e6:6.1f} "
                  f"min{target}")


if __name__ == "__main__":
    main()
