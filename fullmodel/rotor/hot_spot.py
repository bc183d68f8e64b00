"""Journal thermal model: hot spot and thermal bow of an orbiting journal (Morton effect).

The uniform part of the journal temperature (its radial thermal growth ``alpha R (T_j -
T_ref)``) is part of the coupled static solve (``tehd``). This module adds the
circumferential part. A journal whirling synchronously at amplitude ``a`` about its static
position always shows the same side of its surface to the thinnest film. That side is sheared
harder and gets more of the film's heat: the hot spot of the Morton effect.

Model (a quasi-static synchronous orbit, the simplified Morton analysis):

1. The journal centre follows ``x(t) = x0 + Re(X e^{i W t})``, with ``W`` the spin speed. The
   pads follow with the exact linear pad response ``q_P = (-W^2 I - H_PP)^-1 H_PJ q_J`` of the
   film impedance at ``W``. At ``n_phases`` instants the films are solved with the squeeze
   rates, at the static viscosity field, and the film heat balance is solved with the journal
   surface held at its static temperature ``T_j``.
2. A body point at angle ``psi`` (rotating with the journal) sits at the bearing angle
   ``theta = psi + W t``. Averaging the heat flux it receives over one revolution gives the
   mean flux ``q(psi)`` [W/m2], and ``H = 4 k theta_f / h`` its sensitivity to the local
   surface temperature (``energy``: the film takes back 4 k/h per kelvin of hot spot).
3. Over the bearing length the journal is a long solid cylinder of radius R. A surface flux
   ``q1 cos(psi)`` gives the conduction field ``T = T1 (r/R) cos(psi)`` with
   ``T1 = q1 R / k_j``, reduced by the film feedback to ``T1 = q1 R / (k_j + H R)``.

Outputs: the hot-spot temperature difference ``2 |T1|`` across the journal, its angle from
the high spot (the body point facing the orbit displacement, positive in the direction of
rotation: a lagging hot spot is negative), and the thermal bow moment
``M = E alpha I (2|T1|) / D`` of a linear gradient across the diameter (``I = pi R^4 / 4``),
with its bow curvature ``alpha 2|T1| / D``. ``hot_spot_vector`` gives the hot spot as one
complex number for the rotor loop (``morton``). SI units.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tpjb.errors import ConfigError
from tpjb.fullmodel.film.geometry import N_JOURNAL
from tpjb.fullmodel.film.supply import SumpNetwork
from tpjb.fullmodel.thermal.tehd import heat_model
from tpjb.schema import Num, param


@dataclass(frozen=True)
class JournalSolid:
    """Journal material (steel by default; seed Table 6.2 rotor); the keys of ``[morton]``."""

    conductivity_W_mK: float = param(44.5, Num(gt=0.0, lt=1e4), "journal steel conductivity",
                                     "journal_conductivity_W_mK")
    expansion_1_K: float = param(1.23e-5, Num(ge=0.0, lt=1e-3), "journal expansion",
                                 "journal_expansion_1_K")
    youngs_modulus_Pa: float = 2.1e11
    # the hot spot's time constant only (morton.transient): structural steel's density
    # (EN 1993-1-1, 3.2.6) and the rig rotor's specific heat (seed Table 6.2)
    density_kg_m3: float = param(7850.0, Num(ge=10.0, lt=1e5), "journal density "
                                 "(--morton-transient)", "journal_density_kg_m3")
    specific_heat_J_kgK: float = param(475.0, Num(ge=10.0, lt=1e5), "journal specific heat "
                                       "(--morton-transient)", "journal_specific_heat_J_kgK")


@dataclass
class MortonResult:
    hot_spot_dT_K: float
    hot_spot_angle_deg: float    # from the high spot, positive with the rotation
    bow_moment_Nm: float
    bow_curvature_1_m: float
    mean_flux_W_m2: float        # revolution-averaged heat flux into the journal surface
    first_harmonic_W_m2: float
    film_feedback_W_m2K: float   # H of step 2
    n_phases: int

    def to_dict(self) -> dict:
        return {k: (int(v) if k == "n_phases" else float(v)) for k, v in vars(self).items()}


def morton_effect(case, result, amplitude_m, phase_deg=(0.0, -90.0), n_phases: int = 24,
                  solid: JournalSolid = JournalSolid()) -> MortonResult:
    """Hot spot of the journal on a synchronous orbit about a thermal static ``result``.

    ``amplitude_m`` (a_x, a_y) [m] and ``phase_deg`` of the orbit's x and y motions,
    ``x = a_x cos(W t + phase_x)``: the default phases give a forward circular orbit (the
    spin's sense, counter-clockwise) for equal amplitudes. ``result`` is a ``StaticResult``
    of physics "thd" or "tehd" (its fields are frozen along the orbit).
    """
    ax, ay = (float(a) for a in amplitude_m)
    if min(ax, ay) < 0 or math.hypot(ax, ay) == 0:
        raise ConfigError(f"morton.amplitude_m: must be >= 0 and not both 0, got {[ax, ay]}")
    Xj = np.array([ax * np.exp(1j * math.radians(phase_deg[0])),
                   ay * np.exp(1j * math.radians(phase_deg[1]))])
    return _hot_spot(case, result, Xj, n_phases, solid)[0]


def hot_spot_vector(case, result, orbit, n_phases: int = 24,
                    solid: JournalSolid = JournalSolid()) -> complex:
    """The hot spot as a complex number ``dT e^{i psi_h}`` [K] for the journal orbit
    ``orbit = (X, Y)`` [m] (complex amplitudes, ``x = Re(X e^{i W t})``): ``dT = 2 |T1|`` and
    ``psi_h`` the hot side's bearing angle at ``t = 0`` (it turns with the journal). It is
    complex-linear in (X, Y) for small orbits, so a forward circular orbit ``X = a e^{i b}``,
    ``Y = -i X`` gives ``A X`` with ``A`` [K/m] independent of ``a`` and ``b``."""
    Xj = np.asarray(orbit, complex).reshape(2)
    if not np.all(np.isfinite(Xj)) or not np.any(Xj):
        raise ConfigError(f"morton.orbit: must be finite and not zero, got {Xj.tolist()}")
    return _hot_spot(case, result, Xj, n_phases, solid)[1]


def _hot_spot(case, result, Xj, n_phases, solid) -> tuple[MortonResult, complex]:
    st = result.coupled
    if st is None or st.heat is None:
        raise ConfigError("morton: needs a static result with model.physics = 'thd' or 'tehd'")
    if n_phases < 8:
        raise ConfigError(f"morton.n_phases: must be >= 8, got {n_phases}")
    if case.physics.thermal.film_profile != "parabolic":
        # the film feedback H below is the parabola's wall coefficient 4 k / h
        raise ConfigError("morton: needs thermal.film_profile = 'parabolic' (the hot spot's "
                          "film feedback is the parabolic profile's)")
    bearing, eq = st.bearing, st.equilibrium
    g = bearing.geometry
    W = case.operating.omega
    qhat = _pad_response(bearing, eq, W, Xj)
    hm = heat_model(bearing, case.physics.thermal, case.lubricant,
                    case.physics.supply_temperature_C)
    network = None if case.supply is None else SumpNetwork(bearing, case.supply)
    Tj = st.heat.journal_C
    R, L = g.radius_m, g.length_m
    c1 = 0.0j   # first harmonic of the revolution-averaged journal flux in the body frame
    mean = 0.0  # its mean [W/m2] and the mean film feedback
    H_sum = 0.0
    for k in range(n_phases):
        t = 2 * math.pi * k / (n_phases * W)
        e = np.exp(1j * W * t)
        coords = eq.coords + (qhat * e).real
        rates = (1j * W * qhat * e).real
        edges = None if network is None else network.edges(eq.sump_state)[0]
        sols = bearing.solve_films(coords, [f.full for f in eq.films], rates, edges)
        flows = None if network is None else network.flows(sols, eq.sump_state,
                                                           case.supply.supply_pressure_Pa)
        heat = hm.solve(sols, Tj, flows)
        for f, s, p in zip(bearing.films, sols, heat.pads):
            grid = f.grid
            Wj = p.journal_heat_W.ravel()
            # body angle psi = theta - W t: the phase factor e^{i W t} turns each snapshot's
            # bearing-frame harmonic into the body frame (the static part sums to zero)
            c1 += e * np.sum(Wj * np.exp(-1j * grid.theta_c))
            mean += Wj.sum()
            H_sum += np.sum(4 * hm.oil.conductivity_W_mK * s.film_fraction.ravel()
                            / s.film_thickness_m.ravel() * grid.area)
    c1 /= math.pi * n_phases * R * L  # q(psi) ~ mean + Re(c1 e^{i psi})
    area = 2 * math.pi * R * L * n_phases
    Hbar = H_sum / area
    ks = solid.conductivity_W_mK
    T1 = abs(c1) * R / (ks + Hbar * R)
    dT = 2 * T1
    # Re(c1 e^{i psi}) peaks where psi = -arg(c1): the hot side's body angle
    hot = -math.degrees(np.angle(c1))
    # high spot: the body point facing the displacement at t = 0 (for a circular forward
    # orbit the displacement turns with the journal, so this point faces it at all times)
    high = math.degrees(math.atan2(qhat[1].real, qhat[0].real))
    D = 2 * R
    I = math.pi * R**4 / 4
    return MortonResult(
        hot_spot_dT_K=dT, hot_spot_angle_deg=(hot - high + 180.0) % 360.0 - 180.0,
        bow_moment_Nm=solid.youngs_modulus_Pa * solid.expansion_1_K * I * dT / D,
        bow_curvature_1_m=solid.expansion_1_K * dT / D, mean_flux_W_m2=mean / area,
        first_harmonic_W_m2=float(abs(c1)), film_feedback_W_m2K=Hbar,
        n_phases=n_phases), complex(dT * np.exp(1j * math.radians(hot)))


def _pad_response(bearing, eq, whirl, Xj) -> np.ndarray:
    """Complex amplitudes of all coordinates for the journal orbit ``Xj`` (x, y): the free pad
    coordinates follow with their exact linear response at ``whirl``."""
    H = bearing.impedance(eq.films, whirl)
    pdx = np.array([i for i in eq.free if i >= N_JOURNAL], int)
    q = np.zeros(bearing.n_coords, complex)
    q[:2] = Xj
    if pdx.size:
        inertia = np.array([bearing.pad_inertia[(i - N_JOURNAL) % 2] for i in pdx])
        A = -whirl**2 * np.diag(inertia) - H[np.ix_(pdx, pdx)]
        q[pdx] = np.linalg.solve(A, H[np.ix_(pdx, np.arange(2))] @ Xj)
    return q
