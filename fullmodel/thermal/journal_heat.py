"""Heat path from the films into the shaft: steady conduction in the rotor fraction.

What it models (``[thermal] journal = "conduction"``; seed section 5.6.2, eqs 5.71-5.75)
--------------------------------------------------------------------------------------
The rotor fraction is a solid cylinder of radius R, symmetric about the bearing mid-plane:
the bearing width L plus an overhang ``l_e`` beyond each side. Steady axisymmetric
conduction ``div(k grad T) = 0`` (eq 5.74 at steady state, no source in the steel) with:

* the film heat entering the outer surface r = R over the bearing width, spread uniformly
  (the films see one uniform journal temperature; the axial shape of their heat is not
  resolved, see below);
* the plane end faces z = +-(L/2 + l_e) conducting to the part of the rotor in equilibrium
  with the environment at a distance d_A, ``n.(k grad T) = (k / d_A)(T_env - T)`` (eq 5.73);
* optionally, the overhang's surface r = R, L/2 < |z| < L/2 + l_e, convecting to T_env
  with ``h_shaft`` (not in the seed: its fraction is the bearing width, l_e = 0).

The problem is linear, so one solve per geometry (per W of film heat) gives the rise above
T_env of the surface mean over the bearing width and of the section mean. The films see
``T_j`` = that surface mean, and the journal's heat balance becomes
``Q_films_into_journal = G (T_j - T_env)`` with ``G = 1 / (surface rise per W)`` [W/K].

Radial growth: for a long solid cylinder with free ends and an axisymmetric temperature,
``u_r(R) = alpha R (Tbar - T_ref)`` with Tbar the mean of T over the cross-section, whatever
the Poisson ratio (Timoshenko & Goodier, Theory of Elasticity, 3rd ed. 1970, section 150:
``epsilon_z = alpha Tbar`` and the plane-strain Lame solution). The film sees the growth of
the fraction in the bearing width: Tbar averaged over |z| < L/2, which is
``T_env + kappa (T_j - T_env)`` with ``kappa`` = section rise / surface rise (< 1: the
surface is the hottest radius). Using the long-cylinder result section by section neglects
the axial stresses of the z-gradient; it is exact for an axially uniform field.

Why a finite-element solve (quadratic quadrilaterals in r-z, scikit-fem, weighted by r):
with the end conduction alone the field is a Fourier-Bessel series (``cos(beta_n z)
I0(beta_n r)``, ``beta tan(beta H) = 1 / d_A``; tests/test_journal_conduction.py checks the
FE against it), but convection on part of the outer surface couples those modes, and the
FE handles both with one code path. It is built once per geometry (milliseconds).

Units: SI; temperatures in C, G in W/K.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from .settings import JournalConduction

@dataclass(frozen=True)
class JournalPath:
    """The rotor fraction's response, reduced to what the bearing model needs.

    ``conductance_W_K``: G, film heat into the journal per K of (surface mean - T_env);
    ``mean_ratio``: kappa, rise of the section mean over the bearing width per K of the
    surface mean's rise."""

    conductance_W_K: float
    mean_ratio: float

    def growth_temperature(self, journal_C: float, environment_C: float) -> float:
        """The section-mean temperature [C] over the bearing width that sets the growth."""
        return environment_C + self.mean_ratio * (journal_C - environment_C)


@dataclass
class FractionField:
    """Steady rise above T_env [K] in the rotor fraction per W of film heat: the FE solution
    and its integrals (half domain 0 <= z <= L/2 + l_e by symmetry; heat for the whole)."""

    basis: object
    rise_K: np.ndarray           # nodal values, per W
    surface_rise_K: float        # mean over r = R, |z| < L/2
    section_rise_K: float        # mean over the cross-sections, |z| < L/2
    end_loss_W: float            # through both end faces (eq 5.73)
    shaft_loss_W: float          # convected from both overhangs

    def at(self, r, z) -> np.ndarray:
        """Rise per W [K] at points (r, |z|) [m]."""
        pts = np.vstack([np.atleast_1d(np.asarray(r, float)), np.abs(np.atleast_1d(z))])
        return self.basis.probes(pts) @ self.rise_K


def fraction_field(radius_m: float, length_m: float, model: JournalConduction,
                   n_r: int = 10, n_z: int = 10) -> FractionField:
    """Solve the rotor fraction (module docstring) for 1 W of film heat on a mesh of
    ``n_r`` radial and ``n_z`` axial quadratic elements over the bearing's half width
    (the overhang gets elements of about the same length, at least 2)."""
    from skfem import (Basis, BilinearForm, ElementQuad2, FacetBasis, Functional, LinearForm,
                       MeshQuad1, solve)
    from skfem.helpers import dot, grad

    R, half, le = radius_m, 0.5 * length_m, model.overhang_m
    k, hs = model.conductivity_W_mK, model.shaft_h_W_m2K
    hA = k / model.environment_distance_m  # eq 5.73's end-face conductance [W/(m2 K)]
    H = half + le
    # finer towards the surface and the bearing edge, where the heat enters and turns
    r = R * np.sin(0.5 * math.pi * np.linspace(0.0, 1.0, n_r + 1))
    z = half * np.sin(0.5 * math.pi * np.linspace(0.0, 1.0, n_z + 1))
    if le > 0:
        n_e = max(2, min(64, math.ceil(n_z * le / half)))
        z = np.r_[z, half + le * np.linspace(0.0, 1.0, n_e + 1)[1:]]
    mesh = MeshQuad1.init_tensor(r, z)  # straight edges: the domain is a rectangle
    elem = ElementQuad2()
    basis = Basis(mesh, elem, intorder=5)
    eps = 1e-9 * H
    heated = mesh.facets_satisfying(lambda x: (x[0] > R - eps) & (x[1] < half + eps))
    ends = mesh.facets_satisfying(lambda x: x[1] > H - eps)
    K = BilinearForm(lambda u, v, w: k * dot(grad(u), grad(v)) * w.x[0]).assemble(basis)
    robin = BilinearForm(lambda u, v, w: u * v * w.x[0])
    end_basis = FacetBasis(mesh, elem, facets=ends, intorder=5)
    K = K + hA * robin.assemble(end_basis)
    shaft_basis = None
    if le > 0 and hs > 0:
        shaft = mesh.facets_satisfying(lambda x: (x[0] > R - eps) & (x[1] > half - eps))
        shaft_basis = FacetBasis(mesh, elem, facets=shaft, intorder=5)
        K = K + hs * robin.assemble(shaft_basis)
    # 1 W over the whole surface 2 pi R L, so 1/2 W on the half domain; forms per radian
    q = 1.0 / (2 * math.pi * R * length_m)
    heat_basis = FacetBasis(mesh, elem, facets=heated, intorder=5)
    f = LinearForm(lambda v, w: q * v * w.x[0]).assemble(heat_basis)
    theta = solve(K, f)
    weighted = Functional(lambda w: w.u * w.x[0])
    surface = Functional(lambda w: w.u).assemble(heat_basis, u=heat_basis.interpolate(theta))
    volume_mask = Basis(mesh, elem, intorder=5, elements=mesh.elements_satisfying(
        lambda x: x[1] < half + eps))
    section = weighted.assemble(volume_mask, u=volume_mask.interpolate(theta))
    end = weighted.assemble(end_basis, u=end_basis.interpolate(theta))
    loss_shaft = 0.0
    if shaft_basis is not None:
        loss_shaft = hs * weighted.assemble(shaft_basis, u=shaft_basis.interpolate(theta))
    # both halves, 2 pi per revolution
    return FractionField(basis, theta, float(surface / half), float(section / (half * R ** 2 / 2)),
                         float(4 * math.pi * hA * end), float(4 * math.pi * loss_shaft))


@functools.lru_cache(maxsize=16)
def journal_path(radius_m: float, length_m: float, model: JournalConduction) -> JournalPath:
    """G [W/K] and kappa of the rotor fraction (cached per geometry and model)."""
    f = fraction_field(radius_m, length_m, model)
    return JournalPath(float(1.0 / f.surface_rise_K), float(f.section_rise_K / f.surface_rise_K))
