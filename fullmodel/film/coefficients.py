"""Frequency-reduced stiffness and damping of the bearing at an equilibrium.

For harmonic motion ``q = q_hat exp(i Omega t)`` the film forces are ``F_hat = H(Omega) q_hat``
(``Bearing.impedance``, exact linearisation of the converged films). The pad coordinates obey
``-Omega^2 I q_P = H_PJ q_J + H_PP q_P`` (spherical or rocker pivot, pad inertia ``I``), so::

    H_red = H_JJ + H_JP (-Omega^2 I - H_PP)^-1 H_PJ

A flexible pivot (``pivot``) adds one massless coordinate per pad, its radial deflection
``delta`` along the pivot line, in series with the film: the film sees the pad moved out by
``delta`` (the journal moved by ``-delta e_pivot``), and ``k_pivot delta`` balances the film's
radial force, so ``delta`` enters the reduction with ``k_pivot`` in place of ``-Omega^2 I``.

Sign convention (the usual rotordynamic one): the bearing force increment on the journal is
``dF = -K dq - C dq_dot``, i.e. ``K + i Omega C = -H_red``; ``K[i][j] = -dF_i/dq_j``, row and
column order ``x, y`` (then ``phi_x, phi_y`` when misalignment is solved). Units N/m, N s/m
(N m/rad, N m s/rad for the angular terms). Thermal and elastic fields stay frozen at their
static values (the films' temperatures change on a thermal time scale far slower than a whirl).
"""

from __future__ import annotations

import numpy as np

from .bearing import Bearing
from .equilibrium import Equilibrium
from .geometry import N_JOURNAL


def dynamic_coefficients(bearing: Bearing, eq: Equilibrium, whirl: float,
                         journal_dofs: int = 2, pivot_stiffness=None) -> tuple[np.ndarray, np.ndarray]:
    """(K, C) reduced over the free pad coordinates at whirl frequency ``whirl`` [rad/s].

    ``pivot_stiffness``: per pad [N/m] (inf or None: rigid pivot)."""
    if whirl <= 0:
        raise ValueError("whirl frequency must be > 0 rad/s")
    H = bearing.impedance(eq.films, whirl)
    pdx = [i for i in eq.free if i >= N_JOURNAL]
    inertia = [bearing.pad_inertia[(i - N_JOURNAL) % 2] * -whirl**2 for i in pdx]
    if pivot_stiffness is not None:
        H, extra, k = _with_pivots(bearing, eq, whirl, H, np.asarray(pivot_stiffness, float))
        pdx += extra
        inertia += k
    jdx = np.arange(journal_dofs)
    pdx = np.array(pdx, int)
    Hr = H[np.ix_(jdx, jdx)]
    if pdx.size:
        A = np.diag(inertia) - H[np.ix_(pdx, pdx)]
        Hr = Hr + H[np.ix_(jdx, pdx)] @ np.linalg.solve(A, H[np.ix_(pdx, jdx)])
    Z = -Hr
    return Z.real.copy(), Z.imag / whirl


def _with_pivots(bearing, eq, whirl, H, k):
    """Impedance over [coords, delta of each flexible pivot], the new indices and their
    diagonal terms (the pivot stiffnesses)."""
    n = bearing.n_coords
    flex = [i for i, ki in enumerate(k) if np.isfinite(ki)]
    Hx = np.zeros((n + len(flex),) * 2, complex)
    Hx[:n, :n] = H
    for m, i in enumerate(flex):
        pad = bearing.geometry.pads[i]
        film = bearing.films[i]
        Hi = film.impedance(eq.films[i], whirl)
        # pad film coordinates from [journal, pad, delta]: delta moves the journal by -delta e_p
        M = np.zeros((6, 7))
        M[:, :6] = np.eye(6)
        M[:2, 6] = [-np.cos(pad.pivot_rad), -np.sin(pad.pivot_rad)]
        He = M.T @ Hi @ M
        idx = np.r_[0:N_JOURNAL, N_JOURNAL + 2 * i:N_JOURNAL + 2 * i + 2]
        d = n + m
        Hx[d, idx] += He[6, :6]
        Hx[idx, d] += He[:6, 6]
        Hx[d, d] += He[6, 6]
    return Hx, [n + m for m in range(len(flex))], [float(k[i]) for i in flex]
