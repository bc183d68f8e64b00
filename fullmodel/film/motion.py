"""Transient bearing: pad and rotor-fraction inertia, squeeze films and sump capacitance.

One state vector, integrated by scipy's BDF (stiff: film stiffness on small pad inertias
next to sump time constants of seconds) with the exact Jacobian of the quasi-static films::

    y = [q_d, v_d, s]     q_d dynamic coordinates [m, rad], v_d their rates, s sump states

* pads (eq 3.77): ``J_tilt tilt'' = M_tilt``, ``J_pitch pitch'' = M_pitch`` (spherical pivot);
* rotor fraction (eq 3.84), rigid, with weight in ``load_N`` and gyroscopic coupling::

      m x'' = F_x + W_x            J_t phi_x'' + J_p Omega phi_y' = M_x
      m y'' = F_y + W_y            J_t phi_y'' - J_p Omega phi_x' = M_y

  (the tilts only when ``transverse_inertia_kg_m2`` > 0);
* sumps (eq 3.76): ``V / beta ds/dt = net inflow`` (``supply``).

The films are solved at every right-hand side with the coordinate rates (squeeze), warm-started
from the previous cavitation sets. The journal may instead follow an imposed motion (orbit,
step); the supply pressure may follow a schedule. SI units, gauge pressures.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable

import numpy as np

from tpjb.errors import ConvergenceError
from .bearing import Bearing
from .equilibrium import initial_tilts
from .geometry import N_JOURNAL
from .supply import SumpNetwork

Motion = Callable[[float], tuple[np.ndarray, np.ndarray]]  # t -> (coords[:4], rates[:4])


@dataclass(frozen=True)
class RotorFraction:
    """The journal's share of the rotor: mass [kg], polar and transverse inertia [kg m2]."""

    mass_kg: float
    polar_inertia_kg_m2: float = 0.0
    transverse_inertia_kg_m2: float = 0.0


@dataclass
class Transient:
    """Time series at the integrator's steps (arrays over time first). ``status`` is "ok",
    or says why the integration stopped early (the series then end where it stopped)."""

    t_s: np.ndarray
    coords: np.ndarray  # (N, n_coords): x, y, phi_x, phi_y, tilt_i, pitch_i
    rates: np.ndarray
    sump_pressure_Pa: np.ndarray
    sump_oil_fraction: np.ndarray
    supply_pressure_Pa: np.ndarray
    supply_flow_m3_s: np.ndarray
    leakage_flow_m3_s: np.ndarray
    side_flow_m3_s: np.ndarray
    film_force_N: np.ndarray  # (N, 2) on the journal
    min_film_m: np.ndarray
    power_loss_W: np.ndarray
    status: str
    n_rhs: int
    n_jac: int
    wall_s: float
    n_states: int

    def table(self) -> dict[str, np.ndarray]:
        """Flat columns (SI) for CSV / JSON export."""
        cols = {"t_s": self.t_s, "x_m": self.coords[:, 0], "y_m": self.coords[:, 1],
                "phi_x_rad": self.coords[:, 2], "phi_y_rad": self.coords[:, 3]}
        n_pads = (self.coords.shape[1] - N_JOURNAL) // 2
        for i in range(n_pads):
            cols[f"tilt{i + 1}_rad"] = self.coords[:, N_JOURNAL + 2 * i]
            cols[f"pitch{i + 1}_rad"] = self.coords[:, N_JOURNAL + 2 * i + 1]
        for j in range(self.sump_pressure_Pa.shape[1]):
            cols[f"sump{j + 1}_Pa"] = self.sump_pressure_Pa[:, j]
            cols[f"sump{j + 1}_oil_fraction"] = self.sump_oil_fraction[:, j]
        cols.update(supply_pressure_Pa=self.supply_pressure_Pa, supply_flow_m3_s=self.supply_flow_m3_s,
                    leakage_flow_m3_s=self.leakage_flow_m3_s, side_flow_m3_s=self.side_flow_m3_s,
                    Fx_N=self.film_force_N[:, 0], Fy_N=self.film_force_N[:, 1],
                    min_film_m=self.min_film_m, power_loss_W=self.power_loss_W)
        return cols


def constant(value: float) -> Callable[[float], float]:
    return lambda t: value


def schedule(points) -> Callable[[float], float]:
    """Piecewise-linear function of time through ``[[t, value], ...]`` (held at the ends)."""
    pts = np.asarray(points, float)
    if pts.ndim != 2 or pts.shape[1] != 2 or np.any(np.diff(pts[:, 0]) <= 0):
        raise ValueError("schedule: must be [[t, value], ...] with increasing t")
    return lambda t: float(np.interp(t, pts[:, 0], pts[:, 1]))


def orbit(center_m, amplitude_m, frequency_Hz: float) -> Motion:
    """Elliptic journal orbit x = cx + ax cos(w t), y = cy + ay sin(w t) (counter-clockwise)."""
    c, a = np.asarray(center_m, float), np.asarray(amplitude_m, float)
    w = 2 * math.pi * frequency_Hz

    def motion(t):
        pos = np.r_[c + a * np.array([math.cos(w * t), math.sin(w * t)]), 0.0, 0.0]
        vel = np.r_[a * w * np.array([-math.sin(w * t), math.cos(w * t)]), 0.0, 0.0]
        return pos, vel
    return motion


def step(from_m, to_m, time_s: float, ramp_s: float) -> Motion:
    """Journal moved from one position to another by a cosine ramp of ``ramp_s`` at ``time_s``."""
    p0, p1 = np.asarray(from_m, float), np.asarray(to_m, float)

    def motion(t):
        u = min(max((t - time_s) / ramp_s, 0.0), 1.0)
        blend, rate = 0.5 - 0.5 * math.cos(math.pi * u), 0.0
        if 0.0 < u < 1.0:
            rate = 0.5 * math.pi * math.sin(math.pi * u) / ramp_s
        return np.r_[p0 + (p1 - p0) * blend, 0.0, 0.0], np.r_[(p1 - p0) * rate, 0.0, 0.0]
    return motion


class _Model:
    """Right-hand side and Jacobian of the state equations."""

    def __init__(self, bearing, network, rotor, applied, supply_pressure, journal_motion):
        self.bearing, self.net, self.applied = bearing, network, applied
        self.p_supply, self.motion = supply_pressure, journal_motion
        g = bearing.geometry
        dyn, mass = [], []
        if journal_motion is None:
            dyn += [0, 1]
            mass += [rotor.mass_kg] * 2
            if rotor.transverse_inertia_kg_m2 > 0:
                dyn += [2, 3]
                mass += [rotor.transverse_inertia_kg_m2] * 2
        for i, p in enumerate(g.pads):
            for k, active in enumerate((p.tilting, p.tilting and g.pitching)):
                if active:
                    if bearing.pad_inertia[k] <= 0:
                        raise ValueError("dynamics: pad inertia must be > 0 (give "
                                         "bearing.pad_thickness_m or bearing.pad_inertia_kg_m2)")
                    dyn.append(N_JOURNAL + 2 * i + k)
                    mass.append(bearing.pad_inertia[k])
        self.dyn, self.mass = np.array(dyn, int), np.array(mass)
        self.n_d, self.n_s = len(dyn), 0 if network is None else network.n
        self.Jp_omega = rotor.polar_inertia_kg_m2 * bearing.omega
        self.gyro = self._gyro_matrix()
        self.coords0 = np.zeros(bearing.n_coords)
        self.warm = None
        self.n_rhs = self.n_jac = 0
        self.cap = 1.0 if network is None else network.supply.capacitance_m3_Pa

    def _gyro_matrix(self):
        """Gyroscopic generalised force -G v on the dynamic journal tilts."""
        G = np.zeros((self.n_d, self.n_d))
        idx = {c: k for k, c in enumerate(self.dyn)}
        if 2 in idx:
            G[idx[2], idx[3]] = self.Jp_omega
            G[idx[3], idx[2]] = -self.Jp_omega
        return G

    def unpack(self, t, y):
        x, v = self.coords0.copy(), np.zeros(self.bearing.n_coords)
        if self.motion is not None:
            x[:N_JOURNAL], v[:N_JOURNAL] = self.motion(t)
        x[self.dyn] = y[:self.n_d]
        v[self.dyn] = y[self.n_d:2 * self.n_d]
        return x, v, y[2 * self.n_d:]

    def films(self, t, y):
        x, v, s = self.unpack(t, y)
        edges = None if self.n_s == 0 else self.net.edges(s)[0]
        sols = self.bearing.solve_films(x, self.warm, rates=v, edges=edges)
        self.warm = [q.full for q in sols]
        return sols, s

    def rhs(self, t, y):
        self.n_rhs += 1
        sols, s = self.films(t, y)
        F = self.bearing.forces(sols) + self.applied
        v = y[self.n_d:2 * self.n_d]
        acc = (F[self.dyn] - self.gyro @ v) / self.mass
        ds = [] if not self.n_s else self.net.flows(sols, s, self.p_supply(t)).net / self.cap
        return np.concatenate([v, acc, ds])

    def jac(self, t, y):
        self.n_jac += 1
        sols, s = self.films(t, y)
        T = self.bearing.tangent(sols)
        d, nd, ns = self.dyn, self.n_d, self.n_s
        J = np.zeros((2 * nd + ns, 2 * nd + ns))
        J[:nd, nd:2 * nd] = np.eye(nd)
        J[nd:2 * nd, :nd] = T.F_q[np.ix_(d, d)] / self.mass[:, None]
        J[nd:2 * nd, nd:2 * nd] = (T.F_v[np.ix_(d, d)] - self.gyro) / self.mass[:, None]
        if ns:
            _, D = self.net.edges(s)
            d_q, d_v, d_s, _ = self.net.net_derivatives(T, s, self.p_supply(t))
            J[nd:2 * nd, 2 * nd:] = (T.F_e @ D)[d] / self.mass[:, None]
            J[2 * nd:, :nd] = d_q[:, d] / self.cap
            J[2 * nd:, nd:2 * nd] = d_v[:, d] / self.cap
            J[2 * nd:, 2 * nd:] = d_s / self.cap
        return J


def cold_start(bearing: Bearing, journal_motion: Motion | None = None) -> np.ndarray:
    """Coordinates of a cold start: journal centred (or at its imposed position), pads on a
    converging wedge; with sumps at environment pressure and everything at rest."""
    x = np.zeros(bearing.n_coords)
    if journal_motion is not None:
        x[:N_JOURNAL] = journal_motion(0.0)[0]
    return initial_tilts(bearing, x)


def simulate(bearing: Bearing, rotor: RotorFraction, applied: np.ndarray, t_end: float, *,
             network: SumpNetwork | None = None, supply_pressure=None,
             journal_motion: Motion | None = None, coords0: np.ndarray | None = None,
             sump0: np.ndarray | None = None, rtol: float = 1e-4, max_step: float = np.inf,
             progress: Callable[[float], None] | None = None, max_time_s: float = math.inf,
             max_steps: int | None = None) -> Transient:
    """Integrate from ``coords0`` (default: cold start) at rest, sump states ``sump0``
    (default: environment) over [0, t_end] s. ``supply_pressure``: t -> gauge Pa (default:
    the supply's constant value). A numerical failure or a spent budget (``max_time_s`` [s]
    of wall time, ``max_steps`` integrator steps) ends the run early: the series up to there
    are returned with ``status`` saying why (nothing computed is lost)."""
    if t_end <= 0:
        raise ValueError("t_end must be > 0 s")
    if network is not None and supply_pressure is None:
        supply_pressure = constant(network.supply.supply_pressure_Pa)
    model = _Model(bearing, network, rotor, applied, supply_pressure, journal_motion)
    x0 = cold_start(bearing, journal_motion) if coords0 is None else np.asarray(coords0, float)
    model.coords0 = x0.copy()
    s0 = np.zeros(model.n_s) if sump0 is None else np.asarray(sump0, float)
    y0 = np.concatenate([x0[model.dyn], np.zeros(model.n_d), s0])
    # absolute tolerances: 1e-6 of a clearance on positions, of clearance/s on rates, 1 Pa
    c = bearing.geometry.clearance_m
    scale = np.array([c if k < 2 else c / bearing.geometry.length_m for k in model.dyn])
    atol = np.concatenate([1e-6 * scale, 1e-6 * scale * bearing.omega, np.ones(model.n_s)])
    t0 = time.perf_counter()
    from scipy.integrate import BDF  # here: a static solve never loads scipy.integrate

    solver = BDF(model.rhs, 0.0, y0, t_end, jac=model.jac, rtol=rtol, atol=atol, max_step=max_step)
    ts, ys, status = step_through(solver, progress, max_time_s, max_steps, since=t0)
    wall = time.perf_counter() - t0
    return _series(model, ts, ys, status, wall)


def step_through(solver, progress=None, max_time_s: float = math.inf,
                 max_steps: int | None = None,
                 keys=("[transient] max_time_s", "[transient] max_steps"),
                 since: float | None = None):
    """Run a scipy ODE solver object to its end, keeping every step. A film failure, a
    step-size collapse or a spent budget (``max_time_s`` of wall time, ``max_steps`` steps,
    set by the config ``keys`` named in the status) ends the run early: the steps so far are
    returned with a status saying why (nothing integrated is lost).

    The wall-time budget covers the caller's post-processing too, one film solve per kept
    step (the forces and flows of the series): the run stops once the time spent, the next
    step (costed as the last one) and those solves, each costed at the mean time per
    evaluation so far (right-hand sides and Jacobians), would pass it. ``since``: the ``time.perf_counter()`` the budget counts from
    (default: now), the solver's construction included (its first Jacobian)."""
    ts, ys, status = [solver.t], [solver.y.copy()], "ok"
    start = time.perf_counter() if since is None else since
    deadline = start + max_time_s
    last = 0.0  # wall time of the last step [s]
    while solver.status == "running":
        before = time.perf_counter()
        try:
            solver.step()
        except (ConvergenceError, ValueError) as e:
            status = f"film solve failed after t = {ts[-1]:.6g} s: {e}"
            break
        if solver.status == "failed":
            status = f"integrator failed after t = {ts[-1]:.6g} s (step size too small)"
            break
        ts.append(solver.t)
        ys.append(solver.y.copy())
        if progress is not None:
            progress(solver.t)
        if solver.status != "running":
            break
        now = time.perf_counter()
        last = now - before
        per_eval = (now - start) / max(1, solver.nfev + getattr(solver, "njev", 0))
        if now + last + len(ts) * per_eval > deadline:
            status = (f"stopped at the wall-time budget of {max_time_s:g} s ({keys[0]}) "
                      f"at t = {solver.t:.6g} s of {solver.t_bound:g} s")
            break
        if max_steps is not None and len(ts) > max_steps:
            status = (f"stopped at the step budget of {max_steps} steps ({keys[1]}) at "
                      f"t = {solver.t:.6g} s of {solver.t_bound:g} s (last step {solver.step_size:.3g} s)")
            break
    return np.array(ts), np.array(ys), status


def _series(model, ts, ys, status, wall) -> Transient:
    b = model.bearing
    n = len(ts)
    coords = np.zeros((n, b.n_coords))
    rates = np.zeros_like(coords)
    ns = model.n_s
    sp, so = np.zeros((n, ns)), np.ones((n, ns))
    ps, qs, ql, qside = np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n)
    force, hmin, power = np.zeros((n, 2)), np.zeros(n), np.zeros(n)
    for k, (t, y) in enumerate(zip(ts, ys)):
        sols, s = model.films(t, y)
        coords[k], rates[k], _ = model.unpack(t, y)
        force[k] = b.forces(sols)[:2]
        hmin[k] = min(q.min_film_m for q in sols)
        power[k] = sum(q.power_loss_W for q in sols)
        qside[k] = sum(q.flow_left_m3_s + q.flow_right_m3_s for q in sols)
        if ns:
            ps[k] = model.p_supply(t)
            f = model.net.flows(sols, s, ps[k])
            sp[k], so[k], qs[k], ql[k] = f.pressure, f.oil_fraction, f.orifice.sum(), f.leakage.sum()
    return Transient(ts, coords, rates, sp, so, ps, qs, ql, qside, force, hmin, power, status,
                     model.n_rhs, model.n_jac, wall, ys.shape[1])
