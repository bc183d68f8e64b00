"""Bad input: one-line errors naming the field, exit code 2 from the CLI, nothing written."""

import subprocess
import sys

import pytest
from conftest import case_dict

from tpjb.cli import main
from tpjb.errors import ConfigError
from tpjb.fullmodel import make_case

BAD = [
    ({"bearing": {"bearing_clearance_m": 0.0}}, "bearing.bearing_clearance_m"),
    ({"bearing": {"bearing_clearance_m": -1e-5}}, "bearing.bearing_clearance_m"),
    ({"bearing": {"preload": 1.0}}, "bearing.preload"),
    ({"bearing": {"preload": -0.1}}, "bearing.preload"),
    ({"bearing": {"pad_arc_deg": 80.0}}, "bearing.pad_arc_deg"),
    ({"bearing": {"pivot_offset": 1.0}}, "bearing.pivot_offset"),
    ({"bearing": {"pivot_offset": 0.0}}, "bearing.pivot_offset"),
    ({"lubricant": {"nu40_cSt": None, "nu100_cSt": None, "density_kg_m3": None,
                    "grade": "ISO VG47"}}, "lubricant.grade"),
    ({"operating": {"speed_rpm": 0.0}}, "operating.speed_rpm"),
    ({"operating": {"speed_rpm": -100.0}}, "operating.speed_rpm"),
    ({"operating": {"load_N": [float("nan"), -2200.0]}}, "operating.load_N"),
    ({"bearing": {"journal_radius_m": float("nan")}}, "bearing.journal_radius_m"),
    ({"bearing": {"colour": "red"}}, "colour"),
    ({"solver": {"cavitation": "elrod"}}, "solver.cavitation"),
    ({"bearing": {"kind": "foil"}}, "bearing.kind"),
    ({"bearing": {"pivot_angles_deg": [0.0, 30.0, 144.0, 216.0, 288.0]}}, "bearing.pivot_angles_deg"),
    ({"operating": {"load_N": [0.0, -10**400]}}, "operating.load_N"),  # TOML integers are exact
    # physical bounds: 1e-300 of these ended in LinAlgError / OverflowError tracebacks
    ({"operating": {"speed_rpm": 0.5}}, "operating.speed_rpm: must be >= 1"),
    ({"operating": {"speed_rpm": 1e-300}}, "operating.speed_rpm: must be >= 1"),
    ({"bearing": {"length_m": 1e-300}}, "bearing.length_m: must be >= 0.001"),
    ({"bearing": {"journal_radius_m": 1e-4}}, "bearing.journal_radius_m: must be >= 0.001"),
    ({"bearing": {"bearing_clearance_m": 1e-9}}, "bearing.bearing_clearance_m: must be >= 1e-07"),
]


def _apply(d, upd):
    for sec, kv in upd.items():
        for k, v in kv.items():
            if v is None:
                d[sec].pop(k, None)
            else:
                d[sec][k] = v
    return d


@pytest.mark.parametrize("upd, field", BAD)
def test_bad_input_names_the_field(upd, field):
    with pytest.raises(ConfigError) as err:
        make_case(_apply(case_dict(), upd))
    msg = str(err.value)
    assert field in msg and "\n" not in msg


def test_pad_clearance_below_bearing_clearance_is_refused():
    d = case_dict()
    del d["bearing"]["preload"]
    d["bearing"]["pad_clearance_m"] = 5e-5
    with pytest.raises(ConfigError, match="bearing.pad_clearance_m"):
        make_case(d)


def _toml(d):
    lines = []
    for sec, kv in d.items():
        lines.append(f"[{sec}]")
        for k, v in kv.items():
            lines.append(f"{k} = {v!r}".replace("'", '"') if not isinstance(v, list)
                         else f"{k} = [{', '.join(map(repr, v))}]")
    return "\n".join(lines).replace("nan", "nan")


@pytest.mark.parametrize("upd, field", BAD[:3] + BAD[8:11] + BAD[12:13] + BAD[-1:])
def test_cli_exit_2_one_line_nothing_written(tmp_path, upd, field):
    cfg = tmp_path / "case.toml"
    cfg.write_text(_toml(_apply(case_dict(), upd)))
    out = tmp_path / "plots"
    p = subprocess.run([sys.executable, "-m", "tpjb", "solve", str(cfg), "--plot", str(out)],
                       capture_output=True, text=True)
    assert p.returncode == 2
    assert p.stdout == "" and len(p.stderr.strip().splitlines()) == 1 and field in p.stderr
    assert "Traceback" not in p.stderr and not out.exists()


def test_cli_json_has_the_contract_keys(tmp_path, capsys):
    import json

    cfg = tmp_path / "case.toml"
    cfg.write_text(_toml(case_dict()))
    assert main(["solve", str(cfg), "--json", "--plot", str(tmp_path / "fig")]) == 0
    data = json.loads(capsys.readouterr().out)
    for key in ("eccentricity_ratio", "attitude_angle_deg", "journal_position_m",
                "min_film_thickness_m", "max_pressure_Pa", "pad_tilt_rad", "power_loss_W",
                "flow_in_m3_s", "stiffness_N_m", "damping_N_s_m", "viscosity_Pa_s", "solve_time_s"):
        assert key in data
    assert len(data["pad_tilt_rad"]) == 5 and len(data["stiffness_N_m"]) == 2
    # the film carries the load it was given, and the figures are there
    assert data["load_N"][1] == pytest.approx(-2200.0, rel=1e-6)
    assert sorted(p.name for p in (tmp_path / "fig").iterdir()) == [
        "film_fraction.png", "film_thickness.png", "pressure.png"]


def test_an_answer_the_pads_cannot_carry_is_flagged_in_the_table_and_the_json(tmp_path, capsys):
    """Converged, but beyond the lining: 100x the load puts the peak film pressure above tin
    babbitt's compressive yield point (42 MPa); the nominal load does not."""
    import json

    from tpjb.fullmodel.static import BABBITT_YIELD_PA

    cfg = tmp_path / "case.toml"
    for factor, flagged in ((1.0, False), (100.0, True)):
        d = case_dict()
        d["operating"]["load_N"] = [v * factor for v in d["operating"]["load_N"]]
        cfg.write_text(_toml(d))
        assert main(["solve", str(cfg), "--json"]) == 0
        data = json.loads(capsys.readouterr().out)
        assert (data["max_pressure_Pa"] > BABBITT_YIELD_PA) == flagged
        assert bool(data["warnings"]) == flagged
        if flagged:
            assert data["warnings"][0].startswith("peak film pressure ")
            assert main(["solve", str(cfg)]) == 0
            assert "WARNING: peak film pressure" in capsys.readouterr().out


def test_a_solve_past_its_wall_time_budget_ends_with_exit_3_naming_it(tmp_path, capsys):
    """[solver] max_time_s bounds the solve: a budget shorter than one Newton iteration stops
    it at the first check, with the budget and the last residual; the retries (load
    continuation) do not swallow it."""
    cfg = tmp_path / "case.toml"
    cfg.write_text(_toml(case_dict(solver={"max_time_s": 1e-6})))
    assert main(["solve", str(cfg)]) == 3
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and err.startswith("tpjb: no solution: static equilibrium: stopped at "
                                             "the wall-time budget of 1e-06 s ([solver] "
                                             "max_time_s), last scaled residual ")
    assert make_case(case_dict()).solver.max_time_s == 120.0
    for bad in (0.0, -1.0, 1e7):
        with pytest.raises(ConfigError, match="solver.max_time_s: must be > 0"):
            make_case(case_dict(solver={"max_time_s": bad}))


def test_a_viscosity_or_load_beyond_any_bearings_is_bad_input(tmp_path, capsys):
    """A viscosity grade of nu40 = 1e308 cSt inflated the residual's scale until a film force
    of 5e95 N against 2200 N applied passed as converged (exit 0); a load of 1e155 N
    overflowed the load's norm and a centred journal passed after 0 iterations. The
    self-check now refuses such answers (tests/test_selfcheck.py), and the inputs themselves
    have physical bounds, stated in the error."""
    cfg = tmp_path / "case.toml"
    d = case_dict()
    d["lubricant"]["nu40_cSt"] = 1e308
    cfg.write_text(_toml(d))
    assert main(["solve", str(cfg)]) == 2
    assert "lubricant.nu40_cSt: must be >= 0.5 and < 100000, got 1e+308" in capsys.readouterr().err
    cfg.write_text(_toml(case_dict(operating={"load_N": [0.0, -1.0e155]})))
    assert main(["solve", str(cfg)]) == 2
    assert "operating.load_N[1]: must be > -1e+09 and < 1e+09" in capsys.readouterr().err


def test_cli_reports_no_equilibrium_with_exit_3(tmp_path):
    cfg = tmp_path / "case.toml"
    cfg.write_text(_toml(case_dict(operating={"load_N": [0.0, -1.0e8]})))
    p = subprocess.run([sys.executable, "-m", "tpjb", "solve", str(cfg)],
                       capture_output=True, text=True)
    assert p.returncode == 3 and "Traceback" not in p.stderr
    assert "min_film_m" in p.stderr or "residual" in p.stderr


SUPPLY = {"supply_pressure_Pa": 5e5, "orifice_diameter_m": 0.004, "leakage_area_m2": 1.1e-3,
          "leakage_Cd": 0.0178, "sump_volume_m3": 1.5e-4}
BAD_SUPPLY = [
    ({"supply": {"orifice_Cd": 1.5}}, "supply.orifice_Cd"),
    ({"supply": {"orifice_Cd": 1e-300}}, "supply.orifice_Cd: must be >= 0.0001"),
    ({"supply": {"leakage_Cd": 1e-300}}, "supply.leakage_Cd: must be >= 0.0001"),
    ({"supply": {"orifice_diameter_m": 1e-300}}, "supply.orifice_diameter_m: must be >= 1e-05"),
    ({"supply": {"leakage_Cd": None}}, "supply.leakage_Cd"),
    ({"supply": {"supply_pressure_Pa": -1.0}}, "supply.supply_pressure_Pa"),
    ({"supply": {"orifices_per_sump": 0}}, "supply.orifices_per_sump"),
    ({"operating": {"sump_pressure_Pa": 1e4}}, "operating.sump_pressure_Pa"),
    ({"transient": {"start": "warm"}}, "transient.start"),
    ({"transient": {"journal": "orbit", "orbit_center_m": [0.0, -5e-5],
                    "orbit_amplitude_m": [3e-5, 3e-5]}}, "transient.orbit_amplitude_m"),
    ({"transient": {"supply_pressure_schedule": [[1.0, 5e5], [0.5, 4e5]]}},
     "transient.supply_pressure_schedule"),
    ({"rotor_fraction": {"mass_kg": 0.0}}, "rotor_fraction.mass_kg"),
    ({"transient": {"dt": 1.0}}, "dt"),
]


@pytest.mark.parametrize("upd, field", BAD_SUPPLY)
def test_bad_supply_and_transient_input_names_the_field(upd, field):
    d = case_dict(supply=SUPPLY, transient={}, rotor_fraction={"mass_kg": 100.0})
    with pytest.raises(ConfigError) as err:
        make_case(_apply(d, upd))
    msg = str(err.value)
    assert field in msg and "\n" not in msg


def _thermal_case(**sections):
    d = case_dict(model={"physics": "tehd"}, **sections)
    d["operating"].pop("temperature_C")
    d["operating"]["supply_temperature_C"] = 40.0
    return d


BAD_THERMAL = [
    ({"model": {"physics": "thermal"}}, "model.physics"),
    ({"operating": {"supply_temperature_C": None}}, "operating.supply_temperature_C"),
    ({"operating": {"temperature_C": 50.0}}, "operating.temperature_C"),
    ({"operating": {"supply_temperature_C": 400.0}}, "operating.supply_temperature_C"),
    ({"thermal": {"back_h_W_m2K": -5.0}}, "thermal.back_h_W_m2K"),
    ({"thermal": {"pad_poisson": 0.6}}, "thermal.pad_poisson"),
    ({"thermal": {"journal_temperature_C": "hot"}}, "thermal.journal_temperature_C"),
    ({"thermal": {"relaxation": 0.0}}, "thermal.relaxation"),
    ({"thermal": {"emissivity": 0.9}}, "emissivity"),
    ({"pivot": {"kind": "hertz"}}, "pivot.pad_radius_m"),
    ({"pivot": {"kind": "linear", "stiffness_N_m": -1.0}}, "pivot.stiffness_N_m"),
    ({"turbulence": {"model": "k-epsilon"}}, "turbulence.model"),
    ({"turbulence": {"model": "ng_pan", "re_lo": 2000.0, "re_hi": 1000.0}}, "turbulence.re_hi"),
]


@pytest.mark.parametrize("upd, field", BAD_THERMAL)
def test_bad_thermal_input_names_the_field(upd, field):
    d = _thermal_case(thermal={}, pivot={}, turbulence={})
    for sec, kv in upd.items():
        d.setdefault(sec, {})
    with pytest.raises(ConfigError) as err:
        make_case(_apply(d, upd))
    msg = str(err.value)
    assert field in msg and "\n" not in msg


def test_thermal_sections_need_a_thermal_model():
    d = case_dict(thermal={"back_h_W_m2K": 50.0})
    with pytest.raises(ConfigError, match="thermal"):
        make_case(d)
    d = case_dict(operating={"supply_temperature_C": 40.0})
    with pytest.raises(ConfigError, match="operating.supply_temperature_C"):
        make_case(d)


def test_cli_json_has_the_thermal_keys(tmp_path, capsys):
    import json

    cfg = tmp_path / "case.toml"
    cfg.write_text(_toml(_thermal_case(bearing={"bearing_clearance_m": 1.24e-4,
                                                "preload": 0.36})))
    assert main(["solve", str(cfg), "--json", "--plot", str(tmp_path / "fig")]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["physics"] == "tehd"
    assert len(data["outlet_temperature_C"]) == 5
    # hot oil leaves every pad; the hottest point of the pads is above every outlet mean
    assert min(data["outlet_temperature_C"]) > 40.0
    assert data["max_pad_temperature_C"] >= max(data["outlet_temperature_C"])
    assert 0 < data["effective_clearance_m"] < 1.24e-4  # the hot journal grew into it
    assert {"film_temperature.png", "pad_temperature.png", "deformation.png",
            "midlines.png"} <= {p.name for p in (tmp_path / "fig").iterdir()}


def test_cli_reports_thermal_runaway_with_exit_3(tmp_path):
    """With Cb = 0.070 mm the adiabatic journal's growth (~45 um) closes the clearance
    faster than the film can cool: no steady TEHD state, reported as such."""
    cfg = tmp_path / "case.toml"
    cfg.write_text(_toml(_thermal_case()))
    p = subprocess.run([sys.executable, "-m", "tpjb", "solve", str(cfg)],
                       capture_output=True, text=True)
    assert p.returncode == 3 and "Traceback" not in p.stderr
    assert "no steady tehd state" in p.stderr and "runaway" in p.stderr


@pytest.mark.parametrize("error", ["LinAlgError", "OverflowError"])
def test_a_numerical_breakdown_left_in_a_solver_is_exit_3_in_one_line(tmp_path, capsys,
                                                                        monkeypatch, error):
    import numpy as np

    import tpjb.fullmodel.static as static

    exc = np.linalg.LinAlgError("SVD did not converge") if error == "LinAlgError" else \
        OverflowError(34, "Numerical result out of range")

    def broken(case, progress=None):
        raise exc

    monkeypatch.setattr(static, "solve_static", broken)
    cfg = tmp_path / "case.toml"
    cfg.write_text(_toml(case_dict()))
    assert main(["solve", str(cfg)]) == 3
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and err.startswith(f"tpjb: no solution: numerical breakdown ({error}")
    monkeypatch.setenv("TPJB_DEBUG", "1")
    with pytest.raises(type(exc)):
        main(["solve", str(cfg)])


def test_a_mesh_that_cannot_fit_in_memory_is_refused_before_any_work(tmp_path, capsys,
                                                                      monkeypatch):
    import tpjb.fullmodel.film.reynolds as reynolds
    import tpjb.fullmodel.resources as resources

    def no_film(*args, **kwargs):
        raise AssertionError("a film was built before the refusal")

    monkeypatch.setattr(resources, "available_bytes", lambda: 2e9)
    monkeypatch.setattr(reynolds.PadGrid, "__init__", no_film)
    cfg = tmp_path / "case.toml"
    cfg.write_text(_toml(case_dict(solver={"n_theta": 2000, "n_z": 1000})))
    assert main(["solve", str(cfg)]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and err.startswith("tpjb: error: solver.n_theta, solver.n_z: a 2000 x "
                                             "1000 mesh on 5 pad(s) needs about 720 GB")
    assert "more than the 2 GB available" in err


def test_the_memory_estimate_covers_what_a_solve_takes():
    """The peak of the memory a 240 x 80 solve allocates (tracemalloc: numpy's arrays, the
    banded LU factors among them) is within the estimate the refusal uses, and more than half
    of its film part: the estimate neither misses nor refuses twice too early."""
    import tracemalloc

    import tpjb
    from tpjb.fullmodel.resources import BASE_BYTES, film_memory_bytes

    case = make_case(case_dict(solver={"n_theta": 240, "n_z": 80}))
    tracemalloc.start()
    try:
        tpjb.solve(case)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    estimate = film_memory_bytes(5, 240, 80)
    assert 0.5 * (estimate - BASE_BYTES) < peak <= estimate, (peak, estimate)
