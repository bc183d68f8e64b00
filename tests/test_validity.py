"""Validity as outputs (issue 21, item 2): every surrogate export carries its domain.

``BearingLaws`` and ``ReducedBearing`` exports have ``out_of_box`` (the L1 distance outside
the fitted box, in spans of each input; exactly 0 inside) and the laws each sump's pressure
over the supply pressure (``sump<i>_fraction``), the same numbers in numpy and CasADi; the
CasADi functions are finite, values and Jacobians, at any input, and the guards that make them
so are the identity inside the box."""

import itertools
import warnings
from itertools import pairwise
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from conftest import case_dict

from tpjb.cli import main
from tpjb.errors import ConfigError
from tpjb.fullmodel.validation.flow_rates import STEP1_CASE
from tpjb.rom import reduced
from tpjb.rom.reduced import ReducedBearing
from tpjb.rom.regression import MLP, GaussianProcess, RBFInterpolant
from tpjb.surrogates.casadi_files import load_function
from tpjb.surrogates.laws import forms as laws_module
from tpjb.surrogates.laws.bearing import BearingLaws, load
from tpjb.surrogates.laws.forms import OPERATING
from tpjb.surrogates.network.components import load_bearing_function
from tpjb.training.design import make_design
from tpjb.training.runner import run
from tpjb.training.space import make_space
from tpjb.training.store import Store

ROOT = Path(__file__).resolve().parents[1]
LAWS = {"step1": ROOT / "examples" / "gejb200m05_laws.json",          # sumps, isothermal
        "rig_geometry": ROOT / "docs" / "laws" / "rig_geometry" / "laws.json",  # geometry inputs
        "rig_tehd": ROOT / "docs" / "laws" / "rig_tehd" / "laws.json"}  # sumps, thermal
ABSURD = (0.0, -1.0, 1e-300, 1e300, -1e300)
ABSURD_C = ABSURD + (-300.0, 1e4)  # temperatures
COMBINED, COMBINED_C = (0.0, -1.0, 1e-300, 1e300), (-300.0, 1e4)
STEP1_SPACE = {"base": case_dict(STEP1_CASE, solver={"n_theta": 12, "n_z": 4}),
               "parameters": {"speed_rpm": {"low": 2000.0, "high": 6000.0},
                              "load_N": {"low": 400.0, "high": 2000.0, "scale": "log"},
                              "supply_pressure_Pa": {"low": 1e5, "high": 1.2e6},
                              "supply_temperature_C": {"low": 40.0, "high": 70.0}}}
ROM_OUTPUTS = ("supply_flow_m3_s", "eccentricity_ratio", "power_loss_W", "Kxx_N_m", "Kxy_N_m",
               "Cyy_N_s_m")


def absurd_points(names, low, high):
    """Each input alone at every absurd value (the others at the box centre), every input at
    once at each, and the operating inputs in every combination of COMBINED (COMBINED_C for
    the temperature)."""
    mid = (low + high) / 2
    values = [ABSURD_C if k == "supply_temperature_C" else ABSURD for k in names]
    pts = []
    for j, vals in enumerate(values):
        for v in vals:
            x = mid.copy()
            x[j] = v
            pts.append(x)
    pts += [np.full(len(mid), v) for v in ABSURD]
    ops = [j for j, k in enumerate(names) if k in OPERATING]
    for combo in itertools.product(*[COMBINED_C if names[j] == "supply_temperature_C" else
                                     COMBINED for j in ops]):
        x = mid.copy()
        x[ops] = combo
        pts.append(x)
    return np.array(pts)


def in_box_points(low, high, n=50, seed=0):
    """The box's corners and ``n`` random interior points."""
    corners = np.array(list(itertools.product(*zip(low, high))))
    return np.vstack([corners, low + (high - low) * np.random.default_rng(seed).random(
        (n, len(low)))])


def out_of_box_points(low, high, n=60, seed=1):
    """Random positive points of the box stretched a factor (high / low) each way (so each lies
    outside in one input or more, all inputs positive); every low is positive here."""
    u = np.random.default_rng(seed).uniform(-0.6, 1.6, (n, len(low)))
    X = low * (high / low) ** u
    outside = np.any((X < low) | (X > high), axis=1)
    return X[outside]


def l1_outside(X, low, high):
    """The measure's definition, written here independently of the code under test."""
    return np.sum((np.maximum(low - X, 0.0) + np.maximum(X - high, 0.0)) / (high - low), axis=1)


def evaluate(f, X):
    """Every output of ``f`` (scalar inputs, names_ order) at the rows of X: name -> (n,)."""
    res = f.map(len(X))(*[x[None, :] for x in X.T])
    res = res if isinstance(res, (list, tuple)) else [res]
    return {k: np.asarray(v).ravel() for k, v in zip(f.name_out(), res)}


def jacobian_finite(f, X) -> bool:
    xs = ca.SX.sym("x", f.n_in())
    outs = f.call(ca.vertsplit(xs))
    J = ca.Function("J", [xs], [ca.jacobian(ca.vertcat(*[ca.vec(o) for o in outs]), xs)])
    return bool(np.all(np.isfinite(np.asarray(J.map(len(X))(X.T)))))


class UntrainedMLP(MLP):
    """The MLP with seeded random weights instead of training (no torch, whose first use costs
    seconds): its export being finite at any input and equal to predict holds for any weights."""

    def _fit_scaled(self, U, Ys):
        rng = np.random.default_rng(self.random_state)
        widths = [U.shape[1], *self.hidden, Ys.shape[1]]
        self.weights_ = [(rng.normal(size=(b, a)), rng.normal(size=b)) for a, b in pairwise(widths)]
        self.loss_ = float("nan")


@pytest.fixture(scope="module", params=list(LAWS))
def laws(request):
    return load(LAWS[request.param])


# -- the laws ------------------------------------------------------------------------------
def test_laws_export_names_its_validity_outputs(laws):
    sumps = [] if laws.sumps_ is None else [f"sump{i + 1}_fraction"
                                            for i in range(len(laws.sumps_.draws_))]
    assert laws.validity_outputs_ == ["out_of_box"] + sumps
    assert laws.to_casadi().name_out() == laws.outputs_
    assert laws.outputs_[-len(laws.validity_outputs_):] == laws.validity_outputs_


def test_laws_export_is_finite_at_any_input(laws):
    X = absurd_points(laws.names_, laws.low_, laws.high_)
    f = laws.to_casadi()
    out = evaluate(f, X)
    for k, v in out.items():
        assert np.all(np.isfinite(v)), (k, X[~np.isfinite(v)][:3])
    assert np.all(out["out_of_box"] > 0)
    assert jacobian_finite(f, X)


def test_laws_out_of_box_is_zero_inside_and_the_distance_outside_equal_to_numpy(laws):
    f = laws.to_casadi()
    X = in_box_points(laws.low_, laws.high_)
    assert np.all(evaluate(f, X)["out_of_box"] == 0.0)
    assert np.all(laws.predict(X, ["out_of_box"])["out_of_box"] == 0.0)
    Y = out_of_box_points(laws.low_, laws.high_)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ref = laws.predict(Y)
    assert any("outside the fitted range" in str(w.message) for w in caught)
    assert len(Y) > 30 and np.all(ref["out_of_box"] > 0)
    np.testing.assert_allclose(ref["out_of_box"], l1_outside(Y, laws.low_, laws.high_),
                               rtol=1e-12)
    for P in (X, Y):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # outside the box; drained sumps
            ref = laws.predict(P)
        got = evaluate(f, P)
        for k in laws.outputs_:
            # the validity outputs to 1e-12; the laws to test_laws' 1e-10 (a cross term near its
            # zero loses digits to cancellation, differently in the two evaluation orders)
            rtol = 1e-12 if k in laws.validity_outputs_ else 1e-10
            np.testing.assert_allclose(got[k], ref[k], rtol=rtol, atol=0, err_msg=k)


@pytest.mark.parametrize("name", ["step1", "rig_tehd"])
def test_sump_fractions_are_the_sump_pressures_over_the_supply_pressure(name):
    laws = load(LAWS[name])
    P = np.vstack([in_box_points(laws.low_, laws.high_),
                   out_of_box_points(laws.low_, laws.high_)])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = laws.predict(P)
    p = P[:, laws.names_.index("supply_pressure_Pa")]
    for i in range(len(laws.sumps_.draws_)):
        x = out[f"sump{i + 1}_fraction"]
        np.testing.assert_allclose(x, out[f"sump{i + 1}_pressure_Pa"] / p, rtol=1e-12, atol=0)
        assert np.all((x >= 0) & (x <= 1))
    # and the exported fraction holds at zero supply pressure, where the ratio is 0 / 0
    f = laws.to_casadi([f"sump{i + 1}_fraction" for i in range(len(laws.sumps_.draws_))])
    x0 = (laws.low_ + laws.high_) / 2
    x0[laws.names_.index("supply_pressure_Pa")] = 0.0
    assert all(0.0 <= float(v) <= 1.0 for v in f(*x0))


@pytest.mark.filterwarnings("ignore:laws.predict")  # drained sumps in the box
def test_laws_inside_the_box_are_the_unguarded_laws(laws, monkeypatch):
    """The input clip, the feature and exponent saturations act only outside the box: with
    them disabled every output is the same number, in numpy and CasADi."""
    X = in_box_points(laws.low_, laws.high_)
    guarded, f = laws.predict(X), evaluate(laws.to_casadi(), X)
    monkeypatch.setattr(laws_module, "saturate", lambda x, a, c, ops=None: x)
    monkeypatch.setattr(BearingLaws, "_generous_box",
                        lambda self: [(-np.inf, np.inf)] * len(self.names_))
    bare, g = laws.predict(X), evaluate(laws.to_casadi(), X)
    for k in laws.outputs_:
        assert np.array_equal(guarded[k], bare[k]) and np.array_equal(f[k], g[k]), k


def test_laws_predict_still_refuses_a_non_positive_speed():
    laws = load(LAWS["step1"])
    with pytest.raises(ConfigError, match="speed_rpm must be > 0"):
        laws.predict([[0.0, 800.0, 3e5, 50.0]])


def test_laws_export_cli_writes_the_validity_outputs(tmp_path, capsys):
    path = tmp_path / "laws.casadi"
    assert main(["laws", "export", str(LAWS["step1"]), "--out", str(path)]) == 0
    assert "out_of_box, sump1_fraction" in capsys.readouterr().out
    f = load_function(path, "test")  # the whitelisting reader: tanh and fmin are plain SX
    laws = load(LAWS["step1"])
    assert f.name_out() == laws.outputs_
    x = np.array([[1500.0, 40.0, 0.0, 90.0]])
    a, b = evaluate(f, x), evaluate(laws.to_casadi(), x)
    assert all(np.isfinite(a[k]).all() and np.array_equal(a[k], b[k]) for k in a)
    assert a["out_of_box"][0] > 0


def test_network_reads_the_training_box_of_a_laws_file():
    f, bounds = load_bearing_function(LAWS["step1"], "bearing.file")
    laws = load(LAWS["step1"])
    assert bounds == {k: (lo, hi) for k, lo, hi in zip(laws.names_, laws.low_, laws.high_)}
    assert {"out_of_box", "sump1_fraction"} <= set(f.name_out())


# -- the reduced model -----------------------------------------------------------------------
@pytest.fixture(scope="module")
def roms(tmp_path_factory):
    """Reduced models of 12 Step-1 runs on a coarse mesh (the supply flow through the orifice
    transform, the load on a log scale): the RBF with the fields, a GP and an MLP of the
    unbounded activation (relu: it grows linearly away from the data)."""
    store = Store(tmp_path_factory.mktemp("validity") / "train")
    run(make_design(make_space(STEP1_SPACE), 12, "sobol", seed=0), store, workers=1,
        progress=False)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # sklearn's length-scale bound warnings
        return {"rbf": ReducedBearing(RBFInterpolant(), outputs=ROM_OUTPUTS).fit(store),
                "gp": ReducedBearing(GaussianProcess(), fields=False,
                                     outputs=ROM_OUTPUTS).fit(store),
                "mlp": ReducedBearing(UntrainedMLP(hidden=(8, 8), activation="relu"),
                                      fields=False, outputs=ROM_OUTPUTS).fit(store)}


@pytest.mark.parametrize("method", ["rbf", "gp", "mlp"])
def test_rom_export_is_finite_at_any_input(roms, method):
    m = roms[method]
    f = m.to_casadi(fields=list(m.pods_))
    assert f.name_out() == list(m.columns_) + ["out_of_box"] + list(m.pods_)
    X = absurd_points(m.names_, m.low_, m.high_)
    out = evaluate(f, X)
    for k, v in out.items():
        assert np.all(np.isfinite(v)), k
    assert np.all(out["out_of_box"] > 0)
    assert jacobian_finite(m.to_casadi(), X)  # the scalars (a field's Jacobian is large)


@pytest.mark.parametrize("method", ["rbf", "gp", "mlp"])
def test_rom_out_of_box_is_zero_inside_and_the_distance_outside_equal_to_numpy(roms, method):
    m = roms[method]
    f = m.to_casadi()
    X, Y = in_box_points(m.low_, m.high_), out_of_box_points(m.low_, m.high_)
    inside = m.predict(X, std=False)
    assert np.all(inside.out_of_box == 0.0) and np.all(evaluate(f, X)["out_of_box"] == 0.0)
    with pytest.warns(UserWarning, match="outside the training box"):
        outside = m.predict(Y, std=False)
    assert np.all(outside.out_of_box > 0)
    np.testing.assert_allclose(outside.out_of_box, l1_outside(Y, m.low_, m.high_), rtol=1e-12)
    for P, pred in ((X, inside), (Y, outside)):
        got = evaluate(f, P)
        np.testing.assert_allclose(got["out_of_box"], pred.out_of_box, rtol=1e-12, atol=0)
        for k in m.columns_:  # the regressions' own CasADi agreement (test_rom_reduced)
            np.testing.assert_allclose(got[k], pred.outputs[k], rtol=1e-10, atol=1e-12,
                                       err_msg=k)


@pytest.mark.parametrize("method", ["rbf", "gp", "mlp"])
def test_rom_inside_the_box_is_the_unguarded_model(roms, method, monkeypatch):
    m = roms[method]
    X = in_box_points(m.low_, m.high_)
    guarded, fields = m.predict(X), m.fields(X)
    monkeypatch.setattr(reduced, "saturate", lambda x, a=None, c=None, lib=None: x)
    monkeypatch.setattr(ReducedBearing, "_generous_box",
                        lambda self: (np.full(len(self.names_), -np.inf),
                                      np.full(len(self.names_), np.inf)))
    bare, bare_fields = m.predict(X), m.fields(X)
    for k in m.columns_:
        assert np.array_equal(guarded.outputs[k], bare.outputs[k]), k
        assert np.array_equal(guarded.std[k], bare.std[k], equal_nan=True), k
    assert all(np.array_equal(fields[k], bare_fields[k]) for k in fields)


def test_rom_predict_refuses_a_non_positive_log_scale_input(roms):
    with pytest.raises(ConfigError, match="load_N must be > 0"):
        roms["rbf"].predict([[3000.0, 0.0, 3e5, 50.0]])
