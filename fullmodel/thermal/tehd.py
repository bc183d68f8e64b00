"""Coupled static thermo-elasto-hydrodynamic solve: films, heat, pads, journal, pivots.

Physics levels (``[model] physics``):

* ``isothermal``: the film at ``operating.temperature_C``, rigid solids.
* ``thd``: film energy (``energy``), sump mixing and heat conduction into the pads
  (``pad_fem``, thermal part) and the journal (``thermal``); the viscosity follows the
  film temperature cell by cell. Solids stay rigid.
* ``tehd``: THD plus the thermo-elastic deformation of each pad under film pressure and
  temperature (``pad_fem``), the journal's radial thermal growth and the housing's growth
  at the supply temperature (``journal``). All of them change the film thickness.

The journal (``[thermal] journal``) is adiabatic, held at a temperature, or conducts its heat
into the shaft (``journal_heat``: the rotor fraction's conductance, and its growth from the
section-mean temperature instead of the surface's).

Pivot flexibility (``[pivot]``) works at every level: the pad moves out along its pivot line
by the pivot deflection under its radial film load.

The coupling is a relaxed fixed point around the Newton equilibrium. Each outer iteration
freezes the viscosity and deformation fields and solves the equilibrium, warm-started from
the last one (journal, pads, sumps, cavitation sets), then solves the heat balance once
(linear at frozen flow). The pad operators are condensed in advance, so nothing 3D is
assembled inside the loop. It stops when the film temperatures change by less than ``tol_K``
and the deformations by less than ``tol_m``. Otherwise it raises ``ConvergenceError`` with
the last change.

Temperatures in C, lengths in m; the clearances of the geometry hold at the reference
(assembly) temperature ``reference_temperature_C``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from tpjb.budget import check
from tpjb.errors import BudgetExceeded, ConvergenceError
from tpjb.fullmodel.film.bearing import Bearing
from tpjb.fullmodel.film.equilibrium import Equilibrium, solve_equilibrium
from tpjb.fullmodel.film.pivot import radial_pad_loads
from tpjb.fullmodel.film.profile import FilmProfile
from tpjb.fullmodel.film.supply import SumpNetwork
from .film_energy import OilHeat, PadEnergy, thermal_factors
from .film_layers import LayeredPadEnergy
from .film_modes import SUB_LAYERS, ModalPadEnergy
from .heat_balance import BearingHeat, solve_heat
from .journal_heat import journal_path
from .pad_cache import condensed_pad
from .pad_fem import CondensedPad
from .settings import PadMaterial, Physics, ThermalSettings

@dataclass
class CoupledState:
    """Converged fields of the coupled solve (per pad, arrays over the film cells)."""

    equilibrium: Equilibrium
    bearing: Bearing
    heat: BearingHeat | None
    deformation_m: list[np.ndarray] | None      # film-thickness change at the cells
    pad_deflection_m: list[np.ndarray] | None   # pad face displacement (elastic + thermal)
    journal_growth_m: float
    housing_growth_m: float
    pivot_deflection_m: np.ndarray
    iterations: int
    change_K: float
    change_m: float
    history: list[tuple[float, float]] = field(default_factory=list)


_PAD_MODELS: dict = {}


def pad_model(bearing: Bearing, material: PadMaterial) -> CondensedPad | None:
    """The condensed FE operators shared by all pads (identical in their own frame), kept
    per geometry, film mesh and material in memory and on disk (``pad_cache``); None for pads
    without thickness."""
    g = bearing.geometry
    if g.pad_thickness_m <= 0 or g.kind == "plain":
        return None
    grid = bearing.films[0].grid
    p = grid.pad
    key = (p.arc_rad, p.pivot_rad - p.leading_rad, p.pad_clearance_m, grid.radius, grid.length,
           grid.n_theta, grid.n_z, tuple(grid.z_faces), g.pad_thickness_m, material)
    if key not in _PAD_MODELS:
        if len(_PAD_MODELS) >= 8:
            _PAD_MODELS.pop(next(iter(_PAD_MODELS)))
        _PAD_MODELS[key] = condensed_pad(grid, g.pad_thickness_m, material)
    return _PAD_MODELS[key]


@functools.lru_cache(maxsize=8)
def pad_factors(fem: CondensedPad):
    """Low-rank factors of the pad's thermal influence (``energy.thermal_factors``), cached
    with the pad model."""
    return thermal_factors(fem.thermal_influence)


@dataclass
class HeatModel:
    """What the heat balance of one bearing needs, built once per solve: the energy assembly
    of each pad, the oil properties at the supply temperature and the pads' thermal factors."""

    energies: list
    oil: OilHeat
    pads: list
    geometry: object
    supply_C: float

    def solve(self, sols, journal_C: float | None = None, sump_flows=None,
              journal_loss: tuple[float, float] | None = None) -> BearingHeat:
        """``thermal.solve_heat`` of the films ``sols`` (journal adiabatic when None, or
        conducting ``journal_loss = (G [W/K], T_env [C])``)."""
        return solve_heat(self.energies, sols, self.oil, self.geometry, self.supply_C, self.pads,
                          journal_C, sump_flows, journal_loss=journal_loss)


def heat_model(bearing: Bearing, thermal: ThermalSettings, lubricant,
               supply_C: float) -> HeatModel:
    fem = pad_model(bearing, thermal.pad)
    oil = OilHeat(float(lubricant.density(supply_C)), float(lubricant.specific_heat(supply_C)),
                  float(lubricant.conductivity(supply_C)))
    if thermal.film_profile == "layers":
        energies = [LayeredPadEnergy(f.grid, thermal.film_layers) for f in bearing.films]
    elif thermal.film_profile == "modes":
        energies = [ModalPadEnergy(f.grid, thermal.film_modes) for f in bearing.films]
    else:
        energies = [PadEnergy(f.grid) for f in bearing.films]
    return HeatModel(energies, oil,
                     [None if fem is None else pad_factors(fem)] * len(bearing.films),
                     bearing.geometry, supply_C)


def solve_coupled(bearing: Bearing, applied, coords0, free, physics: Physics, lubricant,
                  isothermal_C: float, *, network: SumpNetwork | None = None, p_supply: float = 0.0,
                  tol: float = 1e-9, max_iter: int = 60, progress=None) -> CoupledState:
    """Equilibrium with the temperature, deformation and pivot fields of ``physics``.

    A TEHD solve first converges the THD fields (to ``THD_FIRST_K``) with rigid solids, because
    the deformation from the cold-start temperatures would close the clearance. A step
    whose equilibrium fails (the journal would touch a pad) is halved, up to
    ``MAX_HALVINGS`` times. ``progress(iteration, dT_K, dm_m)`` after each outer iteration.
    """
    th = physics.thermal
    c = _Coupling(bearing, physics, lubricant, isothermal_C)
    def solve(b, start):
        kw = dict(network=network, p_supply=p_supply, tol=tol, max_iter=max_iter)
        if start is None:
            return solve_equilibrium(b, applied, coords0, free, **kw)
        # After the first outer iteration the fields move a little per step: a warm Newton
        # without load continuation either converges fast or the outer step is halved,
        # which is far cheaper than continuation at every outer iteration.
        kw.update(continuation=False, stall_tol=OUTER_STALL_TOL)
        try:
            return solve_equilibrium(b, applied, coords0, free, start=start, **kw)
        except BudgetExceeded:
            raise
        except ConvergenceError:
            # a warm start from across a switch of the sumps' regime can stall Newton
            return solve_equilibrium(b, applied, coords0, free, **kw)

    x = c.initial()
    stages = [c.kind == "T", None] if c.elastic else [None]
    history, halvings, it = [], 0, 0
    eq = good = last_sets = None
    switched = []  # film cells that changed cavitation state in each outer map
    for stage in stages:
        mixer = _Anderson(th.relaxation)
        while True:
            it += 1
            if it > th.max_iter:
                dT, dm = history[-1] if history else (np.inf, np.inf)
                raise ConvergenceError(
                    f"coupled {physics.physics} solve not converged in {th.max_iter} outer "
                    f"iterations (last change {dT:.3g} K, {dm:.3g} m{_switching(switched)})",
                    residual=dT)
            check(f"coupled {physics.physics} solve, outer iteration {it}",
                  history[-1][0] if history else float("nan"))
            try:
                b, eq, heat, gx = c.map(x, lambda b_: solve(b_, eq))
            except BudgetExceeded:
                raise
            except ConvergenceError as e:  # EquilibriumError included: the step went too far
                if good is None:
                    raise
                if halvings >= MAX_HALVINGS:
                    dT, dm = history[-1]
                    raise ConvergenceError(
                        f"no steady {physics.physics} state: the films fail at the fields of outer "
                        f"iteration {it} (the last map still changed the film temperatures by "
                        f"{dT:.3g} K and the solids by {dm * 1e6:.3g} um; growing changes mean "
                        f"thermal runaway, the heated journal and pads closing the clearance): "
                        f"{e}", residual=dT) from None
                halvings += 1
                x = good + 0.5 * (x - good)
                mixer = _Anderson(th.relaxation)
                continue
            good = x
            sets = [f.full for f in eq.films]
            if last_sets is not None:
                switched.append(sum(int((a != b_).sum()) for a, b_ in zip(sets, last_sets)
                                    if a.shape == b_.shape))
            last_sets = sets
            if stage is not None:
                gx = np.where(stage, gx, x)
            dT, dm = c.changes(x, gx)
            history.append((dT, dm))
            if progress is not None:
                progress(it, dT, dm)
            if stage is not None and dT < THD_FIRST_K:
                break
            if stage is None and dT < th.tol_K and dm < th.tol_m:
                return c.state(x, b, eq, heat, it, history)
            # the cold-start map overshoots by ~100 K (dissipation at the supply viscosity):
            # temperature steps are capped so that each equilibrium starts near the last
            x = mixer.step(x, gx, dT < ANDERSON_FROM_K,
                           min(1.0, MAX_STEP_K / max(th.relaxation * dT, 1e-300)))


def _switching(switched) -> str:
    """How many film cells the cavitation sets switched over the last outer iterations of a
    failed solve, for its diagnosis: a map that jumps when a cell switches has no fixed point
    to fall to, and its changes cycle (the layered film's heat source did so until issue 31,
    see ``reynolds.PadFilm._post``); a map continuous across the switch converges through it."""
    last = switched[-SWITCH_WINDOW:]
    if not last or not any(last):
        return ""
    return (f"; the cavitation sets switched {sum(last)} film cells over the last "
            f"{len(last)} outer iterations")


THD_FIRST_K = 0.5
SWITCH_WINDOW = 12
MAX_HALVINGS = 8
# Inside the outer iteration an equilibrium stalled by the cavitation sets' non-smoothness (a
# starved sump switching cells at the inlet) is accepted at a scaled residual of 1e-3; the
# returned result states its residual.
OUTER_STALL_TOL = 1e-3
MAX_STEP_K = 25.0
class _Coupling:
    """The fixed-point map of the coupled solve over one state vector: film temperatures
    [C] per pad, pivot deflections, journal growth and pad face displacements (lengths in
    micrometres, so that all entries are O(1) to O(100))."""

    def __init__(self, bearing, physics, lubricant, isothermal_C):
        th = physics.thermal
        self.bearing, self.physics, self.lubricant = bearing, physics, lubricant
        self.n = n = len(bearing.films)
        self.Ts = physics.supply_temperature_C if physics.physics != "isothermal" else isothermal_C
        self.thermal = physics.physics in ("thd", "tehd")
        self.elastic = physics.physics == "tehd"
        self.flexible = physics.pivot.kind != "rigid"
        self.fem = pad_model(bearing, th.pad) if self.thermal else None
        self.heat = heat_model(bearing, th, lubricant, self.Ts) if self.thermal else None
        Ts = self.Ts
        self.grids = [f.grid for f in bearing.films]
        self.rise_s = Ts - th.reference_temperature_C
        # the conducting journal: (G [W/K], T_env [C]) and its section-mean response
        self.journal_loss = self.journal_path = None
        if self.thermal and th.journal_conduction is not None:
            g = bearing.geometry
            self.journal_path = journal_path(g.radius_m, g.length_m, th.journal_conduction)
            self.journal_loss = (self.journal_path.conductance_W_K,
                                 th.journal_conduction.environment(Ts))
        # the housing at supply temperature carries the pivots outward
        self.housing = (th.housing_expansion_1_K * bearing.geometry.pads[0].pivot_radius_m
                        * self.rise_s) if self.elastic else 0.0
        # a layered film's state is its layer temperatures, whose viscosity profile enters
        # the films (the generalised Reynolds equation) and the layers' flows and heat; a
        # modal film's its modes' temperatures on their sub-layers
        self.layers = {"layers": th.film_layers, "modes": SUB_LAYERS}.get(th.film_profile, 1)
        sizes = [("T", g.n * self.layers) for g in self.grids] if self.thermal else []
        sizes += [("piv", n), ("growth", 1), ("housing", 1)]
        self.with_pads = self.elastic and self.fem is not None
        if self.with_pads:
            sizes += [("pad", k) for g in self.grids for k in (g.n, g.fa.size, g.v_theta.size)]
        self.kind = np.concatenate([np.full(k, name) for name, k in sizes])
        self.bounds = np.cumsum([0] + [k for _, k in sizes])

    def initial(self) -> np.ndarray:
        return np.where(self.kind == "T", self.Ts, 0.0)

    def _split(self, x):
        parts = [x[a:b] for a, b in zip(self.bounds[:-1], self.bounds[1:])]
        k = self.n if self.thermal else 0
        T = parts[:k] if self.thermal else None
        piv, growth = parts[k] / _UM, float(parts[k + 1][0]) / _UM
        housing = float(parts[k + 2][0]) / _UM
        rest = parts[k + 3:]
        pad = [tuple(p / _UM for p in rest[3 * i:3 * i + 3]) for i in range(self.n)] \
            if self.with_pads else None
        return T, piv, growth, housing, pad

    def map(self, x, equilibrium, state=None):
        """Films at the fields of ``x`` (``equilibrium(bearing)`` solves them), then the heat
        and the deformations they give: (bearing, equilibrium, heat, G(x)). The housing
        growth is a state entry too (its map is constant), so that it enters gradually.
        ``state``: what ``_heat`` and ``_pad_face`` need besides (a transient's solids)."""
        lub = self.lubricant
        T, piv, growth, housing, pad = self._split(x)
        mu = profiles = None
        if self.thermal:
            mu = [np.asarray(lub.viscosity(np.clip(t, -50.0, 300.0)), float) for t in T]
            if self.layers > 1:
                profiles = [FilmProfile.from_viscosity(m.reshape(-1, self.layers)) for m in mu]
                mu = None
        defo = None
        if self.flexible or self.elastic:
            defo = _film_deformation(self.grids, pad, piv + housing, growth)
        b = self.bearing.with_fields(mu, defo, profiles)
        eq = equilibrium(b)
        heat = None
        out = []
        if self.thermal:
            heat = self._heat(eq, state)
            out += [(p.film_C if p.layers_C is None else p.layers_C).ravel() for p in heat.pads]
        loads = np.maximum(radial_pad_loads(b, eq.films), 0.0)
        out.append(np.asarray(self.physics.pivot.deflection(loads)) * np.ones(self.n) * _UM)
        g = self.growth(heat.journal_C) if self.elastic else 0.0
        out.append(np.array([g * _UM, self.housing * _UM]))
        if self.with_pads:
            for i, (s, p) in enumerate(zip(eq.films, heat.pads)):
                out += [d * _UM for d in self._pad_face(i, s, p, state)]
        return b, eq, heat, np.concatenate(out)

    def _heat(self, eq, state):
        """The heat balance of the films ``eq`` (steady solids)."""
        return self.heat.solve(eq.films, self.physics.thermal.journal_temperature_C,
                               eq.sump_flows, self.journal_loss)

    def _pad_face(self, i, film, pad_heat, state):
        """Pad ``i``'s face displacement (cells, faces, vertices) [m] under its film."""
        return self.fem.deflection(film.pressure_Pa.ravel(), pad_heat.pad_heat_W.ravel(),
                                   self.rise_s)

    def growth(self, journal_C: float) -> float:
        """The journal's radial thermal growth [m] at the surface temperature ``journal_C``:
        ``alpha R (T - T_ref)``, T the surface temperature, or with a conducting journal the
        rotor fraction's section mean over the bearing width (``journal_heat``)."""
        th = self.physics.thermal
        T = journal_C
        if self.journal_path is not None:
            T = self.journal_path.growth_temperature(journal_C, self.journal_loss[1])
        return th.journal_expansion_1_K * self.bearing.geometry.radius_m * (
            T - th.reference_temperature_C)

    def changes(self, x, gx) -> tuple[float, float]:
        """Largest change of a temperature [K] and of a length [m] in one map."""
        d = np.abs(gx - x)
        T = self.kind == "T"
        dT = float(d[T].max()) if T.any() else 0.0
        dm = float(d[~T].max()) / _UM if (~T).any() else 0.0
        return dT, dm

    def state(self, x, b, eq, heat, it, history) -> CoupledState:
        _, piv, growth, housing, pad = self._split(x)
        defo = None if b.films[0].deformation is None else [f.deformation[0] for f in b.films]
        return CoupledState(eq, b, heat, defo, None if pad is None else [p[0] for p in pad],
                            growth, housing, piv, it, history[-1][0], history[-1][1],
                            history)


ANDERSON_FROM_K = 10.0  # plain relaxation until the temperatures change by less than this
_UM = 1e6  # lengths enter the state vector in micrometres, next to temperatures in kelvin


class _Anderson:
    """Anderson mixing (depth ``depth``) of a fixed-point iteration x <- G(x), damped by
    ``beta``: the THD map contracts slowly (viscosity falls as temperature rises, so plain
    substitution overshoots), and mixing the last few residuals removes that slow mode."""

    def __init__(self, beta: float, depth: int = 5):
        self.beta, self.depth = beta, depth
        self.X, self.F = [], []

    def step(self, x, gx, accelerate=True, limit=1.0):
        """Next iterate; ``limit`` scales down a plain (not accelerated) step."""
        f = gx - x
        if not accelerate:  # far from the solution the map is too nonlinear to extrapolate
            self.X, self.F = [], []
            return x + self.beta * limit * f
        self.X.append(x)
        self.F.append(f)
        self.X, self.F = self.X[-(self.depth + 1):], self.F[-(self.depth + 1):]
        if len(self.F) == 1:
            return x + self.beta * f
        dF = np.array([b - a for a, b in zip(self.F[:-1], self.F[1:])]).T
        dX = np.array([b - a for a, b in zip(self.X[:-1], self.X[1:])]).T
        gamma = np.linalg.lstsq(dF, f, rcond=1e-10)[0]
        return x - dX @ gamma + self.beta * (f - dF @ gamma)


def _film_deformation(grids, pad_def, radial_shift, journal_growth):
    """Film-thickness change (cells, faces, vertices) per pad: pad face displacement, the pad
    moved out along its pivot line by ``radial_shift`` (pivot + housing) and the journal
    grown by ``journal_growth``."""
    out = []
    for i, g in enumerate(grids):
        pv = g.pad.pivot_rad
        parts = []
        for k, th in enumerate((g.theta_c, g.f_theta, g.v_theta)):
            d = np.asarray(radial_shift)[i] * np.cos(th - pv) - journal_growth
            if pad_def is not None:
                d = d + pad_def[i][k]
            parts.append(d)
        out.append(tuple(parts))
    return out


def effective_clearance(grids, deformation) -> tuple[np.ndarray, np.ndarray]:
    """Per pad, the bearing and pad clearance [m] of the deformed profile: a least-squares
    fit ``h = Cp - (Cp - Cb) cos(theta - theta_p) + c sin(theta - theta_p)`` of the film of
    the centred journal and untilted pad, over all cells."""
    cb, cp = [], []
    for i, g in enumerate(grids):
        rel = g.theta_c - g.pad.pivot_rad
        h = g.h0_c + (0.0 if deformation is None else deformation[i])
        A = np.c_[np.ones_like(rel), np.cos(rel), np.sin(rel)]
        a, b, _ = np.linalg.lstsq(A, h, rcond=None)[0]
        cp.append(a)
        cb.append(a + b)
    return np.array(cb), np.array(cp)


def max_pad_temperature(fem: CondensedPad | None, grids, heat: BearingHeat, supply_C: float):
    """Hottest point of the pads [C] and where: (T, pad index, theta [deg], z [m])."""
    best = (-math.inf, 0, 0.0, 0.0)
    for i, (g, p) in enumerate(zip(grids, heat.pads)):
        face = p.pad_face_C.ravel()
        k = int(np.argmax(face))
        if face[k] > best[0]:
            best = (float(face[k]), i, math.degrees(g.theta_c[k]), float(g.z_c[k]))
        if fem is not None:
            T3 = fem.temperature_field(p.pad_heat_W.ravel(), supply_C)
            if T3.max() > best[0] + 1e-9:
                r, phi, z = fem.node_coordinates(int(np.argmax(T3)))
                best = (float(T3.max()), i, math.degrees(phi + g.pad.pivot_rad), float(z))
    return best

