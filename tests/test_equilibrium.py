"""Static equilibrium: symmetry, robustness over Sommerfeld numbers, failures reported."""

import numpy as np
import pytest
from conftest import case_dict

from tpjb.fullmodel import EquilibriumError, make_case, solve_at_position, solve_static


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
