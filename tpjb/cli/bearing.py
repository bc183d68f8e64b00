"""The full model's commands (``tpjb solve``, ``tpjb transient``, ``tpjb validate``,
``tpjb calibrate``).

Each ``register_*`` fills the command's parser; ``tpjb.cli`` creates it and imports this
module only when one of these commands runs.
"""

from __future__ import annotations

import sys

import numpy as np

from tpjb.errors import ConfigError
from tpjb.fullmodel.config import TRANSIENT, load_case
from tpjb.io import check_output_dir, check_output_file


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
    ]
    if r.sump_pressure_Pa is not None:
        lines += [
            f"  supply pressure         {r.supply_pressure_Pa / 1e6:.4f} MPa (gauge)",
            f"  supply flow (orifices)  {r.supply_flow_m3_s * 6e4:.4f} l/min",
            f"  sump leakage            {r.leakage_flow_m3_s * 6e4:.4f} l/min",
            "  sump  p[kPa]   oil fraction  Q_orifice[l/min]  Q_leak[l/min]  (sump i feeds pad i)",
        ]
        lines += [f"  {j + 1:4d}  {p / 1e3:7.2f}  {th:12.4f}  {qo * 6e4:16.4f}  {ql * 6e4:13.4f}"
                  for j, (p, th, qo, ql) in enumerate(zip(
                      r.sump_pressure_Pa, r.sump_oil_fraction, r.sump_orifice_flow_m3_s,
                      r.sump_leakage_flow_m3_s))]
    if r.outer_iterations is not None:
        lines.append(f"  physics {r.physics}: {r.outer_iterations} outer iterations")
        if r.max_pad_temperature_C is not None:
            at = r.max_pad_temperature_at
            hb = r.heat_balance_W
            lines += [
                f"  supply temperature      {r.supply_temperature_C:.2f} C",
                f"  max pad temperature     {r.max_pad_temperature_C:.2f} C (pad {at['pad']}, "
                f"theta {at['theta_deg']:.1f} deg, z {at['z_m'] * 1e3:.1f} mm)",
                f"  max film temperature    {r.max_film_temperature_C:.2f} C",
                f"  journal temperature     {r.journal_temperature_C:.2f} C",
                f"  heat balance            dissipation {hb['dissipation']:.1f} W = oil "
                f"{hb['convected_by_oil']:.1f} + pads {hb['into_pads']:.1f} + journal "
                f"{hb['into_journal']:.1f} W",
                "  pad  inlet[C]  outlet[C]",
            ]
            lines += [f"  {i + 1:3d}  {a:8.2f}  {b:9.2f}"
                      for i, (a, b) in enumerate(zip(r.inlet_temperature_C, r.outlet_temperature_C))]
        lines += [f"  effective clearance     {r.effective_clearance_m * 1e6:.3f} um (pads "
                  f"{r.effective_pad_clearance_m * 1e6:.3f} um, preload {r.effective_preload:.4f})",
                  f"  journal thermal growth  {r.journal_growth_m * 1e6:.3f} um"]
    lines.append("  pad  pivot[deg]  tilt[mrad]  h_min[um]  p_max[MPa]  Q_in[l/min]  Q_side[l/min]")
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
    lines += [f"  WARNING: {w}" for w in r.warnings]
    return "\n".join(lines)


def _emit(text: str) -> None:
    try:
        print(text, flush=True)
    except BrokenPipeError:  # output piped into head & co.: not an error
        sys.stdout = None


def _solve(args) -> int:
    from tpjb.fullmodel.static import solve_static

    case = load_case(args.config)

    def progress(it, dT, dm):
        if sys.stderr.isatty():
            print(f"\r  outer iteration {it}: change {dT:.3g} K, {dm * 1e6:.3g} um   ", end="",
                  file=sys.stderr, flush=True)

    if args.morton is not None and not args.morton > 0:
        raise ConfigError(f"--morton: the orbit amplitude must be > 0 m, got {args.morton:g}")
    if args.morton is not None and case.physics.physics == "isothermal":
        raise ConfigError("--morton: needs model.physics = 'thd' or 'tehd'")
    if args.plot:
        check_output_dir(args.plot, "--plot")
    result = solve_static(case, progress)
    if sys.stderr.isatty() and result.outer_iterations is not None:
        print(file=sys.stderr)
    morton = None
    if args.morton is not None:
        from tpjb.fullmodel.rotor.hot_spot import morton_effect

        morton = morton_effect(case, result, (args.morton, args.morton))
    if args.json:
        import json

        d = result.to_dict()
        if morton is not None:
            d["morton"] = morton.to_dict() | {"orbit_amplitude_m": args.morton}
        _emit(json.dumps(d, indent=2))
    else:
        text = format_table(result)
        if morton is not None:
            m = morton
            text += (f"\n  Morton effect, circular synchronous orbit of {args.morton * 1e6:.2f} um:"
                     f"\n    journal hot spot dT      {m.hot_spot_dT_K:.4f} K, "
                     f"{m.hot_spot_angle_deg:.1f} deg from the high spot (+ with rotation)"
                     f"\n    thermal bow moment       {m.bow_moment_Nm:.3f} N m "
                     f"(curvature {m.bow_curvature_1_m:.3e} 1/m)")
        _emit(text)
    if args.plot:
        from tpjb.fullmodel.plots import plot_fields

        for path in plot_fields(result, args.plot):
            print(f"wrote {path}", file=sys.stderr)
    return 0


def _transient(args) -> int:
    import json

    from tpjb.fullmodel.transient import plot_transient, simulate_case, write_csv

    if args.t_end is not None:  # the range of transient.t_end_s
        TRANSIENT.check("t_end_s", args.t_end, "--t-end")
    case = load_case(args.config)
    if args.csv:
        check_output_file(args.csv, "--csv")
    if args.plot:
        check_output_dir(args.plot, "--plot")
    t_end = args.t_end or (case.transient.t_end_s if case.transient else 1.0)
    last = [0.0]

    def progress(t):
        if sys.stderr.isatty() and t - last[0] >= 0.02 * t_end:
            last[0] = t
            print(f"\r  t = {t:.4g} / {t_end:g} s", end="", file=sys.stderr, flush=True)

    r = simulate_case(case, args.t_end, progress)
    if sys.stderr.isatty():
        print(file=sys.stderr)
    if args.csv:
        print(f"wrote {write_csv(r, args.csv)}", file=sys.stderr)
    if args.json:
        _emit(json.dumps({"status": r.status, "n_steps": int(r.t_s.size), "n_rhs": r.n_rhs,
                          "n_jacobians": r.n_jac, "wall_s": r.wall_s,
                          "series": {k: v.tolist() for k, v in r.table().items()}}))
    else:
        cols = r.table()
        final = {k: float(v[-1]) for k, v in cols.items()}
        from tpjb.fullmodel.film.motion import Transient

        # a thermal transient's evaluations are film solves and its operators one per step size
        what = ("right-hand sides", "Jacobians") if isinstance(r, Transient) else (
            "film solves", "step operators")
        lines = [f"transient to t = {r.t_s[-1]:g} s: {r.status}; {r.t_s.size} steps, {r.n_rhs} "
                 f"{what[0]}, {r.n_jac} {what[1]}, {r.wall_s:.2f} s",
                 "  final state (SI):"]
        lines += [f"    {k:24s} {v: .6e}" for k, v in final.items() if k != "t_s"]
        _emit("\n".join(lines))
    if args.plot:
        for path in plot_transient(r, args.plot):
            print(f"wrote {path}", file=sys.stderr)
    if r.status != "ok":  # the series up to there is printed and written; exit 3 says why
        print(f"tpjb: no solution: transient: {r.status}", file=sys.stderr)
        return 3
    return 0


def _validate(args) -> int:
    import json

    if args.what == "all":
        from tpjb.cli.validate import run_all

        return run_all(args)
    if args.out is not None or args.quick:
        raise ConfigError("--out and --quick: for 'tpjb validate all' only")

    from tpjb.fullmodel.validation.flow_rates import (
        default_data, flow_case, format_report, plot_flow_rates, read_rows, validate_flow_rates,
    )

    rows = read_rows(args.data or default_data())
    case = flow_case(args.case)
    if (args.calibrate is None) != (args.rows is None):
        raise ConfigError("--calibrate and --rows: give both or neither")
    calibration = None if args.calibrate is None else (
        args.calibrate, [k.strip() for k in args.rows.split(",") if k.strip()])
    if args.plot:
        check_output_dir(args.plot, "--plot")
    v = validate_flow_rates(rows, calibration, case, args.case)
    if case is not None and "calibration" in case:
        from tpjb.fullmodel.validation.calibration import attach_intervals

        attach_intervals(v, case, rows)
    if args.json:
        keep = ("row", "measured_l_min", "model_l_min", "ideal_orifice_l_min", "ge_formula_l_min",
                "lower_l_min", "upper_l_min", "half_width_rel", "measured_inside")
        out = {"rows": [{k: o[k] for k in keep if k in o} for o in v["rows"]]}
        out.update({k: x for k, x in v.items() if k != "rows"})
        _emit(json.dumps(out, indent=2))
    else:
        _emit(format_report(v))
    if args.plot:
        print(f"wrote {plot_flow_rates(v, args.plot, case=case)}", file=sys.stderr)
    return 0


def _calibrate(args) -> int:
    import json
    from pathlib import Path

    from tpjb import examples

    from tpjb.fullmodel.validation.calibration import (
        calibrate_flow_rates, case_toml, format_calibration, parse_parameters,
    )
    from tpjb.io import write_text
    from tpjb.fullmodel.validation.flow_rates import default_data, flow_case, read_rows

    names = parse_parameters(args.params)
    out = check_output_file(args.out, "--out")
    data = Path(args.data) if args.data else default_data()
    rows = read_rows(data)
    case_path = Path(args.case) if args.case else examples.path("gejb200m05_step1.toml")
    case = flow_case(case_path)
    c = calibrate_flow_rates(case, rows, names, loss=args.loss)
    fitted = ", ".join(f"{q['name']} = {q['value']:.6g}" + (
        " (fixed)" if q["fixed"] else f" +- {q['standard_error']:.3g}")
        for q in c["parameters"])
    header = [f"Calibrated by tpjb calibrate flow-rates from {case_path.name} on {len(rows)} rows "
              f"of {data.name}:", fitted,
              f"leave-one-out |rel err| mean {100 * c['loo_mean_abs_rel_error']:.2f} %, max "
              f"{100 * c['loo_max_abs_rel_error']:.2f} %; fit mean "
              f"{100 * c['fit_mean_abs_rel_error']:.2f} %, max {100 * c['fit_max_abs_rel_error']:.2f} %",
              *[f"fixed: {q['name']} {q['fixed']}" for q in c["parameters"] if q["fixed"]],
              f"95 % intervals ([calibration]): leave-one-out {c['loo_intervals']['n_inside']} of "
              f"{c['loo_intervals']['n']} rows inside, mean half-width "
              f"{100 * c['loo_intervals']['mean_half_width']:.2f} %"]
    write_text(out, case_toml(c["case"], header), "--out")
    if args.json:
        _emit(json.dumps({k: v for k, v in c.items() if k != "case"} | {"out": str(out)},
                         indent=2))
    else:
        _emit(format_calibration(c, data.name, case_path.name))
    print(f"wrote {out}", file=sys.stderr)
    return 0


def register_solve(ps) -> None:
    ps.add_argument("config", metavar="CONFIG.toml", help="case file (TOML)")
    ps.add_argument("--json", action="store_true", help="print the result as JSON (SI units)")
    ps.add_argument("--plot", metavar="DIR", help="write field plots (PNG) into DIR")
    ps.add_argument("--morton", type=float, metavar="AMPLITUDE_M",
                    help="journal hot spot and thermal bow on a synchronous circular orbit of "
                         "this amplitude [m] (model.physics thd or tehd)")
    ps.set_defaults(run=_solve)


def register_transient(pt) -> None:
    pt.add_argument("config", metavar="CONFIG.toml",
                    help="case file (TOML) with [transient] (and [rotor_fraction])")
    pt.add_argument("--t-end", type=float, metavar="S", help="override transient.t_end_s [s]")
    pt.add_argument("--csv", metavar="FILE", help="write the time series (SI) as CSV")
    pt.add_argument("--json", action="store_true", help="print the time series as JSON")
    pt.add_argument("--plot", metavar="DIR", help="write time-series plots (PNG) into DIR")
    pt.set_defaults(run=_transient)


def register_validate(pv) -> None:
    pv.add_argument("what", choices=["flow-rates", "all"], help="flow-rates: seed Step 1, "
                    "Table 6.1; all: every published comparison as one report")
    pv.add_argument("--out", metavar="DIR", help="(all) write the report (Markdown and JSON) "
                    "and the plots into DIR")
    pv.add_argument("--quick", action="store_true", help="(all) a subset of the rows, within "
                    "about 2 minutes")
    pv.add_argument("--data", metavar="FILE", help="CSV with the columns of Table 6.1 "
                    "(row, pressure_MPa, speed_rad_s, temperature_K, flow_l_min)")
    pv.add_argument("--json", action="store_true", help="print the comparison as JSON")
    pv.add_argument("--plot", metavar="DIR", help="write flow_rates.png into DIR")
    pv.add_argument("--calibrate", metavar="PARAM", help="fit one global parameter first "
                    "(orifice_Cd or leakage_Cd; reported as calibrated, off by default)")
    pv.add_argument("--rows", metavar="R1,R2,..", help="rows to calibrate on (with --calibrate)")
    pv.add_argument("--case", metavar="CASE.toml", help="case file to evaluate instead of the "
                    "bundled Step-1 case (with [supply]; each row sets speed, supply pressure "
                    "and temperature)")
    pv.set_defaults(run=_validate)


def register_calibrate(pc) -> None:
    from tpjb.fullmodel.validation.calibration import (
        DEFAULT_PARAMETERS, LOSSES, MAX_PARAMETERS, PARAMETERS,
    )

    pc.add_argument("what", choices=["flow-rates"], help="flow-rates: supply flow against "
                    "measured rows")
    pc.add_argument("--data", metavar="FILE", help="CSV with the columns row, pressure_MPa, "
                    "speed_rad_s, temperature_K, flow_l_min (default: the bundled Table 6.1 rows)")
    pc.add_argument("--case", metavar="CASE.toml", help="case to calibrate (default: the bundled "
                    "examples/gejb200m05_step1.toml)")
    pc.add_argument("--params", metavar="P1,P2,..", help=f"up to {MAX_PARAMETERS} [supply] "
                    f"parameters of {', '.join(PARAMETERS)} (default: "
                    f"{','.join(DEFAULT_PARAMETERS)})")
    pc.add_argument("--out", metavar="CALIBRATED.toml", required=True,
                    help="write the calibrated case here")
    pc.add_argument("--loss", choices=LOSSES, default="linear",
                    help="fit loss on the relative residuals: least squares (default), huber "
                         "or cauchy (robust to a row the model cannot reach)")
    pc.add_argument("--json", action="store_true", help="print the calibration as JSON")
    pc.set_defaults(run=_calibrate)
