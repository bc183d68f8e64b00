"""Proper orthogonal decomposition (POD) of one field from a set of snapshots.

Each snapshot is one flattened field (pressure [Pa], film thickness [m], temperature [K], ...)
stored as a row of ``X`` (n_samples, n_features). The fit subtracts the snapshot mean
(``center``), divides by one global scalar, the RMS of the centred data (``scale``, so that
fields of different units can be compared and stacked and the coefficients are O(1)), and
takes the thin SVD ``Xs = U S V^T``. The modes are the leading right singular vectors, the
columns of ``modes_``; a snapshot is represented as ``x ~ mean_ + scale_ * modes_ @ a``.

Truncation, in this order of precedence: ``n_modes`` if given; else, if ``tol`` is given, the
smallest k whose relative training projection error ``||Xc - Xc V_k V_k^T||_F / ||Xc||_F``
is <= tol; else the smallest k whose cumulative energy ``sum(s[:k]^2) / sum(s^2)`` is >=
``energy``. Singular values below 1e-12 s_max are numerical zeros and never count as modes,
so k never exceeds the numerical rank (data that are constant after centring give k = 0:
the model is the mean alone). The coefficients, singular values and energies are those of
the scaled data and are dimensionless.
"""

from __future__ import annotations

from numbers import Integral, Real

import numpy as np
from sklearn.base import BaseEstimator, TransformerMixin
from sklearn.utils.validation import check_is_fitted

from tpjb.errors import ConfigError

from .estimator import Estimator

RANK_RTOL = 1e-12  # singular values below RANK_RTOL * s_max are treated as exact zeros


class POD(Estimator, TransformerMixin, BaseEstimator):
    """Truncated POD basis of one field; see the module docstring for the truncation rules.

    Fitted attributes: ``mean_`` (n_features,) snapshot mean (zeros if not ``center``),
    ``scale_`` the global scalar divisor (1 if not ``scale`` or the centred data are zero),
    ``modes_`` (n_features, n_modes_) orthonormal columns, ``singular_values_`` all
    min(n_samples, n_features) singular values of the scaled data in decreasing order,
    ``n_modes_`` and ``energy_`` the cumulative energy fraction after each mode (all modes).
    Snapshots and coefficients are 2-D arrays, one row each (scikit-learn's convention).
    """

    def __init__(self, energy=0.99999, n_modes=None, tol=None, center=True, scale=True):
        self.energy = energy
        self.n_modes = n_modes
        self.tol = tol
        self.center = center
        self.scale = scale

    def _check_params(self):
        e = self.energy
        if isinstance(e, bool) or not isinstance(e, Real) or not (0.0 < e <= 1.0):
            raise ConfigError(f"energy: must be > 0 and <= 1, got {e!r}")
        k = self.n_modes
        if k is not None and (isinstance(k, bool) or not isinstance(k, Integral) or k < 1):
            raise ConfigError(f"n_modes: must be None or an integer >= 1, got {k!r}")
        t = self.tol
        if t is not None and (isinstance(t, bool) or not isinstance(t, Real) or not (0.0 < t < 1.0)):
            raise ConfigError(f"tol: must be None or > 0 and < 1, got {t!r}")
        for name in ("center", "scale"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise ConfigError(f"{name}: must be True or False, got {getattr(self, name)!r}")

    def fit(self, X, y=None):
        """Fit the basis to the snapshots ``X`` (n_samples, n_features); ``y`` is ignored."""
        self._check_params()
        X = self._validate_fit(X)
        p = X.shape[1]
        mean = X.mean(axis=0) if self.center else np.zeros(p)
        Xc = X - mean
        rms = float(np.sqrt(np.mean(Xc**2)))
        scale = rms if (self.scale and rms > 0.0) else 1.0
        _, s, Vt = np.linalg.svd(Xc / scale, full_matrices=False)
        # Fix the sign of each mode (largest component positive) so that refits of the same
        # data give the same modes and coefficients whatever the LAPACK build.
        signs = np.sign(Vt[np.arange(len(s)), np.argmax(np.abs(Vt), axis=1)])
        Vt *= np.where(signs == 0.0, 1.0, signs)[:, None]

        rank = int(np.sum(s >= RANK_RTOL * s[0])) if s[0] > 0.0 else 0
        s2 = s**2
        total = float(s2.sum())
        # Tail sums directly (not 1 - cumulative energy): the projection errors of a nearly
        # exact fit are far below the rounding of 1 - energy.
        tail = np.concatenate([np.cumsum(s2[::-1])[::-1], [0.0]])  # tail[k] = sum(s2[k:])
        energy = 1.0 - tail[1:] / total if total > 0.0 else np.ones(len(s))
        if self.n_modes is not None:
            k = min(int(self.n_modes), rank)
        elif self.tol is not None:
            err = np.sqrt(tail[: rank + 1] / total) if total > 0.0 else np.zeros(1)
            k = int(np.argmax(err <= self.tol))  # err[rank] == 0 (up to the dropped zeros)
            k = k if err[k] <= self.tol else rank
        else:
            k = min(int(np.sum(energy[:rank] < self.energy)) + 1, rank)

        self.mean_ = mean
        self.scale_ = scale
        self.singular_values_ = s
        self.energy_ = energy
        self.n_modes_ = k
        self.modes_ = np.ascontiguousarray(Vt[:k].T)
        return self

    def transform(self, X):
        """Modal coefficients (n, n_modes_) of the snapshots ``X`` (n, n_features)."""
        check_is_fitted(self)
        X = self._validate(X)
        return ((X - self.mean_) / self.scale_) @ self.modes_

    def inverse_transform(self, A):
        """Snapshots (n, n_features) rebuilt from coefficients ``A`` (n, n_modes_)."""
        check_is_fitted(self)
        try:
            A = np.asarray(A, dtype=float)
        except (TypeError, ValueError):
            raise ConfigError("A: must be a real numeric array") from None
        if A.ndim != 2 or A.shape[1] != self.n_modes_:
            raise ConfigError(f"A: must have shape (n, {self.n_modes_}), got {A.shape}")
        if not np.all(np.isfinite(A)):
            raise ConfigError("A: must be finite (no NaN or inf)")
        return self.mean_ + self.scale_ * (A @ self.modes_.T)

    def projection_error(self, X):
        """Relative error ``||x - x_proj|| / ||x - mean_||`` (n,) per snapshot of ``X`` (n,
        n_features); 0 where x == mean_."""
        check_is_fitted(self)
        X = self._validate(X)
        Xc = (X - self.mean_) / self.scale_  # the ratio does not depend on the scale
        R = Xc - (Xc @ self.modes_) @ self.modes_.T
        den = np.linalg.norm(Xc, axis=1)
        return np.divide(np.linalg.norm(R, axis=1), den, out=np.zeros(len(den)), where=den > 0.0)

    def _fitted_arrays(self) -> dict:
        return {"mean_": self.mean_, "scale_": np.array(self.scale_), "modes_": self.modes_,
                "singular_values_": self.singular_values_, "energy_": self.energy_}

    def _set_fitted(self, arrays: dict) -> None:
        self.mean_ = self._shape(arrays, "mean_", (None,)).astype(float)
        p = len(self.mean_)
        self.scale_ = float(self._shape(arrays, "scale_", ()))
        self.modes_ = np.ascontiguousarray(self._shape(arrays, "modes_", (p, None)), dtype=float)
        self.singular_values_ = self._shape(arrays, "singular_values_", (None,)).astype(float)
        self.energy_ = self._shape(arrays, "energy_", (len(self.singular_values_),)).astype(float)
        if p < 1 or self.scale_ <= 0.0 or self.modes_.shape[1] > len(self.singular_values_):
            raise ConfigError(f"POD: inconsistent state ({p} features, scale {self.scale_:g}, "
                              f"{self.modes_.shape[1]} modes of {len(self.singular_values_)})")
        self.n_features_in_, self.n_modes_ = p, self.modes_.shape[1]
