"""Film energy equation on one pad (film-averaged, 2D) and the sump mixing balance (eq 5.7).

The seed solves the 3D energy equation (eqs 5.3-5.6) on the film surface. Integrated across
the film with a parabolic temperature profile it becomes, for the film temperature
``T(theta, z)`` [C] (the parabola's cross-film mean, convected by the film flow as if it were
the mixed-mean: the correlation of velocity and temperature across the film is left out;
``film_layers`` resolves it)::

    rho cp div(q T) - div(k h theta_f grad T) + w_pad + w_journal = phi

* ``q`` [m2/s]: the film flow per unit width of the Reynolds solution, whose Couette part
  carries the film fraction. Finite volumes on the Reynolds grid with upwinded face
  temperatures: the JFO face flows balance in every cell, so the scheme conserves energy
  exactly, cavitated cells included.
* ``phi`` [W/m2]: viscous dissipation, Couette ``mu U^2 C_f theta_f / h`` plus Poiseuille
  ``q_p . grad p`` (``reynolds.PadSolution.dissipation_W`` per cell). The cross term
  integrates to zero across the film.
* Wall heat fluxes: a parabolic temperature profile across the film through the journal
  surface ``T_j``, the pad face ``T_p`` and the film mean ``T`` gives::

      w_pad = (k / h) (6 T - 2 T_j - 4 T_p),   w_journal = (k / h) (6 T - 4 T_j - 2 T_p)

  (film convection coefficients of order 6 k / h). In cavitated cells only the oil
  streamers, a fraction ``theta_f`` of the width, conduct. In a turbulent film the wall
  conductance is scaled by the Couette shear factor ``C_f`` (Reynolds analogy).
* Boundaries (eq 5.6): oil entering through the leading edge has the upstream sump's
  temperature, reverse flow through the trailing edge the downstream sump's, and inflow
  through a side the supply temperature. Outflows and conduction leave with zero gradient.

The oil's density, heat capacity and conductivity are taken at the supply temperature, the
same constant density as the incompressible Reynolds flow. Temperature enters the film
through the cell viscosity ``mu(T)`` (``reynolds.PadFilm(viscosity=...)``).

Sump mixing (eq 5.7): each sump is perfectly mixed. Its inflows are fresh supply oil, the
trailing-edge outflow of the pad before it and any reverse flow from the pad after it. With a
supply network the fresh oil is the orifice flow. With a fixed sump pressure it is whatever
the films draw beyond the hot oil they receive.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # the annotations only; imported where used
    import scipy.sparse as sp

from tpjb.fullmodel.film.reynolds import PadGrid, PadSolution

# columns of the affine responses: constant (dissipation), upstream sump, downstream sump,
# journal, supply temperature
N_PARAMS = 5

# the parabola's wall relations, w = G (6 T - b_j T_j - b_p T_p): (b_j, b_p) into the pad and
# into the journal
PAD_WALL, JOURNAL_WALL = (2.0, 4.0), (4.0, 2.0)


@dataclass(frozen=True)
class OilHeat:
    """Thermal properties of the oil [kg/m3, J/(kg K), W/(m K)], taken at the supply
    temperature."""

    density_kg_m3: float
    specific_heat_J_kgK: float
    conductivity_W_mK: float

    @property
    def rho_cp(self) -> float:
        return self.density_kg_m3 * self.specific_heat_J_kgK


@dataclass
class PadEnergySystem:
    """The pad's linear energy equations at frozen flow: ``A T = D + B theta + (walls)``,
    ``theta = [1, T_up, T_down, T_journal, T_supply]``; ``G`` the wall conductance [W/K]
    per cell (``w = G (6 T - ...)``)."""

    A: sp.csr_matrix
    B: np.ndarray  # (n, N_PARAMS); column 0 is the dissipation [W]
    G: np.ndarray
    outflow: dict  # kind -> (cells, flows m3/s) of the faces leaving through that edge
    inflow: dict   # kind -> (cells, flows m3/s) of the faces entering through that edge


class PadEnergy:
    """Assembly of one pad's film energy equation on its Reynolds grid (built once)."""

    def __init__(self, grid: PadGrid):
        self.grid = grid
        g = grid
        self.inner = (g.fa >= 0) & (g.fb >= 0)
        self.cell = g.face_cells[0]  # the interior cell of a boundary face
        # conduction conductance per unit k h: width / distance (grid.geo carries a factor R)
        self.cond_geo = np.where(self.inner, g.geo / g.radius, 0.0)
        # The operator couples face neighbours only: block tridiagonal over the theta columns
        # of cells (cell = i_theta n_z + i_z), unless the film wraps around.
        self.blocked = not g.pad.periodic

    @staticmethod
    def responses(energies, systems, pad_factors, offsets=None):
        """The temperature responses of a group of these films (``pad_responses``)."""
        return pad_responses(energies, systems, pad_factors, offsets)

    def assemble(self, sol: PadSolution, oil: OilHeat) -> PadEnergySystem:
        import scipy.sparse as sp

        g, n = self.grid, self.grid.n
        Q = sol.face_flow_m3_s
        F = oil.rho_cp * Q  # heat capacity flow [W/K], a -> b
        fa, fb = g.fa, g.fb
        Fp, Fm = np.maximum(F, 0.0), np.maximum(-F, 0.0)
        inn = self.inner
        a, b = fa[inn], fb[inn]
        # inner faces: cell a loses Fp T_a and gains Fm T_b; cell b the reverse
        rows = [a, a, b, b]
        cols = [a, b, b, a]
        vals = [Fp[inn], -Fm[inn], Fm[inn], -Fp[inn]]
        # conduction between cells, through the oil of both (film fractions averaged)
        h = sol.film_thickness_m.ravel()
        frac = sol.film_fraction.ravel()
        kc = oil.conductivity_W_mK * self.cond_geo[inn] * 0.5 * (h[a] * frac[a] + h[b] * frac[b])
        rows += [a, a, b, b]
        cols += [a, b, b, a]
        vals += [kc, -kc, kc, -kc]
        # boundary faces: outflow leaves at the cell temperature, inflow brings the edge's
        B = np.zeros((n, N_PARAMS))
        B[:, 0] = sol.dissipation_W
        outflow, inflow = {}, {}
        bd = ~inn
        for kind, col in ((1, 1), (2, 2), (3, 4), (4, 4)):
            f = np.flatnonzero(bd & (g.kind == kind))
            c = self.cell[f]
            leaving = np.where(fb[f] < 0, Q[f], -Q[f])  # positive out of the film
            out, inn_f = leaving > 0, leaving < 0
            rows.append(c[out])
            cols.append(c[out])
            vals.append(oil.rho_cp * leaving[out])
            np.add.at(B[:, col], c[inn_f], -oil.rho_cp * leaving[inn_f])
            outflow[kind] = (c[out], leaving[out])
            inflow[kind] = (c[inn_f], -leaving[inn_f])
        A = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                          shape=(n, n))
        G = oil.conductivity_W_mK * g.area * frac / h * sol.shear_factor
        return PadEnergySystem(A, B, G, outflow, inflow)


class BlockTridiagonalLU:
    """Block LU of block-tridiagonal matrices whose off-diagonal blocks are diagonal, a stack
    of them solved together.

    ``diagonal`` (..., nb, m, m); ``lower[..., k]`` / ``upper[..., k]`` (..., nb - 1, m) the
    diagonals of the blocks at (k + 1, k) / (k, k + 1): the film energy operator couples a
    cell to its theta neighbours in the same axial row (and layer) only. No pivoting
    between blocks: the operator plus the wall conductances is column diagonally dominant
    (upwind convection of balanced face flows, conduction, and ``G > 0`` on the diagonal),
    which elimination preserves, so every block it inverts is well conditioned. A solve is
    two small matrix products per block whatever the number of right-hand sides (banded
    LAPACK works through them one at a time), and a stack of pads shares the per-block
    overhead.
    """

    def __init__(self, diagonal, lower, upper):
        nb = diagonal.shape[-3]
        self.inv = np.empty_like(diagonal)
        self.mult = np.empty_like(diagonal[..., 1:, :, :])  # lower[k] inv[k], row-scaled
        self.upper = upper
        self.inv[..., 0, :, :] = np.linalg.inv(diagonal[..., 0, :, :])
        for k in range(1, nb):
            mult = self.mult[..., k - 1, :, :]
            np.multiply(lower[..., k - 1, :, None], self.inv[..., k - 1, :, :], out=mult)
            self.inv[..., k, :, :] = np.linalg.inv(
                diagonal[..., k, :, :] - mult * upper[..., k - 1, None, :])

    def solve(self, b, overwrite_b=False):
        """``b`` (..., nb m, n_rhs) -> the solutions, same shape (in ``b`` if overwritten)."""
        b = np.array(b, float, copy=not overwrite_b)
        nb, m = self.inv.shape[-3:-1]
        x = b.reshape(*b.shape[:-2], nb, m, b.shape[-1])  # a view: solved in place
        for k in range(1, nb):
            x[..., k, :, :] -= self.mult[..., k - 1, :, :] @ x[..., k - 1, :, :]
        x[..., -1, :, :] = self.inv[..., -1, :, :] @ x[..., -1, :, :]
        for k in range(nb - 2, -1, -1):
            x[..., k, :, :] = self.inv[..., k, :, :] @ (
                x[..., k, :, :] - self.upper[..., k, :, None] * x[..., k + 1, :, :])
        return b


class _OneSuperLU:
    """SuperLU of one periodic film behind the stacked ``solve`` of ``BlockTridiagonalLU``."""

    def __init__(self, M):
        from scipy.sparse.linalg import splu

        self.lu = splu(M.tocsc())

    def solve(self, b, overwrite_b=False):
        return self.lu.solve(b[0])[None]


def _factor(energies, systems, diag):
    """LU of ``A + diag(diag)`` for a group of pads: block tridiagonal over the theta columns
    of cells (cell = i_theta n_z + i_z; a pad response solves some two hundred right-hand
    sides, 10x faster than SuperLU and 4x faster than banded LAPACK there), SuperLU for a
    periodic film (a group of one)."""
    import scipy.sparse as sp

    if not energies[0].blocked:
        return _OneSuperLU(systems[0].A + sp.diags(diag[0]))
    nb = energies[0].grid.n_theta
    m = systems[0].A.shape[0] // nb  # n_z cells, times the layers of a layered film
    k = len(systems)
    diagonal = np.zeros((k, nb, m, m))
    # off[:, 0, c] couples column c + 1 to column c, off[:, 1, c] column c to c + 1, each
    # unknown to the same one of the next column
    off = np.zeros((k, 2, nb, m))
    for d, o, sy in zip(diagonal, off, systems):
        A = sy.A.tocoo()
        A.sum_duplicates()
        br, bc = A.row // m, A.col // m
        same = br == bc
        if np.any(A.row[~same] % m != A.col[~same] % m):
            raise ValueError("film energy operator: a theta coupling that is not between "
                             "the same row of neighbouring columns")
        d[br[same], A.row[same] % m, A.col[same] % m] = A.data[same]
        o[(bc[~same] > br[~same]).astype(int), np.minimum(br, bc)[~same],
          A.row[~same] % m] = A.data[~same]
    i = np.arange(nb * m)
    diagonal[:, i // m, i % m, i % m] += diag
    return BlockTridiagonalLU(diagonal, off[:, 0, :-1], off[:, 1, :-1])


@dataclass
class PadTemperatures:
    """Affine responses of one pad's temperatures to ``theta`` (see ``PadEnergySystem``):
    film mean (n, N_PARAMS) and pad face (n, N_PARAMS) [C per unit parameter]."""

    film: np.ndarray
    pad: np.ndarray
    system: PadEnergySystem

    def evaluate(self, theta) -> tuple[np.ndarray, np.ndarray]:
        return self.film @ theta, self.pad @ theta

    def outflow_heat(self, kind: int) -> np.ndarray:
        """Sum of flow x temperature leaving through edge ``kind`` [m3/s C], (N_PARAMS,)."""
        cells, flows = self.system.outflow[kind]
        return flows @ self.film[cells]

    def journal_heat(self) -> np.ndarray:
        """Heat into the journal [W], (N_PARAMS,): the sum over cells of
        G (6 T - gj T_j - gp T_p)."""
        gj, gp = JOURNAL_WALL
        G = self.system.G
        row = G @ (6 * self.film - gp * self.pad)
        row[3] -= gj * G.sum()
        return row

    def wall_heat(self, theta) -> tuple[np.ndarray, np.ndarray]:
        """Heat per cell [W] into the pad and into the journal."""
        film, pad = self.evaluate(theta)
        return wall_heat(self.system.G, film, pad, theta[3])


def thermal_factors(influence: np.ndarray, rtol: float = 1e-12):
    """Low-rank symmetric factors (U, s) of a pad's thermal influence matrix, Z = U diag(s) U^T.

    Z (``pad_fem``) maps the heat entering each film cell to the cell-averaged face
    temperature rise. Its rank is the number of FE face nodes, usually below the number of
    film cells, so the coupled solve works in that smaller space."""
    w, V = np.linalg.eigh(0.5 * (influence + influence.T))
    keep = w > rtol * w.max()
    return V[:, keep], w[keep]


def pad_responses(energies: list[PadEnergy], systems: list[PadEnergySystem],
                  pad_factors: list, offsets: list | None = None) -> list[PadTemperatures]:
    """Solve each pad's energy equation (``energies[i].assemble``'s ``systems[i]``) for each
    parameter column.

    ``pad_factors[i]`` (U, s): the pad's thermal influence ``Z = U diag(s) U^T`` [K/W]
    (``thermal_factors``), the face temperature rise above supply per W into the pad through
    each cell; None for an adiabatic pad face.

    With the pad, ``T_p = T_supply + U y`` and ``y = diag(s) U^T w_pad``. The film equations
    are sparse in T, so y (one entry per FE face mode) is eliminated by a Schur complement:
    a block LU of the film operator and one small dense solve. Pads with the same grid shape
    and factors (those of one bearing) are solved as one stack.

    ``offsets[i]`` (n_cells,) [K], in a thermal transient: the face temperature the pad's
    stored heat adds, ``T_p = T_supply + offset + U y`` (it enters the constant column).
    """
    groups: dict = {}
    for i, (e, f) in enumerate(zip(energies, pad_factors)):
        key = (e.grid.n_theta, e.grid.n_z, id(f)) if e.blocked else i
        groups.setdefault(key, []).append(i)
    out = [None] * len(systems)
    for idx in groups.values():
        group = _responses([energies[i] for i in idx], [systems[i] for i in idx],
                           pad_factors[idx[0]],
                           None if offsets is None else np.stack([offsets[i] for i in idx]))
        for i, film, pad in zip(idx, *group):
            out[i] = PadTemperatures(film, pad, systems[i])
    return out


def _responses(energies, systems, pad_factors, offsets=None):
    """Film and pad-face responses, stacked (n_pads, n, N_PARAMS), of pads sharing factors;
    ``offsets`` (n_pads, n) [K] or None (see ``pad_responses``)."""
    B = np.stack([sy.B for sy in systems])
    G = np.stack([sy.G for sy in systems])
    bj, bp = PAD_WALL
    gj, gp = JOURNAL_WALL
    if pad_factors is None:
        # w_pad = 0 fixes T_p = (6 T - bj T_j) / bp, and then w_journal = a G (T - T_j)
        a = 6.0 * (1.0 - gp / bp)
        rhs = B.copy()
        rhs[:, :, 3] += a * G
        film = _factor(energies, systems, a * G).solve(rhs)
        pad = (6.0 / bp) * film
        pad[:, :, 3] -= bj / bp
        return film, pad
    U, s = pad_factors
    # film: (A + 12 G) T - (bp + gp) G U y = B theta + (bj + gj) G T_j + (bp + gp) G T_s
    # pad:  (1/s + bp U^T G U) y - 6 U^T G T = -U^T G 1 (bj T_j + bp T_s)
    k, n, r = len(systems), G.shape[1], s.size
    rhs = np.empty((k, n, N_PARAMS + r))
    rhs[:, :, :N_PARAMS] = B
    rhs[:, :, 3] += (bj + gj) * G
    rhs[:, :, 4] += (bp + gp) * G
    GU6 = 6 * G[:, :, None] * U
    rhs[:, :, N_PARAMS:] = ((bp + gp) / 6) * GU6
    if offsets is not None:
        # T_p = T_s + q + U y: the film gains (bp + gp) G q and the pad equation -bp U^T G q
        rhs[:, :, 0] += (bp + gp) * G * offsets
    # [T0 | X], solved in place: these arrays are ~100 x the film size, and at that size
    # every temporary costs about as much as a matrix product
    sol = _factor(energies, systems, 12 * G).solve(rhs, overwrite_b=True)
    T0, X = sol[:, :, :N_PARAMS], sol[:, :, N_PARAMS:]
    X -= (bp / 6) * U
    # S = 1/s + bp U^T G U - 6 (GU)^T X = 1/s - (6 GU)^T (X - bp/6 U), and the right side
    # (6 GU)^T T0, in one product
    M = GU6.transpose(0, 2, 1) @ sol
    S = -M[:, :, N_PARAMS:]
    S[:, np.arange(r), np.arange(r)] += 1 / s
    r2 = np.zeros((k, r, N_PARAMS))
    g1 = GU6.sum(axis=1) / 6
    r2[:, :, 3] = -bj * g1
    r2[:, :, 4] = -bp * g1
    if offsets is not None:
        r2[:, :, 0] -= (bp / 6) * np.einsum("knr,kn->kr", GU6, offsets)
    y = np.linalg.solve(S, r2 + M[:, :, :N_PARAMS])
    pad = U @ y
    film = T0 + X @ y + (bp / 6) * pad
    pad[:, :, 4] += 1.0
    if offsets is not None:
        pad[:, :, 0] += offsets
    return film, pad


def wall_heat(G, film, pad, journal) -> tuple[np.ndarray, np.ndarray]:
    """Heat per cell [W] into the pad and into the journal (parabolic profile)."""
    bj, bp = PAD_WALL
    gj, gp = JOURNAL_WALL
    return G * (6 * film - bj * journal - bp * pad), G * (6 * film - gj * journal - gp * pad)
