"""Nonlinear rotor-bearing transients: the FE rotor carrying full-model bearings.

State ``y = [q, q', P, P', S]``: the rotor's node coordinates and rates (``rotor.Rotor``),
per bearing its dynamic pad coordinates (tilt, and pitch with spherical pivots) and rates,
and the sump states of the bearings fed by a supply (``supply``, eq 3.76).
At each right-hand side every bearing's films are solved at the journal node's position and
velocity (x, y) with the squeeze terms, and their forces act on that node; the pads obey
their inertia (eq 3.77). Journal tilt is not passed to the films (the linear analyses use the
same 2 x 2 bearings). The spin speed may ramp (run-up); the unbalance force follows the
rotation angle. Integrated by scipy's Radau with the exact Jacobian (film tangents). SI units.
"""

from __future__ import annotations

import copy
import math
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.integrate import Radau

from tpjb.errors import ConfigError
from tpjb.fullmodel.film.bearing import Bearing
from tpjb.fullmodel.film.geometry import N_JOURNAL
from tpjb.fullmodel.film.motion import step_through
from tpjb.fullmodel.film.supply import SumpNetwork
from .fe_rotor import NODE_DOF, Rotor

RPM = 30 / math.pi  # rad/s to rpm


@dataclass
class BearingAtNode:
    node: int
    bearing: Bearing
    static_coords: np.ndarray  # bearing coordinates at the static equilibrium (journal, pads)
    network: SumpNetwork | None = None  # its sumps, when fed by a supply
    sump_state: np.ndarray | None = None  # at the static equilibrium


@dataclass
class RotorTransient:
    t_s: np.ndarray
    speed_rad_s: np.ndarray
    q: np.ndarray  # (N, n_dof) node coordinates
    bearing_force_N: np.ndarray  # (N, n_bearings, 2)
    status: str
    n_rhs: int
    n_jac: int
    wall_s: float


class _System:
    def __init__(self, rotor: Rotor, bearings: list[BearingAtNode], speed: Callable[[float], float],
                 angle: Callable[[float], float], applied: np.ndarray, unbalance_ramp_s: float):
        self.rotor, self.bearings, self.speed, self.angle = rotor, bearings, speed, angle
        self.ramp = unbalance_ramp_s
        self.applied = applied
        self.n = rotor.n_dof
        self.Minv = np.linalg.inv(rotor.M)
        self.pads = []  # per bearing: dynamic pad coordinate indices and their inertia
        for b in bearings:
            g = b.bearing.geometry
            idx, inertia = [], []
            for i, p in enumerate(g.pads):
                for k, active in enumerate((p.tilting, p.tilting and g.pitching)):
                    if active:
                        if b.bearing.pad_inertia[k] <= 0:
                            raise ValueError("rotor transient: pad inertia must be > 0")
                        idx.append(N_JOURNAL + 2 * i + k)
                        inertia.append(b.bearing.pad_inertia[k])
            self.pads.append((np.array(idx, int), np.array(inertia)))
        self.offsets = np.cumsum([0] + [len(ix) for ix, _ in self.pads])
        self.n_p = int(self.offsets[-1])
        self.s_off = np.cumsum([0] + [0 if b.network is None else b.network.n for b in bearings])
        self.n_s = int(self.s_off[-1])
        self.size = 2 * self.n + 2 * self.n_p + self.n_s
        self.warm = [None] * len(bearings)
        self._bearing_at = {}
        self.n_rhs = self.n_jac = 0

    def _bearing(self, k, omega):
        key = (k, round(omega, 6))
        if key not in self._bearing_at:
            if len(self._bearing_at) > 64:
                self._bearing_at.clear()
            self._bearing_at[key] = self.bearings[k].bearing.at_speed(omega)
        return self._bearing_at[key]

    def unpack(self, y):
        n, m = self.n, self.n_p
        return y[:n], y[n:2 * n], y[2 * n:2 * n + m], y[2 * n + m:2 * n + 2 * m], y[2 * n + 2 * m:]

    def sumps(self, y, k):
        return self.unpack(y)[4][self.s_off[k]:self.s_off[k + 1]]

    def films(self, t, y):
        q, v, P, Pv, _ = self.unpack(y)
        omega = self.speed(t)
        out = []
        for k, (b, (idx, _)) in enumerate(zip(self.bearings, self.pads)):
            j = NODE_DOF * b.node
            x = b.static_coords.copy()
            x[:N_JOURNAL] = 0.0
            x[:2] = q[j:j + 2]
            r = np.zeros_like(x)
            r[:2] = v[j:j + 2]
            x[idx] = P[self.offsets[k]:self.offsets[k + 1]]
            r[idx] = Pv[self.offsets[k]:self.offsets[k + 1]]
            bear = self._bearing(k, omega)
            edges = None if b.network is None else b.network.edges(self.sumps(y, k))[0]
            sols = bear.solve_films(x, self.warm[k], rates=r, edges=edges)
            self.warm[k] = [s.full for s in sols]
            out.append((bear, sols))
        return out

    def force(self, t):
        omega, phi = self.speed(t), self.angle(t)
        f = self.applied.copy()
        # a smooth onset keeps a sudden load from ringing the shaft's undamped high modes
        ramp = 1.0 if self.ramp <= 0 or t >= self.ramp else 0.5 - 0.5 * np.cos(np.pi * t / self.ramp)
        for u in self.rotor.unbalances:
            a = ramp * u.mass_eccentricity_kg_m * omega**2
            f[NODE_DOF * u.node] += a * np.cos(phi + u.phase_rad)
            f[NODE_DOF * u.node + 1] += a * np.sin(phi + u.phase_rad)
        return f

    def rhs(self, t, y):
        self.n_rhs += 1
        q, v, P, Pv, _ = self.unpack(y)
        omega = self.speed(t)
        f = self.force(t) - self.rotor.K @ q - (self.rotor.C + omega * self.rotor.G) @ v
        pad_acc, ds = np.zeros(self.n_p), np.zeros(self.n_s)
        for k, ((bear, sols), b, (idx, inertia)) in enumerate(zip(self.films(t, y), self.bearings,
                                                                   self.pads)):
            F = bear.forces(sols)
            j = NODE_DOF * b.node
            f[j:j + 2] += F[:2]
            pad_acc[self.offsets[k]:self.offsets[k + 1]] = F[idx] / inertia
            if b.network is not None:
                net = b.network
                ds[self.s_off[k]:self.s_off[k + 1]] = (
                    net.flows(sols, self.sumps(y, k), net.supply.supply_pressure_Pa).net
                    / net.supply.capacitance_m3_Pa)
        return np.concatenate([v, self.Minv @ f, Pv, pad_acc, ds])

    def jac(self, t, y):
        self.n_jac += 1
        n, m = self.n, self.n_p
        omega = self.speed(t)
        J = np.zeros((self.size, self.size))
        J[:n, n:2 * n] = np.eye(n)
        J[2 * n:2 * n + m, 2 * n + m:2 * n + 2 * m] = np.eye(m)
        dfq = -self.rotor.K.copy()
        dfv = -(self.rotor.C + omega * self.rotor.G)
        for k, ((bear, sols), b, (idx, inertia)) in enumerate(zip(self.films(t, y), self.bearings,
                                                                   self.pads)):
            T = bear.tangent(sols)
            j = NODE_DOF * b.node
            jj = slice(j, j + 2)
            pp = slice(2 * n + self.offsets[k], 2 * n + self.offsets[k + 1])
            pv = slice(2 * n + m + self.offsets[k], 2 * n + m + self.offsets[k + 1])
            dfq[jj, jj] += T.F_q[:2, :2]
            dfv[jj, jj] += T.F_v[:2, :2]
            # journal forces vs pad coordinates go through M^-1 below; pad rows are direct
            J[n:2 * n, pp] += self.Minv[:, jj] @ T.F_q[:2][:, idx]
            J[n:2 * n, pv] += self.Minv[:, jj] @ T.F_v[:2][:, idx]
            J[pv, j:j + 2] = T.F_q[idx][:, :2] / inertia[:, None]
            J[pv, n + j:n + j + 2] = T.F_v[idx][:, :2] / inertia[:, None]
            J[pv, pp] = T.F_q[np.ix_(idx, idx)] / inertia[:, None]
            J[pv, pv] = T.F_v[np.ix_(idx, idx)] / inertia[:, None]
            if b.network is not None:
                net, sk = b.network, self.sumps(y, k)
                ss = slice(2 * n + 2 * m + self.s_off[k], 2 * n + 2 * m + self.s_off[k + 1])
                _, D = net.edges(sk)
                FeD = T.F_e @ D
                d_q, d_v, d_s, _ = net.net_derivatives(T, sk, net.supply.supply_pressure_Pa)
                cap = net.supply.capacitance_m3_Pa
                J[n:2 * n, ss] += self.Minv[:, jj] @ FeD[:2]
                J[pv, ss] = FeD[idx] / inertia[:, None]
                J[ss, j:j + 2] = d_q[:, :2] / cap
                J[ss, n + j:n + j + 2] = d_v[:, :2] / cap
                J[ss, pp] = d_q[:, idx] / cap
                J[ss, pv] = d_v[:, idx] / cap
                J[ss, ss] = d_s / cap
        J[n:2 * n, :n] = self.Minv @ dfq
        J[n:2 * n, n:2 * n] = self.Minv @ dfv
        return J


def static_state(rotor: Rotor, bearings: list[BearingAtNode], applied: np.ndarray) -> np.ndarray:
    """Rotor node coordinates at rest under ``applied``: the shaft's deflection on rigid
    supports at the bearing nodes plus the rigid-body line through the journals' static
    positions (exact for two bearings, whose loads the statics fix)."""
    if len(bearings) != 2:
        raise ValueError("static_state: two bearings (statically determinate) are supported")
    kref = 1e6 * np.abs(np.diag(rotor.K)).max()
    K = rotor.K.copy()
    for b in bearings:
        j = NODE_DOF * b.node
        K[j, j] += kref
        K[j + 1, j + 1] += kref
    q = np.linalg.solve(K, applied)
    z = rotor.node_z
    (a, pa), (b, pb) = [(bb.node, bb.static_coords[:2]) for bb in bearings]
    slope = (pb - pa) / (z[b] - z[a])
    q[0::NODE_DOF] += pa[0] + slope[0] * (z - z[a])
    q[1::NODE_DOF] += pa[1] + slope[1] * (z - z[a])
    q[3::NODE_DOF] += slope[0]  # theta_y = dx/dz
    q[2::NODE_DOF] -= slope[1]  # theta_x = -dy/dz
    return q


def simulate_rotor(rotor: Rotor, bearings: list[BearingAtNode], t_end: float, *,
                   speed: Callable[[float], float], angle: Callable[[float], float],
                   gravity: bool = True, rtol: float = 1e-5, max_step: float = np.inf,
                   unbalance_ramp_s: float = 0.0, q0: np.ndarray | None = None,
                   progress=None, max_time_s: float = np.inf,
                   max_steps: int | None = None) -> RotorTransient:
    """Integrate from the static state (or ``q0``) at rest over [0, t_end] s; the unbalance
    load is faded in over ``unbalance_ramp_s``. A spent budget (``max_time_s`` [s] of wall
    time, ``max_steps`` steps: ``[analysis] runup_max_time_s``, ``runup_max_steps``) ends the
    run early with the steps so far and a status saying so. Radau (A-stable at every order) because
    the shaft's high bending modes are barely damped."""
    applied = rotor.gravity() if gravity else np.zeros(rotor.n_dof)
    sysm = _System(rotor, bearings, speed, angle, applied, unbalance_ramp_s)
    q = static_state(rotor, bearings, applied) if q0 is None else np.asarray(q0, float)
    P0 = np.concatenate([b.static_coords[idx] for b, (idx, _) in zip(bearings, sysm.pads)])
    S0 = np.concatenate([np.zeros(0) if b.network is None else b.sump_state for b in bearings])
    y0 = np.concatenate([q, np.zeros(rotor.n_dof), P0, np.zeros(sysm.n_p), S0])
    c = min(b.bearing.geometry.clearance_m for b in bearings)
    atol = np.concatenate([np.full(rotor.n_dof, 1e-6 * c), np.full(rotor.n_dof, 1e-3 * c),
                           np.full(sysm.n_p, 1e-8), np.full(sysm.n_p, 1e-5),
                           np.ones(sysm.n_s)])
    t0 = time.perf_counter()
    solver = Radau(sysm.rhs, 0.0, y0, t_end, jac=sysm.jac, rtol=rtol, atol=atol, max_step=max_step)
    ts, ys, status = step_through(solver, progress, max_time_s, max_steps,
                                  ("[analysis] runup_max_time_s", "[analysis] runup_max_steps"),
                                  since=t0)
    wall = time.perf_counter() - t0
    forces = np.zeros((ts.size, len(bearings), 2))
    for k, (t, y) in enumerate(zip(ts, ys)):
        for i, (bear, sols) in enumerate(sysm.films(t, y)):
            forces[k, i] = bear.forces(sols)[:2]
    return RotorTransient(ts, np.array([speed(t) for t in ts]), ys[:, :rotor.n_dof], forces,
                          status, sysm.n_rhs, sysm.n_jac, wall)


def full_model_bearings(s, rpm):
    """The full-model bearings of the rotor system ``s`` (``rotor.config.RotorSystem``), each
    solved statically at ``rpm`` under its share of the rotor's weight."""
    from tpjb.fullmodel.config import make_case
    from tpjb.fullmodel.static import solve_static

    if any(c is None for c in s.bearing_cases):
        raise ConfigError("every [[bearing]] needs a case (constant k, c bearings are linear)")
    out = []
    for b, bc in zip(s.bearings, s.bearing_cases):
        d = copy.deepcopy(bc)
        d["operating"]["speed_rpm"] = rpm
        case = make_case(d)
        st = solve_static(case)
        net = None if case.supply is None else SumpNetwork(st.bearing, case.supply)
        out.append(BearingAtNode(b.node, st.bearing, st.equilibrium.coords.copy(), net,
                                 st.equilibrium.sump_state))
    return out


def static_deflection(s, rpm):
    """Node coordinates at rest on the full-model bearings at ``rpm``, and the bearings."""
    bearings = full_model_bearings(s, rpm)
    return static_state(s.rotor, bearings, s.rotor.gravity()), bearings


def runup(s, duration=None):
    """Nonlinear run-up at constant acceleration over ``analysis.runup_rpm``."""
    w0, w1 = (x / RPM for x in s.runup_rpm)
    T = duration or s.runup_time_s
    if T <= 0:
        raise ConfigError("--runup-time: must be > 0 s")
    acc = (w1 - w0) / T
    bearings = full_model_bearings(s, w0 * RPM)
    return simulate_rotor(s.rotor, bearings, T, speed=lambda t: w0 + acc * t,
                          angle=lambda t: w0 * t + 0.5 * acc * t * t, rtol=1e-3,
                          unbalance_ramp_s=min(0.1 * T, 20 * 2 * np.pi / w0),
                          max_time_s=s.runup_max_time_s, max_steps=s.runup_max_steps)
