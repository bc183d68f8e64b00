"""Reports of a network optimum: the text table (objective, the start's violations, the
variables, the active constraints, the full-model verification) and its figure. Flows in
l/min, pressures in bar, temperatures in degC as the plant file states them."""

from __future__ import annotations

from tpjb.training.runner import COEFFICIENTS

# outputs compared as relative errors in a full-model verification (K and C: of the direct term)
RELATIVE = ("supply_flow_m3_s", "power_loss_W", "eccentricity_ratio", "min_film_thickness_m")


def format_optimum(res, verbose=False) -> str:
    """The optimisation result as text: objective, the constraints the start breaks (why the
    objective may have to rise), variables, the active constraints (with ``verbose`` the
    inactive ones too), re-solve."""
    lines = [f"IPOPT {res.ipopt_status} in {res.iterations} iterations ({res.solve_time_s:.3f} s, "
             f"build {res.build_time_s:.3f} s) over cases {', '.join(res.cases)}",
             f"  objective ({res.objective}, mean over cases): {res.objective_start:.4f} -> "
             f"{res.objective_optimum:.4f} {res.objective_unit}"]
    if res.start_violations:
        lines.append(f"  the start breaks {len(res.start_violations)} constraint(s), which the "
                     "optimum meets:")
        lines += [f"    {v['name']:52s} value {v['value']:.6g} {v['unit']}, violated by "
                  f"{v['violation']:.3g} {v['unit']}" for v in res.start_violations]
    else:
        lines.append("  the start meets every constraint")
    for k, v in res.variables.items():
        lines.append(f"  {k:32s} {v['start']:.6g} -> {v['optimum']:.6g}   [{v['low']:g}, {v['high']:g}]")
    active = set(res.active)
    bounds = [a for a in res.active if a not in {c["name"] for c in res.constraints}]
    lines.append(f"  active at the optimum: {len(active) - len(bounds)} of {len(res.constraints)} "
                 f"constraints, {len(bounds)} of the variables' bounds")
    shown = [c for c in res.constraints if verbose or c["name"] in active]
    for c in shown:
        tag = "" if c["name"] in active else "  (inactive)"
        lines.append(f"    {c['name']:52s} value {c['value']:.6g} {c['unit']}, slack {c['slack']:.3g}, "
                     f"multiplier {c['multiplier']:.3g}{tag}")
    lines += [f"    {b}" for b in bounds]
    if not verbose and len(shown) < len(res.constraints):
        lines.append(f"  {len(res.constraints) - len(shown)} inactive constraints not listed "
                     "(--verbose lists them; --json has them all)")
    ver = res.verification
    lines.append(f"  re-solved at the optimum by the rootfinder: max state difference "
                 f"{ver['max_state_difference_scaled']:.1e} (scaled), max constraint violation "
                 f"{ver['max_constraint_violation']:.1e}")
    lines += [f"  warning: {w}" for w in ver.get("warnings", [])]
    val = res.validity
    if val.get("surrogate_bearings"):
        m = val["min_sump_pressure_fraction"]
        lines.append("  validity: " + (f"every sump >= {100 * m:g} % of its supply pressure"
                                       if m > 0 else "no sump margin")
                     + ("; surrogate inputs inside their training box" if val["inside_box"]
                        else "; surrogates may extrapolate outside their box")
                     + (f"; RELAXED: {', '.join(val['relaxed'])}" if val["relaxed"] else "")
                     + (f"; NOT APPLIED ({'; '.join(val['unconstrained'])})"
                        if val["unconstrained"] else ""))
    if res.full_model is not None:
        lines.append(format_verification(res.full_model))
    elif val.get("surrogate_bearings"):
        lines.append("  NOT CONFIRMED by the full model (--no-verify): the surrogates' optimum "
                     "is unchecked")
    return "\n".join(lines)


def plot_optimum(res, net, out_dir):
    """``network_optimum.png``: design variables (start, optimum) and bearing flows per case."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from tpjb.io import check_output_dir, save_figure

    out = check_output_dir(out_dir, "plot")
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.5))
    names = list(res.variables)
    x = np.arange(len(names))
    rel = lambda key: [res.variables[k][key] / res.variables[k]["high"] for k in names]  # noqa: E731
    ax[0].bar(x - 0.2, rel("start"), 0.4, label="start")
    ax[0].bar(x + 0.2, rel("optimum"), 0.4, label="optimum")
    ax[0].set_xticks(x, names, rotation=60, ha="right", fontsize=7)
    ax[0].set_ylabel("value / upper bound")
    bearings = [b.name for b in net.bearings]
    xb = np.arange(len(bearings))
    for i, r in enumerate(res.steady):
        ax[1].bar(xb + (i - len(res.steady) / 2 + 0.5) * 0.8 / len(res.steady),
                  [r.values[f"{b}.flow_l_min"] for b in bearings], 0.8 / len(res.steady), label=r.case)
    for j, b in enumerate(net.bearings):
        ax[1].hlines(b.element.min_flow_l_min, j - 0.45, j + 0.45, color="k", lw=1,
                     label="minimum flow" if j == 0 else None)
    ax[1].set_xticks(xb, bearings, rotation=60, ha="right", fontsize=7)
    ax[1].set_ylabel("bearing flow at the optimum [l/min]")
    # the legends above the axes: bars at their bound (value / upper bound = 1, flows on
    # their minimum) reach the top, where a legend inside would cover them
    for a in ax:
        a.legend(loc="lower left", bbox_to_anchor=(0.0, 1.01), ncol=3, fontsize=7, frameon=False)
    fig.tight_layout()
    return save_figure(fig, out / "network_optimum.png", "plot", dpi=120)


def format_verification(v: dict) -> str:
    """The verification as a table: per case and bearing, both models and the errors."""
    tol = v["tolerances"]
    lines = [f"full-model verification ({v['runs']} runs, {v['wall_s']:.1f} s; tolerances: flow "
             f"{100 * tol['flow']:g} %, K and C {100 * tol['coefficients']:g} % of the direct "
             f"term, minimum film {100 * tol.get('film', 0.02):g} %, pad temperature "
             f"{tol.get('pad_temperature_K', 1.0):g} K, drain temperature "
             f"{tol.get('outlet_temperature_K', 0.5):g} K, sumps >= "
             f"{100 * v['min_sump_pressure_fraction']:g} % of supply)"]
    if not v["surrogate_bearings"]:
        return ("full-model verification: no surrogate bearing (ideal-orifice bearings are "
                "their own model): nothing to verify")
    if not v["cases"]:
        lines += [f"  FAIL: {msg}" for msg in v["failures"]]
    for case, bearings in v["cases"].items():
        for name, e in bearings.items():
            pt = e["point"]
            lines.append(f"  {name} [{case}]: " + ", ".join(f"{k} {x:.6g}" for k, x in pt.items()))
            s, f, err = e["surrogate"], e["full_model"], e["errors"]
            for k in RELATIVE + ("max_pad_temperature_C", "drain_temperature_C") + COEFFICIENTS:
                if k in err:
                    unit = "K" if k.endswith("_C") else "%"
                    val = err[k] if unit == "K" else 100 * err[k]
                    lines.append(f"    {k:24s} surrogate {s[k]:12.6g}  full {f[k]:12.6g}  "
                                 f"error {val:+7.2f} {unit}")
            for k, limit in e.get("limits", {}).items():
                sense, scale, unit = ("<=", 1.0, "C") if k.startswith("max") else (">=", 1e6, "um")
                lines.append(f"    limit {k:18s} {sense} {scale * limit:g} {unit}: full model "
                             f"{scale * f[k]:.6g} {unit}")
            if "sump_fractions" in f:
                lines.append("    sumps [% of supply]     surrogate " + " ".join(
                    f"{100 * x:5.2f}" for x in s.get("sump_fractions", [])) + "   full " + " ".join(
                    f"{100 * x:5.2f}" for x in f["sump_fractions"]))
            for msg in e["failures"]:
                lines.append(f"    FAIL: {msg}")
    lines.append("  confirmed by the full model" if v["passed"] else
                 f"  NOT confirmed by the full model: {len(v['failures'])} failure(s)")
    return "\n".join(lines)
