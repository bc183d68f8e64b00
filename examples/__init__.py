"""The bundled example cases, shipped as package data so that an installed ``tpjb`` (and
``tpjb demo``) finds them: ``tpjb.examples.path("test_rig_5pad_lop.toml")``; ``tpjb
examples`` lists them (``CASES``) and copies them into a folder (``copy``)."""

from pathlib import Path

FOLDER = Path(__file__).resolve().parent

# every bundled file with its one-line description: what `tpjb examples` prints
# (tests/test_examples.py holds it to the files in FOLDER)
CASES = {
    "test_rig_5pad_lop.toml": "the seed's test-rig bearing (Table 6.2: 5 pads, load on pivot, "
                              "8000 rpm, 2200 N), isothermal",
    "test_rig_tehd.toml": "the same bearing with the seed's Step-3 TEHD physics (VG46 at 40 C)",
    "fillon1992_4pad_lbp.toml": "the 4-pad load-between-pivots bearing of Fillon, Bligoud & "
                                "Frene (1992), TEHD",
    "gejb200m05_step1.toml": "the seed's Step-1 bearing GEJB200M-05 (Table 7.1) on its four "
                             "supply sumps",
    "gejb200m05_step1_calibrated.toml": "the same, its supply calibrated on the 12 measured "
                                        "flows (tpjb calibrate flow-rates)",
    "gejb200m05_step1_tehd.toml": "the calibrated Step-1 bearing with the full TEHD physics "
                                  "(30 mm steel pads, ASSUMED)",
    "test_rig_space.toml": "training space: the TEHD test-rig bearing over speed, load, supply "
                           "pressure and temperature",
    "test_rig_geometry_space.toml": "training space: the test-rig bearing over speed, load and "
                                    "geometry",
    "test_rig_tehd_geometry_space.toml": "training space: the TEHD test-rig bearing over speed, "
                                         "load and geometry",
    "gejb200m05_space.toml": "training space: the Step-1 bearing over speed, load, supply "
                             "pressure and temperature",
    "gejb200m05_calibrated_space.toml": "training space: the same over the calibrated case",
    "gejb200m05_tehd_space.toml": "training space: the same box over the TEHD Step-1 bearing",
    "gejb200m05_laws.json": "heuristic laws fitted on gejb200m05_space.toml (256 runs), "
                            "isothermal film",
    "gejb200m05_tehd_laws.json": "heuristic laws fitted on gejb200m05_tehd_space.toml (256 "
                                 "TEHD runs), with pad temperature, drain heat and film",
    "gejb200m05_tehd_rom.npz": "reduced model (POD + RBF, with its fields) on the same 256 "
                               "TEHD runs",
    "gejb200m05_calibrated_laws.json": "heuristic laws fitted on "
                                       "gejb200m05_calibrated_space.toml, with the calibrated "
                                       "flow's uncertainty (supply_flow_std_m3_s)",
    "test_rig_rotor.toml": "the seed's test-rig rotor on two full-model bearings",
    "network_test_plant.toml": "the seed's lube-oil test plant, ideal-orifice bearings",
    "network_test_plant_laws.toml": "the same plant with the TEHD Step-1 laws as its bearings",
    "network_10_bearings.toml": "a plant with 10 bearings on one header",
}


# what each physics puts behind the test plant's bearings: the laws and their full-model case
LAWS_PLANT_BEARINGS = {"tehd": ("gejb200m05_tehd_laws.json", "gejb200m05_step1_tehd.toml"),
                       "isothermal": ("gejb200m05_laws.json", "gejb200m05_step1.toml")}


def laws_plant(physics: str = "tehd") -> dict:
    """The test plant of ``network_test_plant_laws.toml`` as a mapping, its bearings on the
    TEHD laws (as bundled) or on the isothermal Step-1 laws (``"isothermal"``: the film at
    the supply temperature, the seed's Step-1 setting); for
    ``make_network(d, tpjb.examples.FOLDER)``."""
    import tomllib

    if physics not in LAWS_PLANT_BEARINGS:
        from tpjb.errors import ConfigError

        raise ConfigError(f"examples.laws_plant: physics must be one of "
                          f"{', '.join(LAWS_PLANT_BEARINGS)}, got {physics!r}")
    d = tomllib.loads(path("network_test_plant_laws.toml").read_text())
    laws, case = LAWS_PLANT_BEARINGS[physics]
    for b in d["bearing"]:
        b.update(file=laws, case=case)
    return d


def path(name: str) -> Path:
    """The bundled file ``name`` (e.g. ``"gejb200m05_space.toml"``)."""
    if name not in CASES:
        from tpjb.errors import ConfigError

        raise ConfigError(f"examples: no bundled file {name!r} (have: {', '.join(sorted(CASES))})")
    return FOLDER / name


def copy(folder) -> list[Path]:
    """Copy every bundled file into ``folder`` (created if missing) and return the copies.
    Nothing is overwritten: if one of the names exists there, a ConfigError names the first
    and nothing is copied. Each file is written under a temporary name and renamed."""
    import shutil

    from tpjb.errors import ConfigError
    from tpjb.io import atomic_output, check_output_dir

    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise ConfigError(f"examples --copy: {folder} exists and is not a folder")
    targets = [folder / name for name in CASES]
    taken = next((t for t in targets if t.exists() or t.is_symlink()), None)
    if taken is not None:
        raise ConfigError(f"examples --copy: {taken} exists; nothing copied (copy into an empty "
                          "folder, or move it away)")
    check_output_dir(folder, "examples --copy")
    for t in targets:
        with atomic_output(t, "examples --copy") as tmp:
            shutil.copyfile(FOLDER / t.name, tmp)
    return targets
