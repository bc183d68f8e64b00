"""Condensed thermo-elastic pad FEM: free thermal growth, energy balance, load transfer,
mesh convergence, condensation against a direct solve, pad independence, input checks."""

import numpy as np
import pytest
from skfem import BilinearForm, ElementVector, condense, solve
from skfem.helpers import div, dot, grad
from skfem.models.elasticity import lame_parameters, linear_elasticity

from tpjb.errors import ConfigError
from tpjb.fullmodel.film.geometry import build_geometry
from tpjb.fullmodel.film.reynolds import PadGrid
from tpjb.fullmodel.thermal.pad_fem import PadFEM, PadMesh
from tpjb.fullmodel.thermal.settings import PadMaterial

R, L, CB, CP, T_PAD = 0.07, 0.056, 7e-5, 1.24e-4, 0.019
GEO = build_geometry("tilting_pad", R, L, CB, n_pads=5, pad_clearance=CP,
                     pad_arc=np.radians(56.3), pad_thickness=T_PAD)


def make_grid(pad=0, n_theta=30, n_z=12):
    return PadGrid(GEO.pads[pad], R, L, CB, n_theta, n_z)


def point_sets(g):
    rel = g.pad.pivot_rad
    return [(g.theta_c - rel, g.z_c), (g.f_theta - rel, g.f_z), (g.v_theta - rel, g.v_z)]


@pytest.fixture(scope="module")
def grid():
    return make_grid()


@pytest.fixture(scope="module")
def fem(grid):
    return PadFEM(grid, T_PAD)


def test_uniform_rise_is_free_expansion_about_pivot(fem, grid):
    # stress-free growth u = alpha dT (x - x_pivot): representable exactly by the
    # isoparametric elements and met exactly by the tied patch, so the FE reproduces it at the
    # discrete face to round-off, and the continuum u_r up to the face's geometric error
    dT, alpha = 30.0, fem.material.expansion_1_K
    zero = np.zeros(grid.n)
    xyz = fem.mesh.doflocs.T.ravel()   # node positions as a displacement vector
    for (phi, z), u in zip(point_sets(grid), fem.deflection(zero, zero, dT)):
        x_er = fem.face_probe(phi, z) @ xyz                  # x . e_r on the discrete face
        discrete = alpha * dT * (x_er - fem.back_radius_m * np.cos(phi))
        assert np.abs(u - discrete).max() < 1e-10 * np.abs(discrete).max()
        continuum = alpha * dT * (fem.face_radius_m - fem.back_radius_m * np.cos(phi))
        assert np.abs(u - continuum).max() < 1e-5 * np.abs(continuum).max()
    # the film face moves toward the journal: the pad grows outward from its back-face pivot
    assert np.all(continuum < 0)


def test_heat_balance_and_isothermal_limit(fem, grid):
    zero = np.zeros(grid.n)
    assert np.all(fem.face_temperature_rise(zero) == 0)
    assert np.all(fem.temperature_field(zero, 40.0) == 40.0)
    np.testing.assert_allclose(fem.heat_load.sum(axis=0), 1.0, rtol=1e-13)

    Q, h = 25.0, fem.material.back_h_W_m2K
    heat = Q * grid.area / grid.area.sum()              # uniform flux over the film face
    rise = fem.temperature_field(heat, 0.0)
    ones = np.ones(rise.size)
    assert abs(h * ones @ fem.convection_matrix @ rise - Q) < 1e-8 * Q

    # the convective faces (back less the 2a x 2a patch, two ends, two sides) measured
    # independently: their area and the integral of r (exact for the nodal r field)
    rf, rb, a, arc = fem.face_radius_m, fem.back_radius_m, fem.pivot_contact_radius_m, grid.pad.arc_rad
    area = rb * arc * L - 4 * a**2 + 2 * T_PAD * L + arc * (rb**2 - rf**2)
    r_int = rb * (rb * arc * L - 4 * a**2) + L * (rb**2 - rf**2) + 2 * arc * (rb**3 - rf**3) / 3
    assert abs(fem.convective_area_m2 - area) < 1e-12 * area
    assert abs(ones @ fem.convection_matrix @ ones - area) < 1e-12 * area
    assert abs(ones @ fem.convection_matrix @ fem.node_coordinates()[0] - r_int) < 1e-12 * r_int

    # hot face, cooler back: heat flows from the film through the pad
    r = fem.node_coordinates()[0]
    assert rise[np.isclose(r, rf)].mean() > rise[np.isclose(r, rb)].mean() > 0

    # a very conductive pad is isothermal at Q / (h A)
    iso = PadFEM(grid, T_PAD, material=PadMaterial(conductivity_W_mK=1e7))
    np.testing.assert_allclose(iso.temperature_field(heat, 0.0), Q / (h * area), rtol=1e-3)
    np.testing.assert_allclose(iso.face_temperature_rise(heat), Q / (h * area), rtol=1e-3)


def test_pressure_force_transfer(fem, grid):
    p = np.random.default_rng(1).uniform(0, 5e6, grid.n)
    f = fem.pressure_load @ p
    # force on the pad: p times the cell's face area (journal-radius area x Rf/R) along the
    # mean of e_r over the cell, sin(d/2)/(d/2) e_r(phi_c)
    dphi = np.diff(grid.theta_faces)[0]
    phi_c = grid.theta_c - grid.pad.pivot_rad
    mag = p * grid.area * fem.face_radius_m / R * np.sinc(dphi / 2 / np.pi)
    expect = np.array([mag @ np.cos(phi_c), mag @ np.sin(phi_c), 0.0])
    np.testing.assert_allclose([f[0::3].sum(), f[1::3].sum(), f[2::3].sum()], expect,
                               rtol=1e-12, atol=1e-12 * np.abs(expect).max())
    # the magnitude, cell by cell: p times the face area
    fx, fy = (fem.pressure_load[c::3].sum(axis=0).A1 for c in (0, 1))
    np.testing.assert_allclose(np.hypot(fx, fy), grid.area * fem.face_radius_m / R
                               * np.sinc(dphi / 2 / np.pi), rtol=1e-12)


def test_pressure_deflection_converges_under_refinement():
    g = make_grid(n_theta=10, n_z=4)
    p = 2e6 * (1 - (2 * g.z_c / L) ** 2)               # parabolic axial profile
    u = [PadFEM(g, T_PAD, mesh=PadMesh(4 * k, k, 4 * k)).deflection(p, 0 * p, 0.0)[2]
         for k in (1, 2, 3)]
    d12, d23 = np.abs(u[1] - u[0]).max(), np.abs(u[2] - u[1]).max()
    # h halves then drops by a third: a converging sequence shrinks its increments
    assert d23 < 0.5 * d12
    assert d23 < 0.05 * np.abs(u[2]).max()
    # the pad bends about its pivot: the pressure pushes the face outward everywhere, most at
    # the corners far from the pivot
    assert np.all(u[2] > 0)


def direct_solve(fem, grid, p, heat, rise):
    """Fresh assembly with skfem's own forms and a sparse solve of the full problem."""
    m = fem.material
    b = fem.basis
    vb = b.with_element(ElementVector(b.elem))
    KT = BilinearForm(lambda u, v, w: m.conductivity_W_mK * dot(grad(u), grad(v))).assemble(b) \
        + m.back_h_W_m2K * fem.convection_matrix
    T = solve(KT, fem.heat_load @ heat)
    lam, mu = lame_parameters(m.youngs_modulus_Pa, m.poisson)
    K = linear_elasticity(lam, mu).assemble(vb)
    beta = (3 * lam + 2 * mu) * m.expansion_1_K
    C = BilinearForm(lambda u, v, w: beta * u * div(v)).assemble(b, vb)
    total = T + rise
    nodes = fem.clamped_nodes
    dofs = (3 * nodes[:, None] + np.arange(3)).ravel()
    x = np.zeros(vb.N)
    x[dofs] = (m.expansion_1_K * total[nodes][:, None]
               * (fem.mesh.doflocs[:, nodes].T - fem.pivot_xyz)).ravel()
    u = solve(*condense(K, fem.pressure_load @ p + C @ total, x=x, D=dofs))
    face = fem.heat_load.T @ T
    return [fem.face_probe(phi, z) @ u for phi, z in point_sets(grid)], face


@pytest.mark.parametrize("case", ["adjoint", "direct"])
def test_condensed_operators_match_direct_solve(case, fem, grid):
    # the default film grid has more loads than face components (adjoint path); a coarse
    # film grid on a coarse mesh takes the direct path
    if case == "direct":
        grid = make_grid(n_theta=6, n_z=4)
        fem = PadFEM(grid, T_PAD, mesh=PadMesh(4, 1, 4))
    rng = np.random.default_rng(7)
    p, heat, rise = rng.uniform(0, 4e6, grid.n), rng.uniform(0, 0.5, grid.n), 17.0
    ref, face = direct_solve(fem, grid, p, heat, rise)
    for got, want in zip(fem.deflection(p, heat, rise), ref):
        assert np.abs(got - want).max() < 1e-10 * np.abs(want).max()
    np.testing.assert_allclose(fem.face_temperature_rise(heat), face, rtol=1e-10)


def test_thermal_influence_is_reciprocal_and_positive(fem):
    # Maxwell-Betti for heat: the cell average is the transpose of the cell load. Heat anywhere
    # warms every cell; semi-definite only, as the face field has fewer nodes than film cells
    Z = fem.thermal_influence
    assert np.abs(Z - Z.T).max() < 1e-12 * np.abs(Z).max()
    assert np.all(Z > 0)
    assert np.linalg.eigvalsh(0.5 * (Z + Z.T)).min() > -1e-12 * np.abs(Z).max()


def test_pads_share_operators(fem, grid):
    other_grid = make_grid(pad=3)
    other = PadFEM(other_grid, T_PAD)
    np.testing.assert_allclose(other.thermal_influence, fem.thermal_influence, rtol=1e-12,
                               atol=1e-12 * np.abs(fem.thermal_influence).max())
    rng = np.random.default_rng(3)
    p, heat = rng.uniform(0, 4e6, grid.n), rng.uniform(0, 0.5, grid.n)
    for a, b in zip(fem.deflection(p, heat, 12.0), other.deflection(p, heat, 12.0)):
        assert np.abs(a - b).max() < 1e-11 * np.abs(a).max()


@pytest.mark.parametrize("kwargs, field", [
    ({"thickness_m": 0.0}, "thickness_m"),
    ({"thickness_m": -0.01}, "thickness_m"),
    ({"pivot_contact_radius_m": 0.0}, "pivot_contact_radius_m"),
    ({"pivot_contact_radius_m": 0.05}, "pivot_contact_radius_m"),
    ({"mesh": PadMesh(n_phi=3)}, "PadMesh.n_phi"),
])
def test_bad_model_input(kwargs, field, grid):
    args = {"thickness_m": T_PAD} | kwargs
    with pytest.raises(ConfigError, match=field):
        PadFEM(grid, **args)


@pytest.mark.parametrize("make, field", [
    (lambda: PadMaterial(poisson=0.5), "PadMaterial.poisson"),
    (lambda: PadMaterial(poisson=0.0), "PadMaterial.poisson"),
    (lambda: PadMaterial(youngs_modulus_Pa=-1.0), "PadMaterial.youngs_modulus_Pa"),
    (lambda: PadMaterial(conductivity_W_mK=0.0), "PadMaterial.conductivity_W_mK"),
    (lambda: PadMaterial(back_h_W_m2K=float("nan")), "PadMaterial.back_h_W_m2K"),
    (lambda: PadMaterial(expansion_1_K=0.0), "PadMaterial.expansion_1_K"),
    (lambda: PadMesh(n_r=0), "PadMesh.n_r"),
    (lambda: PadMesh(n_z=2.5), "PadMesh.n_z"),
    (lambda: PadMesh(order=3), "PadMesh.order"),
])
def test_bad_material_or_mesh(make, field):
    with pytest.raises(ConfigError, match=field):
        make()
