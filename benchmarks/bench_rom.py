"""Speed of a fitted reduced bearing model against the full model it was trained on.

Prints, after loading MODEL (one thread): the time per operating point of the scalar outputs
in a vectorised batch of 10,000 points (targets <= 50 us), with and without the GP's error
indicator; one call with fields (target <= 1 ms); and the ratio to the full model's mean
wall time per sample recorded in the training store (target >= 10,000x for scalars).
Run: python benchmarks/bench_rom.py MODEL [--store STORE]
"""

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from tpjb.rom.reduced import ReducedBearing  # noqa: E402
from tpjb.rom.regression import GaussianProcess  # noqa: E402
from tpjb.training.store import Store  # noqa: E402


def best(f, repeat=5):
    t = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        t.append(time.perf_counter() - t0)
    return min(t)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("model")
    ap.add_argument("--store", help="training store (default: the one the model was fitted on)")
    args = ap.parse_args()
    t0 = time.perf_counter()
    m = ReducedBearing.load(args.model)
    t_load = time.perf_counter() - t0
    rng = np.random.default_rng(0)
    X = m.low_ + (m.high_ - m.low_) * rng.random((10_000, len(m.names_)))
    m.predict(X[:10], std=False)
    batch = best(lambda: m.predict(X, std=False), 3) / len(X)
    gp = isinstance(m.estimator, GaussianProcess)
    batch_std = best(lambda: m.predict(X, std=True), 1) / len(X) if gp else None
    single = best(lambda: m.predict(X[:1], fields=True, std=False), 20)
    status = Store(args.store or m.provenance_["store"]).status()
    full = status["wall_s_median"]
    print(f"model {args.model}: {type(m.estimator).__name__}, {len(m.columns_)} outputs over {', '.join(m.names_)}, "
          f"fitted on {m.provenance_['n_samples']} samples; load {t_load * 1e3:.0f} ms")
    print(f"scalar outputs, batch of 10,000: {batch * 1e6:.1f} us per point (target <= 50 us)"
          + (f"; with the GP error indicator {batch_std * 1e6:.1f} us" if gp else ""))
    print(f"one call with fields: {single * 1e3:.3f} ms (target <= 1 ms)")
    print(f"full model (median wall time per training sample): {full:.3f} s -> ratio "
          f"{full / batch:,.0f}x for scalars in batch (target >= 10,000x), {full / single:,.0f}x "
          "for a single call with fields")


if __name__ == "__main__":
    main()
