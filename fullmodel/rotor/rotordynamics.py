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

from tpjb.budget import check
from tpjb.errors import ConvergenceError
from tpjb.schema import check_integer

from .fe_rotor import NODE_DOF, Rotor

Coefficients = Callable[[float], tuple[np.ndarray, np.ndarray]]  # omega -> (K, C) 2 x 2


@dataclass(frozen=True)
class LinearBearing:
    node: int
    coefficients: Coefficients
    solves: Callable[[], int] | None = None  # bearing-model solves so far (None: closed form)


def bearing_solves(bearings) -> int:
    """Bearing-model solves the bearings have made so far (one per bearing and new speed)."""
    return sum(b.solves() for b in bearings if b.solves is not None)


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

    return LinearBearing(node, lambda omega: coeffs(round(float(omega), 9)),
                         lambda: coeffs.cache_info().misses)


def system(rotor: Rotor, bearings: list[LinearBearing], omega: float):
    """(M, C, K) of the rotor-bearing system at spin speed omega (C includes Omega G). Every
    speed of a sweep comes here: the open wall-time budget is checked (``tpjb.budget``)."""
    check(f"rotor analysis at {omega * 30 / np.pi:.0f} rpm")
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
    with np.errstate(all="ignore"):
        A = np.block([[np.zeros((n, n)), np.eye(n)],
                       [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    if not np.isfinite(A).all():
        raise ConvergenceError(f"rotor analysis at {omega * 30 / np.pi:.0f} rpm: the system "
                               "matrices M^-1 K, M^-1 C are not finite (a mass, stiffness or "
                               "damping far outside a rotor's range)")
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


def check_modes(rotor: Rotor, n_modes, field: str = "n_modes") -> int:
    """``n_modes`` as the number of modes to track: an integer from 1 to the rotor's degrees
    of freedom (its most damped modes), else a one-line ConfigError naming ``field``."""
    return check_integer(n_modes, field, 1, rotor.n_dof)


def campbell(rotor: Rotor, bearings: list[LinearBearing], speeds, n_modes: int = 8) -> Campbell:
    """Damped modes at each speed: (n_speeds, n_modes) arrays; a speed with fewer oscillatory
    modes than ``n_modes`` (the others overdamped) has NaN (and not forward) in their place."""
    n_modes = check_modes(rotor, n_modes)
    speeds = np.asarray(speeds, float)
    f, d = (np.full((speeds.size, n_modes), np.nan) for _ in range(2))
    fw = np.zeros((speeds.size, n_modes), bool)
    for k, w in enumerate(speeds):
        m = damped_modes(rotor, bearings, w, n_modes)
        j = m.frequency_rad_s.size
        f[k, :j], d[k, :j], fw[k, :j] = m.frequency_rad_s, m.log_decrement, m.forward
    return Campbell(speeds, f, d, fw)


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


def phase_lag_deg(rotor: Rotor, response: np.ndarray, node: int, axis: int = 0) -> np.ndarray:
    """Phase lag [deg, in [0, 360)] of a probe's synchronous response (``axis`` 0: x, 1: y)
    at ``node`` behind the first unbalance's heavy spot, as a keyphasor reads it: a
    single-degree-of-freedom rotor lags by 90 deg at its undamped natural frequency.
    ``response``: (n_speeds, n_dof) complex, from ``unbalance_response``."""
    ref = rotor.unbalances[0].phase_rad if rotor.unbalances else 0.0
    # the heavy spot's force leads in y by a quarter turn (f_y = -i f_x): compare like with like
    q = np.asarray(response)[:, NODE_DOF * node + axis] * (1j if axis == 1 else 1.0)
    return np.degrees(ref - np.angle(q)) % 360.0


def _peaks(s: np.ndarray, a: np.ndarray) -> list[dict]:
    """Every sampled maximum of ``a`` that is the highest point of its own half-power band,
    with that band's bracketing samples; ``open`` where the band leaves the sweep (no AF).
    A maximum on the flank of a higher one has no band of its own (API 617's half-power
    method needs the response to fall to peak / sqrt(2) on both sides)."""
    out = []
    top = np.r_[a[0] > a[1], (a[1:-1] > a[:-2]) & (a[1:-1] >= a[2:]), a[-1] > a[-2]]
    for k in np.flatnonzero(top):
        half = a[k] / np.sqrt(2)
        lo = k
        while lo > 0 and a[lo] > half:
            lo -= 1
        hi = k
        while hi < a.size - 1 and a[hi] > half:
            hi += 1
        if a[lo:hi + 1].max() > a[k]:
            continue
        wc, top = _vertex(s, a, k)
        p = {"k": int(k), "lo": int(lo), "hi": int(hi), "samples": tuple(s[lo:hi + 1]),
             "critical_rad_s": wc, "peak_m": top, "open": bool(a[lo] > half or a[hi] > half)}
        if not p["open"]:
            # 1 / a^2 is near quadratic in speed across a resonance (a single-DOF mode's
            # |k - m w^2 + i c w|^2 / (m e w^2)^2), so it interpolates better than a does
            y, yh = a ** -2.0, 2.0 / top**2
            n1 = np.interp(yh, [y[lo + 1], y[lo]], [s[lo + 1], s[lo]])
            n2 = np.interp(yh, [y[hi - 1], y[hi]], [s[hi - 1], s[hi]])
            p["half_power_rad_s"] = [float(n1), float(n2)]
            p["amplification_factor"] = float(wc / (n2 - n1))
        out.append(p)
    return out


def _vertex(s, a, k) -> tuple[float, float]:
    """(speed, amplitude) of the peak at sample ``k``: the vertex of the parabola in 1 / a^2
    through its three samples (exact for a single-DOF resonance's 1 / a^2 near its minimum),
    or the sample itself at the sweep's ends or where the parabola does not open upward
    inside the two neighbouring intervals."""
    if 0 < k < s.size - 1:
        x, y = s[k - 1:k + 2], a[k - 1:k + 2] ** -2.0
        c2, c1, c0 = np.polyfit(x - s[k], y, 2)
        if c2 > 0:
            dx = -c1 / (2 * c2)
            ym = c0 - c1 * c1 / (4 * c2)
            if x[0] - s[k] <= dx <= x[2] - s[k] and ym > 0 and ym ** -0.5 >= a[k]:
                return float(s[k] + dx), float(ym ** -0.5)
    return float(s[k]), float(a[k])


def required_separation_margin(af: float, above: bool = False) -> float:
    """API 617's required separation margin [%] of a critical with amplification factor
    ``af`` from the operating range: 17 (1 - 1 / (AF - 1.5)) below the minimum operating
    speed, 10 + that above the maximum continuous speed; none (0) for AF < 2.5."""
    if af < 2.5:
        return 0.0
    return (10.0 if above else 0.0) + 17.0 * (1 - 1 / (af - 1.5))


def amplification_factor(speeds, amplitude) -> list[dict]:
    """API 617 half-power figures at each peak: critical speed N_c, amplification factor
    AF = N_c / (N_2 - N_1) with N_1, N_2 at peak / sqrt(2) (``half_power_rad_s``), and the
    separation margin the standard asks of an operating speed above that critical for that AF
    (0 for AF < 2.5). Peaks whose half-power band leaves the sweep are left out."""
    out = []
    for p in _peaks(np.asarray(speeds, float), np.asarray(amplitude, float)):
        if not p["open"]:
            out.append({"critical_rad_s": p["critical_rad_s"],
                        "amplification_factor": p["amplification_factor"],
                        "required_separation_margin_pct":
                            required_separation_margin(p["amplification_factor"]),
                        "peak_m": p["peak_m"], "half_power_rad_s": p["half_power_rad_s"]})
    return out


def separation_margin(peak: dict, operating_rad_s) -> dict:
    """``peak`` (from ``amplification_factor``) with the API 617 separation margins from the
    operating range [min, max] (rad/s): ``separation_margin_pct``, the actual one (below the
    range (N_min - N_c) / N_min, above it (N_c - N_max) / N_max, negative inside it), the
    required one for the critical's side of the range, and whether the actual meets it."""
    lo, hi = operating_rad_s
    nc, af = peak["critical_rad_s"], peak["amplification_factor"]
    above = nc > hi or (nc >= lo and nc - lo > hi - nc)
    actual = 100 * ((nc - hi) / hi if above else (lo - nc) / lo)
    req = required_separation_margin(af, above)
    return {**peak, "separation_margin_pct": float(actual),
            "required_separation_margin_pct": float(req),
            "separation_margin_met": bool(af < 2.5 or actual >= req)}


@dataclass
class UnbalanceSweep:
    """Unbalance response on a speed grid refined until each peak's AF is resolved."""

    speeds_rad_s: np.ndarray  # sorted: the given grid and the speeds added
    response: np.ndarray  # (n_speeds, n_dof) complex
    peaks: dict  # node -> list of peak dicts (``amplification_factor``'s, plus convergence)
    n_given: int  # speeds of the given grid
    n_added: int  # speeds added by the refinement
    limited: list  # one line per peak the grid still limits (also issued as warnings)


def _half_power_width(rotor, bearings, wc: float) -> tuple[float, float]:
    """(critical, half-power width) [rad/s] of the forward mode crossing 1x near ``wc``: two
    fixed-point steps w <- w_d(w) move the crossing onto the mode's own frequency (the
    Campbell grid interpolates it linearly), and the width is 2 zeta w with the mode's
    damping ratio (zeta = delta / sqrt(4 pi^2 + delta^2)), i.e. w / AF for a light mode."""
    zeta = 0.05
    for _ in range(2):
        m = damped_modes(rotor, bearings, wc)
        fwd = np.flatnonzero(m.forward)
        if fwd.size == 0:
            break
        j = fwd[np.argmin(np.abs(m.frequency_rad_s[fwd] - wc))]
        d = m.log_decrement[j]
        zeta = d / np.sqrt(4 * np.pi**2 + d * d)
        wc = float(m.frequency_rad_s[j])
    return wc, 2 * zeta * wc


def resolve_unbalance(rotor: Rotor, bearings: list[LinearBearing], speeds, nodes,
                      critical_speeds=(), rtol: float = 0.02, max_added: int = 200,
                      operating_rad_s=None) -> UnbalanceSweep:
    """Unbalance response at ``nodes`` with each peak resolved: the grid ``speeds`` plus, per
    damped critical speed (``critical_speeds``, e.g. ``Campbell.critical_speeds()``), nine
    speeds across its half-power band estimated from the mode's damping; then each peak's
    two neighbouring intervals and the two bracketing its half-power points are halved until
    its amplification factor and peak amplitude change by less than ``rtol`` between
    refinements. Halving these intervals cuts the error of the sampled peak and of the
    interpolated half-power points about fourfold, so the last change bounds the error.

    Each added speed costs the bearings a solve at that speed (full-model bearings are
    solved there, not interpolated); ``max_added`` bounds them. Peaks the grid still limits
    (at its end, a half-power band leaving it, or unconverged within ``max_added``) are
    listed in ``limited`` and issued as ``ResolutionWarning``."""
    import warnings

    from tpjb.errors import ResolutionWarning

    base = np.unique(np.asarray(speeds, float))
    w0, w1 = base[0], base[-1]
    grid = set(base.tolist())
    for wc in critical_speeds:
        wc, bw = _half_power_width(rotor, bearings, float(wc))
        grid.update(w for w in wc + bw / 2 * np.arange(-4, 5) if w0 <= w <= w1)
    cache: dict[float, np.ndarray] = {}
    history: dict[int, list[dict]] = {n: [] for n in nodes}
    while True:
        s = np.array(sorted(grid))
        new = [w for w in s if w not in cache]
        if new:
            cache.update(zip(new, unbalance_response(rotor, bearings, new)))
        R = np.array([cache[w] for w in s])
        want, found = set(), {}
        for n in nodes:
            found[n] = _peaks(s, major_semi_axis(R[:, NODE_DOF * n], R[:, NODE_DOF * n + 1]))
            for p in found[n]:
                _converge(p, history[n], rtol)
                if not (p["converged"] or p["open"]):  # an open band cannot close inside the sweep
                    for i in {p["k"] - 1, p["k"], p["lo"], p["hi"] - 1}:
                        if 0 <= i < s.size - 1:
                            want.add(0.5 * (s[i] + s[i + 1]))
        history = found
        want -= grid
        room = max_added - (len(grid) - base.size)
        if not want or room <= 0:
            break
        grid.update(sorted(want)[:room])
    peaks, limited = {}, []
    for n in nodes:
        peaks[n] = []
        for p in found[n]:
            rpm = p["critical_rad_s"] * 30 / np.pi
            if p["k"] in (0, s.size - 1):
                limited.append(f"unbalance response at node {n} still rises at the sweep's "
                               f"{'start' if p['k'] == 0 else 'end'}, {rpm:.0f} rpm: a "
                               "critical speed beyond it is not resolved (widen "
                               "analysis.speeds_rpm)")
                continue
            if p["open"]:
                limited.append(f"unbalance response at node {n}: the peak at {rpm:.0f} rpm has "
                               "its half-power band past the sweep's end, no amplification "
                               "factor (widen analysis.speeds_rpm)")
                continue
            if not p["converged"]:
                limited.append(f"unbalance response at node {n}: the peak at {rpm:.0f} rpm is "
                               f"not resolved within {max_added} added speeds (amplification "
                               f"factor {p['amplification_factor']:.2f}, last change "
                               f"{100 * p['af_change']:.1f} %)")
            q = {"critical_rad_s": p["critical_rad_s"],
                 "amplification_factor": p["amplification_factor"],
                 "required_separation_margin_pct":
                     required_separation_margin(p["amplification_factor"]),
                 "peak_m": p["peak_m"], "half_power_rad_s": p["half_power_rad_s"],
                 "converged": p["converged"], "af_change": p["af_change"]}
            peaks[n].append(q if operating_rad_s is None else separation_margin(q, operating_rad_s))
    for line in limited:
        warnings.warn(line, ResolutionWarning, stacklevel=2)
    return UnbalanceSweep(s, R, peaks, int(base.size), int(s.size - base.size), limited)


def _converge(p: dict, previous: list[dict], rtol: float) -> None:
    """Mark ``p`` converged when the same peak of the previous round (the one whose
    half-power band holds it) had an AF and peak within ``rtol``. A peak whose samples did
    not change since (another peak's refinement made the round) keeps its verdict: the same
    samples agreeing with themselves prove nothing."""
    p["converged"], p["af_change"] = False, float("inf")
    if p["open"]:
        return
    for q in previous:
        if q["open"]:
            continue
        n1, n2 = q["half_power_rad_s"]
        if not n1 <= p["critical_rad_s"] <= n2:
            continue
        if q["samples"] == p["samples"]:
            p["converged"], p["af_change"] = q["converged"], q["af_change"]
            return
        af = p["amplification_factor"]
        d_af = abs(af - q["amplification_factor"]) / af
        d_pk = abs(p["peak_m"] - q["peak_m"]) / p["peak_m"]
        p["af_change"] = float(d_af)
        p["converged"] = bool(max(d_af, d_pk) < rtol)
        return
