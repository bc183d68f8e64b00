"""``BearingLaws``: every heuristic law a training store supports, fitted, evaluated in numpy
and exported to CasADi, with its groups, constants, fitted range and provenance;
``BearingLaws.load`` (also ``load``) reads one from its JSON file. SI units in and out."""

from __future__ import annotations

import copy
import functools
import itertools
import json
import math
import warnings
from pathlib import Path

import numpy as np

from tpjb.errors import ConfigError, DrainedSumpWarning, ExtrapolationWarning, FileTooLarge
from tpjb.interrupts import interruptible
from tpjb.io import check_json_depth, read_input, write_text
from tpjb.rom.guards import generous_box
from tpjb.rom.prediction import Prediction
from tpjb.schema import short_repr, validated
from tpjb.surrogates.oil import NP, Oil, Ops
from .file import (
    CALIBRATED, CALIBRATION, DIMENSIONLESS, FILE_MAX_BYTES, FORMAT, LAWS_FILE, SYMBOLS,
)
from .forms import (
    FLOW_EPS_M3_S, NEWTON_STEPS, OPERATING, POSITIVE_INPUTS, FlowLaw, GroupLaw, SumpBalance,
    SumpLaw, _affordable_degree, monomials, smooth_sqrt,
)


def _base_constants(space) -> dict:
    """What the groups need of the base case that the parameters do not vary."""
    from tpjb.fullmodel.config import make_case

    case = make_case(space.case_dict({}))
    g, op = case.geometry, case.operating
    thermal = case.physics.physics != "isothermal"
    c = {"R": g.radius_m, "Cb": g.clearance_m, "L": g.length_m, "n_pads": g.n_pads,
         "speed_rpm": op.speed_rpm, "load_N": float(np.hypot(*op.load_N)),
         "supply_temperature_C": case.physics.supply_temperature_C if thermal else op.temperature_C,
         "thermal": thermal, "lubricant": Oil.from_lubricant(case.lubricant).to_dict()}
    if case.supply is not None:
        c["supply"] = supply_constants(case)
        c["supply_pressure_Pa"] = case.supply.supply_pressure_Pa
    return c


STD_STEP = 1e-4  # relative step of the central differences of the flow by a calibrated parameter
FLOW_STD = "supply_flow_std_m3_s"


def _calibration(space, constants) -> dict | None:
    """The base case's ``[calibration]`` (``tpjb calibrate``) as the laws carry it: the
    calibrated supply parameters, their values and covariance, and the model discrepancy
    (``fullmodel.validation.uncertainty``); None without one, or without a supply."""
    from tpjb.fullmodel.validation.uncertainty import read_calibration

    d = space.case_dict({})
    cal = read_calibration(d)
    if cal is None or "supply" not in constants:
        return None
    bad = [k for k in cal["parameters"] if k not in CALIBRATED]
    if bad:
        raise ConfigError(f"laws.fit: calibration.parameters of the base case: {bad[0]} is not "
                          f"a parameter of the laws' sump balance ({', '.join(CALIBRATED)})")
    out = {"parameters": list(cal["parameters"]),
           "values": [float(d["supply"][k]) for k in cal["parameters"]],
           "covariance": cal["covariance"].tolist(), "discrepancy": cal["discrepancy"],
           "discrepancy_rel_std": cal["discrepancy_rel_std"]}
    return _plain(validated(CALIBRATION, out, "laws.fit: calibration of the base case"))


def _plain(cal: dict) -> dict:
    """A checked ``calibration`` with its arrays as lists (the JSON file's form)."""
    return {**cal, "values": [float(v) for v in cal["values"]],
            "covariance": [[float(x) for x in r] for r in cal["covariance"]]}


def supply_constants(case) -> dict:
    """What the flow and sump laws take of a case's ``[supply]`` (``constants.supply``)."""
    s = case.supply
    out = {"n_sumps": case.geometry.n_pads, "orifice_CdA": s.orifice_CdA,
           "leakage_CdA": s.leakage_CdA, "density": s.density_kg_m3,
           "smoothing_Pa": s.smoothing_Pa}
    if s.orifice_Cd_law != "constant":
        out.update(orifice_Cd_law=s.orifice_Cd_law, orifice_Cd=s.orifice_Cd,
                   orifice_diameter_m=s.orifice_diameter_m, orifice_length_m=s.orifice_length_m)
    if s.leakage_law != "orifice":
        out.update(leakage_law=s.leakage_law, leakage_conductance_m3=s.leakage_conductance_m3)
    return out


class BearingLaws:
    """Every heuristic law a training store supports, with their groups and fitted range.

    ``fit(store)`` reads the store's space (its base case gives the constants), computes the
    groups of each finished sample and fits: the ``FlowLaw`` when the case has ``[supply]``,
    and a ``GroupLaw`` per output of ``DIMENSIONLESS`` present in the store. Inputs of
    ``predict`` / ``to_casadi`` are the space's parameters, in their units.
    """

    def __init__(self, degree: int = 3, flow_degree: int = 2):
        self.degree, self.flow_degree = degree, flow_degree

    # -- groups ------------------------------------------------------------------------
    def _values(self, X, ops=NP):
        """Physical quantities (SI) at the inputs X (list of arrays or SX, names_ order)."""
        c = self.constants_
        v = {k: c[k] for k in OPERATING + ("n_pads",) if k in c}
        v.update({k: ops.fmin(ops.fmax(x, lo), hi) for k, x, (lo, hi) in
                  zip(self.names_, X, self._generous_box())})
        R = c["R"]
        Cb = v.get("clearance_m", c["Cb"])
        L = v["L_over_D"] * 2 * R if "L_over_D" in v else c["L"]
        T = v["supply_temperature_C"]
        oil = self.oil_
        mu = oil.viscosity(T, ops)
        w = v["speed_rpm"] * math.pi / 30.0
        W = v["load_N"]
        S = mu * (w / (2 * math.pi)) * L * 2 * R / W * (R / Cb) ** 2
        out = {"R": R, "Cb": Cb, "L": L, "T": T, "mu": mu, "rho": oil.density(T),
               "cp": oil.specific_heat(T),
               "w": w, "W": W, "S": S, "n_pads": v["n_pads"], "v": v}
        if "supply" in c:
            sup = c["supply"]
            p = v["supply_pressure_Pa"]
            d, rho_s = sup["smoothing_Pa"], sup["density"]
            u = smooth_sqrt(2 * p / rho_s, 2 * d / rho_s, ops)  # ideal jet at the supply pressure
            Q0 = sup["n_sumps"] * sup["orifice_CdA"] * u
            p_pos = ops.sqrt(p * p + d * d)  # Pi is a power group: keep it positive and smooth
            u_pos = ops.fmax(u, 1e-9)
            groups = {}
            if sup.get("orifice_Cd_law", "constant") == "lichtarowicz":
                groups["Re"] = sup["orifice_diameter_m"] * u_pos * rho_s / mu
            if sup.get("leakage_law", "orifice") == "laminar":  # mu Q0 / (conductance p_s)
                mu_q0 = mu * sup["orifice_CdA"] * u_pos
                G = sup["leakage_conductance_m3"]
                kappa = mu_q0 / (Cb**3 * p_pos)
                groups["kappa_gap"] = mu_q0 / (G * p_pos) if G > 0 else math.inf
            else:
                kappa = sup["orifice_CdA"] / sup["leakage_CdA"]
            out.update(p=p, Q0=Q0, kappa=kappa, couette=v["n_pads"] * w * R * L * Cb / 2.0,
                       Pi=p_pos * Cb**2 / (mu * w * R**2), balance_groups=list(groups.values()))
        return out

    @property
    def _balance(self) -> SumpBalance:
        return SumpBalance.of_supply(self.constants_["supply"])

    def _generous_box(self):
        """(low, high) per input, the box the inputs are clipped to (``rom.guards``)."""
        lo, hi = generous_box(self.names_, self.low_, self.high_,
                              np.isin(self.names_, POSITIVE_INPUTS))
        return list(zip(lo, hi))

    def out_of_box(self, X, ops=NP):
        """The L1 distance outside the fitted box, each input in spans of its range:
        sum_i (max(0, low_i - x_i) + max(0, x_i - high_i)) / (high_i - low_i); 0 inside."""
        d = 0.0
        for x, lo, hi in zip(X, self.low_, self.high_):
            d = d + (ops.fmax(lo - x, 0.0) + ops.fmax(x - hi, 0.0)) / (hi - lo)
        return d

    def _features(self, q, ops=NP, features=None):
        """Feature list: ln S, then ln(speed), ln Pi, supply temperature and the geometry
        parameters, each where the fit kept it (``features_``, or the names given)."""
        v = q["v"]
        table = {"ln_S": lambda: ops.log(q["S"]), "ln_speed": lambda: ops.log(q["w"]),
                 "ln_Pi": lambda: ops.log(q["Pi"]),
                 "supply_temperature_C": lambda: v["supply_temperature_C"],
                 "ln_clearance_ratio": lambda: ops.log(q["Cb"] / q["R"])}
        for k in ("preload", "L_over_D", "pad_arc_deg", "pivot_offset", "n_pads"):
            table[k] = (lambda k=k: v[k])
        return [table[f]() for f in (self.features_ if features is None else features)]

    def _scale(self, kind, q):
        """Dimensional value of a dimensionless output = scale * law (+ Ts for temperatures)."""
        return {"one": 1.0, "clearance": q["Cb"], "power": q["mu"] * q["w"]**2 * q["R"]**3 * q["L"]
                / q["Cb"], "temperature": q["mu"] * q["w"] * q["R"]**2 / (q["rho"] * q["cp"]
                                                                           * q["Cb"]**2),
                "stiffness": q["W"] / q["Cb"], "damping": q["W"] / (q["Cb"] * q["w"])}[kind]

    @staticmethod
    def _sump_over_load(q, x):
        """Mean sump pressure (x p_s, x from the flow law) over the mean projected pad pressure
        W / (L D): a sump's pressure is the film's at its pad's leading edge, and at light load
        it is a fair share of what carries the journal."""
        return x * q["p"] * q["L"] * 2.0 * q["R"] / q["W"]

    def _flow_groups(self, q, ops=NP):
        """The groups of the sump balance (``SumpBalance``): kappa, Lambda (the Couette draw
        over a Q0 kept off zero), then Re for long holes and kappa_gap for laminar gaps."""
        return [q["kappa"], q["couette"] / ops.sqrt(q["Q0"] ** 2 + FLOW_EPS_M3_S**2),
                *q["balance_groups"]]

    # -- fitting -------------------------------------------------------------------------
    def fit(self, store) -> "BearingLaws":
        from tpjb.training.provenance import provenance
        from tpjb.training.store import Store

        store = store if isinstance(store, Store) else Store(store)
        arr = store.to_arrays()
        n = len(arr["index"])
        space = store.design().space
        if "sommerfeld_number" in space.names:
            raise ConfigError("laws.fit: a space with sommerfeld_number as a parameter is not "
                              "supported (vary load_N; S is computed per sample)")
        if n < 10:
            raise ConfigError(f"laws.fit: the store {store.path} has {n} finished samples "
                              "(at least 10 needed)")
        self.names_ = list(arr["names"])
        self.low_ = np.array([p.low for p in space.parameters])
        self.high_ = np.array([p.high for p in space.parameters])
        self.constants_ = _base_constants(space)
        self.calibration_ = _calibration(space, self.constants_)
        self.oil_ = Oil(**self.constants_["lubricant"])
        self.base_hash_ = space.base_hash()
        X = arr["inputs"]
        q = self._values(list(X.T))
        self.features_ = self._choose_features(q)
        Z = np.column_stack(self._features(q))
        out = arr["outputs"]
        self.flow_ = self.sumps_ = None
        self.surface_features_ = list(self.features_)
        fed = np.ones(n, bool)
        if "supply" in self.constants_ and "supply_flow_m3_s" in out:
            G = np.column_stack(np.broadcast_arrays(*self._flow_groups(q), *Z.T))
            ps = np.maximum(np.asarray(out["sump_pressure_Pa"], float).reshape(n, -1), 0.0)
            x = ps.mean(axis=1) / q["p"]
            Y = np.column_stack([np.asarray(out["supply_flow_m3_s"]) / q["Q0"], x])
            self.flow_ = FlowLaw(self.flow_degree, balance=self._balance).fit(G, Y)
            n_wet = int((ps > 0).sum(axis=0).min())
            self.sumps_ = SumpLaw(_affordable_degree(n_wet, Z.shape[1], self.degree,
                                                     "the sump laws"), self._balance).fit(
                G, np.sqrt(ps / q["p"][:, None]), self.flow_.e_)
            # the response surfaces: on the runs whose sumps all hold pressure, with two more
            # groups from the flow and sump laws (docs/laws.md "Where the laws miss": a drained
            # sump starves its pad, and K, C then step with the operating point): the mean sump
            # pressure over the load, and the weakest sump's s = sqrt(p_sump / p_s), whose
            # pad is the next to starve. Both as the laws predict them, never the full model's:
            # near the front s amplifies the sump laws' small errors, and the surfaces must be
            # fitted on the feature they will be evaluated on.
            x_law = self.flow_.predict(G)[:, 1]
            weakest = np.sqrt(self.sumps_.predict(G).min(axis=1))
            Z = np.column_stack([Z, self._sump_over_load(q, x_law), weakest])
            self.surface_features_ += ["sump_over_load", "weakest_sump"]
            fed = np.all(ps > 0.0, axis=1)
        self.n_fed_ = int(fed.sum())
        if self.n_fed_ < 2 * len(monomials(Z.shape[1], 1)):
            raise ConfigError(f"laws.fit: {self.n_fed_} of {n} runs have every sump pressurised, "
                              f"too few for the response surfaces (at least "
                              f"{2 * len(monomials(Z.shape[1], 1))}); raise the supply pressures "
                              "of the space or add runs")
        degree = _affordable_degree(self.n_fed_, Z.shape[1], self.degree, "the response surfaces")
        self.laws_, self.kinds_ = {}, {}
        for name, (kind, transform) in DIMENSIONLESS.items():
            if name not in out:
                continue
            y = np.asarray(out[name], float)
            if y.ndim != 1 or not np.all(np.isfinite(y)):  # per-pad vectors have no law here
                continue
            t = (y - q["T"]) if kind == "temperature" else y
            t = (t / self._scale(kind, q))[fed]
            tr = transform or ("log" if np.all(t > 0) else "linear")
            self.laws_[name] = GroupLaw(degree, tr).fit(Z[fed], t)
            self.kinds_[name] = kind
        self.range_ = {"parameters": {k: [float(a), float(b)] for k, a, b in
                                      zip(self.names_, self.low_, self.high_)},
                       "features": {f: [float(Z[:, i].min()), float(Z[:, i].max())]
                                    for i, f in enumerate(self.features_)},
                       "surface_features": {f: [float(Z[fed, i].min()), float(Z[fed, i].max())]
                                            for i, f in enumerate(self.surface_features_)}}
        recs = list(store.headers().values())
        self.provenance_ = {"store": store.path.name, "n_samples": int(n),
                            "config_hash": recs[0].get("config_hash") if recs else None,
                            "data_provenance": recs[0].get("provenance") if recs else None,
                            "fitted_with": provenance(), "degree": self.degree,
                            "flow_degree": self.flow_degree}
        return self

    def _choose_features(self, q) -> list[str]:
        """ln S always; every other group that varies and is not (nearly) an affine function
        of the features already kept (least-squares residual below 1e-3 of its spread), so
        the polynomial basis stays well posed."""
        names = set(self.names_)
        cands = ["ln_S"]
        if "speed_rpm" in names:
            cands.append("ln_speed")
        if "supply_pressure_Pa" in names:
            cands.append("ln_Pi")
        if "supply_temperature_C" in names and self.constants_["thermal"]:
            cands.append("supply_temperature_C")
        if "clearance_m" in names:
            cands.append("ln_clearance_ratio")
        cands += [k for k in ("preload", "L_over_D", "pad_arc_deg", "pivot_offset", "n_pads")
                  if k in names]
        keep, cols = [], []
        for f, z in zip(cands, self._features(q, features=cands)):
            z = np.asarray(z, float)
            if np.ptp(z) <= 1e-12 * max(1.0, np.abs(z).max()):
                continue
            if cols:
                A = np.column_stack([np.ones_like(z)] + cols)
                r = z - A @ np.linalg.lstsq(A, z, rcond=None)[0]
                if np.linalg.norm(r) < 1e-3 * np.linalg.norm(z - z.mean()):
                    continue
            keep.append(f)
            cols.append(z)
        return keep

    # -- prediction ----------------------------------------------------------------------
    def _check(self):
        if not hasattr(self, "laws_"):
            raise ConfigError("laws: not fitted (call fit or load a fitted file)")

    @property
    def outputs_(self) -> list[str]:
        flow = [] if self.flow_ is None else ["supply_flow_m3_s", "sump_pressure_Pa"]
        if self.flow_ is not None and getattr(self, "calibration_", None) is not None:
            flow.insert(1, FLOW_STD)
        return flow + self._sump_names() + list(self.laws_) + self.validity_outputs_

    @property
    def validity_outputs_(self) -> list[str]:
        """The domain as outputs, for an optimiser's constraints: ``out_of_box`` (0 inside the
        fitted box, > 0 outside) and each sump's pressure over the supply pressure."""
        return ["out_of_box"] + self._sump_names("fraction")

    def _sump_names(self, what="pressure_Pa") -> list[str]:
        return [] if self.sumps_ is None else [f"sump{i + 1}_{what}"
                                               for i in range(len(self.sumps_.draws_))]

    def inputs(self, points) -> np.ndarray:
        from tpjb.training.space import points_array

        self._check()
        X = points_array(points, self.names_, "laws.predict")
        for k in ("speed_rpm", "load_N", "clearance_m", "L_over_D"):  # they enter as logarithms
            if k in self.names_ and not np.all(X[:, self.names_.index(k)] > 0):
                raise ConfigError(f"laws.predict: {k} must be > 0, got "
                                  f"{X[:, self.names_.index(k)].min():g}")
        return X

    def out_of_domain(self, X) -> np.ndarray:
        span = self.high_ - self.low_
        return np.any((X < self.low_ - 1e-9 * span) | (X > self.high_ + 1e-9 * span), axis=1)

    def _evaluate(self, X, names, ops):
        q = self._values(X, ops)
        out = {"out_of_box": self.out_of_box(X, ops)}
        z = self._features(q, ops)
        if self.flow_ is not None:
            groups = self._flow_groups(q, ops)
            qr, x = self.flow_._model(groups, z, self.flow_.e_, self.flow_.draw_, ops)
            out["supply_flow_m3_s"] = q["Q0"] * qr
            out["sump_pressure_Pa"] = x * q["p"]
            if FLOW_STD in names:
                out[FLOW_STD] = self._flow_std(X, out["supply_flow_m3_s"], ops)
            sumps, fractions = self._sump_names(), self._sump_names("fraction")
            weakest = "weakest_sump" in self.surface_features_ and bool(set(names) & set(self.laws_))
            if weakest or set(sumps + fractions) & set(names):  # more polynomials: when needed
                s_i = self.sumps_.expressions(groups, z, ops)
                for k, f, si in zip(sumps, fractions, s_i):
                    out[f] = si * si
                    out[k] = out[f] * q["p"]
            z = z + [self._sump_over_load(q, x)]
            if "weakest_sump" in self.surface_features_:
                z = z + [functools.reduce(ops.fmin, s_i) if weakest else 0.0]
        shared = {}  # every response surface is fitted on the same features: per degree, one set
        for k in names:
            if k in self.laws_:
                kind, law = self.kinds_[k], self.laws_[k]
                if law.degree not in shared:
                    shared[law.degree] = law.monomial_values(z, ops)
                v = law.expression(z, ops, shared[law.degree]) * self._scale(kind, q)
                out[k] = v + q["T"] if kind == "temperature" else v
        return out

    def _flow_std(self, X, Q, ops):
        """1-sigma uncertainty [m3/s] of the supply flow ``Q`` of the calibrated case the laws
        were fitted on: sqrt(dQ C dQ^T + (delta Q)^2), dQ the flow law's derivative by the
        calibrated parameters (central differences of the sump balance at their relative
        ``STD_STEP``, the pads' draw law held), C their covariance, delta the discrepancy."""
        cal = self.calibration_
        names, values = cal["parameters"], cal["values"]
        dQ = []
        for k, v in zip(names, values):
            h = STD_STEP * v
            up, down = (self._flow_with(X, k, v, v + s, ops) for s in (h, -h))
            dQ.append((up - down) / (2 * h))
        d = cal["discrepancy_rel_std"]
        var = (d * Q) ** 2
        for i, j in itertools.product(range(len(names)), repeat=2):
            var = var + dQ[i] * cal["covariance"][i][j] * dQ[j]
        return ops.sqrt(var)

    def _flow_with(self, X, name, value, new, ops):
        """The flow law's supply flow with the calibrated parameter ``name`` at ``new``
        instead of ``value``: the holes' Q0, Re-dependent Cd and the gaps' leakage of the
        balance change, the pads' draw law (in m3/s) is held."""
        sup = dict(self.constants_["supply"])
        if name == "orifice_Cd":
            sup["orifice_CdA"] *= new / value
        elif name == "leakage_Cd":
            sup["leakage_CdA"] *= new / value
        if CALIBRATED[name] in sup:
            sup[CALIBRATED[name]] = new
        other = copy.copy(self)
        other.constants_ = {**self.constants_, "supply": sup}
        other.flow_ = copy.copy(self.flow_)
        other.flow_.balance = SumpBalance.of_supply(sup)
        return other._evaluate(X, ["supply_flow_m3_s"], ops)["supply_flow_m3_s"]

    def predict(self, points, outputs=None) -> Prediction:
        """Outputs (SI, temperatures in C) at ``points``: (n, d) array in ``names_`` order or a
        dict of arrays. Points outside the fitted box are evaluated and warned about. The
        ``Prediction`` maps the outputs asked for (the validity outputs among them by
        default) and carries ``out_of_domain`` and ``out_of_box``; the laws have no std,
        nearest-point distance or fields."""
        X = self.inputs(points)
        ood = self.out_of_domain(X)
        if ood.any():
            warnings.warn(f"laws.predict: {int(ood.sum())} of {len(X)} points lie outside the "
                          f"fitted range {self.range_['parameters']}; extrapolated",
                          ExtrapolationWarning, stacklevel=2)
        names = self._output_names(outputs)
        check = self.sumps_ is not None and bool(set(names) & set(self.laws_))
        out = self._evaluate(list(X.T), names + self._sump_names() if check else names, NP)
        if check:
            drained = np.any(np.column_stack(np.broadcast_arrays(*[
                out[k] for k in self._sump_names()])) <= 0.0, axis=1)
            if drained.any():
                warnings.warn(f"laws.predict: at {int(drained.sum())} of {len(X)} points the sump "
                              "laws drain a sump; the response surfaces (K, C, ...) hold where "
                              "every sump is pressurised and extrapolate there",
                              DrainedSumpWarning, stacklevel=2)
        values = {k: np.broadcast_to(np.asarray(out[k], float), (len(X),)).copy() for k in names}
        return Prediction(values, ood, np.broadcast_to(np.asarray(out["out_of_box"], float),
                                                       (len(X),)).copy())

    def _output_names(self, outputs):
        names = self.outputs_ if outputs is None else list(outputs)
        bad = [k for k in names if k not in self.outputs_]
        if bad:
            raise ConfigError(f"laws: unknown output(s) {bad} (available: "
                              f"{', '.join(self.outputs_)})")
        return names

    @interruptible()  # a CasADi graph built: Ctrl-C and SIGTERM held until it is
    def to_casadi(self, outputs=None, name: str = "laws"):
        """``casadi.Function`` with one named scalar input per parameter (its unit) and one
        named output per law output: the same expression as ``predict``."""
        import casadi as ca

        self._check()
        names = self._output_names(outputs)
        xs = [ca.SX.sym(k) for k in self.names_]
        out = self._evaluate(xs, names, Ops(casadi=True))
        # cse: the laws share their groups and monomials; evaluate each once
        return ca.Function(name, xs, [ca.SX(out[k]) for k in names], self.names_, names,
                           {"cse": True})

    # -- persistence and printing --------------------------------------------------------
    def to_state(self) -> tuple[dict, dict]:
        """(the JSON file's dict, no arrays): the laws are a few coefficients, kept readable in
        the JSON file rather than as arrays."""
        self._check()
        return {"format": FORMAT, "degree": self.degree, "flow_degree": self.flow_degree,
                "names": self.names_,
                "low": self.low_.tolist(), "high": self.high_.tolist(),
                "constants": self.constants_, "features": self.features_,
                "flow": None if self.flow_ is None else self.flow_.to_dict(),
                "sumps": None if self.sumps_ is None else self.sumps_.to_dict(),
                "surface_features": self.surface_features_, "n_fed": self.n_fed_,
                "laws": {k: {"kind": self.kinds_[k], **law.to_dict()}
                         for k, law in self.laws_.items()},
                "range": self.range_, "provenance": self.provenance_,
                "base_hash": self.base_hash_,
                **({} if self.calibration_ is None else {"calibration": self.calibration_})}, {}

    @classmethod
    def from_state(cls, d, arrays=None, what: str = "laws") -> "BearingLaws":
        """From ``to_state``'s dict (``arrays``: none, as ``to_state`` gives), checked against
        ``LAWS_FILE`` and then evaluated over the fitted box, where every output must be
        finite (a problem: one ConfigError line starting with ``what``)."""
        if arrays:
            raise ConfigError(f"{what}: the laws hold no arrays, got {', '.join(arrays)}")
        d = validated(LAWS_FILE, d, what)
        law = cls(d["degree"], d["flow_degree"])
        law.names_, law.low_, law.high_ = d["names"], d["low"], d["high"]
        law.constants_, law.features_ = d["constants"], d["features"]
        law.oil_ = Oil(**law.constants_["lubricant"])
        if d["flow"] is None:
            law.flow_ = law.sumps_ = None
        else:
            law.flow_ = FlowLaw._from_checked(d["flow"], law._balance)
            law.sumps_ = SumpLaw._from_checked(d["sumps"], law._balance)
        law.surface_features_, law.n_fed_ = d["surface_features"], d["n_fed"]
        law.laws_ = {k: GroupLaw._from_checked(v) for k, v in d["laws"].items()}
        law.kinds_ = {k: v["kind"] for k, v in d["laws"].items()}
        law.range_, law.provenance_, law.base_hash_ = d["range"], d["provenance"], d["base_hash"]
        law.calibration_ = None if "calibration" not in d else _plain(d["calibration"])
        law._check_box(what)
        return law

    def _check_box(self, what):
        """Every output finite at the corners and the centre of the fitted box: the schema
        bounds each number, this catches what only their combination breaks."""
        corners = np.array(list(itertools.product(*zip(self.low_, self.high_))))
        X = np.vstack([corners, (self.low_ + self.high_) / 2])
        with np.errstate(all="ignore"):
            out = self._evaluate(list(X.T), self.outputs_, NP)
        for k in self.outputs_:
            bad = ~np.isfinite(np.broadcast_to(np.asarray(out[k], float), (len(X),)))
            if bad.any():
                raise ConfigError(f"{what}: {k} is not finite at {int(bad.sum())} of the {len(X)} "
                                  "corners and centre of the fitted box (a damaged coefficient or "
                                  "constant)")

    def save(self, path) -> Path:
        """JSON file of ``to_state``, written atomically."""
        return write_text(path, json.dumps(self.to_state()[0], indent=1), "laws")

    @classmethod
    def load(cls, path) -> "BearingLaws":
        """A fitted ``BearingLaws`` from its JSON file, checked against ``LAWS_FILE``: a bad
        file is one ConfigError line naming the file and what is wrong."""
        what = f"laws: {path}"
        try:
            text = read_input(path, "laws", FILE_MAX_BYTES).decode("utf-8")
        except FileTooLarge:
            raise ConfigError(f"{what}: larger than {FILE_MAX_BYTES >> 20} MiB, not a laws file") \
                from None
        except UnicodeDecodeError:
            raise ConfigError(f"{what}: not a text file, not a laws file") from None
        try:
            check_json_depth(text, what)
            d = json.loads(text)
        except (RecursionError, ConfigError):
            raise ConfigError(f"{what}: nested too deeply, not a laws file") from None
        except json.JSONDecodeError as e:
            raise ConfigError(f"{what}: not valid JSON ({e})") from None
        except ValueError:  # Python refuses to convert integers of over 4300 digits
            raise ConfigError(f"{what}: holds an integer of thousands of digits, not a laws file") \
                from None
        if not isinstance(d, dict) or "format" not in d:
            raise ConfigError(f"{what}: not a tpjb laws file (no \"format\": \"{FORMAT}\")")
        if d["format"] != FORMAT:
            raise ConfigError(f"{what}: format {short_repr(d['format'])}, this toolkit reads "
                              f"{FORMAT} (refit with tpjb laws fit)")
        return cls.from_state(d, what=what)

    def describe(self) -> str:
        """The laws as formulas with their coefficient tables and range of validity."""
        self._check()
        c = self.constants_
        lines = [f"Heuristic laws fitted on {self.provenance_['n_samples']} full-model runs "
                 f"({self.provenance_['store']})",
                 "Range of validity (the fitted box; outside it the laws extrapolate):"]
        lines += [f"  {k:22s} {a:12.6g} .. {b:<12.6g}" for k, (a, b) in
                  self.range_["parameters"].items()]
        lines.append(f"Constants: R = {c['R']:g} m, Cb = {c['Cb']:g} m, L = {c['L']:g} m, "
                     f"{c['n_pads']} pads (where not a parameter)")
        lines += ["", "Features, each mapped to xi_i = (z_i - mid_i) / half_i in [-1, 1] over the "
                      "range of the runs a law is fitted on:"]
        for i, f in enumerate(self.features_):
            lo, hi = self.range_["features"][f]
            lines.append(f"  z{i + 1} = {f:22s} range {lo:.6g} .. {hi:.6g}")
        if self.flow_ is not None:
            fl = self.flow_
            lines += ["", "Supply flow and mean sump pressure (sump balance):"]
            lines += self._balance_lines(fl)
            lines += [f"  D(xi)  [{len(fl.draw_.coef_)} coefficients]"]
            lines += self._terms(fl.draw_)
            if self.calibration_ is not None:
                cal = self.calibration_
                lines += ["", f"Supply-flow uncertainty of the calibrated case ({FLOW_STD}, 1 "
                              "sigma; its 95 % interval is +-1.96 of it):",
                          "  std = sqrt(dQ C dQ^T + (delta Q)^2),  dQ = dQ/dtheta of the sump "
                          "balance at the pads' draw",
                          "  theta = " + ", ".join(f"{k} = {v:.6g}" for k, v in
                                                   zip(cal["parameters"], cal["values"])),
                          "  C = " + str([[float(f"{x:.4g}") for x in r]
                                          for r in cal["covariance"]])
                          + f",  delta = {cal['discrepancy_rel_std']:.4g} "
                            f"('{cal['discrepancy']}' discrepancy of the leave-one-out errors)"]
            lines += ["", "Each sump's pressure (the same balance per sump, its own net draw: what "
                      "its pad takes less", "what the upstream pad carries over, over Q0):",
                      f"  lambda_i = Lambda P_i(xi), floored at {SumpLaw.DRAW_FLOOR:g}; s_i as s "
                      "above with lambda_i;  p_sump_i = s_i^2 p_s"]
            for i, d in enumerate(self.sumps_.draws_):
                lines.append(f"  P_{i + 1}(xi)  [{len(d.coef_)} coefficients]")
                lines += self._terms(d)
        lines += ["", "Response-surface laws: y = exp(P(xi)) (log) or P(xi) (linear):"]
        if self.sumps_ is not None:
            n, j = self.provenance_["n_samples"], len(self.features_) + 1
            lo, hi = self.range_["surface_features"]["sump_over_load"]
            lines += [f"  fitted on the {self.n_fed_} of {n} runs whose sumps all hold pressure, "
                      "and valid there (a drained sump", "  starves its pad and K, C step); "
                      f"features z1 .. z{j - 1} over those runs' ranges and",
                      f"  z{j} = sump_over_load = p_sump L D / W, p_sump of the flow law"]
            if "weakest_sump" in self.surface_features_:
                lines.append(f"  z{j + 1} = weakest_sump = min_i s_i, s_i of the sump laws")
            lines += [f"  z{i + 1} range {a:.6g} .. {b:.6g}" for i, (a, b) in
                      enumerate(self.range_["surface_features"].values())]
        for k, law in self.laws_.items():
            sym = SYMBOLS[self.kinds_[k]].format(name=k)
            lines.append(f"  {sym}  [{law.transform}, degree {law.degree}, "
                         f"{len(law.coef_)} coefficients]")
            lines += self._terms(law)
        lines.append("  (mu, rho, cp at the supply temperature Ts; w = speed in rad/s, "
                     "N = speed in rev/s, W = load magnitude)")
        return "\n".join(lines)

    def _balance_lines(self, fl) -> list[str]:
        """The sump balance of ``describe``, as the case's supply laws make it."""
        s, bal = self.constants_["supply"], self.flow_.balance
        lines = ["  Q0     = n_sumps Cd_o A_o sqrt(2 p_s / rho)             ideal orifice (eq 1.9)",
                 "  Lambda = n_pads w R L Cb / (2 Q0)                       Couette draw / Q0",
                 "  Pi     = p_s Cb^2 / (mu w R^2),  S = mu N L D / W (R/Cb)^2",
                 f"  lambda = Lambda exp(D(xi))        pad draw / Q0, D of degree {fl.degree} below"]
        here = (f"  here n_sumps = {s['n_sumps']}, Cd_o A_o = {s['orifice_CdA']:.5g} m2, "
                f"rho = {s['density']:g} kg/m3")
        if not bal.laminar and bal.l_over_d <= 0:
            return lines + [
                "  kappa  = Cd_o A_o / (Cd_l A_l)                          orifice / sump leakage",
                f"  k      = 1 / ({fl.e_:.5g} kappa)",
                "  s      = max(0, 1 - lambda^2) / (lambda k + sqrt(1 + k^2 - lambda^2))   "
                "(closed form)",
                "  Q      = Q0 sqrt(1 - s^2),   p_sump = s^2 p_s",
                f"{here}, Cd_l A_l = {s['leakage_CdA']:.5g} m2 (kappa = "
                f"{s['orifice_CdA'] / s['leakage_CdA']:.4g}); rms log-flow residual {fl.rms_:.2e}",
                "  limits: kappa -> 0 and lambda -> 0 give the ideal orifice Q = Q0; "
                "lambda >= 1 starves the sumps (Q = Q0, p_sump = 0)"]
        lines += ["  t      = sqrt(1 - s^2),  s = sqrt(p_sump / p_s)"]
        if bal.l_over_d > 0:
            lines += [
                "  q(t)   = t^2 / (t (1 - Cd_u eps(Re t)) + 20 Cd_u (1 + 2.25 l/d) / Re)   holes' "
                "flow / Q0",
                "           (Lichtarowicz et al. 1965 eq 13; eps(Re) = 0.005 (l/d) / (1 + 7.5 "
                "log10(1.5e-4 Re)^2))",
                "  Re     = d sqrt(2 p_s / rho) / nu                       the holes' Reynolds "
                "number",
                f"           Cd_u = {bal.cd_u:.5g}, l/d = {bal.l_over_d:.4g}, d = "
                f"{s['orifice_diameter_m']:g} m"]
        else:
            lines += ["  q(t)   = t                                             holes' flow / Q0"]
        if bal.laminar:
            lines += [
                "  kappa  = mu Q0 / (Cb^3 p_s), kappa_gap = mu Q0 / (G p_s)   per sump",
                f"  leak   = s^2 ({fl.e_:.5g} / kappa + 1 / kappa_gap)      the pads' "
                "pressure-fed intake (e Cb^3) and the gaps (G)",
                f"           G = {s['leakage_conductance_m3']:.4g} m3"]
        else:
            lines += ["  kappa  = Cd_o A_o / (Cd_l A_l)                          orifice / sump "
                      "leakage",
                      f"  leak   = s / ({fl.e_:.5g} kappa)"]
        return lines + [
            "  q(t)   = leak + lambda, solved by Newton from the constant-Cd closed form "
            f"({NEWTON_STEPS} steps); Q = Q0 q(t), p_sump = s^2 p_s",
            f"{here}; rms log-flow residual {fl.rms_:.2e}",
            "  limits: a draw above the holes' full delivery q(1) starves the sumps (p_sump = 0)"]

    @staticmethod
    def _terms(law) -> list[str]:
        terms = []
        for p, cf in zip(law.powers_, law.coef_):
            mono = " ".join(f"xi{j + 1}" + (f"^{e}" if e > 1 else "")
                            for j, e in enumerate(p) if e) or "1"
            terms.append(f"{cf:+.5e} {mono}")
        return ["      " + "   ".join(terms[j:j + 4]) for j in range(0, len(terms), 4)]



# the name the laws' many callers (commands, benchmarks, tests) read a file by
load = BearingLaws.load
