"""Morton-effect loop: the journal hot spot's thermal bow fed back into the FE rotor.

A journal on a synchronous orbit gets a hot spot (``journal``); the hot side expands and
bows the shaft over the bearing's length; the bow turns with the shaft, so it loads the rotor
synchronously, like an unbalance; the rotor's response moves the journal, which changes the
hot spot. In the linear regime every link is a complex number per speed W [rad/s], with the
synchronous convention of ``rotor.Rotor.unbalance_force``: ``x = Re(X e^{i W t})``, and a
vector turning with the shaft at angle ``b`` is ``v = r e^{i b}`` with ``(X, Y) = (v, -i v)``.

1. **Orbit -> hot spot** (``journal.hot_spot_vector``, complex-linear in the journal orbit
   (X, Y) for small orbits): ``h = a_x X + a_y Y`` [K], ``|h|`` the temperature difference
   across the journal and ``arg h`` the hot side's angle. A forward circular orbit ``X_f``
   gives ``h = A X_f`` with ``A = a_x - i a_y`` [K/m]; ``arg A`` is the hot spot's angle from
   the high spot (negative: it lags).
2. **Hot spot -> bow:** a temperature linear across the diameter D, ``dT`` from side to side,
   gives the free thermal curvature ``alpha dT / D`` (beam theory: fibre strain ``alpha T``);
   the hot side is the convex one, so the shaft's curvature vector is ``kappa = -(alpha / D) h``
   [1/m], over the journal length L_j centred on the bearing node.
3. **Bow -> load -> orbit:** an element bent by a free curvature ``kappa_e`` is loaded by the
   end moments ``E I kappa_e`` (equal and opposite: exact for Euler-Bernoulli and Timoshenko
   elements, whose bending strain is the rotation's slope). The curvature is smeared over
   each element by the share of L_j it holds, so the total bend angle ``kappa L_j`` is kept
   on any mesh. The rotor with its bearings' K, C at W responds ``q = Z(W)^{-1} f``,
   ``Z = K - W^2 M + i W (C + W G)``; its bearing node's (X, Y) per unit ``kappa`` is ``r``.

The loop gain is ``G = -(alpha / D) (a_x r_x + a_y r_y)``: the hot spot that the bow of a
hot spot ``h`` produces is ``G h``. With a mechanical unbalance alone giving the orbit q0,
the steady synchronous state sums the geometric series ``q = q0 + r kappa0 (1 + G + G^2 +
...) = q0 + r kappa0 / (1 - G)``, ``kappa0 = -(alpha / D) a . q0``.

Stability criterion: the loop amplifies where ``|G| >= 1``, the threshold of the simplified
(steady, iterated) Morton analyses, Murphy & Lorenz 2010 (J. Vib. Acoust. 132(5), 051008)
and de Jongh 2008 (Proc. 37th Turbomachinery Symp.): the iteration bow -> orbit -> bow then
grows. The onset speed is where ``|G|`` first reaches 1: the sweep's first crossing, or an
earlier resonance peak above 1 between sampled speeds (each sampled local maximum is
searched for its peak), bisected to 1e-4 of the sweep. If the bow instead follows the hot
spot with a first-order thermal lag tau, ``tau dh/dt = G h + h0 - h``, the slow amplitude
grows where ``Re G > 1``; since ``Re G <= |G|``, that onset is never below the |G| one (both
are reported).

The hot-spot model freezes the bearing's static fields along the orbit (``journal``); the
bearing that heats is solved with its thermal case (``[morton]`` of ``rotor_config``), which
also gives its K, C at each speed; the other bearings keep their own. SI units throughout.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from tpjb.errors import ConfigError, ConvergenceError
from tpjb.schema import Int, Num, param
from .fe_rotor import NODE_DOF, Rotor
from .hot_spot import JournalSolid, hot_spot_vector, morton_effect
from .rotordynamics import LinearBearing, system


@dataclass
class MortonBearing:
    """The bearing whose journal heats: its index in ``RotorSystem.bearings``, its thermal case
    mapping (load = the bearing's static reaction), the journal solid, the hot-spot
    quadrature (``n_phases``) and the probe orbit [m] of the linear hot-spot coefficients."""

    index: int
    case: dict
    solid: JournalSolid = JournalSolid()
    speeds_rad_s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    n_phases: int = param(16, Int(ge=8, le=720), "hot-spot quadrature over the orbit")
    probe_m: float = param(1e-7, Num(gt=0.0, lt=1e-4), "probe orbit of the linear hot-spot "
                           "coefficients [m]", "probe_orbit_m")
    tolerance: float = param(1e-6, Num(gt=0.0, lt=0.1), "steady iteration: relative orbit "
                             "change")
    max_iterations: int = param(200, Int(ge=1, le=100000), "steady iteration: iterations")

    def __post_init__(self):
        # one thermal solve per speed: K, C for the rotor and the static fields of the hot spot
        self.at_speed = lru_cache(maxsize=4096)(self._solve)

    def _solve(self, omega: float):
        from tpjb.fullmodel.config import make_case
        from tpjb.fullmodel.static import solve_static

        d = copy.deepcopy(self.case)
        d["operating"]["speed_rpm"] = omega * 30 / math.pi
        case = make_case(d)
        return case, solve_static(case)

    def coefficients(self, omega: float):
        r = self.at_speed(round(float(omega), 9))[1]
        return np.array(r.stiffness_N_m)[:2, :2], np.array(r.damping_N_s_m)[:2, :2]

    def hot_spot(self, omega: float, orbit) -> complex:
        case, r = self.at_speed(round(float(omega), 9))
        return hot_spot_vector(case, r, orbit, self.n_phases, self.solid)

    def time_constant(self, omega: float) -> float:
        """tau [s] with which the hot spot follows the orbit: the journal's slowest
        circumferential conduction mode (``slowest_circumferential_mode``) with the film's
        feedback H of the journal model at ``omega``: ``tau = R^2 / (alpha lambda_1^2)``,
        alpha = k / (rho c)."""
        case, r = self.at_speed(round(float(omega), 9))
        H = morton_effect(case, r, (self.probe_m, self.probe_m), n_phases=self.n_phases,
                          solid=self.solid).film_feedback_W_m2K
        R, s = self.geometry.radius_m, self.solid
        lam = slowest_circumferential_mode(H * R / s.conductivity_W_mK)
        return R * R * s.density_kg_m3 * s.specific_heat_J_kgK / (s.conductivity_W_mK * lam**2)

    @property
    def geometry(self):
        """The case's ``BearingGeometry`` (journal radius, pad length, clearance [m])."""
        from tpjb.fullmodel.config import make_case

        if not hasattr(self, "_geometry"):
            self._geometry = make_case(self.case).geometry
        return self._geometry


@dataclass
class MortonLinks:
    """The links of the loop at one speed (complex, SI; see the module docstring)."""

    speed_rad_s: float
    hot_spot_x_K_m: complex        # a_x: hot spot per m of journal x amplitude
    hot_spot_y_K_m: complex        # a_y
    bow_per_K_1_m: float           # -alpha / D: shaft curvature per K of hot spot
    orbit_per_curvature_m2: np.ndarray  # r = (X, Y) at the bearing per 1/m of curvature
    mechanical_orbit_m: np.ndarray      # q0 = (X, Y) at the bearing from the unbalances

    @property
    def forward_hot_spot_K_m(self) -> complex:
        """A = a_x - i a_y: hot spot per m of forward circular orbit."""
        return self.hot_spot_x_K_m - 1j * self.hot_spot_y_K_m

    @property
    def gain(self) -> complex:
        a = np.array([self.hot_spot_x_K_m, self.hot_spot_y_K_m])
        return complex(self.bow_per_K_1_m * (a @ self.orbit_per_curvature_m2))

    def linear_steady_orbit(self) -> np.ndarray:
        """The geometric series' sum q0 + r kappa0 / (1 - G) (defined for G != 1)."""
        a = np.array([self.hot_spot_x_K_m, self.hot_spot_y_K_m])
        k0 = self.bow_per_K_1_m * (a @ self.mechanical_orbit_m)
        return self.mechanical_orbit_m + self.orbit_per_curvature_m2 * k0 / (1 - self.gain)

    def to_dict(self) -> dict:
        G, A = self.gain, self.forward_hot_spot_K_m
        return {"speed_rad_s": self.speed_rad_s, "gain_abs": abs(G),
                "gain_phase_deg": math.degrees(np.angle(G)), "gain_real": G.real,
                "hot_spot_K_per_m": abs(A), "hot_spot_phase_deg": math.degrees(np.angle(A)),
                "bow_per_K_1_m": self.bow_per_K_1_m,
                "orbit_per_curvature_m2": _pairs(self.orbit_per_curvature_m2),
                "mechanical_orbit_m": _pairs(self.mechanical_orbit_m)}


def _pairs(z) -> list:
    return [[float(v.real), float(v.imag)] for v in np.asarray(z, complex)]


def bow_load(rotor: Rotor, node: int, length_m: float) -> np.ndarray:
    """Complex nodal load [N, N m] of a unit forward curvature (1/m, x-plane ``w_x'' = 1``,
    ``w_y'' = -i``) over ``length_m`` centred on ``node``: per element the end moments
    ``E I kappa_e`` with ``kappa_e`` the curvature times the element's share of the length."""
    if not 0 < length_m:
        raise ConfigError(f"morton: the journal length must be > 0 m, got {length_m}")
    z = rotor.node_z
    lo, hi = z[node] - length_m / 2, z[node] + length_m / 2
    f = np.zeros(rotor.n_dof, complex)
    for k, el in enumerate(rotor.elements):
        share = max(0.0, min(z[k + 1], hi) - max(z[k], lo)) / el.length_m
        if share == 0.0:
            continue
        m = el.material.E_Pa * el.inertia * share
        a, b = NODE_DOF * k, NODE_DOF * (k + 1)
        # x-plane (x, theta_y): moments -m, +m on theta_y; y-plane on (y, -theta_x) with
        # curvature -i: the generalised force on theta_x is the negative of that on -theta_x
        f[a + 3] -= m
        f[b + 3] += m
        f[a + 2] += -1j * m
        f[b + 2] -= -1j * m
    return f


def links(rotor: Rotor, bearings: list[LinearBearing], mb: MortonBearing,
          omega: float) -> MortonLinks:
    """The loop's links at spin speed ``omega`` [rad/s]."""
    node = bearings[mb.index].node
    bs = list(bearings)
    bs[mb.index] = LinearBearing(node, mb.coefficients)
    M, C, K = system(rotor, bs, omega)
    Z = K - omega**2 * M + 1j * omega * C
    i = NODE_DOF * node
    r = np.linalg.solve(Z, bow_load(rotor, node, mb.geometry.length_m))[i:i + 2]
    q0 = np.linalg.solve(Z, rotor.unbalance_force(omega))[i:i + 2]
    p = mb.probe_m
    ax = mb.hot_spot(omega, (p, 0.0)) / p
    ay = mb.hot_spot(omega, (0.0, p)) / p
    return MortonLinks(float(omega), complex(ax), complex(ay),
                       -mb.solid.expansion_1_K / (2 * mb.geometry.radius_m), r, q0)


@dataclass
class MortonThreshold:
    links: list[MortonLinks]
    onset_rad_s: float | None        # lowest speed with |G| >= 1 (None: none in the sweep),
    onset_lag_rad_s: float | None    # and with Re G >= 1 (first-order thermal lag); both
                                     # refined between the sweep's speeds
    peaks: list[tuple[float, float]] = field(default_factory=list)  # (speed, |G|) of the
    # sampled local maxima of |G| below the first crossing, refined by golden section

    def to_dict(self) -> dict:
        return {"onset_rad_s": self.onset_rad_s, "onset_re_gain_rad_s": self.onset_lag_rad_s,
                "gain_peaks": [{"speed_rad_s": w, "gain_abs": g} for w, g in self.peaks],
                "speeds": [lk.to_dict() for lk in self.links]}


def threshold(rotor: Rotor, bearings: list[LinearBearing], mb: MortonBearing,
              speeds=None) -> MortonThreshold:
    """|G| and its phase at each speed [rad/s] (default ``mb.speeds_rad_s``) and the onset."""
    speeds = np.asarray(mb.speeds_rad_s if speeds is None else speeds, float)
    if speeds.size == 0 or np.any(speeds <= 0) or np.any(np.diff(speeds) <= 0):
        raise ConfigError("morton.speeds_rpm: needs increasing speeds > 0")
    lks = [links(rotor, bearings, mb, w) for w in speeds]

    gains = {float(lk.speed_rad_s): lk.gain for lk in lks}

    def at(w, measure):
        if w not in gains:
            gains[w] = links(rotor, bearings, mb, w).gain
        return measure(gains[w])

    def onset(measure, peaks):
        g = [measure(lk.gain) for lk in lks]
        if g[0] >= 1.0:
            return float(speeds[0])
        k = next((k for k, gk in enumerate(g) if gk >= 1.0), len(g))
        brackets = [] if k == len(g) else [(float(speeds[k - 1]), float(speeds[k]))]
        # a lightly damped resonance can peak above 1 between two speeds below 1: search
        # each sampled local maximum below the first crossing for its peak (golden section)
        for j in range(1, min(k, len(g) - 1)):
            if g[j] >= g[j - 1] and g[j] >= g[j + 1]:
                a, b = float(speeds[j - 1]), float(speeds[j + 1])
                r = (math.sqrt(5) - 1) / 2
                c, d = b - r * (b - a), a + r * (b - a)
                while b - a > 1e-3 * (speeds[j + 1] - speeds[j - 1]):
                    if at(c, measure) > at(d, measure):
                        b, d = d, c
                        c = b - r * (b - a)
                    else:
                        a, c = c, d
                        d = a + r * (b - a)
                peaks.append((c, at(c, measure)))
                if peaks[-1][1] >= 1.0:
                    brackets.append((float(speeds[j - 1]), c))
        if not brackets:
            return None
        lo, hi = min(brackets)
        while hi - lo > 1e-4 * (speeds[-1] - speeds[0]):  # bisection to 1e-4 of the sweep
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if at(mid, measure) < 1.0 else (lo, mid)
        return 0.5 * (lo + hi)

    peaks = []
    return MortonThreshold(lks, onset(abs, peaks), onset(lambda G: G.real, []), peaks)


@dataclass
class MortonSteady:
    speed_rad_s: float
    orbit_m: np.ndarray          # (X, Y) at the bearing, mechanical + thermal
    mechanical_orbit_m: np.ndarray
    hot_spot: complex            # h [K]: |h| the temperature difference, arg h its angle
    iterations: int
    residual: float              # last relative change of the orbit
    links: MortonLinks

    def to_dict(self) -> dict:
        return {"speed_rad_s": self.speed_rad_s, "orbit_m": _pairs(self.orbit_m),
                "mechanical_orbit_m": _pairs(self.mechanical_orbit_m),
                "hot_spot_dT_K": abs(self.hot_spot),
                "hot_spot_angle_deg": math.degrees(np.angle(self.hot_spot)),
                "iterations": self.iterations, "residual": self.residual,
                "linear_orbit_m": _pairs(self.links.linear_steady_orbit()),
                "gain": self.links.to_dict()}


def steady(rotor: Rotor, bearings: list[LinearBearing], mb: MortonBearing,
           omega: float) -> MortonSteady:
    """Steady synchronous state at ``omega`` [rad/s]: the orbit q = q0 + r kappa(h(q)),
    iterated from q0 with the hot spot of the journal model at each iterate's orbit
    (elliptical, not linearised). Raises ConvergenceError when it has not converged to
    ``mb.tolerance`` (relative change) in ``mb.max_iterations``, or when the orbit grows past
    half the bearing clearance (a diverging spiral, |G| > 1)."""
    if not omega > 0:
        raise ConfigError(f"morton.speed_rpm: must be > 0, got {omega * 30 / math.pi:g}")
    lk = links(rotor, bearings, mb, omega)
    q0, r = lk.mechanical_orbit_m, lk.orbit_per_curvature_m2
    if not np.any(q0):
        raise ConfigError("morton: the rotor needs an [[unbalance]] for the steady iteration")
    limit = 0.5 * mb.geometry.clearance_m
    q, res = q0.copy(), math.inf
    for it in range(1, mb.max_iterations + 1):
        h = mb.hot_spot(omega, q)
        new = q0 + r * lk.bow_per_K_1_m * h
        res = float(np.linalg.norm(new - q) / np.linalg.norm(new))
        q = new
        if res < mb.tolerance:
            return MortonSteady(float(omega), q, q0, h, it, res, lk)
        if np.abs(q).max() > limit:
            break
    raise ConvergenceError(
        f"Morton loop at {omega * 30 / math.pi:.0f} rpm: no steady state after {it} "
        f"iterations (|G| = {abs(lk.gain):.3f}, orbit {np.abs(q).max() * 1e6:.3g} um), "
        f"last relative change {res:.3g}")


# first roots of J1'(x) = 0 and J1(x) = 0: the slowest cos(psi) conduction mode of a solid
# cylinder with an insulated (Bi = 0) and a held (Bi -> inf) surface
J1P_ROOT, J1_ROOT = 1.8411837813406593, 3.8317059702075125


def slowest_circumferential_mode(biot: float) -> float:
    """lambda_1 of the first circumferential (cos psi) conduction mode of a long solid
    cylinder, ``T = J1(lambda r / R) cos(psi) exp(-lambda^2 alpha t / R^2)``, whose surface
    gives back ``H`` W/(m2 K) per kelvin: ``lambda J1'(lambda) + Bi J1(lambda) = 0``,
    ``Bi = H R / k`` (Carslaw & Jaeger, Conduction of Heat in Solids, 2nd ed., section 7.6:
    between the insulated root 1.8412 and the held root 3.8317)."""
    from scipy.optimize import brentq
    from scipy.special import j1, jvp

    if not biot >= 0:
        raise ConfigError(f"morton: the film's Biot number must be >= 0, got {biot!r}")
    if biot == 0:
        return J1P_ROOT
    return brentq(lambda x: x * jvp(1, x) + biot * j1(x), J1P_ROOT, J1_ROOT, xtol=1e-14)


@dataclass
class MortonTransient:
    """The hot spot and the bearing's orbit in time from a journal without hot spot (t = 0),
    the linear loop with a first-order thermal lag (module docstring):
    ``tau dh/dt = a . q0 + (G - 1) h``, so ``h = h_ss (1 - exp((G - 1) t / tau))``: a spiral
    of the synchronous vibration vector that settles (Re G < 1) or grows (Re G > 1) at the rate
    ``growth_rate_1_s``, turning once per ``spiral_period_s``."""

    speed_rad_s: float
    time_constant_s: float
    t_s: np.ndarray
    hot_spot: np.ndarray         # h(t) [K], complex
    orbit_m: np.ndarray          # (n, 2) complex (X, Y) at the bearing
    growth_rate_1_s: float
    spiral_period_s: float       # inf where G is real
    links: MortonLinks

    def to_dict(self) -> dict:
        return {"speed_rad_s": self.speed_rad_s, "time_constant_s": self.time_constant_s,
                "growth_rate_1_s": self.growth_rate_1_s,
                "spiral_period_s": self.spiral_period_s, "t_s": self.t_s.tolist(),
                "hot_spot_dT_K": np.abs(self.hot_spot).tolist(),
                "hot_spot_angle_deg": np.degrees(np.angle(self.hot_spot)).tolist(),
                "orbit_m": [_pairs(q) for q in self.orbit_m], "gain": self.links.to_dict()}


def transient(rotor: Rotor, bearings: list[LinearBearing], mb: MortonBearing, omega: float,
              t_end_s: float | None = None, n_out: int = 101) -> MortonTransient:
    """The time-domain Morton loop at ``omega`` [rad/s] over ``t_end_s`` (default 10 tau),
    from the unbalance's orbit and a journal without hot spot; the linear links of ``links``
    and the lag ``MortonBearing.time_constant`` (one conduction mode: the others decay
    faster)."""
    if not omega > 0:
        raise ConfigError(f"morton.speed_rpm: must be > 0, got {omega * 30 / math.pi:g}")
    lk = links(rotor, bearings, mb, omega)
    if not np.any(lk.mechanical_orbit_m):
        raise ConfigError("morton: the rotor needs an [[unbalance]] for the transient")
    tau = mb.time_constant(omega)
    t_end = 10.0 * tau if t_end_s is None else t_end_s
    if not t_end > 0:
        raise ConfigError(f"morton.t_end_s: must be > 0, got {t_end!r}")
    t = np.linspace(0.0, t_end, n_out)
    a = np.array([lk.hot_spot_x_K_m, lk.hot_spot_y_K_m])
    drive, G = complex(a @ lk.mechanical_orbit_m), lk.gain
    rate = (G - 1.0) / tau
    h = drive * t / tau if rate == 0 else drive / (1.0 - G) * (1.0 - np.exp(rate * t))
    q = lk.mechanical_orbit_m[None, :] + np.outer(h, lk.orbit_per_curvature_m2 * lk.bow_per_K_1_m)
    period = 2 * math.pi / abs(rate.imag) if rate.imag else math.inf
    return MortonTransient(float(omega), tau, t, h, q, float(rate.real), period, lk)
