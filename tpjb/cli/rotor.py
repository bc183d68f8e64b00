"""``tpjb rotor CONFIG.toml [--campbell] [--unbalance] [--morton] [--json] [--plot DIR]``:
tables, JSON and plots of the linear rotordynamic analyses of a rotor-bearing system
(``rotor_config``), and of its Morton-effect loop (``morton``). Speeds in rpm and frequencies
in cpm in the tables, SI in the JSON."""

from __future__ import annotations

import json
import math
import sys
import time
from pathlib import Path

import numpy as np

from tpjb.budget import time_budget
from tpjb.errors import ConfigError
from tpjb.fullmodel.rotor.config import SPEED, RotorSystem, load_rotor
from tpjb.fullmodel.rotor.morton import steady, threshold, transient
from tpjb.fullmodel.rotor.plots import plot_bode, plot_campbell, plot_runup
from tpjb.fullmodel.rotor.rotordynamics import (
    bearing_solves, campbell, check_modes, major_semi_axis, phase_lag_deg,
)
from tpjb.fullmodel.rotor.transient import runup, static_deflection
from tpjb.io import check_output_dir
from tpjb.schema import field_spec

RPM = 30 / math.pi


def register(p) -> None:
    p.add_argument("config", metavar="CONFIG.toml",
                   help="rotor system (TOML; a bundled one: test_rig_rotor.toml, see `tpjb examples`)")
    p.add_argument("--campbell", action="store_true", help="damped modes vs speed, critical speeds")
    p.add_argument("--unbalance", action="store_true", help="unbalance response, API 617 figures")
    p.add_argument("--runup", action="store_true", help="nonlinear run-up transient (full-model "
                   "bearings): orbits and FFT")
    p.add_argument("--runup-time", type=float, metavar="S", help="override analysis.runup_time_s")
    p.add_argument("--static", type=float, metavar="RPM", help="static deflection on the "
                   "full-model bearings at this speed")
    p.add_argument("--morton", action="store_true", help="Morton-effect loop gain against "
                   "speed and its onset speed (needs a [morton] section)")
    p.add_argument("--morton-steady", type=float, metavar="RPM", help="steady synchronous state "
                   "with the thermal bow at this speed, iterated on the journal model")
    p.add_argument("--morton-transient", type=float, metavar="RPM", help="the Morton loop in "
                   "time at this speed: the hot spot following the orbit with its thermal lag, "
                   "over 10 time constants")
    p.add_argument("--modes", type=int, default=8, metavar="N", help="modes tracked (default 8)")
    p.add_argument("--json", action="store_true", help="print the results as JSON (SI)")
    p.add_argument("--plot", metavar="DIR", help="write campbell.png / bode.png into DIR")
    p.set_defaults(run=run)


def run(args) -> int:
    s = load_rotor(args.config)
    check_modes(s.rotor, args.modes, "--modes")  # before any work
    for opt in ("static", "morton_steady", "morton_transient"):  # speeds as in the file
        if getattr(args, opt) is not None:
            SPEED(getattr(args, opt), f"--{opt.replace('_', '-')}")
    if args.runup_time is not None:  # the range of analysis.runup_time_s
        field_spec(RotorSystem, "runup_time_s")(args.runup_time, "--runup-time")
    if args.plot:
        check_output_dir(args.plot, "--plot")
    morton = args.morton or args.morton_steady is not None or args.morton_transient is not None
    if morton and s.morton is None:
        raise ConfigError("--morton: the rotor config needs a [morton] section (as the bundled "
                          "test_rig_rotor.toml has: `tpjb examples --copy DIR`)")
    do_c = args.campbell or not (args.unbalance or args.runup or args.static or morton)
    crit = None
    out, text = {"rotor_mass_kg": s.rotor.mass_kg, "bearing_loads_N": s.reactions_N.tolist()}, []
    text.append(f"rotor {s.rotor.mass_kg:.1f} kg, {s.rotor.n_nodes} nodes; bearing loads "
                f"{', '.join(f'{w:.0f}' for w in s.reactions_N)} N")
    if args.static is not None:
        q, bearings = static_deflection(s, args.static)
        out["static"] = {"speed_rpm": args.static, "q": q.tolist(),
                         "journal_position_m": [b.static_coords[:2].tolist() for b in bearings]}
        text.append(f"static deflection at {args.static:.0f} rpm (shaft weight on the bearings):")
        for b in bearings:
            x, y = b.static_coords[:2]
            text.append(f"  bearing at z = {s.rotor.node_z[b.node]:.3f} m: journal x, y = "
                        f"{x * 1e6:.2f}, {y * 1e6:.2f} um")
        k = int(np.argmin(q[1::4]))
        text.append(f"  largest sag {-q[4 * k + 1] * 1e6:.2f} um at z = {s.rotor.node_z[k]:.3f} m")
    t_sweeps = time.perf_counter()  # [analysis] max_time_s bounds Campbell and unbalance together

    def sweeps():
        return time_budget(s.max_time_s, "[analysis] max_time_s", t_sweeps)

    if do_c:
        with sweeps():
            cb = campbell(s.rotor, s.bearings, s.speeds_rad_s, args.modes)
        crit = cb.critical_speeds()
        out["campbell"] = {"speeds_rad_s": cb.speeds_rad_s.tolist(),
                           "frequency_rad_s": _none_for_nan(cb.frequency_rad_s),
                           "log_decrement": _none_for_nan(cb.log_decrement),
                           "forward": cb.forward.tolist(), "critical_speeds_rad_s": crit}
        text.append("critical speeds (forward modes crossing 1x) [rpm]: "
                    + (", ".join(f"{c * RPM:.0f}" for c in crit) or "none in range"))
        # a mode overdamped at a speed (NaN) has no log decrement there
        worst = np.where(np.isnan(cb.log_decrement), np.inf, cb.log_decrement).min(axis=1)
        text.append(f"smallest log decrement {worst.min():.3f} at {cb.speeds_rad_s[np.argmin(worst)] * RPM:.0f} rpm"
                    + ("  UNSTABLE" if worst.min() < 0 else ""))
    if args.unbalance:
        with sweeps():
            if crit is None:  # the grid's speeds are solved anyway: no extra bearing solves
                crit = campbell(s.rotor, s.bearings, s.speeds_rad_s, args.modes).critical_speeds()
            sw = s.unbalance(crit)
        solves = bearing_solves(s.bearings)
        out["unbalance"] = {"speeds_rad_s": sw.speeds_rad_s.tolist(), "nodes": [],
                            "n_given_speeds": sw.n_given, "n_added_speeds": sw.n_added,
                            "bearing_solves": solves, "af_tolerance": s.af_tolerance,
                            "limited": sw.limited}
        if s.operating_rad_s is not None:
            out["unbalance"]["operating_rad_s"] = list(s.operating_rad_s)
        text.append(f"unbalance response: {sw.n_given} speeds + {sw.n_added} added across the "
                    f"peaks (until the amplification factor changes < {100 * s.af_tolerance:g} "
                    f"%); {solves} bearing solves in all")
        for n in s.response_nodes:
            r = sw.response
            a = major_semi_axis(r[:, 4 * n], r[:, 4 * n + 1])
            peaks = sw.peaks[n]
            out["unbalance"]["nodes"].append({"node": n, "z_m": float(s.rotor.node_z[n]),
                                              "major_semi_axis_m": a.tolist(),
                                              "phase_lag_x_deg":
                                                  phase_lag_deg(s.rotor, r, n).tolist(),
                                              "peaks": peaks})
            text.append(f"node {n} (z = {s.rotor.node_z[n]:.3f} m): max {a.max() * 1e6:.2f} um at "
                        f"{sw.speeds_rad_s[np.argmax(a)] * RPM:.0f} rpm"
                        + ("" if peaks else "; no peak resolved"))
            text += [_peak_text(p) for p in peaks]
        if s.operating_rad_s is None:
            text.append("  (separation margins (actual): give analysis.operating_rpm)")
    if args.morton:
        th = threshold(s.rotor, s.bearings, s.morton)
        out["morton"] = th.to_dict()
        text += _morton_table(s, th)
    if args.morton_steady is not None:
        st = steady(s.rotor, s.bearings, s.morton, args.morton_steady / RPM)
        out["morton_steady"] = st.to_dict()
        text += _steady_text(st, args.morton_steady)
    if args.morton_transient is not None:
        tr = transient(s.rotor, s.bearings, s.morton, args.morton_transient / RPM)
        out["morton_transient"] = tr.to_dict()
        text += _transient_text(tr, args.morton_transient)
    if args.runup:
        tr = runup(s, args.runup_time)
        out["runup"] = {"status": tr.status, "t_s": tr.t_s.tolist(), "speed_rad_s": tr.speed_rad_s.tolist(),
                        "nodes": {int(n): {"x_m": tr.q[:, 4 * n].tolist(), "y_m": tr.q[:, 4 * n + 1].tolist()}
                                  for n in s.response_nodes},
                        "wall_s": tr.wall_s, "n_rhs": tr.n_rhs}
        text.append(f"run-up {s.runup_rpm[0]:.0f} -> {s.runup_rpm[1]:.0f} rpm in {tr.t_s[-1]:.3g} s: "
                    f"{tr.status}; {tr.t_s.size} steps, {tr.n_rhs} right-hand sides, {tr.wall_s:.1f} s")
        for n in s.response_nodes:
            r = np.hypot(tr.q[:, 4 * n] - tr.q[0, 4 * n], tr.q[:, 4 * n + 1] - tr.q[0, 4 * n + 1])
            k = int(np.argmax(r))
            text.append(f"  node {n}: peak dynamic displacement {r[k] * 1e6:.2f} um at "
                        f"{tr.speed_rad_s[k] * RPM:.0f} rpm")
    print(json.dumps(out) if args.json else "\n".join(text), flush=True)
    if args.plot:
        d = Path(args.plot)
        written = []
        if do_c:
            written.append(plot_campbell(cb, d / "campbell.png", critical_rad_s=crit))
        if args.unbalance:
            written.append(plot_bode(sw.speeds_rad_s, out["unbalance"]["nodes"], d / "bode.png",
                                     critical_rad_s=crit))
        if args.runup:
            written.append(plot_runup(tr, s, d / "runup.png"))
        for path in written:
            print(f"wrote {path}", file=sys.stderr)
    # a run-up that ended early (film failure, budget) printed and plotted what it reached
    if args.runup and tr.status != "ok":
        print(f"tpjb: no solution: run-up: {tr.status}", file=sys.stderr)
        return 3
    return 0


def _none_for_nan(a) -> list:
    """Rows of ``a`` for JSON, a NaN (a mode not present at that speed) as null."""
    return [[None if np.isnan(v) else float(v) for v in row] for row in np.asarray(a)]


def _peak_text(p) -> str:
    """One unbalance peak with the API 617 figures named in full."""
    n1, n2 = p["half_power_rad_s"]
    line = (f"  peak {p['critical_rad_s'] * RPM:.0f} rpm, {p['peak_m'] * 1e6:.2f} um (half-power "
            f"points {n1 * RPM:.0f}, {n2 * RPM:.0f} rpm): amplification factor "
            f"{p['amplification_factor']:.2f}")
    if "separation_margin_pct" in p:
        return line + (f"; separation margin (actual) {p['separation_margin_pct']:.1f} %, required "
                       f"separation margin {p['required_separation_margin_pct']:.1f} %: "
                       + ("met" if p["separation_margin_met"] else "NOT MET"))
    return line + (f"; required separation margin {p['required_separation_margin_pct']:.1f} % "
                   "(of an operating speed above it)")


def _morton_table(s, th) -> list[str]:
    mb = s.morton
    z = s.rotor.node_z[s.bearings[mb.index].node]
    out = [f"Morton loop, bearing at z = {z:.3f} m ({mb.case['model']['physics']}):",
           "  speed [rpm]  hot spot [K/um]  lag [deg]  |G|       phase G [deg]"]
    for lk in th.links:
        A, G = lk.forward_hot_spot_K_m, lk.gain
        out.append(f"  {lk.speed_rad_s * RPM:11.0f}  {abs(A) * 1e-6:15.4f}  "
                   f"{-math.degrees(np.angle(A)):9.1f}  {abs(G):.3e}  "
                   f"{math.degrees(np.angle(G)):13.1f}")
    top = th.links[-1].speed_rad_s * RPM
    out += [f"  peak |G| between the speeds: {g:.3f} at {w * RPM:.0f} rpm" for w, g in th.peaks]
    out.append("  onset (|G| >= 1): " + (f"{th.onset_rad_s * RPM:.0f} rpm" if th.onset_rad_s
                                          else f"none below the maximum speed ({top:.0f} rpm)"))
    out.append("  onset with a first-order thermal lag (Re G >= 1): "
               + (f"{th.onset_lag_rad_s * RPM:.0f} rpm" if th.onset_lag_rad_s else "none"))
    return out


def _steady_text(st, rpm) -> list[str]:
    def semi(q):
        return major_semi_axis(q[:1], q[1:])[0] * 1e6

    fwd = (st.orbit_m[0] + 1j * st.orbit_m[1]) / 2  # the orbit's forward circular part
    return [f"Morton steady state at {rpm:.0f} rpm: {st.iterations} iterations, last relative "
            f"change {st.residual:.2e}, |G| = {abs(st.links.gain):.3e}",
            f"  journal orbit major semi-axis {semi(st.mechanical_orbit_m):.4f} um (unbalance "
            f"alone) -> {semi(st.orbit_m):.4f} um with the thermal bow",
            f"  hot spot dT {abs(st.hot_spot):.4f} K, "
            f"{math.degrees(np.angle(st.hot_spot / fwd)):.1f} deg from the forward high spot"]


def _transient_text(tr, rpm) -> list[str]:
    G = tr.links.gain
    fate = "grows" if tr.growth_rate_1_s > 0 else "settles"
    out = [f"Morton loop in time at {rpm:.0f} rpm: hot-spot time constant "
           f"{tr.time_constant_s:.1f} s, G = {abs(G):.3f} at {math.degrees(np.angle(G)):.1f} deg: "
           f"the vibration vector {fate} at {tr.growth_rate_1_s:+.3e} 1/s, turning once per "
           f"{tr.spiral_period_s:.4g} s",
           "  time [s]   hot spot dT [K]  angle [deg]  journal orbit major semi-axis [um]"]
    semi = major_semi_axis(tr.orbit_m[:, 0], tr.orbit_m[:, 1]) * 1e6
    for k in range(0, tr.t_s.size, max(1, (tr.t_s.size - 1) // 10)):
        out.append(f"  {tr.t_s[k]:9.1f}  {abs(tr.hot_spot[k]):15.4f}  "
                   f"{math.degrees(np.angle(tr.hot_spot[k])) if tr.hot_spot[k] else 0.0:11.1f}  "
                   f"{semi[k]:.4f}")
    return out
