"""Heuristic laws on the bundled spaces: fit, held-out errors, measured flows.

For each space: a Sobol training design and an LHS test design (fixed seeds) are run into
stores under --work (resumed if present), the laws are fitted on the training store and
checked against the test store; for the Step-1 bearing also against the measured Table 6.1
flows next to the full model and the two lumped formulas. Writes, per space, into --out:
laws.json, show.txt (the formulas), report.txt, report.json, laws_parity.png and, for
Step 1, laws_flow_measured.png; and bench.txt from benchmarks/bench_laws.py.

    python benchmarks/validate_laws.py [--spaces step1,step1_tehd,rig_tehd,rig_geometry] [--work DIR]
                                       [--out docs/laws]

step1:    examples/gejb200m05_space.toml, 256 + 64 runs (about 10 s on 2 cores)
step1_tehd: examples/gejb200m05_tehd_space.toml (the Step-1 bearing in TEHD), 256 + 64 runs;
          its laws.json is the bundled examples/gejb200m05_tehd_laws.json, and with --rom its
          rom.npz (an RBF reduced model with its fields, rom_report.txt) the bundled
          examples/gejb200m05_tehd_rom.npz
rig_tehd: examples/test_rig_space.toml (TEHD test rig on its sumps), 320 + 100 runs (about
          4 min on 2 cores)
rig_geometry: examples/test_rig_geometry_space.toml (isothermal test rig over speed, load,
          clearance, preload, L/D and pivot offset), 256 + 64 runs (about 15 s on 2 cores)
"""

import argparse
import contextlib
import json
import os
import subprocess
import sys
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from tpjb.fullmodel.validation.flow_rates import default_data, read_rows  # noqa: E402
from tpjb.surrogates.laws.bearing import BearingLaws  # noqa: E402
from tpjb.surrogates.laws.report import format_report, held_out, measured, plot  # noqa: E402
from tpjb.rom.reduced import ReducedBearing  # noqa: E402
from tpjb.rom.regression import RBFInterpolant  # noqa: E402
from tpjb.rom.report import format_report as format_rom  # noqa: E402
from tpjb.rom.report import held_out as rom_held_out  # noqa: E402
from tpjb.schema import read_toml  # noqa: E402
from tpjb.training.design import make_design  # noqa: E402
from tpjb.training.runner import run  # noqa: E402
from tpjb.training.space import load_space  # noqa: E402
from tpjb.training.store import Store  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
# space file, training runs, held-out runs, and for the Step-1 bearing the case whose full
# model stands beside the laws at the measured rows (None: the bundled Step-1 case; False:
# not a Step-1 space, no measured rows)
SPACES = {"step1": ("gejb200m05_space.toml", 256, 64, None),
          "step1_tehd": ("gejb200m05_tehd_space.toml", 256, 64, "gejb200m05_step1_tehd.toml"),
          "rig_tehd": ("test_rig_space.toml", 320, 100, False),
          "rig_geometry": ("test_rig_geometry_space.toml", 256, 64, False)}


def _temperatures_in_kelvin(laws, arrays, space) -> str:
    """The pad and drain temperatures' held-out errors in K over the runs whose sumps all hold
    pressure (the laws' claimed region): the drain temperature is the plant's, the supply
    temperature plus the oil's heat over rho cp Q of the laws."""
    if "max_pad_temperature_C" not in laws.laws_:
        return ""
    import numpy as np

    from tpjb.fullmodel.config import make_case

    X = {k: arrays["inputs"][:, i] for i, k in enumerate(arrays["names"])}
    o = arrays["outputs"]
    fed = np.all(np.asarray(o["sump_pressure_Pa"]) > 0, axis=1)
    P = laws.predict(X, ["max_pad_temperature_C", "oil_heat_W", "supply_flow_m3_s"])
    lub = make_case(space.case_dict({})).lubricant
    Ts = X["supply_temperature_C"]
    drain = Ts + P["oil_heat_W"] / (lub.density(Ts) * lub.specific_heat(Ts) * P["supply_flow_m3_s"])
    lines = [f"\ntemperatures in K over the {int(fed.sum())} runs with every sump pressurised:"]
    for name, law, full in (("max pad temperature", P["max_pad_temperature_C"],
                             o["max_pad_temperature_C"]),
                            ("drain temperature", drain, o["drain_temperature_C"])):
        e = np.abs(law - full)[fed]
        lines.append(f"  {name:20s} p95 {np.percentile(e, 95):.4f} K, max {e.max():.4f} K")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--spaces", default="step1,step1_tehd,rig_tehd,rig_geometry")
    ap.add_argument("--work", default="laws_work", help="folder for the stores (resumed)")
    ap.add_argument("--out", default=str(ROOT / "docs" / "laws"))
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--rom", action="store_true", help="also fit an RBF reduced model (with "
                    "its fields) on each training store: rom.npz, rom_report.txt")
    args = ap.parse_args()
    for key in args.spaces.split(","):
        if key not in SPACES:
            sys.exit(f"--spaces: must name {', '.join(SPACES)}, got {key!r}")
        fname, n_train, n_test, measured_case = SPACES[key]
        space = load_space(ROOT / "examples" / fname)
        work, out = Path(args.work) / key, Path(args.out) / key
        out.mkdir(parents=True, exist_ok=True)
        stores = []
        for name, n, method, seed in (("train", n_train, "sobol", 0), ("test", n_test, "lhs", 7)):
            st = Store(work / name)
            print(f"[{key}] {name}: {n} {method} runs -> {st.path}", file=sys.stderr)
            run(make_design(space, n, method, seed=seed), st, workers=args.workers)
            stores.append(st)
        laws = BearingLaws(degree=3).fit(stores[0])
        laws.save(out / "laws.json")
        (out / "show.txt").write_text(laws.describe() + "\n")
        arrays = stores[1].to_arrays()
        h = held_out(laws, arrays)
        m = None if measured_case is False else measured(
            laws, read_rows(default_data()), case=measured_case and read_toml(
                ROOT / "examples" / measured_case, "case"), case_name=measured_case)
        text = format_report(h, m) + _temperatures_in_kelvin(laws, arrays, space)
        print(f"== {key}: {fname}, {n_train} training / {n_test} held-out runs")
        print(text)
        (out / "report.txt").write_text(text + "\n")
        (out / "report.json").write_text(json.dumps(
            {"held_out": {k: v for k, v in h.items() if k != "predictions"}, "measured": m},
            indent=1))
        plot(laws, h, m, arrays, out)
        if args.rom:
            rom = ReducedBearing(RBFInterpolant()).fit(stores[0])
            rom.save(out / "rom.npz")
            rom_text = format_rom(rom_held_out(rom, arrays))
            (out / "rom_report.txt").write_text(rom_text + "\n")
            print(rom_text)
        laws_file = (out / "laws.json").resolve()  # named from the repository: no machine path
        shown = laws_file.relative_to(ROOT) if laws_file.is_relative_to(ROOT) else laws_file
        bench = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "bench_laws.py"),
                                str(shown)], capture_output=True, text=True, cwd=ROOT,
                               env={**os.environ, "PYTHONPATH": str(ROOT)})
        (out / "bench.txt").write_text(bench.stdout)
        print(bench.stdout, bench.stderr, end="")


if __name__ == "__main__":
    with contextlib.suppress(KeyboardInterrupt):
        main()
