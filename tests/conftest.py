"""Shared case builders: plain dictionaries as a TOML file would give them."""

import atexit
import copy
import os
import shutil
import tempfile

import pytest

from tpjb.threads import pin_environment

pin_environment()  # one BLAS thread, as the CLI runs, set before any test imports numpy
# the pad-operator cache of this run (and of the CLI processes it starts) in a folder of its
# own, not the user's ~/.cache/tpjb
if "TPJB_CACHE_DIR" not in os.environ:
    os.environ["TPJB_CACHE_DIR"] = tempfile.mkdtemp(prefix="tpjb-test-cache-")
    atexit.register(shutil.rmtree, os.environ["TPJB_CACHE_DIR"], ignore_errors=True)

TEST_RIG = {
    "bearing": {"kind": "tilting_pad", "n_pads": 5, "journal_radius_m": 0.070, "length_m": 0.056,
                "bearing_clearance_m": 7.0e-5, "preload": 0.44, "pad_arc_deg": 56.3,
                "pivot_offset": 0.5, "load_on": "pivot", "pad_thickness_m": 0.019},
    "lubricant": {"nu40_cSt": 43.8, "nu100_cSt": 7.0, "density_kg_m3": 856.0},
    "operating": {"speed_rpm": 8000.0, "load_N": [0.0, -2200.0], "temperature_C": 50.0},
    "solver": {"cavitation": "jfo"},
}


def case_dict(base=TEST_RIG, **sections):
    """A deep copy of ``base`` with the given sections updated key by key."""
    d = copy.deepcopy(base)
    for sec, upd in sections.items():
        d.setdefault(sec, {}).update(upd)
    return d


@pytest.fixture
def rig():
    return case_dict()


def train_test_stores(root, space: dict, n_train: int, n_test: int):
    """A Sobol training store (seed 0) and an LHS test store (seed 3) of the space (a mapping
    as a space TOML gives it), run on one worker under ``root``."""
    from tpjb.training.design import make_design
    from tpjb.training.runner import run
    from tpjb.training.space import make_space
    from tpjb.training.store import Store

    sp = make_space(space)
    out = []
    for name, n, method, seed in (("train", n_train, "sobol", 0), ("test", n_test, "lhs", 3)):
        st = Store(root / name)
        run(make_design(sp, n, method, seed=seed), st, workers=1, progress=False)
        out.append(st)
    return out


def transient_cli(tmp_path, case: dict):
    """``tpjb transient CASE.toml --csv series.csv`` on the case mapping ``case``: (exit code,
    the CSV's path)."""
    from test_config import _toml

    from tpjb.cli import main

    cfg, out = tmp_path / "case.toml", tmp_path / "series.csv"
    cfg.write_text(_toml(case))
    return main(["transient", str(cfg), "--csv", str(out)]), out


def isothermal_laws_plant_text() -> str:
    """examples/network_test_plant_laws.toml on the isothermal Step-1 laws and case (the
    seed's Step-1 setting, ``tpjb.examples.laws_plant("isothermal")``), their paths absolute,
    for the command line: the plant whose findings (a drained optimum without the margin, no
    2 % design at 65 C) the verification and refinement tests hold."""
    import json

    from tpjb.examples import LAWS_PLANT_BEARINGS, path

    text = path("network_test_plant_laws.toml").read_text()
    for tehd, iso in zip(LAWS_PLANT_BEARINGS["tehd"], LAWS_PLANT_BEARINGS["isothermal"]):
        assert f'"{tehd}"' in text
        text = text.replace(f'"{tehd}"', json.dumps(str(path(iso))))
    return text


def isothermal_laws_plant() -> dict:
    from tpjb.examples import laws_plant

    return laws_plant("isothermal")


def disk_rotor_file(folder, *analysis):
    """A 1 m shaft with a 20 kg disk at midspan on two constant bearings (2e7 N/m, 2e3 N s/m)
    over 500-20000 rpm, as a rotor TOML in ``folder`` with the further ``[analysis]`` lines
    given."""
    cfg = folder / "r.toml"
    cfg.write_text("\n".join([
        "[[shaft]]", "length_m = 1.0", "outer_diameter_m = 0.05", "n_elements = 10",
        "[[disk]]", "z_m = 0.5", "mass_kg = 20.0", "transverse_inertia_kg_m2 = 0.05",
        "[[unbalance]]", "z_m = 0.5", "mass_eccentricity_kg_m = 1e-4",
        "[[bearing]]", "z_m = 0.0", "k_N_m = 2e7", "c_N_s_m = 2e3",
        "[[bearing]]", "z_m = 1.0", "k_N_m = 2e7", "c_N_s_m = 2e3",
        "[analysis]", "speeds_rpm = [500.0, 20000.0]", *analysis]))
    return cfg
