"""Bridges to ROSS (ross-rotordynamics, optional): our rotor as a ROSS rotor, and our bearing
coefficients vs speed as a ROSS ``BearingElement`` (ROSS interpolates them in speed).

ROSS is not a dependency: ``pip install ross-rotordynamics "plotly<6"`` (ROSS 2.3 imports
``scattermapbox``, which plotly 6 removed). Units SI on both sides.
"""

from __future__ import annotations

import numpy as np

from .fe_rotor import Rotor
from .rotordynamics import LinearBearing


def to_ross_bearing(bearing: LinearBearing, speeds_rad_s, tag: str | None = None):
    """ROSS ``BearingElement`` at our node with K, C of ``bearing`` at each speed."""
    import ross as rs

    speeds = np.asarray(speeds_rad_s, float)
    K, C = zip(*(bearing.coefficients(w) for w in speeds))
    K, C = np.array(K), np.array(C)
    return rs.BearingElement(
        n=bearing.node, kxx=K[:, 0, 0], kxy=K[:, 0, 1], kyx=K[:, 1, 0], kyy=K[:, 1, 1],
        cxx=C[:, 0, 0], cxy=C[:, 0, 1], cyx=C[:, 1, 0], cyy=C[:, 1, 1], frequency=speeds,
        tag=tag)


def to_ross_rotor(rotor: Rotor, bearings: list, speeds_rad_s=None):
    """The same shaft, disks and bearings as a ROSS ``Rotor`` (bearings: ``LinearBearing``,
    exported over ``speeds_rad_s``, default a single speed 0)."""
    import ross as rs

    speeds = [0.0] if speeds_rad_s is None else speeds_rad_s
    shaft = [rs.ShaftElement(L=e.length_m, idl=e.inner_diameter_m, odl=e.outer_diameter_m,
                             material=rs.Material(name=f"m{k}", rho=e.material.density_kg_m3,
                                                  E=e.material.E_Pa, Poisson=e.material.poisson),
                             shear_effects=e.shear, rotary_inertia=True, gyroscopic=True)
             for k, e in enumerate(rotor.elements)]
    disks = [rs.DiskElement(n=d.node, m=d.mass_kg, Id=d.transverse_inertia_kg_m2,
                            Ip=d.polar_inertia_kg_m2) for d in rotor.disks]
    brg = [to_ross_bearing(b, speeds if len(speeds) > 1 else [0.0, 1.0]) for b in bearings]
    return rs.Rotor(shaft, disks, brg)
