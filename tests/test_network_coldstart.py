"""The network's steady solve from cold: every element law finite and smooth at reverse, zero
and tiny flows, every bundled plant's case solved alone in a fresh solve, and a sweep of the
laws plant's restrictors and PCV set-point that conserves mass at every point."""

import json
import math
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from tpjb.examples import laws_plant
from tpjb.surrogates.network import load_network, make_network
from tpjb.surrogates.network.components import (Q_SCALE, CheckValve, Cooler, DisplacementPump,
                                                Filter, Orifice, OrificeBearing, Pipe, Port,
                                                PressureControlValve, ReliefValve,
                                                TemperatureControlValve, CentrifugalPump)
from tpjb.surrogates.network.optimise import optimise
from tpjb.surrogates.network.report import format_optimum

ROOT = Path(__file__).resolve().parents[1]
LAWS_PLANT = ROOT / "examples" / "network_test_plant_laws.toml"
PLANTS = sorted((ROOT / "examples").glob("network_*.toml"))
FLOWS_L_MIN = [-300.0, -1.0, -1e-3, -1e-6, 0.0, 1e-6, 1e-3, 1.0, 300.0]


def _elements():
    cooler = Cooler(UA_W_K=4000.0, water_flow_kg_s=2.0, water_temperature_C=30.0,
                    dp_rated_Pa=3e4, rated_flow_l_min=200.0)
    laws = load_network(LAWS_PLANT)
    return [Orifice(6e-3), Pipe(3.0, 0.05), Filter(5e4, 200.0), CheckValve(0.04),
            ReliefValve(0.025, 8.8e5), PressureControlValve(0.04, 5.4e5, bypass_diameter_m=6e-3),
            CentrifugalPump(2950.0, 2950.0, 2.0, 1.0, 110.0, 0.0, -1.15e6),
            DisplacementPump(1500.0, 1500.0, 2.0, 1.0, 200.0, 5.0), cooler,
            TemperatureControlValve(cooler, 0.04, 0.03, 50.0, 2.0),
            OrificeBearing(restrictor_diameter_m=0.012, diameter_m=4e-3, n_holes=2),
            next(b.element for b in laws.bearings)], laws.oil


@pytest.mark.parametrize("dp_bar", [-2.0, 0.0, 2.0])
def test_every_element_law_and_its_jacobian_are_finite_at_reverse_zero_and_tiny_flows(dp_bar):
    elements, oil = _elements()
    T_from, T_to = 60.0, 50.0
    for el in elements:
        q = ca.SX.sym("q", el.n_flows)
        x = ca.SX.sym("x", el.n_internal)
        dp = ca.SX.sym("dp")
        s = Port(dp, dp, 0.0, T_from, T_to, ca.vertsplit(q), ca.vertsplit(x),
                 dict(el.parameters()), oil, oil.density(T_from), oil.viscosity(T_from),
                 oil.specific_heat(T_from))
        laws = ca.vertcat(*el.residuals(s), *el.outlet_temperatures(s),
                          *[v for v in el.outputs(s).values() if ca.SX(v).numel() == 1])
        w = ca.vertcat(q, x, dp)
        f = ca.Function("f", [w], [laws, ca.jacobian(laws, w)])
        for ql in FLOWS_L_MIN:
            # a bearing's supply pressure (its internal unknown) at half the driving pressure
            val, jac = f(np.r_[[ql * Q_SCALE] * el.n_flows, [dp_bar * 0.5e5] * el.n_internal,
                               dp_bar * 1e5])
            assert np.all(np.isfinite(np.asarray(val))), (el.kind, ql, dp_bar)
            assert np.all(np.isfinite(np.asarray(jac))), (el.kind, ql, dp_bar)


def test_cooler_law_is_even_in_the_flow_and_removes_at_most_the_smaller_capacity_rate():
    """Effectiveness-NTU of a counterflow exchanger, even in q: the heat removed,
    rho cp |q| dT, lies between 0 and C_min (T_in - T_water); no flow leaves at the water's
    temperature, and off equal capacity rates the law is the closed form."""
    cooler, T_in, T_w, rho, cp = _elements()[0][8], 70.0, 30.0, 860.0, 2000.0
    C_w = cooler.water_flow_kg_s * cooler.water_cp_J_kgK
    for ql in FLOWS_L_MIN:
        dT = float(cooler.cooling_K(ql * Q_SCALE, T_in, rho, cp, T_w))
        assert dT == pytest.approx(float(cooler.cooling_K(-ql * Q_SCALE, T_in, rho, cp, T_w)), rel=1e-12)
        C_oil = rho * cp * abs(ql) * Q_SCALE
        assert 0.0 <= C_oil * dT <= min(C_oil, C_w) * (T_in - T_w) * (1 + 1e-12)
        if abs(ql) <= 1e-3:
            assert dT == pytest.approx(T_in - T_w, rel=1e-9)
    q = 100.0 * Q_SCALE   # C_oil / C_w = 0.34: the smooth max is exact here
    C_oil = rho * cp * q
    Cr, ntu = C_oil / C_w, cooler.UA_W_K / C_oil
    eff = (1 - math.exp(-ntu * (1 - Cr))) / (1 - Cr * math.exp(-ntu * (1 - Cr)))
    # to the smoothing of |q|: (EPS_Q / q)^2 / 2 = 5e-11
    assert float(cooler.cooling_K(q, T_in, rho, cp, T_w)) == pytest.approx(eff * (T_in - T_w), rel=1e-10)


def _cases(path):
    net = load_network(path)
    return [(path, c.name) for c in net.cases] or [(path, "default")]


@pytest.mark.parametrize("path, case", [pc for p in PLANTS for pc in _cases(p)],
                         ids=lambda v: v.stem if isinstance(v, Path) else v)
def test_every_bundled_case_solves_alone_from_cold_and_conserves_mass(path, case):
    """Each case in a network loaded afresh (nothing solved before it): the pumps' mass flow
    reaches the bearings or returns to the tank by the relief valves."""
    net = load_network(path)
    res = net.solve(case)
    assert res.max_residual <= 10 * net.tol
    m = lambda names: sum(res[f"{b}.mass_flow_kg_s"] for b in names)  # noqa: E731
    relief = [b.name for b in net.branches if isinstance(b.element, ReliefValve)]
    pumps = [b.name for b in net.pumps]
    assert m([b.name for b in net.bearings] + relief) == pytest.approx(m(pumps), rel=1e-9)
    assert m(pumps) > 0.0


def test_a_sweep_of_restrictors_and_pcv_set_points_converges_from_cold_and_conserves_mass():
    """5 x 5 restrictors 12-16 mm x PCV set-points 5-7 bar in the 65 C case (where the TCV
    nearly shuts its cooler port and Newton's full steps from cold overshoot), each a fresh
    network: every point converges; the pumps' mass flow is the bearings' plus the relief's,
    and the bearings' supply pressure never exceeds the set-point above the header (the PCV
    only reduces pressure)."""
    for d in np.linspace(12e-3, 16e-3, 5):
        for ps in np.linspace(5e5, 7e5, 5):
            net = load_network(LAWS_PLANT)
            res = net.solve("high_temperature", **{"bearing_NDE.restrictor_diameter_m": d,
                                                   "bearing_DE.restrictor_diameter_m": d,
                                                   "pcv.setpoint_Pa": ps})
            m_pumps = res["pump_A.mass_flow_kg_s"] + res["pump_B.mass_flow_kg_s"]
            m_out = res["bearing_NDE.mass_flow_kg_s"] + res["bearing_DE.mass_flow_kg_s"] + \
                res["relief.mass_flow_kg_s"]
            assert m_out == pytest.approx(m_pumps, rel=1e-9), (d, ps)
            assert res["pcv_out.pressure_Pa"] <= ps + 1e3, (d, ps)


def _tpjb(*args, cwd):
    return subprocess.run([sys.executable, "-m", "tpjb", "network", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=300)


def test_the_written_optimum_solves_simulates_and_re_optimises_in_fresh_processes(tmp_path):
    """``optimise --out``: the plant file with the optimum in place (its comments and other
    values kept, the bearings' files found from the new folder), which solve, simulate and
    optimise each take in a fresh process; re-optimised, it is its own optimum."""
    p = _tpjb("optimise", LAWS_PLANT, "--out", "opt.toml", "--json", cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    res = json.loads(p.stdout)
    opt = {k: v["optimum"] for k, v in res["variables"].items()}
    text = (tmp_path / "opt.toml").read_text()
    assert text.startswith("# Optimised by `tpjb network optimise")
    assert f"{res['objective_optimum']:.4f} l/min" in text and "confirmed" in text
    body = text.split("full-model verification:", 1)[1].split("\n", 1)[1]
    original = LAWS_PLANT.read_text().splitlines()
    assert len(body.splitlines()) == len(original)
    changed = [(a, b) for a, b in zip(original, body.splitlines()) if a != b]
    # the PCV set-point, two restrictors and the two bearings' law and case paths
    assert len(changed) == 7 and all(a.split("#")[1:] == b.split("#")[1:] for a, b in changed)
    net = load_network(tmp_path / "opt.toml")
    for k, v in opt.items():
        assert net.parameters[k] == pytest.approx(v, rel=1e-9)
    for cmd in ("solve", "simulate"):
        q = _tpjb(cmd, "opt.toml", cwd=tmp_path)
        assert q.returncode == 0, (cmd, q.stderr)
    q = _tpjb("optimise", "opt.toml", "--json", cwd=tmp_path)
    assert q.returncode == 0, q.stderr
    again = json.loads(q.stdout)
    assert again["start_violations"] == []
    assert again["objective_optimum"] == pytest.approx(res["objective_optimum"], rel=1e-6)


def test_out_into_a_missing_folder_is_one_line_exit_2_before_any_work(tmp_path):
    p = _tpjb("optimise", LAWS_PLANT, "--out", tmp_path / "missing" / "opt.toml", cwd=tmp_path)
    assert p.returncode == 2
    assert p.stderr.strip().count("\n") == 0 and "--out: the folder" in p.stderr
    assert p.stdout == "" and list(tmp_path.iterdir()) == []


def test_the_report_states_the_start_s_violations_and_only_the_active_constraints(capsys):
    """The laws plant's start (12 mm, 5.4 bar) on the isothermal laws drains sump 4 below its
    0.75 % margin (0.5 % plus the surrogate's backoff): that is why the optimum takes more
    flow. The report lists those violations, and at the optimum the active constraints only,
    unless --verbose."""
    net = make_network(laws_plant("isothermal"), LAWS_PLANT.parent)
    res = optimise(net)
    assert res.objective_optimum > res.objective_start
    names = {v["name"] for v in res.start_violations}
    assert names == {f"{b}.sump4_fraction >= 0.75 % of supply [{c}]"
                     for b in ("bearing_NDE", "bearing_DE") for c in ("design", "high_temperature")}
    for v in res.start_violations:
        assert v["value"] + v["violation"] == pytest.approx(v["limit"], rel=1e-12)
    text = format_optimum(res)
    inactive = [c["name"] for c in res.constraints if c["name"] not in res.active]
    assert "the start breaks 4 constraint(s)" in text
    at_optimum = text.split("active at the optimum:", 1)[1]
    assert all(n in at_optimum for n in res.active)
    assert not any(n in at_optimum for n in inactive)
    assert f"{len(inactive)} inactive constraints not listed" in at_optimum
    assert all(n in format_optimum(res, verbose=True).split("active at the optimum:", 1)[1]
               for n in inactive)
    assert set(res.to_dict()["constraints"][i]["name"] for i in range(len(res.constraints))) \
        == {c["name"] for c in res.constraints}
