"""Read and validate a bearing case from TOML (SI units, angles in degrees, temperatures in C).

Every check names the offending field and its admissible range in a one-line
``ConfigError``; nothing is computed from a case that fails. See docs/config.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tpjb.errors import ConfigError
from tpjb.fullmodel.film.geometry import BearingGeometry, build_geometry
from tpjb.fullmodel.film.lubricant import Lubricant, make_lubricant
from tpjb.fullmodel.film.motion import RotorFraction
from tpjb.fullmodel.film.pivot import make_pivot
from tpjb.fullmodel.film.reynolds import CAVITATION_MODELS
from tpjb.fullmodel.film.supply import (
    LEAKAGE_LAWS, LICHTAROWICZ_LD, ORIFICE_CD_LAWS, Supply, lichtarowicz_cd_u,
)
from tpjb.fullmodel.film.turbulence import RESOLVED_MODELS, TurbulenceModel, make_turbulence
from tpjb.fullmodel.thermal.settings import (
    PHYSICS, JournalConduction, PadMaterial, Physics, ThermalSettings,
)
from tpjb.schema import (
    Either, Int, List, Num, Obj, Str, admits, in_file, param, read_toml, table_of, unknown_key,
)

KINDS = ("tilting_pad", "fixed_pad", "plain")
JOURNALS = ("adiabatic", "fixed", "conduction")
# the temperature across the film (film_energy, film_layers, film_modes)
FILM_PROFILES = ("parabolic", "layers", "modes")
# |load| [N] and |moment| [N m] components below this: a thousand times what the largest
# industrial journal bearings carry (about 1 MN)
MAX_LOAD_N = 1e9
TEMPERATURE = Num(gt=-50.0, lt=300.0)  # an oil temperature [C]: the lubricants' range
PAIR = List(Num(), 2, max_len=2)
LOAD = List(Num(gt=-MAX_LOAD_N, lt=MAX_LOAD_N), 2, max_len=2)
DENSITY = Num(ge=10.0, lt=1e5)  # solids from a foam's (10 kg/m3) to beyond osmium's
HEAT = Num(ge=10.0, lt=1e5)     # a specific heat [J/(kg K)]
EXPANSION = Num(ge=0.0, lt=1e-3)
CONDUCTIVITY = Num(ge=1e-2, lt=1e4)  # from an aerogel's (0.01 W/(m K)) to beyond diamond's
FILM = Num(ge=0.0, lt=1e6)      # a convection coefficient [W/(m2 K)]
CD = Num(ge=1e-4, lt=1.0)       # a discharge coefficient below 1e-4 is no orifice

@dataclass(frozen=True)
class Operating:
    speed_rpm: float
    load_N: tuple[float, float]
    moment_Nm: tuple[float, float] | None
    temperature_C: float
    sump_pressure_Pa: float

    @property
    def omega(self) -> float:
        return self.speed_rpm * math.pi / 30


@dataclass(frozen=True)
class Solver:
    cavitation: str = param("jfo", Str(CAVITATION_MODELS), "cavitation model")
    n_theta: int = param(30, Int(ge=4, le=2000), "cells per pad, circumferential (plain: 120)")
    n_z: int = param(12, Int(ge=2, le=1000), "cells per pad, axial")
    cavitation_pressure_Pa: float = param(0.0, Num(ge=-1e5), "gauge cavitation pressure, <= "
                                          "the sump pressure")
    whirl_ratio: float = param(1.0, Num(gt=0.0, lt=100.0), "whirl frequency / speed for K, C")
    tol: float = param(1e-9, Num(gt=0.0, lt=1e-2), "Newton tolerance on force / load")
    max_iter: int = param(60, Int(ge=1, le=1000), "Newton iteration cap")
    min_film_m: float = param(1e-6, Num(ge=0.0), "a thinner film is 'journal touches pad' (< "
                              "the clearance)")
    # wall-time budget of a static solve (tpjb.budget)
    max_time_s: float = param(120.0, Num(gt=0.0, lt=1e6), "wall-time budget of a static solve")


@dataclass(frozen=True)
class TransientSettings:
    """``[transient]``: horizon [s], BDF tolerance, start, inputs. ``journal`` is "free" (rotor
    fraction dynamics), "orbit" (imposed ellipse) or "step" (imposed cosine-ramped move)."""

    t_end_s: float = param(1.0, Num(gt=0.0, lt=1e6), "horizon [s]")
    rtol: float = param(1e-4, Num(gt=1e-10, lt=0.1), "BDF relative tolerance")
    max_step_s: float = param(math.inf, Num(gt=0.0), "step cap [s] (default none)")
    start: str = param("cold", Str(("cold", "static")), "initial state")
    supply_pressure_schedule: tuple | None = param(None, List(List(Num(ge=0.0), 2, max_len=2), 1),
                                                   "[[t_s, p_Pa], ...], piecewise linear")
    journal: str = param("free", Str(("free", "orbit", "step")), "rotor-fraction dynamics, or "
                         "an imposed orbit or step")
    orbit_center_m: tuple[float, float] = param((0.0, 0.0), PAIR, "inside the clearance")
    orbit_amplitude_m: tuple[float, float] = param((0.0, 0.0), PAIR, "x = cx + ax cos wt, "
                                                   "y = cy + ay sin wt")
    orbit_frequency_Hz: float = param(0.0, Num(ge=0.0, lt=1e6), "[Hz]")
    step_from_m: tuple[float, float] = param((0.0, 0.0), PAIR, "cosine-ramped move: from")
    step_to_m: tuple[float, float] = param((0.0, 0.0), PAIR, "to")
    step_time_s: float = param(0.0, Num(ge=0.0), "its start [s]")
    step_ramp_s: float = param(1e-3, Num(gt=0.0), "its ramp [s]")
    # wall-time and step budgets of the integration (dynamics.step_through)
    max_time_s: float = param(3600.0, Num(gt=0.0, lt=1e7), "wall-time budget [s]")
    max_steps: int = param(1_000_000, Int(ge=1, le=10**9), "step budget")
    # thermal transient (thermal_transient): temperature change aimed at per step [K], first
    # step [s]
    step_K: float = param(1.0, Num(gt=0.0, lt=100.0), "thermal transient: temperature change "
                          "aimed at per step [K]")
    initial_step_s: float = param(0.01, Num(gt=0.0, lt=1e4), "thermal transient: first step "
                                  "[s]")


@dataclass(frozen=True)
class Case:
    """A validated bearing case: geometry, lubricant, operating point, solver settings."""

    geometry: BearingGeometry
    lubricant: Lubricant
    operating: Operating
    solver: Solver
    pad_inertia_kg_m2: tuple[float, float] | None = None
    supply: Supply | None = None
    rotor: RotorFraction | None = None
    transient: TransientSettings | None = None
    physics: Physics = Physics()
    turbulence: TurbulenceModel = TurbulenceModel()

    @property
    def viscosity(self) -> float:
        """Viscosity of the isothermal film, or of the supply oil in a thermal model [Pa s]."""
        return float(self.lubricant.viscosity(self.film_reference_C))

    @property
    def film_reference_C(self) -> float:
        return (self.operating.temperature_C if self.physics.physics == "isothermal"
                else self.physics.supply_temperature_C)


_PAD, _TH, _JC = PadMaterial(), ThermalSettings(), JournalConduction(1.0)
BEARING = Obj({
    "kind": Str(KINDS), "n_pads": Int(ge=1, le=64),
    "journal_radius_m": Num(ge=1e-3, lt=10.0), "length_m": Num(ge=1e-3, lt=10.0),
    # a clearance above 0.1 um: below it the film is thinner than a polished surface's
    # roughness; and below 0.05 R
    "bearing_clearance_m": Num(ge=1e-7), "preload": Num(ge=0.0, lt=1.0),
    "pad_clearance_m": Num(gt=0.0), "pad_arc_deg": Num(ge=1.0), "pivot_offset": Num(gt=0.0, lt=1.0),
    "load_on": Str(("pivot", "between")), "pivot_angles_deg": List(Num(), 1),
    "pad_thickness_m": Num(ge=0.0), "pivot": Str(("rocker", "spherical")),
    "pad_inertia_kg_m2": List(Num(ge=0.0), 2, max_len=2),
    "groove_angle_deg": Num(ge=-360.0, lt=360.0), "feed": Str(("groove", "sides"))},
    optional=("n_pads", "preload", "pad_clearance_m", "pad_arc_deg", "pivot_angles_deg",
              "pad_inertia_kg_m2"),
    defaults={"kind": "tilting_pad", "pivot_offset": 0.5, "load_on": "pivot",
              "pad_thickness_m": 0.0, "pivot": "rocker", "groove_angle_deg": 90.0,
              "feed": "groove"},
    docs={"n_pads": "required, not for plain", "bearing_clearance_m": "and < 0.05 R",
          "preload": "or pad_clearance_m; default 0", "pad_clearance_m": ">= "
          "bearing_clearance_m and < 0.05 R", "pad_arc_deg": "required (not for plain), <= "
          "360 / n_pads", "pivot_angles_deg": "n_pads of them, no overlap",
          "pad_thickness_m": "0 (not given) or in [1 mm, R)", "groove_angle_deg": "plain only",
          "feed": "plain only"})
OPERATING = Obj({"speed_rpm": Num(ge=1.0, lt=1e6),  # no film below 1 rpm
                 "load_N": LOAD, "moment_Nm": LOAD, "temperature_C": TEMPERATURE,
                 "supply_temperature_C": TEMPERATURE, "sump_pressure_Pa": Num(ge=0.0, lt=1e8)},
                optional=("moment_Nm", "supply_temperature_C"),
                defaults={"load_N": [0.0, 0.0], "temperature_C": 40.0, "sump_pressure_Pa": 0.0})
MODEL = Obj({"physics": Str(PHYSICS)}, defaults={"physics": "isothermal"})
SOLVER = table_of(Solver)
THERMAL = Obj({
    "reference_temperature_C": Num(gt=-100.0, lt=300.0),
    "journal": Str(JOURNALS),
    "journal_temperature_C": Either(Str(("adiabatic",)), TEMPERATURE),
    "journal_expansion_1_K": EXPANSION, "housing_expansion_1_K": EXPANSION,
    "pad_E_Pa": Num(gt=1e6, lt=1e13), "pad_poisson": Num(ge=0.0, lt=0.5),
    "pad_expansion_1_K": EXPANSION, "pad_conductivity_W_mK": CONDUCTIVITY,
    "back_h_W_m2K": FILM, "relaxation": Num(gt=0.0, lt=1.0), "tol_K": Num(gt=0.0, lt=10.0),
    "max_iter": Int(ge=1, le=10000), "pad_density_kg_m3": DENSITY,
    "pad_specific_heat_J_kgK": HEAT, "journal_density_kg_m3": DENSITY,
    "journal_specific_heat_J_kgK": HEAT, "film_profile": Str(FILM_PROFILES),
    "film_layers": Int(ge=2, le=40), "film_modes": Int(ge=2, le=12),
    # journal = "conduction": d_A from a micrometre (the end faces then sit at T_env
    # already) to 10 km (the end conduction is then nil: the adiabatic journal)
    "journal_environment_distance_m": Num(ge=1e-6, lt=1e4),
    "journal_overhang_m": Num(ge=0.0, lt=10.0), "journal_conductivity_W_mK": CONDUCTIVITY,
    "journal_environment_C": TEMPERATURE, "journal_shaft_h_W_m2K": FILM},
    optional=("journal", "journal_temperature_C", "journal_environment_distance_m",
              "journal_environment_C"),
    defaults={"reference_temperature_C": _TH.reference_temperature_C,
              "journal_expansion_1_K": _TH.journal_expansion_1_K,
              "housing_expansion_1_K": _TH.housing_expansion_1_K,
              "pad_E_Pa": _PAD.youngs_modulus_Pa, "pad_poisson": _PAD.poisson,
              "pad_expansion_1_K": _PAD.expansion_1_K,
              "pad_conductivity_W_mK": _PAD.conductivity_W_mK, "back_h_W_m2K": _PAD.back_h_W_m2K,
              "relaxation": _TH.relaxation, "tol_K": _TH.tol_K, "max_iter": _TH.max_iter,
              "pad_density_kg_m3": _PAD.density_kg_m3,
              "pad_specific_heat_J_kgK": _PAD.specific_heat_J_kgK,
              "journal_density_kg_m3": _TH.journal_density_kg_m3,
              "journal_specific_heat_J_kgK": _TH.journal_specific_heat_J_kgK,
              "film_profile": _TH.film_profile, "film_layers": _TH.film_layers,
              "film_modes": _TH.film_modes,
              "journal_overhang_m": _JC.overhang_m,
              "journal_conductivity_W_mK": _JC.conductivity_W_mK,
              "journal_shaft_h_W_m2K": _JC.shaft_h_W_m2K})
# [thermal] keys of journal = "conduction" (settings.JournalConduction)
CONDUCTION_KEYS = tuple(k for k in THERMAL.fields if k.startswith("journal_") and k not in (
    "journal_temperature_C", "journal_expansion_1_K", "journal_density_kg_m3",
    "journal_specific_heat_J_kgK"))
SUPPLY = Obj({"supply_pressure_Pa": Num(ge=0.0, lt=1e8), "orifice_diameter_m": Num(ge=1e-5, lt=1.0),
              "orifices_per_sump": Int(ge=1, le=100), "orifice_Cd": CD,
              "orifice_Cd_law": Str(ORIFICE_CD_LAWS), "orifice_length_m": Num(gt=0.0),
              "leakage_law": Str(LEAKAGE_LAWS), "leakage_area_m2": Num(ge=1e-12, lt=1.0),
              "leakage_Cd": CD, "leakage_conductance_m3": Num(gt=0.0, lt=1e-6),
              "sump_volume_m3": Num(gt=0.0, lt=1.0), "bulk_modulus_Pa": Num(gt=1e3, lt=1e11),
              "density_kg_m3": Num(gt=100.0, lt=3000.0), "smoothing_Pa": Num(gt=0.0, lt=1e4)},
             optional=("orifice_Cd", "orifice_length_m", "leakage_area_m2", "leakage_Cd",
                       "leakage_conductance_m3", "density_kg_m3"),
             defaults={"orifices_per_sump": 1, "orifice_Cd_law": "constant",
                       "leakage_law": "orifice", "bulk_modulus_Pa": 1.4e9, "smoothing_Pa": 100.0})
ROTOR_FRACTION = Obj({"mass_kg": Num(gt=0.0, lt=1e7), "polar_inertia_kg_m2": Num(ge=0.0, lt=1e7),
                      "transverse_inertia_kg_m2": Num(ge=0.0, lt=1e7)},
                     defaults={"polar_inertia_kg_m2": 0.0, "transverse_inertia_kg_m2": 0.0})
TRANSIENT = table_of(TransientSettings)
# the case file's sections; lubricant, turbulence and pivot are read by their own modules
SECTIONS = {"bearing": BEARING, "lubricant": None, "operating": OPERATING, "model": MODEL,
            "turbulence": None, "pivot": None, "thermal": THERMAL, "supply": SUPPLY,
            "rotor_fraction": ROTOR_FRACTION, "transient": TRANSIENT, "solver": SOLVER,
            # written by tpjb calibrate (the fit's covariance and discrepancy): no input of the
            # model, its values checked by fullmodel.validation.uncertainty where they are used
            "calibration": None}
CALIBRATION_KEYS = ("parameters", "covariance", "discrepancy", "discrepancy_rel_std", "fixed",
                    "n_rows", "loo_inside", "loo_mean_half_width")


def load_case(path: str | Path) -> Case:
    """Parse and validate a TOML case file."""
    data = read_toml(path, "config")
    with in_file(path):
        return make_case(data)


def make_case(data: dict) -> Case:
    """Validate a config mapping (as parsed from TOML) into a ``Case``."""
    for sec, table in data.items():
        if sec not in SECTIONS:
            unknown_key("", sec, SECTIONS, "section")
        if not isinstance(table, dict):
            raise ConfigError(f"config: [{sec}] must be a table")
    for key in data.get("calibration", {}):
        if key not in CALIBRATION_KEYS:
            unknown_key("calibration", key, CALIBRATION_KEYS)
    for sec in ("bearing", "lubricant", "operating"):
        if sec not in data:
            raise ConfigError(f"config: missing section [{sec}]")
    geometry, inertia = _bearing(data["bearing"])
    lubricant = make_lubricant(data["lubricant"])
    op = data["operating"]
    o = OPERATING(op, "operating")
    operating = Operating(o["speed_rpm"], tuple(o["load_N"]),
                          tuple(o["moment_Nm"]) if "moment_Nm" in o else None,
                          o["temperature_C"], o["sump_pressure_Pa"])
    sv = SOLVER.read(data.get("solver"), "solver", n_theta=120 if geometry.kind == "plain" else 30)
    Num(lt=geometry.clearance_m)(sv["min_film_m"], "solver.min_film_m")
    solver = SOLVER.build(Solver, sv)
    if solver.cavitation_pressure_Pa > operating.sump_pressure_Pa:
        raise ConfigError(f"solver.cavitation_pressure_Pa: must be <= operating.sump_pressure_Pa "
                          f"= {operating.sump_pressure_Pa:g}, got {solver.cavitation_pressure_Pa:g}")
    lubricant.viscosity(operating.temperature_C)  # range check of the film temperature
    physics = _physics(data, op, lubricant, geometry)
    supply = None
    if "supply" in data:
        if "sump_pressure_Pa" in op:
            raise ConfigError("operating.sump_pressure_Pa: not with a [supply] section "
                              "(the sump pressures are then solved for)")
        if geometry.kind == "plain" and geometry.pads[0].periodic:
            raise ConfigError("supply: needs pad edges to feed (bearing.feed = 'groove')")
        oil_C = (operating.temperature_C if physics.physics == "isothermal"
                 else physics.supply_temperature_C)  # the oil in the supply holes
        supply = _supply(data["supply"], float(lubricant.density(operating.temperature_C)),
                         float(lubricant.viscosity(oil_C)))
    rotor = transient = None
    if "rotor_fraction" in data:
        r = ROTOR_FRACTION(data["rotor_fraction"], "rotor_fraction")
        rotor = RotorFraction(r["mass_kg"], r["polar_inertia_kg_m2"], r["transverse_inertia_kg_m2"])
    if "transient" in data:
        transient = _transient(data["transient"], geometry, supply)
    turbulence = make_turbulence(data.get("turbulence", {}))
    profile = physics.thermal.film_profile
    if profile in ("layers", "modes") and turbulence.model not in RESOLVED_MODELS:
        # a film resolved across its thickness carries an eddy viscosity profile, Ng & Pan's;
        # Constantinescu's model is a bulk law of the film-averaged flow only
        raise ConfigError(f"turbulence.model: with thermal.film_profile = {profile!r} must be "
                          f"{'|'.join(RESOLVED_MODELS)} (the eddy viscosity across the film), "
                          f"got {turbulence.model!r}")
    return Case(geometry, lubricant, operating, solver, inertia, supply, rotor, transient,
                physics, turbulence)


def _physics(data: dict, op: dict, lubricant: Lubricant, geometry: BearingGeometry) -> Physics:
    """``[model] physics``, ``operating.supply_temperature_C``, ``[thermal]`` and ``[pivot]``."""
    kind = MODEL.read(data.get("model"), "model")["physics"]
    if kind == "isothermal":
        if "thermal" in data:
            raise ConfigError("thermal: only with model.physics = 'thd' or 'tehd'")
        if "supply_temperature_C" in op:
            raise ConfigError("operating.supply_temperature_C: only with model.physics = 'thd' or "
                              "'tehd' (an isothermal film is at operating.temperature_C)")
        Ts = 40.0
    else:
        if "temperature_C" in op:
            raise ConfigError(f"operating.temperature_C: the isothermal film temperature; with "
                              f"model.physics = {kind!r} give operating.supply_temperature_C")
        if "supply_temperature_C" not in op:
            raise ConfigError("operating.supply_temperature_C: required with model.physics = "
                              f"{kind!r} (in [-50, 300] C)")
        Ts = float(op["supply_temperature_C"])
        lubricant.viscosity(Ts)
    t = data.get("thermal", {})
    v = THERMAL(t, "thermal")
    journal, conduction = _journal(t, v)
    thermal = ThermalSettings(
        reference_temperature_C=v["reference_temperature_C"],
        journal_temperature_C=None if journal == "adiabatic" else journal,
        journal_expansion_1_K=v["journal_expansion_1_K"],
        housing_expansion_1_K=v["housing_expansion_1_K"],
        pad=PadMaterial(v["pad_E_Pa"], v["pad_poisson"], v["pad_expansion_1_K"],
                        v["pad_conductivity_W_mK"], v["back_h_W_m2K"], v["pad_density_kg_m3"],
                        v["pad_specific_heat_J_kgK"]),
        relaxation=v["relaxation"], tol_K=v["tol_K"], max_iter=v["max_iter"],
        journal_density_kg_m3=v["journal_density_kg_m3"],
        journal_specific_heat_J_kgK=v["journal_specific_heat_J_kgK"],
        journal_conduction=conduction, film_profile=v["film_profile"],
        film_layers=v["film_layers"], film_modes=v["film_modes"])
    if "film_modes" in t and thermal.film_profile != "modes":
        raise ConfigError("thermal.film_modes: only with thermal.film_profile = 'modes'")
    if "film_layers" in t and thermal.film_profile != "layers":
        raise ConfigError("thermal.film_layers: only with thermal.film_profile = 'layers'")
    pivot = make_pivot(data.get("pivot", {}))
    if pivot.kind != "rigid" and geometry.kind != "tilting_pad":
        raise ConfigError(f"pivot.kind: a flexible pivot needs bearing.kind = 'tilting_pad', "
                          f"got {geometry.kind!r}")
    return Physics(kind, Ts, thermal, pivot)


def _journal(t: dict, v: dict):
    """``[thermal] journal`` and its keys (``t`` as given, ``v`` checked): (fixed temperature
    or None, JournalConduction or None). Without ``journal``, a number in
    ``journal_temperature_C`` means "fixed"."""
    given = v.get("journal_temperature_C", "adiabatic")
    kind = v.get("journal", "adiabatic" if given == "adiabatic" else "fixed")
    if kind != "conduction":
        for key in CONDUCTION_KEYS:
            if key in t:
                raise ConfigError(f"thermal.{key}: only with thermal.journal = 'conduction', "
                                  f"got journal = {kind!r}")
    if kind == "adiabatic":
        if given != "adiabatic":
            raise ConfigError(f"thermal.journal_temperature_C: only with thermal.journal = "
                              f"'fixed' (in [-50, 300] C), got {given!r} with journal = "
                              "'adiabatic'")
        return None, None
    if kind == "fixed":
        if not isinstance(t.get("journal_temperature_C"), (int, float)):
            raise ConfigError("thermal.journal_temperature_C: required with thermal.journal = "
                              "'fixed' (in [-50, 300] C)")
        return given, None
    if "journal_temperature_C" in t:
        raise ConfigError("thermal.journal_temperature_C: not with thermal.journal = "
                          "'conduction' (the conducting journal's temperature is solved for)")
    if "journal_environment_distance_m" not in t:
        raise ConfigError("thermal.journal_environment_distance_m: required with thermal.journal "
                          "= 'conduction' (d_A of seed eq 5.73, in [1e-6, 1e4) m)")
    return None, JournalConduction(v["journal_environment_distance_m"], v["journal_overhang_m"],
                                   v["journal_conductivity_W_mK"], v.get("journal_environment_C"),
                                   v["journal_shaft_h_W_m2K"])


def _transient(t: dict, geometry: BearingGeometry, supply: Supply | None) -> TransientSettings:
    v = TRANSIENT(t, "transient")
    sched = v["supply_pressure_schedule"]
    if sched is not None:
        if supply is None:
            raise ConfigError("transient.supply_pressure_schedule: needs a [supply] section")
        for i, (_, p) in enumerate(sched):
            Num(lt=1e8)(p, f"transient.supply_pressure_schedule[{i}][1]")
        if any(b[0] <= a[0] for a, b in zip(sched, sched[1:])):
            raise ConfigError("transient.supply_pressure_schedule: times must increase")
        v["supply_pressure_schedule"] = tuple(tuple(p) for p in sched)
    for key in ("orbit_center_m", "orbit_amplitude_m", "step_from_m", "step_to_m"):
        v[key] = tuple(v[key])
    out = TRANSIENT.build(TransientSettings, v)
    c = geometry.clearance_m
    for key in ("orbit_center_m", "orbit_amplitude_m", "step_from_m", "step_to_m"):
        vec = getattr(out, key)
        if math.hypot(*vec) >= c and key != "orbit_amplitude_m":
            raise ConfigError(f"transient.{key}: must lie inside the clearance circle "
                              f"(|.| < {c:g} m), got {list(vec)}")
    if out.journal == "orbit" and math.hypot(*out.orbit_center_m) + max(map(abs, out.orbit_amplitude_m)) >= c:
        raise ConfigError(f"transient.orbit_amplitude_m: the orbit must stay inside the clearance "
                          f"circle (|center| + amplitude < {c:g} m)")
    return out


def _supply(t: dict, density: float, viscosity: float) -> Supply:
    """``[supply]``; ``density`` [kg/m3] is the default of ``density_kg_m3`` and ``viscosity``
    [Pa s] the oil's at the supply temperature (for the viscous laws)."""
    v = SUPPLY(t, "supply")
    d, cd_law = v["orifice_diameter_m"], v["orifice_Cd_law"]
    if cd_law == "lichtarowicz":
        lo, hi = LICHTAROWICZ_LD
        if "orifice_length_m" not in v:
            raise ConfigError(f"supply.orifice_length_m: required with orifice_Cd_law = "
                              f"'lichtarowicz' (in [{lo * d:g}, {hi * d:g}] m, {lo:g} to {hi:g} "
                              f"orifice diameters)")
        length = v["orifice_length_m"]
        if not lo <= length / d <= hi:
            raise ConfigError(f"supply.orifice_length_m: must be in [{lo * d:g}, {hi * d:g}] m "
                              f"({lo:g} to {hi:g} orifice diameters, the range of the "
                              f"Lichtarowicz correlation), got {length:g}")
        cd = v.get("orifice_Cd", lichtarowicz_cd_u(length / d))
    else:
        if "orifice_length_m" in v:
            raise ConfigError("supply.orifice_length_m: only with orifice_Cd_law = 'lichtarowicz'")
        length, cd = 0.0, v.get("orifice_Cd", 0.61)
    if v["leakage_law"] == "laminar":
        for key in ("leakage_area_m2", "leakage_Cd"):
            if key in v:
                raise ConfigError(f"supply.{key}: not used by leakage_law = 'laminar' (remove it)")
        if "leakage_conductance_m3" not in v:
            raise ConfigError("supply.leakage_conductance_m3: required with leakage_law = "
                              "'laminar' (in (0, 1e-6) m3)")
        area = cd_l = 0.0
        conductance = v["leakage_conductance_m3"]
    else:
        if "leakage_conductance_m3" in v:
            raise ConfigError("supply.leakage_conductance_m3: only with leakage_law = 'laminar'")
        for key in ("leakage_area_m2", "leakage_Cd"):
            if key not in v:
                raise ConfigError(f"supply.{key}: required with leakage_law = 'orifice' "
                                  f"({admits(SUPPLY.fields[key])})")
        area, cd_l, conductance = v["leakage_area_m2"], v["leakage_Cd"], 0.0
    return Supply(
        supply_pressure_Pa=v["supply_pressure_Pa"], orifice_diameter_m=d, orifice_Cd=cd,
        leakage_area_m2=area, leakage_Cd=cd_l, sump_volume_m3=v["sump_volume_m3"],
        bulk_modulus_Pa=v["bulk_modulus_Pa"], density_kg_m3=v.get("density_kg_m3", density),
        orifices_per_sump=v["orifices_per_sump"], smoothing_Pa=v["smoothing_Pa"],
        orifice_Cd_law=cd_law, orifice_length_m=length, leakage_law=v["leakage_law"],
        leakage_conductance_m3=conductance, viscosity_Pa_s=viscosity)


def _bearing(b: dict):
    v = BEARING(b, "bearing")
    kind, R, L = v["kind"], v["journal_radius_m"], v["length_m"]
    Cb = Num(lt=0.05 * R)(v["bearing_clearance_m"], "bearing.bearing_clearance_m")
    if kind == "plain":
        for key in ("n_pads", "preload", "pad_clearance_m", "pad_arc_deg", "pivot_offset",
                    "pivot_angles_deg", "pivot", "pad_thickness_m", "pad_inertia_kg_m2", "load_on"):
            if key in b:
                raise ConfigError(f"bearing.{key}: not used by kind = 'plain' (remove it)")
        groove = math.radians(v["groove_angle_deg"])
        return build_geometry("plain", R, L, Cb,
                              groove=groove if v["feed"] == "groove" else None), None
    for key in ("groove_angle_deg", "feed"):
        if key in b:
            raise ConfigError(f"bearing.{key}: only for kind = 'plain'")
    if "n_pads" not in v:
        raise ConfigError("bearing.n_pads: required (an integer in [1, 64])")
    n = v["n_pads"]
    if "preload" in v and "pad_clearance_m" in v:
        raise ConfigError("bearing: give preload or pad_clearance_m, not both")
    if "pad_clearance_m" in v:
        Cp = Num(lt=0.05 * R)(v["pad_clearance_m"], "bearing.pad_clearance_m")
        if Cp < Cb:
            raise ConfigError(f"bearing.pad_clearance_m: must be >= bearing_clearance_m = {Cb:g} "
                              f"(preload in [0, 1)), got {Cp:g}")
    else:
        Cp = Cb / (1.0 - v.get("preload", 0.0))
    if "pad_arc_deg" not in v:
        raise ConfigError(f"bearing.pad_arc_deg: required (in [1, {360.0 / n:g}] for {n} pads)")
    # below a degree a pad is no bearing surface (and its FEM mesh degenerates)
    arc = v["pad_arc_deg"]
    if arc > 360.0 / n + 1e-9:
        raise ConfigError(f"bearing.pad_arc_deg: {n} pads of {arc:g} deg overlap (max {360 / n:g})")
    pivots = v.get("pivot_angles_deg")
    if pivots is not None:
        List(Num(), n, max_len=n)(pivots, "bearing.pivot_angles_deg")
        order = np.sort(np.mod(pivots, 360.0))
        gaps = np.diff(np.r_[order, order[0] + 360.0])
        if gaps.min() < arc - 1e-9:
            raise ConfigError(f"bearing.pivot_angles_deg: pads of {arc:g} deg overlap "
                              f"(pivots only {gaps.min():g} deg apart)")
        pivots = np.radians(pivots)
    t = v["pad_thickness_m"]
    if not (t == 0 or 1e-3 <= t < R):  # thinner is a foil, not a pad (its FEM mesh degenerates)
        raise ConfigError(f"bearing.pad_thickness_m: must be 0 (not given) or in [0.001, {R:g}) m, "
                          f"got {t!r}")
    inertia = v.get("pad_inertia_kg_m2")
    geo = build_geometry(kind, R, L, Cb, n_pads=n, pad_clearance=Cp, pad_arc=math.radians(arc),
                         pivot_offset=v["pivot_offset"], pivots=pivots, load_on=v["load_on"],
                         pad_thickness=t, pitching=v["pivot"] == "spherical")
    return geo, None if inertia is None else tuple(inertia)
