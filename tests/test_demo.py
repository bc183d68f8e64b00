"""`tpjb demo` end to end on a small sweep: every stage writes its results, and they hold
the physics each stage promises."""

import json

from tpjb.cli import main


def test_demo_end_to_end(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--samples", "24", "--test-samples", "6",
                 "--workers", "1"]) == 0
    cap = capsys.readouterr()
    text = cap.out
    assert "tpjb demo: done" in text
    # warnings (few runs for the fit's degree) reach the user as one line each, never in
    # Python's format with a source path
    assert "Warning:" not in cap.err and ".py:" not in cap.err
    assert all(line.startswith("tpjb: warning: ") for line in cap.err.splitlines()
               if "warning" in line.lower())
    s = json.loads((out / "summary.json").read_text())
    assert s["sweep"]["train"]["ok"] == 24 and s["sweep"]["test"]["ok"] == 6
    # the flow law follows the full model on runs it was not fitted on
    assert s["laws"]["held_out_max"]["supply_flow_m3_s"] < 0.02
    # the plant's answer: an optimum that meets every constraint at the re-solve, sumps
    # above the margin in the laws, and a full-model verdict; or, where laws fitted on 24
    # runs see no design that holds the sumps, the constraint that cannot be met
    o = s["plant"]["optimum"]
    if "message" in o:
        assert "Infeasible" in o["message"] and "_fraction >=" in o["message"]
        assert (out / "network_optimum.txt").read_text().startswith("no optimum: ")
    else:
        opt = json.loads((out / "network_optimum.json").read_text())
        assert all(c["slack"] >= -1e-8 for c in opt["constraints"])
        assert any("sump4_fraction" in c["name"] for c in opt["constraints"])
        # the TEHD bearings' own limits are constraints of the optimum
        assert any("max_pad_temperature_C <=" in c["name"] for c in opt["constraints"])
        assert any("min_film_thickness_m >=" in c["name"] for c in opt["constraints"])
        assert opt["verification"]["max_constraint_violation"] <= 1e-8
        assert opt["full_model"]["runs"] >= 1
        assert ("confirmed" if opt["full_model"]["passed"] else "NOT confirmed") in text
    # a pump trip can only lower the bearing flows below their steady values
    steady = s["plant"]["steady"]["design"]
    for name, r in s["plant"]["trip"].items():
        assert r["min_flow_l_min"] <= steady[name] + 1e-9
    for f in ("laws.json", "rom.npz", "laws_parity.png", "laws_flow_measured.png",
              "network_transient.png", "network_transient.csv", "network_optimum.txt"):
        assert (out / f).exists(), f
