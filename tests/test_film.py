"""Film-level physics: mass conservation, mesh convergence, exact linearisation, scaling."""

import numpy as np
import pytest
from conftest import case_dict

from tpjb.fullmodel import make_case, solve_at_position, solve_static
from tpjb.fullmodel.film.geometry import build_geometry
from tpjb.fullmodel.film.reynolds import FilmConditions, PadFilm, PadGrid
from tpjb.fullmodel.film.turbulence import TurbulenceModel


RIG_PAD = build_geometry("tilting_pad", 0.07, 0.056, 7e-5, n_pads=5, pad_clearance=7e-5 / 0.56,
                         pad_arc=np.radians(56.3), pad_thickness=0.019).pads[0]


def rig_grid(n_theta, n_z):
    """The first pad of the 5-pad test-rig bearing (R 70 mm, L 56 mm, Cb 70 um)."""
    return PadGrid(RIG_PAD, 0.07, 0.056, 7e-5, n_theta, n_z)


def test_jfo_conserves_mass_per_pad_and_swift_stieber_does_not():
    lobed = {"kind": "fixed_pad", "n_pads": 3, "pad_arc_deg": 100.0, "preload": 0.5,
             "load_on": "between"}
    res = solve_static(make_case(case_dict(bearing=lobed)))
    assert sum((~s.full).sum() for s in res.equilibrium.films) > 50  # the films do cavitate
    for s in res.equilibrium.films:
        assert abs(s.mass_imbalance_m3_s) < 1e-6 * s.flow_in_m3_s
    res = solve_static(make_case(case_dict(bearing=lobed, solver={"cavitation": "reynolds"})))
    assert max(abs(s.mass_imbalance_m3_s) / s.flow_in_m3_s for s in res.equilibrium.films) > 1e-3


def test_jfo_conserves_mass_in_a_grooved_plain_bearing_with_reformation():
    case = make_case({
        "bearing": {"kind": "plain", "journal_radius_m": 0.05, "length_m": 0.04,
                    "bearing_clearance_m": 5e-5, "groove_angle_deg": 90.0},
        "lubricant": {"grade": "ISO VG32"},
        "operating": {"speed_rpm": 3000.0, "load_N": [0.0, -4000.0], "temperature_C": 50.0}})
    s = solve_static(case).equilibrium.films[0]
    frac = s.film_fraction
    assert frac.min() < 0.5 and (~s.full).sum() > 10
    assert abs(s.mass_imbalance_m3_s) < 1e-6 * s.flow_in_m3_s


@pytest.mark.parametrize("kind", ["tilting_pad", "plain"])
def test_default_mesh_within_half_percent_of_refined_load(kind):
    if kind == "plain":
        base = {"bearing": {"kind": "plain", "journal_radius_m": 0.05, "length_m": 0.05,
                            "bearing_clearance_m": 5e-5},
                "lubricant": {"grade": "ISO VG46"},
                "operating": {"speed_rpm": 3000.0}}
        fine = {"n_theta": 480, "n_z": 48}
    else:
        base, fine = case_dict(), {"n_theta": 120, "n_z": 48}
    pos = (0.0, -0.5 * 5e-5) if kind == "plain" else (0.0, -0.3 * 7e-5)
    coarse = solve_at_position(make_case(case_dict(base)), pos)
    ref = solve_at_position(make_case(case_dict(base, solver=fine)), pos)
    W, Wref = np.hypot(*coarse.load_N), np.hypot(*ref.load_N)
    assert abs(W / Wref - 1) < 0.005


@pytest.mark.parametrize("theta_in", [1.0, 0.8])
def test_load_converges_at_second_order(theta_in):
    """Halving the cells cuts the load error at least about four times (observed order), for
    a flooded pad and for a starved leading edge (inlet oil fraction 0.8, the front within
    the first cell: 2.14 measured, 0.25 while the wall flux subtracted the backflow from the
    starved inflow). The starved pad never takes more oil than the sump offers, and mass is
    conserved."""
    q = np.array([0.0, -3e-5, 0, 0, 4e-4, 0])
    F = []
    for n in (1, 2, 4):
        film = PadFilm(rig_grid(15 * n, 6 * n), FilmConditions(0.02, 800.0))
        s = film.solve(q, edges=(0.0, 0.0, theta_in))
        offered = theta_in * film.S * np.sum((s._lin[3])[film._lead])  # x Couette inflow
        assert s.flow_in_m3_s <= offered * (1 + 1e-12)
        assert abs(s.mass_imbalance_m3_s) < 1e-9 * s.flow_in_m3_s
        F.append(s.generalized_force[1])
    order = np.log2((F[0] - F[1]) / (F[1] - F[2]))
    assert 1.8 < order < 3.0


def test_inlet_flow_is_continuous_as_a_sump_drains():
    """theta_in -> 1 at the cavitation pressure joins the flooded wall (Dirichlet) law."""
    film = PadFilm(rig_grid(30, 12), FilmConditions(0.02, 800.0))
    q = np.array([0.0, -3e-5, 0, 0, 4e-4, 0])
    flooded, nearly = film.solve(q), film.solve(q, edges=(0.0, 0.0, 1.0 - 1e-9))
    assert abs(nearly.flow_in_m3_s / flooded.flow_in_m3_s - 1) < 1e-8
    assert abs(nearly.generalized_force[1] / flooded.generalized_force[1] - 1) < 1e-8


def _outputs(s):
    return np.r_[s.generalized_force, s.flow_in_m3_s, s.flow_out_m3_s, s.flow_left_m3_s,
                 s.flow_right_m3_s, s.storage_m3_s]


def _assert_coordinate_tangent(film, x, s):
    """The tangent's coordinate columns against central differences at a fixed cavitation
    set."""
    T = film.tangent(s)[:, :6]
    fd = np.zeros_like(T)
    for k, h in enumerate(np.array([7e-5, 7e-5, 2e-3, 2e-3, 7e-4, 2e-3]) * 1e-6):
        d = np.zeros(6)
        d[k] = h
        fd[:, k] = (_outputs(film.solve(x + d, full0=s.full))
                    - _outputs(film.solve(x - d, full0=s.full))) / (2 * h)
    for row in range(10):
        np.testing.assert_allclose(T[row], fd[row], rtol=1e-5, atol=1e-6 * np.abs(fd[row]).max())


@pytest.mark.parametrize("cavitation", ["jfo", "reynolds"])
def test_film_tangent_matches_finite_differences(cavitation):
    """Forces and edge flows vs coordinates, their rates, the sump (edge) pressures and the
    inlet oil fraction of a starved leading edge."""
    film = PadFilm(rig_grid(30, 12),
                   FilmConditions(0.02, 800.0, cavitation=cavitation))
    x = np.r_[1e-5, -3e-5, 2e-4, -1e-4, 1e-4, 3e-4, 1e-3, -2e-3, 1e-2, 0.0, 5e-3, 1e-2, 4e4, 2e4, 0.9]
    s = film.solve(x[:6], x[6:12], edges=x[12:])
    assert 0 < np.count_nonzero(~s.full) < s.full.size  # both regimes are exercised
    T = film.tangent(s)
    steps = np.r_[np.array([7e-5, 7e-5, 2e-3, 2e-3, 7e-4, 2e-3]) * 1e-6, np.full(6, 1e-6), 1.0, 1.0,
                  1e-6]
    fd = np.zeros_like(T)
    for k in range(15):
        d = np.zeros(15)
        d[k] = steps[k]
        plus = film.solve((x + d)[:6], (x + d)[6:12], full0=s.full, edges=(x + d)[12:])
        minus = film.solve((x - d)[:6], (x - d)[6:12], full0=s.full, edges=(x - d)[12:])
        fd[:, k] = (_outputs(plus) - _outputs(minus)) / (2 * steps[k])
    for row in range(11):
        np.testing.assert_allclose(T[row], fd[row], rtol=1e-5, atol=1e-6 * np.abs(fd[row]).max())


def test_film_tangent_exact_with_a_viscosity_field_and_turbulence():
    """The Newton tangent stays exact when the viscosity varies cell by cell (a thermal
    solve) and the Poiseuille factors depend on the local Reynolds number (in the blend)."""
    grid = rig_grid(30, 12)
    turb = TurbulenceModel("ng_pan", re_lo=200.0, re_hi=2000.0)
    mu = 0.004 * np.exp(-0.5 * (grid.theta_c - grid.theta_c.min()) / RIG_PAD.arc_rad
                        + 20 * grid.z_c**2)
    film = PadFilm(grid, FilmConditions(0.004, 2000.0, density_kg_m3=860.0, turbulence=turb),
                   viscosity=mu)
    x = np.r_[1e-5, -3e-5, 0, 0, 1e-4, 0]
    s = film.solve(x)
    re = 860.0 * 2000.0 * 0.07 * s.film_thickness_m.ravel() / mu
    assert re.min() > 200 and re.max() < 2000  # inside the transition band
    _assert_coordinate_tangent(film, x, s)


def test_turbulent_film_carries_more_load_and_laminar_below_transition_is_unchanged():
    grid = rig_grid(30, 12)
    x = np.r_[0.0, -3e-5, 0, 0, 1e-4, 0]
    lam = PadFilm(grid, FilmConditions(0.004, 2000.0)).solve(x)
    below = PadFilm(grid, FilmConditions(0.004, 2000.0, turbulence=TurbulenceModel(
        "ng_pan", re_lo=5e3, re_hi=1e4))).solve(x)
    turb = PadFilm(grid, FilmConditions(0.004, 2000.0, turbulence=TurbulenceModel(
        "ng_pan", re_lo=100.0, re_hi=200.0))).solve(x)
    assert np.array_equal(below.pressure_Pa, lam.pressure_Pa)
    # turbulence stiffens the Poiseuille flow (G < 1): higher pressure, more friction
    assert turb.generalized_force[1] > 1.05 * lam.generalized_force[1] > 0
    assert turb.power_loss_W > 1.5 * lam.power_loss_W


def test_load_proportional_to_viscosity_times_speed():
    base = case_dict(lubricant={"viscosity_Pa_s": 0.02, "density_kg_m3": 860.0})
    del base["lubricant"]["nu40_cSt"], base["lubricant"]["nu100_cSt"]
    pos = (0.0, -0.3 * 7e-5)
    W0 = np.array(solve_at_position(make_case(base), pos).load_N)
    mu2 = case_dict(base, lubricant={"viscosity_Pa_s": 0.04})
    rpm3 = case_dict(base, operating={"speed_rpm": 24000.0})
    tol = dict(rtol=1e-7, atol=1e-7 * np.abs(W0).max())
    np.testing.assert_allclose(solve_at_position(make_case(mu2), pos).load_N, 2 * W0, **tol)
    np.testing.assert_allclose(solve_at_position(make_case(rpm3), pos).load_N, 3 * W0, **tol)


def test_generalised_reynolds_scales_as_its_closed_form():
    """A viscosity that varies across the film the same way in every cell (journal half at
    mu, pad half at mu / 2): the generalised Reynolds equation is the classical one with the
    Poiseuille viscosity mu_p = 1 / (12 (F2 - F1^2 / F0)) and the drag flow scaled by
    2 F1 / F0, so the pressure is (2 F1 / F0) (mu_p / mu) times that of a uniform film of
    viscosity mu, with the same cavitated cells; the Couette shear is 1 / F0's."""
    from tpjb.fullmodel.film.profile import FilmProfile

    grid, mu = rig_grid(30, 12), 0.02
    x = np.r_[1e-5, -3e-5, 2e-4, -1e-4, 1e-4, 0]
    cond = FilmConditions(mu, 800.0)
    base = PadFilm(grid, cond).solve(x)
    layers = np.where(np.arange(8) < 4, mu, mu / 2)
    prof = FilmProfile.from_viscosity(np.tile(layers, (grid.n, 1)))
    F0, F1, F2 = 1.5 / mu, 7 / (8 * mu), 5 / (8 * mu)
    scale = (2 * F1 / F0) * (1 / (12 * (F2 - F1 ** 2 / F0))) / mu
    gen = PadFilm(grid, cond, profile=prof).solve(x)
    assert np.array_equal(gen.full, base.full) and not base.full.all()
    np.testing.assert_allclose(gen.pressure_Pa, scale * base.pressure_Pa, rtol=1e-10,
                               atol=1e-10 * base.pressure_Pa.max())
    np.testing.assert_allclose(gen.generalized_force, scale * base.generalized_force, rtol=1e-9)
    # the flows scale with the drag factor; a uniform profile is the classical film exactly
    assert gen.flow_in_m3_s == pytest.approx(2 * F1 / F0 * base.flow_in_m3_s, rel=1e-9)
    same = PadFilm(grid, cond, profile=FilmProfile.from_viscosity(np.full((grid.n, 8), mu)))
    np.testing.assert_allclose(same.solve(x).pressure_Pa, base.pressure_Pa, rtol=1e-12,
                               atol=1e-12 * base.pressure_Pa.max())


def test_film_tangent_exact_with_a_cross_film_profile():
    """The Newton tangent stays exact with a viscosity varying across and along the film."""
    from tpjb.fullmodel.film.profile import FilmProfile

    grid = rig_grid(30, 12)
    rng = np.random.default_rng(5)
    prof = FilmProfile.from_viscosity(0.02 * np.exp(0.4 * rng.standard_normal((grid.n, 6))))
    film = PadFilm(grid, FilmConditions(0.02, 800.0), profile=prof)
    x = np.r_[1e-5, -3e-5, 2e-4, -1e-4, 1e-4, 3e-4]
    s = film.solve(x)
    _assert_coordinate_tangent(film, x, s)


def test_film_tangent_exact_with_a_turbulent_cross_film_profile():
    """With Ng & Pan's eddy viscosity across the film, which follows each cell's Reynolds
    number and so its film thickness: the tangent's coordinate columns (K, and the flows)
    are still the film's derivatives, in the transition band and beyond it."""
    from tpjb.fullmodel.film.profile import FilmProfile

    grid = rig_grid(30, 12)
    rng = np.random.default_rng(6)
    prof = FilmProfile.from_viscosity(0.004 * np.exp(0.3 * rng.standard_normal((grid.n, 6))))
    turb = TurbulenceModel("ng_pan", re_lo=300.0, re_hi=1500.0)
    film = PadFilm(grid, FilmConditions(0.004, 2000.0, density_kg_m3=860.0, turbulence=turb),
                   profile=prof)
    x = np.r_[1e-5, -3e-5, 2e-4, -1e-4, 1e-4, 3e-4]
    s = film.solve(x)
    w = s.profile.eddy.weight
    assert 0 < w.min() and w.max() == 1.0  # cells in the band and past it
    _assert_coordinate_tangent(film, x, s)
