"""How good the heuristic laws are: against held-out full-model runs and, for the supply flow,
against the measured Table 6.1 rows next to the full model and the two lumped formulas.

Errors are measured as in ``rom.report``: relative for one-signed outputs, relative to the
sample's larger direct coefficient for cross-coupled K and C, the temperature *rise* over the
supply temperature for temperatures (a law of the rise), and the supply pressure for the
sump pressures (they are near zero when a sump drains). The issue's targets: flow within
2 % of the full model over the whole held-out set, K and C within 5 % over the held-out runs
inside the response surfaces' range (maximum): on sumps, the runs whose sumps all hold
pressure in the full model. The runs with a drained sump are reported apart, and every
error is also stated per regime of the full model's sumps (``REGIMES``): the whole box, every
sump at or above ``SUMP_MARGIN`` of the supply pressure, every sump pressurised, a sump drained.
"""

from __future__ import annotations

import warnings

import numpy as np

from tpjb.errors import ConfigError
from tpjb.fullmodel.validation.flow_rates import (
    STEP1_CASE, STEP1_LOAD_N, flow_axes, temperature_groups, validate_flow_rates,
)
from tpjb.fullmodel.validation.uncertainty import Z95
from tpjb.io import check_output_dir, save_figure
from tpjb.rom.report import CROSS, REGIMES, SUMP_MARGIN, summary

from .bearing import FLOW_STD, BearingLaws

TARGETS = {"supply_flow_m3_s": 0.02, **{f"{m}{a}{b}_{u}": 0.05 for m, u in
                                       (("K", "N_m"), ("C", "N_s_m")) for a in "xy" for b in "xy"}}
def _is_sump_pressure(name) -> bool:
    return name.startswith("sump") and name.endswith("_pressure_Pa")


def _errors(name, pred, X, names, truth) -> np.ndarray:
    if _is_sump_pressure(name):
        t = np.asarray(truth["sump_pressure_Pa"], float)
        t = t.mean(axis=1) if name == "sump_pressure_Pa" else t[:, int(name[4:-12]) - 1]
        return np.abs(pred - t) / X[:, names.index("supply_pressure_Pa")]
    t = np.asarray(truth[name], float)
    if name in CROSS:
        a, b = CROSS[name]
        return np.abs(pred - t) / np.maximum(np.abs(truth[a]), np.abs(truth[b]))
    if name.endswith("_temperature_C"):
        Ts = (X[:, names.index("supply_temperature_C")] if "supply_temperature_C" in names
              else np.nan)
        return np.abs(pred - t) / np.abs(t - Ts)
    return np.abs(pred / t - 1.0)


def held_out(laws: BearingLaws, arrays: dict) -> dict:
    """Per output: median / p95 / max error over a test store's arrays, and the targets."""
    names = list(arrays["names"])
    if names != laws.names_:
        raise ConfigError(f"laws report: the test store varies {names}, the laws {laws.names_}")
    X = arrays["inputs"]
    truth = {k: np.asarray(v, float) for k, v in arrays["outputs"].items()}
    with warnings.catch_warnings():  # drained runs are expected here and reported apart
        warnings.filterwarnings("ignore", "laws.predict: at .* drain a sump")
        pred = laws.predict(X)
    drained = _drained(truth)
    fed = np.ones(len(X), bool) if laws.sumps_ is None else ~drained
    rows, checks, regimes, errs = {}, [], {}, {}
    for k, v in pred.items():
        if k not in truth and not _is_sump_pressure(k):  # e.g. the validity outputs
            continue
        err = errs[k] = _errors(k, v, X, names, truth)
        sel = fed if k in laws.laws_ else slice(None)
        rows[k] = summary(err[sel])
        if k in TARGETS:
            checks.append({"output": k, "bound": TARGETS[k], "max": rows[k]["max"],
                           "met": rows[k]["max"] <= TARGETS[k]})
            if drained is not None and drained.any() and not drained.all():
                regimes[k] = {"pressurised": float(err[~drained].max()),
                              "drained": float(err[drained].max())}
    out = {"n_test": int(len(X)), "n_in_range": int(fed.sum()), "outputs": rows,
           "targets": checks, "predictions": {k: v.tolist() for k, v in pred.items()}}
    if regimes:
        law = np.column_stack([pred[f"sump{i + 1}_pressure_Pa"]
                               for i in range(len(laws.sumps_.draws_))]) <= 0.0
        full = np.asarray(truth["sump_pressure_Pa"], float).reshape(law.shape) <= 0.0
        out["by_sump_state"] = {"n_drained": int(drained.sum()), "max": regimes,
                                "state_right": int(np.all(law == full, axis=1).sum())}
    if drained is not None:
        out["by_regime"] = by_regime(errs, truth, X[:, names.index("supply_pressure_Pa")], laws)
    return out


def by_regime(errs: dict, truth: dict, supply_Pa, laws: BearingLaws) -> dict:
    """Per regime of ``REGIMES`` (by the full model's sump pressures over the supply pressure
    ``supply_Pa`` [Pa]): its size among the held-out runs and each output's errors over it;
    the training runs' share of the pressurised regime, the one the response surfaces are
    fitted on."""
    p = np.asarray(truth["sump_pressure_Pa"], float).reshape(len(supply_Pa), -1)
    m = p.min(axis=1) / supply_Pa
    regions = {}
    for key, (label, test) in REGIMES.items():
        sel = test(m)
        regions[key] = {"label": label, "n": int(sel.sum()), "fraction": float(sel.mean()),
                        "outputs": {k: summary(e[sel]) for k, e in errs.items()} if sel.any()
                        else {}}
    n = laws.provenance_["n_samples"]
    return {"margin": SUMP_MARGIN, "regions": regions,
            "training_pressurised": {"n": laws.n_fed_, "fraction": laws.n_fed_ / n}}


def _drained(truth) -> np.ndarray | None:
    """Runs with at least one sump drained to the cavitation (environment) pressure, where its
    pad runs starved and K, C change steeply with the operating point; None without sumps."""
    if "sump_pressure_Pa" not in truth:
        return None
    p = np.asarray(truth["sump_pressure_Pa"], float)
    return np.any(p.reshape(len(p), -1) <= 0.0, axis=1)


def measured(laws: BearingLaws, rows, validation: dict | None = None, case: dict | None = None,
             case_name: str | None = None) -> dict:
    """Supply-flow law at the measured rows (load: the rig's 981 N) against the measurement,
    the full model (``fullmodel.validation.validate_flow_rates`` on ``case``, default the
    bundled Step-1 case, which must have the supply the laws were fitted on) and the two
    lumped formulas."""
    need = {"speed_rpm", "supply_pressure_Pa", "supply_temperature_C"}
    if laws.flow_ is None or not need <= set(laws.names_) | set(laws.constants_):
        raise ConfigError("laws report --measured: the laws need a flow law over speed, supply "
                          "pressure and supply temperature (a Step-1 store)")
    if validation is None:
        _check_same_supply(laws, case, case_name)
    v = validation or validate_flow_rates(rows, case=case, case_name=case_name)
    pts = {"speed_rpm": np.array([r.speed_rad_s * 30.0 / np.pi for r in rows]),
           "load_N": np.full(len(rows), STEP1_LOAD_N),
           "supply_pressure_Pa": np.array([r.pressure_MPa * 1e6 for r in rows]),
           "supply_temperature_C": np.array([r.temperature_K - 273.15 for r in rows])}
    std = FLOW_STD in laws.outputs_  # the laws of a calibrated case
    law = laws.predict({k: pts[k] for k in laws.names_},
                       ["supply_flow_m3_s"] + [FLOW_STD] * std)
    out = []
    for i, (o, q) in enumerate(zip(v["rows"], law["supply_flow_m3_s"])):
        out.append({k: o[k] for k in ("row", "pressure_MPa", "temperature_K", "speed_rad_s",
                                      "measured_l_min", "model_l_min", "ideal_orifice_l_min",
                                      "ge_formula_l_min")} | {"law_l_min": float(q * 6e4)})
        if std:
            s = float(law[FLOW_STD][i] * 6e4)
            out[-1].update(law_std_l_min=s, law_inside_95=bool(
                abs(o["measured_l_min"] - q * 6e4) <= Z95 * s))
    meas = np.array([o["measured_l_min"] for o in out])
    res = {"rows": out}
    for key in ("law", "model", "ideal_orifice", "ge_formula"):
        e = np.abs(np.array([o[f"{key}_l_min"] for o in out]) / meas - 1.0)
        res[key] = {"mean_abs_rel_error": float(e.mean()), "max_abs_rel_error": float(e.max())}
    lm = np.array([o["law_l_min"] / o["model_l_min"] - 1.0 for o in out])
    res["law_vs_model_max_abs_rel"] = float(np.abs(lm).max())
    if std:
        res["law_interval"] = {"n_inside": sum(o["law_inside_95"] for o in out), "n": len(out),
                               "mean_half_width_rel": float(np.mean(
                                   [Z95 * o["law_std_l_min"] / o["law_l_min"] for o in out]))}
    return res


def _check_same_supply(laws: BearingLaws, case: dict | None, case_name: str | None):
    """The full-model column must be the laws' own bearing: a calibrated store's laws against
    the uncalibrated case (or the reverse) would compare two supplies."""
    from tpjb.fullmodel.config import make_case
    from .bearing import supply_constants

    if case is None:
        case_name, case = "the bundled Step-1 case", STEP1_CASE
    theirs, ours = supply_constants(make_case(case)), laws.constants_["supply"]
    for k in sorted(set(theirs) | set(ours)):
        a, b = ours.get(k), theirs.get(k)
        same = (a == b if not isinstance(a, float) or not isinstance(b, float)
                else abs(a - b) <= 1e-9 * max(abs(a), abs(b)))
        if not same:
            raise ConfigError(f"laws report --measured: the laws were fitted on another supply "
                              f"than {case_name} (supply {k}: {a} in the laws, {b} there); give "
                              "--case the base case of the laws' training space")


def format_report(h: dict | None, m: dict | None) -> str:
    lines = []
    if h is not None:
        lines += [f"Laws against {h['n_test']} held-out full-model runs (error: relative; cross "
                  "K, C relative to the larger direct term; temperatures relative to the rise; "
                  "sump pressures relative to the supply pressure)"]
        if h["n_in_range"] < h["n_test"]:
            lines += [f"  response surfaces (eccentricity .. C) over the {h['n_in_range']} runs "
                      "inside their range: every sump pressurised in the full model"]
        lines += [
                  f"  {'output':24s} {'median':>9s} {'p95':>9s} {'max':>9s}  target"]
        targets = {c["output"]: c for c in h["targets"]}
        for k, r in h["outputs"].items():
            c = targets.get(k)
            t = "" if c is None else f"  max <= {100 * c['bound']:.0f} %: " + (
                "met" if c["met"] else "NOT MET")
            lines.append(f"  {k:24s} {100 * r['median']:8.3f}% {100 * r['p95']:8.3f}% "
                         f"{100 * r['max']:8.3f}%{t}")
        if "by_sump_state" in h:
            b = h["by_sump_state"]
            n = b["n_drained"]
            lines += [f"  max error by sump state: every sump pressurised ({h['n_test'] - n} runs)"
                      f" / a sump drained, its pad starved ({n} runs, outside the response "
                      "surfaces' range)",
                      f"  (the sump laws say which sumps drain, every one right, in "
                      f"{b['state_right']} of {h['n_test']} runs)"]
            lines += [f"  {k:24s} {100 * v['pressurised']:8.3f}% / {100 * v['drained']:8.3f}%"
                      for k, v in b["max"].items()]
        if "by_regime" in h:
            lines += _regime_lines(h["by_regime"], h["n_test"])
    if m is not None:
        lines += ["", "Supply flow against the measured rows (Table 6.1), l/min",
                  "  row  dp[MPa]  T[K]    measured   law (err)         full model (err)  "
                  "ideal orifice (err) GE formula (err)"]
        for o in m["rows"]:
            ms = o["measured_l_min"]
            cells = "".join(f"  {o[k]:7.2f} ({100 * (o[k] / ms - 1):+5.1f}%)" for k in
                            ("law_l_min", "model_l_min", "ideal_orifice_l_min", "ge_formula_l_min"))
            lines.append(f"  {o['row']:>3}  {o['pressure_MPa']:7.3f}  {o['temperature_K']:6.2f}"
                         f"  {ms:8.2f}{cells}")
        for key, label in (("law", "flow law"), ("model", "full model"),
                           ("ideal_orifice", "ideal orifice"), ("ge_formula", "GE formula")):
            lines.append(f"  {label:14s} mean |rel err| {100 * m[key]['mean_abs_rel_error']:5.2f} %"
                         f", max {100 * m[key]['max_abs_rel_error']:5.2f} %")
        lines.append(f"  law vs full model at these rows: max {100 * m['law_vs_model_max_abs_rel']:.2f} %")
        if "law_interval" in m:
            li = m["law_interval"]
            lines.append(f"  law's 95 % interval (+-{Z95:.2f} {FLOW_STD}): {li['n_inside']} of "
                         f"{li['n']} measured rows inside, mean half-width "
                         f"{100 * li['mean_half_width_rel']:.2f} %")
    return "\n".join(lines)


def _regime_lines(r: dict, n_test: int) -> list[str]:
    """The per-regime block of ``format_report``: regions with their sizes, then p95 / max."""
    reg = r["regions"]
    t = r["training_pressurised"]
    lines = [f"  p95 / max error per regime of the full model's sumps (pressure over the supply "
             f"pressure; {n_test} held-out runs):"]
    for key, g in reg.items():
        extra = (f"; training runs: {t['n']} ({100 * t['fraction']:.0f} %)"
                 if key == "pressurised" else "")
        lines.append(f"    {g['label']:22s} {g['n']:4d} runs ({100 * g['fraction']:.0f} %{extra})")
    lines.append(f"  {'output':24s} " + " ".join(f"{g['label']:>22s}" for g in reg.values()))
    for k in reg["whole"]["outputs"]:
        cells = [f"{100 * g['outputs'][k]['p95']:8.3f} / {100 * g['outputs'][k]['max']:7.3f}%"
                 if g["outputs"] else f"{'-':>22s}" for g in reg.values()]
        lines.append(f"  {k:24s} " + " ".join(f"{c:>22s}" for c in cells))
    return lines


def plot(laws: BearingLaws, h: dict | None, m: dict | None, arrays: dict | None, outdir):
    """``laws_parity.png`` (law vs full model, held-out runs) and, with measured rows,
    ``laws_flow_measured.png`` (flow vs supply pressure: measured, full model, law, formulas)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = check_output_dir(outdir, "plot")
    files = []
    if h is not None:
        truth = arrays["outputs"]
        keys = [k for k in h["predictions"] if k in h["outputs"]]
        ncol = 4
        nrow = -(-len(keys) // ncol)
        fig, axes = plt.subplots(nrow, ncol, figsize=(3.4 * ncol, 3.1 * nrow), squeeze=False)
        drained = _drained(truth)
        out_of_range = (np.zeros(h["n_test"], bool) if h["n_in_range"] == h["n_test"]
                        else drained)
        for ax, k in zip(axes.flat, keys):
            if k.startswith("sump") and k != "sump_pressure_Pa":  # one sump of the vector
                t = np.asarray(truth["sump_pressure_Pa"], float)[:, int(k[4:-12]) - 1]
            else:
                t = np.asarray(truth[k], float)
                t = t.mean(axis=1) if t.ndim > 1 else t
            p = np.asarray(h["predictions"][k])
            off = out_of_range if k in laws.laws_ else np.zeros_like(out_of_range)
            ax.plot(t[~off], p[~off], ".", ms=4)
            if off.any():
                ax.plot(t[off], p[off], "x", ms=4, color="tab:red",
                        label="a sump drained\n(outside the range)")
                ax.legend(fontsize=6)
            lo, hi = min(t.min(), p.min()), max(t.max(), p.max())
            ax.plot([lo, hi], [lo, hi], "k-", lw=0.7)
            ax.set_title(f"{k}\nmax err {100 * h['outputs'][k]['max']:.2f} %", fontsize=8)
            ax.tick_params(labelsize=7)
        for ax in list(axes.flat)[len(keys):]:
            ax.axis("off")
        fig.supxlabel("full model (held-out runs)")
        fig.supylabel("heuristic law")
        fig.tight_layout()
        files.append(save_figure(fig, out / "laws_parity.png", "plot", dpi=110))
    if m is not None:
        groups = temperature_groups(m["rows"])
        fig, axes = plt.subplots(1, len(groups), figsize=(6 * len(groups), 4.5), squeeze=False)
        for ax, (sel, T_K, w) in zip(axes[0], groups):
            T = T_K - 273.15
            lo, hi = laws.range_["parameters"].get("supply_pressure_Pa", (1e5, 1.2e6))
            p = np.linspace(lo, hi, 60)
            pts = {"speed_rpm": np.full_like(p, w * 30 / np.pi), "load_N": np.full_like(
                p, STEP1_LOAD_N), "supply_pressure_Pa": p, "supply_temperature_C": np.full_like(p, T)}
            q = laws.predict({k: pts[k] for k in laws.names_}, ["supply_flow_m3_s"])
            ax.plot(p / 1e6, q["supply_flow_m3_s"] * 6e4, "-", label="heuristic flow law")
            ax.plot([o["pressure_MPa"] for o in sel], [o["model_l_min"] for o in sel], "s",
                    mfc="none", label="full model (at the rows)")
            flow_axes(ax, p / 1e6, sel, f"T = {T:.1f} C, {w:.0f} rad/s, {STEP1_LOAD_N:.0f} N",
                      fontsize=8)
        fig.tight_layout()
        files.append(save_figure(fig, out / "laws_flow_measured.png", "plot", dpi=120))
    return files
