"""Static solve of a bearing case: equilibrium, performance figures, K and C, as one result.

Two modes: ``solve_static`` (given load and optional moments -> journal position, misalignment
and pad angles) and ``solve_at_position`` (given journal position -> pad angles and the load
the film carries). Both return a ``StaticResult``; units are SI and stated in field names. With a ``[supply]``
section the sump pressures are unknowns too, and the result carries the supply (orifice) and
sump-leakage flows: at equilibrium ``supply = sump leakage + pad side leakage``.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass, field, fields
from typing import TYPE_CHECKING

import numpy as np

from tpjb.budget import time_budget
from tpjb.errors import EquilibriumError
from tpjb.fullmodel.film.bearing import Bearing, MeshSettings
from tpjb.fullmodel.film.coefficients import dynamic_coefficients
from tpjb.fullmodel.film.equilibrium import (
    Equilibrium, free_coordinates, initial_tilts, solve_equilibrium,
)
from tpjb.fullmodel.film.geometry import N_JOURNAL
from tpjb.fullmodel.film.supply import SumpNetwork
from tpjb.fullmodel.film.pivot import radial_pad_loads
from .config import Case
from .resources import check_mesh_memory
from .selfcheck import check_static

if TYPE_CHECKING:  # the thermal solver loads only for a coupled case (``_equilibrium``)
    from tpjb.fullmodel.thermal.tehd import CoupledState


@dataclass
class PadResult:
    """Per-pad figures (flows positive in the direction named: into the leading edge, out of
    the trailing edge and out of each side)."""

    pivot_deg: float
    tilt_rad: float
    pitch_rad: float
    min_film_m: float
    max_pressure_Pa: float
    flow_in_m3_s: float
    flow_out_m3_s: float
    flow_left_m3_s: float
    flow_right_m3_s: float
    tilt_moment_Nm: float
    pitch_moment_Nm: float
    power_loss_W: float


@dataclass
class StaticResult:
    """Static solution. Angles in degrees where the name says so, else radians."""

    eccentricity_ratio: float
    attitude_angle_deg: float | None
    journal_position_m: list[float]
    misalignment_rad: list[float]
    min_film_thickness_m: float
    max_pressure_Pa: float
    pad_tilt_rad: list[float]
    pad_pitch_rad: list[float]
    power_loss_W: float
    friction_torque_Nm: float
    flow_in_m3_s: float
    flow_out_m3_s: float
    flow_side_m3_s: float
    load_N: list[float]
    moment_Nm: list[float]
    stiffness_N_m: list[list[float]]
    damping_N_s_m: list[list[float]]
    whirl_rad_s: float
    viscosity_Pa_s: float
    speed_rpm: float
    cavitation: str
    iterations: int
    residual: float
    solve_time_s: float
    pads: list[PadResult]
    supply_pressure_Pa: float | None = None
    sump_pressure_Pa: list[float] | None = None
    sump_oil_fraction: list[float] | None = None
    sump_orifice_flow_m3_s: list[float] | None = None
    sump_leakage_flow_m3_s: list[float] | None = None
    supply_flow_m3_s: float | None = None
    leakage_flow_m3_s: float | None = None
    # coupled physics (see tehd); None for an isothermal film on rigid solids
    physics: str = "isothermal"
    supply_temperature_C: float | None = None
    max_pad_temperature_C: float | None = None
    max_pad_temperature_at: dict | None = None  # pad (1-based), theta_deg, z_m
    max_film_temperature_C: float | None = None
    outlet_temperature_C: list[float] | None = None  # per pad, flow-weighted at the trailing edge
    # the oil leaving the bearing, mixed (sides and sump leakage): the supply temperature plus
    # the heat the oil carries over rho cp (at the supply temperature) times the fresh flow
    drain_temperature_C: float | None = None
    inlet_temperature_C: list[float] | None = None   # per pad: its feeding sump (eq 5.7)
    journal_temperature_C: float | None = None
    effective_clearance_m: float | None = None       # bearing clearance of the deformed pads
    effective_pad_clearance_m: float | None = None
    effective_preload: float | None = None
    pad_effective_clearance_m: list[float] | None = None
    journal_growth_m: float | None = None
    pivot_deflection_m: list[float] | None = None
    heat_balance_W: dict | None = None  # dissipation, convected by the oil, into pads, journal
    outer_iterations: int | None = None
    warnings: list[str] = field(default_factory=list)  # converged, but physically implausible
    equilibrium: Equilibrium | None = field(default=None, repr=False, compare=False)
    bearing: Bearing | None = field(default=None, repr=False, compare=False)
    coupled: CoupledState | None = field(default=None, repr=False, compare=False)

    def to_dict(self) -> dict:
        d = {f.name: getattr(self, f.name) for f in fields(self)
             if f.name not in ("equilibrium", "bearing", "pads", "coupled")}
        d["pads"] = [asdict(p) for p in self.pads]
        return d

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2)


def build_bearing(case: Case) -> Bearing:
    s = case.solver
    check_mesh_memory(len(case.geometry.pads), s.n_theta, s.n_z)
    return Bearing(case.geometry, case.viscosity, case.operating.omega,
                   mesh=MeshSettings(s.n_theta, s.n_z), sump_pressure=case.operating.sump_pressure_Pa,
                   cavitation=s.cavitation, cavitation_pressure=s.cavitation_pressure_Pa,
                   pad_inertia=case.pad_inertia_kg_m2,
                   density=float(case.lubricant.density(case.film_reference_C)),
                   turbulence=case.turbulence)


def _equilibrium(case: Case, bearing: Bearing, applied, coords0, free, progress=None):
    """The static equilibrium at the case's physics: (bearing with its fields, equilibrium,
    coupled state or None)."""
    kw = dict(**_supply_args(case, bearing), tol=case.solver.tol, max_iter=case.solver.max_iter)
    if not case.physics.coupled:
        return bearing, solve_equilibrium(bearing, applied, coords0, free, **kw), None
    from tpjb.fullmodel.thermal.tehd import solve_coupled

    st = solve_coupled(bearing, applied, coords0, free, case.physics, case.lubricant,
                       case.operating.temperature_C, progress=progress, **kw)
    return st.bearing, st.equilibrium, st


def solve_static(case: Case, progress=None) -> StaticResult:
    """Journal position (and misalignment when moments are given) and pad angles under load.

    ``progress(iteration, dT_K, dm_m)``: called after each outer iteration of a coupled
    (thermal, elastic or flexible-pivot) solve."""
    t0 = time.perf_counter()
    op = case.operating
    bearing = build_bearing(case)
    misaligned = op.moment_Nm is not None
    applied = np.zeros(bearing.n_coords)
    applied[:2] = op.load_N
    if misaligned:
        applied[2:4] = op.moment_Nm
    free = free_coordinates(bearing, True, misaligned)
    with time_budget(case.solver.max_time_s):
        bearing, eq, st = _equilibrium(case, bearing, applied, np.zeros(bearing.n_coords), free,
                                       progress)
    check_static(bearing, eq, applied, st and st.heat)
    return _result(case, bearing, eq, misaligned, t0, st)


def _supply_args(case: Case, bearing: Bearing) -> dict:
    if case.supply is None:
        return {}
    return {"network": SumpNetwork(bearing, case.supply),
            "p_supply": case.supply.supply_pressure_Pa}


def solve_at_position(case: Case, position_m, misalignment_rad=(0.0, 0.0)) -> StaticResult:
    """Pads in equilibrium around a journal held at ``position_m`` [m]; returns the load
    (minus the film force) needed to hold it there."""
    t0 = time.perf_counter()
    bearing = build_bearing(case)
    coords = np.zeros(bearing.n_coords)
    coords[:2] = position_m
    coords[2:4] = misalignment_rad
    coords = initial_tilts(bearing, coords)
    if bearing.min_film(coords) <= 0:
        raise EquilibriumError(f"journal position {list(position_m)} m lies outside the film", 0.0)
    free = free_coordinates(bearing, False, False)
    with time_budget(case.solver.max_time_s):
        bearing, eq, st = _equilibrium(case, bearing, np.zeros(bearing.n_coords), coords, free)
    check_static(bearing, eq, np.zeros(bearing.n_coords), st and st.heat)
    return _result(case, bearing, eq, any(misalignment_rad), t0, st)


def _result(case, bearing, eq, misaligned, t0, st=None) -> StaticResult:
    g, op = case.geometry, case.operating
    hmin = min(s.min_film_m for s in eq.films)
    if hmin < case.solver.min_film_m:
        worst = int(np.argmin([s.min_film_m for s in eq.films]))
        raise EquilibriumError(
            f"no equilibrium with a film above solver.min_film_m = {case.solver.min_film_m:g} m: "
            f"the journal touches pad {worst + 1} (h_min = {hmin:.3g} m)", hmin)
    whirl = case.solver.whirl_ratio * op.omega
    pivot = case.physics.pivot
    kp = None if pivot.kind == "rigid" else \
        np.asarray(pivot.stiffness(np.maximum(radial_pad_loads(bearing, eq.films), 0.0))) * np.ones(len(eq.films))
    K, C = dynamic_coefficients(bearing, eq, whirl, 4 if misaligned else 2, kp)
    x = eq.coords
    load = -eq.film_force[:2]
    e = math.hypot(x[0], x[1])
    attitude = None
    if np.linalg.norm(load) > 0 and e > 0:
        a = math.atan2(x[1], x[0]) - math.atan2(load[1], load[0])
        attitude = math.degrees((a + math.pi) % (2 * math.pi) - math.pi)
    pads = []
    for i, (p, s) in enumerate(zip(g.pads, eq.films)):
        Q = s.generalized_force
        pads.append(PadResult(
            math.degrees(p.pivot_rad), float(x[N_JOURNAL + 2 * i]), float(x[N_JOURNAL + 2 * i + 1]),
            s.min_film_m, s.max_pressure_Pa, s.flow_in_m3_s, s.flow_out_m3_s, s.flow_left_m3_s,
            s.flow_right_m3_s, float(Q[4]), float(Q[5]), s.power_loss_W))
    return StaticResult(
        eccentricity_ratio=e / g.clearance_m, attitude_angle_deg=attitude,
        journal_position_m=[float(x[0]), float(x[1])], misalignment_rad=[float(x[2]), float(x[3])],
        min_film_thickness_m=hmin, max_pressure_Pa=max(s.max_pressure_Pa for s in eq.films),
        pad_tilt_rad=[p.tilt_rad for p in pads], pad_pitch_rad=[p.pitch_rad for p in pads],
        power_loss_W=sum(s.power_loss_W for s in eq.films),
        friction_torque_Nm=sum(s.friction_torque_Nm for s in eq.films),
        flow_in_m3_s=sum(s.flow_in_m3_s for s in eq.films),
        flow_out_m3_s=sum(s.flow_out_m3_s for s in eq.films),
        flow_side_m3_s=sum(s.flow_left_m3_s + s.flow_right_m3_s for s in eq.films),
        load_N=[float(v) for v in load], moment_Nm=[float(v) for v in -eq.film_force[2:4]],
        stiffness_N_m=K.tolist(), damping_N_s_m=C.tolist(), whirl_rad_s=whirl,
        viscosity_Pa_s=case.viscosity, speed_rpm=op.speed_rpm, cavitation=case.solver.cavitation,
        iterations=eq.iterations, residual=eq.residual, solve_time_s=time.perf_counter() - t0,
        pads=pads, equilibrium=eq, bearing=bearing, coupled=st, **_sump_fields(case, eq),
        **_coupled_fields(case, bearing, st),
        warnings=plausibility_warnings(max(s.max_pressure_Pa for s in eq.films), hmin,
                                       g.clearance_m) + _unloaded_warning(eq))


def _unloaded_warning(eq) -> list:
    """A pad left with no film pressure (no loaded equilibrium: ``equilibrium.settle_pads``)
    has no stiffness of its own to hold its tilt, so in service it may flutter."""
    if not eq.unloaded:
        return []
    names = ", ".join(str(i + 1) for i in eq.unloaded)
    which = f"pads {names} carry" if len(eq.unloaded) > 1 else f"pad {names} carries"
    return [f"{which} no film pressure (no loaded equilibrium at this position): such a pad "
            "has no film stiffness to hold its tilt and may flutter"]


# Tin babbitt (ASTM B23 grade 2, the usual pad lining) yields in compression at 42.0 MPa at
# 20 C and 20.6 MPa at 100 C (the standard's table of yield points): a film pressure above the
# cold value would deform the lining plastically, which the model does not include.
BABBITT_YIELD_PA = 42.0e6
# A film thinner than this fraction of the bearing clearance is as thin as the surface
# roughness, misalignment and thermal distortion the model leaves out.
MIN_FILM_FRACTION = 0.05


def plausibility_warnings(max_pressure_Pa: float, min_film_m: float, clearance_m: float) -> list:
    """Warnings for a converged answer the bearing could not deliver (see the constants)."""
    out = []
    if max_pressure_Pa > BABBITT_YIELD_PA:
        out.append(f"peak film pressure {max_pressure_Pa / 1e6:.4g} MPa is above the compressive "
                   f"yield point of tin babbitt ({BABBITT_YIELD_PA / 1e6:g} MPa at 20 C, ASTM B23 "
                   "grade 2): the pad lining would deform plastically, which is not modelled")
    if min_film_m < MIN_FILM_FRACTION * clearance_m:
        out.append(f"minimum film {min_film_m * 1e6:.3g} um is below {100 * MIN_FILM_FRACTION:g} "
                   f"% of the bearing clearance ({clearance_m * 1e6:.3g} um): roughness, "
                   "misalignment and distortion of that size are not modelled")
    return out


def _coupled_fields(case: Case, bearing: Bearing, st: CoupledState | None) -> dict:
    if st is None:
        return {}
    from tpjb.fullmodel.thermal.tehd import effective_clearance, max_pad_temperature, pad_model

    grids = [f.grid for f in bearing.films]
    cb, cp = effective_clearance(grids, st.deformation_m)
    out = dict(physics=case.physics.physics, outer_iterations=st.iterations,
               effective_clearance_m=float(cb.mean()), effective_pad_clearance_m=float(cp.mean()),
               effective_preload=float(1 - cb.mean() / cp.mean()),
               pad_effective_clearance_m=cb.tolist(), journal_growth_m=st.journal_growth_m,
               pivot_deflection_m=st.pivot_deflection_m.tolist())
    h = st.heat
    if h is None:
        return out
    Ts = case.physics.supply_temperature_C
    T, k, th, z = max_pad_temperature(pad_model(bearing, case.physics.thermal.pad), grids, h, Ts)
    out.update(
        supply_temperature_C=Ts, max_pad_temperature_C=T,
        max_pad_temperature_at={"pad": k + 1, "theta_deg": th, "z_m": z},
        max_film_temperature_C=max(float(p.film_C.max()) for p in h.pads),
        outlet_temperature_C=[p.outlet_C for p in h.pads],
        drain_temperature_C=_drain_temperature(case.lubricant, Ts, h),
        inlet_temperature_C=[p.inlet_C for p in h.pads], journal_temperature_C=h.journal_C,
        heat_balance_W={"dissipation": h.dissipation_W, "convected_by_oil": h.convected_W,
                        "into_pads": h.pad_heat_W, "into_journal": h.journal_heat_W})
    return out


def _drain_temperature(lubricant, Ts: float, heat) -> float | None:
    """Mixed-cup temperature of the oil leaving the bearing [C]: in steady state the fresh oil
    leaves, carrying the films' convected heat (``heat_balance.BearingHeat``)."""
    fresh = float(heat.fresh_flow_m3_s.sum())
    if fresh <= 0.0:
        return None
    return Ts + heat.convected_W / (float(lubricant.density(Ts) * lubricant.specific_heat(Ts))
                                    * fresh)


def _sump_fields(case: Case, eq: Equilibrium) -> dict:
    if eq.sump_flows is None:
        return {}
    f = eq.sump_flows
    return dict(supply_pressure_Pa=case.supply.supply_pressure_Pa,
                sump_pressure_Pa=f.pressure.tolist(),
                sump_oil_fraction=f.oil_fraction.tolist(),
                sump_orifice_flow_m3_s=f.orifice.tolist(), sump_leakage_flow_m3_s=f.leakage.tolist(),
                supply_flow_m3_s=float(f.orifice.sum()), leakage_flow_m3_s=float(f.leakage.sum()))
