"""Robust coupling (issue 31 item 2): the film's heat sources are continuous across a cell's
switch of cavitation state, and the layered TEHD solve that used to cycle between two
cavitation sets (Fillon 4000 rpm, the ISO VG32 grade's viscosity law) converges to its
tolerances, with its heat balance closed and its cavitation sets complementary.
The whole sweep: benchmarks/thermal_robustness.py."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from tpjb.fullmodel import load_case, solve_at_position, solve_static
from tpjb.fullmodel.film.lubricant import Lubricant

FILLON = Path(__file__).resolve().parents[1] / "examples" / "fillon1992_4pad_lbp.toml"


def test_front_cell_switch_keeps_the_heat_sources_continuous():
    """Moving the journal by 0.5 % of the clearance switches the JFO set of two cells on each
    upper pad; their dissipation's cross-film term (-U h dp/dx, which the layers split between
    the walls) moves by a few percent like its neighbours', instead of jumping to zero (which
    made the coupled iteration cycle)."""
    case = load_case(FILLON)
    case = replace(case, physics=replace(case.physics, physics="isothermal"),
                   operating=replace(case.operating, temperature_C=60.0))
    cb = case.geometry.clearance_m
    states = []
    for y in (-0.225, -0.230, -0.235, -0.240):
        films = solve_at_position(case, (0.0, y * cb)).equilibrium.films
        states.append((np.concatenate([f.full.ravel() for f in films]),
                       np.concatenate([f.dissipation_profile_W[:, 1] for f in films]),
                       np.concatenate([f.pressure_Pa.ravel() for f in films])))
    switches = 0
    for (full0, b0, _), (full1, b1, p1) in zip(states[:-1], states[1:]):
        cells = np.flatnonzero(full0 != full1)
        switches += cells.size
        assert np.all(np.abs(b1[cells] - b0[cells]) < 0.1 * np.abs(b0[cells]))
        assert np.all(np.abs(b0[cells]) > 0.01 * np.abs(b0).max())  # not a vanishing one
        assert np.all(p1[~full1] == 0.0)  # cavitated cells at p_cav (0 gauge)
    assert switches > 0


@pytest.mark.parametrize("cavitation", ["reynolds", "jfo"])
def test_fillon_4000_rpm_vg32_layers_converges_with_its_heat_balance_closed(cavitation):
    """Formerly 'not converged in 80 outer iterations' (jfo): now within the tolerances in a
    few outer iterations. Its heat closes: the films' dissipation leaves by the oil and the
    pads (adiabatic journal), and matches the friction power from the journal shear, an
    independent route, to the mesh error. Its cavitation sets are complementary."""
    case = load_case(FILLON)
    th = replace(case.physics.thermal, film_profile="layers")
    case = replace(case, lubricant=Lubricant.from_grade("ISO VG32"),
                   physics=replace(case.physics, thermal=th),
                   solver=replace(case.solver, cavitation=cavitation))
    r = solve_static(case)
    st = r.coupled
    assert st.change_K < th.tol_K and st.change_m < th.tol_m
    assert r.outer_iterations <= 20  # 13; a cycle would run to max_iter = 80
    h = r.heat_balance_W
    assert abs(h["dissipation"] - h["convected_by_oil"] - h["into_pads"]
               - h["into_journal"]) < 1e-9 * h["dissipation"]
    assert abs(h["into_journal"]) < 1e-6 * h["dissipation"]
    assert abs(r.power_loss_W / h["dissipation"] - 1) < 0.005
    cavitated = 0
    for s in r.equilibrium.films:
        p, frac, full = s.pressure_Pa.ravel(), s.film_fraction.ravel(), s.full.ravel()
        assert p.min() >= -1e-9 * s.max_pressure_Pa
        assert np.all(p[~full] == 0.0)
        assert frac.min() >= 0.0 and frac.max() <= 1.0
        assert np.all(frac[full] == 1.0)
        if cavitation == "jfo":
            assert abs(s.mass_imbalance_m3_s) < 1e-6 * s.flow_in_m3_s
        cavitated += int((~full).sum())
    assert cavitated > 0  # the upper pads do cavitate: the sets are exercised
    assert 60.0 < r.max_pad_temperature_C < 80.0


def test_robustness_sweep_quick_subset():
    """``benchmarks/thermal_robustness.py --quick``: the formerly failing cases and the rig
    at 8000 rpm, layered; no failure, no answer accepted above the outer tolerances."""
    import subprocess
    import sys

    script = Path(__file__).resolve().parents[1] / "benchmarks" / "thermal_robustness.py"
    out = subprocess.run([sys.executable, str(script), "--quick"], capture_output=True,
                         text=True, timeout=600)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "3 cases of the sweep: 0 failed" in out.stdout
    assert "0 accepted while cycling" in out.stdout


def test_a_failed_solve_states_the_cells_its_cavitation_sets_switched():
    """The failure's diagnosis counts the cells switched over the last SWITCH_WINDOW outer
    maps, and says nothing when the sets held still (the cause lies elsewhere then)."""
    from tpjb.fullmodel.thermal.tehd import SWITCH_WINDOW, _switching

    assert _switching([]) == "" and _switching([0] * 30) == ""
    msg = _switching([50] + [2, 0] * SWITCH_WINDOW)
    assert msg == (f"; the cavitation sets switched {SWITCH_WINDOW} film cells over the last "
                   f"{SWITCH_WINDOW} outer iterations")
