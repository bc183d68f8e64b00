"""The journal's heat path into the shaft (fullmodel.journal_heat, ``[thermal] journal =
"conduction"``): the rotor-fraction FE against its Fourier-Bessel series, the adiabatic and
fixed-temperature limits, energy conservation, the growth from the section mean (and the
long-cylinder thermoelastic result behind it), the transient's end on the static solution,
and the input checks."""

import copy
import dataclasses
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq
from scipy.special import i0e, i1e

from tpjb.errors import ConfigError
from tpjb.errors import SelfCheckError
from tpjb.fullmodel import make_case, solve_static
from tpjb.fullmodel.selfcheck import check_static
from tpjb.fullmodel.thermal.journal_heat import fraction_field, journal_path
from tpjb.fullmodel.thermal.settings import JournalConduction
from tpjb.fullmodel.thermal.tehd import heat_model
from tpjb.fullmodel.transient import simulate_case

RIG = tomllib.loads((Path(__file__).resolve().parents[1] / "examples"
                     / "test_rig_tehd.toml").read_text())
R, L, K = 0.07, 0.056, 45.0  # the test rig's journal (seed Table 6.2)


def rig(physics="tehd", **sections):
    """The test-rig case on a coarse film mesh."""
    d = copy.deepcopy(RIG)
    d["model"]["physics"] = physics
    d["solver"].update(n_theta=12, n_z=4)
    for sec, upd in sections.items():
        d.setdefault(sec, {}).update(upd)
    return d


CONDUCTION = {"journal": "conduction", "journal_environment_distance_m": 0.05}


def series(radius, length, k, d_A, overhang=0.0, n=3000):
    """Surface and section mean rises [K per W] over the bearing width of a cylinder heated
    uniformly over |z| < L/2 at r = R, ends at |z| = H = L/2 + overhang conducting with k/d_A,
    no other loss: theta = sum a_n cos(b_n z) I0(b_n r), b tan(b H) = 1/d_A (Carslaw & Jaeger,
    Conduction of Heat in Solids, 2nd ed., section 8.3, the finite cylinder)."""
    H, half = 0.5 * length + overhang, 0.5 * length
    q = 1.0 / (2 * math.pi * radius * length)
    surf = sec = 0.0
    for m in range(n):
        x = brentq(lambda x: x * math.tan(x) - H / d_A, m * math.pi + 1e-12,
                   (m + 0.5) * math.pi - 1e-12)
        b = x / H
        norm = H / 2 + math.sin(2 * b * H) / (4 * b)
        a_i1 = q * math.sin(b * half) / (k * b) / (b * norm)  # a_n I1(b R)
        w = math.sin(b * half) / (b * half)                   # mean of cos over |z| < L/2
        surf += a_i1 * i0e(b * radius) / i1e(b * radius) * w
        sec += a_i1 * 2 / (b * radius) * w
    return surf, sec


@pytest.mark.parametrize("d_A,overhang", [(1e-3, 0.0), (0.05, 0.0), (1.0, 0.0), (0.05, 0.1)])
def test_fe_rotor_fraction_matches_the_fourier_bessel_series(d_A, overhang):
    f = fraction_field(R, L, JournalConduction(d_A, overhang_m=overhang, conductivity_W_mK=K))
    surf, sec = series(R, L, K, d_A, overhang)
    assert f.surface_rise_K == pytest.approx(surf, rel=1e-4)
    assert f.section_rise_K == pytest.approx(sec, rel=1e-4)


def test_heat_conducted_out_equals_the_film_heat_in():
    """1 W enters over the bearing width; it leaves through the two end faces (eq 5.73) and
    the overhangs' convecting surfaces, to round-off."""
    m = JournalConduction(0.2, overhang_m=0.15, shaft_h_W_m2K=200.0)
    f = fraction_field(R, L, m)
    assert f.end_loss_W > 0 and f.shaft_loss_W > 0
    assert f.end_loss_W + f.shaft_loss_W == pytest.approx(1.0, abs=1e-10)
    # convection on the overhang adds a parallel path: more conductance than without it
    assert journal_path(R, L, m).conductance_W_K > journal_path(
        R, L, dataclasses.replace(m, shaft_h_W_m2K=0.0)).conductance_W_K


def test_far_environment_is_the_adiabatic_journal_limit():
    """d_A -> inf: the fraction becomes uniform (kappa -> 1) and loses through its two end
    faces G -> 2 pi R^2 k / d_A -> 0. Both approach as 1 / d_A: the fraction's internal
    resistance in series with the end faces' d_A / (2 pi R^2 k)."""
    off = {}
    for d_A in (10.0, 1e3):
        p = journal_path(R, L, JournalConduction(d_A))
        off[d_A] = (1 - p.conductance_W_K * d_A / (2 * math.pi * R ** 2 * K), 1 - p.mean_ratio)
    assert 0 < off[1e3][0] < 1e-4 and 0 < off[1e3][1] < 1e-4
    for a, b in zip(off[10.0], off[1e3]):
        assert a / b == pytest.approx(100.0, rel=0.02)


@pytest.fixture(scope="module")
def conducting():
    case = make_case(rig(thermal=CONDUCTION))
    return case, solve_static(case)


def test_heat_balance_limits_at_frozen_films(conducting):
    """At the converged films: G = 0 is the adiabatic journal, G -> inf the journal held at
    T_env (approached as T_j - T_env = Q_held / G, Q_held the films' heat into the journal
    held at T_env), and in between the films' heat into the journal is G (T_j - T_env)."""
    case, r = conducting
    hm = heat_model(r.bearing, case.physics.thermal, case.lubricant, 40.0)
    films, flows = r.equilibrium.films, r.equilibrium.sump_flows
    adiabatic = hm.solve(films, None, flows)
    free = hm.solve(films, None, flows, journal_loss=(0.0, 55.0))
    assert free.journal_C == pytest.approx(adiabatic.journal_C, abs=1e-10)
    held = hm.solve(films, 55.0, flows)
    stiff = hm.solve(films, None, flows, journal_loss=(1e8, 55.0))
    assert (stiff.journal_C - 55.0) * 1e8 == pytest.approx(held.journal_heat_W, rel=1e-5)
    for a, b in zip(stiff.pads, held.pads):
        np.testing.assert_allclose(a.film_C, b.film_C, atol=1e-5)
    assert stiff.journal_heat_W == pytest.approx(held.journal_heat_W, rel=1e-5)
    mid = hm.solve(films, None, flows, journal_loss=(17.0, 40.0))
    assert mid.journal_heat_W == pytest.approx(17.0 * (mid.journal_C - 40.0), rel=1e-9)
    assert 40.0 < mid.journal_C < adiabatic.journal_C


def test_conducting_journal_conserves_energy_and_is_self_checked(conducting):
    """dissipation = oil + pads + journal, and what the journal takes from the films it
    conducts into the shaft (G (T_j - T_env), T_env the supply temperature by default); the
    self-check refuses a journal off that balance."""
    case, r = conducting
    h = r.coupled.heat
    path = journal_path(R, L, case.physics.thermal.journal_conduction)
    assert h.journal_loss_W == pytest.approx(path.conductance_W_K * (h.journal_C - 40.0), rel=1e-12)
    assert h.journal_heat_W == pytest.approx(h.journal_loss_W, rel=1e-9)
    assert h.journal_heat_W > 0.01 * h.dissipation_W
    assert h.dissipation_W == pytest.approx(h.convected_W + h.pad_heat_W + h.journal_heat_W,
                                            rel=1e-9)
    applied = np.zeros(r.bearing.n_coords)
    applied[:2] = case.operating.load_N
    check_static(r.bearing, r.equilibrium, applied, h)
    bad = dataclasses.replace(h, journal_loss_W=0.5 * h.journal_loss_W)
    with pytest.raises(SelfCheckError, match=r"fails the journal's heat balance: .* W from the "
                                             r"films against .* W conducted into the shaft"):
        check_static(r.bearing, r.equilibrium, applied, bad)


def test_growth_is_that_of_the_fe_section_mean(conducting):
    """The journal growth is alpha R (Tbar - T_ref), Tbar the FE field's mean over the
    fraction's cross-sections in the bearing width: here the field of the films' heat into
    the journal, integrated by Gauss-Legendre points probed in the FE solution."""
    case, r = conducting
    th = case.physics.thermal
    f = fraction_field(R, L, th.journal_conduction)
    x, w = np.polynomial.legendre.leggauss(64)
    rr, zz = np.meshgrid(0.5 * R * (x + 1), 0.25 * L * (x + 1))
    ww = np.outer(w, w) * 0.5 * R * 0.25 * L
    mean = float(np.sum(ww * f.at(rr.ravel(), zz.ravel()).reshape(rr.shape) * rr)
                 / (0.5 * L * R ** 2 / 2))
    Q = r.coupled.heat.journal_heat_W
    assert mean == pytest.approx(f.section_rise_K, rel=1e-6)
    growth = th.journal_expansion_1_K * R * (40.0 + Q * mean - th.reference_temperature_C)
    assert r.journal_growth_m == pytest.approx(growth, rel=1e-6)
    # and the films see the surface mean: T_j - T_env = Q x surface rise per W
    assert r.journal_temperature_C - 40.0 == pytest.approx(Q * f.surface_rise_K, rel=1e-6)
    # a cooler, smaller journal than the adiabatic one
    a = solve_static(make_case(rig()))
    assert r.journal_temperature_C < a.journal_temperature_C - 3.0
    assert r.journal_growth_m < a.journal_growth_m - 5e-6
    assert r.effective_clearance_m > a.effective_clearance_m + 5e-6


def test_long_cylinder_growth_is_alpha_r_times_the_section_mean():
    """Timoshenko & Goodier (3rd ed., section 150): a long solid cylinder with free ends and
    a radial temperature T(r) grows at its surface by alpha R Tbar, whatever nu. Checked on
    the FE's mid-plane radial profile by a 1D generalized-plane-strain FE (linear elements,
    u(r) and the uniform axial strain e, zero radial stress at R, zero axial force)."""
    f = fraction_field(R, L, JournalConduction(1e-3))
    n = 400
    r = np.linspace(0.0, R, n + 1)
    T = f.at(r, np.zeros_like(r))
    E, nu, alpha = 2.1e11, 0.3, 1.2e-5
    lam, mu = E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))
    D = np.array([[lam + 2 * mu, lam, lam], [lam, lam + 2 * mu, lam], [lam, lam, lam + 2 * mu]])
    beta = (3 * lam + 2 * mu) * alpha
    A = np.zeros((n + 2, n + 2))
    b = np.zeros(n + 2)
    gx, gw = np.polynomial.legendre.leggauss(3)
    for i in range(n):
        h = r[i + 1] - r[i]
        for xq, wq in zip(gx, gw):
            s = 0.5 * (xq + 1)
            rq = r[i] + s * h
            # strains (e_r, e_theta, e_z) per dof (u_i, u_i+1, e)
            B = np.array([[-1 / h, 1 / h, 0.0], [(1 - s) / rq, s / rq, 0.0], [0.0, 0.0, 1.0]])
            dofs = [i, i + 1, n + 1]
            Tq = (1 - s) * T[i] + s * T[i + 1]
            wt = wq * 0.5 * h * rq
            A[np.ix_(dofs, dofs)] += wt * B.T @ D @ B
            b[dofs] += wt * beta * Tq * B.T @ np.ones(3)
    sol = np.linalg.solve(A, b)
    Tbar = 2 / R ** 2 * np.trapezoid(T * r, r)
    assert T[-1] > 1.2 * Tbar  # a real radial gradient: the surface is hotter than the mean
    assert sol[n] == pytest.approx(alpha * R * Tbar, rel=1e-4)
    assert sol[n + 1] == pytest.approx(alpha * Tbar, rel=1e-4)


def test_thermal_transient_with_a_conducting_journal_ends_on_the_static_solution():
    """Pads without thickness and rigid solids: the journal is the only store,
    ``C_j T_j' = Q_films(T_j) - G (T_j - T_env)``. It ends on the static conducting journal,
    its gap decays at 1 / tau = (g_films + G) / C_j (g_films from two static solves with the
    journal held 0.5 K either side), and the run conserves energy with the shaft's share."""
    d = rig("thd", bearing={"pad_thickness_m": 0.0}, thermal=CONDUCTION)
    d["transient"] = {"t_end_s": 600.0, "start": "cold", "step_K": 0.2}
    case = make_case(d)
    st = solve_static(case)
    T_inf = st.journal_temperature_C
    q = []
    for dT in (-0.5, 0.5):
        dd = rig("thd", bearing={"pad_thickness_m": 0.0},
                 thermal={"journal_temperature_C": T_inf + dT})
        q.append(solve_static(make_case(dd)).heat_balance_W["into_journal"])
    th = case.physics.thermal
    G = journal_path(R, L, th.journal_conduction).conductance_W_K
    C_j = th.journal_density_kg_m3 * th.journal_specific_heat_J_kgK * math.pi * R ** 2 * L
    tau = C_j / (-(q[1] - q[0]) + G)
    r = simulate_case(case)
    assert r.status == "ok" and r.n_states == 1
    gap = T_inf - r.journal_temperature_C
    late = (gap < 6.0) & (gap > 0.8)
    assert late.sum() >= 5
    slope = np.polyfit(r.t_s[late], np.log(gap[late]), 1)[0]
    assert abs(-1 / slope / tau - 1) < 0.02
    assert abs(gap[-1]) < 1e-3 * (T_inf - 40.0)
    assert r.journal_loss_W[-1] == pytest.approx(st.coupled.heat.journal_loss_W, rel=1e-3)
    e = r.energy_balance("trapezoid")
    assert e["journal_loss_J"] > 0.5 * e["stored_J"] > 0
    assert abs(e["relative"]) < 0.01 and abs(e["solids_relative"]) < 0.01


def test_tehd_transient_with_a_conducting_journal_settles_on_the_static_growth():
    """With pads and deformation (TEHD), after an hour the growth, clearance and
    temperatures are the static conducting solution's."""
    d = rig(thermal=CONDUCTION)
    d["transient"] = {"t_end_s": 3600.0, "start": "cold"}
    case = make_case(d)
    st, r = solve_static(case), simulate_case(case)
    assert r.status == "ok"
    assert abs(r.journal_temperature_C[-1] - st.journal_temperature_C) < 0.01
    assert abs(r.max_pad_temperature_C[-1] - st.max_pad_temperature_C) < 0.01
    assert abs(r.journal_growth_m[-1] - st.journal_growth_m) < 1e-8
    assert abs(r.effective_clearance_m[-1] - st.effective_clearance_m) < 1e-8
    assert abs(r.energy_balance()["relative"]) < 0.01


def test_journal_keys_keep_the_old_spelling():
    th = make_case(rig()).physics.thermal
    assert th.journal == "adiabatic" and th.journal_conduction is None
    th = make_case(rig(thermal={"journal_temperature_C": 60.0})).physics.thermal
    assert th.journal == "fixed" and th.journal_temperature_C == 60.0
    th = make_case(rig(thermal={"journal": "fixed", "journal_temperature_C": 60.0})).physics.thermal
    assert th.journal == "fixed"
    th = make_case(rig(thermal=CONDUCTION)).physics.thermal
    assert th.journal == "conduction" and th.journal_temperature_C is None
    c = th.journal_conduction
    assert (c.conductivity_W_mK, c.overhang_m, c.environment_C, c.shaft_h_W_m2K) == \
        (45.0, 0.0, None, 0.0)


@pytest.mark.parametrize("upd,field", [
    ({"journal": "insulated"}, "thermal.journal"),
    ({"journal": "conduction"}, "thermal.journal_environment_distance_m: required"),
    ({**CONDUCTION, "journal_environment_distance_m": 0.0},
     "thermal.journal_environment_distance_m"),
    ({**CONDUCTION, "journal_environment_distance_m": -1.0},
     "thermal.journal_environment_distance_m"),
    ({**CONDUCTION, "journal_conductivity_W_mK": 0.0}, "thermal.journal_conductivity_W_mK"),
    ({**CONDUCTION, "journal_overhang_m": -0.1}, "thermal.journal_overhang_m"),
    ({**CONDUCTION, "journal_environment_C": 400.0}, "thermal.journal_environment_C"),
    ({**CONDUCTION, "journal_shaft_h_W_m2K": float("nan")}, "thermal.journal_shaft_h_W_m2K"),
    ({**CONDUCTION, "journal_temperature_C": 60.0}, "thermal.journal_temperature_C: not with"),
    ({"journal_overhang_m": 0.1}, "thermal.journal_overhang_m: only with"),
    ({"journal": "fixed"}, "thermal.journal_temperature_C: required"),
    ({"journal": "adiabatic", "journal_temperature_C": 60.0}, "thermal.journal_temperature_C"),
])
def test_bad_journal_input_names_the_field(upd, field):
    with pytest.raises(ConfigError) as e:
        make_case(rig(thermal=upd))
    msg = str(e.value)
    assert msg.startswith(field) and "\n" not in msg
