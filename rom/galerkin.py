"""Intrusive POD-Galerkin reduced model of the isothermal Reynolds equation on one pad.

What it models: the steady film of one pad of ``fullmodel.reynolds.PadFilm`` (same finite
volumes, same boundary pressures, laminar, static: no squeeze term) at pad coordinates
``q = (x, y, phi_x, phi_y, tilt, pitch)`` [m, m, rad, rad, rad, rad] inside a training box.
Pressures are gauge [Pa], forces the generalised forces ``g_c.T @ (area * p)`` [N, N m].

Offline: a seeded Latin-hypercube design over the box, one full JFO solve per point, and a
POD basis ``V`` (numpy SVD) of the scaled pressure ``pbar = (p - p_cav) / P0`` -- the
positive-pressure part, zero where the film cavitates.

Online, for a new q, the full-film finite-volume operator ``M(q) u = -R0(q)`` (PadFilm's own
assembly pieces, ``_transport``, ``_walls``, ``_matrix``, with every cell full) is projected,
``V^T M V a = -V^T R0``, and ``pbar = V a``. Two ways to get ``V^T M V``:

* ``assembly="affine"``: exact, no hyper-reduction. With laminar flow and a rigid pad the
  film thickness is affine in q, so the face conductance ``h^3`` is a *cubic polynomial* in
  q and the Couette flux affine: the reduced operator and right-hand side are sums of
  ``C(d + 3, 3)`` precomputed k x k matrices (d = number of coordinates the box varies; 20 for
  x, y, tilt) times monomials of q. The online cost is then independent of the mesh.
* ``assembly="direct"``: assemble the n x n sparse operator at q and project it, O(n k).

Cavitation, two honest options (``cavitation=``):

* ``"clip"``: one Galerkin solve of the full-film problem, negative pressures clipped
  (half-Sommerfeld-like). Mesh-independent with the affine assembly, but poor: the basis of
  JFO fields cannot hold the sub-ambient lobe of the full film, and even the exact
  half-Sommerfeld field is up to ~15 % off the JFO load on this pad. Benchmark: median 1.2 %,
  max ~85 % force error (at lightly loaded points).
* ``"active_set"`` (default): Swift-Stieber complementarity in reduced space. Starting from
  the full film, cells whose reconstructed pressure is not positive are set to p = p_cav and
  removed from the trial and test space, until the set settles (monotone shrinking, as the
  full-order obstacle problem from above). On a flooded pad the film ruptures but does not
  re-form, so Swift-Stieber and JFO pressures coincide (checked in the tests against the
  full JFO solve). Each sweep restricts the operator cellwise, which is O(n k): this is where
  hyper-reduction (DEIM on the restricted operator) would be needed to go below O(n).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations_with_replacement

import numpy as np
from scipy.stats import qmc

from tpjb.errors import ConfigError
from tpjb.fullmodel.film.reynolds import PadFilm

COORDS = ("x", "y", "phi_x", "phi_y", "tilt", "pitch")
CAVITATION = ("active_set", "clip")
ASSEMBLY = ("affine", "direct")
MAX_SWEEPS = 50
BOX_TOL = 1e-9  # relative slack on the box bounds (round-off of the design)


def default_box(clearance: float, x: float = 0.3, y: tuple = (-0.6, -0.1),
                tilt_rad: tuple = (1.0e-4, 6.0e-4)) -> np.ndarray:
    """Training box (6, 2) [lower, upper]: journal x within +-x Cb, y within y Cb (negative
    y pushes the journal onto a bottom pad), tilt [rad] positive (a converging wedge);
    misalignment and pitch fixed at zero."""
    if not clearance > 0:
        raise ConfigError(f"clearance: must be > 0 m, got {clearance!r}")
    box = np.zeros((6, 2))
    box[0] = (-x * clearance, x * clearance)
    box[1] = (y[0] * clearance, y[1] * clearance)
    box[4] = tilt_rad
    return box


def _check_box(box) -> np.ndarray:
    box = np.asarray(box, float)
    if box.shape != (6, 2) or not np.all(np.isfinite(box)) or np.any(box[:, 1] < box[:, 0]):
        raise ConfigError("box: must be a finite (6, 2) array of [lower, upper] with lower <= upper")
    if not np.any(box[:, 1] > box[:, 0]):
        raise ConfigError("box: at least one coordinate must have upper > lower")
    return box


def sample_box(box, n: int, seed: int = 0) -> np.ndarray:
    """n points (n, 6) of a seeded Latin hypercube over the varied coordinates of the box."""
    box = _check_box(box)
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ConfigError(f"n: must be an integer >= 1, got {n!r}")
    free = box[:, 1] > box[:, 0]
    u = qmc.LatinHypercube(d=int(free.sum()), seed=seed).random(n)
    q = np.tile(box[:, 0], (n, 1))
    q[:, free] = box[free, 0] + u * (box[free, 1] - box[free, 0])
    return q


def force_error(Q, Q_ref, grid) -> np.ndarray:
    """Relative error of generalised forces (..., 6): moments are divided by the rms of their
    film sensitivity (a lever arm [m]) so all six components are forces [N] before the norm."""
    w = np.sqrt(np.mean(grid.g_c**2, axis=0))
    d = np.linalg.norm((np.asarray(Q) - Q_ref) / w, axis=-1)
    return d / np.linalg.norm(np.asarray(Q_ref) / w, axis=-1)


@dataclass
class ReducedSolution:
    """Reduced film at one q. ``pressure_Pa`` is (n_theta, n_z) gauge [Pa]."""

    pressure_Pa: np.ndarray
    generalized_force: np.ndarray  # (6,) as PadSolution.generalized_force
    coefficients: np.ndarray  # (k,) modal amplitudes of the last sweep
    full: np.ndarray  # (n,) cells with p > p_cav
    sweeps: int


class GalerkinROM:
    """POD-Galerkin model of one ``PadFilm`` over a box of pad coordinates.

    Build with ``GalerkinROM.train(film, box, n_train, seed)``; ``solve(q, k)`` and
    ``forces(q, k)`` then evaluate it with the first k POD modes.
    """

    def __init__(self, film: PadFilm, box, q_train: np.ndarray, snapshots: np.ndarray,
                 forces: np.ndarray):
        self.film, self.grid = film, film.grid
        self.box = _check_box(box)
        self.q_train, self.forces_train = q_train, forces
        self.modes, self.singular_values, _ = np.linalg.svd(snapshots, full_matrices=False)
        g = self.grid
        self._force_map = (g.g_c * g.area[:, None]).T  # (6, n): Q = map @ p
        self._wall_dp = self._wall_pressure_drop()
        self._free = self.box[:, 1] > self.box[:, 0]
        # scale of the varied coordinates: monomials of O(1) numbers keep the sum well rounded
        self._scale = np.maximum(np.abs(self.box[self._free]).max(axis=1), 1e-300)
        self._affine = {}

    @classmethod
    def train(cls, film: PadFilm, box, n_train: int = 60, seed: int = 0) -> GalerkinROM:
        """Solve the full film (its own cavitation model, JFO by default) at a seeded design
        of n_train points in the box and keep the scaled positive-pressure snapshots."""
        if not isinstance(film, PadFilm):
            raise ConfigError(f"film: must be a fullmodel.reynolds.PadFilm, got {type(film).__name__}")
        if film.cond.turbulence.model != "laminar":
            raise ConfigError(f"film.cond.turbulence: must be laminar, got {film.cond.turbulence.model!r}")
        if isinstance(n_train, bool) or not isinstance(n_train, (int, np.integer)) or n_train < 2:
            raise ConfigError(f"n_train: must be an integer >= 2, got {n_train!r}")
        q = sample_box(box, n_train, seed)
        sols = [film.solve(qi) for qi in q]
        c = film.cond
        snaps = np.column_stack([(s.pressure_Pa.ravel() - c.p_cavitation_Pa) / film.P0 for s in sols])
        return cls(film, box, q, snaps, np.array([s.generalized_force for s in sols]))

    @property
    def max_modes(self) -> int:
        return int(np.sum(self.singular_values > 1e-12 * self.singular_values[0]))

    # -- full-order pieces (PadFilm's assembly, every cell full) --------------------------
    def _wall_pressure_drop(self):
        """Scaled wall pressure as it enters the boundary-face flux, signed as in PadFilm.solve."""
        g, f = self.grid, self.film
        ab = f._walls(f.edges) * (g.alpha - g.beta)
        return np.where(g.fa < 0, ab, 0.0) - np.where(g.fb < 0, ab, 0.0)

    def _inflow_fraction(self):
        return np.where(self.film._lead, self.film.edges[2], 1.0)

    def _operator(self, K, hcw):
        """Full-film matrix M and residual offset R0 (M u + R0 = 0) for face data K, hcw."""
        g, f = self.grid, self.film
        n = g.n
        M = f.matrix(K, hcw, np.ones(n, bool), False, np.zeros(n))
        R0 = g.incidence @ (K * self._wall_dp + hcw * self._inflow_fraction())
        return M, R0

    def full_film_system(self, q):
        """Full-order full-film system (M, R0) at q, assembled as PadFilm does: O(n)."""
        g = self.grid
        hc, hf, _ = g.film(np.asarray(q, float), self.film.deformation)
        K = self.film._transport(hf, hc, self.film._flow_at(hc))[0]
        return self._operator(K, hf / g.clearance * g.couette_width)

    # -- exact affine decomposition -------------------------------------------------------
    def _monomial_terms(self):
        """Monomials y_i y_j y_l (i <= j <= l) of y = (1, q_free / scale), with multiplicities."""
        d = int(self._free.sum())
        idx = np.array(list(combinations_with_replacement(range(d + 1), 3)))
        return idx, self._multiplicity(idx)

    @staticmethod
    def _multiplicity(idx):
        """Number of orderings of each index triple: 6, 3 or 1 (all distinct, a pair, equal)."""
        same = (idx[:, 0] == idx[:, 1]).astype(int) + (idx[:, 1] == idx[:, 2]) + (idx[:, 0] == idx[:, 2])
        return np.select([same == 0, same == 1], [6, 3], 1).astype(float)

    def _affine_terms(self, k):
        """Reduced operator and right-hand side per monomial: (n_mono, k, k), (n_mono, k)."""
        if k in self._affine:
            return self._affine[k]
        g, f = self.grid, self.film
        V = self.modes[:, :k]
        q_fixed = np.where(self._free, 0.0, self.box[:, 0])
        hf0 = g.film(q_fixed, f.deformation)[1]
        # h_f / Cb = C @ y, y = (1, q_free / scale): fixed coordinates fold into the constant
        C = np.column_stack([hf0, g.g_f[:, self._free] * self._scale]) / g.clearance
        # laminar conductance at h = Cb: the geometric factor times the viscosity ratio
        K1 = f._transport(np.full(g.fa.size, g.clearance), g.h0_c, f._flow_at(g.h0_c))[0]
        idx, mult = self._monomial_terms()
        A = np.empty((len(idx), k, k))
        b = np.empty((len(idx), k))
        for m, (i, j, l) in enumerate(idx):
            K = K1 * mult[m] * C[:, i] * C[:, j] * C[:, l]
            # the Couette flux is affine in h: it lives on the monomials 1 * 1 * y_l
            hcw = g.couette_width * C[:, l] if i == 0 and j == 0 else np.zeros(g.fa.size)
            M, R0 = self._operator(K, hcw)
            A[m] = V.T @ (M @ V)
            b[m] = -V.T @ R0
        self._affine[k] = (idx, A, b)
        return self._affine[k]

    def _monomials(self, q, idx):
        y = np.concatenate([[1.0], q[self._free] / self._scale])
        return y[idx[:, 0]] * y[idx[:, 1]] * y[idx[:, 2]]

    # -- online ---------------------------------------------------------------------------
    def _check_q(self, q):
        q = np.asarray(q, float)
        if q.shape != (6,) or not np.all(np.isfinite(q)):
            raise ConfigError(f"q: must be 6 finite pad coordinates {COORDS}, got shape {q.shape}")
        slack = BOX_TOL * np.maximum(np.abs(self.box).max(axis=1), 1e-30)
        out = (q < self.box[:, 0] - slack) | (q > self.box[:, 1] + slack)
        if out.any():
            i = int(np.argmax(out))
            raise ConfigError(f"q[{i}] ({COORDS[i]}): must be within the training box "
                              f"[{self.box[i, 0]:g}, {self.box[i, 1]:g}], got {q[i]:g}")
        return q

    def _check_k(self, k):
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 1 <= k <= self.max_modes:
            raise ConfigError(f"k: must be an integer in [1, {self.max_modes}], got {k!r}")
        return int(k)

    def reduced_system(self, q, k: int, assembly: str = "affine"):
        """Galerkin full-film system (V^T M V, -V^T R0) at q with k modes."""
        q, k = self._check_q(q), self._check_k(k)
        if assembly == "affine":
            idx, A, b = self._affine_terms(k)
            w = self._monomials(q, idx)
            return np.tensordot(w, A, 1), w @ b
        if assembly == "direct":
            V = self.modes[:, :k]
            M, R0 = self.full_film_system(q)
            return V.T @ (M @ V), -V.T @ R0
        raise ConfigError(f"assembly: must be one of {ASSEMBLY}, got {assembly!r}")

    def solve(self, q, k: int, cavitation: str = "active_set", assembly: str = "affine") -> ReducedSolution:
        """Reduced film at q with the first k POD modes (see the module docstring)."""
        if cavitation not in CAVITATION:
            raise ConfigError(f"cavitation: must be one of {CAVITATION}, got {cavitation!r}")
        A, b = self.reduced_system(q, k, assembly)
        V = self.modes[:, :k]
        a = np.linalg.solve(A, b)
        u = V @ a
        sweeps = 1
        if cavitation == "active_set":
            u, a, sweeps = self._active_set(np.asarray(q, float), V, u, a)
        pbar = np.maximum(u, 0.0)
        p = self.film.cond.p_cavitation_Pa + self.film.P0 * pbar
        g = self.grid
        return ReducedSolution(p.reshape(g.n_theta, g.n_z), self._force_map @ p, a, pbar > 0, sweeps)

    def _active_set(self, q, V, u, a):
        """Swift-Stieber complementarity in reduced space, primal-dual active set as in
        PadFilm: full cells keep ``V a`` (Galerkin on the full cells only, p = p_cav on the
        rest); a full cell with p <= 0 cavitates, a cavitated cell whose full-order mass
        residual is negative (more oil arrives than the film can carry away) fills again."""
        full = u > 0
        if full.all():
            return u, a, 1
        M, R0 = self.full_film_system(q)
        seen = set()
        for sweep in range(2, MAX_SWEEPS + 1):
            # trial modes zeroed on cavitated cells, test rows restricted to full cells: a
            # sparse-dense product, cheaper than slicing the sparse matrix every sweep
            Vs = V * full[:, None]
            A = Vs.T @ (M @ Vs)
            # least squares: restricted to a small full region the modes may be near-dependent
            a = np.linalg.lstsq(A, -Vs.T @ R0, rcond=1e-12)[0]
            u = Vs @ a
            tol = 1e-12 * max(1.0, np.abs(u).max())
            r = M @ u + R0
            new = np.where(full, u > tol, r < -tol)
            key = new.tobytes()
            if (new == full).all() or key in seen:
                return u, a, sweep
            seen.add(key)
            full = new
        return u, a, MAX_SWEEPS

    def forces(self, q, k: int, cavitation: str = "active_set", assembly: str = "affine") -> np.ndarray:
        """Generalised forces (6,) [N, N m] of the reduced film at q."""
        return self.solve(q, k, cavitation, assembly).generalized_force


def rbf_forces(q_train: np.ndarray, forces_train: np.ndarray, box, **rbf_kwargs):
    """Non-intrusive baseline: scipy RBFInterpolator from q (varied coordinates scaled to the
    unit box) to the 6 generalised forces. Returns a function q (m, 6) -> forces (m, 6)."""
    from scipy.interpolate import RBFInterpolator

    box = _check_box(box)
    free = box[:, 1] > box[:, 0]
    lo, span = box[free, 0], box[free, 1] - box[free, 0]
    rbf = RBFInterpolator((np.asarray(q_train)[:, free] - lo) / span, forces_train, **rbf_kwargs)
    return lambda q: rbf((np.atleast_2d(q)[:, free] - lo) / span)
