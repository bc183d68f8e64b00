"""Calibration of a bearing's supply on measured flows (``tpjb calibrate flow-rates``).

At most three named global ``[supply]`` parameters (``PARAMETERS``) are fitted by bounded
least squares (``scipy.optimize.least_squares``, trust-region reflective) on the relative
flow residuals ``Q_model / Q_measured - 1`` of the measured rows (columns of
``validation.COLUMNS``). Each parameter is mapped onto [0, 1] between its bounds, linearly or
in log10 for the coefficients that span decades. A parameter that belongs to a flow law
switches the case to that law (``orifice_length_m``: the Lichtarowicz Cd; the conductance:
laminar leakage).

Every row is the full static model of the case at that row's speed, supply pressure and
temperature (isothermal film). Its flow derivatives by the parameters come from the implicit
function theorem at the converged equilibrium, ``dz/dtheta = -J^-1 dR/dtheta``: the
parameters enter only the sump balance, so ``dR/dtheta`` is the flow laws' own derivative at
the solved sump pressures and no film is re-solved for the Jacobian. Each row's next solve
starts from its last one moved along ``dz/dtheta`` (a first-order predictor), which leaves
Newton about one iteration.

Identifiability (``_identify``): after the fit of all named parameters, one at a bound is
fixed there, and one whose standard error is at least ``IDENTIFIED`` (half) of its value is
fixed at the case's value, else the middle of its bounds (the worst first); the rest are
refitted until each calibrated parameter is identified. Fixed ones are reported with reason.
``loss`` (``LOSSES``) makes the fit robust (Huber, Cauchy), its threshold from each fold's
own rows.

Reported: the fit, the standard errors, 95 % intervals and correlation of the calibrated
parameters (Gauss-Newton covariance ``s^2 (J^T J)^-1`` at the optimum, ``s^2`` the residual
variance on n - p degrees of freedom), the first fit's, the leave-one-out and k-fold
cross-validated errors (each fold refitted from the full fit), the residual per row, and each
row's 95 % prediction interval with the leave-one-out coverage (``uncertainty``).
``case_toml`` writes the calibrated case, its ``[calibration]`` table included.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import time
from dataclasses import dataclass

import numpy as np

from tpjb.budget import time_budget
from tpjb.errors import ConfigError, ConvergenceError
from tpjb.fullmodel.config import make_case
from tpjb.fullmodel.film.equilibrium import free_coordinates, solve_equilibrium
from tpjb.fullmodel.film.supply import SumpNetwork
from tpjb.fullmodel.static import build_bearing
from .flow_rates import FlowRow, row_data, temperature_effect
from .uncertainty import HUBER_C, Z95, choose_discrepancy, discrepancy, huber_scale, read_calibration

# [supply] key: (lower, upper, log10-scaled, the law it needs: (key, value) or None).
# The orifice length's bounds are in orifice diameters (the correlation's 2 <= l/d <= 10).
PARAMETERS = {
    "orifice_Cd": (0.3, 1.0, False, None),
    "orifice_length_m": (2.0, 10.0, False, ("orifice_Cd_law", "lichtarowicz")),
    "leakage_Cd": (1e-4, 0.5, True, ("leakage_law", "orifice")),
    "leakage_conductance_m3": (1e-16, 1e-9, True, ("leakage_law", "laminar")),
}
DEFAULT_PARAMETERS = ("orifice_Cd", "orifice_length_m", "leakage_conductance_m3")
MAX_PARAMETERS = 3
# scipy.optimize.least_squares losses on the relative residuals: least squares, Huber's
# (quadratic within c s, linear beyond), Cauchy's (the Student-t likelihood of one degree of
# freedom); the threshold c s: HUBER_C times the Huber scale of the rows' least-squares residuals
LOSSES = ("linear", "huber", "cauchy")
KFOLD = 4


@dataclass(frozen=True)
class Parameter:
    name: str
    lower: float
    upper: float
    log: bool

    def value(self, x):
        """Physical value at the scaled coordinate x in [0, 1] and its derivative by x."""
        if self.log:
            a, b = math.log10(self.lower), math.log10(self.upper)
            v = 10.0 ** (a + x * (b - a))
            return v, v * math.log(10.0) * (b - a)
        return self.lower + x * (self.upper - self.lower), self.upper - self.lower

    def scaled(self, v: float) -> float:
        if self.log:
            a, b = math.log10(self.lower), math.log10(self.upper)
            return (math.log10(v) - a) / (b - a)
        return (v - self.lower) / (self.upper - self.lower)


def parse_parameters(text: str | None) -> tuple[str, ...]:
    names = DEFAULT_PARAMETERS if text is None else tuple(
        k.strip() for k in text.split(",") if k.strip())
    bad = [k for k in names if k not in PARAMETERS]
    if bad or not names or len(set(names)) != len(names) or len(names) > MAX_PARAMETERS:
        raise ConfigError(f"--params: 1 to {MAX_PARAMETERS} distinct names of "
                          f"{', '.join(PARAMETERS)}, got {text!r}")
    laws = {}
    for k in names:
        law = PARAMETERS[k][3]
        if law is not None and laws.setdefault(law[0], law[1]) != law[1]:
            raise ConfigError(f"--params: {k} needs {law[0]} = {law[1]!r}, another parameter "
                              f"needs {laws[law[0]]!r}")
    return names


def prepare_case(case: dict, names: tuple[str, ...]) -> tuple[dict, list[Parameter], np.ndarray]:
    """The case switched to the laws the parameters need, its parameters (bounds) and the
    scaled start: the case's values where it has them, else the middle of the bounds."""
    d = copy.deepcopy(case)
    d.pop("calibration", None)  # a calibrated case's uncertainty is no input of a new fit
    if d.get("model", {}).get("physics", "isothermal") != "isothermal":
        raise ConfigError("case: calibration needs model.physics = 'isothermal' (the film at "
                          "each row's supply temperature)")
    sup = d.get("supply")
    if sup is None:
        raise ConfigError("case: needs a [supply] section (the flow measured is the orifices')")
    bore = make_case(d).supply.orifice_diameter_m
    for k in names:
        law = PARAMETERS[k][3]
        if law is None or sup.get(law[0], _DEFAULT_LAW[law[0]]) == law[1]:
            continue
        sup[law[0]] = law[1]
        for old in _REPLACED_KEYS[law]:
            sup.pop(old, None)
    params, x0 = [], []
    for k in names:
        lo, hi, log, _ = PARAMETERS[k]
        if k == "orifice_length_m":
            lo, hi = lo * bore, hi * bore
        p = Parameter(k, lo, hi, log)
        params.append(p)
        v = sup.get(k)
        x0.append(0.5 if v is None else min(max(p.scaled(v), 0.0), 1.0))
    start = {p.name: p.value(x)[0] for p, x in zip(params, x0)}
    if sup.get("orifice_Cd_law") == "lichtarowicz" and "orifice_length_m" not in sup:
        sup["orifice_length_m"] = start.get("orifice_length_m", 5.0 * bore)
    if sup.get("leakage_law") == "laminar" and "leakage_conductance_m3" not in sup:
        sup["leakage_conductance_m3"] = start.get("leakage_conductance_m3", 1e-13)
    make_case(d)  # the switched case must stand on its own
    return d, params, np.array(x0)


_DEFAULT_LAW = {"orifice_Cd_law": "constant", "leakage_law": "orifice"}
# keys of the law a parameter switches away from: a constant Cd is no high-Re limit, so the
# correlation's own Cd_u (0.827 - 0.0085 l/d) applies unless orifice_Cd is fitted too
_REPLACED_KEYS = {("orifice_Cd_law", "lichtarowicz"): ("orifice_Cd",),
                  ("leakage_law", "laminar"): ("leakage_area_m2", "leakage_Cd"),
                  ("leakage_law", "orifice"): ("leakage_conductance_m3",)}


class RowModel:
    """One measured row on the case: its bearing (built once), and its last equilibrium with
    the sensitivity of the unknowns, to predict the next solve's start."""

    def __init__(self, case: dict, row: FlowRow):
        self.row, self.data = row, row_data(row, None, case)
        c = make_case(self.data)
        self.bearing = build_bearing(c)
        self.applied = np.zeros(self.bearing.n_coords)
        self.applied[:2] = c.operating.load_N
        misaligned = c.operating.moment_Nm is not None
        if misaligned:
            self.applied[2:4] = c.operating.moment_Nm
        self.free = free_coordinates(self.bearing, True, misaligned)
        self.tol, self.max_iter = c.solver.tol, c.solver.max_iter
        self.max_time_s = c.solver.max_time_s
        self.last = None  # (theta, equilibrium, dz/dtheta)
        self.solves = 0

    def supply(self, values: dict):
        d = dict(self.data, supply={**self.data["supply"], **values})
        return make_case(d).supply

    def _solve(self, net, start):
        # a warm start that fails is given up early: the cold start (with load continuation,
        # as tpjb solve) is the fallback
        warm = start is not None
        with time_budget(self.max_time_s):  # each solve on the static solve's budget
            return solve_equilibrium(self.bearing, self.applied, np.zeros(self.bearing.n_coords),
                                     self.free, network=net,
                                     p_supply=net.supply.supply_pressure_Pa, tol=self.tol,
                                     max_iter=min(self.max_iter, 20) if warm else self.max_iter,
                                     start=start, continuation=not warm)

    def flow(self, names, theta, steps) -> tuple[float, np.ndarray]:
        """Supply flow [m3/s] at parameter values ``theta`` and its gradient by them
        (``steps``: the finite-difference steps of the flow laws, inside the bounds)."""
        theta = np.asarray(theta, float)
        sup = self.supply(dict(zip(names, theta)))
        net = SumpNetwork(self.bearing, sup)
        nf = self.free.size
        eq = None
        if self.last is not None:
            th0, eq0, dz = self.last
            z = dz @ (theta - th0)
            coords = eq0.coords.copy()
            coords[self.free] += z[:nf]
            for start in (dataclasses.replace(eq0, coords=coords, sump_state=eq0.sump_state + z[nf:]),
                          eq0):
                try:
                    eq = self._solve(net, start)
                    break
                except (ConvergenceError, ValueError):  # the prediction left the film or sump range
                    continue
        if eq is None:
            eq = self._solve(net, None)
        self.solves += 1
        q, dq, dz = self._sensitivity(net, eq, names, theta, steps)
        self.last = (theta, eq, dz)
        return q, dq

    def _sensitivity(self, net, eq, names, theta, steps):
        sup, f, nf = net.supply, self.free, self.free.size
        T = self.bearing.tangent(eq.films)
        s, ps = eq.sump_state, sup.supply_pressure_Pa
        _, D = net.edges(s)
        d_q, _, d_s, _ = net.net_derivatives(T, s, ps)
        A = np.block([[T.F_q[np.ix_(f, f)], (T.F_e @ D)[f]], [d_q[:, f], d_s]])
        p, dp = net.pressure(s)
        q_or, dor = sup.orifice(ps - p)
        q_lk = sup.leakage(p)[0]
        B = np.zeros((A.shape[0], len(names)))
        explicit = np.zeros(len(names))
        for k, (th, h) in enumerate(zip(theta, steps)):
            pert = self.supply({n: (th + h if j == k else v)
                                for j, (n, v) in enumerate(zip(names, theta))})
            qk, lk = pert.orifice(ps - p)[0], pert.leakage(p)[0]
            B[nf:, k] = ((qk - lk) - (q_or - q_lk)) / h
            explicit[k] = (qk - q_or).sum() / h
        # equilibrate rows and columns: forces [N] and flows [m3/s] differ by ~1e9
        r = 1.0 / np.maximum(np.abs(A).max(axis=1), 1e-300)
        c = 1.0 / np.maximum(np.abs(A).max(axis=0), 1e-300)
        dz = -c[:, None] * np.linalg.solve(r[:, None] * A * c[None, :], r[:, None] * B)
        dQ = explicit - (dor * dp) @ dz[nf:]
        return float(q_or.sum()), dQ, dz


class Calibration:
    """The rows' models on one case and parameter set, with their values cached by the
    scaled parameter vector (every fold's fit starts where the full fit ended)."""

    def __init__(self, case: dict, rows: list[FlowRow], names: tuple[str, ...],
                 loss: str = "linear"):
        if loss not in LOSSES:
            raise ConfigError(f"--loss: must be one of {', '.join(LOSSES)}, got {loss!r}")
        self.loss = loss
        if len(rows) < len(names) + 1:
            raise ConfigError(f"data: {len(rows)} row(s) for {len(names)} parameter(s); a "
                              f"calibration needs at least {len(names) + 1} (standard errors, "
                              f"leave-one-out)")
        self.case, self.params, self.x0 = prepare_case(case, names)
        self.names, self.rows = names, rows
        self.measured = np.array([r.flow_l_min for r in rows]) / 6e4
        self.models = [RowModel(self.case, r) for r in rows]
        self._cache: dict[tuple, dict[int, tuple[float, np.ndarray]]] = {}

    def theta(self, x):
        return np.array([p.value(xi)[0] for p, xi in zip(self.params, x)])

    def values(self, x, idx):
        """Relative residuals of rows ``idx`` at scaled parameters ``x`` and their Jacobian
        by ``x``."""
        key = tuple(np.round(np.asarray(x, float), 15))
        got = self._cache.setdefault(key, {})
        th = self.theta(x)
        dth = np.array([p.value(xi)[1] for p, xi in zip(self.params, x)])
        steps = [1e-6 * v if v * (1 + 1e-6) <= p.upper else -1e-6 * v
                 for p, v in zip(self.params, th)]
        for i in idx:
            if i not in got:
                got[i] = self.models[i].flow(self.names, th, steps)
        r = np.array([got[i][0] / self.measured[i] - 1.0 for i in idx])
        J = np.array([got[i][1] / self.measured[i] for i in idx]) * dth[None, :]
        return r, J

    def fit(self, idx, x0):
        from scipy.optimize import least_squares

        idx = list(idx)

        def run(x, **robust):
            return least_squares(lambda x: self.values(x, idx)[0], x,
                                 jac=lambda x: self.values(x, idx)[1], bounds=(0.0, 1.0),
                                 method="trf", xtol=1e-6, ftol=1e-6, gtol=1e-8, **robust).x

        x = run(x0)
        if self.loss == "linear":
            return x
        # the robust loss's threshold from these rows' own least-squares residuals: c times
        # their Huber scale, so each fold's fit sees only its own rows
        fs = HUBER_C * huber_scale(self.values(x, idx)[0])
        return x if fs == 0 else run(x, loss=self.loss, f_scale=fs)

    def predict(self, x, idx):
        return self.values(x, idx)[0]


IDENTIFIED = 0.5  # a calibrated parameter's standard error must stay below this fraction of it
# what a bound of a parameter means physically, for the report
BOUND_MEANING = {("leakage_conductance_m3", "lower"): "no sump leakage",
                 ("leakage_Cd", "lower"): "almost no sump leakage",
                 ("orifice_length_m", "lower"): "the shortest hole of the correlation",
                 ("orifice_length_m", "upper"): "the longest hole of the correlation"}


def _statistics(cal, x):
    """Residuals, Jacobian by the physical parameters, values, which are free (off their
    bounds), the free ones' Gauss-Newton covariance, standard errors and correlation."""
    n, p = len(cal.rows), len(cal.params)
    r, Jx = cal.values(x, range(n))
    theta = cal.theta(x)
    dth = np.array([q.value(xi)[1] for q, xi in zip(cal.params, x)])
    J = Jx / dth[None, :]
    free = np.array([1e-6 < xi < 1 - 1e-6 for xi in x])
    s2 = float(r @ r) / max(n - int(free.sum()), 1)
    se, corr, cov = np.full(p, np.nan), np.full((p, p), np.nan), np.zeros((p, p))
    if free.any():
        Jf = J[:, free]
        cf = s2 * np.linalg.inv(Jf.T @ Jf)
        sf = np.sqrt(np.diag(cf))
        cov[np.ix_(free, free)] = cf
        se[free] = sf
        corr[np.ix_(free, free)] = cf / np.outer(sf, sf)
    return {"r": r, "J": J, "theta": theta, "free": free, "cov": cov, "se": se, "corr": corr,
            "s2": s2}


def _identify(case, rows, names, loss="linear"):
    """Fit ``names``; while a parameter is at a bound (fixed there) or not identified
    (standard error >= ``IDENTIFIED`` x its value: the one worst determined is fixed at the
    case's value, else the middle of its bounds), fix it and refit the others. Returns the
    final calibration, its scaled optimum, the first fit's statistics and the fixed
    parameters (name, value, reason)."""
    cal = Calibration(case, rows, names, loss)
    x = cal.fit(range(len(rows)), cal.x0)
    first = _statistics(cal, x)
    first["names"], first["params"] = list(names), cal.params
    given = case.get("supply", {})
    fixed = []
    while True:
        st = first if not fixed and cal.names == tuple(names) else _statistics(cal, x)
        fix = []
        for q, xi, v in zip(cal.params, x, st["theta"]):
            if not 1e-6 < xi < 1 - 1e-6:
                side = "lower" if xi <= 1e-6 else "upper"
                b = q.lower if side == "lower" else q.upper
                what = BOUND_MEANING.get((q.name, side))
                fix.append((q.name, b, f"at its {side} bound {b:g}" + (f" ({what})" if what else "")
                            + ": the rows push it there"))
        if not fix:
            ratio = st["se"] / np.abs(st["theta"])
            k = int(np.argmax(ratio))
            if ratio[k] < IDENTIFIED:
                return cal, x, first, fixed
            q = cal.params[k]
            v = given.get(q.name)
            where = "the case's value" if v is not None else "the middle of its bounds"
            v = float(v) if v is not None else q.value(0.5)[0]
            fix.append((q.name, v, f"not identified by the rows: standard error "
                        f"{st['se'][k]:.3g} >= {IDENTIFIED:g} x its fitted {st['theta'][k]:.4g}; "
                        f"fixed at {where}"))
        fixed += fix
        rest = tuple(k for k in cal.names if k not in {f[0] for f in fix})
        if not rest:
            raise ConfigError(f"calibrate: the rows identify none of {', '.join(names)} "
                              f"({'; '.join(f'{n}: {why}' for n, _, why in fixed)})")
        d = copy.deepcopy(cal.case)
        d["supply"].update({n: v for n, v, _ in fix})
        cal = Calibration(d, rows, rest, loss)
        x = cal.fit(range(len(rows)), cal.x0)


def calibrate_flow_rates(case: dict, rows: list[FlowRow], names=DEFAULT_PARAMETERS,
                         kfold: int = KFOLD, loss: str = "linear") -> dict:
    """Fit the identified ones of ``names`` on ``rows``, cross-validate, estimate the
    prediction intervals, and report (see the module docstring)."""
    from scipy.stats import t as student_t

    t0 = time.perf_counter()
    cal, x, first, fixed = _identify(case, rows, tuple(names), loss)
    n, p = len(rows), len(cal.names)
    allrows = list(range(n))
    st = _statistics(cal, x)
    r, theta, se = st["r"], st["theta"], st["se"]
    loo = np.empty(n)
    for i in allrows:
        xi = cal.fit([j for j in allrows if j != i], x)
        loo[i] = cal.predict(xi, [i])[0]
    kf = None
    k = min(kfold, n)
    order = np.argsort([row.pressure_MPa for row in rows], kind="stable")
    folds = [sorted(int(j) for j in order[f::k]) for f in range(k)]
    if k >= 2 and all(n - len(fo) >= p + 1 for fo in folds):
        e = np.empty(n)
        for fo in folds:
            xf = cal.fit([j for j in allrows if j not in fo], x)
            e[fo] = cal.predict(xf, fo)
        kf = {"k": k, "folds": [[rows[j].row for j in fo] for fo in folds],
              "mean_abs_rel_error": float(np.abs(e).mean()),
              "max_abs_rel_error": float(np.abs(e).max())}
    # prediction intervals: the parameters' relative variance at each row and the
    # discrepancy from the leave-one-out errors (relative to the prediction)
    g = st["J"] / (1.0 + r)[:, None]
    v_par = np.einsum("ij,jk,ik->i", g, st["cov"], g)
    e_loo = 1.0 / (1.0 + loo) - 1.0
    intervals, chosen = choose_discrepancy(e_loo, v_par)
    delta = discrepancy(e_loo, v_par, chosen["method"])
    hw_fit = Z95 * np.sqrt(v_par + delta**2)
    model = (1.0 + r) * cal.measured * 6e4
    out_rows = [{"row": row.row, "pressure_MPa": row.pressure_MPa,
                 "temperature_K": row.temperature_K, "speed_rad_s": row.speed_rad_s,
                 "measured_l_min": row.flow_l_min, "model_l_min": float(m),
                 "residual": float(ri), "loo_residual": float(li),
                 "half_width_rel": float(h), "loo_half_width_rel": float(hl),
                 "loo_inside": bool(ins)}
                for row, m, ri, li, h, hl, ins in zip(rows, model, r, loo, hw_fit,
                                                      chosen["half_width"], chosen["inside"])]
    sup = cal.case["supply"]
    sup.update({q.name: float(v) for q, v in zip(cal.params, theta)})
    tq = float(student_t.ppf(0.975, max(n - p, 1)))
    params = [{"name": q.name, "value": float(v), "standard_error": float(e),
               "ci95": [float(v - tq * e), float(v + tq * e)], "lower": q.lower,
               "upper": q.upper, "at_bound": False, "fixed": None}
              for q, v, e in zip(cal.params, theta, se)]
    bounds = {q.name: (q.lower, q.upper) for q in first["params"]}
    for name, v, why in fixed:
        params.append({"name": name, "value": float(v), "standard_error": None, "ci95": None,
                       "lower": bounds[name][0], "upper": bounds[name][1],
                       "at_bound": "bound" in why.split(":")[0], "fixed": why})
    cal.case["calibration"] = {
        "parameters": list(cal.names), "covariance": st["cov"].tolist(),
        "discrepancy": chosen["method"], "discrepancy_rel_std": float(delta),
        "fixed": [f"{name} = {v:.6g}: {why}" for name, v, why in fixed], "n_rows": n,
        "loo_inside": chosen["n_inside"], "loo_mean_half_width": chosen["mean_half_width"]}
    return {
        "parameters": params,
        "correlation": [[float(v) for v in row] for row in st["corr"]],
        "first_fit": {"parameters": first["names"],
                      "values": first["theta"].tolist(),
                      "standard_errors": [None if math.isnan(v) else float(v) for v in first["se"]],
                      "correlation": [[None if math.isnan(v) else float(v) for v in row]
                                      for row in first["corr"]]},
        "loss": loss,
        "laws": {"orifice_Cd_law": sup.get("orifice_Cd_law", "constant"),
                 "leakage_law": sup.get("leakage_law", "orifice")},
        "rows": out_rows,
        "fit_mean_abs_rel_error": float(np.abs(r).mean()),
        "fit_max_abs_rel_error": float(np.abs(r).max()),
        "loo_mean_abs_rel_error": float(np.abs(loo).mean()),
        "loo_max_abs_rel_error": float(np.abs(loo).max()),
        "kfold": kf, "temperature_effect": temperature_effect(out_rows),
        "discrepancy": {"method": chosen["method"], "rel_std": float(delta),
                        "candidates": {m: {kk: c[kk] for kk in ("n_inside", "mean_half_width",
                                                                "interval_score")}
                                       for m, c in intervals.items()}},
        "loo_intervals": {"n_inside": chosen["n_inside"], "n": n,
                          "mean_half_width": chosen["mean_half_width"]},
        "row_solves": sum(m.solves for m in cal.models), "wall_s": time.perf_counter() - t0,
        "case": cal.case}


def format_calibration(c: dict, data_name: str, case_name: str) -> str:
    from .flow_rates import format_temperature_effect

    lines = [f"Calibration of the supply on {len(c['rows'])} measured rows ({data_name}); case "
             f"{case_name}; laws: orifice_Cd_law = {c['laws']['orifice_Cd_law']!r}, "
             f"leakage_law = {c['laws']['leakage_law']!r}; loss {c['loss']!r}"]
    ff = c["first_fit"]
    cells = [f"{k} = {v:.4g}" + ("" if e is None else f" +- {e:.3g}")
             for k, v, e in zip(ff["parameters"], ff["values"], ff["standard_errors"])]
    pairs = [f"{a}/{b} {ff['correlation'][i][j]:+.3f}" for i, a in enumerate(ff["parameters"])
             for j, b in enumerate(ff["parameters"])
             if j > i and ff["correlation"][i][j] is not None]
    lines.append("  identifiability, first fit of all: " + "; ".join(cells)
                 + (f" (correlation {'; '.join(pairs)})" if pairs else ""))
    lines.append("  parameter                 value         std. error    95 % interval")
    for q in c["parameters"]:
        if q["fixed"] is None:
            lines.append(f"  {q['name']:24s}  {q['value']:12.5g}  {q['standard_error']:12.3g}  "
                         f"[{q['ci95'][0]:.5g}, {q['ci95'][1]:.5g}]")
        else:
            lines.append(f"  {q['name']:24s}  {q['value']:12.5g}  FIXED: {q['fixed']}")
    cal = [q["name"] for q in c["parameters"] if q["fixed"] is None]
    pairs = [f"{a}/{b} {c['correlation'][i][j]:+.3f}" for i, a in enumerate(cal)
             for j, b in enumerate(cal) if j > i]
    if pairs:
        lines.append("  correlation: " + "; ".join(pairs))
    lines.append("  row  dp[MPa]  T[K]    measured  model (residual) +-95%   left out (LOO "
                 "residual) +-95%  inside")
    for o in c["rows"]:
        lines.append(f"  {o['row']:>3}  {o['pressure_MPa']:7.3f}  {o['temperature_K']:6.2f}  "
                     f"{o['measured_l_min']:8.2f}  {o['model_l_min']:8.2f} ({100 * o['residual']:+6.2f}%)"
                     f" {100 * o['half_width_rel']:4.1f}%  "
                     f"{o['measured_l_min'] * (1 + o['loo_residual']):8.2f} "
                     f"({100 * o['loo_residual']:+6.2f}%) {100 * o['loo_half_width_rel']:4.1f}%  "
                     f"{'yes' if o['loo_inside'] else 'NO'}")
    lines.append(f"  fit:           mean |rel err| {100 * c['fit_mean_abs_rel_error']:.2f} %, "
                 f"max {100 * c['fit_max_abs_rel_error']:.2f} %")
    lines.append(f"  leave-one-out: mean |rel err| {100 * c['loo_mean_abs_rel_error']:.2f} %, "
                 f"max {100 * c['loo_max_abs_rel_error']:.2f} %")
    kf = c["kfold"]
    lines.append("  k-fold: too few rows" if kf is None else
                 f"  {kf['k']}-fold (folds by pressure rank): mean |rel err| "
                 f"{100 * kf['mean_abs_rel_error']:.2f} %, max {100 * kf['max_abs_rel_error']:.2f} %")
    d, li = c["discrepancy"], c["loo_intervals"]
    cands = "; ".join(f"{m}: {v['n_inside']} inside, half-width {100 * v['mean_half_width']:.2f} %, "
                      f"score {100 * v['interval_score']:.2f} %" for m, v in d["candidates"].items())
    lines.append(f"  95 % intervals, leave-one-out: {li['n_inside']} of {li['n']} rows inside, "
                 f"mean half-width {100 * li['mean_half_width']:.2f} %; discrepancy "
                 f"{d['method']!r} (lowest interval score; {cands}), rel. std "
                 f"{100 * d['rel_std']:.2f} %")
    lines.append(format_temperature_effect(c["temperature_effect"]))
    lines.append(f"  {c['row_solves']} row solves, {c['wall_s']:.1f} s")
    return "\n".join(lines)


def predict_intervals(case: dict, rows) -> list[dict] | None:
    """Each row's model flow with its 95 % interval [l/min] on a calibrated case (None for
    a case without ``[calibration]``); the measured flow's place in it."""
    cal = read_calibration(case)
    if cal is None:
        return None
    names, C, d = cal["parameters"], cal["covariance"], cal["discrepancy_rel_std"]
    theta = np.array([float(case["supply"][k]) for k in names])
    bore = case["supply"].get("orifice_diameter_m", 1.0)
    upper = [PARAMETERS[k][1] * (bore if k == "orifice_length_m" else 1.0) for k in names]
    steps = [1e-6 * v if v * (1 + 1e-6) <= u else -1e-6 * v for v, u in zip(theta, upper)]
    out = []
    for row in rows:
        q, dq = RowModel(case, row).flow(names, theta, steps)
        g = dq / q
        v = float(g @ C @ g)
        hw = Z95 * math.sqrt(v + d * d)
        m = q * 6e4
        out.append({"row": row.row, "model_l_min": m, "lower_l_min": m * (1 - hw),
                    "upper_l_min": m * (1 + hw), "half_width_rel": hw,
                    "parameter_rel_std": math.sqrt(v),
                    "measured_inside": bool(abs(row.flow_l_min / m - 1) <= hw)})
    return out


def attach_intervals(v: dict, case: dict, rows) -> dict:
    """``flow_rates.validate_flow_rates``'s result ``v`` on a calibrated ``case`` with each
    row's 95 % interval (about the row's model flow) and a summary; ``v`` as it is for a
    case without ``[calibration]``."""
    intervals = predict_intervals(case, rows)
    if intervals is None:
        return v
    for o, iv in zip(v["rows"], intervals):
        hw = iv["half_width_rel"]
        o.update(lower_l_min=o["model_l_min"] * (1 - hw), upper_l_min=o["model_l_min"] * (1 + hw),
                 half_width_rel=hw,
                 measured_inside=bool(abs(o["measured_l_min"] / o["model_l_min"] - 1) <= hw))
    t = case["calibration"]
    v["intervals"] = {
        "n_inside": sum(o["measured_inside"] for o in v["rows"]), "n": len(v["rows"]),
        "mean_half_width": float(np.mean([o["half_width_rel"] for o in v["rows"]])),
        "discrepancy": t["discrepancy"], "discrepancy_rel_std": t["discrepancy_rel_std"],
        "calibration_loo_inside": t.get("loo_inside"), "calibration_n_rows": t.get("n_rows"),
        "calibration_loo_mean_half_width": t.get("loo_mean_half_width")}
    return v


def case_toml(case: dict, header: list[str] = ()) -> str:
    """The case mapping as TOML (tables, sub-tables, numbers, booleans, strings, lists),
    ``header`` lines as comments on top."""
    out = [f"# {h}" for h in header]

    def value(v, where):
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, int):
            return str(v)
        if isinstance(v, float):
            if math.isnan(v):
                return "nan"
            return repr(v) if math.isfinite(v) else ("inf" if v > 0 else "-inf")
        if isinstance(v, str):
            return json.dumps(v)  # its escapes are TOML basic-string escapes
        if isinstance(v, (list, tuple)):
            return "[" + ", ".join(value(x, where) for x in v) + "]"
        raise ConfigError(f"{where}: cannot write {type(v).__name__} to TOML")

    def table(d, path):
        scalars = {k: v for k, v in d.items() if not isinstance(v, dict)}
        if path:
            out.append("")
            out.append("[" + ".".join(_key(k) for k in path) + "]")
        out.extend(f"{_key(k)} = {value(v, '.'.join(path + [k]))}" for k, v in scalars.items())
        for k, v in d.items():
            if isinstance(v, dict):
                table(v, path + [k])

    top = {k: v for k, v in case.items() if not isinstance(v, dict)}
    if top:
        raise ConfigError(f"case: top-level key {next(iter(top))!r} outside a table")
    table(case, [])
    return "\n".join(out).lstrip("\n") + "\n"


def _key(k: str) -> str:
    bare = k and all(ch.isalnum() or ch in "-_" for ch in k) and k.isascii()
    return k if bare else json.dumps(k)
