"""``tpjb laws predict`` (and what it shares with ``tpjb rom predict``): the numbers of
``BearingLaws.predict`` at the point, 5 significant digits with units in the text and every
digit in the JSON, the flags, and a point far outside the training box refused."""

import json
import re
from pathlib import Path

import pytest

from tpjb.cli import main
from tpjb.cli.predict import unit
from tpjb.surrogates.laws.bearing import load

LAWS = Path(__file__).resolve().parents[1] / "examples" / "gejb200m05_laws.json"
# the seed's Step-1 point of Table 6.1, row 1, inside the laws' box
AT = {"speed_rpm": 3790.0, "load_N": 981.0, "supply_pressure_Pa": 5e5,
      "supply_temperature_C": 50.44}
ARGS = ["laws", "predict", str(LAWS), "--at", *(f"{k}={v:g}" for k, v in AT.items())]


def _direct(at):
    return {k: v[0] for k, v in load(LAWS).predict({k: [v] for k, v in at.items()}).items()}


def test_units_come_from_the_name_suffix():
    assert [unit(k) for k in ("supply_flow_m3_s", "sump2_pressure_Pa", "Kxy_N_m", "Cyy_N_s_m",
                              "power_loss_W", "max_pad_temperature_C", "min_film_thickness_m",
                              "viscosity_Pa_s", "attitude_angle_deg", "eccentricity_ratio",
                              "sump1_fraction", "out_of_box")] == [
        "m3/s", "Pa", "N/m", "N s/m", "W", "degC", "m", "Pa s", "deg", "", "", ""]


def test_text_is_predict_to_5_digits_with_units(capsys):
    assert main(ARGS) == 0
    out, err = capsys.readouterr()
    assert err == ""
    direct = _direct(AT)
    lines = out.splitlines()
    assert lines[0] == (f"laws {LAWS} at speed_rpm=3790, load_N=981, supply_pressure_Pa=500000, "
                        "supply_temperature_C=50.44")
    rows = dict(line.split(None, 1) for line in lines[1:])
    assert list(rows) == list(direct)  # every output, no flag line inside the box
    for k, v in direct.items():
        u = unit(k)
        want = f"{v:.5g} {u}".rstrip()
        if u == "m3/s":
            want += f" ({v * 6e4:.5g} l/min)"
        assert rows[k] == want, k
    assert rows["supply_flow_m3_s"] == "0.0011015 m3/s (66.087 l/min)"
    assert rows["Kyy_N_m"] == "3.2312e+07 N/m"


def test_json_is_predict_exactly(capsys):
    assert main(ARGS + ["--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert got["outputs"] == _direct(AT)  # every digit (json writes floats by repr)
    assert got["at"] == AT and got["out_of_domain"] is False and got["drained_sumps"] == []


def test_flags_extrapolation_and_drained_sumps_in_one_line_each(capsys):
    at = {**AT, "supply_temperature_C": 100.0}  # 30 K above the box [40, 70]: one span
    assert main(["laws", "predict", str(LAWS), "--at",
                 *(f"{k}={v:g}" for k, v in at.items())]) == 0
    out, err = capsys.readouterr()
    with pytest.warns(UserWarning):
        direct = _direct(at)
    drained = [k.removesuffix("_fraction") for k, v in direct.items()
               if re.fullmatch(r"sump\d_fraction", k) and v <= 0]
    assert drained == ["sump4"]
    assert out.splitlines()[1:3] == [
        "  EXTRAPOLATED: the point lies outside the training box",
        "  DRAINED SUMPS: sump4 (a regime the other outputs may not have been fitted on)"]
    # and stderr has the library's two warnings, one line each
    assert [line.split(": ")[:3] for line in err.splitlines()] == [
        ["tpjb", "warning", "laws.predict"]] * 2


def test_far_outside_the_box_is_refused_unless_extrapolate(capsys):
    """A slip of units (issue 29: clearance_m=70, 70 m, gave an eccentricity of 12.9)."""
    far = ARGS[:-1] + ["supply_temperature_C=101"]  # 31 K above [40, 70]: over one span
    assert main(far) == 2
    out, err = capsys.readouterr()
    assert out == "" and err == ("tpjb: error: --at supply_temperature_C=101: more than one span "
                                 "outside the training box [40, 70]; --extrapolate evaluates it "
                                 "anyway\n")
    low = ARGS[:4] + ["speed_rpm=-5000"] + ARGS[5:]  # below the box, more than a span
    assert main(low) == 2 and "speed_rpm=-5000: more than one span" in capsys.readouterr().err
    at = {**AT, "supply_pressure_Pa": 3e6}  # 1.64 spans above the box: refused, then run
    args = ["laws", "predict", str(LAWS), "--at", *(f"{k}={v:g}" for k, v in at.items())]
    assert main(args) == 2
    capsys.readouterr()
    assert main(args + ["--extrapolate", "--json"]) == 0
    out, err = capsys.readouterr()
    assert err.count("\n") == 1 and err.startswith("tpjb: warning: laws.predict: 1 of 1 points "
                                                   "lie outside the fitted range")
    got = json.loads(out)
    assert got["out_of_domain"] is True and got["outputs"]["out_of_box"] == pytest.approx(1.8 / 1.1)
    with pytest.warns(UserWarning):
        assert got["outputs"] == _direct(at)


@pytest.mark.parametrize("items, message", [
    (["speed_rpm=3790"], "--at: missing load_N, supply_pressure_Pa, supply_temperature_C"),
    (ARGS[4:] + ["clearance_m=7e-5"], "--at clearance_m: not a parameter of the model"),
    (ARGS[4:] + ["load_N=900"], "--at load_N: given more than once"),
    (["speed_rpm=fast"], "--at speed_rpm: not a number: 'fast'"),
    (["speed_rpm"], "--at: expected NAME=VALUE, got 'speed_rpm'")])
def test_bad_points_are_one_line_exit_2(items, message, capsys):
    assert main(["laws", "predict", str(LAWS), "--at", *items]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and err.startswith(f"tpjb: error: {message}")
