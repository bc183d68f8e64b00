"""What the toolkit's estimators (``POD`` and the regressions) share.

* **Input checks.** scikit-learn's own ``validate_data`` (shapes, finite values, sparse and
  complex input refused, the number of features remembered at fit), its error turned into a
  one-line ``ConfigError`` that names the estimator.
* **Fitted state without pickle.** ``to_state()`` gives the hyper-parameters (JSON-able) and
  the fitted arrays by name; ``from_state(params, arrays)`` builds the fitted estimator back
  and checks what it reads (known parameters, finite real arrays of consistent shapes), so
  that a reduced-model file (``rom.model_file``) holds numbers only and never code.
"""

from __future__ import annotations

import numpy as np
from sklearn.utils.validation import check_is_fitted, validate_data

from tpjb.errors import ConfigError, InputTypeError


def one_line(e: Exception) -> str:
    """The message of ``e`` on one line, without the array dumps scikit-learn adds."""
    return " ".join(s.strip() for s in str(e).splitlines() if s.strip() and not s.startswith("array="))


class Estimator:
    """Mixin of the toolkit's estimators: input checks and the fitted state (module docstring).

    A subclass implements ``_check_params()``, ``_fitted_arrays()`` (name -> array) and
    ``_set_fitted(arrays)``, which sets the fitted attributes from such arrays and checks
    their shapes with ``_shape``."""

    def _validate_fit(self, X, y="no_validation", **kw):
        """At fit: ``X`` as a float array (and ``y`` unless "no_validation") by scikit-learn's
        checks, which remember the number of features; a failed check is a ConfigError."""
        return self._checked(X, y, reset=True, **kw)

    def _validate(self, X) -> np.ndarray:
        """After fit: ``X`` as a float array of the fitted number of features (ConfigError)."""
        if type(X) is np.ndarray and X.dtype == np.float64 and X.ndim == 2 and X.shape[0] >= 1 \
                and X.shape[1] == self.n_features_in_ and not hasattr(self, "feature_names_in_") \
                and np.isfinite(X).all():
            # what the toolkit passes itself: scikit-learn's checks would return it unchanged,
            # at ~0.2 ms a call (dataframe detection), several times per reduced-model call
            return X
        return self._checked(X, "no_validation", reset=False)

    def _checked(self, X, y, reset: bool, **kw):
        try:
            return validate_data(self, X, y, reset=reset, dtype=np.float64, **kw)
        except TypeError as e:
            raise InputTypeError(f"{type(self).__name__}: {one_line(e)}") from None
        except ValueError as e:
            raise ConfigError(f"{type(self).__name__}: {one_line(e)}") from None

    def plain_params(self) -> dict:
        """The hyper-parameters as plain JSON values (tuples as lists)."""
        return {k: v.item() if isinstance(v, np.generic) else list(v) if isinstance(v, tuple)
                else v for k, v in self.get_params().items()}

    def to_state(self) -> tuple[dict, dict]:
        """(hyper-parameters as plain JSON values, fitted arrays by name)."""
        check_is_fitted(self)
        return self.plain_params(), {k: np.asarray(v) for k, v in self._fitted_arrays().items()}

    @classmethod
    def from_params(cls, params: dict):
        """An unfitted estimator of ``plain_params``'s output, its parameters checked."""
        if not isinstance(params, dict):
            raise ConfigError(f"{cls.__name__}: the parameters must be a mapping")
        unknown = sorted(set(params) - set(cls().get_params()))
        if unknown:
            raise ConfigError(f"{cls.__name__}: unknown parameter {unknown[0]!r}")
        est = cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in params.items()})
        try:
            est._check_params()
        except TypeError as e:  # e.g. a list where a name is expected
            raise ConfigError(f"{cls.__name__}: bad parameters ({e})") from None
        return est

    @classmethod
    def from_state(cls, params: dict, arrays: dict):
        """The fitted estimator of ``to_state``'s output, checked (ConfigError if it is not)."""
        est = cls.from_params(params)
        for k, a in arrays.items():
            if a.dtype.kind not in "fiu" or not np.all(np.isfinite(a)):
                raise ConfigError(f"{cls.__name__}.{k}: must be an array of finite real numbers")
        est._set_fitted(arrays)
        return est

    @classmethod
    def _shape(cls, arrays: dict, name: str, shape: tuple) -> np.ndarray:
        """``arrays[name]`` if present with ``shape`` (None: any length there)."""
        if name not in arrays:
            raise ConfigError(f"{cls.__name__}: missing fitted array {name!r}")
        a = arrays[name]
        if a.ndim != len(shape) or any(s is not None and s != n for s, n in zip(shape, a.shape)):
            want = "(" + ", ".join("n" if s is None else str(s) for s in shape) + ")"
            raise ConfigError(f"{cls.__name__}.{name}: must have shape {want}, got {a.shape}")
        return a
