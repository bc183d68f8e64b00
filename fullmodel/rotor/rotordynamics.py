"""Linear rotordynamics of a ``rotor.Rotor`` on bearings: damped modes, Campbell diagram,
critical speeds, unbalance response and the API 617 figures.

A bearing acts at a node through its speed-dependent 2 x 2 stiffness and damping
(``dF = -K dq - C dq/dt`` on x, y), e.g. from the full bearing model at each speed
(``full_model_bearing``, cached per speed). Eigenvalues lambda of the first-order form give
the damped natural frequency Im(lambda) [rad/s] and the logarithmic decrement
``-2 pi Re(lambda) / Im(lambda)``; the whirl direction follows from the mode's orbit
(forward: the spin's sense, counter-clockwise about +z). SI units.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Callable

import numpy as np
import scipy.linalg as sla

from .fe_rotor import NODE_DOF, Rotor

Coefficients = Callable[[float], tuple[np.ndarray, np.ndarray]]  # omega -> (K, C) 2 x 2


@dataclass(frozen=True)
class LinearBearing:
    node: int
    coefficients: Coefficients


def constant_bearing(node: int, k: float, c: float = 0.0, k_cross: float = 0.0) -> LinearBearing:
    K = np.array([[k, k_cross], [-k_cross, k]])
    C = np.diag([c, c])
    return LinearBearing(node, lambda omega: (K, C))


def full_model_bearing(node: int, case_at_speed: Callable[[float], object]) -> LinearBearing:
    """Bearing K, C from the full model: ``case_at_speed(omega)`` gives the bearing ``Case``
    at that speed (and its static load); results are cached per speed."""
    from tpjb.fullmodel.static import solve_static

    @lru_cache(maxsize=4096)
    def coeffs(omega: float):
        r = solve_static(case_at_speed(omega))
        return np.array(r.stiffness_N_m)[:2, :2], np.array(r.damping_N_s_m)[:2, :2]

    return LinearBearing(node, lambda omega: coeffs(round(float(omega), 9)))


def system(rotor: Rotor, bearings: list[LinearBearing], omega: float):
    """(M, C, K) of the rotor-bearing system at spin speed omega (C includes Omega G)."""
    M = rotor.M
    C = rotor.C + omega * rotor.G
    K = rotor.K.copy()
    C = C.copy()
    for b in bearings:
        Kb, Cb = b.coefficients(omega)
        i = NODE_DOF * b.node
        K[i:i + 2, i:i + 2] += Kb
        C[i:i + 2, i:i + 2] += Cb
    return M, C, K


@dataclass
class Modes:
    """Damped modes at one speed, sorted by frequency (positive-frequency roots only)."""

    eigenvalues: np.ndarray  # lambda [1/s]
    frequency_rad_s: np.ndarray  # Im(lambda)
    log_decrement: np.ndarray
    forward: np.ndarray  # bool: forward whirl
    shapes: np.ndarray  # (n_dof, n_modes) complex


def damped_modes(rotor: Rotor, bearings: list[LinearBearing], omega: float,
                 n_modes: int = 8) -> Modes:
    M, C, K = system(rotor, bearings, omega)
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    lam, vec = sla.eig(A)
    keep = lam.imag > 1e-7 * np.abs(lam)  # oscillatory roots; overdamped ones are real
    lam, vec = lam[keep], vec[:n, keep]
    order = np.argsort(lam.imag)[:n_modes]
    lam, vec = lam[order], vec[:, order]
    x, y = vec[0::NODE_DOF], vec[1::NODE_DOF]
    return Modes(lam, lam.imag, -2 * np.pi * lam.real / lam.imag, _forward(lam, x, y), vec)


# eigenvalues closer than this (relative) are one whirl pair: a stiff rotor's degenerate pair
# comes out of eig split by up to ~1e-4 (round-off of its conditioning)
WHIRL_PAIR_RTOL = 1e-3


def _forward(lam, x, y) -> np.ndarray:
    """Forward whirl per mode: more of its orbit turns with the spin (|x + i y| > |x - i y|).

    An isotropic rotor's forward and backward orbits share one frequency at rest, and eig
    returns any mixture of the two (planar orbits, which are neither). Modes ``lam`` (sorted
    by frequency) closer than ``WHIRL_PAIR_RTOL`` are therefore judged together: the forward
    fractions mu of their span (f c = mu (f + b) c, f and b the forward and backward
    contents) say how many are forward, and the higher frequencies are (gyroscopic
    stiffening raises the forward whirl)."""
    f, b = x + 1j * y, x - 1j * y
    fwd = np.sum(np.abs(f) ** 2, axis=0) > np.sum(np.abs(b) ** 2, axis=0)
    i = 0
    while i < lam.size:
        j = i + 1
        while j < lam.size and abs(lam[j] - lam[j - 1]) <= WHIRL_PAIR_RTOL * abs(lam[j - 1]):
            j += 1
        if j - i > 1:
            F, B = f[:, i:j].conj().T @ f[:, i:j], b[:, i:j].conj().T @ b[:, i:j]
            mu = sla.eigh(F, F + B, eigvals_only=True)
            n_fwd = int(np.sum(mu > 0.5))
            fwd[i:j] = np.arange(j - i) >= j - i - n_fwd
        i = j
    return fwd


def undamped_frequencies(rotor: Rotor, bearings: list[LinearBearing] = (), omega: float = 0.0,
                         fixed_dofs=()) -> np.ndarray:
    """Natural frequencies [rad/s] of K q = w^2 M q (no damping, no gyroscopics), with the
    listed degrees of freedom held at zero (supports)."""
    M, _, K = system(rotor, list(bearings), omega)
    free = np.setdiff1d(np.arange(M.shape[0]), np.asarray(fixed_dofs, int))
    w2 = sla.eigh(K[np.ix_(free, free)], M[np.ix_(free, free)], eigvals_only=True)
    return np.sqrt(np.clip(w2, 0.0, None))


@dataclass
class Campbell:
    speeds_rad_s: np.ndarray
    frequency_rad_s: np.ndarray  # (n_speeds, n_modes)
    log_decrement: np.ndarray
    forward: np.ndarray

    def critical_speeds(self, max_log_decrement: float = 1.26) -> list[float]:
        """Speeds [rad/s] where a forward mode's damped frequency crosses the 1x line.

        Modes damped beyond ``max_log_decrement`` (default 1.26 = 2 pi 0.2, the damping of an
        API 617 amplification factor of 2.5) are not critical. Modes are not tracked by index
        (sorting swaps them); instead the forward underdamped frequencies at each speed are
        sorted, and a crossing is where the number of them below the speed grows.
        """
        s = self.speeds_rad_s
        ok = self.forward & (self.log_decrement <= max_log_decrement) & (self.frequency_rad_s > 0)
        F = [np.sort(self.frequency_rad_s[k][ok[k]]) for k in range(s.size)]
        below = [int(np.sum(f < w)) for f, w in zip(F, s)]
        out = []
        for k in range(s.size - 1):
            for j in range(below[k], below[k + 1]):
                if j < F[k].size and j < F[k + 1].size:
                    d0, d1 = F[k][j] - s[k], F[k + 1][j] - s[k + 1]
                    t = d0 / (d0 - d1) if d0 != d1 else 0.5
                    out.append(float(s[k] + np.clip(t, 0, 1) * (s[k + 1] - s[k])))
        return out


def campbell(rotor: Rotor, bearings: list[LinearBearing], speeds, n_modes: int = 8) -> Campbell:
    speeds = np.asarray(speeds, float)
    f, d, fw = (np.zeros((speeds.size, n_modes)) for _ in range(3))
    for k, w in enumerate(speeds):
        m = damped_modes(rotor, bearings, w, n_modes)
        j = m.frequency_rad_s.size
        f[k, :j], d[k, :j], fw[k, :j] = m.frequency_rad_s, m.log_decrement, m.forward
    return Campbell(speeds, f, d, fw.astype(bool))


def unbalance_response(rotor: Rotor, bearings: list[LinearBearing], speeds) -> np.ndarray:
    """Complex steady amplitudes (n_speeds, n_dof) of the synchronous unbalance response."""
    speeds = np.asarray(speeds, float)
    out = np.zeros((speeds.size, rotor.n_dof), complex)
    for k, w in enumerate(speeds):
        M, C, K = system(rotor, bearings, w)
        out[k] = np.linalg.solve(-w * w * M + 1j * w * C + K, rotor.unbalance_force(w))
    return out


def major_semi_axis(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Major semi-axis of the ellipse (Re(x e^{iwt}), Re(y e^{iwt})) for complex x, y."""
    fwd, bwd = np.abs(x + 1j * y) / 2, np.abs(x - 1j * y) / 2
    return fwd + bwd


def amplification_factor(speeds, amplitude) -> list[dict]:
    """API 617 half-power figures at each peak: critical speed N_c, amplification factor
    AF = N_c / (N_2 - N_1) with N_1, N_2 at peak / sqrt(2), and the separation margin the
    standard asks of an operating speed for that AF (0 for AF < 2.5)."""
    s, a = np.asarray(speeds, float), np.asarray(amplitude, float)
    out = []
    for k in np.flatnonzero((a[1:-1] > a[:-2]) & (a[1:-1] >= a[2:])) + 1:
        half = a[k] / np.sqrt(2)
        lo = k
        while lo > 0 and a[lo] > half:
            lo -= 1
        hi = k
        while hi < a.size - 1 and a[hi] > half:
            hi += 1
        if a[lo] > half or a[hi] > half:
            continue  # the peak's half-power band leaves the sweep
        n1 = np.interp(half, [a[lo], a[lo + 1]], [s[lo], s[lo + 1]])
        n2 = np.interp(half, [a[hi], a[hi - 1]], [s[hi], s[hi - 1]])
        af = s[k] / (n2 - n1)
        sm = 0.0 if af < 2.5 else 17.0 * (1 - 1 / (af - 1.5))
        out.append({"critical_rad_s": float(s[k]), "amplification_factor": float(af),
                    "required_separation_margin_pct": float(sm), "peak_m": float(a[k])})
    return out
