"""Fuzzing the files the toolkit reads (issue 32 item 7): byte-level mutations of the bundled
reduced model (`rom predict`) and laws file (`laws show`), and damaged, truncated, linked or
special store records (`train status`). Every mutant must end in bad input (exit 2, one
line) or an answer (exit 0) within a few seconds, never in a traceback or a hang; a model
that still loads must predict what the unmutated one does (a flip the zip's CRC-32 does not
cover changes no number), and a store's damaged records are counted, not read.

The default profile (CI) draws ``CI`` mutants of each kind; ``TPJB_FUZZ=long`` draws ``LONG``
and prints the counts (``python benchmarks/fuzz_configs.py`` runs it with tests/test_fuzz.py).
"""

import collections
import contextlib
import io
import json
import os
import shutil
import time
import zipfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from tpjb.cli import main

ROOT = Path(__file__).resolve().parents[1]
MODEL = ROOT / "examples" / "gejb200m05_tehd_rom.npz"
LAWS = ROOT / "examples" / "gejb200m05_laws.json"
AT = ["--at", "speed_rpm=4000", "load_N=1000", "supply_pressure_Pa=5e5",
      "supply_temperature_C=50"]
CI, LONG_N = 8, 500
WALL_S = 20.0  # a load and a prediction on a busy machine: a hang or a runaway read is far past
COUNTS = {k: collections.Counter() for k in ("model", "laws", "store")}
LONG = os.environ.get("TPJB_FUZZ") == "long"
PROFILE = settings(max_examples=LONG_N if LONG else CI, deadline=None, derandomize=True,
                   database=None, suppress_health_check=[HealthCheck.too_slow,
                                                         HealthCheck.function_scoped_fixture])


def _cli(kind, argv, where):
    """(exit code, stdout) of ``tpjb argv``; asserts no traceback, the time and one line."""
    err, out = io.StringIO(), io.StringIO()
    t0 = time.perf_counter()
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
            rc = main(argv)
    except BaseException as e:  # a traceback: the defect this test exists to find
        COUNTS[kind]["traceback"] += 1
        raise AssertionError(f"{where}: {type(e).__name__}: {e}") from None
    wall = time.perf_counter() - t0
    COUNTS[kind][{0: "answer", 2: "bad input", 3: "no solution"}.get(rc, f"exit {rc}")] += 1
    assert rc in (0, 2), (where, rc, err.getvalue()[-500:])
    if wall > WALL_S:
        COUNTS[kind]["past its time"] += 1
    assert wall <= WALL_S, f"{where}: {wall:.1f} s"
    lines = [ln for ln in err.getvalue().strip().splitlines() if ln.startswith("tpjb: error")]
    if rc == 2:
        assert len(err.getvalue().strip().splitlines()) == 1 and len(lines) == 1, \
            (where, err.getvalue())
    return rc, out.getvalue()


@st.composite
def byte_mutants(draw, data: bytes):
    """``data`` with one mutation: bytes flipped or set, cut short, a run of bytes repeated
    or deleted."""
    kind = draw(st.sampled_from(["flip", "set", "truncate", "repeat", "delete"]))
    at = draw(st.integers(0, len(data) - 1))
    if kind == "flip":
        n = draw(st.integers(1, 8))
        out = data[:at] + bytes(b ^ 0xFF for b in data[at:at + n]) + data[at + n:]
    elif kind == "set":
        out = data[:at] + bytes([draw(st.sampled_from([0, 1, 0x7F, 0x80, 0xFF]))] * 4) + data[at + 4:]
    elif kind == "truncate":
        out = data[:at]
    elif kind == "repeat":
        n = draw(st.integers(1, 64))
        out = data[:at] + data[at:at + n] * draw(st.integers(2, 100)) + data[at + n:]
    else:
        out = data[:at] + data[at + draw(st.integers(1, 256)):]
    return f"{kind} at {at}", out


@st.composite
def member_mutants(draw):
    """The model with one zip member's array replaced: another dtype, another or a huge
    declared shape, an object array, the header nested deeply."""
    import numpy as np

    with zipfile.ZipFile(MODEL) as zf:
        names = zf.namelist()
        members = {n: zf.read(n) for n in names}
    name = draw(st.sampled_from(names))
    kind = draw(st.sampled_from(["dtype", "shape", "huge", "object", "nan", "deep"]))
    buf = io.BytesIO()
    if kind == "deep" or name == "header.npy" and kind == "object":
        np.save(buf, np.array("[" * 10000 + "]" * 10000))
    elif kind == "object":
        np.save(buf, np.array([None, 1], dtype=object), allow_pickle=True)
    else:
        a = np.load(io.BytesIO(members[name]), allow_pickle=False)
        if kind == "dtype":
            a = a.astype(np.int8) if a.dtype.kind != "U" else np.zeros(3)
        elif kind == "shape":
            a = a.reshape(-1)[: max(1, a.size // 2)]
        elif kind == "nan" and a.dtype.kind == "f":
            a = np.full_like(a, np.nan)
        np.save(buf, a)
        if kind == "huge":
            raw = bytearray(buf.getvalue())
            head = raw[:raw.index(b"\n") + 1].decode("latin1")
            shape = "(" + ", ".join(["100000"] * 4) + ")"
            head2 = head[:head.index("'shape': ") + 9] + shape + head[head.index("}"):]
            buf = io.BytesIO(head2.encode("latin1") + bytes(raw[len(head):]))
    members[name] = buf.getvalue()
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w") as zf:
        for n, b in members.items():
            zf.writestr(n, b)
    return f"{name}: {kind}", out.getvalue()


@pytest.fixture(scope="module")
def reference():
    rc, out = _cli("model", ["rom", "predict", str(MODEL), *AT, "--json"], "the bundled model")
    assert rc == 0
    COUNTS["model"].clear()
    return json.loads(out)["outputs"]


def _model_case(tmp_path_factory, reference, where, data):
    path = tmp_path_factory.mktemp("fuzz") / "model.npz"
    path.write_bytes(data)
    rc, out = _cli("model", ["rom", "predict", str(path), *AT, "--json"], where)
    if rc == 0:
        got = json.loads(out)["outputs"]
        if got != reference:
            COUNTS["model"]["answer failing its own check"] += 1
        assert got == reference, f"{where}: a mutated model predicts otherwise"


@PROFILE
@given(byte_mutants(MODEL.read_bytes()))
def test_a_byte_mutated_model_is_refused_or_predicts_as_the_original(tmp_path_factory, reference, m):
    _model_case(tmp_path_factory, reference, *m)


@PROFILE
@given(member_mutants())
def test_a_model_with_a_mutated_member_is_refused_or_predicts_as_the_original(tmp_path_factory,
                                                                              reference, m):
    _model_case(tmp_path_factory, reference, *m)


@PROFILE
@given(byte_mutants(LAWS.read_bytes()))
def test_a_byte_mutated_laws_file_is_refused_or_read(tmp_path_factory, m):
    where, data = m
    path = tmp_path_factory.mktemp("fuzz") / "laws.json"
    path.write_bytes(data)
    _cli("laws", ["laws", "show", str(path)], where)


@pytest.fixture(scope="module")
def store_master(tmp_path_factory):
    from conftest import TEST_RIG

    from tpjb.training.design import make_design
    from tpjb.training.runner import run
    from tpjb.training.space import make_space
    from tpjb.training.store import Store

    root = tmp_path_factory.mktemp("store")
    sp = make_space({"base": TEST_RIG, "parameters": {"speed_rpm": {"low": 6000.0,
                                                                    "high": 12000.0}}})
    run(make_design(sp, 3, "sobol", seed=0), Store(root / "st"), workers=1, progress=False)
    return root / "st"


RECORD_KINDS = ["bytes", "link_out", "fifo", "dev_zero", "folder", "empty", "samples_link"]


@st.composite
def record_mutants(draw):
    index = draw(st.integers(0, 2))
    cut = draw(st.booleans())  # cut short there, or 8 bytes flipped there
    return index, (cut, draw(st.floats(0.0, 1.0)))


@PROFILE
@given(m=record_mutants())
def test_a_byte_mutated_or_cut_record_is_counted_as_damaged(tmp_path_factory, store_master, m):
    _record_case(tmp_path_factory, store_master, "bytes", *m)


@pytest.mark.parametrize("kind", RECORD_KINDS[1:])
@pytest.mark.parametrize("index", range(3))
def test_a_linked_or_special_record_is_refused(tmp_path_factory, store_master, kind, index):
    _record_case(tmp_path_factory, store_master, kind, index, None)


def _record_case(tmp_path_factory, store_master, kind, index, mutation):
    """Byte mutations of a record, truncations, a link out of the store, a FIFO, /dev/zero, a
    folder, an empty file, a linked samples/ folder: `train status` counts it as damaged
    (exit 0) or refuses the store (exit 2, one line), and reads nothing outside it."""
    root = tmp_path_factory.mktemp("fuzz")
    st = root / "st"
    shutil.copytree(store_master, st)
    rec = st / "samples" / f"{index:06d}.npz"
    outside = root / "outside.npz"
    shutil.copy(rec, outside)
    where = f"record {index}: {kind}"
    if kind == "bytes":
        data = rec.read_bytes()
        cut, at = mutation[0], int(mutation[1] * (len(data) - 1))
        where += f" ({'cut' if cut else 'flipped'} at {at})"
        rec.write_bytes(data[:at] if cut else
                        data[:at] + bytes(b ^ 0xFF for b in data[at:at + 8]) + data[at + 8:])
    elif kind == "samples_link":
        shutil.move(st / "samples", root / "elsewhere")
        (st / "samples").symlink_to(root / "elsewhere")
    else:
        rec.unlink()
        {"link_out": lambda: rec.symlink_to(outside), "fifo": lambda: os.mkfifo(rec),
         "dev_zero": lambda: rec.symlink_to("/dev/zero"), "folder": rec.mkdir,
         "empty": lambda: rec.write_bytes(b"")}[kind]()
    rc, out = _cli("store", ["train", "status", str(st), "--json"], where)
    if kind in ("link_out", "fifo", "dev_zero", "folder", "samples_link"):
        assert rc == 2, where  # refused: nothing read through a link or from a special file
    else:
        s = json.loads(out)
        assert rc == 0 and s["ok"] + s["damaged"] == 3 and s["damaged"] <= 1, (where, s)


def test_zz_print_the_counts(capsys):
    """Last in the file: the counts of the mutants drawn above (shown with -s)."""
    with capsys.disabled():
        for kind, counts in COUNTS.items():
            print(f"\nfuzzed {kind} files: {sum(counts.values())} "
                  + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())), end="")
        print()
