"""The FE rotor on nonlinear full-model bearings reduces to the linearised system for a
small unbalance."""

import copy

import numpy as np
from conftest import TEST_RIG

from tpjb.fullmodel import make_case, solve_static
from tpjb.fullmodel.rotor.config import static_reactions
from tpjb.fullmodel.rotor.fe_rotor import NODE_DOF, Disk, Material, Rotor, ShaftElement, Unbalance
from tpjb.fullmodel.rotor.rotordynamics import LinearBearing, major_semi_axis, unbalance_response
from tpjb.fullmodel.rotor.transient import BearingAtNode, simulate_rotor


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
    # the same run on a budget of 3 steps ends there, with those steps of the run above
    cut = simulate_rotor(rotor, bearings, 20 * period, speed=lambda t: omega,
                         angle=lambda t: omega * t, rtol=1e-6, max_step=period / 30,
                         unbalance_ramp_s=4 * period, max_steps=3)
    assert cut.status.startswith("stopped at the step budget of 3 steps ([analysis] "
                                 "runup_max_steps) at t = ")
    np.testing.assert_array_equal(cut.t_s, tr.t_s[:4])
    np.testing.assert_array_equal(cut.q, tr.q[:4])


def test_rotor_with_sump_fed_bearings_has_an_exact_jacobian_and_rests_in_equilibrium():
    from tpjb.fullmodel.rotor.transient import _System, static_state
    from tpjb.fullmodel.film.supply import SumpNetwork

    rotor = Rotor([ShaftElement(0.15, 0.10, material=Material(2.1e11, 0.3, 7850.0))] * 4,
                  [Disk(2, 20.0, 0.2, 0.1)], rayleigh=(0.0, 1e-6))
    nodes = [1, 3]
    W = static_reactions(rotor, nodes)
    omega = 8000 * np.pi / 30
    bearings = []
    for n, w in zip(nodes, W):
        d = copy.deepcopy(TEST_RIG)
        d["operating"].update(load_N=[0.0, -float(w)], speed_rpm=8000.0)
        d["solver"] = {"n_theta": 12, "n_z": 4}
        d["supply"] = {"supply_pressure_Pa": 1.5e5, "orifice_diameter_m": 0.003,
                       "leakage_area_m2": 4e-4, "leakage_Cd": 0.0178, "sump_volume_m3": 5e-5,
                       "bulk_modulus_Pa": 1.4e8}
        case = make_case(d)
        st = solve_static(case)
        bearings.append(BearingAtNode(n, st.bearing, st.equilibrium.coords.copy(),
                                      SumpNetwork(st.bearing, case.supply), st.equilibrium.sump_state))
    g = rotor.gravity()
    sysm = _System(rotor, bearings, lambda t: omega, lambda t: omega * t, g, 0.0)
    q = static_state(rotor, bearings, g)
    P = np.concatenate([b.static_coords[ix] for b, (ix, _) in zip(bearings, sysm.pads)])
    S = np.concatenate([b.sump_state for b in bearings])
    y = np.concatenate([q, np.zeros(rotor.n_dof), P, np.zeros(sysm.n_p), S])
    f0 = sysm.rhs(0.0, y)
    # at rest in the static state: accelerations and sump rates vanish (to the Newton tolerance)
    n = rotor.n_dof
    weight = rotor.mass_kg * 9.81
    assert np.abs(rotor.M @ f0[n:2 * n]).max() < 1e-6 * weight  # residual nodal forces
    assert np.abs(f0[-sysm.n_s:]).max() < 1e-3 * 1.5e5  # sump pressure rates [Pa/s]
    m = sysm.n_p  # off equilibrium and moving: every block perturbed on its own scale
    wiggle = np.sin(np.arange(y.size))
    y[:n] += 1e-7 * wiggle[:n]
    y[n:2 * n] += 1e-4 * wiggle[n:2 * n]
    y[2 * n:2 * n + m] *= 1 + 1e-2 * wiggle[2 * n:2 * n + m]
    y[2 * n + m:2 * n + 2 * m] += 1e-3 * wiggle[2 * n + m:2 * n + 2 * m]
    y[-sysm.n_s:] *= 1 + 1e-2 * wiggle[-sysm.n_s:]
    J = sysm.jac(0.0, y)
    warm = list(sysm.warm)
    fd = np.zeros_like(J)
    for k in range(y.size):
        h = 1e-6 * max(abs(y[k]), 1e-8 if k < 2 * n else 1e-6)
        yp, ym = y.copy(), y.copy()
        yp[k] += h
        ym[k] -= h
        sysm.warm = list(warm)
        fp = sysm.rhs(0.0, yp)
        sysm.warm = list(warm)
        fm = sysm.rhs(0.0, ym)
        fd[:, k] = (fp - fm) / (2 * h)
    scale = np.abs(fd).max(axis=1, keepdims=True) + 1e-300
    assert np.all(np.abs(J - fd) <= 1e-4 * scale)
