"""Reynolds equation on one pad: finite volumes with mass-conserving cavitation.

Steady or quasi-steady thin-film flow between the spinning journal (surface speed U = omega R)
and a stationary pad, on a structured (theta, z) grid of cell-centred finite volumes::

    div( -h^3/(12 mu) grad p + U h theta_f / 2 e_theta ) + d(theta_f h)/dt = 0

``theta_f`` is the film fraction (1 in the full film). Cavitation models, all written as the
complementarity problem ``p >= p_cav, r >= 0, (p - p_cav) r = 0`` and solved with a
primal-dual active-set (semismooth Newton) iteration, one LU per sweep (banded LAPACK;
SuperLU for the periodic 360-degree film):

* ``"jfo"`` (default) -- Jakobsson-Floberg-Olsson / Elrod-Adams: ``r = 1 - theta_f`` in the
  cavitated cells, Couette flux upwinded, so mass is conserved across rupture and reformation.
* ``"reynolds"`` -- Swift-Stieber: ``r`` is the mass defect, dropped (flow not conserved).
* ``"half_sommerfeld"`` -- Guembel: the full-film solution with negative gauge pressures
  clipped (a textbook reference, not a physical model).

Pressures are gauge [Pa] relative to the environment; boundary values come from the sumps
(leading and trailing edges) and the environment (sides). A drained sump feeds its pad's
leading edge an oil fraction ``theta_in < 1`` at the cavitation pressure; each leading face
then takes ``min(theta_in C0, C0 - K_w (p_1 - p_w))`` (the starved inflow, or a film full up
to the wall that rejects the rest), one more complementarity switched in the same sweeps. Inside the solver the unknowns are
scaled, ``p = p_cav + P0 pbar`` with ``P0 = 6 mu U R / Cb^2`` and fluxes by ``U Cb / 2``, so
pressure and film-fraction columns are both of order one.

Linearisation (stiffness, damping, Newton Jacobians) is exact for the converged active set:
the film thickness is affine in the rigid-body coordinates (``geometry.film_sensitivities``),
so ``du/dq = -M^-1 dR/dq`` reuses the factorisation, and at a whirl frequency Omega the
film-fraction storage of the cavitated cells enters as ``i Omega`` (JFO only).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tpjb.errors import ConvergenceError
from .banded import BandLU
from .geometry import Pad, film_profile, film_sensitivities
from .profile import FilmProfile
from .turbulence import RESOLVED_MODELS, EddyViscosity, TurbulenceModel, reynolds_number

CAVITATION_MODELS = ("jfo", "reynolds", "half_sommerfeld")
CYCLE_TOL = 1e-4
# relative film-thickness step of the eddy viscosity's derivative (``_eddy_dflux_dhc``): the
# profile is smooth in h (the C1 transition blend, the wall units log-linear in Re between
# table points 0.2 % apart), so a central difference is exact to ~1e-10
EDDY_STEP = 1e-6
PLATEAU_WEIGHT = 1e-2  # see PadFilm._inlet_fed
TANGENT_OUTPUTS = ("F_x", "F_y", "M_x", "M_y", "M_tilt", "M_pitch",
                   "Q_in", "Q_out", "Q_left", "Q_right", "storage")
TANGENT_INPUTS = ("x", "y", "phi_x", "phi_y", "tilt", "pitch", "dx", "dy", "dphi_x",
                  "dphi_y", "dtilt", "dpitch", "p_leading", "p_trailing", "theta_inlet")


class Incidence:
    """Signed face-to-cell incidence of a pad grid: ``(D @ flux)[cell]`` = sum of the fluxes
    out of the cell - sum of those into it (face k leaves cell ``fa[k]`` and enters ``fb[k]``;
    -1: a boundary). A sparse matrix in effect, without scipy.sparse: an isothermal solve
    needs no other part of it."""

    def __init__(self, fa: np.ndarray, fb: np.ndarray, n: int):
        self.n = n
        self.out_face, self.in_face = np.flatnonzero(fa >= 0), np.flatnonzero(fb >= 0)
        self.out_cell, self.in_cell = fa[self.out_face], fb[self.in_face]

    def __matmul__(self, flux):
        flux = np.asarray(flux)
        if flux.ndim == 2:
            return np.column_stack([self @ flux[:, k] for k in range(flux.shape[1])]) \
                if flux.shape[1] else np.zeros((self.n, 0))
        if np.iscomplexobj(flux):
            return self @ flux.real + 1j * (self @ flux.imag)
        return (np.bincount(self.out_cell, flux[self.out_face], minlength=self.n)
                - np.bincount(self.in_cell, flux[self.in_face], minlength=self.n))


@dataclass(frozen=True)
class FilmConditions:
    """Physical data of one pad film (SI; pressures gauge, relative to the environment)."""

    viscosity_Pa_s: float
    omega_rad_s: float
    p_leading_Pa: float = 0.0
    p_trailing_Pa: float = 0.0
    p_side_Pa: float = 0.0
    p_cavitation_Pa: float = 0.0
    cavitation: str = "jfo"
    density_kg_m3: float = 870.0  # only for the film Reynolds number (turbulence)
    turbulence: TurbulenceModel = TurbulenceModel()


@dataclass(frozen=True)
class _FilmFlow:
    """What the flow of a film takes from its viscosity: per face the Poiseuille viscosity
    (None: the conditions' uniform one), per cell the Couette shear viscosity [Pa s], per face
    the Couette flow width [m] and per cell the journal shear's pressure share, and the
    cross-film profile they come from (None: uniform across the film)."""

    face_viscosity: np.ndarray | None
    couette_viscosity: np.ndarray | float
    couette_width: np.ndarray
    shear_share: np.ndarray | float
    profile: FilmProfile | None


class PadGrid:
    """Finite-volume topology and geometry of one pad, built once and reused by every solve.

    Cells are numbered ``k = i * n_z + j`` (i along theta, j along z). Faces carry an owner
    ``a`` and a neighbour ``b`` (flux positive from a to b, -1 on a boundary) and the
    geometric Poiseuille factor ``geo = R * width / distance`` [m].
    """

    def __init__(self, pad: Pad, radius: float, length: float, clearance: float,
                 n_theta: int, n_z: int, z_faces: np.ndarray | None = None):
        self.pad, self.radius, self.length, self.clearance = pad, radius, length, clearance
        self.n_theta, self.n_z = n_theta, n_z
        n = self.n = n_theta * n_z
        dth = pad.arc_rad / n_theta
        th_f = pad.leading_rad + dth * np.arange(n_theta + 1)
        th_c = 0.5 * (th_f[:-1] + th_f[1:])
        zf = np.linspace(-length / 2, length / 2, n_z + 1) if z_faces is None else np.asarray(z_faces)
        zc = 0.5 * (zf[:-1] + zf[1:])
        dz = np.diff(zf)
        self.theta_faces, self.z_faces, self.theta_c1, self.z_c1 = th_f, zf, th_c, zc
        I, J = np.meshgrid(np.arange(n_theta), np.arange(n_z), indexing="ij")
        self.theta_c = th_c[I].ravel()
        self.z_c = zc[J].ravel()
        self.area = (radius * dth * dz[J]).ravel()

        # theta faces: i = 0..n_theta (or 0..n_theta-1 when periodic); z faces: j = 0..n_z
        per = pad.periodic
        ti = np.arange(n_theta if per else n_theta + 1)
        Ti, Tj = np.meshgrid(ti, np.arange(n_z), indexing="ij")
        Ti, Tj = Ti.ravel(), Tj.ravel()
        west = np.where(Ti >= 1, (Ti - 1) * n_z + Tj, (n_theta - 1) * n_z + Tj if per else -1)
        east = np.where(Ti < n_theta, Ti * n_z + Tj, -1)
        tkind = np.where(west < 0, 1, np.where(east < 0, 2, 0))
        tgeo = np.where(tkind == 0, dz[Tj] / dth, 2 * dz[Tj] / dth)
        Zi, Zj = np.meshgrid(np.arange(n_theta), np.arange(n_z + 1), indexing="ij")
        Zi, Zj = Zi.ravel(), Zj.ravel()
        low = np.where(Zj >= 1, Zi * n_z + Zj - 1, -1)
        high = np.where(Zj < n_z, Zi * n_z + Zj, -1)
        zkind = np.where(low < 0, 3, np.where(high < 0, 4, 0))
        zdist = np.where(zkind == 0, np.diff(zc, prepend=np.nan, append=np.nan)[Zj],
                         np.where(zkind == 3, dz[0] / 2, dz[-1] / 2))
        zgeo = radius * radius * dth / zdist
        self.fa = np.concatenate([west, low])
        self.fb = np.concatenate([east, high])
        self.kind = np.concatenate([tkind, zkind])
        self.geo = np.concatenate([tgeo, zgeo])
        # Side faces take the wall gradient of the parabola through the wall value and the
        # first two cells (exact for the near-parabolic axial profile; two-point differences
        # leave a 1 % load error at 12 axial cells). Flux toward the wall is
        # geo*h^3*[alpha (p1 - pw) - beta (p2 - pw)], s1, s2 the cell-centre distances.
        # Leading and trailing edges keep two-point differences: there the film may cavitate
        # next to the wall (a starved inlet), and the parabola's negative weight on the second
        # cell would make the cavitation problem non-monotone (active-set cycling).
        nf = self.fa.size
        self.c2 = np.full(nf, -1)
        self.alpha = np.ones(nf)
        self.beta = np.zeros(nf)
        for mask, cell, step, s1, s2 in (
                (np.r_[np.zeros(tkind.size, bool), zkind == 3], self.fb, 1, dz[0] / 2,
                 dz[0] + dz[1] / 2 if n_z > 1 else np.inf),
                (np.r_[np.zeros(tkind.size, bool), zkind == 4], self.fa, -1, dz[-1] / 2,
                 dz[-1] + dz[-2] / 2 if n_z > 1 else np.inf)):
            if n_z < 2:
                continue
            self.c2[mask] = cell[mask] + step
            self.alpha[mask] = s2 / (s2 - s1)
            self.beta[mask] = s1**2 / (s2 * (s2 - s1))
        self.couette_width = np.concatenate([dz[Tj], np.zeros(Zi.size)])
        self.f_theta = np.concatenate([th_f[Ti], th_c[Zi]])
        self.f_z = np.concatenate([zc[Tj], zf[Zj]])
        self.n_theta_faces = Ti.size
        # west / east theta face of each cell, for the circumferential pressure gradient
        eidx = np.full(n, -1)
        widx = np.full(n, -1)
        tf = np.arange(Ti.size)
        widx[east[east >= 0]] = tf[east >= 0]
        eidx[west[west >= 0]] = tf[west >= 0]
        self.west_face, self.east_face = widx, eidx

        # film thickness pieces at cells, faces and vertices (vertices for the minimum film)
        Vi, Vj = np.meshgrid(th_f, zf, indexing="ij")
        self.v_theta, self.v_z = Vi.ravel(), Vj.ravel()
        self.h0_c = film_profile(pad, clearance, self.theta_c)
        self.h0_f = film_profile(pad, clearance, self.f_theta)
        self.h0_v = film_profile(pad, clearance, self.v_theta)
        self.g_c = film_sensitivities(pad, self.theta_c, self.z_c)
        self.g_f = film_sensitivities(pad, self.f_theta, self.f_z)
        self.g_v = film_sensitivities(pad, self.v_theta, self.v_z)

        self.incidence = Incidence(self.fa, self.fb, n)
        # the two cells each face averages over (a boundary face: its one cell twice)
        self.face_cells = (np.where(self.fa >= 0, self.fa, self.fb),
                           np.where(self.fb >= 0, self.fb, self.fa))
        self._build_pattern()

    def _build_pattern(self):
        """Sparse pattern of the active-set matrix and where each contribution lands in it."""
        fa, fb, n = self.fa, self.fb, self.n
        inner = (fa >= 0) & (fb >= 0)
        fi = np.flatnonzero(inner)
        fbd = np.flatnonzero(~inner)
        cb = np.where(fa[fbd] >= 0, fa[fbd], fb[fbd])
        # Poiseuille (pressure columns)
        f2 = fbd[self.c2[fbd] >= 0]
        c1 = np.where(fa[f2] >= 0, fa[f2], fb[f2])
        a_rows = np.concatenate([fa[fi], fb[fi], fa[fi], fb[fi], cb, c1])
        a_cols = np.concatenate([fa[fi], fa[fi], fb[fi], fb[fi], cb, self.c2[f2]])
        a_face = np.concatenate([fi, fi, fi, fi, fbd, f2])
        a_sign = np.concatenate([np.ones(fi.size), -np.ones(fi.size), -np.ones(fi.size),
                                 np.ones(fi.size), self.alpha[fbd], -self.beta[f2]])
        # Couette film-fraction dependence on the upwind (owner) cell
        ct = np.flatnonzero((self.couette_width > 0) & (fa >= 0))
        ctb = ct[fb[ct] >= 0]
        b_rows = np.concatenate([fa[ct], fb[ctb]])
        b_cols = np.concatenate([fa[ct], fa[ctb]])
        b_face = np.concatenate([ct, ctb])
        b_sign = np.concatenate([-np.ones(ct.size), np.ones(ctb.size)])
        diag = np.arange(n)
        rows = np.concatenate([a_rows, b_rows, diag])
        cols = np.concatenate([a_cols, b_cols, diag])
        keys = cols.astype(np.int64) * n + rows
        ukeys = np.unique(keys)
        self.indices = (ukeys % n).astype(np.int32)
        self.indptr = np.searchsorted(ukeys // n, np.arange(n + 1)).astype(np.int32)
        self.nnz = ukeys.size
        # banded storage for LAPACK: non-periodic pads couple cells at most n_z apart (the
        # theta neighbour); a periodic film wraps around and keeps the sparse LU
        row, col = self.indices.astype(np.int64), ukeys // n
        self.kl, self.ku = int(max(0, (row - col).max())), int(max(0, (col - row).max()))
        self.banded = not self.pad.periodic and self.kl + self.ku < n // 4
        self.band_pos = (self.kl + self.ku + row - col) * n + col  # flat index into ab
        pos = np.searchsorted(ukeys, keys)
        na, nb = a_rows.size, b_rows.size
        self.a_pos, self.a_col, self.a_face, self.a_sign = pos[:na], a_cols, a_face, a_sign
        self.b_pos, self.b_col, self.b_face, self.b_sign = pos[na:na + nb], b_cols, b_face, b_sign
        self.d_pos = pos[na + nb:]

    def film(self, q: np.ndarray, deformation=None):
        """Film thickness at cells, faces and vertices for pad coordinates q (6,) [m], plus
        a deformation (dh at cells, faces, vertices) when given."""
        hc = self.h0_c + self.g_c @ q
        hf = self.h0_f + self.g_f @ q
        hv = self.h0_v + self.g_v @ q
        if deformation is not None:
            hc, hf, hv = hc + deformation[0], hf + deformation[1], hv + deformation[2]
        return hc, hf, hv

    def min_film(self, q: np.ndarray, deformation=None) -> float:
        hv = self.h0_v + self.g_v @ q
        return float(np.min(hv if deformation is None else hv + deformation[2]))


@dataclass
class PadSolution:
    """Converged film of one pad. Arrays are (n_theta, n_z); SI units, gauge pressures."""

    pressure_Pa: np.ndarray
    film_fraction: np.ndarray
    film_thickness_m: np.ndarray
    generalized_force: np.ndarray  # (6,) int p g_k dA: [Fx, Fy, Mx, My] on journal, pad tilt, pitch
    flow_in_m3_s: float
    flow_out_m3_s: float
    flow_left_m3_s: float
    flow_right_m3_s: float
    storage_m3_s: float
    friction_torque_Nm: float
    power_loss_W: float
    min_film_m: float
    max_pressure_Pa: float
    active_sweeps: int
    full: np.ndarray = field(repr=False)
    face_flow_m3_s: np.ndarray = field(repr=False, default=None)  # per grid face, a -> b
    dissipation_W: np.ndarray = field(repr=False, default=None)  # viscous heat per cell
    # the Couette (drag) part of face_flow_m3_s, and the dissipation's cross-film shape per
    # cell (n, 3) [W]: phi(eta) = a + b (2 eta - 1) + c 3 (2 eta - 1)^2 integrates to a + c
    # over the film (eta = 0 at the journal; ``film_layers``)
    couette_flow_m3_s: np.ndarray = field(repr=False, default=None)
    dissipation_profile_W: np.ndarray = field(repr=False, default=None)
    shear_factor: np.ndarray | float = 1.0  # turbulent Couette factor C_f per cell (1: laminar)
    starved_faces: np.ndarray = field(repr=False, default=None)  # per grid face: a starved inlet
    # the cross-film profile the film was solved with (``profile.FilmProfile``, a turbulent
    # film's with its eddy viscosity), None for a film uniform across its thickness
    profile: object = field(repr=False, default=None)
    _lin: tuple = field(repr=False, default=())

    @property
    def mass_imbalance_m3_s(self) -> float:
        """Q_in - Q_out - Q_left - Q_right - d(volume)/dt: zero for a conservative model."""
        return (self.flow_in_m3_s - self.flow_out_m3_s - self.flow_left_m3_s
                - self.flow_right_m3_s - self.storage_m3_s)


class PadFilm:
    """Solve and linearise the Reynolds equation of one pad for given coordinates."""

    def __init__(self, grid: PadGrid, cond: FilmConditions, max_sweeps: int = 60,
                 viscosity: np.ndarray | None = None, deformation: tuple | None = None,
                 profile=None):
        """``viscosity``: cell viscosity field [Pa s] (n,) of a thermal solve, default uniform
        ``cond.viscosity_Pa_s``; ``deformation``: film-thickness change [m] at the grid's
        (cells, faces, vertices), positive where the film opens. ``profile``: instead of
        ``viscosity``, a viscosity that varies across the film (``profile.FilmProfile``:
        the generalised Reynolds equation's Poiseuille and Couette viscosities, Couette
        flow factor and journal-shear share per cell). A turbulent film with a profile
        carries the eddy viscosity across it (``turbulence.EddyViscosity``, rebuilt at each
        solve's film thickness) instead of the bulk factors."""
        if cond.cavitation not in CAVITATION_MODELS:
            raise ValueError(f"cavitation must be one of {CAVITATION_MODELS}")
        if profile is not None and viscosity is not None:
            raise ValueError("give a viscosity field or a cross-film profile, not both")
        if profile is not None and cond.turbulence.model not in RESOLVED_MODELS:
            raise ValueError(f"a film resolved across its thickness takes the turbulence "
                             f"models {RESOLVED_MODELS}, got {cond.turbulence.model!r}")
        self.grid, self.cond, self.max_sweeps = grid, cond, max_sweeps
        self.profile, self.viscosity, self.deformation = profile, viscosity, deformation
        self._eddy = profile is not None and cond.turbulence.model != "laminar"
        self._theta_face = np.arange(grid.fa.size) < grid.n_theta_faces
        g = grid
        self._flow = self._flow_of(profile)
        self.U = cond.omega_rad_s * g.radius
        self.P0 = 6 * cond.viscosity_Pa_s * self.U * g.radius / g.clearance**2
        self.S = self.U * g.clearance / 2
        self.edges = (cond.p_leading_Pa, cond.p_trailing_Pa, 1.0)
        self.storage_coef = 2 * g.area / (self.U * g.clearance)  # scaled d(theta h)/dt weight
        self._lead = g.kind == 1
        self._trail = g.kind == 2
        # per boundary kind: its faces, their cell, the flux sign of the wall gradient
        self._walls_of = {}
        for kind in (1, 2, 3, 4):
            f = np.flatnonzero(g.kind == kind)
            self._walls_of[kind] = (f, np.where(g.fa[f] >= 0, g.fa[f], g.fb[f]),
                                    np.where(g.fb[f] < 0, 1.0, -1.0))

    def _flow_of(self, profile) -> "_FilmFlow":
        """The viscosities and Couette flow of a cross-film ``profile`` (None: this film's
        ``viscosity``, or the conditions' uniform one)."""
        g, c = self.grid, self.cond
        if profile is None:
            mu = self.viscosity
            face = None if mu is None else self._on_faces(np.asarray(mu, float))
            cell = c.viscosity_Pa_s if mu is None else np.asarray(mu, float)
            return _FilmFlow(face, cell, g.couette_width, 0.5, None)
        # the Couette flow per face, U h / 2 times the generalised equation's 2 F1 / F0 (1
        # for a viscosity uniform across the film), averaged over the face's cells
        a, b = g.face_cells
        width = g.couette_width * 0.5 * (profile.couette_factor[a] + profile.couette_factor[b])
        return _FilmFlow(self._on_faces(profile.poiseuille_viscosity), profile.couette_viscosity,
                         width, profile.shear_share, profile)

    def _flow_at(self, hc) -> "_FilmFlow":
        """The film's flow at the cell film thickness ``hc``: a turbulent resolved film's eddy
        viscosity follows its Reynolds number; any other film's is fixed."""
        if not self._eddy:
            return self._flow
        c = self.cond
        eddy = EddyViscosity.of_film(c.turbulence, c.density_kg_m3, self.U, hc,
                                     self.profile.couette_viscosity)
        if eddy is None:  # every cell below re_lo: the laminar film itself
            return self._flow
        return self._flow_of(FilmProfile.from_viscosity(self.profile.viscosity, eddy))

    def _on_faces(self, mu_c):
        """Face viscosity: the harmonic mean of the two cells (fluidity, which the Poiseuille
        conductance is linear in, averaged), the cell's own on a boundary face."""
        a, b = self.grid.face_cells
        return 2.0 / (1.0 / mu_c[a] + 1.0 / mu_c[b])

    def _transport(self, hf, hc, flow):
        """Scaled Poiseuille conductance per face, its derivative in the face film thickness
        [1/m], cell viscosity [Pa s] and Couette shear factor: laminar ``h^3/(12 mu)`` scaled by
        the reference viscosity, times the bulk turbulence coefficients at the local Reynolds
        number (a film resolved across its thickness has its eddy viscosity in ``flow``)."""
        g, c = self.grid, self.cond
        Cb = g.clearance
        mu_f = c.viscosity_Pa_s if flow.face_viscosity is None else flow.face_viscosity
        mu_c = flow.couette_viscosity
        ratio = c.viscosity_Pa_s / mu_f
        K = (hf / Cb)**3 * g.geo * ratio
        dK = 3 * (hf / Cb)**2 * g.geo * ratio / Cb
        shear = 1.0
        if c.turbulence.model != "laminar" and self.profile is None:
            re_f = reynolds_number(c.density_kg_m3, self.U, hf, mu_f)
            tf = c.turbulence.coefficients(re_f)
            G = np.where(self._theta_face, tf.G_x, tf.G_z)
            dG = np.where(self._theta_face, tf.dG_x, tf.dG_z) * re_f / hf
            dK = dK * G + K * dG
            K = K * G
            shear = c.turbulence.coefficients(reynolds_number(c.density_kg_m3, self.U, hc, mu_c)).C_f
        return K, dK, mu_c, shear

    def _walls(self, edges):
        """Scaled wall pressure on every face (0 on inner faces) for (p_leading, p_trailing)."""
        g, c = self.grid, self.cond
        pb = np.zeros(g.fa.size)
        for mask, p in ((self._lead, edges[0]), (self._trail, edges[1]), (g.kind >= 3, c.p_side_Pa)):
            pb[mask] = (p - c.p_cavitation_Pa) / self.P0
        return pb

    # -- assembly -----------------------------------------------------------------------
    def _data(self, K, hcw, full, jfo, diag):
        g = self.grid
        data = np.bincount(g.a_pos, g.a_sign * K[g.a_face] * full[g.a_col], minlength=g.nnz)
        if jfo:
            data += np.bincount(g.b_pos, g.b_sign * hcw[g.b_face] * ~full[g.b_col], minlength=g.nnz)
        data += np.bincount(g.d_pos, diag, minlength=g.nnz)
        return data

    def matrix(self, K, hcw, full, jfo, diag):
        """The active-set matrix (scipy.sparse CSC) at these face coefficients (the Galerkin
        reduction projects it)."""
        return self._csc(self._data(K, hcw, full, jfo, diag))

    def _csc(self, data):
        import scipy.sparse as sp

        g = self.grid
        return sp.csc_matrix((data, g.indices, g.indptr), shape=(g.n, g.n))

    def _factor(self, K, hcw, full, jfo, diag):
        """LU of the active-set matrix: banded LAPACK on a pad (3x faster than SuperLU at the
        default mesh), SuperLU on the periodic 360-degree film."""
        return self._lu(self._data(K, hcw, full, jfo, diag))

    def _lu(self, data):
        """LU of the pattern's matrix with entries ``data`` (real or complex)."""
        g = self.grid
        if not g.banded:
            from scipy.sparse.linalg import splu

            return splu(self._csc(data), permc_spec="MMD_AT_PLUS_A")
        ab = np.zeros((2 * g.kl + g.ku + 1) * g.n, data.dtype)
        ab[g.band_pos] = data
        return BandLU(ab.reshape(2 * g.kl + g.ku + 1, g.n), g.kl, g.ku)

    def solve(self, q, qdot=None, full0=None, edges=None) -> PadSolution:
        """Film at pad coordinates q (6,) and their rates qdot (6,) [m, rad, /s].

        ``edges = (p_leading, p_trailing, theta_inlet)``: gauge edge pressures [Pa] and the
        oil fraction of the inflow at the leading edge (below 1 for a starved sump);
        default: the conditions' pressures and a flooded inlet.
        """
        g, c = self.grid, self.cond
        edges = self.edges if edges is None else edges
        if min(edges[:2]) < c.p_cavitation_Pa:
            raise ValueError(f"edge pressures {edges[:2]} Pa below the cavitation pressure "
                             f"{c.p_cavitation_Pa:g} Pa")
        if not 0.0 <= edges[2] <= 1.0:
            raise ValueError(f"inlet oil fraction must be in [0, 1], got {edges[2]:g}")
        pb = self._walls(edges)
        ab = pb * (g.alpha - g.beta)  # wall values as they enter the face pressure difference
        hc, hf, hv = g.film(np.asarray(q, float), self.deformation)
        if hv.min() <= 0:
            raise ConvergenceError(f"film thickness {hv.min():.3e} m <= 0: journal touches pad",
                                   residual=float(hv.min()))
        flow = self._flow_at(hc)
        K0, dK0, mu_c, shear = self._transport(hf, hc, flow)
        hcw = hf / g.clearance * flow.couette_width
        hdot = np.zeros(g.n) if qdot is None else g.g_c @ np.asarray(qdot, float)
        st = self.storage_coef * hdot
        wall_dp = np.where(g.fa < 0, ab, 0.0) - np.where(g.fb < 0, ab, 0.0)
        model = c.cavitation
        full = np.ones(g.n, bool) if (full0 is None or model == "half_sommerfeld") else full0.copy()
        jfo = model == "jfo"
        starved = np.zeros(g.fa.size, bool)
        wall_flip = starved
        seen, damped, best = set(), False, None
        for sweep in range(1, self.max_sweeps + 1):
            if sweep == 1 or wall_flip.any():  # the right-hand side follows the inlet state only
                K, dK, th_wall = self._inlet(K0, dK0, starved, edges[2])
                R0 = g.incidence @ (K * wall_dp + hcw * th_wall) + st
            cav = ~full
            # cavitated column: film-fraction storage (JFO) or the Swift-Stieber slack
            diag = np.where(cav, -st if jfo else -1.0, 0.0)
            lu = self._factor(K, hcw, full, jfo, diag)
            u = lu.solve(-R0)
            if model == "half_sommerfeld":
                break
            tol = 1e-12 * max(1.0, np.abs(u).max())
            flip = u < -tol  # negative pressure in a full cell, theta > 1 in a cavitated one
            wall_flip = self._starved_inlet(K0, hcw, pb, u, full, edges[2]) != starved
            if not flip.any() and not wall_flip.any():
                break
            # The JFO matrix is not an M-matrix, so the full active-set update can cycle. On
            # a repeated set only the worst cell switches; a set revisited even so is a
            # degenerate front cell (p = p_cav with theta = 1): the least-violating set is
            # accepted when its violation (scaled pressure, film fraction) is below
            # CYCLE_TOL, as an exact linear solve it still conserves mass.
            violation = max(-u.min(), 0.0)
            state = (full, starved, u, lu, K, dK, th_wall)
            if best is None or violation < best[0]:
                best = (violation, state)
            key = full.tobytes() + starved.tobytes()
            if key in seen:
                if damped and best[0] < CYCLE_TOL:
                    full, starved, u, lu, K, dK, th_wall = best[1]
                    break
                damped = True
            seen.add(key)
            if damped and flip.any():
                flip = np.zeros_like(flip)
                flip[np.argmin(u)] = True
            full = full ^ flip
            starved = starved ^ wall_flip
        else:
            if best[0] >= CYCLE_TOL:
                raise ConvergenceError(
                    f"cavitation active set not settled after {self.max_sweeps} sweeps "
                    f"(violation {best[0]:.2e})", residual=float(best[0]))
            full, starved, u, lu, K, dK, th_wall = best[1]
        if model == "half_sommerfeld":
            full = u > 0
        pbar = np.where(full, u, 0.0)
        frac = np.where(full | (not jfo), 1.0, 1.0 - u)
        return self._post(hc, hv, K, dK, mu_c, shear, hcw, pbar, frac, full, sweep, lu, hdot, pb,
                          th_wall, (starved, edges[2]), flow, hf)

    def _inlet(self, K, dK, starved, theta_in):
        """Face conductances and Couette inflow fractions for a leading-edge state: a starved
        face carries only the inlet oil (no wall Poiseuille), every other face its own."""
        th_wall = np.where(starved, theta_in, 1.0)
        if not starved.any():
            return K, dK, th_wall
        return np.where(starved, 0.0, K), np.where(starved, 0.0, dK), th_wall

    def _inlet_fed(self, starved, theta_in):
        """Weight of each leading face's Couette inflow in the derivative by the inlet oil
        fraction: 1 on the starved faces, 0 on the others (their flow does not follow it); a
        flooded inlet (``theta_in`` = 1) keeps 1 on every face, its derivative from below as
        if starved, as before the starved-inlet law.

        A pad that rejects oil at every face of a starved inlet (a drained sump whose pad is
        full up to the wall) takes a flow independent of the oil fraction: that plateau of
        the sump balance is no steady state, and its zero derivative leaves Newton without a
        direction. There every leading face gets the small weight PLATEAU_WEIGHT, so that
        Newton's step in the oil fraction is long enough to leave the plateau (the line
        search then cuts it back); elsewhere the derivative is exact."""
        if starved.any():
            return starved.astype(float)
        return (1.0 if theta_in >= 1.0 else PLATEAU_WEIGHT) * self._lead

    def _starved_inlet(self, K, hcw, pb, u, full, theta_in):
        """Leading-edge faces that run starved at inlet oil fraction ``theta_in`` < 1.

        A film full up to the wall takes ``C0 - K_w (p_1 - p_w)`` (Couette of a full film less
        the pressure-driven backflow): it cannot take more than the sump offers, ``theta_in
        C0``. So the wall flux is ``min(theta_in C0, C0 - K_w (p_1 - p_w))``: below the second
        value the reformation front lies inside the first cell, the wall sees only the gas-oil
        inflow and no wall pressure gradient. Subtracting the backflow from ``theta_in C0``
        instead would count the starvation twice and, with the front snapped to the wall, put
        a first-order mesh error on the pad load and stiffness.
        """
        if theta_in >= 1.0:
            return np.zeros(K.size, bool)
        g = self.grid
        c1 = np.maximum(g.fb, 0)
        p1 = np.where(full[c1], u[c1], 0.0)
        film = hcw - K * (p1 - pb)
        return self._lead & (theta_in * hcw < film)

    # -- post-processing ----------------------------------------------------------------
    def _face_flux(self, K, hcw, pbar, frac, pw, th_wall):
        g = self.grid
        wall = (g.fa < 0) | (g.fb < 0)
        p1 = np.where(g.fa >= 0, pbar[g.fa], pbar[g.fb])
        p2 = np.where(g.c2 >= 0, pbar[g.c2], 0.0)
        toward_wall = g.alpha * (p1 - pw) - g.beta * np.where(g.c2 >= 0, p2 - pw, 0.0)
        inner = pbar[g.fa] - pbar[np.maximum(g.fb, 0)]
        dp = np.where(wall, np.where(g.fb < 0, toward_wall, -toward_wall), inner)
        th_up = np.where(g.fa >= 0, frac[g.fa], th_wall)
        return K * dp + hcw * th_up, dp, th_up

    def _post(self, hc, hv, K, dK, mu_c, shear, hcw, pbar, frac, full, sweep, lu, hdot, pb,
              th_wall, inlet, flow, hf):
        g, c = self.grid, self.cond
        p = c.p_cavitation_Pa + self.P0 * pbar
        Q = g.g_c.T @ (g.area * p)
        flux, dp, th_up = self._face_flux(K, hcw, pbar, frac, pb, th_wall)
        fphys = flux * self.S
        kind = g.kind
        q_in = fphys[kind == 1].sum()
        q_out = fphys[kind == 2].sum()
        q_left = -fphys[kind == 3].sum()
        q_right = fphys[kind == 4].sum()
        storage = float(np.sum(g.area * frac * hdot))
        # journal shear: Couette part carried by the oil fraction, Poiseuille part h/2 dp/dx
        pwall = c.p_cavitation_Pa + self.P0 * pb
        pface = np.where((g.fa >= 0) & (g.fb >= 0), 0.5 * (p[g.fa] + p[np.maximum(g.fb, 0)]), pwall)
        dth = g.pad.arc_rad / g.n_theta
        # The cell's gradient is the difference of its face pressures, in cavitated cells too:
        # it is continuous in the cell's own pressure (inside the pad it does not involve it),
        # so a front cell at p = p_cav, theta = 1 has the same gradient in either state. Zeroing it in cavitated cells made
        # the shear and the dissipation's cross-film term jump when such a cell switched,
        # which is what made the layered TEHD iteration cycle between two cavitation sets
        # (docs/physics.md). Deep in a cavitated zone both faces sit at p_cav and it vanishes.
        dpdx = (pface[g.east_face] - pface[g.west_face]) / (g.radius * dth)
        couette = mu_c * self.U * shear * frac / hc
        tau = couette + flow.shear_share * hc * dpdx
        torque = g.radius * np.sum(tau * g.area)
        # viscous dissipation per cell [W]: Couette shear power plus the Poiseuille part
        # (face flow x pressure drop = S P0 K dp^2, shared by the two cells of a face)
        wp = self.S * self.P0 * K * dp**2
        inner = (g.fa >= 0) & (g.fb >= 0)
        share = np.where(inner, 0.5, 1.0) * wp
        drag = couette * self.U * g.area
        diss = (drag + np.bincount(g.fa[g.fa >= 0], share[g.fa >= 0], minlength=g.n)
                + np.bincount(g.fb[g.fb >= 0], share[g.fb >= 0], minlength=g.n))
        # mu (du/dy)^2 with u = U (1 - eta) + h^2/(2 mu) dp/dx (eta^2 - eta): the cross term
        # -U h dp/dx (2 eta - 1) moves heat toward the pad where the pressure falls
        profile = np.stack([drag, -self.U * hc * dpdx * g.area, diss - drag], axis=1)
        shape = (g.n_theta, g.n_z)
        return PadSolution(
            pressure_Pa=p.reshape(shape), film_fraction=frac.reshape(shape),
            film_thickness_m=hc.reshape(shape), generalized_force=Q,
            flow_in_m3_s=q_in, flow_out_m3_s=q_out, flow_left_m3_s=q_left,
            flow_right_m3_s=q_right, storage_m3_s=storage, friction_torque_Nm=torque,
            power_loss_W=torque * c.omega_rad_s, min_film_m=float(hv.min()),
            max_pressure_Pa=float(p.max()), active_sweeps=sweep, full=full,
            face_flow_m3_s=fphys, dissipation_W=diss, shear_factor=shear, starved_faces=inlet[0],
            couette_flow_m3_s=hcw * th_up * self.S, dissipation_profile_W=profile,
            profile=flow.profile,
            _lin=(lu, dK, K, hcw, dp, th_up, frac, hc, hdot, inlet, (flow, hf)))

    # -- linearisation ------------------------------------------------------------------
    def tangent(self, sol: PadSolution, forces_only: bool = False) -> np.ndarray:
        """Exact derivative (11 x 15) of the film outputs at fixed cavitation set.

        Rows ``TANGENT_OUTPUTS``: the 6 generalised forces, then Q_in, Q_out, Q_left, Q_right
        and the storage rate [m3/s]. Columns ``TANGENT_INPUTS``: the 6 pad coordinates, their
        6 rates, the two edge pressures [Pa] and the inlet oil fraction. The film unknowns
        follow from ``M du = -dR``, reusing the converged factorisation; the flows also depend
        on the inputs directly through the boundary-face fluxes. ``forces_only``: just the
        6 x 6 force-coordinate block (what a static solve without sumps needs). One column is
        not the exact derivative: the inlet oil fraction's, for a starved inlet whose every
        face rejects oil (see ``_inlet_fed``).
        """
        g, c = self.grid, self.cond
        lu, dK, K, hcw, dp, th_up, frac, _, hdot, (starved, theta_in), _ = sol._lin
        n, full = g.n, sol.full
        dflux_dq = self._dflux_dq(sol)
        dQ_du = self.P0 * (g.g_c * (g.area * full)[:, None]).T
        if forces_only:
            return dQ_du @ -lu.solve(np.asarray(g.incidence @ dflux_dq))
        cav_jfo = ~full if c.cavitation == "jfo" else np.zeros(n, bool)
        ab = (g.alpha - g.beta) / self.P0  # d(dp)/d(p_wall) per Pa, up to the sign
        dR = np.zeros((n, 15))
        dR[:, :6] = np.asarray(g.incidence @ dflux_dq)
        dR[:, 6:12] = (self.storage_coef * frac)[:, None] * g.g_c
        dR[:, 12] = g.incidence @ np.where(self._lead, K * ab, 0.0)
        dR[:, 13] = g.incidence @ np.where(self._trail, -K * ab, 0.0)
        fed = self._inlet_fed(starved, theta_in)
        dR[:, 14] = g.incidence @ (fed * hcw)
        du = -lu.solve(dR)

        # outputs as functions of the unknowns u (pressure in full cells, 1 - theta in
        # JFO cavitated cells) and, directly, of the inputs
        dY_du = np.zeros((11, n))
        dY_du[:6] = dQ_du
        direct = np.zeros((11, 15))
        for kind, (row, sign) in enumerate(((6, 1.0), (7, 1.0), (8, -1.0), (9, 1.0)), start=1):
            f, c1, side = self._walls_of[kind]
            w = self.S * sign
            wk = w * side * K[f]
            np.add.at(dY_du[row], c1, wk * g.alpha[f] * full[c1])
            two = g.c2[f] >= 0
            c2 = g.c2[f][two]
            np.add.at(dY_du[row], c2, -wk[two] * g.beta[f][two] * full[c2])
            up = g.fa[f] >= 0
            ca = g.fa[f][up]
            np.add.at(dY_du[row], ca, -w * hcw[f][up] * cav_jfo[ca])
            direct[row, :6] = w * dflux_dq[f].sum(axis=0)
            if kind in (1, 2):
                direct[row, 11 + kind] = -np.sum(wk * ab[f])
            if kind == 1:
                direct[row, 14] = w * np.sum(hcw[f] * fed[f])
        dY_du[10] = -g.area * hdot * cav_jfo
        direct[10, 6:12] = (g.area * frac) @ g.g_c
        return direct + dY_du @ du

    def _dflux_dq(self, sol: PadSolution) -> np.ndarray:
        """d(scaled face flux)/dq (faces, 6) at fixed unknowns: through the face film
        thickness (Poiseuille h^3, Couette h) and, in a turbulent film resolved across its
        thickness, through the eddy viscosity, which follows each cell's Reynolds number and
        so its film thickness (``_eddy_dflux_dhc``)."""
        g = self.grid
        _, dK, K, _, dp, th_up, _, hc, _, _, (flow, hf) = sol._lin
        out = (dK * dp + flow.couette_width * th_up / g.clearance)[:, None] * g.g_f
        if flow.profile is not None and flow.profile.eddy is not None:
            a, b = g.face_cells
            da, db = self._eddy_dflux_dhc(flow.profile, hc, hf, K, dp, th_up)
            out = out + da[:, None] * g.g_c[a] + db[:, None] * g.g_c[b]
        return out

    def _eddy_dflux_dhc(self, profile, hc, hf, K, dp, th_up):
        """d(scaled face flux)/d(film thickness of the face's cell a, of its cell b) through
        the eddy viscosity: the Poiseuille conductance ``K ~ 1 / mu_f``, ``mu_f`` the harmonic
        mean of the cells' Poiseuille viscosities, and the Couette width, the mean of their
        Couette flow factors. The cells' profiles are independent, so one central difference
        of the whole film's (relative step ``EDDY_STEP``) gives every cell's derivative."""
        g = self.grid
        plus, minus = (self._flow_at(hc * (1 + s)).profile for s in (EDDY_STEP, -EDDY_STEP))
        dh = 2 * EDDY_STEP * hc
        dmu = (plus.poiseuille_viscosity - minus.poiseuille_viscosity) / dh
        dcf = (plus.couette_factor - minus.couette_factor) / dh
        mu = profile.poiseuille_viscosity
        a, b = g.face_cells
        mu_f = 2.0 / (1.0 / mu[a] + 1.0 / mu[b])
        drag = hf / g.clearance * 0.5 * g.couette_width * th_up
        return tuple(-K * mu_f / (2 * mu[c] ** 2) * dmu[c] * dp + drag * dcf[c] for c in (a, b))

    def impedance(self, sol: PadSolution, whirl_rad_s: float) -> np.ndarray:
        """Complex dQ/dq_hat (6 x 6) for harmonic motion q = q_hat exp(i Omega t).

        Real part: stiffness of the generalised forces; imaginary part / Omega: damping. In
        JFO cavitated cells the film-fraction rate couples in, so the split depends on Omega.
        """
        g, c = self.grid, self.cond
        lu, dK, K, hcw, dp, th_up, frac, hc, _, _, _ = sol._lin
        dRdq = np.asarray(g.incidence @ self._dflux_dq(sol))
        dRdqdot = (self.storage_coef * frac)[:, None] * g.g_c
        full = sol.full
        if c.cavitation == "jfo" and not full.all():
            st = np.zeros(g.n)  # static state: the squeeze column is zero, add i Omega h storage
            diag = np.where(full, 0.0, -1j * whirl_rad_s * self.storage_coef * hc)
            data = self._data(K, hcw, full, True, st) + np.bincount(
                g.d_pos, diag.real, minlength=g.nnz) + 1j * np.bincount(
                g.d_pos, diag.imag, minlength=g.nnz)
            du = -self._lu(data).solve((dRdq + 1j * whirl_rad_s * dRdqdot).astype(complex))
        else:
            du = -(lu.solve(dRdq) + 1j * whirl_rad_s * lu.solve(dRdqdot))
        return self.P0 * g.g_c.T @ ((g.area * full)[:, None] * du)
