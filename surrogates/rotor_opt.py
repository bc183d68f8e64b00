"""Rotor-bearing optimisation in CasADi: an FE rotor on surrogate bearings, differentiable
stability margin and unbalance response, IPOPT over the bearing geometry, and a check of the
optimum against the full bearing model.

The plant is ``M q'' + (C_r + Omega G) q' + K_r q = f`` (``fullmodel.rotor``: constant numpy
matrices, SI units, node coordinates x, y, theta_x, theta_y) with each bearing adding its
2 x 2 stiffness K [N/m] and damping C [N s/m] at its journal node (``dF = -K dq - C dq/dt``).
K and C come from a surrogate (``surrogates.protocol.Surrogate``: a ``BearingLaws`` or
``ReducedBearing``, through its ``to_casadi``) or a bare ``casadi.Function``, with one named scalar input per parameter in its unit
(``speed_rpm`` [rpm] plus the geometry: ``clearance_m`` [m], ``preload`` [-], ``L_over_D``
[-], ``pivot_offset`` [-], ...) and the named outputs ``Kxx_N_m`` ... ``Cyy_N_s_m``. The
design variables are some of those inputs, bounded by the surrogate's training box; the
speed is each analysis speed; every other input (a bearing's load) is held per bearing.

* **Stability margin.** The damped modes at each speed are the eigenvalues lambda of
  ``A = [[0, I], [-M^-1 K, -M^-1 C]]``, with log decrement
  ``delta = -2 pi Re(lambda) / Im(lambda)``. CasADi has no differentiable eigensolver, so
  ``EigenCallback`` solves with scipy and gives the exact derivative from the left and right
  eigenvectors, ``d lambda = y^H dA x / y^H x``. The margin is a Kreisselmeier-Steinhauser
  (KS) soft minimum of delta over the modes of interest (damped frequency up to
  ``max_frequency_rad_s``) and the speeds. Modes above that frequency
  enter with a penalty growing quadratically from zero, so the aggregate stays smooth when a
  mode crosses the limit. The KS value lies below the hard minimum by at most
  ``ln(number of terms) / sharpness``.
* **Unbalance response.** At each speed ``(K - w^2 M + i w C) q = f`` is written in CasADi as
  its real 2n system and solved with a sparse LU (differentiable). The response is the major
  semi-axis of the orbit [m] at the response nodes, and the peak is a KS soft maximum over
  speeds and nodes.
* **optimise** runs IPOPT (limited-memory Hessian) on the design scaled to the unit box. It
  either maximises the margin, or minimises the peak response with the margin held above a
  minimum log decrement. Failure raises ``ConvergenceError``.
* **verify** solves the full bearing model at the design (``full_model_bearing``,
  ``damped_modes``, ``unbalance_response``) and reports the surrogate's error in log decrement
  and response.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.linalg as sla

from tpjb.errors import ConfigError, ConvergenceError
from tpjb.fullmodel.config import make_case
from tpjb.fullmodel.rotor.fe_rotor import NODE_DOF, Rotor
from tpjb.fullmodel.rotor.rotordynamics import (
    damped_modes, full_model_bearing, major_semi_axis, unbalance_response,
)
from tpjb.surrogates.protocol import casadi_of
# the surrogate outputs each bearing passes to EigenCallback, in that order
from tpjb.training.runner import COEFFICIENTS

DESIGN = ("clearance_m", "preload", "L_over_D", "pivot_offset")
OSCILLATORY = 1e-7  # |Im| / |lambda| above which a root is a mode (as in damped_modes)


@dataclass(frozen=True)
class SurrogateBearing:
    """A bearing at rotor node ``node``; ``fixed`` holds the surrogate inputs that are neither
    the speed nor a design variable (e.g. ``load_N``, its static reaction)."""

    node: int
    fixed: dict


class _EigenSolve:
    """Modes of the rotor on bearings at one speed, as a function of the bearing coefficients
    ``p`` (8 per bearing, ``COEFFICIENTS`` order), from the first-order form
    ``A = [[0, I], [-M^-1 K, -M^-1 C]]`` (an ordinary eigenproblem: half the cost of the
    pencil). Keeps the last decomposition: CasADi asks for the value and the Jacobian at the
    same point."""

    def __init__(self, M, C0, K0, nodes, n_modes):
        n = M.shape[0]
        self.n, self.nodes, self.n_modes = n, list(nodes), n_modes
        self.Minv = np.linalg.inv(M)
        self.A0 = np.block([[np.zeros((n, n)), np.eye(n)], [-self.Minv @ K0, -self.Minv @ C0]])
        self._key, self._val = None, None

    def matrices(self, p):
        """A at the coefficients p: each bearing's dK, dC enter as -M^-1 dK, -M^-1 dC."""
        A = self.A0.copy()
        n = self.n
        for b, node in enumerate(self.nodes):
            i = NODE_DOF * node
            Kb = np.reshape(p[8 * b:8 * b + 4], (2, 2))
            Cb = np.reshape(p[8 * b + 4:8 * b + 8], (2, 2))
            A[n:, i:i + 2] -= self.Minv[:, i:i + 2] @ Kb  # dK lives in rows, columns i, i+1
            A[n:, n + i:n + i + 2] -= self.Minv[:, i:i + 2] @ Cb
        return A

    def solve(self, p):
        """(lambda, y, x): the ``n_modes`` oscillatory roots with the lowest damped frequency,
        sorted by it, and their left and right eigenvectors."""
        p = np.asarray(p, float).ravel()
        key = p.tobytes()
        if key != self._key:
            lam, yl, xr = sla.eig(self.matrices(p), left=True, right=True)
            if not np.all(np.isfinite(lam)):
                raise ConvergenceError("rotor_opt: the eigensolver returned non-finite roots")
            keep = np.flatnonzero(lam.imag > OSCILLATORY * np.abs(lam))
            if keep.size < self.n_modes:
                raise ConvergenceError(f"rotor_opt: only {keep.size} oscillatory modes, "
                                       f"{self.n_modes} asked for")
            keep = keep[np.argsort(lam.imag[keep])[:self.n_modes]]
            self._key, self._val = key, (lam[keep], yl[:, keep], xr[:, keep])
        return self._val

    def jacobian(self, p):
        """d[Re lambda; Im lambda] / dp (2 n_modes x 8 n_bearings), from
        ``d lambda = y^H dA x / (y^H x)``. dA is -M^-1 E in the lower block row, E the unit
        matrix of one coefficient, so ``y^H dA x = -(M^-1 y_low)^H_row x_col`` (M symmetric)."""
        lam, y, x = self.solve(p)
        n = self.n
        norm = np.einsum("ij,ij->j", y.conj(), x)
        w = self.Minv @ y[n:]  # M^-1 y of the lower block, M = M^T
        J = np.zeros((lam.size, 8 * len(self.nodes)), complex)
        for b, node in enumerate(self.nodes):
            i = NODE_DOF * node
            for r in range(2):
                for c in range(2):
                    wr = w[i + r].conj()
                    J[:, 8 * b + 2 * r + c] = -wr * x[i + c] / norm  # K_rc multiplies x
                    J[:, 8 * b + 4 + 2 * r + c] = -wr * x[n + i + c] / norm  # C_rc: velocity
        return np.vstack([J.real, J.imag])


class EigenCallback(ca.Callback):
    """``p -> [Re lambda; Im lambda]`` of the ``n_modes`` lowest-frequency damped modes of the
    rotor-bearing system at one speed (``p``: 8 coefficients per bearing, ``COEFFICIENTS``
    order, SI). Exact Jacobian from the eigenvectors (module docstring)."""

    def __init__(self, name, M, C0, K0, nodes, n_modes):
        ca.Callback.__init__(self)
        self.eig = _EigenSolve(M, C0, K0, nodes, n_modes)
        self.n_p, self.n_modes = 8 * len(nodes), n_modes
        self.construct(name, {})

    def get_n_in(self):
        return 1

    def get_n_out(self):
        return 1

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self.n_p, 1)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(2 * self.n_modes, 1)

    def eval(self, arg):
        lam = self.eig.solve(np.asarray(arg[0]))[0]
        return [np.r_[lam.real, lam.imag]]

    def has_jacobian(self):
        return True

    def get_jacobian(self, name, inames, onames, opts):
        # CasADi keeps no Python reference to the returned Function: hold it here
        self._jac = _EigenJacobian(name, self.eig, self.n_p, self.n_modes, opts)
        return self._jac


class _EigenJacobian(ca.Callback):
    """Jacobian of ``EigenCallback``: inputs (p, nominal output), output d out / d p."""

    def __init__(self, name, eig, n_p, n_modes, opts):
        ca.Callback.__init__(self)
        self.eig, self.n_p, self.n_modes = eig, n_p, n_modes
        self.construct(name, opts)

    def get_n_in(self):
        return 2

    def get_n_out(self):
        return 1

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self.n_p, 1) if i == 0 else ca.Sparsity(2 * self.n_modes, 1)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(2 * self.n_modes, self.n_p)

    def eval(self, arg):
        return [self.eig.jacobian(np.asarray(arg[0]))]


def _ks_min(v, sharpness):
    """Kreisselmeier-Steinhauser soft minimum of the entries of ``v`` (at most the minimum, by
    up to ln(len v) / sharpness). Shifted by the hard minimum for overflow safety; the shift
    cancels in the value and in the gradient."""
    m = ca.mmin(v)
    return m - ca.log(ca.sum1(ca.exp(-sharpness * (v - m)))) / sharpness


class RotorBearingModel:
    """A rotor on surrogate bearings, with the stability margin and unbalance response as
    CasADi expressions of the design variables (module docstring).

    Parameters
    ----------
    rotor : fullmodel.rotor.Rotor
    bearings : list of SurrogateBearing
    surrogate : casadi.Function with named inputs (``speed_rpm`` and every design variable
        among them) and the named outputs ``COEFFICIENTS``.
    box : dict name -> (low, high), the surrogate's validity box (``protocol.training_box``).
    speeds_rad_s : analysis speeds, inside the box's ``speed_rpm`` range.
    response_nodes : nodes whose unbalance response is reported.
    design : names of the design variables (surrogate inputs).
    max_frequency_rad_s : modes of interest have damped frequencies up to this (default twice
        the top speed).
    n_modes : modes passed out of the eigensolver per speed; by default every mode below
        three times ``max_frequency_rad_s`` on the box centre, plus two.
    sharpness : KS parameter of the margin [1 / log decrement] and of the peak response
        [1 / fraction of the reference amplitude].
    penalty : log decrement added to a mode at twice ``max_frequency_rad_s`` (quadratic in
        the excess frequency, zero up to the limit).

    Attributes
    ----------
    x : casadi.MX design vector (physical units, ``design`` order). These are MX of x:
    log_dec : (n_modes, n_speeds) log decrements, modes sorted by damped frequency.
    margin : the KS stability margin [-].
    q_re, q_im : (n_dof, n_speeds) unbalance response [m]; amplitude : (n_speeds, n_nodes).
    callbacks : the ``EigenCallback`` per speed (held here: CasADi does not own them).
    """

    def __init__(self, rotor: Rotor, bearings: list[SurrogateBearing], surrogate: ca.Function,
                 box: dict, speeds_rad_s, response_nodes, design=DESIGN,
                 max_frequency_rad_s: float | None = None, n_modes: int | None = None,
                 sharpness: float = 100.0, penalty: float = 10.0):
        self.rotor, self.bearings, self.surrogate = rotor, list(bearings), surrogate
        self.design = list(design)
        self.speeds_rad_s = np.asarray(speeds_rad_s, float)
        self.response_nodes = list(response_nodes)
        self.sharpness, self.penalty = float(sharpness), float(penalty)
        self._check(box)
        self.box = {k: tuple(map(float, v)) for k, v in box.items()}
        self.lower = np.array([self.box[k][0] for k in self.design])
        self.upper = np.array([self.box[k][1] for k in self.design])
        self.max_frequency_rad_s = float(max_frequency_rad_s or 2.0 * self.speeds_rad_s.max())

        self.x = ca.MX.sym("x", len(self.design))
        self._coef = [[self._coefficients(w, b) for b in self.bearings] for w in self.speeds_rad_s]
        self.n_modes = n_modes or self._count_modes()
        self.callbacks = [EigenCallback(f"eig_{k}", rotor.M, rotor.C + w * rotor.G, rotor.K,
                                        [b.node for b in self.bearings], self.n_modes)
                          for k, w in enumerate(self.speeds_rad_s)]
        eig = ca.horzcat(*[cb(ca.vertcat(*sum(c, []))) for cb, c in zip(self.callbacks, self._coef)])
        re, im = eig[:self.n_modes, :], eig[self.n_modes:, :]  # (n_modes, n_speeds)
        self.log_dec = -2 * math.pi * re / im
        over = ca.fmax(0.0, im / self.max_frequency_rad_s - 1.0)
        self.margin = _ks_min(ca.vec(self.log_dec + self.penalty * over**2), self.sharpness)
        self.q_re, self.q_im = self._response()
        self.amplitude = self._amplitude()  # (n_speeds, n_nodes) [m]
        self._eval = ca.Function("rotor_bearing", [self.x],
                                 [re, im, self.q_re, self.q_im, self.amplitude, self.margin])

    # -- construction ----------------------------------------------------------------
    def _check(self, box):
        names = self.surrogate.name_in()
        missing = [k for k in COEFFICIENTS if k not in self.surrogate.name_out()]
        if missing:
            raise ConfigError(f"rotor_opt.surrogate: missing output(s) {missing}")
        if "speed_rpm" not in names:
            raise ConfigError("rotor_opt.surrogate: needs a speed_rpm input")
        for b in self.bearings:
            given = set(self.design) | set(b.fixed) | {"speed_rpm"}
            lack = [k for k in names if k not in given]
            extra = [k for k in given if k not in names]
            if lack or extra:
                raise ConfigError(f"rotor_opt.bearing at node {b.node}: surrogate inputs "
                                  f"{lack} not set, {extra} not surrogate inputs "
                                  f"(inputs: {', '.join(names)})")
            for k, v in b.fixed.items():
                if k in box and not box[k][0] <= v <= box[k][1]:
                    raise ConfigError(f"rotor_opt.bearing at node {b.node}: {k} = {v:g} outside "
                                      f"the surrogate's box [{box[k][0]:g}, {box[k][1]:g}]")
        for k in self.design + ["speed_rpm"]:
            if k not in box:
                raise ConfigError(f"rotor_opt.box: no bounds for {k}")
        rpm = self.speeds_rad_s * 30 / math.pi
        lo, hi = box["speed_rpm"]
        if rpm.min() < lo * (1 - 1e-9) or rpm.max() > hi * (1 + 1e-9):
            raise ConfigError(f"rotor_opt.speeds: {rpm.min():g}-{rpm.max():g} rpm outside the "
                              f"surrogate's speed range [{lo:g}, {hi:g}] rpm")

    def _coefficients(self, omega, bearing):
        """The 8 coefficients (MX of x) of one bearing at one speed."""
        args = {**{k: float(v) for k, v in bearing.fixed.items()},
                **{k: self.x[j] for j, k in enumerate(self.design)},
                "speed_rpm": float(omega) * 30 / math.pi}
        out = self.surrogate.call(args)
        return [out[k] for k in COEFFICIENTS]

    def _count_modes(self):
        """Modes below 3 max_frequency_rad_s at the box centre (most at any speed), plus two
        spares: modes higher than that carry a penalty that removes them from the margin."""
        p = ca.Function("p", [self.x], [ca.horzcat(*[ca.vertcat(*sum(c, [])) for c in self._coef])])
        P = np.asarray(p(0.5 * (self.lower + self.upper)))
        count = 0
        for k, w in enumerate(self.speeds_rad_s):
            es = _EigenSolve(self.rotor.M, self.rotor.C + w * self.rotor.G, self.rotor.K,
                             [b.node for b in self.bearings], 1)
            lam = sla.eigvals(es.matrices(P[:, k]))
            osc = lam[lam.imag > OSCILLATORY * np.abs(lam)]
            count = max(count, int(np.sum(osc.imag < 3 * self.max_frequency_rad_s)))
        return count + 2

    def _response(self):
        """Real and imaginary parts (n_dof, n_speeds) of the synchronous unbalance response:
        ``[[D, -w C], [w C, D]] [q_re; q_im] = [f_re; f_im]``, D = K - w^2 M, per speed."""
        r, n = self.rotor, self.rotor.n_dof
        cols_re, cols_im = [], []
        for w, coef in zip(self.speeds_rad_s, self._coef):
            D, wC = r.K - w * w * r.M, w * (r.C + w * r.G)
            A = ca.MX(ca.sparsify(ca.DM(np.block([[D, -wC], [wC, D]]))))  # banded: keep sparse
            for b, c in zip(self.bearings, coef):
                i = NODE_DOF * b.node
                Kb = ca.reshape(ca.vertcat(*c[:4]), 2, 2).T  # rows (x, y) of K
                wCb = w * ca.reshape(ca.vertcat(*c[4:]), 2, 2).T
                block = ca.vertcat(ca.horzcat(Kb, -wCb), ca.horzcat(wCb, Kb))
                S = np.zeros((2 * n, 4))  # places the bearing's (x, y) in both halves
                S[[i, i + 1, n + i, n + i + 1], [0, 1, 2, 3]] = 1.0
                S = ca.sparsify(ca.DM(S))
                A = A + ca.mtimes([S, block, S.T])
            f = r.unbalance_force(w)
            q = ca.solve(A, ca.DM(np.r_[f.real, f.imag]), "csparse")
            cols_re.append(q[:n])
            cols_im.append(q[n:])
        return ca.horzcat(*cols_re), ca.horzcat(*cols_im)

    def _amplitude(self):
        """Major semi-axis of the orbit at each response node: (|x + i y| + |x - i y|) / 2
        with complex x, y (fullmodel.rotordynamics.major_semi_axis)."""
        rows = []
        tiny = 1e-30  # m^2: keeps sqrt differentiable for an exactly circular orbit
        for node in self.response_nodes:
            i = NODE_DOF * node
            xr, xi = self.q_re[i, :], self.q_im[i, :]
            yr, yi = self.q_re[i + 1, :], self.q_im[i + 1, :]
            fwd = ca.sqrt((xr - yi) ** 2 + (xi + yr) ** 2 + tiny)
            bwd = ca.sqrt((xr + yi) ** 2 + (xi - yr) ** 2 + tiny)
            rows.append((fwd + bwd) / 2)
        return ca.vertcat(*rows).T

    # -- expressions and numbers -----------------------------------------------------------
    def peak(self, scale_m: float):
        """KS soft maximum over speeds and response nodes of the amplitude / scale_m (MX of x)."""
        a = ca.vec(self.amplitude) / scale_m
        return -_ks_min(-a, self.sharpness)

    def vector(self, design: dict) -> np.ndarray:
        missing = [k for k in self.design if k not in design]
        if missing:
            raise ConfigError(f"rotor_opt: design misses {missing}")
        return np.array([float(design[k]) for k in self.design])

    def evaluate(self, design: dict) -> "Evaluation":
        """Modes and unbalance response on the surrogate bearings at ``design``."""
        re, im, qr, qi, amp, margin = self._eval(self.vector(design))
        re, im = np.asarray(re).T, np.asarray(im).T
        return Evaluation(dict(design), self.speeds_rad_s.copy(), re + 1j * im,
                          -2 * np.pi * re / im,
                          np.asarray(qr).T + 1j * np.asarray(qi).T, np.asarray(amp),
                          float(margin), self.max_frequency_rad_s)


@dataclass
class Evaluation:
    """Modes and response at one design, per analysis speed (surrogate or full model)."""

    design: dict
    speeds_rad_s: np.ndarray
    eigenvalues: np.ndarray  # (n_speeds, n_modes) [1/s], sorted by damped frequency
    log_decrement: np.ndarray  # (n_speeds, n_modes)
    response: np.ndarray  # (n_speeds, n_dof) complex [m]
    amplitude_m: np.ndarray  # (n_speeds, n_response_nodes): major semi-axis
    margin: float  # the KS soft minimum (nan for the full model, which has no such aggregate)
    max_frequency_rad_s: float

    @property
    def min_log_decrement_per_speed(self) -> np.ndarray:
        """Least log decrement of the modes of interest (frequency <= max_frequency_rad_s)."""
        d = np.where(self.eigenvalues.imag <= self.max_frequency_rad_s, self.log_decrement, np.inf)
        return d.min(axis=1)

    @property
    def min_log_decrement(self) -> float:
        return float(self.min_log_decrement_per_speed.min())

    @property
    def peak_response_m(self) -> float:
        return float(self.amplitude_m.max())


def system_model(system, surrogate, box: dict | None = None, design=DESIGN, speeds_rpm=None,
                 **options) -> RotorBearingModel:
    """The model of a ``fullmodel.rotor_config.RotorSystem``: its rotor, bearing nodes and
    response nodes; each bearing's ``load_N`` input (if the surrogate has one) at its static
    reaction; speeds ``speeds_rpm`` (default: the system's speeds inside the box).
    ``surrogate``: a ``Surrogate`` (its ``to_casadi`` of the ``COEFFICIENTS``; ``box``
    defaults to its training box) or a bare ``casadi.Function`` with ``box`` given."""
    surrogate, known = casadi_of(surrogate, list(COEFFICIENTS))
    box = known if box is None else box
    if box is None:
        raise ConfigError("rotor_opt.box: a bare casadi.Function knows no training box; give one")
    names = surrogate.name_in()
    bearings = [SurrogateBearing(b.node, {"load_N": float(w)} if "load_N" in names else {})
                for b, w in zip(system.bearings, system.reactions_N)]
    if speeds_rpm is None:
        lo, hi = box["speed_rpm"]
        rpm = system.speeds_rad_s * 30 / math.pi
        speeds_rpm = rpm[(rpm >= lo) & (rpm <= hi)]
    return RotorBearingModel(system.rotor, bearings, surrogate, box,
                             np.asarray(speeds_rpm, float) * math.pi / 30,
                             system.response_nodes, design, **options)


@dataclass
class OptimisationResult:
    """IPOPT's answer. Log decrements are the hard minimum over modes of interest and speeds
    on the surrogate bearings; responses the peak major semi-axis [m]."""

    objective: str  # "stability" (maximise the margin) or "response" (minimise the peak)
    design_names: list
    start: dict
    optimum: dict
    start_objective: float  # the KS margin [-], or the KS peak over the start's peak [-]
    optimum_objective: float
    start_min_log_decrement: float
    optimum_min_log_decrement: float
    start_peak_response_m: float
    optimum_peak_response_m: float
    active_bounds: list  # e.g. "clearance_m at upper bound"
    active_constraints: list
    status: str  # IPOPT return status
    iterations: int


def optimise(model: RotorBearingModel, start: dict | None = None, objective: str = "stability",
             min_log_decrement: float = 0.1, ipopt_options: dict | None = None,
             active_tol: float = 1e-6, max_time_s: float = 120.0) -> OptimisationResult:
    """Maximise the stability margin (``objective="stability"``), or minimise the peak unbalance
    response subject to margin >= ``min_log_decrement`` (``"response"``), over the design box.
    ``start`` defaults to the box centre. IPOPT not converging, or running past ``max_time_s``
    of wall time, raises ``ConvergenceError`` with the last primal / dual infeasibility."""
    if objective not in ("stability", "response"):
        raise ConfigError(f"rotor_opt.objective: must be stability or response, got {objective!r}")
    lo, hi = model.lower, model.upper
    x0 = 0.5 * (lo + hi) if start is None else model.vector(start)
    if np.any(x0 < lo) or np.any(x0 > hi):
        raise ConfigError(f"rotor_opt.start: outside the box {dict(zip(model.design, zip(lo, hi)))}")
    ev0 = model.evaluate(dict(zip(model.design, x0)))
    scale = ev0.peak_response_m  # the peak objective is relative to the start's
    u = ca.MX.sym("u", len(lo))  # the design scaled to the unit box: IPOPT sees O(1) steps
    x_of_u = lo + (hi - lo) * u
    margin = ca.substitute(model.margin, model.x, x_of_u)
    g, lbg = [], []
    if objective == "stability":
        f = -margin
    else:
        f = ca.substitute(model.peak(scale), model.x, x_of_u)
        g, lbg = [margin], [min_log_decrement]
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
            "ipopt.hessian_approximation": "limited-memory", "ipopt.tol": 1e-6,
            "ipopt.max_iter": 200, "ipopt.max_wall_time": float(max_time_s)}
    opts.update({f"ipopt.{k}": v for k, v in (ipopt_options or {}).items()})
    nlp = {"x": u, "f": f}
    if g:
        nlp["g"] = ca.vertcat(*g)
    solver = ca.nlpsol("rotor_opt", "ipopt", nlp, opts)
    u0 = (x0 - lo) / (hi - lo)
    sol = solver(x0=u0, lbx=0.0, ubx=1.0, **({"lbg": lbg, "ubg": math.inf} if g else {}))
    stats = solver.stats()
    if not stats["success"]:
        it = stats.get("iterations", {})
        res = max(it["inf_pr"][-1], it["inf_du"][-1]) if it.get("inf_pr") else float("nan")
        raise ConvergenceError(f"rotor_opt: IPOPT did not converge ({stats['return_status']}, "
                               f"last residual {res:.3g})", res)
    u_opt = np.clip(np.asarray(sol["x"]).ravel(), 0.0, 1.0)
    x_opt = lo + (hi - lo) * u_opt
    ev1 = model.evaluate(dict(zip(model.design, x_opt)))
    active = [f"{k} at {'lower' if v < 0.5 else 'upper'} bound"
              for k, v in zip(model.design, u_opt) if min(v, 1.0 - v) < active_tol]
    cons = []
    if g and ev1.margin - min_log_decrement < active_tol * max(1.0, min_log_decrement):
        cons.append(f"stability margin >= {min_log_decrement:g}")
    sign = -1.0 if objective == "stability" else 1.0  # report the margin itself, not -margin
    f0 = float(ca.Function("f", [u], [f])(u0))
    return OptimisationResult(objective, list(model.design), dict(zip(model.design, x0.tolist())),
                              dict(zip(model.design, x_opt.tolist())), sign * f0,
                              sign * float(sol["f"]), ev0.min_log_decrement, ev1.min_log_decrement,
                              ev0.peak_response_m, ev1.peak_response_m, active, cons,
                              stats["return_status"], int(stats["iter_count"]))


@dataclass
class Verification:
    """The surrogate's answer at a design against the full bearing model's."""

    design: dict
    surrogate: Evaluation
    full: Evaluation

    @property
    def log_decrement_error(self) -> float:
        """Surrogate minus full model, least log decrement over modes of interest and speeds."""
        return self.surrogate.min_log_decrement - self.full.min_log_decrement

    @property
    def peak_response_error(self) -> float:
        """(surrogate - full) / full of the peak response."""
        return self.surrogate.peak_response_m / self.full.peak_response_m - 1.0


def verify(model: RotorBearingModel, design: dict, bearing_cases: list[dict]) -> Verification:
    """Re-solve ``design`` with the full bearing model. ``bearing_cases`` are the bearings'
    case mappings (``RotorSystem.bearing_cases``, loads at the static reactions); the design
    and each bearing's fixed inputs are applied with the training vocabulary
    (``training.space.apply_parameter``), so the full model sees what the surrogate learned."""
    from tpjb.training.space import apply_parameter

    if len(bearing_cases) != len(model.bearings) or any(c is None for c in bearing_cases):
        raise ConfigError("rotor_opt.verify: needs one full-model case per bearing")
    linear = []
    for b, case in zip(model.bearings, bearing_cases):
        d = copy.deepcopy(case)
        for k, v in {**b.fixed, **{k: design[k] for k in model.design}}.items():
            apply_parameter(d, k, float(v))
        make_case(d)  # bad input fails here, not inside the sweep

        def at_speed(omega, d=d):
            dd = copy.deepcopy(d)
            dd["operating"]["speed_rpm"] = omega * 30 / math.pi
            return make_case(dd)

        linear.append(full_model_bearing(b.node, at_speed))
    n, speeds = model.n_modes, model.speeds_rad_s
    lam = np.full((speeds.size, n), np.nan, complex)
    for k, w in enumerate(speeds):
        m = damped_modes(model.rotor, linear, w, n_modes=n)
        lam[k, :m.eigenvalues.size] = m.eigenvalues
    q = unbalance_response(model.rotor, linear, speeds)
    amp = np.column_stack([major_semi_axis(q[:, NODE_DOF * i], q[:, NODE_DOF * i + 1])
                           for i in model.response_nodes])
    full = Evaluation(dict(design), speeds.copy(), lam, -2 * np.pi * lam.real / lam.imag, q, amp,
                      float("nan"), model.max_frequency_rad_s)
    return Verification(dict(design), model.evaluate(design), full)
