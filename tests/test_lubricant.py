"""Tests of fullmodel.lubricant: viscosity laws, property correlations, config parsing."""
import math

import numpy as np
import pytest

from tpjb.errors import ConfigError
from tpjb.fullmodel.film.lubricant import GRADES, Lubricant, make_lubricant

# Test-rig oil of the seed (ISO VG46 per a thesis table).
RIG_OIL = dict(nu40_cSt=43.8, nu100_cSt=7.0, density15_kg_m3=856.0)


@pytest.mark.parametrize("grade", list(GRADES))
def test_walther_reproduces_defining_points_and_decreases(grade):
    nu40, nu100, rho15 = GRADES[grade]
    lub = Lubricant.from_grade(grade)
    assert lub.kinematic_viscosity_cSt(40.0) == pytest.approx(nu40, rel=1e-10)
    assert lub.kinematic_viscosity_cSt(100.0) == pytest.approx(nu100, rel=1e-10)
    assert lub.density(15.0) == rho15
    nu = lub.kinematic_viscosity_cSt(np.linspace(0.0, 150.0, 301))
    assert np.all(np.diff(nu) < 0.0)
    assert np.all(np.diff(lub.viscosity(np.linspace(0.0, 150.0, 301))) < 0.0)


def test_rig_oil_points():
    lub = Lubricant.from_viscosity_points(**RIG_OIL)
    nu = lub.kinematic_viscosity_cSt(np.array([40.0, 100.0]))
    np.testing.assert_allclose(nu, [43.8, 7.0], rtol=1e-10)
    assert lub.density(15.0) == 856.0


@pytest.mark.parametrize("spelling", ["ISO VG46", "iso vg 46", "VG46", "vg46", " ISOVG46 "])
def test_grade_spellings(spelling):
    assert Lubricant.from_grade(spelling).kinematic_viscosity_cSt(40.0) == pytest.approx(46.0)


def test_unknown_grade_lists_admissible():
    with pytest.raises(ConfigError, match="lubricant.grade") as exc:
        Lubricant.from_grade("ISO VG47")
    assert "ISO VG68" in str(exc.value) and "\n" not in str(exc.value)


def _walther_by_hand(nu1, nu2, T1_C, T2_C, T_C):
    """Independent ASTM D341 evaluation with math.log10 only."""
    w1 = math.log10(math.log10(nu1 + 0.7))
    w2 = math.log10(math.log10(nu2 + 0.7))
    x1, x2, x = (math.log10(t + 273.15) for t in (T1_C, T2_C, T_C))
    w = w1 + (w2 - w1) * (x - x1) / (x2 - x1)
    return 10.0 ** (10.0 ** w) - 0.7


def test_walther_interpolation_at_70C_against_hand_value_and_chords():
    nu70 = Lubricant.from_viscosity_points(32.0, 5.4).kinematic_viscosity_cSt(70.0)
    assert nu70 == pytest.approx(_walther_by_hand(32.0, 5.4, 40.0, 100.0, 70.0), rel=1e-12)
    assert nu70 == pytest.approx(11.19, abs=0.01)  # pencil-and-paper value
    # ln(nu) of a mineral oil is convex in T, so the Walther curve lies below the
    # log-linear (exponential) chord, which itself lies below the linear chord.
    log_linear = math.sqrt(32.0 * 5.4)
    linear = 0.5 * (32.0 + 5.4)
    assert nu70 < log_linear < linear


def test_walther_extrapolation_matches_hand_value():
    lub = Lubricant.from_viscosity_points(**RIG_OIL)
    for T in (0.0, 25.0, 140.0):
        assert lub.kinematic_viscosity_cSt(T) == pytest.approx(
            _walther_by_hand(43.8, 7.0, 40.0, 100.0, T), rel=1e-12)


def test_density_decreases_at_stated_rate():
    lub = Lubricant.from_grade("VG32")
    rho = lub.density(np.array([15.0, 40.0, 90.0]))
    np.testing.assert_allclose(np.diff(rho), -865.0 * 6.4e-4 * np.array([25.0, 50.0]), rtol=1e-12)
    assert Lubricant.constant(0.03, 860.0).density(80.0) == 860.0


def test_cp_and_k_plausible_for_vg32():
    lub = Lubricant.from_grade("ISO VG32")
    assert 1800.0 < lub.specific_heat(40.0) < 2100.0
    assert 0.12 < lub.conductivity(40.0) < 0.14
    s = 0.865
    assert lub.specific_heat(40.0) == pytest.approx((1684.0 + 3.39 * 40.0) / math.sqrt(s))
    assert lub.conductivity(40.0) == pytest.approx(0.1167 / s * (1.0 - 5.4e-4 * 40.0))
    assert lub.specific_heat(80.0) > lub.specific_heat(40.0)
    assert lub.conductivity(80.0) < lub.conductivity(40.0)


def test_exponential_law():
    lub = Lubricant.exponential(0.05, 0.03, 50.0)
    assert lub.viscosity(50.0) == 0.05
    assert lub.viscosity(60.0) / lub.viscosity(50.0) == pytest.approx(math.exp(-0.3), rel=1e-14)
    const = Lubricant.constant(0.02, 850.0)
    np.testing.assert_array_equal(const.viscosity(np.array([0.0, 100.0])), [0.02, 0.02])


@pytest.mark.parametrize("lub", [Lubricant.from_grade("VG46"), Lubricant.exponential(0.04, 0.025, 40.0),
                                 Lubricant.constant(0.02, 850.0)])
def test_dynamic_equals_kinematic_times_density(lub):
    T = np.array([10.0, 40.0, 75.0, 120.0])
    np.testing.assert_allclose(lub.viscosity(T), lub.kinematic_viscosity_cSt(T) * lub.density(T) * 1e-6,
                               rtol=1e-13)


@pytest.mark.parametrize("lub", [Lubricant.from_grade("VG68"), Lubricant.from_viscosity_points(**RIG_OIL),
                                 Lubricant.exponential(0.04, 0.025, 40.0)])
def test_dviscosity_dT_matches_central_difference(lub):
    h = 1e-3
    for T in (5.0, 40.0, 80.0, 140.0):
        fd = (lub.viscosity(T + h) - lub.viscosity(T - h)) / (2 * h)
        assert lub.dviscosity_dT(T) == pytest.approx(fd, rel=1e-6)
    assert Lubricant.constant(0.02, 850.0).dviscosity_dT(60.0) == 0.0


def test_vectorised_and_scalar_types():
    lub = Lubricant.from_grade("VG46")
    T = np.array([[30.0, 50.0], [70.0, 90.0]])
    for f in (lub.viscosity, lub.kinematic_viscosity_cSt, lub.density, lub.specific_heat,
              lub.conductivity, lub.dviscosity_dT):
        out = f(T)
        assert isinstance(out, np.ndarray) and out.shape == T.shape
        assert isinstance(f(50.0), float) and f(50.0) == out[0, 1]


@pytest.mark.parametrize("T", [float("nan"), float("inf"), -60.0, 300.0, np.array([40.0, 400.0])])
def test_temperature_validation(T):
    with pytest.raises(ConfigError, match="T_C"):
        Lubricant.from_grade("VG46").viscosity(T)


@pytest.mark.parametrize("args, field", [
    ((5.0, 7.0), "lubricant.nu40_cSt"), ((7.0, 7.0), "lubricant.nu40_cSt"),
    ((30.0, 0.0), "lubricant.nu100_cSt"), ((30.0, -1.0), "lubricant.nu100_cSt"),
    ((float("nan"), 5.0), "lubricant.nu40_cSt"), ((30.0, 5.0, 400.0), "lubricant.density_kg_m3"),
    ((30.0, 5.0, 1500.0), "lubricant.density_kg_m3"),
])
def test_viscosity_points_validation(args, field):
    with pytest.raises(ConfigError, match=field):
        Lubricant.from_viscosity_points(*args)


def test_exponential_and_constant_validation():
    for call, field in [(lambda: Lubricant.exponential(0.0, 0.03, 40.0), "mu0_Pa_s"),
                        (lambda: Lubricant.exponential(0.05, -0.01, 40.0), "beta_1_K"),
                        (lambda: Lubricant.exponential(0.05, 0.01, 500.0), "T0_C"),
                        (lambda: Lubricant.constant(-0.02, 850.0), "viscosity_Pa_s"),
                        (lambda: Lubricant.constant(0.02, 5000.0), "density_kg_m3")]:
        with pytest.raises(ConfigError, match=field):
            call()


def test_make_lubricant_families():
    assert make_lubricant({"grade": "ISO VG32"}).kinematic_viscosity_cSt(40.0) == pytest.approx(32.0)
    rig = make_lubricant({"nu40_cSt": 43.8, "nu100_cSt": 7.0, "density_kg_m3": 856.0, "name": "rig"})
    assert rig.name == "rig" and rig.density(15.0) == 856.0
    assert rig.kinematic_viscosity_cSt(100.0) == pytest.approx(7.0, rel=1e-10)
    assert make_lubricant({"nu40_cSt": 46, "nu100_cSt": 6.8}).density(15.0) == 870.0
    const = make_lubricant({"viscosity_Pa_s": 0.03, "density_kg_m3": 860.0})
    assert const.viscosity(90.0) == 0.03 and const.density(90.0) == 860.0
    exp = make_lubricant({"mu0_Pa_s": 0.05, "beta_1_K": 0.03, "T0_C": 40})
    assert exp.viscosity(40.0) == 0.05
    assert make_lubricant({"grade": "vg68", "name": "turbine oil"}).name == "turbine oil"


@pytest.mark.parametrize("table, field", [
    ({"grade": "VG46", "foo": 1}, "foo"),
    ({"grade": "VG47"}, "lubricant.grade"),
    ({"grade": 46}, "lubricant.grade"),
    ({"nu40_cSt": 46.0}, "lubricant.nu100_cSt"),
    ({"nu100_cSt": 6.8}, "lubricant.nu40_cSt"),
    ({"viscosity_Pa_s": 0.03}, "lubricant.density_kg_m3"),
    ({"mu0_Pa_s": 0.05, "beta_1_K": 0.03}, "lubricant.T0_C"),
    ({"grade": "VG46", "nu40_cSt": 46.0, "nu100_cSt": 6.8}, "nu40_cSt"),
    ({"grade": "VG46", "density_kg_m3": 870.0}, "lubricant.density_kg_m3"),
    ({"density_kg_m3": 870.0}, "lubricant"),
    ({}, "lubricant"),
    ({"nu40_cSt": float("nan"), "nu100_cSt": 6.8}, "lubricant.nu40_cSt"),
    ({"nu40_cSt": "46", "nu100_cSt": 6.8}, "lubricant.nu40_cSt"),
    ({"nu40_cSt": 46.0, "nu100_cSt": True}, "lubricant.nu100_cSt"),
    ({"viscosity_Pa_s": 0.03, "density_kg_m3": float("inf")}, "lubricant.density_kg_m3"),
    ({"mu0_Pa_s": 0.05, "beta_1_K": -1.0, "T0_C": 40.0}, "lubricant.beta_1_K"),
    ({"grade": "VG46", "name": 3}, "lubricant.name"),
])
def test_make_lubricant_errors_name_the_field_on_one_line(table, field):
    with pytest.raises(ConfigError) as exc:
        make_lubricant(table)
    msg = str(exc.value)
    assert field in msg and "\n" not in msg


def test_walther_domain_guard():
    # log10(log10(nu + 0.7)) needs nu > 0.3 cSt; below that the double log is undefined.
    with pytest.raises(ConfigError, match="lubricant.nu100_cSt"):
        Lubricant.from_viscosity_points(10.0, 0.2)
    hot = Lubricant.from_viscosity_points(**RIG_OIL).kinematic_viscosity_cSt(299.0)
    assert 0.3 < hot < 7.0
