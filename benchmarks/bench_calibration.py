"""Time of ``tpjb calibrate flow-rates`` with its defaults: the bundled Table 6.1 rows, the
bundled Step-1 case and the default parameters, fit and cross-validation (leave-one-out and
4-fold) included. Target: at most 60 s on one core.

Printed: wall and CPU time (the CPU time is what a busy machine inflates least), the row
solves, the machine's load, and the calibration's figures (parameters, LOO and k-fold errors).
Run: OMP_NUM_THREADS=1 python benchmarks/bench_calibration.py [--params P1,P2,..]
"""

import argparse
import os
import time

from tpjb import examples
from tpjb.fullmodel.validation.calibration import (
    calibrate_flow_rates, format_calibration, parse_parameters,
)
from tpjb.fullmodel.validation.flow_rates import default_data, read_rows
from tpjb.schema import read_toml


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", help="as tpjb calibrate --params (default: its default)")
    args = ap.parse_args()
    names = parse_parameters(args.params)
    case = read_toml(examples.path("gejb200m05_step1.toml"), "case")
    rows = read_rows(default_data())
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPU(s), "
          f"OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', 'unset')}")
    w0, c0 = time.perf_counter(), time.process_time()
    c = calibrate_flow_rates(case, rows, names)
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    print(format_calibration(c, default_data().name, "gejb200m05_step1.toml"))
    print(f"calibration incl. cross-validation: {wall:.1f} s wall, {cpu:.1f} s CPU, "
          f"{c['row_solves']} row solves ({1e3 * cpu / c['row_solves']:.0f} ms CPU each); "
          f"target <= 60 s on one core")


if __name__ == "__main__":
    main()
