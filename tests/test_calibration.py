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
