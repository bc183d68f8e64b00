"""Full-model runs needed for a confirmed network optimum: adaptive refinement against uniform
designs.

The test plant examples/network_test_plant_laws.toml on the isothermal Step-1 laws (two
GEJB200M-05 bearings on laws fitted over examples/gejb200m05_space.toml, full-model case
examples/gejb200m05_step1.toml; ``tpjb.examples.laws_plant("isothermal")``):

* refinement (``tpjb.workflows.refine``, as ``tpjb network refine``) from 32 Sobol runs, 8 new
  runs per iteration, until the full model confirms the optimum (budget 256): the runs in
  the store, the verification runs, the iterations, the wall time;
* the uniform alternative: one Sobol store extended to 32, 64, 128 and 256 runs (and to the
  refinement's size, to tell where its runs are from how many there are), laws fitted on
  each, the plant optimised and verified: confirmed or not, with the worst errors; and the
  smallest size confirmed;
* each optimum's objective against the largest uniform design's: the tolerance met is not
  the same optimum.

Two local workers; stores in a new folder under /tmp unless --store names an empty one.
A few minutes.  Run: python benchmarks/bench_refine.py [--store DIR]
"""

import argparse
import os
import sys
import tempfile
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from pathlib import Path  # noqa: E402

from tpjb.examples import laws_plant  # noqa: E402
from tpjb.training.design import extend, make_design  # noqa: E402
from tpjb.training.runner import run  # noqa: E402
from tpjb.training.space import load_space  # noqa: E402
from tpjb.training.store import Store  # noqa: E402
from tpjb.workflows.refine import fit_and_verify, format_outcome, refine, target  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PLANT = ROOT / "examples" / "network_test_plant_laws.toml"
SPACE = ROOT / "examples" / "gejb200m05_space.toml"
UNIFORM = (32, 64, 128, 256)
WORKERS = 2


def out_folder(path) -> Path:
    if path is None:
        return Path(tempfile.mkdtemp(prefix="tpjb_bench_refine_"))
    p = Path(path)
    if p.exists() and any(p.iterdir()):
        sys.exit(f"bench_refine: --store {p} is not empty (the benchmark starts from nothing)")
    p.mkdir(parents=True, exist_ok=True)
    return p


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--store", metavar="DIR", help="an empty folder for the stores")
    ap.add_argument("--start", type=int, default=32)
    ap.add_argument("--budget", type=int, default=256)
    ap.add_argument("--per-iteration", type=int, default=8)
    ap.add_argument("--coefficient-tolerance", type=float, metavar="F",
                    help="a tighter K, C tolerance than the plant's (e.g. 0.01): a harder target")
    args = ap.parse_args()
    folder = out_folder(args.store)
    space = load_space(SPACE)
    plant, root = laws_plant("isothermal"), PLANT.parent
    if args.coefficient_tolerance is not None:
        plant["optimise"]["verify_coefficient_tolerance"] = args.coefficient_tolerance
    print(f"plant {PLANT.name}, isothermal laws" + (
        f" (K, C tolerance {args.coefficient_tolerance:g})"
        if args.coefficient_tolerance is not None else "")
          + f", space {SPACE.name}, {WORKERS} workers, stores in {folder}")

    t0 = time.perf_counter()
    r = refine(plant, space, Store(folder / "refine"), root=root, start=args.start,
               budget=args.budget,
               per_iteration=args.per_iteration, workers=WORKERS, progress=False,
               report=lambda line: print("  " + line, flush=True))
    t_refine = time.perf_counter() - t0
    print(f"refine: {'confirmed' if r.passed else 'NOT confirmed'} after {len(r.history)} "
          f"iterations: {r.runs} full-model runs in the store + {r.verification_runs} to verify, "
          f"{t_refine:.0f} s" + (f" ({r.stopped})" if r.stopped else ""), flush=True)

    tgt = target(plant, space, root)
    store = Store(folder / "uniform")
    design, t1 = make_design(space, UNIFORM[0], "sobol", seed=0), time.perf_counter()
    uniform, ver_runs = {}, 0
    for n in sorted(set(UNIFORM) | {r.runs}):
        if len(design) < n:
            design = extend(design, n - len(design))
        run(design, store, workers=WORKERS, progress=False)
        uniform[n], _, _ = fit_and_verify(store, tgt, folder / "uniform.laws.json")
        ver_runs += uniform[n]["verification_runs"]
        print(f"  uniform {n:4d} runs: {format_outcome(uniform[n])}", flush=True)
    print(f"uniform: {time.perf_counter() - t1:.0f} s for the sizes up to {max(uniform)} "
          f"({max(uniform)} full-model runs + {ver_runs} to verify)")
    ok = [n for n, h in uniform.items() if h["passed"]]
    print("smallest uniform Sobol design confirmed: "
          + (f"{min(ok)} runs (of the sizes {', '.join(map(str, uniform))})" if ok
             else f"none up to {max(uniform)} runs"))
    print(f"refinement: {r.runs if r.passed else 'not confirmed'} runs"
          + (f" ({r.runs / min(ok):.2f} x the uniform design's)" if r.passed and ok else ""))
    # the same tolerance met is not the same optimum: each objective against the largest
    # uniform design's (the best-fitted laws here)
    ref = uniform[max(uniform)]["objective"]
    if ref is not None:
        rows = [("refinement", r.history[-1]["objective"])] + [
            (f"uniform {n}", h["objective"]) for n, h in uniform.items()]
        print(f"objective against the uniform {max(uniform)}-run optimum ({ref:.4f} "
              f"{uniform[max(uniform)]['objective_unit']}): " + ", ".join(
                  f"{name} {100 * (v / ref - 1):+.2f} %" for name, v in rows if v is not None))


if __name__ == "__main__":
    main()
