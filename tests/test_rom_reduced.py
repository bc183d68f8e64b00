"""The reduced bearing: fitted on full-model runs, checked against full-model runs."""

import json
import warnings

import numpy as np
import pytest
from conftest import TEST_RIG, case_dict, train_test_stores

from tpjb.cli import main
from tpjb.fullmodel.errors import ConfigError
from tpjb.rom.reduced import ReducedBearing, load
from tpjb.rom.report import held_out
from tpjb.training.design import make_design
from tpjb.training.runner import run
from tpjb.training.space import make_space
from tpjb.training.store import Store

SPACE = {"base": case_dict(TEST_RIG, solver={"n_theta": 12, "n_z": 4}),
         "parameters": {"speed_rpm": {"low": 6000.0, "high": 16000.0, "scale": "log"},
                        "load_N": {"low": 1000.0, "high": 4000.0}}}


@pytest.fixture(scope="module")
def stores(tmp_path_factory):
    """40 Sobol training runs and 12 LHS test runs of the isothermal rig bearing."""
    return train_test_stores(tmp_path_factory.mktemp("rom"), SPACE, 40, 12)


@pytest.fixture(scope="module")
def gp(stores):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # sklearn's length-scale bound warnings
        return ReducedBearing("gp").fit(stores[0])


def test_interpolating_model_reproduces_its_training_runs(stores):
    m = ReducedBearing("rbf").fit(stores[0])
    arr = stores[0].to_arrays()
    pred = m.predict(arr["inputs"], fields=True)
    for k in ("eccentricity_ratio", "power_loss_W", "Kyy_N_m", "attitude_angle_deg"):
        np.testing.assert_allclose(pred.outputs[k], arr["outputs"][k], rtol=1e-7, atol=1e-9)
    # fields: the reconstruction is the POD projection of the training snapshot
    F = arr["fields"]["pressure_Pa"].reshape(len(arr["inputs"]), -1)
    pod = m.pods_["pressure_Pa"]
    proj = pod.inverse_transform(pod.transform(F))
    P = pred.fields["pressure_Pa"].reshape(len(F), -1)
    assert np.abs(P - proj).max() < 1e-6 * np.abs(F).max()


def test_held_out_runs_are_predicted_within_a_fraction_of_a_percent(gp, stores):
    rep = held_out(gp, stores[1].to_arrays())
    assert rep["outputs"]["eccentricity_ratio"]["rel"]["p95"] < 2e-3
    assert rep["outputs"]["power_loss_W"]["rel"]["p95"] < 2e-3
    assert rep["outputs"]["Kyy_N_m"]["rel"]["p95"] < 5e-3
    assert rep["fields"]["pressure_Pa"]["prediction"]["p95"] < 2e-2


def test_gp_error_indicator_grows_away_from_the_data_and_out_of_domain_is_flagged(gp):
    inside = gp.predict({"speed_rpm": [9000.0], "load_N": [2500.0]})
    with pytest.warns(UserWarning, match="outside the training box"):
        outside = gp.predict({"speed_rpm": [30000.0], "load_N": [2500.0]})
    assert not inside.out_of_domain[0] and outside.out_of_domain[0]
    rel = lambda p: p.std["eccentricity_ratio"][0] / p.outputs["eccentricity_ratio"][0]  # noqa: E731
    assert rel(outside) > 10 * rel(inside)


def test_save_load_round_trip_gives_identical_predictions(gp, tmp_path):
    X = np.array([[7000.0, 1500.0], [15000.0, 3900.0]])
    a = gp.predict(X, fields=True)
    b = load(gp.save(tmp_path / "m.pkl")).predict(X, fields=True)
    for k in a.outputs:
        assert np.array_equal(a.outputs[k], b.outputs[k])
    for k in a.fields:
        assert np.array_equal(a.fields[k], b.fields[k])


def test_bad_input_is_refused_with_the_field_named(gp, tmp_path):
    with pytest.raises(ConfigError, match="load_N"):
        gp.predict({"speed_rpm": [9000.0]})
    with pytest.raises(ConfigError, match="2 columns"):
        gp.predict(np.ones((3, 3)))
    with pytest.raises(ConfigError, match="rom.method"):
        ReducedBearing("kriging")
    bad = tmp_path / "x.pkl"
    bad.write_bytes(b"not a model")
    with pytest.raises(ConfigError, match="not a tpjb reduced model"):
        load(bad)


def test_cli_fit_report_predict(stores, tmp_path, capsys):
    model = tmp_path / "m.pkl"
    assert main(["rom", "fit", str(stores[0].path), "--out", str(model), "--method", "rbf"]) == 0
    assert main(["rom", "report", str(model), "--test", str(stores[1].path), "--json",
                 "--plot", str(tmp_path / "fig")]) == 0
    out = capsys.readouterr().out
    rep = json.loads(out[out.index("{"):])
    assert rep["n_test"] == 12 and rep["outputs"]["eccentricity_ratio"]["rel"]["max"] < 0.05
    assert {p.name for p in (tmp_path / "fig").iterdir()} == {"predicted_vs_true.png",
                                                              "error_vs_parameters.png"}
    assert main(["rom", "predict", str(model), "--at", "speed_rpm=9000", "load_N=2500",
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["out_of_domain"] is False
    assert main(["rom", "predict", str(model), "--at", "speed_rpm=fast", "load_N=2500"]) == 2
    # a test store of another bearing over the same parameters is refused
    other = make_space({**SPACE, "base": case_dict(TEST_RIG, solver={"n_theta": 12, "n_z": 4},
                                                   bearing={"preload": 0.3})})
    st = Store(tmp_path / "other")
    run(make_design(other, 4, "sobol", seed=0), st, workers=1, progress=False)
    capsys.readouterr()
    assert main(["rom", "report", str(model), "--test", str(st.path)]) == 2
    assert "another bearing case" in capsys.readouterr().err


def test_distance_indicator_is_zero_on_the_data_and_grows_away(stores, gp):
    arr = stores[0].to_arrays()
    assert np.allclose(gp.predict(arr["inputs"][:3]).distance, 0.0)
    far = gp.predict({"speed_rpm": [16000.0], "load_N": [1000.0]}).distance[0]
    near = gp.predict({"speed_rpm": [arr["inputs"][0, 0] * 1.001],
                       "load_N": [arr["inputs"][0, 1]]}).distance[0]
    assert 0 < near < far


@pytest.mark.parametrize("method", ["rbf", "mlp"])
def test_casadi_export_matches_predict_and_its_jacobian(stores, gp, method, tmp_path):
    """Named inputs and outputs, the same numbers as predict (1e-10), a Jacobian that matches
    central differences, and CasADi's own serialisation round trip."""
    import casadi as ca

    m = gp if method == "gp" else ReducedBearing(method, fields=False,
                                                 method_options={"epochs": 300} if method == "mlp"
                                                 else None).fit(stores[0])
    f = m.to_casadi(["eccentricity_ratio", "Kyy_N_m", "attitude_angle_deg", "pad_tilt_rad"])
    assert f.name_in() == ["speed_rpm", "load_N"]
    X = np.array([[7100.0, 1300.0], [12345.0, 3500.0]])
    pred = m.predict(X, std=False).outputs
    for x, i in zip(X, range(len(X))):
        out = f(speed_rpm=x[0], load_N=x[1])
        for k in ("eccentricity_ratio", "Kyy_N_m", "attitude_angle_deg"):
            assert float(out[k]) == pytest.approx(float(pred[k][i]), rel=1e-10, abs=1e-12)
        np.testing.assert_allclose(np.ravel(out["pad_tilt_rad"]), pred["pad_tilt_rad"][i],
                                   rtol=1e-10, atol=1e-14)
    # Jacobian of the eccentricity by the load against central differences
    w, n = ca.SX.sym("w"), ca.SX.sym("n")
    e = f(speed_rpm=n, load_N=w)["eccentricity_ratio"]
    J = ca.Function("J", [n, w], [ca.jacobian(e, w)])
    x0 = (9000.0, 2500.0)
    h = 1e-3 * x0[1]
    g = ca.Function("g", [n, w], [e])
    fd = (float(g(x0[0], x0[1] + h)) - float(g(x0[0], x0[1] - h))) / (2 * h)
    assert float(J(*x0)) == pytest.approx(fd, rel=1e-5)
    path = str(tmp_path / "f.casadi")
    f.save(path)
    f2 = ca.Function.load(path)
    assert float(f2(speed_rpm=x0[0], load_N=x0[1])["Kyy_N_m"]) == float(
        f(speed_rpm=x0[0], load_N=x0[1])["Kyy_N_m"])


def test_casadi_export_of_pod_field_reconstructions(stores):
    """A field output is the POD reconstruction: equal to ``fields()`` (1e-10 of the field's
    scale), with a Jacobian matching central differences."""
    import casadi as ca

    m = ReducedBearing("rbf").fit(stores[0])
    f = m.to_casadi(["eccentricity_ratio"], fields=["pressure_Pa", "film_fraction"])
    assert f.name_out() == ["eccentricity_ratio", "pressure_Pa", "film_fraction"]
    x = np.array([[9100.0, 2700.0]])
    ref = m.fields(x)
    out = f(speed_rpm=x[0, 0], load_N=x[0, 1])
    for k in ("pressure_Pa", "film_fraction"):
        v = np.asarray(out[k]).ravel()
        r = ref[k][0].ravel()
        assert np.abs(v - r).max() <= 1e-10 * np.abs(r).max()
    w = ca.SX.sym("w")
    p = f(speed_rpm=9100.0, load_N=w)["pressure_Pa"]
    g = ca.Function("g", [w], [p])
    J = ca.Function("J", [w], [ca.jacobian(p, w)])
    h = 1.0
    fd = (np.asarray(g(2700.0 + h)) - np.asarray(g(2700.0 - h))).ravel() / (2 * h)
    np.testing.assert_allclose(np.asarray(J(2700.0)).ravel(), fd, rtol=1e-5,
                               atol=1e-6 * np.abs(fd).max())
    with pytest.raises(ConfigError, match="unknown output"):
        m.to_casadi(fields=["no_field"])
