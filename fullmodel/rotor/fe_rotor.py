"""Finite-element rotor: Timoshenko beam elements, rigid disks, gyroscopic coupling.

Lateral bending only (axial and torsional motion are left out). Each node carries
``[x, y, theta_x, theta_y]`` [m, m, rad, rad]: translations and the rotations about +x and
+y, the same convention as the bearing's journal coordinates, so that ``theta_y = dx/dz``
and ``theta_x = -dy/dz``. The equations of motion at spin speed Omega [rad/s]::

    M q'' + (C + Omega G) q' + K q = f

Beam matrices are the closed forms of the shear-deformable (Timoshenko) element with
``Phi = 12 E I / (kappa G A L^2)`` (Friswell et al., Dynamics of Rotating Machines, ch. 5),
written per bending plane on the pair (w, w') and mapped to the node coordinates; the
distributed gyroscopic matrix is built from the rotary-inertia matrix with the polar moment.
Disks add mass, transverse and polar inertia at a node. Units SI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from tpjb.schema import Num, param

NODE_DOF = 4


@dataclass(frozen=True)
class Material:
    """Shaft material (``[material]``): from a polymer's stiffness to beyond diamond's, solids
    from a foam's density to beyond osmium's."""

    E_Pa: float = param(2.1e11, Num(ge=1e6, le=1e13), "Young's modulus")
    poisson: float = param(0.3, Num(gt=0.0, lt=0.5), "Poisson's ratio")
    density_kg_m3: float = param(7850.0, Num(ge=10.0, le=1e5), "density")

    @property
    def G_Pa(self) -> float:
        return self.E_Pa / (2 * (1 + self.poisson))


@dataclass(frozen=True)
class ShaftElement:
    """A hollow or solid circular shaft segment between nodes ``n`` and ``n + 1``."""

    length_m: float
    outer_diameter_m: float
    inner_diameter_m: float = 0.0
    material: Material = Material()
    shear: bool = True  # Timoshenko (True) or Euler-Bernoulli (False)

    @property
    def area(self) -> float:
        return math.pi / 4 * (self.outer_diameter_m**2 - self.inner_diameter_m**2)

    @property
    def inertia(self) -> float:
        return math.pi / 64 * (self.outer_diameter_m**4 - self.inner_diameter_m**4)

    def shear_coefficient(self) -> float:
        """Hutchinson / Cowper shear coefficient of a circular (hollow) section."""
        nu, r = self.material.poisson, self.inner_diameter_m / self.outer_diameter_m
        a = (1 + r * r) ** 2
        return 6 * (1 + nu) * a / ((7 + 6 * nu) * a + (20 + 12 * nu) * r * r)

    def plane_matrices(self):
        """(K, M, R) on one bending plane's (w1, w1', w2, w2'): stiffness, translational plus
        rotary mass, and the rotary matrix per unit rho*I (used with the polar moment)."""
        L, E, I, A = self.length_m, self.material.E_Pa, self.inertia, self.area
        rho = self.material.density_kg_m3
        phi = (12 * E * I / (self.shear_coefficient() * self.material.G_Pa * A * L * L)
               if self.shear else 0.0)
        K = E * I / (L**3 * (1 + phi)) * np.array([
            [12, 6 * L, -12, 6 * L],
            [6 * L, (4 + phi) * L * L, -6 * L, (2 - phi) * L * L],
            [-12, -6 * L, 12, -6 * L],
            [6 * L, (2 - phi) * L * L, -6 * L, (4 + phi) * L * L]])
        p = phi
        a, b = 312 + 588 * p + 280 * p * p, (44 + 77 * p + 35 * p * p) * L
        c, d = 108 + 252 * p + 140 * p * p, (26 + 63 * p + 35 * p * p) * L
        e, f = (8 + 14 * p + 7 * p * p) * L * L, (6 + 14 * p + 7 * p * p) * L * L
        Mt = rho * A * L / (840 * (1 + p) ** 2) * np.array([
            [a, b, c, -d], [b, e, d, -f], [c, d, a, -b], [-d, -f, -b, e]])
        g, h = 36.0, (3 - 15 * p) * L
        i, j = (4 + 5 * p + 10 * p * p) * L * L, (-1 - 5 * p + 5 * p * p) * L * L
        R = 1.0 / (30 * (1 + p) ** 2 * L) * np.array([
            [g, h, -g, h], [h, i, -h, j], [-g, -h, g, -h], [h, j, -h, i]])
        return K, Mt + rho * I * R, rho * 2 * I * R


# node coordinates (x, y, theta_x, theta_y) of two nodes -> plane pairs U = (x, theta_y),
# V = (y, -theta_x) of both nodes: q_std = T q_node
_T = np.zeros((8, 8))
for _k, (_row, _col, _s) in enumerate([(0, 0, 1), (1, 3, 1), (2, 4, 1), (3, 7, 1),
                                       (4, 1, 1), (5, 2, -1), (6, 5, 1), (7, 6, -1)]):
    _T[_row, _col] = _s


@dataclass(frozen=True)
class Disk:
    node: int
    mass_kg: float
    polar_inertia_kg_m2: float = 0.0
    transverse_inertia_kg_m2: float = 0.0


@dataclass(frozen=True)
class Unbalance:
    node: int
    mass_eccentricity_kg_m: float
    phase_rad: float = 0.0


@dataclass
class Rotor:
    """Shaft elements in series (element k joins nodes k and k+1), disks, unbalances;
    ``rayleigh = (alpha, beta)`` material damping C = alpha M + beta K_shaft."""

    elements: list[ShaftElement]
    disks: list[Disk] = field(default_factory=list)
    unbalances: list[Unbalance] = field(default_factory=list)
    rayleigh: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self):
        n = self.n_nodes
        for d in self.disks:
            if not 0 <= d.node < n:
                raise ValueError(f"disk node {d.node} outside 0..{n - 1}")
        for u in self.unbalances:
            if not 0 <= u.node < n:
                raise ValueError(f"unbalance node {u.node} outside 0..{n - 1}")
        self.M, self.K, self.G = self._assemble()
        a, b = self.rayleigh
        self.C = a * self.M + b * self.K

    @property
    def n_nodes(self) -> int:
        return len(self.elements) + 1

    @property
    def n_dof(self) -> int:
        return NODE_DOF * self.n_nodes

    @property
    def node_z(self) -> np.ndarray:
        return np.r_[0.0, np.cumsum([e.length_m for e in self.elements])]

    @property
    def mass_kg(self) -> float:
        return (sum(e.area * e.length_m * e.material.density_kg_m3 for e in self.elements)
                + sum(d.mass_kg for d in self.disks))

    def _assemble(self):
        n = self.n_dof
        M, K, G = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
        for k, el in enumerate(self.elements):
            Kp, Mp, R = el.plane_matrices()
            Ks = np.zeros((8, 8))
            Ms = np.zeros((8, 8))
            Gs = np.zeros((8, 8))
            Ks[:4, :4] = Ks[4:, 4:] = Kp
            Ms[:4, :4] = Ms[4:, 4:] = Mp
            Gs[:4, 4:] = R  # U-equations: + Omega R V'
            Gs[4:, :4] = -R  # V-equations: - Omega R U'
            idx = np.arange(NODE_DOF * k, NODE_DOF * k + 8)
            for A, S in ((K, Ks), (M, Ms), (G, Gs)):
                A[np.ix_(idx, idx)] += _T.T @ S @ _T
        for d in self.disks:
            i = NODE_DOF * d.node
            M[i, i] += d.mass_kg
            M[i + 1, i + 1] += d.mass_kg
            M[i + 2, i + 2] += d.transverse_inertia_kg_m2
            M[i + 3, i + 3] += d.transverse_inertia_kg_m2
            G[i + 2, i + 3] += d.polar_inertia_kg_m2  # J_t th_x'' + Omega J_p th_y' = M_x
            G[i + 3, i + 2] -= d.polar_inertia_kg_m2
        return M, K, G

    def gravity(self, g: float = 9.81) -> np.ndarray:
        """Consistent nodal load of the weight (downward, -y)."""
        f = np.zeros(self.n_dof)
        ey = np.zeros(self.n_dof)
        ey[1::NODE_DOF] = 1.0
        f -= g * self.M @ ey  # rigid-body translation in y times the mass matrix
        return f

    def unbalance_force(self, omega: float) -> np.ndarray:
        """Complex amplitude F_hat of the unbalance load, f = Re(F_hat e^(i Omega t))
        (x: m e Omega^2 cos(Omega t + phase), y: m e Omega^2 sin(Omega t + phase))."""
        f = np.zeros(self.n_dof, complex)
        for u in self.unbalances:
            a = u.mass_eccentricity_kg_m * omega**2 * np.exp(1j * u.phase_rad)
            f[NODE_DOF * u.node] += a
            f[NODE_DOF * u.node + 1] += -1j * a
        return f


def uniform_rotor(length_m: float, diameter_m: float, n_elements: int, material=Material(),
                  shear: bool = True, **kw) -> Rotor:
    el = ShaftElement(length_m / n_elements, diameter_m, 0.0, material, shear)
    return Rotor([el] * n_elements, **kw)
