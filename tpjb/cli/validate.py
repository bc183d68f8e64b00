"""``tpjb validate all``: every published comparison in one report (argparse and printing
only; the comparisons are in ``tpjb.workflows.validation``)."""

from __future__ import annotations

import sys
import time


def run_all(args) -> int:
    from tpjb.io import check_output_dir
    from tpjb.workflows.validation import summary_table, run_all as run, write_report

    out = None if args.out is None else check_output_dir(args.out, "--out")
    t0 = time.perf_counter()

    def progress(c):
        state = (f"skipped: {c.skipped}" if c.skipped else
                 f"{c.n_passed} of {c.n_targets} checks within target" if c.n_targets else
                 f"{len(c.checks)} checks, information only (no target)")
        print(f"[{time.perf_counter() - t0:6.1f} s] {c.title}: {state} ({c.seconds:.1f} s)",
              file=sys.stderr, flush=True)

    report = run(quick=args.quick, progress=progress)
    print(summary_table(report))
    print(f"\n{'quick' if args.quick else 'full'} report in {report['seconds']:.1f} s")
    if out is not None:
        for p in write_report(report, out):
            print(f"wrote {p}", file=sys.stderr)
    return 0
