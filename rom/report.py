"""Held-out validation of a reduced bearing model against full-model runs it was not fitted on.

For every scalar output the error of each held-out sample is measured in the way that
matters for that output:

* relative error ``|pred - true| / |true|`` for outputs that keep one sign (flows, power,
  eccentricity, direct stiffness and damping, ...);
* for temperatures, both the relative error (of the value in C) and the absolute error in K;
* cross-coupled stiffness and damping (``Kxy``, ``Kyx``, ``Cxy``, ``Cyx``) cross zero, so
  their error is taken relative to the sample's largest direct coefficient (Kxx or Kyy, Cxx
  or Cyy);
* outputs that cross zero otherwise (attitude, tilts) are relative to the output's
  spread over the test set;
* the leakage flow is relative to the sample's supply flow (it is 0 where the sumps drain,
  and what matters is its share of the supply);
* the sump fractions (``sump<i>_fraction``, a sump's pressure over the supply pressure) are
  absolute: the error of the pressure relative to the supply pressure.

Printed per output: median, 95th percentile and maximum over the held-out samples; the
issue's targets are checked where they apply. Fields: the relative L2 error of the POD
reconstruction (projection) and of the full prediction, per field.

On a bearing fed through sumps every output's error is also stated per regime of the full
model's sumps (``REGIMES``, by each run's weakest sump over the supply pressure): the whole
box, every sump at or above ``SUMP_MARGIN``, every sump pressurised, a sump drained, with
each regime's size and its targets (JSON key ``by_regime``).
"""

from __future__ import annotations

import warnings

import numpy as np

from tpjb.errors import ConfigError
from tpjb.io import check_output_dir, save_figure

from .reduced import ReducedBearing

TEMPERATURES = ("max_pad_temperature_C", "max_film_temperature_C", "journal_temperature_C",
                "outlet_temperature_C")
CROSS = {"Kxy_N_m": ("Kxx_N_m", "Kyy_N_m"), "Kyx_N_m": ("Kxx_N_m", "Kyy_N_m"),
         "Cxy_N_s_m": ("Cxx_N_s_m", "Cyy_N_s_m"), "Cyx_N_s_m": ("Cxx_N_s_m", "Cyy_N_s_m")}
SIGNED = ("attitude_angle_deg", "pad_tilt_rad")
# accuracy targets at the 95th percentile: (output, kind, bound)
TARGETS = [("supply_flow_m3_s", "rel", 0.01), ("eccentricity_ratio", "rel", 0.01),
           ("power_loss_W", "rel", 0.01), ("max_pad_temperature_C", "rel_or_abs_K", (0.01, 0.5))]
TARGETS += [(f"{m}{a}{b}_{u}", "rel", 0.03) for m, u in (("K", "N_m"), ("C", "N_s_m"))
            for a in "xy" for b in "xy"]
# the claimed region: every sump holds at least this share of the supply pressure (the
# network optimiser's default margin; a sump just above 0 is next to the drained front)
SUMP_MARGIN = 0.02
# regime -> (label, test on the weakest sump's pressure over the supply pressure of each run)
REGIMES = {"whole": ("whole box", lambda m: np.ones(len(m), bool)),
           "above_margin": (f"every sump >= {100 * SUMP_MARGIN:g} %", lambda m: m >= SUMP_MARGIN),
           "pressurised": ("every sump > 0", lambda m: m > 0.0),
           "drained": ("a sump drained", lambda m: m <= 0.0)}


def errors(name: str, pred: np.ndarray, true: np.ndarray, outputs_true: dict) -> dict:
    """Per-sample error arrays of one output (see the module docstring)."""
    p = pred.reshape(len(pred), -1)
    t = true.reshape(len(true), -1)
    if name in CROSS:
        a, b = CROSS[name]
        ref = np.maximum(np.abs(outputs_true[a]), np.abs(outputs_true[b])).reshape(len(t), 1)
        return {"rel": (np.abs(p - t) / ref).max(axis=1)}
    if name in SIGNED:
        spread = np.ptp(t, axis=0, keepdims=True)
        return {"rel": (np.abs(p - t) / np.where(spread > 0, spread, 1.0)).max(axis=1)}
    if name == "leakage_flow_m3_s" and "supply_flow_m3_s" in outputs_true:
        ref = np.abs(outputs_true["supply_flow_m3_s"]).reshape(len(t), 1)
        return {"rel": (np.abs(p - t) / ref).max(axis=1)}
    if _is_sump_fraction(name):
        return {"rel": np.abs(p - t).max(axis=1)}
    out = {"rel": (np.abs(p - t) / np.maximum(np.abs(t), 1e-300)).max(axis=1)}
    if name in TEMPERATURES:
        out["abs_K"] = np.abs(p - t).max(axis=1)
    return out


def _is_sump_fraction(name: str) -> bool:
    return name.startswith("sump") and name.endswith("_fraction")


def sump_fractions(model: ReducedBearing, arrays: dict) -> np.ndarray | None:
    """(n, n_sumps) max(p_sump_i, 0) / p_s of a store's runs, None without sump pressures."""
    p = arrays["outputs"].get("sump_pressure_Pa")
    if p is None or not model.orifice_CdA_:
        return None
    X = arrays["inputs"]
    p = np.maximum(np.asarray(p, float).reshape(len(X), -1), 0.0)
    return p / model.supply_pressure(X)[:, None]


def summary(e: np.ndarray) -> dict:
    return {"median": float(np.median(e)), "p95": float(np.percentile(e, 95)), "max": float(e.max())}


def held_out(model: ReducedBearing, arrays: dict) -> dict:
    """Errors of ``model`` on a test store's arrays (``Store.to_arrays()``)."""
    X = arrays["inputs"]
    names = list(arrays["names"])
    if names != model.names_:
        raise ConfigError(f"rom report: the test store varies {names}, the model {model.names_}")
    with warnings.catch_warnings():
        # drained test runs are expected here: the regimes below state their errors
        warnings.filterwarnings("ignore", message="rom.predict: at .* a sump drains")
        pred = model.predict(X, fields=bool(model.pods_))
    truth = {k: np.asarray(v, float) for k, v in arrays["outputs"].items()}
    fractions = sump_fractions(model, arrays)
    if fractions is not None:
        truth.update({f"sump{i + 1}_fraction": f for i, f in enumerate(fractions.T)})
    errs = {k: errors(k, v, truth[k], truth) for k, v in pred.outputs.items() if k in truth}
    rows = {k: {kind: summary(a) for kind, a in e.items()} for k, e in errs.items()}
    checks = target_checks(rows)
    fields, field_errs = {}, {}
    for k, F in pred.fields.items():
        if k not in arrays["fields"]:
            continue
        T = np.asarray(arrays["fields"][k], float).reshape(len(X), -1)
        P = F.reshape(len(X), -1)
        pod = model.pods_[k]
        denom = np.maximum(np.linalg.norm(T, axis=1), 1e-300)
        proj = pod.inverse_transform(pod.transform(T))
        sv = pod.singular_values_
        field_errs[k] = np.linalg.norm(P - T, axis=1) / denom
        fields[k] = {"n_modes": int(pod.n_modes_),
                     "singular_value_decay": (sv[:10] / sv[0]).tolist() if sv.size and sv[0] > 0 else [],
                     "projection": summary(np.linalg.norm(proj - T, axis=1) / denom),
                     "prediction": summary(field_errs[k])}
    out = {"n_test": int(len(X)), "n_train": model.provenance_["n_samples"],
           "method": type(model.estimator).__name__, "outputs": rows, "targets": checks,
           "fields": fields,
           "out_of_domain": int(pred.out_of_domain.sum()), "_pred": pred, "_truth": truth}
    if fractions is not None:
        out["by_regime"] = by_regime(errs, field_errs, fractions.min(axis=1), model)
    return out


def target_checks(rows: dict) -> list:
    """The ``TARGETS`` of the outputs in ``rows`` ({output: {kind: summary}}), met or not."""
    checks = []
    for name, kind, bound in TARGETS:
        if name not in rows:
            continue
        r = rows[name]
        if kind == "rel":
            ok = r["rel"]["p95"] <= bound
            checks.append({"output": name, "target": f"p95 rel <= {bound:g}",
                           "p95": r["rel"]["p95"], "met": bool(ok)})
        else:
            rel, absk = bound
            ok = r["rel"]["p95"] <= rel or r["abs_K"]["p95"] <= absk
            checks.append({"output": name, "target": f"p95 rel <= {rel:g} or abs <= {absk:g} K",
                           "p95": r["rel"]["p95"], "p95_abs_K": r["abs_K"]["p95"], "met": bool(ok)})
    return checks


def by_regime(errs: dict, field_errs: dict, weakest, model: ReducedBearing) -> dict:
    """Per regime of ``REGIMES`` (by ``weakest`` (n,), each test run's smallest sump pressure
    over its supply pressure in the full model): its size among the test runs, each output's
    errors and the targets over it, each field's prediction error (relative L2, as
    ``fields``); and the runs the model's scalars and fields were fitted on."""
    regions = {}
    for key, (label, test) in REGIMES.items():
        sel = test(weakest)
        rows = {k: {kind: summary(a[sel]) for kind, a in e.items()} for k, e in errs.items()} \
            if sel.any() else {}
        regions[key] = {"label": label, "n": int(sel.sum()), "fraction": float(sel.mean()),
                        "outputs": rows, "targets": target_checks(rows),
                        "fields": {k: summary(e[sel]) for k, e in field_errs.items()}
                        if sel.any() else {}}
    return {"margin": SUMP_MARGIN, "regions": regions,
            "training": {"region": model.region, "n_fed": model.n_fed_,
                         "fraction": model.fed_fraction_}}


def format_report(rep: dict) -> str:
    lines = [f"held-out validation: {rep['n_test']} test samples, model fitted on "
             f"{rep['n_train']} ({rep['method']}); {rep['out_of_domain']} test points outside "
             "the training box",
             f"  {'output':28s} {'error':8s} {'median':>10s} {'p95':>10s} {'max':>10s}"]
    for k, r in rep["outputs"].items():
        for kind, s in r.items():
            fmt = (lambda v: f"{v:10.3g}") if kind == "abs_K" else (lambda v: f"{100 * v:9.3f}%")
            lines.append(f"  {k:28s} {kind:8s} {fmt(s['median'])} {fmt(s['p95'])} {fmt(s['max'])}")
    if rep["targets"]:
        lines.append("  targets (95th percentile):")
        for c in rep["targets"]:
            extra = f", {c['p95_abs_K']:.3f} K" if "p95_abs_K" in c else ""
            lines.append(f"    {'MET ' if c['met'] else 'MISS'} {c['output']:24s} {c['target']:32s} "
                         f"p95 {100 * c['p95']:.3f} %{extra}")
    if "by_regime" in rep:
        lines += _regime_lines(rep["by_regime"], rep["n_test"])
    if rep["fields"]:
        lines.append("  fields (relative L2 per sample: POD projection / full prediction, p95):")
        for k, f in rep["fields"].items():
            decay = " ".join(f"{v:.1e}" for v in f["singular_value_decay"][:8])
            lines.append(f"    {k:22s} {f['n_modes']:3d} modes  {100 * f['projection']['p95']:.3f} % / "
                         f"{100 * f['prediction']['p95']:.3f} %   s_k/s_1: {decay}")
    return "\n".join(lines)


def _regime_lines(r: dict, n_test: int) -> list[str]:
    """The per-regime block of ``format_report``: the regimes with their sizes, then p95 / max
    of each output's relative error per regime (* where the p95 misses its target)."""
    reg, t = r["regions"], r["training"]
    fitted = ("every run" if t["region"] == "all" else
              f"the {t['n_fed']} training runs with every sump > 0 ({100 * t['fraction']:.0f} %)")
    lines = [f"  per regime of the full model's sumps (weakest sump pressure over the supply "
             f"pressure; {n_test} test runs; scalars and fields fitted on {fitted}):"]
    for g in reg.values():
        missed = [c["output"] for c in g["targets"] if not c["met"]]
        verdict = ("" if not g["targets"] else "; targets: all met" if not missed
                   else f"; targets missed: {', '.join(missed)}")
        lines.append(f"    {g['label']:22s} {g['n']:4d} runs ({100 * g['fraction']:5.1f} %){verdict}")
    lines.append(f"  {'output (p95 / max)':28s} "
                 + " ".join(f"{g['label']:>22s}" for g in reg.values()))
    for k in reg["whole"]["outputs"]:
        cells = []
        for g in reg.values():
            if not g["outputs"]:
                cells.append(f"{'-':>22s}")
                continue
            s = g["outputs"][k]["rel"]
            miss = any(c["output"] == k and not c["met"] for c in g["targets"])
            cells.append(f"{100 * s['p95']:8.3f}{'*' if miss else ' '}/ {100 * s['max']:8.3f}%")
        lines.append(f"  {k:28s} " + " ".join(f"{c:>22s}" for c in cells))
    for k in reg["whole"]["fields"]:
        cells = [f"{100 * g['fields'][k]['p95']:8.3f} / {100 * g['fields'][k]['max']:8.3f}%"
                 if g["fields"] else f"{'-':>22s}" for g in reg.values()]
        lines.append(f"  {'field ' + k + ' (L2)':28s} " + " ".join(f"{c:>22s}" for c in cells))
    return lines


def plot_report(rep: dict, arrays: dict, out_dir) -> list:
    """predicted_vs_true.png and error_vs_parameters.png (the targets' outputs)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = check_output_dir(out_dir, "--plot")
    pred, truth = rep["_pred"].outputs, rep["_truth"]
    keys = [c["output"] for c in rep["targets"]]
    n = len(keys)
    cols = 4
    rows_ = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows_, cols, figsize=(3.2 * cols, 3.0 * rows_), constrained_layout=True)
    for ax, k in zip(np.ravel(axes), keys):
        t, p = truth[k].ravel(), pred[k].ravel()
        ax.plot(t, p, ".", ms=3)
        lo, hi = min(t.min(), p.min()), max(t.max(), p.max())
        ax.plot([lo, hi], [lo, hi], "k-", lw=0.6)
        ax.set_title(k, fontsize=8)
        ax.set_xlabel("full model", fontsize=8)
        ax.set_ylabel("reduced", fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in np.ravel(axes)[n:]:
        ax.axis("off")
    p1 = out / "predicted_vs_true.png"
    save_figure(fig, p1, "--plot", dpi=110)
    names = list(arrays["names"])
    X = arrays["inputs"]
    fig, axes = plt.subplots(1, len(names), figsize=(3.4 * len(names), 3.2), constrained_layout=True)
    for j, (ax, nm) in enumerate(zip(np.atleast_1d(axes), names)):
        for k in ("eccentricity_ratio", "supply_flow_m3_s", "power_loss_W", "max_pad_temperature_C",
                  "Kyy_N_m", "Cyy_N_s_m"):
            if k in pred and k in truth:
                e = errors(k, pred[k], truth[k], truth)["rel"]
                ax.semilogy(X[:, j], np.maximum(e, 1e-8), ".", ms=3, label=k)
        ax.set_xlabel(nm)
        ax.set_ylabel("relative error")
    np.atleast_1d(axes)[0].legend(fontsize=6)
    p2 = out / "error_vs_parameters.png"
    save_figure(fig, p2, "--plot", dpi=110)
    return [p1, p2]
