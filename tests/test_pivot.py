"""Tests of fullmodel.pivot: Hertz contact against hand values, tangent stiffness, kinds, config."""
import math

import numpy as np
import pytest

from tpjb.errors import ConfigError
from tpjb.fullmodel.film.pivot import Pivot, make_pivot

BALL = dict(kind="hertz", pad_radius_m=0.025)  # steel ball of 25 mm radius, flat steel seat


def test_hertz_steel_ball_in_flat_seat_at_2kN_by_hand():
    # E* = 2.1e11 / (2 (1 - 0.3^2)) = 1.1538e11 Pa; a = (3 F R / (4 E*))^(1/3)
    # = (3 * 2000 * 0.025 / 4.615e11)^(1/3) = 0.6875 mm; delta = a^2 / R = 18.91 um;
    # k = 2 E* a = 1.587e8 N/m.
    p = Pivot(**BALL)
    assert p.contact_modulus_Pa == pytest.approx(1.15385e11, rel=1e-5)
    assert p.effective_radius_m == 0.025
    delta = p.deflection(2000.0)
    assert delta == pytest.approx(18.908e-6, rel=1e-4)
    assert math.sqrt(p.effective_radius_m * delta) == pytest.approx(0.68753e-3, rel=1e-4)
    assert p.stiffness(2000.0) == pytest.approx(1.5866e8, rel=1e-4)
    # the closed forms: F = (4/3) E* sqrt(R) delta^1.5 and k = (6 F R E*^2)^(1/3)
    E, R = p.contact_modulus_Pa, p.effective_radius_m
    assert 4 / 3 * E * math.sqrt(R) * delta**1.5 == pytest.approx(2000.0, rel=1e-12)
    assert p.stiffness(2000.0) == pytest.approx((6 * 2000.0 * R * E**2) ** (1 / 3), rel=1e-12)


def test_dissimilar_materials_modulus():
    p = Pivot(kind="hertz", pad_radius_m=0.02, seat_E_Pa=1.1e11, seat_poisson=0.34)
    assert p.contact_modulus_Pa == pytest.approx(1 / (0.91 / 2.1e11 + (1 - 0.34**2) / 1.1e11))


@pytest.mark.parametrize("seat", [math.inf, 0.05, 0.0255])
def test_stiffness_is_the_derivative_of_the_load_deflection_law(seat):
    p = Pivot(**BALL, seat_radius_m=seat)
    F = np.array([-50.0, 0.5, 3.0, 9.0, 11.0, 200.0, 2000.0, 2e4])  # lift-off, cubic, Hertz
    step = 1e-5 * np.maximum(np.abs(F), 1.0)
    fd = (p.deflection(F + step) - p.deflection(F - step)) / (2 * step)
    k = p.stiffness(F)
    np.testing.assert_allclose(1.0 / k, fd, rtol=1e-6, atol=1e-12 * np.max(1 / k[1:]))


def test_smoothing_branch_is_c1_monotone_and_hertz_above():
    p = Pivot(**BALL)
    F0 = p.smoothing_load_N
    E, R = p.contact_modulus_Pa, p.effective_radius_m
    F = np.array([F0, 50.0, 2000.0])
    np.testing.assert_allclose(p.deflection(F), (9 * F**2 / (16 * R * E**2)) ** (1 / 3), rtol=1e-12)
    eps = 1e-9 * F0
    assert p.deflection(F0 - eps) == pytest.approx(p.deflection(F0 + eps), rel=1e-8)
    assert p.stiffness(F0 - eps) == pytest.approx(p.stiffness(F0 + eps), rel=1e-6)
    grid = np.linspace(-10.0, 3 * F0, 3001)
    assert np.all(np.diff(p.deflection(grid)) >= 0.0)
    # lift-off: no deflection and no give (held at the seat); zero load: zero deflection
    assert p.deflection(0.0) == 0.0 and p.deflection(-100.0) == 0.0
    assert p.stiffness(-100.0) == math.inf and p.stiffness(0.0) == math.inf
    assert np.all(np.isfinite(p.stiffness(np.array([1e-3, 1.0, F0, 1e4]))))


def test_conforming_seat_is_stiffer_than_flat():
    F = np.array([100.0, 2000.0, 2e4])
    flat = Pivot(**BALL)
    concave = Pivot(**BALL, seat_radius_m=0.05)
    conforming = Pivot(**BALL, seat_radius_m=0.0255)
    assert np.all(conforming.stiffness(F) > concave.stiffness(F))
    assert np.all(concave.stiffness(F) > flat.stiffness(F))
    assert np.all(conforming.deflection(F) < flat.deflection(F))
    assert conforming.effective_radius_m == pytest.approx(1.275)  # 1/(1/25 - 1/25.5) mm


def test_linear_and_rigid():
    lin = Pivot(kind="linear", stiffness_N_m=5e8)
    F = np.array([-1000.0, 0.0, 2000.0])
    np.testing.assert_array_equal(lin.deflection(F), F / 5e8)
    np.testing.assert_array_equal(lin.stiffness(F), 5e8)
    rigid = Pivot()
    assert rigid.deflection(2000.0) == 0.0 and rigid.stiffness(2000.0) == math.inf
    assert np.all(rigid.deflection(F) == 0.0) and np.all(rigid.stiffness(F) == math.inf)
    assert isinstance(rigid.deflection(1.0), float)


def test_make_pivot():
    assert make_pivot({}) == Pivot()
    assert make_pivot({"kind": "linear", "stiffness_N_m": 4e8}) == Pivot("linear", 4e8)
    p = make_pivot({"kind": "hertz", "pad_radius_m": 0.025, "seat_radius_m": float("inf"),
                    "seat_E_Pa": 2.0e11, "smoothing_load_N": 1})
    assert p == Pivot(**BALL, seat_E_Pa=2.0e11, smoothing_load_N=1.0)


@pytest.mark.parametrize("build, field", [
    (lambda: Pivot(kind="ball"), "pivot.kind"),
    (lambda: Pivot(kind="linear"), "pivot.stiffness_N_m"),
    (lambda: Pivot(kind="linear", stiffness_N_m=-1.0), "pivot.stiffness_N_m"),
    (lambda: Pivot(kind="hertz"), "pivot.pad_radius_m"),
    (lambda: Pivot(kind="hertz", pad_radius_m=-0.025), "pivot.pad_radius_m"),
    (lambda: Pivot(**BALL, seat_radius_m=0.025), "pivot.seat_radius_m"),
    (lambda: Pivot(**BALL, seat_radius_m=0.02), "pivot.seat_radius_m"),
    (lambda: Pivot(**BALL, seat_radius_m=-0.05), "pivot.seat_radius_m"),
    (lambda: Pivot(**BALL, pad_E_Pa=0.0), "pivot.pad_E_Pa"),
    (lambda: Pivot(**BALL, seat_poisson=0.5), "pivot.seat_poisson"),
    (lambda: Pivot(**BALL, smoothing_load_N=0.0), "pivot.smoothing_load_N"),
    (lambda: Pivot(**BALL).deflection(math.nan), "pivot.load_N"),
    (lambda: make_pivot({"kind": "hertz"}), "pivot.pad_radius_m"),
    (lambda: make_pivot({"kind": "linear", "stiffness_N_m": "stiff"}), "pivot.stiffness_N_m"),
    (lambda: make_pivot({"kind": "rigid", "stiffness_N_m": 1e8}), "pivot.stiffness_N_m"),
    (lambda: make_pivot({"kind": "linear", "stiffness_N_m": 1e8, "pad_radius_m": 0.02}),
     "pivot.pad_radius_m"),
    (lambda: make_pivot({"kind": 2}), "pivot.kind"),
    (lambda: make_pivot([]), "pivot"),
])
def test_bad_input_names_the_field(build, field):
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")) as exc:
        build()
    assert "\n" not in str(exc.value)
