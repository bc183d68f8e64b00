"""Static equilibrium of journal and pads, all unknowns together, by damped Newton.

Unknowns: the free coordinates among ``[x, y, phi_x, phi_y, tilt_i, pitch_i]`` and, with a
supply (``supply.SumpNetwork``), the sump pressures. Equations: film forces plus applied load
(and moments) vanish on the journal, film moments vanish on every tilting pad, and each sump's
flows balance (orifice + upstream trailing edge = downstream leading edge + leakage). The Jacobian is exact for the converged cavitation set (``reynolds``), the
step is a least-squares Newton step in clearance-scaled units (a pad whose film carries no
pressure leaves a null direction, which the minimum-norm step leaves alone), capped and
backtracked so the journal never enters a pad. If the direct solve stalls, the load is
applied by continuation from a fraction of it.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from .bearing import Bearing
from .budget import check
from .errors import BudgetExceeded, ConvergenceError
from .geometry import N_JOURNAL, film_profile, film_sensitivities
from .reynolds import PadSolution
from .supply import SumpFlows, SumpNetwork


# A scaled residual (force / load) below this is accepted, and reported, when no step reduces
# it further: cells switching between full film and cavitation make the residual non-smooth,
# which stalls Newton at 1e-8..1e-5 on nearly unloaded pads (far below the mesh error ~1e-3).
STALL_TOL = 1e-4


class EquilibriumError(ConvergenceError):
    """No static equilibrium was found (or it needs the journal to touch a pad)."""


@dataclass
class Equilibrium:
    """Converged state: all coordinates [m, rad], the pad films, Newton statistics and, with
    a supply, the sump states and flows."""

    coords: np.ndarray
    free: np.ndarray
    films: list[PadSolution]
    film_force: np.ndarray
    iterations: int
    residual: float
    solve_time_s: float
    sump_state: np.ndarray | None = None  # see supply: pressure [Pa], or gas fraction below p_cav
    sump_flows: SumpFlows | None = None


def free_coordinates(bearing: Bearing, journal_free: bool, misalignment: bool) -> np.ndarray:
    g = bearing.geometry
    idx = []
    if journal_free:
        idx += [0, 1] + ([2, 3] if misalignment else [])
    for i, p in enumerate(g.pads):
        if p.tilting:
            idx.append(N_JOURNAL + 2 * i)
            if g.pitching:
                idx.append(N_JOURNAL + 2 * i + 1)
    return np.array(idx, int)


def initial_tilts(bearing: Bearing, coords: np.ndarray) -> np.ndarray:
    """Set each tilting pad to a converging wedge, leading-edge film twice the trailing one.

    A pad tilted to a fully diverging film carries no pressure and no moment: a spurious
    neutral 'equilibrium'. Starting on the converging side keeps Newton on the loaded branch.
    """
    x = coords.copy()
    g = bearing.geometry
    for i, pad in enumerate(g.pads):
        if not pad.tilting:
            continue
        q = bearing.pad_coords(x, i)
        q[4] = 0.0
        th = np.array([pad.leading_rad, pad.leading_rad + pad.arc_rad])
        h0 = film_profile(pad, g.clearance_m, th) + film_sensitivities(pad, th, np.zeros(2)) @ q
        lever = pad.pivot_radius_m * np.sin(th - pad.pivot_rad)  # tilt sensitivity is -lever
        # h_lead - lever_l d = 2 (h_trail - lever_t d)
        x[N_JOURNAL + 2 * i] = (h0[0] - 2 * h0[1]) / (lever[0] - 2 * lever[1])
    return x


def force_reference(bearing: Bearing, applied: np.ndarray) -> float:
    """The force [N] the residual is scaled by: the applied load, or at light load a
    thousandth of the hydrodynamic force scale P0 R L."""
    g = bearing.geometry
    return max(math.hypot(*applied[:2]), bearing.films[0].P0 * g.radius_m * g.length_m * 1e-3)


def _scales(bearing: Bearing) -> np.ndarray:
    """Coordinate scales that move the film by about one bearing clearance."""
    g = bearing.geometry
    c, half = g.clearance_m, g.length_m / 2
    s = np.empty(bearing.n_coords)
    s[:N_JOURNAL] = [c, c, c / half, c / half]
    s[N_JOURNAL::2] = c / g.pads[0].pivot_radius_m
    s[N_JOURNAL + 1::2] = c / half
    return s


class _System:
    """Scaled residual and Jacobian of the static equations over z = [coords[free], p_sump]."""

    def __init__(self, bearing, applied, free, network, p_supply, force_scale):
        g = bearing.geometry
        self.bearing, self.applied, self.free, self.net = bearing, applied, free, network
        self.p_supply = p_supply
        self.s = _scales(bearing)
        fref = force_scale or force_reference(bearing, applied)
        self.rscale = fref * g.clearance_m / self.s  # same virtual work per coordinate
        self.n_s = 0 if network is None else network.n
        if network is not None:
            sup = network.supply
            self.p_scale = max(p_supply, 1e3)
            self.q_scale = sup.orifice_CdA * np.sqrt(2 * self.p_scale / sup.density_kg_m3)
            self.s_neg = sup.bulk_modulus_Pa  # state per unit oil-fraction deficit (starved)
        self.tilting = [p.tilting for p in g.pads]

    def edges(self, p):
        return None if self.n_s == 0 else self.net.edges(p)[0]

    def evaluate(self, coords, p, warm):
        sols = self.bearing.solve_films(coords, warm, edges=self.edges(p))
        r = ((self.bearing.forces(sols) + self.applied) / self.rscale)[self.free]
        if self.n_s:
            r = np.r_[r, self.net.flows(sols, p, self.p_supply).net / self.q_scale]
        return sols, r

    def jacobian(self, sols, p):
        f, s, rs = self.free, self.s, self.rscale
        if not self.n_s:
            return self.bearing.force_jacobian(sols)[np.ix_(f, f)] * s[f][None, :] / rs[f][:, None]
        T = self.bearing.tangent(sols)
        J = T.F_q[np.ix_(f, f)] * s[f][None, :] / rs[f][:, None]
        _, D = self.net.edges(p)
        d_q, _, d_p, _ = self.net.net_derivatives(T, p, self.p_supply)
        ds = self._ds_dsigma(p)
        top = (T.F_e @ D)[f] * ds[None, :] / rs[f][:, None]
        bottom = np.c_[d_q[:, f] * s[f][None, :], d_p * ds[None, :]] / self.q_scale
        return np.r_[np.c_[J, top], bottom]

    # The sump unknowns are stepped in sigma: pressure above the cavitation pressure in units
    # of the supply pressure, oil-fraction deficit below it (see supply), so that both a
    # pressurised and a starved sump move by O(1) per Newton step.
    def _ds_dsigma(self, p):
        return np.where(p >= self.net.p_cav, self.p_scale, self.s_neg)

    def move(self, coords, p, step, t):
        x = coords.copy()
        x[self.free] += t * step[:self.free.size] * self.s[self.free]
        if not self.n_s:
            return x, p
        pc = self.net.p_cav
        sigma = (p - pc) / self._ds_dsigma(p) + t * step[self.free.size:]
        return x, pc + sigma * np.where(sigma >= 0, self.p_scale, self.s_neg)

    def loaded(self, sols, p):
        """False for the spurious neutral state of a tilting pad: a diverging wedge whose
        film has cavitated away from its edges (no pressure above cavitation in any cell not
        next to the leading or trailing edge), which has no moment whatever its tilt.

        A converging wedge, or a film that keeps pressure inside the pad, is a real state,
        even with the pressure below the edge values: with unequal sump pressures at its
        edges a diverging pad can balance their moment."""
        for sol, film, t in zip(sols, self.bearing.films, self.tilting):
            if not t:
                continue
            h = sol.film_thickness_m
            if h[0].mean() > h[-1].mean():
                continue
            inner = sol.pressure_Pa[1:-1]
            if np.max(inner) <= film.cond.p_cavitation_Pa + 1e-9 * film.P0:
                return False
        return True


def solve_equilibrium(bearing: Bearing, applied: np.ndarray, coords0: np.ndarray, free: np.ndarray,
                      *, network: SumpNetwork | None = None, p_supply: float = 0.0,
                      tol: float = 1e-9, max_iter: int = 60, continuation: bool = True,
                      force_scale: float | None = None,
                      start: Equilibrium | None = None,
                      stall_tol: float = STALL_TOL) -> Equilibrium:
    """Find the free coordinates (and sump pressures, with ``network`` fed at gauge supply
    pressure ``p_supply`` [Pa]) where film forces balance ``applied`` (n_coords,) [N, N m].

    ``coords0`` holds the fixed coordinates and the first guess of the free ones; ``start``,
    a neighbouring equilibrium (an outer thermal iteration's last) to warm-start from: its
    coordinates, cavitation sets and sump states. ``stall_tol``: the scaled residual accepted
    when the cavitation sets' non-smoothness stalls Newton (see ``STALL_TOL``).
    Raises ``EquilibriumError`` with the last scaled residual when Newton fails.
    """
    t0 = time.perf_counter()
    system = _System(bearing, applied, free, network, p_supply, force_scale)
    p0 = None if network is None else network.initial_pressures(p_supply)
    warm0 = None
    if start is not None:
        coords0, warm0 = start.coords, [f.full for f in start.films]
        p0 = p0 if start.sump_state is None else start.sump_state

    def attempt(target, x0, q0, warm):
        system.applied = target
        return _newton(system, x0, q0, tol, max_iter, warm, stall_tol)

    if start is None:
        coords0 = initial_tilts(bearing, coords0)
    try:
        coords, p, sols, it, res = attempt(applied, coords0, p0, warm0)
    except BudgetExceeded:
        raise
    except ConvergenceError as first:
        if not continuation:
            raise EquilibriumError(str(first), first.residual) from None
        coords, p, sols, it = coords0.copy(), p0, None, 0
        done, inc = 0.0, 0.1
        while done < 1.0:  # adaptive load continuation: halve the increment on failure
            frac = min(1.0, done + inc)
            try:
                coords, p, sols, k, res = attempt(applied * frac, coords, p,
                                                  sols and [x.full for x in sols])
            except BudgetExceeded:
                raise
            except ConvergenceError as e:
                inc /= 2
                if inc < 1e-3:
                    raise EquilibriumError(
                        f"no static equilibrium found (direct Newton: {first}; load continuation "
                        f"stopped at {done:.1%} of the load: {e})", e.residual) from None
                continue
            it += k
            done, inc = frac, min(2 * inc, 0.5)
    flows = None if network is None else network.flows(sols, p, p_supply)
    return Equilibrium(coords, free, sols, bearing.forces(sols), it, res,
                       time.perf_counter() - t0, p, flows)


def _newton(system, coords, p, tol, max_iter, warm, stall_tol=STALL_TOL):
    x = coords.astype(float).copy()
    sols, r = system.evaluate(x, p, warm)
    norm = np.linalg.norm(r, np.inf)
    for it in range(1, max_iter + 1):
        if norm < tol:
            return x, p, sols, it - 1, norm
        check("static equilibrium", norm)
        J = system.jacobian(sols, p)
        # Newton first; where the cavitation set changes along the step the frozen-set
        # Jacobian may not give descent, then Levenberg-Marquardt steps of growing damping
        for step in _steps(J, r):
            accepted = _line_search(system, x, p, step, sols, r, tol)
            if accepted is not None:
                break
        else:
            if norm < stall_tol:  # converged to the non-smoothness of the cavitation set
                return x, p, sols, it, norm
            raise ConvergenceError(
                f"no descent step at iteration {it} (scaled residual {norm:.3e})", norm)
        x, p, sols, r, norm = accepted
    if norm < tol:
        return x, p, sols, max_iter, norm
    raise ConvergenceError(f"Newton not converged in {max_iter} iterations "
                           f"(scaled residual {norm:.3e})", norm)


def _steps(J, r):
    yield np.linalg.lstsq(J, -r, rcond=1e-12)[0]
    JtJ, Jtr = J.T @ J, J.T @ r
    lam0 = np.trace(JtJ) / len(r)
    for lam in lam0 * 10.0 ** np.arange(-6, 3):
        yield np.linalg.solve(JtJ + lam * np.eye(len(r)), -Jtr)


def _line_search(system, x, p, step, sols, r, tol):
    """Backtrack along ``step`` (scaled units, capped at 0.3) until the residual drops, the
    journal stays clear of every pad and every tilting pad stays loaded."""
    big = np.abs(step).max()
    if big > 0.3:
        step = step * (0.3 / big)
    rn = np.linalg.norm(r)
    t = 1.0
    while t > 1e-3:
        tx, tp = system.move(x, p, step, t)
        if system.bearing.min_film(tx) > 0:
            try:
                tsols, tr = system.evaluate(tx, tp, [q.full for q in sols])
            except (ConvergenceError, ValueError):
                tsols = None
            if tsols is not None:
                tnorm = np.linalg.norm(tr, np.inf)
                if (np.linalg.norm(tr) < (1 - 1e-4 * t) * rn or tnorm < tol) and \
                        system.loaded(tsols, tp):
                    return tx, tp, tsols, tr, tnorm
        t *= 0.5
    return None
