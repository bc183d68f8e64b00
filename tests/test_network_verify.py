"""Surrogate optima held to the full model: validity constraints in the network optimiser
(sump margins, training box) and the full-model verification of the optimum, on the test
plant with the isothermal Step-1 laws (tests/test_tehd_plant.py has the TEHD ones)."""

import json
import re
from pathlib import Path

import pytest

from tpjb.cli import main
from tpjb.errors import ConfigError, ConvergenceError
from tpjb.surrogates.network import make_network
from tpjb.surrogates.network.optimise import optimise
from tpjb.workflows.verify import verify_optimum

from conftest import isothermal_laws_plant, isothermal_laws_plant_text

ROOT = Path(__file__).resolve().parents[1]
PLANT = ROOT / "examples" / "network_test_plant_laws.toml"


def plant(**optimise_keys):
    data = isothermal_laws_plant()
    data["optimise"] = {**data["optimise"], **optimise_keys}
    return make_network(data, PLANT.parent)


def test_a_drained_optimum_cannot_pass_silently():
    """With the sump margin relaxed, the laws' optimum drains sumps of the full model (the
    issue's finding): the verification says so, and the CLI exits 4 with one line."""
    net = plant(min_sump_pressure_fraction=0.0)
    res = optimise(net)
    assert res.validity["relaxed"] == ["sump margin (min_sump_pressure_fraction = 0)"]
    v = verify_optimum(net, res, tolerances={"flow": 0.02, "coefficients": 0.05})
    assert not v["passed"]
    assert v["runs"] == len(res.cases)  # the two identical bearings share one run per case
    for case in res.cases:
        for b in ("bearing_NDE", "bearing_DE"):
            e = v["cases"][case][b]
            f = e["full_model"]["sump_fractions"]
            assert min(f) < 0.02 and any("sump" in m for m in e["failures"])
            # the point is the network's: the supply pressure the optimum leaves the bearing
            r = next(s for s in res.steady if s.case == case)
            assert e["point"]["supply_pressure_Pa"] == r.values[f"{b}.supply_pressure_Pa"]
            # the flows agree (the flow law holds on drained sumps too)
            assert abs(e["errors"]["supply_flow_m3_s"]) < 0.02


def test_cli_verify_exit_4_and_json_key(tmp_path, capsys):
    text = isothermal_laws_plant_text()  # written elsewhere: absolute paths
    text = re.sub(r"(?m)^min_sump_pressure_fraction = .*$", "min_sump_pressure_fraction = 0.0", text)
    net_file = tmp_path / "plant.toml"
    net_file.write_text(text)
    assert main(["network", "optimise", str(net_file), "--json"]) == 4
    cap = capsys.readouterr()
    out = json.loads(cap.out)
    assert out["full_model"]["passed"] is False
    assert set(out["full_model"]["cases"]) == {"design", "high_temperature"}
    last = cap.err.strip().splitlines()[-1]
    assert last.startswith("tpjb: not confirmed by the full model: bearing_NDE [design]")


def test_an_optimum_without_a_full_model_case_is_not_confirmed(tmp_path, capsys):
    """A surrogate bearing that names no full-model case leaves the optimum unchecked: not an
    answer (exit 4, saying why), unless the user skips the check (--no-verify), and then the
    output says the optimum is not confirmed."""
    data = isothermal_laws_plant()
    del data["bearing"][1]["case"]
    net = make_network(data, PLANT.parent)
    v = verify_optimum(net, optimise(net))
    assert v["passed"] is False and v["runs"] == 0
    assert v["failures"] == ["bearing 'bearing_DE' names no full-model case, so the optimum "
                             "cannot be checked (give its [[bearing]] case = FILE, the "
                             "bearing's tpjb case)"]
    text = isothermal_laws_plant_text()
    net_file = tmp_path / "plant.toml"
    net_file.write_text(text)
    assert main(["network", "optimise", str(net_file), "--no-verify"]) == 0
    out = capsys.readouterr().out
    assert out.rstrip().endswith("NOT CONFIRMED by the full model (--no-verify): the "
                                 "surrogates' optimum is unchecked")


def test_a_case_outside_the_surrogate_box_is_refused_unless_relaxed():
    data = isothermal_laws_plant()
    data["case"][0]["speed_rpm"] = 7000.0  # the laws' box: 2000 .. 6000 rpm
    with pytest.raises(ConfigError, match=r"speed_rpm = 7000 outside the training box \[2000, "
                                          r"6000\].*inside_box = false"):
        optimise(make_network(data, PLANT.parent))
    data["optimise"].update(inside_box=False, min_sump_pressure_fraction=0.0)
    res = optimise(make_network(data, PLANT.parent))
    assert "training box (inside_box = false)" in res.validity["relaxed"]
    assert any("outside the training range" in w for w in res.steady[0].warnings)



def test_the_bundled_plant_s_constrained_optimum_holds_in_the_full_model():
    """The plant's margin (0.5 %, its TOML says why) plus the backoff binds the top sump at
    65 C in the laws; the full model then confirms every sump, the flows and K, C."""
    net = plant()
    res = optimise(net)
    margin = res.validity["min_sump_pressure_fraction"]
    held = margin + res.validity["sump_backoff_fraction"]
    assert margin == 0.005 and res.validity["relaxed"] == []
    for r in res.steady:
        for b in ("bearing_NDE", "bearing_DE"):
            fractions = [r.values[f"{b}.sump{i}_fraction"] for i in range(1, 5)]
            assert min(fractions) >= held * (1 - 1e-9)
            assert r.values[f"{b}.sump1_pressure_Pa"] == pytest.approx(
                fractions[0] * r.values[f"{b}.supply_pressure_Pa"], rel=1e-6)  # p_eff ~ p
    assert any("sump4_fraction >= 0.75 % of supply [high_temperature]" in a for a in res.active)
    v = verify_optimum(net, res)
    assert v["passed"], v["failures"]
    for bearings in v["cases"].values():
        for e in bearings.values():
            assert min(e["full_model"]["sump_fractions"]) >= margin
            assert abs(e["errors"]["supply_flow_m3_s"]) <= 0.02
            assert max(abs(e["errors"][k]) for k in e["errors"] if k[0] in "KC") <= 0.05


def test_a_margin_no_design_can_hold_is_an_infeasible_problem_naming_the_sump():
    """2 % (the default) is beyond this plant at 65 C (the full model's sump 4 stays below
    1.9 % up to 12 bar): no optimum, and the message names the sump constraint."""
    with pytest.raises(ConvergenceError, match=r"Infeasible.*sump4_fraction >= 2.25 % of supply"):
        optimise(plant(min_sump_pressure_fraction=0.02))


@pytest.mark.filterwarnings("ignore:laws.predict")
def test_a_state_outside_the_oil_s_range_is_no_solution():
    """A 6 mm, 100 m riser starves the bearings (a few Pa of supply pressure, far below the
    laws' 1 bar): the equations' root has their oil leave above 250 C, where the property
    laws are held at their edge. That is the state of no oil, not an answer: no solution,
    naming the hottest node and the range."""
    data = isothermal_laws_plant()
    riser = next(b for b in data["branch"] if b["name"] == "riser")
    riser.update(diameter_m=0.006, length_m=100.0)
    with pytest.raises(ConvergenceError, match=r"case 'design': no physical steady state: "
                       r"node '\w+' at [\d.]+ C, outside the oil's property range \[-30, 250\] C"):
        make_network(data, PLANT.parent).solve("design")
