"""Transient films against the linearised dynamic coefficients: an imposed small orbit."""

import numpy as np
from conftest import case_dict

from tpjb.fullmodel import make_case, solve_static
from tpjb.fullmodel.film.motion import RotorFraction, orbit, simulate


def test_small_orbit_force_matches_stiffness_and_damping():
    """Journal driven on a small synchronous circle about its equilibrium, pads free with
    their inertia: once the pads have settled, the film force is F0 - K q - C dq/dt with the
    frequency-reduced K, C of the static solve (the same linearisation, reached by time
    integration instead of the impedance)."""
    c = make_case(case_dict(solver={"n_theta": 16, "n_z": 6}))
    st = solve_static(c)
    K, C = np.array(st.stiffness_N_m), np.array(st.damping_N_s_m)
    w = c.operating.omega
    a = 1e-3 * c.geometry.clearance_m
    center = np.array(st.journal_position_m)
    x0 = st.equilibrium.coords.copy()
    period = 2 * np.pi / w
    tr = simulate(st.bearing, RotorFraction(1.0), np.zeros(st.bearing.n_coords), 12 * period,
                  journal_motion=orbit(center, (a, a), w / (2 * np.pi)), coords0=x0, rtol=1e-7,
                  max_step=period / 40)
    assert tr.status == "ok"
    last = tr.t_s > 10 * period
    t = tr.t_s[last]
    basis = np.c_[np.ones_like(t), np.cos(w * t), np.sin(w * t)]
    fit = np.linalg.lstsq(basis, tr.film_force_N[last], rcond=None)[0]  # rows: F0, cos, sin
    # film force on the journal is -(K q + C qdot); q = a (cos, sin), qdot = a w (-sin, cos)
    cos_pred = -(K @ [a, 0.0] + C @ [0.0, a * w])
    sin_pred = -(K @ [0.0, a] + C @ [-a * w, 0.0])
    scale = np.abs(np.r_[cos_pred, sin_pred]).max()
    # measured: 1e-6 and 3e-6 of the amplitude; the mean shifts by 2e-4 (second order in a)
    np.testing.assert_allclose(fit[1], cos_pred, atol=1e-4 * scale)
    np.testing.assert_allclose(fit[2], sin_pred, atol=1e-4 * scale)
    np.testing.assert_allclose(fit[0], -np.array(st.load_N), atol=1e-3 * scale)
