"""The hot low-pressure window of seed Table 6.1: what each candidate mechanism predicts.

Row 8 (0.20 MPa, 63.2 C) lies about 12 % above the flow / sqrt(pressure) trend that the other
bundled rows follow within 4 %; row 10 (0.17 MPa, 64.2 C, 1 K and 0.45 rad/s from row 8) lies
on it. The statistic that tells the mechanisms apart is therefore the ratio of the two rows'
flow per sqrt(pressure), F8 / F10 = 1.116 measured: a mechanism explains the window only if it
moves that ratio by about +12 % while leaving the rest of the table as it is.

Each hypothesis is evaluated on the case (default: the bundled calibrated Step-1 case) at the
rows' own speed, pressure and temperature, and printed as its F8 / F10 and its effect on
every row (the model flow with the mechanism over the model flow without it):

H1  drained-sump front: sumps drain (oil fraction < 1, environment pressure) where the
    orifices cannot feed the films' draw; a drained sump lets its hole see the whole supply
    pressure, a factor up to 1 / sqrt(1 - p_sump / p_supply) on its quarter of the flow.
H2  thermal growth at 65 C: the journal grows by alpha R (T - T_design) against an unheated
    housing (alpha = 1.2e-5 1/K, the repository's steel default, thermal.journal_expansion_1_K),
    both clearances shrinking by as much: the upper bound of the differential growth.
H3  leakage paths' regime: the seed's turbulent (orifice) sump leakage (Table 7.1: Cd 0.0178,
    1.1e-3 m2) against a laminar one of the same flow at row 1, each added to the case.
H4  hole Cd at low Reynolds number with temperature: the Lichtarowicz et al. (1965, eq. 13)
    Cd at each row's jet Reynolds number, l/d = 2, 6, 10 (the correlation's range).
H5  air release / cavitation in the holes: Nurick (1976, J. Fluids Eng. 98, 681-687): a
    cavitating hole passes Cc A sqrt(2 (p1 - pv) / rho), Cc = 0.61, so Cd_eff = min(Cd,
    Cc sqrt(K)) with K = (p1 - pv) / (p1 - p2), p1, p2 absolute (environment 0.1 MPa, seed
    Table 7.1), pv = 0 (vapour) or 0.1 MPa (air release from oil saturated at the environment).

Also printed: the pressure row 8 would need to lie on the trend, and the pressure resolution
of the table (0.01 MPa). With --plot, the figure docs/flow_calibration/flow_per_sqrt_p.png:
flow / sqrt(pressure) against pressure, design and high temperature, measured and modelled.

Run: OMP_NUM_THREADS=1 python benchmarks/flow_mechanism.py [--case CASE.toml] [--plot]
(about a minute)
"""

import argparse
import copy
import math
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from tpjb import examples  # noqa: E402
from tpjb.fullmodel.film.supply import lichtarowicz_cd_u, lichtarowicz_terms  # noqa: E402
from tpjb.fullmodel.static import solve_static  # noqa: E402
from tpjb.fullmodel.validation.flow_rates import (  # noqa: E402
    HOT_K, FlowRow, default_data, read_rows, row_case,
)
from tpjb.fullmodel.film.lubricant import make_lubricant  # noqa: E402
from tpjb.schema import read_toml  # noqa: E402

ALPHA_STEEL = 1.2e-5  # 1/K, fullmodel.thermal.tehd journal_expansion_1_K default
P_ENV = 1.0e5  # Pa absolute, seed Table 7.1
CC = 0.61  # contraction coefficient of a sharp-edged hole (Nurick 1976)
SEED_LEAKAGE = {"leakage_law": "orifice", "leakage_Cd": 0.0178, "leakage_area_m2": 1.1e-3}


def F(q_l_min, p_MPa):
    return q_l_min / math.sqrt(p_MPa)


def solve(row, case, supply=None, bearing=None):
    d = copy.deepcopy(case)
    d["bearing"].update(bearing or {})
    if supply and supply.get("leakage_law") == "orifice":
        d["supply"].pop("leakage_conductance_m3", None)
    return solve_static(row_case(row, supply, d))


def trend_excess(rows):
    """Each row's F over the median F of the other rows of its temperature group."""
    out = {}
    for r in rows:
        same = [F(o.flow_l_min, o.pressure_MPa) for o in rows
                if o is not r and (o.temperature_K >= HOT_K) == (r.temperature_K >= HOT_K)]
        out[r.row] = F(r.flow_l_min, r.pressure_MPa) / np.median(same) - 1.0
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default=str(examples.path("gejb200m05_step1_calibrated.toml")))
    ap.add_argument("--plot", action="store_true", help="write docs/flow_calibration/"
                    "flow_per_sqrt_p.png")
    args = ap.parse_args()
    case = read_toml(args.case, "--case")
    rows = read_rows(default_data())
    by = {r.row: r for r in rows}
    r8, r10 = by["8"], by["10"]
    meas = {r.row: r.flow_l_min for r in rows}
    ex = trend_excess(rows)
    print(f"case {os.path.basename(args.case)}; {len(rows)} rows; F = flow / sqrt(dp) "
          "[l/min / sqrt(MPa)]")
    print("row  dp[MPa] T[C]   F meas  excess over its group's median (other rows)")
    for r in rows:
        print(f"{r.row:>3}  {r.pressure_MPa:5.2f}  {r.temperature_K - 273.15:5.1f}  "
              f"{F(r.flow_l_min, r.pressure_MPa):6.2f}  {100 * ex[r.row]:+6.2f} %")
    ratio = F(meas["8"], 0.20) / F(meas["10"], 0.17)
    print(f"measured F8 / F10 = {ratio:.4f}  (the window; a mechanism must give about this)")

    base = {r.row: solve(r, case) for r in rows}
    q0 = {k: v.supply_flow_m3_s * 6e4 for k, v in base.items()}

    def report(name, q):
        eff = {k: q[k] / q0[k] - 1.0 for k in q}
        f = (q["8"] / q0["8"]) * (q0["8"] / math.sqrt(0.2)) / (
            (q["10"] / q0["10"]) * (q0["10"] / math.sqrt(0.17)))
        cells = " ".join(f"{k}:{100 * e:+.1f}" for k, e in eff.items())
        print(f"  {name}: F8/F10 = {f:.4f}; effect per row [%] {cells}")

    print(f"\nbase model F8/F10 = {F(q0['8'], 0.2) / F(q0['10'], 0.17):.4f}")
    # H1: the sump states along a fine pressure sweep at row 8's temperature and speed
    print("\nH1 drained-sump front (sweep at row 8's temperature and speed):")
    print("  dp[MPa]  F model  sumps drained (oil fraction)  p_sump/p_supply [%]  "
          "all-drained bound on F")
    for p in (0.15, 0.16, 0.17, 0.18, 0.19, 0.20, 0.21, 0.22, 0.24, 0.26, 0.30, 0.50):
        row = FlowRow("s", p, r8.speed_rad_s, r8.temperature_K, 1.0)
        res = solve(row, case)
        ps = p * 1e6
        ratio_p = np.asarray(res.sump_pressure_Pa) / ps
        bound = np.sum(np.sqrt(np.full(4, ps))) / np.sum(np.sqrt(ps - np.asarray(res.sump_pressure_Pa)))
        th = np.asarray(res.sump_oil_fraction)
        print(f"  {p:5.2f}   {F(res.supply_flow_m3_s * 6e4, p):7.2f}  {int((th < 1 - 1e-9).sum())} "
              f"({', '.join(f'{t:.3f}' for t in th)})  "
              f"{', '.join(f'{100 * x:4.1f}' for x in ratio_p)}  x{bound:.4f}")
    # H2: thermal growth of the journal against an unheated housing, hot rows only
    cold_T = np.mean([r.temperature_K for r in rows if r.temperature_K < HOT_K])
    q = {}
    for r in rows:
        dc = ALPHA_STEEL * case["bearing"]["journal_radius_m"] * max(r.temperature_K - cold_T, 0.0)
        b = {"bearing_clearance_m": case["bearing"]["bearing_clearance_m"] - dc,
             "pad_clearance_m": case["bearing"]["pad_clearance_m"] - dc}
        q[r.row] = q0[r.row] if dc == 0 else solve(r, case, bearing=b).supply_flow_m3_s * 6e4
    print(f"\nH2 thermal growth (clearances - alpha R (T - {cold_T - 273.15:.1f} C), "
          f"{1e6 * ALPHA_STEEL * 0.08 * (r8.temperature_K - cold_T):.1f} um at row 8):")
    report("journal growth", q)
    # H3: sump leakage, turbulent (seed) and laminar of the same flow at row 1
    print("\nH3 leakage regime (each law added to the case):")
    turb = {r.row: solve(r, case, SEED_LEAKAGE) for r in rows}
    report("turbulent seed leakage", {k: v.supply_flow_m3_s * 6e4 for k, v in turb.items()})
    r1 = turb["1"]
    p1 = np.asarray(r1.sump_pressure_Pa)
    q_leak = np.sum(0.0178 * 1.1e-3 * np.sqrt(2 * np.maximum(p1, 0) / 880.0))
    mu1 = make_lubricant(case["lubricant"]).viscosity(by["1"].temperature_K - 273.15)
    G = q_leak * mu1 / np.maximum(p1, 1.0).sum()
    lam = {r.row: solve(r, case, {"leakage_law": "laminar", "leakage_conductance_m3": G})
           for r in rows}
    print(f"  (row 1: seed leakage {q_leak * 6e4:.2f} l/min at sump pressures "
          f"{', '.join(f'{x / 1e3:.1f}' for x in p1)} kPa; laminar G = {G:.3g} m3)")
    report("laminar leakage, same flow at row 1", {k: v.supply_flow_m3_s * 6e4 for k, v in lam.items()})
    # H4: Lichtarowicz Cd at each row's jet Reynolds number
    lub = make_lubricant(case["lubricant"])
    d_h, rho = case["supply"]["orifice_diameter_m"], case["supply"]["density_kg_m3"]
    print("\nH4 hole Cd (Lichtarowicz et al. 1965) at the rows' jet Reynolds numbers:")
    for ld in (2.0, 6.0, 10.0):
        cd = {}
        for r in rows:
            nu = lub.viscosity(r.temperature_K - 273.15) / rho
            re = d_h * math.sqrt(2 * r.pressure_MPa * 1e6 / rho) / nu
            visc, eps, _ = lichtarowicz_terms(re, ld, np.log)
            cd[r.row] = (1.0 / (1.0 / lichtarowicz_cd_u(ld) + visc / re - eps), re)
        print(f"  l/d {ld:4.1f}: Cd8/Cd10 = {cd['8'][0] / cd['10'][0]:.4f}; Re_t "
              f"{cd['10'][1]:.0f} (row 10) .. {cd['8'][1]:.0f} (row 8); Cd "
              + " ".join(f"{k}:{v[0]:.3f}" for k, v in cd.items()))
    # H5: cavitation / air release in the holes, on the model's own sump pressures
    print("\nH5 cavitation / air release in the holes (Nurick 1976):")
    cd0 = case["supply"].get("orifice_Cd", 0.6587)
    for pv, name in ((0.0, "vapour, pv = 0"), (P_ENV, "air release, pv = 0.1 MPa abs")):
        q = {}
        for r in rows:
            ps = r.pressure_MPa * 1e6
            sp = np.asarray(base[r.row].sump_pressure_Pa)
            K = (ps + P_ENV - pv) / (ps - sp)
            q[r.row] = q0[r.row] * np.mean(np.minimum(1.0, CC * np.sqrt(K) / cd0))
        report(name, q)
    # the pressure row 8 would need, against the table's resolution
    F10 = F(meas["10"], 0.17)
    print(f"\nrow 8 on row 10's F ({F10:.2f}) needs dp = {(meas['8'] / F10) ** 2:.3f} MPa "
          f"against the printed 0.20 (resolution 0.01 MPa: +-1.25 % in F)")
    if args.plot:
        plot(case, rows)


def plot(case, rows):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from tpjb.io import save_figure

    out = os.path.join(os.path.dirname(__file__), "..", "docs", "flow_calibration")
    os.makedirs(out, exist_ok=True)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    p = np.array([0.15, 0.17, 0.2, 0.23, 0.3, 0.4, 0.5, 0.7, 0.9, 1.15])
    for hot, color in ((False, "tab:blue"), (True, "tab:red")):
        sel = [r for r in rows if (r.temperature_K >= HOT_K) == hot]
        T = np.mean([r.temperature_K for r in sel])
        w = np.mean([r.speed_rad_s for r in sel])
        model = [F(solve(FlowRow("s", x, w, T, 1.0), case).supply_flow_m3_s * 6e4, x) for x in p]
        ax.plot(p, model, "-", color=color, label=f"model, {T - 273.15:.1f} C")
        ax.plot([r.pressure_MPa for r in sel], [F(r.flow_l_min, r.pressure_MPa) for r in sel],
                "o", color=color, label=f"measured, {T - 273.15:.1f} C")
        for r in sel:
            ax.annotate(r.row, (r.pressure_MPa, F(r.flow_l_min, r.pressure_MPa)),
                        textcoords="offset points", xytext=(4, 3), fontsize=8)
    ax.set_xlabel("supply pressure drop [MPa]")
    ax.set_ylabel("flow / sqrt(pressure drop) [l/min / sqrt(MPa)]")
    ax.set_title("Seed Table 6.1 (bundled rows) and the calibrated Step-1 model")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    print(f"wrote {save_figure(fig, os.path.join(out, 'flow_per_sqrt_p.png'), 'plot', dpi=110)}")


if __name__ == "__main__":
    main()
