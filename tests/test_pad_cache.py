"""On-disk cache of the condensed pad operators: a hit gives the built operators bit for bit,
every input is in the key, and a damaged, foreign or crafted file is never trusted (nor
unpickled) but rebuilt."""

from dataclasses import fields

import numpy as np
import pytest

from tpjb.fullmodel.film.geometry import build_geometry
from tpjb.fullmodel.film.reynolds import PadGrid
from tpjb.fullmodel.thermal import pad_cache
from tpjb.fullmodel.thermal.pad_fem import CondensedPad, PadFEM, PadMesh
from tpjb.fullmodel.thermal.settings import PadMaterial

GEO = build_geometry("tilting_pad", 0.07, 0.056, 7e-5, n_pads=5, pad_clearance=1.24e-4,
                     pad_arc=np.radians(56.3), pad_thickness=0.019)
GRID = PadGrid(GEO.pads[0], 0.07, 0.056, 7e-5, 10, 6)
MESH = PadMesh(4, 1, 4)
STEEL = PadMaterial()
UNPICKLED = []


def _record():
    UNPICKLED.append(True)
    return np.zeros(1)


class Payload:
    """Runs ``_record`` if anything unpickles it."""

    def __reduce__(self):
        return _record, ()


@pytest.fixture(scope="module")
def built():
    return PadFEM(GRID, 0.019, STEEL, MESH).condensed


@pytest.fixture
def folder(tmp_path, monkeypatch):
    monkeypatch.delenv("TPJB_NO_CACHE", raising=False)
    monkeypatch.setenv("TPJB_CACHE_DIR", str(tmp_path))
    return tmp_path


def same(a: CondensedPad, b: CondensedPad):
    for f in fields(CondensedPad):
        np.testing.assert_array_equal(getattr(a, f.name), getattr(b, f.name), err_msg=f.name)


def test_hit_gives_the_built_operators(folder, built):
    same(pad_cache.condensed_pad(GRID, 0.019, STEEL, MESH), built)   # miss: built and stored
    (entry,) = folder.glob("pad-*.npz")
    stored = entry.read_bytes()
    same(pad_cache.condensed_pad(GRID, 0.019, STEEL, MESH), built)   # hit
    assert entry.read_bytes() == stored                               # read, not rewritten


def test_only_the_most_recent_entries_are_kept(folder, built, monkeypatch):
    monkeypatch.setattr(pad_cache, "MAX_ENTRIES", 2)
    pad_cache.condensed_pad(GRID, 0.019, STEEL, MESH)
    first = set(folder.glob("pad-*.npz"))
    for h in (51.0, 52.0):
        pad_cache.condensed_pad(GRID, 0.019, PadMaterial(back_h_W_m2K=h), MESH)
    kept = set(folder.glob("pad-*.npz"))
    assert len(kept) == 2 and not first & kept


def test_every_input_is_in_the_key():
    key = pad_cache.cache_key(GRID, 0.019, STEEL, MESH)
    again = PadGrid(GEO.pads[0], 0.07, 0.056, 7e-5, 10, 6)
    assert pad_cache.cache_key(again, 0.019, STEEL, MESH) == key
    changed = [pad_cache.cache_key(GRID, 0.020, STEEL, MESH),
               pad_cache.cache_key(GRID, 0.019, PadMaterial(back_h_W_m2K=51.0), MESH),
               pad_cache.cache_key(GRID, 0.019, STEEL, PadMesh(4, 1, 6)),
               pad_cache.cache_key(PadGrid(GEO.pads[0], 0.07, 0.056, 7e-5, 10, 8), 0.019,
                                   STEEL, MESH),
               pad_cache.cache_key(PadGrid(GEO.pads[0], 0.07, 0.057, 7e-5, 10, 6), 0.019,
                                   STEEL, MESH)]
    assert len({key, *changed}) == 1 + len(changed)


def _write(path, **arrays):
    with open(path, "wb") as f:
        np.savez(f, **arrays)


@pytest.mark.parametrize("damage", ["garbage", "truncated", "pickle", "wrong_key", "shape",
                                    "nan", "extra"])
def test_a_bad_entry_is_rebuilt_never_trusted(folder, built, damage):
    key = pad_cache.cache_key(GRID, 0.019, STEEL, MESH)
    path = folder / f"pad-{key[:32]}.npz"
    good = {f.name: getattr(built, f.name) for f in fields(CondensedPad)}
    if damage == "garbage":
        path.write_bytes(b"not an npz file")
    elif damage == "truncated":
        _write(path, key=np.array(key), **good)
        path.write_bytes(path.read_bytes()[:5000])
    elif damage == "pickle":
        _write(path, key=np.array(key), **good | {"thermal_influence": np.array([Payload()])})
    elif damage == "wrong_key":
        _write(path, key=np.array("0" * 64), **good | {"deflection_uniform":
                                                       2 * built.deflection_uniform})
    elif damage == "shape":
        _write(path, key=np.array(key), **good | {"temperature": built.temperature[:, :-1]})
    elif damage == "nan":
        _write(path, key=np.array(key), **good | {"deflection_heat":
                                                  np.full_like(built.deflection_heat, np.nan)})
    else:
        _write(path, key=np.array(key), more=np.zeros(3), **good)
    same(pad_cache.condensed_pad(GRID, 0.019, STEEL, MESH), built)
    assert not UNPICKLED
    with np.load(path, allow_pickle=False) as z:   # rewritten as a valid entry
        assert str(z["key"][()]) == key


def test_switched_off(folder, built, monkeypatch):
    monkeypatch.setenv("TPJB_NO_CACHE", "1")
    same(pad_cache.condensed_pad(GRID, 0.019, STEEL, MESH), built)
    assert not list(folder.iterdir())
