"""A laws file is untrusted input: every malformed variant of a committed file is refused with
one ConfigError line naming the file and the key, or (a harmless change) loads and predicts
the original's values exactly; never another exception, never a non-finite prediction."""

import copy
import json
import math
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from tpjb.cli import main
from tpjb.errors import ConfigError
from tpjb.surrogates.laws.bearing import load
from tpjb.surrogates.laws.file import DIMENSIONLESS

ROOT = Path(__file__).resolve().parents[1]
FILES = [ROOT / "examples" / "gejb200m05_laws.json", ROOT / "docs" / "laws" / "rig_geometry" /
         "laws.json", ROOT / "docs" / "laws" / "rig_tehd" / "laws.json",
         ROOT / "examples" / "gejb200m05_calibrated_laws.json"]
BAD_VALUES = {"nan": math.nan, "inf": math.inf, "-inf": -math.inf, "string": "1.5",
              "null": None, "bool": True, "huge": 1e308, "-huge": -1e308, "big_int": 10**400,
              "list": [1.0], "object": {}}


def _paths(d, full, path=()):
    """Every key path of the nested dicts and lists of ``d``; of a list of objects, its first
    entry (``full``: also the second and the last)."""
    if isinstance(d, dict):
        for k, v in d.items():
            yield path + (k,)
            yield from _paths(v, full, path + (k,))
    elif isinstance(d, list) and d and isinstance(d[0], (dict, list)):
        for i in sorted({0, 1, len(d) - 1} if full else {0}):
            yield from _paths(d[i], full, path + (i,))


def _get(d, path):
    for k in path:
        d = d[k]
    return d


def _with(d, path, value=None, delete=False):
    d = copy.deepcopy(d)
    parent = _get(d, path[:-1])
    if delete:
        del parent[path[-1]]
    else:
        parent[path[-1]] = value
    return d


def _some(values, i, full):
    """All of ``values`` (``full``), else two of them, taken in turn by the index ``i``."""
    values = list(values)
    return values if full else [values[i % len(values)], values[(i + 1) % len(values)]]


def mutants(d, full=False):
    """(name, dict, text or bytes) of the mutants of the laws dict ``d``: every key deleted,
    each value damaged (``full``: with every bad value, else two in turn), wrong degrees,
    kinds and transforms, unknown keys, and broken JSON."""
    paths = list(_paths(d, full))
    leaves = [p for p in paths if not isinstance(_get(d, p), (dict, list))]
    vectors = [p for p in paths if isinstance(_get(d, p), list) and _get(d, p)
               and not isinstance(_get(d, p)[0], (dict, list))]
    for p in paths:  # delete every key (top-level and nested)
        if isinstance(p[-1], str):
            yield f"delete {p}", _with(d, p, delete=True)
    for i, p in enumerate(leaves):  # a scalar replaced by a bad value
        for name in _some(BAD_VALUES, i, full):
            yield f"{p} = {name}", _with(d, p, BAD_VALUES[name])
    for i, p in enumerate(vectors):
        v = _get(d, p)
        yield f"{p} short", _with(d, p, v[:-1])
        yield f"{p} long", _with(d, p, v + v[-1:])
        yield f"{p} empty", _with(d, p, [])
        if p[-1] != "coef":  # reversed coefficients are another law, not a damaged file
            yield f"{p} reversed", _with(d, p, v[::-1])  # a swapped range, names, exponents
        for name in _some(("nan", "inf", "string", "huge", "big_int", "null"), i, full):
            yield f"{p}[0] = {name}", _with(d, p + (0,), BAD_VALUES[name])
    for p in [p for p in paths if p[-1] == "degree"]:
        for dv in (-1, 0, 1, 2, 4, 7, 3.0, "3"):
            if dv != _get(d, p):
                yield f"{p} = {dv!r}", _with(d, p, dv)
    for p in [p for p in paths if p[-1] in ("kind", "transform", "law", "format")]:
        for v in ("stiffness", "damping", "linear", "log", "exponential", "nope"):
            free = p[0] == "laws" and p[-1] == "transform" and DIMENSIONLESS[p[1]][1] is None
            if v != _get(d, p) and not (free and v in ("log", "linear")):  # free: another law
                yield f"{p} = {v!r}", _with(d, p, v)
    yield "unknown top key", {**d, "degre": 3}
    yield "unknown law key", _with(d, ("laws", next(iter(d["laws"])), "coeff"), [1.0])
    first = next(iter(d["laws"]))
    renamed = {("Kzz_N_m" if k == first else k): v for k, v in d["laws"].items()}
    yield "unknown output", {**d, "laws": renamed}
    text = json.dumps(d)
    for frac in (0.0, 0.01, 0.3, 0.5, 0.9, 0.999):
        yield f"truncated at {frac:.3f}", text[:int(frac * len(text))]
    yield "json array", json.dumps([d])
    yield "json number", "3"
    yield "json string", '"tpjb-laws-3"'
    yield "json null", "null"
    yield "not utf-8", b"\xff\xfe" + text.encode()[:100]
    yield "nested too deeply", "[" * 100000
    yield "5000-digit integer", text.replace('"n_fed": ', '"n_fed": ' + "9" * 5000 + ", \"x\": ", 1)


def _outcome(path, original, X):
    """'error' (one ConfigError line naming the file), 'harmless' (the same finite values) or
    'one law fewer' (the same finite values of the outputs it still has)."""
    try:
        laws = load(path)
    except ConfigError as e:
        msg = str(e)
        assert "\n" not in msg and str(path) in msg, msg
        return "error"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        got, want = laws.predict(X), original.predict(X)
    assert set(got) <= set(want)
    for k, v in got.items():
        assert np.all(np.isfinite(v)) and np.array_equal(v, want[k]), k
    return "harmless" if set(got) == set(want) else "one law fewer"


def run_mutants(tmp_path, files, full=False):
    """Outcome counts over the mutants of ``files``, and the names of those that load."""
    counts, loaded = {"error": 0, "harmless": 0, "one law fewer": 0}, []
    for f in files:
        original = load(f)
        d = json.loads(f.read_text())
        rng = np.random.default_rng(0)
        X = original.low_ + (original.high_ - original.low_) * rng.random((32, len(d["names"])))
        for i, (name, m) in enumerate(mutants(d, full)):
            path = tmp_path / f"{f.parent.name}_{i}.json"
            if isinstance(m, bytes):
                path.write_bytes(m)
            else:
                path.write_text(m if isinstance(m, str) else json.dumps(m))
            try:
                out = _outcome(path, original, X)
            except Exception as e:
                raise AssertionError(f"{f.name}: mutant {name}: {type(e).__name__}: {e}") from None
            counts[out] += 1
            if out != "error":
                loaded.append(name)
            path.unlink()
    return counts, loaded


def test_mutants_of_a_committed_file_are_refused_in_one_line_or_harmless(tmp_path):
    """The Step-1 laws (flow, sump and response-surface laws): the mutants that load are
    those of the provenance's optional, informational entries, and a whole law deleted (a
    file of fewer outputs)."""
    counts, loaded = run_mutants(tmp_path, FILES[:1])
    assert counts == {"error": 928, "harmless": 41, "one law fewer": 11}
    assert all(n.startswith(("delete ('provenance'", "('provenance'", "delete ('laws'"))
               for n in loaded), loaded


def test_committed_files_load_unchanged():
    """Every value survives the check: the loaded laws write back the file's dict, in order."""
    for f in FILES:
        d = json.loads(f.read_text())
        assert json.dumps(load(f).to_state()[0], indent=1) == json.dumps(d, indent=1)


def _assert_refused(tmp_path, cases):
    """Each (damaged dict, message) of ``cases`` is refused with exactly that one line."""
    for name, (m, want) in cases.items():
        path = tmp_path / f"{name}.json"
        path.write_text(json.dumps(m))
        with pytest.raises(ConfigError) as e:
            load(path)
        assert str(e.value) == f"laws: {path}: {want}", str(e.value)


def test_the_reported_cases(tmp_path):
    """A NaN coefficient and a deleted coefficient (NaN outputs, doubled h_min before) and a
    deleted key are each named."""
    d = json.loads(FILES[0].read_text())
    cases = {"nan": (_with(d, ("laws", "Kxx_N_m", "coef", 3), math.nan),
                     "laws.Kxx_N_m.coef[3]: must be a finite number, got nan"),
             "short": (_with(d, ("laws", "min_film_thickness_m", "coef"),
                             d["laws"]["min_film_thickness_m"]["coef"][:-1]),
                       "laws.min_film_thickness_m.coef: must have one entry per monomial, got 55 "
                       "for 56"),
             "deleted": (_with(d, ("flow", "e"), delete=True), "flow.e: required (a number > 0 and <= 100)"),
             "array": ([d], 'not a tpjb laws file (no "format": "tpjb-laws-3")')}
    _assert_refused(tmp_path, cases)


def test_the_supply_laws_of_a_calibrated_file_are_checked(tmp_path):
    """The long holes' and laminar gaps' keys of constants.supply come together or not at all,
    with their bounds; each damage is one line naming the key."""
    d = json.loads(FILES[3].read_text())
    sup = ("constants", "supply")
    cases = {"no length": (_with(d, sup + ("orifice_length_m",), delete=True),
                           "constants.supply.orifice_Cd_law: must come with orifice_Cd, "
                           "orifice_diameter_m and orifice_length_m (and they only with it)"),
             "no law": (_with(d, sup + ("leakage_law",), delete=True),
                        "constants.supply.leakage_law: must come with leakage_conductance_m3 (and "
                        "it only with it)"),
             "no leakage at all": (_with(_with(_with(d, sup + ("leakage_law",), delete=True),
                                               sup + ("leakage_conductance_m3",), delete=True),
                                         sup + ("leakage_CdA",), 0.0),
                                   "constants.supply.leakage_CdA: must be > 0 for orifice leakage "
                                   "(no leakage_law)"),
             "negative gaps": (_with(d, sup + ("leakage_conductance_m3",), -1e-9),
                               "constants.supply.leakage_conductance_m3: must be >= 0 and <= "
                               "0.001, got -1e-09"),
             "unknown law": (_with(d, sup + ("orifice_Cd_law",), "constant"),
                             "constants.supply.orifice_Cd_law: must be one of lichtarowicz, got "
                             "'constant'")}
    _assert_refused(tmp_path, cases)


def test_the_calibration_of_a_calibrated_file_is_checked(tmp_path):
    """The calibrated case's flow uncertainty (calibration): its parameters those of the laws'
    supply at the constants' values, a covariance that is one, a discrepancy in [0, 1); each
    damage one line naming the key; a file without it loads, without supply_flow_std_m3_s."""
    d = json.loads(FILES[3].read_text())
    cal = ("calibration",)
    cd = d["constants"]["supply"]["orifice_Cd"]
    cases = {"unknown parameter": (_with(d, cal + ("parameters",), ["orifice_diameter_m"]),
                                   "calibration.parameters[0]: must be one of orifice_Cd, "
                                   "orifice_length_m, leakage_Cd, leakage_conductance_m3, got "
                                   "'orifice_diameter_m'"),
             "another value": (_with(d, cal + ("values",), [0.7]),
                               f"calibration.parameters: must be parameters of the laws' supply, "
                               f"at its values, got orifice_Cd = 0.7 for "
                               f"constants.supply.orifice_Cd = {cd:g}"),
             "not its supply law": (_with(d, cal + ("parameters",), ["leakage_Cd"]),
                                    "calibration.parameters: must be parameters of the laws' "
                                    "supply, at its values, got leakage_Cd, which the laws' "
                                    "supply laws do not take"),
             "negative variance": (_with(d, cal + ("covariance",), [[-1e-4]]),
                                   "calibration.covariance: must be symmetric and positive "
                                   "semi-definite"),
             "not square": (_with(d, cal + ("covariance",), [[1e-5, 0.0]]),
                            "calibration.covariance: must be a square matrix of the parameters' "
                            "size"),
             "huge variance": (_with(d, cal + ("covariance",), [[1.0]]),
                               "calibration.covariance: must give each parameter a standard "
                               "error below its value"),
             "discrepancy 1": (_with(d, cal + ("discrepancy_rel_std",), 1.0),
                               "calibration.discrepancy_rel_std: must be >= 0 and < 1, got 1.0"),
             "no flow law": ({**json.loads(FILES[1].read_text()), "calibration": d["calibration"]},
                             "calibration: must come with a flow law")}
    _assert_refused(tmp_path, cases)
    path = tmp_path / "without.json"
    path.write_text(json.dumps(_with(d, cal, delete=True)))
    assert "supply_flow_std_m3_s" not in load(path).outputs_
    assert "supply_flow_std_m3_s" in load(FILES[3]).outputs_


@pytest.mark.parametrize("key", ["format", "names", "constants", "flow", "laws", "range",
                                 "base_hash"])
def test_cli_laws_show_report_export_exit_2_with_one_line(tmp_path, capsys, key):
    d = json.loads(FILES[0].read_text())
    path = tmp_path / "laws.json"
    path.write_text(json.dumps(_with(d, (key,), delete=True)))
    for argv in (["laws", "show", str(path)], ["laws", "show", str(path), "--json"],
                 ["laws", "report", str(path), "--measured"],
                 ["laws", "export", str(path), "--out", str(tmp_path / "f.casadi")]):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and str(path) in err[0] and key in err[0], err
    assert not (tmp_path / "f.casadi").exists()


def test_installed_cli_on_a_deleted_key(tmp_path):
    d = json.loads(FILES[0].read_text())
    path = tmp_path / "laws.json"
    path.write_text(json.dumps(_with(d, ("laws", "Kxx_N_m", "low"), delete=True)))
    r = subprocess.run([sys.executable, "-m", "tpjb", "laws", "show", str(path)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr == (f"tpjb: error: laws: {path}: laws.Kxx_N_m.low: required (a "
                        "non-empty list, each a number)\n"), r.stderr


if __name__ == "__main__":  # the long profile: every mutant of every committed laws file
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        for f in FILES:
            counts, _ = run_mutants(Path(tmp), [f], full=True)
            print(f.relative_to(ROOT), sum(counts.values()), "mutants:", counts)


def test_a_network_bearing_on_a_damaged_laws_file_is_exit_2(tmp_path, capsys):
    """The bundled plant with its bearings' laws file damaged (a coefficient set to NaN)."""
    plant = (ROOT / "examples" / "network_test_plant_laws.toml").read_text()
    d = json.loads((ROOT / "examples" / "gejb200m05_tehd_laws.json").read_text())
    (tmp_path / "gejb200m05_tehd_laws.json").write_text(
        json.dumps(_with(d, ("flow", "draw", "coef", 0), math.nan)))
    (tmp_path / "plant.toml").write_text(plant)
    assert main(["network", "solve", str(tmp_path / "plant.toml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].endswith(
        "gejb200m05_tehd_laws.json: flow.draw.coef[0]: must be a finite number, got nan"), err


@pytest.mark.parametrize("what, want", [("directory", "is a folder"),
                                        ("empty", "not valid JSON"),
                                        ("missing", "file not found")])
def test_laws_show_on_what_is_not_a_laws_file(tmp_path, capsys, what, want):
    path = tmp_path / "x.json"
    if what == "directory":
        path.mkdir()
    elif what == "empty":
        path.write_text("")
    assert main(["laws", "show", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and want in err[0] and str(path) in err[0], err
