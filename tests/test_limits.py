"""Analytic limits: short (Ocvirk) and long (Sommerfeld) plain bearings."""

import numpy as np
import pytest

from tpjb.fullmodel import make_case, solve_at_position, solve_static
from tpjb.fullmodel.film.geometry import build_geometry
from tpjb.fullmodel.film.reynolds import FilmConditions, PadFilm, PadGrid
from tpjb.fullmodel.validation import analytic

R, C, MU, RPM = 0.05, 5.0e-5, 0.02, 3000.0
OMEGA = RPM * np.pi / 30


def plain(length, cavitation, n_theta, n_z, load=(0.0, 0.0)):
    return make_case({
        "bearing": {"kind": "plain", "journal_radius_m": R, "length_m": length,
                    "bearing_clearance_m": C, "feed": "sides"},
        "lubricant": {"viscosity_Pa_s": MU, "density_kg_m3": 870.0},
        "operating": {"speed_rpm": RPM, "load_N": list(load)},
        "solver": {"cavitation": cavitation, "n_theta": n_theta, "n_z": n_z, "min_film_m": 0.0},
    })


@pytest.mark.parametrize("eps", [0.2, 0.4, 0.6, 0.8])
def test_short_bearing_load_attitude_and_coefficients(eps):
    """L/D = 0.1, Swift-Stieber. At eps = 0.8 the finite-length load deficit is 3.1 %
    (physics, see the next test), so the load held at a given position is checked to 2 %
    up to eps = 0.6; eccentricity and attitude under a given load hold to 2 % throughout."""
    L = 0.1 * 2 * R
    kw = dict(radius=R, length=L, clearance=C, viscosity=MU, omega=OMEGA)
    W, att = analytic.short_bearing_load(eps, **kw)
    ref = analytic.short_bearing_coefficients(eps, **kw)
    res = solve_static(plain(L, "reynolds", 240, 20, load=(0.0, -W)))
    assert res.eccentricity_ratio == pytest.approx(eps, rel=0.02)
    assert res.attitude_angle_deg == pytest.approx(att, rel=0.02)
    at = solve_at_position(plain(L, "reynolds", 240, 20), ref.position_m)
    if eps <= 0.6:
        assert np.hypot(*at.load_N) == pytest.approx(W, rel=0.02)
    assert at.attitude_angle_deg == pytest.approx(att, rel=0.02)
    # the eight coefficients at the same load, each against its own closed-form value
    K, Cc = np.array(res.stiffness_N_m), np.array(res.damping_N_s_m)
    np.testing.assert_allclose(K, ref.stiffness_N_m, rtol=0.05)
    np.testing.assert_allclose(Cc, ref.damping_N_s_m, rtol=0.05)


def test_short_bearing_limit_is_approached_as_L_over_D_squared():
    """At eps = 0.8 the finite bearing carries less than Ocvirk's; the gap shrinks ~(L/D)^2."""
    eps, gaps = 0.8, []
    for LD in (0.1, 0.05):
        L = LD * 2 * R
        W, _ = analytic.short_bearing_load(eps, radius=R, length=L, clearance=C, viscosity=MU,
                                           omega=OMEGA)
        at = solve_at_position(plain(L, "reynolds", 240, 20), (0.0, -eps * C))
        gaps.append(1 - np.hypot(*at.load_N) / W)
    assert 0 < gaps[1] < 0.02
    assert gaps[0] / gaps[1] == pytest.approx(4.0, rel=0.25)


def test_long_bearing_half_sommerfeld_forces():
    """L/D = 100: end leakage costs ~D/L of the load, so the finite film is within 3 %."""
    L = 100 * 2 * R
    geo = build_geometry("plain", R, L, C, groove=None)
    film = PadFilm(PadGrid(geo.pads[0], R, L, C, 120, 200),
                   FilmConditions(MU, OMEGA, cavitation="half_sommerfeld"))
    for eps, ang in [(0.2, -70.0), (0.5, 30.0), (0.8, 200.0)]:
        x, y = eps * C * np.cos(np.radians(ang)), eps * C * np.sin(np.radians(ang))
        F = film.solve(np.array([x, y, 0, 0, 0, 0])).generalized_force[:2]
        Fref = np.array(analytic.long_bearing_force(x, y, radius=R, length=L, clearance=C,
                                                    viscosity=MU, omega=OMEGA))
        assert np.linalg.norm(F - Fref) < 0.03 * np.linalg.norm(Fref)


def test_long_bearing_end_leakage_scales_with_D_over_L():
    """The deficit against the infinitely long bearing halves when L/D doubles."""
    deficits = []
    for LD in (25, 50):
        L = LD * 2 * R
        geo = build_geometry("plain", R, L, C, groove=None)
        film = PadFilm(PadGrid(geo.pads[0], R, L, C, 120, 8 * LD),
                       FilmConditions(MU, OMEGA, cavitation="half_sommerfeld"))
        x, y = 0.0, -0.5 * C
        F = film.solve(np.array([x, y, 0, 0, 0, 0])).generalized_force[:2]
        Fref = analytic.long_bearing_force(x, y, radius=R, length=L, clearance=C, viscosity=MU,
                                           omega=OMEGA)
        deficits.append(1 - np.linalg.norm(F) / np.linalg.norm(Fref))
    assert deficits[0] / deficits[1] == pytest.approx(2.0, rel=0.1)
