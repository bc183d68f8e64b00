"""The FE rotor on nonlinear full-model bearings reduces to the linearised system for a
small unbalance."""

import copy

import numpy as np
from conftest import TEST_RIG

from fullmodel import make_case, solve_static
from fullmodel.rotor import NODE_DOF, Disk, Material, Rotor, ShaftElement, Unbalance
from fullmodel.rotor_config import static_reactions
from fullmodel.rotor_transient import BearingAtNode, simulate_rotor
from fullmodel.rotordynamics import LinearBearing, major_semi_axis, unbalance_response


def test_small_unbalance_response_matches_the_linearised_rotor():
    steel = Material(2.1e11, 0.3, 7850.0)
    rotor = Rotor([ShaftElement(0.15, 0.10, material=steel)] * 8,
                  [Disk(4, 40.0, 0.5, 0.26)], [Unbalance(4, 2e-5)], rayleigh=(0.0, 1e-6))
    nodes = [1, 7]
    W = static_reactions(rotor, nodes)
    omega = 6000 * np.pi / 30
    bearings, linear = [], []
    for n, w in zip(nodes, W):
        d = copy.deepcopy(TEST_RIG)
        d["operating"].update(load_N=[0.0, -float(w)], speed_rpm=6000.0)
        d["solver"] = {"n_theta": 16, "n_z": 6}
        st = solve_static(make_case(d))
        bearings.append(BearingAtNode(n, st.bearing, st.equilibrium.coords.copy()))
        K, C = np.array(st.stiffness_N_m), np.array(st.damping_N_s_m)
        linear.append(LinearBearing(n, lambda om, K=K, C=C: (K, C)))
    lin = unbalance_response(rotor, linear, [omega])[0]
    j = NODE_DOF * 4
    a_lin = major_semi_axis(lin[j], lin[j + 1])
    period = 2 * np.pi / omega
    tr = simulate_rotor(rotor, bearings, 20 * period, speed=lambda t: omega,
                        angle=lambda t: omega * t, rtol=1e-6, max_step=period / 30,
                        unbalance_ramp_s=4 * period)
    assert tr.status == "ok"
    last = tr.t_s > 17 * period
    t = tr.t_s[last]
    basis = np.c_[np.ones_like(t), np.cos(omega * t), np.sin(omega * t)]
    cx = np.linalg.lstsq(basis, tr.q[last, j], rcond=None)[0]
    cy = np.linalg.lstsq(basis, tr.q[last, j + 1], rcond=None)[0]
    x_hat, y_hat = cx[1] - 1j * cx[2], cy[1] - 1j * cy[2]  # q = Re(q_hat e^{i w t})
    a_nl = major_semi_axis(np.array([x_hat]), np.array([y_hat]))[0]
    assert a_lin > 1e-4 * 7e-5  # a visible orbit
    assert abs(a_nl / a_lin - 1) < 0.02, (a_nl, a_lin)
    np.testing.assert_allclose([x_hat, y_hat], [lin[j], lin[j + 1]], atol=0.02 * a_lin)
