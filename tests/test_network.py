"""The lube-oil network (surrogates.network): physics against closed forms and the solvers'
own consistency (mass balance, implicit gradients, optimum re-solved, DAE vs hand solution)."""

import copy
import json
import math
import re
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from tpjb.cli import main
from tpjb.errors import ConfigError, ConvergenceError
from tpjb.schema import read_toml
from tpjb.surrogates.network import load_network, make_network
from tpjb.surrogates.network.components import G, Q_SCALE, Pipe, sroot
from tpjb.surrogates.network.dynamics import Event, simulate
from tpjb.surrogates.network.oil import Oil
from tpjb.surrogates.network.optimise import optimise

ROOT = Path(__file__).resolve().parents[1]
PLANT = ROOT / "examples" / "network_test_plant.toml"
LAWS_PLANT = ROOT / "examples" / "network_test_plant_laws.toml"
CONST_OIL = {"viscosity_Pa_s": 0.03, "density_kg_m3": 870.0}


@pytest.fixture(scope="module")
def plant():
    return load_network(PLANT)


@pytest.fixture(scope="session")
def rom(tmp_path_factory):
    """24 isothermal runs of the seed's GEJB200M-05 bearing (coarse grid) and an RBF ROM."""
    from tpjb.rom.reduced import ReducedBearing
    from tpjb.rom.regression import RBFInterpolant
    from tpjb.training.design import make_design
    from tpjb.training.runner import run
    from tpjb.training.space import make_space
    from tpjb.training.store import Store

    base = read_toml(ROOT / "examples" / "gejb200m05_step1.toml", "case")
    for k in ("transient", "rotor_fraction"):
        base.pop(k)
    base["solver"] = {"n_theta": 12, "n_z": 4}
    space = make_space({"base": base, "parameters": {
        "speed_rpm": {"low": 3000.0, "high": 4500.0},
        "supply_pressure_Pa": {"low": 1.0e5, "high": 6.0e5},
        "supply_temperature_C": {"low": 40.0, "high": 60.0}}})
    root = tmp_path_factory.mktemp("network_rom")
    store = Store(root / "store")
    run(make_design(space, 24, "sobol", seed=0), store, workers=1, progress=False)
    model = ReducedBearing(RBFInterpolant(), fields=False).fit(store)
    return model, model.save(root / "bearing.npz")


def series_parallel(n=3, p_s=6e5, dz=2.0, d0=6e-3, d=3e-3):
    return {"network": {"name": "closed form"}, "lubricant": CONST_OIL,
            "node": [{"name": "source", "pressure_Pa": p_s, "temperature_C": 50.0},
                     {"name": "header", "elevation_m": dz},
                     {"name": "drain", "pressure_Pa": 0.0, "elevation_m": dz}],
            "branch": [{"name": "inlet", "type": "orifice", "from": "source", "to": "header",
                        "diameter_m": d0, "Cd": 0.61}],
            "bearing": [{"name": f"B{i}", "model": "orifice", "from": "header", "to": "drain",
                         "diameter_m": d, "n_holes": 2, "Cd": 0.65} for i in range(n)]}


def mass_imbalance(net, res):
    """Net mass inflow [kg/s] per free node, summed from the branch mass flows."""
    out = {n.name: 0.0 for n in net.nodes if n.pressure_Pa is None}
    for b in net.branches:
        for fname in b.element.flow_names:
            m = res[f"{b.name}{'.' + fname if fname else ''}.mass_flow_kg_s"]
            out[b.from_node] = out.get(b.from_node, 0.0) - m
            out[b.to_node] = out.get(b.to_node, 0.0) + m
    for a in net.accumulators:
        out[a.node] -= net.oil.density(res[f"{a.node}.temperature_C"]) * res[f"{a.name}.flow_m3_s"]
    return {k: float(v) for k, v in out.items() if k in {n.name for n in net.nodes if n.pressure_Pa is None}}


def test_mass_balance_closes_at_every_node(plant):
    for case in plant.cases:
        res = plant.solve(case)
        scale = res["total.pump_flow_m3_s"] * plant.oil.density15_kg_m3
        for node, dm in mass_imbalance(plant, res).items():
            assert abs(dm) < 1e-9 * scale, (case.name, node, dm)
        # the oil (mass: it cools on the way) that leaves the pumps reaches the bearings or
        # returns by the relief valve
        m = lambda names: sum(res[f"{b}.mass_flow_kg_s"] for b in names)  # noqa: E731
        assert m(["bearing_NDE", "bearing_DE", "relief"]) == pytest.approx(m(["pump_A", "pump_B"]), rel=1e-9)


def test_orifice_in_series_with_parallel_orifice_bearings_matches_the_closed_form():
    n, p_s, dz = 3, 6e5, 2.0
    net = make_network(series_parallel(n, p_s, dz))
    res = net.solve()
    rho = 870.0
    A0 = 0.61 * math.pi / 4 * 6e-3 ** 2
    Ab = n * 2 * 0.65 * math.pi / 4 * 3e-3 ** 2         # the n bearings in parallel
    A_eff = 1.0 / math.sqrt(1 / A0 ** 2 + 1 / Ab ** 2)   # orifices in series
    Q = A_eff * math.sqrt(2 * (p_s - rho * G * dz) / rho)   # the header is dz above the source
    assert res["inlet.flow_m3_s"] == pytest.approx(Q, rel=1e-8)
    for i in range(n):
        assert res[f"B{i}.flow_m3_s"] == pytest.approx(Q / n, rel=1e-8)
    assert res["header.pressure_Pa"] == pytest.approx(rho * Q ** 2 / (2 * Ab ** 2), rel=1e-8)


def test_pipe_law_is_hagen_poiseuille_laminar_and_blasius_turbulent_and_smooth_at_zero():
    pipe = Pipe(length_m=10.0, diameter_m=0.02)
    rho, mu = 870.0, 0.03
    A = math.pi * 0.01 ** 2
    q_lam = 10 * mu / (rho * 0.02) * A                                   # Re = 10
    assert float(pipe.friction_dp(q_lam, rho, mu)) == pytest.approx(
        128 * mu * 10.0 * q_lam / (math.pi * 0.02 ** 4), rel=1e-9)
    q_turb = 1e5 * mu / (rho * 0.02) * A                                 # Re = 1e5
    v = q_turb / A
    assert float(pipe.friction_dp(q_turb, rho, mu)) == pytest.approx(
        0.3164 * 1e5 ** -0.25 * 10.0 / 0.02 * 0.5 * rho * v * v, rel=1e-9)
    x = ca.SX.sym("x")
    for law in (sroot(x), pipe.friction_dp(x, rho, mu)):
        d = float(ca.Function("d", [x], [ca.jacobian(law, x)])(0.0))
        assert math.isfinite(d) and d > 0
    assert float(sroot(1e5)) == pytest.approx(math.sqrt(1e5), rel=1e-8)


def test_oil_properties_are_the_lubricant_module_s():
    from tpjb.fullmodel.film.lubricant import Lubricant

    lub = Lubricant.from_grade("ISO VG46")
    oil = Oil.from_lubricant(lub)
    for T in (20.0, 50.0, 95.0):
        assert float(oil.viscosity(T)) == pytest.approx(lub.viscosity(T), rel=1e-12)
        assert float(oil.density(T)) == pytest.approx(lub.density(T), rel=1e-12)
        assert float(oil.specific_heat(T)) == pytest.approx(lub.specific_heat(T), rel=1e-12)


def test_implicit_gradient_of_the_pump_flow_matches_central_differences(plant):
    asm = plant.assembly
    p0 = plant.parameter_vector("design")
    z0 = plant.solve("design").z
    names = ["bearing_NDE.diameter_m", "pcv.setpoint_Pa", "tank.temperature_C"]
    f = asm.steady_map(["total.pump_flow_m3_s"], z0)
    J = np.asarray(ca.Function("J", [f.mx_in(0)], [ca.jacobian(f(f.mx_in(0)), f.mx_in(0))])(p0)).ravel()
    for name, h in zip(names, (1e-7, 10.0, 1e-3)):
        i = asm.pnames.index(name)
        up, dn = p0.copy(), p0.copy()
        up[i] += h
        dn[i] -= h
        fd = (asm.solve(up, z0)["total.pump_flow_m3_s"] - asm.solve(dn, z0)["total.pump_flow_m3_s"]) / (2 * h)
        assert J[i] == pytest.approx(fd, rel=1e-5), name
    assert J[asm.pnames.index(names[0])] > 0   # a larger bearing orifice draws more oil


def test_optimum_satisfies_the_constraints_improves_the_start_and_re_solves(plant):
    res = optimise(plant)
    assert res.ipopt_status == "Solve_Succeeded"
    assert res.objective_optimum < 0.7 * res.objective_start
    for r in res.steady:   # the rootfinder's states at the optimum
        for b in plant.bearings:
            assert r[f"{b.name}.flow_l_min"] >= b.element.min_flow_l_min * (1 - 1e-9)
    for k, v in res.variables.items():
        assert v["low"] <= v["optimum"] <= v["high"], k
    assert res.verification["max_state_difference_scaled"] < 1e-6
    # the coldest case (densest oil at the same header pressure) binds both bearings
    assert "bearing_NDE.flow_l_min >= 40 [design]" in res.active
    assert "bearing_DE.flow_l_min >= 40 [design]" in res.active
    # the pumps feed just 2 x 40 l/min (at the bearings' density) and the relief valve (the
    # standby line leaks back ~0.003 l/min through its closed check valve)
    r = res.steady[0]
    rho_b = float(plant.oil.density(r["header.temperature_C"]))
    assert r["pump_A.mass_flow_kg_s"] + r["pump_B.mass_flow_kg_s"] == pytest.approx(
        rho_b * 80.0 * Q_SCALE + r["relief.mass_flow_kg_s"], rel=1e-8)


def test_accumulator_discharge_after_a_trip_follows_the_isothermal_gas_law_by_hand():
    """A pump fills a gas accumulator that drains through a laminar pipe, R = 128 mu L/(pi D^4).
    After the trip (n = 1): p V = C and dV/dt = (p - p_a)/R give
    t(p) = R C [F(p0) - F(p)], F(p) = ln((p - p_a)/p)/p_a^2 + 1/(p_a p) (absolute p)."""
    L, D, mu, V_pre, p_pre, p_a = 10.0, 0.01, 0.03, 1e-3, 2e4, 101325.0
    data = {"network": {"name": "accumulator"}, "lubricant": CONST_OIL,
            "node": [{"name": "tank", "pressure_Pa": 0.0, "temperature_C": 40.0},
                     {"name": "acc"}, {"name": "drain", "pressure_Pa": 0.0}],
            "branch": [{"name": "pump", "type": "displacement_pump", "from": "tank", "to": "acc",
                        "rated_flow_l_min": 5.0, "rated_speed_rpm": 1500.0, "rundown_time_s": 1e-4},
                       {"name": "line", "type": "pipe", "from": "acc", "to": "drain",
                        "length_m": L, "diameter_m": D}],
            "bearing": [{"name": "B", "model": "orifice", "from": "acc", "to": "drain",
                         "diameter_m": 1e-9}],   # a bearing is required; this one takes ~no oil
            "accumulator": [{"name": "gas", "node": "acc", "precharge_pressure_Pa": p_pre,
                             "gas_volume_m3": V_pre, "polytropic_n": 1.0}]}
    net = make_network(data)
    R = 128 * mu * L / (math.pi * D ** 4)
    sim = simulate(net, t_end_s=10.0, dt_s=0.05, events=[Event(0.0, "trip", "pump")], rtol=1e-10)
    p = sim.columns["acc.pressure_Pa"] + p_a
    C = (p_pre + p_a) * V_pre
    F = lambda x: np.log((x - p_a) / x) / p_a ** 2 + 1 / (p_a * x)  # noqa: E731
    assert p[0] - p_a == pytest.approx(R * 5.0 * Q_SCALE, rel=1e-6)   # steady: p = R Q
    t_hand = R * C * (F(p[0]) - F(p))
    assert p[-1] - p_a < 0.25 * (p[0] - p_a)                # it has discharged
    # the pump's 0.1 ms rundown delivers Q tau more oil: a shift of about tau
    assert np.abs(t_hand[1:] - sim.t[1:]).max() < 3e-4
    # the gas volume is the polytropic one at every step
    np.testing.assert_allclose(sim.columns["gas.gas_volume_m3"] * p, C, rtol=1e-9)


def test_pump_trip_with_standby_start_conserves_the_accumulator_oil(plant):
    sim = simulate(plant)
    V = sim.columns["gas_tank.gas_volume_m3"]
    q = sim.columns["gas_tank.flow_m3_s"]
    dV = -np.concatenate([[0.0], np.cumsum(0.5 * (q[1:] + q[:-1]) * np.diff(sim.t))])
    # trapezoidal quadrature of the output steps (dt = 20 ms): second order in dt
    assert np.abs(V - V[0] - dV).max() < 1e-3 * (V.max() - V.min())
    assert V.max() > V[0] * 1.2            # the gas tank fed the bearings during the trip
    rep = sim.bearings["bearing_NDE"]
    q0 = sim.columns["bearing_NDE.flow_m3_s"][0] / Q_SCALE
    assert 40.0 < rep["min_flow_l_min"] < q0 and 1.0 < rep["t_min_flow_s"] < 12.0
    assert rep["first_below_min_s"] is None and rep["time_below_min_s"] == 0.0
    assert sim.columns["pump_B.speed_rpm"][-1] == pytest.approx(2950.0, rel=1e-3)


def _surrogate_net(file, fixed=None):
    b = {"name": "B", "model": "surrogate", "file": str(file), "from": "supply", "to": "drain",
         "restrictor_diameter_m": 0.01, "speed_rpm": 3790.0, "load_N": 981.0}
    if fixed:
        b["fixed"] = fixed
    return {"network": {"name": "rom"}, "lubricant": {"grade": "ISO VG32"},
            "node": [{"name": "supply", "pressure_Pa": 5e5, "temperature_C": 50.0},
                     {"name": "drain", "pressure_Pa": 0.0}], "bearing": [b]}


def test_surrogate_bearing_flow_and_heating_are_the_reduced_model_s(rom):
    model, path = rom
    net = make_network(_surrogate_net(path))
    res = net.solve()
    p_b, q = res["B.supply_pressure_Pa"], res["B.flow_m3_s"]
    pred = model.predict({"speed_rpm": [3790.0], "supply_pressure_Pa": [p_b],
                          "supply_temperature_C": [50.0]}, std=False).outputs
    assert 1e5 < p_b < 5e5
    assert q == pytest.approx(pred["supply_flow_m3_s"][0], rel=1e-6)
    oil = net.oil
    rho = float(oil.density(50.0))
    restrictor = 0.61 * math.pi / 4 * 0.01 ** 2 * math.sqrt(2 * (5e5 - p_b) / rho)
    assert q == pytest.approx(restrictor, rel=1e-8)
    heat = pred["power_loss_W"][0] / (rho * float(oil.specific_heat(50.0)) * q)
    assert res["drain.temperature_C"] == pytest.approx(50.0 + heat, rel=1e-6)
    assert res.warnings == []


def test_casadi_bearing_file_inputs_must_be_set_by_the_network_or_fixed(rom, tmp_path):
    model, _ = rom
    f = model.to_casadi(["supply_flow_m3_s"])
    x = {k: ca.SX.sym(k) for k in ("speed_rpm", "clearance_m", "supply_pressure_Pa")}
    g = ca.Function("g", list(x.values()), [f(speed_rpm=x["speed_rpm"], supply_pressure_Pa=x["supply_pressure_Pa"],
                                              supply_temperature_C=50.0)["supply_flow_m3_s"]
                                            * (x["clearance_m"] / 2.54e-4)],
                    list(x), ["supply_flow_m3_s"])
    g.save(str(tmp_path / "g.casadi"))
    with pytest.raises(ConfigError, match="clearance_m") as e:
        make_network(_surrogate_net(tmp_path / "g.casadi"))
    assert "\n" not in str(e.value)
    res = make_network(_surrogate_net(tmp_path / "g.casadi", {"clearance_m": 2.54e-4})).solve()
    ref = make_network(_surrogate_net(rom[1])).solve()
    assert res["B.flow_m3_s"] == pytest.approx(ref["B.flow_m3_s"], rel=1e-6)   # isothermal: same T
    h = ca.Function("h", [x["speed_rpm"]], [x["speed_rpm"]], ["speed_rpm"], ["power_loss_W"])
    h.save(str(tmp_path / "h.casadi"))
    with pytest.raises(ConfigError, match="supply_flow_m3_s"):
        make_network(_surrogate_net(tmp_path / "h.casadi"))


@pytest.mark.parametrize("edit, field", [
    (lambda d: d["branch"][0].update(diameter_m=-1e-3), "branch 'inlet'.diameter_m"),
    (lambda d: d["branch"][0].update(to="nowhere"), "branch 'inlet'.to"),
    (lambda d: d["branch"][0].update(type="valve"), "branch 'inlet'.type"),
    (lambda d: d["bearing"][0].pop("diameter_m"), "bearing 'B0'.diameter_m"),
    (lambda d: d["bearing"][0].update(colour="red"), "bearing 'B0'.colour: unknown key"),
    (lambda d: d.update(case=[{"name": "c", "set": {"inlet.Cd": 0.7}}]), "case 'c'.set.inlet.Cd"),
    (lambda d: d["node"][1].update(temperature_C=50.0), "node[1].temperature_C"),
])
def test_bad_input_is_a_one_line_config_error_naming_the_field(edit, field):
    d = copy.deepcopy(series_parallel())
    edit(d)
    with pytest.raises(ConfigError) as e:
        make_network(d)
    assert field in str(e.value) and "\n" not in str(e.value)


def test_non_convergence_names_the_worst_equation():
    d = series_parallel()
    d["network"]["max_iter"] = 1
    with pytest.raises(ConvergenceError, match=r"largest scaled residual .* in the .*'"):
        make_network(d).solve()


def _plant_failure(branch, key, value) -> str:
    """The message of the laws plant's failed design solve with one branch value changed, on
    the isothermal laws (the seed's Step-1 setting, all the friction heat into the oil): its
    bearings' heat has no steady state without oil (the orifice plant's bearings, which heat
    nothing, stand still at the mixed temperature; the TEHD laws, far outside their box at a
    standstill, extrapolate the oil's heat to a few watts and the state found is flagged as
    outside the oil's range instead)."""
    data = read_toml(LAWS_PLANT, "network")
    for b in data["bearing"]:
        b.update(file="gejb200m05_laws.json", case="gejb200m05_step1.toml")
    next(b for b in data["branch"] if b["name"] == branch)[key] = value
    with pytest.raises(ConvergenceError) as e:
        make_network(data, PLANT.parent).solve("design")
    return str(e.value)


def test_a_network_with_no_running_pump_is_named_as_the_cause():
    """Both pumps stopped: no flow anywhere, the bearings' heat has nowhere to go and the
    message says why, not only where."""
    assert re.search(r"residual .* in the energy balance at node 'drain'; likely cause: no "
                     r"pump runs in this case \(pump_A, pump_B at 0 rpm\)",
                     _plant_failure("pump_A", "speed_rpm", 0.0))
    # a network driven by a reservoir (no pumps at all) that fails gets no such cause
    d = series_parallel()
    d["network"]["max_iter"] = 1
    with pytest.raises(ConvergenceError) as e:
        make_network(d).solve()
    assert "likely cause" not in str(e.value)


def test_a_stopped_plant_without_heat_sources_stands_still_at_mixed_temperatures():
    """The orifice plant with both pumps stopped has a steady state: next to no flow (the
    valves' leaks), every temperature between the cooling water's and the tank's."""
    data = read_toml(PLANT, "network")
    next(b for b in data["branch"] if b["name"] == "pump_A")["speed_rpm"] = 0.0
    net = make_network(data, PLANT.parent)
    res = net.solve("design")
    assert abs(res["total.pump_flow_m3_s"]) < 0.1 * Q_SCALE
    for n in net.nodes:
        assert 30.0 <= res[f"{n.name}.temperature_C"] <= 55.0, n.name


def test_a_shut_path_or_a_weak_pump_is_named_as_the_cause():
    """A check valve that never cracks, or a pump whose shut-off head is below the check
    valve's cracking pressure: the hydraulics (at frozen temperatures) carry no oil past it,
    and the message names the nodes left dry, the valves found shut and the pumps' head;
    not the standby pump's outlet and check valve, idle by the case's design."""
    msg = _plant_failure("check_A", "cracking_pressure_Pa", 2e9)
    assert re.search(r"likely cause: no oil flows through nodes 'pump_A_out', .*'header' "
                     r"\(under 0.1 l/min .*; valves shut: 'check_A' \(opening 0\)", msg)
    assert "pump_B" not in msg and "check_B" not in msg
    # 0.08 bar shut-off: below the 0.2 bar that cracks check_A
    msg = _plant_failure("pump_A", "a0_m", 1.0)
    rho = float(load_network(PLANT).oil.density(40.0))
    assert f"the running pumps' shut-off pressure: pump_A {rho * G * 1.0 / 1e5:.3g} bar" in msg
    assert "valves shut: 'check_A' (opening" in msg and "pump_B" not in msg


@pytest.mark.parametrize("extra, message", [
    ({"node": [{"name": "orphan"}]}, "node 'orphan': no branch or bearing connects to it"),
    ({"node": [{"name": "a"}, {"name": "b"}],
      "branch": [{"name": "stub", "type": "pipe", "from": "a", "to": "b", "length_m": 1.0,
                  "diameter_m": 0.01}]},
     "node: 'a', 'b' connect to no node with a fixed pressure_Pa"),
])
def test_a_node_without_a_path_to_a_fixed_pressure_is_bad_input(extra, message):
    data = read_toml(PLANT, "network")
    for k, v in extra.items():
        data[k] = data[k] + v
    with pytest.raises(ConfigError, match=re.escape(message)):
        make_network(data, PLANT.parent)


def test_cli_solve_json(capsys):
    assert main(["network", "solve", str(PLANT), "--case", "design", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out[0]["case"] == "design" and out[0]["values"]["bearing_NDE.flow_l_min"] > 40.0
