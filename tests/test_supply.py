"""Supply sumps: flow laws, static mass balance, starvation, transients against the static
solution and against the analytic (linearised) sump response."""

import copy
import re

import numpy as np
import pytest
from scipy.linalg import expm

from tpjb.errors import ConfigError
from tpjb.fullmodel import make_case, solve_static
from tpjb.fullmodel.film.motion import RotorFraction, _Model, simulate
from tpjb.fullmodel.film.supply import (
    SumpNetwork, laminar_leakage_flow, leakage_flow, lichtarowicz_flow, orifice_flow,
)
from tpjb.fullmodel.static import build_bearing
from tpjb.fullmodel.validation.flow_rates import STEP1_CASE

COARSE = {"n_theta": 16, "n_z": 6}


def step1(**sections):
    d = copy.deepcopy(STEP1_CASE)
    for sec, upd in sections.items():
        d.setdefault(sec, {}).update(upd)
    return make_case(d)


def test_flow_laws_tend_to_the_square_root_and_are_smooth_at_zero():
    k = 1e-5 * np.sqrt(2 / 880.0)
    dp = np.array([1e5, 1e6, 1e7])  # >= 1000 x the 100 Pa smoothing
    for law in (orifice_flow, leakage_flow):
        q, dq = law(dp, 1e-5, 880.0, 100.0)
        np.testing.assert_allclose(q, k * np.sqrt(dp), rtol=1e-6)
        np.testing.assert_allclose(dq, 0.5 * k / np.sqrt(dp), rtol=1e-5)
    # the orifice law is odd and has a finite slope through zero
    q, dq = orifice_flow(np.array([-50.0, 0.0, 50.0]), 1e-5, 880.0, 100.0)
    assert q[0] == pytest.approx(-q[2]) and q[1] == 0 and np.isfinite(dq).all() and dq[1] > 0
    # leakage: exactly zero at and below the environment, C1 through zero (slope 0 from above)
    q, dq = leakage_flow(np.array([-1e5, -1.0, 0.0]), 1e-5, 880.0, 100.0)
    assert np.all(q == 0) and np.all(dq == 0)
    h = 1e-6
    q, dq = leakage_flow(np.array([h]), 1e-5, 880.0, 100.0)
    assert dq[0] < 1e-6 * k and q[0] < 1e-9 * k


# Step-1 holes: 4 mm bore, l/d = 6; VG32 near 50 C
BORE, LENGTH, AREA, RHO = 0.004, 0.024, np.pi * 0.004**2 / 4, 880.0
VISCOUS = {"orifice_Cd_law": "lichtarowicz", "orifice_length_m": LENGTH, "orifice_Cd": 0.66,
           "leakage_law": "laminar", "leakage_conductance_m3": 1e-13}


def viscous_step1(**sections):
    d = copy.deepcopy(STEP1_CASE)
    for key in ("leakage_Cd", "leakage_area_m2"):
        del d["supply"][key]
    d["supply"].update(VISCOUS)
    for sec, upd in sections.items():
        d.setdefault(sec, {}).update(upd)
    return make_case(d)


def test_lichtarowicz_law_is_the_correlation_with_its_high_and_low_re_limits():
    cdu, ld = 0.66, LENGTH / BORE
    # at Re_t ~ 6000 (0.5 MPa, 0.02 Pa s) the law is Cd A u_t with the printed 1/Cd
    dp, mu = np.array([1e5, 5e5]), 0.02
    re = BORE * np.sqrt(2 * dp / RHO) * RHO / mu
    cd = 1 / (1 / cdu + 20 / re * (1 + 2.25 * ld)
              - 0.005 * ld / (1 + 7.5 * np.log10(1.5e-4 * re)**2))
    q, _ = lichtarowicz_flow(dp, AREA, BORE, LENGTH, cdu, RHO, mu, 100.0)
    np.testing.assert_allclose(q, cd * AREA * np.sqrt(2 * dp / RHO), rtol=1e-6)
    assert np.all((cd > 0.6) & (cd < cdu + 0.005 * ld))
    # high Re: the smoothed square-root orifice of Cd_u, but for the reattachment term that
    # fades only as 1 / log10(Re)^2 (1e-4 at Re ~ 1e10)
    dp = np.array([-3e5, -50.0, 0.0, 80.0, 2e4, 1e6])
    q, _ = lichtarowicz_flow(dp, AREA, BORE, LENGTH, cdu, RHO, 1e-9, 100.0)
    np.testing.assert_allclose(q, orifice_flow(dp, cdu * AREA, RHO, 100.0)[0], rtol=2e-4, atol=0)
    # low Re: Poiseuille-like, Q = A d dp / (10 (1 + 2.25 l/d) mu), linear and viscous
    q, dq = lichtarowicz_flow(dp, AREA, BORE, LENGTH, cdu, RHO, 1e3, 100.0)
    lam = AREA * BORE / (10 * (1 + 2.25 * ld) * 1e3)
    np.testing.assert_allclose(q, lam * dp, rtol=1e-3)
    np.testing.assert_allclose(dq, lam, rtol=2e-3)


@pytest.mark.parametrize("mu", [1e-9, 0.02, 1e3])
def test_viscous_laws_have_exact_derivatives(mu):
    dp = np.array([-2e5, -300.0, -50.0, 0.0, 30.0, 150.0, 1e3, 1e4, 1e5, 1.1e6])
    h = 1e-6 * np.maximum(np.abs(dp), 100.0)
    for law in (lambda x: lichtarowicz_flow(x, AREA, BORE, LENGTH, 0.66, RHO, mu, 100.0),
                lambda x: laminar_leakage_flow(x, 1e-13, mu, 100.0)):
        q, dq = law(dp)
        fd = (law(dp + h)[0] - law(dp - h)[0]) / (2 * h)
        np.testing.assert_allclose(dq, fd, rtol=1e-5, atol=1e-6 * np.abs(dq).max())


def test_laminar_leakage_is_linear_and_viscous_and_zero_below_the_environment():
    p = np.array([-1e5, 0.0, 1e4, 1e5, 1e6])
    q, dq = laminar_leakage_flow(p, 1e-13, 0.02, 100.0)
    assert np.all(q[:2] == 0) and np.all(dq[:2] == 0)
    np.testing.assert_allclose(q[2:], 1e-13 * p[2:] / 0.02, rtol=5e-5)


def test_viscous_laws_are_configured_at_the_supply_temperature():
    c = viscous_step1(operating={"temperature_C": 65.0})
    s = c.supply
    assert s.viscosity_Pa_s == pytest.approx(float(c.lubricant.viscosity(65.0)))
    assert (s.orifice_Cd_law, s.leakage_law, s.orifice_length_m) == ("lichtarowicz", "laminar", LENGTH)
    d = copy.deepcopy(STEP1_CASE)
    d["supply"].update(orifice_Cd_law="lichtarowicz", orifice_length_m=0.02)
    del d["supply"]["orifice_Cd"]
    assert make_case(d).supply.orifice_Cd == pytest.approx(0.827 - 0.0085 * 5)  # their Cd_u
    for upd, field in (({"orifice_length_m": 0.05}, "[0.008, 0.04]"),
                       ({"orifice_Cd_law": "constant"}, "only with orifice_Cd_law"),
                       ({"leakage_Cd": 0.02}, "not used by leakage_law")):
        bad = copy.deepcopy(d)
        bad["supply"].update(VISCOUS | upd)
        with pytest.raises(ConfigError, match=re.escape(field)):
            make_case(bad)


def test_viscous_laws_let_the_flow_follow_the_oil_temperature():
    """With square-root laws the 50 -> 65 C flow rise at 0.51 MPa is ~0.1 %; through the
    Reynolds-dependent holes and viscous gaps the hotter, thinner oil passes more."""
    def rise(make):
        q = [solve_static(make(supply={"supply_pressure_Pa": 5.1e5},
                               operating={"temperature_C": T})).supply_flow_m3_s
             for T in (50.5, 63.2)]
        return q[1] / q[0] - 1
    assert abs(rise(step1)) < 0.005
    assert rise(viscous_step1) > 0.015


@pytest.mark.parametrize("make", [step1, viscous_step1], ids=["sqrt_laws", "viscous_laws"])
@pytest.mark.parametrize("rows", [{"supply_pressure_Pa": 5e5},  # pressurised sumps
                                  {"supply_pressure_Pa": 2e5}])  # one sump drained: starved pad
def test_static_sump_mass_balance_closes(rows, make):
    c = make(supply=rows, operating={"temperature_C": 63.2})
    r = solve_static(c)
    f = r.equilibrium.sump_flows
    q_supply = r.supply_flow_m3_s
    assert np.abs(f.net).max() < 1e-9 * q_supply
    # bearing as a whole: what the orifices deliver leaves through the sump and pad sides
    assert abs(q_supply - r.leakage_flow_m3_s - r.flow_side_m3_s) < 1e-9 * q_supply
    assert all(abs(p.flow_in_m3_s - p.flow_out_m3_s - p.flow_left_m3_s - p.flow_right_m3_s)
               < 1e-12 * q_supply for p in r.pads)


def test_drained_sump_has_no_leakage_and_starves_its_pad():
    r = solve_static(step1(supply={"supply_pressure_Pa": 2e5}, operating={"temperature_C": 63.2}))
    p = np.array(r.sump_pressure_Pa)
    theta = np.array(r.sump_oil_fraction)
    starved = theta < 1
    assert starved.any() and np.all(p[starved] == 0.0)  # held at the environment pressure
    assert np.all(np.array(r.sump_leakage_flow_m3_s)[p <= 0] == 0.0)
    assert np.all(np.array(r.sump_leakage_flow_m3_s)[p > 1e3] > 0)
    # a starved sump lets through the orifice flow of the full pressure drop
    sup = r.bearing and make_case(copy.deepcopy(STEP1_CASE)).supply
    q_full = sup.orifice_CdA * np.sqrt(2 * 2e5 / sup.density_kg_m3)
    np.testing.assert_allclose(np.array(r.sump_orifice_flow_m3_s)[starved], q_full, rtol=1e-5)


def test_drained_sump_whose_pad_rejects_oil_converges_and_balances():
    """Two Step-1 points where a drained sump feeds a pad full up to its leading edge (the
    sump balance has a plateau there; both once stopped with 'no descent step'): the
    equilibrium is found, every sump balances, and no pad takes more oil than its sump
    offers (theta_in times its Couette inflow)."""
    for speed, load, p_s, T in ((4943.7, 1540.3, 2.9622e5, 58.05), (4853.7, 411.2, 2.1753e5, 62.74)):
        c = step1(supply={"supply_pressure_Pa": p_s},
                  operating={"speed_rpm": speed, "load_N": [0.0, -load], "temperature_C": T})
        r = solve_static(c)
        assert r.residual < 1e-6
        assert np.abs(r.equilibrium.sump_flows.net).max() < 1e-9 * r.supply_flow_m3_s
        theta = np.array(r.sump_oil_fraction)
        assert (theta < 1).any()
        for th, sol, film in zip(theta, r.equilibrium.films, r.bearing.films):
            offered = th * film.S * np.sum(sol._lin[3][film._lead])
            assert sol.flow_in_m3_s <= offered * (1 + 1e-9)


@pytest.mark.parametrize("make", [step1, viscous_step1], ids=["sqrt_laws", "viscous_laws"])
def test_model_jacobian_matches_finite_differences(make):
    c = make(solver=COARSE)
    b = build_bearing(c)
    net = SumpNetwork(b, c.supply)
    applied = np.zeros(b.n_coords)
    applied[:2] = c.operating.load_N
    m = _Model(b, net, RotorFraction(100.0, 4.0, 420.0), applied, lambda t: 5e5, None)
    st = solve_static(c)
    x = st.equilibrium.coords
    y = np.concatenate([x[m.dyn] * (1 + 1e-3), 1e-4 * np.arange(1, m.n_d + 1) * 1e-3,
                        st.equilibrium.sump_state * 1.01])
    J = m.jac(0.0, y)
    f0 = m.rhs(0.0, y)
    warm = m.warm
    fd = np.zeros_like(J)
    for k in range(y.size):
        h = 1e-7 * max(abs(y[k]), 1e-6 if k < 2 * m.n_d else 1.0)
        yp, ym = y.copy(), y.copy()
        yp[k] += h
        ym[k] -= h
        m.warm = warm
        fp = m.rhs(0.0, yp)
        m.warm = warm
        fm = m.rhs(0.0, ym)
        fd[:, k] = (fp - fm) / (2 * h)
    scale = np.abs(fd).max(axis=1, keepdims=True)
    assert f0.shape == y.shape
    assert np.all(np.abs(J - fd) <= 1e-4 * scale + 1e-12)


def test_cold_start_transient_settles_on_the_static_solution():
    c = step1(solver=COARSE)
    b = build_bearing(c)
    applied = np.zeros(b.n_coords)
    applied[:2] = c.operating.load_N
    tr = simulate(b, RotorFraction(100.0, 4.0, 420.0), applied, 5.0,
                  network=SumpNetwork(b, c.supply))
    st = solve_static(c)
    assert tr.status == "ok"
    Cb = c.geometry.clearance_m
    assert np.abs(tr.coords[-1, :2] - st.journal_position_m).max() < 1e-3 * Cb
    assert np.abs(tr.coords[-1, 4::2] - st.pad_tilt_rad).max() < 1e-3 * Cb / 0.08
    assert abs(tr.supply_flow_m3_s[-1] / st.supply_flow_m3_s - 1) < 1e-3
    np.testing.assert_allclose(tr.sump_pressure_Pa[-1], st.sump_pressure_Pa, rtol=1e-3)
    # it did start cold: centred journal, sumps at the environment (within the smoothing)
    assert np.all(tr.coords[0, :2] == 0) and np.all(tr.sump_pressure_Pa[0] <= 25.0)


def test_sump_pressure_step_follows_the_linearised_analytic_response():
    """Rigid journal held in place, fixed pads: after a small supply-pressure step the sump
    states follow s_inf + expm(A t)(s_0 - s_inf), A = (beta / V) d(net)/ds (finite differences
    of steady film solves, independent of the code's own Jacobian)."""
    d = copy.deepcopy(STEP1_CASE)
    d["bearing"].update(kind="fixed_pad")
    del d["bearing"]["pad_inertia_kg_m2"]
    d["solver"] = dict(COARSE)
    c = make_case(d)
    st = solve_static(c)
    b, x = st.bearing, st.equilibrium.coords
    net = SumpNetwork(b, c.supply)
    p1 = 1.01 * c.supply.supply_pressure_Pa  # the static solve was at 5e5 Pa

    def net_flow(s, ps):
        sols = b.solve_films(x, edges=net.edges(s)[0])
        return net.flows(sols, s, ps).net

    s0 = st.equilibrium.sump_state
    # new equilibrium of the sumps at p1 (Newton on the finite-difference Jacobian)
    G = np.zeros((net.n, net.n))
    for k in range(net.n):
        e = np.zeros(net.n)
        e[k] = 1.0
        G[:, k] = (net_flow(s0 + e, p1) - net_flow(s0 - e, p1)) / 2
    s_inf = s0.copy()
    for _ in range(6):
        s_inf = s_inf - np.linalg.solve(G, net_flow(s_inf, p1))
    A = G / c.supply.capacitance_m3_Pa
    held = lambda t: (x[:4], np.zeros(4))  # noqa: E731
    tr = simulate(b, RotorFraction(1.0), np.zeros(b.n_coords), 8.0 / np.abs(np.linalg.eigvals(A)).min(),
                  network=net, supply_pressure=lambda t: p1, journal_motion=held, coords0=x,
                  sump0=s0, rtol=1e-6)
    assert tr.status == "ok"
    analytic = np.array([s_inf + expm(A * t) @ (s0 - s_inf) for t in tr.t_s])
    step = np.abs(s_inf - s0).max()
    assert step > 100.0  # a visible step (Pa)
    assert np.abs(tr.sump_pressure_Pa - analytic).max() < 1e-2 * step  # 1.8e-3 measured
    # time constant check: halfway through the slowest mode the analytic and simulated agree
    assert np.abs(tr.sump_pressure_Pa[-1] - s_inf).max() < 1e-2 * step


def _step1_at(p_MPa, mesh):
    return solve_static(step1(
        operating={"speed_rpm": 600.0 * 30.0 / np.pi, "load_N": [0.0, -600.0], "temperature_C": 50.0},
        supply={"supply_pressure_Pa": p_MPa * 1e6}, solver={"n_theta": mesh[0], "n_z": mesh[1]}))


def test_flooded_stiffness_and_the_flow_are_mesh_converged():
    """Step-1 bearing at 600 rad/s, 600 N: with flooded sumps (0.5 MPa) K at the default mesh
    is within 0.5 % of a 4x finer mesh; the supply flow is mesh-independent even starved."""
    coarse, fine = _step1_at(0.5, (30, 12)), _step1_at(0.5, (120, 48))
    K0, K1 = np.array(coarse.stiffness_N_m), np.array(fine.stiffness_N_m)
    assert abs(K0[0, 0] / K1[0, 0] - 1) < 5e-3 and abs(K0[1, 1] / K1[1, 1] - 1) < 5e-3
    s0, s1 = _step1_at(0.2, (30, 12)), _step1_at(0.2, (120, 48))
    assert abs(s0.supply_flow_m3_s / s1.supply_flow_m3_s - 1) < 1e-3


def test_starved_stiffness_is_mesh_converged():
    """The same bearing at 0.2 MPa, its sumps drained (oil fraction 0.75-0.78): K at the
    default mesh within 5 % of a 4x finer mesh, the laws' accuracy target (measured 2.2 % on
    Kxx and 4.6 % on Kyy; 18 % and 16 % before the starved-inlet wall law)."""
    coarse, fine = _step1_at(0.2, (30, 12)), _step1_at(0.2, (120, 48))
    assert max(coarse.sump_oil_fraction) < 0.8  # the sumps are drained
    K0, K1 = np.array(coarse.stiffness_N_m), np.array(fine.stiffness_N_m)
    assert abs(K0[0, 0] / K1[0, 0] - 1) < 0.05 and abs(K0[1, 1] / K1[1, 1] - 1) < 0.05
