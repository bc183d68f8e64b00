"""Bearing heat balance at frozen films: pad film energy, sump mixing, pads and journal.

Given the converged films of every pad (flows, dissipation, film fractions), one linear solve
gives all the temperatures together. Each pad's film and pad-face temperatures are affine in
the temperatures of its two sumps, of the journal and of the supply (``energy.pad_responses``).
Those few unknowns then follow from one small linear system:

* sump mixing (eq 5.7) at every sump. With a supply network the fresh oil is the orifice
  flow; with a fixed sump pressure it is what the films draw beyond the hot oil they receive.
* the journal surface temperature ``T_j`` (uniform: the journal turns much faster than heat
  diffuses). It is either given, or set so that the journal's net heat exchange with the films
  is zero ("adiabatic", the usual THD assumption), or equal to what the shaft conducts away,
  ``G (T_j - T_env)`` (``journal_heat``: the rotor fraction's conductance G [W/K]).

Temperatures in C, heat in W, flows in m3/s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tpjb.fullmodel.film.reynolds import PadSolution
from tpjb.fullmodel.film.supply import SumpFlows, upstream_pads
from .film_energy import N_PARAMS, OilHeat, PadEnergy


@dataclass
class PadHeat:
    """Thermal state of one pad (arrays over the film cells, (n_theta, n_z))."""

    film_C: np.ndarray
    pad_face_C: np.ndarray
    pad_heat_W: np.ndarray       # into the pad through each cell
    journal_heat_W: np.ndarray   # into the journal through each cell
    dissipation_W: np.ndarray
    inlet_C: float               # the feeding sump
    outlet_C: float              # flow-weighted over the trailing edge (inlet if none leaves)
    convected_W: float           # rho cp (sum Q T out - sum Q T in) over the pad's edges
    layers_C: np.ndarray | None = None  # a layered film's (n_theta, n_z, L), journal side first


@dataclass
class BearingHeat:
    pads: list[PadHeat]
    sump_C: np.ndarray
    journal_C: float
    fresh_flow_m3_s: np.ndarray  # supply oil entering each sump
    # conducted by the shaft to the environment, G (T_j - T_env) [W]; None without that path
    journal_loss_W: float | None = None

    @property
    def dissipation_W(self) -> float:
        return float(sum(p.dissipation_W.sum() for p in self.pads))

    @property
    def convected_W(self) -> float:
        return float(sum(p.convected_W for p in self.pads))

    @property
    def pad_heat_W(self) -> float:
        return float(sum(p.pad_heat_W.sum() for p in self.pads))

    @property
    def journal_heat_W(self) -> float:
        return float(sum(p.journal_heat_W.sum() for p in self.pads))


def solve_heat(energies: list[PadEnergy], sols: list[PadSolution], oil: OilHeat, geometry,
               supply_C: float, pads=None, journal_C: float | None = None,
               sump_flows: SumpFlows | None = None, pad_offsets: list | None = None,
               journal_capacity: tuple[float, float] | None = None,
               journal_loss: tuple[float, float] | None = None) -> BearingHeat:
    """Temperatures of films, pads, sumps and journal at the given films.

    ``pads``: per pad, the factors of its thermal influence (``energy.thermal_factors``) or
    None for an adiabatic pad face. ``journal_C``: a fixed journal temperature, or None for an
    adiabatic journal. ``sump_flows``: the supply network's flows (orifice = fresh oil).
    ``journal_loss = (G [W/K], T_env [C])``, with ``journal_C`` None: the journal conducts
    ``G (T_j - T_env)`` into the shaft (``journal_heat``), so the films' net heat into it is
    that instead of zero.

    A step of a thermal transient (``thermal_transient``, implicit Euler) adds the solids'
    stored heat: ``pad_offsets`` (per pad, (n_cells,) [K], see ``energy.pad_responses``) and,
    for a journal that is not held, ``journal_capacity = (C_j / dt [W/K], T_j before the step
    [C])``, so that the films' net heat into the journal is ``C_j (T_j - T_j,old) / dt`` (plus
    its conduction ``G (T_j - T_env)``).

    A film resolved across its thickness (``film_layers``, ``film_modes``) is assembled on
    the cross-film profile its solution carries (``PadSolution.profile``).
    """
    n = len(sols)
    pads = pads or [None] * n
    periodic = any(e.grid.pad.periodic for e in energies)
    systems = [e.assemble(s, oil) for e, s in zip(energies, sols)]
    resp = type(energies[0]).responses(energies, systems, pads, pad_offsets)
    up = upstream_pads(geometry)
    down = np.empty(n, int)
    down[up] = np.arange(n)  # sump at each pad's trailing edge
    # unknowns u = [T_sump (n), T_j]; pad i sees theta_i = P_i u + c_i
    m = n + 1
    P = np.zeros((n, N_PARAMS, m))
    c = np.zeros((n, N_PARAMS))
    for i in range(n):
        c[i, 0] = 1.0
        c[i, 4] = supply_C
        if not periodic:
            P[i, 1, i] = 1.0
            P[i, 2, down[i]] = 1.0
        P[i, 3, n] = 1.0
    M = np.zeros((m, m))
    r = np.zeros(m)
    fresh = np.zeros(n)
    for s in range(n) if not periodic else ():
        j, k = up[s], s  # pad draining into sump s, pad fed by it
        hot = ((j, systems[j].outflow[2]), (k, systems[k].outflow[1]))
        q_hot = sum(float(f.sum()) for _, (_, f) in hot)
        drawn = float(systems[k].inflow[1][1].sum() + systems[j].inflow[2][1].sum())
        fresh[s] = (max(float(sump_flows.orifice[s]), 0.0) if sump_flows is not None
                    else max(drawn - q_hot, 0.0))
        total = fresh[s] + q_hot
        if total <= 0:  # nothing enters: the sump holds supply oil
            M[s, s], r[s] = 1.0, supply_C
            continue
        # total T_s - sum_f Q_f T_f(u) = fresh T_supply
        M[s, s] += total
        r[s] += fresh[s] * supply_C
        for i, kind in ((j, 2), (k, 1)):
            row = resp[i].outflow_heat(kind)  # (N_PARAMS,)
            M[s] -= row @ P[i]
            r[s] += row @ c[i]
    if journal_C is None:
        for i, R in enumerate(resp):
            row = R.journal_heat()  # affine in theta_i
            M[n] += row @ P[i]
            r[n] -= row @ c[i]
        if journal_capacity is not None:
            rate, old = journal_capacity
            M[n, n] -= rate
            r[n] -= rate * old
        if journal_loss is not None:
            cond, env = journal_loss
            M[n, n] -= cond
            r[n] -= cond * env
    else:
        M[n, n], r[n] = 1.0, journal_C
    if periodic:
        for s in range(n):
            M[s, s], r[s] = 1.0, supply_C
    u = np.linalg.solve(M, r)
    heats = []
    for i, (R, sy, sol) in enumerate(zip(resp, systems, sols)):
        theta = P[i] @ u + c[i]
        film, pad = R.evaluate(theta)
        qp, qj = R.wall_heat(theta)
        flows = sy.outflow[2][1]
        Tin = theta[1] if not periodic else supply_C
        outlet = float(R.outflow_heat(2) @ theta / flows.sum()) if flows.sum() > 0 else Tin
        out = sum(float(R.outflow_heat(kd) @ theta) for kd in sy.outflow)
        edge_T = {1: theta[1], 2: theta[2], 3: supply_C, 4: supply_C}
        inn = sum(float(f.sum()) * edge_T[k] for k, (_, f) in sy.inflow.items())
        shape = sol.pressure_Pa.shape
        layers = getattr(R, "layers", None)
        heats.append(PadHeat(film.reshape(shape), pad.reshape(shape), qp.reshape(shape),
                            qj.reshape(shape), sol.dissipation_W.reshape(shape), float(Tin), outlet,
                            oil.rho_cp * (out - inn),
                            None if layers is None else (layers @ theta).reshape(*shape, -1)))
    loss = None
    if journal_loss is not None and journal_C is None:
        loss = float(journal_loss[0] * (u[n] - journal_loss[1]))
    return BearingHeat(heats, u[:n], float(u[n]), fresh, loss)
