"""The reduced bearing: fitted on full-model runs, checked against full-model runs; its file
holds numbers only (a crafted pickle runs no code, a damaged file is one line)."""

import json
import pickle
import re
import warnings
import zipfile

import numpy as np
import pytest
from conftest import TEST_RIG, case_dict, train_test_stores

from tpjb.cli import main
from tpjb.errors import ConfigError
from tpjb.fullmodel.validation.flow_rates import STEP1_CASE
from tpjb.rom.reduced import ReducedBearing
from tpjb.rom.regression import MLP, GaussianProcess, RBFInterpolant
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
        return ReducedBearing(GaussianProcess()).fit(stores[0])


def test_interpolating_model_reproduces_its_training_runs(stores):
    m = ReducedBearing(RBFInterpolant()).fit(stores[0])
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


@pytest.fixture(scope="module")
def models(stores, gp):
    """The three regressions' reduced models (the MLP short-trained, fields of the RBF only)."""
    return {"gp": gp, "rbf": ReducedBearing(RBFInterpolant()).fit(stores[0]),
            "mlp": ReducedBearing(MLP(epochs=300), fields=False).fit(stores[0])}


@pytest.mark.parametrize("method", ["gp", "rbf", "mlp"])
def test_save_load_round_trip_gives_identical_predictions(models, method, tmp_path):
    m = models[method]
    X = np.array([[7000.0, 1500.0], [15000.0, 3900.0], [30000.0, 2500.0]])  # the last one outside
    with pytest.warns(UserWarning, match="outside the training box"):
        a = m.predict(X, fields=True)
    path = m.save(tmp_path / "m.npz")
    assert [p.name for p in tmp_path.iterdir()] == ["m.npz"]  # no temporary file left
    back = ReducedBearing.load(path)
    with pytest.warns(UserWarning, match="outside the training box"):
        b = back.predict(X, fields=True)
    assert a.outputs.keys() == b.outputs.keys() and a.fields.keys() == b.fields.keys()
    for k in a.outputs:
        assert np.array_equal(a.outputs[k], b.outputs[k])
        assert np.array_equal(a.std[k], b.std[k], equal_nan=True)
    for k in a.fields:
        assert np.array_equal(a.fields[k], b.fields[k])
    assert np.array_equal(a.distance, b.distance) and np.array_equal(a.out_of_domain, b.out_of_domain)
    assert type(back.estimator) is type(m.estimator)
    assert back.estimator.get_params() == m.estimator.get_params()
    assert back.provenance_ == m.provenance_ and back.space_.hash() == m.space_.hash()
    f, g = m.to_casadi(["Kyy_N_m"]), back.to_casadi(["Kyy_N_m"])
    assert float(f(9000.0, 2500.0)) == float(g(9000.0, 2500.0))


class _Marker:
    """Unpickling this creates the file ``path``: what a crafted model file could do."""

    def __init__(self, path):
        self.path = str(path)

    def __reduce__(self):
        return (open, (self.path, "w"))


@pytest.fixture
def crafted(tmp_path):
    """A crafted pickle as .pkl and renamed .npz, and the marker file unpickling would create."""
    marker = tmp_path / "code_ran"
    proof = tmp_path / "proof"
    pickle.loads(pickle.dumps(_Marker(proof)))  # the mechanism works: unpickling runs code
    assert proof.exists()
    data = pickle.dumps({"format": "tpjb-rom-1", "model": _Marker(marker)})
    files = [tmp_path / "model.pkl", tmp_path / "model.npz"]
    for f in files:
        f.write_bytes(data)
    return files, marker


def test_a_crafted_pickle_runs_no_code_anywhere(crafted, stores, capsys):
    from tpjb.surrogates.network import make_network

    files, marker = crafted
    for f in files:
        with pytest.raises(ConfigError, match="pickle file, refused: loading a pickle can run") as e:
            ReducedBearing.load(f)
        assert "\n" not in str(e.value) and "--out MODEL.npz" in str(e.value)
        assert main(["rom", "predict", str(f), "--at", "speed_rpm=9000", "load_N=2500"]) == 2
        assert main(["rom", "report", str(f), "--test", str(stores[1].path)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 2 and all("pickle file, refused" in line for line in err)
        bearing = {"name": "B", "model": "surrogate", "file": str(f), "from": "s", "to": "d",
                   "speed_rpm": 3790.0, "load_N": 981.0}
        with pytest.raises(ConfigError, match="file: .* pickle file, refused") as e:
            make_network({"network": {"name": "n"}, "lubricant": {"grade": "ISO VG32"},
                          "node": [{"name": "s", "pressure_Pa": 5e5, "temperature_C": 50.0},
                                   {"name": "d", "pressure_Pa": 0.0}], "bearing": [bearing]})
        assert "\n" not in str(e.value)
    assert not marker.exists()


def _edit(src, dst, edit):
    """Copy the model file ``src`` to ``dst`` with its arrays and header passed through ``edit``."""
    with np.load(src) as z:
        arrays = {k: z[k] for k in z.files}
    header = json.loads(str(arrays["header"]))
    edit(header, arrays)
    arrays["header"] = np.array(json.dumps(header))
    with open(dst, "wb") as fh:
        np.savez(fh, **arrays)
    return dst


@pytest.mark.parametrize("edit, message", [
    (lambda h, a: a.pop("scalar.0.weights_"), "scalar.0: RBFInterpolant: missing fitted array 'weights_'"),
    (lambda h, a: a["pod.pressure_Pa.modes_"].flat.__setitem__(3, np.nan),
     "pod.pressure_Pa: POD.modes_: must be an array of finite real numbers"),
    (lambda h, a: a.update({"scalar.0.centers_": a["scalar.0.centers_"][:, :1]}),
     r"scalar.0: RBFInterpolant.centers_: must have shape \(n, 2\), got \(40, 1\)"),
    (lambda h, a: h["estimators"]["scalar"][0].update({"class": "Exploit"}),
     "scalar.0: unknown estimator class 'Exploit'"),
    (lambda h, a: h["estimator"].update({"class": "os.system"}), "estimator: unknown class 'os.system'"),
    (lambda h, a: h["outputs"]["Kxx_N_m"].update(transform="eval"), "outputs.Kxx_N_m.transform"),
    (lambda h, a: h["estimators"]["scalar"][0]["params"].update(kernel="gaussian"), "kernel: must be one of"),
    (lambda h, a: h["space"]["base"].update(case="/etc/passwd"), "space.base: must hold the case tables"),
    (lambda h, a: h.pop("pods"), r"header.pods: required \(a table of"),
    (lambda h, a: h.update(n_fedd=h.pop("n_fed")), r"header.n_fedd: unknown key; did you mean 'n_fed'\?"),
    (lambda h, a: h["settings"].update(energy=True), r"header.settings.energy: must be a number"),
    (lambda h, a: h["outputs"]["Kxx_N_m"].update(colums=[0, 1]), r"header.outputs.Kxx_N_m.colums: unknown key; did you mean 'columns'\?"),
    (lambda h, a: h.update(version=7), "format version 7"),
    (lambda h, a: a.update(features=np.array(["a", "b"])), "the entry .features. is an array of <U1; a model holds float64"),
    (lambda h, a: h["inputs"].update(load_N="exp"), "inputs.load_N: 'exp' is not one of"),
    (lambda h, a: h["settings"].update(region="dry"), "settings.region: must be one of"),
    (lambda h, a: h.update(n_fed=1), r"n_fed: must be in 2..40"),
    (lambda h, a: h.update(sump_outputs=["sump2_fraction"]), "sump_outputs: must be sump1_fraction"),
])
def test_a_damaged_model_file_is_one_line_naming_what_is_wrong(models, tmp_path, edit, message):
    src = models["rbf"].save(tmp_path / "m.npz")
    bad = _edit(src, tmp_path / "bad.npz", edit)
    with pytest.raises(ConfigError, match=message) as e:
        ReducedBearing.load(bad)
    assert str(e.value).startswith(f"rom: {bad}") and "\n" not in str(e.value)


def test_a_version_1_file_loads_as_it_was_fitted(stores, tmp_path, monkeypatch):
    """A file of the first format (before the regimes and the input transforms: every output
    on every run, only log-scale parameters as logarithms) predicts what its model did."""
    monkeypatch.setattr(ReducedBearing, "_default_input_transforms", lambda self: {
        p.name: "log" if p.scale == "log" else "linear" for p in self.space_.parameters})
    m = ReducedBearing(RBFInterpolant(), region="all").fit(stores[0])
    assert m.input_transforms_ == {"speed_rpm": "log", "load_N": "linear"}

    def to_v1(h, a):
        for k in ("inputs", "sump_outputs", "weakest_sump_input", "n_fed"):
            h.pop(k)
        h["settings"].pop("region")
        h["estimators"].pop("sump")
        h["version"] = 1
    old = ReducedBearing.load(_edit(m.save(tmp_path / "m.npz"), tmp_path / "v1.npz", to_v1))
    assert (old.region, old.n_fed_, old.sump_names_, old.input_transforms_) == \
        ("all", 40, [], m.input_transforms_)
    X = stores[1].to_arrays()["inputs"]
    a, b = m.predict(X, fields=True), old.predict(X, fields=True)
    assert all(np.array_equal(a.outputs[k], b.outputs[k]) for k in a.outputs)
    assert all(np.array_equal(a.fields[k], b.fields[k]) for k in a.fields)


def test_other_files_and_an_object_array_are_refused_without_unpickling(models, tmp_path):
    text = tmp_path / "x.npz"
    text.write_bytes(b"not a model")
    with pytest.raises(ConfigError, match="is not a tpjb reduced model"):
        ReducedBearing.load(text)
    obj = tmp_path / "obj.npz"
    with open(obj, "wb") as fh:
        np.savez(fh, header=np.array("{}"), features=np.array([_Marker(tmp_path / "m")], dtype=object))
    with pytest.raises(ConfigError, match="allow_pickle") as e:
        ReducedBearing.load(obj)
    assert "\n" not in str(e.value) and not (tmp_path / "m").exists()
    trunc = tmp_path / "trunc.npz"
    trunc.write_bytes(models["rbf"].save(tmp_path / "m.npz").read_bytes()[:5000])
    with pytest.raises(ConfigError, match="not a readable .npz"):
        ReducedBearing.load(trunc)
    with pytest.raises(ConfigError, match="model file: file not found"):
        ReducedBearing.load(tmp_path / "none.npz")
    with pytest.raises(ConfigError, match="must end in .npz"):
        models["rbf"].save(tmp_path / "m.pkl")
    assert zipfile.is_zipfile(tmp_path / "m.npz")


def test_any_scikit_learn_regressor_is_cloned_per_output_block(stores, tmp_path):
    """A multi-output regressor gets one clone per block, a single-output one a clone per
    column; the std comes where predict takes return_std; neither saves nor exports."""
    from sklearn.exceptions import ConvergenceWarning
    from sklearn.gaussian_process import GaussianProcessRegressor
    from sklearn.neighbors import KNeighborsRegressor
    from sklearn.svm import SVR

    arr = stores[0].to_arrays()
    knn = ReducedBearing(KNeighborsRegressor(n_neighbors=1)).fit(stores[0])
    assert len(knn.scalar_models_) == 1
    assert all(len(m) == 1 for m in knn.coef_models_.values() if m)
    pred = knn.predict(arr["inputs"], fields=True)  # the nearest run is the run itself
    np.testing.assert_allclose(pred.outputs["Kyy_N_m"], arr["outputs"]["Kyy_N_m"], rtol=1e-12)
    assert np.all(np.isnan(pred.std["Kyy_N_m"]))
    svr = ReducedBearing(SVR(), fields=False).fit(stores[0])
    n_cols = max(sl.stop for sl in svr.columns_.values())
    assert len(svr.scalar_models_) == n_cols > 20
    assert all(m.get_params() == SVR().get_params() for m in svr.scalar_models_)
    assert np.all(np.isfinite(svr.predict(arr["inputs"][:3]).outputs["power_loss_W"]))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)  # its default kernel's bounds
        gpr = ReducedBearing(GaussianProcessRegressor(), fields=False).fit(stores[0])
    assert np.all(gpr.predict(arr["inputs"][:3]).std["power_loss_W"] >= 0.0)
    with pytest.raises(ConfigError, match="KNeighborsRegressor is not one of the toolkit's") as e:
        knn.save(tmp_path / "knn.npz")
    assert "cannot be stored without pickle" in str(e.value) and not (tmp_path / "knn.npz").exists()
    with pytest.raises(ConfigError, match="SVR has no to_casadi export"):
        svr.to_casadi()


def test_bad_input_is_refused_with_the_field_named(gp, tmp_path):
    with pytest.raises(ConfigError, match="load_N"):
        gp.predict({"speed_rpm": [9000.0]})
    with pytest.raises(ConfigError, match="2 columns"):
        gp.predict(np.ones((3, 3)))
    for bad in ("kriging", RBFInterpolant, object()):
        with pytest.raises(ConfigError, match="rom.estimator: must be an instance of a scikit-learn"):
            ReducedBearing(bad)
    with pytest.raises(ConfigError, match="rom.region: must be one of pressurised, all, got 'dry'"):
        ReducedBearing(region="dry")


def test_cli_fit_report_predict(stores, tmp_path, capsys):
    model = tmp_path / "m.npz"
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
    one = json.loads(capsys.readouterr().out)
    assert one["out_of_domain"] is False
    # outside the box: one warning line as the user reads it, not Python's warning format,
    # and the table says so in one line
    assert main(["rom", "predict", str(model), "--at", "speed_rpm=20000", "load_N=2500"]) == 0
    out, err = capsys.readouterr()
    assert len(err.splitlines()) == 1 and err.startswith("tpjb: warning: rom.predict: 1 of 1 "
                                                         "points lie outside the training box")
    assert out.splitlines()[1] == "  EXTRAPOLATED: the point lies outside the training box"
    # more than one span (6000-16000 rpm) outside: refused, unless --extrapolate
    far = ["rom", "predict", str(model), "--at", "speed_rpm=30000", "load_N=2500"]
    assert main(far) == 2
    out, err = capsys.readouterr()
    assert out == "" and err == ("tpjb: error: --at speed_rpm=30000: more than one span outside "
                                 "the training box [6000, 16000]; --extrapolate evaluates it "
                                 "anyway\n")
    assert main(far + ["--extrapolate"]) == 0
    assert len(capsys.readouterr().err.splitlines()) == 1
    # the text gives 5 significant digits with the unit; the JSON the full numbers
    assert main(["rom", "predict", str(model), "--at", "speed_rpm=9000", "load_N=2500"]) == 0
    text = capsys.readouterr().out
    kyy = re.search(r"^  Kyy_N_m +(\S+) N/m$", text, re.M).group(1)
    assert kyy == f"{one['outputs']['Kyy_N_m']:.5g}"
    assert re.search(r"^  eccentricity_ratio +\S+$", text, re.M)
    # several --at flags add up, and give what a direct prediction gives
    assert main(["rom", "predict", str(model), "--at", "speed_rpm=9000", "--at", "load_N=2500",
                 "--json"]) == 0
    assert json.loads(capsys.readouterr().out) == one
    direct = ReducedBearing.load(model).predict({"speed_rpm": [9000.0], "load_N": [2500.0]}).outputs
    assert one["outputs"]["Kyy_N_m"] == direct["Kyy_N_m"][0]
    assert main(["rom", "predict", str(model), "--at", "speed_rpm=9000", "load_N=2500",
                 "--at", "speed_rpm=12000"]) == 2
    assert capsys.readouterr().err.strip() == "tpjb: error: --at speed_rpm: given more than once"
    assert main(["rom", "predict", str(model), "--at", "speed_rpm=fast", "load_N=2500"]) == 2
    assert main(["rom", "fit", str(stores[0].path), "--out", str(tmp_path / "m.pkl")]) == 2
    assert "--out: the model file must end in .npz" in capsys.readouterr().err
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
def test_casadi_export_matches_predict_and_its_jacobian(models, method, tmp_path):
    """Named inputs and outputs, the same numbers as predict (1e-10), a Jacobian that matches
    central differences, and CasADi's own serialisation round trip."""
    import casadi as ca

    m = models[method]
    f = m.to_casadi(["eccentricity_ratio", "Kyy_N_m", "attitude_angle_deg", "pad_tilt_rad"])
    assert f.name_in() == ["speed_rpm", "load_N"]
    X = np.array([[7100.0, 1300.0], [12345.0, 3500.0]])
    pred = m.predict(X, std=False).outputs
    for x, i in zip(X, range(len(X))):
        out = f(speed_rpm=x[0], load_N=x[1])
        for k in ("eccentricity_ratio", "Kyy_N_m", "attitude_angle_deg"):
            assert float(out[k]) == pytest.approx(float(pred[k][i]), rel=1e-10, abs=1e-12)
        np.testing.assert_allclose(np.asarray(out["pad_tilt_rad"].full()).ravel(), pred["pad_tilt_rad"][i],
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

    m = ReducedBearing(RBFInterpolant()).fit(stores[0])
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


# -- a bearing fed through sumps: the regimes ---------------------------------------------------
STEP1_SPACE = {"base": case_dict(STEP1_CASE, solver={"n_theta": 12, "n_z": 4}),
               "parameters": {"speed_rpm": {"low": 2000.0, "high": 6000.0},
                              "load_N": {"low": 400.0, "high": 2000.0, "scale": "log"},
                              "supply_pressure_Pa": {"low": 1e5, "high": 1.2e6},
                              "supply_temperature_C": {"low": 40.0, "high": 70.0}}}


def _fractions(arrays):
    """(n, n_sumps) each sump's full-model pressure over the supply pressure, clipped at 0."""
    p = np.asarray(arrays["outputs"]["sump_pressure_Pa"], float)
    return np.maximum(p, 0.0) / arrays["inputs"][:, [2]]


@pytest.fixture(scope="module")
def step1(tmp_path_factory):
    """48 Sobol training and 16 LHS test runs of the Step-1 bearing on its sumps (coarse mesh;
    9 training and 3 test runs drain a sump), and its reduced models: the default region
    (pressurised) and region='all'."""
    train, test = train_test_stores(tmp_path_factory.mktemp("rom_step1"), STEP1_SPACE, 48, 16)
    return {"pressurised": ReducedBearing().fit(train),
            "all": ReducedBearing(region="all").fit(train),
            "train": train.to_arrays(), "test": test.to_arrays(), "test_store": test}


def test_sump_fractions_agree_with_the_full_model_on_held_out_runs(step1):
    """Each sump's pressure over the supply pressure, fitted on every run (drained ones too),
    within 2 % of the supply pressure on the held-out runs, drained sumps included."""
    m, test = step1["pressurised"], step1["test"]
    assert m.sump_names_ == ["sump1_fraction", "sump2_fraction", "sump3_fraction", "sump4_fraction"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the drained test runs
        pred = m.predict(test["inputs"]).outputs
    truth = _fractions(test)
    assert (truth.min(axis=1) == 0).any() and (truth.min(axis=1) > 0.02).any()  # both regimes
    P = np.column_stack([pred[k] for k in m.sump_names_])
    assert np.abs(P - truth).max() < 0.02
    # and on the training runs, which the interpolant reproduces
    assert m.sump_models_[0].centers_.shape[0] == len(step1["train"]["inputs"])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        P = m.predict(step1["train"]["inputs"]).outputs
    np.testing.assert_allclose(np.column_stack([P[k] for k in m.sump_names_]),
                               _fractions(step1["train"]), atol=1e-9)
    with pytest.warns(UserWarning, match="a sump drains"):
        m.predict(test["inputs"])


def test_the_other_outputs_are_fitted_on_the_pressurised_runs_only(step1):
    """n_fed_ is the number of training runs whose sumps all hold pressure, the regressions
    and the POD bases saw those alone, and on the held-out runs whose sumps all hold pressure
    the eccentricity and the cross-coupled stiffness, which step at the drained front, are
    more accurate than the fit over every run: Kxy twice, the eccentricity five times where
    every sump holds >= 2 % (measured: 1.4 % against 4.1 %, 0.7 % against 5.0 %)."""
    m, every, train = step1["pressurised"], step1["all"], step1["train"]
    pressurised = _fractions(train).min(axis=1) > 0
    assert 0 < pressurised.sum() < len(pressurised)
    assert m.n_fed_ == pressurised.sum() and m.fed_fraction_ == pressurised.mean()
    assert m.scalar_models_[0].centers_.shape[0] == m.n_fed_
    assert m.weakest_sump_input_ and m.scalar_models_[0].n_features_in_ == len(m.names_) + 1
    assert all(c.centers_.shape[0] == m.n_fed_ for cm in m.coef_models_.values() for c in cm)
    assert every.n_fed_ == len(pressurised) and not every.weakest_sump_input_
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        P = m.predict(train["inputs"][pressurised]).outputs  # the interpolant's own runs
    np.testing.assert_allclose(P["Kxx_N_m"], train["outputs"]["Kxx_N_m"][pressurised], rtol=1e-7)
    test = step1["test"]
    wet = _fractions(test).min(axis=1) > 0

    regions = {k: held_out(model, test)["by_regime"]["regions"] for k, model in
               (("pressurised", m), ("all", every))}

    def p95(fit, regime, name):
        return regions[fit][regime]["outputs"][name]["rel"]["p95"]
    assert regions["pressurised"]["pressurised"]["n"] == wet.sum()
    assert p95("pressurised", "pressurised", "Kxy_N_m") < 0.5 * p95("all", "pressurised", "Kxy_N_m")
    assert p95("pressurised", "pressurised", "eccentricity_ratio") < \
        p95("all", "pressurised", "eccentricity_ratio")
    assert p95("pressurised", "above_margin", "eccentricity_ratio") < \
        0.2 * p95("all", "above_margin", "eccentricity_ratio")


def test_the_region_and_sump_outputs_survive_save_and_load(step1, tmp_path):
    X = step1["test"]["inputs"]
    for region in ("pressurised", "all"):
        m = step1[region]
        back = ReducedBearing.load(m.save(tmp_path / f"{region}.npz"))
        assert (back.region, back.n_fed_, back.sump_names_, back.weakest_sump_input_,
                back.input_transforms_) == (m.region, m.n_fed_, m.sump_names_,
                                            m.weakest_sump_input_, m.input_transforms_)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            a, b = m.predict(X, fields=True), back.predict(X, fields=True)
        assert all(np.array_equal(a.outputs[k], b.outputs[k]) for k in a.outputs)
        assert all(np.array_equal(a.fields[k], b.fields[k]) for k in a.fields)


def test_casadi_export_has_the_sump_fractions_equal_to_numpy(step1):
    """In the default outputs (the network optimiser holds each above its margin), the same
    numbers as predict, and a Jacobian that matches central differences."""
    import casadi as ca

    m = step1["pressurised"]
    f = m.to_casadi()
    assert set(m.sump_names_) <= set(f.name_out())
    X = step1["test"]["inputs"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pred = m.predict(X, std=False).outputs
    for i, x in enumerate(X):
        out = f(**dict(zip(m.names_, x)))
        for k in m.sump_names_ + ["eccentricity_ratio", "Kxy_N_m"]:
            assert float(out[k]) == pytest.approx(float(pred[k][i]), rel=1e-10, abs=1e-12), k
    p = ca.SX.sym("p")
    x0 = dict(zip(m.names_, X[0]))
    s = f(**{**x0, "supply_pressure_Pa": p})["sump1_fraction"]
    g, J = ca.Function("g", [p], [s]), ca.Function("J", [p], [ca.jacobian(s, p)])
    h = 1e-4 * x0["supply_pressure_Pa"]
    fd = (float(g(x0["supply_pressure_Pa"] + h)) - float(g(x0["supply_pressure_Pa"] - h))) / (2 * h)
    assert float(J(x0["supply_pressure_Pa"])) == pytest.approx(fd, rel=1e-5, abs=1e-14)


def test_report_states_the_errors_per_regime_and_the_leakage_against_the_supply_flow(step1, capsys):
    """The JSON's by_regime: the four regimes with their sizes (by the full model's weakest
    sump), each output's errors; the leakage flow, 0 where the sumps drain, relative to the
    supply flow (a finite share, not a division by zero)."""
    m, test = step1["pressurised"], step1["test"]
    rep = held_out(m, test)
    weakest = _fractions(test).min(axis=1)
    reg = rep["by_regime"]["regions"]
    assert [reg[k]["n"] for k in ("whole", "above_margin", "pressurised", "drained")] == \
        [len(weakest), (weakest >= 0.02).sum(), (weakest > 0).sum(), (weakest <= 0).sum()]
    assert rep["by_regime"]["training"] == {"region": "pressurised", "n_fed": m.n_fed_,
                                            "fraction": m.fed_fraction_}
    assert reg["above_margin"]["targets"] and all(c["met"] for c in reg["above_margin"]["targets"])
    leak, supply = (np.asarray(test["outputs"][k], float) for k in ("leakage_flow_m3_s",
                                                                    "supply_flow_m3_s"))
    pred = rep["_pred"].outputs["leakage_flow_m3_s"]
    assert rep["outputs"]["leakage_flow_m3_s"]["rel"]["max"] == pytest.approx(
        np.max(np.abs(pred - leak) / supply), rel=1e-12)
    assert rep["outputs"]["leakage_flow_m3_s"]["rel"]["max"] < 1.0
    assert reg["drained"]["outputs"]["sump1_fraction"]["rel"]["max"] < 0.02
    assert main(["rom", "report", str(m.save(step1["test_store"].path.parent / "m.npz")),
                 "--test", str(step1["test_store"].path)]) == 0
    out = capsys.readouterr()
    assert "every sump >= 2 %" in out.out and "targets: all met" in out.out and not out.err
