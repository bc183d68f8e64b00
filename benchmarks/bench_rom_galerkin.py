"""POD-Galerkin pad film against the full JFO finite-volume solve: force error and time.

Case: the bottom pad of the five-pad test-rig bearing (R 70 mm, L 56 mm, Cb 124 um, pad
clearance 194 um, 56.3 deg arcs), 0.02 Pa s, 8000 rpm, flooded sumps at 0 Pa gauge, JFO.
Training: 60 Latin-hypercube points of ``default_box`` (x within +-0.3 Cb, y in
[-0.6, -0.1] Cb, tilt 0.1..0.6 mrad); test: 50 held-out points of another seed.
For k = 5, 10, 20 modes it prints the relative generalised-force error (median, max; see
``rom.galerkin.force_error``) and the time per solve, the cost split of one reduced solve,
and the non-intrusive RBF interpolation (q -> 6 forces) on the same training set. Meshes:
30 x 12 (the default) and finer ones, to show where the reduced model starts to pay.
One thread. Run: python benchmarks/bench_rom_galerkin.py [--meshes 30x12,120x48]
"""

import argparse
import os
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np

from tpjb.fullmodel.film.geometry import build_geometry
from tpjb.fullmodel.film.reynolds import FilmConditions, PadFilm, PadGrid
from tpjb.rom.galerkin import GalerkinROM, default_box, force_error, rbf_forces, sample_box

CB = 1.24e-4
MODES = (5, 10, 20)


def per_call(fn, points, repeat):
    """Best-of-repeat mean time [s] of fn over the points, and its last results."""
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = [fn(p) for p in points]
        best = min(best, (time.perf_counter() - t0) / len(points))
    return best, np.array(out)


def cost_split(rom, q, k, repeat=200):
    """Time [s] of the pieces of one reduced solve: O(n) assembly and projection versus the
    mesh-independent affine sum and the k x k solve."""
    V = rom.modes[:, :k]
    M = rom.full_film_system(q)[0]
    A, b = rom.reduced_system(q, k, "affine")
    pieces = {
        "assemble M(q), R0(q) [O(n)]": lambda: rom.full_film_system(q),
        "project V^T M V [O(n k)]": lambda: V.T @ (M @ V),
        "affine sum of monomials [O(k^2)]": lambda: rom.reduced_system(q, k, "affine"),
        "k x k solve": lambda: np.linalg.solve(A, b),
        "reconstruct + forces [O(n k)]": lambda: rom._force_map @ np.maximum(V @ np.linalg.solve(A, b), 0),
    }
    out = {}
    for name, fn in pieces.items():
        t0 = time.perf_counter()
        for _ in range(repeat):
            fn()
        out[name] = (time.perf_counter() - t0) / repeat
    return out


def run_mesh(n_theta, n_z, repeat):
    geo = build_geometry("tilting_pad", 0.07, 0.056, CB, n_pads=5, pad_clearance=1.94e-4,
                         pad_arc=np.radians(56.3), pad_thickness=0.019)
    grid = PadGrid(geo.pads[0], 0.07, 0.056, CB, n_theta, n_z)
    film = PadFilm(grid, FilmConditions(0.02, 8000 * np.pi / 30))
    box = default_box(CB)
    t0 = time.perf_counter()
    rom = GalerkinROM.train(film, box, n_train=60, seed=0)
    t_train = time.perf_counter() - t0
    q_test = sample_box(box, 50, seed=123)
    t_full, ref = per_call(lambda q: film.solve(q).generalized_force, q_test, repeat)
    print(f"\n== mesh {n_theta} x {n_z} ({grid.n} cells); training 60 full solves + SVD "
          f"{t_train:.2f} s")
    print(f"full JFO solve: {t_full * 1e3:.3f} ms per q")
    print(f"{'model':34s} {'median err':>10s} {'max err':>10s} {'ms/solve':>9s} {'speed-up':>8s}")
    rows = {}
    for k in MODES:
        rom._affine_terms(k)  # offline: the per-monomial reduced matrices
        for cav in ("active_set", "clip"):
            t, Q = per_call(lambda q, k=k, cav=cav: rom.forces(q, k, cav), q_test, repeat)
            e = force_error(Q, ref, grid)
            rows[(k, cav)] = (np.median(e), e.max(), t)
            print(f"{f'Galerkin k={k:2d} {cav}':34s} {np.median(e):10.2e} {e.max():10.2e} "
                  f"{t * 1e3:9.3f} {t_full / t:8.1f}")
    rbf = rbf_forces(rom.q_train, rom.forces_train, box)
    t, Q = per_call(lambda q: rbf(q)[0], q_test, repeat)
    e = force_error(Q, ref, grid)
    print(f"{'RBF q -> forces (60 points)':34s} {np.median(e):10.2e} {e.max():10.2e} "
          f"{t * 1e3:9.3f} {t_full / t:8.1f}")
    sweeps = np.mean([rom.solve(q, 10).sweeps for q in q_test])
    print(f"cost split of one reduced solve, k = 10 (active set: {sweeps:.1f} sweeps on average, "
          "each one projection of the assembled operator):")
    for name, t in cost_split(rom, q_test[0], 10).items():
        print(f"  {name:34s} {t * 1e3:8.4f} ms")
    return t_full, rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--meshes", default="30x12,60x24,120x48")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    for mesh in args.meshes.split(","):
        nt, nz = (int(v) for v in mesh.split("x"))
        t_full, rows = run_mesh(nt, nz, args.repeat)
        med, mx, t = rows[(10, "active_set")]
        verdict = f"{t_full / t:.1f} x faster" if t < t_full else f"{t / t_full:.1f} x slower"
        print(f"verdict {mesh}: the full pad solve takes {t_full * 1e3:.2f} ms; the Galerkin "
              f"solve (k = 10, reduced active set) {t * 1e3:.2f} ms ({verdict}); its cost is the "
              f"O(n) assembly and projection repeated every active-set sweep; forces within "
              f"{mx * 100:.3f} % (median {med * 100:.4f} %) of JFO")


if __name__ == "__main__":
    main()
