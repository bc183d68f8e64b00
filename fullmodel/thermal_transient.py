"""Thermal transient of a bearing from a cold start: pads and journal heating up in time.

What it models (``[transient] start = "cold"`` with ``model.physics = "thd"`` or ``"tehd"``)
----------------------------------------------------------------------------------------
At t = 0 every solid is at the supply temperature; the journal turns at the case's speed
under its load. The solids then store heat:

* pads: ``C u' + K u = H w`` (``pad_fem``: C the FE capacity matrix rho cp int N N [J/K], K
  conduction plus convection to the supply oil [W/K], H the film heat load, w the heat
  entering through each film cell [W], u the nodal rise above supply [K]). Modal reduction
  with a static correction: the modes slower than ``pad_fem.MODE_MIN_TIME_S`` evolve in time
  (``a' = -lambda a + Psi^T w``), the faster ones follow w quasi-statically, so that
  ``u = (K^-1 H - Phi Lambda^-1 Psi^T) w + Phi a``;
* the journal (adiabatic in the static model): a lumped capacity ``C_j = rho cp pi R^2 L``
  (the journal and rotor in the bearing width, uniform: it turns much faster than heat
  diffuses), ``C_j T_j' = net heat from the films``. With ``journal_temperature_C`` it is
  held there and has no state. With ``[thermal] journal = "conduction"`` it also loses
  ``G (T_j - T_env)`` into the shaft (``journal_heat``: the rotor fraction's steady
  conductance), ``C_j T_j' = net heat from the films - G (T_j - T_env)``, and grows with the
  steady section mean ``T_env + kappa (T_j - T_env)`` (the fraction's steady temperature
  shape, scaled by T_j: one lumped mode; C_j stays the bearing width's, so an overhang's
  heat capacity is left out, which changes the path but not the steady state).

Everything else is quasi-static at each instant, as in the static TEHD solve
(``tehd.solve_coupled``): the oil (its heat capacity is negligible at seconds: a pad's film
is swept in milliseconds), the film equilibrium (journal position, pad tilts, sumps), the pad
deformation under film pressure and the current temperature field, the journal's thermal
growth ``alpha R (T_j - T_ref)`` (of the section mean when conducting), the housing grown at
supply temperature, pivot deflections.

Time integration: variable-step BDF2 (A-stable, second order; implicit Euler for the first
step). Each step is written as an implicit Euler step of length dt = h / alpha0 from a
combination (a, T_j) of the last two states, which is the static coupled fixed point with two
changes
that vanish at steady state: the pad influence ``Z = H^T K^-1 H`` becomes
``Z_dt = Z - Psi diag(1 / (lambda (1 + dt lambda))) Psi^T`` plus a face temperature offset
``Psi (a / (1 + dt lambda))`` of the stored heat, and the journal balance gains
``C_j (T_j - T_j,old) / dt`` (next to its conduction into the shaft, which is the static
model's). At a steady state (a = Psi^T w / lambda, T_j = T_j,old) these
are exactly the static equations, so the transient ends on the static TEHD solution. The
step size follows the temperature change: each step aims at ``step_K`` (the largest change
of a film, pad-node or journal temperature), doubling at most per step as the state
settles; a step that changes a temperature by more than twice that is redone shorter.
Step sizes lie on a ladder (factors 2^(1/4)) so that their operators are reused.

Energy: at every instant film dissipation = heat convected by the oil + into the pads + into
the journal (the static heat balance, exact); into a pad = its stored heat's rate + its loss
to the oil through the back and sides, and into the journal its stored heat's rate (exact
for implicit Euler steps, to the BDF2 error otherwise), plus, with a conducting journal,
what it passes to the shaft. ``ThermalTransient.energy_balance``
integrates it over the run.

Units: SI; temperatures in C.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from tpjb.budget import check, time_budget
from tpjb.errors import BudgetExceeded, ConfigError, ConvergenceError
from tpjb.fullmodel.film.equilibrium import free_coordinates, solve_equilibrium
from tpjb.fullmodel.thermal.film_energy import thermal_factors
from tpjb.fullmodel.thermal.heat_balance import solve_heat
from tpjb.fullmodel.thermal.tehd import (
    ANDERSON_FROM_K, MAX_STEP_K, OUTER_STALL_TOL, _Anderson, _Coupling, effective_clearance,
)

# Step-size ladder: dt = initial_step_s * 2^(k / LADDER), k integer
LADDER = 4
MAX_GROWTH = 2.0   # a step at most doubles the last
MAX_REDO = 12      # shortenings of one step before the run stops
# Shortest step [s]: six orders below the fastest pad mode kept (pad_fem.MODE_MIN_TIME_S),
# where a step stores no heat worth resolving; below it the journal's capacity per step
# (C / dt) overflows the heat balance's round-off. Horizons and steps shorter are refused.
MIN_STEP_S = 1e-6


@dataclass
class ThermalTransient:
    """Time series of a thermal transient (arrays over the steps, t = 0 first). ``status``
    is "ok" or says why the run stopped early (the series end there). Energies in J, heat
    rates in W (into the named part), temperatures in C, lengths in m.

    ``final_heat`` / ``final_deformation_m`` / ``final_bearing``: the fields of the last step
    (to compare with a static solve)."""

    t_s: np.ndarray
    max_pad_temperature_C: np.ndarray
    max_film_temperature_C: np.ndarray
    journal_temperature_C: np.ndarray
    journal_growth_m: np.ndarray
    effective_clearance_m: np.ndarray
    eccentricity_ratio: np.ndarray
    x_m: np.ndarray
    y_m: np.ndarray
    min_film_m: np.ndarray
    power_loss_W: np.ndarray
    supply_flow_m3_s: np.ndarray
    dissipation_W: np.ndarray
    convected_W: np.ndarray
    into_pads_W: np.ndarray
    into_journal_W: np.ndarray
    pad_loss_W: np.ndarray      # pads to the supply oil through back, ends and sides
    journal_loss_W: np.ndarray  # journal into the shaft, G (T_j - T_env) (0 unless conducting)
    stored_J: np.ndarray        # pads and journal above the supply temperature
    status: str
    n_rhs: int                  # film solves (outer maps) in all
    n_jac: int                  # step operators built (one per step size)
    wall_s: float
    n_states: int               # pad mode amplitudes and journal temperature
    final_heat: object = field(default=None, repr=False)
    final_deformation_m: list | None = field(default=None, repr=False)
    final_bearing: object = field(default=None, repr=False)

    def table(self) -> dict[str, np.ndarray]:
        """Flat columns (SI, temperatures in C) for CSV / JSON export."""
        names = ("t_s", "max_pad_temperature_C", "max_film_temperature_C",
                 "journal_temperature_C", "journal_growth_m", "effective_clearance_m",
                 "eccentricity_ratio", "x_m", "y_m", "min_film_m", "power_loss_W",
                 "supply_flow_m3_s", "dissipation_W", "convected_W", "into_pads_W",
                 "into_journal_W", "pad_loss_W", "journal_loss_W", "stored_J")
        return {n: getattr(self, n) for n in names}

    def energy_balance(self, rule: str = "trapezoid") -> dict[str, float]:
        """Heat over the run [J]: dissipated = stored + convected by the oil + lost by the pads
        to the oil + conducted by the journal into the shaft (``residual`` the difference,
        ``relative`` it over the dissipated heat; ``solids_relative``: the solids' balance, into
        pads and journal = stored + pad and journal losses, over the heat into the solids).
        ``rule``: "trapezoid" (second order, as the integrator) or "right" (each step's end
        value, implicit Euler's own rule)."""
        dt = np.diff(self.t_s)
        if rule == "right":
            integ = lambda y: float(dt @ y[1:])
        elif rule == "trapezoid":
            integ = lambda y: float(dt @ (0.5 * (y[1:] + y[:-1])))
        else:
            raise ConfigError(f"rule: must be 'trapezoid' or 'right', got {rule!r}")
        stored = float(self.stored_J[-1] - self.stored_J[0])
        diss, conv, loss = integ(self.dissipation_W), integ(self.convected_W), integ(self.pad_loss_W)
        shaft = integ(self.journal_loss_W)
        solids = integ(self.into_pads_W) + integ(self.into_journal_W)
        res = diss - stored - conv - loss - shaft
        return {"dissipated_J": diss, "stored_J": stored, "convected_J": conv,
                "pad_loss_J": loss, "journal_loss_J": shaft, "into_solids_J": solids,
                "residual_J": res, "relative": res / diss if diss else 0.0,
                "solids_relative": (solids - stored - loss - shaft) / solids if solids else 0.0}


@dataclass
class _Step:
    """Operators of one implicit Euler step of length dt [s] (shared by identical pads)."""

    dt: float
    factors: tuple | None    # (U, s) of Z_dt, for ``solve_heat``
    decay: np.ndarray        # 1 / (1 + dt lambda): a_new = decay a_old + gain Psi^T w
    gain: np.ndarray         # dt / (1 + dt lambda)
    deflection_heat: np.ndarray | None  # face displacement per W into each cell [m/W]


class _Pads:
    """The pads' modal heat-capacity model (``pad_fem.CondensedPad`` modes)."""

    def __init__(self, fem):
        self.fem = fem
        self.rate = fem.mode_rate_1_s
        self.psi = fem.mode_face
        self.capacity = fem.node_capacity_J_K
        self.mode_capacity = fem.mode_temperature.T @ self.capacity  # 1^T C phi [J/K]
        self.steps: dict = {}

    @property
    def n_modes(self) -> int:
        return self.rate.size

    def step(self, dt: float) -> _Step:
        if dt not in self.steps:
            lam, psi, fem = self.rate, self.psi, self.fem
            d = 1.0 / (lam * (1.0 + dt * lam))
            Z = fem.thermal_influence - (psi * d) @ psi.T
            factors = thermal_factors(Z) if np.abs(Z).max() > 0 else None
            if factors is not None and factors[1].size == 0:
                factors = None
            defl = fem.deflection_heat - (fem.mode_deflection * d) @ psi.T
            self.steps[dt] = _Step(dt, factors, 1.0 / (1.0 + dt * lam), dt / (1.0 + dt * lam),
                                   defl)
        return self.steps[dt]

    def nodal_rise(self, w, a) -> np.ndarray:
        """Nodal temperature rise above supply [K] for the heat w [W/cell] and amplitudes a."""
        fem = self.fem
        return fem.temperature @ w + fem.mode_temperature @ (a - (self.psi.T @ w) / self.rate)

    def loss(self, w, a) -> float:
        """Heat to the supply oil through the convecting faces [W], ``1^T K u``."""
        return float(w.sum() - self.mode_capacity @ (self.psi.T @ w)
                     + (self.rate * self.mode_capacity) @ a)


class _TransientCoupling(_Coupling):
    """The static coupling's state vector and map (``tehd._Coupling``), with the pads' and
    journal's stored heat of one implicit Euler step."""

    def __init__(self, bearing, physics, lubricant):
        super().__init__(bearing, physics, lubricant, physics.supply_temperature_C)
        th, g = physics.thermal, bearing.geometry
        self.pads = None if self.fem is None else _Pads(self.fem)
        self.fixed_journal = th.journal_temperature_C
        self.journal_capacity = (th.journal_density_kg_m3 * th.journal_specific_heat_J_kgK
                                 * math.pi * g.radius_m ** 2 * g.length_m)

    def _heat(self, eq, state):
        """The heat balance of one implicit Euler step ``state = (step, a_old (n_pads,
        n_modes), Tj_old)`` from the solids' stored heat."""
        step, a_old, Tj_old = state
        h = self.heat
        journal_C, capacity = self.fixed_journal, None
        if journal_C is None:
            if step.dt > 0:
                capacity = (self.journal_capacity / step.dt, Tj_old)
            else:
                journal_C = Tj_old
        offsets = None
        if self.pads is not None:
            offsets = [self.pads.psi @ (step.decay * a) for a in a_old]
        return solve_heat(h.energies, eq.films, h.oil, h.geometry, h.supply_C,
                          None if self.pads is None else [step.factors] * self.n,
                          journal_C, eq.sump_flows, pad_offsets=offsets,
                          journal_capacity=capacity, journal_loss=self.journal_loss)

    def _pad_face(self, i, film, pad_heat, state):
        step, a_old, _ = state
        fem = self.fem
        u = fem.deflection_pressure @ film.pressure_Pa.ravel() \
            + step.deflection_heat @ pad_heat.pad_heat_W.ravel() \
            + fem.mode_deflection @ (step.decay * a_old[i]) + fem.deflection_uniform * self.rise_s
        return np.split(u, fem.split)


@dataclass
class _Record:
    """What one accepted step leaves: the coupling state and the solid state after it."""

    x: np.ndarray
    gx: np.ndarray
    bearing: object
    eq: object
    heat: object
    a: np.ndarray
    Tj: float
    rise: list  # nodal rise per pad [K]


def simulate_thermal(case, t_end: float | None = None, progress=None) -> ThermalTransient:
    """Cold-start thermal transient of ``case`` (see the module docstring) over
    [0, ``t_end``] s (default ``[transient] t_end_s``). ``progress(t)`` after each step.
    The budgets ``[transient] max_time_s`` (wall time) and ``max_steps`` end the run early
    with the series so far (``status`` says why), as does a step whose films fail."""
    from .static import _supply_args, build_bearing

    # the wall-time budget counts from here: building the pads' model (a finite-element
    # solve per new set of pad parameters, ~2 s) is part of the run
    t0 = time.perf_counter()
    tr, ph = case.transient, case.physics
    t_end = float(t_end or tr.t_end_s)
    bearing = build_bearing(case)
    applied = np.zeros(bearing.n_coords)
    applied[:2] = case.operating.load_N
    moments = case.operating.moment_Nm is not None
    if moments:
        applied[2:4] = case.operating.moment_Nm
    free = free_coordinates(bearing, True, moments)
    coords0 = np.zeros(bearing.n_coords)
    kw = dict(**_supply_args(case, bearing), tol=case.solver.tol, max_iter=case.solver.max_iter)
    c = _TransientCoupling(bearing, ph, case.lubricant)
    th = ph.thermal
    n_pads, m = c.n, 0 if c.pads is None else c.pads.n_modes
    counts = {"maps": 0}

    def equilibrium(start):
        def solve(b):
            counts["maps"] += 1
            if start is None:
                return solve_equilibrium(b, applied, coords0, free, **kw)
            try:
                return solve_equilibrium(b, applied, coords0, free, start=start,
                                         continuation=False, stall_tol=OUTER_STALL_TOL, **kw)
            except BudgetExceeded:
                raise
            except ConvergenceError:
                return solve_equilibrium(b, applied, coords0, free, **kw)
        return solve

    def advance(x, eq, step, a_old, Tj_old, t):
        """The coupled fixed point of one step from x: a _Record (ConvergenceError if not)."""
        mixer = _Anderson(th.relaxation)
        for it in range(th.max_iter):
            check(f"thermal transient, step to t = {t:.6g} s, outer iteration {it + 1}")
            b, eq, heat, gx = c.map(x, equilibrium(eq), (step, a_old, Tj_old))
            dT, dm = c.changes(x, gx)
            if dT < th.tol_K and dm < th.tol_m:
                w = [p.pad_heat_W.ravel() for p in heat.pads]
                a = a_old
                rise = []
                if c.pads is not None:
                    a = np.array([step.decay * ai + step.gain * (c.pads.psi.T @ wi)
                                  for ai, wi in zip(a_old, w)])
                    rise = [c.pads.nodal_rise(wi, ai) for wi, ai in zip(w, a)]
                return _Record(x, gx, b, eq, heat, a, heat.journal_C, rise)
            x = mixer.step(x, gx, dT < ANDERSON_FROM_K,
                           min(1.0, MAX_STEP_K / max(th.relaxation * dT, 1e-300)))
        raise ConvergenceError(f"thermal transient: step to t = {t:.6g} s not converged in "
                               f"{th.max_iter} outer iterations (last change {dT:.3g} K, "
                               f"{dm:.3g} m)", residual=dT)

    Ts = ph.supply_temperature_C
    zero = c.pads.step(0.0) if c.pads is not None else _Step(0.0, None, np.ones(0), np.zeros(0), None)
    a0 = np.zeros((n_pads, m))
    rows, status = [], "ok"
    with time_budget(tr.max_time_s, "[transient] max_time_s", since=t0):
        try:
            rec = advance(c.initial(), None, zero, a0, Ts, 0.0)
        except BudgetExceeded:
            raise
        except ConvergenceError as e:
            raise ConvergenceError(f"thermal transient: no film solution at the cold start: {e}",
                                   residual=e.residual) from None
        rows.append(_row(c, 0.0, rec, Ts))
        t, dt, prev, before, h_prev = 0.0, tr.initial_step_s, rec, None, 0.0
        while t < t_end * (1 - 1e-12):
            if len(rows) > tr.max_steps:
                status = (f"stopped at the step budget of {tr.max_steps} steps ([transient] "
                          f"max_steps) at t = {t:.6g} s of {t_end:g} s")
                break
            h = min(dt, tr.max_step_s, t_end - t)
            if t_end - t - h < MIN_STEP_S:  # no sliver of a step left before the end
                h = t_end - t
            try:
                for _ in range(MAX_REDO):
                    h_eff, a_star, Tj_star = _bdf2(h, h_prev, prev, before)
                    step = c.pads.step(h_eff) if c.pads is not None else \
                        _Step(h_eff, None, np.ones(0), np.zeros(0), None)
                    try:
                        rec = advance(prev.gx, prev.eq, step, a_star, Tj_star, t + h)
                    except BudgetExceeded:
                        raise
                    except ConvergenceError:
                        rec, change = None, math.inf
                    else:
                        change = _change(prev, rec)
                    if change <= 2 * tr.step_K:
                        break
                    h = max(_ladder(tr.initial_step_s, h * max(0.2, 0.9 * tr.step_K / change)),
                            MIN_STEP_S)
                else:
                    status = (f"step size collapsed after t = {t:.6g} s (the films or the "
                              f"temperature change per step failed {MAX_REDO} times)")
                    break
            except BudgetExceeded:
                status = (f"stopped at the wall-time budget of {tr.max_time_s:g} s ([transient] "
                          f"max_time_s) at t = {t:.6g} s of {t_end:g} s")
                break
            t += h
            rows.append(_row(c, t, rec, Ts))
            if progress is not None:
                progress(t)
            grow = MAX_GROWTH if change == 0 else min(MAX_GROWTH, 0.9 * tr.step_K / change)
            dt = _ladder(tr.initial_step_s, h * max(grow, 0.2))
            prev, before, h_prev = rec, prev, h
    n_ops = len(c.pads.steps) if c.pads is not None else 0
    cols = {k: np.array([r[k] for r in rows]) for k in rows[0]}
    defo = None if prev.bearing.films[0].deformation is None else \
        [f.deformation[0] for f in prev.bearing.films]
    return ThermalTransient(**cols, status=status, n_rhs=counts["maps"], n_jac=n_ops,
                            wall_s=time.perf_counter() - t0,
                            n_states=n_pads * m + (c.fixed_journal is None),
                            final_heat=prev.heat, final_deformation_m=defo,
                            final_bearing=prev.bearing)


def _bdf2(h: float, h_prev: float, prev: _Record, before: _Record | None):
    """Variable-step BDF2 of a step h [s] after one of h_prev, written as an implicit Euler
    step: (h / alpha0, the state it starts from); implicit Euler for the first step.

    ``(alpha0 y1 + alpha1 y0 + alpha2 y_-1) / h = f(y1)`` with ``w = h / h_prev``,
    ``alpha0 = (1 + 2w) / (1 + w)``, ``alpha1 = -(1 + w)``, ``alpha2 = w^2 / (1 + w)``
    (zero-stable for w < 1 + sqrt 2; steps grow at most by ``MAX_GROWTH``)."""
    if before is None:
        return h, prev.a, prev.Tj
    w = h / h_prev
    a0 = (1 + 2 * w) / (1 + w)
    c1, c2 = (1 + w) / a0, -w * w / (1 + w) / a0
    return h / a0, c1 * prev.a + c2 * before.a, c1 * prev.Tj + c2 * before.Tj


def _ladder(base: float, dt: float) -> float:
    """The ladder step at or below dt [s]."""
    k = math.floor(LADDER * math.log2(dt / base) + 1e-9)
    return base * 2.0 ** (k / LADDER)


def _change(prev: _Record, rec: _Record) -> float:
    """Largest temperature change of a step [K]: film cells, pad nodes, journal."""
    d = abs(rec.Tj - prev.Tj)
    for p, q in zip(prev.heat.pads, rec.heat.pads):
        d = max(d, float(np.abs(q.film_C - p.film_C).max()))
    for u, v in zip(prev.rise, rec.rise):
        d = max(d, float(np.abs(v - u).max()))
    return d


def _row(c: _TransientCoupling, t: float, rec: _Record, Ts: float) -> dict:
    g = c.bearing.geometry
    heat, eq, b = rec.heat, rec.eq, rec.bearing
    face = max(float(p.pad_face_C.max()) for p in heat.pads)
    nodes = max((Ts + float(u.max()) for u in rec.rise), default=-math.inf)
    stored = 0.0 if c.fixed_journal is not None else c.journal_capacity * (rec.Tj - Ts)
    loss = 0.0
    if c.pads is not None:
        stored += sum(float(c.pads.capacity @ u) for u in rec.rise)
        loss = sum(c.pads.loss(p.pad_heat_W.ravel(), a) for p, a in zip(heat.pads, rec.a))
    defo = None if b.films[0].deformation is None else [f.deformation[0] for f in b.films]
    cb, _ = effective_clearance(c.grids, defo)
    x = eq.coords
    supply = (float(eq.sump_flows.orifice.sum()) if eq.sump_flows is not None
              else float(heat.fresh_flow_m3_s.sum()))
    growth = c.growth(rec.Tj) if c.elastic else 0.0
    shaft = 0.0 if c.journal_loss is None else c.journal_loss[0] * (rec.Tj - c.journal_loss[1])
    return {"t_s": t, "max_pad_temperature_C": max(face, nodes),
            "max_film_temperature_C": max(float(p.film_C.max()) for p in heat.pads),
            "journal_temperature_C": rec.Tj, "journal_growth_m": growth,
            "effective_clearance_m": float(cb.mean()),
            "eccentricity_ratio": math.hypot(x[0], x[1]) / g.clearance_m,
            "x_m": float(x[0]), "y_m": float(x[1]),
            "min_film_m": min(s.min_film_m for s in eq.films),
            "power_loss_W": sum(s.power_loss_W for s in eq.films), "supply_flow_m3_s": supply,
            "dissipation_W": heat.dissipation_W, "convected_W": heat.convected_W,
            "into_pads_W": heat.pad_heat_W, "into_journal_W": heat.journal_heat_W,
            "pad_loss_W": loss, "journal_loss_W": shaft, "stored_J": stored}
