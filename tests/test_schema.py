"""The one config reader (tpjb.schema): for every file kind an unknown key is refused in one
line, named as typed, with the closest admissible key; bools are not numbers; each field's
range holds at every entry that sets it (a file, [case.set], a set event, an optimiser's
bound, a command-line option); rotors the analysis cannot support are refused."""

import json
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import case_dict, disk_rotor_file

from tpjb.cli import main
from tpjb.errors import ConfigError
from tpjb.fullmodel import make_case
from tpjb.schema import Int, List, Num, Obj, read_toml

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def _refused(fn, *args) -> str:
    with pytest.raises(ConfigError) as e:
        fn(*args)
    msg = str(e.value)
    assert "\n" not in msg, msg
    return msg


def test_a_table_refuses_the_unknown_key_first_then_a_missing_one_then_a_value():
    spec = Obj({"mass_kg": Num(ge=0.0), "n": Int(ge=1, le=3)}, defaults={"n": 1})
    # the misspelled required key is named as typed, not reported as the missing one
    assert _refused(spec, {"mass_kgg": 1.0}, "disk[0]") == \
        "disk[0].mass_kgg: unknown key; did you mean 'mass_kg'?"
    assert _refused(spec, {"colour": 1.0}, "disk[0]") == \
        "disk[0].colour: unknown key (admissible: mass_kg, n)"
    assert _refused(spec, {}, "disk[0]") == "disk[0].mass_kg: required (a number >= 0)"
    assert spec({"mass_kg": 2}, "disk[0]") == {"mass_kg": 2.0, "n": 1}
    assert _refused(spec, {"mass_kg": -1.0}, "d") == "d.mass_kg: must be >= 0, got -1.0"
    assert _refused(spec, {"mass_kg": float("inf")}, "d") == \
        "d.mass_kg: must be a finite number, got inf"


@pytest.mark.parametrize("value", [True, False])
def test_a_bool_is_not_a_number(value):
    assert _refused(Num(), value, "x") == f"x: must be a number, got {value}"
    assert _refused(Int(ge=0, le=9), value, "x").startswith("x: must be an integer")
    assert _refused(List(Num()), [value, 2], "speeds_rpm") == \
        f"speeds_rpm[0]: must be a number, got {value}"


def test_the_case_file_refuses_an_unknown_key_suggesting_the_closest():
    d = case_dict()
    d["bearing"]["pad_arc_dg"] = d["bearing"].pop("pad_arc_deg")
    assert _refused(make_case, d) == "bearing.pad_arc_dg: unknown key; did you mean 'pad_arc_deg'?"
    assert _refused(make_case, case_dict(operating={"speed_rpm": True})) == \
        "operating.speed_rpm: must be a number, got True"
    d = case_dict(solvr={"n_z": 4})
    assert _refused(make_case, d) == "solvr: unknown section; did you mean 'solver'?"


def test_the_case_file_names_itself(tmp_path, capsys):
    cfg = tmp_path / "case.toml"
    cfg.write_text((EXAMPLES / "test_rig_5pad_lop.toml").read_text()
                   .replace("speed_rpm", "sped_rpm", 1))
    assert main(["solve", str(cfg)]) == 2
    assert capsys.readouterr().err == (f"tpjb: error: {cfg}: operating.sped_rpm: unknown key; "
                                       "did you mean 'speed_rpm'?\n")


def test_the_space_file_refuses_an_unknown_key_suggesting_the_closest(tmp_path):
    from tpjb.training.space import load_space

    space = tmp_path / "space.toml"
    text = (EXAMPLES / "test_rig_space.toml").read_text()
    space.write_text(text.replace('case = "', f'case = "{EXAMPLES}/'))
    assert load_space(space).names  # the bundled space, its case by absolute path
    space.write_text(text.replace('case = "', f'case = "{EXAMPLES}/').replace("high =", "hihg =", 1))
    msg = _refused(load_space, space)
    assert msg.startswith(f"{space}: parameters.") and msg.endswith(
        ".hihg: unknown key; did you mean 'high'?")


def test_the_network_file_refuses_an_unknown_key_suggesting_the_closest():
    from tpjb.surrogates.network import make_network

    d = read_toml(EXAMPLES / "network_test_plant.toml", "network")
    d["bearing"][0]["n_hole"] = d["bearing"][0].pop("n_holes")
    assert _refused(make_network, d, EXAMPLES) == \
        "bearing 'bearing_NDE'.n_hole: unknown key; did you mean 'n_holes'?"


def test_the_laws_file_refuses_an_unknown_key_suggesting_the_closest(tmp_path):
    from tpjb.surrogates.laws.bearing import load

    d = json.loads((EXAMPLES / "gejb200m05_laws.json").read_text())
    d["constants"]["n_pad"] = d["constants"].pop("n_pads")
    path = tmp_path / "laws.json"
    path.write_text(json.dumps(d))
    assert _refused(load, path) == \
        f"laws: {path}: constants.n_pad: unknown key; did you mean 'n_pads'?"


ROTOR_LINES = {  # the typos that ran on defaults with exit 0, and values beyond any rotor
    "n_speed = 5": "analysis.n_speed: unknown key; did you mean 'n_speeds'?",
    "response_z = [0.5]": "analysis.response_z: unknown key; did you mean 'response_z_m'?",
    "response_z_m = 0.5": "analysis.response_z_m: must be a list, got 0.5",
    "speeds_rpm = [500.0, inf]": "analysis.speeds_rpm[1]: must be a finite number, got inf",
    'speeds_rpm = ["a", 2000.0]': "analysis.speeds_rpm[0]: must be a number, got 'a'",
    "speeds_rpm = [true, 2]": "analysis.speeds_rpm[0]: must be a number, got True",
    "speeds_rpm = [500.0, 1e300]": "analysis.speeds_rpm[1]: must be > 0 and <= 1e+06, got 1e+300",
    "[damping]\nbeta = 2e-5": "damping.beta: unknown key; did you mean 'beta_s'?",
    "[damping]\nbeta_s = 1e300": "damping.beta_s: must be >= 0 and <= 0.1, got 1e+300",
    "[material]\nE = 2e11": "material.E: unknown key; did you mean 'E_Pa'?",
    "[[disk]]\nz_m = 0.5\nmass_kgg = 1.0": "disk[1].mass_kgg: unknown key; did you mean "
                                          "'mass_kg'?",
    "[[disk]]\nz_m = 0.5\nmass_kg = 1e300": "disk[1].mass_kg: must be >= 0 and <= 1e+06, got "
                                           "1e+300",
    "[[disk]]\nz_m = 0.5\nmass_kg = 1.0\nc_Ns_m = 1e9": "disk[1].c_Ns_m: unknown key "
                                                       "(admissible: z_m, mass_kg, "
                                                       "polar_inertia_kg_m2, "
                                                       "transverse_inertia_kg_m2)",
}


def _rotor(tmp_path, *extra):
    """The shared disk rotor with ``extra`` lines after its [analysis] table."""
    cfg = disk_rotor_file(tmp_path, "n_speeds = 5")
    cfg.write_text(cfg.read_text() + "\n" + "\n".join(extra) + "\n")
    return cfg


@pytest.mark.parametrize("line", ROTOR_LINES)
def test_a_rotor_typo_or_an_absurd_value_is_exit_2_in_one_line(tmp_path, capsys, line):
    cfg = _rotor(tmp_path, line)
    if line.startswith("speeds_rpm"):  # instead of the file's own
        cfg.write_text(cfg.read_text().replace("speeds_rpm = [500.0, 20000.0]\n", ""))
    assert main(["rotor", str(cfg)]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and captured.err == f"tpjb: error: {cfg}: {ROTOR_LINES[line]}\n"


def test_the_rotor_typos_are_exit_2_from_the_command(tmp_path):
    cfg = _rotor(tmp_path, "[[unbalance]]\nz_m = 0.5\nmass_eccentricity_kg_m = 1e-4\n"
                           "phase = 90.0")
    p = subprocess.run([sys.executable, "-m", "tpjb", "rotor", str(cfg)], capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == 2 and p.stdout == ""
    assert p.stderr == f"tpjb: error: {cfg}: unbalance[1].phase: unknown key; did you mean " \
                       "'phase_deg'?\n"


@pytest.mark.parametrize("options, message", [
    (["--modes", "0"], "--modes: must be an integer in [1, 44], got 0"),
    (["--modes", "-3"], "--modes: must be an integer in [1, 44], got -3"),
    (["--modes", "1000000000000"], "--modes: must be an integer in [1, 44], got 1000000000000"),
    (["--runup", "--runup-time", "1e9"], "--runup-time: must be > 0 and < 10000, got 1000000000.0"),
    (["--static", "inf"], "--static: must be a finite number, got inf"),
])
def test_rotor_options_hold_the_ranges_of_the_file(tmp_path, capsys, options, message):
    assert main(["rotor", str(_rotor(tmp_path)), *options]) == 2
    assert capsys.readouterr().err == f"tpjb: error: {message}\n"


def test_a_rotor_on_one_support_or_two_bearings_on_one_node_is_refused(tmp_path, capsys):
    text = disk_rotor_file(tmp_path, "n_speeds = 5").read_text()
    one = tmp_path / "one.toml"
    one.write_text(text.replace("[[bearing]]\nz_m = 1.0\nk_N_m = 2e7\nc_N_s_m = 2e3\n", ""))
    assert main(["rotor", str(one)]) == 2
    assert capsys.readouterr().err == (
        f"tpjb: error: {one}: bearing: the analysis needs at least two [[bearing]] supports (a "
        "rotor on one support has a rigid-body mode), got 1\n")
    same = tmp_path / "same.toml"
    same.write_text(text.replace("z_m = 1.0\nk_N_m", "z_m = 0.0\nk_N_m"))
    assert main(["rotor", str(same)]) == 2
    assert capsys.readouterr().err == (
        f"tpjb: error: {same}: bearing[1].z_m: on the node of bearing[0] (z = 0 m); two "
        "bearings on one node are one support\n")
    both = tmp_path / "both.toml"
    both.write_text(text.replace("k_N_m = 2e7", 'k_N_m = 2e7\ncase = "c.toml"', 1))
    assert main(["rotor", str(both)]) == 2
    assert "bearing[0]: give case (a bearing case file) or k_N_m" in capsys.readouterr().err


def _plant():
    d = read_toml(EXAMPLES / "network_test_plant.toml", "network")
    d["bearing"][0]["restrictor_diameter_m"] = 0.012
    return d


RESTRICTOR = "bearing_NDE.restrictor_diameter_m"


@pytest.mark.parametrize("edit, message", [
    (lambda d: d["case"][0].setdefault("set", {}).update({RESTRICTOR: -0.012}),
     f"case 'design'.set.{RESTRICTOR}: must be > 0 and < 1, got -0.012"),
    (lambda d: d["case"][0].setdefault("set", {}).update({"bearing_NDE.restrictor_diametre_m": 0.01}),
     "case 'design'.set.bearing_NDE.restrictor_diametre_m: unknown parameter; did you mean "
     f"'{RESTRICTOR}'?"),
    (lambda d: d["case"][0].update(speed_rpm=True), "case 'design'.speed_rpm: must be a number, "
                                                    "got True"),
    (lambda d: d["optimise"]["variables"].update({RESTRICTOR: [-0.012, 0.02]}),
     f"optimise.variables.{RESTRICTOR}[0]: must be > 0 and < 1, got -0.012"),
    (lambda d: d["optimise"]["variables"].update({"pcv.setpoint_Pa": [-1e5, 7e5]}),
     "optimise.variables.pcv.setpoint_Pa[0]: must be > 0 and < 1e+10, got -100000.0"),
])
def test_case_set_and_optimiser_bounds_hold_the_fields_ranges(edit, message):
    """A restrictor of -0.012 m was solved as +0.012 m (the law squares the diameter)."""
    from tpjb.surrogates.network import make_network
    from tpjb.surrogates.network.optimise import _setup

    d = _plant()
    edit(d)

    def build():
        _setup(make_network(d, EXAMPLES), None, None, None)

    assert _refused(build) == message


def test_a_set_event_holds_its_parameters_range():
    from tpjb.surrogates.network import make_network
    from tpjb.surrogates.network.dynamics import Event, simulate

    d = _plant()
    d["simulate"]["event"] = [{"t_s": 1.0, "action": "set", "parameter": RESTRICTOR,
                               "value": -0.012}]
    net = make_network(d, EXAMPLES)
    assert _refused(simulate, net) == "simulate.event[0].value: must be > 0 and < 1, got -0.012"
    net = make_network(_plant(), EXAMPLES)
    assert _refused(simulate, net, None, None, None, [Event(1.0, "set", RESTRICTOR, -0.012)]) == \
        "events[0].value: must be > 0 and < 1, got -0.012"
    d = _plant()
    d["simulate"]["event"] = [{"t_s": 1.0, "action": "trip", "pmp": "pump_A"}]
    assert _refused(simulate, make_network(d, EXAMPLES)) == \
        "simulate.event[0].pmp: unknown key; did you mean 'pump'?"


def test_the_transient_t_end_option_holds_the_files_range(capsys):
    assert main(["transient", str(EXAMPLES / "test_rig_5pad_lop.toml"), "--t-end", "inf"]) == 2
    assert capsys.readouterr().err == "tpjb: error: --t-end: must be a finite number, got inf\n"


def test_docs_config_md_holds_the_generated_key_tables():
    from tpjb.workflows.config_docs import DOC, current

    text = DOC.read_text(encoding="utf-8")
    assert current(text) == text, "run: python -m tpjb.workflows.config_docs"
    assert "| `beta_s` | 0 | a number >= 0 and <= 0.1 |" in text


def test_every_case_key_is_in_the_generated_tables():
    from tpjb.fullmodel.config import SECTIONS
    from tpjb.workflows.config_docs import DOC

    text = DOC.read_text(encoding="utf-8")
    for sec, table in SECTIONS.items():
        for key in (table.fields if table is not None else ()):
            assert f"| `{key}` |" in text, (sec, key)
    assert SECTIONS["solver"].defaults["n_theta"] == 30  # the Solver dataclass's default
