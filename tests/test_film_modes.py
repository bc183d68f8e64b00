"""The film energy on a few global modes across the film (``film_modes``): the projection is
the layered system when the modes span the sub-layers, energy is conserved to round-off with
pressure flow and pad conduction, the thermal entrance meets the independent march within the
layers' tolerance and converges to the sub-layers' solution with the modes, and the option's
place in the configuration and a full thermal solve."""


import numpy as np
import pytest

from tpjb.fullmodel import solve_static
from tpjb.fullmodel.config import ConfigError
from tpjb.fullmodel.thermal.film_layers import LayeredPadEnergy
from tpjb.fullmodel.thermal.film_modes import SUB_LAYERS, ModalPadEnergy, modal_basis

from test_film_layers import (CASE, H, MU, OIL, _balance, _couette_film, _entrance_march,
                              _pressure_film, parse_case)


THETA = np.array([1.0, 55.0, 60.0, 52.0, 40.0])
EDGE_T = {1: 55.0, 2: 60.0, 3: 40.0, 4: 40.0}


def _pad(n):
    """A pad whose face in each cell is 0.5 K above supply per W it receives there."""
    return np.eye(n), np.full(n, 0.5)


def test_modes_are_orthonormal_polynomials_with_the_mean_first():
    V = modal_basis(SUB_LAYERS, 5)
    d = np.full(SUB_LAYERS, 1.0 / SUB_LAYERS)
    np.testing.assert_allclose(V.T @ (d[:, None] * V), np.eye(5), atol=1e-13)
    np.testing.assert_allclose(V[:, 0], 1.0, rtol=1e-13)
    eta = (np.arange(SUB_LAYERS) + 0.5) / SUB_LAYERS
    # the span is the polynomials of degree 4: a quartic is reproduced exactly
    f = 1 + eta - 3 * eta ** 2 + eta ** 4
    np.testing.assert_allclose(V @ (V.T @ (d * f)), f, atol=1e-12)


@pytest.mark.parametrize("pad", [True, False])
def test_as_many_modes_as_sub_layers_is_the_layered_system(pad):
    """The projection onto a complete basis is the layered film itself: the same sub-layer
    and pad-face responses to round-off, with a conducting pad (and a thermal transient's
    stored-heat offsets of its face) or an adiabatic one."""
    L = 6
    g, sol, profile = _pressure_film(L)
    lay, mod = LayeredPadEnergy(g, L), ModalPadEnergy(g, L, L)
    factors = [_pad(g.n) if pad else None]
    offsets = [np.random.default_rng(1).uniform(0.0, 3.0, g.n)] if pad else None
    (R0,) = lay.responses([lay], [lay.assemble(sol, OIL)], factors, offsets)
    (R1,) = mod.responses([mod], [mod.assemble(sol, OIL)], factors, offsets)
    scale = np.abs(R0.layers).max()
    np.testing.assert_allclose(R1.layers, R0.layers, atol=1e-12 * scale)
    np.testing.assert_allclose(R1.pad, R0.pad, atol=1e-12 * scale)


@pytest.mark.parametrize("n_modes", [2, 3, 5])
def test_modes_conserve_energy_with_pressure_flow_and_pad_conduction(n_modes):
    """With few modes: dissipation plus the heat brought in equals the heat carried out and
    conducted into the walls, to round-off; the pad face is its supply temperature plus
    0.5 K per W it receives."""
    g, sol, profile = _pressure_film(SUB_LAYERS)
    e = ModalPadEnergy(g, n_modes)
    sy = e.assemble(sol, OIL)
    assert sy.inflow[1][1].sum() > sy.outflow[1][1].sum() > 0  # backflow at the leading edge
    (R,) = e.responses([e], [sy], [_pad(g.n)])
    assert abs(_balance(R, sy, THETA, sol, EDGE_T)) < 1e-9 * sol.dissipation_W.sum()
    qp, _ = R.wall_heat(THETA)
    np.testing.assert_allclose(R.pad @ THETA, 40.0 + 0.5 * qp, rtol=1e-12)
    # the film temperature is the modes' mean, the first mode
    np.testing.assert_allclose(R.film, R.layers.reshape(g.n, SUB_LAYERS, -1).mean(axis=1),
                               rtol=1e-13)


def _entrance(energy, g, sol, T_in, T_j):
    (R,) = energy.responses([energy], [energy.assemble(sol, OIL)], [None])
    pad = R.evaluate(np.array([1.0, T_in, T_in, T_j, T_in]))[1]
    return np.array([0.5 * (pad[g.n // 2 - 1] + pad[g.n // 2 + 1]), pad[-1]])


def test_thermal_entrance_against_the_march_and_convergence_with_the_modes():
    """The layers' thermal-entrance case at 120 cells (``test_film_layers``): from three
    modes the pad temperature at mid-arc and at the trailing edge is within 0.45 % of the
    rise of the independent march (the 16 layers' accuracy there), and the modes converge
    to the solution of their 40 sub-layers (within 1e-4 of the rise at 6 modes)."""
    h, T_in, T_j = 5 * H, 40.0, 50.0
    ref = np.array(_entrance_march(h, T_in, T_j))
    g, sol = _couette_film(n_theta=120, n_z=2, h=h)
    fine = _entrance(LayeredPadEnergy(g, SUB_LAYERS), g, sol, T_in, T_j)
    err = {}
    for M in (2, 3, 4, 6):
        pad = _entrance(ModalPadEnergy(g, M), g, sol, T_in, T_j)
        err[M] = np.abs(pad - fine).max() / (ref - T_in).min()
        if M >= 3:
            assert np.all(np.abs(pad - ref) < 0.0045 * (ref - T_in)), (M, pad, ref)
    assert err[2] > err[3] > err[6] and err[6] < 1e-4, err


def test_couette_conduction_limit():
    """Developed plane Couette flow over an adiabatic pad (``test_film_layers``): the
    quadratic profile, which three modes contain, puts the pad mu U^2 / (2 k) above the
    journal."""
    g, sol = _couette_film()
    e = ModalPadEnergy(g, 3)
    (R,) = e.responses([e], [e.assemble(sol, OIL)], [None])
    theta = np.array([1.0, 50.0, 50.0, 50.0, 50.0])
    _, pad = R.evaluate(theta)
    last = slice(-g.n_z, None)
    rise = MU * 1.0 / (2 * OIL.conductivity_W_mK)
    np.testing.assert_allclose(pad[last] - 50.0, rise, rtol=2e-3)


def test_config_selects_and_checks_the_modes():
    case = parse_case(CASE.format(physics="thd", thermal='film_profile = "modes"\nfilm_modes = 4'))
    assert case.physics.thermal.film_profile == "modes"
    assert case.physics.thermal.film_modes == 4
    with pytest.raises(ConfigError, match="thermal.film_modes: only with"):
        parse_case(CASE.format(physics="thd", thermal="film_modes = 4"))
    with pytest.raises(ConfigError, match=r"thermal.film_modes.*\[2, 12\]"):
        parse_case(CASE.format(physics="thd", thermal='film_profile = "modes"\nfilm_modes = 1'))
    with pytest.raises(ConfigError, match=r"^turbulence.model: with thermal.film_profile = "
                                          r"'modes' must be laminar\|ng_pan"):
        parse_case(CASE.format(physics="thd", thermal='film_profile = "modes"')
                   + '[turbulence]\nmodel = "constantinescu"\n')


@pytest.mark.slow  # about 17 s: .ci/run runs it (pytest -m slow)
def test_thd_solve_with_modes_conserves_heat_and_meets_the_layers():
    """A whole THD bearing on modal films: heat conserved to round-off, no net heat into the
    adiabatic journal, and the maximum pad temperature within 0.2 K of 40 layers'."""
    def solve(thermal):
        return solve_static(parse_case(CASE.format(physics="thd", thermal=thermal)))

    r = solve('film_profile = "modes"')
    h = r.coupled.heat
    out = h.convected_W + h.pad_heat_W + h.journal_heat_W
    assert abs(h.dissipation_W - out) < 1e-9 * h.dissipation_W
    assert abs(h.journal_heat_W) < 1e-9 * h.dissipation_W
    assert h.pads[0].layers_C.shape[-1] == SUB_LAYERS
    ref = solve('film_profile = "layers"\nfilm_layers = 40')
    assert abs(r.max_pad_temperature_C - ref.max_pad_temperature_C) < 0.2, (
        r.max_pad_temperature_C, ref.max_pad_temperature_C)
