"""Finite-element rotor against analytic beams, the Jeffcott rotor and gyroscopic splitting."""

import numpy as np
import pytest

from tpjb.fullmodel.rotor.fe_rotor import (
    NODE_DOF, Disk, Material, Rotor, ShaftElement, Unbalance, uniform_rotor,
)
from tpjb.fullmodel.rotor.rotordynamics import (
    amplification_factor, campbell, constant_bearing, damped_modes, major_semi_axis,
    undamped_frequencies, unbalance_response,
)

from conftest import disk_rotor_file

STEEL = Material(2.1e11, 0.3, 7850.0)
L, D, N_EL = 2.0, 0.05, 20  # slender: L/D = 40


def _eb(betaL):
    EI = STEEL.E_Pa * np.pi * D**4 / 64
    rhoA = STEEL.density_kg_m3 * np.pi * D**2 / 4
    return betaL**2 * np.sqrt(EI / (rhoA * L**4))


@pytest.mark.parametrize("shear", [False, True])
def test_free_free_beam_matches_euler_bernoulli(shear):
    r = uniform_rotor(L, D, N_EL, STEEL, shear=shear)
    w = undamped_frequencies(r)
    flexible = np.unique(np.round(w[w > 1.0], 6))  # each frequency twice (two planes)
    exact = _eb(np.array([4.730041, 7.853205, 10.995608]))
    rel = np.abs(flexible[:3] / exact - 1)
    # Euler-Bernoulli elements converge to the classical value; Timoshenko ones sit below
    # it by the shear and rotary-inertia correction, (r/L)^2-small for L/D = 40
    assert rel.max() < (5e-3 if not shear else 1e-2), rel
    if shear:
        assert np.all(flexible[:3] < exact)


def test_pinned_beam_matches_euler_bernoulli():
    r = uniform_rotor(L, D, N_EL, STEEL, shear=False)
    last = NODE_DOF * N_EL
    w = undamped_frequencies(r, fixed_dofs=[0, 1, last, last + 1])
    w = np.unique(np.round(w, 6))[:3]
    exact = _eb(np.pi * np.arange(1, 4))
    assert np.abs(w / exact - 1).max() < 5e-3


def test_jeffcott_rotor_on_isotropic_springs():
    """Light shaft, central disk: w^2 = k_eff / m with shaft 48 EI / L^3 in series with the
    two end springs; the whirl is independent of speed without tilt."""
    light = Material(2.1e11, 0.3, 1e-3)
    r = Rotor([ShaftElement(0.25, 0.04, material=light, shear=False)] * 4, [Disk(2, 20.0)])
    k = 2e6
    ks = 48 * light.E_Pa * np.pi * 0.04**4 / 64 / 1.0**3
    keff = 1 / (1 / ks + 1 / (2 * k))
    bearings = [constant_bearing(0, k), constant_bearing(4, k)]
    for omega in (0.0, 300.0):
        m = damped_modes(r, bearings, omega, n_modes=2)
        np.testing.assert_allclose(m.frequency_rad_s, np.sqrt(keff / 20.0), rtol=1e-3)


def test_gyroscopic_splitting_of_a_rigid_rotor():
    """Rigid shaft (massless, very stiff) with a central disk on two springs at +-a: the
    conical modes solve J_t w^2 -+ J_p Omega w - 2 k a^2 = 0, forward above backward."""
    stiff = Material(2.1e15, 0.3, 1e-3)
    a, m, Jt, Jp, k = 0.4, 50.0, 2.0, 3.0, 1e6
    r = Rotor([ShaftElement(a / 2, 0.1, material=stiff)] * 4, [Disk(2, m, Jp, Jt)])
    bearings = [constant_bearing(0, k), constant_bearing(4, k)]
    for omega in (0.0, 500.0, 2000.0):
        modes = damped_modes(r, bearings, omega, n_modes=4)
        kk = 2 * k * a * a
        fwd = (Jp * omega + np.sqrt((Jp * omega) ** 2 + 4 * Jt * kk)) / (2 * Jt)
        bwd = (-Jp * omega + np.sqrt((Jp * omega) ** 2 + 4 * Jt * kk)) / (2 * Jt)
        w = modes.frequency_rad_s
        bounce = np.sqrt(2 * k / m)
        conical = w[np.abs(w - bounce) > 1e-3 * bounce]
        if omega == 0:
            np.testing.assert_allclose(conical, fwd, rtol=1e-3)
        else:
            np.testing.assert_allclose(sorted(conical), sorted([bwd, fwd]), rtol=1e-3)
            f = modes.forward[np.abs(w - bounce) > 1e-3 * bounce]
            assert f[np.argmax(conical)] and not f[np.argmin(conical)]


def test_unbalance_response_peaks_at_the_critical_with_the_single_dof_amplification():
    """Jeffcott rotor with a damped support: the response peaks at w_n and the half-power
    amplification factor is 1 / (2 zeta) for the equivalent single-DOF system."""
    m, k, c = 20.0, 2e6, 300.0
    rigid = Material(2.1e16, 0.3, 1e-3)
    r = Rotor([ShaftElement(0.25, 0.04, material=rigid)] * 4, [Disk(2, m, 0.0, 0.1)],
              unbalances=[Unbalance(2, 1e-4)])
    bearings = [constant_bearing(0, k, c), constant_bearing(4, k, c)]
    wn = np.sqrt(2 * k / m)
    zeta = 2 * c / (2 * np.sqrt(2 * k * m))
    speeds = np.linspace(0.5 * wn, 1.5 * wn, 2001)
    resp = unbalance_response(r, bearings, speeds)
    amp = major_semi_axis(resp[:, NODE_DOF * 2], resp[:, NODE_DOF * 2 + 1])
    (peak,) = amplification_factor(speeds, amp)
    assert peak["critical_rad_s"] == pytest.approx(wn / np.sqrt(1 - 2 * zeta**2), rel=2e-3)
    assert peak["amplification_factor"] == pytest.approx(1 / (2 * zeta), rel=2e-2)
    # high above the critical the disk orbits about its centre of mass: |q| -> m e / m
    far = unbalance_response(r, bearings, [50 * wn])[0]
    assert major_semi_axis(far[8], far[9]) == pytest.approx(1e-4 / m, rel=2e-3)
    cb = campbell(r, bearings, np.linspace(0.0, 2 * wn, 41), n_modes=2)
    assert cb.critical_speeds()[0] == pytest.approx(wn * np.sqrt(1 - zeta**2), rel=1e-2)


def test_static_sag_on_two_supports_matches_the_beam_formula():
    """Journals held at their bearing's static position (here 0): midspan sag of a
    uniformly loaded simply supported beam, 5 w L^4 / (384 E I), plus the journal line."""
    from types import SimpleNamespace

    from tpjb.fullmodel.rotor.transient import static_state

    r = uniform_rotor(L, D, N_EL, STEEL, shear=False)
    bearings = [SimpleNamespace(node=0, static_coords=np.zeros(6)),
                SimpleNamespace(node=N_EL, static_coords=np.array([0.0, -1e-5, 0, 0, 0, 0]))]
    q = static_state(r, bearings, r.gravity())
    w = STEEL.density_kg_m3 * np.pi * D**2 / 4 * 9.81
    EI = STEEL.E_Pa * np.pi * D**4 / 64
    mid = N_EL // 2
    sag = -(q[NODE_DOF * mid + 1] - (-0.5e-5))
    assert sag == pytest.approx(5 * w * L**4 / (384 * EI), rel=1e-3)
    assert q[NODE_DOF * N_EL + 1] == pytest.approx(-1e-5, abs=1e-12)



def test_rotor_cli_json_and_bad_input(tmp_path, capsys):
    import json

    from tpjb.cli import main

    cfg = disk_rotor_file(tmp_path, "n_speeds = 80", "response_z_m = [0.5]")
    text = cfg.read_text()
    assert main(["rotor", str(cfg), "--campbell", "--unbalance", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    crit = out["campbell"]["critical_speeds_rad_s"]
    peaks = out["unbalance"]["nodes"][0]["peaks"]
    assert out["bearing_loads_N"] == pytest.approx([out["rotor_mass_kg"] * 9.81 / 2] * 2, rel=1e-6)
    # the first critical of the Campbell diagram is the first unbalance peak (to the grid step)
    assert crit and peaks and abs(crit[0] - peaks[0]["critical_rad_s"]) < 2 * 20000 * np.pi / 30 / 80
    cfg.write_text(text.replace("z_m = 0.5\nmass_kg", "z_m = 0.55\nmass_kg"))
    assert main(["rotor", str(cfg)]) == 2
    err = capsys.readouterr().err.strip()
    assert "disk[0].z_m" in err and "not on a node" in err and len(err.splitlines()) == 1


# Jeffcott rotor: a rigid massless-shaft disk on two damped springs, unbalance at the disk.
# Its disk response is the single-DOF one, X = m_u e w^2 / (2k - m w^2 + 2i c w).
JM, JK, JC, JU = 20.0, 2e6, 300.0, 1e-4


def _jeffcott():
    rigid = Material(2.1e16, 0.3, 1e-3)
    r = Rotor([ShaftElement(0.25, 0.04, material=rigid)] * 4, [Disk(2, JM, 0.0, 0.1)],
              unbalances=[Unbalance(2, JU)])
    return r, [constant_bearing(0, JK, JC), constant_bearing(4, JK, JC)]


def _jeffcott_exact():
    """Analytic peak speed, peak amplitude and half-power points of the single-DOF rotor."""
    from scipy.optimize import brentq

    wn, zeta = np.sqrt(2 * JK / JM), 2 * JC / (2 * np.sqrt(2 * JK * JM))

    def amp(w):
        return JU * w * w / abs(2 * JK - JM * w * w + 2j * JC * w)

    wp = wn / np.sqrt(1 - 2 * zeta**2)
    half = amp(wp) / np.sqrt(2)
    n1 = brentq(lambda w: amp(w) - half, 0.5 * wn, wp)
    n2 = brentq(lambda w: amp(w) - half, wp, 2 * wn)
    return wn, zeta, wp, amp(wp), n1, n2


@pytest.mark.parametrize("seeded", [True, False])
def test_refined_unbalance_response_resolves_the_jeffcott_amplification_factor(seeded):
    """From 8 speeds over 0.2-3 w_n (one every 0.4 w_n, ~6 half-power bandwidths apart) the
    refinement resolves the single-DOF peak: AF within 2 % of 1 / (2 zeta) and within 1 % of
    the exact half-power AF, the peak at w_n / sqrt(1 - 2 zeta^2), the half-power points to
    1 % of the bandwidth. Seeded by the Campbell diagram's critical speed, or from the grid's
    own maxima alone."""
    from tpjb.fullmodel.rotor.rotordynamics import resolve_unbalance

    r, bearings = _jeffcott()
    wn, zeta, wp, top, n1, n2 = _jeffcott_exact()
    grid = np.linspace(0.2 * wn, 3.0 * wn, 8)
    crit = campbell(r, bearings, grid, n_modes=2).critical_speeds() if seeded else []
    # unseeded the coarse grid must still hold a maximum near w_n (its sample at 1.0 w_n)
    sw = resolve_unbalance(r, bearings, grid, [2], crit, rtol=0.02, max_added=200)
    assert not sw.limited and sw.n_added <= 200
    (p,) = sw.peaks[2]
    assert p["converged"]
    assert p["amplification_factor"] == pytest.approx(1 / (2 * zeta), rel=2e-2)
    assert p["amplification_factor"] == pytest.approx(wp / (n2 - n1), rel=1e-2)
    assert p["critical_rad_s"] == pytest.approx(wp, rel=2e-3)
    assert p["peak_m"] == pytest.approx(top, rel=1e-2)
    assert abs(p["half_power_rad_s"][0] - n1) < 1e-2 * (n2 - n1)
    assert abs(p["half_power_rad_s"][1] - n2) < 1e-2 * (n2 - n1)
    # the plain grid gets the same peak badly wrong: that is what the refinement is for
    a = major_semi_axis(*unbalance_response(r, bearings, grid)[:, 8:10].T)
    plain = amplification_factor(grid, a)
    assert not plain or abs(plain[0]["amplification_factor"] * 2 * zeta - 1) > 0.2


def test_phase_lag_passes_90_deg_at_the_natural_frequency():
    """The disk's x response lags the heavy spot by atan(2 zeta r / (1 - r^2)), r = w / w_n:
    0 well below, 90 deg at w_n, 180 well above; the y probe reads the same lag."""
    from tpjb.fullmodel.rotor.rotordynamics import phase_lag_deg

    r, bearings = _jeffcott()
    wn, zeta, wp, *_ = _jeffcott_exact()
    w = np.array([0.1 * wn, wn, wp, 10 * wn])
    resp = unbalance_response(r, bearings, w)
    lag = phase_lag_deg(r, resp, 2)
    x = w / wn
    exact = np.degrees(np.arctan2(2 * zeta * x, 1 - x * x))
    assert lag == pytest.approx(exact, abs=0.1)
    assert lag[1] == pytest.approx(90.0, abs=0.1)
    assert phase_lag_deg(r, resp, 2, axis=1) == pytest.approx(exact, abs=0.1)


def test_unbalance_peak_limited_by_the_grid_warns():
    """A sweep that ends below the critical, or a refinement given no speeds, leaves the
    peak to the grid: one ResolutionWarning each, and no amplification factor from it."""
    from tpjb.errors import ResolutionWarning
    from tpjb.fullmodel.rotor.rotordynamics import resolve_unbalance

    r, bearings = _jeffcott()
    wn, zeta, *_ = _jeffcott_exact()
    with pytest.warns(ResolutionWarning, match="still rises at the sweep's end"):
        sw = resolve_unbalance(r, bearings, np.linspace(0.2 * wn, 0.9 * wn, 8), [2])
    assert sw.peaks[2] == [] and len(sw.limited) == 1
    with pytest.warns(ResolutionWarning, match="not resolved within 0 added speeds"):
        sw = resolve_unbalance(r, bearings, np.linspace(0.2 * wn, 3.0 * wn, 8), [2],
                               max_added=0)
    assert sw.n_added == 0


def test_api617_separation_margins():
    """API 617: required margin 17 (1 - 1 / (AF - 1.5)) % below the operating range,
    10 % more above it, none for AF < 2.5; the actual one from the nearer end of the range."""
    from tpjb.fullmodel.rotor.rotordynamics import separation_margin

    op = (8000.0, 9000.0)
    below = separation_margin({"critical_rad_s": 6000.0, "amplification_factor": 10.0}, op)
    assert below["separation_margin_pct"] == pytest.approx(25.0)
    assert below["required_separation_margin_pct"] == pytest.approx(17 * (1 - 1 / 8.5))
    assert below["separation_margin_met"]
    above = separation_margin({"critical_rad_s": 10000.0, "amplification_factor": 10.0}, op)
    assert above["separation_margin_pct"] == pytest.approx(100 / 9)
    assert above["required_separation_margin_pct"] == pytest.approx(10 + 17 * (1 - 1 / 8.5))
    assert not above["separation_margin_met"]
    inside = separation_margin({"critical_rad_s": 8400.0, "amplification_factor": 2.0}, op)
    assert inside["separation_margin_pct"] == pytest.approx(-5.0)
    assert inside["required_separation_margin_pct"] == 0.0 and inside["separation_margin_met"]


def test_rotor_cli_names_the_api617_figures(tmp_path, capsys):
    """The text output names the amplification factor and both separation margins; the
    refined peak agrees with the Campbell critical far better than the grid step; bad
    analysis.operating_rpm is a one-line error, exit 2."""
    import json

    from tpjb.cli import main

    cfg = disk_rotor_file(tmp_path, "n_speeds = 12", "response_z_m = [0.5]",
                          "operating_rpm = [9000.0, 10000.0]")
    text = cfg.read_text()
    assert main(["rotor", str(cfg), "--unbalance"]) == 0
    out = capsys.readouterr().out
    assert "amplification factor" in out and "separation margin (actual)" in out
    assert "required separation margin" in out and "bearing solves" in out
    assert main(["rotor", str(cfg), "--campbell", "--unbalance", "--json"]) == 0
    js = json.loads(capsys.readouterr().out)
    (p,) = js["unbalance"]["nodes"][0]["peaks"]
    crit = js["campbell"]["critical_speeds_rad_s"][0]
    step = (20000 - 500) / 11 * np.pi / 30
    # the peak (w_n / sqrt(1 - 2 zeta^2)) and the damped critical (w_n sqrt(1 - zeta^2)) differ
    # by 1.5 zeta^2 ~ 1e-5 here (AF ~ 375): the refined peak finds it to a fraction of a step
    assert abs(p["critical_rad_s"] - crit) < 0.05 * step
    assert js["unbalance"]["n_added_speeds"] > 0
    node = js["unbalance"]["nodes"][0]
    assert len(node["phase_lag_x_deg"]) == len(js["unbalance"]["speeds_rad_s"])
    cfg.write_text(text.replace("[9000.0, 10000.0]", "[10000.0, 9000.0]"))
    assert main(["rotor", str(cfg), "--unbalance"]) == 2
    err = capsys.readouterr().err.strip()
    assert "analysis.operating_rpm" in err and len(err.splitlines()) == 1
