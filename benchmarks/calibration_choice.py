"""Which supply parameters to calibrate: the evidence behind ``tpjb calibrate``'s default.

Each candidate set of global ``[supply]`` parameters (the laws it implies: constant or
Lichtarowicz Cd, orifice or laminar sump leakage) is calibrated on the bundled Table 6.1
rows of the bundled Step-1 case, and judged on rows the fit never saw: the leave-one-out and
4-fold errors, and the 0.51 MPa temperature effect (measured +4.30 %). Chosen: among the sets
whose calibrated model reproduces the temperature effect within +-1.5 percentage points (a
model that cannot follow the oil temperature is no model of the rig, whatever its flow
error at the tested temperatures), the one with the lowest leave-one-out mean error (to
0.01 %; among equals, the lowest leave-one-out maximum, then the fewest parameters). The script prints whether that is
``calibration.DEFAULT_PARAMETERS``.

Then the fit's loss (least squares, Huber, Cauchy) for the default parameters, by the same
leave-one-out rule.

Run: OMP_NUM_THREADS=1 python benchmarks/calibration_choice.py (about 4 minutes)
"""

import time

from tpjb import examples
from tpjb.fullmodel.validation.calibration import DEFAULT_PARAMETERS, LOSSES, calibrate_flow_rates
from tpjb.fullmodel.validation.flow_rates import default_data, read_rows
from tpjb.schema import read_toml

TEMPERATURE_BAND = 0.015  # issue 17's acceptance: +-1.5 percentage points
CANDIDATES = [
    ("orifice_Cd",),
    ("orifice_Cd", "leakage_Cd"),
    ("orifice_Cd", "orifice_length_m"),
    ("orifice_Cd", "leakage_conductance_m3"),
    ("orifice_Cd", "orifice_length_m", "leakage_Cd"),
    ("orifice_Cd", "orifice_length_m", "leakage_conductance_m3"),
]


def main():
    case = read_toml(examples.path("gejb200m05_step1.toml"), "case")
    rows = read_rows(default_data())
    print(f"{len(rows)} rows of {default_data().name}, case gejb200m05_step1.toml; errors in % "
          "of the measured flow (mean / max)")
    print(f"{'parameters':58s} {'fit':>13s} {'leave-one-out':>14s} {'4-fold':>13s} "
          f"{'T effect':>9s} {'wall':>6s}")
    results = []
    for names in CANDIDATES:
        t0 = time.perf_counter()
        c = calibrate_flow_rates(case, rows, names)
        te = c["temperature_effect"]
        kf = c["kfold"]
        bound = [p["name"] for p in c["parameters"] if p["at_bound"]]
        label = ", ".join(names) + (f" (at bound: {', '.join(bound)})" if bound else "")
        print(f"{label:58s} {100 * c['fit_mean_abs_rel_error']:5.2f} / {100 * c['fit_max_abs_rel_error']:5.2f} "
              f"{100 * c['loo_mean_abs_rel_error']:6.2f} / {100 * c['loo_max_abs_rel_error']:5.2f} "
              f"{100 * kf['mean_abs_rel_error']:5.2f} / {100 * kf['max_abs_rel_error']:5.2f} "
              f"{100 * te['model']:+8.2f}% {time.perf_counter() - t0:5.0f}s")
        if abs(te["model"] - te["measured"]) <= TEMPERATURE_BAND:
            results.append((round(c["loo_mean_abs_rel_error"], 4), c["loo_max_abs_rel_error"],
                            len(names), names))
    print(f"measured temperature effect: {100 * te['measured']:+.2f} %; sets within "
          f"+-{100 * TEMPERATURE_BAND:g} points of it: {len(results)}")
    if not results:
        print("no set follows the temperature effect: no choice")
        return
    best = min(results)[3]
    print(f"chosen (lowest leave-one-out mean among them): {', '.join(best)}; tpjb calibrate's "
          f"default: {', '.join(DEFAULT_PARAMETERS)} "
          f"({'the same' if best == DEFAULT_PARAMETERS else 'DIFFERENT'})")
    choose_loss(case, rows)


def choose_loss(case, rows):
    """The fit's loss for the default parameters, chosen as the set: by the leave-one-out
    mean error (to 0.01 %), then its maximum; the Huber / Cauchy threshold of each fold from
    its own rows. The withheld rows play no part."""
    print(f"\nloss of the fit, parameters {', '.join(DEFAULT_PARAMETERS)}:")
    print(f"{'loss':8s} {'calibrated':30s} {'fit':>13s} {'leave-one-out':>14s} {'4-fold':>13s} "
          f"{'T effect':>9s} {'LOO 95% inside, half-width':>27s}")
    got = []
    for loss in LOSSES:
        c = calibrate_flow_rates(case, rows, DEFAULT_PARAMETERS, loss=loss)
        kf, li = c["kfold"], c["loo_intervals"]
        cal = ", ".join(f"{q['name']} {q['value']:.4g}" for q in c["parameters"] if not q["fixed"])
        print(f"{loss:8s} {cal:30s} {100 * c['fit_mean_abs_rel_error']:5.2f} / "
              f"{100 * c['fit_max_abs_rel_error']:5.2f} {100 * c['loo_mean_abs_rel_error']:6.2f} / "
              f"{100 * c['loo_max_abs_rel_error']:5.2f} {100 * kf['mean_abs_rel_error']:5.2f} / "
              f"{100 * kf['max_abs_rel_error']:5.2f} {100 * c['temperature_effect']['model']:+8.2f}% "
              f"{li['n_inside']:>9d} of {li['n']}, {100 * li['mean_half_width']:.2f} %")
        got.append((round(c["loo_mean_abs_rel_error"], 4), c["loo_max_abs_rel_error"], loss))
    print(f"chosen loss (lowest leave-one-out mean, then max): {min(got)[2]}; tpjb calibrate's "
          "default: linear")


if __name__ == "__main__":
    main()
