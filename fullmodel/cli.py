"""Command line: ``tpjb solve CONFIG.toml [--json] [--plot DIR]``.

Exit codes: 0 success, 2 bad input (one line naming the field), 3 numerical failure (no
equilibrium or no convergence, with the last residual).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from .config import load_case
from .errors import ConfigError, ConvergenceError


def format_table(r) -> str:
    """Human-readable summary of a StaticResult."""
    att = "n/a" if r.attitude_angle_deg is None else f"{r.attitude_angle_deg:.2f}"
    lines = [
        f"speed {r.speed_rpm:g} rpm, load [{r.load_N[0]:.1f}, {r.load_N[1]:.1f}] N, "
        f"viscosity {r.viscosity_Pa_s:.4g} Pa s, cavitation {r.cavitation}",
        f"  eccentricity ratio      {r.eccentricity_ratio:.4f} -",
        f"  attitude angle          {att} deg (from load line, + in rotation direction)",
        f"  journal position x, y   {r.journal_position_m[0] * 1e6:.3f}, "
        f"{r.journal_position_m[1] * 1e6:.3f} um",
        f"  minimum film            {r.min_film_thickness_m * 1e6:.3f} um",
        f"  maximum pressure        {r.max_pressure_Pa / 1e6:.4f} MPa",
        f"  power loss              {r.power_loss_W:.1f} W",
        f"  flow in (leading edges) {r.flow_in_m3_s * 6e4:.4f} l/min",
        f"  flow out of the sides   {r.flow_side_m3_s * 6e4:.4f} l/min",
        f"  Newton iterations       {r.iterations} (scaled residual {r.residual:.1e}), "
        f"{r.solve_time_s * 1e3:.1f} ms",
        "  pad  pivot[deg]  tilt[mrad]  h_min[um]  p_max[MPa]  Q_in[l/min]  Q_side[l/min]",
    ]
    for i, p in enumerate(r.pads):
        lines.append(f"  {i + 1:3d}  {p.pivot_deg:10.2f}  {p.tilt_rad * 1e3:10.4f}  "
                     f"{p.min_film_m * 1e6:9.3f}  {p.max_pressure_Pa / 1e6:10.4f}  "
                     f"{p.flow_in_m3_s * 6e4:11.4f}  {(p.flow_left_m3_s + p.flow_right_m3_s) * 6e4:13.4f}")
    names = ["x", "y", "phi_x", "phi_y"]
    K, C = np.array(r.stiffness_N_m), np.array(r.damping_N_s_m)
    lines.append(f"  dynamic coefficients at whirl {r.whirl_rad_s:.2f} rad/s "
                 "(dF = -K dq - C dq/dt; N/m, N s/m)")
    for i in range(K.shape[0]):
        for j in range(K.shape[1]):
            lines.append(f"    K{names[i]}{names[j]} = {K[i, j]:12.5e}   C{names[i]}{names[j]} = {C[i, j]:12.5e}")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="tpjb", description="Tilting-pad journal bearing toolkit")
    sub = parser.add_subparsers(dest="command", required=True)
    ps = sub.add_parser("solve", help="static equilibrium, performance and K, C of a bearing case")
    ps.add_argument("config", help="case file (TOML)")
    ps.add_argument("--json", action="store_true", help="print the result as JSON (SI units)")
    ps.add_argument("--plot", metavar="DIR", help="write field plots (PNG) into DIR")
    args = parser.parse_args(argv)

    from .static import solve_static

    try:
        case = load_case(args.config)
        result = solve_static(case)
    except ConfigError as e:
        print(f"tpjb: error: {e}", file=sys.stderr)
        return 2
    except ConvergenceError as e:
        print(f"tpjb: no solution: {e}", file=sys.stderr)
        return 3
    try:
        print(result.to_json() if args.json else format_table(result), flush=True)
    except BrokenPipeError:  # output piped into head & co.: not an error
        sys.stdout = None
    if args.plot:
        from .plots import plot_fields

        for path in plot_fields(result, args.plot):
            print(f"wrote {path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
