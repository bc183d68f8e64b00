"""The README's small workflow, and its 256-run variant: how accurate each is, and what the
runs cost (the figures the README quotes).

The test-rig geometry space (examples/test_rig_geometry_space.toml, six parameters) with the
README's settings: a Sobol design (seed 0) run on one worker, laws and a reduced model (RBF)
fitted on it: 32 runs with degree-1 laws (the README's commands), 256 runs with the default
degree-3 laws. Both are checked on the same 64 held-out LHS runs (seed 7, those of
benchmarks/validate_laws.py), errors of Kxx, Kyy, Cxx, Cyy relative to the full model's.

    python benchmarks/readme_workflow.py [--work DIR]

About 20 s on 2 cores (the stores are resumed if --work holds them: delete it to re-time).
"""

import argparse
import contextlib
import time
import warnings
from pathlib import Path

from tpjb.rom.reduced import ReducedBearing
from tpjb.rom.regression import RBFInterpolant
from tpjb.rom.report import held_out as rom_held_out
from tpjb.surrogates.laws.bearing import BearingLaws
from tpjb.surrogates.laws.report import held_out as laws_held_out
from tpjb.training.design import make_design
from tpjb.training.runner import run
from tpjb.training.space import load_space
from tpjb.training.store import Store

ROOT = Path(__file__).resolve().parents[1]
KC = ("Kxx_N_m", "Kyy_N_m", "Cxx_N_s_m", "Cyy_N_s_m")
VARIANTS = ((32, 1), (256, 3))  # (runs, laws degree): the README's block and its variant


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--work", default="readme_workflow_work", help="folder for the stores")
    args = ap.parse_args()
    space = load_space(ROOT / "examples" / "test_rig_geometry_space.toml")
    work = Path(args.work)
    test = Store(work / "test")
    run(make_design(space, 64, "lhs", seed=7), test, workers=1, progress=False)
    arrays = test.to_arrays()
    print("held-out |rel err| of Kxx, Kyy, Cxx, Cyy on 64 LHS runs of the test-rig geometry "
          "space (median / max over the runs; range over the four outputs)")
    for n, degree in VARIANTS:
        store = Store(work / f"train{n}")
        t0 = time.perf_counter()
        stats = run(make_design(space, n, "sobol", seed=0), store, workers=1, progress=False)
        runs_s = time.perf_counter() - t0
        with warnings.catch_warnings():  # a fit on few runs says so; the errors below show it
            warnings.simplefilter("ignore")
            laws = BearingLaws(degree=degree).fit(store)
            rom = ReducedBearing(RBFInterpolant(), fields=False).fit(store)
        rows = {"laws": laws_held_out(laws, arrays)["outputs"],
                "rom": {k: v["rel"] for k, v in rom_held_out(rom, arrays)["outputs"].items()}}
        print(f"{n} runs ({stats['computed']} computed in {runs_s:.1f} s on 1 worker), "
              f"degree-{degree} laws and an RBF reduced model:")
        for what, r in rows.items():
            med = [100 * r[k]["median"] for k in KC]
            worst = [100 * r[k]["max"] for k in KC]
            print(f"  {what:4s}  median {min(med):.1f}-{max(med):.1f} %, "
                  f"max {min(worst):.1f}-{max(worst):.1f} %")


if __name__ == "__main__":
    with contextlib.suppress(KeyboardInterrupt):
        main()
