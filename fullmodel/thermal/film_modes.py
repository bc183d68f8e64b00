"""Film energy across the film on a few global modes (``[thermal] film_profile = "modes"``).

The layered film (``film_layers``) carries ``L`` unknowns per Reynolds cell, and the pad
coupling solves some two hundred right-hand sides through blocks of ``n_z L`` unknowns, so its
cost grows as ``L^2`` to ``L^3``. Here the temperature of each cell's film is a polynomial
across the thickness, of degree ``M - 1`` (``[thermal] film_modes = M``)::

    T(eta) = sum_j a_j P_j(eta),   P_0 = 1

and the equations are the Galerkin projection of the layered equations of ``SUB_LAYERS``
equal layers onto those ``M`` modes: the layers' physics unchanged (the generalised Reynolds
equation of the cross-film viscosity, the drag and pressure flows split exactly between
layers, the cross-film flow closing each layer's mass balance, the dissipation's cross-film
shape, conduction across and in the film, upwinded in-plane convection per layer), evaluated
on the sub-layers as a quadrature of the modes, with ``M`` unknowns per cell.

* Modes: the Legendre polynomials, orthonormalised over the sub-layers (a discrete inner
  product weighted by their thickness), so the film mean is ``a_0``. With ``M`` equal to the
  sub-layers the projection is the layered system itself (``tests``).
* Conservation: the test functions are the modes, ``P_0 = 1`` among them, so the sum of each
  cell's sub-layer energy balances holds exactly; the face flows are antisymmetric, so the
  pad's balance holds to round-off, cavitated cells included.
* Walls: the sub-layer next to each wall conducts over half a sub-layer, as in the layers.
* The state of the coupled solve is the sub-layer temperatures of the modes (``layers_C``),
  whose viscosities give the film profile of the next iteration.

The projected operator couples each cell's modes densely (``M x M`` blocks) and a cell to its
face neighbours through ``M x M`` blocks; it is factored by block LU over the theta columns
(blocks of ``n_z M`` unknowns), and the pad enters through the pad-side sub-layer exactly as
in ``film_layers`` (a Schur complement on the pad's face modes).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tpjb.fullmodel.film.profile import layer_edges
from tpjb.fullmodel.film.reynolds import PadGrid, PadSolution
from .film_energy import N_PARAMS, OilHeat
from .film_layers import LayeredPadEnergy, LayeredTemperatures

# the sub-layers on which the modes' equations are integrated
SUB_LAYERS = 40


def modal_basis(n_sub: int, n_modes: int) -> np.ndarray:
    """The modes at the sub-layer centres (n_sub, n_modes): Legendre polynomials in
    ``2 eta - 1``, orthonormal in ``sum_l d_l P_i P_j`` (d_l the sub-layer thickness per unit
    h), the first the constant 1."""
    from numpy.polynomial import legendre

    if not 1 <= n_modes <= n_sub:
        raise ValueError(f"n_modes must be in [1, {n_sub}], got {n_modes}")
    e = layer_edges(n_sub)
    d = np.diff(e)
    x = e[:-1] + e[1:] - 1.0
    P = legendre.legvander(x, n_modes - 1)
    Q, R = np.linalg.qr(np.sqrt(d)[:, None] * P)
    V = np.linalg.solve(R.T, P.T).T
    return V * np.sign(V[:, :1].sum())


@dataclass
class ModalSystem:
    """One pad's modal energy equations at frozen flow, without the walls.

    ``diagonal`` (n, M, M): each cell's own block; ``a``, ``b`` and ``ab``, ``ba`` (faces,
    M, M): the inner faces' cells and the blocks coupling a's equations to b's modes and b's
    to a's; ``B`` (n, M, N_PARAMS) the right side (see ``energy.PadEnergySystem``); ``G``
    (n,) the wall conductance [W/K]; ``basis`` the modes on the sub-layers (``modal_basis``);
    ``outflow`` / ``inflow`` per edge kind: (sub-layer indices, flows m3/s), as in
    ``film_layers.LayeredSystem`` (``n_layers`` the sub-layers)."""

    diagonal: np.ndarray
    a: np.ndarray
    b: np.ndarray
    ab: np.ndarray
    ba: np.ndarray
    B: np.ndarray
    G: np.ndarray
    basis: np.ndarray
    outflow: dict
    inflow: dict
    n_layers: int


def _scatter(rows: np.ndarray, w: np.ndarray, n: int) -> np.ndarray:
    """The rows of ``w`` (len(rows), L) summed into ``n`` rows by ``rows``."""
    L = w.shape[1]
    idx = (rows[:, None] * L + np.arange(L)).ravel()
    return np.bincount(idx, weights=w.ravel(), minlength=n * L).reshape(n, L)


class ModalPadEnergy:
    """Assembly of one pad's modal film energy equation on its Reynolds grid."""

    def __init__(self, grid: PadGrid, n_modes: int, n_sub: int = SUB_LAYERS):
        self.grid, self.n_modes, self.n_layers = grid, n_modes, n_sub
        self.layered = LayeredPadEnergy(grid, n_sub)
        self.blocked = self.layered.blocked
        V = self.basis = modal_basis(n_sub, n_modes)
        self.VV = (V[:, :, None] * V[:, None, :]).reshape(n_sub, -1)  # (L, M M)
        self.dV = V[:-1] - V[1:]  # the difference across each sub-layer interface

    @staticmethod
    def responses(energies, systems, pad_factors, offsets=None):
        """The temperature responses of a group of these films (``modal_responses``)."""
        return modal_responses(energies, systems, pad_factors, offsets)

    def _project(self, w: np.ndarray) -> np.ndarray:
        """``V^T diag(w) V`` per row of ``w`` (rows, L) -> (rows, M, M)."""
        M = self.n_modes
        return (w @ self.VV).reshape(-1, M, M)

    def assemble(self, sol: PadSolution, oil: OilHeat) -> ModalSystem:
        """The modal equations of the film ``sol``, on the cross-film profile it was solved
        with (on the sub-layers; uniform where it has none)."""
        n, L, M, V = self.grid.n, self.n_layers, self.n_modes, self.basis
        c = self.layered.coefficients(sol, oil)
        # in-plane: a's equations gain F+ T_a - F- T_b, b's the reverse; conduction both ways
        Fp = np.maximum(c.flow, 0.0) + c.conduction
        Fm = np.maximum(-c.flow, 0.0) + c.conduction
        Pp, Pm = self._project(Fp), self._project(Fm)
        # a cell block is the projection of its faces' summed sub-layer weights (n, L)
        W = _scatter(np.concatenate([c.a, c.b]), np.concatenate([Fp, Fm]), n)
        # across: the flow from l to l + 1 upwinded, conduction between sub-layer centres
        Vp, Vm = np.maximum(c.cross_flow, 0.0), np.maximum(-c.cross_flow, 0.0)
        E = Vp[:, :, None] * V[:-1] - Vm[:, :, None] * V[1:] \
            + c.cross_conduction[:, :, None] * self.dV
        B = np.zeros((n, M, N_PARAMS))
        B[:, :, 0] = c.source @ V
        outflow, inflow = {}, {}
        lay = np.arange(L)
        for kind, col, cells, leaving in c.boundary:
            W += c.rho_cp * _scatter(cells, np.maximum(leaving, 0.0), n)
            B[:, :, col] += c.rho_cp * (_scatter(cells, np.maximum(-leaving, 0.0), n) @ V)
            idx = (cells[:, None] * L + lay).ravel()
            lv = leaving.ravel()
            o, i = lv > 0, lv < 0
            outflow[kind] = (idx[o], lv[o])
            inflow[kind] = (idx[i], -lv[i])
        diag = self._project(W)
        diag += np.einsum("lm,cln->cmn", self.dV, E)
        return ModalSystem(diag, c.a, c.b, -Pm, -Pp, B, c.G, V, outflow, inflow, L)


class ModalBlockLU:
    """Block LU over the theta columns of a stack of modal operators: ``diagonal`` (k, nb,
    m, m) with m = n_z M, ``lower[:, j]`` / ``upper[:, j]`` (k, nb - 1, n_z, M, M) the blocks
    at (j + 1, j) / (j, j + 1), block diagonal over the axial rows (a cell couples to its theta
    neighbours in the same row only). As ``film_energy.BlockTridiagonalLU``, no pivoting
    between blocks."""

    def __init__(self, diagonal, lower, upper):
        k, nb, m = diagonal.shape[:3]
        nz, M = upper.shape[2:4]
        self.upper, self.shape = upper, (k, nb, m, nz, M)
        self.inv = np.empty_like(diagonal)
        self.mult = np.empty((k, nb - 1, m, m))
        self.inv[:, 0] = np.linalg.inv(diagonal[:, 0])
        for j in range(1, nb):
            mult = (lower[:, j - 1] @ self.inv[:, j - 1].reshape(k, nz, M, m)).reshape(k, m, m)
            self.mult[:, j - 1] = mult
            prod = (mult.reshape(k, m, nz, M).transpose(0, 2, 1, 3) @ upper[:, j - 1])
            self.inv[:, j] = np.linalg.inv(diagonal[:, j]
                                           - prod.transpose(0, 2, 1, 3).reshape(k, m, m))

    def solve(self, b, overwrite_b=False):
        """``b`` (k, nb m, n_rhs) -> the solutions, same shape."""
        k, nb, m, nz, M = self.shape
        b = np.array(b, float, copy=not overwrite_b)
        x = b.reshape(k, nb, m, b.shape[-1])
        for j in range(1, nb):
            x[:, j] -= self.mult[:, j - 1] @ x[:, j - 1]
        x[:, -1] = self.inv[:, -1] @ x[:, -1]
        for j in range(nb - 2, -1, -1):
            ux = (self.upper[:, j] @ x[:, j + 1].reshape(k, nz, M, -1)).reshape(k, m, -1)
            x[:, j] = self.inv[:, j] @ (x[:, j] - ux)
        return b


class _SparseLU:
    """SuperLU of one periodic modal film (a group of one) behind ``ModalBlockLU.solve``."""

    def __init__(self, sy: ModalSystem, diagonal):
        import scipy.sparse as sp
        from scipy.sparse.linalg import splu

        n, M = diagonal.shape[:2]
        idx = np.arange(n * M).reshape(n, M)
        blocks = [(diagonal, idx, idx), (sy.ab, idx[sy.a], idx[sy.b]),
                  (sy.ba, idx[sy.b], idx[sy.a])]
        rows = np.concatenate([np.broadcast_to(r[:, :, None], v.shape).ravel()
                               for v, r, _ in blocks])
        cols = np.concatenate([np.broadcast_to(c[:, None, :], v.shape).ravel()
                               for v, _, c in blocks])
        vals = np.concatenate([v.ravel() for v, _, _ in blocks])
        self.lu = splu(sp.csc_matrix((vals, (rows, cols)), shape=(n * M, n * M)))

    def solve(self, b, overwrite_b=False):
        return self.lu.solve(b[0])[None]


def _factor(energies, systems, diagonal):
    """LU of the stacked modal operators with the cell blocks ``diagonal`` (k, n, M, M)
    (the systems' own plus the walls)."""
    if not energies[0].blocked:
        return _SparseLU(systems[0], diagonal[0])
    g = energies[0].grid
    nb, nz = g.n_theta, g.n_z
    k, n, M = diagonal.shape[:3]
    m = nz * M
    D = np.zeros((k, nb, nz, M, nz, M))
    col, row = np.divmod(np.arange(n), nz)
    D[:, col, row, :, row, :] = diagonal.transpose(1, 0, 2, 3)
    lower = np.zeros((k, nb - 1, nz, M, M))
    upper = np.zeros((k, nb - 1, nz, M, M))
    sy = systems[0]  # the grid's faces are the same in every system of the group
    ca, za = np.divmod(sy.a, nz)
    cb, zb = np.divmod(sy.b, nz)
    AB = np.stack([s.ab for s in systems], axis=1)  # (faces, k, M, M)
    BA = np.stack([s.ba for s in systems], axis=1)
    same = ca == cb
    D[:, ca[same], za[same], :, zb[same], :] += AB[same]
    D[:, cb[same], zb[same], :, za[same], :] += BA[same]
    east = cb == ca + 1  # b in the next theta column: a -> b is the upper block of column a
    upper[:, ca[east], za[east]] += AB[east].transpose(1, 0, 2, 3)
    lower[:, ca[east], za[east]] += BA[east].transpose(1, 0, 2, 3)
    west = cb == ca - 1
    lower[:, cb[west], zb[west]] += AB[west].transpose(1, 0, 2, 3)
    upper[:, cb[west], zb[west]] += BA[west].transpose(1, 0, 2, 3)
    if not np.all(same | east | west):
        raise ValueError("modal film energy: a face that is not between neighbouring cells")
    return ModalBlockLU(D.reshape(k, nb, m, m), lower, upper)


# The pad's face enters on the modes of its thermal influence ``U diag(s) U^T`` whose ``s``
# [K/W] is at least FACE_MODES_RTOL of the largest: the others are face temperature patterns
# of the FE face's finest scale, with the smallest rise per W. Each face mode costs a film
# solve of ``n M`` unknowns; the test rig's 204 face modes come down to 119 with the accuracy
# targets of issue 31 still met (benchmarks/bench_cross_film.py; 100 meet them, 50 do not).
FACE_MODES_RTOL = 2e-3
_FACE_MODES: dict = {}


def face_modes(factors):
    """The pad factors ``(U, s)`` on their modes with ``s >= FACE_MODES_RTOL max(s)`` (None:
    an adiabatic face), kept per factors."""
    if factors is None:
        return None
    hit = _FACE_MODES.get(id(factors))
    if hit is not None and hit[0] is factors:
        return hit[1]
    U, s = factors
    keep = s >= FACE_MODES_RTOL * s.max()
    out = (np.ascontiguousarray(U[:, keep]), s[keep])
    if len(_FACE_MODES) > 64:
        _FACE_MODES.clear()
    _FACE_MODES[id(factors)] = (factors, out)
    return out


def modal_responses(energies: list[ModalPadEnergy], systems: list[ModalSystem],
                    pad_factors: list, offsets: list | None = None) -> list[LayeredTemperatures]:
    """``film_layers.layered_responses`` for modal films: the sub-layer responses (n L,
    N_PARAMS) of the modes and the pad face's, the pad coupled through the pad-side
    sub-layer."""
    groups: dict = {}
    for i, (e, f) in enumerate(zip(energies, pad_factors)):
        key = (e.grid.n_theta, e.grid.n_z, e.n_modes, e.n_layers, id(f)) if e.blocked else i
        groups.setdefault(key, []).append(i)
    out = [None] * len(systems)
    for idx in groups.values():
        off = None if offsets is None else np.stack([offsets[i] for i in idx])
        layers, pad = _stack([energies[i] for i in idx], [systems[i] for i in idx],
                             face_modes(pad_factors[idx[0]]), off)
        for i, T, p in zip(idx, layers, pad):
            out[i] = LayeredTemperatures(T, p, systems[i])
    return out


def _stack(energies, systems, factors, offsets):
    """Sub-layer and pad-face responses, stacked (k, n L, N_PARAMS) and (k, n, N_PARAMS), of
    pads sharing their grid and factors; ``offsets`` (k, n) [K] or None."""
    V = systems[0].basis
    L, M = V.shape
    v0, vL = V[0], V[-1]  # the journal-side and pad-side sub-layers
    k, n = len(systems), systems[0].G.size
    G = np.stack([sy.G for sy in systems])
    diag = np.stack([sy.diagonal for sy in systems])
    diag += G[:, :, None, None] * np.outer(v0, v0)
    r = 0 if factors is None else factors[1].size
    rhs = np.empty((k, n, M, N_PARAMS + r))
    if factors is not None:  # written in place: the pad columns are ~20 x the others
        U, s = factors
        GU = G[:, :, None] * U
        np.multiply(vL[:, None], GU[:, :, None, :], out=rhs[..., N_PARAMS:])
    rhs[..., :N_PARAMS] = np.stack([sy.B for sy in systems])
    rhs[..., 3] += G[:, :, None] * v0
    if factors is None:
        sol = _factor(energies, systems, diag).solve(rhs.reshape(k, n * M, -1), True)
        a = sol.reshape(k, n, M, N_PARAMS)
        return (V @ a).reshape(k, n * L, N_PARAMS), np.einsum("m,knmp->knp", vL, a)
    diag += G[:, :, None, None] * np.outer(vL, vL)
    rhs[..., 4] += G[:, :, None] * vL
    if offsets is not None:
        rhs[..., 0] += (G * offsets)[:, :, None] * vL
    sol = _factor(energies, systems, diag).solve(rhs.reshape(k, n * M, -1), True)
    sol = sol.reshape(k, n, M, -1)
    top = np.einsum("m,knmp->knp", vL, sol)  # the pad-side sub-layer's responses
    # pad: (1/s + U^T G U) y - U^T G T_top = -U^T G (T_s + q), as in film_layers
    GUt = GU.transpose(0, 2, 1)
    S = GUt @ (U - top[:, :, N_PARAMS:])
    S[:, np.arange(r), np.arange(r)] += 1 / s
    r2 = GUt @ top[:, :, :N_PARAMS]
    r2[:, :, 4] -= GU.sum(axis=1)
    if offsets is not None:
        r2[:, :, 0] -= np.einsum("knr,kn->kr", GU, offsets)
    y = np.linalg.solve(S, r2)
    a = sol[..., :N_PARAMS] + sol[..., N_PARAMS:] @ y[:, None]
    pad = U @ y
    pad[:, :, 4] += 1.0
    if offsets is not None:
        pad[:, :, 0] += offsets
    return (V @ a).reshape(k, n * L, N_PARAMS), pad
