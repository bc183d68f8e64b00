"""Reduced bearing model: the full model's static answers from a training store, in microseconds.

``ReducedBearing.fit(store)`` learns, over the store's parameter space (speed, load, supply
pressure, supply temperature, geometry...):

* scalar outputs (eccentricity, attitude, flows, power loss, maximum pad temperature, K, C,
  sump pressures, pad tilts...) by one regression per output (``rom.regression``);
* fields (pressure, film thickness, film fraction, temperatures, deformation per pad) by a
  POD basis per field (``rom.pod``) and a regression of its coefficients.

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
indicators (the Gaussian process's predictive standard deviation in the output's units, NaN
for the other methods; for every method the distance to the nearest training point in the
unit box of the inputs) and an ``out_of_domain`` flag for points outside the training box.
Such points are still evaluated, but flagged and warned about, never silently extrapolated.
``save`` and ``load`` use one pickle file with the store's provenance and the fit settings.
"""

from __future__ import annotations

import pickle
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from scipy.spatial import cKDTree

from tpjb.fullmodel.config import make_case
from tpjb.fullmodel.errors import ConfigError

from .pod import POD
from .regression import MLP, GaussianProcess, RBFInterpolant

METHODS = {"gp": GaussianProcess, "rbf": RBFInterpolant, "mlp": MLP}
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
    """Regressions and POD bases fitted on a training store (see module docstring)."""

    def __init__(self, method: str = "rbf", energy: float = 0.99999, fields: bool = True,
                 outputs=None, method_options: dict | None = None):
        if method not in METHODS:
            raise ConfigError(f"rom.method: must be one of {', '.join(METHODS)}, got {method!r}")
        if not 0.0 < energy <= 1.0:
            raise ConfigError(f"rom.energy: must be in (0, 1], got {energy!r}")
        self.method, self.energy, self.with_fields = method, energy, fields
        self.outputs, self.method_options = outputs, dict(method_options or {})

    # -- fitting -------------------------------------------------------------------------
    def fit(self, store) -> "ReducedBearing":
        from tpjb.training.store import Store

        t0 = time.perf_counter()
        store = store if isinstance(store, Store) else Store(store)
        arr = store.to_arrays()
        if len(arr["index"]) < 2:
            raise ConfigError(f"rom.fit: the store {store.path} has fewer than 2 finished samples")
        design = store.design()
        self.space_ = design.space
        self.names_ = list(arr["names"])
        self.scales_ = {p.name: p.scale for p in self.space_.parameters}
        self.low_ = np.array([p.low for p in self.space_.parameters])
        self.high_ = np.array([p.high for p in self.space_.parameters])
        X = arr["inputs"]
        Z = self._features(X)
        self.z_low_, self.z_high_ = Z.min(axis=0), Z.max(axis=0)
        self._tree = cKDTree(self._unit(Z))
        self._orifice_setup()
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
        self.scalar_model_ = METHODS[self.method](**self.method_options).fit(Z, np.hstack(Y))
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
                self.coef_models_[k] = None if pod.n_modes_ == 0 else \
                    METHODS[self.method](**self.method_options).fit(
                        Z, pod.transform(F.reshape(len(F), -1)))
        recs = list(store.headers().values())
        self.provenance_ = {"store": store.path.name, "n_samples": int(len(X)),
                            "config_hash": recs[0].get("config_hash") if recs else None,
                            "data_provenance": recs[0].get("provenance") if recs else None,
                            "method": self.method, "energy": self.energy,
                            "method_options": self.method_options}
        self.fit_time_s_ = time.perf_counter() - t0
        return self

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
        if not hasattr(self, "scalar_model_"):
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
        m = self.scalar_model_
        if std and isinstance(m, GaussianProcess):
            T, S = m.predict(Z, return_std=True)
        else:
            T, S = m.predict(Z), None
        T = T.reshape(len(X), -1)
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
                s = S.reshape(len(X), -1)[:, sl]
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
            A = np.zeros((len(X), 0)) if cm is None else cm.predict(Z).reshape(len(X), -1)
            out[k] = pod.inverse_transform(A).reshape((len(X),) + self.field_shapes_[k])
        return out

    # -- CasADi ---------------------------------------------------------------------------
    def to_casadi(self, outputs=None, name: str = "bearing", fields=()):
        """A ``casadi.Function`` with one named scalar input per parameter (in its unit) and one
        named output per scalar output (vectors as columns), the same map as ``predict``: the
        regression's SX expression wrapped in the same input and output transforms. ``fields``
        adds the POD reconstruction of those fields, each one output column (pads x n_theta x
        n_z, C order, as ``fields()`` gives it). Smooth wherever the parameters are positive.
        Save it with ``Function.save`` and read it back with ``casadi.Function.load``."""
        import casadi as ca

        self._check()
        names = list(self.columns_) if outputs is None else list(outputs)
        bad = [k for k in names if k not in self.columns_]
        bad += [k for k in fields if k not in self.pods_]
        if bad:
            raise ConfigError(f"rom.to_casadi: unknown output(s) {bad} (available: "
                              f"{', '.join(self.columns_)}; fields: {', '.join(self.pods_)})")
        xs = [ca.SX.sym(k) for k in self.names_]
        z = ca.vertcat(*[ca.log(x) if self.scales_[k] == "log" else x
                         for k, x in zip(self.names_, xs)])
        t = self.scalar_model_.to_casadi("inner")(z)
        outs = []
        for k in names:
            sl = self.columns_[k]
            outs.append(self._inverse_sx(self.transforms_[k], t[sl.start:sl.stop], xs))
        for k in fields:
            pod, cm = self.pods_[k], self.coef_models_[k]
            a = ca.DM.zeros(0, 1) if cm is None else cm.to_casadi("coef")(z)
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
        """One pickle file: the fitted model, the store's provenance and the fit settings."""
        self._check()
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(path.suffix + ".tmp")
        with open(tmp, "wb") as fh:
            pickle.dump({"format": "tpjb-rom-1", "model": self}, fh, protocol=pickle.HIGHEST_PROTOCOL)
        tmp.replace(path)  # never a half-written model file
        return path


def load(path) -> ReducedBearing:
    try:
        with open(path, "rb") as fh:
            data = pickle.load(fh)
    except FileNotFoundError:
        raise ConfigError(f"rom: model file not found: {path}") from None
    except (pickle.UnpicklingError, EOFError, AttributeError) as e:
        raise ConfigError(f"rom: {path} is not a tpjb reduced model ({e})") from None
    if not isinstance(data, dict) or data.get("format") != "tpjb-rom-1":
        raise ConfigError(f"rom: {path} is not a tpjb reduced model")
    return data["model"]
