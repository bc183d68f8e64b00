"""The viscosity across a film and what it does to the flow: the generalised Reynolds
equation (Dowson 1962, Int. J. Mech. Sci. 4, 159-170) of a viscosity piecewise constant on
equal layers across the film (eta = y / h from 0 at the journal to 1 at the pad).

The films take it as ``reynolds.PadFilm(profile=...)``; the layered and modal film energy
(``thermal.film_layers``, ``thermal.film_modes``) build it from their layer temperatures and
split the flows and the heat between their layers with it. SI units.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

# Gauss points for an eddy viscosity over each interval across the film: WALL_POINTS in the
# two next to the walls, where it rises as y+^3 through the viscous sublayer, INNER_POINTS
# in the others, where it is smooth (an interval across mid-film in two halves). The Couette
# shear factor of 10 layers is then the law's to 3e-6 up to Re = 1e4, 5e-4 at 3e4 (4 points
# in every layer missed by 0.4 % at 1e4).
WALL_POINTS, INNER_POINTS = 8, 4


@functools.cache
def _quadrature(edges: tuple) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Gauss points ``eta`` (P,) over the intervals between ``edges``, interval by interval,
    their weights in each interval's mean and where each interval's points start (k,)."""
    edges = np.asarray(edges)
    k = edges.size - 1
    etas, weights, start = [], [], []
    for i, (a, b) in enumerate(zip(edges[:-1], edges[1:])):
        x, w = np.polynomial.legendre.leggauss(WALL_POINTS if i in (0, k - 1) else INNER_POINTS)
        start.append(sum(e.size for e in etas))
        # the law's kink at mid-film (y+ from the nearer wall) is a point's edge, not inside
        for lo, hi in ((a, 0.5), (0.5, b)) if a < 0.5 < b else ((a, b),):
            etas.append(lo + (hi - lo) * 0.5 * (x + 1))
            weights.append(0.5 * w * (hi - lo) / (b - a))
    return np.concatenate(etas), np.concatenate(weights), np.array(start)


def interval_means(edges: np.ndarray, f) -> np.ndarray:
    """The means (n, intervals) over the intervals between ``edges`` (in eta) of a function
    ``f(eta, interval)`` -> (n, P) of the points and the interval each lies in, by Gauss
    quadrature (``WALL_POINTS``, ``INNER_POINTS``)."""
    eta, w, start = _quadrature(tuple(np.asarray(edges, float).tolist()))
    interval = np.repeat(np.arange(start.size), np.diff(np.append(start, eta.size)))
    return np.add.reduceat(f(eta, interval) * w, start, axis=1)


def layer_edges(n_layers: int) -> np.ndarray:
    """Layer edges in eta (n_layers + 1,): equal layers (layers graded toward the walls
    converged no faster on the test-rig case)."""
    return np.linspace(0.0, 1.0, n_layers + 1)


@dataclass(frozen=True)
class FilmProfile:
    """A film's viscosity across its thickness, piecewise constant on equal layers, and what
    it does to the flow (the generalised Reynolds equation, Dowson 1962).

    With ``F_k = int_0^1 eta^k / mu deta`` (eta = 0 at the journal, which moves at U), the
    velocity is ``u = U (1 - A / F0) + h^2 dp/dx (B - A F1 / F0)``, ``A = int_0^eta 1/mu``,
    ``B = int_0^eta eta' / mu``, and the flow per unit width
    ``q = U h F1 / F0 - h^3 (F2 - F1^2 / F0) grad p``. Per cell (n,): the Couette shear
    viscosity ``1 / F0`` [Pa s]; the Poiseuille viscosity ``1 / (12 (F2 - F1^2 / F0))``;
    ``couette_factor = 2 F1 / F0`` (1 when uniform); ``shear_share = F1 / F0``, the journal
    shear's pressure part ``h F1 / F0 dp/dx`` (1/2 when uniform). Per cell and layer (n, L):
    the shares of the drag flow and of the pressure flow, and the dissipation
    ``mu (du/dy)^2`` split into its drag part (``tau^2 / mu``), its cross term per unit
    ``b = -U h dp/dx A`` [W] (zero over the film) and its pressure part, each share summing
    to one (the cross term to zero) over the layers.

    ``viscosity`` (n, L): the layers' molecular viscosities it was built from. A turbulent
    film adds its eddy viscosity (``eddy``, ``turbulence.EddyViscosity``): each layer then
    takes ``mu + mu_t`` averaged as the layer's shear resistance (the harmonic mean over the
    layer, by Gauss quadrature, ``interval_means``), which is what a Couette flow through
    it sees."""

    viscosity: np.ndarray
    couette_viscosity: np.ndarray
    poiseuille_viscosity: np.ndarray
    couette_factor: np.ndarray
    shear_share: np.ndarray
    couette_flow: np.ndarray
    poiseuille_flow: np.ndarray
    drag_heat: np.ndarray
    cross_heat: np.ndarray
    poiseuille_heat: np.ndarray
    eddy: object = None

    @classmethod
    def from_viscosity(cls, mu: np.ndarray, eddy=None) -> "FilmProfile":
        """The profile of layer viscosities ``mu`` (n, L) [Pa s], journal side first, plus the
        eddy viscosity ``eddy`` of a turbulent film (None: laminar)."""
        mu = molecular = np.asarray(mu, float)
        n, L = mu.shape
        e = layer_edges(L)
        d = np.diff(e)
        a, b = e[:-1], e[1:]
        if eddy is not None:
            mu_m = eddy.molecular_Pa_s[:, None]
            mu = 1.0 / interval_means(
                e, lambda eta, layer: 1.0 / (mu[:, layer] + mu_m * eddy.ratio(eta)))
        F0 = (d / mu).sum(axis=1)
        r = 1.0 / (mu * F0[:, None])  # mu_couette / mu_layer; r @ d = 1
        f1 = (r * (b * b - a * a) / 2).sum(axis=1)  # F1 / F0
        f2 = (r * (b ** 3 - a ** 3) / 3).sum(axis=1)  # F2 / F0
        # drag velocity 1 - R(eta), R = int_0^eta r: linear in each layer, integrated exactly
        R = np.concatenate([np.zeros((n, 1)), np.cumsum(r * d, axis=1)], axis=1)
        drag_flow = 0.5 * ((1 - R[:, :-1]) + (1 - R[:, 1:])) * d
        # pressure velocity shape s(eta) = int_0^eta r (eta' - f1): quadratic in each layer
        c1 = f1[:, None]
        ds = r * ((b * b - a * a) / 2 - c1 * d)
        s0 = np.concatenate([np.zeros((n, 1)), np.cumsum(ds, axis=1)[:, :-1]], axis=1)
        pois_flow = s0 * d + r * ((b ** 3 - a ** 3) / 6 - a * a * d / 2
                                  - c1 * ((b * b - a * a) / 2 - a * d))
        # int_l r (eta - f1)^k for k = 1, 2
        m1 = r * ((b - c1) ** 2 - (a - c1) ** 2) / 2
        m2 = r * ((b - c1) ** 3 - (a - c1) ** 3) / 3
        return cls(
            viscosity=molecular, eddy=eddy, couette_viscosity=1.0 / F0,
            poiseuille_viscosity=1.0 / (12 * F0 * (f2 - f1 * f1)), couette_factor=2 * f1,
            shear_share=f1,
            couette_flow=drag_flow / drag_flow.sum(axis=1, keepdims=True),
            poiseuille_flow=pois_flow / pois_flow.sum(axis=1, keepdims=True),
            drag_heat=r * d, cross_heat=2 * m1, poiseuille_heat=m2 / m2.sum(axis=1, keepdims=True))

    @classmethod
    def uniform(cls, n: int, n_layers: int) -> "FilmProfile":
        """A viscosity uniform across the film (any value: the shares are its ratios)."""
        return cls.from_viscosity(np.ones((n, n_layers)))
