"""Tests of fullmodel.turbulence: closed forms, laminar limit, C1 transition, derivatives."""
import math

import numpy as np
import pytest

from tpjb.errors import ConfigError
from tpjb.fullmodel.film.turbulence import (
    MODELS, TurbulenceModel, make_turbulence, reynolds_number, taylor_critical_reynolds,
)

TURBULENT = ("ng_pan", "constantinescu")
R, C = 0.07, 1.24e-4  # journal radius and clearance of the test case: R/C = 565


def closed_form(model, re):
    """k_x, k_z, C_f of the fully turbulent laws, written out independently."""
    if model == "ng_pan":
        kx, kz = 12 + 0.0136 * re**0.90, 12 + 0.0043 * re**0.96
    else:
        k = 0.125 * re**0.07  # Constantinescu's mixing-length coefficient
        kx, kz = 12 + 0.53 * (k * k * re)**0.725, 12 + 0.296 * (k * k * re)**0.65
    return kx, kz, 1 + 0.0012 * re**0.94


def fields(c):
    return np.array([c.G_x, c.G_z, c.C_f]), np.array([c.dG_x, c.dG_z, c.dC_f])


def test_taylor_critical_number_of_the_test_case():
    assert R / C == pytest.approx(564.5, abs=0.1)
    assert taylor_critical_reynolds(R, C) == pytest.approx(981.3, abs=0.1)
    t = TurbulenceModel("ng_pan").for_bearing(R, C)
    assert t.re_lo == pytest.approx(981.3, abs=0.1) and t.re_hi == 2 * t.re_lo


def test_for_bearing_keeps_given_limits():
    assert TurbulenceModel("ng_pan", 1000.0, 2000.0).for_bearing(R, C) == \
        TurbulenceModel("ng_pan", 1000.0, 2000.0)
    assert TurbulenceModel("ng_pan", re_lo=1500.0).for_bearing(R, C).re_hi == 3000.0
    assert TurbulenceModel("ng_pan", re_hi=5000.0).for_bearing(R, C).re_lo == \
        pytest.approx(taylor_critical_reynolds(R, C))


def test_reynolds_number():
    assert reynolds_number(870.0, 30.0, 5e-5, 0.02) == pytest.approx(870 * 30 * 5e-5 / 0.02)
    assert reynolds_number(870.0, -30.0, 5e-5, 0.02) == reynolds_number(870.0, 30.0, 5e-5, 0.02)
    re = reynolds_number(870.0, 30.0, np.array([1e-5, 2e-5]), np.array([0.02, 0.01]))
    np.testing.assert_allclose(re, [13.05, 52.2])


def test_laminar_is_exact_everywhere():
    c = TurbulenceModel().coefficients(np.array([0.0, 10.0, 1e3, 1e5, 1e7]))
    v, d = fields(c)
    assert np.all(v == 1.0) and np.all(d == 0.0)
    assert TurbulenceModel().coefficients(5e4).G_x == 1.0  # scalar in, float out


@pytest.mark.parametrize("model", TURBULENT)
def test_below_re_lo_exactly_laminar(model):
    t = TurbulenceModel(model).for_bearing(R, C)
    v, d = fields(t.coefficients(np.array([0.0, 1.0, 500.0, t.re_lo])))
    assert np.all(v == 1.0) and np.all(d == 0.0)


@pytest.mark.parametrize("model", TURBULENT)
@pytest.mark.parametrize("re", [2000.0, 5000.0, 3e4])
def test_fully_turbulent_closed_forms(model, re):
    c = TurbulenceModel(model, 1000.0, 2000.0).coefficients(re)
    kx, kz, cf = closed_form(model, re)
    assert c.G_x == pytest.approx(12 / kx, rel=1e-12)
    assert c.G_z == pytest.approx(12 / kz, rel=1e-12)
    assert c.C_f == pytest.approx(cf, rel=1e-12)


def test_models_agree_roughly_and_hand_values():
    # Ng-Pan at Re = 5000: k_x = 12 + 0.0136 * 2134.3 = 41.03, k_z = 12 + 0.0043 * 3552 = 27.27,
    # C_f = 1 + 0.0012 * 2999 = 4.60. Constantinescu with k = 0.125 Re^0.07 lands within 2 %
    # on k_x (with k = 0.4 it would be 79.5).
    ng = TurbulenceModel("ng_pan", 1000.0, 2000.0).coefficients(5000.0)
    co = TurbulenceModel("constantinescu", 1000.0, 2000.0).coefficients(5000.0)
    assert 12 / ng.G_x == pytest.approx(41.03, abs=0.02)
    assert 12 / ng.G_z == pytest.approx(27.27, abs=0.05)
    assert ng.C_f == pytest.approx(4.60, abs=0.01)
    assert 12 / co.G_x == pytest.approx(12 / ng.G_x, rel=0.02)


@pytest.mark.parametrize("model", TURBULENT)
def test_blend_is_c1_across_the_band_edges(model):
    t = TurbulenceModel(model, 1000.0, 2000.0)
    eps = 1e-6
    # jumps are judged against the size of the derivative inside the band
    scale = np.abs(fields(t.coefficients(np.linspace(1000.0, 2000.0, 101)))[1]).max(axis=1)
    for edge in (t.re_lo, t.re_hi):
        below, above = t.coefficients(edge - eps), t.coefficients(edge + eps)
        (v0, d0), (v1, d1) = fields(below), fields(above)
        np.testing.assert_allclose(v0, v1, rtol=1e-8)
        assert np.all(np.abs(d1 - d0) < 1e-6 * scale)
    # outside the band the blend is exact: laminar below, the closed forms above
    kx, kz, cf = closed_form(model, 2000.0)
    np.testing.assert_allclose(fields(t.coefficients(2000.0))[0], [12 / kx, 12 / kz, cf], rtol=1e-12)


@pytest.mark.parametrize("model", TURBULENT)
def test_analytic_derivatives_match_central_differences(model):
    t = TurbulenceModel(model).for_bearing(R, C)
    re = np.array([1000.0, 1200.0, 1500.0, 1900.0, 2500.0, 5000.0, 2e4])
    step = 1e-4 * re
    vp, _ = fields(t.coefficients(re + step))
    vm, _ = fields(t.coefficients(re - step))
    _, d = fields(t.coefficients(re))
    np.testing.assert_allclose(d, (vp - vm) / (2 * step), rtol=1e-6)


@pytest.mark.parametrize("model", TURBULENT)
def test_bounds_and_monotone(model):
    t = TurbulenceModel(model).for_bearing(R, C)
    re = np.linspace(0.0, 2e4, 4001)
    c = t.coefficients(re)
    assert np.all(c.G_x <= 1.0) and np.all(c.G_z <= 1.0) and np.all(c.C_f >= 1.0)
    assert np.all(np.diff(c.G_x) <= 0.0) and np.all(np.diff(c.G_z) <= 0.0)
    assert np.all(np.diff(c.C_f) >= 0.0)
    assert np.all(c.dG_x <= 0.0) and np.all(c.dG_z <= 0.0) and np.all(c.dC_f >= 0.0)
    assert c.G_x[-1] < c.G_z[-1] < 1.0  # the circumferential flow is the more turbulent one


def test_config_table():
    assert make_turbulence({}) == TurbulenceModel()
    assert make_turbulence({"model": "ng_pan", "re_lo": 1000, "re_hi": 2000}) == \
        TurbulenceModel("ng_pan", 1000.0, 2000.0)
    assert set(MODELS) == {"laminar", "ng_pan", "constantinescu"}


@pytest.mark.parametrize("build, field", [
    (lambda: TurbulenceModel("k_epsilon"), "turbulence.model"),
    (lambda: TurbulenceModel("ng_pan", 2000.0, 1000.0), "turbulence.re_hi"),
    (lambda: TurbulenceModel("ng_pan", 1000.0, 1000.0), "turbulence.re_hi"),
    (lambda: TurbulenceModel("ng_pan", -5.0), "turbulence.re_lo"),
    (lambda: TurbulenceModel("ng_pan", re_hi=500.0).for_bearing(R, C), "turbulence.re_hi"),
    (lambda: TurbulenceModel("ng_pan", 1000.0).coefficients(-1.0), "turbulence.re"),
    (lambda: TurbulenceModel().coefficients(np.array([1.0, math.nan])), "turbulence.re"),
    (lambda: TurbulenceModel("ng_pan").coefficients(3000.0), "turbulence.re_lo"),
    (lambda: taylor_critical_reynolds(0.07, 0.0), "turbulence.clearance_m"),
    (lambda: taylor_critical_reynolds(-0.07, 1e-4), "turbulence.radius_m"),
    (lambda: reynolds_number(870.0, 30.0, -1e-5, 0.02), "turbulence.film_m"),
    (lambda: reynolds_number(870.0, 30.0, 1e-5, 0.0), "turbulence.viscosity_Pa_s"),
    (lambda: make_turbulence({"model": "ng_pan", "re_low": 1000}), "turbulence"),
    (lambda: make_turbulence({"model": 3}), "turbulence.model"),
])
def test_bad_input_names_the_field(build, field):
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")) as exc:
        build()
    assert "\n" not in str(exc.value)
