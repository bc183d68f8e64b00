"""Reduced bearing model: the full model's static answers from a training store, in microseconds.

``ReducedBearing.fit(store)`` learns, over the store's parameter space (speed, load, supply
pressure, supply temperature, geometry...):

* scalar outputs (eccentricity, attitude, flows, power loss, maximum pad temperature, K, C,
  sump pressures, pad tilts...) by a regression (``estimator``);
* fields (pressure, film thickness, film fraction, temperatures, deformation per pad) by a
  POD basis per field (``rom.pod``) and a regression of its coefficients.

The regression is any scikit-learn regressor (default ``RBFInterpolant()``; the toolkit's
``GaussianProcess``, ``RBFInterpolant`` and ``MLP`` in ``rom.regression``), ``clone``d for
the scalar outputs and for each field's coefficients: one clone per block of outputs where
it takes several at once (scikit-learn's ``multi_output`` tag, as the toolkit's do), else
one clone per output column.

Transforms, chosen where the physics makes the target smoother:

* **Inputs.** A log-scale parameter of the space enters as its logarithm. The regressions
  then scale the inputs to the unit box of the training data.
* **Supply flow.** It is divided by the ideal orifice flow at the supply pressure,
  ``n_sumps Cd A sqrt(2 p_s / rho(T_s))`` (seed eq 1.9). What is left, the share of the
  orifice law that the films and sumps allow, varies slowly.
* **Positive outputs.** The logarithm is fitted where every training value is positive
  (temperatures as kelvin): flows, power, temperatures, direct stiffness and damping,
  minimum film. The relative error is then what the fit controls.
* **Everything else** (attitude, cross-coupled K and C, tilts) is fitted as it is.

``predict`` is vectorised over points. It returns every output in its own units, error
indicators (the predictive standard deviation in the output's units where the estimator's
``predict`` takes ``return_std``, as the Gaussian process's does, else NaN; for every
estimator the distance to the nearest training point in the unit box of the inputs) and an
``out_of_domain`` flag for points outside the training box. Such points are still
evaluated, but flagged and warned about, never silently extrapolated. ``to_casadi`` needs an
estimator with ``to_casadi`` (the toolkit's three). ``save`` and ``load`` use one ``.npz``
file of arrays with a JSON header (``rom.model_file``), never a pickle: a model with another
estimator than the toolkit's cannot be saved.
"""

from __future__ import annotations

import inspect
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from scipy.spatial import cKDTree
from sklearn.base import clone

from tpjb.fullmodel.config import make_case
from tpjb.fullmodel.errors import ConfigError

from .pod import POD
from .regression import RBFInterpolant

# outputs fitted through their logarithm (positive by physics)
LOG_OUTPUTS = ("eccentricity_ratio", "min_film_thickness_m", "max_pressure_Pa", "power_loss_W",
               "flow_in_m3_s", "flow_side_m3_s", "viscosity_Pa_s", "supply_flow_m3_s",
               "leakage_flow_m3_s", "Kxx_N_m", "Kyy_N_m", "Cxx_N_s_m", "Cyy_N_s_m",
               "effective_clearance_m", "sommerfeld_number")
KELVIN_OUTPUTS = ("max_pad_temperature_C", "max_film_temperature_C", "journal_temperature_C",
                  "outlet_temperature_C")
FIELDS = ("pressure_Pa", "film_thickness_m", "film_fraction", "film_temperature_C",
          "pad_temperature_C", "deformation_m")
SKIP_OUTPUTS = ("sump_pressure_Pa",)  # near zero for drained sumps: a log fit is ill-posed
OUT_OF_DOMAIN_TOL = 1e-9


@dataclass
class Prediction:
    """Outputs (n,) or (n, k) per name, their error indicators, and the domain flags."""

    outputs: dict
    std: dict
    out_of_domain: np.ndarray
    distance: np.ndarray  # to the nearest training point, in the unit box of the inputs
    fields: dict = field(default_factory=dict)


class ReducedBearing:
    """Regressions and POD bases fitted on a training store (see module docstring).

    ``estimator``: the scikit-learn regressor to clone (default ``RBFInterpolant()``);
    ``energy``: the POD energy kept per field; ``fields``: fit the fields too; ``outputs``:
    the scalar outputs to fit (default all)."""

    def __init__(self, estimator=None, energy: float = 0.99999, fields: bool = True, outputs=None):
        estimator = RBFInterpolant() if estimator is None else estimator
        ok = callable(getattr(estimator, "fit", None)) and callable(getattr(estimator, "predict", None))
        try:
            clone(estimator)
        except TypeError:
            ok = False
        if not ok:
            got = repr(estimator) if isinstance(estimator, str) else getattr(
                estimator, "__name__", type(estimator).__name__)
            raise ConfigError("rom.estimator: must be an instance of a scikit-learn regressor, e.g. "
                              "RBFInterpolant(), GaussianProcess() or MLP() of tpjb.rom.regression; "
                              f"got {got}")
        if not 0.0 < energy <= 1.0:
            raise ConfigError(f"rom.energy: must be in (0, 1], got {energy!r}")
        self.estimator, self.energy, self.with_fields, self.outputs = estimator, energy, fields, outputs

    # -- fitting -------------------------------------------------------------------------
    def fit(self, store) -> "ReducedBearing":
        from tpjb.training.store import Store

        t0 = time.perf_counter()
        store = store if isinstance(store, Store) else Store(store)
        arr = store.to_arrays()
        if len(arr["index"]) < 2:
            raise ConfigError(f"rom.fit: the store {store.path} has fewer than 2 finished samples")
        self._set_space(store.design().space)
        X = arr["inputs"]
        Z = self._features(X)
        self._set_training_points(Z)
        keys = [k for k in arr["outputs"] if k not in SKIP_OUTPUTS
                and (self.outputs is None or k in self.outputs)]
        self.output_shapes_, self.transforms_ = {}, {}
        Y, cols = [], {}
        for k in keys:
            v = np.asarray(arr["outputs"][k], float).reshape(len(X), -1)
            if not np.all(np.isfinite(v)):
                continue
            self.output_shapes_[k] = np.asarray(arr["outputs"][k]).shape[1:]
            self.transforms_[k] = self._transform_of(k, v)
            t = self._forward(self.transforms_[k], v, X)
            cols[k] = slice(sum(y.shape[1] for y in Y), sum(y.shape[1] for y in Y) + t.shape[1])
            Y.append(t)
        self.columns_ = cols
        self.scalar_models_ = self._fit_block(Z, np.hstack(Y))
        self.pods_, self.coef_models_, self.field_shapes_ = {}, {}, {}
        if self.with_fields:
            for k in FIELDS:
                if k not in arr["fields"]:
                    continue
                F = np.asarray(arr["fields"][k], float)
                self.field_shapes_[k] = F.shape[1:]
                pod = POD(energy=self.energy).fit(F.reshape(len(F), -1))
                self.pods_[k] = pod
                # a field constant over the data (no modes) is its mean: nothing to regress
                self.coef_models_[k] = [] if pod.n_modes_ == 0 else \
                    self._fit_block(Z, pod.transform(F.reshape(len(F), -1)))
        recs = list(store.headers().values())
        self.provenance_ = {"store": store.path.name, "n_samples": int(len(X)),
                            "config_hash": recs[0].get("config_hash") if recs else None,
                            "data_provenance": recs[0].get("provenance") if recs else None,
                            "estimator": type(self.estimator).__name__, "energy": self.energy}
        self.fit_time_s_ = time.perf_counter() - t0
        return self

    def _fit_block(self, Z, Y) -> list:
        """Clones of the estimator fitted to the columns of ``Y`` (n, m): one for them all
        where it takes several outputs at once, else one per column."""
        from sklearn.utils import get_tags

        try:
            several = get_tags(self.estimator).target_tags.multi_output
        except AttributeError:  # no scikit-learn tags (not a BaseEstimator): one output each
            several = False
        if several:
            return [clone(self.estimator).fit(Z, Y)]
        return [clone(self.estimator).fit(Z, Y[:, j]) for j in range(Y.shape[1])]

    def _set_space(self, space) -> None:
        """The parameter space's names, scales and box, and the base case's orifice law."""
        self.space_ = space
        self.names_ = list(space.names)
        self.scales_ = {p.name: p.scale for p in space.parameters}
        self.low_ = np.array([p.low for p in space.parameters])
        self.high_ = np.array([p.high for p in space.parameters])
        self._orifice_setup()

    def _set_training_points(self, Z) -> None:
        """``features_`` (n, d): the training inputs as the regressions see them (log-scale
        parameters as logarithms); their box and the nearest-point tree of the indicator."""
        self.features_ = Z
        self.z_low_, self.z_high_ = Z.min(axis=0), Z.max(axis=0)
        self._tree = cKDTree(self._unit(Z))

    def _unit(self, Z):
        span = np.where(self.z_high_ > self.z_low_, self.z_high_ - self.z_low_, 1.0)
        return (Z - self.z_low_) / span

    def _features(self, X):
        X = np.atleast_2d(np.asarray(X, float))
        Z = X.copy()
        for j, name in enumerate(self.names_):
            if self.scales_[name] == "log":
                Z[:, j] = np.log(X[:, j])
        return Z

    def _orifice_setup(self):
        """Ideal orifice flow of the base case (seed eq 1.9), to normalise the supply flow."""
        base = self.space_.case_dict({})
        case = make_case(base)
        self.lubricant_ = case.lubricant
        s = case.supply
        self.orifice_CdA_ = None if s is None else s.orifice_CdA * case.geometry.n_pads
        self.fixed_supply_Pa_ = None if s is None else s.supply_pressure_Pa
        self.fixed_supply_C_ = case.film_reference_C

    def _ideal_orifice(self, X):
        X = np.atleast_2d(X)
        p = (X[:, self.names_.index("supply_pressure_Pa")] if "supply_pressure_Pa" in self.names_
             else np.full(len(X), self.fixed_supply_Pa_))
        T = (X[:, self.names_.index("supply_temperature_C")] if "supply_temperature_C" in self.names_
             else np.full(len(X), self.fixed_supply_C_))
        rho = np.asarray(self.lubricant_.density(T), float)
        return self.orifice_CdA_ * np.sqrt(2 * p / rho)

    def _transform_of(self, name, v) -> str:
        """The target transform of an output (module docstring); a log only where every
        training value is positive, so that no sign is ever lost."""
        if name == "supply_flow_m3_s" and self.orifice_CdA_:
            return "orifice"
        if name in LOG_OUTPUTS and np.all(v > 0):
            return "log"
        if name in KELVIN_OUTPUTS:
            return "kelvin"
        return "linear"

    def _forward(self, kind, v, X):
        if kind == "orifice":
            return v / self._ideal_orifice(X)[:, None]
        if kind == "log":
            return np.log(v)
        if kind == "kelvin":
            return np.log(v + 273.15)
        return v

    def _inverse(self, kind, t, X):
        if kind == "orifice":
            return t * self._ideal_orifice(X)[:, None]
        if kind == "log":
            return np.exp(t)
        if kind == "kelvin":
            return np.exp(t) - 273.15
        return t

    # -- prediction ----------------------------------------------------------------------
    def _check(self):
        if not hasattr(self, "scalar_models_"):
            raise ConfigError("rom: the model is not fitted (call fit or load a fitted file)")

    def inputs(self, points) -> np.ndarray:
        """(n, d) inputs in the order of ``names_`` from an array or a dict of arrays."""
        from tpjb.training.space import points_array

        self._check()
        return points_array(points, self.names_, "rom.predict")

    def out_of_domain(self, X) -> np.ndarray:
        span = self.high_ - self.low_
        lo = X < self.low_ - OUT_OF_DOMAIN_TOL * span
        hi = X > self.high_ + OUT_OF_DOMAIN_TOL * span
        return np.any(lo | hi, axis=1)

    def predict(self, points, fields: bool = False, std: bool = True) -> Prediction:
        """Outputs at ``points`` (array (n, d) in ``names_`` order, or a dict of arrays)."""
        X = self.inputs(points)
        ood = self.out_of_domain(X)
        if ood.any():
            bad = int(ood.sum())
            warnings.warn(f"rom.predict: {bad} of {len(X)} points lie outside the training box "
                          f"{dict(zip(self.names_, zip(self.low_, self.high_)))}; their values are "
                          "extrapolated and flagged in out_of_domain", stacklevel=2)
        Z = self._features(X)
        T, S = _predict_block(self.scalar_models_, Z, std)
        out, err = {}, {}
        for k, sl in self.columns_.items():
            kind = self.transforms_[k]
            v = self._inverse(kind, T[:, sl], X)
            shape = self.output_shapes_[k]
            out[k] = v.reshape((len(X),) + shape)
            if S is None:
                err[k] = np.full_like(out[k], np.nan)
            else:
                # the std of the transformed target, carried through the transform's slope
                s = S[:, sl]
                up = self._inverse(kind, T[:, sl] + s, X)
                err[k] = np.abs(up - v).reshape(out[k].shape)
        pred = Prediction(out, err, ood, self._tree.query(self._unit(Z))[0])
        if fields:
            pred.fields = self.fields(X, _checked=True)
        return pred

    def fields(self, points, _checked=False) -> dict:
        """Reconstructed fields (n, pads, n_theta, n_z) per name at ``points``."""
        X = points if _checked else self.inputs(points)
        Z = self._features(X)
        out = {}
        for k, pod in self.pods_.items():
            cm = self.coef_models_[k]
            A = _predict_block(cm, Z, False)[0] if cm else np.zeros((len(X), 0))
            out[k] = pod.inverse_transform(A).reshape((len(X),) + self.field_shapes_[k])
        return out

    # -- CasADi ---------------------------------------------------------------------------
    def to_casadi(self, outputs=None, name: str = "bearing", fields=()):
        """A ``casadi.Function`` with one named scalar input per parameter (in its unit) and one
        named output per scalar output (vectors as columns), the same map as ``predict``: the
        regression's SX expression wrapped in the same input and output transforms. ``fields``
        adds the POD reconstruction of those fields, each one output column (pads x n_theta x
        n_z, C order, as ``fields()`` gives it). Smooth wherever the parameters are positive.
        Save it with ``Function.save`` and read it back with ``casadi.Function.load``. Needs
        an estimator with ``to_casadi`` (the toolkit's regressions)."""
        import casadi as ca

        self._check()
        if not hasattr(self.estimator, "to_casadi"):
            raise ConfigError(f"rom.to_casadi: the estimator {type(self.estimator).__name__} has no "
                              "to_casadi export (GaussianProcess, RBFInterpolant and MLP of "
                              "tpjb.rom.regression have one)")
        names = list(self.columns_) if outputs is None else list(outputs)
        bad = [k for k in names if k not in self.columns_]
        bad += [k for k in fields if k not in self.pods_]
        if bad:
            raise ConfigError(f"rom.to_casadi: unknown output(s) {bad} (available: "
                              f"{', '.join(self.columns_)}; fields: {', '.join(self.pods_)})")
        xs = [ca.SX.sym(k) for k in self.names_]
        z = ca.vertcat(*[ca.log(x) if self.scales_[k] == "log" else x
                         for k, x in zip(self.names_, xs)])
        t = _casadi_block(self.scalar_models_, z, "inner")
        outs = []
        for k in names:
            sl = self.columns_[k]
            outs.append(self._inverse_sx(self.transforms_[k], t[sl.start:sl.stop], xs))
        for k in fields:
            pod, cm = self.pods_[k], self.coef_models_[k]
            a = _casadi_block(cm, z, "coef") if cm else ca.DM.zeros(0, 1)
            outs.append(ca.DM(pod.mean_) + ca.DM(pod.scale_) * ca.mtimes(ca.DM(pod.modes_), a))
        return ca.Function(name, xs, outs, self.names_, names + list(fields))

    def _inverse_sx(self, kind, t, xs):
        import casadi as ca

        if kind == "orifice":
            val = dict(zip(self.names_, xs))
            p = val.get("supply_pressure_Pa", self.fixed_supply_Pa_)
            T = val.get("supply_temperature_C", self.fixed_supply_C_)
            lub = self.lubricant_
            rho = lub.density15_kg_m3 * (1.0 - lub.expansion_1_K * (T - 15.0))
            return t * self.orifice_CdA_ * ca.sqrt(2 * p / rho)
        if kind == "log":
            return ca.exp(t)
        if kind == "kelvin":
            return ca.exp(t) - 273.15
        return t

    # -- persistence ---------------------------------------------------------------------
    def save(self, path) -> Path:
        """One ``.npz`` file: arrays and a JSON header with the store's provenance and the fit
        settings (``rom.model_file``). Only a model of the toolkit's regressions can be saved."""
        from .model_file import write

        self._check()
        return write(self, path)


def _predict_block(models, Z, std: bool):
    """(values (n, m), std (n, m) or None) of a block's fitted clones at ``Z``; the std where
    every clone's ``predict`` takes ``return_std``."""
    n = len(Z)
    if std and all("return_std" in inspect.signature(m.predict).parameters for m in models):
        pairs = [m.predict(Z, return_std=True) for m in models]
        return (np.hstack([np.reshape(t, (n, -1)) for t, _ in pairs]),
                np.hstack([np.reshape(s, (n, -1)) for _, s in pairs]))
    return np.hstack([np.reshape(m.predict(Z), (n, -1)) for m in models]), None


def _casadi_block(models, z, name: str):
    """The SX column of a block's clones at the SX inputs ``z``, their outputs stacked."""
    import casadi as ca

    return ca.vertcat(*[m.to_casadi(name)(z) for m in models])


def load(path, where: str = "rom") -> ReducedBearing:
    """A fitted model from its ``.npz`` file, checked as it is read (``rom.model_file``); a
    pickle is refused unread. ``where`` starts the one-line error of a bad file."""
    from .model_file import read

    return read(path, where)
