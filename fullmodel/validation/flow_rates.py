"""Seed Step-1 validation: bearing supply flow against the measured Table 6.1 (seed section 7.1).

The GEJB200M-05 four-pad bearing (seed Table 7.1) on its four supply sumps is solved at each
measured operating point (supply pressure drop, speed, supply temperature); the model flow is
the sum of the orifice flows into the sumps (seed eq 6.1). Side by side: the ideal orifice
(eq 1.9) and the GE formula (eqs 1.11-1.13) with the Table 7.2 parameters. Flows in l/min in
the printout, m3/s inside.

Parameters are the seed's as printed; what the seed does not print is an explicit assumption,
listed in ``ASSUMPTIONS`` and printed with every run. Nothing is calibrated on the data,
unless asked: ``calibrate`` fits one named global parameter (a supply-orifice or leakage flow
coefficient) on named rows, and the report then gives the errors of the other rows apart
(``tpjb calibrate``, in ``calibration``, fits up to three with cross-validation). Any other
case with a ``[supply]`` can stand in for the Step-1 bearing: each row then sets its speed,
supply pressure and (supply) temperature.
"""

from __future__ import annotations

import copy
import csv
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from tpjb.errors import ConfigError
from tpjb.fullmodel.config import Case, make_case
from tpjb.fullmodel.static import solve_static
from tpjb.io import check_output_dir, save_figure
from .lumped import GE_FORMULA_READING, ge_orifice_flow, ideal_orifice_flow

# Seed Table 7.1 (bearing, sumps) and Table 7.2 (lumped formulas).
STEP1_CASE = {
    "bearing": {"kind": "tilting_pad", "n_pads": 4, "journal_radius_m": 0.08, "length_m": 0.14,
                "bearing_clearance_m": 2.54e-4, "pad_clearance_m": 3.71e-4, "pad_arc_deg": 74.0,
                "pivot_offset": 41.0 / 74.0, "pivot_angles_deg": [-45.0, -135.0, -225.0, -315.0],
                "pivot": "spherical", "pad_inertia_kg_m2": [1.13e-2, 9.24e-3]},
    "lubricant": {"grade": "ISO VG32"},
    "operating": {"speed_rpm": 3790.0, "load_N": [0.0, -981.0], "temperature_C": 50.44},
    "supply": {"supply_pressure_Pa": 5.0e5, "orifice_diameter_m": 0.004, "orifices_per_sump": 1,
               "orifice_Cd": 0.6587, "leakage_area_m2": 1.1e-3, "leakage_Cd": 0.0178,
               "sump_volume_m3": 1.54e-4, "bulk_modulus_Pa": 1.4e7, "density_kg_m3": 880.0},
    "rotor_fraction": {"mass_kg": 100.0, "polar_inertia_kg_m2": 4.0,
                       "transverse_inertia_kg_m2": 420.0},
}
STEP1_LOAD_N = float(np.hypot(*STEP1_CASE["operating"]["load_N"]))  # the rotor fraction's weight
TABLE_7_2 = {"duct_diameter_m": 1.25 * 0.0254, "beta": 0.121, "A0_m2": 5.0265e-5, "Cd": 0.6689,
             "density_kg_m3": 880.0, "n_orifices": 4}

ASSUMPTIONS = (
    "axial length L = 0.14 m (not printed): sump volume / sump cross-section = 1.54e-4 / 1.1e-3 m, "
    "i.e. the sump taken as a prism of the bearing length (L/D = 0.875)",
    "lubricant ISO VG32, Walther law through nu40 = 32 and nu100 = 5.4 cSt (the seed's property "
    "polynomials are not printed); isothermal film at the supply temperature",
    "density 880 kg/m3 (Table 7.2) in the orifice and leakage laws of the sumps",
    "pad pitch inertia 9.24e-3 kg m2 (exponent unreadable in the OCR), spherical pivots",
    "one 4 mm supply hole per sump (Table 7.2: A0 = 5.0265e-5 m2 = 4 x pi 4^2/4 mm2), "
    "sump leakage area 1.1e-3 m2 and volume 1.54e-4 m3 per sump",
    "load = weight of the 100 kg rotor fraction, 981 N downward, between pivots "
    "(pivots at -45, -135, -225, -315 deg); journal spins counter-clockwise",
    "pressure column in MPa (the printed header says Pa; see the data file's note)",
    "JFO cavitation at environment pressure; a sump the films drain below it runs aerated and "
    "starves the downstream pad",
    "GE formula: " + GE_FORMULA_READING,
)

CALIBRATABLE = {"orifice_Cd": (0.3, 1.0), "leakage_Cd": (1e-4, 0.5)}  # [supply] keys, bounds
COLUMNS = ("row", "pressure_MPa", "speed_rad_s", "temperature_K", "flow_l_min")


@dataclass(frozen=True)
class FlowRow:
    row: str
    pressure_MPa: float
    speed_rad_s: float
    temperature_K: float
    flow_l_min: float


def default_data() -> Path:
    return Path(str(resources.files("tpjb.fullmodel.validation") / "data" / "table61_flow_rates.csv"))


def read_rows(path) -> list[FlowRow]:
    """Rows of a CSV with the columns of ``COLUMNS`` ('#' lines are comments)."""
    from tpjb.io import read_text

    lines = [ln for ln in read_text(path, "data").splitlines(keepends=True)
             if ln.strip() and not ln.lstrip().startswith("#")]
    reader = csv.DictReader(lines)
    missing = [c for c in COLUMNS if c not in (reader.fieldnames or [])]
    if missing:
        raise ConfigError(f"data: missing column(s) {', '.join(missing)} (needed: {', '.join(COLUMNS)})")
    bounds = {"pressure_MPa": (0.0, 100.0), "speed_rad_s": (0.0, 1e5),
              "temperature_K": (223.15, 573.15), "flow_l_min": (0.0, 1e6)}
    rows = []
    for k, rec in enumerate(reader, start=1):
        vals = {}
        for col, (lo, hi) in bounds.items():
            try:
                v = float(rec[col])
            except (TypeError, ValueError):
                raise ConfigError(f"data row {k}: {col} must be a number, got {rec[col]!r}") from None
            if not (lo < v <= hi) or not math.isfinite(v):
                raise ConfigError(f"data row {k}: {col} must be in ({lo:g}, {hi:g}], got {v:g}")
            vals[col] = v
        rows.append(FlowRow(str(rec["row"]), **vals))
    if not rows:
        raise ConfigError(f"data: no rows in {path}")
    return rows


def flow_case(path) -> dict | None:
    """The case mapping of a ``--case`` file (validated), or None (the bundled Step-1 case)
    for no path."""
    if path is None:
        return None
    from tpjb.fullmodel.config import make_case
    from tpjb.schema import read_toml

    data = read_toml(path, "--case")
    make_case(data)
    return data


def row_data(row: FlowRow, supply: dict | None = None, case: dict | None = None) -> dict:
    """The case mapping (default: the Step-1 case) at one measured point: its speed, supply
    pressure and temperature (the isothermal film's, or the supply's in a thermal model);
    ``supply`` overrides ``[supply]`` keys."""
    d = copy.deepcopy(STEP1_CASE if case is None else case)
    if "supply" not in d:
        raise ConfigError("case: needs a [supply] section (the flow measured is the orifices')")
    d["supply"].update(supply or {})
    op = d.setdefault("operating", {})
    op["speed_rpm"] = row.speed_rad_s * 30.0 / math.pi
    thermal = d.get("model", {}).get("physics", "isothermal") != "isothermal"
    op["supply_temperature_C" if thermal else "temperature_C"] = row.temperature_K - 273.15
    d["supply"]["supply_pressure_Pa"] = row.pressure_MPa * 1e6
    return d


def row_case(row: FlowRow, supply: dict | None = None, case: dict | None = None) -> Case:
    """``row_data`` validated into a ``Case``."""
    return make_case(row_data(row, supply, case))


def lumped_flows(dp_Pa):
    """(ideal orifice, GE formula) flows [m3/s] with the Table 7.2 parameters."""
    t = TABLE_7_2
    ideal = ideal_orifice_flow(dp_Pa, t["A0_m2"], t["Cd"], t["density_kg_m3"])
    ge = ge_orifice_flow(dp_Pa, t["duct_diameter_m"], t["beta"], t["density_kg_m3"], t["n_orifices"])
    return ideal, ge


def model_flow_l_min(row: FlowRow, supply: dict | None = None, case: dict | None = None) -> float:
    return solve_static(row_case(row, supply, case)).supply_flow_m3_s * 6e4


def calibrate(rows: list[FlowRow], parameter: str, on_rows: list[str],
              case: dict | None = None) -> float:
    """Value of one ``[supply]`` flow coefficient minimising the squared relative flow errors
    of the rows named ``on_rows`` (bounded scalar search) on ``case`` (default Step 1)."""
    from scipy.optimize import minimize_scalar

    if parameter not in CALIBRATABLE:
        raise ConfigError(f"--calibrate: must be one of {', '.join(CALIBRATABLE)}, got {parameter!r}")
    names = [r.row for r in rows]
    unknown = [k for k in on_rows if k not in names]
    if unknown or not on_rows:
        raise ConfigError(f"--rows: must name rows of the data ({', '.join(names)}), "
                          f"got {', '.join(on_rows) or 'none'}")
    cal = [r for r in rows if r.row in on_rows]

    def cost(v):
        return sum((model_flow_l_min(r, {parameter: v}, case) / r.flow_l_min - 1.0) ** 2
                   for r in cal)

    lo, hi = CALIBRATABLE[parameter]
    return float(minimize_scalar(cost, bounds=(lo, hi), method="bounded",
                                 options={"xatol": 1e-5}).x)


TEMPERATURE_EFFECT_MPa = 0.51  # the pressure of seed Table 6.1's 50 C / 65 C pair
HOT_K = 330.0  # splits the design (~50 C) rows from the high-temperature (~65 C) ones


def temperature_effect(rows: list[dict], pressure_MPa: float = TEMPERATURE_EFFECT_MPa,
                       key: str = "model_l_min") -> dict | None:
    """Relative flow rise from the design to the high supply temperature at one pressure:
    rows within half the table's 0.01 MPa resolution of ``pressure_MPa``, split at ``HOT_K``;
    measured and ``key`` (the model's) as mean(hot) / mean(cold) - 1. None without a pair."""
    at = [o for o in rows if abs(o["pressure_MPa"] - pressure_MPa) <= 0.005 + 1e-9]
    cold = [o for o in at if o["temperature_K"] < HOT_K]
    hot = [o for o in at if o["temperature_K"] >= HOT_K]
    if not cold or not hot:
        return None

    def rise(k):
        return float(np.mean([o[k] for o in hot]) / np.mean([o[k] for o in cold]) - 1.0)

    return {"pressure_MPa": pressure_MPa, "cold_rows": [o["row"] for o in cold],
            "hot_rows": [o["row"] for o in hot],
            "cold_temperature_C": float(np.mean([o["temperature_K"] for o in cold]) - 273.15),
            "hot_temperature_C": float(np.mean([o["temperature_K"] for o in hot]) - 273.15),
            "measured": rise("measured_l_min"), "model": rise(key)}


def format_temperature_effect(te: dict | None) -> str:
    if te is None:
        return (f"  temperature effect: no rows at {TEMPERATURE_EFFECT_MPa:g} MPa on both sides "
                f"of {HOT_K:g} K")
    return (f"  temperature effect at {te['pressure_MPa']:g} MPa, {te['cold_temperature_C']:.1f} -> "
            f"{te['hot_temperature_C']:.1f} C (rows {', '.join(te['cold_rows'])} -> "
            f"{', '.join(te['hot_rows'])}): measured {100 * te['measured']:+.2f} %, model "
            f"{100 * te['model']:+.2f} %")


def validate_flow_rates(rows: list[FlowRow], calibration: tuple[str, list[str]] | None = None,
                        case: dict | None = None, case_name: str | None = None) -> dict:
    """Per row: measured, full-model, ideal-orifice and GE flows [l/min]; mean / max absolute
    relative errors (fractions) of each against the measurements; the temperature effect
    (``temperature_effect``). ``case``: a case mapping standing in for the Step-1 case
    (``case_name`` says where it came from). ``calibration = (parameter, row names)`` first
    fits that parameter on those rows (see ``calibrate``)."""
    supply, cal_rows = {}, []
    if calibration is not None:
        parameter, cal_rows = calibration
        supply = {parameter: calibrate(rows, parameter, cal_rows, case)}
    out = []
    for r in rows:
        res = solve_static(row_case(r, supply, case))
        ideal, ge = lumped_flows(r.pressure_MPa * 1e6)
        out.append({"row": r.row, "pressure_MPa": r.pressure_MPa, "temperature_K": r.temperature_K,
                    "speed_rad_s": r.speed_rad_s, "measured_l_min": r.flow_l_min,
                    "model_l_min": res.supply_flow_m3_s * 6e4, "ideal_orifice_l_min": ideal * 6e4,
                    "ge_formula_l_min": ge * 6e4,
                    "sump_pressure_kPa": [p / 1e3 for p in res.sump_pressure_Pa],
                    "sump_oil_fraction": res.sump_oil_fraction})
    meas = np.array([o["measured_l_min"] for o in out])

    def errors(key):
        e = np.abs(np.array([o[key] for o in out]) / meas - 1.0)
        return float(e.mean()), float(e.max())

    assumptions = list(ASSUMPTIONS) if case is None else [
        f"case {case_name or '(given)'}: bearing, lubricant and supply as given there; each row "
        "sets its speed, supply pressure and temperature", "GE formula: " + GE_FORMULA_READING]
    result = {"rows": out, "assumptions": assumptions, "case": case_name or "bundled Step-1 case",
              "temperature_effect": temperature_effect(out)}
    result["mean_abs_rel_error"], result["max_abs_rel_error"] = errors("model_l_min")
    for key, name in (("ideal_orifice_l_min", "ideal_orifice"), ("ge_formula_l_min", "ge_formula")):
        result[f"{name}_mean_abs_rel_error"], result[f"{name}_max_abs_rel_error"] = errors(key)
    if calibration is not None:
        held = [o for o in out if o["row"] not in cal_rows]
        e = np.abs([o["model_l_min"] / o["measured_l_min"] - 1.0 for o in held])
        (name, value), = supply.items()
        result["calibration"] = {
            "parameter": name, "value": value,
            "seed_value": (STEP1_CASE if case is None else case)["supply"].get(name),
            "rows": list(cal_rows), "held_out_rows": [o["row"] for o in held],
            "held_out_mean_abs_rel_error": float(e.mean()) if e.size else None,
            "held_out_max_abs_rel_error": float(e.max()) if e.size else None}
    return result


def format_report(v: dict) -> str:
    lines = [f"Supply flow vs measured, flows in l/min; model: {v['case']}",
             "  row  dp[MPa]  T[K]    speed[rad/s]  measured   model (err)       ideal orifice (err)"
             "   GE formula (err)"]
    for o in v["rows"]:
        m = o["measured_l_min"]
        cells = "".join(f"  {o[k]:8.2f} ({100 * (o[k] / m - 1):+5.1f}%)"
                        for k in ("model_l_min", "ideal_orifice_l_min", "ge_formula_l_min"))
        lines.append(f"  {o['row']:>3}  {o['pressure_MPa']:7.3f}  {o['temperature_K']:6.2f}  "
                     f"{o['speed_rad_s']:12.4f}  {m:8.2f}{cells}")
    lines.append(f"  mean |rel err|: model {100 * v['mean_abs_rel_error']:.2f} %, ideal orifice "
                 f"{100 * v['ideal_orifice_mean_abs_rel_error']:.2f} %, GE formula "
                 f"{100 * v['ge_formula_mean_abs_rel_error']:.2f} %")
    lines.append(f"  max  |rel err|: model {100 * v['max_abs_rel_error']:.2f} %, ideal orifice "
                 f"{100 * v['ideal_orifice_max_abs_rel_error']:.2f} %, GE formula "
                 f"{100 * v['ge_formula_max_abs_rel_error']:.2f} %")
    lines.append(format_temperature_effect(v["temperature_effect"]))
    iv = v.get("intervals")
    if iv is not None:
        lines.append(f"  95 % intervals of the calibrated case (parameter covariance and "
                     f"{iv['discrepancy']!r} discrepancy {100 * iv['discrepancy_rel_std']:.2f} %):")
        for o in v["rows"]:
            lines.append(f"  {o['row']:>5}  {o['model_l_min']:8.2f} [{o['lower_l_min']:7.2f}, "
                         f"{o['upper_l_min']:7.2f}] (+-{100 * o['half_width_rel']:.2f} %)  measured "
                         f"{o['measured_l_min']:7.2f} {'inside' if o['measured_inside'] else 'OUTSIDE'}")
        loo = ("" if iv["calibration_loo_inside"] is None else
               f"; at calibration, leave-one-out: {iv['calibration_loo_inside']} of "
               f"{iv['calibration_n_rows']} inside, mean half-width "
               f"{100 * iv['calibration_loo_mean_half_width']:.2f} %")
        lines.append(f"  {iv['n_inside']} of {iv['n']} measured rows inside, mean half-width "
                     f"{100 * iv['mean_half_width']:.2f} %{loo}")
    cal = v.get("calibration")
    if cal is None:
        lines.append("  no parameter calibrated on these rows; assumptions:")
    else:
        held = ("no rows held out" if cal["held_out_mean_abs_rel_error"] is None else
                f"held-out rows {', '.join(cal['held_out_rows'])}: mean "
                f"{100 * cal['held_out_mean_abs_rel_error']:.2f} %, max "
                f"{100 * cal['held_out_max_abs_rel_error']:.2f} %")
        was = "unset" if cal["seed_value"] is None else f"{cal['seed_value']:g}"
        lines.append(f"  CALIBRATED: {cal['parameter']} = {cal['value']:.5g} (case {was}) on "
                     f"rows {', '.join(cal['rows'])}; {held}")
        lines.append("  assumptions:")
    lines += [f"  - {a}" for a in v["assumptions"]]
    return "\n".join(lines)


def temperature_groups(rows: list[dict]) -> list[tuple[list[dict], float, float]]:
    """The rows at the design (~50 C) and the high (~65 C) supply temperature, as in seed
    Figs 7.11-7.12: (rows, mean temperature [K], mean speed [rad/s]) per non-empty group."""
    out = []
    for hot in (False, True):
        sel = [o for o in rows if (o["temperature_K"] >= HOT_K) == hot]
        if sel:
            out.append((sel, float(np.mean([o["temperature_K"] for o in sel])),
                        float(np.mean([o["speed_rad_s"] for o in sel]))))
    return out


def flow_axes(ax, p_MPa, rows, title: str, fontsize=None):
    """Finish a flow-vs-supply-pressure plot: both lumped formulas along ``p_MPa``, the measured
    ``rows`` (dicts with pressure_MPa and measured_l_min), labels, grid and legend."""
    ideal, ge = lumped_flows(np.asarray(p_MPa) * 1e6)
    ax.plot(p_MPa, ideal * 6e4, "--", label="ideal orifice")
    ax.plot(p_MPa, ge * 6e4, ":", label="GE formula")
    ax.plot([o["pressure_MPa"] for o in rows], [o["measured_l_min"] for o in rows], "ko",
            label="measured (Table 6.1)")
    ax.set_xlabel("supply pressure drop [MPa]")
    ax.set_ylabel("bearing flow [l/min]")
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=fontsize)


def plot_flow_rates(v: dict, outdir, n_sweep: int = 9, case: dict | None = None) -> Path:
    """Flow vs supply pressure at the design (~50 C) and high (~65 C) temperature, like seed
    Figs 7.11-7.12: measured points, the full model (``case``, default Step 1) along a
    pressure sweep, both formulas."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = check_output_dir(outdir, "plot")
    groups = temperature_groups(v["rows"])
    fig, axes = plt.subplots(1, len(groups), figsize=(6 * len(groups), 4.5), squeeze=False)
    for ax, (sel, T, w) in zip(axes[0], groups):
        p = np.linspace(0.1, 1.2, n_sweep)
        cal = v.get("calibration")
        supply = None if cal is None else {cal["parameter"]: cal["value"]}
        model = [model_flow_l_min(FlowRow("", x, w, T, 1.0), supply, case) for x in p]
        ax.plot(p, model, "-", label="full model (sumps)" + ("" if cal is None else
                                                               f", {cal['parameter']} calibrated"))
        flow_axes(ax, p, sel, f"T = {T - 273.15:.1f} C, {w:.0f} rad/s")
    fig.tight_layout()
    return save_figure(fig, out / "flow_rates.png", "plot", dpi=120)
