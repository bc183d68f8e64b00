"""Static equilibrium of journal and pads, all unknowns together, by damped Newton.

Unknowns: the free coordinates among ``[x, y, phi_x, phi_y, tilt_i, pitch_i]`` and, with a
supply (``supply.SumpNetwork``), the sump pressures. Equations: film forces plus applied load
(and moments) vanish on the journal, film moments vanish on every tilting pad, and each sump's
flows balance (orifice + upstream trailing edge = downstream leading edge + leakage). The Jacobian is exact for the converged cavitation set (``reynolds``), the
step is a least-squares Newton step in clearance-scaled units (a pad whose film carries no
pressure leaves a null direction, which the minimum-norm step leaves alone), capped and
backtracked so the journal never enters a pad. If the direct solve stalls, the load is
applied by continuation from a fraction of it.

At a held journal without sumps the pads share nothing, so each pad's tilt is first found on
its own (``settle_pads``): the pad is turned the way its moment turns it until the moment
changes sign (a stable equilibrium, then located by Brent's method) or its film carries no
pressure. A pad that unloads before its moment changes sign has no loaded equilibrium at that
position (a zero-preload pad the journal has moved away from): it is left at the tilt where
its film just unloads, where it carries no force and no moment, and dropped from the unknowns.
With a free journal, Newton chasing such a pad's vanishing moment stalls; the pads are then
settled the same way at the journal where it stalled, the unloaded ones dropped, and Newton
goes on (``_release_unloaded``), before any load continuation.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from tpjb.budget import check
from tpjb.errors import BudgetExceeded, ConvergenceError, EquilibriumError
from .bearing import Bearing
from .geometry import N_JOURNAL, film_profile, film_sensitivities
from .reynolds import PadSolution
from .supply import SumpFlows, SumpNetwork


# A scaled residual (force / load) below this is accepted, and reported, when no step reduces
# it further: cells switching between full film and cavitation make the residual non-smooth,
# which stalls Newton at 1e-8..1e-5 on nearly unloaded pads (far below the mesh error ~1e-3).
STALL_TOL = 1e-4
# Newton that has not halved the scaled residual in this many iterations is stagnating: the
# line search keeps taking steps of 0.1-1 % gain as starved inlets switch cells (seen on the
# calibrated Step-1 case at 0.115 MPa with every sump drained, 1e-3 for the whole wall-time
# budget); it stops there, as a stall, instead of spending the budget.
STAGNATION_ITERS = 12

# One pad's tilt search at a held journal, in scaled tilt (one unit moves the film by about a
# clearance): the longest trial step, the width to which the tilt where the film unloads is
# bracketed, and the most film solves spent on one pad.
PAD_STEP_MAX = 0.5
UNLOAD_XTOL = 1e-9
PAD_MAX_SOLVES = 200


class _NewtonStopped(ConvergenceError):
    """Newton stopped short of the tolerance; ``state``: its last iterate (coordinates, sump
    state, films), after ``iterations``."""

    def __init__(self, message, residual, state, iterations):
        super().__init__(message, residual)
        self.state, self.iterations = state, iterations


@dataclass
class Equilibrium:
    """Converged state: all coordinates [m, rad], the pad films, Newton statistics and, with
    a supply, the sump states and flows. ``free``: the coordinates solved for, less those of
    the ``unloaded`` pads (0-based), which carry no film pressure (see ``settle_pads``)."""

    coords: np.ndarray
    free: np.ndarray
    films: list[PadSolution]
    film_force: np.ndarray
    iterations: int
    residual: float
    solve_time_s: float
    sump_state: np.ndarray | None = None  # see supply: pressure [Pa], or gas fraction below p_cav
    sump_flows: SumpFlows | None = None
    unloaded: tuple[int, ...] = ()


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
        self.fref = force_scale or force_reference(bearing, applied)
        self.rscale = self.fref * g.clearance_m / self.s  # same virtual work per coordinate
        self.n_s = 0 if network is None else network.n
        if network is not None:
            sup = network.supply
            self.p_scale = max(p_supply, 1e3)
            self.q_scale = sup.orifice_CdA * np.sqrt(2 * self.p_scale / sup.density_kg_m3)
            self.s_neg = sup.bulk_modulus_Pa  # state per unit oil-fraction deficit (starved)
        # a pad the solve does not turn needs no guard against turning it onto its neutral state
        turned = set(free.tolist())
        self.guarded = [p.tilting and N_JOURNAL + 2 * i in turned for i, p in enumerate(g.pads)]

    def without(self, pads) -> "_System":
        """The same equations less the moments of ``pads`` (0-based), whose coordinates stay
        where they are."""
        if not pads:
            return self
        held = [N_JOURNAL + 2 * i + j for i in pads for j in (0, 1)]
        return _System(self.bearing, self.applied, np.setdiff1d(self.free, held), self.net,
                       self.p_supply, self.fref)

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
        for sol, film, t in zip(sols, self.bearing.films, self.guarded):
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
    Pads with no loaded equilibrium are left unloaded (``Equilibrium.unloaded``, see above).
    Raises ``EquilibriumError`` with the last scaled residual when Newton fails, naming the
    pad where one has no equilibrium clear of the journal.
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
    independent = network is None  # the pads share the journal only
    held = not np.any(free < N_JOURNAL)
    unloaded = ()
    if independent and held:
        coords0, idle = settle_pads(system, coords0, tol)
        unloaded = tuple(idle)
        system = system.without(unloaded)
    try:
        coords, p, sols, it, res = attempt(applied, coords0, p0, warm0)
    except BudgetExceeded:
        raise
    except ConvergenceError as first:
        released = None
        if independent and not held and isinstance(first, _NewtonStopped):
            try:
                released = _release_unloaded(system, first.state, tol, max_iter, stall_tol)
            except BudgetExceeded:
                raise
            except ConvergenceError:
                pass
        if released is not None:
            coords, p, sols, it, res, unloaded, system = released
            it += first.iterations
        # continuation scales the applied load: with none (a held journal) it would repeat
        # the direct solve
        elif not continuation or not np.any(applied[system.free]):
            raise EquilibriumError(str(first), first.residual) from None
        else:
            coords, p, sols, it, res = _continuation(attempt, applied, coords0, p0, first)
    flows = None if network is None else network.flows(sols, p, p_supply)
    return Equilibrium(coords, system.free, sols, bearing.forces(sols), it, res,
                       time.perf_counter() - t0, p, flows, unloaded)


def _continuation(attempt, applied, coords, p, first):
    """Adaptive load continuation: the load applied in increments, halved on failure."""
    sols, it, res = None, 0, first.residual
    done, inc = 0.0, 0.1
    while done < 1.0:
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
    return coords, p, sols, it, res


def _release_unloaded(system, state, tol, max_iter, stall_tol):
    """Newton with a free journal stalled at ``state``: the pads that have no loaded
    equilibrium there are left unloaded, turned on into their neutral range so that the
    journal's next steps do not load them again, and Newton goes on without their moments.
    Where it ends, each pad left out must still carry nothing and still have no loaded
    equilibrium (it is then put back where its film just unloads), else it is balanced again
    and Newton repeats. None where no pad unloads at ``state``.

    Returns (coords, sump state, films, iterations, residual, unloaded pads, system)."""
    x, p, sols = state
    it, res = 0, math.nan
    for _ in range(len(system.bearing.films) + 1):
        x, idle = settle_pads(system, x, tol)
        if not idle and it == 0:
            return None
        x = _into_neutral(system, x, idle)
        reduced = system.without(idle)
        x, p, sols, k, res = _newton(reduced, x, p, tol, max_iter, [s.full for s in sols],
                                     stall_tol)
        it += k
        settled, still = settle_pads(system, x, tol, pads=idle)
        carried = any(sols[i].max_pressure_Pa > system.bearing.films[i].cond.p_cavitation_Pa
                      for i in idle)
        if still.keys() == idle.keys() and not carried:
            sols, r = reduced.evaluate(settled, p, [s.full for s in sols])
            return settled, p, sols, it, float(np.linalg.norm(r, np.inf)), tuple(idle), reduced
        x = settled
    raise EquilibriumError("the pads that unload kept changing as the journal moved", res)


def _into_neutral(system, coords, idle):
    """The unloaded pads turned on past the tilt where their films unload, by up to a fifth
    of a clearance (less where the film would load again or the pad touch the journal)."""
    x, b = coords.copy(), system.bearing
    for i, d in idle.items():
        k = N_JOURNAL + 2 * i
        for margin in 0.2 * 0.5 ** np.arange(6):
            q = b.pad_coords(x, i)
            q[4] += d * margin * system.s[k]
            film = b.films[i]
            if film.grid.min_film(q, film.deformation) > 0 and \
                    film.solve(q).max_pressure_Pa <= film.cond.p_cavitation_Pa:
                x[k] = q[4]
                break
    return x


def settle_pads(system: _System, coords: np.ndarray, tol: float,
                pads=None) -> tuple[np.ndarray, dict[int, float]]:
    """Each of ``pads`` (0-based; default every pad whose tilt is free) balanced in tilt [rad]
    on its own, journal and pitch held, and those of them that unload before their moment
    changes sign, each with the sign of tilt that keeps it unloaded.

    A pad whose tilt in ``coords`` leaves it without pressure or on the journal starts from
    a converging wedge (``initial_tilts``). Needs pads that share nothing but the journal
    (no sumps)."""
    bearing, x, unloaded = system.bearing, coords.copy(), {}
    wedge = initial_tilts(bearing, coords)
    free = set(system.free.tolist())
    for i, film in enumerate(bearing.films):
        k = N_JOURNAL + 2 * i
        if (pads is None and k not in free) or (pads is not None and i not in pads):
            continue
        moment = _PadMoment(film, bearing.pad_coords(x, i), system.s[k], system.rscale[k],
                            system.applied[k], i + 1)
        u, d = moment.balance(x[k] / system.s[k], wedge[k] / system.s[k], tol)
        x[k] = u * system.s[k]
        if d:
            unloaded[i] = d
    return x, unloaded


class _PadMoment:
    """One pad's scaled tilt moment as a function of its scaled tilt ``u``, all else held."""

    def __init__(self, film, q, s, scale, applied, number):
        self.film, self.q, self.s, self.scale, self.applied = film, q, s, scale, applied
        self.number, self.warm, self.solves = number, None, 0

    def solve(self, u):
        """The film at tilt ``u``, or None where the journal would touch the pad."""
        q = self.q.copy()
        q[4] = u * self.s
        if self.film.grid.min_film(q, self.film.deformation) <= 0:
            return None
        self.solves += 1
        if self.solves > PAD_MAX_SOLVES:
            raise EquilibriumError(f"pad {self.number}: tilt not balanced in {PAD_MAX_SOLVES} "
                                   "film solves", math.nan)
        check("static equilibrium")
        try:
            sol = self.film.solve(q, full0=self.warm)
        except ConvergenceError as e:
            raise EquilibriumError(f"pad {self.number} at tilt {q[4]:.6g} rad: {e}",
                                   e.residual) from None
        self.warm = sol.full
        return sol

    def value(self, sol) -> float:
        return (sol.generalized_force[4] + self.applied) / self.scale

    def slope(self, sol) -> float:
        return self.film.tangent(sol, forces_only=True)[4, 4] * self.s / self.scale

    def unloaded(self, sol) -> bool:
        """No cell above the cavitation pressure: the film carries nothing."""
        return sol.max_pressure_Pa <= self.film.cond.p_cavitation_Pa

    def balance(self, u0: float, wedge: float, tol: float) -> tuple[float, float]:
        """The balanced tilt and, where the pad unloaded on the way there, the sign of the
        turn that keeps it unloaded (else 0).

        The pad is turned the way its moment turns it, by steps that at least double, so
        the search ends at a stable equilibrium (the moment changes sign), never an
        unstable one, or where the film unloads."""
        sol = self.solve(u0)
        if sol is None or self.unloaded(sol):
            u0, sol = wedge, self.solve(wedge)
            if sol is None or self.unloaded(sol):
                raise EquilibriumError(f"pad {self.number}: no film pressure even on a "
                                       "converging wedge", math.nan)
        fa = self.value(sol)
        if fa == 0.0:
            return u0, 0.0
        d = math.copysign(1.0, fa)
        a, h = u0, self._step(sol, fa, d, 0.0)
        while True:
            trial = self.solve(a + d * h)
            if trial is None:  # short of the journal: approach it
                h /= 2
                if h < UNLOAD_XTOL:
                    raise EquilibriumError(
                        f"pad {self.number}: its tilt moment turns it onto the journal "
                        f"(scaled moment {abs(fa):.3e}): no equilibrium clear of the pad",
                        abs(fa))
                continue
            b, fb = a + d * h, self.value(trial)
            if self.unloaded(trial):
                return self._unloading(a, b, d, tol)
            if fb * d <= 0:
                return self._root(a, b)
            a, fa, h = b, fb, self._step(trial, fb, d, h)

    def _step(self, sol, f, d, h):
        """Twice the last step, or more where Newton's step (a little past it, to bracket the
        root) goes on along the moment; a tenth of a clearance where it turns back."""
        slope = self.slope(sol)
        newton = 1.2 * abs(f / slope) if slope * d < 0 else 0.1
        return min(max(2 * h, newton), PAD_STEP_MAX)

    def _root(self, a, b):
        from scipy.optimize import brentq  # imported here: it adds 0.3 s to every start

        u = brentq(lambda v: self.value(self.solve(v)), min(a, b), max(a, b), xtol=1e-12)
        return u, 0.0

    def _unloading(self, a, b, d, tol):
        """Bisect between a loaded tilt ``a`` whose moment has sign ``d`` and an unloaded
        ``b``: a sign change on the way is a loaded root; else the pad is unloaded at ``b``."""
        while abs(b - a) > UNLOAD_XTOL:
            m = 0.5 * (a + b)
            sol = self.solve(m)
            if self.unloaded(sol):
                b = m
            elif self.value(sol) * d > 0:
                a = m
            else:
                return self._root(a, m)
        f = self.value(self.solve(b))
        # a film all at a cavitation pressure other than zero still pushes on the pad, which
        # about an off-centre pivot is a moment
        if abs(f) > tol:
            raise EquilibriumError(
                f"pad {self.number}: its film unloads with the tilt moment unbalanced "
                f"(scaled moment {abs(f):.3e}): no equilibrium at this journal position",
                abs(f))
        return b, d


def _newton(system, coords, p, tol, max_iter, warm, stall_tol=STALL_TOL):
    x = coords.astype(float).copy()
    sols, r = system.evaluate(x, p, warm)
    norm = np.linalg.norm(r, np.inf) if r.size else 0.0  # every pad of a held journal unloaded
    history = [norm]
    for it in range(1, max_iter + 1):
        if norm < tol:
            return x, p, sols, it - 1, norm
        check("static equilibrium", norm)
        if it > STAGNATION_ITERS and norm > 0.5 * history[-1 - STAGNATION_ITERS]:
            if norm < stall_tol:
                return x, p, sols, it - 1, norm
            raise _NewtonStopped(f"Newton stagnates at iteration {it} (scaled residual "
                                 f"{norm:.3e}, less than halved in {STAGNATION_ITERS} "
                                 f"iterations; largest: {_equation(system, r)})", norm,
                                 (x, p, sols), it)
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
            raise _NewtonStopped(f"no descent step at iteration {it} (scaled residual "
                                 f"{norm:.3e}, largest: {_equation(system, r)})", norm,
                                 (x, p, sols), it)
        x, p, sols, r, norm = accepted
        history.append(norm)
    if norm < tol:
        return x, p, sols, max_iter, norm
    raise _NewtonStopped(f"Newton not converged in {max_iter} iterations (scaled residual "
                         f"{norm:.3e}, largest: {_equation(system, r)})", norm, (x, p, sols),
                         max_iter)


def _equation(system, r) -> str:
    """The name of the equation with the largest scaled residual in ``r``."""
    j = int(np.argmax(np.abs(r)))
    if j >= system.free.size:
        return f"sump {j - system.free.size + 1} flow balance"
    k = int(system.free[j])
    if k < N_JOURNAL:
        return f"journal {'force' if k < 2 else 'moment'} {'xy'[k % 2]}"
    pad, pitch = divmod(k - N_JOURNAL, 2)
    return f"pad {pad + 1} {'pitch' if pitch else 'tilt'} moment"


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
        # a budget spent here ends the solve at the next trial, not after ten of them
        check("static equilibrium (line search)", float(np.abs(r).max()))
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
