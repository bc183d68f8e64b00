"""Rotor-bearing optimisation in CasADi: the eigenvalue Callback's derivatives, the CasADi
modes and unbalance response against fullmodel.rotordynamics, and IPOPT on RBF bearings
checked against the full bearing model."""

import math
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from tpjb.errors import ConfigError, ConvergenceError
from tpjb.fullmodel.rotor.config import load_rotor
from tpjb.fullmodel.rotor.rotordynamics import LinearBearing, damped_modes, unbalance_response
from tpjb.rom.reduced import ReducedBearing
from tpjb.rom.regression import RBFInterpolant
from tpjb.surrogates.protocol import training_box
from tpjb.surrogates.rotor_opt import COEFFICIENTS, EigenCallback, optimise, system_model, verify
from tpjb.training.design import make_design
from tpjb.training.runner import run
from tpjb.training.space import load_space
from tpjb.training.store import Store

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SEED = {"clearance_m": 7.0e-5, "preload": 0.44, "L_over_D": 0.4, "pivot_offset": 0.5}
SPEEDS_RPM = np.linspace(3000.0, 12000.0, 5)


def analytic_bearing():
    """A smooth stand-in surrogate with the ROM's named inputs and outputs: direct K, C of the
    test-rig bearing's size, anisotropic and cross-coupled, varying with speed and geometry."""
    names = ["speed_rpm", "load_N", "clearance_m", "preload", "L_over_D", "pivot_offset"]
    s, W, c, m, ld, off = (ca.SX.sym(k) for k in names)
    g = (7e-5 / c) ** 1.5 * (0.6 + m) * (ld / 0.4) * (1 + 2 * (off - 0.5)) * (W / 2300) ** 0.2
    k = 3.5e8 * g * (1 + 0.05 * s / 8000)
    d = 5.7e5 * g * (8000 / s) ** 0.3
    out = [k, -2e-3 * k, 2e-3 * k, 1.02 * k, d, 1e-3 * d, -1e-3 * d, 1.01 * d]
    return ca.Function("analytic", [s, W, c, m, ld, off], out, names, list(COEFFICIENTS))


BOX = {"speed_rpm": (3000.0, 12000.0), "load_N": (2170.0, 2440.0), "clearance_m": (5e-5, 1e-4),
       "preload": (0.2, 0.6), "L_over_D": (0.3, 0.6), "pivot_offset": (0.5, 0.6)}


@pytest.fixture(scope="module")
def system():
    return load_rotor(EXAMPLES / "test_rig_rotor.toml")


@pytest.fixture(scope="module")
def analytic_model(system):
    return system_model(system, analytic_bearing(), BOX, speeds_rpm=SPEEDS_RPM)


def linear_bearings(model, design):
    """The model's bearings as fullmodel LinearBearings: the same surrogate, called per speed."""
    f = model.surrogate
    out = []
    for b in model.bearings:
        def coeffs(omega, b=b):
            v = f.call({**b.fixed, **design, "speed_rpm": omega * 30 / math.pi})
            p = np.array([float(v[k]) for k in COEFFICIENTS])
            return p[:4].reshape(2, 2), p[4:].reshape(2, 2)
        out.append(LinearBearing(b.node, coeffs))
    return out


@pytest.fixture(scope="module")
def rom():
    """RBF bearing from 64 Sobol runs of the test-rig geometry space (about 1.5 s). Its
    held-out error on the direct K is about 10 % (95th percentile, 64 LHS runs)."""
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        store = Store(d)
        run(make_design(load_space(EXAMPLES / "test_rig_geometry_space.toml"), 64, "sobol", seed=0),
            store, workers=1, progress=False)
        return ReducedBearing(RBFInterpolant(), fields=False).fit(store)


@pytest.fixture(scope="module")
def rom_model(system, rom):
    return system_model(system, rom.to_casadi(list(COEFFICIENTS)), training_box(rom),
                        speeds_rpm=SPEEDS_RPM)


def test_eigenvalue_derivatives_match_finite_differences(system, analytic_model):
    m, w = analytic_model, float(analytic_model.speeds_rad_s[2])
    cb = EigenCallback("eig", system.rotor.M, system.rotor.C + w * system.rotor.G, system.rotor.K,
                       [b.node for b in m.bearings], m.n_modes)
    coef = linear_bearings(m, SEED)
    p0 = np.concatenate([np.r_[K.ravel(), C.ravel()] for K, C in (b.coefficients(w) for b in coef)])
    P = ca.MX.sym("p", p0.size)
    J = np.asarray(ca.Function("J", [P], [ca.jacobian(cb(P), P)])(p0))
    # steps relative to the bearing's direct coefficient (K or C), not to each entry: the
    # cross-coupled entries are 1e-3 of it and a step on their own scale drowns in round-off
    scale = np.concatenate([np.repeat([np.abs(p0[8 * b:8 * b + 4]).max(),
                                       np.abs(p0[8 * b + 4:8 * b + 8]).max()], 4)
                            for b in range(len(coef))])
    Jfd = np.zeros_like(J)
    for j in range(p0.size):
        e = np.zeros(p0.size)
        e[j] = 1e-6 * scale[j]
        Jfd[:, j] = (np.asarray(cb(p0 + e)) - np.asarray(cb(p0 - e))).ravel() / (2 * e[j])
    # per unit relative change of the direct coefficient, rows are d(Re, Im lambda) [1/s]
    err, ref = np.abs(J - Jfd) * scale, np.abs(Jfd) * scale
    assert ref.max() > 0
    # central differences at a 1e-6 step: truncation ~1e-12, round-off ~1e-16 |lambda| / 1e-6
    assert err.max() < 1e-6 * ref.max()
    assert np.all(err.max(axis=0) < 1e-5 * ref.max(axis=0))  # each coefficient on its own


def test_margin_gradient_through_surrogate_matches_finite_differences(analytic_model):
    m = analytic_model
    F = ca.Function("F", [m.x], [m.margin, ca.gradient(m.margin, m.x)])
    x0 = m.vector(SEED)
    g = np.asarray(F(x0)[1]).ravel()
    span = m.upper - m.lower
    for j in range(x0.size):
        e = np.zeros(x0.size)
        e[j] = 1e-5 * span[j]
        fd = (float(F(x0 + e)[0]) - float(F(x0 - e)[0])) / (2 * e[j])
        assert abs(g[j] - fd) * span[j] < 1e-6 * max(1.0, abs(g[j]) * span[j])


def test_casadi_unbalance_response_equals_fullmodel(analytic_model):
    m = analytic_model
    ev = m.evaluate(SEED)
    ref = unbalance_response(m.rotor, linear_bearings(m, SEED), m.speeds_rad_s)
    assert np.abs(ev.response - ref).max() < 1e-10 * np.abs(ref).max()


def test_casadi_log_decrements_equal_damped_modes(analytic_model):
    m = analytic_model
    ev = m.evaluate(SEED)
    bearings = linear_bearings(m, SEED)
    for k, w in enumerate(m.speeds_rad_s):
        ref = damped_modes(m.rotor, bearings, w, n_modes=m.n_modes)
        np.testing.assert_allclose(ev.eigenvalues[k], ref.eigenvalues, rtol=1e-9)
        np.testing.assert_allclose(ev.log_decrement[k], ref.log_decrement, rtol=1e-7, atol=1e-9)
    # the KS margin is a lower bound of the hard minimum, within ln(terms) / sharpness
    assert ev.min_log_decrement - math.log(ev.log_decrement.size) / m.sharpness <= ev.margin
    assert ev.margin <= ev.min_log_decrement + 1e-12


@pytest.fixture(scope="module")
def stability_optimum(rom_model):
    return optimise(rom_model, SEED)


def test_optimiser_improves_stability_within_the_training_box(rom_model, stability_optimum):
    m, r = rom_model, stability_optimum
    x = m.vector(r.optimum)
    assert np.all(x >= m.lower) and np.all(x <= m.upper)
    assert r.status == "Solve_Succeeded"
    assert r.optimum_objective > r.start_objective + 0.05  # seed about 0.07
    assert r.optimum_min_log_decrement > 2 * r.start_min_log_decrement
    for name in r.active_bounds:
        k, side = name.split(" at ")
        j = m.design.index(k)
        assert np.isclose(x[j], m.lower[j] if side.startswith("lower") else m.upper[j], rtol=1e-6)


def test_response_optimum_meets_the_log_decrement_constraint(rom_model, stability_optimum):
    m, floor = rom_model, 0.15
    r = optimise(m, SEED, objective="response", min_log_decrement=floor)
    x = m.vector(r.optimum)
    assert np.all(x >= m.lower) and np.all(x <= m.upper)
    assert m.evaluate(r.optimum).margin >= floor - 1e-6
    # the seed (margin 0.07) violates the floor; the stability optimum is feasible, so the
    # response optimum must do at least as well as it
    assert r.optimum_peak_response_m <= stability_optimum.optimum_peak_response_m * (1 + 1e-6)


def test_stability_optimum_agrees_with_the_full_model(rom_model, stability_optimum, system):
    v = verify(rom_model, stability_optimum.optimum, system.bearing_cases)
    v0 = verify(rom_model, SEED, system.bearing_cases)
    assert v.full.min_log_decrement > 2 * v0.full.min_log_decrement  # the gain is real
    # measured: -0.0016 of 0.211 and +4.0 %. Bounds: 5 % of the optimum's log decrement, and
    # for the response the surrogate's own ~10 % stiffness error (the peak sits where the
    # bearings move, so it inherits that error; the shaft modes' damping much less)
    assert abs(v.log_decrement_error) < 0.01
    assert abs(v.peak_response_error) < 0.10


def test_ipopt_failure_raises_with_the_residual(analytic_model):
    with pytest.raises(ConvergenceError, match="did not converge") as e:
        optimise(analytic_model, SEED, ipopt_options={"max_iter": 1})
    assert np.isfinite(e.value.residual) and e.value.residual > 0
    # past its wall-time budget: IPOPT stops at its next iteration and says why
    with pytest.raises(ConvergenceError, match=r"did not converge \(Maximum_WallTime_Exceeded"):
        optimise(analytic_model, SEED, max_time_s=1e-6)


def test_speeds_outside_the_box_are_bad_input(system):
    with pytest.raises(ConfigError, match="speed range"):
        system_model(system, analytic_bearing(), BOX, speeds_rpm=[2000.0, 8000.0])
