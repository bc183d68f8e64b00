"""Cold-start thermal transient (fullmodel.thermal_transient): heat capacity of the pad FE
model, the lumped journal's exponential approach, energy conservation in time, the end state
equal to the static TEHD solution, and its input checks."""

import copy
import math
import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from tpjb.errors import ConfigError
from tpjb.fullmodel import make_case, solve_static
from tpjb.fullmodel.film.geometry import build_geometry
from tpjb.fullmodel.film.reynolds import PadGrid
from tpjb.fullmodel.thermal.pad_fem import PadFEM, PadMesh
from tpjb.fullmodel.thermal.settings import PadMaterial
from tpjb.fullmodel.transient import simulate_case
from conftest import transient_cli

RIG = tomllib.loads((Path(__file__).resolve().parents[1] / "examples"
                     / "test_rig_tehd.toml").read_text())


def rig(physics="tehd", t_end=3600.0, **sections):
    """The test-rig TEHD case on a coarse film mesh, with a [transient] from cold."""
    d = copy.deepcopy(RIG)
    d["model"]["physics"] = physics
    d["solver"].update(n_theta=12, n_z=4)
    d["transient"] = {"t_end_s": t_end, "start": "cold"}
    for sec, upd in sections.items():
        d.setdefault(sec, {}).update(upd)
    return d


@pytest.fixture(scope="module")
def settled():
    case = make_case(rig())
    return case, simulate_case(case), solve_static(case)


def test_pad_capacity_is_rho_cp_v_and_its_slowest_mode_the_lumped_cooling():
    """A pad of very high conductivity (Biot number h t / k ~ 1e-4) is one lump: its capacity
    matrix sums to rho cp V of the annular sector and its slowest thermal mode (uniform)
    cools through the convecting faces at the rate h A / (rho cp V)."""
    geo = build_geometry("tilting_pad", 0.07, 0.056, 1.24e-4, n_pads=5, pad_clearance=1.94e-4,
                         pad_arc=math.radians(56.3), pad_thickness=0.019)
    grid = PadGrid(geo.pads[0], 0.07, 0.056, 1.24e-4, 8, 4)
    mat = PadMaterial(conductivity_W_mK=1e4)
    fem = PadFEM(grid, 0.019, mat, PadMesh(n_phi=4, n_r=1, n_z=4))
    rf, rb = fem.face_radius_m, fem.back_radius_m
    volume = 0.5 * math.radians(56.3) * (rb ** 2 - rf ** 2) * 0.056
    rc = mat.density_kg_m3 * mat.specific_heat_J_kgK
    c = fem.condensed
    # exact but for the quadratic elements' arc, 14 deg per element here (error ~ angle^4)
    assert abs(c.node_capacity_J_K.sum() / (rc * volume) - 1) < 1e-4
    lumped = mat.back_h_W_m2K * fem.convective_area_m2 / (rc * volume)
    biot = mat.back_h_W_m2K * 0.019 / mat.conductivity_W_mK
    assert abs(c.mode_rate_1_s[0] / lumped - 1) < 3 * biot
    # conduction modes are faster than MODE_MIN_TIME_S here (quasi-static), so the uniform
    # one is the only state, C-normalised: phi = 1 / sqrt(rho cp V)
    assert c.mode_rate_1_s.size == 1
    phi = c.mode_temperature[:, 0]
    assert abs(phi @ fem.capacity_matrix @ phi - 1) < 1e-9
    np.testing.assert_allclose(np.abs(phi) * math.sqrt(rc * volume), 1.0, atol=1e-3)


def test_lumped_journal_approaches_the_static_temperature_exponentially():
    """Pads without thickness (adiabatic faces, no state) and rigid solids: the journal is
    the only heat store, ``C_j T_j' = Q_j(T_j)``. Its gap to the static (adiabatic)
    temperature decays as exp(-t / tau), tau = C_j / (-dQ_j/dT_j), the slope taken from two
    static solves with the journal held 0.5 K either side of it (films, viscosity and
    equilibrium included: the linearisation of the same quasi-static model)."""
    d = rig("thd", t_end=600.0, bearing={"pad_thickness_m": 0.0}, transient={"step_K": 0.2})
    case = make_case(d)
    T_inf = solve_static(case).journal_temperature_C
    q = []
    for dT in (-0.5, 0.5):
        dd = copy.deepcopy(d)
        dd.setdefault("thermal", {})["journal_temperature_C"] = T_inf + dT
        q.append(solve_static(make_case(dd)).heat_balance_W["into_journal"])
    g = -(q[1] - q[0]) / 1.0
    th = case.physics.thermal
    C_j = th.journal_density_kg_m3 * th.journal_specific_heat_J_kgK * math.pi * 0.07 ** 2 * 0.056
    tau = C_j / g
    r = simulate_case(case)
    assert r.status == "ok" and r.n_states == 1
    gap = T_inf - r.journal_temperature_C
    # the decay while steps follow step_K (below it they grow by doubling, which settles the
    # state but no longer resolves the path)
    late = (gap < 12.0) & (gap > 1.5)
    slope = np.polyfit(r.t_s[late], np.log(gap[late]), 1)[0]
    assert late.sum() >= 5
    assert abs(-1 / slope / tau - 1) < 0.02
    assert abs(gap[-1]) < 1e-3 * (T_inf - 40.0)


def test_transient_ends_on_the_static_tehd_solution(settled):
    """After an hour (many pad and journal time constants) the state is the static one: the
    transient's steady equations are the static equations."""
    _, r, st = settled
    assert r.status == "ok"
    h, hs = r.final_heat, st.coupled.heat
    for a, b in zip(h.pads, hs.pads):
        np.testing.assert_allclose(a.film_C, b.film_C, atol=0.01)
        np.testing.assert_allclose(a.pad_face_C, b.pad_face_C, atol=0.01)
    assert abs(r.journal_temperature_C[-1] - st.journal_temperature_C) < 0.01
    assert abs(r.max_pad_temperature_C[-1] - st.max_pad_temperature_C) < 0.01
    assert abs(r.effective_clearance_m[-1] - st.effective_clearance_m) < 1e-8
    assert abs(r.journal_growth_m[-1] - st.journal_growth_m) < 1e-8
    assert abs(r.eccentricity_ratio[-1] - st.eccentricity_ratio) < 1e-3
    # and it started cold: solids at supply, the journal not yet grown
    assert r.journal_temperature_C[0] == 40.0 and r.stored_J[0] < 1e-3 * r.stored_J[-1]
    assert r.journal_growth_m[0] < 0.5 * r.journal_growth_m[-1]
    assert np.all(np.diff(r.t_s) > 0) and np.diff(r.t_s)[-1] > 100 * np.diff(r.t_s)[0]


def test_energy_is_conserved_in_time(settled):
    """Integrated dissipation = heat stored in pads and journal + convected by the oil + lost
    through the pads' back faces, within 1 % (trapezoidal rule over the steps); at every step
    the films' heat balance is exact."""
    _, r, _ = settled
    e = r.energy_balance("trapezoid")
    assert abs(e["relative"]) < 0.01
    assert e["stored_J"] > 0 and e["pad_loss_J"] > 0
    carried = r.convected_W + r.into_pads_W + r.into_journal_W
    np.testing.assert_allclose(carried, r.dissipation_W, rtol=1e-9)
    # at the end no heat is stored any more: what enters the pads leaves through their backs
    assert abs(r.into_pads_W[-1] - r.pad_loss_W[-1]) < 1e-3 * r.into_pads_W[-1]
    assert abs(r.into_journal_W[-1]) < 1e-3 * r.into_pads_W[-1]


def test_cli_runs_the_thermal_transient(tmp_path, capsys):
    code, out = transient_cli(tmp_path, rig(t_end=5.0))
    assert code == 0
    text = capsys.readouterr().out
    assert "journal_temperature_C" in text and "effective_clearance_m" in text
    rows = out.read_text().splitlines()
    assert rows[0].startswith("t_s,max_pad_temperature_C") and len(rows) > 3


@pytest.mark.parametrize("section,upd,field", [
    ("thermal", {"pad_density_kg_m3": -7850.0}, "thermal.pad_density_kg_m3"),
    ("thermal", {"pad_specific_heat_J_kgK": 0.0}, "thermal.pad_specific_heat_J_kgK"),
    ("thermal", {"journal_density_kg_m3": float("nan")}, "thermal.journal_density_kg_m3"),
    ("thermal", {"journal_specific_heat_J_kgK": -1.0}, "thermal.journal_specific_heat_J_kgK"),
    ("transient", {"step_K": 0.0}, "transient.step_K"),
    ("transient", {"initial_step_s": -0.01}, "transient.initial_step_s"),
])
def test_bad_heat_capacity_input_names_the_field(section, upd, field):
    with pytest.raises(ConfigError) as e:
        make_case(rig(**{section: upd}))
    msg = str(e.value)
    assert msg.startswith(field) and "\n" not in msg


def test_thermal_transient_refuses_mechanical_inputs():
    case = make_case(rig(transient={"journal": "orbit", "orbit_amplitude_m": [1e-5, 1e-5]}))
    with pytest.raises(ConfigError, match=r"^transient\.journal: must be 'free'"):
        simulate_case(case)
    with pytest.raises(ConfigError, match=r"^PadMaterial\.density_kg_m3"):
        PadMaterial(density_kg_m3=-1.0)
    bad = replace(case.transient, journal="free", supply_pressure_schedule=((0.0, 1e5),))
    with pytest.raises(ConfigError, match=r"^transient\.supply_pressure_schedule"):
        simulate_case(replace(case, transient=bad))


def test_thermal_transient_keeps_its_steps_at_the_step_budget():
    r = simulate_case(make_case(rig(t_end=600.0, transient={"max_steps": 3})))
    assert r.status.startswith("stopped at the step budget of 3 steps ([transient] max_steps)")
    assert r.t_s.size == 1 + 3 and r.t_s[-1] < 600.0  # the start and three steps


def test_layered_film_transient_conserves_energy_and_ends_on_its_static_solution():
    """The same with the film resolved across its thickness (4 layers): the layer
    temperatures are the transient's film state, and its steady equations are still the
    static ones."""
    case = make_case(rig(thermal={"film_profile": "layers", "film_layers": 4}))
    r, st = simulate_case(case), solve_static(case)
    assert r.status == "ok"
    assert abs(r.energy_balance("trapezoid")["relative"]) < 0.01
    np.testing.assert_allclose(r.convected_W + r.into_pads_W + r.into_journal_W,
                               r.dissipation_W, rtol=1e-9)
    for a, b in zip(r.final_heat.pads, st.coupled.heat.pads):
        np.testing.assert_allclose(a.layers_C, b.layers_C, atol=0.01)
    assert abs(r.max_pad_temperature_C[-1] - st.max_pad_temperature_C) < 0.01
