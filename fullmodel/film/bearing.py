"""The bearing as a set of pad films sharing one journal: forces, Jacobians, pad inertia.

Coordinates (SI): the journal ``J = [x, y, phi_x, phi_y]`` [m, m, rad, rad] and, per pad,
``P_i = [tilt, pitch]`` [rad]. Each pad film sees ``[J, P_i]`` (see ``geometry``), so the
global Jacobian is an arrow matrix: a dense journal block bordered by independent pad blocks.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, replace

import numpy as np

from .geometry import N_JOURNAL, BearingGeometry
from .reynolds import FilmConditions, PadFilm, PadGrid, PadSolution
from .turbulence import TurbulenceModel

STEEL_DENSITY = 7850.0  # kg/m3, pad material for the default pad inertia


@dataclass(frozen=True)
class MeshSettings:
    """Cells per pad (a plain bearing's 360-degree film is one pad): ``n_theta``
    circumferential, ``n_z`` axial over the whole length."""

    n_theta: int = 30
    n_z: int = 12


@dataclass
class BearingTangent:
    """Derivatives of the film forces F (n_coords) and of the pad flows W (5 per pad:
    Q_in, Q_out, Q_left, Q_right, storage [m3/s]) with respect to the coordinates (``_q``),
    their rates (``_v``) and the edge conditions (``_e``, per pad: leading and trailing
    pressure [Pa], inlet oil fraction)."""

    F_q: np.ndarray
    F_v: np.ndarray
    F_e: np.ndarray
    W_q: np.ndarray
    W_v: np.ndarray
    W_e: np.ndarray


class Bearing:
    """All pad films of one bearing at one speed, viscosity and sump pressure."""

    def __init__(self, geometry: BearingGeometry, viscosity: float, omega: float, *,
                 mesh: MeshSettings = MeshSettings(), sump_pressure: float = 0.0,
                 cavitation: str = "jfo", cavitation_pressure: float = 0.0,
                 pad_inertia: tuple[float, float] | None = None, density: float = 870.0,
                 turbulence: TurbulenceModel = TurbulenceModel()):
        self.geometry, self.viscosity, self.omega = geometry, viscosity, omega
        cond = FilmConditions(viscosity, omega, sump_pressure, sump_pressure, 0.0,
                              cavitation_pressure, cavitation, density,
                              turbulence.for_bearing(geometry.radius_m, geometry.clearance_m))
        g = geometry
        self.films = [PadFilm(PadGrid(p, g.radius_m, g.length_m, g.clearance_m, mesh.n_theta,
                                      mesh.n_z), cond) for p in g.pads]
        self.n_coords = N_JOURNAL + 2 * g.n_pads
        self.pad_inertia = pad_inertia if pad_inertia is not None else pad_inertia_estimate(g)

    def at_speed(self, omega: float) -> "Bearing":
        """The same bearing at another journal speed (grids shared, films re-scaled)."""
        other = copy.copy(self)
        other.omega = omega
        other.films = [PadFilm(f.grid, replace(f.cond, omega_rad_s=omega),
                               viscosity=f.viscosity, deformation=f.deformation,
                               profile=f.profile)
                       for f in self.films]
        return other

    def with_fields(self, viscosity=None, deformation=None, profiles=None) -> "Bearing":
        """The same bearing with per-pad cell viscosity fields [Pa s] (or cross-film
        viscosity ``profiles``, ``profile.FilmProfile``) and film-thickness deformations
        (cells, faces, vertices) [m] of a thermal or thermo-elastic solve (None: uniform
        viscosity, rigid); grids shared."""
        other = copy.copy(self)
        n = len(self.films)
        viscosity = viscosity or [None] * n
        deformation = deformation or [None] * n
        profiles = profiles or [None] * n
        other.films = [PadFilm(f.grid, f.cond, viscosity=v, deformation=d, profile=p)
                       for f, v, d, p in zip(self.films, viscosity, deformation, profiles)]
        return other

    def pad_coords(self, coords: np.ndarray, i: int) -> np.ndarray:
        return np.concatenate([coords[:N_JOURNAL], coords[N_JOURNAL + 2 * i:N_JOURNAL + 2 * i + 2]])

    def min_film(self, coords: np.ndarray) -> float:
        return min(f.grid.min_film(self.pad_coords(coords, i), f.deformation)
                   for i, f in enumerate(self.films))

    def solve_films(self, coords, warm=None, rates=None, edges=None) -> list[PadSolution]:
        """Films at ``coords`` (and coordinate ``rates``, default at rest) with per-pad edge
        conditions ``edges`` (n_pads, 3): leading and trailing pressure [Pa], inlet oil
        fraction (default: the sump pressure given at construction, flooded). ``warm``:
        cavitation sets to start from."""
        n = len(self.films)
        warm = warm or [None] * n
        return [f.solve(self.pad_coords(coords, i),
                        None if rates is None else self.pad_coords(rates, i), full0=w,
                        edges=None if edges is None else edges[i])
                for i, (f, w) in enumerate(zip(self.films, warm))]

    def _assemble(self, blocks, dtype=float) -> np.ndarray:
        """Global matrix over all coordinates from per-pad 6 x 6 blocks."""
        n = self.n_coords
        A = np.zeros((n, n), dtype)
        for i, B in enumerate(blocks):
            idx = np.r_[0:N_JOURNAL, N_JOURNAL + 2 * i:N_JOURNAL + 2 * i + 2]
            A[np.ix_(idx, idx)] += B
        return A

    def forces(self, sols: list[PadSolution]) -> np.ndarray:
        """Generalised film forces on all coordinates: [Fx, Fy, Mx, My, pad moments...]."""
        F = np.zeros(self.n_coords)
        for i, s in enumerate(sols):
            F[:N_JOURNAL] += s.generalized_force[:N_JOURNAL]
            F[N_JOURNAL + 2 * i:N_JOURNAL + 2 * i + 2] = s.generalized_force[N_JOURNAL:]
        return F

    def force_jacobian(self, sols: list[PadSolution]) -> np.ndarray:
        """dF/dcoords only (n_coords square): the cheap part of ``tangent``."""
        return self._assemble([f.tangent(s, forces_only=True) for f, s in zip(self.films, sols)])

    def tangent(self, sols: list[PadSolution]) -> BearingTangent:
        """Exact derivatives of film forces and pad flows at fixed cavitation sets."""
        n, npad = self.n_coords, len(self.films)
        T = BearingTangent(*(np.zeros(s) for s in ((n, n), (n, n), (n, 3 * npad), (5 * npad, n),
                                                   (5 * npad, n), (5 * npad, 3 * npad))))
        for i, (f, s) in enumerate(zip(self.films, sols)):
            t = f.tangent(s)
            idx = np.r_[0:N_JOURNAL, N_JOURNAL + 2 * i:N_JOURNAL + 2 * i + 2]
            e, w = slice(3 * i, 3 * i + 3), slice(5 * i, 5 * i + 5)
            T.F_q[np.ix_(idx, idx)] += t[:6, :6]
            T.F_v[np.ix_(idx, idx)] += t[:6, 6:12]
            T.F_e[idx, e] = t[:6, 12:]
            T.W_q[w, idx] = t[6:, :6]
            T.W_v[w, idx] = t[6:, 6:12]
            T.W_e[w, e] = t[6:, 12:]
        return T

    def impedance(self, sols: list[PadSolution], whirl: float) -> np.ndarray:
        return self._assemble([f.impedance(s, whirl) for f, s in zip(self.films, sols)], complex)


def pad_inertia_estimate(g: BearingGeometry) -> tuple[float, float]:
    """Tilt and pitch inertia of one steel pad about its pivot [kg m2] (0 without thickness).

    The pad is the annular sector between the pad surface and the pivot radius, integrated
    by a tensor Gauss rule; both axes pass through the pivot contact point.
    """
    t = g.pad_thickness_m
    if t <= 0 or g.kind != "tilting_pad":
        return (0.0, 0.0)
    pad = g.pads[0]
    r0 = g.radius_m + g.clearance_m
    x, w = np.polynomial.legendre.leggauss(12)
    r = r0 + t * (x + 1) / 2
    th = pad.leading_rad + pad.arc_rad * (x + 1) / 2
    z = g.length_m * x / 2
    R, TH, Z = np.meshgrid(r, th, z, indexing="ij")
    W = np.einsum("i,j,k->ijk", w, w, w) * (t / 2) * (pad.arc_rad / 2) * (g.length_m / 2) * R
    rel = TH - pad.pivot_rad
    radial = R * np.cos(rel) - pad.pivot_radius_m  # along the pivot radius
    tangential = R * np.sin(rel)
    tilt = STEEL_DENSITY * np.sum(W * (radial**2 + tangential**2))
    pitch = STEEL_DENSITY * np.sum(W * (radial**2 + Z**2))
    return (float(tilt), float(pitch))
