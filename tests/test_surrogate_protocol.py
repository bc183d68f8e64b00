"""One surrogate protocol: ``ReducedBearing`` and ``BearingLaws`` save, load and carry their
state alike, predict the same ``Prediction`` mapping, and the plant's bearing element takes
anything with ``names_``, ``low_``, ``high_``, ``predict`` and ``to_casadi``."""

import json
import warnings
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from tpjb.rom.prediction import Prediction
from tpjb.rom.reduced import ReducedBearing
from tpjb.surrogates.laws.bearing import BearingLaws
from tpjb.surrogates.network.components import SurrogateBearing
from tpjb.surrogates.protocol import Surrogate, load_surrogate

from tpjb.errors import ConfigError

ROOT = Path(__file__).resolve().parents[1]
ROM = ROOT / "examples" / "gejb200m05_tehd_rom.npz"
LAWS = ROOT / "examples" / "gejb200m05_tehd_laws.json"


@pytest.fixture(scope="module", params=["rom", "laws"])
def surrogate(request):
    return load_surrogate(ROM if request.param == "rom" else LAWS, "test")


def _points(s, n=7):
    """Points inside the box and one outside it (speed beyond the top)."""
    X = s.low_ + (s.high_ - s.low_) * np.random.default_rng(0).random((n, len(s.names_)))
    X[-1, s.names_.index("speed_rpm")] = 1.2 * s.high_[s.names_.index("speed_rpm")]
    return X


def _predict(s, X):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the point outside the box, a drained sump
        return s.predict(X)


def _same(a, b):
    assert list(a) == list(b) and all(np.array_equal(a[k], b[k]) for k in a)
    assert a.std.keys() == b.std.keys() and all(np.array_equal(a.std[k], b.std[k], equal_nan=True)
                                                for k in a.std)
    for f in ("out_of_domain", "out_of_box", "distance"):
        assert np.array_equal(getattr(a, f), getattr(b, f), equal_nan=True), f


def test_the_loader_maps_each_file_to_its_surrogate():
    assert type(load_surrogate(ROM, "test")) is ReducedBearing
    assert type(load_surrogate(LAWS, "test")) is BearingLaws
    assert isinstance(load_surrogate(ROM, "test"), Surrogate)
    with pytest.raises(ConfigError, match="must end in .casadi, .npz or .json"):
        load_surrogate(ROOT / "README.md", "test")


def test_save_load_and_state_round_trips_predict_to_the_bit(surrogate, tmp_path):
    X = _points(surrogate)
    want = _predict(surrogate, X)
    cls = type(surrogate)
    path = surrogate.save(tmp_path / ("m.npz" if cls is ReducedBearing else "m.json"))
    _same(_predict(cls.load(path), X), want)
    _same(_predict(cls.from_state(*surrogate.to_state()), X), want)
    # the state is JSON-able parameters plus named numpy arrays, and survives a round trip
    params, arrays = surrogate.to_state()
    json.dumps(params)  # (the laws files write a NaN for a law's unused constant)
    assert all(isinstance(v, np.ndarray) for v in arrays.values())
    again = cls.from_state(*surrogate.to_state()).to_state()
    assert json.dumps(again[0]) == json.dumps(params)
    assert again[1].keys() == arrays.keys() and all(np.array_equal(again[1][k], arrays[k])
                                                    for k in arrays)


def test_a_prediction_is_a_read_only_mapping_over_the_outputs(surrogate):
    X = _points(surrogate)
    p = _predict(surrogate, X)
    assert isinstance(p, Prediction)
    assert list(p) == list(p.keys()) == list(p.outputs) and len(p) == len(p.outputs)
    assert dict(p.items()).keys() == p.outputs.keys()
    assert p["Kyy_N_m"] is p.outputs["Kyy_N_m"] and p["Kyy_N_m"].shape == (len(X),)
    with pytest.raises(TypeError):
        p["Kyy_N_m"] = 0.0
    with pytest.raises(TypeError):
        p.outputs["Kyy_N_m"] = 0.0
    json.dumps({k: v.tolist() for k, v in p.items()})  # as the commands print it
    assert p.out_of_domain.tolist() == [False] * (len(X) - 1) + [True]
    assert np.all(p.out_of_box[:-1] == 0.0) and p.out_of_box[-1] > 0.0
    assert p.distance.shape == (len(X),)
    if isinstance(surrogate, BearingLaws):  # no std nor distance; the validity outputs kept
        assert p.std == {} and np.all(np.isnan(p.distance)) and p.fields == {}
        assert np.array_equal(p["out_of_box"], p.out_of_box)
    else:
        assert "out_of_box" not in p and p.std.keys() == p.keys()


class FakeBearing:
    """A surrogate of no toolkit class: the flow of an orifice of 1 mm2, Cd 0.6."""

    names_ = ("speed_rpm", "supply_pressure_Pa")
    low_, high_ = np.array([1000.0, 1e5]), np.array([4000.0, 6e5])

    @staticmethod
    def _flow(p, lib=np):
        return 0.6e-6 * lib.sqrt(2 * p / 870.0)

    def predict(self, points):
        X = np.atleast_2d(points)
        return Prediction({"supply_flow_m3_s": self._flow(X[:, 1])}, np.zeros(len(X), bool),
                          np.zeros(len(X)))

    def to_casadi(self, outputs=None):
        n, p = ca.SX.sym("speed_rpm"), ca.SX.sym("supply_pressure_Pa")
        return ca.Function("fake", [n, p], [self._flow(p, ca) + 0 * n], list(self.names_),
                           ["supply_flow_m3_s"])


def test_the_network_bearing_takes_any_object_of_the_protocol():
    fake = FakeBearing()
    assert isinstance(fake, Surrogate)
    el = SurrogateBearing.of(fake, speed_rpm=3000.0, load_N=981.0)
    assert el.bounds == {"speed_rpm": (1000.0, 4000.0), "supply_pressure_Pa": (1e5, 6e5)}
    assert el.function.name_in() == list(fake.names_) and el.speed_rpm == 3000.0
    q = float(el.function(speed_rpm=3000.0, supply_pressure_Pa=3e5)["supply_flow_m3_s"])
    assert q == pytest.approx(fake.predict([[3000.0, 3e5]])["supply_flow_m3_s"][0], rel=1e-14)
    with pytest.raises(ConfigError, match="bearing.fixed.clearance_m: not an input of FakeBearing"):
        SurrogateBearing.of(fake, fixed={"clearance_m": 1e-4})
