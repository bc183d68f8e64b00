"""Budgets of the time-stepping and plant solves: a transient, a rotor run-up, a network
simulation and a network optimisation end at their wall-time or step budget with exit 3 and
a line naming the budget's key; a transient keeps every step it integrated."""

import copy
import csv

import pytest

from tpjb.cli import main
from tpjb.errors import BudgetExceeded, ConfigError, ConvergenceError
from tpjb.fullmodel import make_case
from tpjb.fullmodel.transient import simulate_case
from tpjb.fullmodel.validation.flow_rates import STEP1_CASE
from tpjb.surrogates.network.dynamics import simulate
from tpjb.surrogates.network.network import load_network, make_network
from tpjb.surrogates.network.optimise import optimise

from tpjb import examples
from conftest import transient_cli


def _step1_transient(**transient):
    d = copy.deepcopy(STEP1_CASE)
    d.setdefault("solver", {}).update(n_theta=16, n_z=6)
    d["rotor_fraction"] = {"mass_kg": 100.0, "polar_inertia_kg_m2": 4.0,
                           "transverse_inertia_kg_m2": 420.0}
    d["transient"] = {"t_end_s": 1.0, **transient}
    return d


def test_a_transient_past_its_step_budget_ends_with_exit_3_and_keeps_its_steps(tmp_path, capsys):
    code, out = transient_cli(tmp_path, _step1_transient(max_steps=5))
    assert code == 3
    text = capsys.readouterr().out
    assert "stopped at the step budget of 5 steps ([transient] max_steps) at t = " in text
    rows = list(csv.reader(out.open()))
    assert len(rows) == 1 + 6  # header, the start and the five steps: nothing is lost


def test_a_transient_past_its_wall_time_budget_stops_after_the_step_that_spent_it():
    r = simulate_case(make_case(_step1_transient(max_time_s=1e-6)))
    assert r.status.startswith("stopped at the wall-time budget of 1e-06 s ([transient] "
                               "max_time_s) at t = ")
    assert r.t_s.size == 2 and 0 < r.t_s[-1] < 1.0


@pytest.mark.parametrize("key, bad", [("max_steps", 0), ("max_steps", 2.5), ("max_time_s", 0.0)])
def test_bad_transient_budgets_name_the_field(key, bad):
    with pytest.raises(ConfigError, match=f"transient.{key}: must be"):
        make_case(_step1_transient(**{key: bad}))


def test_a_network_simulation_past_its_budget_is_exit_3_naming_it(tmp_path, capsys):
    net = load_network(examples.path("network_test_plant.toml"))
    net.max_time_s = 1e-6
    # its initial steady solve already holds the budget (checked after the rootfinder call)
    with pytest.raises(BudgetExceeded, match=r"steady solve \(full Newton, \d+ iterations\): "
                                             r"stopped at the wall-time budget of 1e-06 s "
                                             r"\(\[network\] max_time_s\)"):
        simulate(net)
    src = examples.path("network_test_plant.toml").read_text()
    cfg = tmp_path / "net.toml"
    cfg.write_text(src.replace("[network]\n", "[network]\nmax_time_s = 1e-6\n", 1))
    assert main(["network", "simulate", str(cfg)]) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "([network] max_time_s)" in err[0]


def test_an_optimisation_past_its_budget_is_no_answer_naming_it():
    net = load_network(examples.path("network_test_plant.toml"))
    # IPOPT holds the budget: it stops at its first iteration past it
    with pytest.raises(ConvergenceError, match="Maximum_WallTime_Exceeded of the wall-time "
                                               r"budget \[network\] max_time_s"):
        optimise(net, ipopt_options={"ipopt.max_wall_time": 1e-6})
    # the steady solves of its start hold it too (checked after each rootfinder call and at
    # each damped Newton and continuation step)
    net.max_time_s = 1e-6
    with pytest.raises(BudgetExceeded, match=r"steady solve \(full Newton, \d+ iterations\): "
                                             r"stopped at the wall-time budget of 1e-06 s"):
        optimise(net)


def test_a_bad_network_budget_names_the_field():
    with pytest.raises(ConfigError, match="network.max_time_s"):
        make_network({"network": {"max_time_s": -1.0}})
