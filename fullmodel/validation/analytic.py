"""Closed-form journal-bearing solutions, used as references for the finite-volume Reynolds solver.

Conventions (the package's): x horizontal, y up, theta from +x counter-clockwise, journal spinning
counter-clockwise at omega > 0. Journal centre (x, y) = e (cos phi, sin phi), eccentricity ratio
eps = e / C, film ``h = C - x cos(theta) - y sin(theta) = C (1 - eps cos(psi))`` with psi = theta - phi
(psi = 0 at the minimum film). Gauge pressure, ambient at z = +-L/2, half-Sommerfeld (Guembel)
cavitation: negative pressures of the full solution set to zero. Force ON THE JOURNAL
``F = -int int p (cos theta, sin theta) R dtheta dz``; its line-of-centres components are the radial
one F_r (along e_r = (cos phi, sin phi), away from the bearing centre) and the tangential one F_t
(along e_t = (-sin phi, cos phi), i.e. 90 degrees ahead in the sense of rotation).
SI units throughout: m, m/s, Pa s, rad/s, N.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from scipy.optimize import brentq

from tpjb.errors import ConfigError  # a ValueError subclass


def _check_positive(**kw: float) -> None:
    for name, v in kw.items():
        if not (np.isfinite(v) and v > 0):
            raise ConfigError(f"{name} must be a finite number > 0, got {v!r}")


def _check_eps(eps: float) -> None:
    if not (np.isfinite(eps) and 0.0 <= eps < 1.0):
        raise ConfigError(f"eps must lie in [0, 1), got {eps!r}")


def _polar(x: float, y: float, clearance: float) -> tuple[float, float]:
    """Eccentricity ratio and line-of-centres angle phi [rad] (phi = 0 at the centre)."""
    eps = math.hypot(x, y) / clearance
    if not eps < 1.0:
        raise ConfigError(f"journal position (x, y) must satisfy hypot(x, y) < clearance, got eps={eps!r}")
    return eps, math.atan2(y, x)


def _antiderivatives(psi: float, eps: float) -> tuple[float, float, float]:
    """Continuous antiderivatives of sin cos/u^3, sin^2/u^3, cos^2/u^3 with u = 1 - eps cos(psi).

    Built from J1 = int dpsi/u (written with atan so it is continuous in psi), the reductions
    J2 = (J1 + eps sin/u)/(1-eps^2), J3 = (eps sin/u^2 + 3 J2 - J1)/(2 (1-eps^2)) and
    int sin^2/u^3 = (J1 + sin (eps - cos)/u^2)/(2 (1-eps^2)); no division by eps anywhere.
    """
    s, c = math.sin(psi), math.cos(psi)
    u = 1.0 - eps * c
    q = 1.0 - eps * eps
    k = math.sqrt((1.0 + eps) / (1.0 - eps))
    j1 = (psi + 2.0 * math.atan((k - 1.0) * s / ((1.0 + k) + (1.0 - k) * c))) / math.sqrt(q)
    j2 = (j1 + eps * s / u) / q
    j3 = (eps * s / u**2 + 3.0 * j2 - j1) / (2.0 * q)
    i_sc = -c * c / (2.0 * u * u)
    i_ss = (j1 + s * (eps - c) / u**2) / (2.0 * q)
    return i_sc, i_ss, j3 - i_ss


def short_bearing_force(x, y, vx, vy, *, radius, length, clearance, viscosity, omega):
    """Short-bearing (Ocvirk 1952) dynamic film force on the journal, half-Sommerfeld, -> (Fx, Fy) [N].

    Dropping the circumferential pressure-flow term of Reynolds' equation leaves
    ``h^3/(12 mu) d2p/dz2 = (omega/2) dh/dtheta + dh/dt`` whence, with p(+-L/2) = 0,
    ``p = (3 mu / h^3) (z^2 - L^2/4) (omega dh/dtheta + 2 dh/dt)``, clipped to p >= 0.
    In line-of-centres form ``omega dh/dtheta + 2 dh/dt = a sin(psi) - b cos(psi)`` with
    ``a = e (omega - 2 phi_dot) = e omega - 2 v_t`` and ``b = 2 e_dot = 2 v_r`` (v_r, v_t: the radial
    and tangential journal-centre velocities), so the pressure is positive exactly where
    ``a sin(psi) - b cos(psi) < 0``: a half circumference psi in (beta - pi, beta), beta = atan2(b, a).
    This pi film is not fixed at psi in (-pi, 0) (the textbook static choice) but follows the
    velocities: its edges are the two angles where the full-film pressure changes sign, so the
    clipped pressure is integrated exactly. Integrating z first (int (z^2 - L^2/4) dz = -L^3/6):

        F_r = mu R L^3 / (2 C^3) [a I_sc - b I_cc],   F_t = mu R L^3 / (2 C^3) [a I_ss - b I_sc],

    with I_sc, I_ss, I_cc the integrals of sin cos, sin^2, cos^2 over (1 - eps cos psi)^3 across the film,
    evaluated in closed form. For the static film (b = 0) this is the classical result (Hamrock,
    Fundamentals of Fluid Film Lubrication, short-bearing theory)
    ``F_r = -mu U L^3 eps^2 / (C^2 (1-eps^2)^2)``, ``F_t = pi mu U L^3 eps / (4 C^2 (1-eps^2)^1.5)``, and
    with the film fixed at (-pi, 0) the dynamic forms with (omega - 2 phi_dot) and eps_dot terms.
    At eps = 0 the line of centres is taken along +x (phi = 0); the result is the squeeze-only film.
    omega may be 0 (pure squeeze).
    """
    _check_positive(radius=radius, length=length, clearance=clearance, viscosity=viscosity)
    if not (np.isfinite(omega) and omega >= 0):
        raise ConfigError(f"omega must be a finite number >= 0, got {omega!r}")
    eps, phi = _polar(x, y, clearance)
    cp, sp = math.cos(phi), math.sin(phi)
    v_r, v_t = vx * cp + vy * sp, -vx * sp + vy * cp
    a, b = eps * clearance * omega - 2.0 * v_t, 2.0 * v_r
    if a == 0.0 and b == 0.0:
        return 0.0, 0.0
    beta = math.atan2(b, a)
    hi, lo = _antiderivatives(beta, eps), _antiderivatives(beta - math.pi, eps)
    i_sc, i_ss, i_cc = (h - l for h, l in zip(hi, lo))
    scale = viscosity * radius * length**3 / (2.0 * clearance**3)
    f_r, f_t = scale * (a * i_sc - b * i_cc), scale * (a * i_ss - b * i_sc)
    return f_r * cp - f_t * sp, f_r * sp + f_t * cp


def short_bearing_load(eps, *, radius, length, clearance, viscosity, omega):
    """Static short-bearing (Ocvirk 1952) load capacity and attitude angle -> (W [N], attitude [deg]).

    ``W = mu omega R L^3 / (4 C^2) * eps / (1-eps^2)^2 * sqrt(16 eps^2 + pi^2 (1-eps^2))`` and
    ``tan(attitude) = pi sqrt(1-eps^2) / (4 eps)`` (Hamrock, Fundamentals of Fluid Film Lubrication).
    The attitude angle is measured from the load direction to the journal displacement, positive in
    the sense of rotation; it lies in (0, 90] deg (90 deg at eps = 0, where W = 0).
    """
    _check_eps(eps)
    _check_positive(radius=radius, length=length, clearance=clearance, viscosity=viscosity, omega=omega)
    q = 1.0 - eps * eps
    w = viscosity * omega * radius * length**3 / (4.0 * clearance**2) * eps / q**2 * math.sqrt(
        16.0 * eps * eps + math.pi**2 * q)
    return w, math.degrees(math.atan2(math.pi * math.sqrt(q), 4.0 * eps))


def short_bearing_eccentricity(load, *, radius, length, clearance, viscosity, omega):
    """Eccentricity ratio eps in [0, 1) at which the short bearing carries ``load`` [N] (brentq inverse
    of :func:`short_bearing_load`, whose W(eps) rises monotonically from 0 to infinity)."""
    _check_positive(radius=radius, length=length, clearance=clearance, viscosity=viscosity, omega=omega)
    if not (np.isfinite(load) and load >= 0):
        raise ConfigError(f"load must be a finite number >= 0, got {load!r}")
    if load == 0:
        return 0.0
    geo = dict(radius=radius, length=length, clearance=clearance, viscosity=viscosity, omega=omega)
    f = lambda e: short_bearing_load(e, **geo)[0] - load  # noqa: E731
    hi = 1.0 - 1e-15
    if f(hi) < 0:
        raise ConfigError(f"load={load!r} N needs eps beyond 1 - 1e-15")
    return brentq(f, 0.0, hi, xtol=1e-15, rtol=1e-15, maxiter=500)


class ShortBearingCoefficients(NamedTuple):
    stiffness_N_m: np.ndarray  # K[i, j] = -dF_i/dq_j, fixed (x, y) frame
    damping_N_s_m: np.ndarray  # C[i, j] = -dF_i/dvq_j
    position_m: np.ndarray  # equilibrium journal centre (x, y)
    load_N: float  # static load magnitude W
    attitude_angle_deg: float  # load direction -> displacement, positive in the sense of rotation


def short_bearing_coefficients(eps, *, radius, length, clearance, viscosity, omega,
                               load_direction_deg=-90.0) -> ShortBearingCoefficients:
    """Linearised stiffness and damping of the short (Ocvirk) bearing at static equilibrium.

    The journal sits at eccentricity ratio ``eps`` where the film force balances an external load
    applied to the journal in direction ``load_direction_deg`` (from +x, CCW): F_film = -W_ext.
    The displacement lies at the attitude angle from the load direction, in the sense of rotation
    (CCW, positive): for a downward load (-90 deg) the journal goes down and to the right (x > 0, y < 0).
    Convention dF = -K dq - C dq_dot; K and C are central finite differences of the closed-form
    :func:`short_bearing_force` (steps 1e-6 C in position and 1e-6 C omega in velocity).
    Reduces to the classical dimensionless short-bearing coefficients (e.g. Friswell et al.,
    Dynamics of Rotating Machines) in the load frame.
    """
    _check_eps(eps)
    _check_positive(radius=radius, length=length, clearance=clearance, viscosity=viscosity, omega=omega)
    geo = dict(radius=radius, length=length, clearance=clearance, viscosity=viscosity, omega=omega)
    fr, ft = short_bearing_force(eps * clearance, 0.0, 0.0, 0.0, **geo)  # line of centres along +x
    gamma = math.atan2(ft, fr) if eps > 0 else math.pi / 2  # film-force direction relative to e_r
    lam = math.radians(load_direction_deg)
    phi = lam + math.pi - gamma  # film force must point opposite to the load
    q0 = np.array([math.cos(phi), math.sin(phi)]) * eps * clearance
    state = np.concatenate([q0, np.zeros(2)])
    steps = [1e-6 * clearance] * 2 + [1e-6 * clearance * omega] * 2
    jac = np.empty((2, 4))
    for j, d in enumerate(steps):
        sp, sm = state.copy(), state.copy()
        sp[j] += d
        sm[j] -= d
        jac[:, j] = (np.array(short_bearing_force(*sp, **geo)) - np.array(short_bearing_force(*sm, **geo))) / (2 * d)
    attitude = math.degrees(math.remainder(math.pi - gamma, 2 * math.pi))
    return ShortBearingCoefficients(-jac[:, :2], -jac[:, 2:], q0, math.hypot(fr, ft), attitude)


def long_bearing_force(x, y, *, radius, length, clearance, viscosity, omega):
    """Infinitely-long bearing (Sommerfeld 1904), static, half-Sommerfeld film -> (Fx, Fy) [N].

    Axial flow neglected: ``d/dtheta(h^3 dp/dtheta) = 6 mu omega R^2 dh/dtheta``; the full-film
    Sommerfeld pressure is positive on the converging half psi in (-pi, 0), the negative half is
    dropped. With U = omega R the force components (Hamrock, Fundamentals of Fluid Film Lubrication;
    checked against quadrature of the Sommerfeld pressure) are

        F_r = -12 mu U R^2 L eps^2 / (C^2 (2 + eps^2) (1 - eps^2))      (towards the bearing centre)
        F_t = 6 pi mu U R^2 L eps / (C^2 (2 + eps^2) sqrt(1 - eps^2))   (90 deg ahead, sense of rotation)
    """
    _check_positive(radius=radius, length=length, clearance=clearance, viscosity=viscosity, omega=omega)
    eps, phi = _polar(x, y, clearance)
    k = viscosity * omega * radius**3 * length / (clearance**2 * (2.0 + eps * eps))
    f_r = -12.0 * k * eps * eps / (1.0 - eps * eps)
    f_t = 6.0 * math.pi * k * eps / math.sqrt(1.0 - eps * eps)
    cp, sp = math.cos(phi), math.sin(phi)
    return f_r * cp - f_t * sp, f_r * sp + f_t * cp


def sommerfeld_number(load, *, radius, length, clearance, viscosity, omega):
    """Sommerfeld number S = mu N L D / W (R/C)^2, N = omega/(2 pi) [rev/s], D = 2R (dimensionless)."""
    _check_positive(load=load, radius=radius, length=length, clearance=clearance, viscosity=viscosity,
                    omega=omega)
    return viscosity * omega / (2 * math.pi) * length * 2 * radius / load * (radius / clearance) ** 2
