"""The plant on TEHD bearings: the drain temperature from the heat the oil carries (full model
and network element), the bearings' own limits as optimiser constraints, and their check in
the TEHD full model."""

import casadi as ca
import pytest

from tpjb.examples import path as example
from tpjb.fullmodel.config import make_case
from tpjb.fullmodel.static import solve_static
from tpjb.schema import read_toml
from tpjb.surrogates.network.network import make_network
from tpjb.surrogates.network.optimise import optimise
from tpjb.training.runner import scalar_outputs
from tpjb.workflows.verify import verify_optimum


@pytest.fixture(scope="module")
def step1_tehd():
    d = read_toml(example("gejb200m05_step1_tehd.toml"), "case")
    d["solver"] = {"n_theta": 16, "n_z": 6}
    case = make_case(d)
    return case, solve_static(case)


def test_the_drain_temperature_closes_the_bearing_s_energy_balance(step1_tehd):
    """In steady state the supply oil leaves at the drain temperature: rho cp Q_supply
    (T_drain - T_supply) is the dissipation less what the pads and the journal take."""
    case, r = step1_tehd
    Ts = case.physics.supply_temperature_C
    rho_cp = float(case.lubricant.density(Ts) * case.lubricant.specific_heat(Ts))
    heat = r.heat_balance_W
    carried = rho_cp * r.supply_flow_m3_s * (r.drain_temperature_C - Ts)
    assert carried == pytest.approx(heat["dissipation"] - heat["into_pads"]
                                    - heat["into_journal"], rel=1e-6)
    assert Ts < r.drain_temperature_C < r.max_film_temperature_C
    out = scalar_outputs(case, r)
    assert out["drain_temperature_C"] == r.drain_temperature_C
    assert out["oil_heat_W"] == heat["convected_by_oil"]


def _one_bearing(tmp_path, outputs, **extra):
    """A supply at 5 bar and 50 C feeding one surrogate bearing whose law gives ``outputs``
    (name -> expression of the supply pressure p [Pa])."""
    p = ca.SX.sym("supply_pressure_Pa")
    f = ca.Function("law", [p], [e(p) for e in outputs.values()], ["supply_pressure_Pa"],
                    list(outputs))
    f.save(str(tmp_path / "law.casadi"))
    return make_network({
        "network": {"name": "one bearing"}, "lubricant": {"grade": "ISO VG32"},
        "node": [{"name": "supply", "pressure_Pa": 5e5, "temperature_C": 50.0},
                 {"name": "drain", "pressure_Pa": 0.0}],
        "bearing": [{"name": "B", "model": "surrogate", "file": str(tmp_path / "law.casadi"),
                     "from": "supply", "to": "drain", "restrictor_diameter_m": 0.01}],
        "case": [{"name": "design"}], **extra})


def test_a_bearing_drains_at_the_heat_its_law_says_the_oil_carries(tmp_path):
    """With ``oil_heat_W`` the oil is heated by that share of the power loss, not all of it:
    the drain node's energy balance rho cp Q (T_drain - T_in) = H."""
    flow = lambda p: 1e-3 * ca.sqrt(p / 5e5)  # noqa: E731
    net = _one_bearing(tmp_path, {"supply_flow_m3_s": flow, "power_loss_W": lambda p: 4000.0 + 0 * p,
                                  "oil_heat_W": lambda p: 3000.0 + 0 * p})
    res = net.solve()
    q, T = res["B.flow_m3_s"], res["drain.temperature_C"]
    rho_cp = float(net.oil.density(50.0) * net.oil.specific_heat(50.0))
    assert rho_cp * q * (T - 50.0) == pytest.approx(3000.0, rel=1e-9)
    assert res["B.drain_temperature_C"] == pytest.approx(T, rel=1e-12)
    # without the oil's share, all of the power loss heats the oil
    net = _one_bearing(tmp_path, {"supply_flow_m3_s": flow, "power_loss_W": lambda p: 4000.0 + 0 * p})
    res = net.solve()
    assert rho_cp * res["B.flow_m3_s"] * (res["drain.temperature_C"] - 50.0) == \
        pytest.approx(4000.0, rel=1e-9)


def test_the_bearing_limits_are_constraints_by_default_and_relaxed_by_name(tmp_path):
    """A law with a pad temperature and a film gets both limits (the bearing's, else the
    plant's, else the defaults) unless the plant relaxes them, and says RELAXED."""
    from tpjb.surrogates.network.optimise import DEFAULT_LIMITS
    from tpjb.surrogates.network.report import format_optimum

    law = {"supply_flow_m3_s": lambda p: 1e-3 * ca.sqrt(p / 5e5),
           "max_pad_temperature_C": lambda p: 60.0 + 0 * p,
           "min_film_thickness_m": lambda p: 1e-4 + 0 * p}
    settings = {"variables": {"B.restrictor_diameter_m": [0.005, 0.02]}, "inside_box": False,
                "min_sump_pressure_fraction": 0.0}
    res = optimise(_one_bearing(tmp_path, law, optimise=settings))
    names = [c["name"] for c in res.constraints]
    T_lim = DEFAULT_LIMITS["max_pad_temperature_C"] - 1.0   # less the verification tolerance
    assert f"B.max_pad_temperature_C <= {T_lim:g} [design]" in names
    assert "B.min_film_thickness_m >= 20.4 um [design]" in names
    settings["limits"] = {"relax": ["max_pad_temperature_C"]}
    res = optimise(_one_bearing(tmp_path, law, optimise=settings))
    assert not any(c["name"].startswith("B.max_pad") for c in res.constraints)
    validity = next(line for line in format_optimum(res).splitlines() if "validity:" in line)
    assert "pad temperature limit (optimise.limits.relax)" in validity.split("RELAXED: ")[1]


def test_a_lowered_pad_temperature_limit_is_active_and_the_tehd_model_confirms_it():
    """The bundled TEHD plant with a pad-temperature limit 0.8 K above the free optimum's:
    the surrogate is held 1 K below the limit (the verification's tolerance), so the limit
    binds, the bearings get more pressure (the hot pad cools as more oil crosses it) and the
    TEHD full model confirms the optimum, within 1 K and below the limit."""
    from tpjb.surrogates.network.network import load_network

    free = optimise(load_network(example("network_test_plant_laws.toml")))
    T_free = max(r.values[f"{b}.max_pad_temperature_C"] for r in free.steady
                 for b in ("bearing_NDE", "bearing_DE"))
    data = read_toml(example("network_test_plant_laws.toml"), "network")
    limit = round(T_free + 0.8, 1)
    for b in data["bearing"]:
        b["max_pad_temperature_C"] = limit
    net = make_network(data, example("network_test_plant_laws.toml").parent)
    res = optimise(net)
    assert any("max_pad_temperature_C" in a for a in res.active)
    T_opt = max(r.values[f"{b}.max_pad_temperature_C"] for r in res.steady
                for b in ("bearing_NDE", "bearing_DE"))
    assert T_opt == pytest.approx(limit - 1.0, abs=1e-4)
    assert res.objective_optimum > free.objective_optimum    # the limit costs pump flow
    v = verify_optimum(net, res)
    assert v["passed"], v["failures"]
    for bearings in v["cases"].values():
        for e in bearings.values():
            assert e["full_model"]["max_pad_temperature_C"] <= limit
            assert abs(e["errors"]["max_pad_temperature_C"]) <= 1.0
