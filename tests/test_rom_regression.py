"""Regressions parameters -> outputs: accuracy on a smooth function, CasADi export, the fitted
state as arrays, scikit-learn's estimator checks.

Test function of 4 inputs with very different ranges (the last one nearly irrelevant), on a
scaled Sobol design of 150 points, checked on 200 uniform random points of the same box.
Errors are relative to the output range over the test points. Measured (this machine):
max error GP Matern 5/2 2.2e-3, RBF thin-plate 4.5e-2, RBF quintic 9.3e-3, MLP (1000 epochs)
3.8e-3; the tolerances below leave a factor 2 or more of margin.
"""

import casadi as ca
import numpy as np
import pytest
from scipy.interpolate import RBFInterpolator
from scipy.stats import qmc
from sklearn.exceptions import NotFittedError
from sklearn.utils.estimator_checks import parametrize_with_checks

from tpjb.errors import ConfigError
from tpjb.rom.regression import MLP, GaussianProcess, RBFInterpolant

LOW = np.array([-1.0, -1.0, 0.0, 100.0])
HIGH = np.array([1.0, 1.0, 2.0, 200.0])


def f(X):
    return np.exp(0.5 * X[:, 0]) * np.sin(2.0 * X[:, 1]) + X[:, 2] ** 2 + 0.002 * X[:, 3]


def design(n=150, seed=1):
    return qmc.scale(qmc.Sobol(4, seed=seed).random_base2(8)[:n], LOW, HIGH)


X_TRAIN = design()
X_TEST = LOW + (HIGH - LOW) * np.random.default_rng(2).random((200, 4))

MODELS = {  # name -> (estimator, max relative test error it must meet)
    "gp": (GaussianProcess(), 1e-2),
    "rbf_tps": (RBFInterpolant(), 1e-1),
    "rbf_quintic": (RBFInterpolant(kernel="quintic", degree=2), 2e-2),
    "mlp": (MLP(epochs=1000), 5e-2),
}


@pytest.fixture(scope="module")
def fitted():
    y = f(X_TRAIN)
    return {name: est.fit(X_TRAIN, y) for name, (est, _) in MODELS.items()}


@pytest.mark.parametrize("name", MODELS)
def test_accuracy_on_smooth_function(fitted, name):
    y = f(X_TEST)
    pred = fitted[name].predict(X_TEST)
    assert pred.shape == y.shape
    assert np.abs(pred - y).max() / np.ptp(y) < MODELS[name][1]


def test_training_points_reproduced(fitted):
    y = f(X_TRAIN)
    gp = GaussianProcess(noise=1e-10).fit(X_TRAIN, y)  # with the default 1e-8: ~2e-6
    assert np.abs(gp.predict(X_TRAIN) - y).max() / np.abs(y).max() < 1e-6
    for name in ("rbf_tps", "rbf_quintic"):
        assert np.abs(fitted[name].predict(X_TRAIN) - y).max() / np.abs(y).max() < 1e-9


def test_gp_std_small_at_data_larger_away(fitted):
    gp = fitted["gp"]
    _, std_train = gp.predict(X_TRAIN, return_std=True)
    mean, std_test = gp.predict(X_TEST, return_std=True)
    np.testing.assert_array_equal(mean, gp.predict(X_TEST))
    assert std_train.max() < 1e-3 * gp.y_scale_[0]
    assert np.median(std_test) > 10.0 * std_train.max()
    far = gp.predict(np.array([[3.0, 3.0, 5.0, 500.0]]), return_std=True)[1]  # outside the box
    assert far[0] > std_test.max()


def test_rbf_matches_scipy_on_scaled_inputs(fitted):
    rbf = fitted["rbf_tps"]
    U = (X_TRAIN - rbf.x_low_) / (rbf.x_high_ - rbf.x_low_)
    ref = RBFInterpolator(U, f(X_TRAIN), kernel="thin_plate_spline", degree=1)
    V = (X_TEST - rbf.x_low_) / (rbf.x_high_ - rbf.x_low_)
    np.testing.assert_allclose(rbf.predict(X_TEST), ref(V), rtol=0, atol=1e-9 * np.ptp(f(X_TEST)))


def casadi_gap(est, X):
    F = est.to_casadi("plant")
    Y = np.atleast_2d(np.array([np.asarray(F(x)).ravel() for x in X]))
    P = est.predict(X).reshape(len(X), -1)
    return np.abs(Y - P).max() / est.y_scale_.max()


@pytest.mark.parametrize("name", MODELS)
def test_casadi_matches_predict(fitted, name):
    F = fitted[name].to_casadi("plant")
    assert isinstance(F, ca.Function) and F.name() == "plant" and F.size1_out(0) == 1
    assert casadi_gap(fitted[name], X_TEST) < 1e-10
    J = ca.Function("J", [F.mx_in(0)], [ca.jacobian(F(F.mx_in(0)), F.mx_in(0))])
    assert np.all(np.isfinite(np.asarray(J(X_TRAIN[0]))))  # finite derivatives at a data point


@pytest.mark.parametrize("est", [RBFInterpolant(kernel="linear", degree=0), RBFInterpolant(kernel="cubic"),
                                 MLP(hidden=(8, 8), activation="relu", epochs=50),
                                 MLP(hidden=(8,), activation="silu", epochs=50)],
                         ids=["rbf_linear", "rbf_cubic", "mlp_relu", "mlp_silu"])
def test_casadi_other_kernels(est):
    est.fit(X_TRAIN, f(X_TRAIN))
    assert casadi_gap(est, X_TEST) < 1e-10


def test_casadi_gp_rbf_kernel():
    # The squared-exponential GP is far worse conditioned (|alpha| ~ 1e5 here), so the numpy
    # and CasADi sums differ by rounding amplified to ~1e-9 of the output scale.
    gp = GaussianProcess(kernel="rbf", n_restarts=0).fit(X_TRAIN, f(X_TRAIN))
    assert casadi_gap(gp, X_TEST) < 1e-8


def test_multi_output_shapes_and_scaling():
    Y = np.column_stack([f(X_TRAIN), 1e4 * X_TRAIN[:, 0] * X_TRAIN[:, 2]])  # e.g. N/m and W
    for est in (GaussianProcess(n_restarts=0), RBFInterpolant(), MLP(hidden=(16,), epochs=200)):
        est.fit(X_TRAIN, Y)
        assert est.predict(X_TEST[:5]).shape == (5, 2)
        assert est.to_casadi()(X_TEST[0]).shape == (2, 1)
        assert casadi_gap(est, X_TEST[:20]) < 1e-10
    mean, std = GaussianProcess(n_restarts=0).fit(X_TRAIN, Y).predict(X_TEST[:5], return_std=True)
    assert mean.shape == std.shape == (5, 2) and std[:, 1].mean() > 100 * std[:, 0].mean()
    est = RBFInterpolant().fit(X_TRAIN, Y[:, :1])
    assert est.predict(X_TEST[:5]).shape == (5, 1)


@pytest.mark.parametrize("name", MODELS)
def test_state_round_trip_reproduces_predict_exactly(fitted, name):
    est = fitted[name]
    params, arrays = est.to_state()
    assert all(isinstance(a, np.ndarray) and a.dtype.kind in "fi" for a in arrays.values())
    back = type(est).from_state(params, arrays)
    np.testing.assert_array_equal(back.predict(X_TEST), est.predict(X_TEST))
    assert back.get_params() == est.get_params()
    if name == "gp":
        np.testing.assert_array_equal(back.predict(X_TEST, return_std=True)[1],
                                      est.predict(X_TEST, return_std=True)[1])


def test_state_is_checked_on_import(fitted):
    params, arrays = fitted["rbf_tps"].to_state()
    with pytest.raises(ConfigError, match="missing fitted array 'weights_'"):
        RBFInterpolant.from_state(params, {k: v for k, v in arrays.items() if k != "weights_"})
    with pytest.raises(ConfigError, match=r"weights_: must have shape \(150, 1\)"):
        RBFInterpolant.from_state(params, {**arrays, "weights_": arrays["weights_"][:-1]})
    with pytest.raises(ConfigError, match="must be an array of finite real numbers"):
        RBFInterpolant.from_state(params, {**arrays, "x_low_": np.full(4, np.inf)})
    with pytest.raises(ConfigError, match="unknown parameter 'shell'"):
        RBFInterpolant.from_state({**params, "shell": "rm"}, arrays)
    params, arrays = fitted["gp"].to_state()
    with pytest.raises(ConfigError, match="diagonal of L_"):
        GaussianProcess.from_state(params, {**arrays, "L_": np.zeros_like(arrays["L_"])})


def _expected_failures(est):
    """Checks a default estimator fails by design, with the reason."""
    if isinstance(est, RBFInterpolant):
        return {"check_positive_only_tag_during_fit": "the iris data have duplicate rows, which "
                "an exact interpolant (smoothing=0) cannot fit: a singular system, a ConfigError"}
    return {}


# small fits for speed: the checks test the conventions, not the accuracy
@pytest.mark.filterwarnings("ignore::sklearn.exceptions.ConvergenceWarning")  # GP length scales at a bound
@parametrize_with_checks([RBFInterpolant(), GaussianProcess(n_restarts=0),
                          MLP(hidden=(4,), epochs=10, lbfgs_iter=20)],
                         expected_failed_checks=_expected_failures)
def test_scikit_learn_estimator_checks(estimator, check):
    check(estimator)


def test_mlp_deterministic_and_threads_restored():
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(3)  # fit runs on 1 thread and must put 3 back
    try:
        state = torch.random.get_rng_state()
        a = MLP(hidden=(8,), epochs=30).fit(X_TRAIN, f(X_TRAIN))
        b = MLP(hidden=(8,), epochs=30).fit(X_TRAIN, f(X_TRAIN))
        assert torch.get_num_threads() == 3
    finally:
        torch.set_num_threads(before)
    assert torch.equal(torch.random.get_rng_state(), state)  # the global generator is untouched
    np.testing.assert_array_equal(a.predict(X_TEST), b.predict(X_TEST))


@pytest.mark.parametrize("est", [GaussianProcess(kernel="laplace"), GaussianProcess(noise=0.0),
                                 GaussianProcess(n_restarts=-1), RBFInterpolant(kernel="gaussian"),
                                 RBFInterpolant(kernel="quintic", degree=1), RBFInterpolant(smoothing=-1.0),
                                 MLP(hidden=(0,)), MLP(activation="sigmoid"), MLP(lr=0.0), MLP(threads=0),
                                 MLP(lbfgs_iter=0)])
def test_bad_hyperparameters(est):
    with pytest.raises(ConfigError):
        est.fit(X_TRAIN[:20], f(X_TRAIN[:20]))


@pytest.mark.parametrize("cls", [GaussianProcess, RBFInterpolant, MLP])
def test_bad_data(cls):
    X, y = X_TRAIN[:20], f(X_TRAIN[:20])
    with pytest.raises(NotFittedError):
        cls().predict(X)
    bad_fits = [(X[:, 0], y), (X, y[:-1]), (np.where(X > 1.5, np.nan, X), y), (X, np.full(20, np.inf))]
    for Xb, yb in bad_fits:
        with pytest.raises(ConfigError):
            cls().fit(Xb, yb)
    est = cls(**({"epochs": 5} if cls is MLP else {})).fit(X, y)
    for Xb in (X[:, :3], X[0], np.full((2, 4), np.nan)):
        with pytest.raises(ConfigError):
            est.predict(Xb)
    with pytest.raises(ConfigError):
        est.to_casadi("not a name")


def test_rbf_degenerate_design():
    X = np.repeat(X_TRAIN[:10], 2, axis=0)  # every point twice: singular without smoothing
    with pytest.raises(ConfigError):
        RBFInterpolant().fit(X, f(X))
    assert np.all(np.isfinite(RBFInterpolant(smoothing=1e-6).fit(X, f(X)).predict(X_TEST)))
