"""Condensed 3D thermo-elastic finite elements of one tilting pad (seed thesis 5.5.3-5.5.4).

What it models
--------------
The pad is an annular sector of steel in its own polar frame (r, phi, z) centred on the pad's
centre of curvature: film face ``r = Rf = R + Cp`` (R journal radius, Cp pad clearance),
back face ``r = Rb = Rf + t``, ``phi = theta - theta_pivot`` over the pad arc, ``|z| <= L/2``.
The pivot is a point on the back face at ``phi = 0, z = 0``; its contact patch is the square
``|Rb phi| <= a, |z| <= a`` of the developed back face, ``a = pivot_contact_radius_m``.
Cartesian pad frame: X along
the pivot line (phi = 0, pointing away from the journal), Y toward increasing phi, Z axial.
SI units throughout: m, Pa, W, K (temperatures in C only in ``temperature_field``).

* Steady conduction, unknown the rise ``T - T_supply`` [K]: the film face takes the heat the
  film sends into the pad (W per film cell, uniform over the cell); every other face convects
  to the supply oil with ``h = back_h_W_m2K`` (seed eq. 5.52) except the pivot patch, which
  is adiabatic.
* Linear isotropic elasticity with thermal strain ``alpha (T - T_ref)``, where
  ``T - T_ref = (T - T_supply) + (T_supply - T_ref)``; the second term is the uniform rise.
  The film pressure (Pa per film cell) acts as the traction ``-p n = p e_r`` (n the outward
  normal of the pad body, which points toward the journal).
* Pivot: the patch nodes are tied to the pivot, which is steel at the pad's local
  temperature (the patch is adiabatic, so there is no temperature jump across the contact):
  each patch node sits where free thermal growth about the pivot point puts it,
  ``u = alpha (T - T_ref) (x - x_pivot)``, and has no other motion. Under pressure alone
  this is a clamped patch; under a uniform temperature the whole pad scales about the pivot
  point free of stress, as a free body would (``u = 0`` on the patch would instead stress it
  and spoil that exact state).
* Patch size and shape: the default half-width ``a`` is a quarter of the pad thickness, of
  the order of the contact of a spherical or rocker pivot, so the reactions spread over a
  few elements' worth of nodes instead of a singular point support. The patch is a square,
  not a disc, so that its edges are element edges: the clamped and adiabatic regions are
  then exactly the same at every mesh resolution (25 clamped nodes at order 2), the face
  deflection converges under refinement, and the problem is always well posed. The local
  compliance of the contact itself (Hertz) is not in this model.

Discretisation: a structured mesh of curved hexahedra (``MeshHex2``, nodes placed on the
exact sector; triquadratic ``ElementHex2`` for temperature and displacement, so bending does
not lock) with element edges at ``phi = 0``, ``z = 0`` and the patch edges. A film point
(phi, z) is the face point whose element coordinates are linear in phi and z (it lies within
about 1e-7 m of the exact cylinder); its film cell patch is ``theta_faces - theta_pivot``
by ``z_faces``. Volume integrals use skfem with (order + 1)-point Gauss rules per direction; all pad
faces are coordinate surfaces, so the face integrals (film loads, convection) are tensor
Gauss rules with the exact measure. Film-face loads are
integrated exactly over each (element x film cell) piece with the cylinder measure
``Rf dphi dz`` (film cell areas ``grid.area`` are on the journal radius, so the face area of a
cell is ``area Rf / R``): the heat entering the pad is ``sum(heat_W)`` exactly and the force of
cell c is ``p_c`` times its face area, along the mean of e_r over the cell.

Condensation: the conduction and elastic matrices are factored once (SuperLU). The heat of
each film cell gives a nodal temperature column (solved for a unit heat at each face node,
fewer than the cells, and combined); the elastic problem then yields the face X,
Y displacement components for [pressure per Pa of each cell | thermal stress of each heat
column | a uniform 1 K], solved directly or, when there are fewer face components than
loads (the default meshes), through the adjoint (unit loads on the face components).
Dense operators from film pressure, film heat and the uniform rise to the face displacement
at the film grid's cells, faces and vertices remain (``CondensedPad``, which ``pad_cache``
keeps on disk); nothing is assembled after construction.
The cell-averaged face temperature is the transpose of the cell heat load (an exact average
over each cell's patch), so ``thermal_influence`` is symmetric.

Heat capacity (thermal transients only): the capacity matrix ``rho cp int N_a N_b dV`` [J/K]
and the slow thermal modes of (conduction, capacity), with their face temperatures and face
displacements, are condensed too (``CondensedPad``); the static operators do not use them.

Sign convention: ``deflection`` returns the outward radial displacement ``u . e_r`` of the
film face [m], positive away from the journal (the film thickens); heat is positive into
the pad.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # the annotations only; imported where used
    import scipy.sparse as sp

from tpjb.errors import ConfigError
from tpjb.schema import check_number
from .settings import PadMaterial

# Gauss points per (element x film cell) piece of the film face: the integrands are shape
# functions (degree <= 2) times cos/sin of an arc of a few degrees, so 4 points are exact to
# round-off.
_FACE_GAUSS = 4

# Thermal modes faster than this time constant [s] are left quasi-static (a static
# correction) by the thermal transient; the pads' transients that matter last minutes.
MODE_MIN_TIME_S = 0.3


@dataclass(frozen=True)
class PadMesh:
    """FE resolution in elements (independent of the film grid) and the element order."""

    n_phi: int = 8
    n_r: int = 2
    n_z: int = 6
    order: int = 2

    def __post_init__(self):
        for name, lo in (("n_phi", 2), ("n_r", 1), ("n_z", 2)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
                raise ConfigError(f"PadMesh.{name}: must be an integer >= {lo}, got {v!r}")
        if self.order not in (1, 2) or isinstance(self.order, bool):
            raise ConfigError(f"PadMesh.order: must be 1 or 2, got {self.order!r}")


def _vertices(lo, hi, n, cuts, field):
    """n element vertices on [lo, hi] with a vertex at each of the ``cuts`` inside it.

    The pieces between cuts get elements in proportion to their length (largest remainder),
    at least one each, so the pivot patch edges are element edges at every resolution.
    """
    pts = np.unique(np.concatenate([[lo, hi], [c for c in cuts if lo < c < hi]]))
    ideal = np.diff(pts) / (hi - lo) * n
    if n < ideal.size:
        raise ConfigError(f"{field}: must be >= {ideal.size} for this pad (an element on each "
                          f"piece between the pad edges, the pivot and the patch edges), got {n}")
    count = np.maximum(np.floor(ideal).astype(int), 1)
    while count.sum() > n:
        count[np.argmax(np.where(count > 1, count - ideal, -np.inf))] -= 1
    while count.sum() < n:
        count[np.argmax(ideal - count)] += 1
    return np.concatenate([np.linspace(pts[i], pts[i + 1], c + 1)[:-1] for i, c in enumerate(count)]
                          + [[hi]])


def _nodes(vertices, p):
    """1D node coordinates of order-p Lagrange elements on the given vertices."""
    s = np.arange(p) / p
    inner = vertices[:-1, None] + np.diff(vertices)[:, None] * s
    return np.append(inner.ravel(), vertices[-1])


def _lagrange(xi, p):
    """1D Lagrange shape functions on equispaced nodes a/p of [0, 1], shape (len(xi), p+1)."""
    nodes = np.arange(p + 1) / p
    out = np.ones((xi.size, p + 1))
    for a in range(p + 1):
        for b in range(p + 1):
            if b != a:
                out[:, a] *= (xi - nodes[b]) / (nodes[a] - nodes[b])
    return out


def _shape_1d(vertices, p, s):
    """Sparse (len(s), p n + 1) values of the global 1D shape functions at the points s."""
    import scipy.sparse as sp

    e = np.clip(np.searchsorted(vertices, s, side="right") - 1, 0, vertices.size - 2)
    xi = (s - vertices[e]) / (vertices[e + 1] - vertices[e])
    vals = _lagrange(xi, p)
    cols = p * e[:, None] + np.arange(p + 1)
    rows = np.repeat(np.arange(s.size), p + 1)
    return sp.csr_matrix((vals.ravel(), (rows, cols.ravel())), shape=(s.size, p * (vertices.size - 1) + 1))


def _cell_moments(vertices, p, cell_faces, weight):
    """(p n + 1, n_cells) integrals of each 1D shape function times ``weight`` over each cell.

    Gauss quadrature on every piece between consecutive element and cell boundaries, so the
    piecewise polynomial integrands are integrated exactly.
    """
    import scipy.sparse as sp

    cuts = np.union1d(vertices, np.clip(cell_faces, vertices[0], vertices[-1]))
    a, b = cuts[:-1], cuts[1:]
    keep = b - a > 1e-14 * (cuts[-1] - cuts[0])
    a, b = a[keep], b[keep]
    g, w = np.polynomial.legendre.leggauss(_FACE_GAUSS)
    s = (0.5 * (a + b)[:, None] + 0.5 * (b - a)[:, None] * g).ravel()
    ws = (0.5 * (b - a)[:, None] * w).ravel() * weight(s)
    cell = np.clip(np.searchsorted(cell_faces, s, side="right") - 1, 0, cell_faces.size - 2)
    pick = sp.csr_matrix((ws, (np.arange(s.size), cell)), shape=(s.size, cell_faces.size - 1))
    return (_shape_1d(vertices, p, s).T @ pick).tocsr()


def _rowkron(A, B):
    """Row-wise Kronecker product of two shape matrices with equally many entries per row."""
    import scipy.sparse as sp

    n = A.shape[0]
    k, m = A.indptr[1], B.indptr[1]
    av, ai = A.data.reshape(n, k), A.indices.reshape(n, k)
    bv, bi = B.data.reshape(n, m), B.indices.reshape(n, m)
    w = (av[:, :, None] * bv[:, None, :]).reshape(n, -1)
    cols = (ai[:, :, None] * B.shape[1] + bi[:, None, :]).reshape(n, -1)
    return sp.csr_matrix((w.ravel(), (np.repeat(np.arange(n), k * m), cols.ravel())),
                         shape=(n, A.shape[1] * B.shape[1]))


def _mass_1d(vertices, p, weight):
    """1D mass matrix of the order-p shape functions with the density ``weight(s)``."""
    import scipy.sparse as sp

    g, w = np.polynomial.legendre.leggauss(_FACE_GAUSS)
    h = np.diff(vertices)[:, None]
    s = (vertices[:-1, None] + h * (g + 1) / 2).ravel()
    ws = (h * w / 2).ravel() * weight(s)
    S = _shape_1d(vertices, p, s)
    return (S.T @ sp.diags(ws) @ S).tocsr()


@dataclass(frozen=True, eq=False)
class CondensedPad:
    """The condensed operators of one pad, all the coupled solve needs (see ``PadFEM``).

    Plain arrays, so that they can be stored and reloaded without the FE model
    (``pad_cache``). Shapes: ``thermal_influence`` (n_cells, n_cells) [K/W];
    ``temperature`` (n_nodes, n_cells) [K/W], nodal rise per W into each cell;
    ``deflection_pressure`` [m/Pa] and ``deflection_heat`` [m/W] (n_points, n_cells) and
    ``deflection_uniform`` (n_points,) [m/K], the outward face displacement at the film grid's
    cells, faces and vertices stacked (``split`` their boundaries); ``node_rpz`` (3, n_nodes)
    the pad-frame polar node coordinates [m, rad, m].

    Heat capacity (thermal transients, ``thermal_transient``): the slow thermal modes of
    ``C u' + K u = H w`` (C the capacity matrix [J/K], K conduction plus convection [W/K], H
    the film heat load, u the nodal rise above supply), ``K phi = lambda C phi`` with
    ``phi^T C phi = 1``, those with a time constant ``1 / lambda >= MODE_MIN_TIME_S``:
    ``mode_rate_1_s`` (m,) the rates lambda [1/s]; ``mode_temperature`` (n_nodes, m) the
    shapes phi [K per unit amplitude]; ``mode_face`` (n_cells, m) = H^T phi, their
    cell-averaged face temperature (equally, the amplitude rate per W into each cell);
    ``mode_deflection`` (n_points, m) the face displacement of each shape [m];
    ``node_capacity_J_K`` (n_nodes,) = C 1, the heat capacity lumped on each node.
    """

    thermal_influence: np.ndarray
    temperature: np.ndarray
    deflection_pressure: np.ndarray
    deflection_heat: np.ndarray
    deflection_uniform: np.ndarray
    node_rpz: np.ndarray
    split: np.ndarray
    mode_rate_1_s: np.ndarray
    mode_temperature: np.ndarray
    mode_face: np.ndarray
    mode_deflection: np.ndarray
    node_capacity_J_K: np.ndarray

    def face_temperature_rise(self, heat_W) -> np.ndarray:
        """Cell-averaged film-face temperature above supply [K] for heat into the pad [W]."""
        return self.thermal_influence @ np.asarray(heat_W, float)

    def deflection(self, pressure_Pa, heat_W, uniform_rise_K):
        """Outward radial film-face displacement [m] at the grid's (cells, faces, vertices)."""
        u = self.deflection_pressure @ np.asarray(pressure_Pa, float) \
            + self.deflection_heat @ np.asarray(heat_W, float) \
            + self.deflection_uniform * float(uniform_rise_K)
        return tuple(np.split(u, self.split))

    def temperature_field(self, heat_W, T_supply_C) -> np.ndarray:
        """Nodal temperatures [C] of the pad."""
        return float(T_supply_C) + self.temperature @ np.asarray(heat_W, float)

    def node_coordinates(self, index=None):
        """Pad-frame polar coordinates (r, phi, z) of the temperature nodes (or of one)."""
        r, phi, z = self.node_rpz if index is None else self.node_rpz[:, index]
        return r, phi, z


class PadFEM:
    """Condensed thermo-elastic model of one pad, shared by all pads of a bearing.

    Only angles relative to the pivot enter, so any pad's grid of a bearing with identical
    pads gives the same operators.

    Attributes
    ----------
    thermal_influence : (n_cells, n_cells) [K/W] film-face temperature rise above supply,
        averaged over each film cell, per W entering the pad through each film cell
        (symmetric: the cell average is the transpose of the cell heat load)
    mesh : the skfem mesh in the Cartesian pad frame [m]; ``basis`` its scalar basis, whose
        dofs are the temperature nodes (displacement dof ``3 k + c`` is component c of node k)
    heat_load : sparse (n_nodes, n_cells) nodal heat [W] per W entering through each cell
    conduction_matrix : sparse (n_nodes, n_nodes) [W/K], conduction plus convection to the
        supply oil; ``capacity_matrix`` the same for rho cp [J/K]
    pressure_load : sparse (3 n_nodes, n_cells) nodal force [N] per Pa on each cell
    clamped_nodes : nodes of the pivot patch; ``pivot_xyz`` the pivot point [m]
    convection_matrix : sparse face mass matrix [m2] of the convecting faces: the heat to the
        oil is ``h * ones @ convection_matrix @ (T - T_supply)``
    convective_area_m2 : area that convects to the supply oil (the pivot patch excluded)
    face_radius_m, back_radius_m, thickness_m, phi_range_rad, pivot_contact_radius_m
    condensed : the ``CondensedPad`` operators, which the public methods below evaluate
    """

    def __init__(self, grid, thickness_m, material: PadMaterial = PadMaterial(),
                 mesh: PadMesh = PadMesh(), pivot_contact_radius_m=None):
        import scipy.sparse as sp
        from scipy.sparse.linalg import splu

        if not isinstance(material, PadMaterial):
            raise ConfigError(f"material: must be a PadMaterial, got {type(material).__name__}")
        if not isinstance(mesh, PadMesh):
            raise ConfigError(f"mesh: must be a PadMesh, got {type(mesh).__name__}")
        t = self.thickness_m = check_number(thickness_m, "thickness_m", 0.0)
        self.material, self.mesh_spec = material, mesh
        pad = grid.pad
        self.face_radius_m = rf = grid.radius + pad.pad_clearance_m
        self.back_radius_m = rb = rf + t
        phi_lo = pad.leading_rad - pad.pivot_rad
        self.phi_range_rad = (phi_lo, phi_lo + pad.arc_rad)
        self.pivot_xyz = np.array([rb, 0.0, 0.0])
        self._p = mesh.order
        a = self.pivot_contact_radius_m = t / 4 if pivot_contact_radius_m is None else \
            check_number(pivot_contact_radius_m, "pivot_contact_radius_m", 0.0,
                         min(grid.length, rb * pad.arc_rad) / 2)
        # the patch, clipped to the pad: phi in [-a/Rb, a/Rb], z in [-a, a]
        self._patch_phi = (max(-a / rb, phi_lo), min(a / rb, phi_lo + pad.arc_rad))
        self._patch_z = (-a, a)
        self._vr = np.linspace(rf, rb, mesh.n_r + 1)
        self._vphi = _vertices(*self.phi_range_rad, mesh.n_phi, (0.0, *self._patch_phi),
                               "PadMesh.n_phi")
        self._vz = _vertices(-grid.length / 2, grid.length / 2, mesh.n_z, (0.0, -a, a),
                             "PadMesh.n_z")
        self._build_mesh()

        self.heat_load, self.pressure_load = self._film_loads(grid)
        KT, K, C, self.convective_area_m2 = self._assemble()

        # thermal: film heat -> nodal rise, and its cell average on the face. The heat enters
        # at the face nodes only, fewer than the film cells: solve for a unit heat at each.
        face = self._node[0].ravel()
        unit = np.zeros((KT.shape[0], face.size))
        unit[face, np.arange(face.size)] = 1.0
        theta = splu(KT.tocsc()).solve(unit) @ self.heat_load[face].toarray()
        self.thermal_influence = self.heat_load.T @ theta
        self.conduction_matrix, self.capacity_matrix = KT, self._capacity()
        rate, shape = self._slow_modes()

        # elastic: the face X, Y components Y = S K^-1 R for the loads
        # R = [pressure per Pa | thermal stress of theta | of a uniform 1 K]; solved directly
        # or through the adjoint K^-1 S^T, whichever has fewer right-hand sides
        free, tie = self._pivot_tie()
        Kff = K[free][:, free].tocsc()
        coupling = (C[free] - K[free][:, self._tied_dofs] @ tie).tocsr()
        R = np.hstack([self.pressure_load[free].toarray(), coupling @ theta,
                       coupling @ np.ones((coupling.shape[1], 1))])
        S = self._face_selector()[:, free].tocsr()
        lu = splu(Kff, permc_spec="MMD_AT_PLUS_A")
        Rm = coupling @ shape
        if S.shape[0] < R.shape[1]:
            adjoint = lu.solve(S.T.toarray())
            Y = (R.T @ adjoint).T
            Ym = (Rm.T @ adjoint).T
        else:
            Y = S @ lu.solve(R)
            Ym = S @ lu.solve(Rm) if Rm.shape[1] else np.zeros((S.shape[0], 0))
        n_cells = grid.n
        face_p, face_W, face_1 = Y[:, :n_cells], Y[:, n_cells:2 * n_cells], Y[:, -1]

        phi_f = grid.f_theta - pad.pivot_rad
        sets = [(grid.theta_c - pad.pivot_rad, grid.z_c), (phi_f, grid.f_z),
                (grid.v_theta - pad.pivot_rad, grid.v_z)]
        P = sp.vstack([self._face_eval(ph, z) for ph, z in sets]).tocsr()
        self.condensed = CondensedPad(
            thermal_influence=self.thermal_influence, temperature=theta,
            deflection_pressure=P @ face_p, deflection_heat=P @ face_W,
            deflection_uniform=P @ face_1, node_rpz=self._rpz,
            split=np.cumsum([s[0].size for s in sets])[:-1],
            mode_rate_1_s=rate, mode_temperature=shape,
            mode_face=np.asarray(self.heat_load.T @ shape), mode_deflection=P @ Ym,
            node_capacity_J_K=np.asarray(self.capacity_matrix.sum(axis=1)).ravel())

    # ----------------------------------------------------------------------------- public
    def face_temperature_rise(self, heat_W) -> np.ndarray:
        """Cell-averaged film-face temperature above supply [K] for heat into the pad [W]."""
        return self.condensed.face_temperature_rise(heat_W)

    def deflection(self, pressure_Pa, heat_W, uniform_rise_K):
        """Outward radial film-face displacement [m] at the grid's (cells, faces, vertices).

        ``pressure_Pa`` and ``heat_W`` per film cell; ``uniform_rise_K = T_supply - T_ref``.
        """
        return self.condensed.deflection(pressure_Pa, heat_W, uniform_rise_K)

    def temperature_field(self, heat_W, T_supply_C) -> np.ndarray:
        """Nodal temperatures [C] of the pad (ordered as ``basis`` dofs)."""
        return self.condensed.temperature_field(heat_W, T_supply_C)

    def node_coordinates(self, index=None):
        """Pad-frame polar coordinates (r, phi, z) of the temperature nodes (or of one)."""
        return self.condensed.node_coordinates(index)

    def face_probe(self, phi, z) -> sp.csr_matrix:
        """Sparse map from a full displacement vector to u . e_r at film-face points (phi, z)."""
        E = self._face_eval(np.asarray(phi, float), np.asarray(z, float))
        return (E @ self._face_selector()).tocsr()

    # ----------------------------------------------------------------------------- build
    def _build_mesh(self):
        # skfem is imported where a pad model is built, so isothermal runs never load it
        from skfem import Basis, ElementHex1, ElementHex2, MeshHex1, MeshHex2

        p = self._p
        polar = MeshHex1.init_tensor(self._vr, self._vphi, self._vz)
        if p == 2:
            polar = MeshHex2.from_mesh(polar)
        rpz = polar.doflocs
        xyz = np.vstack([rpz[0] * np.cos(rpz[1]), rpz[0] * np.sin(rpz[1]), rpz[2]])
        self.mesh = (MeshHex2 if p == 2 else MeshHex1)(xyz, polar.t)
        elem = ElementHex2() if p == 2 else ElementHex1()
        self.basis = Basis(self.mesh, elem, intorder=2 * p + 1)
        self._rpz = rpz
        self._nr, self._nphi, self._nz = (_nodes(v, p) for v in (self._vr, self._vphi, self._vz))
        idx = [np.abs(n[:, None] - c[None, :]).argmin(axis=0)
               for n, c in zip((self._nr, self._nphi, self._nz), rpz)]
        self._node = np.full((self._nr.size, self._nphi.size, self._nz.size), -1)
        self._node[idx[0], idx[1], idx[2]] = np.arange(rpz.shape[1])

    def _film_loads(self, grid):
        import scipy.sparse as sp

        p, rf = self._p, self.face_radius_m
        pf = grid.theta_faces - grid.pad.pivot_rad
        zf = np.asarray(grid.z_faces, float)
        m_phi = _cell_moments(self._vphi, p, pf, np.ones_like)
        m_cos = _cell_moments(self._vphi, p, pf, np.cos)
        m_sin = _cell_moments(self._vphi, p, pf, np.sin)
        m_z = _cell_moments(self._vz, p, zf, np.ones_like)
        face = self._node[0].ravel()     # face node of structured (i_phi, i_z)
        n_nodes = self._rpz.shape[1]
        # per W: flux W / (Rf dphi dz) over the cell, so the Rf cancels
        heat = sp.kron(m_phi @ sp.diags(1 / np.diff(pf)), m_z @ sp.diags(1 / np.diff(zf)))
        heat_load = self._scatter(heat, face, n_nodes)
        pressure_load = sum(self._scatter(rf * sp.kron(m, m_z), 3 * face + c, 3 * n_nodes)
                            for c, m in enumerate((m_cos, m_sin))).tocsr()
        return heat_load, pressure_load

    @staticmethod
    def _scatter(A, rows, n):
        """Sparse A with its rows moved to ``rows`` of an n-row matrix."""
        import scipy.sparse as sp

        A = sp.coo_matrix(A)
        return sp.csr_matrix((A.data, (rows[A.row], A.col)), shape=(n, A.shape[1]))

    def _assemble(self):
        """Conduction + convection, elastic stiffness, thermal-stress coupling; convective area."""
        import scipy.sparse as sp

        from skfem import BilinearForm
        from skfem.helpers import dot, grad

        b, m = self.basis, self.material
        k, h = m.conductivity_W_mK, m.back_h_W_m2K
        KT = BilinearForm(lambda u, v, w: k * dot(grad(u), grad(v))).assemble(b)
        self.convection_matrix, area = self._convection()
        KT = KT + h * self.convection_matrix

        # The vector forms are assembled from the scalar basis in one vectorised product:
        # skfem's form loop over the 81 x 81 local vector dof pairs costs seconds per build.
        E, nu = m.youngs_modulus_Pa, m.poisson
        lam, mu = E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))
        beta = E * m.expansion_1_K / (1 - 2 * nu)   # thermal stress per K, (3 lam + 2 mu) alpha
        nb = b.Nbfun
        G = np.array([b.basis[i][0].grad for i in range(nb)])       # (nb, 3, n_el, n_qp)
        V = np.array([np.asarray(b.basis[i][0]) for i in range(nb)])  # (nb, n_el, n_qp)
        Gw = G * b.dx
        A = np.einsum("kaeq,lceq->ekalc", Gw, G)
        Kl = lam * A + mu * A.transpose(0, 1, 4, 3, 2) \
            + mu * np.einsum("ekala->ekl", A)[:, :, None, :, None] * np.eye(3)[None, None, :, None, :]
        vd = 3 * b.element_dofs.T[:, :, None] + np.arange(3)        # (n_el, nb, 3)
        n_u = 3 * b.N
        shape5 = Kl.shape
        K = sp.csr_matrix((Kl.ravel(), (np.broadcast_to(vd[:, :, :, None, None], shape5).ravel(),
                                        np.broadcast_to(vd[:, None, None], shape5).ravel())),
                          shape=(n_u, n_u))
        Cl = beta * np.einsum("kaeq,meq->ekam", Gw, V)
        td = b.element_dofs.T[:, None, None, :]
        C = sp.csr_matrix((Cl.ravel(), (np.broadcast_to(vd[..., None], Cl.shape).ravel(),
                                        np.broadcast_to(td, Cl.shape).ravel())), shape=(n_u, b.N))
        return KT, K, C, area

    def _capacity(self):
        """Capacity matrix rho cp int N_a N_b dV [J/K] of the temperature nodes."""
        from skfem import BilinearForm

        rc = self.material.density_kg_m3 * self.material.specific_heat_J_kgK
        return BilinearForm(lambda u, v, w: rc * u * v).assemble(self.basis).tocsr()

    def _slow_modes(self):
        """Thermal modes slower than ``MODE_MIN_TIME_S``: rates [1/s] and C-normalised shapes.

        Dense: the pad meshes have about a thousand nodes (0.6 s at the default mesh, once
        per cache entry). The faster modes are kept quasi-static by the transient."""
        from scipy.linalg import eigh

        return eigh(self.conduction_matrix.toarray(), self.capacity_matrix.toarray(),
                    subset_by_value=(-np.inf, 1.0 / MODE_MIN_TIME_S))

    def _convection(self):
        """Convective face mass matrix [m2] and area: the back face less the pivot patch, the
        two end faces and the two sides.

        Every pad face is a coordinate surface of the polar frame, so the integrals are
        tensor products of 1D Gauss rules with the exact measure (Rb dphi dz, dr dz,
        r dr dphi); the patch is a union of back-face elements, so leaving it out is exact.
        """
        import scipy.sparse as sp

        p, node, rb = self._p, self._node, self.back_radius_m
        vr, vphi, vz = self._vr, self._vphi, self._vz
        (p0, p1), (z0, z1) = self._patch_phi, self._patch_z
        inside = lambda lo, hi: lambda s: ((s > lo) & (s < hi)).astype(float)
        m_phi, m_z = _mass_1d(vphi, p, np.ones_like), _mass_1d(vz, p, np.ones_like)
        back = rb * (sp.kron(m_phi, m_z) - sp.kron(_mass_1d(vphi, p, inside(p0, p1)),
                                                    _mass_1d(vz, p, inside(z0, z1))))
        m_r, m_rr = _mass_1d(vr, p, np.ones_like), _mass_1d(vr, p, lambda s: s)
        parts = [(back, node[-1].ravel())]
        for i in (0, -1):
            parts += [(sp.kron(m_r, m_z), node[:, i, :].ravel()),
                      (sp.kron(m_rr, m_phi), node[:, :, i].ravel())]
        n = self.basis.N
        M = sum(self._scatter(self._scatter(A, nodes, n).T, nodes, n) for A, nodes in parts)
        L, arc = vz[-1] - vz[0], vphi[-1] - vphi[0]
        area = rb * (arc * L - (p1 - p0) * (z1 - z0)) + 2 * self.thickness_m * L \
            + arc * (rb ** 2 - vr[0] ** 2)
        return M.tocsr(), area

    def _pivot_tie(self):
        """Free displacement dofs and the map nodal T - T_ref -> patch displacements."""
        import scipy.sparse as sp

        back = self._node[-1].ravel()
        _, phi, z = self._rpz[:, back]
        (p0, p1), (z0, z1) = self._patch_phi, self._patch_z
        tol = 1e-9 * (self._vphi[-1] - self._vphi[0])
        nodes = back[(phi >= p0 - tol) & (phi <= p1 + tol) & (z >= z0 - tol) & (z <= z1 + tol)]
        xyz = self.mesh.doflocs
        self.clamped_nodes = nodes
        tied = (3 * nodes[:, None] + np.arange(3)).ravel()
        self._tied_dofs = tied
        arm = (xyz[:, nodes] - self.pivot_xyz[:, None]).T.ravel()
        tie = sp.csr_matrix((self.material.expansion_1_K * arm,
                             (np.arange(tied.size), np.repeat(nodes, 3))),
                            shape=(tied.size, self.basis.N))
        free = np.setdiff1d(np.arange(3 * self.basis.N), tied)
        return free, tie

    def _face_out_dofs(self):
        face = self._node[0].ravel()
        return np.concatenate([3 * face, 3 * face + 1])

    def _face_selector(self):
        import scipy.sparse as sp

        out = self._face_out_dofs()
        return sp.csr_matrix((np.ones(out.size), (np.arange(out.size), out)),
                             shape=(out.size, 3 * self.basis.N))

    def _face_eval(self, phi, z):
        """(n_points, 2 n_face) weights of the face X and Y components giving u . e_r(phi)."""
        import scipy.sparse as sp

        W = _rowkron(_shape_1d(self._vphi, self._p, phi), _shape_1d(self._vz, self._p, z))
        return sp.hstack([sp.diags(np.cos(phi)) @ W, sp.diags(np.sin(phi)) @ W]).tocsr()


if __name__ == "__main__":
    import resource
    import time

    from tpjb.fullmodel.film.geometry import build_geometry
    from tpjb.fullmodel.film.reynolds import PadGrid

    geo = build_geometry("tilting_pad", 0.07, 0.056, 7e-5, n_pads=5, pad_clearance=1.24e-4,
                         pad_arc=np.radians(56.3), pad_thickness=0.019)
    g = PadGrid(geo.pads[0], 0.07, 0.056, 7e-5, 30, 12)
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    t0 = time.perf_counter()
    fem = PadFEM(g, 0.019)
    dt = time.perf_counter() - t0
    rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"PadFEM build {dt:.3f} s: {fem.basis.N} nodes, {3 * fem.basis.N} displacement dofs, "
          f"{fem.clamped_nodes.size} clamped nodes, patch half-width "
          f"{fem.pivot_contact_radius_m * 1e3:.2f} mm; peak RSS {rss1:.0f} MB "
          f"(+{rss1 - rss0:.0f} MB for the build)")
