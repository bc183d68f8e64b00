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
from tpjb.fullmodel.film.turbulence import TurbulenceModel, make_turbulence
from tpjb.fullmodel.thermal.journal_heat import STEEL_CONDUCTIVITY_W_MK, JournalConduction
from tpjb.fullmodel.thermal.pad_fem import PadMaterial
from tpjb.fullmodel.thermal.tehd import PHYSICS, Physics, ThermalSettings
from tpjb.schema import check_integer, check_number, read_toml

KINDS = ("tilting_pad", "fixed_pad", "plain")
JOURNALS = ("adiabatic", "fixed", "conduction")
FILM_PROFILES = ("parabolic", "layers")  # the temperature across the film (energy, film_layers)
# [thermal] keys of journal = "conduction" (journal_heat.JournalConduction)
CONDUCTION_KEYS = ("journal_environment_distance_m", "journal_overhang_m",
                   "journal_conductivity_W_mK", "journal_environment_C", "journal_shaft_h_W_m2K")
SECTIONS = {
    "bearing": ("kind", "n_pads", "journal_radius_m", "length_m", "bearing_clearance_m", "preload",
                "pad_clearance_m", "pad_arc_deg", "pivot_offset", "load_on", "pivot_angles_deg",
                "pad_thickness_m", "pivot", "pad_inertia_kg_m2", "groove_angle_deg", "feed"),
    "lubricant": None,  # checked by lubricant.make_lubricant
    "operating": ("speed_rpm", "load_N", "moment_Nm", "temperature_C", "supply_temperature_C",
                  "sump_pressure_Pa"),
    "model": ("physics",),
    "turbulence": None,  # checked by turbulence.make_turbulence
    "pivot": None,       # checked by pivot.make_pivot
    "thermal": ("reference_temperature_C", "journal_temperature_C", "journal_expansion_1_K",
                "housing_expansion_1_K", "pad_E_Pa", "pad_poisson", "pad_expansion_1_K",
                "pad_conductivity_W_mK", "back_h_W_m2K", "relaxation", "tol_K", "max_iter",
                "pad_density_kg_m3", "pad_specific_heat_J_kgK", "journal_density_kg_m3",
                "journal_specific_heat_J_kgK", "journal", "film_profile", "film_layers",
                *CONDUCTION_KEYS),
    "supply": ("supply_pressure_Pa", "orifice_diameter_m", "orifices_per_sump", "orifice_Cd",
               "orifice_Cd_law", "orifice_length_m", "leakage_law", "leakage_area_m2",
               "leakage_Cd", "leakage_conductance_m3", "sump_volume_m3", "bulk_modulus_Pa",
               "density_kg_m3", "smoothing_Pa"),
    "rotor_fraction": ("mass_kg", "polar_inertia_kg_m2", "transverse_inertia_kg_m2"),
    "transient": ("t_end_s", "rtol", "max_step_s", "start", "supply_pressure_schedule", "journal",
                  "orbit_center_m", "orbit_amplitude_m", "orbit_frequency_Hz", "step_from_m",
                  "step_to_m", "step_time_s", "step_ramp_s", "max_time_s", "max_steps", "step_K",
                  "initial_step_s"),
    "solver": ("cavitation", "n_theta", "n_z", "cavitation_pressure_Pa", "whirl_ratio", "tol",
               "max_iter", "min_film_m", "max_time_s"),
    # written by tpjb calibrate (the fit's covariance and discrepancy): no input of the model,
    # its values checked by fullmodel.validation.uncertainty where they are used
    "calibration": ("parameters", "covariance", "discrepancy", "discrepancy_rel_std", "fixed",
                    "n_rows", "loo_inside", "loo_mean_half_width"),
}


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
    cavitation: str = "jfo"
    n_theta: int = 30
    n_z: int = 12
    cavitation_pressure_Pa: float = 0.0
    whirl_ratio: float = 1.0
    tol: float = 1e-9
    max_iter: int = 60
    min_film_m: float = 1e-6
    max_time_s: float = 120.0  # wall-time budget of a static solve (tpjb.budget)


@dataclass(frozen=True)
class TransientSettings:
    """``[transient]``: horizon [s], BDF tolerance, start, inputs. ``journal`` is "free" (rotor
    fraction dynamics), "orbit" (imposed ellipse) or "step" (imposed cosine-ramped move)."""

    t_end_s: float = 1.0
    rtol: float = 1e-4
    max_step_s: float = math.inf
    start: str = "cold"
    supply_pressure_schedule: tuple | None = None
    journal: str = "free"
    orbit_center_m: tuple[float, float] = (0.0, 0.0)
    orbit_amplitude_m: tuple[float, float] = (0.0, 0.0)
    orbit_frequency_Hz: float = 0.0
    step_from_m: tuple[float, float] = (0.0, 0.0)
    step_to_m: tuple[float, float] = (0.0, 0.0)
    step_time_s: float = 0.0
    step_ramp_s: float = 1e-3
    max_time_s: float = 3600.0  # wall-time budget of the integration (dynamics.step_through)
    max_steps: int = 1_000_000  # its step budget
    # thermal transient (thermal_transient): temperature change aimed at per step [K], first
    # step [s]
    step_K: float = 1.0
    initial_step_s: float = 0.01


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


def load_case(path: str | Path) -> Case:
    """Parse and validate a TOML case file."""
    data = read_toml(path, "config")
    return make_case(data)


def _choice(table, key, section, options, default):
    v = table.get(key, default)
    if v not in options:
        raise ConfigError(f"{section}.{key}: must be one of {', '.join(map(str, options))}, got {v!r}")
    return v


def _int(table, key, section, lo, hi, default=None):
    v = table.get(key, default)
    if v is None:
        raise ConfigError(f"{section}.{key}: required (integer in [{lo}, {hi}])")
    return check_integer(v, f"{section}.{key}", lo, hi)


def _num(table, key, section, lo=-math.inf, hi=math.inf, lo_ok=False, default=None):
    v = table.get(key, default)
    if v is None:
        raise ConfigError(f"{section}.{key}: required")
    return check_number(v, f"{section}.{key}", lo, hi, lo_ok)


def _vector(table, key, section, n, default=None, bound=math.inf):
    v = table.get(key, default)
    if v is None:
        return None
    if not isinstance(v, list) or len(v) != n:
        raise ConfigError(f"{section}.{key}: must be a list of {n} numbers, got {v!r}")
    return tuple(check_number(x, f"{section}.{key}[{i}]", -bound, bound) for i, x in enumerate(v))


# |load| [N] and |moment| [N m] components below this: a thousand times what the largest
# industrial journal bearings carry (about 1 MN)
MAX_LOAD_N = 1e9


def make_case(data: dict) -> Case:
    """Validate a config mapping (as parsed from TOML) into a ``Case``."""
    for sec, table in data.items():
        if sec not in SECTIONS:
            raise ConfigError(f"config: unknown section [{sec}] (admissible: {', '.join(SECTIONS)})")
        if not isinstance(table, dict):
            raise ConfigError(f"config: [{sec}] must be a table")
        keys = SECTIONS[sec]
        for key in table if keys else ():
            if key not in keys:
                raise ConfigError(f"{sec}: unknown key {key!r} (admissible: {', '.join(keys)})")
    for sec in ("bearing", "lubricant", "operating"):
        if sec not in data:
            raise ConfigError(f"config: missing section [{sec}]")
    geometry, inertia = _bearing(data["bearing"])
    lubricant = make_lubricant(data["lubricant"])
    op = data["operating"]
    operating = Operating(
        speed_rpm=_num(op, "speed_rpm", "operating", 1.0, 1e6, lo_ok=True),  # no film below 1 rpm
        load_N=_vector(op, "load_N", "operating", 2, [0.0, 0.0], MAX_LOAD_N),
        moment_Nm=_vector(op, "moment_Nm", "operating", 2, bound=MAX_LOAD_N),
        temperature_C=_num(op, "temperature_C", "operating", -50.0, 300.0, default=40.0),
        sump_pressure_Pa=_num(op, "sump_pressure_Pa", "operating", 0.0, 1e8, lo_ok=True, default=0.0))
    sv = data.get("solver", {})
    d = Solver()
    solver = Solver(
        cavitation=_choice(sv, "cavitation", "solver", CAVITATION_MODELS, d.cavitation),
        n_theta=_int(sv, "n_theta", "solver", 4, 2000, 120 if geometry.kind == "plain" else d.n_theta),
        n_z=_int(sv, "n_z", "solver", 2, 1000, d.n_z),
        cavitation_pressure_Pa=_num(sv, "cavitation_pressure_Pa", "solver", -1e5, lo_ok=True,
                                    default=0.0),
        whirl_ratio=_num(sv, "whirl_ratio", "solver", 0.0, 100.0, default=d.whirl_ratio),
        tol=_num(sv, "tol", "solver", 0.0, 1e-2, default=d.tol),
        max_iter=_int(sv, "max_iter", "solver", 1, 1000, d.max_iter),
        min_film_m=_num(sv, "min_film_m", "solver", 0.0, geometry.clearance_m, lo_ok=True,
                        default=d.min_film_m),
        max_time_s=_num(sv, "max_time_s", "solver", 0.0, 1e6, default=d.max_time_s))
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
        r = data["rotor_fraction"]
        rotor = RotorFraction(
            _num(r, "mass_kg", "rotor_fraction", 0.0, 1e7),
            _num(r, "polar_inertia_kg_m2", "rotor_fraction", 0.0, 1e7, lo_ok=True, default=0.0),
            _num(r, "transverse_inertia_kg_m2", "rotor_fraction", 0.0, 1e7, lo_ok=True, default=0.0))
    if "transient" in data:
        transient = _transient(data["transient"], geometry, supply)
    turbulence = make_turbulence(data.get("turbulence", {}))
    if physics.thermal.film_profile == "layers" and turbulence.model != "laminar":
        # the layers carry laminar velocity profiles and molecular conduction across the film
        raise ConfigError(f"thermal.film_profile: 'layers' is a laminar film model; not with "
                          f"turbulence.model = {turbulence.model!r} (use 'parabolic')")
    return Case(geometry, lubricant, operating, solver, inertia, supply, rotor, transient,
                physics, turbulence)


def _physics(data: dict, op: dict, lubricant: Lubricant, geometry: BearingGeometry) -> Physics:
    """``[model] physics``, ``operating.supply_temperature_C``, ``[thermal]`` and ``[pivot]``."""
    kind = _choice(data.get("model", {}), "physics", "model", PHYSICS, "isothermal")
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
        Ts = _num(op, "supply_temperature_C", "operating", -50.0, 300.0)
        lubricant.viscosity(Ts)
    t, s = data.get("thermal", {}), "thermal"
    d, m = ThermalSettings(), PadMaterial()
    journal, conduction = _journal(t)
    thermal = ThermalSettings(
        reference_temperature_C=_num(t, "reference_temperature_C", s, -100.0, 300.0,
                                     default=d.reference_temperature_C),
        journal_temperature_C=None if journal == "adiabatic" else journal,
        journal_expansion_1_K=_num(t, "journal_expansion_1_K", s, 0.0, 1e-3, lo_ok=True,
                                   default=d.journal_expansion_1_K),
        housing_expansion_1_K=_num(t, "housing_expansion_1_K", s, 0.0, 1e-3, lo_ok=True,
                                   default=d.housing_expansion_1_K),
        pad=PadMaterial(
            youngs_modulus_Pa=_num(t, "pad_E_Pa", s, 1e6, 1e13, default=m.youngs_modulus_Pa),
            poisson=_num(t, "pad_poisson", s, 0.0, 0.5, lo_ok=True, default=m.poisson),
            expansion_1_K=_num(t, "pad_expansion_1_K", s, 0.0, 1e-3, lo_ok=True,
                               default=m.expansion_1_K),
            # from an aerogel's (0.01 W/(m K)) to beyond diamond's
            conductivity_W_mK=_num(t, "pad_conductivity_W_mK", s, 1e-2, 1e4, lo_ok=True,
                                   default=m.conductivity_W_mK),
            back_h_W_m2K=_num(t, "back_h_W_m2K", s, 0.0, 1e6, lo_ok=True, default=m.back_h_W_m2K),
            # solids from a foam's (10 kg/m3) to beyond osmium's (22600 kg/m3)
            density_kg_m3=_num(t, "pad_density_kg_m3", s, 10.0, 1e5, lo_ok=True,
                               default=m.density_kg_m3),
            specific_heat_J_kgK=_num(t, "pad_specific_heat_J_kgK", s, 10.0, 1e5, lo_ok=True,
                                     default=m.specific_heat_J_kgK)),
        relaxation=_num(t, "relaxation", s, 0.0, 1.0, default=d.relaxation),
        tol_K=_num(t, "tol_K", s, 0.0, 10.0, default=d.tol_K),
        max_iter=_int(t, "max_iter", s, 1, 10000, d.max_iter),
        journal_density_kg_m3=_num(t, "journal_density_kg_m3", s, 10.0, 1e5, lo_ok=True,
                                   default=d.journal_density_kg_m3),
        journal_specific_heat_J_kgK=_num(t, "journal_specific_heat_J_kgK", s, 10.0, 1e5,
                                         lo_ok=True, default=d.journal_specific_heat_J_kgK),
        journal_conduction=conduction,
        film_profile=_choice(t, "film_profile", s, FILM_PROFILES, d.film_profile),
        film_layers=_int(t, "film_layers", s, 2, 40, d.film_layers))
    if "film_layers" in t and thermal.film_profile != "layers":
        raise ConfigError("thermal.film_layers: only with thermal.film_profile = 'layers'")
    pivot = make_pivot(data.get("pivot", {}))
    if pivot.kind != "rigid" and geometry.kind != "tilting_pad":
        raise ConfigError(f"pivot.kind: a flexible pivot needs bearing.kind = 'tilting_pad', "
                          f"got {geometry.kind!r}")
    return Physics(kind, Ts, thermal, pivot)


def _journal(t: dict):
    """``[thermal] journal`` and its keys: (fixed temperature or None, JournalConduction or
    None). Without ``journal``, a number in ``journal_temperature_C`` means "fixed"."""
    s = "thermal"
    given = t.get("journal_temperature_C", "adiabatic")
    kind = _choice(t, "journal", s, JOURNALS, "adiabatic" if given == "adiabatic" else "fixed")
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
        if "journal_temperature_C" not in t:
            raise ConfigError("thermal.journal_temperature_C: required with thermal.journal = "
                              "'fixed' (in [-50, 300] C)")
        return check_number(given, "thermal.journal_temperature_C", -50.0, 300.0), None
    if "journal_temperature_C" in t:
        raise ConfigError("thermal.journal_temperature_C: not with thermal.journal = "
                          "'conduction' (the conducting journal's temperature is solved for)")
    if "journal_environment_distance_m" not in t:
        raise ConfigError("thermal.journal_environment_distance_m: required with thermal.journal "
                          "= 'conduction' (d_A of seed eq 5.73, in [1e-6, 1e4) m)")
    # d_A from a micrometre (the end faces then sit at T_env already) to 10 km (the end
    # conduction is then nil: the adiabatic journal)
    return None, JournalConduction(
        environment_distance_m=_num(t, "journal_environment_distance_m", s, 1e-6, 1e4,
                                    lo_ok=True),
        overhang_m=_num(t, "journal_overhang_m", s, 0.0, 10.0, lo_ok=True, default=0.0),
        conductivity_W_mK=_num(t, "journal_conductivity_W_mK", s, 1e-2, 1e4, lo_ok=True,
                               default=STEEL_CONDUCTIVITY_W_MK),
        environment_C=(_num(t, "journal_environment_C", s, -50.0, 300.0)
                       if "journal_environment_C" in t else None),
        shaft_h_W_m2K=_num(t, "journal_shaft_h_W_m2K", s, 0.0, 1e6, lo_ok=True, default=0.0))


def _transient(t: dict, geometry: BearingGeometry, supply: Supply | None) -> TransientSettings:
    s, d = "transient", TransientSettings()
    sched = t.get("supply_pressure_schedule")
    if sched is not None:
        if supply is None:
            raise ConfigError("transient.supply_pressure_schedule: needs a [supply] section")
        ok = (isinstance(sched, list) and len(sched) >= 1
              and all(isinstance(p, list) and len(p) == 2 for p in sched))
        if not ok:
            raise ConfigError("transient.supply_pressure_schedule: must be [[t_s, p_Pa], ...]")
        pts = [(check_number(a, f"{s}.supply_pressure_schedule[{i}][0]", 0.0, lo_ok=True),
                check_number(b, f"{s}.supply_pressure_schedule[{i}][1]", 0.0, 1e8, lo_ok=True))
               for i, (a, b) in enumerate(sched)]
        if any(b[0] <= a[0] for a, b in zip(pts, pts[1:])):
            raise ConfigError("transient.supply_pressure_schedule: times must increase")
        sched = tuple(pts)
    journal = _choice(t, "journal", s, ("free", "orbit", "step"), "free")
    c = geometry.clearance_m
    out = TransientSettings(
        t_end_s=_num(t, "t_end_s", s, 0.0, 1e6, default=d.t_end_s),
        rtol=_num(t, "rtol", s, 1e-10, 0.1, default=d.rtol),
        max_step_s=(_num(t, "max_step_s", s, 0.0) if "max_step_s" in t else d.max_step_s),
        start=_choice(t, "start", s, ("cold", "static"), d.start),
        supply_pressure_schedule=sched, journal=journal,
        orbit_center_m=_vector(t, "orbit_center_m", s, 2, list(d.orbit_center_m)),
        orbit_amplitude_m=_vector(t, "orbit_amplitude_m", s, 2, list(d.orbit_amplitude_m)),
        orbit_frequency_Hz=_num(t, "orbit_frequency_Hz", s, 0.0, 1e6, lo_ok=True, default=0.0),
        step_from_m=_vector(t, "step_from_m", s, 2, list(d.step_from_m)),
        step_to_m=_vector(t, "step_to_m", s, 2, list(d.step_to_m)),
        step_time_s=_num(t, "step_time_s", s, 0.0, lo_ok=True, default=0.0),
        step_ramp_s=_num(t, "step_ramp_s", s, 0.0, default=d.step_ramp_s),
        max_time_s=_num(t, "max_time_s", s, 0.0, 1e7, default=d.max_time_s),
        max_steps=_int(t, "max_steps", s, 1, 10**9, d.max_steps),
        step_K=_num(t, "step_K", s, 0.0, 100.0, default=d.step_K),
        initial_step_s=_num(t, "initial_step_s", s, 0.0, 1e4, default=d.initial_step_s))
    for key in ("orbit_center_m", "orbit_amplitude_m", "step_from_m", "step_to_m"):
        v = getattr(out, key)
        if math.hypot(*v) >= c and key != "orbit_amplitude_m":
            raise ConfigError(f"transient.{key}: must lie inside the clearance circle "
                              f"(|.| < {c:g} m), got {list(v)}")
    if journal == "orbit" and math.hypot(*out.orbit_center_m) + max(map(abs, out.orbit_amplitude_m)) >= c:
        raise ConfigError(f"transient.orbit_amplitude_m: the orbit must stay inside the clearance "
                          f"circle (|center| + amplitude < {c:g} m)")
    return out


def _supply(t: dict, density: float, viscosity: float) -> Supply:
    """``[supply]``; ``density`` [kg/m3] is the default of ``density_kg_m3`` and ``viscosity``
    [Pa s] the oil's at the supply temperature (for the viscous laws)."""
    s = "supply"
    d = _num(t, "orifice_diameter_m", s, 1e-5, 1.0, lo_ok=True)
    cd_law = _choice(t, "orifice_Cd_law", s, ORIFICE_CD_LAWS, "constant")
    if cd_law == "lichtarowicz":
        lo, hi = LICHTAROWICZ_LD
        if "orifice_length_m" not in t:
            raise ConfigError(f"supply.orifice_length_m: required with orifice_Cd_law = "
                              f"'lichtarowicz' (in [{lo * d:g}, {hi * d:g}] m, {lo:g} to {hi:g} "
                              f"orifice diameters)")
        length = check_number(t["orifice_length_m"], "supply.orifice_length_m", 0.0)
        if not lo <= length / d <= hi:
            raise ConfigError(f"supply.orifice_length_m: must be in [{lo * d:g}, {hi * d:g}] m "
                              f"({lo:g} to {hi:g} orifice diameters, the range of the "
                              f"Lichtarowicz correlation), got {length:g}")
        cd = _num(t, "orifice_Cd", s, 1e-4, 1.0, lo_ok=True, default=lichtarowicz_cd_u(length / d))
    else:
        if "orifice_length_m" in t:
            raise ConfigError("supply.orifice_length_m: only with orifice_Cd_law = 'lichtarowicz'")
        length, cd = 0.0, _num(t, "orifice_Cd", s, 1e-4, 1.0, lo_ok=True, default=0.61)
    leak_law = _choice(t, "leakage_law", s, LEAKAGE_LAWS, "orifice")
    if leak_law == "laminar":
        for key in ("leakage_area_m2", "leakage_Cd"):
            if key in t:
                raise ConfigError(f"supply.{key}: not used by leakage_law = 'laminar' (remove it)")
        area = cd_l = 0.0
        conductance = _num(t, "leakage_conductance_m3", s, 0.0, 1e-6)
    else:
        if "leakage_conductance_m3" in t:
            raise ConfigError("supply.leakage_conductance_m3: only with leakage_law = 'laminar'")
        # a discharge coefficient below 1e-4 is no orifice (the bundled sump leakage: 0.0178)
        area, cd_l = (_num(t, "leakage_area_m2", s, 1e-12, 1.0, lo_ok=True),
                      _num(t, "leakage_Cd", s, 1e-4, 1.0, lo_ok=True))
        conductance = 0.0
    return Supply(
        supply_pressure_Pa=_num(t, "supply_pressure_Pa", s, 0.0, 1e8, lo_ok=True),
        orifice_diameter_m=d,
        orifice_Cd=cd,
        leakage_area_m2=area,
        leakage_Cd=cd_l,
        sump_volume_m3=_num(t, "sump_volume_m3", s, 0.0, 1.0),
        bulk_modulus_Pa=_num(t, "bulk_modulus_Pa", s, 1e3, 1e11, default=1.4e9),
        density_kg_m3=_num(t, "density_kg_m3", s, 100.0, 3000.0, default=density),
        orifices_per_sump=_int(t, "orifices_per_sump", s, 1, 100, 1),
        smoothing_Pa=_num(t, "smoothing_Pa", s, 0.0, 1e4, default=100.0),
        orifice_Cd_law=cd_law, orifice_length_m=length, leakage_law=leak_law,
        leakage_conductance_m3=conductance, viscosity_Pa_s=viscosity)


def _bearing(b: dict):
    s = "bearing"
    kind = _choice(b, "kind", s, KINDS, "tilting_pad")
    # physical bounds: a bearing from a millimetre to 10 m, a clearance above 0.1 um (below
    # it the film is thinner than a polished surface's roughness)
    R = _num(b, "journal_radius_m", s, 1e-3, 10.0, lo_ok=True)
    L = _num(b, "length_m", s, 1e-3, 10.0, lo_ok=True)
    Cb = _num(b, "bearing_clearance_m", s, 1e-7, 0.05 * R, lo_ok=True)
    if kind == "plain":
        for key in ("n_pads", "preload", "pad_clearance_m", "pad_arc_deg", "pivot_offset",
                    "pivot_angles_deg", "pivot", "pad_thickness_m", "pad_inertia_kg_m2", "load_on"):
            if key in b:
                raise ConfigError(f"bearing.{key}: not used by kind = 'plain' (remove it)")
        feed = _choice(b, "feed", s, ("groove", "sides"), "groove")
        groove = math.radians(_num(b, "groove_angle_deg", s, -360.0, 360.0, lo_ok=True, default=90.0))
        return build_geometry("plain", R, L, Cb, groove=groove if feed == "groove" else None), None
    for key in ("groove_angle_deg", "feed"):
        if key in b:
            raise ConfigError(f"bearing.{key}: only for kind = 'plain'")
    n = _int(b, "n_pads", s, 1, 64)
    if "preload" in b and "pad_clearance_m" in b:
        raise ConfigError("bearing: give preload or pad_clearance_m, not both")
    if "pad_clearance_m" in b:
        Cp = _num(b, "pad_clearance_m", s, 0.0, 0.05 * R)
        if Cp < Cb:
            raise ConfigError(f"bearing.pad_clearance_m: must be >= bearing_clearance_m = {Cb:g} "
                              f"(preload in [0, 1)), got {Cp:g}")
    else:
        m = _num(b, "preload", s, 0.0, 1.0, lo_ok=True, default=0.0)
        Cp = Cb / (1.0 - m)
    if "pad_arc_deg" not in b:
        raise ConfigError(f"bearing.pad_arc_deg: required (in [1, {360.0 / n:g}] for {n} pads)")
    # below a degree a pad is no bearing surface (and its FEM mesh degenerates)
    arc = _num(b, "pad_arc_deg", s, 1.0, lo_ok=True)
    if arc > 360.0 / n + 1e-9:
        raise ConfigError(f"bearing.pad_arc_deg: {n} pads of {arc:g} deg overlap (max {360 / n:g})")
    offset = _num(b, "pivot_offset", s, 0.0, 1.0, default=0.5)
    load_on = _choice(b, "load_on", s, ("pivot", "between"), "pivot")
    pivots = _vector(b, "pivot_angles_deg", s, n)
    if pivots is not None:
        order = np.sort(np.mod(pivots, 360.0))
        gaps = np.diff(np.r_[order, order[0] + 360.0])
        if gaps.min() < arc - 1e-9:
            raise ConfigError(f"bearing.pivot_angles_deg: pads of {arc:g} deg overlap "
                              f"(pivots only {gaps.min():g} deg apart)")
        pivots = np.radians(pivots)
    t = _num(b, "pad_thickness_m", s, 0.0, R, lo_ok=True, default=0.0)
    if 0 < t < 1e-3:  # thinner is a foil, not a pad (and its FEM mesh degenerates)
        raise ConfigError(f"bearing.pad_thickness_m: must be 0 (not given) or in [0.001, {R:g}) m, "
                          f"got {t!r}")
    pivot = _choice(b, "pivot", s, ("rocker", "spherical"), "rocker")
    inertia = _vector(b, "pad_inertia_kg_m2", s, 2)
    if inertia is not None and min(inertia) < 0:
        raise ConfigError(f"bearing.pad_inertia_kg_m2: must be >= 0, got {list(inertia)}")
    geo = build_geometry(kind, R, L, Cb, n_pads=n, pad_clearance=Cp, pad_arc=math.radians(arc),
                         pivot_offset=offset, pivots=pivots, load_on=load_on, pad_thickness=t,
                         pitching=pivot == "spherical")
    return geo, inertia
