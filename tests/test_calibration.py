"""Calibration of the supply on measured flows: parameter recovery from synthetic rows, the
sensitivities it rests on, bad data, and the calibrated case file round trip."""

import copy
import json
import math
import tomllib

import numpy as np
import pytest

from tpjb.cli import main
from tpjb.errors import ConfigError
from tpjb.fullmodel.validation.calibration import (
    Calibration, calibrate_flow_rates, case_toml, parse_parameters,
)
from tpjb.fullmodel.validation.flow_rates import STEP1_CASE, FlowRow, model_flow_l_min

COARSE = dict(copy.deepcopy(STEP1_CASE), solver={"n_theta": 16, "n_z": 6})
COARSE["supply"]["supply_pressure_Pa"] = 5.1e5
# (pressure [MPa], temperature [K]) spanning the Table 6.1 range at the design speed; row "c"
# is the case's own operating point
POINTS = ((0.2, 323.6), (0.35, 336.4), (0.51, 323.59), (0.51, 336.4), (0.8, 323.6), (1.1, 336.4))
OMEGA = 3790.0 * math.pi / 30


def synthetic_rows(supply, noise, seed=1):
    rng = np.random.default_rng(seed)
    rows = []
    for k, (p, T) in enumerate(POINTS):
        r = FlowRow(chr(97 + k), p, OMEGA, T, 1.0)
        q = model_flow_l_min(r, supply, COARSE)
        rows.append(FlowRow(r.row, p, OMEGA, T, q * (1 + noise * rng.standard_normal())))
    return rows


def write_csv(path, rows):
    path.write_text("row,pressure_MPa,speed_rad_s,temperature_K,flow_l_min\n" + "".join(
        f"{r.row},{r.pressure_MPa!r},{r.speed_rad_s!r},{r.temperature_K!r},{r.flow_l_min!r}\n"
        for r in rows))
    return path


def test_flow_sensitivities_match_finite_differences_of_the_full_solves():
    rows = synthetic_rows({}, 0.0)[:4]
    cal = Calibration(COARSE, rows, ("orifice_Cd", "orifice_length_m", "leakage_conductance_m3"))
    x = np.array([0.5, 0.6, 0.45])
    r, J = cal.values(x, range(len(rows)))
    for k in range(3):
        dx = np.zeros(3)
        dx[k] = 1e-4
        fd = (cal.values(x + dx, range(len(rows)))[0] - cal.values(x - dx, range(len(rows)))[0]) / 2e-4
        np.testing.assert_allclose(J[:, k], fd, rtol=1e-4, atol=1e-6 * np.abs(J).max())


def test_calibration_recovers_known_parameters_from_noisy_synthetic_rows():
    truth = {"orifice_Cd": 0.64, "leakage_Cd": 0.025}
    rows = synthetic_rows(truth, 0.002)
    c = calibrate_flow_rates(COARSE, rows, ("orifice_Cd", "leakage_Cd"))
    for q in c["parameters"]:
        assert not q["at_bound"]
        assert abs(q["value"] - truth[q["name"]]) < 3 * q["standard_error"], q
        assert q["value"] == pytest.approx(truth[q["name"]], rel=0.1)
    # residuals and held-out errors at the noise level, both printed per row
    assert c["fit_max_abs_rel_error"] < 0.006 and c["loo_max_abs_rel_error"] < 0.01
    assert c["kfold"]["k"] == 4 and sorted(sum(c["kfold"]["folds"], [])) == list("abcdef")
    corr = np.array(c["correlation"], float)
    np.testing.assert_allclose(np.diag(corr), 1.0)
    assert abs(corr[0, 1]) < 1


def test_noise_free_rows_are_reproduced_and_a_held_out_row_predicted():
    truth = {"orifice_Cd": 0.6}
    rows = synthetic_rows(truth, 0.0)
    c = calibrate_flow_rates(COARSE, rows, ("orifice_Cd",))
    assert c["parameters"][0]["value"] == pytest.approx(0.6, abs=1e-4)
    assert c["loo_max_abs_rel_error"] < 1e-4


def test_parameters_are_named_bounded_and_their_laws_consistent():
    assert parse_parameters("orifice_Cd, leakage_Cd") == ("orifice_Cd", "leakage_Cd")
    for bad in ("orifice_Cd,leakage_Cd,orifice_length_m,leakage_conductance_m3", "Cd",
                "orifice_Cd,orifice_Cd", "leakage_Cd,leakage_conductance_m3", ""):
        with pytest.raises(ConfigError, match="--params"):
            parse_parameters(bad)


def test_case_toml_round_trips_through_tomllib():
    d = {"bearing": {"kind": "tilting_pad", "n_pads": 4, "pivot_angles_deg": [-45.0, 45.5],
                     "flag": True},
         "transient": {"supply_pressure_schedule": [[0.0, 1e5], [1.0, 2.5e5]], "t_end_s": 1e-3},
         "lubricant": {"name": 'say "VG32"\\ \u00e9', "sub": {"x y": 1.0000000000000002}}}
    text = case_toml(d, ["calibrated", "second line"])
    assert text.startswith("# calibrated\n# second line\n")
    assert tomllib.loads(text) == d


def bad_csv_error(tmp_path, capsys, text, *extra):
    data = tmp_path / "bad.csv"
    data.write_text(text)
    rc = main(["calibrate", "flow-rates", "--data", str(data), "--out",
               str(tmp_path / "cal.toml"), *extra])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1, err
    assert not (tmp_path / "cal.toml").exists()
    return err


def test_bad_data_is_one_line_and_exit_2(tmp_path, capsys):
    head = "row,pressure_MPa,speed_rad_s,temperature_K,flow_l_min\n"
    err = bad_csv_error(tmp_path, capsys, "row,pressure_MPa,speed_rad_s,flow_l_min\n1,0.5,396,60\n")
    assert "missing column" in err and "temperature_K" in err
    err = bad_csv_error(tmp_path, capsys, head + "1,0.5,396.9,50.4,62.8\n")  # Celsius, not K
    assert "temperature_K" in err and "(223.15, 573.15]" in err
    err = bad_csv_error(tmp_path, capsys, head + "1,0.5,396.9,323.6,62.8\n",
                        "--params", "orifice_Cd,leakage_Cd")
    assert "1 row(s) for 2 parameter(s)" in err
    err = bad_csv_error(tmp_path, capsys, head + "1,0.5,396.9,323.6,62.8\n", "--params", "Cd")
    assert "--params" in err


def test_calibrated_case_round_trips_through_solve_and_validate(tmp_path, capsys):
    rows = synthetic_rows({"orifice_Cd": 0.62}, 0.003)
    data = write_csv(tmp_path / "rows.csv", rows)
    case = tmp_path / "case.toml"
    case.write_text(case_toml(COARSE))
    out = tmp_path / "cal.toml"
    assert main(["calibrate", "flow-rates", "--data", str(data), "--case", str(case),
                 "--params", "orifice_Cd,orifice_length_m", "--out", str(out), "--json"]) == 0
    cal = json.loads(capsys.readouterr().out)
    sup = tomllib.loads(out.read_text())["supply"]
    assert sup["orifice_Cd_law"] == "lichtarowicz"
    for q in cal["parameters"]:
        assert sup[q["name"]] == q["value"]
    # tpjb solve runs the calibrated case at its own operating point, which is row "c"
    assert main(["solve", str(out), "--json"]) == 0
    solved = json.loads(capsys.readouterr().out)["supply_flow_m3_s"] * 6e4
    row_c = next(o for o in cal["rows"] if o["row"] == "c")
    assert solved == pytest.approx(row_c["model_l_min"], rel=1e-6)
    # and validate evaluates the same model on every row
    assert main(["validate", "flow-rates", "--case", str(out), "--data", str(data), "--json"]) == 0
    v = json.loads(capsys.readouterr().out)
    np.testing.assert_allclose([o["model_l_min"] for o in v["rows"]],
                               [o["model_l_min"] for o in cal["rows"]], rtol=1e-6)
    assert v["temperature_effect"]["cold_rows"] == ["c"] and v["temperature_effect"]["hot_rows"] == ["d"]


# --- identifiability, prediction intervals (issue 33) ---------------------------------------

def test_a_parameter_the_rows_push_to_its_bound_is_fixed_there_with_its_reason():
    # rows of a bearing without sump leakage: the laminar conductance goes to its lower bound
    case = copy.deepcopy(COARSE)
    sup = case["supply"]
    for k in ("leakage_area_m2", "leakage_Cd"):
        sup.pop(k)
    sup.update(leakage_law="laminar", leakage_conductance_m3=1e-16)
    rows = [FlowRow(r.row, r.pressure_MPa, r.speed_rad_s, r.temperature_K,
                    model_flow_l_min(r, {"orifice_Cd": 0.62}, case))
            for r in synthetic_rows({}, 0.0)]
    c = calibrate_flow_rates(case, rows, ("orifice_Cd", "leakage_conductance_m3"))
    got = {q["name"]: q for q in c["parameters"]}
    lk = got["leakage_conductance_m3"]
    assert lk["at_bound"] and lk["value"] == pytest.approx(1e-16) and "lower bound" in lk["fixed"]
    assert "no sump leakage" in lk["fixed"]
    cd = got["orifice_Cd"]
    assert cd["fixed"] is None and cd["standard_error"] < 0.5 * cd["value"]
    assert cd["value"] == pytest.approx(0.62, abs=1e-6)  # noise-free rows: recovered
    assert c["case"]["calibration"]["parameters"] == ["orifice_Cd"]


def test_interval_estimators_cover_95_percent_of_gaussian_leave_one_out_errors():
    from tpjb.fullmodel.validation.uncertainty import choose_discrepancy, loo_intervals

    rng = np.random.default_rng(3)
    for method in ("normal", "huber"):
        inside = [loo_intervals(0.02 * rng.standard_normal(12), np.zeros(12), method)["n_inside"]
                  for _ in range(400)]
        assert 0.92 < np.mean(inside) / 12 < 0.97, method  # the Student effect of 11 rows
    # one row the model cannot reach: it widens the normal interval for all the others, the
    # Huber scale counts it at 1.5 s, and the interval score prefers the latter
    e = np.r_[0.02 * rng.standard_normal(11), 0.15]
    got, chosen = choose_discrepancy(e, np.zeros(12))
    assert got["normal"]["mean_half_width"] > 1.5 * got["huber"]["mean_half_width"]
    assert chosen["method"] == "huber" and not got["huber"]["inside"][-1]


def test_calibration_table_is_checked(tmp_path, capsys):
    case = copy.deepcopy(COARSE)
    case["calibration"] = {"parameters": ["orifice_Cd"], "covariance": [[1e-4, 0.0]],
                           "discrepancy": "huber", "discrepancy_rel_std": 0.02}
    path = tmp_path / "case.toml"
    path.write_text(case_toml(case))
    rc = main(["validate", "flow-rates", "--case", str(path)])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and "covariance" in err


def test_drained_sumps_cannot_lift_the_hot_flow_by_more_than_their_pressure_allows():
    """The mechanism bound of benchmarks/flow_mechanism.py H1: at row 8's conditions every
    sump of the Step-1 bearing sits below 15 % of the supply pressure, so even all four
    drained could raise the flow per sqrt(pressure) by at most 1/sqrt(0.85) - 1 = 8.5 %, less
    than the 11.7 % by which row 8 exceeds the other hot rows; and at 0.17 MPa (row 10) the
    model drains at least as many sumps as at 0.20 MPa (row 8): the wrong direction."""
    from tpjb.fullmodel.static import solve_static
    from tpjb.fullmodel.validation.flow_rates import row_case

    res = {p: solve_static(row_case(FlowRow("", p, 396.86, 336.36, 1.0), None, COARSE))
           for p in (0.17, 0.20)}
    ps = 0.2e6
    assert max(res[0.20].sump_pressure_Pa) < 0.15 * ps
    drained = {p: sum(t < 1 - 1e-9 for t in r.sump_oil_fraction) for p, r in res.items()}
    assert drained[0.17] >= drained[0.20] >= 1
    F = {p: r.supply_flow_m3_s / math.sqrt(p) for p, r in res.items()}
    assert abs(F[0.20] / F[0.17] - 1) < 0.02  # measured: +11.7 %


@pytest.mark.slow  # about 15 s: .ci/run runs it (pytest -m slow)
def test_bundled_rows_identified_calibration_and_its_intervals(tmp_path, capsys):
    """The acceptance of issue 33 on the 12 bundled rows: what the rows do not identify is
    fixed with its reason, and the leave-one-out 95 % intervals hold 11 of 12 rows (row 8,
    the hot 0.20 MPa window no mechanism explains, outside) at a mean half-width below 6 %."""
    out = tmp_path / "cal.toml"
    assert main(["calibrate", "flow-rates", "--out", str(out), "--json"]) == 0
    c = json.loads(capsys.readouterr().out)
    got = {q["name"]: q for q in c["parameters"]}
    assert got["leakage_conductance_m3"]["at_bound"]
    assert "not identified" in got["orifice_length_m"]["fixed"]
    for q in c["parameters"]:
        assert q["fixed"] or q["standard_error"] < 0.5 * q["value"]
    li = c["loo_intervals"]
    assert li["n_inside"] >= 11 and li["mean_half_width"] <= 0.06
    assert [o["row"] for o in c["rows"] if not o["loo_inside"]] == ["8"]
    assert main(["validate", "flow-rates", "--case", str(out), "--json"]) == 0
    v = json.loads(capsys.readouterr().out)
    assert all(o["lower_l_min"] < o["model_l_min"] < o["upper_l_min"] for o in v["rows"])
    assert v["intervals"]["calibration_loo_inside"] == li["n_inside"]


def test_a_robust_loss_discounts_a_row_the_model_cannot_reach():
    rows = synthetic_rows({"orifice_Cd": 0.62}, 0.002)
    rows[0] = FlowRow(rows[0].row, rows[0].pressure_MPa, rows[0].speed_rad_s,
                      rows[0].temperature_K, 1.15 * rows[0].flow_l_min)  # as row 8 of Table 6.1
    got = {loss: calibrate_flow_rates(COARSE, rows, ("orifice_Cd",), loss=loss)
           for loss in ("linear", "huber")}
    cd = {k: c["parameters"][0]["value"] for k, c in got.items()}
    assert abs(cd["huber"] - 0.62) < 0.5 * abs(cd["linear"] - 0.62)
    assert cd["huber"] == pytest.approx(0.62, rel=0.01) and got["huber"]["loss"] == "huber"
    with pytest.raises(ConfigError, match="--loss"):
        calibrate_flow_rates(COARSE, rows, ("orifice_Cd",), loss="l1")
