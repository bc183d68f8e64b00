"""Film energy resolved across the film: the 3D energy equation on layers (``[thermal]
film_profile = "layers"``).

The film-averaged model (``energy``) fixes the temperature across the film to a parabola.
Here the film of each Reynolds cell is cut into ``L`` layers of equal thickness ``h / L``
(``eta = y / h`` from 0 at the journal to 1 at the pad), and each layer carries its own
temperature [C]::

    rho cp (u . grad T + v dT/dy) = k d2T/dy2 + div_plane(k grad T) + mu |du/dy|^2

* Viscosity across the film: each layer's at its temperature, so the film follows the
  generalised Reynolds equation (Dowson 1962, Int. J. Mech. Sci. 4, 159-170;
  ``film.profile.FilmProfile``): its cross-film integrals give each cell's Poiseuille
  viscosity, Couette flow factor and Couette shear viscosity
  (``reynolds.PadFilm(profile=...)``).
* In-plane flows per layer: the Couette (drag) and pressure-driven parts of each face flow
  follow their velocity profiles for that viscosity (for a uniform one, ``2 (1 - eta)`` and
  ``6 eta (1 - eta)``); their integrals over each layer split the Reynolds face flows
  exactly. The cross-film flow between layers closes each layer's mass balance (zero at both
  walls), so convection, upwinded on every face, conserves energy exactly as the 2D scheme
  does.
* Dissipation per layer: ``mu (du/dy)^2`` of the same velocity profile, integrated over the
  layer: the drag part ``tau^2 / mu`` sits where the oil is hot and thin, the
  pressure-driven part grows toward both walls, and the cross term puts more heat on the pad
  side where the pressure falls (toward the trailing edge).
* Conduction across the film between layer centres, and to each wall over half a layer;
  in-plane conduction within each layer. In cavitated cells only the oil streamers (the
  film fraction) conduct. A turbulent film (``[turbulence] model = "ng_pan"``) carries Ng &
  Pan's eddy viscosity in its profile (``turbulence.EddyViscosity``) and conducts across with
  the eddy diffusivity ``nu_t / Pr_t`` added, each gap's resistance integrated over it.
* Boundaries: as in ``energy``, per layer. A layer entering through the leading edge brings
  the upstream sump's temperature, one leaving there (the pressure-driven backflow near the
  pad) leaves at its own.

The film temperature reported is the layers' mean. The wall heat fluxes are the conduction
into the journal from layer 0 and into the pad from layer ``L - 1``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tpjb.fullmodel.film.profile import FilmProfile, interval_means, layer_edges
from tpjb.fullmodel.film.reynolds import PadGrid, PadSolution
from tpjb.fullmodel.film.turbulence import TURBULENT_PRANDTL
from .film_energy import N_PARAMS, OilHeat, _factor


@dataclass
class LayeredSystem:
    """One pad's layered energy equations at frozen flow, ``A T = B theta + (walls)``, with
    the unknowns ordered cell by cell, layer 0 (journal side) first; ``G`` the wall
    conductance [W/K] per cell (the same at both walls); ``outflow`` / ``inflow`` per edge
    kind: (unknown indices, flows m3/s)."""

    A: object  # scipy.sparse.csr_matrix, (n L, n L)
    B: np.ndarray  # (n L, N_PARAMS)
    G: np.ndarray  # (n,)
    outflow: dict
    inflow: dict
    n_layers: int


class LayeredPadEnergy:
    """Assembly of one pad's layered film energy equation on its Reynolds grid."""

    def __init__(self, grid: PadGrid, n_layers: int):
        self.grid, self.n_layers = grid, n_layers
        g = grid
        self.inner = (g.fa >= 0) & (g.fb >= 0)
        self.cell = g.face_cells[0]
        self.cond_geo = np.where(self.inner, g.geo / g.radius, 0.0)
        self.blocked = not g.pad.periodic
        self.uniform = FilmProfile.uniform(grid.n, n_layers)
        e = layer_edges(n_layers)
        self.thickness = np.diff(e)  # of each layer, per unit h
        centre = 0.5 * (e[:-1] + e[1:])
        # conduction gaps per unit h: wall to the first centre, centre to centre, to the wall
        self.gap_edges = np.concatenate([[0.0], centre]), np.concatenate([centre, [1.0]])
        self.gap = self.gap_edges[1] - self.gap_edges[0]

    @staticmethod
    def responses(energies, systems, pad_factors, offsets=None):
        """The temperature responses of a group of these films (``layered_responses``)."""
        return layered_responses(energies, systems, pad_factors, offsets)

    def _gaps(self, eddy, oil: OilHeat) -> np.ndarray:
        """The conduction gaps (n, L + 1) per unit h of a turbulent film, each its thermal
        resistance ``int deta / (1 + (cp mu / (k Pr_t)) mu_t / mu)`` relative to the
        oil's (Gauss quadrature over each gap, as the profile's over each layer)."""
        lo, hi = self.gap_edges
        diffusivity = (oil.specific_heat_J_kgK * eddy.molecular_Pa_s
                       / (oil.conductivity_W_mK * TURBULENT_PRANDTL))[:, None]
        mean = interval_means(np.append(lo, hi[-1]),
                              lambda eta, _: 1.0 / (1.0 + diffusivity * eddy.ratio(eta)))
        return mean * (hi - lo)

    def coefficients(self, sol: PadSolution, oil: OilHeat) -> "LayerCoefficients":
        """The layers' convection, conduction and heat at frozen flow, per face or cell and
        layer, for the cross-film profile the film ``sol`` was solved with (uniform where it
        has none)."""
        g, n, L = self.grid, self.grid.n, self.n_layers
        pr = self.uniform if sol.profile is None else sol.profile
        if pr.viscosity.shape[1] != L:
            raise ValueError(f"a film solved on {pr.viscosity.shape[1]} layers, energy on {L}")
        Qc = sol.couette_flow_m3_s
        Qp = sol.face_flow_m3_s - Qc
        # each part of a face's flow has the profile of the cell it comes from
        up_c = np.where(self.inner & (Qc < 0), g.fb, self.cell)
        up_p = np.where(self.inner, np.where(Qp >= 0, g.fa, g.fb), self.cell)
        q = Qc[:, None] * pr.couette_flow[up_c] + Qp[:, None] * pr.poiseuille_flow[up_p]
        fa, fb, inn = g.fa, g.fb, self.inner
        h = sol.film_thickness_m.ravel()
        frac = sol.film_fraction.ravel()
        k = oil.conductivity_W_mK
        # in-plane conduction in each layer, through the oil of both cells
        kc = k * self.cond_geo[inn] * 0.5 * (h[fa[inn]] * frac[fa[inn]]
                                            + h[fb[inn]] * frac[fb[inn]])
        # each layer's net in-plane outflow, closed by the flow between layers (up: l -> l+1)
        ia, ib = fa >= 0, fb >= 0
        cells = np.concatenate([fa[ia], fb[ib]])
        idx = (cells[:, None] * L + np.arange(L)).ravel()
        out = np.bincount(idx, weights=np.concatenate([q[ia], -q[ib]]).ravel(),
                          minlength=n * L).reshape(n, L)
        out -= out.sum(axis=1, keepdims=True) * self.thickness  # a transient film's storage
        # conduction between layer centres, h / L apart, and to the walls; a turbulent film
        # adds its eddy diffusivity across (in the plane it is negligible beside convection)
        kA = k * g.area * frac / h
        gap = np.broadcast_to(self.gap, (n, L + 1)) if pr.eddy is None else self._gaps(pr.eddy, oil)
        prof = sol.dissipation_profile_W
        source = (prof[:, :1] * pr.drag_heat + prof[:, 1:2] * pr.cross_heat
                  + prof[:, 2:3] * pr.poiseuille_heat)
        boundary = []
        bd = ~inn
        for kind, col in ((1, 1), (2, 2), (3, 4), (4, 4)):
            f = np.flatnonzero(bd & (g.kind == kind))
            boundary.append((kind, col, self.cell[f],
                             np.where(fb[f] < 0, 1.0, -1.0)[:, None] * q[f]))
        return LayerCoefficients(
            a=fa[inn], b=fb[inn], flow=oil.rho_cp * q[inn], conduction=kc[:, None] * self.thickness,
            cross_flow=-np.cumsum(out, axis=1)[:, :-1] * oil.rho_cp,
            cross_conduction=kA[:, None] / gap[:, 1:-1],
            # wall conductance (the pad side's the same: symmetric layers, and an eddy
            # viscosity symmetric about the mid-film)
            G=kA / gap[:, 0], source=source, boundary=boundary, rho_cp=oil.rho_cp)

    def assemble(self, sol: PadSolution, oil: OilHeat) -> LayeredSystem:
        """The layered equations (``coefficients``) as one sparse system."""
        import scipy.sparse as sp

        n, L = self.grid.n, self.n_layers
        c = self.coefficients(sol, oil)
        lay = np.arange(L)
        ia = c.a[:, None] * L + lay  # unknowns of the two cells of each inner face
        ib = c.b[:, None] * L + lay
        Fp, Fm = np.maximum(c.flow, 0.0), np.maximum(-c.flow, 0.0)
        kc = c.conduction
        rows, cols, vals = [ia, ia, ib, ib], [ia, ib, ib, ia], [Fp, -Fm, Fm, -Fp]
        rows += [ia, ia, ib, ib]
        cols += [ia, ib, ib, ia]
        vals += [kc, -kc, kc, -kc]
        lo = np.arange(n)[:, None] * L + lay[:-1]
        hi = lo + 1
        Vp, Vm = np.maximum(c.cross_flow, 0.0), np.maximum(-c.cross_flow, 0.0)
        gl = c.cross_conduction
        rows += [lo, hi, hi, lo, lo, lo, hi, hi]
        cols += [lo, lo, hi, hi, lo, hi, hi, lo]
        vals += [Vp, -Vp, Vm, -Vm, gl, -gl, gl, -gl]
        B = np.zeros((n * L, N_PARAMS))
        B[:, 0] = c.source.ravel()
        outflow, inflow = {}, {}
        for kind, col, cells, leaving in c.boundary:
            idx = (cells[:, None] * L + lay).ravel()
            leaving = leaving.ravel()
            o, i = leaving > 0, leaving < 0
            rows.append(idx[o])
            cols.append(idx[o])
            vals.append(c.rho_cp * leaving[o])
            np.add.at(B[:, col], idx[i], -c.rho_cp * leaving[i])
            outflow[kind] = (idx[o], leaving[o])
            inflow[kind] = (idx[i], -leaving[i])
        A = sp.csr_matrix((np.concatenate([np.ravel(v) for v in vals]),
                           (np.concatenate([np.ravel(r) for r in rows]),
                            np.concatenate([np.ravel(c) for c in cols]))), shape=(n * L, n * L))
        return LayeredSystem(A, B, c.G, outflow, inflow, L)


@dataclass
class LayerCoefficients:
    """One pad's layered energy equations at frozen flow, per face or cell and layer (journal
    side first): the heat capacity flows [W/K] of the inner faces ``a -> b`` (``flow``) and
    their in-plane conductances (``conduction``), per cell the heat capacity flow from layer
    ``l`` to ``l + 1`` (``cross_flow``, (n, L - 1)) and the conductance between their centres,
    the wall conductance ``G`` (n,), the heat per layer ``source`` [W] (n, L), and per edge
    ``(kind, theta column, cells, flows leaving the film [m3/s] (faces, L))``."""

    a: np.ndarray
    b: np.ndarray
    flow: np.ndarray
    conduction: np.ndarray
    cross_flow: np.ndarray
    cross_conduction: np.ndarray
    G: np.ndarray
    source: np.ndarray
    boundary: list
    rho_cp: float


@dataclass
class LayeredTemperatures:
    """Affine responses (to ``theta``, see ``energy.PadEnergySystem``) of one pad's layer
    temperatures (n L, N_PARAMS) and pad face (n, N_PARAMS) [C per unit parameter]."""

    layers: np.ndarray
    pad: np.ndarray
    system: LayeredSystem

    @property
    def film(self) -> np.ndarray:
        """The layers' mean temperature per cell (n, N_PARAMS)."""
        L = self.system.n_layers
        return self.layers.reshape(-1, L, N_PARAMS).mean(axis=1)

    def _wall(self, layer: int) -> np.ndarray:
        L = self.system.n_layers
        return self.layers.reshape(-1, L, N_PARAMS)[:, layer]

    def evaluate(self, theta) -> tuple[np.ndarray, np.ndarray]:
        return self.film @ theta, self.pad @ theta

    def outflow_heat(self, kind: int) -> np.ndarray:
        """Sum of flow x temperature leaving through edge ``kind`` [m3/s C], (N_PARAMS,)."""
        idx, flows = self.system.outflow[kind]
        return flows @ self.layers[idx]

    def journal_heat(self) -> np.ndarray:
        """Heat into the journal [W], (N_PARAMS,)."""
        G = self.system.G
        row = G @ self._wall(0)
        row[3] -= G.sum()
        return row

    def wall_heat(self, theta) -> tuple[np.ndarray, np.ndarray]:
        """Heat per cell [W] into the pad and into the journal."""
        L, G = self.system.n_layers, self.system.G
        T = (self.layers @ theta).reshape(-1, L)
        return G * (T[:, -1] - self.pad @ theta), G * (T[:, 0] - theta[3])


def layered_responses(energies: list[LayeredPadEnergy], systems: list[LayeredSystem],
                      pad_factors: list, offsets: list | None = None) -> list[LayeredTemperatures]:
    """``energy.pad_responses`` for layered films: the same pad coupling, through the pad-side
    layer. ``pad_factors[i]`` (U, s), the pad's ``Z = U diag(s) U^T`` [K/W], or None for an
    adiabatic face (whose temperature is then the pad-side layer's). Pads with the same grid
    and factors are solved as one stack."""
    groups: dict = {}
    for i, (e, f) in enumerate(zip(energies, pad_factors)):
        key = (e.grid.n_theta, e.grid.n_z, e.n_layers, id(f)) if e.blocked else i
        groups.setdefault(key, []).append(i)
    out = [None] * len(systems)
    for idx in groups.values():
        off = None if offsets is None else np.stack([offsets[i] for i in idx])
        layers, pad = _stack([energies[i] for i in idx], [systems[i] for i in idx],
                             pad_factors[idx[0]], off)
        for i, T, p in zip(idx, layers, pad):
            out[i] = LayeredTemperatures(T, p, systems[i])
    return out


def _stack(energies, systems, factors, offsets):
    """Layer and pad-face responses, stacked (k, n L, N_PARAMS) and (k, n, N_PARAMS), of pads
    sharing their grid and factors; ``offsets`` (k, n) [K] or None."""
    L, n, k = systems[0].n_layers, systems[0].G.size, len(systems)
    top = np.arange(n) * L + L - 1  # the pad-side layer of each cell
    bottom = top - (L - 1)
    G = np.stack([sy.G for sy in systems])
    diag = np.zeros((k, n * L))
    diag[:, bottom] += G
    r = 0 if factors is None else factors[1].size
    rhs = np.zeros((k, n * L, N_PARAMS + r))
    rhs[:, :, :N_PARAMS] = np.stack([sy.B for sy in systems])
    rhs[:, bottom, 3] += G
    if factors is None:
        sol = _factor(energies, systems, diag).solve(rhs, overwrite_b=True)
        return sol, sol[:, top].copy()
    U, s = factors
    diag[:, top] += G
    rhs[:, top, 4] += G
    GU = G[:, :, None] * U
    rhs[:, top, N_PARAMS:] = GU
    if offsets is not None:
        rhs[:, top, 0] += G * offsets
    sol = _factor(energies, systems, diag).solve(rhs, overwrite_b=True)
    T0, X = sol[:, :, :N_PARAMS], sol[:, :, N_PARAMS:]
    # pad: (1/s + U^T G U) y - U^T G T_top = -U^T G (T_s + q)
    GUt = GU.transpose(0, 2, 1)
    S = GUt @ (U - X[:, top])
    S[:, np.arange(r), np.arange(r)] += 1 / s
    r2 = GUt @ T0[:, top]
    r2[:, :, 4] -= GU.sum(axis=1)
    if offsets is not None:
        r2[:, :, 0] -= np.einsum("knr,kn->kr", GU, offsets)
    y = np.linalg.solve(S, r2)
    pad = U @ y
    pad[:, :, 4] += 1.0
    if offsets is not None:
        pad[:, :, 0] += offsets
    return T0 + X @ y, pad
