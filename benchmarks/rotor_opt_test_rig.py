"""Rotor-bearing optimisation of the seed test rig on surrogate bearings (heuristic laws or RBF), checked against
the full bearing model.

    python benchmarks/rotor_opt_test_rig.py [--store DIR] [--samples 256] [--workers 2]
                                            [--surrogate laws|rbf] [--physics isothermal|tehd]

Builds (or reuses) a Sobol training store over ``examples/test_rig_geometry_space.toml``,
fits the bearing surrogate (default: the heuristic K, C laws of ``surrogates.laws``, degree 3;
or the RBF ``ReducedBearing``), and on ``examples/test_rig_rotor.toml`` (W1) optimises the
geometry of both bearings (one geometry, each bearing at its own static reaction) twice:
(1) maximise the stability margin, the least log decrement of the modes up to twice the top
speed over 3000-12000 rpm; (2) minimise the peak unbalance response at the response nodes
with the margin held at or above ``--min-log-dec``. Each optimum, and the seed geometry, is
re-solved with the full model. Prints the tables and writes ``log_decrement.png``,
``response.png`` and ``rotor_opt.json`` into ``--out`` (default docs/rotor_opt).

``--physics tehd``: the same on TEHD bearings: the space ``examples/test_rig_tehd_geometry_space.toml``
(the bearing of ``examples/test_rig_tehd.toml``), its file's geometry as the start, every
optimum re-solved with the TEHD full model (``docs/rotor_opt_tehd``). Each optimum's check is
also written as ``full_model`` (passed, failures, tolerances: log decrement within 0.01 of the
full model's, peak response within 5 %), as the network's optimiser reports it.
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tpjb.fullmodel.rotor.config import load_rotor  # noqa: E402
from tpjb.rom.reduced import ReducedBearing  # noqa: E402
from tpjb.rom.regression import RBFInterpolant  # noqa: E402
from tpjb.schema import read_toml  # noqa: E402
from tpjb.surrogates.laws.bearing import BearingLaws  # noqa: E402
from tpjb.surrogates.protocol import training_box  # noqa: E402
from tpjb.surrogates.rotor_opt import COEFFICIENTS, optimise, system_model, verify  # noqa: E402
from tpjb.training.design import append, make_design, to_unit  # noqa: E402
from tpjb.training.runner import run  # noqa: E402
from tpjb.training.space import load_space  # noqa: E402
from tpjb.training.store import Store  # noqa: E402
from tpjb.workflows.refine import merge  # noqa: E402

# the start per physics: Table 6.2 as each bearing file reads it (examples/test_rig_5pad_lop.toml,
# examples/test_rig_tehd.toml), the space, the bearing case the full model checks with
PHYSICS = {"isothermal": ({"clearance_m": 7.0e-5, "preload": 0.44, "L_over_D": 0.4,
                           "pivot_offset": 0.5}, "test_rig_geometry_space.toml", None),
           "tehd": ({"clearance_m": 1.24e-4, "preload": 0.36, "L_over_D": 0.4,
                     "pivot_offset": 0.5}, "test_rig_tehd_geometry_space.toml",
                    "test_rig_tehd.toml")}
TOLERANCES = {"log_decrement": 0.01, "peak_response": 0.05}
UNITS = {"clearance_m": ("um", 1e6), "preload": ("-", 1.0), "L_over_D": ("-", 1.0),
         "pivot_offset": ("-", 1.0)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--store", help="training store folder (kept and reused; default a temp dir)")
    ap.add_argument("--samples", type=int, default=256)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--speeds", type=int, default=10, help="analysis speeds over 3000-12000 rpm")
    ap.add_argument("--min-log-dec", type=float, default=0.15,
                    help="least margin of the response optimisation")
    ap.add_argument("--surrogate", choices=["laws", "rbf"], default="laws")
    ap.add_argument("--physics", choices=list(PHYSICS), default="isothermal")
    ap.add_argument("--max-time", type=float, default=120.0, metavar="S",
                    help="IPOPT's wall-time budget of each optimisation (default 120 s)")
    ap.add_argument("--out", help="default docs/rotor_opt, docs/rotor_opt_tehd with --physics tehd")
    ap.add_argument("--refine", type=int, default=0, metavar="ROUNDS",
                    help="up to ROUNDS refinements: while an optimum is not confirmed, its "
                         "verified operating points (each bearing at each analysis speed) join "
                         "the store, and the surrogate is refitted and the studies rerun")
    a = ap.parse_args(argv)
    SEED, space_file, case_file = PHYSICS[a.physics]
    a.out = a.out or str(ROOT / "docs" / ("rotor_opt" if a.physics == "isothermal"
                                          else "rotor_opt_tehd"))

    tmp = None if a.store else tempfile.TemporaryDirectory()
    store = Store(a.store or tmp.name)
    space = load_space(ROOT / "examples" / space_file)
    t0 = time.perf_counter()
    design = (store.design() if (store.path / "design.json").exists()
              else make_design(space, a.samples, "sobol", seed=0))
    run(design, store, workers=a.workers, progress=False)
    t_store = time.perf_counter() - t0
    system = load_rotor(ROOT / "examples" / "test_rig_rotor.toml")
    cases = system.bearing_cases if case_file is None else _cases_at_the_reactions(
        read_toml(ROOT / "examples" / case_file, "case"), system.bearing_cases)
    for round_ in range(a.refine + 1):
        st = store.status()
        t = time.perf_counter()
        rom = (BearingLaws(degree=3) if a.surrogate == "laws"
               else ReducedBearing(RBFInterpolant(), fields=False)).fit(store)
        t_fit = time.perf_counter() - t
        box = training_box(rom)
        model = system_model(system, rom.to_casadi(list(COEFFICIENTS)), box,
                             speeds_rpm=np.linspace(3000.0, 12000.0, a.speeds))
        print(f"store: {st['ok']} ok, {st['failed']} failed, {t_store:.1f} s ({a.workers} "
              f"workers); {a.surrogate} fit {t_fit:.2f} s; {model.speeds_rad_s.size} speeds, "
              f"{model.n_modes} modes per speed, modes of interest up to "
              f"{model.max_frequency_rad_s:.0f} rad/s")
        studies = {}
        for name, kw in (("stability", {}), ("response", {"min_log_decrement": a.min_log_dec})):
            t = time.perf_counter()
            res = optimise(model, SEED, objective=name, max_time_s=a.max_time, **kw)
            t_opt = time.perf_counter() - t
            t = time.perf_counter()
            ver = verify(model, res.optimum, cases)
            studies[name] = (res, ver, t_opt, time.perf_counter() - t)
        failing = [n for n, (_, v, *_) in studies.items() if not _full_model(v)["passed"]]
        print(f"round {round_}: {len(design)} runs; "
              + ("every optimum confirmed" if not failing else "NOT confirmed: "
                 + ", ".join(f"{n} ({'; '.join(_full_model(studies[n][1])['failures'])})"
                             for n in failing)))
        if not failing or round_ == a.refine:
            break
        new = _refinement_points(model, space, design,
                                 [studies[n][0].optimum for n in failing])
        if not len(new):
            print("refinement: every verified point is already in the store")
            break
        design = append(design, new)
        t = time.perf_counter()
        run(design, store, workers=a.workers, progress=False)
        t_store += time.perf_counter() - t
        print(f"refinement {round_ + 1}: {len(new)} runs at the unconfirmed optima's operating "
              f"points, {time.perf_counter() - t:.1f} s")
    ver0 = verify(model, SEED, cases)

    rows = [("design", "start", *[f"opt ({n})" for n in studies])]
    for k in model.design:
        u, s = UNITS[k]
        rows.append((f"{k} [{u}]", f"{SEED[k] * s:.4g}",
                     *[f"{r.optimum[k] * s:.4g}" for r, *_ in studies.values()]))
    rows.append(("min log dec, surrogate", f"{ver0.surrogate.min_log_decrement:.4f}",
                 *[f"{v.surrogate.min_log_decrement:.4f}" for _, v, *_ in studies.values()]))
    rows.append(("min log dec, full model", f"{ver0.full.min_log_decrement:.4f}",
                 *[f"{v.full.min_log_decrement:.4f}" for _, v, *_ in studies.values()]))
    rows.append(("  difference", f"{ver0.log_decrement_error:+.4f}",
                 *[f"{v.log_decrement_error:+.4f}" for _, v, *_ in studies.values()]))
    rows.append(("peak response [um], surrogate", f"{ver0.surrogate.peak_response_m * 1e6:.4f}",
                 *[f"{v.surrogate.peak_response_m * 1e6:.4f}" for _, v, *_ in studies.values()]))
    rows.append(("peak response [um], full model", f"{ver0.full.peak_response_m * 1e6:.4f}",
                 *[f"{v.full.peak_response_m * 1e6:.4f}" for _, v, *_ in studies.values()]))
    rows.append(("  difference", f"{100 * ver0.peak_response_error:+.2f} %",
                 *[f"{100 * v.peak_response_error:+.2f} %" for _, v, *_ in studies.values()]))
    w = [max(len(r[j]) for r in rows) for j in range(len(rows[0]))]
    for r in rows:
        print("  ".join(c.ljust(w[j]) if j == 0 else c.rjust(w[j]) for j, c in enumerate(r)))
    for name, (res, ver, t_opt, t_ver) in studies.items():
        print(f"{name}: IPOPT {res.status}, {res.iterations} iterations, {t_opt:.1f} s; objective "
              f"{res.start_objective:.4f} -> {res.optimum_objective:.4f}; active bounds: "
              f"{', '.join(res.active_bounds) or 'none'}; active constraints: "
              f"{', '.join(res.active_constraints) or 'none'}; full-model check {t_ver:.1f} s: "
              + ("confirmed" if (fm := _full_model(ver))["passed"]
                 else "NOT confirmed: " + "; ".join(fm["failures"])))
    if a.physics == "tehd":
        _isothermal_optima_in_tehd(model, cases)
    worst = max(np.abs(v.surrogate.min_log_decrement_per_speed
                       - v.full.min_log_decrement_per_speed).max()
                for v in [ver0] + [s[1] for s in studies.values()])
    print(f"largest per-speed log-decrement difference, surrogate vs full model: {worst:.4f}")

    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    _plots(out, model, ver0, studies)
    rpm = (model.speeds_rad_s * 30 / math.pi).tolist()

    def ev(v):
        return {"min_log_decrement_per_speed": v.min_log_decrement_per_speed.tolist(),
                "min_log_decrement": v.min_log_decrement,
                "peak_response_per_speed_m": v.amplitude_m.max(axis=1).tolist(),
                "peak_response_m": v.peak_response_m}

    doc = {"speeds_rpm": rpm, "box": box, "n_samples": store.status()["ok"],
           "refinement_rounds": round_,
           "max_frequency_rad_s": model.max_frequency_rad_s,
           "start": {"design": SEED, "surrogate": ev(ver0.surrogate), "full": ev(ver0.full)},
           "studies": {n: {"optimum": r.optimum, "objective": [r.start_objective, r.optimum_objective],
                           "status": r.status, "iterations": r.iterations,
                           "active_bounds": r.active_bounds,
                           "active_constraints": r.active_constraints,
                           "surrogate": ev(v.surrogate), "full": ev(v.full),
                           "log_decrement_error": v.log_decrement_error,
                           "peak_response_error": v.peak_response_error,
                           "full_model": _full_model(v)}
                       for n, (r, v, *_) in studies.items()}}
    (out / "rotor_opt.json").write_text(json.dumps(doc, indent=1))
    print(f"wrote {out}/log_decrement.png, response.png, rotor_opt.json; "
          f"total {time.perf_counter() - t0:.0f} s")
    if tmp is not None:
        tmp.cleanup()
    return 0


def _isothermal_optima_in_tehd(model, cases):
    """What the physics changes (issue 30 item 5, the rotor half): the optima found on the
    isothermal bearings (docs/rotor_opt/rotor_opt.json, this script without --physics)
    re-solved on the TEHD full model, beside the TEHD optima. The isothermal file reads Table
    6.2's clearance as 70 um, the TEHD one as 124 um (examples/test_rig_tehd.toml says why),
    so an isothermal design is a different bearing here, not only other physics."""
    from tpjb.errors import ConvergenceError

    iso = json.loads((ROOT / "docs" / "rotor_opt" / "rotor_opt.json").read_text())
    for name, study in iso["studies"].items():
        design = study["optimum"]
        shown = ", ".join(f"{k} {v * UNITS[k][1]:.4g} {UNITS[k][0]}" for k, v in design.items())
        try:
            full = verify(model, design, cases).full
        except ConvergenceError as e:
            print(f"isothermal optimum ({name}: {shown}) in the TEHD full model: no solution ({e})")
            continue
        print(f"isothermal optimum ({name}: {shown}) in the TEHD full model: least log decrement "
              f"{full.min_log_decrement:.4f} (isothermal full model "
              f"{study['full']['min_log_decrement']:.4f}), peak response "
              f"{full.peak_response_m * 1e6:.4f} um (isothermal "
              f"{study['full']['peak_response_m'] * 1e6:.4f} um)")


def _refinement_points(model, space, design, optima) -> np.ndarray:
    """The operating points the full-model check solved at each optimum (each bearing's
    fixed inputs at each analysis speed, the optimum's geometry), in the space's order and
    box, without those already in ``design`` (``workflows.refine.merge``)."""
    pts = []
    for opt in optima:
        for b in model.bearings:
            for w in model.speeds_rad_s:
                values = {**b.fixed, **opt, "speed_rpm": w * 30.0 / math.pi}
                pts.append([values[n] for n in space.names])
    pts = np.array(pts)
    for k, p in enumerate(space.parameters):
        pts[:, k] = np.clip(pts[:, k], p.low, p.high)
    keep = merge(to_unit(space, pts, "refine"), design.unit)
    return np.column_stack([np.clip(p.from_unit(keep[:, k]), p.low, p.high)
                            for k, p in enumerate(space.parameters)]) if len(keep) else keep


def _cases_at_the_reactions(case: dict, rotor_cases: list[dict]) -> list[dict]:
    """``case`` for each bearing of the rotor, with that bearing's static load."""
    out = []
    for rc in rotor_cases:
        d = copy.deepcopy(case)
        d["operating"]["load_N"] = list(rc["operating"]["load_N"])
        out.append(d)
    return out


def _full_model(v) -> dict:
    """The full-model check of one optimum, in the network optimiser's shape."""
    failures = []
    if abs(v.log_decrement_error) > TOLERANCES["log_decrement"]:
        failures.append(f"least log decrement {v.log_decrement_error:+.4f} off the full model "
                        f"(tolerance {TOLERANCES['log_decrement']:g})")
    if abs(v.peak_response_error) > TOLERANCES["peak_response"]:
        failures.append(f"peak response {100 * v.peak_response_error:+.2f} % off the full model "
                        f"(tolerance {100 * TOLERANCES['peak_response']:g} %)")
    return {"passed": not failures, "failures": failures, "tolerances": TOLERANCES,
            "surrogate": {"min_log_decrement": v.surrogate.min_log_decrement,
                          "peak_response_m": v.surrogate.peak_response_m},
            "full_model": {"min_log_decrement": v.full.min_log_decrement,
                           "peak_response_m": v.full.peak_response_m}}


def _plots(out, model, ver0, studies):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rpm = model.speeds_rad_s * 30 / math.pi
    cases = [("seed geometry", ver0, "k")] + [(f"optimum ({n})", s[1], c)
                                              for (n, s), c in zip(studies.items(), ("C0", "C3"))]
    for fname, get, label in (
            ("log_decrement.png", lambda e: e.min_log_decrement_per_speed,
             "least log decrement, modes of interest"),
            ("response.png", lambda e: 1e6 * e.amplitude_m.max(axis=1),
             "peak unbalance response [um]")):
        fig, ax = plt.subplots(figsize=(7, 4.5))
        for name, v, c in cases:
            ax.plot(rpm, get(v.surrogate), "-", color=c, label=f"{name}, surrogate")
            ax.plot(rpm, get(v.full), "o", color=c, mfc="none", label=f"{name}, full model")
        ax.set_xlabel("speed [rpm]")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out / fname, dpi=120)
        plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
