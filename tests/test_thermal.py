"""Thermal and thermo-elastic physics: energy conservation, limits, mixing, couplings."""

import dataclasses

import numpy as np
import pytest
from conftest import case_dict

from tpjb.fullmodel import make_case, solve_at_position, solve_static
from tpjb.fullmodel.rotor.hot_spot import morton_effect
from tpjb.fullmodel.thermal.tehd import heat_model


def thd_dict(physics="thd", **sections):
    d = case_dict(model={"physics": physics}, **sections)
    d["operating"].pop("temperature_C")
    d["operating"].setdefault("supply_temperature_C", 40.0)
    return d


@pytest.fixture(scope="module")
def thd():
    return solve_static(make_case(thd_dict("thd", thermal={"journal_temperature_C": 60.0})))


def _heat(res, journal_C=None, zero_dissipation=False):
    case_b, eq = res.bearing, res.equilibrium
    films = eq.films
    if zero_dissipation:
        films = [dataclasses.replace(s, dissipation_W=np.zeros_like(s.dissipation_W)) for s in films]
    case = make_case(thd_dict())
    return heat_model(case_b, case.physics.thermal, case.lubricant, 40.0).solve(films,
                                                                                     journal_C)


def test_friction_power_goes_into_oil_pads_and_journal(thd):
    """Global energy balance: friction power (torque x speed) = heat carried off by the oil +
    heat into the pads + heat into the journal (held at 60 C, so it takes heat too)."""
    hb = thd.heat_balance_W
    carried = hb["convected_by_oil"] + hb["into_pads"] + hb["into_journal"]
    assert abs(hb["into_pads"]) > 0.003 * hb["dissipation"]  # h = 50 W/m2K: pads near adiabatic
    assert abs(hb["into_journal"]) > 0.005 * hb["dissipation"]
    assert abs(carried - hb["dissipation"]) < 1e-9 * hb["dissipation"]  # the discrete balance
    assert abs(carried / thd.power_loss_W - 1) < 0.01


def test_without_dissipation_everything_stays_at_the_supply_temperature(thd):
    h = _heat(thd, journal_C=40.0, zero_dissipation=True)
    for p in h.pads:
        np.testing.assert_allclose(p.film_C, 40.0, atol=1e-9)
        np.testing.assert_allclose(p.pad_face_C, 40.0, atol=1e-9)
    np.testing.assert_allclose(h.sump_C, 40.0, atol=1e-9)
    h = _heat(thd, journal_C=None, zero_dissipation=True)  # adiabatic journal: also 40 C
    assert abs(h.journal_C - 40.0) < 1e-9


def test_sump_mixing_is_the_flow_weighted_temperature(thd):
    """Eq 5.7 with a fixed sump pressure: the fresh oil is what the pad draws beyond the hot
    oil it receives from the pad before it."""
    h = thd.coupled.heat
    films = thd.equilibrium.films
    from tpjb.fullmodel.film.supply import upstream_pads

    up = upstream_pads(thd.bearing.geometry)
    for s in range(len(films)):
        q_hot = films[up[s]].flow_out_m3_s
        q_in = films[s].flow_in_m3_s
        T_out = h.pads[up[s]].outlet_C
        expected = (q_hot * T_out + (q_in - q_hot) * 40.0) / q_in
        assert abs(h.sump_C[s] - expected) < 0.02  # reverse-flow faces at the edges aside


def test_thd_reduces_to_isothermal_for_a_temperature_independent_oil():
    lub = {"viscosity_Pa_s": 0.02, "density_kg_m3": 860.0}
    iso = case_dict(lubricant=lub)
    for k in ("nu40_cSt", "nu100_cSt"):
        iso["lubricant"].pop(k)
    thd = thd_dict("thd", lubricant=lub)
    for k in ("nu40_cSt", "nu100_cSt"):
        thd["lubricant"].pop(k)
    a, b = solve_static(make_case(iso)), solve_static(make_case(thd))
    assert b.max_pad_temperature_C > 45.0  # the thermal solve did heat up
    np.testing.assert_allclose(b.journal_position_m, a.journal_position_m, rtol=1e-7, atol=1e-12)
    assert abs(b.power_loss_W / a.power_loss_W - 1) < 1e-7
    assert abs(b.flow_in_m3_s / a.flow_in_m3_s - 1) < 1e-7


def test_thd_runs_hotter_at_speed_and_heats_toward_the_trailing_edge():
    r8 = solve_static(make_case(thd_dict()))
    r16 = solve_static(make_case(thd_dict(operating={"speed_rpm": 16000.0})))
    assert r16.max_pad_temperature_C > r8.max_pad_temperature_C + 5
    # the loaded pad (on the load line, pad 1) is the hottest and heats from inlet to outlet
    loaded = int(np.argmax([p.film_C.max() for p in r8.coupled.heat.pads]))
    assert r8.pads[loaded].max_pressure_Pa == max(p.max_pressure_Pa for p in r8.pads)
    mid = r8.coupled.heat.pads[loaded].film_C.mean(axis=1)
    assert mid[-1] > mid[0] + 5


def test_film_temperature_converges_under_mesh_refinement():
    T = [solve_static(make_case(thd_dict(solver={"n_theta": 15 * k, "n_z": 6 * k}))
                      ).max_film_temperature_C for k in (1, 2, 4)]
    assert abs(T[2] - T[1]) < 0.6 * abs(T[1] - T[0])
    assert abs(T[2] - T[1]) < 1.0


def test_flexible_pivot_in_series_lowers_the_stiffness_to_the_static_value():
    """K of the reduction (pad DOF + pivot deflection) at a slow whirl, with massless pads,
    equals the static load-displacement slope with the pivot in the loop."""
    k = 2e8
    base = case_dict(pivot={"kind": "linear", "stiffness_N_m": k},
                     bearing={"pad_inertia_kg_m2": [0.0, 0.0]}, solver={"whirl_ratio": 1e-4})
    rigid = case_dict(bearing={"pad_inertia_kg_m2": [0.0, 0.0]}, solver={"whirl_ratio": 1e-4})
    y0, dy = -0.3 * 7e-5, 2e-7
    res = solve_at_position(make_case(base), (0.0, y0))
    Kyy = res.stiffness_N_m[1][1]
    up = solve_at_position(make_case(base), (0.0, y0 + dy)).load_N[1]
    dn = solve_at_position(make_case(base), (0.0, y0 - dy)).load_N[1]
    assert abs(Kyy / ((up - dn) / (2 * dy)) - 1) < 2e-3
    Kr = solve_at_position(make_case(rigid), (0.0, y0)).stiffness_N_m[1][1]
    assert Kyy < Kr
    # loaded pad in series: 1/K ~ 1/K_rigid + 1/k for the pad on the load line
    assert abs(1 / Kyy - (1 / Kr + 1 / k)) < 0.2 / k


def test_morton_hot_spot_grows_with_the_orbit(thd):
    case = make_case(thd_dict("thd", thermal={"journal_temperature_C": 60.0}))
    a = morton_effect(case, thd, (1e-6, 1e-6), n_phases=16)
    b = morton_effect(case, thd, (2e-6, 2e-6), n_phases=16)
    assert a.hot_spot_dT_K > 0
    assert abs(b.hot_spot_dT_K / a.hot_spot_dT_K - 2) < 0.05  # linear for small orbits
    assert b.bow_moment_Nm == pytest.approx(2.1e11 * 1.23e-5 * np.pi * 0.07**4 / 4
                                            * b.hot_spot_dT_K / 0.14)


def test_turbulent_films_switch_on_above_the_taylor_number_at_the_rig_top_speed():
    """At 20000 rpm the rig's film Reynolds number passes 41.3 sqrt(R/C) = 981 (Cb = 0.124 mm):
    the turbulent film dissipates more and runs hotter; energy still balances."""
    d = thd_dict("thd", operating={"speed_rpm": 20000.0},
                 bearing={"bearing_clearance_m": 1.24e-4, "preload": 0.36})
    lam = solve_static(make_case(d))
    d["turbulence"] = {"model": "ng_pan"}
    turb = solve_static(make_case(d))
    s = turb.equilibrium.films[0]
    assert np.max(s.shear_factor) > 1.0  # part of the loaded pad is past the transition
    assert turb.power_loss_W > 1.02 * lam.power_loss_W
    assert turb.max_pad_temperature_C > lam.max_pad_temperature_C
    hb = turb.heat_balance_W
    assert abs(hb["convected_by_oil"] + hb["into_pads"] + hb["into_journal"]
               - turb.power_loss_W) < 0.01 * turb.power_loss_W


def test_tehd_with_supply_sumps_mixes_orifice_oil_and_balances_mass_and_energy():
    """A sump-fed TEHD case (the sump pressures are unknowns too): every sump balances its
    flows, its temperature is the mix of orifice oil and the upstream pad's hot outflow
    (eq 5.7), and the friction power leaves with the oil, pads and journal."""
    supply = {"supply_pressure_Pa": 0.8e5, "orifice_diameter_m": 0.0045, "leakage_area_m2": 2e-4,
              "leakage_Cd": 0.0178, "sump_volume_m3": 5e-5}
    d = thd_dict("tehd", supply=supply, bearing={"bearing_clearance_m": 1.24e-4, "preload": 0.36},
                 operating={"supply_temperature_C": 60.0})
    r = solve_static(make_case(d))
    flows = r.equilibrium.sump_flows
    assert np.abs(flows.net).max() < 1e-9 * flows.orifice.sum()
    from tpjb.fullmodel.film.supply import upstream_pads

    h, films = r.coupled.heat, r.equilibrium.films
    for s, j in enumerate(upstream_pads(r.bearing.geometry)):
        hot = films[j].flow_out_m3_s
        mix = (flows.orifice[s] * 60.0 + hot * h.pads[j].outlet_C) / (flows.orifice[s] + hot)
        assert abs(h.sump_C[s] - mix) < 0.05
    hb = r.heat_balance_W
    assert abs(hb["convected_by_oil"] + hb["into_pads"] + hb["into_journal"]
               - r.power_loss_W) < 0.01 * r.power_loss_W
    assert r.effective_clearance_m < 1.24e-4 and r.max_pad_temperature_C > 60.0
