"""Self-check of a static answer before it is reported: it must satisfy its own equations.

Newton's convergence test is scaled by a force reference that an absurd input (a viscosity of
1e30 Pa s, a load of 1e155 N) inflates until a wrong answer passes. Here each balance is
measured against the physical size of what it balances instead:

* **journal forces and moments**, where the journal is free: film force plus applied load,
  against the applied load (at light load at most 1000 loads: the film's own scale);
* **pad moments**, on every tilting pad (and the journal's, where it is free to misalign):
  the tilt moment [N m] against that load times the pivot radius, the pitch moment against it
  times half the pad length;
* **sumps** (with a supply network): each sump's inflow minus outflow [m3/s] against the
  flow through the sumps;
* **heat** (thermal physics): the viscous dissipation [W] against what the oil convects away
  plus what the pads and the journal take up; with a journal conducting into the shaft
  (``[thermal] journal = "conduction"``), also the journal's own balance: the films' heat
  into it against what it conducts away, ``G (T_j - T_env)``, both against the dissipation.

A failure raises ``SelfCheckError`` (exit 3) naming the balance and its error.
"""

from __future__ import annotations

import math

import numpy as np

from tpjb.errors import SelfCheckError
from tpjb.fullmodel.film.equilibrium import force_reference
from tpjb.fullmodel.film.geometry import N_JOURNAL

FORCE_TOL = 1e-2   # of the load
# of the load times the lever: a pad's moment is its load times the offset of its centre of
# pressure from the pivot, which an error in its tilt moves about ten times less than it
# changes the load it carries, so a tenth of FORCE_TOL is as strict on the tilt
MOMENT_TOL = 1e-3
ROUNDOFF = 1e-9    # of the forces the pads carry: no balance is closer (Newton's tol)
FLOW_TOL = 1e-3    # of the flow through the sumps
HEAT_TOL = 1e-3    # of the dissipation


def check_static(bearing, eq, applied, heat=None) -> None:
    """Raise ``SelfCheckError`` unless ``eq`` (an ``equilibrium.Equilibrium`` under the
    applied load vector ``applied`` [N, N m]) and ``heat`` (its ``thermal.BearingHeat`` or
    None) close every balance above."""
    _check_mechanics(bearing, eq, np.asarray(applied, float))
    if eq.sump_flows is not None:
        _check_sumps(eq.sump_flows)
    if heat is not None:
        _check_heat(heat)


def load_reference(bearing, applied) -> float:
    """The force [N] a balance is judged against: the applied load, or, at light or no load,
    the film's scale (``equilibrium.force_reference``) capped at 1000 loads."""
    W = math.hypot(*applied[:2])  # hypot: a load of 1e155 N does not overflow to inf
    fref = force_reference(bearing, applied)
    return min(fref, 1e3 * W) if W > 0 else fref


def _levers(bearing) -> np.ndarray:
    """The length [m] that turns the reference force into each coordinate's moment."""
    g = bearing.geometry
    half = g.length_m / 2
    lev = np.empty(bearing.n_coords)
    lev[:N_JOURNAL] = [1.0, 1.0, half, half]
    lev[N_JOURNAL::2] = [p.pivot_radius_m for p in g.pads]
    lev[N_JOURNAL + 1::2] = half
    return lev


def _name(bearing, i: int) -> str:
    if i < 2:
        return "journal force"
    if i < N_JOURNAL:
        return "journal moment"
    k, j = divmod(i - N_JOURNAL, 2)
    return f"pad {k + 1} {'pitch' if j else 'tilt'} moment"


def _check_mechanics(bearing, eq, applied) -> None:
    W = load_reference(bearing, applied)
    free = np.asarray(eq.free, int)
    total = np.asarray(eq.film_force, float) + applied
    # round-off floor: each pad's film force is summed from its cells, so a balance is never
    # closer than a small fraction of the forces the pads carry (what they carry at no load)
    pad = np.array([math.hypot(*s.generalized_force[:2]) for s in eq.films])
    carried = np.full(bearing.n_coords, pad.sum())
    carried[N_JOURNAL::2] = carried[N_JOURNAL + 1::2] = pad
    if {0, 1} <= set(free.tolist()):
        film = -np.asarray(eq.film_force[:2], float)
        err = math.hypot(*(film - applied[:2]))
        allowed = max(FORCE_TOL * W, ROUNDOFF * carried[0])
        if not err <= allowed:
            raise SelfCheckError(
                f"the solve ended on an answer that fails its own load balance: film force "
                f"[{film[0]:.4g}, {film[1]:.4g}] N against [{applied[0]:.4g}, {applied[1]:.4g}] N "
                f"applied (error {err:.3g} N, allowed {allowed:.3g} N); the inputs are "
                "beyond what the solver resolves (a viscosity or a load far from any bearing's)",
                err)
    rest = free[free >= 2]
    if rest.size:
        lev = _levers(bearing)[rest]
        allowed = np.maximum(MOMENT_TOL * W, ROUNDOFF * carried[rest]) * lev
        rel = np.abs(total[rest]) / allowed
        k = int(np.argmax(np.where(np.isnan(rel), np.inf, rel)))
        if not rel[k] <= 1.0:
            raise SelfCheckError(
                f"the solve ended on an answer that fails its own {_name(bearing, rest[k])} "
                f"balance: {total[rest[k]]:.4g} N m left over (allowed {allowed[k]:.3g} N m, "
                f"{MOMENT_TOL:g} of the load times the lever)", float(abs(total[rest[k]])))


def _check_sumps(f) -> None:
    through = float(np.sum(np.abs(f.orifice)) + np.sum(np.abs(f.from_pad)))
    net = np.abs(np.asarray(f.net, float))
    k = int(np.argmax(np.where(np.isnan(net), np.inf, net)))
    if not net[k] <= FLOW_TOL * through:
        raise SelfCheckError(
            f"the solve ended on an answer that fails its own mass balance at sump {k + 1}: "
            f"{net[k]:.3g} m3/s in excess of {through:.3g} m3/s through the sumps "
            f"(allowed {FLOW_TOL:g} of it)", float(net[k]))


def _check_heat(h) -> None:
    out = h.convected_W + h.pad_heat_W + h.journal_heat_W
    err = abs(h.dissipation_W - out)
    if not err <= HEAT_TOL * abs(h.dissipation_W):
        raise SelfCheckError(
            f"the solve ended on an answer that fails its own heat balance: {h.dissipation_W:.4g} "
            f"W dissipated against {out:.4g} W carried away by the oil, the pads and the journal "
            f"(allowed {HEAT_TOL:g} of the dissipation)", err)
    if h.journal_loss_W is not None:
        err = abs(h.journal_heat_W - h.journal_loss_W)
        if not err <= HEAT_TOL * abs(h.dissipation_W):
            raise SelfCheckError(
                f"the solve ended on an answer that fails the journal's heat balance: "
                f"{h.journal_heat_W:.4g} W from the films against {h.journal_loss_W:.4g} W "
                f"conducted into the shaft (allowed {HEAT_TOL:g} of the {h.dissipation_W:.4g} W "
                f"dissipated)", err)
