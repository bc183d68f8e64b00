"""Lumped bearing-flow references (fullmodel.lumped) against hand values, limits and seed Table 6.1.

Measured on the 12 rows of Table 6.1 with the Table 7.2 parameters (4 holes, rho = 880 kg/m3):
  ideal orifice (Cd 0.6689, A0 5.0265e-5 m2):             mean |rel. error| 8.38 %, max 12.7 %
  GE formula, D = 1.25 in, beta = 0.121 (bore 3.84 mm):    mean 8.06 %, max 19.5 % (58.2 l/min at 0.5 MPa)
  GE formula, bore 4 mm (beta = 4 mm / 31.75 mm = 0.126):  mean 2.89 %, max 12.8 % (63.1 l/min at 0.5 MPa)
  GE formula, bore 4 mm and beta 0.121 (D = 33.06 mm):     mean 2.84 %, max 13.0 % (63.0 l/min at 0.5 MPa)
The GE numbers are for the turbulent coefficient only (laminar term off, see GE_FORMULA_READING).
"""

import csv
import math

import numpy as np
import pytest

from tpjb.fullmodel.validation import lumped
from tpjb.fullmodel.validation.flow_rates import default_data

# Seed Table 6.1, the 12 rows of data/table61_flow_rates.csv: (pressure drop [MPa], flow [l/min]).
TABLE61 = [(0.50, 62.81), (0.52, 63.14), (0.51, 63.13), (0.51, 63.02), (0.51, 65.79), (0.20, 45.77),
           (0.17, 37.79), (1.11, 93.04), (1.06, 89.31), (0.23, 41.84), (0.24, 44.18), (0.50, 60.36)]
DP = np.array([r[0] for r in TABLE61]) * 1e6
Q_MEAS = np.array([r[1] for r in TABLE61]) / 6.0e4  # m3/s
CD, A0, RHO = 0.6689, 5.0265e-5, 880.0  # seed Table 7.2
D_IN, BETA, N_HOLES = 1.25, 0.121, 4


def rel_err(q):
    return np.abs(q - Q_MEAS) / Q_MEAS


def test_embedded_rows_match_the_csv():
    """The hand-typed rows equal the bundled copy of the seed's data (fullmodel/validation/data)."""
    with default_data().open() as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    assert [(float(r["pressure_MPa"]), float(r["flow_l_min"])) for r in rows] == TABLE61


def test_ideal_orifice_hand_value_and_scalings():
    q = lumped.ideal_orifice_flow(0.5e6, A0, CD, RHO)
    assert isinstance(q, float)
    assert q == pytest.approx(0.6689 * 5.0265e-5 * math.sqrt(2 * 0.5e6 / 880), rel=1e-12)
    assert q * 6e4 == pytest.approx(68.0, abs=0.1)  # the ~68 l/min of the issue
    assert lumped.ideal_orifice_flow(4 * 0.5e6, A0, CD, RHO) == pytest.approx(2 * q, rel=1e-12)
    assert lumped.ideal_orifice_flow(0.5e6, 3 * A0, CD, RHO) == pytest.approx(3 * q, rel=1e-12)
    assert lumped.ideal_orifice_flow(0.5e6, A0, CD / 2, RHO) == pytest.approx(q / 2, rel=1e-12)
    assert lumped.ideal_orifice_flow(0.0, A0, CD, RHO) == 0.0
    qv = lumped.ideal_orifice_flow(DP, A0, CD, RHO)
    assert qv.shape == DP.shape and np.allclose(qv / np.sqrt(DP), q / math.sqrt(0.5e6))


def test_ideal_orifice_against_table61_about_8_percent():
    e = rel_err(lumped.ideal_orifice_flow(DP, A0, CD, RHO))
    assert 0.06 < e.mean() < 0.10  # measured 8.38 %
    assert e.max() < 0.15  # measured 12.7 % (row 19, 0.50 MPa, 60.36 l/min)


@pytest.mark.parametrize(("name", "bad"), [("dp_Pa", -1.0), ("dp_Pa", [1e5, -2.0]), ("dp_Pa", float("nan")),
                                           ("area_m2", 0.0), ("Cd", 1.2), ("Cd", 0.0), ("density_kg_m3", -880.0)])
def test_ideal_orifice_rejects_bad_input_naming_the_argument(name, bad):
    args = {"dp_Pa": 0.5e6, "area_m2": A0, "Cd": CD, "density_kg_m3": RHO} | {name: bad}
    with pytest.raises(ValueError, match=name):
        lumped.ideal_orifice_flow(**args)


def test_ge_coefficient_beta_to_zero_limits():
    for D in (0.5, 1.25, 4.0):
        s = D**-0.25
        exact = 0.6014 - 0.01352 * s + (0.376 + 0.07257 * s) * 0.1 / D  # 0.00025/(0.0025 D) = 0.1/D
        assert lumped.ge_flow_coefficient(D, 1e-6) == pytest.approx(exact, rel=1e-12)
    # the limit 0.6014 - 0.01352 D^-0.25 holds when the duct is also large (remainder ~ 0.04 / D)
    D = 1e4
    assert lumped.ge_flow_coefficient(D, 1e-6) == pytest.approx(0.6014 - 0.01352 * D**-0.25, abs=1e-5)


@pytest.mark.parametrize("beta", [0.2, 0.3, 0.4, 0.5, 0.6])
def test_ge_coefficient_matches_iso5167_corner_taps_at_high_reynolds(beta):
    # ISO 5167-2 (Reader-Harris/Gallagher), corner taps, Re -> infinity, D >= 71.12 mm: every Reynolds
    # and tapping term vanishes and C = 0.5961 + 0.0261 b^2 - 0.216 b^8; flow coefficient K = C / sqrt(1 - b^4).
    k_iso = (0.5961 + 0.0261 * beta**2 - 0.216 * beta**8) / math.sqrt(1 - beta**4)
    assert lumped.ge_flow_coefficient(4.0, beta) == pytest.approx(k_iso, rel=0.01)


def test_ge_coefficient_table72_value_and_laminar_flag():
    k = lumped.ge_flow_coefficient(D_IN, BETA)
    assert k == pytest.approx(0.62084, abs=1e-5)
    assert lumped.ge_flow_coefficient(D_IN, BETA, laminar_factor=0.0) == k
    br = lumped.ge_laminar_bracket(D_IN, BETA)
    assert br == pytest.approx(0.0002 + 0.0011 / 1.25 + (0.0038 + 0.0004 / 1.25) * (0.121**2 + 22.75 * 0.121**16))
    assert lumped.ge_flow_coefficient(D_IN, BETA, laminar_factor=10.0) == pytest.approx(k + 10 * br)
    with pytest.raises(ValueError, match="laminar_factor"):
        lumped.ge_flow_coefficient(D_IN, BETA, laminar_factor=-1.0)
    for bad in (0.0, 1.0, 1.3):
        with pytest.raises(ValueError, match="beta"):
            lumped.ge_flow_coefficient(D_IN, bad)


def test_ge_flow_equals_the_seed_unit_constant_form():
    # eq 1.11 read as Q [m3/h] = 1.265 D[mm]^2 k n beta^2 / sqrt(1 - beta^4) sqrt(dp[bar] / rho)
    k = lumped.ge_flow_coefficient(D_IN, BETA)
    d_mm, dp_bar = D_IN * 25.4, 5.0
    q_m3h = 1.265 * d_mm**2 * k * N_HOLES * BETA**2 / math.sqrt(1 - BETA**4) * math.sqrt(dp_bar / RHO)
    q = lumped.ge_orifice_flow(0.5e6, D_IN * 0.0254, BETA, RHO, n_orifices=N_HOLES)
    assert q * 3600 == pytest.approx(q_m3h, rel=1e-3)  # 1.265 vs the exact 1.2645


def test_ge_flow_sqrt_dp_and_hole_count():
    Dm = D_IN * 0.0254
    q1 = lumped.ge_orifice_flow(0.5e6, Dm, BETA, RHO)
    assert lumped.ge_orifice_flow(4 * 0.5e6, Dm, BETA, RHO) == pytest.approx(2 * q1, rel=1e-12)
    assert lumped.ge_orifice_flow(0.5e6, Dm, BETA, RHO, n_orifices=4) == pytest.approx(4 * q1, rel=1e-12)
    qv = lumped.ge_orifice_flow(DP, Dm, BETA, RHO)
    assert np.allclose(qv / np.sqrt(DP), q1 / math.sqrt(0.5e6), rtol=1e-12)
    with pytest.raises(ValueError, match="n_orifices"):
        lumped.ge_orifice_flow(0.5e6, Dm, BETA, RHO, n_orifices=0)
    with pytest.raises(ValueError, match="dp_Pa"):
        lumped.ge_orifice_flow(-1.0, Dm, BETA, RHO)


def test_ge_flow_against_table61():
    q = lumped.ge_orifice_flow(DP, D_IN * 0.0254, BETA, RHO, n_orifices=N_HOLES)
    q_ideal = lumped.ideal_orifice_flow(DP, A0, CD, RHO)
    assert 55.0 < q[0] * 6e4 < 62.0  # 58.2 l/min at 0.5 MPa; measured 62.8 and 60.4
    assert np.all(q < q_ideal)  # smaller bore (3.84 mm) and coefficient (0.621) than the ideal model's
    assert rel_err(q).mean() < 0.10  # measured 8.06 %


def test_reading_text_is_there_for_the_cli():
    text = lumped.GE_FORMULA_READING
    assert isinstance(text, str) and "1.265" in text and "laminar" in text
