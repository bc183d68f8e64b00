"""Cross-film temperature representations against 40 layers: accuracy and cost (issue 31 item 1).

Accuracy, against ``[thermal] film_profile = "layers"`` with ``film_layers = 40`` (the
reference), on the seed test rig (examples/test_rig_tehd.toml, TEHD) at 8000 and 20000 rpm
and on Fillon et al. 1992 (examples/fillon1992_4pad_lbp.toml, THD) at 4000 rpm: the maximum
pad temperature (target within 0.2 K), the outlet temperature of each pad (largest
difference, target 0.1 K), and the stiffness and damping matrices (largest entry difference
over the matrix's largest entry, target 0.5 %). Candidates: ``film_profile = "modes"`` with
``film_modes = M`` (``thermal/film_modes.py``) and the 10 layers of today's default.

Cost: the cold-start static TEHD solve (incl. K, C) of examples/test_rig_tehd.toml at 8000
rpm, each candidate timed alternately with the parabolic profile in the same process
(median of ``--repeat`` each), and its ratio to the parabola's (target <= 1.3). One thread.

The 40-layer reference takes several minutes per case; ``--cache FILE`` keeps its results
(JSON, written on the first run and read on later ones).
Run: python benchmarks/bench_cross_film.py [--modes 3 4 5 6 7 8] [--repeat 3] [--cache FILE]
"""

import argparse
import json
import os
import time
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from tpjb.fullmodel import load_case, solve_static  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
RIG = ROOT / "examples" / "test_rig_tehd.toml"
FILLON = ROOT / "examples" / "fillon1992_4pad_lbp.toml"
CASES = [(RIG, 8000), (RIG, 20000), (FILLON, 4000)]
TARGETS = {"Tpad": 0.2, "Tout": 0.1, "K": 0.5, "C": 0.5}


def variant(case, profile: str, n: int | None = None, rpm: float | None = None):
    """``case`` with the cross-film ``profile`` ("parabolic", "layers" or "modes") of ``n``
    layers or modes, at ``rpm``."""
    th = replace(case.physics.thermal, film_profile=profile)
    if profile == "layers":
        th = replace(th, film_layers=n)
    elif profile == "modes":
        th = replace(th, film_modes=n)
    op = case.operating if rpm is None else replace(case.operating, speed_rpm=float(rpm))
    # the 40-layer reference needs more than the default wall-time budget
    return replace(case, physics=replace(case.physics, thermal=th), operating=op,
                   solver=replace(case.solver, max_time_s=1e5))


def figures(r) -> dict:
    return {"Tpad": r.max_pad_temperature_C, "Tout": list(r.outlet_temperature_C),
            "K": r.stiffness_N_m, "C": r.damping_N_s_m, "it": r.outer_iterations}


def errors(f, ref) -> dict:
    """Differences against the reference: K, C as the largest entry difference over the
    reference matrix's largest entry [%]."""
    out = {"Tpad": f["Tpad"] - ref["Tpad"],
           "Tout": float(np.max(np.abs(np.subtract(f["Tout"], ref["Tout"]))))}
    for k in ("K", "C"):
        a, b = np.asarray(f[k]), np.asarray(ref[k])
        out[k] = 100 * float(np.abs(a - b).max() / np.abs(b).max())
    return out


def reference(cache: Path | None, n_layers: int) -> dict:
    refs = {}
    if cache is not None and cache.exists():
        refs = json.loads(cache.read_text())
    for path, rpm in CASES:
        key = f"{path.name}@{rpm}"
        if key not in refs:
            t = time.perf_counter()
            refs[key] = figures(solve_static(variant(load_case(path), "layers", n_layers, rpm)))
            refs[key]["s"] = time.perf_counter() - t
            if cache is not None:
                cache.write_text(json.dumps(refs, indent=1))
    return refs


def timing(candidates, repeat: int) -> dict:
    """Median solve time [s] of each candidate and of the parabola, interleaved."""
    base = load_case(RIG)
    cases = {"parabolic": variant(base, "parabolic")}
    cases.update({name: variant(base, p, n) for name, (p, n) in candidates.items()})
    for c in cases.values():  # the pad FE operators and first-call costs
        solve_static(c)
    times = {name: [] for name in cases}
    for _ in range(repeat):
        for name, c in cases.items():
            t = time.perf_counter()
            solve_static(c)
            times[name].append(time.perf_counter() - t)
    return {name: float(np.median(t)) for name, t in times.items()}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--modes", type=int, nargs="+", default=[3, 4, 5, 6, 7, 8])
    ap.add_argument("--layers", type=int, nargs="+", default=[10])
    ap.add_argument("--reference-layers", type=int, default=40)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--cache", type=Path, default=None)
    args = ap.parse_args()
    refs = reference(args.cache, args.reference_layers)
    candidates = {f"modes {m}": ("modes", m) for m in args.modes}
    candidates.update({f"layers {n}": ("layers", n) for n in args.layers})
    print(f"reference: {args.reference_layers} layers; targets: max pad temperature "
          f"{TARGETS['Tpad']} K, outlet {TARGETS['Tout']} K, K and C {TARGETS['K']} % (largest "
          f"entry difference / largest entry)")
    print(f"{'case':26s} {'profile':10s} {'T_pad C':>8s} {'dT_pad K':>8s} {'dT_out K':>8s} "
          f"{'dK %':>6s} {'dC %':>6s} {'iter':>4s}  targets")
    worst = {name: {k: 0.0 for k in TARGETS} for name in candidates}
    for path, rpm in CASES:
        key = f"{path.name}@{rpm}"
        ref = refs[key]
        print(f"{key:26s} {'ref':10s} {ref['Tpad']:8.2f} {'':8s} {'':8s} {'':6s} {'':6s} "
              f"{ref['it']:4d}")
        for name, (p, n) in candidates.items():
            f = figures(solve_static(variant(load_case(path), p, n, rpm)))
            e = errors(f, ref)
            for k in TARGETS:
                worst[name][k] = max(worst[name][k], abs(e[k]))
            ok = all(abs(e[k]) <= TARGETS[k] for k in TARGETS)
            print(f"{key:26s} {name:10s} {f['Tpad']:8.2f} {e['Tpad']:+8.3f} {e['Tout']:8.3f} "
                  f"{e['K']:6.2f} {e['C']:6.2f} {f['it']:4d}  {'met' if ok else 'missed'}")
    t = timing(candidates, args.repeat)
    print(f"\ncost: static TEHD solve of {RIG.name} at 8000 rpm, median of {args.repeat}, "
          f"interleaved with the parabola in one process (target <= 1.3x)")
    print(f"{'profile':10s} {'s':>6s} {'x parabola':>10s}  worst |dT_pad| |dT_out| dK% dC%")
    print(f"{'parabolic':10s} {t['parabolic']:6.2f} {1.0:10.2f}")
    for name in candidates:
        w = worst[name]
        print(f"{name:10s} {t[name]:6.2f} {t[name] / t['parabolic']:10.2f}  "
              f"{w['Tpad']:.3f} {w['Tout']:.3f} {w['K']:.2f} {w['C']:.2f}")


if __name__ == "__main__":
    main()
