"""Cross-check against ROSS (optional: skipped when ross-rotordynamics is not installed).
Run with: pip install ross-rotordynamics "plotly<6" && python -m pytest -q tests/test_ross.py"""

import warnings

import numpy as np
import pytest

with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    rs = pytest.importorskip("ross")

from tpjb.fullmodel.rotor.fe_rotor import Disk, Material, Rotor, ShaftElement, Unbalance  # noqa: E402
from tpjb.fullmodel.rotor.ross_export import to_ross_rotor  # noqa: E402
from tpjb.fullmodel.rotor.rotordynamics import constant_bearing, damped_modes, unbalance_response  # noqa: E402


def test_same_shaft_in_ross_gives_the_same_modes_and_unbalance_response():
    rotor = Rotor([ShaftElement(0.15, 0.10, material=Material(2.1e11, 0.3, 7850.0))] * 8,
                  [Disk(4, 40.0, 0.5, 0.26)], [Unbalance(4, 2e-5)])
    bearings = [constant_bearing(1, 1e8, 1e4), constant_bearing(7, 1e8, 1e4)]
    ross_rotor = to_ross_rotor(rotor, bearings)
    ndof = ross_rotor.number_dof
    for speed in (0.0, 1000.0):  # gyroscopic splitting at speed
        ours = np.sort(damped_modes(rotor, bearings, speed, 6).frequency_rad_s)
        theirs = np.sort(ross_rotor.run_modal(speed=speed).wd)[:6]
        np.testing.assert_allclose(ours, theirs, rtol=1e-6)
    w = np.array([500.0, 800.0, 1200.0])
    ours = np.abs(unbalance_response(rotor, bearings, w)[:, 16:18]).T
    res = ross_rotor.run_unbalance_response(node=4, unbalance_magnitude=2e-5, unbalance_phase=0.0,
                                            frequency=w)
    np.testing.assert_allclose(ours, np.abs(res.forced_resp[4 * ndof:4 * ndof + 2]), rtol=1e-6)


def test_full_model_bearing_exports_as_a_ross_element_vs_speed():
    import copy

    from conftest import TEST_RIG

    from tpjb.fullmodel import make_case
    from tpjb.fullmodel.rotor.ross_export import to_ross_bearing
    from tpjb.fullmodel.rotor.rotordynamics import full_model_bearing

    def case(omega):
        d = copy.deepcopy(TEST_RIG)
        d["operating"]["speed_rpm"] = omega * 30 / np.pi
        d["solver"] = {"n_theta": 12, "n_z": 4}
        return make_case(d)

    b = full_model_bearing(3, case)
    speeds = np.array([600.0, 900.0, 1200.0])
    el = to_ross_bearing(b, speeds)
    for w in speeds:
        K, C = b.coefficients(w)
        assert el.kxx_interpolated(w) == pytest.approx(K[0, 0], rel=1e-9)
        assert el.cyy_interpolated(w) == pytest.approx(C[1, 1], rel=1e-9)
