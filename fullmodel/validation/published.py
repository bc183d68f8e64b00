"""The bearing model against published references, one function per source.

Each function solves the cases its source tabulates and returns a ``Comparison``: closed
forms (Ocvirk's short and Sommerfeld's long bearing), calculated tables (Someya 1989 for
tilting pads, Lund & Thomsen 1978 for the two-axial-groove bearing), measurements (seed
Table 6.1 supply flows, Fillon, Bligoud & Frene 1992 pad temperatures) and readings of the
seed's curves (Step 3). The tables are in ``data/`` with their citations. Dimensionless
groups as the sources define them; temperatures in C, flows in l/min, speeds in rpm.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, replace
from importlib import resources

import numpy as np

from tpjb.errors import ConvergenceError

from ..config import make_case
from ..static import solve_static
from . import analytic
from .checks import Comparison, within

MU, RPM = 0.02, 3000.0  # isoviscous tables: any viscosity and speed (the groups absorb them)
OMEGA, REV_S = RPM * math.pi / 30.0, RPM / 60.0


def _table(name: str) -> dict:
    return json.loads((resources.files("tpjb.fullmodel.validation") / "data" / name).read_text())


def _solve(case):
    """The static result, or None and the reason."""
    try:
        return solve_static(case), ""
    except ConvergenceError as e:
        return None, str(e)


def closed_forms(quick: bool = False) -> Comparison:
    """Ocvirk's short bearing (L/D = 0.1, Swift-Stieber, 240 x 20 cells) and Sommerfeld's long
    bearing (L/D = 100, half-Sommerfeld): eccentricity, attitude, K and C, film force."""
    cmp = Comparison("closed_forms", "Closed forms: short and long bearing",
                     "Ocvirk short-bearing and Sommerfeld long-bearing solutions "
                     "(fullmodel/validation/analytic.py)",
                     "short: eccentricity and attitude within 1 %, each K, C term within 3 % "
                     "(the finite length L/D = 0.1); long: force within 1 % of |F|",
                     "python benchmarks/validate_isothermal.py")
    R, C = 0.05, 5e-5
    L = 0.1 * 2 * R
    for eps in (0.2, 0.4, 0.6, 0.8):
        kw = dict(radius=R, length=L, clearance=C, viscosity=MU, omega=OMEGA)
        W, att = analytic.short_bearing_load(eps, **kw)
        ref = analytic.short_bearing_coefficients(eps, **kw)
        r, why = _solve(make_case({
            "bearing": {"kind": "plain", "journal_radius_m": R, "length_m": L,
                        "bearing_clearance_m": C, "feed": "sides"},
            "lubricant": {"viscosity_Pa_s": MU, "density_kg_m3": 870.0},
            "operating": {"speed_rpm": RPM, "load_N": [0.0, -W]},
            "solver": {"cavitation": "reynolds", "n_theta": 240, "n_z": 20, "min_film_m": 0.0}}))
        tag = f"short eps {eps}"
        cmp.add(f"{tag}/eps", f"{tag}: eccentricity ratio", "-", eps,
                r and r.eccentricity_ratio, within(0.01), why)
        cmp.add(f"{tag}/att", f"{tag}: attitude", "deg", att, r and r.attitude_angle_deg,
                within(0.01), why)
        for name, mine, theirs, scale in (("K", r and r.stiffness_N_m, ref.stiffness_N_m, C / W),
                                          ("C", r and r.damping_N_s_m, ref.damping_N_s_m,
                                           C * OMEGA / W)):
            for i, j in ((0, 0), (0, 1), (1, 0), (1, 1)):
                cmp.add(f"{tag}/{name}{'xy'[i]}{'xy'[j]}",
                        f"{tag}: {name}{'xy'[i]}{'xy'[j]} C/W" + (" omega" if name == "C" else ""),
                        "-", theirs[i][j] * scale, mine and mine[i][j] * scale, within(0.03), why)
    from ..film.geometry import build_geometry
    from ..film.reynolds import FilmConditions, PadFilm, PadGrid

    L = 100 * 2 * R
    film = PadFilm(PadGrid(build_geometry("plain", R, L, C, groove=None).pads[0], R, L, C, 120, 200),
                   FilmConditions(MU, OMEGA, cavitation="half_sommerfeld"))
    for eps in (0.2, 0.5, 0.8):
        F = film.solve(np.array([0.0, -eps * C, 0, 0, 0, 0])).generalized_force[:2]
        Fr = analytic.long_bearing_force(0.0, -eps * C, radius=R, length=L, clearance=C,
                                         viscosity=MU, omega=OMEGA)
        mag = math.hypot(*Fr)
        for k, axis in enumerate("xy"):
            cmp.add(f"long eps {eps}/F{axis}", f"long eps {eps}: F{axis} over the force", "-",
                    Fr[k] / mag, F[k] / mag, 0.01)
    cmp.notes.append("The long bearing's error falls as D/L (the finite-length correction): "
                     "4.9 % at L/D = 20, 0.9 % at L/D = 100.")
    return cmp


def someya(quick: bool = False, calculations: tuple[str, ...] | None = None) -> Comparison:
    """Someya's tilting-pad tables (load between pads, L/D = 0.5, 4 pads of 80 deg and 5 of
    60 deg, preload 0 and 0.5): eccentricity and the synchronous K, C at each tabulated S.
    ``quick``: every third row; ``calculations``: only those (the book's numbers, "24" ...)."""
    data = _table("someya1989_tilting_pad.json")
    cmp = Comparison("someya", "Tilting pads: Someya's Journal-Bearing Databook",
                     data["source"],
                     "eccentricity within 0.02 (absolute); each K, C within 5 % or 0.05",
                     "tpjb validate all")
    R = 0.05
    Cp = 1e-4
    for calc, t in data["calculations"].items():
        if calculations is not None and calc not in calculations:
            continue
        L = t["length_ratio"] * 2 * R
        n_theta, n_z = t["grid_circumferential_axial"]
        rows = t["rows"][::3] if quick else t["rows"]
        for S, eps, kxx, kyy, cxx, cyy in rows:
            W = MU * REV_S * L * 2 * R * (R / Cp) ** 2 / S
            r, why = _solve(make_case({
                "bearing": {"kind": "tilting_pad", "n_pads": t["n_pads"], "journal_radius_m": R,
                            "length_m": L, "bearing_clearance_m": Cp * (1 - t["preload"]),
                            "preload": t["preload"], "pad_arc_deg": t["pad_arc_deg"],
                            "pivot_offset": t["pivot_offset"], "load_on": "between",
                            "pad_inertia_kg_m2": [0.0, 0.0]},
                "lubricant": {"viscosity_Pa_s": MU, "density_kg_m3": 870.0},
                "operating": {"speed_rpm": RPM, "load_N": [0.0, -W]},
                "solver": {"cavitation": "reynolds", "n_theta": n_theta, "n_z": n_z}}))
            mine = [None] * 4
            if r is not None:  # Someya's x is vertical along the load: our yy
                K = np.array(r.stiffness_N_m) * Cp / W
                Cm = np.array(r.damping_N_s_m) * Cp * OMEGA / W
                mine = [K[1, 1], K[0, 0], Cm[1, 1], Cm[0, 0]]
            tag = f"calc {calc} (m {t['preload']:g}, {t['n_pads']} pads) S {S:g}"
            cmp.add(f"{tag}/eps", f"{tag}: eccentricity", "-", eps, r and r.eccentricity_ratio,
                    0.02, why)
            for name, ref, m in zip(("Kxx", "Kyy", "Cxx", "Cyy"), (kxx, kyy, cxx, cyy), mine):
                cmp.add(f"{tag}/{name}", f"{tag}: {name}", "-", ref, m, within(0.05, 0.05), why)
    cmp.notes.append("Massless pads on rigid pivots at the pad surface (no pad thickness), "
                     "isoviscous, Swift-Stieber, each table on its own grid (30 x 12 or 60 x 20 "
                     "cells per pad, as Someya's).")
    cmp.notes.append("Where it misses (the rows marked NO): the lightly loaded bearings without "
                     "preload, whose pads run on nearly parallel films (there the synchronous "
                     "stiffness is set by how the pads follow the journal, and the model's is "
                     "lower than the book's), and the most heavily loaded rows, the journal "
                     "past the bearing clearance (eps >= 0.8).")
    return cmp


def lund_thomsen(quick: bool = False) -> Comparison:
    """Lund & Thomsen's two-axial-groove bearing (L/D = 0.5 and 1): eccentricity, attitude,
    K, B at each tabulated S. ``quick``: the first and last row of each table."""
    data = _table("lund_thomsen1978_two_axial_groove.json")
    cmp = Comparison("lund_thomsen", "Fixed pads: Lund & Thomsen's two-axial-groove bearing",
                     data["source"],
                     "eccentricity within 0.01, attitude within 0.5 deg, each K, B within 5 % or "
                     "0.06", "tpjb validate all")
    D, C = 0.1, 100e-6
    R = D / 2
    for ld, rows in data["tables"].items():
        L = float(ld) * D
        for S, eps, phi, *coef in (rows[:: len(rows) - 1] if quick else rows):
            W = MU * REV_S * L * D * (R / C) ** 2 / S
            r, why = _solve(make_case({
                "bearing": {"kind": "fixed_pad", "n_pads": 2, "journal_radius_m": R,
                            "length_m": L, "bearing_clearance_m": C, "preload": 0.0,
                            "pad_arc_deg": 160.0, "load_on": "pivot"},
                "lubricant": {"viscosity_Pa_s": MU, "density_kg_m3": 870.0},
                "operating": {"speed_rpm": RPM, "load_N": [0.0, -W]},
                "solver": {"cavitation": "reynolds", "n_theta": 60, "n_z": 20}}))
            tag = f"L/D {ld} S {S:g}"
            cmp.add(f"{tag}/eps", f"{tag}: eccentricity", "-", eps, r and r.eccentricity_ratio,
                    0.01, why)
            cmp.add(f"{tag}/phi", f"{tag}: attitude", "deg", phi, r and r.attitude_angle_deg,
                    0.5, why)
            mine = [None] * 7
            if r is not None:
                K = np.array(r.stiffness_N_m) * C / W
                B = np.array(r.damping_N_s_m) * C * OMEGA / W
                # their x along the downward load (our -y), y horizontal (our +x)
                mine = [K[1, 1], -K[1, 0], -K[0, 1], K[0, 0], B[1, 1], -B[1, 0], B[0, 0]]
            for name, ref, m in zip(("Kxx", "Kxy", "Kyx", "Kyy", "Bxx", "Bxy", "Byy"), coef, mine):
                cmp.add(f"{tag}/{name}", f"{tag}: {name}", "-", ref, m, within(0.05, 0.06), why)
    cmp.notes.append(data["note"])
    return cmp


def flow_rates(quick: bool = False) -> Comparison:
    """Seed Step 1: the supply flow of the GEJB200M-05 on its sumps at the 12 bundled rows of
    seed Table 6.1, nothing calibrated."""
    from .flow_rates import default_data, read_rows, validate_flow_rates

    v = validate_flow_rates(read_rows(default_data()))
    cmp = Comparison("flow_rates", "Seed Step 1: supply flow against Table 6.1",
                     "seed thesis Table 6.1 (GE Oil & Gas test rig), 12 bundled rows",
                     "each row within 5 % (and a mean within 2 %)", "tpjb validate flow-rates")
    for o in v["rows"]:
        cmp.add(f"row {o['row']}", f"row {o['row']} ({o['pressure_MPa']:g} MPa, "
                f"{o['temperature_K'] - 273.15:.1f} C): supply flow", "l/min",
                o["measured_l_min"], o["model_l_min"], within(0.05))
    te = v["temperature_effect"]
    cmp.notes.append(f"mean |error| {100 * v['mean_abs_rel_error']:.2f} %, max "
                     f"{100 * v['max_abs_rel_error']:.2f} % (ideal orifice "
                     f"{100 * v['ideal_orifice_mean_abs_rel_error']:.2f} / "
                     f"{100 * v['ideal_orifice_max_abs_rel_error']:.2f} %, GE formula "
                     f"{100 * v['ge_formula_mean_abs_rel_error']:.2f} / "
                     f"{100 * v['ge_formula_max_abs_rel_error']:.2f} %).")
    if te is not None:
        cmp.notes.append(f"flow rise at {te['pressure_MPa']:g} MPa from "
                         f"{te['cold_temperature_C']:.1f} to {te['hot_temperature_C']:.1f} C: "
                         f"measured {100 * te['measured']:+.2f} %, model "
                         f"{100 * te['model']:+.2f} %.")
    cmp.notes.append("`tpjb calibrate flow-rates` fits the supply to these rows; its "
                     "cross-validated errors are in docs/validation.md.")
    return cmp


@dataclass(frozen=True)
class Measurement:
    """One published speed sweep: speeds [rpm], measured T_max [C] and its source."""

    name: str
    case_file: str
    speeds_rpm: tuple
    measured_C: tuple
    reading_uncertainty_C: float
    source: str
    published_model_C: tuple | None = None


PAD_TEMPERATURES = (
    Measurement(
        name="Fillon, Bligoud & Frene 1992, 4 pads LBP, 10 kN",
        case_file="fillon1992_4pad_lbp.toml",
        speeds_rpm=(1000.0, 2000.0, 3000.0, 4000.0),
        # Read from a figure: digitized (+-1 C) from Fig. 20 of Kim, Palazzolo & Gadangi
        # (1994, Tribol. Trans. 37(4)), which replots the 1992 measurements; transcribed
        # with that citation in the ROSS fluid-film engine's literature tests.
        measured_C=(49.5, 59.5, 67.5, 76.5),
        reading_uncertainty_C=1.0,
        source="ASME J. Tribol. 114 (1992) 579-588, via Kim et al. 1994 Fig. 20",
        # Fillon's own TEHD prediction, same figure and transcription.
        published_model_C=(43.7, 53.4, 63.2, 72.9),
    ),
)
PAD_TOL_C, PAD_TOL_SLOPE = 4.0, 0.15


def with_profile(case, rpm, profile="layers", layers=10, mesh=None):
    """The case at speed rpm with the film profile ``profile`` (on ``layers`` layers) and
    optionally the mesh (n_theta, n_z)."""
    out = replace(case, operating=replace(case.operating, speed_rpm=float(rpm)))
    th = replace(out.physics.thermal, film_profile=profile, film_layers=layers)
    out = replace(out, physics=replace(out.physics, thermal=th))
    if mesh is not None:
        out = replace(out, solver=replace(out.solver, n_theta=mesh[0], n_z=mesh[1]))
    return out


def slope_per_krpm(speeds, temps) -> float:
    """Least-squares slope of temps against speed, C per 1000 rpm."""
    return 1000.0 * float(np.polyfit(np.asarray(speeds), np.asarray(temps), 1)[0])


def pad_temperatures(quick: bool = False) -> Comparison:
    """The maximum pad temperature over each published sweep, with the parabolic profile and
    with the temperature resolved across the film (10 layers), and its slope with speed."""
    from tpjb.examples import path

    from ..config import load_case

    cmp = Comparison("pad_temperatures", "Maximum pad temperature against measurements",
                     "; ".join(f"{m.name}: {m.source}" for m in PAD_TEMPERATURES),
                     f"every speed within {PAD_TOL_C:g} C, slope within {PAD_TOL_SLOPE:.0%}",
                     "python benchmarks/validate_pad_temperatures.py")
    for m in PAD_TEMPERATURES:
        case = load_case(path(m.case_file))
        for profile in ("parabolic", "layers"):
            temps = []
            for rpm, meas in zip(m.speeds_rpm, m.measured_C):
                r, why = _solve(with_profile(case, rpm, profile))
                t = None if r is None else r.max_pad_temperature_C
                temps.append(np.nan if t is None else t)
                cmp.add(f"{m.case_file}/{profile}/{rpm:g}", f"{m.case_file}, {profile}, "
                        f"{rpm:g} rpm: max pad temperature", "C", meas, t, PAD_TOL_C, why)
            s_meas = slope_per_krpm(m.speeds_rpm, m.measured_C)
            s = slope_per_krpm(m.speeds_rpm, temps) if np.all(np.isfinite(temps)) else None
            cmp.add(f"{m.case_file}/{profile}/slope", f"{m.case_file}, {profile}: slope",
                    "C/1000 rpm", s_meas, s, within(PAD_TOL_SLOPE))
        cmp.notes.append(f"{m.name}: measured values read from a figure, "
                         f"+-{m.reading_uncertainty_C:g} C.")
    cmp.notes.append("Only one published case with enough inputs was found (docs/validation.md "
                     "lists the sources searched).")
    return cmp


def step3_test_rig(quick: bool = False) -> Comparison:
    """Seed Step 3: the test-rig bearing in TEHD at 8000 and 20000 rpm against the seed's
    clearance curve (Fig 7.35), a reading without a target."""
    from tpjb.examples import path

    from ..config import load_case

    cmp = Comparison("step3_test_rig", "Seed Step 3: the test-rig bearing in TEHD",
                     "seed thesis Figs 7.28 and 7.35 (curves, read by eye)",
                     "no target: the seed prints curves without numbers",
                     "python benchmarks/validate_test_rig_tehd.py")
    base = load_case(path("test_rig_tehd.toml"))
    res = {}
    for rpm in (8000.0, 20000.0):
        res[rpm] = _solve(replace(base, operating=replace(base.operating, speed_rpm=rpm)))
    r, why = res[20000.0]
    cmp.add("clearance 20000", "20000 rpm: bearing clearance of the deformed pads (Fig 7.35 "
            "reads about 85 um)", "um", 85.0,
            None if r is None else r.effective_clearance_m * 1e6, None, why)
    e = [None if x is None else x.eccentricity_ratio for x, _ in res.values()]
    if None not in e:
        cmp.notes.append(f"eccentricity ratio {e[0]:.3f} at 8000 rpm, {e[1]:.3f} at 20000 rpm: "
                         "falling with speed, as in Fig 7.28.")
    return cmp

