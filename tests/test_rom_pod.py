"""POD of one field: exact recovery of a low-dimensional affine snapshot set, truncation rules."""

import numpy as np
import pytest
from sklearn.exceptions import NotFittedError
from sklearn.utils.estimator_checks import parametrize_with_checks

from tpjb.errors import ConfigError
from tpjb.rom.pod import POD

K, N, P = 3, 50, 200


def affine_snapshots(rng, basis, offset, n):
    return rng.standard_normal((n, K)) @ basis + offset


@pytest.fixture
def space():
    rng = np.random.default_rng(7)
    basis = rng.standard_normal((K, P)) * np.array([[100.0], [10.0], [1.0]])  # uneven energies
    # An O(1) offset: a large one (1e5 Pa) would itself round the snapshots at eps * 1e5,
    # far above 1e-12 of their spread, and no basis could do better than that rounding.
    offset = 3.0 + rng.standard_normal(P)
    return rng, basis, offset


def test_affine_space_is_recovered_exactly(space):
    rng, basis, offset = space
    X = affine_snapshots(rng, basis, offset, N)
    pod = POD(energy=0.999999).fit(X)
    assert pod.n_modes_ == K
    assert pod.modes_.shape == (P, K)
    np.testing.assert_allclose(pod.modes_.T @ pod.modes_, np.eye(K), atol=1e-12)
    assert pod.projection_error(X).max() < 1e-12
    X_new = affine_snapshots(rng, basis, offset, 20)  # unseen snapshots of the same space
    assert pod.projection_error(X_new).max() < 1e-12
    np.testing.assert_allclose(pod.inverse_transform(pod.transform(X_new)), X_new, rtol=0,
                               atol=1e-12 * np.abs(X_new).max())


def test_singular_values_sorted_and_energy(space):
    rng, basis, offset = space
    pod = POD().fit(affine_snapshots(rng, basis, offset, N))
    s = pod.singular_values_
    assert len(s) == min(N, P) and np.all(np.diff(s) <= 0.0)
    assert np.all(np.diff(pod.energy_) >= 0.0) and pod.energy_[-1] == pytest.approx(1.0)
    assert s[K] < 1e-12 * s[0]  # beyond the true rank: numerical zeros, never modes
    assert POD(n_modes=10).fit(affine_snapshots(rng, basis, offset, N)).n_modes_ == K


def test_tol_truncation_meets_tol_on_training_data():
    rng = np.random.default_rng(3)
    # a decaying spectrum, so that the tolerance picks an intermediate number of modes
    X = (rng.standard_normal((60, 30)) * 0.7 ** np.arange(30)) @ rng.standard_normal((30, 120))
    for tol in (0.3, 0.05, 1e-3):
        pod = POD(tol=tol).fit(X)
        Xc = X - pod.mean_
        err = np.linalg.norm(X - pod.inverse_transform(pod.transform(X))) / np.linalg.norm(Xc)
        assert err <= tol
        fewer = POD(n_modes=pod.n_modes_ - 1).fit(X)  # the smallest such k
        assert np.linalg.norm(X - fewer.inverse_transform(fewer.transform(X))) / np.linalg.norm(Xc) > tol


def test_round_trip_scaling_and_one_snapshot(space):
    rng, basis, offset = space
    X = affine_snapshots(rng, basis, offset, N)
    for center, scale in ((True, True), (True, False), (False, True)):
        pod = POD(n_modes=K + (not center), center=center, scale=scale).fit(X)
        A = pod.transform(X)
        assert A.shape == (N, pod.n_modes_)
        np.testing.assert_allclose(pod.transform(pod.inverse_transform(A)), A, atol=1e-9)
        np.testing.assert_allclose(pod.inverse_transform(A), X, rtol=0, atol=1e-12 * np.abs(X).max())
    pod = POD().fit(X)
    assert pod.scale_ == pytest.approx(np.sqrt(np.mean((X - X.mean(0)) ** 2)))
    assert pod.transform(X[:1]).shape == (1, K) and pod.inverse_transform(np.zeros((1, K))).shape == (1, P)
    assert pod.projection_error(X[:1]).shape == (1,)
    # one snapshot: nothing is left after centring, so the model is the mean alone
    one = POD().fit(X[:1])
    assert one.n_modes_ == 0 and one.projection_error(X[:1])[0] == 0.0


@pytest.mark.parametrize("kwargs", [{"energy": 0.0}, {"energy": 1.5}, {"n_modes": 0}, {"n_modes": 2.5},
                                    {"tol": 0.0}, {"tol": 1.0}, {"center": "yes"}])
def test_bad_arguments(kwargs):
    with pytest.raises(ConfigError):
        POD(**kwargs).fit(np.random.default_rng(0).standard_normal((5, 4)))


def test_bad_data():
    X = np.random.default_rng(0).standard_normal((5, 4))
    with pytest.raises(NotFittedError):
        POD().transform(X)
    for bad in (X[0], np.zeros((0, 4)), np.where(X > 1, np.nan, X)):
        with pytest.raises(ConfigError):
            POD().fit(bad)
    pod = POD().fit(X)
    for bad in (X[:, :3], X[0]):  # a snapshot is a row of a 2-D array, as scikit-learn has it
        with pytest.raises(ConfigError):
            pod.transform(bad)
    with pytest.raises(ConfigError):
        pod.inverse_transform(np.zeros(pod.n_modes_))
    with pytest.raises(ConfigError):
        pod.inverse_transform(np.zeros((2, pod.n_modes_ + 1)))


def test_state_round_trip_reproduces_the_basis_exactly(space):
    rng, basis, offset = space
    X = affine_snapshots(rng, basis, offset, N)
    pod = POD(n_modes=2).fit(X)
    back = POD.from_state(*pod.to_state())
    A = pod.transform(X)
    np.testing.assert_array_equal(back.transform(X), A)
    np.testing.assert_array_equal(back.inverse_transform(A), pod.inverse_transform(A))
    assert back.n_modes_ == 2 and back.get_params() == pod.get_params()
    params, arrays = pod.to_state()
    with pytest.raises(ConfigError, match=r"modes_: must have shape \(200, n\)"):
        POD.from_state(params, {**arrays, "modes_": arrays["modes_"][:10]})


@parametrize_with_checks([POD()])
def test_scikit_learn_estimator_checks(estimator, check):
    check(estimator)
