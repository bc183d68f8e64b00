"""The dataset store survives its wrecks: damaged records count as missing and are recomputed,
one run at a time, and a full disk stops a run with one line, keeping what it finished."""

import errno
import io
import json
import os
import socket
import subprocess
import sys
import zipfile

import numpy as np
import pytest
from conftest import TEST_RIG, case_dict

from tpjb.cli import main
from tpjb.errors import ConfigError
from tpjb.training.design import make_design
from tpjb.training.runner import run
from tpjb.training.space import make_space
from tpjb.training.store import Store

SPACE = {"base": case_dict(TEST_RIG, solver={"n_theta": 12, "n_z": 4}),
         "parameters": {"speed_rpm": {"low": 6000.0, "high": 12000.0}}}


@pytest.fixture
def design(tmp_path):
    d = make_design(make_space(SPACE), 8, "sobol", seed=0)
    return d, d.save(tmp_path / "d.json")


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    return lines[0]


def _rewrite(path, change):
    """The record at ``path`` rewritten as a valid zip whose members ``change`` alters."""
    with zipfile.ZipFile(path) as zf:
        members = {n: zf.read(n) for n in zf.namelist()}
    change(members)
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        for n, b in members.items():
            zf.writestr(n, b)


def _npy(a) -> bytes:
    buf = io.BytesIO()
    np.save(buf, a)
    return buf.getvalue()


def _flip_field_bytes(path):
    """Damage the compressed bytes of the pressure field, leaving the zip's directory and
    local headers intact (what a bad sector or a torn write does)."""
    data = bytearray(path.read_bytes())
    with zipfile.ZipFile(path) as zf:
        info = zf.getinfo("field__pressure_Pa.npy")
    start = info.header_offset + 30 + len(info.filename) + len(info.extra)
    mid = start + info.compress_size // 2
    data[mid:mid + 16] = bytes(255 - b for b in data[mid:mid + 16])
    path.write_bytes(bytes(data))


def test_damaged_records_count_as_missing_and_are_recomputed(tmp_path, design, capsys):
    d, dpath = design
    store = Store(tmp_path / "st")
    run(d, store, workers=1, progress=False)
    before = {r["index"]: r for r in store.records()}
    assert len(before) == 8 and all(r["status"] == "ok" for r in before.values())
    p = {i: store.samples_dir / f"{i:06d}.npz" for i in range(8)}
    p[0].write_bytes(b"")                                      # a power loss: zero length
    _flip_field_bytes(p[1])                                    # field bytes damaged
    p[2].write_bytes(p[2].read_bytes()[: p[2].stat().st_size // 2])  # cut short
    zipfile.ZipFile(p[3], "w").close()                         # an empty archive
    _rewrite(p[4], lambda m: m.update({"meta.npy": _npy(np.array("{not json"))}))
    _rewrite(p[5], lambda m: m.update({"field__pressure_Pa.npy": _npy(np.zeros((5, 4, 12), "f4"))}))
    # the damage of record 1 is past what the zip directory shows: only its CRC tells
    with zipfile.ZipFile(p[1]) as zf:
        assert len(zf.namelist()) == len(zipfile.ZipFile(p[6]).namelist())
        assert zf.testzip() == "field__pressure_Pa.npy"

    st = store.status()
    assert (st["ok"], st["damaged"], st["pending"], st["total"]) == (2, 6, 6, 8)
    assert main(["train", "status", str(store.path)]) == 0
    assert "pending 6 (damaged 6: the next run recomputes them)" in capsys.readouterr().out
    with pytest.warns(UserWarning, match=r"6 damaged record\(s\)"):
        arr = store.to_arrays()
    assert list(arr["index"]) == [6, 7] and arr["fields"]["pressure_Pa"].shape == (2, 5, 12, 4)
    from tpjb.rom.reduced import ReducedBearing
    from tpjb.rom.regression import RBFInterpolant

    with pytest.warns(UserWarning, match=r"6 damaged record\(s\)"):  # what `rom fit` reads
        assert ReducedBearing(RBFInterpolant(), fields=False).fit(store).provenance_["n_samples"] == 2
    with pytest.raises(ConfigError, match="000001.npz is damaged .*CRC") as e:
        store.read(1)
    assert "\n" not in str(e.value)

    assert main(["train", "run", str(dpath), "--out", str(store.path), "--workers", "1"]) == 0
    assert capsys.readouterr().out.startswith("computed 6 samples")
    st = store.status()
    assert (st["ok"], st["damaged"], st["pending"]) == (8, 0, 0)
    for i, r in before.items():  # the recomputed samples are the same samples
        again = store.read(i)
        for k, v in r["outputs"].items():
            np.testing.assert_array_equal(again["outputs"][k], v)
        for k, v in r["fields"].items():
            np.testing.assert_array_equal(again["fields"][k], v)


def test_a_second_run_into_a_store_is_refused_with_one_line(tmp_path, design, capsys):
    d, dpath = design
    store = Store(tmp_path / "st")
    args = ["train", "run", str(dpath), "--out", str(store.path), "--workers", "1"]
    with store.lock():
        store.attach(d)
        in_flight = store.samples_dir / ".000000.npz.k3j9x2.tmp"  # the holder's record being written
        in_flight.write_bytes(b"PK")
        assert main(args) == 2
        line = _one_line(capsys.readouterr().err)
        assert f"{store.path} is in use by another run (pid {os.getpid()} on host " \
               f"{socket.gethostname()}, started 20" in line
        assert in_flight.exists() and not store.indices()
    # the holder is gone: the next run takes the store, and clears the dead writer's file
    assert main(args) == 0 and not in_flight.exists() and store.status()["ok"] == 8


def test_a_dead_runs_lock_is_taken_over(tmp_path, design, capsys):
    d, dpath = design
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)
    store = Store(tmp_path / "st")
    store.path.mkdir()
    (store.path / "lock").write_text(json.dumps({"pid": int(dead.stdout), "host": socket.gethostname(),
                                                 "started": "2020-01-01 00:00:00 +0000"}))
    assert main(["train", "run", str(dpath), "--out", str(store.path), "--workers", "1"]) == 0
    assert store.status()["ok"] == 8
    with store.lock():  # released at the end of the run
        pass


def test_a_full_disk_stops_the_run_with_one_line_and_keeps_the_finished_records(
        tmp_path, design, capsys, monkeypatch):
    d, dpath = design
    store = Store(tmp_path / "st")
    real, calls = np.savez_compressed, []

    def savez_until_full(fh, **arrays):
        calls.append(1)
        if len(calls) <= 3:
            return real(fh, **arrays)
        fh.write(b"PK\x03\x04 half a record")
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(np, "savez_compressed", savez_until_full)
    args = ["train", "run", str(dpath), "--out", str(store.path), "--workers", "1"]
    assert main(args) == 2
    line = _one_line(capsys.readouterr().err)
    assert "store: cannot write" in line and "000003.npz (No space left on device)" in line
    assert "the 3 samples it finished are kept (run again to resume)" in line
    st = store.status()
    assert (st["ok"], st["damaged"], st["pending"]) == (3, 0, 5)
    assert sorted(p.name for p in store.samples_dir.iterdir()) == \
        ["000000.npz", "000001.npz", "000002.npz"]  # no temporary file left behind
    monkeypatch.setattr(np, "savez_compressed", real)
    assert main(args) == 0 and store.status()["ok"] == 8


def test_output_paths_of_train_are_checked_first(tmp_path, design, capsys):
    d, dpath = design
    space = tmp_path / "space.toml"
    lines = []
    for sec, table in SPACE["base"].items():
        lines.append(f"[base.{sec}]")
        lines += [f"{k} = {json.dumps(v)}" for k, v in table.items()]
    space.write_text("\n".join(lines + ["[parameters.speed_rpm]", "low = 6000.0", "high = 12000.0"]))
    assert main(["train", "design", str(space), "-n", "2", "--out", str(tmp_path / "no" / "d.json")]) == 2
    assert "--out: the folder" in _one_line(capsys.readouterr().err)
    (tmp_path / "file").write_text("")
    assert main(["train", "run", str(dpath), "--out", str(tmp_path / "file")]) == 2
    assert "--out:" in _one_line(capsys.readouterr().err) and not (tmp_path / "file").read_text()


def test_a_file_system_without_locks_warns(tmp_path, design, monkeypatch):
    import fcntl

    def no_locks(fd, op):
        raise OSError(errno.ENOLCK, os.strerror(errno.ENOLCK))

    monkeypatch.setattr(fcntl, "flock", no_locks)
    d, _ = design
    with pytest.warns(UserWarning, match="cannot lock .* a second run into this store would not"):
        run(make_design(d.space, 1, "sobol"), Store(tmp_path / "st"), workers=1, progress=False)
