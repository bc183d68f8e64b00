"""`tpjb demo` end to end on a small sweep: every stage writes its results, and they hold
the physics each stage promises."""

import json

from tpjb.cli import main


def test_demo_end_to_end(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--samples", "24", "--test-samples", "6",
                 "--workers", "1"]) == 0
    text = capsys.readouterr().out
    assert "tpjb demo: done" in text
    s = json.loads((out / "summary.json").read_text())
    assert s["sweep"]["train"]["ok"] == 24 and s["sweep"]["test"]["ok"] == 6
    # the flow law follows the full model on runs it was not fitted on
    assert s["laws"]["held_out_max"]["supply_flow_m3_s"] < 0.02
    # the optimum improves on the start and meets every constraint at the re-solve
    opt = json.loads((out / "network_optimum.json").read_text())
    assert opt["objective_optimum"] < opt["objective_start"]
    assert all(c["slack"] >= -1e-8 for c in opt["constraints"])
    assert opt["verification"]["max_constraint_violation"] <= 1e-8
    # a pump trip can only lower the bearing flows below their steady values
    steady = s["plant"]["steady"]["design"]
    for name, r in s["plant"]["trip"].items():
        assert r["min_flow_l_min"] <= steady[name] + 1e-9
    for f in ("laws.json", "rom.npz", "laws_parity.png", "laws_flow_measured.png",
              "network_transient.png", "network_optimum.png", "network_transient.csv"):
        assert (out / f).exists(), f
