"""Regressions from operating / design parameters to scalar outputs, each exportable to CasADi.

Three estimators share one contract: ``fit(X, Y)`` with X (n, d) parameters in physical units
and Y (n,) or (n, m) outputs in physical units (e.g. stiffness [N/m], power loss [W]);
``predict(X)`` returns the outputs in the same units and in the shape Y had. Internally the
inputs are mapped to the unit box of the training data (min-max, ``x_low_``/``x_high_``; a
constant input is only shifted) and each output column is standardised (``y_mean_``,
``y_scale_``), so hyperparameters such as length scales and learning rates are dimensionless.

The three follow scikit-learn's conventions (``sklearn.utils.estimator_checks`` passes in
``tests/test_rom_regression.py``, but for one named check the exact RBF interpolant cannot
meet: duplicate training points): parameters set in ``__init__`` only, input checks by
scikit-learn (``rom.estimator``) with a one-line ``ConfigError``, several outputs at once.
``to_state()`` / ``from_state()`` give and take the fitted state as arrays (the reduced
model's file holds these, never a pickle).

``to_casadi(name)`` writes the fitted model out as a plain CasADi SX expression of one input
x (d,) -> y (m,), with the fitted parameters as constants (no callbacks), so that it can sit
inside an optimal-control or estimation problem and be differentiated there.

* ``GaussianProcess``: one scikit-learn GP fit per output, constant * anisotropic Matern 5/2
  (or RBF) kernel with a fixed nugget ``noise`` (variance in standardised output units); the
  posterior is kept as arrays; predictive std available. CasADi export: the posterior mean.
* ``RBFInterpolant``: polyharmonic radial basis interpolation with a polynomial tail, the
  interpolation system solved here (the same kernel formulas in numpy and CasADi).
* ``MLP``: float64 multilayer perceptron trained with torch (full-batch Adam, then L-BFGS);
  the weights are kept as numpy arrays, so predicting, exporting and loading need no torch.
"""

from __future__ import annotations

import copy
import math
import warnings
from itertools import combinations_with_replacement, pairwise
from numbers import Integral, Real

import numpy as np
import scipy.linalg
from scipy.spatial.distance import cdist
from scipy.special import expit
from sklearn.base import BaseEstimator, RegressorMixin
from sklearn.utils.validation import check_is_fitted

from tpjb.errors import ConfigError

from .estimator import Estimator

# sqrt(r2 + R2_TINY) keeps the CasADi derivative of a distance finite at a training point
# (sqrt'(0) = inf times a zero chain factor is NaN); the shift is far below rounding otherwise.
R2_TINY = 1e-30
# log(r2 + LOG_TINY) makes r^2 log r exactly 0 at r = 0 in numpy and CasADi alike (0 * finite)
# and leaves every representable r2 > 0 unchanged.
LOG_TINY = 1e-300


def _is_int(v) -> bool:
    return isinstance(v, Integral) and not isinstance(v, bool)


def _is_real(v) -> bool:
    return isinstance(v, Real) and not isinstance(v, bool) and math.isfinite(v)


class _Regressor(Estimator, RegressorMixin, BaseEstimator):
    """Input/output scaling, shape checks, the fitted state and the CasADi wrapper shared by
    the estimators.

    A subclass implements ``_fit_scaled(U, Ys)``, ``_predict_scaled(U)`` and
    ``_casadi_scaled(u)`` on unit-box inputs U and standardised outputs Ys (n, m), and the
    ``_fitted_arrays`` / ``_set_fitted`` pair of its own fitted arrays (``rom.estimator``)."""

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.multi_output = True
        return tags

    def fit(self, X, y):
        """Fit to parameters ``X`` (n, d) and outputs ``y`` (n,) or (n, m); returns self."""
        self._check_params()
        X, Y = self._validate_fit(X, y, multi_output=True, y_numeric=True, ensure_min_samples=2)
        Y = np.asarray(Y, dtype=float)
        Y2 = Y.reshape(len(Y), -1)
        self.n_outputs_ = Y2.shape[1]
        self.y_ndim_ = Y.ndim
        self.x_low_ = X.min(axis=0)
        self.x_high_ = X.max(axis=0)
        self.y_mean_ = Y2.mean(axis=0)
        std = Y2.std(axis=0)
        self.y_scale_ = np.where(std > 0.0, std, 1.0)  # a constant output is only shifted
        self._fit_scaled(self._unit(X), (Y2 - self.y_mean_) / self.y_scale_)
        return self

    def _fitted_arrays(self) -> dict:
        return {"x_low_": self.x_low_, "x_high_": self.x_high_, "y_mean_": self.y_mean_,
                "y_scale_": self.y_scale_, "y_ndim_": np.array(self.y_ndim_)}

    def _set_fitted(self, arrays: dict) -> None:
        self.x_low_ = self._shape(arrays, "x_low_", (None,)).astype(float)
        d = len(self.x_low_)
        self.x_high_ = self._shape(arrays, "x_high_", (d,)).astype(float)
        self.y_mean_ = self._shape(arrays, "y_mean_", (None,)).astype(float)
        m = len(self.y_mean_)
        self.y_scale_ = self._shape(arrays, "y_scale_", (m,)).astype(float)
        ndim = self._shape(arrays, "y_ndim_", ())
        if d < 1 or m < 1 or int(ndim) not in (1, 2) or (int(ndim) == 1 and m != 1):
            raise ConfigError(f"{type(self).__name__}: inconsistent sizes ({d} inputs, {m} outputs, "
                              f"y of {int(ndim)} dimension(s))")
        if np.any(self.x_high_ < self.x_low_) or np.any(self.y_scale_ <= 0.0):
            raise ConfigError(f"{type(self).__name__}: x_high_ below x_low_ or y_scale_ <= 0")
        self.n_features_in_, self.n_outputs_, self.y_ndim_ = d, m, int(ndim)

    def _x_range(self) -> np.ndarray:
        span = self.x_high_ - self.x_low_
        return np.where(span > 0.0, span, 1.0)  # a constant input is only shifted

    def _unit(self, X) -> np.ndarray:
        return (X - self.x_low_) / self._x_range()

    def _checked_unit(self, X) -> np.ndarray:
        check_is_fitted(self)
        return self._unit(self._validate(X))

    def _to_output(self, Ys: np.ndarray) -> np.ndarray:
        Y = Ys * self.y_scale_ + self.y_mean_
        return Y[:, 0] if self.y_ndim_ == 1 else Y

    def predict(self, X):
        """Outputs at ``X`` (n, d), in the units and shape of the training ``Y``."""
        return self._to_output(self._predict_scaled(self._checked_unit(X)))

    def to_casadi(self, name: str = "f"):
        """``casadi.Function`` ``name``: x (d,) -> y (m,), the same map as ``predict``."""
        import casadi as ca

        check_is_fitted(self)
        if not isinstance(name, str) or not name.isidentifier():
            raise ConfigError(f"name: must be a valid identifier, got {name!r}")
        x = ca.SX.sym("x", self.n_features_in_)
        u = (x - ca.DM(self.x_low_)) / ca.DM(self._x_range())
        y = self._casadi_scaled(u) * ca.DM(self.y_scale_) + ca.DM(self.y_mean_)
        return ca.Function(name, [x], [y], ["x"], ["y"])


def _casadi_sq_dist(u, centers: np.ndarray):
    """SX column of squared distances from the SX point ``u`` (d,) to each row of ``centers``."""
    import casadi as ca

    diff = ca.repmat(u.T, centers.shape[0], 1) - ca.DM(centers)
    return ca.sum2(diff * diff)


class GaussianProcess(_Regressor):
    """Gaussian-process regression, one scikit-learn ``GaussianProcessRegressor`` per output.

    Kernel: ``C * Matern(nu=2.5)`` (``kernel="matern52"``) or ``C * RBF`` (``"rbf"``) with one
    length scale per input (bounds 1e-2..1e3 in unit-box units, so an irrelevant input can
    switch itself off), C in 1e-2..1e2 (the outputs are standardised). ``noise`` is a fixed
    nugget added to the kernel diagonal, a variance in standardised output units: with a
    tiny nugget the mean interpolates the training data. Hyperparameters by maximum marginal
    likelihood with ``n_restarts`` extra random starts (``random_state``).

    Fitted, per output column j: ``constant_[j]`` (C), ``length_scale_[j]`` (d,),
    ``alpha_[j]`` (n,) the posterior weights and ``L_[j]`` (n, n) the lower Cholesky factor
    of the kernel matrix with the nugget; ``X_train_`` (n, d) the unit-box training inputs;
    plus the scaling attributes.
    """

    def __init__(self, kernel="matern52", n_restarts=2, noise=1e-8, random_state=0):
        self.kernel = kernel
        self.n_restarts = n_restarts
        self.noise = noise
        self.random_state = random_state

    def _check_params(self):
        if self.kernel not in ("matern52", "rbf"):
            raise ConfigError(f"kernel: must be 'matern52' or 'rbf', got {self.kernel!r}")
        if not _is_int(self.n_restarts) or self.n_restarts < 0:
            raise ConfigError(f"n_restarts: must be an integer >= 0, got {self.n_restarts!r}")
        if not _is_real(self.noise) or not (0.0 < self.noise < 1.0):
            raise ConfigError(f"noise: must be > 0 and < 1, got {self.noise!r}")
        if self.random_state is not None and (not _is_int(self.random_state) or self.random_state < 0):
            raise ConfigError(f"random_state: must be None or an integer >= 0, got {self.random_state!r}")

    def _kernel(self, c, ell, fitting: bool = False):
        """C * Matern 5/2 (or RBF) with one length scale per input, as scikit-learn's kernel:
        while ``fitting`` with the hyperparameters' search bounds, else fixed."""
        from sklearn.gaussian_process.kernels import RBF, ConstantKernel, Matern

        lb = (1e-2, 1e3) if fitting else "fixed"
        shape = (Matern(length_scale=ell, length_scale_bounds=lb, nu=2.5) if self.kernel == "matern52"
                 else RBF(length_scale=ell, length_scale_bounds=lb))
        return ConstantKernel(c, constant_value_bounds=(1e-2, 1e2) if fitting else "fixed") * shape

    def _fit_scaled(self, U, Ys):
        from sklearn.gaussian_process import GaussianProcessRegressor

        d = U.shape[1]
        # normalize_y=False: the outputs are already standardised here, so the zero-mean,
        # unit-variance prior is the right one and the CasADi mean needs no extra shift.
        kernel = self._kernel(1.0, np.full(d, 0.5), fitting=True)
        gps = [GaussianProcessRegressor(kernel, alpha=self.noise, normalize_y=False,
                                        n_restarts_optimizer=self.n_restarts,
                                        random_state=self.random_state).fit(U, Ys[:, j])
               for j in range(Ys.shape[1])]
        self.X_train_ = U
        self.constant_ = np.array([gp.kernel_.k1.constant_value for gp in gps], dtype=float)
        self.length_scale_ = np.array([np.broadcast_to(gp.kernel_.k2.length_scale, (d,))
                                       for gp in gps], dtype=float)
        self.alpha_ = np.array([np.ravel(gp.alpha_) for gp in gps])
        self.L_ = np.array([gp.L_ for gp in gps])

    def _fitted_arrays(self) -> dict:
        return {**super()._fitted_arrays(), "X_train_": self.X_train_, "constant_": self.constant_,
                "length_scale_": self.length_scale_, "alpha_": self.alpha_, "L_": self.L_}

    def _set_fitted(self, arrays: dict) -> None:
        super()._set_fitted(arrays)
        d, m = self.n_features_in_, self.n_outputs_
        self.X_train_ = self._shape(arrays, "X_train_", (None, d)).astype(float)
        n = len(self.X_train_)
        self.constant_ = self._shape(arrays, "constant_", (m,)).astype(float)
        self.length_scale_ = self._shape(arrays, "length_scale_", (m, d)).astype(float)
        self.alpha_ = self._shape(arrays, "alpha_", (m, n)).astype(float)
        self.L_ = self._shape(arrays, "L_", (m, n, n)).astype(float)
        if np.any(self.constant_ <= 0.0) or np.any(self.length_scale_ <= 0.0) or \
                np.any(np.diagonal(self.L_, axis1=1, axis2=2) <= 0.0):
            raise ConfigError("GaussianProcess: constant_, length_scale_ and the diagonal of L_ "
                              "must be > 0")

    def _kernel_minus_one(self, r2, lib):
        """k(r2) / C - 1, computed without cancellation (see ``_mean_terms``)."""
        if self.kernel == "matern52":
            t = math.sqrt(5.0) * lib.sqrt(r2 + R2_TINY)
            p = t + t * t / 3.0
            return (1.0 + p) * lib.expm1(-t) + p  # (1 + t + t^2/3) exp(-t) - 1
        return lib.expm1(-0.5 * r2)

    def _mean_terms(self, j: int):
        """(C, length scales, sum(alpha)) of output ``j``.

        The mean C k(x, X) @ alpha is evaluated as C (sum(alpha) + (k / C - 1) @ alpha): with
        long length scales k ~ C and alpha is large and of both signs, so writing k out
        directly loses digits to cancellation and the numpy and CasADi values would differ
        by far more than rounding; k / C - 1 keeps its relative accuracy."""
        return float(self.constant_[j]), self.length_scale_[j], float(np.sum(self.alpha_[j]))

    def _predict_scaled(self, U):
        cols = []
        for j in range(self.n_outputs_):
            c, ell, asum = self._mean_terms(j)
            km1 = self._kernel_minus_one(cdist(U / ell, self.X_train_ / ell, "sqeuclidean"), np)
            cols.append(c * (asum + km1 @ self.alpha_[j]))
        return np.column_stack(cols)

    def _std_scaled(self, U):
        """Posterior std (n, m) of the standardised outputs: sqrt(k(x, x) - v.v) with
        v = L^-1 k(X, x), as scikit-learn's GaussianProcessRegressor computes it."""
        cols = []
        for j in range(self.n_outputs_):
            k = self._kernel(self.constant_[j], self.length_scale_[j])
            V = scipy.linalg.solve_triangular(self.L_[j], k(U, self.X_train_).T, lower=True,
                                              check_finite=False)
            var = k.diag(U).copy()
            var -= np.einsum("ij,ji->i", V.T, V)
            cols.append(np.sqrt(np.maximum(var, 0.0)))  # rounding can make it slightly negative
        return np.column_stack(cols)

    def predict(self, X, return_std=False):
        """Posterior mean at ``X`` (n, d); with ``return_std`` also the predictive std (of the
        mean function, without the nugget), both in the units and shape of the training y."""
        if not return_std:
            return super().predict(X)
        U = self._checked_unit(X)
        std = self._std_scaled(U) * self.y_scale_
        return self._to_output(self._predict_scaled(U)), (std[:, 0] if self.y_ndim_ == 1 else std)

    def _casadi_scaled(self, u):
        import casadi as ca

        outs = []
        for j in range(self.n_outputs_):
            c, ell, asum = self._mean_terms(j)
            km1 = self._kernel_minus_one(_casadi_sq_dist(u / ca.DM(ell), self.X_train_ / ell), ca)
            outs.append(c * (asum + ca.dot(km1, ca.DM(self.alpha_[j]))))
        return ca.vertcat(*outs)


# Polyharmonic kernels phi(r2) of the squared distance, each with the lowest polynomial degree
# that makes the interpolation system uniquely solvable (conditionally positive definite order - 1).
RBF_KERNELS = {"linear": 0, "thin_plate_spline": 1, "cubic": 1, "quintic": 2}


def _rbf_kernel(kind: str, r2, lib):
    """phi(r2) with numpy or casadi as ``lib`` (the same formula in both, so the two agree)."""
    if kind == "linear":
        return -lib.sqrt(r2)
    if kind == "thin_plate_spline":
        return 0.5 * r2 * lib.log(r2 + LOG_TINY)  # r^2 log r, exactly 0 at r = 0
    if kind == "cubic":
        return r2**1.5
    return -(r2**2.5)


def _exponents(d: int, degree: int) -> np.ndarray:
    """Exponent rows (q, d) of all monomials of total degree <= ``degree`` in d variables."""
    rows = [np.zeros(d, dtype=int)]
    for deg in range(1, degree + 1):
        for combo in combinations_with_replacement(range(d), deg):
            rows.append(np.bincount(combo, minlength=d))
    return np.array(rows, dtype=int).reshape(-1, d)


class RBFInterpolant(_Regressor):
    """Radial basis function interpolant on the unit-box inputs.

    ``s(u) = sum_i w_i phi(|u - u_i|^2) + sum_j c_j p_j(u)`` with polyharmonic ``kernel``
    (linear -r, thin_plate_spline r^2 log r, cubic r^3, quintic -r^5) and the monomials p_j of
    total degree <= ``degree`` (at least the kernel's minimum: 0, 1, 1, 2). ``smoothing`` >= 0
    is added to the kernel diagonal; 0 interpolates the training data exactly.

    Fitted: ``centers_`` (n, d) unit-box training inputs, ``weights_`` (n, m), ``exponents_``
    (q, d), ``poly_coeffs_`` (q, m), in standardised output units.
    """

    def __init__(self, kernel="thin_plate_spline", degree=1, smoothing=0.0):
        self.kernel = kernel
        self.degree = degree
        self.smoothing = smoothing

    def _check_params(self):
        if self.kernel not in RBF_KERNELS:
            raise ConfigError(f"kernel: must be one of {', '.join(RBF_KERNELS)}, got {self.kernel!r}")
        lo = RBF_KERNELS[self.kernel]
        if not _is_int(self.degree) or not (lo <= self.degree <= 3):
            raise ConfigError(f"degree: must be an integer >= {lo} and <= 3 for {self.kernel}, got {self.degree!r}")
        if not _is_real(self.smoothing) or self.smoothing < 0.0:
            raise ConfigError(f"smoothing: must be >= 0, got {self.smoothing!r}")

    def _fit_scaled(self, U, Ys):
        n, d = U.shape
        E = _exponents(d, self.degree)
        q = len(E)
        if n < q:
            raise ConfigError(f"X: degree {self.degree} in {d} inputs needs >= {q} samples, got {n}")
        K = _rbf_kernel(self.kernel, cdist(U, U, "sqeuclidean"), np) + self.smoothing * np.eye(n)
        P = self._poly(U, E)
        A = np.block([[K, P], [P.T, np.zeros((q, q))]])
        rhs = np.vstack([Ys, np.zeros((q, Ys.shape[1]))])
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error", scipy.linalg.LinAlgWarning)
                sol = scipy.linalg.solve(A, rhs, assume_a="sym")
        except (np.linalg.LinAlgError, scipy.linalg.LinAlgWarning):
            raise ConfigError(f"X: the interpolation system is singular (duplicate points, or points "
                              f"on a polynomial surface of degree {self.degree}); use smoothing > 0 "
                              "or other points") from None
        self.centers_ = U
        self.exponents_ = E
        self.weights_ = sol[:n]
        self.poly_coeffs_ = sol[n:]

    def _fitted_arrays(self) -> dict:
        return {**super()._fitted_arrays(), "centers_": self.centers_, "weights_": self.weights_,
                "poly_coeffs_": self.poly_coeffs_}

    def _set_fitted(self, arrays: dict) -> None:
        super()._set_fitted(arrays)
        d, m = self.n_features_in_, self.n_outputs_
        self.centers_ = self._shape(arrays, "centers_", (None, d)).astype(float)
        self.exponents_ = _exponents(d, self.degree)
        self.weights_ = self._shape(arrays, "weights_", (len(self.centers_), m)).astype(float)
        self.poly_coeffs_ = self._shape(arrays, "poly_coeffs_", (len(self.exponents_), m)).astype(float)

    @staticmethod
    def _poly(U, E):
        return np.prod(U[:, None, :] ** E[None, :, :], axis=2)

    def _predict_scaled(self, U):
        phi = _rbf_kernel(self.kernel, cdist(U, self.centers_, "sqeuclidean"), np)
        return phi @ self.weights_ + self._poly(U, self.exponents_) @ self.poly_coeffs_

    def _casadi_scaled(self, u):
        import casadi as ca

        phi = _rbf_kernel(self.kernel, _casadi_sq_dist(u, self.centers_), ca)
        mono = [ca.SX(1.0)]
        for e in self.exponents_[1:]:
            term = ca.SX(1.0)
            for j, p in enumerate(e):
                if p:
                    term = term * u[j] ** int(p)
            mono.append(term)
        return ca.mtimes(ca.DM(self.weights_).T, phi) + ca.mtimes(ca.DM(self.poly_coeffs_).T, ca.vertcat(*mono))


MLP_ACTIVATIONS = ("tanh", "relu", "silu")


def _activate(kind: str, h, lib):
    if kind == "tanh":
        return lib.tanh(h)
    if kind == "relu":
        return np.maximum(h, 0.0) if lib is np else lib.fmax(h, 0.0)
    return h * expit(h) if lib is np else h / (1.0 + lib.exp(-h))


class MLP(_Regressor):
    """Fully connected network, unit-box inputs -> standardised outputs, trained with torch.

    ``hidden`` layer widths, ``activation`` (tanh, relu, silu) between layers, a linear output
    layer. Loss: mean squared error plus ``0.5 * weight_decay * sum(W^2)`` over the weight
    matrices (not the biases). ``epochs`` full-batch Adam steps at learning rate ``lr``, then
    up to ``lbfgs_iter`` L-BFGS polishing iterations (kept only if they lower the loss; 300
    converge a smooth fit of a few hundred points). Seeded by ``random_state`` without
    touching torch's global generator; ``threads`` torch threads while fitting.

    Fitted: ``weights_`` list of (W (out, in), b (out,)) numpy arrays per layer, ``loss_``
    final training loss (standardised units); in the fitted state ``W0``, ``b0``, ``W1``, ...
    """

    def __init__(self, hidden=(64, 64), activation="tanh", epochs=3000, lr=1e-2,
                 weight_decay=0.0, random_state=0, threads=1, lbfgs_iter=300):
        self.hidden = hidden
        self.activation = activation
        self.epochs = epochs
        self.lr = lr
        self.weight_decay = weight_decay
        self.random_state = random_state
        self.threads = threads
        self.lbfgs_iter = lbfgs_iter

    def _check_params(self):
        h = self.hidden
        if not isinstance(h, (tuple, list)) or not all(_is_int(w) and w >= 1 for w in h):
            raise ConfigError(f"hidden: must be a tuple of integers >= 1, got {h!r}")
        if self.activation not in MLP_ACTIVATIONS:
            raise ConfigError(f"activation: must be one of {', '.join(MLP_ACTIVATIONS)}, got {self.activation!r}")
        if not _is_int(self.epochs) or self.epochs < 0:
            raise ConfigError(f"epochs: must be an integer >= 0, got {self.epochs!r}")
        if not _is_real(self.lr) or self.lr <= 0.0:
            raise ConfigError(f"lr: must be > 0, got {self.lr!r}")
        if not _is_real(self.weight_decay) or self.weight_decay < 0.0:
            raise ConfigError(f"weight_decay: must be >= 0, got {self.weight_decay!r}")
        if not _is_int(self.random_state) or self.random_state < 0:
            raise ConfigError(f"random_state: must be an integer >= 0, got {self.random_state!r}")
        if not _is_int(self.threads) or self.threads < 1:
            raise ConfigError(f"threads: must be an integer >= 1, got {self.threads!r}")
        if not _is_int(self.lbfgs_iter) or self.lbfgs_iter < 1:
            raise ConfigError(f"lbfgs_iter: must be an integer >= 1, got {self.lbfgs_iter!r}")

    def _fit_scaled(self, U, Ys):
        import torch

        previous = torch.get_num_threads()
        torch.set_num_threads(self.threads)
        try:
            with torch.random.fork_rng(devices=[]):
                torch.manual_seed(self.random_state)
                self.weights_, self.loss_ = self._train(torch, torch.from_numpy(U), torch.from_numpy(Ys))
        finally:
            torch.set_num_threads(previous)

    def _train(self, torch, U, Y):
        widths = [U.shape[1], *self.hidden, Y.shape[1]]
        linears = [torch.nn.Linear(a, b, dtype=torch.float64) for a, b in pairwise(widths)]
        act = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU, "silu": torch.nn.SiLU}[self.activation]
        layers = []
        for lin in linears[:-1]:
            layers += [lin, act()]
        net = torch.nn.Sequential(*layers, linears[-1])
        params = list(net.parameters())

        def objective():
            loss = torch.mean((net(U) - Y) ** 2)
            if self.weight_decay:
                loss = loss + 0.5 * self.weight_decay * sum(torch.sum(lin.weight**2) for lin in linears)
            return loss

        adam = torch.optim.Adam(params, lr=self.lr)
        for _ in range(self.epochs):
            adam.zero_grad()
            loss = objective()
            loss.backward()
            adam.step()

        def closure():
            lbfgs.zero_grad()
            loss = objective()
            loss.backward()
            return loss

        with torch.no_grad():
            before = float(objective())
        saved = copy.deepcopy(net.state_dict())
        lbfgs = torch.optim.LBFGS(params, lr=1.0, max_iter=self.lbfgs_iter, history_size=50,
                                  tolerance_grad=1e-12, tolerance_change=1e-15, line_search_fn="strong_wolfe")
        lbfgs.step(closure)
        with torch.no_grad():
            after = float(objective())
        if not (after <= before):  # a diverged or NaN polish is dropped
            net.load_state_dict(saved)
            after = before
        weights = [(lin.weight.detach().numpy().copy(), lin.bias.detach().numpy().copy()) for lin in linears]
        return weights, after

    def _fitted_arrays(self) -> dict:
        out = {**super()._fitted_arrays(), "loss_": np.array(self.loss_)}
        for i, (W, b) in enumerate(self.weights_):
            out[f"W{i}"], out[f"b{i}"] = W, b
        return out

    def _set_fitted(self, arrays: dict) -> None:
        super()._set_fitted(arrays)
        widths = [self.n_features_in_, *self.hidden, self.n_outputs_]
        self.weights_ = [(self._shape(arrays, f"W{i}", (b, a)).astype(float),
                          self._shape(arrays, f"b{i}", (b,)).astype(float))
                         for i, (a, b) in enumerate(pairwise(widths))]
        self.loss_ = float(self._shape(arrays, "loss_", ()))

    def _predict_scaled(self, U):
        h = U
        for W, b in self.weights_[:-1]:
            h = _activate(self.activation, h @ W.T + b, np)
        W, b = self.weights_[-1]
        return h @ W.T + b

    def _casadi_scaled(self, u):
        import casadi as ca

        h = u
        for W, b in self.weights_[:-1]:
            h = _activate(self.activation, ca.mtimes(ca.DM(W), h) + ca.DM(b), ca)
        W, b = self.weights_[-1]
        return ca.mtimes(ca.DM(W), h) + ca.DM(b)


# the regressions a reduced-model file may name (rom.model_file), by class name
REGRESSIONS = {c.__name__: c for c in (GaussianProcess, RBFInterpolant, MLP)}
