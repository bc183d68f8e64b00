"""Bearing geometry and the film thickness it implies.

Frame: x horizontal, y up, z along the journal axis; the angle ``theta`` is measured from +x
counter-clockwise, and the journal spins counter-clockwise (omega > 0 about +z), so each pad
runs from its leading edge (smaller theta) to its trailing edge. Lengths in metres, angles in
radians inside the code (degrees only in the config).

The film thickness of one pad is affine in the rigid-body coordinates (linearised small
rotations, seed eq. 3.37 kept to first order)::

    h(theta, z) = h0(theta) + sum_k q_k g_k(theta, z) [+ dh(theta, z), a deformation hook]

with the pad coordinates ``q = [x, y, phi_x, phi_y, tilt, pitch]``:

* ``x, y`` journal-centre translation [m];
* ``phi_x, phi_y`` journal misalignment, rotations about +x and +y [rad];
* ``tilt`` pad rotation about +z through its pivot [rad] (positive counter-clockwise);
* ``pitch`` pad rotation about the tangential axis through its pivot [rad].

``h0 = Cp - (Cp - Cb) cos(theta - theta_pivot)`` is the preloaded pad profile (pad centre of
curvature offset by ``Cp - Cb`` away from the pad). The sensitivities ``g_k`` are also the
virtual-work weights: the generalised force of the film on coordinate k is ``int p g_k dA``
(the journal force ``F_x = -int p cos(theta) dA``, the tilt moment about the pivot, ...).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

COORDS = ("x", "y", "phi_x", "phi_y", "tilt", "pitch")
N_JOURNAL = 4  # journal coordinates come first in COORDS


@dataclass(frozen=True)
class Pad:
    """One pad (or the whole 360-degree film of a plain bearing).

    Attributes
    ----------
    leading_rad : angle of the leading edge [rad]
    arc_rad : angular extent [rad]
    pivot_rad : pivot (or lobe-centre) angle [rad]; the preload offset is along it
    pad_clearance_m : Cp, radial clearance of the pad profile [m]
    tilting : whether the pad rotates about its pivot
    pivot_radius_m : distance from the bearing centre to the pivot contact [m], the tilt lever
    periodic : True only for the 360-degree plain bearing film
    """

    leading_rad: float
    arc_rad: float
    pivot_rad: float
    pad_clearance_m: float
    tilting: bool
    pivot_radius_m: float
    periodic: bool = False


@dataclass(frozen=True)
class BearingGeometry:
    """Journal and pads. ``clearance_m`` is the bearing (assembled) radial clearance Cb."""

    kind: str
    radius_m: float
    length_m: float
    clearance_m: float
    pads: tuple[Pad, ...]
    pad_thickness_m: float = 0.0
    pitching: bool = False

    @property
    def n_pads(self) -> int:
        return len(self.pads)


def film_profile(pad: Pad, bearing_clearance: float, theta: np.ndarray) -> np.ndarray:
    """Film thickness h0 of the centred journal and untilted pad [m]."""
    cp = pad.pad_clearance_m
    return cp - (cp - bearing_clearance) * np.cos(theta - pad.pivot_rad)


def film_sensitivities(pad: Pad, theta: np.ndarray, z: np.ndarray) -> np.ndarray:
    """dh/dq_k at the points (theta, z), shape (n_points, 6), ordered as ``COORDS``."""
    c, s = np.cos(theta), np.sin(theta)
    rel = theta - pad.pivot_rad
    g = np.empty((theta.size, len(COORDS)))
    g[:, 0] = -c
    g[:, 1] = -s
    g[:, 2] = z * s
    g[:, 3] = -z * c
    g[:, 4] = -pad.pivot_radius_m * np.sin(rel)
    g[:, 5] = z * np.cos(rel)
    return g


def pivot_angles(n_pads: int, load_on: str, load_angle_rad: float = -np.pi / 2) -> np.ndarray:
    """Equally spaced pivots with one on the load line ("pivot") or two astride it ("between")."""
    pitch = 2 * np.pi / n_pads
    first = load_angle_rad if load_on == "pivot" else load_angle_rad + pitch / 2
    return first + pitch * np.arange(n_pads)


def build_geometry(
    kind: str,
    radius: float,
    length: float,
    clearance: float,
    *,
    n_pads: int = 1,
    pad_clearance: float | None = None,
    pad_arc: float = 2 * np.pi,
    pivot_offset: float = 0.5,
    pivots: np.ndarray | None = None,
    load_on: str = "pivot",
    pad_thickness: float = 0.0,
    pitching: bool = False,
    groove: float | None = np.pi / 2,
) -> BearingGeometry:
    """Assemble a bearing of ``kind`` "plain", "fixed_pad" or "tilting_pad" (SI, radians).

    A plain bearing is one 360-degree film: fed by a zero-width axial groove at angle
    ``groove`` (held at sump pressure), or, with ``groove=None``, periodic and fed only from
    its sides. Validation of ranges is the config layer's job; this function trusts its
    arguments.
    """
    if kind == "plain":
        lead = 0.0 if groove is None else groove
        pad = Pad(lead, 2 * np.pi, 0.0, clearance, False, radius + clearance,
                  periodic=groove is None)
        return BearingGeometry(kind, radius, length, clearance, (pad,))
    cp = clearance if pad_clearance is None else pad_clearance
    if pivots is None:
        pivots = pivot_angles(n_pads, load_on)
    tilting = kind == "tilting_pad"
    rp = radius + clearance + pad_thickness
    pads = tuple(
        Pad(float(a - pivot_offset * pad_arc), pad_arc, float(a), cp, tilting, rp) for a in pivots
    )
    return BearingGeometry(kind, radius, length, clearance, pads, pad_thickness, pitching and tilting)
