"""Heuristic bearing laws: closed forms with few coefficients, fitted on full-model data.

Two kinds of law, both in dimensionless groups (SI units in and out):

* ``FlowLaw``, the supply flow and mean sump pressure of a bearing fed through orifices into
  sumps (seed eqs 1.9, 3.74-3.75, 6.1). Per sump, the orifice delivers what the sump leaks
  to the environment plus what the pads draw from it::

      sqrt(1 - s^2) = s / (e kappa) + lambda,   lambda = Lambda exp(D(xi))
      Q = Q0 sqrt(1 - s^2),   p_sump = s^2 p_s

  with ``Q0 = n_sumps Cd_o A_o sqrt(2 p_s / rho)`` the ideal orifice flow at the whole supply
  pressure, ``kappa = Cd_o A_o / (Cd_l A_l)`` the orifice-to-leakage ratio of a sump,
  ``Lambda = n_pads omega R L Cb / (2 Q0)`` the pads' Couette draw over Q0, ``Pi = p_s Cb^2 /
  (mu omega R^2)`` the supply over the hydrodynamic pressure and ``S`` the Sommerfeld number.
  The draw's exponent D is a low-degree polynomial in the logarithms of the groups (and the
  geometry parameters the data vary; see ``GroupLaw``): degree 1 is the power law
  ``lambda = a Lambda Pi^b S^c ...``. The balance is a quadratic in s, solved in closed form
  (``flow_ratio``). It reduces to the ideal orifice law Q = Q0 as the sump vents freely
  (kappa -> 0) without draw; a pad draw above the orifice's delivery (lambda >= 1) starves the
  sump (s = 0, Q = Q0). e and D's coefficients are fitted; e = 1 is the exact orifice-leakage
  algebra of one uniform sump.
* ``GroupLaw``, a response surface: a dimensionless output (K Cb / W, C Cb omega / W,
  eccentricity, power P Cb / (mu omega^2 R^3 L), h_min / Cb, pad temperature rise rho cp dT
  Cb^2 / (mu omega R^2)) as exp of a polynomial (or the polynomial itself, for cross terms that
  change sign) of the logarithms of the groups (S, omega, Pi) and of the geometry parameters
  the data vary, each mapped to [-1, 1] over the fitted range.

``BearingLaws.fit(store)`` fits every law a training store supports and carries the groups'
definitions, the base case's constants, the fitted range and the provenance. ``predict``
is vectorised numpy; ``to_casadi`` gives the same map as a ``casadi.Function`` with named
inputs and outputs (one expression, written once for both backends through ``oil.Ops``).
Both carry the domain as outputs (``validity_outputs_``): ``out_of_box``, the L1 distance
outside the fitted box in spans of each input (0 inside), and ``sump<i>_fraction``, each
sump's pressure over the supply pressure; and both are finite at any input (the guards of
``rom.guards``, the identity inside the box).
Viscosity is the lubricant's law at the supply temperature; mu, rho and cp at the supply
temperature enter the groups. Files are JSON, readable and spreadsheet-friendly, and checked
on load against one schema (``LAWS_FILE``: keys, types, physical bounds, sizes, relations)
and by evaluating the laws over their box; a bad file is one ConfigError line.
"""

from __future__ import annotations

import functools
import itertools
import json
import math
import operator
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tpjb.errors import ConfigError, DrainedSumpWarning, ExtrapolationWarning, FewRunsWarning
from tpjb.fullmodel.film.supply import lichtarowicz_terms
from tpjb.io import write_text
from tpjb.rom.guards import XI_LINEAR, XI_MAX, generous_box, saturate
from tpjb.training.space import PARAMETERS

from .oil import NP, Oil, Ops

FORMAT = "tpjb-laws-3"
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


# ---------------------------------------------------------------------------------------------
def smooth_sqrt(x, delta, ops=NP):
    """Odd, smooth sqrt: x / (x^2 + delta^2)^(1/4) (sign(x) sqrt|x| for |x| >> delta)."""
    return x / ops.sqrt(ops.sqrt(x * x + delta * delta))


# ---------------------------------------------------------------------------------------------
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


# ---------------------------------------------------------------------------------------------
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
        return cls._from_checked(_checked(GROUP_LAW, d, what))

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
        return cls._from_checked(_checked(FLOW_LAW, d, what))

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
        return cls._from_checked(_checked(SUMP_LAW, d, what))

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


# ---------------------------------------------------------------------------------------------
# Outputs of a store and their dimensionless forms: name -> (scale kind, transform or None).
# Scale kinds: see BearingLaws._scale. None transform: log if every value is positive.
DIMENSIONLESS = {
    "eccentricity_ratio": ("one", "log"),
    "min_film_thickness_m": ("clearance", "log"),
    "power_loss_W": ("power", "log"),
    "max_pad_temperature_C": ("temperature", "log"),
    "outlet_temperature_C": ("temperature", "log"),
    **{f"K{a}{b}_N_m": ("stiffness", None) for a in "xy" for b in "xy"},
    **{f"C{a}{b}_N_s_m": ("damping", None) for a in "xy" for b in "xy"},
}
SYMBOLS = {"one": "{name}", "clearance": "{name} / Cb", "power": "{name} Cb / (mu w^2 R^3 L)",
           "temperature": "({name} - Ts) rho cp Cb^2 / (mu w R^2)", "stiffness": "{name} Cb / W",
           "damping": "{name} Cb w / W"}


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

    def predict(self, points, outputs=None) -> dict:
        """Outputs (SI, temperatures in C) at ``points``: (n, d) array in ``names_`` order or a
        dict of arrays. Points outside the fitted box are evaluated and warned about."""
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
        return {k: np.broadcast_to(np.asarray(out[k], float), (len(X),)).copy() for k in names}

    def _output_names(self, outputs):
        names = self.outputs_ if outputs is None else list(outputs)
        bad = [k for k in names if k not in self.outputs_]
        if bad:
            raise ConfigError(f"laws: unknown output(s) {bad} (available: "
                              f"{', '.join(self.outputs_)})")
        return names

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
    def to_dict(self) -> dict:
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
                "range": self.range_, "provenance": self.provenance_, "base_hash": self.base_hash_}

    @classmethod
    def from_dict(cls, d, what: str = "laws") -> "BearingLaws":
        """From ``to_dict``'s dict, checked against ``LAWS_FILE`` and then evaluated over the
        fitted box, where every output must be finite (a problem: one ConfigError line
        starting with ``what``)."""
        d = _checked(LAWS_FILE, d, what)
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
        """JSON file, written atomically."""
        return write_text(path, json.dumps(self.to_dict(), indent=1), "laws")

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


# ---------------------------------------------------------------------------------------------
# The laws file's schema, in one place: every key with its type and admissible values, then
# the relations between keys. Files are untrusted input; each spec checks a value and returns
# it converted (numbers to float, number lists to arrays), and the first problem is one
# ConfigError line naming the key path. Bounds are physical (SI) and generous; they exist so
# that a damaged number is refused rather than turned into a finite but absurd prediction.

COEF_MAX = 1e6    # fitted polynomial coefficients over [-1, 1]^d lie within about +-50
FILE_MAX_BYTES = 16 * 2**20  # the committed laws files are under 100 kB
FEATURES = ("ln_S", "ln_speed", "ln_Pi", "supply_temperature_C", "ln_clearance_ratio",
            "preload", "L_over_D", "pad_arc_deg", "pivot_offset", "n_pads")  # of _features
GEOMETRY_FEATURES = ("preload", "L_over_D", "pad_arc_deg", "pivot_offset")  # read from names


def _short(v) -> str:
    if isinstance(v, (list, dict)):
        return f"a {type(v).__name__} of {len(v)}"
    if isinstance(v, int) and not isinstance(v, bool) and v.bit_length() > 64:
        return f"an integer of {v.bit_length()} bits"
    r = repr(v)
    return r if len(r) <= 40 else r[:37] + "..."


def _at(where, key) -> str:
    return f"{where}{key}" if key.startswith("[") or not where else f"{where}.{key}"


def _bad(where, must, v=None, show=True):
    got = f", got {_short(v)}" if show else ""
    raise ConfigError(f"{where or 'file'}: must {must}{got}")


class Num:
    """A finite real number (not a bool) within the bounds given; ``nan_ok``: NaN stands for
    a coefficient the lubricant's law does not use."""

    types = (int, float)

    def __init__(self, gt=None, ge=None, lt=None, le=None, nan_ok=False):
        ops = {">": operator.gt, ">=": operator.ge, "<": operator.lt, "<=": operator.le}
        self.bounds = [(ops[op], b) for b, op in ((gt, ">"), (ge, ">="), (lt, "<"), (le, "<="))
                       if b is not None]
        self.nan_ok = nan_ok
        self.text = " and ".join(f"{op} {b:g}" for b, op in ((gt, ">"), (ge, ">="), (lt, "<"),
                                                             (le, "<=")) if b is not None)

    def __call__(self, v, where):
        if type(v) not in self.types:  # bool is not a number here
            _bad(where, "be an integer" if self.types == (int,) else "be a number", v)
        try:
            x = float(v)
        except OverflowError:
            _bad(where, "be a finite number", v)
        if math.isnan(x) and self.nan_ok:
            return v
        if not math.isfinite(x):
            _bad(where, "be a finite number", v)
        if not all(op(x, b) for op, b in self.bounds):
            _bad(where, f"be {self.text}", x)
        return x if self.types != (int,) else v

    def all_ok(self, v) -> bool:
        """Whether every entry of the list ``v`` passes, at numpy speed (coefficient tables)."""
        if not all(type(x) in self.types for x in v):
            return False
        try:
            a = np.array(v, float)
        except OverflowError:
            return False
        ok = np.isfinite(a)
        for op, b in self.bounds:
            ok &= op(a, b)
        return bool(np.all(ok | np.isnan(a))) if self.nan_ok else bool(np.all(ok))


class Int(Num):
    types = (int,)


class Bool:
    def __call__(self, v, where):
        if not isinstance(v, bool):
            _bad(where, "be true or false", v)
        return v


class Str:
    def __init__(self, one_of=None, hex_digits=None):
        self.one_of, self.hex_digits = one_of, hex_digits

    def __call__(self, v, where):
        if not isinstance(v, str):
            _bad(where, "be a string", v)
        if self.one_of is not None and v not in self.one_of:
            _bad(where, f"be one of {', '.join(self.one_of)}", v)
        if self.hex_digits and (len(v) != self.hex_digits
                                or not all(c in "0123456789abcdef" for c in v)):
            _bad(where, f"be {self.hex_digits} hexadecimal digits", v)
        return v


class Maybe:
    """null or the spec's value."""

    def __init__(self, spec):
        self.spec = spec

    def __call__(self, v, where):
        return None if v is None else self.spec(v, where)


class List:
    """A list of ``item``s (at least ``min_len``, distinct if ``unique``); ``array``: returned
    as a float array."""

    def __init__(self, item, min_len=0, unique=False, array=False):
        self.item, self.min_len, self.unique, self.array = item, min_len, unique, array

    def __call__(self, v, where):
        if not isinstance(v, list):
            _bad(where, "be a list", v)
        if len(v) < self.min_len:
            _bad(where, "not be empty" if self.min_len == 1 else
                 f"have at least {self.min_len} entries", v)
        if isinstance(self.item, Num) and self.item.all_ok(v):
            out = v
        else:  # entry by entry, to name the first bad one
            out = [self.item(x, _at(where, f"[{i}]")) for i, x in enumerate(v)]
        if self.unique and len(set(out)) < len(out):
            _bad(where, "have distinct entries", v)
        return np.array(out, float) if self.array else out


class Exponents:
    """A non-empty list of lists of integers in [0, ``hi``]: a table of monomial exponents."""

    def __init__(self, hi):
        self.hi = hi

    def __call__(self, v, where):
        if not isinstance(v, list) or not v or not all(isinstance(r, list) for r in v):
            _bad(where, "be a non-empty list of lists of exponents", v)
        for i, row in enumerate(v):
            if not all(type(x) is int and 0 <= x <= self.hi for x in row):
                _bad(_at(where, f"[{i}]"), f"be integers in [0, {self.hi}]", row)
        return v


def Vec(item=None, min_len=1):
    """A non-empty list of finite numbers, as a float array."""
    return List(item or Num(), min_len, array=True)


class Pair:
    """[lo, hi] with lo < hi (``strict``) or lo <= hi."""

    def __init__(self, strict=True):
        self.strict = strict

    def __call__(self, v, where):
        if not isinstance(v, list) or len(v) != 2:
            _bad(where, "be a pair [low, high]", v)
        lo, hi = (Num()(x, _at(where, f"[{i}]")) for i, x in enumerate(v))
        if not (lo < hi if self.strict else lo <= hi):
            _bad(where, f"be [low, high] with low {'<' if self.strict else '<='} high", v)
        return [lo, hi]


class Rule:
    """A relation between the keys of one object: ``ok(d)`` must hold, else the line
    ``WHERE.key: must MUST`` (``got(d)``: what was found instead)."""

    def __init__(self, key, must, ok, got=None):
        self.key, self.must, self.ok, self.got = key, must, ok, got

    def check(self, d, where):
        if not self.ok(d):
            got = f", got {self.got(d)}" if self.got else ""
            raise ConfigError(f"{_at(where, self.key)}: must {self.must}{got}")


class Obj:
    """A JSON object with exactly the keys of ``fields`` (those in ``optional`` may be absent),
    then its ``rules``."""

    def __init__(self, fields, optional=(), rules=()):
        self.fields, self.optional, self.rules = fields, set(optional), rules

    def __call__(self, v, where):
        if not isinstance(v, dict):
            _bad(where, "be an object", v)
        extra = [k for k in v if k not in self.fields]
        if extra:
            _bad(_at(where, extra[0]), f"not be there (known keys: {', '.join(self.fields)})",
                 show=False)
        missing = [k for k in self.fields if k not in v and k not in self.optional]
        if missing:
            raise ConfigError(f"{where or 'file'}: missing key {missing[0]!r}")
        out = {k: self.fields[k](x, _at(where, k)) for k, x in v.items()}  # the file's order
        for r in self.rules:
            r.check(out, where)
        return out


class Map:
    """A JSON object of any keys (each one of ``keys`` when given), values all of ``value``."""

    def __init__(self, value, keys=None):
        self.value, self.keys = value, keys

    def __call__(self, v, where):
        if not isinstance(v, dict):
            _bad(where, "be an object", v)
        bad = [k for k in v if self.keys is not None and k not in self.keys]
        if bad:
            _bad(_at(where, bad[0]), f"be one of {', '.join(self.keys)}", show=False)
        return {k: self.value(x, _at(where, k)) for k, x in v.items()}


def _is_monomial_table(powers, n, degree) -> bool:
    """``powers`` == ``monomials(n, degree)``, checked without enumerating: as many distinct
    rows of n exponents of total <= degree as there are monomials, in that order."""
    if len(powers) != math.comb(n + degree, degree) or any(len(p) != n for p in powers):
        return False
    keys = [(sum(p), [-e for e in p]) for p in powers]
    return keys[-1][0] <= degree and all(a < b for a, b in zip(keys, keys[1:]))


def _group_law(transforms):
    return Obj({"degree": Int(ge=1, le=6), "transform": Str(transforms),
                "ridge": Num(ge=0, lt=1), "low": Vec(), "high": Vec(),
                "powers": Exponents(6),
                "coef": Vec(Num(ge=-COEF_MAX, le=COEF_MAX))},
               rules=[Rule("high", "have as many entries as low",
                           lambda g: len(g["high"]) == len(g["low"]),
                           lambda g: f"{len(g['high'])} for {len(g['low'])}"),
                      Rule("high", "be >= low in every entry",
                           lambda g: bool(np.all(g["low"] <= g["high"]))),
                      Rule("powers", "be the monomials of the degree in the features of low",
                           lambda g: _is_monomial_table(g["powers"], len(g["low"]), g["degree"])),
                      Rule("coef", "have one entry per monomial",
                           lambda g: len(g["coef"]) == len(g["powers"]),
                           lambda g: f"{len(g['coef'])} for {len(g['powers'])}")])


GROUP_LAW = _group_law(("log", "linear"))
FLOW_LAW = Obj({"degree": Int(ge=1, le=6), "e": Num(gt=0, le=100), "draw": _group_law(("log",)),
                "rms": Num(ge=0)},
               rules=[Rule("draw.degree", "be the flow law's degree",
                           lambda f: f["draw"]["degree"] == f["degree"])])
SUMP_LAW = Obj({"degree": Int(ge=1, le=6), "e": Num(gt=0, le=100),
                "draws": List(_group_law(("linear",)), 1)},
               rules=[Rule("draws", "each be of the sump laws' degree",
                           lambda s: all(g["degree"] == s["degree"] for g in s["draws"]))])
LUBRICANT = Obj({"name": Str(), "law": Str(("walther", "exponential", "constant")),
                 "density15_kg_m3": Num(ge=100, le=1e4), "expansion_1_K": Num(ge=0, lt=0.01),
                 "walther_A": Num(gt=0, le=100, nan_ok=True),
                 "walther_B": Num(gt=0, le=100, nan_ok=True),
                 "mu0_Pa_s": Num(gt=0, le=1e6, nan_ok=True), "beta_1_K": Num(ge=0, le=10),
                 "T0_C": Num(ge=-60, le=400)},
                rules=[Rule("walther_A", "be a number for the walther law",
                            lambda o: o["law"] != "walther"
                            or not math.isnan(o["walther_A"] + o["walther_B"])),
                       Rule("mu0_Pa_s", "be a number for an exponential or constant law",
                            lambda o: o["law"] == "walther" or not math.isnan(o["mu0_Pa_s"]))])
LONG_HOLES = ("orifice_Cd", "orifice_diameter_m", "orifice_length_m")
SUPPLY = Obj({"n_sumps": Int(ge=1, le=64), "orifice_CdA": Num(gt=0, le=1),
              "leakage_CdA": Num(ge=0, le=1), "density": Num(ge=100, le=1e4),
              "smoothing_Pa": Num(gt=0, le=1e6),
              "orifice_Cd_law": Str(("lichtarowicz",)), "orifice_Cd": Num(gt=0, le=1),
              "orifice_diameter_m": Num(gt=0, le=1), "orifice_length_m": Num(gt=0, le=10),
              "leakage_law": Str(("laminar",)), "leakage_conductance_m3": Num(ge=0, le=1e-3)},
             optional=("orifice_Cd_law", *LONG_HOLES, "leakage_law", "leakage_conductance_m3"),
             rules=[Rule("orifice_Cd_law", "come with orifice_Cd, orifice_diameter_m and "
                         "orifice_length_m (and they only with it)",
                         lambda s: all((k in s) == ("orifice_Cd_law" in s) for k in LONG_HOLES)),
                    Rule("leakage_law", "come with leakage_conductance_m3 (and it only with it)",
                         lambda s: ("leakage_law" in s) == ("leakage_conductance_m3" in s)),
                    Rule("leakage_CdA", "be > 0 for orifice leakage (no leakage_law)",
                         lambda s: "leakage_law" in s or s["leakage_CdA"] > 0)])
CONSTANTS = Obj({"R": Num(gt=0, le=10), "Cb": Num(gt=0, le=0.1), "L": Num(gt=0, le=10),
                 "n_pads": Int(ge=1, le=64), "speed_rpm": Num(gt=0, le=1e6),
                 "load_N": Num(gt=0, le=1e10), "supply_temperature_C": Num(ge=-60, le=400),
                 "thermal": Bool(), "lubricant": LUBRICANT, "supply": SUPPLY,
                 "supply_pressure_Pa": Num(ge=0, le=1e9)},
                optional=("supply", "supply_pressure_Pa"),
                rules=[Rule("supply_pressure_Pa", "be given with supply, and only then",
                            lambda c: ("supply" in c) == ("supply_pressure_Pa" in c))])
RANGE = Obj({"parameters": Map(Pair()), "features": Map(Pair(strict=False)),
             "surface_features": Map(Pair(strict=False))})
INFO = Map(lambda v, where: v)  # versions and revisions, kept as they are and never read
PROVENANCE = Obj({"store": Str(), "n_samples": Int(ge=1), "config_hash": Maybe(Str()),
                  "data_provenance": Maybe(INFO), "fitted_with": INFO,
                  "degree": Int(ge=1, le=6), "flow_degree": Int(ge=1, le=6)},
                 optional=("config_hash", "data_provenance", "fitted_with", "degree",
                           "flow_degree"))


def _spans(law, box) -> bool:
    """A law's feature range is the range section's (the same runs' minima and maxima)."""
    return (law["low"].tolist() == [lo for lo, _ in box.values()]
            and law["high"].tolist() == [hi for _, hi in box.values()])


def _feature_needs(d):
    """The first feature whose input the file lacks, or None."""
    for f in d["features"]:
        if (f in GEOMETRY_FEATURES and f not in d["names"]) or \
                (f == "ln_Pi" and "supply" not in d["constants"]):
            return repr(f)
    return None


def _off_range(d):
    """The first law whose feature range is not the range section's, or None."""
    laws = [("flow.draw", d["flow"]["draw"], "features")] if d["flow"] else []
    laws += [(f"sumps.draws[{i}]", g, "features")
             for i, g in enumerate(d["sumps"]["draws"] if d["sumps"] else [])]
    laws += [(f"laws.{k}", g, "surface_features") for k, g in d["laws"].items()]
    for where, g, box in laws:
        if not _spans(g, d["range"][box]):
            return f"another for {where}"
    return None


def _wrong_kind(d):
    """The first response surface whose kind or transform is not its output's."""
    for k, g in d["laws"].items():
        kind, transform = DIMENSIONLESS[k]
        if g["kind"] != kind or transform not in (None, g["transform"]):
            return f"{g['kind']} {g['transform']} for {k}"
    return None


# groups of the flow and sump laws the response surfaces take after the features (files
# fitted before weakest_sump have sump_over_load alone)
SUMP_FEATURES = ("sump_over_load", "weakest_sump")

LAWS_FILE = Obj(
    {"format": Str((FORMAT,)), "degree": Int(ge=1, le=6), "flow_degree": Int(ge=1, le=6),
     "names": List(Str(tuple(k for k in PARAMETERS if k != "sommerfeld_number")), 1, True),
     "low": Vec(), "high": Vec(), "constants": CONSTANTS,
     "features": List(Str(FEATURES), 1, True), "flow": Maybe(FLOW_LAW), "sumps": Maybe(SUMP_LAW),
     "surface_features": List(Str(FEATURES + SUMP_FEATURES), 1, True),
     "n_fed": Int(ge=1),
     "laws": Map(Obj({"kind": Str(tuple(SYMBOLS)), **GROUP_LAW.fields}, rules=GROUP_LAW.rules),
                 tuple(DIMENSIONLESS)),
     "range": RANGE, "provenance": PROVENANCE, "base_hash": Str(hex_digits=64)},
    rules=[
        Rule("low", "have one entry per name", lambda d: len(d["low"]) == len(d["names"])),
        Rule("high", "have one entry per name", lambda d: len(d["high"]) == len(d["names"])),
        Rule("range.parameters", "be the box [low, high] of each name, in the names' order",
             lambda d: list(d["range"]["parameters"]) == d["names"]
             and list(d["range"]["parameters"].values()) == np.column_stack(
                 [d["low"], d["high"]]).tolist()),
        Rule("features", "each have its parameter among names (and ln_Pi a supply)",
             lambda d: _feature_needs(d) is None, _feature_needs),
        Rule("range.features", "name the features, in order",
             lambda d: list(d["range"]["features"]) == d["features"]),
        Rule("surface_features", "be the features, then sump_over_load (and weakest_sump) "
                                 "where there is a flow law",
             lambda d: d["surface_features"] in (
                 [d["features"] + list(SUMP_FEATURES[:k]) for k in (1, 2)]
                 if d["flow"] is not None else [d["features"]])),
        Rule("range.surface_features", "name the surface features, in order",
             lambda d: list(d["range"]["surface_features"]) == d["surface_features"]),
        Rule("flow", "come with the sump laws and constants.supply (or all be absent)",
             lambda d: (d["flow"] is None) == (d["sumps"] is None)
             and (d["flow"] is None or "supply" in d["constants"])),
        Rule("flow.degree", "be flow_degree", lambda d: d["flow"] is None
             or d["flow"]["degree"] == d["flow_degree"]),
        Rule("range", "be each law's feature range (features for the flow and sump laws, "
                      "surface_features for the others)",
             lambda d: _off_range(d) is None, _off_range),
        Rule("sumps", "have the flow law's e, one draw per sump, and degree <= degree",
             lambda d: d["sumps"] is None
             or (d["sumps"]["e"] == d["flow"]["e"] and d["sumps"]["degree"] <= d["degree"]
                 and len(d["sumps"]["draws"]) == d["constants"]["supply"]["n_sumps"])),
        Rule("laws", "each have degree <= degree",
             lambda d: all(g["degree"] <= d["degree"] for g in d["laws"].values())),
        Rule("laws", "give each output its own kind and transform (see DIMENSIONLESS)",
             lambda d: _wrong_kind(d) is None, _wrong_kind),
        Rule("laws", "hold at least one law (or flow one)",
             lambda d: bool(d["laws"]) or d["flow"] is not None),
        Rule("n_fed", "be <= provenance.n_samples",
             lambda d: d["n_fed"] <= d["provenance"]["n_samples"]),
        Rule("provenance", "repeat degree and flow_degree where it has them",
             lambda d: all(d["provenance"].get(k, d[k]) == d[k]
                           for k in ("degree", "flow_degree"))),
    ])


def _checked(spec, d, what):
    """``d`` checked against ``spec``; a problem is one ConfigError line starting ``what``."""
    try:
        return spec(d, "")
    except ConfigError as e:
        raise ConfigError(f"{what}: {e}") from None


def load(path) -> BearingLaws:
    """A fitted ``BearingLaws`` from its JSON file, checked against ``LAWS_FILE``: a bad file
    is one ConfigError line naming the file and what is wrong."""
    what = f"laws: {path}"
    try:
        if Path(path).stat().st_size > FILE_MAX_BYTES:
            raise ConfigError(f"{what}: larger than {FILE_MAX_BYTES >> 20} MiB, not a laws file")
        d = json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"laws: file not found: {path}") from None
    except OSError as e:
        raise ConfigError(f"{what}: cannot read it ({e.strerror})") from None
    except UnicodeDecodeError:
        raise ConfigError(f"{what}: not a text file, not a laws file") from None
    except RecursionError:
        raise ConfigError(f"{what}: nested too deeply, not a laws file") from None
    except json.JSONDecodeError as e:
        raise ConfigError(f"{what}: not valid JSON ({e})") from None
    except ValueError:  # Python refuses to convert integers of over 4300 digits
        raise ConfigError(f"{what}: holds an integer of thousands of digits, not a laws file") \
            from None
    if not isinstance(d, dict) or "format" not in d:
        raise ConfigError(f"{what}: not a tpjb laws file (no \"format\": \"{FORMAT}\")")
    if d["format"] != FORMAT:
        raise ConfigError(f"{what}: format {_short(d['format'])}, this toolkit reads {FORMAT} "
                          "(refit with tpjb laws fit)")
    return BearingLaws.from_dict(d, what)
