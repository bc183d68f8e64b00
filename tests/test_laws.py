"""Heuristic laws: closed-form limits, recovery of known coefficients, accuracy against
held-out full-model runs and the measured Table 6.1 flows, and their CasADi export."""

import json
import math

import casadi as ca
import numpy as np
import pytest
from conftest import TEST_RIG, case_dict, train_test_stores

from tpjb.cli import main
from tpjb.errors import ConfigError
from tpjb.fullmodel.film.lubricant import Lubricant
from tpjb.fullmodel.validation.flow_rates import STEP1_CASE, default_data, read_rows
from tpjb.surrogates.laws.bearing import BearingLaws, load
from tpjb.surrogates.laws.forms import (
    FlowLaw, GroupLaw, SumpBalance, SumpLaw, flow_ratio, monomials,
)
from tpjb.surrogates.laws.report import format_report, held_out, measured
from tpjb.surrogates.oil import Oil

STEP1_SPACE = {"base": STEP1_CASE,
               "parameters": {"speed_rpm": {"low": 2000.0, "high": 6000.0},
                              "load_N": {"low": 400.0, "high": 2000.0, "scale": "log"},
                              "supply_pressure_Pa": {"low": 1e5, "high": 1.2e6},
                              "supply_temperature_C": {"low": 40.0, "high": 70.0}}}
RIG_SPACE = {"base": case_dict(TEST_RIG, solver={"n_theta": 12, "n_z": 4}),
             "parameters": {"speed_rpm": {"low": 6000.0, "high": 16000.0, "scale": "log"},
                            "load_N": {"low": 1000.0, "high": 4000.0},
                            "preload": {"low": 0.25, "high": 0.5},
                            "L_over_D": {"low": 0.3, "high": 0.6}}}


@pytest.fixture(scope="module")
def step1(tmp_path_factory):
    """128 Sobol training and 16 LHS test runs of the Step-1 bearing on its sumps, and the laws
    (the response surfaces have 35 coefficients, fitted on the ~100 runs with every sump
    pressurised)."""
    train, test = train_test_stores(tmp_path_factory.mktemp("laws_step1"), STEP1_SPACE, 128, 16)
    return BearingLaws(degree=3).fit(train), train, test


@pytest.fixture(scope="module")
def rig(tmp_path_factory):
    """A family of isothermal test-rig bearings (no sumps) over speed, load, preload and L/D:
    96 + 16 runs on a coarse mesh."""
    train, test = train_test_stores(tmp_path_factory.mktemp("laws_rig"), RIG_SPACE, 96, 16)
    return BearingLaws(degree=3).fit(train), train, test


# -- the flow law's closed form ----------------------------------------------------------------
def test_flow_ratio_solves_the_sump_balance_and_has_its_limits():
    kappa = np.array([0.05, 0.4, 1.0, 3.0, 50.0])
    for lam in (0.0, 0.3, 0.7, 0.99):
        for e in (0.5, 1.0):
            q, s = flow_ratio(kappa, lam, e)
            # orifice delivery = sump leakage + pad draw, to round-off (absolute: q is
            # ill-conditioned in s when the sump holds nearly the supply pressure)
            np.testing.assert_allclose(q, s / (e * kappa) + lam, rtol=0, atol=1e-14)
            np.testing.assert_allclose(q, np.sqrt(1 - s**2), rtol=1e-13)
    # a freely venting sump (kappa -> 0): the ideal orifice
    q, _ = flow_ratio(1e-8, 0.0, 1.0)
    assert abs(q - 1.0) < 1e-12
    # no draw: two orifices in series, Q / Q0 = 1 / sqrt(1 + kappa^2)
    q, _ = flow_ratio(0.75, 0.0, 1.0)
    assert abs(q - 1.0 / math.sqrt(1.0 + 0.75**2)) < 1e-14
    # no leakage (kappa -> inf): the orifice feeds the pads alone, Q = draw
    q, _ = flow_ratio(1e9, 0.6, 1.0)
    assert abs(q - 0.6) < 1e-8
    # the pads draw more than the orifice delivers: a starved sump, full orifice flow
    q, s = flow_ratio(0.4, np.array([1.0, 1.5, 40.0]), 1.0)
    np.testing.assert_array_equal(s, 0.0)
    np.testing.assert_array_equal(q, 1.0)


@pytest.mark.parametrize("degree", [1, 2])
def test_flow_law_recovers_known_coefficients(degree):
    rng = np.random.default_rng(1)
    n = 300
    Z = rng.uniform(-2.0, 2.0, (n, 2))
    X = np.column_stack([np.full(n, 0.42), np.exp(rng.uniform(-2.0, 1.8, n)), Z])
    truth = FlowLaw(degree)
    truth.draw_ = GroupLaw(degree, "log").fit(Z, np.ones(n))
    truth.draw_.coef_ = rng.normal(scale=0.3, size=len(truth.draw_.powers_))
    truth.draw_.coef_[0] = -1.2
    truth.e_ = 0.81
    Y = truth.predict(X)
    assert (Y[:, 1] == 0).any() and (Y[:, 1] > 0).any()  # both regimes in the data
    fitted = FlowLaw(degree).fit(X, Y)
    assert fitted.e_ == pytest.approx(0.81, rel=1e-6)
    np.testing.assert_allclose(fitted.draw_.coef_, truth.draw_.coef_, atol=1e-6)


def test_sump_law_recovers_known_net_draws_through_drained_sumps():
    """Three sumps whose net draws (one negative: carry-over above its pad's intake) come from
    known polynomials; where a draw reaches the orifice's delivery the sump is drained (s = 0),
    and the fit recovers the draws from the pressurised runs and the clip alike."""
    rng = np.random.default_rng(4)
    n = 240
    Z = rng.uniform(-1.0, 1.0, (n, 2))
    X = np.column_stack([np.full(n, 0.42), np.exp(rng.uniform(-1.0, 0.3, n)), Z])
    truth = SumpLaw(2)
    truth.e_, truth.draws_ = 0.8, []
    for c0 in (0.5, -0.05, 0.9):
        d = GroupLaw(2, "linear").fit(Z, np.zeros(n))
        d.coef_ = np.concatenate([[c0], rng.normal(scale=0.1, size=len(d.powers_) - 1)])
        truth.draws_.append(d)
    x = truth.predict(X)
    assert (x[:, 2] == 0).any() and (x[:, 2] > 0).sum() > 20  # the third sump drains at times
    assert (X[:, 1] * truth.draws_[1].predict(Z) < 0).any()    # the second is fed from upstream
    fitted = SumpLaw(2).fit(X, np.sqrt(x), 0.8)
    for a, b in zip(fitted.draws_, truth.draws_):
        np.testing.assert_allclose(a.coef_, b.coef_, atol=1e-6)


def test_group_law_recovers_a_known_polynomial():
    rng = np.random.default_rng(2)
    Z = rng.uniform(-3, 2, (120, 3))
    law = GroupLaw(degree=2, transform="log").fit(Z, np.ones(120))  # sets range and monomials
    xi = law._xi(Z)
    coef = rng.normal(size=len(law.powers_))
    y = np.exp(np.prod(xi[:, None, :] ** law.powers_[None], axis=2) @ coef)
    np.testing.assert_allclose(GroupLaw(2, "log").fit(Z, y).coef_, coef, atol=1e-7)
    assert len(monomials(3, 2)) == 10 and len(monomials(2, 3)) == 10


@pytest.mark.parametrize("lub", [Lubricant.from_grade("ISO VG32"), Lubricant.from_grade("VG68"),
                                 Lubricant.exponential(0.03, 0.03, 40.0)])
def test_law_oil_properties_are_the_lubricant_laws(lub):
    oil = Oil.from_lubricant(lub)
    T = np.linspace(20.0, 120.0, 11)
    np.testing.assert_allclose(oil.viscosity(T), lub.viscosity(T), rtol=1e-12)
    np.testing.assert_allclose(oil.density(T), lub.density(T), rtol=1e-12)
    np.testing.assert_allclose(oil.specific_heat(T), lub.specific_heat(T), rtol=1e-12)


# -- against the full model and the measurements ----------------------------------------------
def test_flow_law_is_within_2_percent_of_held_out_full_model_runs(step1):
    laws, _, test = step1
    rep = held_out(laws, test.to_arrays())
    assert rep["outputs"]["supply_flow_m3_s"]["max"] < 0.02
    assert rep["outputs"]["sump_pressure_Pa"]["max"] < 0.02  # of the supply pressure
    # the closed form holds on both sides of the starvation clip: runs with a drained sump
    # (held at the environment pressure) and runs with every sump pressurised
    split = rep["by_sump_state"]
    assert 0 < split["n_drained"] < rep["n_test"]
    assert max(split["max"]["supply_flow_m3_s"].values()) < 0.02


def test_sump_laws_and_response_surfaces_where_every_sump_holds_pressure(step1):
    """Each sump's pressure within 2 % of the supply pressure, and its state (drained or not)
    as the full model's in all but a few runs; K and C within 5 % over the held-out runs whose
    sumps all hold pressure, the range the response surfaces are fitted on and claimed for
    (docs/laws.md "Where the laws miss": a drained sump starves its pad and K, C step there)."""
    laws, _, test = step1
    assert laws.surface_features_ == laws.features_ + ["sump_over_load", "weakest_sump"]
    assert laws.n_fed_ < laws.provenance_["n_samples"]  # the training runs drain sumps at times
    rep = held_out(laws, test.to_arrays())
    for i in range(4):
        assert rep["outputs"][f"sump{i + 1}_pressure_Pa"]["max"] < 0.02
    assert rep["by_sump_state"]["state_right"] >= rep["n_test"] - 2
    assert 0 < rep["n_in_range"] < rep["n_test"]
    for c in rep["targets"]:
        assert c["met"], c
    drained = {"speed_rpm": 6000.0, "load_N": 2000.0, "supply_pressure_Pa": 1e5,
               "supply_temperature_C": 70.0}
    assert laws.predict(drained, ["sump4_pressure_Pa"])["sump4_pressure_Pa"][0] == 0.0
    with pytest.warns(UserWarning, match="drain a sump"):
        laws.predict(drained, ["Kxx_N_m"])


def test_held_out_errors_are_stated_per_sump_regime(step1):
    """Whole box, every sump at or above the margin, every sump pressurised, a sump drained
    (by the full model's sumps): the regions nest as defined, their sizes are stated, the main
    table's response surfaces are the pressurised region's, and the drained runs are where K
    and C step (docs/laws.md "Where the laws miss")."""
    laws, _, test = step1
    rep = held_out(laws, test.to_arrays())
    r = rep["by_regime"]["regions"]
    n = rep["n_test"]
    assert r["whole"]["n"] == n
    assert r["above_margin"]["n"] <= r["pressurised"]["n"] == rep["n_in_range"]
    assert r["pressurised"]["n"] + r["drained"]["n"] == n == r["drained"]["n"] + rep["n_in_range"]
    for g in r.values():
        assert g["fraction"] == pytest.approx(g["n"] / n)
    assert rep["by_regime"]["training_pressurised"]["n"] == laws.n_fed_
    for k, v in rep["by_sump_state"]["max"].items():
        if k in laws.laws_:
            assert r["pressurised"]["outputs"][k] == rep["outputs"][k]
            assert r["drained"]["outputs"][k]["max"] == v["drained"]
            assert v["drained"] > r["pressurised"]["outputs"][k]["max"]
            assert r["whole"]["outputs"][k]["max"] == v["drained"]
    text = format_report(rep, None)
    assert all(g["label"] in text for g in r.values())


def test_flow_law_against_measured_rows_matches_the_full_model_and_beats_the_orifice(step1):
    laws = step1[0]
    m = measured(laws, read_rows(default_data()))
    assert m["law_vs_model_max_abs_rel"] < 0.01
    assert m["law"]["mean_abs_rel_error"] <= m["model"]["mean_abs_rel_error"]
    assert m["law"]["mean_abs_rel_error"] < m["ideal_orifice"]["mean_abs_rel_error"] - 0.02


def test_flow_increases_with_supply_pressure_and_stays_smooth_at_zero(step1):
    laws = step1[0]
    p = np.linspace(0.0, 2.4e6, 400)
    pts = {"speed_rpm": np.full_like(p, 3790.0), "load_N": np.full_like(p, 981.0),
           "supply_pressure_Pa": p, "supply_temperature_C": np.full_like(p, 50.0)}
    with pytest.warns(UserWarning, match="outside the fitted range"):
        out = laws.predict(pts)
    q = out["supply_flow_m3_s"]
    assert np.all(np.isfinite(q)) and np.all(np.diff(q) > 0)
    assert np.all(out["sump_pressure_Pa"] >= 0) and np.all(out["sump_pressure_Pa"] < p + 1e-9)
    f = laws.to_casadi(["supply_flow_m3_s", "sump_pressure_Pa"])
    J = f.jacobian()
    for p0 in (0.0, 1.0, 1e5):
        args = {"speed_rpm": 3790.0, "load_N": 981.0, "supply_pressure_Pa": p0,
                "supply_temperature_C": 50.0}
        jac = J(**args, out_supply_flow_m3_s=0, out_sump_pressure_Pa=0)
        d = float(jac["jac_supply_flow_m3_s_supply_pressure_Pa"])
        assert math.isfinite(d) and d > 0


def test_stiffness_and_damping_laws_are_within_5_percent_over_a_geometry_family(rig):
    """No sumps: K and C of the isothermal rig bearing over speed, load, preload and L/D."""
    laws, _, test = rig
    assert laws.features_ == ["ln_S", "ln_speed", "preload", "L_over_D"]
    rep = held_out(laws, test.to_arrays())
    for c in rep["targets"]:
        assert c["met"], c
    assert rep["outputs"]["eccentricity_ratio"]["max"] < 0.05
    assert rep["outputs"]["power_loss_W"]["max"] < 0.02


# -- CasADi export -----------------------------------------------------------------------------
def test_casadi_export_matches_predict_and_finite_differences(step1, tmp_path):
    laws, _, test = step1
    X = test.to_arrays()["inputs"]
    f = laws.to_casadi()
    assert f.name_in() == laws.names_ and f.name_out() == laws.outputs_
    ref = laws.predict(X)
    for x, i in zip(X, range(len(X))):
        res = f(*x)
        for k, v in zip(f.name_out(), res):
            assert abs(float(v) - ref[k][i]) <= 1e-10 * max(abs(ref[k][i]), 1e-300), k
    # Jacobian against central differences in each input
    x0 = X[3]
    xs = ca.SX.sym("x", len(x0))
    F = ca.Function("F", [xs], [ca.vertcat(*f(*[xs[i] for i in range(len(x0))]))])
    J = ca.Function("J", [xs], [ca.jacobian(F(xs), xs)])
    Ja = np.array(J(x0))
    for j in range(len(x0)):
        h = 1e-6 * abs(x0[j])
        xp, xm = x0.copy(), x0.copy()
        xp[j] += h
        xm[j] -= h
        fd = (np.array(F(xp)) - np.array(F(xm))).ravel() / (2 * h)
        scale = np.abs(np.array(F(x0)).ravel()) / abs(x0[j])
        np.testing.assert_allclose(Ja[:, j], fd, rtol=1e-5, atol=1e-6 * scale.max())
    # CasADi's own serialisation round trip
    path = tmp_path / "laws.casadi"
    f.save(str(path))
    g = ca.Function.load(str(path))
    np.testing.assert_array_equal(np.array(ca.vertcat(*g(*X[0]))), np.array(ca.vertcat(*f(*X[0]))))


def test_json_round_trip_and_cli(step1, tmp_path, capsys):
    laws, train, test = step1
    path = laws.save(tmp_path / "laws.json")
    back = load(path)
    X = test.to_arrays()["inputs"]
    a, b = laws.predict(X), back.predict(X)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
    out = tmp_path / "cli.json"
    assert main(["laws", "fit", str(train.path), "--out", str(out)]) == 0
    assert main(["laws", "show", str(out)]) == 0
    text = capsys.readouterr().out
    assert "lambda = " in text and "Range of validity" in text and "Kxx_N_m Cb / W" in text
    assert main(["laws", "report", str(out), "--test", str(test.path), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["held_out"]["outputs"]["supply_flow_m3_s"]["max"] < 0.02
    assert main(["laws", "export", str(out), "--out", str(tmp_path / "f.casadi"),
                 "--outputs", "supply_flow_m3_s"]) == 0
    assert ca.Function.load(str(tmp_path / "f.casadi")).name_out() == ["supply_flow_m3_s"]


def test_laws_without_sumps_round_trip_through_the_file_check(rig, tmp_path):
    """Laws fitted on a store without [supply] (no flow or sump laws) pass the file's schema
    and predict exactly what they predicted before saving."""
    laws, _, test = rig
    back = load(laws.save(tmp_path / "rig.json"))
    assert back.flow_ is None and back.outputs_ == laws.outputs_
    X = test.to_arrays()["inputs"]
    a, b = laws.predict(X), back.predict(X)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])


def test_bad_input_is_one_line_exit_2(step1, rig, tmp_path, capsys):
    laws, train, _ = step1
    path = laws.save(tmp_path / "step1.json")
    # a test store of another bearing, even over the same parameter names, is refused
    assert main(["laws", "report", str(path), "--test", str(rig[2].path)]) == 2
    assert "another bearing case" in capsys.readouterr().err
    assert main(["laws", "fit", str(train.path), "--out", str(tmp_path / "x.json"),
                 "--degree", "9"]) == 2
    assert "--degree" in capsys.readouterr().err
    bogus = tmp_path / "bogus.json"
    bogus.write_text("{}")
    assert main(["laws", "show", str(bogus)]) == 2
    err = capsys.readouterr().err
    assert "not a tpjb laws file" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x.json").exists()
    with pytest.raises(ConfigError, match="unknown output"):
        laws.to_casadi(["nope"])
    with pytest.raises(ConfigError, match="missing parameter"):
        laws.predict({"speed_rpm": 3000.0})
    with pytest.raises(ConfigError, match="speed_rpm must be > 0"):
        laws.predict({"speed_rpm": 0.0, "load_N": 981.0, "supply_pressure_Pa": 5e5,
                      "supply_temperature_C": 50.0})


def test_laws_as_bearings_of_the_lube_oil_network():
    """The bundled test plant with its two bearings as the committed GEJB200M-05 (TEHD) laws:
    each bearing's flow is the law at the bearing's own supply pressure and temperature, and
    the pump delivers at least what the bearings take (the relief valve takes the rest)."""
    from pathlib import Path

    from tpjb.surrogates.network.network import load_network

    root = Path(__file__).resolve().parents[1] / "examples"
    laws = load(root / "gejb200m05_tehd_laws.json")
    r = load_network(root / "network_test_plant_laws.toml").solve("design")
    v = r.values
    total = 0.0
    for b in ("bearing_NDE", "bearing_DE"):
        pt = {"speed_rpm": 3790.0, "load_N": 981.0,
              "supply_pressure_Pa": v[f"{b}.supply_pressure_Pa"],
              "supply_temperature_C": v[f"{b}.supply_temperature_C"]}
        q = laws.predict(pt)["supply_flow_m3_s"][0]
        assert v[f"{b}.flow_m3_s"] == pytest.approx(q, rel=1e-9)
        total += v[f"{b}.flow_m3_s"]
    assert v["total.bearing_flow_m3_s"] == pytest.approx(total, rel=1e-12)
    assert v["total.pump_flow_m3_s"] >= total


# -- the supply laws of a calibrated rig: long holes (Cd(Re)) and laminar gaps -------------------
BALANCES = [SumpBalance(False, 6.0, 0.66), SumpBalance(True, 6.0, 0.66), SumpBalance(True),
            SumpBalance(False)]


def _groups(bal, kappa, re, gap):
    return [kappa, None] + ([re] if bal.l_over_d > 0 else []) + ([gap] if bal.laminar else [])


@pytest.mark.parametrize("bal", BALANCES, ids=["holes+orifice", "holes+laminar", "laminar",
                                               "orifice"])
def test_sump_balance_finds_the_root_of_every_supply_law(bal):
    """delivery(t) = leak(s) + lambda to 1e-9 in s against a bracketing root finder, over
    leakage ratios, draws (negative: fed from upstream; above the delivery: starved), leakage
    factors and hole Reynolds numbers 300 .. 30000; a starved sump holds no pressure and takes
    the holes' full delivery. (Net feeds that would lift a sump above the supply pressure are
    outside the balance, s <= 1, and left out.)"""
    from scipy.optimize import brentq

    rng = np.random.default_rng(5)
    for _ in range(400):
        kappa, gap = math.exp(rng.uniform(-3, 6)), math.exp(rng.uniform(-2, 12))
        lam, e, re = rng.uniform(-0.3, 1.2), rng.uniform(0.5, 2.0), math.exp(rng.uniform(5.7, 10.3))
        g = _groups(bal, kappa, re, gap)
        q, s = bal.solve(g, np.array(lam), e)

        def f(s_):
            return bal.draw(s_, g, e) - lam

        if f(1.0) >= 0:  # fed from upstream beyond what leaks at the supply pressure: the
            continue     # sump would rise above it (back-flow), outside s <= 1
        root = 0.0 if f(0.0) <= 0 else brentq(f, 0, 1, xtol=1e-15)
        assert abs(float(s) - root) < 1e-9, (kappa, lam, e, re, gap)
        t = math.sqrt(1.0 - root**2)
        assert float(q) == pytest.approx(float(bal.delivery(t, g)[0]), rel=1e-9, abs=1e-12)
        if root == 0.0:
            assert float(q) == pytest.approx(float(bal.delivery(1.0, g)[0]), rel=1e-12)


def test_long_holes_deliver_the_full_models_lichtarowicz_flow():
    """The balance's delivery, times Q0, is the full model's orifice law at every pressure
    drop (fullmodel.supply.lichtarowicz_flow, smoothing far below the drop)."""
    from tpjb.fullmodel.film.supply import lichtarowicz_flow

    d, length, cd_u, rho, mu, area = 0.004, 0.024, 0.66, 880.0, 0.02, 1.2566e-5
    bal = SumpBalance(False, length / d, cd_u)
    for p_s in (1e5, 5e5, 1.2e6):
        u = math.sqrt(2 * p_s / rho)
        g = [1.0, None, d * u * rho / mu]
        for t in (0.2, 0.6, 0.95, 1.0):
            want = lichtarowicz_flow(p_s * t * t, area, d, length, cd_u, rho, mu, 1e-3)[0]
            got = float(bal.delivery(t, g)[0]) * cd_u * area * u
            assert got == pytest.approx(float(want), rel=1e-9)
    # no gaps and constant Cd: the holes deliver what the pads draw, their Couette draw lambda
    # and their pressure-fed intake e s^2 / kappa
    lam = np.array([0.3, 0.8])
    q, s = SumpBalance(True).solve([0.5, None, math.inf], lam, 1.7)
    np.testing.assert_allclose(q, lam + 1.7 / 0.5 * s**2, rtol=1e-14)
    np.testing.assert_allclose(q, np.sqrt(1 - s**2), rtol=1e-14)


def test_flow_law_recovers_known_coefficients_with_long_holes_and_laminar_gaps():
    rng = np.random.default_rng(6)
    n = 300
    bal = SumpBalance(True, 6.0, 0.66)
    Z = rng.uniform(-2.0, 2.0, (n, 2))
    X = np.column_stack([np.exp(rng.uniform(-0.5, 1.5, n)), np.exp(rng.uniform(-1.5, 1.5, n)),
                         np.exp(rng.uniform(7.5, 9.9, n)), np.full(n, 40.0), Z])
    truth = FlowLaw(2, balance=bal)
    truth.draw_ = GroupLaw(2, "log").fit(Z, np.ones(n))
    truth.draw_.coef_ = rng.normal(scale=0.2, size=len(truth.draw_.powers_))
    truth.draw_.coef_[0] = -0.8
    truth.e_ = 2.1
    Y = truth.predict(X)
    assert (Y[:, 1] == 0).any() and (Y[:, 1] > 0.05).sum() > 50  # starved and fed sumps
    fitted = FlowLaw(2, balance=bal).fit(X, Y)
    assert fitted.e_ == pytest.approx(2.1, rel=1e-6)
    np.testing.assert_allclose(fitted.draw_.coef_, truth.draw_.coef_, atol=1e-6)


@pytest.fixture(scope="module")
def calibrated(tmp_path_factory):
    """The Step-1 space on the calibrated case (examples/gejb200m05_step1_calibrated.toml:
    Lichtarowicz holes, l/d 6, laminar gaps fixed at their conductance's bound): 64 + 16 runs."""
    import tomllib

    from tpjb import examples

    base = tomllib.loads(examples.path("gejb200m05_step1_calibrated.toml").read_text())
    # one test point (5078 rpm, 707 N, 0.115 MPa, 51.5 C) finds no equilibrium: Newton stalls
    # at a scaled residual of 1e-3 on the starved sumps until the budget; a short budget
    # keeps its cost (the laws are fitted on the finished runs)
    base["solver"] = {"max_time_s": 5.0}
    space = {"base": base, "parameters": STEP1_SPACE["parameters"]}
    train, test = train_test_stores(tmp_path_factory.mktemp("laws_cal"), space, 64, 16)
    return BearingLaws(degree=2).fit(train), train, test, base


def test_laws_on_a_calibrated_case_carry_its_supply_physics(calibrated, tmp_path, capsys):
    """Flow and sump pressures within 2 % of held-out runs of the calibrated full model (the
    pads' pressure-fed intake is the only leakage left, its conductance fitted as e Cb^3);
    at the measured rows within 1 % of the calibrated model, whose flow rises with the oil
    temperature at 0.51 MPa as the model does (the viscous holes); compared against the
    uncalibrated case, one line naming the supply key, exit 2 from the CLI."""
    laws, _, test, base = calibrated
    assert laws.flow_.balance == SumpBalance(True, base["supply"]["orifice_length_m"] / 0.004,
                                            base["supply"]["orifice_Cd"])
    rep = held_out(laws, test.to_arrays())
    assert rep["outputs"]["supply_flow_m3_s"]["max"] < 0.02
    assert rep["outputs"]["sump_pressure_Pa"]["max"] < 0.02
    rows = read_rows(default_data())
    m = measured(laws, rows, case=base, case_name="calibrated")
    assert m["law_vs_model_max_abs_rel"] < 0.01
    flow = {o["row"]: o["law_l_min"] for o in m["rows"]}
    model = {o["row"]: o["model_l_min"] for o in m["rows"]}
    rise = flow["7"] / (0.5 * (flow["4"] + flow["5"])) - 1.0
    assert rise == pytest.approx(model["7"] / (0.5 * (model["4"] + model["5"])) - 1.0, abs=0.003)
    assert rise > 0.02
    with pytest.raises(ConfigError, match=r"another supply than the bundled Step-1 case \(supply "
                                          r"leakage_CdA"):
        measured(laws, rows)
    path = laws.save(tmp_path / "cal_laws.json")
    corner = {k: [v] for k, v in zip(laws.names_, laws.low_)}
    back, here = load(path).predict(corner), laws.predict(corner)
    assert all(back[k] == here[k] for k in here)  # the file carries the balance's supply laws
    assert main(["laws", "report", str(path), "--measured"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "give --case the base case" in err
    # numpy and CasADi agree, and the derivatives are finite over the box, starved sumps too
    f = laws.to_casadi(["supply_flow_m3_s", "sump1_pressure_Pa"])
    xs = [ca.SX.sym(k) for k in laws.names_]
    J = ca.Function("J", xs, [ca.jacobian(ca.vertcat(*f(*xs)), ca.vertcat(*xs))])
    X = laws.low_ + (laws.high_ - laws.low_) * np.random.default_rng(2).random((40, 4))
    want = laws.predict(X, ["supply_flow_m3_s", "sump1_pressure_Pa"])
    for i, x in enumerate(X):
        got = f(*x)
        assert float(got[0]) == pytest.approx(want["supply_flow_m3_s"][i], rel=1e-10)
        assert float(got[1]) == pytest.approx(want["sump1_pressure_Pa"][i], rel=1e-10, abs=1e-6)
        assert np.all(np.isfinite(np.array(J(*x))))


# -- the calibrated case's supply-flow uncertainty (supply_flow_std_m3_s, issue 33) ---------------
CAL_LAWS = "gejb200m05_calibrated_laws.json"
FLOW_STD = "supply_flow_std_m3_s"


def _with_cd(laws, cd, covariance=None):
    """The laws with the holes' Cd_u at ``cd`` (constants and calibration alike), through
    the file's dict: an independent way to the flow's derivative by the calibrated Cd_u."""
    d = laws.to_state()[0]
    d = json.loads(json.dumps(d))
    sup, cal = d["constants"]["supply"], d["calibration"]
    sup["orifice_CdA"] *= cd / sup["orifice_Cd"]
    sup["orifice_Cd"] = cal["values"][0] = cd
    if covariance is not None:
        cal["covariance"] = covariance
    return BearingLaws.from_state(d)


def test_calibrated_laws_carry_the_flow_std_by_its_formula():
    """std = sqrt((dQ/dCd_u)^2 C + (delta Q)^2): positive, at least delta Q; with a zero
    covariance exactly delta Q (the discrepancy scales with the flow); its parameter part is
    the flow's derivative by Cd_u, here by central differences of two laws files at Cd_u
    +- 1e-3, C the calibrated case's covariance."""
    from tpjb import examples

    laws = load(examples.path(CAL_LAWS))
    cal = laws.calibration_
    assert cal["parameters"] == ["orifice_Cd"] and cal["discrepancy"] == "huber"
    X = laws.low_ + (laws.high_ - laws.low_) * np.random.default_rng(3).random((64, 4))
    p = laws.predict(X, ["supply_flow_m3_s", FLOW_STD])  # drained sumps too: the flow law holds
    Q, s, d = p["supply_flow_m3_s"], p[FLOW_STD], cal["discrepancy_rel_std"]
    assert np.all(s > 0) and np.all(s >= d * Q * (1 - 1e-12))
    cd, C = cal["values"][0], cal["covariance"][0][0]
    no_param = _with_cd(laws, cd, [[0.0]]).predict(X, [FLOW_STD])[FLOW_STD]
    np.testing.assert_allclose(no_param, d * Q, rtol=1e-12)
    h = 1e-3 * cd
    dq = (_with_cd(laws, cd + h).predict(X, ["supply_flow_m3_s"])["supply_flow_m3_s"]
          - _with_cd(laws, cd - h).predict(X, ["supply_flow_m3_s"])["supply_flow_m3_s"]) / (2 * h)
    np.testing.assert_allclose(s, np.sqrt(dq * dq * C + (d * Q) ** 2), rtol=1e-6)
    # the parameter part: the holes' Cd_u moves the flow by less than in proportion (the
    # sumps' back-pressure and the viscous Cd(Re) take some of it), and by something
    g = dq * cd / Q
    assert np.all((g > 0.5) & (g <= 1.0))


def test_calibrated_laws_std_is_the_case_interval_at_the_training_rows():
    """At the 12 measured rows the calibration was fitted on, 1.96 std of the laws is the
    calibrated case's 95 % half-width (``tpjb validate flow-rates --case``) within 1.5 %:
    the law's flow is within 0.5 % of the full model's there, and its parameter part (about
    a fifth of the variance) within 5 % (the laws hold the pads' draw when Cd_u moves, the
    full model's pads answer the sump pressure): 0.5 + 0.2 x 5 = 1.5 %."""
    import tomllib

    from tpjb import examples
    from tpjb.fullmodel.validation.calibration import predict_intervals
    from tpjb.fullmodel.validation.flow_rates import STEP1_LOAD_N
    from tpjb.fullmodel.validation.uncertainty import Z95

    case = tomllib.loads(examples.path("gejb200m05_step1_calibrated.toml").read_text())
    laws = load(examples.path(CAL_LAWS))
    rows = read_rows(default_data())
    iv = predict_intervals(case, rows)
    pts = {"speed_rpm": np.array([r.speed_rad_s * 30 / np.pi for r in rows]),
           "load_N": np.full(len(rows), STEP1_LOAD_N),
           "supply_pressure_Pa": np.array([r.pressure_MPa * 1e6 for r in rows]),
           "supply_temperature_C": np.array([r.temperature_K - 273.15 for r in rows])}
    s = laws.predict(pts, [FLOW_STD])[FLOW_STD]
    want = np.array([o["half_width_rel"] * o["model_l_min"] / 6e4 / Z95 for o in iv])
    np.testing.assert_allclose(s, want, rtol=0.015)
    # the report's own summary of the laws' intervals at these rows
    m = measured(laws, rows, case=case, case_name="calibrated")
    assert m["law_interval"]["n"] == 12
    assert m["law_interval"]["n_inside"] == sum(o["measured_inside"] for o in iv)
    assert "law's 95 % interval" in format_report(None, m)


def test_calibrated_laws_std_in_casadi_and_the_network_bearing(tmp_path):
    """The CasADi function has the output supply_flow_std_m3_s, equal to predict's; a network
    bearing on the calibrated laws gives it among its outputs at its own supply pressure and
    temperature; laws of an uncalibrated case have no such output."""
    from pathlib import Path

    from tpjb import examples
    from tpjb.surrogates.network.network import load_network

    laws = load(examples.path(CAL_LAWS))
    f = laws.to_casadi()
    assert FLOW_STD in f.name_out()
    X = laws.low_ + (laws.high_ - laws.low_) * np.random.default_rng(4).random((16, 4))
    want = laws.predict(X, [FLOW_STD])[FLOW_STD]
    for x, w in zip(X, want):
        assert float(f.call(dict(zip(laws.names_, x)))[FLOW_STD]) == pytest.approx(w, rel=1e-10)
    assert FLOW_STD not in load(examples.path("gejb200m05_laws.json")).to_casadi().name_out()
    root = Path(examples.path("network_test_plant_laws.toml")).parent
    text = (root / "network_test_plant_laws.toml").read_text()
    text = text.replace('"gejb200m05_tehd_laws.json"', f'"{root / CAL_LAWS}"')
    case = root / "gejb200m05_step1_calibrated.toml"
    text = text.replace('"gejb200m05_step1_tehd.toml"', f'"{case}"')
    (tmp_path / "plant.toml").write_text(text)
    v = load_network(tmp_path / "plant.toml").solve("design").values
    for b in ("bearing_NDE", "bearing_DE"):
        pt = {"speed_rpm": 3790.0, "load_N": 981.0,
              "supply_pressure_Pa": v[f"{b}.supply_pressure_Pa"],
              "supply_temperature_C": v[f"{b}.supply_temperature_C"]}
        assert v[f"{b}.{FLOW_STD}"] == pytest.approx(laws.predict(pt)[FLOW_STD][0], rel=1e-9)
