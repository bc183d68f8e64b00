"""Turbulent films resolved across their thickness: Ng & Pan's eddy viscosity (Reichardt's wall
law) in the layered and modal films (``film.turbulence.EddyViscosity``, ``film.profile``).

Checked: the plane Couette flow of the law (laminar limit, an independent quadrature), the
layered profile's Couette shear factor against it under refinement, the exact laminar limit
of a resolved film below the transition band, and a turbulent TEHD solve of the test rig at
20000 rpm (heat balance, the extra shear). The law's shear factor beside Taylor & Dowson's fit
of the published one is printed by ``benchmarks/turbulent_films.py``.
"""
import numpy as np
import pytest
from scipy.integrate import quad

from tpjb.fullmodel.film.geometry import Pad
from tpjb.fullmodel.film.profile import FilmProfile
from tpjb.fullmodel.film.reynolds import FilmConditions, PadFilm, PadGrid
from tpjb.fullmodel.film.turbulence import (
    DELTA_PLUS, KAPPA, EddyViscosity, TurbulenceModel, couette_wall_units, eddy_ratio,
)


def test_reichardt_law_near_and_far_from_the_wall():
    """``kappa (y+ - delta+ tanh(y+/delta+))``: cubic at the wall, ``kappa (y+ - delta+)``
    beyond the buffer layer."""
    y = np.array([1e-3, 1e-2, 0.1])
    np.testing.assert_allclose(eddy_ratio(y), KAPPA * y**3 / (3 * DELTA_PLUS**2), rtol=1e-3)
    np.testing.assert_allclose(eddy_ratio(400.0), KAPPA * (400.0 - DELTA_PLUS), rtol=1e-12)


def test_couette_flow_of_the_eddy_law():
    """Laminar as Re -> 0 (C_f = h+^2/Re -> 1) and, turbulent, the wall units an independent
    adaptive quadrature of the constant-stress Couette flow gives."""
    hp = couette_wall_units(np.array([1e-4, 1e-2, 1.0]))
    np.testing.assert_allclose(hp**2 / np.array([1e-4, 1e-2, 1.0]), 1.0, atol=1e-4)
    for re in (1e3, 1e4, 1e5):
        h = float(couette_wall_units(re))
        u_half = quad(lambda y: 1.0 / (1.0 + eddy_ratio(y)), 0.0, h / 2, limit=200)[0]
        assert abs(2 * u_half * h / re - 1) < 1e-5, re  # Re = U+ h+


def _uniform_turbulent(re, n_layers, mu=0.02):
    e = EddyViscosity(np.ones(re.size), couette_wall_units(re), np.full(re.size, mu))
    return FilmProfile.from_viscosity(np.full((re.size, n_layers), mu), e)


def test_layered_couette_shear_factor_is_the_laws_and_converges():
    """A film of uniform molecular viscosity: the layers' Couette shear viscosity over the
    molecular one is the law's C_f = h+^2/Re (each layer's viscosity is its shear resistance),
    to 1e-5 with 10 layers up to Re = 1e4; beyond, the error falls as the layers refine. The
    profile stays symmetric: Couette flow factor 1, mirrored layers' drag flows summing to the
    mean."""
    re = np.array([500.0, 2000.0, 1e4])
    cf = _uniform_turbulent(re, 10).couette_viscosity / 0.02
    np.testing.assert_allclose(cf, couette_wall_units(re) ** 2 / re, rtol=1e-5)
    assert np.all(cf > [1.2, 2.0, 7.0])  # the turbulent increment is there
    re = np.array([1e5])
    err = [abs(_uniform_turbulent(re, L).couette_viscosity[0] / 0.02
               / (couette_wall_units(re)[0] ** 2 / re[0]) - 1) for L in (10, 20, 40, 80)]
    assert err[-1] < 2e-4 and all(b < a for a, b in zip(err, err[1:])), err
    pr = _uniform_turbulent(np.array([5000.0]), 10)
    np.testing.assert_allclose(pr.couette_factor, 1.0, atol=1e-12)
    # u(eta) + u(1 - eta) = U: mirrored layers carry the mean drag flow together
    np.testing.assert_allclose(pr.couette_flow[0] + pr.couette_flow[0][::-1], 0.2, rtol=1e-12)


def _pad_film(model, rpm, profile):
    pad = Pad(leading_rad=np.radians(-30.0), arc_rad=np.radians(60.0), pivot_rad=0.0,
              pad_clearance_m=1.2e-4, tilting=True, pivot_radius_m=0.07)
    grid = PadGrid(pad, 0.07, 0.056, 7e-5, 30, 12)
    cond = FilmConditions(viscosity_Pa_s=0.01, omega_rad_s=rpm * np.pi / 30,
                          density_kg_m3=856.0, turbulence=model)
    return PadFilm(grid, cond, profile=profile)


def test_below_the_transition_a_resolved_film_is_the_laminar_one_exactly():
    """``w(Re) = 0`` in every cell: the same pressure, flows, forces and tangent bit for bit
    as the laminar film on the same profile; above it, more shear and a stiffer film."""
    rng = np.random.default_rng(4)
    profile = FilmProfile.from_viscosity(0.01 * np.exp(0.3 * rng.standard_normal((360, 10))))
    q = np.array([1.5e-5, -2.0e-5, 0, 0, 1e-4, 0])
    lam = _pad_film(TurbulenceModel(), 8000, profile)
    below = _pad_film(TurbulenceModel("ng_pan", 1e5, 2e5), 8000, profile)
    a, b = lam.solve(q), below.solve(q)
    assert b.profile is profile and b.profile.eddy is None
    for name in ("pressure_Pa", "face_flow_m3_s", "generalized_force", "dissipation_W"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert np.array_equal(lam.tangent(a), below.tangent(b))
    turb = _pad_film(TurbulenceModel("ng_pan", 100.0, 200.0), 8000, profile).solve(q)
    assert turb.profile.eddy is not None and turb.profile.eddy.weight.min() == 1.0
    assert turb.friction_torque_Nm > 1.1 * a.friction_torque_Nm  # C_f = 1.2 at Re ~ 350
    assert turb.generalized_force[1] > a.generalized_force[1] > 0


def test_a_resolved_film_refuses_a_bulk_only_model():
    profile = FilmProfile.uniform(360, 10)
    with pytest.raises(ValueError, match="takes the turbulence models"):
        _pad_film(TurbulenceModel("constantinescu", 1e3, 2e3), 8000, profile)


@pytest.mark.slow
def test_the_rig_at_20000_rpm_with_turbulent_modes():
    """The seed test rig's TEHD solve at 20000 rpm, Re past the Taylor onset, with the eddy
    viscosity across a modal film: it converges, its heat balance closes to round-off, the
    shear loss exceeds the laminar film's and the eddy mixing lowers the pad temperature
    the laminar modes put 45 K above the parabola's."""
    from dataclasses import replace

    from tpjb.examples import path
    from tpjb.fullmodel import load_case, solve_static

    base = load_case(path("test_rig_tehd.toml"))
    th = replace(base.physics.thermal, film_profile="modes")
    case = replace(base, physics=replace(base.physics, thermal=th),
                   operating=replace(base.operating, speed_rpm=20000.0))
    lam = solve_static(case)
    turb = solve_static(replace(case, turbulence=TurbulenceModel("ng_pan")))
    h = turb.heat_balance_W
    assert abs(h["dissipation"] - h["convected_by_oil"] - h["into_pads"]
               - h["into_journal"]) < 1e-9 * h["dissipation"]
    assert any(s.profile.eddy is not None for s in turb.equilibrium.films)
    assert turb.power_loss_W > 1.1 * lam.power_loss_W
    assert turb.max_pad_temperature_C < lam.max_pad_temperature_C - 10.0
