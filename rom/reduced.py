"""Reduced bearing model: the full model's static answers from a training store, in microseconds.

``ReducedBearing.fit(store)`` learns, over the store's parameter space (speed, load, supply
pressure, supply temperature, geometry...):

* scalar outputs (eccentricity, attitude, flows, power loss, maximum pad temperature, K, C,
  pad tilts...) by a regression (``estimator``);
* fields (pressure, film thickness, film fraction, temperatures, deformation per pad) by a
  POD basis per field (``rom.pod``) and a regression of its coefficients;
* on a bearing fed through sumps (a base case with ``[supply]``), each sump's pressure over
  the supply pressure, ``sump<i>_fraction`` = max(p_sump_i, 0) / p_s, by a regression of its
  own, fitted on every run of the store.

**Regimes.** Where a sump drains (its pressure falls to the environment's), its pad runs
starved and K, C and the eccentricity step with the operating point: one smooth fit over
both regimes misses by 5-15 % on the Step-1 box (docs/rom.md). With ``region="pressurised"``
(the default) every output but the sump fractions, and the fields, are fitted on the runs
whose sumps all hold pressure in the full model (``n_fed_`` of them) and are claimed there;
the sump fractions, fitted everywhere, say where that is: an optimiser holds each above a
margin (``surrogates.network.optimise``), and ``predict`` warns at points where one is <= 0.
A predicted fraction may dip below 0 where the sump drains: the drained side of the front.
``region="all"`` fits everything on every run. A store without sump pressures is fitted on
every run either way.

The regression is any scikit-learn regressor (default ``RBFInterpolant()``; the toolkit's
``GaussianProcess``, ``RBFInterpolant`` and ``MLP`` in ``rom.regression``), ``clone``d for
the scalar outputs and for each field's coefficients: one clone per block of outputs where
it takes several at once (scikit-learn's ``multi_output`` tag, as the toolkit's do), else
one clone per output column.

Transforms, chosen where the physics makes the target smoother:

* **Inputs** (``input_transforms_``). A log-scale parameter of the space enters as its
  logarithm, and so do the speed, the load and the supply pressure where their box is
  positive: the outputs are near power laws of them (power ~ speed^2, K ~ load). The supply
  temperature enters as the logarithm of the lubricant's viscosity at it where the viscosity
  follows Walther's law (an exponential law's is linear in the temperature already): the
  films answer to the viscosity, which falls steeply and non-linearly with the temperature.
  On the Step-1 box these halve the eccentricity's error and cut the power's from 2 % to
  0.05 % (docs/rom.md). The regressions then scale the inputs to the unit box of their data.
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
``out_of_domain`` flag for points outside the training box, with ``out_of_box``, the L1
distance outside it in spans of each input's range (0 inside; ``to_casadi`` has it as an
output, for an optimiser's constraint). Such points are still evaluated, but flagged and
warned about, never silently extrapolated; far outside, finite: the inputs are clipped to a
generous box (positive ones to [low / 1e3, high * 1e3], the supply temperature to the full
model's lubricant range, others 1e3 spans beyond the box) and the regressions' features
saturated smoothly beyond a training span beyond their training range (``_guarded``), both
exactly the identity inside the box. ``to_casadi`` needs an
estimator with ``to_casadi`` (the toolkit's three). ``save`` and ``load`` use one ``.npz``
file of arrays with a JSON header (``rom.model_file``), never a pickle: a model with another
estimator than the toolkit's cannot be saved.
"""

from __future__ import annotations

import functools
import inspect
import math
import time
import warnings
from pathlib import Path

import numpy as np

from scipy.spatial import cKDTree
from sklearn.base import clone

from tpjb.errors import ConfigError, DrainedSumpWarning, ExtrapolationWarning
from tpjb.fullmodel.config import make_case

from . import model_file
from .guards import generous_box, saturate
from .model_file import FORMAT, PODS, VERSION, block, checked_header, estimator_state, fitted, known
from .pod import POD
from .prediction import Prediction
from .regression import REGRESSIONS, RBFInterpolant

# outputs fitted through their logarithm (positive by physics)
LOG_OUTPUTS = ("eccentricity_ratio", "min_film_thickness_m", "max_pressure_Pa", "power_loss_W",
               "flow_in_m3_s", "flow_side_m3_s", "viscosity_Pa_s", "supply_flow_m3_s",
               "leakage_flow_m3_s", "Kxx_N_m", "Kyy_N_m", "Cxx_N_s_m", "Cyy_N_s_m",
               "effective_clearance_m", "sommerfeld_number")
KELVIN_OUTPUTS = ("max_pad_temperature_C", "max_film_temperature_C", "journal_temperature_C",
                  "outlet_temperature_C")
FIELDS = ("pressure_Pa", "film_thickness_m", "film_fraction", "film_temperature_C",
          "pad_temperature_C", "deformation_m")
# near zero for drained sumps (a log fit is ill-posed): fitted as fractions of the supply
# pressure instead (sump<i>_fraction)
SKIP_OUTPUTS = ("sump_pressure_Pa",)
REGIONS = ("pressurised", "all")
INPUT_TRANSFORMS = ("linear", "log", "ln_viscosity")
TRANSFORMS = ("orifice", "log", "kelvin", "linear")  # of the outputs
# inputs the outputs follow near power laws of: logarithms where the box is positive
POWER_LAW_INPUTS = ("speed_rpm", "load_N", "supply_pressure_Pa")
OUT_OF_DOMAIN_TOL = 1e-9


class ReducedBearing:
    """Regressions and POD bases fitted on a training store (see module docstring).

    ``estimator``: the scikit-learn regressor to clone (default ``RBFInterpolant()``);
    ``energy``: the POD energy kept per field; ``fields``: fit the fields too; ``outputs``:
    the scalar outputs to fit (default all; the sump fractions are fitted whenever the store
    has sump pressures); ``region``: ``"pressurised"`` (default) fits the outputs other than
    the sump fractions, and the fields, on the runs whose sumps all hold pressure, ``"all"``
    on every run (module docstring).

    Fitted: ``n_fed_`` the runs those outputs were fitted on (all of them without sumps or
    with ``region="all"``), ``fed_fraction_`` their share of the store's runs, ``sump_names_``
    the sump-fraction outputs (empty without sumps), ``weakest_sump_input_`` whether the other
    regressions take the weakest predicted sump fraction as one more input (with sumps and
    ``region="pressurised"``), ``input_transforms_`` how each input enters them."""

    def __init__(self, estimator=None, energy: float = 0.99999, fields: bool = True, outputs=None,
                 region: str = "pressurised"):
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
        if region not in REGIONS:
            raise ConfigError(f"rom.region: must be one of {', '.join(REGIONS)}, got {region!r}")
        self.estimator, self.energy, self.with_fields, self.outputs = estimator, energy, fields, outputs
        self.region = region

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
        fractions = self._sump_fractions(arr["outputs"], X)
        fed = (np.ones(len(X), bool) if fractions is None or self.region == "all"
               else np.all(fractions > 0.0, axis=1))
        self._set_fed(int(fed.sum()), len(X))
        if self.n_fed_ < 2:
            raise ConfigError(f"rom.fit: {self.n_fed_} of {len(X)} runs of {store.path} have every "
                              "sump pressurised, too few to fit on (region='pressurised'); add "
                              "runs where the sumps hold pressure, or fit with region='all'")
        self.sump_models_ = [] if fractions is None else self._fit_block(Z, fractions)
        self.weakest_sump_input_ = bool(self.sump_models_) and self.region == "pressurised"
        R = self._regression_inputs(Z)[fed]
        keys = [k for k in arr["outputs"] if k not in SKIP_OUTPUTS
                and (self.outputs is None or k in self.outputs)]
        self.output_shapes_, self.transforms_ = {}, {}
        Y, cols = [], {}
        for k in keys:
            v = np.asarray(arr["outputs"][k], float).reshape(len(X), -1)[fed]
            if not np.all(np.isfinite(v)):
                continue
            self.output_shapes_[k] = np.asarray(arr["outputs"][k]).shape[1:]
            self.transforms_[k] = self._transform_of(k, v)
            t = self._forward(self.transforms_[k], v, X[fed])
            cols[k] = slice(sum(y.shape[1] for y in Y), sum(y.shape[1] for y in Y) + t.shape[1])
            Y.append(t)
        self.scalar_models_ = self._fit_fed(R, np.hstack(Y), store)
        m = sum(y.shape[1] for y in Y)
        self.sump_names_ = [] if fractions is None else [
            f"sump{i + 1}_fraction" for i in range(fractions.shape[1])]
        for i, k in enumerate(self.sump_names_):
            cols[k] = slice(m + i, m + i + 1)
            self.output_shapes_[k], self.transforms_[k] = (), "linear"
        self.columns_ = cols
        self.pods_, self.coef_models_, self.field_shapes_ = {}, {}, {}
        if self.with_fields:
            for k in FIELDS:
                if k not in arr["fields"]:
                    continue
                F = np.asarray(arr["fields"][k], float)[fed]
                self.field_shapes_[k] = F.shape[1:]
                pod = POD(energy=self.energy).fit(F.reshape(len(F), -1))
                self.pods_[k] = pod
                # a field constant over the data (no modes) is its mean: nothing to regress
                self.coef_models_[k] = [] if pod.n_modes_ == 0 else \
                    self._fit_fed(R, pod.transform(F.reshape(len(F), -1)), store)
        recs = list(store.headers().values())
        self.provenance_ = {"store": store.path.name, "n_samples": int(len(X)),
                            "config_hash": recs[0].get("config_hash") if recs else None,
                            "data_provenance": recs[0].get("provenance") if recs else None,
                            "estimator": type(self.estimator).__name__, "energy": self.energy}
        self.fit_time_s_ = time.perf_counter() - t0
        return self

    def _set_fed(self, n_fed: int, n: int) -> None:
        self.n_fed_, self.fed_fraction_ = n_fed, n_fed / n

    def _fit_fed(self, Z, Y, store) -> list:
        """``_fit_block`` on the fed runs, a failure (too few of them for the estimator) named
        as the region's."""
        try:
            return self._fit_block(Z, Y)
        except ConfigError as e:
            if self.fed_fraction_ == 1.0:
                raise
            raise ConfigError(f"rom.fit: on the {self.n_fed_} runs of {store.path} with every sump "
                              f"pressurised (region='pressurised'): {e}") from None

    def _regression_inputs(self, Z, fractions=None, lib=np):
        """The inputs of the regressions other than the sump fractions' at the features ``Z``
        (n, d): ``Z`` itself, or with ``weakest_sump_input_`` one more column, the weakest
        sump's predicted fraction (``fractions``, the sump block's outputs there, else
        predicted here): next to the drained front, K, C and the eccentricity follow the
        starving sump more closely than the operating point (measured: docs/rom.md). ``lib``
        casadi: ``Z`` an SX column, ``fractions`` required."""
        if not self.weakest_sump_input_:
            return Z
        if lib is np:
            F = _predict_block(self.sump_models_, Z, False)[0] if fractions is None else fractions
            return np.column_stack([Z, F.min(axis=1)])
        weakest = functools.reduce(lib.fmin, [fractions[i] for i in range(fractions.shape[0])])
        return lib.vertcat(Z, weakest)

    def _sump_fractions(self, outputs: dict, X):
        """(n, n_sumps) max(p_sump_i, 0) / p_s of the store's runs, or None where the store has
        no (finite) sump pressures."""
        if "sump_pressure_Pa" not in outputs or not self.orifice_CdA_:
            return None
        p = np.asarray(outputs["sump_pressure_Pa"], float).reshape(len(X), -1)
        ps = self.supply_pressure(X)
        if not np.all(np.isfinite(p)):
            return None
        if not np.all(ps > 0):
            raise ConfigError(f"rom.fit: supply pressures down to {ps.min():g} Pa in the store; the "
                              "sump fractions p_sump / p_s need a supply pressure > 0")
        return np.maximum(p, 0.0) / ps[:, None]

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

    def _set_space(self, space, input_transforms=None) -> None:
        """The parameter space's names, scales and box, the base case's orifice law, and how
        each input enters the regressions (``input_transforms``, default the module
        docstring's rule)."""
        self.space_ = space
        self.names_ = list(space.names)
        self.scales_ = {p.name: p.scale for p in space.parameters}
        self.low_ = np.array([p.low for p in space.parameters])
        self.high_ = np.array([p.high for p in space.parameters])
        self._orifice_setup()
        self.input_transforms_ = (self._default_input_transforms() if input_transforms is None
                                  else dict(input_transforms))

    def _default_input_transforms(self) -> dict:
        """Per input: ``log`` for a log-scale parameter and for a power-law input with a
        positive box, ``ln_viscosity`` for the supply temperature of a Walther lubricant, else
        ``linear``."""
        out = {}
        for k, lo in zip(self.names_, self.low_):
            if self.scales_[k] == "log" or (k in POWER_LAW_INPUTS and lo > 0):
                out[k] = "log"
            elif k == "supply_temperature_C" and self.lubricant_.law == "walther":
                out[k] = "ln_viscosity"
            else:
                out[k] = "linear"
        return out

    def _ln_viscosity(self, T, lib):
        """ln mu(T) [mu in Pa s] of the lubricant at ``T`` [C], numpy or casadi: Walther's law
        nu = 10^10^(A - B log10(T + 273.15)) - 0.7 cSt, mu = nu 1e-6 rho(T), written with exp
        and log so that both libraries evaluate the same formula."""
        lub, ln10 = self.lubricant_, math.log(10.0)
        w = lub.walther_A - lub.walther_B * lib.log(T + 273.15) / ln10
        nu = lib.exp(ln10 * lib.exp(ln10 * w)) - 0.7
        rho = lub.density15_kg_m3 * (1.0 - lub.expansion_1_K * (T - 15.0))
        return lib.log(nu * 1e-6 * rho)

    def _feature(self, name, x, lib=np):
        """The regression input of the parameter ``name`` at ``x`` (its ``input_transforms_``)."""
        kind = self.input_transforms_[name]
        if kind == "log":
            return lib.log(x)
        if kind == "ln_viscosity":
            return self._ln_viscosity(x, lib)
        return x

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
        return np.column_stack([self._feature(k, X[:, j]) for j, k in enumerate(self.names_)])

    def _generous_box(self):
        """(low, high) arrays of the box the inputs are clipped to (module docstring)."""
        return generous_box(self.names_, self.low_, self.high_, self.low_ > 0)

    def _guarded(self, cols, lib=np):
        """(inputs, features) where the model is evaluated for the inputs ``cols`` (one
        column or SX per name): the inputs clipped to the generous box, the features
        (``_feature``) saturated in xi = (z - mid) / half of the training features' range;
        both exactly the identity inside the box."""
        lo, hi = self._generous_box()
        x = [lib.fmin(lib.fmax(c, a), b) for c, a, b in zip(cols, lo, hi)]
        mid, half = (self.z_high_ + self.z_low_) / 2, (self.z_high_ - self.z_low_) / 2
        z = []
        for k, v, m, h in zip(self.names_, x, mid, np.where(half > 0, half, 1.0)):
            f = self._feature(k, v, lib)
            xi = (f - m) / h
            z.append(f + h * (saturate(xi, lib=lib) - xi))  # exactly f where |xi| <= guards.XI_LINEAR
        return x, z

    def out_of_box(self, cols, lib=np):
        """sum_i (max(0, low_i - x_i) + max(0, x_i - high_i)) / (high_i - low_i) at the inputs
        ``cols`` (one column or SX per name): 0 inside the training box, > 0 outside."""
        d = 0.0
        for x, lo, hi in zip(cols, self.low_, self.high_):
            d = d + (lib.fmax(lo - x, 0.0) + lib.fmax(x - hi, 0.0)) / (hi - lo)
        return d

    def _orifice_setup(self):
        """Ideal orifice flow of the base case (seed eq 1.9), to normalise the supply flow."""
        base = self.space_.case_dict({})
        case = make_case(base)
        self.lubricant_ = case.lubricant
        s = case.supply
        self.orifice_CdA_ = None if s is None else s.orifice_CdA * case.geometry.n_pads
        self.fixed_supply_Pa_ = None if s is None else s.supply_pressure_Pa
        self.fixed_supply_C_ = case.film_reference_C

    def supply_pressure(self, X) -> np.ndarray:
        """(n,) supply pressure [Pa] at the inputs ``X`` (n, d): the parameter, or the base
        case's where the space does not vary it."""
        X = np.atleast_2d(X)
        return (X[:, self.names_.index("supply_pressure_Pa")] if "supply_pressure_Pa" in self.names_
                else np.full(len(X), self.fixed_supply_Pa_))

    def _ideal_orifice(self, X):
        X = np.atleast_2d(X)
        p = self.supply_pressure(X)
        T = (X[:, self.names_.index("supply_temperature_C")] if "supply_temperature_C" in self.names_
             else np.full(len(X), self.fixed_supply_C_))
        rho = np.asarray(self.lubricant_.density(T), float)
        return self.orifice_CdA_ * np.sqrt(np.fmax(2 * p / rho, 0.0))  # p < 0: a box from 0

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
        X = points_array(points, self.names_, "rom.predict")
        for j, k in enumerate(self.names_):  # they enter as logarithms
            if self.scales_[k] == "log" and not np.all(X[:, j] > 0):
                raise ConfigError(f"rom.predict: {k} must be > 0 (a log-scale parameter), got "
                                  f"{X[:, j].min():g}")
        return X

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
                          "extrapolated and flagged in out_of_domain", ExtrapolationWarning, stacklevel=2)
        x, z = self._guarded(list(X.T))
        Xg, Zg = np.column_stack(x), np.column_stack(z)
        T, S = self._scalars(Zg, std)
        out, err = {}, {}
        for k, sl in self.columns_.items():
            kind = self.transforms_[k]
            v = self._inverse(kind, T[:, sl], Xg)
            shape = self.output_shapes_[k]
            out[k] = v.reshape((len(X),) + shape)
            if S is None:
                err[k] = np.full_like(out[k], np.nan)
            else:
                # the std of the transformed target, carried through the transform's slope
                s = S[:, sl]
                up = self._inverse(kind, T[:, sl] + s, Xg)
                err[k] = np.abs(up - v).reshape(out[k].shape)
        self._warn_drained(out)
        return Prediction(out, ood, self.out_of_box(list(X.T)), std=err,
                          distance=self._tree.query(self._unit(self._features(Xg)))[0],
                          fields=self.fields(X, _checked=True) if fields else None)

    def _scalars(self, Zg, std: bool):
        """(values, std or None) of every scalar column (``columns_``) at the guarded features
        ``Zg``: the scalar regressions', then the sump fractions'."""
        if not self.sump_models_:
            return _predict_block(self.scalar_models_, Zg, std)
        Ts, Ss = _predict_block(self.sump_models_, Zg, std)
        T, S = _predict_block(self.scalar_models_, self._regression_inputs(Zg, Ts), std)
        return np.hstack([T, Ts]), None if S is None or Ss is None else np.hstack([S, Ss])

    def _warn_drained(self, out: dict) -> None:
        """A warning where a predicted sump fraction is <= 0 and the other outputs were fitted
        on the pressurised runs only: they extrapolate there."""
        if self.region != "pressurised" or not self.sump_names_:
            return
        drained = np.any(np.column_stack([out[k] for k in self.sump_names_]) <= 0.0, axis=1)
        if drained.any():
            warnings.warn(f"rom.predict: at {int(drained.sum())} of {len(drained)} points a sump "
                          "drains (a sump<i>_fraction <= 0); the other outputs are fitted where "
                          "every sump holds pressure and extrapolate there", DrainedSumpWarning,
                          stacklevel=3)

    def fields(self, points, _checked=False) -> dict:
        """Reconstructed fields (n, pads, n_theta, n_z) per name at ``points``."""
        X = points if _checked else self.inputs(points)
        Z = self._regression_inputs(np.column_stack(self._guarded(list(X.T))[1]))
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
        regression's SX expression wrapped in the same input and output transforms (the sump
        fractions among them, in the default outputs, for an optimiser's margin). ``fields``
        adds the POD reconstruction of those fields, each one output column (pads x n_theta x
        n_z, C order, as ``fields()`` gives it). ``out_of_box``, an output by default, is the
        L1 distance outside the training box (as the method gives it). Smooth inside the
        generous box the inputs are clipped to, finite at any input (module docstring). Save
        it with ``Function.save`` and read it back with ``casadi.Function.load``. Needs an
        estimator with ``to_casadi`` (the toolkit's regressions)."""
        import casadi as ca

        self._check()
        if not hasattr(self.estimator, "to_casadi"):
            raise ConfigError(f"rom.to_casadi: the estimator {type(self.estimator).__name__} has no "
                              "to_casadi export (GaussianProcess, RBFInterpolant and MLP of "
                              "tpjb.rom.regression have one)")
        available = list(self.columns_) + ["out_of_box"]
        names = available if outputs is None else list(outputs)
        bad = [k for k in names if k not in available]
        bad += [k for k in fields if k not in self.pods_]
        if bad:
            raise ConfigError(f"rom.to_casadi: unknown output(s) {bad} (available: "
                              f"{', '.join(available)}; fields: {', '.join(self.pods_)})")
        xs = [ca.SX.sym(k) for k in self.names_]
        xg, zg = self._guarded(xs, ca)
        z = ca.vertcat(*zg)
        if self.sump_models_:
            ts = _casadi_block(self.sump_models_, z, "sump")
            z = self._regression_inputs(z, ts, ca)
            t = ca.vertcat(_casadi_block(self.scalar_models_, z, "inner"), ts)
        else:
            t = _casadi_block(self.scalar_models_, z, "inner")
        outs = []
        for k in names:
            if k == "out_of_box":
                outs.append(self.out_of_box(xs, ca))
                continue
            sl = self.columns_[k]
            outs.append(self._inverse_sx(self.transforms_[k], t[sl.start:sl.stop], xg))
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
            return t * self.orifice_CdA_ * ca.sqrt(ca.fmax(2 * p / rho, 0.0))
        if kind == "log":
            return ca.exp(t)
        if kind == "kelvin":
            return ca.exp(t) - 273.15
        return t

    # -- persistence ---------------------------------------------------------------------
    def to_state(self) -> tuple[dict, dict]:
        """(header, arrays): the fitted model as plain JSON values and named numpy arrays, the
        ``.npz`` file's entries (``rom.model_file``). Only a model of the toolkit's regressions
        has one: another estimator could be stored only as a pickle."""
        self._check()
        template = {"class": known(self.estimator, REGRESSIONS),
                    "params": self.estimator.plain_params()}
        arrays = {"features": self.features_}
        blocks = {}
        for name, models in [("scalar", self.scalar_models_), ("sump", self.sump_models_)] + \
                [(f"coef.{k}", m) for k, m in self.coef_models_.items()]:
            blocks[name] = []
            for i, est in enumerate(models):
                entry, a = estimator_state(est, f"{name}.{i}", REGRESSIONS)
                blocks[name].append(entry)
                arrays.update(a)
        pods = {}
        for k, pod in self.pods_.items():
            pods[k], a = estimator_state(pod, f"pod.{k}", PODS)
            arrays.update(a)
        header = {
            "format": FORMAT, "version": VERSION,
            "settings": {"energy": self.energy, "fields": bool(self.with_fields),
                         "outputs": None if self.outputs is None else list(self.outputs),
                         "region": self.region},
            "estimator": template, "space": self.space_.to_dict(), "names": self.names_,
            "inputs": self.input_transforms_,
            "outputs": {k: {"shape": list(self.output_shapes_[k]), "transform": self.transforms_[k],
                            "columns": [sl.start, sl.stop]} for k, sl in self.columns_.items()
                        if k not in self.sump_names_},
            "sump_outputs": self.sump_names_, "weakest_sump_input": self.weakest_sump_input_,
            "n_fed": self.n_fed_,
            "fields": {k: {"shape": list(self.field_shapes_[k])} for k in self.pods_},
            "estimators": blocks, "pods": pods,
            "provenance": self.provenance_, "fit_time_s": self.fit_time_s_}
        return header, arrays

    @classmethod
    def from_state(cls, h: dict, arrays: dict) -> "ReducedBearing":
        """The fitted model of a state (``to_state``'s, or a file's), every entry checked
        (``rom.model_file``); a problem is one ConfigError line naming the entry. A version 1
        state is read as it was fitted (``rom.model_file``)."""
        from tpjb.training.space import make_space

        h = checked_header(h)
        settings, template = h["settings"], h["estimator"]
        est_cls = REGRESSIONS.get(template["class"])
        if est_cls is None:
            raise ConfigError(f"estimator: unknown class {template['class']!r} (known: "
                              f"{', '.join(REGRESSIONS)})")
        est = est_cls.from_params(template["params"])
        outputs = settings["outputs"]
        v1 = h["version"] == 1
        region = "all" if v1 else settings["region"]
        if region not in REGIONS:
            raise ConfigError(f"settings.region: must be one of {', '.join(REGIONS)}, got {region!r}")
        model = cls(est, energy=settings["energy"], fields=settings["fields"], outputs=outputs,
                    region=region)
        sp = h["space"]
        if not isinstance(sp.get("base"), dict) or "case" in sp["base"]:
            raise ConfigError("space.base: must hold the case tables themselves (a model file names "
                              "no other file)")
        try:
            space = make_space(sp)
        except (KeyError, TypeError, AttributeError) as e:
            raise ConfigError(f"space: malformed ({type(e).__name__}: {e})") from None
        except ConfigError as e:
            raise ConfigError(f"space: {e}") from None
        if h["names"] != space.names:
            raise ConfigError(f"names: {h['names']} differ from the space's {space.names}")
        model._set_space(space, _input_transforms(h, space, v1))
        if not v1 and model.input_transforms_.get("supply_temperature_C") == "ln_viscosity" and \
                model.lubricant_.law != "walther":
            raise ConfigError("inputs.supply_temperature_C: ln_viscosity needs a Walther lubricant, "
                              f"the base case's is {model.lubricant_.law}")
        d = len(space.names)
        Z = arrays.get("features")
        if Z is None or Z.dtype.kind != "f" or Z.ndim != 2 or Z.shape[0] < 2 or Z.shape[1] != d \
                or not np.all(np.isfinite(Z)):
            raise ConfigError(f"features: must be a finite float array (n >= 2, {d})"
                              + ("" if Z is None else f", got {Z.dtype} {Z.shape}"))
        model._set_training_points(Z)

        model.output_shapes_, model.transforms_, model.columns_ = {}, {}, {}
        m = 0
        for k, o in h["outputs"].items():
            where = f"outputs.{k}"
            shape, kind = tuple(o["shape"]), o["transform"]
            if kind not in TRANSFORMS or (kind == "orifice" and not model.orifice_CdA_):
                raise ConfigError(f"{where}.transform: {kind!r} is not one of {', '.join(TRANSFORMS)} "
                                  "(orifice needs a supply section in the base case)")
            cols = o["columns"]
            if cols != [m, m + math.prod(shape)]:
                raise ConfigError(f"{where}.columns: must be {[m, m + math.prod(shape)]}, got {cols}")
            model.output_shapes_[k], model.transforms_[k] = shape, kind
            model.columns_[k] = slice(m, m + math.prod(shape))
            m += math.prod(shape)
        if m == 0:
            raise ConfigError("outputs: none")
        blocks = h["estimators"]
        sumps = [] if v1 else h["sump_outputs"]
        if sumps != [f"sump{i + 1}_fraction" for i in range(len(sumps))]:
            raise ConfigError(f"sump_outputs: must be sump1_fraction, sump2_fraction, ..., got {sumps}")
        if sumps and not model.orifice_CdA_:
            raise ConfigError("sump_outputs: sump fractions need a supply section in the base case")
        weakest = False if v1 else h["weakest_sump_input"]
        if weakest and not sumps:
            raise ConfigError("weakest_sump_input: true needs sump_outputs")
        model.sump_names_, model.weakest_sump_input_ = sumps, weakest
        model.sump_models_ = block(blocks, "sump", arrays, d, len(sumps)) if sumps else []
        d_r = d + weakest  # the inputs of the other regressions
        model.scalar_models_ = block(blocks, "scalar", arrays, d_r, m)
        for i, k in enumerate(sumps):
            model.columns_[k] = slice(m + i, m + i + 1)
            model.output_shapes_[k], model.transforms_[k] = (), "linear"

        pods = h["pods"]
        model.pods_, model.coef_models_, model.field_shapes_ = {}, {}, {}
        for k, f in h["fields"].items():
            shape = tuple(f["shape"])
            pod = fitted(pods.get(k), f"pod.{k}", PODS, arrays)
            if pod.n_features_in_ != math.prod(shape):
                raise ConfigError(f"pod.{k}: {pod.n_features_in_} features, the field shape "
                                  f"{list(shape)} has {math.prod(shape)}")
            model.field_shapes_[k], model.pods_[k] = shape, pod
            model.coef_models_[k] = block(blocks, f"coef.{k}", arrays, d_r, pod.n_modes_)
        model.provenance_ = h["provenance"]
        n = model.provenance_.get("n_samples")
        if isinstance(n, bool) or not isinstance(n, int) or n < 2:
            raise ConfigError(f"provenance.n_samples: must be an integer >= 2, got {n!r}")
        n_fed = n if v1 else h["n_fed"]
        if not 2 <= n_fed <= n or (region == "all" and n_fed != n):
            raise ConfigError(f"n_fed: must be in 2..{n} (n_samples)" + (" and equal n_samples for "
                              "region 'all'" if region == "all" else "") + f", got {n_fed}")
        model._set_fed(n_fed, n)
        model.fit_time_s_ = float(h["fit_time_s"])
        return model

    def save(self, path) -> Path:
        """One ``.npz`` file of ``to_state``: arrays and a JSON header with the store's
        provenance and the fit settings (``rom.model_file``). Only a model of the toolkit's
        regressions can be saved."""
        return model_file.write(*self.to_state(), path)

    @classmethod
    def load(cls, path, where: str = "rom") -> "ReducedBearing":
        """A fitted model from its ``.npz`` file, checked as it is read (``rom.model_file``); a
        pickle is refused unread. ``where`` starts the one-line error of a bad file."""
        header, arrays = model_file.read(path, where)
        try:
            return cls.from_state(header, arrays)
        except ConfigError as e:
            raise ConfigError(f"{where}: {Path(path)}: {e}") from None


def _input_transforms(h: dict, space, v1: bool) -> dict:
    """How each input enters the regressions: as the header says (checked), or, in a version 1
    state, a logarithm for the log-scale parameters alone."""
    if v1:
        return {p.name: "log" if p.scale == "log" else "linear" for p in space.parameters}
    t = h["inputs"]
    if list(t) != space.names:
        raise ConfigError(f"inputs: must name the space's parameters {space.names}, got {list(t)}")
    for p in space.parameters:
        kind = t[p.name]
        if kind not in INPUT_TRANSFORMS or (kind == "log" and not p.low > 0) or \
                (kind == "ln_viscosity" and p.name != "supply_temperature_C"):
            raise ConfigError(f"inputs.{p.name}: {kind!r} is not one of {', '.join(INPUT_TRANSFORMS)} "
                              "(log needs a positive box, ln_viscosity is the supply temperature's)")
    return t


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

