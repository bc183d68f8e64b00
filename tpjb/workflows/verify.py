"""Full-model verification of a network optimum.

A surrogate optimum is an answer only once the full bearing model agrees with it. For every
optimised case and every surrogate bearing that names its full-model case (``case = FILE``
in its ``[[bearing]]`` table), the full model (``fullmodel.static``) is solved at the
bearing's operating point at the optimum: the case's speed and load, and the supply pressure
(gauge, above the drain) and temperature of the network's steady state. Its answers are set
beside the surrogate's:

* supply flow, power loss, eccentricity ratio, maximum pad temperature (where thermal):
  relative error, surrogate over full model minus one;
* K [N/m] and C [N s/m]: each entry's error relative to the larger direct coefficient of
  its matrix (a cross term is small, so its own size is no yardstick);
* each sump's pressure as a fraction of the supply pressure, in both models.

The optimum is confirmed when, at every point, the flow agrees within ``flow`` (2 %), every
K and C within ``coefficients`` (5 %) and every full-model sump holds at least the margin
(``[optimise] min_sump_pressure_fraction``); a drained sump fails even where a plant relaxed
the margin to zero. A full model that does not converge is a
failure too. Bearings of one full-model case at one operating point share a run; each run costs about a
second (the Step-1 isothermal case).
"""

from __future__ import annotations

import copy
import time

import numpy as np

from tpjb.errors import ConfigError, ConvergenceError
from tpjb.schema import read_toml
from tpjb.training.runner import COEFFICIENTS

from tpjb.surrogates.network.components import SurrogateBearing
from tpjb.surrogates.network.report import RELATIVE

# flow and film relative, K and C of the direct term, temperatures in K
TOLERANCES = {"flow": 0.02, "coefficients": 0.05, "film": 0.02, "pad_temperature_K": 1.0,
              "outlet_temperature_K": 0.5}
TEMPERATURES = {"max_pad_temperature_C": "pad_temperature_K",
                "drain_temperature_C": "outlet_temperature_K"}


def verify_optimum(net, result, tolerances=None, progress=None) -> dict:
    """Re-solve every surrogate bearing of ``result`` (an ``OptimisationResult``) with the full
    model; the comparison dict (``passed``, ``failures``, per case and bearing the point, both
    models' values and the errors). ``progress(msg)`` is told of each run."""
    from tpjb.training.space import apply_parameter

    tol = {**TOLERANCES, **result.validity.get("tolerances", {}), **(tolerances or {})}
    margin = result.validity.get("min_sump_pressure_fraction", 0.0)
    limits = result.validity.get("limits", {})
    surrogates = [b for b in net.bearings if isinstance(b.element, SurrogateBearing)]
    missing = [b.name for b in surrogates if b.element.case is None]
    t0 = time.perf_counter()
    if missing:  # nothing to check it against: not confirmed
        return {"passed": False, "failures": [
            f"bearing {n!r} names no full-model case, so the optimum cannot be checked (give its "
            "[[bearing]] case = FILE, the bearing's tpjb case)" for n in missing],
            "tolerances": tol, "surrogate_bearings": [b.name for b in surrogates],
            "min_sump_pressure_fraction": margin, "runs": 0, "wall_s": 0.0, "cases": {}}
    cases, failures, done = {}, [], {}
    for r in result.steady:
        cases[r.case] = {}
        for b in surrogates:
            el = b.element
            point = {k: _input(net, r, b, k) for k in el.function.name_in()}
            key = (el.case, tuple((k, float(f"{v:.10g}")) for k, v in sorted(point.items())))
            if key not in done:  # identical bearings at one operating point: one run
                d = copy.deepcopy(read_toml(el.case, f"bearing {b.name!r}.case"))
                for k, v in point.items():
                    apply_parameter(d, k, float(v))
                if progress:
                    progress(f"full model: bearing {b.name} [{r.case}] at " + ", ".join(
                        f"{k} {v:.6g}" for k, v in point.items()))
                done[key] = _full_model(d)
            entry = _compare(b, r, done[key], point, margin, tol, limits.get(b.name, {}))
            cases[r.case][b.name] = entry
            failures += [f"{b.name} [{r.case}]: {f}" for f in entry["failures"]]
    return {"passed": not failures, "failures": failures, "tolerances": tol,
            "surrogate_bearings": [b.name for b in surrogates],
            "min_sump_pressure_fraction": margin, "runs": len(done),
            "wall_s": time.perf_counter() - t0, "cases": cases}


def _input(net, r, b, k):
    """The value of surrogate input ``k`` of bearing ``b`` in the steady result ``r``: a value
    the network solves for (supply pressure and temperature), a case parameter (speed,
    load) or a ``[bearing.fixed]`` value."""
    if k in b.element.fixed:
        return float(b.element.fixed[k])
    key = f"{b.name}.{k}"
    if key in r.values:
        return float(r.values[key])
    return float(r.p[net.assembly.pnames.index(key)])


def _full_model(case_dict):
    """(case, scalar outputs, wall s) of the full model, or (None, the error line, wall s)."""
    from tpjb.fullmodel.config import make_case
    from tpjb.fullmodel.static import solve_static
    from tpjb.threads import one_blas_thread
    from tpjb.training.runner import scalar_outputs

    t0 = time.perf_counter()
    try:
        case = make_case(case_dict)
        with one_blas_thread():
            return case, scalar_outputs(case, solve_static(case)), time.perf_counter() - t0
    except (ConvergenceError, ConfigError) as e:
        return None, str(e), time.perf_counter() - t0


def _compare(b, r, run, point, margin, tol, limits) -> dict:
    case, full, wall = run
    sur = {k.split(".", 1)[1]: v for k, v in r.values.items() if k.startswith(f"{b.name}.")}
    entry = {"point": point, "surrogate": {}, "full_model": {}, "errors": {}, "failures": [],
             "wall_s": wall}
    if case is None:
        entry["failures"].append(f"the full model gives no answer at this point ({full})")
        return entry
    p_s = point.get("supply_pressure_Pa", case.supply.supply_pressure_Pa if case.supply else None)
    for k in RELATIVE + tuple(TEMPERATURES) + COEFFICIENTS:
        if k in sur and k in full:
            entry["surrogate"][k], entry["full_model"][k] = float(sur[k]), float(full[k])
    for k in RELATIVE:
        if k in entry["full_model"]:
            entry["errors"][k] = entry["surrogate"][k] / entry["full_model"][k] - 1.0
    for k in TEMPERATURES:
        if k in entry["full_model"]:
            entry["errors"][k] = entry["surrogate"][k] - entry["full_model"][k]
    # the bearing's own limits are checked on the full model, whatever the surrogate gives
    entry["limits"] = {k: v for k, v in limits.items() if v is not None and k in full}
    for k in entry["limits"]:
        entry["full_model"].setdefault(k, float(full[k]))
    for m in "KC":
        names = [k for k in COEFFICIENTS if k.startswith(m) and k in entry["full_model"]]
        if not names:
            continue
        ref = max(abs(entry["full_model"][k]) for k in names if k[1] == k[2])
        for k in names:
            entry["errors"][k] = (entry["surrogate"][k] - entry["full_model"][k]) / ref
    if "sump_pressure_Pa" in full and p_s:
        entry["full_model"]["sump_fractions"] = (np.asarray(full["sump_pressure_Pa"], float)
                                                 / p_s).tolist()
        entry["surrogate"]["sump_fractions"] = [
            float(sur[f"sump{i + 1}_fraction"]) for i in range(len(full["sump_pressure_Pa"]))
            if f"sump{i + 1}_fraction" in sur]
    entry["failures"] = _failures(entry, margin, tol)
    return entry


def _failures(entry, margin, tol) -> list:
    out = []
    e = entry["errors"]
    if "supply_flow_m3_s" in e and abs(e["supply_flow_m3_s"]) > tol["flow"]:
        out.append(f"supply flow {100 * e['supply_flow_m3_s']:+.2f} % off the full model "
                   f"(tolerance {100 * tol['flow']:g} %)")
    if "min_film_thickness_m" in e and abs(e["min_film_thickness_m"]) > tol["film"]:
        out.append(f"minimum film {100 * e['min_film_thickness_m']:+.2f} % off the full model "
                   f"(tolerance {100 * tol['film']:g} %)")
    for k, key in TEMPERATURES.items():
        if k in e and abs(e[k]) > tol[key]:
            out.append(f"{k.removesuffix('_C').replace('_', ' ')} {e[k]:+.2f} K off the full "
                       f"model (tolerance {tol[key]:g} K)")
    full, lim = entry["full_model"], entry.get("limits", {})
    if "max_pad_temperature_C" in lim and full["max_pad_temperature_C"] > lim["max_pad_temperature_C"]:
        out.append(f"pad temperature {full['max_pad_temperature_C']:.2f} C in the full model, "
                   f"above the bearing's limit {lim['max_pad_temperature_C']:g} C")
    if "min_film_thickness_m" in lim and full["min_film_thickness_m"] < lim["min_film_thickness_m"]:
        out.append(f"minimum film {1e6 * full['min_film_thickness_m']:.2f} um in the full model, "
                   f"below the bearing's limit {1e6 * lim['min_film_thickness_m']:g} um")
    bad = [k for k in COEFFICIENTS if k in e and abs(e[k]) > tol["coefficients"]]
    if bad:
        worst = max(bad, key=lambda k: abs(e[k]))
        out.append(f"{len(bad)} K/C entries beyond {100 * tol['coefficients']:g} % (worst "
                   f"{worst} {100 * e[worst]:+.1f} %)")
    for i, f in enumerate(entry["full_model"].get("sump_fractions", [])):
        if f <= 0.0:  # whatever the margin: a starved pad, where no surrogate claims K and C
            out.append(f"sump {i + 1} drained in the full model (its pad starves)")
        elif f < margin:
            out.append(f"sump {i + 1} at {100 * f:.2f} % of the supply pressure in the full "
                       f"model, below the {100 * margin:g} % margin")
    return out
