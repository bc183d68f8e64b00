"""Print the isothermal solver's validation figures (the numbers the tests assert).

Run: python benchmarks/validate_isothermal.py   (about 20 s)
"""

import copy

import numpy as np

from tpjb.fullmodel import make_case, solve_at_position, solve_static
from tpjb.fullmodel.film.geometry import build_geometry
from tpjb.fullmodel.film.reynolds import FilmConditions, PadFilm, PadGrid
from tpjb.fullmodel.validation import analytic

R, C, MU, RPM = 0.05, 5e-5, 0.02, 3000.0
OM = RPM * np.pi / 30
RIG = {"bearing": {"kind": "tilting_pad", "n_pads": 5, "journal_radius_m": 0.070,
                   "length_m": 0.056, "bearing_clearance_m": 7.0e-5, "preload": 0.44,
                   "pad_arc_deg": 56.3, "pivot_offset": 0.5, "load_on": "pivot",
                   "pad_thickness_m": 0.019},
       "lubricant": {"nu40_cSt": 43.8, "nu100_cSt": 7.0, "density_kg_m3": 856.0},
       "operating": {"speed_rpm": 8000.0, "load_N": [0.0, -2200.0], "temperature_C": 50.0}}


def with_(d, **sections):
    d = copy.deepcopy(d)
    for s, kv in sections.items():
        d.setdefault(s, {}).update(kv)
    return d


def short_bearing():
    print("Short bearing, L/D = 0.1, Swift-Stieber, mesh 240 x 20 (relative errors vs Ocvirk)")
    L = 0.1 * 2 * R
    for eps in (0.2, 0.4, 0.6, 0.8):
        kw = dict(radius=R, length=L, clearance=C, viscosity=MU, omega=OM)
        W, att = analytic.short_bearing_load(eps, **kw)
        ref = analytic.short_bearing_coefficients(eps, **kw)
        d = {"bearing": {"kind": "plain", "journal_radius_m": R, "length_m": L,
                         "bearing_clearance_m": C, "feed": "sides"},
             "lubricant": {"viscosity_Pa_s": MU, "density_kg_m3": 870.0},
             "operating": {"speed_rpm": RPM, "load_N": [0.0, -W]},
             "solver": {"cavitation": "reynolds", "n_theta": 240, "n_z": 20, "min_film_m": 0.0}}
        r = solve_static(make_case(d))
        a = solve_at_position(make_case(with_(d, operating={"load_N": [0.0, 0.0]})), ref.position_m)
        dk = np.abs(np.array(r.stiffness_N_m) / ref.stiffness_N_m - 1).max()
        dc = np.abs(np.array(r.damping_N_s_m) / ref.damping_N_s_m - 1).max()
        print(f"  eps {eps}: eccentricity {r.eccentricity_ratio / eps - 1:+.4f}, attitude "
              f"{r.attitude_angle_deg / att - 1:+.4f}, load at the Ocvirk position "
              f"{np.hypot(*a.load_N) / W - 1:+.4f}, max |K err| {dk:.4f}, max |C err| {dc:.4f}")


def long_bearing():
    print("Long bearing, half-Sommerfeld, mesh 120 x 200 (force error vs the closed form)")
    for LD in (20, 50, 100):
        L = LD * 2 * R
        geo = build_geometry("plain", R, L, C, groove=None)
        film = PadFilm(PadGrid(geo.pads[0], R, L, C, 120, 200),
                       FilmConditions(MU, OM, cavitation="half_sommerfeld"))
        errs = []
        for eps in (0.2, 0.5, 0.8):
            q = np.array([0.0, -eps * C, 0, 0, 0, 0])
            F = film.solve(q).generalized_force[:2]
            Fr = np.array(analytic.long_bearing_force(0.0, -eps * C, radius=R, length=L,
                                                      clearance=C, viscosity=MU, omega=OM))
            errs.append(np.linalg.norm(F - Fr) / np.linalg.norm(Fr))
        print(f"  L/D {LD:3d}: |F - F_long|/|F_long| at eps 0.2/0.5/0.8 = "
              + " / ".join(f"{e:.4f}" for e in errs))


def rig():
    pos = (0.0, -0.3 * 7e-5)
    coarse = solve_at_position(make_case(RIG), pos)
    fine = solve_at_position(make_case(with_(RIG, solver={"n_theta": 120, "n_z": 48})), pos)
    print(f"Mesh: test-rig load at eps 0.3, default 30 x 12 vs 120 x 48: "
          f"{np.hypot(*coarse.load_N) / np.hypot(*fine.load_N) - 1:+.5f}")
    lobed = with_(RIG, bearing={"kind": "fixed_pad", "n_pads": 3, "pad_arc_deg": 100.0,
                                "preload": 0.5, "load_on": "between"})
    r = solve_static(make_case(lobed))
    imb = max(abs(s.mass_imbalance_m3_s) / s.flow_in_m3_s for s in r.equilibrium.films)
    cav = sum(int((~s.full).sum()) for s in r.equilibrium.films)
    print(f"Mass (JFO, 3-lobe bearing, {cav} cavitated cells): max |net flow|/Q_in per pad = {imb:.1e}")
    r = solve_static(make_case(with_(RIG, bearing={"load_on": "between"})))
    K = np.array(r.stiffness_N_m)
    print(f"Symmetry (LBP, vertical load): x = {r.journal_position_m[0]:.1e} m, "
          f"max |Kxy, Kyx| / min(Kxx, Kyy) = {max(abs(K[0, 1]), abs(K[1, 0])) / min(K[0, 0], K[1, 1]):.2e}")


if __name__ == "__main__":
    short_bearing()
    long_bearing()
    rig()
