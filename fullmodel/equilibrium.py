"""Static equilibrium of journal and pads, all unknowns together, by damped Newton.

Unknowns: the free coordinates among ``[x, y, phi_x, phi_y, tilt_i, pitch_i]``. Equations:
film forces plus applied load (and moments) vanish on the journal, film moments vanish on
every tilting pad. The Jacobian is exact for the converged cavitation set (``reynolds``), the
step is a least-squares Newton step in clearance-scaled units (a pad whose film carries no
pressure leaves a null direction, which the minimum-norm step leaves alone), capped and
backtracked so the journal never enters a pad. If the direct solve stalls, the load is
applied by continuation from a fraction of it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .bearing import Bearing
from .errors import ConvergenceError
from .geometry import N_JOURNAL, film_profile, film_sensitivities
from .reynolds import PadSolution


# A scaled residual (force / load) below this is accepted, and reported, when no step reduces
# it further: cells switching between full film and cavitation make the residual non-smooth,
# which stalls Newton at 1e-8..1e-5 on nearly unloaded pads (far below the mesh error ~1e-3).
STALL_TOL = 1e-4


class EquilibriumError(ConvergenceError):
    """No static equilibrium was found (or it needs the journal to touch a pad)."""


@dataclass
class Equilibrium:
    """Converged state: all coordinates [m, rad], the pad films, Newton statistics."""

    coords: np.ndarray
    free: np.ndarray
    films: list[PadSolution]
    film_force: np.ndarray
    iterations: int
    residual: float
    solve_time_s: float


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


def _scales(bearing: Bearing) -> np.ndarray:
    """Coordinate scales that move the film by about one bearing clearance."""
    g = bearing.geometry
    c, half = g.clearance_m, g.length_m / 2
    s = np.empty(bearing.n_coords)
    s[:N_JOURNAL] = [c, c, c / half, c / half]
    s[N_JOURNAL::2] = c / g.pads[0].pivot_radius_m
    s[N_JOURNAL + 1::2] = c / half
    return s


def solve_equilibrium(bearing: Bearing, applied: np.ndarray, coords0: np.ndarray, free: np.ndarray,
                      *, tol: float = 1e-9, max_iter: int = 60, continuation: bool = True,
                      force_scale: float | None = None) -> Equilibrium:
    """Find the free coordinates where film forces balance ``applied`` (n_coords,) [N, N m].

    ``coords0`` holds the fixed coordinates and the first guess of the free ones.
    Raises ``EquilibriumError`` with the last scaled residual when Newton fails.
    """
    t0 = time.perf_counter()
    g = bearing.geometry
    s = _scales(bearing)
    W = float(np.linalg.norm(applied[:2]))
    fref = force_scale or max(W, bearing.films[0].P0 * g.radius_m * g.length_m * 1e-3)
    rscale = fref * g.clearance_m / s  # residual scale: same virtual work per coordinate

    def attempt(target, x0, warm):
        return _newton(bearing, target, x0, free, s, rscale, tol, max_iter, warm)

    coords0 = initial_tilts(bearing, coords0)
    try:
        coords, sols, it, res = attempt(applied, coords0, None)
    except ConvergenceError as first:
        if not continuation:
            raise EquilibriumError(str(first), first.residual) from None
        coords, sols, it = coords0.copy(), None, 0
        done, inc = 0.0, 0.1
        while done < 1.0:  # adaptive load continuation: halve the increment on failure
            frac = min(1.0, done + inc)
            try:
                coords, sols, k, res = attempt(applied * frac, coords,
                                               sols and [x.full for x in sols])
            except ConvergenceError as e:
                inc /= 2
                if inc < 1e-3:
                    raise EquilibriumError(
                        f"no static equilibrium found (direct Newton: {first}; load continuation "
                        f"stopped at {done:.1%} of the load: {e})", e.residual) from None
                continue
            it += k
            done, inc = frac, min(2 * inc, 0.5)
    return Equilibrium(coords, free, sols, bearing.forces(sols), it, res,
                       time.perf_counter() - t0)


def _newton(bearing, applied, coords, free, s, rscale, tol, max_iter, warm):
    x = coords.astype(float).copy()
    sols = bearing.solve_films(x, warm)
    tilting = [p.tilting for p in bearing.geometry.pads]
    p_floor = bearing.films[0].cond.p_cavitation_Pa + 1e-9 * bearing.films[0].P0

    def residual(sols):
        return ((bearing.forces(sols) + applied) / rscale)[free]

    def loaded(sols):  # a tilting pad without pressure is the spurious neutral state
        return all(s.max_pressure_Pa > p_floor for s, t in zip(sols, tilting) if t)

    r = residual(sols)
    norm = np.linalg.norm(r, np.inf)
    for it in range(1, max_iter + 1):
        if norm < tol:
            return x, sols, it - 1, norm
        J = bearing.jacobian(sols)[np.ix_(free, free)] * s[free][None, :] / rscale[free][:, None]
        # Newton first; where the cavitation set changes along the step the frozen-set
        # Jacobian may not give descent, then Levenberg-Marquardt steps of growing damping
        for step in _steps(J, r):
            accepted = _line_search(bearing, x, step, s, free, sols, r, residual, loaded, tol)
            if accepted is not None:
                break
        else:
            if norm < STALL_TOL:  # converged to the non-smoothness of the cavitation set
                return x, sols, it, norm
            raise ConvergenceError(
                f"no descent step at iteration {it} (scaled residual {norm:.3e})", norm)
        x, sols, r, norm = accepted
    if norm < tol:
        return x, sols, max_iter, norm
    raise ConvergenceError(f"Newton not converged in {max_iter} iterations "
                           f"(scaled residual {norm:.3e})", norm)


def _steps(J, r):
    yield np.linalg.lstsq(J, -r, rcond=1e-12)[0]
    JtJ, Jtr = J.T @ J, J.T @ r
    lam0 = np.trace(JtJ) / len(r)
    for lam in lam0 * 10.0 ** np.arange(-6, 3):
        yield np.linalg.solve(JtJ + lam * np.eye(len(r)), -Jtr)


def _line_search(bearing, x, step, s, free, sols, r, residual, loaded, tol):
    """Backtrack along ``step`` (scaled units, capped at 0.3 clearance) until the residual
    drops, the journal stays clear of every pad and every tilting pad stays loaded."""
    big = np.abs(step).max()
    if big > 0.3:
        step = step * (0.3 / big)
    rn = np.linalg.norm(r)
    t = 1.0
    while t > 1e-3:
        trial = x.copy()
        trial[free] += t * step * s[free]
        if bearing.min_film(trial) > 0:
            try:
                tsols = bearing.solve_films(trial, [q.full for q in sols])
            except ConvergenceError:
                tsols = None
            if tsols is not None:
                tr = residual(tsols)
                tnorm = np.linalg.norm(tr, np.inf)
                if (np.linalg.norm(tr) < (1 - 1e-4 * t) * rn or tnorm < tol) and loaded(tsols):
                    return trial, tsols, tr, tnorm
        t *= 0.5
    return None
