"""The heuristic laws' algebra: the supply-flow balance of a fed sump (``SumpBalance``,
``flow_ratio``), the response surfaces in dimensionless groups (``GroupLaw``), the flow and
sump laws (``FlowLaw``, ``SumpLaw``), and their guards. SI units in and out; every law is
written once for numpy and CasADi through ``surrogates.oil.Ops``."""

from __future__ import annotations

import itertools
import math
import warnings
from dataclasses import dataclass

import numpy as np

from tpjb.errors import ConfigError, FewRunsWarning
from tpjb.fullmodel.film.supply import lichtarowicz_terms
from tpjb.rom.guards import XI_LINEAR, XI_MAX, saturate
from tpjb.schema import validated
from tpjb.surrogates.oil import NP
from .file import FLOW_LAW, GROUP_LAW, SUMP_LAW


# Q0 floor [m3/s] in lambda = d / sqrt(Q0^2 + eps^2): finite derivatives at zero supply pressure
FLOW_EPS_M3_S = 1e-12
OPERATING = ("speed_rpm", "load_N", "supply_pressure_Pa", "supply_temperature_C")
# Far outside the fitted box the laws are still evaluated, finite, for an optimiser's trial
# points (with ``out_of_box`` > 0 there); the guards are the identity inside the box: the
# inputs clipped to ``rom.guards.generous_box`` (the positive ones, entering as logarithms or
# factors of the groups, by ratio), each normalised feature xi saturated beyond |xi| =
# XI_LINEAR (in the box |xi| <= 1.75 for examples/gejb200m05_laws.json), and the exponent of a
# log law saturated beyond EXP_LINEAR (in the box it is a few units: the logarithm of a
# dimensionless group), bounded by EXP_MAX: exp stays far from overflow.
POSITIVE_INPUTS = ("speed_rpm", "load_N", "clearance_m", "L_over_D", "n_pads")
EXP_LINEAR, EXP_MAX = 50.0, 100.0


def smooth_sqrt(x, delta, ops=NP):
    """Odd, smooth sqrt: x / (x^2 + delta^2)^(1/4) (sign(x) sqrt|x| for |x| >> delta)."""
    return x / ops.sqrt(ops.sqrt(x * x + delta * delta))


def flow_ratio(kappa, lam, e, ops=NP):
    """(q, s): q = Q / Q0 and s = sqrt(p_sump / p_s) from the sump balance
    sqrt(1 - s^2) = s / (e kappa) + lambda, the root s >= 0 of
    (1 + k^2) s^2 + 2 lambda k s + lambda^2 - 1 = 0, k = 1 / (e kappa), written as
    s = (1 - lambda^2) / (lambda k + sqrt(1 + k^2 - lambda^2)) (no cancellation) and clipped
    at s = 0 for lambda >= 1 (starved sump). q = sqrt(1 - s^2) is C1 across the clip."""
    k = 1.0 / (e * kappa)
    disc = ops.fmax(1.0 + k * k - lam * lam, k * k)  # the clamp only acts where s = 0
    s = ops.fmax(1.0 - lam * lam, 0.0) / (lam * k + ops.sqrt(disc))
    return ops.sqrt((1.0 - s) * (1.0 + s)), s  # factored: no cancellation as s -> 1


# Newton steps from the constant-Cd root: s within 1e-11 of the balance's root for hole Reynolds
# numbers >= 300 (test_laws); fewer miss it by 1e-3 near a starving sump with little leakage
NEWTON_STEPS = 8
LEAK_UNSEEN = 1e-3  # leakage share of the flow below which FlowLaw keeps e = 1


def _root_of_rest(u, ops=NP):
    """sqrt(1 - u^2) for u in [0, 1], as r / sqrt(max(r, 1e-30)), r = 1 - u^2: exactly 0 at
    u = 1 (a starved sump holds no pressure), and where u is clipped there its derivative is
    0, not 0 * inf."""
    r = (1.0 - u) * (1.0 + u)
    return r / ops.sqrt(ops.fmax(r, 1e-30))


@dataclass(frozen=True)
class SumpBalance:
    """The sump balance of ``FlowLaw`` and ``SumpLaw`` for the supply laws of the case
    (``[supply] orifice_Cd_law``, ``leakage_law``; fullmodel.supply), over the ideal flow
    Q0 = Cd_u A_o sqrt(2 p_s / rho) of one sump's holes, at t = sqrt(1 - s^2) and
    s = sqrt(p_sump / p_s)::

        delivery(t) = leak(s) + lambda

    The groups are ``[kappa, Lambda]``, then ``Re`` for long holes, then ``kappa_gap`` for
    laminar gaps (``n_groups`` in all):

    * ``delivery(t) = t`` for constant-Cd holes (eq 3.74); for long holes (``l_over_d`` > 0)
      the Reynolds-dependent Cd of Lichtarowicz et al. (1965, eq 13)::

          delivery(t) = t^2 / (t (1 - Cd_u eps(Re t)) + 20 Cd_u (1 + 2.25 l/d) / Re)

      with Re = d sqrt(2 p_s / rho) / nu the holes' Reynolds number at the whole supply
      pressure.
    * orifice leakage (eq 3.75): ``leak(s) = s / (e kappa)``, kappa = Cd_o A_o / (Cd_l A_l),
      e the fitted factor (1: the exact algebra of one uniform sump).
    * laminar gaps (``laminar``): what leaves a sump in proportion to its pressure, the gaps'
      G p / mu and the pads' pressure-fed intake, a conductance e Cb^3 (e fitted: the
      Couette draw in lambda cannot carry it once the sumps hold pressure and leak little)::

          leak(s) = s^2 (e / kappa + 1 / kappa_gap),
          kappa = mu Q0 / (Cb^3 p_s),  kappa_gap = mu Q0 / (G p_s)  (G = 0: inf)

    Constant Cd has a closed form in s (orifice leakage, ``flow_ratio``) or t (laminar, a
    quadratic); long holes start from it and take ``NEWTON_STEPS`` Newton steps on the
    balance, in s for orifice leakage and in t for laminar gaps (where each has a finite,
    nonzero slope at the clip it can reach), each step clipped to [0, 1].
    """

    laminar: bool = False
    l_over_d: float = 0.0
    cd_u: float = 1.0

    @property
    def n_groups(self) -> int:
        return 2 + (self.l_over_d > 0) + self.laminar

    @classmethod
    def of_supply(cls, sup: dict) -> "SumpBalance":
        """From a laws file's ``constants.supply``."""
        long_holes = sup.get("orifice_Cd_law", "constant") == "lichtarowicz"
        return cls(sup.get("leakage_law", "orifice") == "laminar",
                   sup["orifice_length_m"] / sup["orifice_diameter_m"] if long_holes else 0.0,
                   sup["orifice_Cd"] if long_holes else 1.0)

    def delivery(self, t, groups, ops=NP):
        """(q, dq/dt): the holes' flow over Q0 at t (dq/dt at frozen eps)."""
        if self.l_over_d <= 0:
            return t, 1.0
        re = groups[2]
        viscous, eps, _ = lichtarowicz_terms(re * ops.fmax(t, 1e-9), self.l_over_d, ops.log)
        a = 1.0 - self.cd_u * eps
        b = self.cd_u * viscous / ops.fmax(re, 1e-12)
        den = t * a + b
        return t * t / den, t * (t * a + 2.0 * b) / (den * den)

    def _k(self, groups, e):
        """The leakage coefficient: leak = k s (orifice) or k s^2 (laminar)."""
        if self.laminar:
            return e / groups[0] + 1.0 / groups[-1]
        return 1.0 / (e * groups[0])

    def leak(self, s, groups, e):
        return self._k(groups, e) * (s * s if self.laminar else s)

    def draw(self, s, groups, e, ops=NP):
        """lambda that holds the balance at s (a fit's start values)."""
        return self.delivery(_root_of_rest(s, ops), groups, ops)[0] - self.leak(s, groups, e)

    def solve(self, groups, lam, e, ops=NP):
        """(q, s): q = Q / Q0 the holes' flow and s = sqrt(p_sump / p_s)."""
        k = self._k(groups, e)
        if not self.laminar:
            q, s = flow_ratio(groups[0], lam, e, ops)
            if self.l_over_d <= 0:
                return q, s
            for _ in range(NEWTON_STEPS):
                t = _root_of_rest(s, ops)
                d, dd = self.delivery(t, groups, ops)
                slope = -dd * s / ops.fmax(t, 1e-12) - k  # d(delivery - leak)/ds < 0
                s = ops.fmin(ops.fmax(s - (d - k * s - lam) / slope, 0.0), 1.0)
            return self.delivery(_root_of_rest(s, ops), groups, ops)[0], s
        # laminar: t = k (1 - t^2) + lambda at constant Cd
        c = k + lam
        t = 2.0 * c / (1.0 + ops.sqrt(ops.fmax(1.0 + 4.0 * k * c, 0.0)))
        t = ops.fmin(ops.fmax(t, 0.0), 1.0)
        for _ in range(NEWTON_STEPS if self.l_over_d > 0 else 0):
            d, dd = self.delivery(t, groups, ops)
            slope = ops.fmax(dd + 2.0 * k * t, 1e-12)
            t = ops.fmin(ops.fmax(t - (d - k * (1.0 - t * t) - lam) / slope, 0.0), 1.0)
        return self.delivery(t, groups, ops)[0], _root_of_rest(t, ops)


def monomials(n_features: int, degree: int) -> np.ndarray:
    """Exponent rows of every monomial of total degree <= ``degree`` (constant first)."""
    rows = [p for d in range(degree + 1)
            for p in itertools.product(range(d + 1), repeat=n_features) if sum(p) == d]
    return np.array(sorted(set(rows), key=lambda p: (sum(p), [-v for v in p])), dtype=int)


class GroupLaw:
    """y = exp(P(xi)) (``transform = "log"``) or y = P(xi) (``"linear"``), P a polynomial of
    total degree ``degree`` in xi = features mapped to [-1, 1] over the fitted range.

    ``fit(Z, y)``: Z (n, d) features (already logarithms where the group is a power),
    y (n,). Fitted: ``low_``, ``high_`` (feature range), ``powers_`` (monomials), ``coef_``.
    A ridge of ``ridge`` (relative to the normal matrix's trace) keeps the fit well posed.
    """

    def __init__(self, degree: int = 3, transform: str = "log", ridge: float = 1e-10):
        self.degree, self.transform, self.ridge = degree, transform, ridge

    def _xi(self, Z):
        mid, half = (self.high_ + self.low_) / 2, (self.high_ - self.low_) / 2
        return saturate((Z - mid) / np.where(half > 0, half, 1.0), XI_LINEAR, XI_MAX, NP)

    def fit(self, Z, y) -> "GroupLaw":
        Z = _check_2d(Z, None, "Z")
        y = np.asarray(y, float).ravel()
        if self.transform not in ("log", "linear"):
            raise ConfigError(f"GroupLaw.transform: must be log|linear, got {self.transform!r}")
        if self.transform == "log" and not np.all(y > 0):
            raise ConfigError("GroupLaw.fit: a log law needs positive targets")
        self.low_, self.high_ = Z.min(axis=0), Z.max(axis=0)
        self.powers_ = monomials(Z.shape[1], self.degree)
        V = self._vandermonde(self._xi(Z))
        t = np.log(y) if self.transform == "log" else y
        if len(t) < V.shape[1]:
            raise ConfigError(f"GroupLaw.fit: {len(t)} samples for {V.shape[1]} coefficients "
                              f"(degree {self.degree}); lower the degree or add samples")
        N = V.T @ V
        N[np.diag_indices_from(N)] += self.ridge * np.trace(N) / len(N)
        self.coef_ = np.linalg.solve(N, V.T @ t)
        return self

    def _vandermonde(self, X):
        return np.prod(X[:, None, :] ** self.powers_[None, :, :], axis=2)

    def predict(self, Z) -> np.ndarray:
        if not hasattr(self, "coef_"):
            raise ConfigError("GroupLaw: not fitted")
        t = self._vandermonde(self._xi(_check_2d(Z, len(self.low_), "Z"))) @ self.coef_
        return np.exp(saturate(t, EXP_LINEAR, EXP_MAX, NP)) if self.transform == "log" else t

    def monomial_values(self, z, ops=NP):
        """The monomials of ``powers_`` at the feature list ``z`` (numpy arrays or casadi SX,
        ``ops`` to match), each built from a lower one by one product."""
        mid, half = (self.high_ + self.low_) / 2, (self.high_ - self.low_) / 2
        xi = [saturate((zi - m) / (h if h > 0 else 1.0), XI_LINEAR, XI_MAX, ops)
              for zi, m, h in zip(z, mid, half)]
        done = {(0,) * len(xi): 1.0}
        for p in self.powers_[1:]:  # sorted by total degree: p minus one power is done
            j = next(i for i, k in enumerate(p) if k)
            lower = list(p)
            lower[j] -= 1
            done[tuple(p)] = done[tuple(lower)] * xi[j]
        return [done[tuple(p)] for p in self.powers_]

    def expression(self, z, ops, monomials=None):
        """The law as an expression of the feature list ``z`` (numpy arrays or casadi SX);
        ``monomials``: ``monomial_values(z)`` when already at hand (laws fitted on the same
        features and degree share them)."""
        m = self.monomial_values(z, ops) if monomials is None else monomials
        t = 0.0
        for c, v in zip(self.coef_, m):
            t = t + float(c) * v
        return ops.exp(saturate(t, EXP_LINEAR, EXP_MAX, ops)) if self.transform == "log" else t

    def to_dict(self) -> dict:
        return {"degree": self.degree, "transform": self.transform, "ridge": self.ridge,
                "low": self.low_.tolist(), "high": self.high_.tolist(),
                "powers": self.powers_.tolist(), "coef": self.coef_.tolist()}

    @classmethod
    def from_dict(cls, d, what: str = "GroupLaw") -> "GroupLaw":
        """From ``to_dict``'s dict, checked against ``GROUP_LAW`` (a problem: one ConfigError
        line starting with ``what``)."""
        return cls._from_checked(validated(GROUP_LAW, d, what))

    @classmethod
    def _from_checked(cls, d) -> "GroupLaw":
        law = cls(d["degree"], d["transform"], d["ridge"])
        law.low_, law.high_ = d["low"], d["high"]
        law.powers_, law.coef_ = np.array(d["powers"], int), d["coef"]
        return law


class FlowLaw:
    """Sump-balance flow law (see the module docstring); scikit-learn estimator contract.

    The pads' draw is ``lambda = Lambda exp(P(xi))``, P a polynomial of total degree
    ``degree`` in the features xi (as ``GroupLaw``): degree 1 is the power law
    ``a Lambda Pi^b S^c ...`` in the groups, degree 2 adds their curvature.

    ``balance`` (a ``SumpBalance``, default: constant-Cd holes and orifice leakage) says which
    supply laws the sump obeys.

    ``fit(X, Y)``: X (n, g + d) = [kappa, Lambda, (Re, kappa_gap,) z_1 .. z_d], the g =
    ``balance.n_groups`` groups of the balance, then the features z (logarithms where the
    group is a power); Y (n, 2) = [Q / Q0, p_sump / p_s]. Fitted: ``e_`` (leakage factor),
    ``draw_`` (the ``GroupLaw`` of lambda / Lambda) and ``rms_`` (log-flow residual).
    """

    def __init__(self, degree: int = 2, sump_weight: float = 1.0,
                 balance: SumpBalance = SumpBalance()):
        self.degree, self.sump_weight, self.balance = degree, sump_weight, balance

    def _model(self, groups, z, e, draw, ops=NP):
        q, s = self.balance.solve(groups, groups[1] * draw.expression(z, ops), e, ops)
        return q, s * s

    def fit(self, X, Y) -> "FlowLaw":
        from scipy.optimize import least_squares

        X, Y = _check_2d(X, None, "X"), _check_2d(Y, 2, "Y")
        g = self.balance.n_groups
        if X.shape[1] < g + 1:
            raise ConfigError(f"FlowLaw.fit: X needs the {g} groups of the balance and at least "
                              "one feature")
        if not (np.all(X[:, :g] > 0) and np.all(Y[:, 0] > 0) and np.all(Y[:, 1] >= 0)):
            raise ConfigError("FlowLaw.fit: the groups and flow ratios must be positive, sump "
                              "pressure ratios >= 0")
        groups, Z = list(X[:, :g].T), X[:, g:]
        Lam = groups[1]
        q, x = Y[:, 0], Y[:, 1]
        draw = GroupLaw(self.degree, "log").fit(Z, np.ones(len(Z)))  # range and monomials
        V = draw._vandermonde(draw._xi(Z))
        # start: the draw from the observed balance where the sump holds pressure
        lam = self.balance.draw(np.sqrt(x), groups, 1.0)
        ok = (lam > 1e-6) & (x > 1e-6)
        c0 = np.zeros(V.shape[1])
        if ok.sum() >= V.shape[1]:
            c0 = np.linalg.lstsq(V[ok], np.log(lam[ok] / Lam[ok]), rcond=None)[0]
        w = self.sump_weight * max(float(np.std(np.log(q))), 1e-6) / max(float(np.std(x)), 1e-3)
        zs = list(Z.T)
        # where the sumps leak less than 0.1 % of the flow (a calibrated rig whose leakage went
        # to its bound), e is not seen by the data: it stays 1, the balance's exact algebra
        fit_e = float(np.max(self.balance.leak(np.sqrt(x), groups, 1.0) / q)) > LEAK_UNSEEN

        def res(p):
            draw.coef_ = p[1:] if fit_e else p
            qm, xm = self._model(groups, zs, math.exp(p[0]) if fit_e else 1.0, draw)
            return np.concatenate([np.log(qm / q), w * (xm - x)])

        p0 = np.concatenate([[0.0], c0]) if fit_e else c0
        sol = least_squares(res, p0, method="lm", max_nfev=200 * len(p0))
        draw.coef_ = sol.x[1:] if fit_e else sol.x
        self.e_, self.draw_ = math.exp(sol.x[0]) if fit_e else 1.0, draw
        self.rms_ = float(np.sqrt(np.mean(res(sol.x)[:len(q)] ** 2)))
        return self

    def predict(self, X) -> np.ndarray:
        """(n, 2): [Q / Q0, p_sump / p_s]."""
        if not hasattr(self, "draw_"):
            raise ConfigError("FlowLaw: not fitted")
        g = self.balance.n_groups
        X = _check_2d(X, g + len(self.draw_.low_), "X")
        q, x = self._model(list(X[:, :g].T), list(X[:, g:].T), self.e_, self.draw_)
        return np.column_stack([q, x])

    def to_dict(self) -> dict:
        return {"degree": self.degree, "e": self.e_, "draw": self.draw_.to_dict(), "rms": self.rms_}

    @classmethod
    def from_dict(cls, d, what: str = "FlowLaw") -> "FlowLaw":
        """From ``to_dict``'s dict, checked against ``FLOW_LAW``."""
        return cls._from_checked(validated(FLOW_LAW, d, what))

    @classmethod
    def _from_checked(cls, d, balance: SumpBalance = SumpBalance()) -> "FlowLaw":
        law = cls(d["degree"], balance=balance)
        law.e_, law.draw_, law.rms_ = d["e"], GroupLaw._from_checked(d["draw"]), d["rms"]
        return law


class SumpLaw:
    """Each sump's pressure from its own balance (see ``FlowLaw``; ``SumpBalance``, for constant
    Cd and orifice leakage ``sqrt(1 - s_i^2) = s_i / (e kappa) + lambda_i``),
    ``p_sump_i = s_i^2 p_s``, with e the flow law's leakage factor and the sump's net draw ``lambda_i = Lambda P_i(xi)``: what its pad
    takes less what the upstream pad carries over, over Q0, so it may be negative (P_i a
    ``GroupLaw`` polynomial, ``"linear"``). A sump whose net draw reaches the orifice's delivery
    drains (s_i = 0); the clip holds the censored runs, so the fit needs no special case.

    ``fit(X, S, e)``: X as ``FlowLaw``'s (with its ``balance``), S (n, n_sumps) =
    sqrt(p_sump_i / p_s). Fitted: ``e_`` and ``draws_`` (one ``GroupLaw`` per sump).
    """

    # the net draws of pressurised sumps lie in -0.11 .. 0.97 (Step 1) and 0.07 .. 0.99 (TEHD
    # rig); the floor keeps the closed form (a root for lambda > -1) defined where an optimiser
    # extrapolates
    DRAW_FLOOR = -0.5

    def __init__(self, degree: int = 3, balance: SumpBalance = SumpBalance()):
        self.degree, self.balance = degree, balance

    def _s(self, groups, z, draw, ops=NP):
        lam = ops.fmax(groups[1] * draw.expression(z, ops), self.DRAW_FLOOR)
        return self.balance.solve(groups, lam, self.e_, ops)[1]

    def fit(self, X, S, e) -> "SumpLaw":
        from scipy.optimize import least_squares

        X, S = _check_2d(X, None, "X"), _check_2d(S, None, "S")
        g = self.balance.n_groups
        groups, Z = list(X[:, :g].T), X[:, g:]
        Lam = groups[1]
        self.e_, self.draws_ = float(e), []
        zs = list(Z.T)
        for si in S.T:
            draw = GroupLaw(self.degree, "linear").fit(Z, np.zeros(len(Z)))  # range, monomials
            V = draw._vandermonde(draw._xi(Z))
            wet = si > 0
            if wet.sum() < V.shape[1]:
                raise ConfigError(f"SumpLaw.fit: a sump holds pressure in {int(wet.sum())} runs, "
                                  f"fewer than the {V.shape[1]} coefficients of degree "
                                  f"{self.degree}")
            lam = self.balance.draw(si, groups, self.e_)  # where the balance holds
            c0 = np.linalg.lstsq(V[wet], lam[wet] / Lam[wet], rcond=None)[0]

            def res(c, draw=draw, si=si):
                draw.coef_ = c
                return self._s(groups, zs, draw) - si

            draw.coef_ = least_squares(res, c0, method="lm", max_nfev=200 * len(c0)).x
            self.draws_.append(draw)
        return self

    def expressions(self, groups, z, ops=NP):
        """s_i = sqrt(p_sump_i / p_s), one per sump, at the balance's groups."""
        return [self._s(groups, z, d, ops) for d in self.draws_]

    def predict(self, X) -> np.ndarray:
        """(n, n_sumps): p_sump_i / p_s."""
        if not hasattr(self, "draws_"):
            raise ConfigError("SumpLaw: not fitted")
        g = self.balance.n_groups
        X = _check_2d(X, g + len(self.draws_[0].low_), "X")
        return np.column_stack(self.expressions(list(X[:, :g].T), list(X[:, g:].T))) ** 2

    def to_dict(self) -> dict:
        return {"degree": self.degree, "e": self.e_, "draws": [d.to_dict() for d in self.draws_]}

    @classmethod
    def from_dict(cls, d, what: str = "SumpLaw") -> "SumpLaw":
        """From ``to_dict``'s dict, checked against ``SUMP_LAW``."""
        return cls._from_checked(validated(SUMP_LAW, d, what))

    @classmethod
    def _from_checked(cls, d, balance: SumpBalance = SumpBalance()) -> "SumpLaw":
        law = cls(d["degree"], balance)
        law.e_, law.draws_ = d["e"], [GroupLaw._from_checked(g) for g in d["draws"]]
        return law


def _affordable_degree(n_runs, n_features, degree, what) -> int:
    """The highest degree <= ``degree`` with at least two runs per coefficient (fewer overfit:
    Step 1: 35 coefficients on 51 runs miss held-out K by up to 18 %), said when lowered."""
    d = degree
    while d > 1 and n_runs < 2 * len(monomials(n_features, d)):
        d -= 1
    if d < degree:
        warnings.warn(f"laws.fit: {n_runs} runs to fit {what} on, for the "
                      f"{len(monomials(n_features, degree))} coefficients of degree {degree}: "
                      f"they take degree {d}", FewRunsWarning, stacklevel=3)
    return d


def _check_2d(A, cols, name):
    A = np.atleast_2d(np.asarray(A, float))
    if A.ndim != 2 or (cols is not None and A.shape[1] != cols) or not np.all(np.isfinite(A)):
        raise ConfigError(f"{name}: must be a finite (n, {cols or 'd'}) array, got shape "
                          f"{A.shape}")
    return A
