"""The film energy resolved across the film (``film_layers``): the conduction limit of
Couette flow against its closed form, second-order convergence in the layers, exact energy
conservation, and the option's place in a full thermal solve."""

import math
from dataclasses import replace
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import tomllib

from tpjb.fullmodel import solve_static
from tpjb.fullmodel.config import ConfigError, make_case
from tpjb.fullmodel.film.geometry import Pad
from tpjb.fullmodel.film.reynolds import PadGrid
from tpjb.fullmodel.film.turbulence import EddyViscosity
from tpjb.fullmodel.rotor.hot_spot import morton_effect
from tpjb.fullmodel.thermal.film_energy import OilHeat, PadEnergy
from tpjb.fullmodel.film.profile import FilmProfile
from tpjb.fullmodel.thermal.film_layers import LayeredPadEnergy

OIL = OilHeat(860.0, 2000.0, 0.13)
MU, U, H = 0.03, 1.0, 2e-5  # Pa s, m/s, m: the film diffuses across in 3 ms, 2 mm of travel


def _couette_film(n_theta=24, n_z=4, h=H):
    """A 75-degree pad of uniform film h, the journal dragging oil at U, no pressure: the
    face flows and the dissipation of plane Couette flow."""
    pad = Pad(leading_rad=0.0, arc_rad=math.radians(75.0), pivot_rad=math.radians(37.5),
              pad_clearance_m=h, tilting=False, pivot_radius_m=0.05)
    g = PadGrid(pad, 0.05, 0.07, h, n_theta, n_z)
    width = np.where(np.arange(g.fa.size) < g.n_theta_faces, g.couette_width, 0.0)
    q = 0.5 * U * h * width
    drag = MU * U * U / h * g.area
    sol = SimpleNamespace(
        face_flow_m3_s=q, couette_flow_m3_s=q, film_thickness_m=np.full(g.n, h),
        film_fraction=np.ones(g.n), shear_factor=1.0, dissipation_W=drag,
        dissipation_profile_W=np.stack([drag, 0 * drag, 0 * drag], axis=1), profile=None)
    return g, sol


def _theta(T_in, T_j):
    return np.array([1.0, T_in, T_in, T_j, T_in])


def test_uniform_profile_is_the_linear_drag_and_parabolic_pressure_flow():
    """A viscosity uniform across the film: the layers' shares are the integrals of the
    linear drag profile 2 (1 - eta), of the pressure flow's 6 eta (1 - eta), of the
    dissipation's cross term (2 eta - 1) and of its pressure part 3 (2 eta - 1)^2; the
    Reynolds coefficients are the classical h^3 / (12 mu) and U h / 2."""
    for L in (2, 5, 16):
        e = np.linspace(0, 1, L + 1)
        p = FilmProfile.from_viscosity(np.full((1, L), 0.03))
        np.testing.assert_allclose(p.couette_flow[0], np.diff(2 * e - e * e), atol=1e-14)
        np.testing.assert_allclose(p.poiseuille_flow[0], np.diff(3 * e * e - 2 * e ** 3),
                                   atol=1e-14)
        np.testing.assert_allclose(p.cross_heat[0], np.diff(e * e - e), atol=1e-14)
        np.testing.assert_allclose(p.poiseuille_heat[0], np.diff(0.5 * (2 * e - 1) ** 3),
                                   atol=1e-14)
        np.testing.assert_allclose(p.drag_heat[0], 1 / L, rtol=1e-13)
        np.testing.assert_allclose([p.couette_viscosity[0], p.poiseuille_viscosity[0],
                                    p.couette_factor[0], p.shear_share[0]],
                                   [0.03, 0.03, 1.0, 0.5], rtol=1e-13)


def test_two_viscosity_film_against_its_closed_form():
    """The journal half at mu, the pad half at mu / 2: F0 = 3 / (2 mu), F1 = 7 / (8 mu),
    F2 = 5 / (8 mu). Dowson's flow coefficients, and the shares that follow from one shear
    stress across the film: the drag velocity is 2/3 of U at mid-film, so the pad half
    carries (1/6) / (7/12) of the drag flow and two thirds of its dissipation."""
    mu, L = 0.03, 8
    p = FilmProfile.from_viscosity(np.where(np.arange(L) < L // 2, mu, mu / 2)[None])
    F0, F1, F2 = 1.5 / mu, 7 / (8 * mu), 5 / (8 * mu)
    assert p.couette_viscosity[0] == pytest.approx(1 / F0, rel=1e-13)
    assert p.couette_factor[0] == pytest.approx(2 * F1 / F0, rel=1e-13)
    assert p.poiseuille_viscosity[0] == pytest.approx(1 / (12 * (F2 - F1 ** 2 / F0)), rel=1e-13)
    assert p.couette_flow[0, L // 2:].sum() == pytest.approx((1 / 6) / (7 / 12), rel=1e-12)
    assert p.drag_heat[0, L // 2:].sum() == pytest.approx(2 / 3, rel=1e-12)
    assert abs(p.cross_heat.sum()) < 1e-14
    np.testing.assert_allclose([p.poiseuille_flow.sum(), p.poiseuille_heat.sum()], 1.0,
                               rtol=1e-13)
    # the less viscous pad half takes more of the pressure flow than the uniform parabola's half
    assert p.poiseuille_flow[0, L // 2:].sum() > 0.5


@pytest.mark.parametrize("kind", ["layers", "parabolic"])
def test_couette_conduction_limit(kind):
    """Far from the inlet, plane Couette flow over an adiabatic pad with the journal at T_j
    carries all its dissipation mu U^2 / h into the journal, and the profile is
    T_j + (mu U^2 / k) (eta - eta^2 / 2): the pad sits mu U^2 / (2 k) above the journal.
    The parabola of the film-averaged model is then exact; the layers converge to it."""
    g, sol = _couette_film()
    T_j = 50.0
    energy = LayeredPadEnergy(g, 16) if kind == "layers" else PadEnergy(g)
    sy = energy.assemble(sol, OIL)
    (R,) = energy.responses([energy], [sy], [None])
    theta = _theta(T_j, T_j)
    film, pad = R.evaluate(theta)
    rise = MU * U * U / (2 * OIL.conductivity_W_mK)
    last = slice(-g.n_z, None)  # the trailing-edge column, fully developed
    np.testing.assert_allclose(pad[last] - T_j, rise, rtol=2e-3)
    # the film mean of that profile: T_j + rise * 2/3
    np.testing.assert_allclose(film[last] - T_j, 2 / 3 * rise, rtol=2e-3)
    qp, qj = R.wall_heat(theta)
    np.testing.assert_allclose(qp, 0.0, atol=1e-12 * sol.dissipation_W.max())
    np.testing.assert_allclose(qj[last], sol.dissipation_W[last], rtol=2e-3)


def test_layers_converge_at_second_order():
    """In the thermal entrance (a film 5x thicker: the oil crosses the pad before the heat
    crosses the film), the trailing-edge pad temperature converges at second order in the
    layers (successive differences fall by 4 per halving)."""
    g, sol = _couette_film(h=5 * H)
    pad = []
    for L in (4, 8, 16, 32):
        e = LayeredPadEnergy(g, L)
        (R,) = e.responses([e], [e.assemble(sol, OIL)], [None])
        pad.append(R.evaluate(np.array([1.0, 45.0, 45.0, 50.0, 45.0]))[1][-1])
    d = np.abs(np.diff(pad))
    rates = np.log2(d[:-1] / d[1:])
    assert np.all(rates > 1.8), (pad, rates)


def _entrance_march(h, T_in, T_j, nx=4000, ny=201):
    """Plane Couette flow entering at T_in between the journal at T_j and an adiabatic pad,
    marched along the pad by implicit Euler in x with second-order differences across the
    film (no axial conduction): the pad temperature at mid-arc and at the trailing edge."""
    import scipy.sparse as sp
    from scipy.sparse.linalg import splu

    y = np.linspace(0.0, h, ny)
    dy, k, rc = y[1], OIL.conductivity_W_mK, OIL.rho_cp
    u = U * (1 - y[1:] / h)
    length = 0.05 * math.radians(75.0)
    dx = length / nx
    lower = np.ones(ny - 2)
    lower[-1] = 2.0  # the adiabatic pad: a mirror node
    D2 = sp.diags([lower, np.full(ny - 1, -2.0), np.ones(ny - 2)], [-1, 0, 1]) * (k / dy ** 2)
    lu = splu((sp.diags(rc * u / dx) - D2).tocsc())
    src = np.full(ny - 1, MU * (U / h) ** 2)
    src[0] += k / dy ** 2 * T_j
    T = np.full(ny - 1, float(T_in))
    for i in range(nx):
        T = lu.solve(rc * u / dx * T + src)
        if i == nx // 2 - 1:
            mid = T[-1]
    return mid, T[-1]


def test_thermal_entrance_against_an_independent_march():
    """Where the parabola fails (the oil crosses the pad before the heat crosses the film):
    the layered pad temperature converges at first order in the theta cells (upwinding) to an
    independent marching solution of the same boundary-layer problem, within 1 % of the
    temperature rise at 120 cells."""
    h, T_in, T_j = 5 * H, 40.0, 50.0
    ref = np.array(_entrance_march(h, T_in, T_j))
    err = []
    for n_theta in (30, 60, 120):
        g, sol = _couette_film(n_theta=n_theta, n_z=2, h=h)
        e = LayeredPadEnergy(g, 16)
        (R,) = e.responses([e], [e.assemble(sol, OIL)], [None])
        pad = R.evaluate(np.array([1.0, T_in, T_in, T_j, T_in]))[1]
        mid = 0.5 * (pad[g.n // 2 - 1] + pad[g.n // 2 + 1])  # the cells each side of mid-arc
        err.append(np.abs(np.array([mid, pad[-1]]) - ref) / (ref - T_in))
    err = np.array(err)
    assert np.all(err[-1] < 0.01), err
    assert np.all(err[1:] < 0.6 * err[:-1]), err


def _balance(R, sy, theta, sol, inflow_T):
    """Dissipation + heat brought in - heat carried out - wall heats [W]."""
    out = sum(float(R.outflow_heat(k) @ theta) for k in sy.outflow) * OIL.rho_cp
    inn = sum(float(f.sum()) * inflow_T[k] for k, (_, f) in sy.inflow.items()) * OIL.rho_cp
    qp, qj = R.wall_heat(theta)
    return sol.dissipation_W.sum() + inn - out - qp.sum() - qj.sum()


def _pressure_film(n_layers, seed=3):
    """The layers' conservation case: a pressure-driven part that runs backward near the pad
    at the leading edge, a dissipation with its cross-film shape and a viscosity varying
    across the film on ``n_layers`` sub-layers."""
    g, sol = _couette_film(h=5 * H)
    rng = np.random.default_rng(seed)
    th = (g.theta_c - g.pad.leading_rad) / g.pad.arc_rad
    zn = g.z_c / g.length + 0.5
    p = 2e5 * np.sin(math.pi * th) * np.sin(math.pi * zn)
    K = (5 * H) ** 3 / (12 * MU)
    inner = (g.fa >= 0) & (g.fb >= 0)
    pa = np.where(g.fa >= 0, p[np.maximum(g.fa, 0)], 0.0)
    pb = np.where(g.fb >= 0, p[np.maximum(g.fb, 0)], 0.0)
    sol.face_flow_m3_s = sol.couette_flow_m3_s + K * g.geo / g.radius * (pa - pb) / np.where(
        inner, 1.0, 0.5)
    drag = sol.dissipation_profile_W[:, 0]
    sol.dissipation_profile_W = np.stack([drag, 0.3 * drag * rng.standard_normal(g.n),
                                          0.2 * drag], axis=1)
    sol.dissipation_W = drag + 0.2 * drag
    profile = FilmProfile.from_viscosity(0.03 * np.exp(0.5 * rng.standard_normal((g.n, n_layers))))
    sol.profile = profile  # the energy takes the profile the film was solved with from it
    return g, sol, profile


@pytest.mark.parametrize("turbulent", [False, True])
def test_layers_conserve_energy_with_pressure_flow_and_pad_conduction(turbulent):
    """A pressure-driven part that runs backward near the pad at the leading edge (where the
    pressure rises) and forward at the trailing edge, a dissipation with its cross-film shape,
    and a pad face that conducts (a diagonal influence): heat in equals heat out to round-off,
    also with a turbulent film's eddy viscosity and diffusivity across it."""
    g, sol, profile = _pressure_film(6)
    if turbulent:
        mu = profile.viscosity
        eddy = EddyViscosity(np.linspace(0.2, 1.0, g.n), np.linspace(20.0, 200.0, g.n),
                             1.0 / (1.0 / mu).mean(axis=1))
        sol.profile = FilmProfile.from_viscosity(mu, eddy)
    e = LayeredPadEnergy(g, 6)
    sy = e.assemble(sol, OIL)
    # the Poiseuille part leaves through the leading edge in the layers near the pad
    lead_in, lead_out = sy.inflow[1][1].sum(), sy.outflow[1][1].sum()
    assert lead_in > lead_out > 0
    U_, s = np.eye(g.n), np.full(g.n, 0.5)  # each cell's face 0.5 K above supply per W
    (R,) = e.responses([e], [sy], [(U_, s)])
    theta = np.array([1.0, 55.0, 60.0, 52.0, 40.0])
    edge_T = {1: 55.0, 2: 60.0, 3: 40.0, 4: 40.0}
    # to the round-off of the heat flows the balance sums, sum |A| |T| [W] (4e-10 W here for
    # the laminar film, below its dissipation's 1e-9; the eddy diffusivity makes the
    # cross-film conduction ~1e3 x the laminar one)
    flows = (abs(sy.A) @ abs(R.layers @ theta)).sum()
    assert abs(_balance(R, sy, theta, sol, edge_T)) < 1e-14 * flows
    # the pad face is its supply temperature plus 0.5 K per W it receives
    qp, _ = R.wall_heat(theta)
    np.testing.assert_allclose(R.pad @ theta, 40.0 + 0.5 * qp, rtol=1e-12)


def parse_case(text):
    return make_case(tomllib.loads(text))


CASE = """
[model]
physics = "{physics}"
[bearing]
kind = "tilting_pad"
n_pads = 4
journal_radius_m = 0.050
length_m = 0.070
bearing_clearance_m = 7.844e-5
pad_clearance_m = 1.48e-4
pad_arc_deg = 75.0
pivot_offset = 0.5
load_on = "between"
[lubricant]
mu0_Pa_s = 0.0277
beta_1_K = 0.0341
T0_C = 40.0
density_kg_m3 = 860.0
[operating]
speed_rpm = 3000
load_N = [0.0, -10000.0]
supply_temperature_C = 40.0
[thermal]
{thermal}
"""


def test_config_refuses_layers_without_the_profile():
    with pytest.raises(ConfigError, match="thermal.film_layers: only with"):
        parse_case(CASE.format(physics="thd", thermal="film_layers = 8"))
    with pytest.raises(ConfigError, match="thermal.film_profile"):
        parse_case(CASE.format(physics="thd", thermal='film_profile = "cubic"'))
    # the resolved film carries Ng & Pan's eddy viscosity, not Constantinescu's bulk law
    with pytest.raises(ConfigError, match=r"^turbulence.model: with thermal.film_profile = "
                                          r"'layers' must be laminar\|ng_pan"):
        parse_case(CASE.format(physics="thd", thermal='film_profile = "layers"')
                   + '[turbulence]\nmodel = "constantinescu"\n')
    with pytest.raises(ConfigError, match=r"thermal.film_layers.*\[2, 40\]"):
        parse_case(CASE.format(physics="thd", thermal='film_profile = "layers"\nfilm_layers = 1'))


@pytest.fixture(scope="module")
def solved():
    base = parse_case(CASE.format(physics="thd", thermal=""))
    lay = parse_case(CASE.format(physics="thd", thermal='film_profile = "layers"\nfilm_layers = 6'))
    return (base, solve_static(base)), (lay, solve_static(lay))


def test_thd_solve_with_layers_conserves_heat_and_meets_the_parabola_at_low_peclet(solved):
    """A whole THD bearing on layered films: the dissipation leaves with the oil and through
    the pads to round-off, the adiabatic journal takes no net heat, and at 3000 rpm (a
    moderate film Peclet number, where a parabola fits the profile) the maximum pad
    temperature rise is within 5 % of the parabolic model's."""
    (_, r0), (_, r1) = solved
    h = r1.coupled.heat
    out = h.convected_W + h.pad_heat_W + h.journal_heat_W
    assert abs(h.dissipation_W - out) < 1e-9 * h.dissipation_W
    assert abs(h.journal_heat_W) < 1e-9 * h.dissipation_W
    rise0 = r0.max_pad_temperature_C - 40.0
    rise1 = r1.max_pad_temperature_C - 40.0
    assert abs(rise1 - rise0) < 0.05 * rise0, (rise0, rise1)


def test_morton_refuses_layers(solved):
    """The hot spot's film feedback is the parabola's wall coefficient: one line, no result."""
    (_, _), (case, res) = solved
    with pytest.raises(ConfigError, match=r"^morton: needs thermal.film_profile = 'parabolic'"):
        morton_effect(case, res, (1e-7, 1e-7), n_phases=8)


def test_cross_film_sections_are_the_layers_of_the_mid_plane(solved, tmp_path):
    """The cross-film figure's data: each pad's mid-plane layers, whose mean is the film
    temperature there; on the hottest pad the pad-side layer at the trailing edge is hotter
    than the journal-side one (the oil at rest by the pad dwells and heats)."""
    from tpjb.fullmodel.plots import cross_film_sections, plot_fields

    (_, _), (_, res) = solved
    sections = cross_film_sections(res)
    for (th, eta, T), f, p in zip(sections, res.bearing.films, res.coupled.heat.pads):
        g = f.grid
        assert T.shape == (g.n_theta, 6) and th.size == g.n_theta + 1 and eta.size == 7
        rows = [g.n_z // 2 - 1, g.n_z // 2]
        np.testing.assert_allclose(T.mean(axis=1), p.film_C[:, rows].mean(axis=1), rtol=1e-12)
    hottest = max(sections, key=lambda s: s[2].max())[2]
    assert hottest[-1, -1] > hottest[-1, 0]
    names = [p.name for p in plot_fields(res, tmp_path)]
    assert "cross_film.png" in names


def test_outer_iteration_returns_only_answers_within_its_tolerances():
    """No cycle is accepted: a coupled solve stopped before its changes fall below tol_K and
    tol_m (the bundled Fillon case needs 13 outer iterations at 4000 rpm) fails and states
    its last change, instead of returning that iterate."""
    from tpjb.errors import ConvergenceError
    from tpjb.fullmodel import load_case

    case = load_case(Path(__file__).resolve().parents[1] / "examples" / "fillon1992_4pad_lbp.toml")
    th = replace(case.physics.thermal, film_profile="layers", max_iter=8)
    case = replace(case, physics=replace(case.physics, thermal=th))
    with pytest.raises(ConvergenceError, match=r"not converged in 8 outer iterations "
                                               r"\(last change [0-9.e-]+ K, [0-9.e-]+ m"):
        solve_static(case)
