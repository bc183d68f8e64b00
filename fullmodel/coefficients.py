"""Frequency-reduced stiffness and damping of the bearing at an equilibrium.

For harmonic motion ``q = q_hat exp(i Omega t)`` the film forces are ``F_hat = H(Omega) q_hat``
(``Bearing.impedance``, exact linearisation of the converged films). The pad coordinates obey
``-Omega^2 I q_P = H_PJ q_J + H_PP q_P`` (spherical or rocker pivot, pad inertia ``I``), so::

    H_red = H_JJ + H_JP (-Omega^2 I - H_PP)^-1 H_PJ

Sign convention (the usual rotordynamic one): the bearing force increment on the journal is
``dF = -K dq - C dq_dot``, i.e. ``K + i Omega C = -H_red``; ``K[i][j] = -dF_i/dq_j``, row and
column order ``x, y`` (then ``phi_x, phi_y`` when misalignment is solved). Units N/m, N s/m
(N m/rad, N m s/rad for the angular terms).
"""

from __future__ import annotations

import numpy as np

from .bearing import Bearing
from .equilibrium import Equilibrium
from .geometry import N_JOURNAL


def dynamic_coefficients(bearing: Bearing, eq: Equilibrium, whirl: float,
                         journal_dofs: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """(K, C) reduced over the free pad coordinates at whirl frequency ``whirl`` [rad/s]."""
    if whirl <= 0:
        raise ValueError("whirl frequency must be > 0 rad/s")
    H = bearing.impedance(eq.films, whirl)
    jdx = np.arange(journal_dofs)
    pdx = np.array([i for i in eq.free if i >= N_JOURNAL], int)
    Hr = H[np.ix_(jdx, jdx)]
    if pdx.size:
        inertia = np.array([bearing.pad_inertia[(i - N_JOURNAL) % 2] for i in pdx])
        A = -whirl**2 * np.diag(inertia) - H[np.ix_(pdx, pdx)]
        Hr = Hr + H[np.ix_(jdx, pdx)] @ np.linalg.solve(A, H[np.ix_(pdx, jdx)])
    Z = -Hr
    return Z.real.copy(), Z.imag / whirl
