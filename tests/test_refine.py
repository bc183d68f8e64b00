"""Adaptive refinement (``tpjb network refine``): explicit points appended to a design, and
the loop fit -> optimise -> verify -> new full-model runs where the optimum went, on a coarse
Step-1 space (12 x 4 mesh: a run takes about 0.1 s)."""

import json
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from tpjb.cli import main
from tpjb.errors import ConfigError
from tpjb.schema import read_toml
from tpjb.training.design import append, extend, load_design, make_design, to_unit
from tpjb.training.runner import run
from tpjb.training.space import make_space
from tpjb.training.store import Store
from tpjb.workflows.refine import RADIUS_UNIT, refine

from conftest import isothermal_laws_plant, isothermal_laws_plant_text

ROOT = Path(__file__).resolve().parents[1]
PLANT = ROOT / "examples" / "network_test_plant_laws.toml"
STEP1 = ROOT / "examples" / "gejb200m05_step1.toml"
START = 12
# the plant's sump margin (its upper sump cannot hold the default 2 % at 65 C), and a
# coefficient tolerance no fit meets: the loop goes on, to watch what it adds
OPTIMISE = {"min_sump_pressure_fraction": 0.005, "verify_coefficient_tolerance": 1e-6}


@pytest.fixture(scope="module")
def coarse(tmp_path_factory):
    """(space, case file, a store of the first 12 Sobol runs) over the seed's Step-1 bearing on
    a coarse mesh, its supply pressure and temperature varied."""
    root = tmp_path_factory.mktemp("refine")
    case = root / "step1_coarse.toml"
    case.write_text(STEP1.read_text() + "\n[solver]\nn_theta = 12\nn_z = 4\n")
    space = make_space({"base": {"case": str(case)}, "parameters": {
        "supply_pressure_Pa": {"low": 3.0e5, "high": 1.2e6},
        "supply_temperature_C": {"low": 40.0, "high": 70.0}}})
    store = Store(root / "start")
    run(make_design(space, START, "sobol", seed=0), store, workers=1, progress=False)
    return space, case, store


def plant(case, **optimise):
    """The test plant's mapping (isothermal laws) with its bearings' full-model case the
    coarse one."""
    data = isothermal_laws_plant()
    for b in data["bearing"]:
        b["case"] = str(case)
    data["optimise"] = {**data["optimise"], **OPTIMISE, **optimise}
    return data


def plant_files(folder, case):
    """(NET.toml, SPACE.toml) in ``folder`` for the command line: ``plant(case)`` and the
    coarse space over ``case``."""
    text = isothermal_laws_plant_text()
    text = text.replace(json.dumps(str(PLANT.parent / "gejb200m05_step1.toml")), json.dumps(str(case)))
    for k in OPTIMISE:
        text = re.sub(rf"(?m)^{k}\s*=.*$", "", text)
    text = re.sub(r"(?m)^\[optimise\].*$", "[optimise]\n" + "\n".join(
        f"{k} = {v!r}" for k, v in OPTIMISE.items()), text)
    net_file = folder / "plant.toml"
    net_file.write_text(text)
    space_file = folder / "space.toml"
    space_file.write_text(f'[base]\ncase = {json.dumps(str(case))}\n'
                          "[parameters.supply_pressure_Pa]\nlow = 3.0e5\nhigh = 1.2e6\n"
                          "[parameters.supply_temperature_C]\nlow = 40.0\nhigh = 70.0\n")
    return net_file, space_file


def copy_store(store, to) -> Store:
    shutil.copytree(store.path, to)
    return Store(to)


# -- append -------------------------------------------------------------------------------------
def test_append_keeps_earlier_points_and_round_trips(coarse, tmp_path):
    space, _, _ = coarse
    d = make_design(space, 4, "sobol", seed=0)
    pts = [{"supply_pressure_Pa": 5.0e5, "supply_temperature_C": 50.0},
           {"supply_pressure_Pa": 1.2e6, "supply_temperature_C": 40.0}]   # a corner: in the box
    a = append(d, pts)
    assert a.method == "adaptive" and len(a) == 6
    np.testing.assert_array_equal(a.points[:4], d.points)
    np.testing.assert_array_equal(a.unit[:4], d.unit)
    np.testing.assert_array_equal(a.points[4:], [[5.0e5, 50.0], [1.2e6, 40.0]])
    # the unit coordinates map back onto the physical points
    for k, p in enumerate(space.parameters):
        np.testing.assert_allclose(p.from_unit(a.unit[:, k]), a.points[:, k], rtol=1e-12)
    b = load_design(a.save(tmp_path / "d.json"))
    assert b.method == "adaptive"
    np.testing.assert_array_equal(b.points, a.points)
    with pytest.raises(ConfigError, match="adaptive design .* cannot be extended"):
        extend(b, 4)
    # appending again keeps the appended points too
    c = append(b, np.array([[7.0e5, 60.0]]))
    np.testing.assert_array_equal(c.points[:6], a.points)


@pytest.mark.parametrize("points, match", [
    ([[2.0e5, 50.0]], r"supply_pressure_Pa outside \[300000, 1.2e\+06\] Pa"),
    ([[5.0e5, 71.0]], r"supply_temperature_C outside \[40, 70\] C"),
    ([[5.0e5, np.nan]], "must be finite"),
    ([[5.0e5]], "2 columns"),
    ([{"supply_pressure_Pa": 5.0e5}], "the space's are supply_pressure_Pa, supply_temperature_C"),
    (np.zeros((0, 2)), "no points"),
])
def test_append_refuses_bad_points(coarse, points, match):
    space, _, _ = coarse
    d = make_design(space, 4, "sobol", seed=0)
    with pytest.raises(ConfigError, match=match):
        append(d, points)


def test_a_store_grows_with_an_appended_design(coarse, tmp_path):
    space, _, start = coarse
    store = copy_store(start, tmp_path / "s")
    more = append(store.design(), [[6.0e5, 55.0]])
    assert run(more, store, workers=1, progress=False)["computed"] == 1
    assert store.status()["ok"] == START + 1 and store.design().method == "adaptive"


# -- the loop -------------------------------------------------------------------------------------
def test_refine_adds_the_verified_points_and_refits_on_them(coarse, tmp_path):
    space, case, start = coarse
    store = copy_store(start, tmp_path / "s")
    r = refine(plant(case), space, store, root=PLANT.parent, start=START, budget=START + 4,
               per_iteration=4, laws_out=tmp_path / "laws.json", workers=1, progress=False)
    assert not r.passed and not r.early and "budget of 16" in r.stopped
    assert r.runs == START + 4 and [h["runs"] for h in r.history] == [START, START + 4]
    first = r.history[0]
    assert first["objective"] is not None and first["failures"]
    # where the optimum went: each case x bearing operating point, duplicates merged, first
    points = np.array([[p[k] for k in space.names] for bs in first["points"].values()
                       for p in bs.values()])
    unique = [x for i, x in enumerate(points) if not any(
        np.max(np.abs(to_unit(space, x[None], "t") - to_unit(space, y[None], "t"))) < 1e-3
        for y in points[:i])]
    assert 1 <= len(unique) < 4   # two cases, two identical bearings
    new = np.array([[p[k] for k in space.names] for p in first["new_points"]])
    assert len(new) == 4
    np.testing.assert_allclose(new[:len(unique)], unique, rtol=1e-12)
    # then points near them (the committee's picks), inside the box
    u_new, u_ver = to_unit(space, new, "t"), to_unit(space, np.array(unique), "t")
    for x in u_new[len(unique):]:
        assert np.min(np.max(np.abs(u_ver - x), axis=1)) <= RADIUS_UNIT + 1e-12
    # in the store, after the earlier design unchanged, and the next fit includes them
    design = store.design()
    assert design.method == "adaptive"
    np.testing.assert_array_equal(design.points[:START], start.design().points)
    np.testing.assert_allclose(design.points[START:], new, rtol=1e-12)
    ok = store.to_arrays()["inputs"]
    assert all(np.any(np.all(np.isclose(ok, x, rtol=1e-12), axis=1)) for x in new)
    assert r.history[1]["fitted_on"] == START + 4
    assert json.loads((tmp_path / "laws.json").read_text())["provenance"]["n_samples"] == START + 4


def test_without_an_optimum_it_refines_around_the_starting_design(coarse, tmp_path):
    """A sump margin no bearing can hold: the optimiser finds no optimum, and the loop adds
    runs around the starting design's operating points instead of stopping."""
    space, case, start = coarse
    store = copy_store(start, tmp_path / "s")
    r = refine(plant(case, min_sump_pressure_fraction=0.4), space, store, root=PLANT.parent,
               budget=START + 2, per_iteration=2, workers=1, progress=False)
    assert not r.passed and r.full_model is None and "budget of 14" in r.stopped
    first = r.history[0]
    assert first["objective"] is None and "IPOPT did not converge" in first["failures"][0]
    new = np.array([[p[k] for k in space.names] for p in first["new_points"]])
    assert len(new) == 2 and store.status()["ok"] == START + 2
    u = to_unit(space, new, "t")   # two distinct points, away from the earlier runs
    assert np.max(np.abs(u[0] - u[1])) > 1e-3
    assert all(np.min(np.max(np.abs(start.design().unit - x), axis=1)) > 1e-3 for x in u)


def test_cli_budget_spent_is_exit_4_and_a_crash_resumes(coarse, tmp_path, capsys):
    """A store left with two runs pending (a crash) is completed first; with the budget then
    spent, the optimum unconfirmed gives exit 4 and one line."""
    space, case, start = coarse
    store = copy_store(start, tmp_path / "s")
    pending = append(store.design(), [[6.0e5, 55.0], [9.0e5, 45.0]])
    with store.lock():
        store.attach(pending)   # the design saved, its new runs not: as a crash leaves it
    net_file, space_file = plant_files(tmp_path, case)
    rc = main(["network", "refine", str(net_file), "--space", str(space_file), "--store",
               str(store.path), "--budget", str(START + 2), "--workers", "1", "--json"])
    cap = capsys.readouterr()
    assert rc == 4, cap.err
    out = json.loads(cap.out)
    assert [(h["runs"], h["added"]) for h in out["history"]] == [(START + 2, 2)]
    assert out["passed"] is False and out["full_model"]["passed"] is False
    assert store.status()["ok"] == START + 2
    assert cap.err.strip().splitlines()[-1].startswith(
        f"tpjb: not confirmed by the full model: the budget of {START + 2} full-model runs is "
        "spent")
    assert Path(out["laws"]) == Path(str(store.path) + ".laws.json")


def test_refine_refuses_what_it_cannot_refine(coarse, tmp_path):
    space, case, start = coarse
    other = make_space({"base": {"case": str(case)}, "parameters": {
        "supply_pressure_Pa": {"low": 3.0e5, "high": 1.0e6},
        "supply_temperature_C": {"low": 40.0, "high": 70.0}}})
    with pytest.raises(ConfigError, match="run over another space"):
        refine(plant(case), other, start, root=PLANT.parent, workers=1, progress=False)
    with pytest.raises(ConfigError, match="no \\[\\[bearing\\]\\] of the network to refine"):
        refine(read_toml(PLANT, "network"), space, start, root=PLANT.parent, progress=False)
    with pytest.raises(ConfigError, match=r"start \(32\) must be <= budget \(16\)"):
        refine(plant(case), space, Store(tmp_path / "new"), root=PLANT.parent, budget=16,
               progress=False)


def test_refine_runs_on_a_dask_cluster(coarse, tmp_path):
    """The new runs go to the cluster's workers, as `tpjb train run --scheduler`."""
    distributed = pytest.importorskip("distributed")
    space, case, start = coarse
    store = copy_store(start, tmp_path / "s")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client, \
            distributed.get_task_stream(client) as tasks:
        r = refine(plant(case), space, store, root=PLANT.parent, budget=START + 2,
                   per_iteration=2, scheduler=cluster.scheduler_address, progress=False)
    assert r.runs == START + 2 and store.status()["ok"] == START + 2
    assert sum(t["key"].startswith("evaluate") for t in tasks.data) == 2
