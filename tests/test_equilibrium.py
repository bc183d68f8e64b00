"""Static equilibrium: symmetry, robustness over Sommerfeld numbers, failures reported."""

import math

import numpy as np
import pytest
from conftest import case_dict

from tpjb.errors import EquilibriumError
from tpjb.fullmodel import make_case, solve_at_position, solve_static
from tpjb.fullmodel.film.equilibrium import initial_tilts
from tpjb.fullmodel.static import build_bearing


def _sommerfeld_load(d, S):
    c = make_case(d)
    g = c.geometry
    return (c.viscosity * c.operating.speed_rpm / 60 * g.length_m * 2 * g.radius_m
            * (g.radius_m / g.clearance_m) ** 2 / S)


def test_load_between_pivots_is_symmetric():
    res = solve_static(make_case(case_dict(bearing={"load_on": "between"})))
    x, y = res.journal_position_m
    assert abs(x) < 1e-6 * 7e-5 and y < 0
    K = np.array(res.stiffness_N_m)
    assert max(abs(K[0, 1]), abs(K[1, 0])) < 0.01 * min(K[0, 0], K[1, 1])
    # pads mirrored about the vertical (pivot angle a <-> 180 - a) carry the same peak pressure
    pivots = np.array([p.pivot_deg for p in res.pads])
    for i, a in enumerate(pivots):
        mirror = np.argmin(np.abs((180.0 - a - pivots + 180.0) % 360.0 - 180.0))
        assert res.pads[i].max_pressure_Pa == pytest.approx(res.pads[mirror].max_pressure_Pa,
                                                            rel=1e-5)


def test_film_balances_the_load():
    d = case_dict(operating={"load_N": [300.0, -2200.0]})
    res = solve_static(make_case(d))
    at = solve_at_position(make_case(d), res.journal_position_m)
    np.testing.assert_allclose(at.load_N, [300.0, -2200.0], rtol=1e-6)
    np.testing.assert_allclose(at.pad_tilt_rad, res.pad_tilt_rad, rtol=1e-5, atol=1e-9)


@pytest.mark.parametrize("load_on", ["pivot", "between"])
@pytest.mark.parametrize("S", [0.01, 0.1, 1.0, 10.0])
def test_tilting_pad_cold_start_over_sommerfeld_range(load_on, S):
    d = case_dict(bearing={"load_on": load_on}, solver={"min_film_m": 0.0})
    d["operating"]["load_N"] = [0.0, -_sommerfeld_load(d, S)]
    res = solve_static(make_case(d))
    assert res.residual < 1e-4
    at = solve_at_position(make_case(d), res.journal_position_m)
    # the load held at that position, pads re-balanced, agrees to the reported residual
    assert np.hypot(*at.load_N) == pytest.approx(-d["operating"]["load_N"][1],
                                                 rel=max(1e-5, 20 * res.residual))
    assert 0 < res.min_film_thickness_m < 7e-5


@pytest.mark.parametrize("eps", [0.3, 0.7, 0.95])
def test_plain_bearing_reaches_high_eccentricity(eps):
    """Grooved plain bearing, JFO: the load that a position needs is found back from cold."""
    base = {"bearing": {"kind": "plain", "journal_radius_m": 0.05, "length_m": 0.05,
                        "bearing_clearance_m": 5e-5},
            "lubricant": {"viscosity_Pa_s": 0.02, "density_kg_m3": 870.0},
            "operating": {"speed_rpm": 3000.0}, "solver": {"min_film_m": 0.0}}
    at = solve_at_position(make_case(base), (0.3 * eps * 5e-5, -np.sqrt(0.91) * eps * 5e-5))
    res = solve_static(make_case(case_dict(base, operating={"load_N": at.load_N})))
    assert res.eccentricity_ratio == pytest.approx(eps, rel=1e-4)


@pytest.mark.parametrize("load", [2.0e7, 1.0e8])
def test_overload_is_reported_not_returned(load):
    d = case_dict(operating={"load_N": [0.0, -load]})
    with pytest.raises(EquilibriumError, match="min_film_m|residual"):
        solve_static(make_case(d))


def test_position_outside_clearance_is_reported():
    with pytest.raises(EquilibriumError, match="outside the film"):
        solve_at_position(make_case(case_dict()), (0.0, -2e-4))


def test_misalignment_dofs_under_zero_and_applied_moment():
    """Zero moment: the aligned solution (axial symmetry). An applied moment tilts the
    journal against it, with a positive definite angular stiffness."""
    aligned = solve_static(make_case(case_dict()))
    d = case_dict(bearing={"pivot": "spherical"}, operating={"moment_Nm": [0.0, 0.0]})
    res = solve_static(make_case(d))
    assert np.abs(res.misalignment_rad).max() < 1e-12
    np.testing.assert_allclose(res.journal_position_m, aligned.journal_position_m, rtol=1e-6,
                               atol=1e-12)
    K = np.array(res.stiffness_N_m)
    assert K.shape == (4, 4)
    np.testing.assert_allclose(K[:2, :2], aligned.stiffness_N_m, rtol=0.05)
    moment = [0.5, 0.0]
    tilted = solve_static(make_case(case_dict(d, operating={"moment_Nm": moment})))
    np.testing.assert_allclose(tilted.moment_Nm, moment, rtol=1e-4, atol=1e-3)
    assert np.linalg.eigvalsh(0.5 * (K[2:, 2:] + K[2:, 2:].T)).min() > 0
    # small moment, linear response: phi ~ K^-1 M with the quasi-static (Omega -> 0) K
    K0 = np.array(solve_static(make_case(case_dict(d, solver={"whirl_ratio": 1e-6}))).stiffness_N_m)
    phi = np.linalg.solve(K0, [0.0, 0.0] + moment)[2:]
    np.testing.assert_allclose(tilted.misalignment_rad, phi, rtol=0.05, atol=0.05 * np.abs(phi).max())


# Zero preload (pad clearance = bearing clearance 124 um) on a coarse mesh: a pad the journal
# moves away from has no tilt at which a loaded film balances its moment, so it unloads.
ZERO_PRELOAD = {"preload": 0.0, "bearing_clearance_m": 1.24e-4}
COARSE = {"n_theta": 20, "n_z": 8}


def _zero_preload(cavitation, **sections):
    d = case_dict(bearing=ZERO_PRELOAD, solver={**COARSE, "cavitation": cavitation})
    return case_dict(d, **sections)


def _held(e, angle_deg, clearance=1.24e-4):
    """Journal position [m] at eccentricity ratio ``e``, ``angle_deg`` from the bottom pivot
    (36: between two pivots)."""
    a = math.radians(angle_deg - 90.0)
    return np.array([e * clearance * math.cos(a), e * clearance * math.sin(a)])


def _tilt_moments(bearing, coords, i):
    """Pad ``i``'s tilt moment [N m] at tilts across its whole range clear of the journal,
    where its film carries pressure."""
    g = bearing.geometry
    film, s = bearing.films[i], g.clearance_m / g.pads[i].pivot_radius_m
    out = []
    for u in np.linspace(-6.0, 6.0, 61):
        q = bearing.pad_coords(coords, i)
        q[4] += u * s
        if film.grid.min_film(q) > 0:
            sol = film.solve(q)
            if sol.max_pressure_Pa > 0:
                out.append(sol.generalized_force[4])
    return np.array(out)


def _assert_pads_balanced(res, rel=1e-9):
    """Loaded pads' moments vanish against load x pivot radius; unloaded ones carry nothing."""
    W = math.hypot(*res.load_N)
    lever = res.bearing.geometry.pads[0].pivot_radius_m
    idle = res.equilibrium.unloaded
    assert idle
    for i, pad in enumerate(res.pads):
        assert abs(pad.tilt_moment_Nm) <= rel * W * lever
        assert (pad.max_pressure_Pa == 0.0) == (i in idle)


@pytest.mark.parametrize("cavitation", ["reynolds", "jfo"])
def test_zero_preload_held_journal_converges(cavitation):
    """Every held position converges (Reynolds once stopped at 'no descent step' between
    pivots from e = 0.3 on, JFO at max_iter at one position of the default mesh): the pads
    the journal moved away from carry nothing, the others balance; the free journal under the
    load found comes back to the position (round trips on the positions that failed)."""
    d = _zero_preload(cavitation)
    case = make_case(d)
    for e in (0.1, 0.3, 0.5, 0.7, 0.9):
        for angle in (0.0, 36.0):
            at = solve_at_position(case, _held(e, angle))
            _assert_pads_balanced(at)
            # the pads facing away: the two either side of the gap opposite a pivot (0), or
            # the pad opposite a gap and its neighbours (36)
            assert len(at.equilibrium.unloaded) == (2 if angle == 0 else 3)
    for e, angle in ((0.3, 36.0), (0.7, 36.0)):
        at = solve_at_position(case, _held(e, angle))
        res = solve_static(make_case(case_dict(d, operating={"load_N": at.load_N})))
        assert np.hypot(*(np.array(res.journal_position_m) - _held(e, angle))) < 1e-3 * 1.24e-4


def test_unloaded_pad_has_no_loaded_equilibrium():
    """Each pad reported unloaded has a tilt moment of one sign wherever its film carries
    pressure: the search missed no root."""
    at = solve_at_position(make_case(_zero_preload("reynolds")), _held(0.7, 36.0))
    coords = at.equilibrium.coords
    for i in at.equilibrium.unloaded:
        M = _tilt_moments(at.bearing, coords, i)
        assert M.size > 10 and (np.all(M < 0) or np.all(M > 0))


def test_pad_without_equilibrium_is_named():
    """A sump pressure above the cavitation pressure keeps pressure at the edges of a
    diverging film, so a pad never unloads: here the top pad's moment keeps one sign until
    its edge touches the journal, and the failure names it."""
    d = _zero_preload("reynolds", operating={"sump_pressure_Pa": 1e5})
    case = make_case(d)
    with pytest.raises(EquilibriumError, match=r"pad 3: its tilt moment turns it onto the "
                                               r"journal \(scaled moment \d"):
        solve_at_position(case, _held(0.3, 0.0))
    bearing = build_bearing(case)
    coords = np.zeros(bearing.n_coords)
    coords[:2] = _held(0.3, 0.0)
    M = _tilt_moments(bearing, initial_tilts(bearing, coords), 2)
    assert M.size > 10 and np.all(M < 0)


def test_free_journal_with_unloaded_pads():
    """Light load between pivots, JFO: the three upper pads unload and Newton, chasing their
    moments, once stalled (load continuation then failed; on a 90 x 36 mesh it ran out of its
    time budget). The answer balances the load and the loaded pads exactly, and holding the
    journal there gives the load back."""
    d = _zero_preload("jfo", bearing={"load_on": "between"},
                      operating={"load_N": [0.0, -300.0], "speed_rpm": 3000.0})
    res = solve_static(make_case(d))
    assert res.equilibrium.unloaded == (1, 2, 3)
    assert any(w.startswith("pads 2, 3, 4 carry no film pressure") for w in res.warnings)
    _assert_pads_balanced(res)
    np.testing.assert_allclose(res.load_N, [0.0, -300.0], atol=1e-6)
    at = solve_at_position(make_case(d), res.journal_position_m)
    np.testing.assert_allclose(at.load_N, [0.0, -300.0], atol=1e-6)
    np.testing.assert_allclose(at.pad_tilt_rad, res.pad_tilt_rad, atol=1e-9)
