"""An answer is reported only if it satisfies its own equations (``fullmodel.selfcheck``).

Converged answers of the bundled cases close their balances to round-off (conservation of
force, moment, mass and energy); a state moved off equilibrium by a small physical change
(a pad tilted further, a sump pressure raised, heat left unaccounted) is refused, and the
message names the balance it fails.
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from tpjb.errors import SelfCheckError
from tpjb.fullmodel.config import load_case, make_case
from tpjb.fullmodel.film.geometry import N_JOURNAL
from tpjb.fullmodel.film.supply import SumpNetwork
from tpjb.fullmodel.selfcheck import check_static
from tpjb.fullmodel.static import solve_static
from tpjb.schema import read_toml

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.fixture(scope="module")
def rig():
    case = load_case(EXAMPLES / "test_rig_5pad_lop.toml")
    return case, solve_static(case)


@pytest.fixture(scope="module")
def step1():
    case = load_case(EXAMPLES / "gejb200m05_step1.toml")
    return case, solve_static(case)


def _applied(case, bearing):
    a = np.zeros(bearing.n_coords)
    a[:2] = case.operating.load_N
    return a


def _restated(case, bearing, eq, coords, p=None):
    """The equilibrium record of the films at ``coords`` (and sump states ``p``), unsolved."""
    if eq.sump_state is None:
        sols = bearing.solve_films(coords, [f.full for f in eq.films])
        flows, p = None, None
    else:
        net = SumpNetwork(bearing, case.supply)
        p = eq.sump_state if p is None else p
        sols = bearing.solve_films(coords, [f.full for f in eq.films], edges=net.edges(p)[0])
        flows = net.flows(sols, p, case.supply.supply_pressure_Pa)
    return dataclasses.replace(eq, coords=coords, films=sols, film_force=bearing.forces(sols),
                               sump_state=p, sump_flows=flows)


def test_converged_answers_close_every_balance_to_round_off(rig, step1):
    for case, r in (rig, step1):
        b, eq = r.bearing, r.equilibrium
        ap = _applied(case, b)
        check_static(b, eq, ap)  # passes
        lever = np.r_[1.0, 1.0, [p.pivot_radius_m for p in case.geometry.pads]]
        idx = np.r_[0, 1, N_JOURNAL + 2 * np.arange(len(case.geometry.pads))]
        res = np.abs(eq.film_force + ap)[idx] / (np.hypot(*ap[:2]) * lever)
        assert res.max() < 1e-9
    f = step1[1].equilibrium.sump_flows
    assert np.abs(f.net).max() < 1e-9 * f.orifice.sum()
    # mass: what the orifices supply leaves through the sump seals and the pads' sides (JFO)
    assert f.orifice.sum() == pytest.approx(f.leakage.sum() + step1[1].flow_side_m3_s, rel=1e-9)


def test_an_unloaded_bearing_balances_to_the_round_off_of_its_pads_forces():
    """At no load (or 1e-300 N) the pads still carry their preload; the balance closes to
    round-off of those forces, and the symmetric load-on-pivot bearing keeps its journal at
    the centre."""
    for load in (0.0, -1e-300):
        data = read_toml(EXAMPLES / "test_rig_5pad_lop.toml", "case")
        data["operating"]["load_N"] = [0.0, load]
        r = solve_static(make_case(data))
        assert r.eccentricity_ratio < 1e-6


def test_a_pad_off_its_moment_balance_is_refused_by_name(rig):
    case, r = rig
    b, eq = r.bearing, r.equilibrium
    x = eq.coords.copy()
    x[N_JOURNAL + 2 * 2] *= 1.01  # pad 3 tilted 1 % further than its equilibrium
    # the journal held where it is (as solve_at_position holds it): only the pads' moments count
    moved = dataclasses.replace(_restated(case, b, eq, x), free=eq.free[eq.free >= N_JOURNAL])
    with pytest.raises(SelfCheckError, match=r"fails its own pad 3 tilt moment balance: .* N m "
                                             r"left over \(allowed .* N m, 0.001 of the load "
                                             r"times the lever\)"):
        check_static(b, moved, _applied(case, b))


def test_a_journal_off_its_load_balance_is_refused(rig):
    case, r = rig
    b, eq = r.bearing, r.equilibrium
    x = eq.coords.copy()
    x[1] *= 1.1  # the journal 10 % further down than its equilibrium
    with pytest.raises(SelfCheckError, match=r"fails its own load balance: film force \["):
        check_static(b, _restated(case, b, eq, x), _applied(case, b))


def test_a_sump_off_its_mass_balance_is_refused_by_name(step1):
    case, r = step1
    b, eq = r.bearing, r.equilibrium
    p = eq.sump_state.copy()
    p[1] *= 1.05  # sump 2's pressure 5 % above its balance
    with pytest.raises(SelfCheckError, match=r"mass balance at sump 2: .* m3/s in excess"):
        check_static(b, dataclasses.replace(eq, sump_flows=_restated(case, b, eq, eq.coords, p).sump_flows),
                     _applied(case, b))


def test_heat_left_unaccounted_is_refused():
    data = read_toml(EXAMPLES / "test_rig_tehd.toml", "case")
    data["model"]["physics"] = "thd"
    data["solver"].update(n_theta=16, n_z=6)
    case = make_case(data)
    r = solve_static(case)
    h = r.coupled.heat
    assert h.dissipation_W == pytest.approx(h.convected_W + h.pad_heat_W + h.journal_heat_W,
                                            rel=1e-9)
    b, eq = r.bearing, r.equilibrium
    check_static(b, eq, _applied(case, b), h)
    # pad 1's outlet oil 1 % cooler than solved: 1 % of its convected heat unaccounted
    pads = list(h.pads)
    pads[0] = dataclasses.replace(pads[0], convected_W=0.99 * pads[0].convected_W)
    with pytest.raises(SelfCheckError, match=r"fails its own heat balance: .* W dissipated "
                                             r"against .* W carried away"):
        check_static(b, eq, _applied(case, b), dataclasses.replace(h, pads=pads))
