"""Morton-effect loop (``fullmodel.morton``): linearity of the hot spot, the links' product
against the iterated steady state, the bow load against the kinked shaft, limits, bad input."""

import json
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from tpjb.cli import main
from tpjb.errors import ConfigError, ConvergenceError
from tpjb.fullmodel import make_case, solve_static
from tpjb.fullmodel.rotor.config import make_rotor
from tpjb.fullmodel.rotor.fe_rotor import Disk, Unbalance, uniform_rotor
from tpjb.fullmodel.rotor.hot_spot import hot_spot_vector, morton_effect
from tpjb.fullmodel.rotor.morton import (
    MortonBearing, bow_load, links, slowest_circumferential_mode, steady, threshold, transient,
)
from tpjb.fullmodel.rotor.rotordynamics import constant_bearing
from tpjb.schema import read_toml

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
W = 6000 * math.pi / 30


def rotor_dict(**morton):
    """Overhung 20 kg disk, 0.3 m from the seed test-rig bearing (THD, Cb = 0.124 mm) whose
    journal (nodes 0.272-0.328 m) is the 56 mm pad length; a stiff damped bearing at the other
    end. |G| = 0.47 at 6000 rpm."""
    return {"shaft": [{"length_m": 0.272, "outer_diameter_m": 0.14, "n_elements": 2},
                      {"length_m": 0.056, "outer_diameter_m": 0.14, "n_elements": 2},
                      {"length_m": 1.0, "outer_diameter_m": 0.14, "n_elements": 4}],
            "disk": [{"z_m": 0.0, "mass_kg": 20.0}],
            "unbalance": [{"z_m": 0.0, "mass_eccentricity_kg_m": 2.6e-5}],
            "bearing": [{"z_m": 0.3, "case": str(EXAMPLES / "test_rig_tehd.toml")},
                        {"z_m": 1.328, "k_N_m": 3e8, "c_N_s_m": 3e5}],
            "morton": {"z_m": 0.3, "physics": "thd", "n_phases": 8} | morton}


@pytest.fixture(scope="module")
def rig():
    d = read_toml(EXAMPLES / "test_rig_tehd.toml", "case")
    d["model"]["physics"] = "thd"
    case = make_case(d)
    return case, solve_static(case)


@pytest.fixture(scope="module")
def system():
    return make_rotor(rotor_dict())


def test_hot_spot_is_linear_in_a_small_orbit(rig):
    """Forward circular orbits of 0.1 and 0.2 um: dT and the bow double within 1 %, the angle
    from the high spot stays, and turning the orbit by 60 deg turns the hot spot with it."""
    case, res = rig
    a = morton_effect(case, res, (1e-7, 1e-7), n_phases=8)
    b = morton_effect(case, res, (2e-7, 2e-7), n_phases=8)
    assert a.hot_spot_dT_K > 0
    assert abs(b.hot_spot_dT_K / (2 * a.hot_spot_dT_K) - 1) < 0.01
    assert abs(b.bow_moment_Nm / (2 * a.bow_moment_Nm) - 1) < 0.01
    assert abs(b.hot_spot_angle_deg - a.hot_spot_angle_deg) < 0.1
    h = hot_spot_vector(case, res, (1e-7, -1e-7j), 8)
    turn = np.exp(1j * math.pi / 3)
    h60 = hot_spot_vector(case, res, (1e-7 * turn, -1e-7j * turn), 8)
    assert abs(h60 / (h * turn) - 1) < 1e-6
    assert abs(h) == pytest.approx(a.hot_spot_dT_K, rel=1e-9)
    # superposition: the forward orbit's hot spot is a_x - i a_y of the two line orbits
    ax = hot_spot_vector(case, res, (1e-7, 0), 8)
    ay = hot_spot_vector(case, res, (0, 1e-7), 8)
    assert abs((ax - 1j * ay) / h - 1) < 1e-4


def test_bow_load_bends_a_clamped_shaft_into_the_kinked_shape():
    """Unit forward curvature over 0.2 m centred 0.5 m from the clamped end of a 1.2 m shaft:
    beyond the bow the shaft is straight with the slope kappa L_j, and its tip is displaced
    kappa L_j (z_tip - z_bow) (exact for the imposed-curvature end moments, Timoshenko too);
    the y-plane lags the x-plane by 90 deg (a forward turning bow)."""
    rotor = uniform_rotor(1.2, 0.1, 12)
    node, Lj = 5, 0.2
    f = bow_load(rotor, node, Lj)
    free = np.arange(4, rotor.n_dof)
    q = np.zeros(rotor.n_dof, complex)
    q[free] = np.linalg.solve(rotor.K[np.ix_(free, free)], f[free])
    tip = 4 * 12
    assert q[tip] == pytest.approx(Lj * (1.2 - 0.5), rel=1e-9)
    assert q[tip + 3] == pytest.approx(Lj, rel=1e-9)             # theta_y = dx/dz
    assert q[tip + 1] == pytest.approx(-1j * Lj * 0.7, rel=1e-9)  # y = -i x
    assert q[tip + 2] == pytest.approx(1j * Lj, rel=1e-9)         # theta_x = -dy/dz


def test_steady_iteration_sums_the_geometric_series(system):
    """|G| < 1: the iteration orbit -> hot spot -> bow -> orbit on the (nonlinear) journal
    model converges to q0 + r kappa0 / (1 - G) of the linear links; and the links multiply:
    the hot spot that the bow of a hot spot h produces is G h."""
    s = system
    lk = links(s.rotor, s.bearings, s.morton, W)
    G = lk.gain
    assert 0.3 < abs(G) < 0.7
    st = steady(s.rotor, s.bearings, s.morton, W)
    assert st.residual < 1e-6 and st.iterations > 10
    thermal = np.linalg.norm(st.orbit_m - lk.mechanical_orbit_m)
    assert np.linalg.norm(st.orbit_m - lk.linear_steady_orbit()) < 1e-3 * thermal
    assert thermal > 0.3 * np.linalg.norm(lk.mechanical_orbit_m)
    h = 0.01  # K: a small hot spot along +x
    orbit = lk.orbit_per_curvature_m2 * lk.bow_per_K_1_m * h
    assert abs(s.morton.hot_spot(W, orbit) / (G * h) - 1) < 1e-3


class LinearJournal(MortonBearing):
    """Constant isotropic K, C and a hot spot A times the forward orbit: G costs FE solves only."""

    A = 2e6 * np.exp(-0.25j)  # K/m, lagging 14 deg
    geometry = SimpleNamespace(radius_m=0.05, length_m=0.05, clearance_m=1e-4)

    def coefficients(self, omega):
        return np.diag([2e8, 2e8]), np.diag([2e4, 2e4])

    def hot_spot(self, omega, orbit):
        return self.A * (orbit[0] + 1j * orbit[1]) / 2


def test_onset_inside_a_resonance_the_sweep_steps_over():
    """Eight speeds from 50 to 1500 rad/s all miss the lightly damped resonance's peak (the
    sample nearest it has |G| = 0.985): the onset is still the first |G| = 1 crossing of a
    3000-speed sweep, and |G| = 1 there."""
    rotor = uniform_rotor(1.2, 0.1, 12, disks=[Disk(0, 30.0, 0.1, 0.05)],
                          unbalances=[Unbalance(0, 1e-4)])
    bearings = [constant_bearing(2, 2e8, 2e4), constant_bearing(12, 2e8, 2e4)]
    mb = LinearJournal(0, {})
    coarse = np.linspace(50.0, 1500.0, 8)
    th = threshold(rotor, bearings, mb, coarse)
    assert max(abs(lk.gain) for lk in th.links[:5]) < 1.0
    dense = np.linspace(50.0, 1500.0, 3000)
    first = next(w for w in dense if abs(links(rotor, bearings, mb, w).gain) >= 1.0)
    assert abs(th.onset_rad_s - first) < dense[1] - dense[0]
    assert abs(links(rotor, bearings, mb, th.onset_rad_s).gain) == pytest.approx(1.0, abs=1e-2)
    (w_peak, g_peak), = th.peaks
    assert g_peak > 10 and first < w_peak < coarse[5]


def test_a_loop_gain_above_one_diverges_with_its_last_residual():
    """60 kg disk, 8000 rpm: |G| = 1.2, the iterated orbit grows past half the clearance."""
    d = rotor_dict()
    d["disk"][0]["mass_kg"] = 60.0
    s = make_rotor(d)
    with pytest.raises(ConvergenceError, match=r"no steady state .* last relative change \d"):
        steady(s.rotor, s.bearings, s.morton, 8000 * math.pi / 30)


def test_without_thermal_expansion_there_is_no_loop():
    s = make_rotor(rotor_dict(journal_expansion_1_K=0.0, speeds_rpm=[5000.0, 6000.0],
                              n_speeds=2))
    th = threshold(s.rotor, s.bearings, s.morton)
    assert all(lk.gain == 0 for lk in th.links) and th.onset_rad_s is None
    st = steady(s.rotor, s.bearings, s.morton, W)
    assert st.iterations == 1 and np.array_equal(st.orbit_m, st.mechanical_orbit_m)


def _write_toml(path, d):
    def value(v):
        return json.dumps(v)  # numbers, strings and lists of numbers read the same in TOML

    lines = []
    for sec, body in d.items():
        for t in body if isinstance(body, list) else [body]:
            lines.append(f"[[{sec}]]" if isinstance(body, list) else f"[{sec}]")
            lines += [f"{k} = {value(v)}" for k, v in t.items()]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_cli_prints_the_gain_and_no_onset(tmp_path, capsys, system):
    p = _write_toml(tmp_path / "rotor.toml", rotor_dict(speeds_rpm=[5000.0, 6000.0], n_speeds=2))
    assert main(["rotor", str(p), "--morton", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)["morton"]
    lk = links(system.rotor, system.bearings, system.morton, W)
    assert out["speeds"][1]["gain_abs"] == pytest.approx(abs(lk.gain), rel=1e-9)
    assert out["onset_rad_s"] is None  # |G| < 1 at both speeds


@pytest.mark.parametrize("morton, field", [
    ({"z_m": 1.328}, "morton.z_m"),                    # a constant k, c bearing
    ({"z_m": 0.0}, "morton.z_m"),                      # no bearing there
    ({"physics": "isothermal"}, "morton.physics"),
    ({"hot_spot": 1.0}, "morton.hot_spot"),
    ({"n_phases": 4}, "morton.n_phases"),
    ({"journal_expansion_1_K": -1e-5}, "morton.journal_expansion_1_K"),
    ({"speeds_rpm": [6000.0, 5000.0]}, "morton.speeds_rpm"),
])
def test_bad_morton_input_is_one_line(morton, field):
    with pytest.raises(ConfigError) as e:
        make_rotor(rotor_dict(**morton))
    assert str(e.value).startswith(field) and "\n" not in str(e.value)


def test_isothermal_case_needs_a_supply_temperature(tmp_path, capsys):
    d = rotor_dict()
    d["bearing"][0]["case"] = str(EXAMPLES / "test_rig_5pad_lop.toml")
    with pytest.raises(ConfigError, match=r"^morton\.supply_temperature_C: required"):
        make_rotor(d)
    d.pop("morton")
    p = _write_toml(tmp_path / "rotor.toml", d)
    assert main(["rotor", str(p), "--morton"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("tpjb: error: --morton:") and "\n" not in err


def test_slowest_circumferential_conduction_mode_between_its_limits():
    """lambda J1'(lambda) + Bi J1(lambda) = 0: the insulated root 1.8412 at Bi = 0, the held
    root 3.8317 as Bi -> inf, and at Bi = 1 the first root of J0 (2.4048: lambda J1' + J1 =
    lambda J0), rising with Bi in between."""
    assert slowest_circumferential_mode(0.0) == pytest.approx(1.8411837813, rel=1e-10)
    assert slowest_circumferential_mode(1.0) == pytest.approx(2.4048255577, rel=1e-10)
    assert slowest_circumferential_mode(1e9) == pytest.approx(3.8317059702, rel=1e-8)
    lam = [slowest_circumferential_mode(b) for b in (0.01, 0.1, 1.0, 10.0, 100.0)]
    assert np.all(np.diff(lam) > 0)
    with pytest.raises(ConfigError, match="Biot"):
        slowest_circumferential_mode(-1.0)


class LaggingJournal(LinearJournal):
    """The linear journal with a given hot-spot time constant [s]."""

    def time_constant(self, omega):
        return 30.0


@pytest.mark.parametrize("A", [2e6 * np.exp(-0.25j), -2e7 * np.exp(-0.25j)])  # G -0.12, +1.2
def test_transient_is_the_lag_model_of_the_loop(A):
    """Stepping tau dh/dt = h(q) - h with the journal's own hot spot of the orbit, through the
    bow and the rotor's response (implicit Euler, 4000 steps over 10 tau), gives the closed
    form within the steps' O(dt); below the threshold (Re G < 1) the end state is the steady
    series q0 + r kappa0 / (1 - G), above it the vibration vector grows at (Re G - 1) / tau."""
    rotor = uniform_rotor(1.2, 0.1, 12, disks=[Disk(0, 30.0, 0.1, 0.05)],
                          unbalances=[Unbalance(0, 1e-4)])
    bearings = [constant_bearing(2, 2e8, 2e4), constant_bearing(12, 2e8, 2e4)]
    mb = LaggingJournal(0, {})
    mb.A = A
    tr = transient(rotor, bearings, mb, 500.0, n_out=101)
    lk, tau = tr.links, 30.0
    assert tr.time_constant_s == tau and tr.t_s[-1] == pytest.approx(10 * tau)
    q0, kick = lk.mechanical_orbit_m, lk.orbit_per_curvature_m2 * lk.bow_per_K_1_m
    drive, G = mb.hot_spot(500.0, q0), mb.hot_spot(500.0, kick)  # the model's own links
    n = 4000
    dt = tr.t_s[-1] / n
    h = 0j
    for _ in range(n):
        h = (tau / dt * h + drive) / (tau / dt + 1 - G)
    rate = (G - 1) / tau
    assert abs(h / tr.hot_spot[-1] - 1) < 0.6 * abs(rate) ** 2 * dt * tr.t_s[-1] + 1e-9
    if G.real < 1:
        assert tr.growth_rate_1_s < 0
        np.testing.assert_allclose(tr.orbit_m[-1], lk.linear_steady_orbit(),
                                   rtol=3 * math.exp(rate.real * tr.t_s[-1]))
    else:
        assert tr.growth_rate_1_s == pytest.approx(rate.real, rel=1e-9)
        h_ss = drive / (1 - G)  # the spiral leaves the unstable steady state exponentially
        late = abs(tr.hot_spot[-1] - h_ss) / abs(tr.hot_spot[-11] - h_ss)
        assert late == pytest.approx(math.exp(rate.real * (tr.t_s[-1] - tr.t_s[-11])), rel=1e-9)
