"""Mesh convergence of a starved bearing: the Step-1 GEJB200M-05 on its sumps at 600 rad/s,
600 N, 50 C, with drained sumps (0.2 MPa supply) and flooded ones (0.5 MPa), on 30 x 12,
60 x 24 and 120 x 48 cells per pad; and one starved pad (inlet oil fraction 0.8, fixed
position) on 15 x 6 to 120 x 48 cells with its observed order of convergence; and that pad's
Kyy = dF_y/dy across the oil fraction at which the starved front reaches the leading edge.

    python benchmarks/starved_mesh.py

Prints Kxx, Kyy [N/m], Cxx [N s/m], eccentricity ratio, supply flow [l/min] and the sumps'
oil fractions per mesh, each K relative to the finest mesh.
"""

import copy
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from tpjb.fullmodel import make_case, solve_static  # noqa: E402
from tpjb.fullmodel.film.geometry import build_geometry  # noqa: E402
from tpjb.fullmodel.film.reynolds import FilmConditions, PadFilm, PadGrid  # noqa: E402
from tpjb.fullmodel.validation.flow_rates import STEP1_CASE  # noqa: E402

MESHES = ((30, 12), (60, 24), (120, 48))


def step1(p_MPa, mesh):
    d = copy.deepcopy(STEP1_CASE)
    d["operating"].update(speed_rpm=600.0 * 30.0 / np.pi, load_N=[0.0, -600.0], temperature_C=50.0)
    d["supply"]["supply_pressure_Pa"] = p_MPa * 1e6
    d["solver"] = {"n_theta": mesh[0], "n_z": mesh[1]}
    return solve_static(make_case(d))


def main():
    for p in (0.2, 0.5):
        rs = [step1(p, m) for m in MESHES]
        K1 = np.array(rs[-1].stiffness_N_m)
        print(f"Step-1 bearing, 600 rad/s, 600 N, supply {p} MPa")
        for m, r in zip(MESHES, rs):
            K = np.array(r.stiffness_N_m)
            print(f"  {m[0]:3d} x {m[1]:2d}: Kxx {K[0, 0]:.4g} ({K[0, 0] / K1[0, 0] - 1:+.1%})  "
                  f"Kyy {K[1, 1]:.4g} ({K[1, 1] / K1[1, 1] - 1:+.1%})  "
                  f"Cxx {r.damping_N_s_m[0][0]:.4g}  e {r.eccentricity_ratio:.4f}  "
                  f"flow {r.supply_flow_m3_s * 6e4:.2f} l/min  "
                  f"sump oil fraction {np.round(r.sump_oil_fraction, 3).tolist()}")
    geo = build_geometry("tilting_pad", 0.07, 0.056, 7e-5, n_pads=5, pad_clearance=7e-5 / 0.56,
                         pad_arc=np.radians(56.3), pad_thickness=0.019)
    q = np.array([0.0, -3e-5, 0, 0, 4e-4, 0])
    print("One test-rig pad at a fixed position, inlet oil fraction 0.8")
    F = []
    for n in (1, 2, 4, 8):
        film = PadFilm(PadGrid(geo.pads[0], 0.07, 0.056, 7e-5, 15 * n, 6 * n),
                       FilmConditions(0.02, 800.0))
        s = film.solve(q, edges=(0.0, 0.0, 0.8))
        F.append(s.generalized_force[1])
        print(f"  {15 * n:3d} x {6 * n:2d}: load {F[-1]:.2f} N, inflow {s.flow_in_m3_s * 6e4:.4f} l/min")
    print(f"  observed order {np.log2((F[0] - F[1]) / (F[1] - F[2])):.2f}, "
          f"{np.log2((F[1] - F[2]) / (F[2] - F[3])):.2f}")
    print("The same pad: Kyy [N/m] (fraction of starved leading faces) as the front reaches the "
          "leading edge")
    films = [PadFilm(PadGrid(geo.pads[0], 0.07, 0.056, 7e-5, 30 * n, 12 * n),
                     FilmConditions(0.02, 800.0)) for n in (1, 2, 4)]
    for th in (0.70, 0.72, 0.73, 0.735, 0.74, 0.745, 0.75, 0.78):
        row = []
        for film in films:
            s = film.solve(q, edges=(0.0, 0.0, th))
            lead = film.grid.kind == 1
            row.append(f"{film.tangent(s, forces_only=True)[1, 1]:.4g} "
                       f"({s.starved_faces[lead].mean():.2f})")
        print(f"  theta_in {th:.3f}: " + "  ".join(
            f"{30 * n} x {12 * n}: {r}" for n, r in zip((1, 2, 4), row)))


if __name__ == "__main__":
    main()
