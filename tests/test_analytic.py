"""Tests of the closed-form reference solutions against independent quadrature and literature forms."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from tpjb.fullmodel.validation.analytic import (
    long_bearing_force, short_bearing_coefficients, short_bearing_eccentricity,
    short_bearing_force, short_bearing_load, sommerfeld_number,
)

R, L, C, MU, OMEGA = 0.05, 0.03, 1e-4, 0.02, 300.0
GEO = dict(radius=R, length=L, clearance=C, viscosity=MU, omega=OMEGA)


def quadrature_short_force(x, y, vx, vy, n_theta=200_000):
    """Integrate the clipped Ocvirk pressure directly: midpoint rule in theta, Gauss in z."""
    th = (np.arange(n_theta) + 0.5) * (2 * np.pi / n_theta)
    zg, wg = np.polynomial.legendre.leggauss(4)
    z, wz = zg * L / 2, wg * L / 2
    h = C - x * np.cos(th) - y * np.sin(th)
    dh_dth = x * np.sin(th) - y * np.cos(th)
    dh_dt = -vx * np.cos(th) - vy * np.sin(th)
    p = 3 * MU / h[:, None] ** 3 * (z[None, :] ** 2 - L**2 / 4) * (OMEGA * dh_dth + 2 * dh_dt)[:, None]
    p = np.maximum(p, 0.0)
    pz = p @ wz  # int p dz
    dth = 2 * np.pi / n_theta
    return -np.sum(pz * np.cos(th)) * R * dth, -np.sum(pz * np.sin(th)) * R * dth


@pytest.mark.parametrize(
    "state",
    [
        (3e-5, -4e-5, 0.0, 0.0),
        (-6e-5, 1e-5, 0.0, 0.0),
        (3e-5, -4e-5, 1e-3, 2e-3),
        (-5e-5, 2e-5, -4e-3, 1e-3),
        (7e-5, 5e-5, 0.01, -0.003),
        (1e-5, 2e-5, 0.0, 0.0005),
        (0.0, 0.0, 1e-3, -2e-3),  # centred journal: squeeze only
    ],
)
def test_short_force_matches_quadrature(state):
    f = np.array(short_bearing_force(*state, **GEO))
    q = np.array(quadrature_short_force(*state))
    assert np.linalg.norm(f - q) <= 1e-6 * np.linalg.norm(q)


def test_short_force_centred_squeeze_only():
    # No rotation, centred journal: the squeeze film resists the motion, F = -pi mu R L^3/(2 C^3) v.
    fx, fy = short_bearing_force(0.0, 0.0, 2e-3, 0.0, **{**GEO, "omega": 0.0})
    assert fx == pytest.approx(-math.pi * MU * R * L**3 / (2 * C**3) * 2e-3, rel=1e-12)
    assert abs(fy) < 1e-12 * abs(fx)
    assert short_bearing_force(0.0, 0.0, 0.0, 0.0, **GEO) == (0.0, 0.0)


@pytest.mark.parametrize("eps", [0.05, 0.3, 0.6, 0.9])
def test_short_load_matches_force(eps):
    w, att = short_bearing_load(eps, **GEO)
    fx, fy = short_bearing_force(eps * C, 0.0, 0.0, 0.0, **GEO)  # displacement along +x (0 deg)
    assert w == pytest.approx(math.hypot(fx, fy), rel=1e-12)
    load_dir = math.degrees(math.atan2(-fy, -fx))  # the external load balances the film force
    assert att == pytest.approx(0.0 - load_dir, rel=1e-10)
    assert 0 < att < 90  # displacement ahead of the load line in the sense of rotation
    assert math.tan(math.radians(att)) == pytest.approx(math.pi * math.sqrt(1 - eps**2) / (4 * eps), rel=1e-10)


def test_short_load_monotonic_and_inverse():
    eps = np.linspace(0.0, 0.99, 200)
    w = np.array([short_bearing_load(e, **GEO)[0] for e in eps])
    assert np.all(np.diff(w) > 0)
    for e in [0.01, 0.2, 0.5, 0.8, 0.95, 0.999]:
        assert short_bearing_eccentricity(short_bearing_load(e, **GEO)[0], **GEO) == pytest.approx(e, abs=1e-10)
    assert short_bearing_eccentricity(0.0, **GEO) == 0.0


def friswell_short_coefficients(e):
    """Dimensionless short-bearing coefficients, load along -y (Friswell et al., Dynamics of Rotating
    Machines): K = (W/C) a, C = W/(C omega) b in the (x, y) frame."""
    pi, s = math.pi, math.sqrt(1 - e * e)
    h0 = 1 / (pi**2 * (1 - e * e) + 16 * e * e) ** 1.5
    a = h0 * np.array(
        [
            [4 * (pi**2 * (2 - e * e) + 16 * e * e), pi * (pi**2 * (1 - e * e) ** 2 - 16 * e**4) / (e * s)],
            [-pi * (pi**2 * (1 - e * e) * (1 + 2 * e * e) + 32 * e * e * (1 + e * e)) / (e * s),
             4 * (pi**2 * (1 + 2 * e * e) + 32 * e * e * (1 + e * e) / (1 - e * e))],
        ]
    )
    bc = -8 * (pi**2 * (1 + 2 * e * e) - 16 * e * e)
    b = h0 * np.array(
        [
            [2 * pi * s * (pi**2 * (1 + 2 * e * e) - 16 * e * e) / e, bc],
            [bc, 2 * pi * (pi**2 * (1 - e * e) ** 2 + 48 * e * e) / (e * s)],
        ]
    )
    return a, b


@pytest.mark.parametrize("eps", [0.1, 0.3, 0.5, 0.8])
def test_short_coefficients_against_literature(eps):
    r = short_bearing_coefficients(eps, **GEO)
    a, b = friswell_short_coefficients(eps)
    np.testing.assert_allclose(r.stiffness_N_m * C / r.load_N, a, rtol=1e-6, atol=1e-7 * np.abs(a).max())
    np.testing.assert_allclose(r.damping_N_s_m * C * OMEGA / r.load_N, b, rtol=1e-6, atol=1e-7 * np.abs(b).max())
    w, att = short_bearing_load(eps, **GEO)
    assert r.load_N == pytest.approx(w, rel=1e-12)
    assert r.attitude_angle_deg == pytest.approx(att, rel=1e-10)
    x, y = r.position_m
    assert x > 0 and y < 0  # downward load, CCW rotation: journal goes down and to the right
    assert math.hypot(x, y) == pytest.approx(eps * C, rel=1e-12)
    assert math.degrees(math.atan2(y, x)) == pytest.approx(-90.0 + att, rel=1e-10)
    fx, fy = short_bearing_force(x, y, 0.0, 0.0, **GEO)  # film force balances a downward load
    assert abs(fx) < 1e-10 * w and fy == pytest.approx(w, rel=1e-10)


@pytest.mark.parametrize("eps", [0.02, 0.05, 0.3, 0.7, 0.95])
def test_short_coefficients_invariants(eps):
    r = short_bearing_coefficients(eps, **GEO)
    k, c = r.stiffness_N_m, r.damping_N_s_m
    assert k[0, 0] > 0 and k[1, 1] > 0
    assert k[1, 0] < 0  # CCW film: an x displacement draws a +y (follower) force
    assert abs(c[0, 1] - c[1, 0]) <= 1e-6 * abs(c[0, 1])
    assert np.all(np.linalg.eigvalsh(0.5 * (c + c.T)) > 0)


@pytest.mark.parametrize("direction", [30.0, 180.0, 97.5])
def test_short_coefficients_rotate_covariantly(direction):
    r0 = short_bearing_coefficients(0.6, **GEO)
    r1 = short_bearing_coefficients(0.6, **GEO, load_direction_deg=direction)
    a = math.radians(direction + 90.0)
    rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    np.testing.assert_allclose(r1.position_m, rot @ r0.position_m, atol=1e-12 * C)
    np.testing.assert_allclose(r1.stiffness_N_m, rot @ r0.stiffness_N_m @ rot.T, atol=1e-6 * np.abs(r0.stiffness_N_m).max())
    np.testing.assert_allclose(r1.damping_N_s_m, rot @ r0.damping_N_s_m @ rot.T, atol=1e-6 * np.abs(r0.damping_N_s_m).max())
    assert r1.attitude_angle_deg == pytest.approx(r0.attitude_angle_deg, rel=1e-10)


def quadrature_long_force(x, y):
    """Sommerfeld solution of d/dtheta(h^3 dp/dtheta) = 6 mu omega R^2 dh/dtheta, clipped at p < 0."""
    h = lambda th: C - x * np.cos(th) - y * np.sin(th)  # noqa: E731
    th = np.linspace(0, 2 * np.pi, 8192, endpoint=False)  # periodic trapezoid: spectral accuracy
    h_m = np.sum(h(th) ** -2) / np.sum(h(th) ** -3)  # periodicity: int (h - h_m)/h^3 = 0
    k = 6 * MU * OMEGA * R**2
    th0 = math.atan2(y, x) + math.pi  # maximum film: p = 0 there (antisymmetric full solution)

    def rhs(t, s):
        p = s[0]
        return [k * (h(t) - h_m) / h(t) ** 3, -p * math.cos(t) * R * L, -p * math.sin(t) * R * L]

    tol = dict(method="DOP853", rtol=1e-12, atol=1e-30)
    full = solve_ivp(rhs, (th0, th0 + 2 * np.pi), [0.0, 0.0, 0.0], dense_output=True, **tol)
    p = lambda t: full.sol(t)[0]  # noqa: E731
    pmax = np.abs(full.y[0]).max()
    assert abs(full.y[0, -1]) < 1e-8 * pmax  # periodic
    t_star = brentq(p, th0 + 0.5, th0 + 2 * np.pi - 0.5, xtol=1e-14)  # interior sign change
    ts = np.linspace(th0, th0 + 2 * np.pi, 2001)[1:-1]
    pos = ts < t_star
    assert np.all(p(ts[pos]) > 0) and np.all(p(ts[~pos]) < 0)
    part = solve_ivp(rhs, (th0, t_star), [0.0, 0.0, 0.0], **tol)
    return part.y[1, -1], part.y[2, -1]


@pytest.mark.parametrize("eps", [0.2, 0.5, 0.8])
@pytest.mark.parametrize("phi_deg", [-63.0, 141.0])
def test_long_force_matches_quadrature(eps, phi_deg):
    phi = math.radians(phi_deg)
    x, y = eps * C * math.cos(phi), eps * C * math.sin(phi)
    f = np.array(long_bearing_force(x, y, **GEO))
    q = np.array(quadrature_long_force(x, y))
    assert np.linalg.norm(f - q) <= 1e-5 * np.linalg.norm(q)
    # line-of-centres components: radial towards the centre, tangential ahead in the sense of rotation
    f_r = f @ [math.cos(phi), math.sin(phi)]
    f_t = f @ [-math.sin(phi), math.cos(phi)]
    assert f_r < 0 < f_t
    assert long_bearing_force(0.0, 0.0, **GEO) == (0.0, 0.0)


def test_sommerfeld_number():
    w = 1234.0
    s = sommerfeld_number(w, **GEO)
    assert s == pytest.approx(MU * OMEGA / (2 * math.pi) * L * 2 * R / w * (R / C) ** 2, rel=1e-14)
    assert sommerfeld_number(2 * w, **GEO) == pytest.approx(s / 2, rel=1e-14)


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda: short_bearing_load(1.0, **GEO), "eps"),
        (lambda: short_bearing_load(-0.1, **GEO), "eps"),
        (lambda: short_bearing_coefficients(float("nan"), **GEO), "eps"),
        (lambda: short_bearing_load(0.5, **{**GEO, "radius": -1.0}), "radius"),
        (lambda: short_bearing_force(0, 0, 0, 0, **{**GEO, "length": 0.0}), "length"),
        (lambda: short_bearing_force(0, 0, 0, 0, **{**GEO, "omega": -1.0}), "omega"),
        (lambda: short_bearing_force(C, 0, 0, 0, **GEO), "clearance"),
        (lambda: long_bearing_force(0, 0, **{**GEO, "viscosity": 0.0}), "viscosity"),
        (lambda: long_bearing_force(0, 2 * C, **GEO), "clearance"),
        (lambda: short_bearing_eccentricity(-1.0, **GEO), "load"),
        (lambda: sommerfeld_number(0.0, **GEO), "load"),
    ],
)
def test_invalid_inputs(call, name):
    with pytest.raises(ValueError, match=name):
        call()
