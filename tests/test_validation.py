"""Seed Step 1: supply flow of the GEJB200M-05 bearing against the measured Table 6.1, and
the command that prints it."""

import copy
import json
import tomllib
from pathlib import Path

import numpy as np
import pytest

from tpjb.cli import main
from tpjb.fullmodel.validation.flow_rates import (
    STEP1_CASE, default_data, read_rows, validate_flow_rates,
)

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "gejb200m05_step1.toml"


@pytest.fixture(scope="module")
def report():
    return validate_flow_rates(read_rows(default_data()))


def test_bundled_example_is_the_validated_case():
    with open(EXAMPLE, "rb") as fh:
        ex = tomllib.load(fh)
    for sec, table in STEP1_CASE.items():
        for key, value in table.items():
            if isinstance(value, str):
                assert ex[sec][key] == value, f"{sec}.{key}"
            else:
                np.testing.assert_allclose(ex[sec][key], value, rtol=1e-12, err_msg=f"{sec}.{key}")


def test_model_beats_both_lumped_formulas_on_the_measured_flows(report):
    """The seed's claim: the bearing coupled to its sumps predicts the flow better than the
    lumped formulas (here 5.9 % mean against 8.4 % and 8.1 %)."""
    assert len(report["rows"]) == 12
    assert report["mean_abs_rel_error"] < report["ideal_orifice_mean_abs_rel_error"]
    assert report["mean_abs_rel_error"] < report["ge_formula_mean_abs_rel_error"]
    assert report["max_abs_rel_error"] < report["ideal_orifice_max_abs_rel_error"]
    # the issue quotes about 8 % mean for the ideal orifice on these rows
    assert 0.07 < report["ideal_orifice_mean_abs_rel_error"] < 0.09


@pytest.mark.xfail(strict=True, reason="target missed: mean 5.9 %, max 9.5 % with the seed's "
                   "parameters as printed (see docs/validation.md)")
def test_flow_rate_target_of_the_issue(report):
    assert report["mean_abs_rel_error"] <= 0.02 and report["max_abs_rel_error"] <= 0.05


def test_flow_grows_with_supply_pressure_and_speed_does_not_matter(report):
    rows = sorted(report["rows"], key=lambda o: (o["temperature_K"] > 330, o["pressure_MPa"]))
    for a, b in zip(rows, rows[1:]):
        if (a["temperature_K"] > 330) == (b["temperature_K"] > 330) and \
                b["pressure_MPa"] > a["pressure_MPa"]:
            assert b["model_l_min"] > a["model_l_min"]
    # rows 1 and 19: same pressure and temperature, speeds 396.9 / 399.3 rad/s
    r1, r19 = (next(o for o in report["rows"] if o["row"] == k) for k in ("1", "19"))
    assert r19["model_l_min"] == pytest.approx(r1["model_l_min"], rel=2e-3)


def test_validate_command_json_and_bad_data(tmp_path, capsys):
    data = tmp_path / "two.csv"
    data.write_text("row,pressure_MPa,speed_rad_s,temperature_K,flow_l_min\n"
                    "a,0.5,396.9,323.6,62.8\nb,1.1,396.8,336.4,93.0\n")
    assert main(["validate", "flow-rates", "--data", str(data), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [r["row"] for r in out["rows"]] == ["a", "b"]
    assert set(out["rows"][0]) == {"row", "measured_l_min", "model_l_min", "ideal_orifice_l_min",
                                   "ge_formula_l_min"}
    errs = [abs(r["model_l_min"] / r["measured_l_min"] - 1) for r in out["rows"]]
    assert out["mean_abs_rel_error"] == pytest.approx(np.mean(errs))
    assert out["max_abs_rel_error"] == pytest.approx(max(errs))
    bad = tmp_path / "bad.csv"
    bad.write_text("row,pressure_MPa,speed_rad_s,temperature_K,flow_l_min\n1,-0.5,396,323,60\n")
    assert main(["validate", "flow-rates", "--data", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert "pressure_MPa" in err and "(0, 100]" in err and len(err.splitlines()) == 1
    missing = tmp_path / "cols.csv"
    missing.write_text("row,pressure\n1,0.5\n")
    assert main(["validate", "flow-rates", "--data", str(missing)]) == 2
    assert "missing column" in capsys.readouterr().err


def test_transient_command_writes_series_and_rejects_bad_input(tmp_path, capsys):
    with open(EXAMPLE, "rb") as fh:
        d = tomllib.load(fh)
    d = copy.deepcopy(d)
    d["solver"] = {"n_theta": 12, "n_z": 4}
    d["transient"]["t_end_s"] = 0.05
    lines = []
    for sec, table in d.items():
        lines.append(f"[{sec}]")
        lines += [f"{k} = {json.dumps(v)}" for k, v in table.items()]
    cfg = tmp_path / "case.toml"
    cfg.write_text("\n".join(lines))
    csv_path = tmp_path / "series.csv"
    assert main(["transient", str(cfg), "--csv", str(csv_path)]) == 0
    header, *rows = csv_path.read_text().splitlines()
    cols = header.split(",")
    assert cols[0] == "t_s" and "sump4_Pa" in cols and "supply_flow_m3_s" in cols
    t = np.array([float(r.split(",")[0]) for r in rows])
    assert t[0] == 0 and t[-1] == pytest.approx(0.05) and np.all(np.diff(t) > 0)
    capsys.readouterr()
    cfg.write_text(cfg.read_text().replace('start = "cold"', 'start = "warm"'))
    assert main(["transient", str(cfg)]) == 2
    err = capsys.readouterr().err
    assert "transient.start" in err and "cold, static" in err


def test_calibration_recovers_a_known_coefficient_and_is_reported(tmp_path, capsys):
    from tpjb.fullmodel.validation.flow_rates import FlowRow, calibrate, model_flow_l_min

    rows = [FlowRow(k, p, 397.0, 330.0, 1.0) for k, p in (("a", 0.3), ("b", 0.9))]
    rows = [FlowRow(r.row, r.pressure_MPa, r.speed_rad_s, r.temperature_K,
                    model_flow_l_min(r, {"orifice_Cd": 0.62})) for r in rows]
    assert calibrate(rows, "orifice_Cd", ["a"]) == pytest.approx(0.62, abs=1e-4)
    data = tmp_path / "d.csv"
    data.write_text("row,pressure_MPa,speed_rad_s,temperature_K,flow_l_min\n"
                    + "".join(f"{r.row},{r.pressure_MPa},{r.speed_rad_s},{r.temperature_K},"
                              f"{r.flow_l_min}\n" for r in rows))
    assert main(["validate", "flow-rates", "--data", str(data), "--json",
                 "--calibrate", "orifice_Cd", "--rows", "a"]) == 0
    cal = json.loads(capsys.readouterr().out)["calibration"]
    assert cal["parameter"] == "orifice_Cd" and cal["rows"] == ["a"] and cal["held_out_rows"] == ["b"]
    assert cal["held_out_max_abs_rel_error"] < 1e-3  # the other row follows
    assert main(["validate", "flow-rates", "--data", str(data), "--calibrate", "orifice_Cd",
                 "--rows", "zz"]) == 2
    assert "--rows" in capsys.readouterr().err


def test_temperature_effect_is_found_by_the_rows_values_and_printed(report, capsys):
    te = report["temperature_effect"]
    assert te["cold_rows"] == ["4", "5"] and te["hot_rows"] == ["7"]
    assert te["measured"] == pytest.approx(65.79 / ((63.13 + 63.02) / 2) - 1)  # +4.3 %
    # the square-root supply laws of the seed are blind to the oil temperature
    assert abs(te["model"]) < 0.005
    from tpjb.fullmodel.validation.flow_rates import format_report

    assert "temperature effect at 0.51 MPa" in format_report(report)
    assert "measured +4.30 %" in format_report(report)


def test_validate_evaluates_a_given_case_file(tmp_path, capsys, report):
    """The bundled example, given as --case, is the validated model: the same flows."""
    data = tmp_path / "two.csv"
    data.write_text("row,pressure_MPa,speed_rad_s,temperature_K,flow_l_min\n"
                    "8,0.20,396.8565,336.36,45.77\n12,1.11,396.7832,336.43,93.04\n")
    assert main(["validate", "flow-rates", "--case", str(EXAMPLE), "--data", str(data),
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    want = {o["row"]: o["model_l_min"] for o in report["rows"]}
    for o in out["rows"]:
        assert o["model_l_min"] == pytest.approx(want[o["row"]], rel=1e-9)
    assert out["case"] == str(EXAMPLE) and out["temperature_effect"] is None
    no_supply = tmp_path / "plain.toml"
    no_supply.write_text(EXAMPLE.read_text().split("[supply]")[0])
    assert main(["validate", "flow-rates", "--case", str(no_supply), "--data", str(data)]) == 2
    assert "[supply]" in capsys.readouterr().err
