"""Crash-safe dataset store: one compressed ``.npz`` record per sample plus the design.

Layout::

    STORE/design.json            the design the store was run from (atomic copy)
    STORE/lock                   held (flock) by the one run writing into the store
    STORE/samples/000042.npz     sample 42: inputs, outputs, fields, status, timing, provenance

Why this format: every record is written under a fresh temporary name (``atomic_output``:
``mkstemp``, so never through a planted symlink) and renamed into place, an atomic step on
POSIX file systems, so a crash or ``kill -9`` at any moment leaves each sample either complete
or absent, and there is no shared index that a crash could corrupt (the index is the directory
listing). Records are not fsync'ed (that cost ~30 % of a 0.1 s sample): a process crash loses
nothing written, but a power loss may leave the last records empty or cut short. Every reader
therefore verifies each record whole (each zip member read back against its CRC-32, a
decodable header, field shapes that match the header's mesh); a record that fails counts as
missing: status reports it as damaged, a run recomputes it (the new record replaces it
atomically), and readers skip it with a warning. A store reads and writes only inside its
own folder: a ``samples/``, ``design.json`` or record that is a symbolic link, and a record
that is a FIFO or a device, are refused (a one-line ConfigError, exit 2; every file is read
through ``tpjb.io.read_input``, links not followed). Records are written by the coordinating
process only, so workers on a cluster need no access to the store. npz is numpy's own format
(no extra dependency, read back as arrays, fields keep their shapes); HDF5 or zarr would need
a single writer with journaling to give the same guarantee. The cost is one file per sample:
fine up to ~1e5 samples, and reading is a directory scan.

One run at a time: ``lock()`` takes an exclusive ``flock`` on ``STORE/lock``. The kernel drops
it when its holder dies, even by ``kill -9``, so a dead run's lock is free at once, with no
stale-lock heuristic (a pid check cannot judge another host, and a takeover by rename races
with a second taker); the file names the holder (pid, host, start time) for the refusal.
"""

from __future__ import annotations

import io
import json
import math
import os
import re
import socket
import time
import warnings
import zipfile
import zlib
from contextlib import contextmanager
from functools import lru_cache
from pathlib import Path

import numpy as np

from tpjb.errors import ConfigError, DamagedRecord, FileTooLarge, MissingFile, StoreWarning
from tpjb.io import atomic_output, check_output_dir, read_input, zip_entry_count

from .design import Design, load_design

RECORD_NAME = re.compile(r"\d{6,}\.npz")
STATUSES = ("ok", "failed")
MAX_HEADER_BYTES = 64 << 20  # a header holds a traceback at most: bounds a crafted file
# a record's fields on a 400 x 150 mesh of 5 pads, float32, six of them: about 7 MB deflated
MAX_RECORD_BYTES = 256 << 20
MAX_RECORD_ENTRIES = 64  # the header and at most six fields


class Store:
    def __init__(self, path):
        self.path = Path(path)
        self.samples_dir = self.path / "samples"
        self._lock_fd = None

    # -- one run at a time ------------------------------------------------------------
    @contextmanager
    def lock(self):
        """Hold the store for one run. Another live run holding it is a ConfigError naming
        it (pid, host, start time)."""
        check_output_dir(self.path, "store")
        path = self.path / "lock"
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0), 0o666)
        except OSError as e:
            raise ConfigError(f"store: cannot open the lock file {path} ({e.strerror})") from None
        try:
            try:
                import fcntl

                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise ConfigError(f"store: {self.path} is in use by another run "
                                  f"({_holder(fd)}); wait for it to end or stop it") from None
            except (ImportError, OSError) as e:  # no fcntl (Windows), or a file system without locks
                warnings.warn(f"store: cannot lock {path} ({getattr(e, 'strerror', None) or e}): "
                              "a second run into this store would not be detected", StoreWarning,
                              stacklevel=3)
            me = {"pid": os.getpid(), "host": socket.gethostname(),
                  "started": time.strftime("%Y-%m-%d %H:%M:%S %z")}
            try:
                os.ftruncate(fd, 0)
                os.pwrite(fd, json.dumps(me).encode(), 0)
            except OSError as e:
                raise ConfigError(f"store: cannot write the lock file {path} ({e.strerror})") from None
            self._lock_fd = fd
            yield self
        finally:
            self._lock_fd = None
            os.close(fd)  # drops the flock

    # -- writing ----------------------------------------------------------------------
    def attach(self, design: Design) -> None:
        """Create the store for ``design``, or check that an existing store belongs to it
        (same space; the design may have been extended since). Under ``lock()`` only: it
        deletes the temporary files of writers that were killed."""
        if self._lock_fd is None:
            raise RuntimeError("Store.attach: hold Store.lock() first")
        self._no_link(self.samples_dir)
        try:
            self.samples_dir.mkdir(exist_ok=True)
        except OSError as e:
            raise ConfigError(f"store: cannot create {self.samples_dir} ({e.strerror})") from None
        meta = self.path / "design.json"
        if os.path.lexists(meta):
            old = load_design(meta, follow_links=False)
            if old.space.hash() != design.space.hash() or len(old) > len(design) or \
                    not np.array_equal(old.points, design.points[:len(old)]):
                raise ConfigError(f"store: {self.path} was run from another design (a store "
                                  "can only grow with an extension of its own design)")
        design.save(meta)
        # `.NNNNNN.npz.XXXXXXXX.tmp` from atomic_output; `.NNNNNN.PID.tmp.npz` from older versions
        for pattern in (".*.tmp", ".*.tmp.npz"):
            for stale in self.samples_dir.glob(pattern):
                stale.unlink(missing_ok=True)

    def write(self, record: dict) -> Path:
        """Write one sample record atomically (an OS error, e.g. a full disk, is a one-line
        ConfigError; the records already written stay as they are)."""
        i = int(record["index"])
        final = self.samples_dir / f"{i:06d}.npz"
        arrays = {f"field__{k}": np.asarray(v) for k, v in record.get("fields", {}).items()}
        meta = {k: record[k] for k in ("index", "inputs", "status", "error", "traceback", "wall_s",
                                       "provenance", "config_hash", "solver")}
        # scalar and per-pad outputs go in the JSON header: repr round-trips float64 exactly
        meta["outputs"] = {k: np.asarray(v, float).tolist() for k, v in record.get("outputs", {}).items()}
        with atomic_output(final, "store") as tmp:
            with open(tmp, "wb") as fh:
                np.savez_compressed(fh, meta=np.array(json.dumps(meta)), **arrays)
        return final

    # -- reading ----------------------------------------------------------------------
    def design(self) -> Design:
        meta = self.path / "design.json"
        if not os.path.lexists(meta):
            raise ConfigError(f"store: {self.path} is not a dataset store (no design.json)")
        return load_design(meta, follow_links=False)

    def _no_link(self, path: Path) -> None:
        """A store reads and writes only inside itself: a link in it is refused."""
        if path.is_symlink():
            raise ConfigError(f"store: {path} is a symbolic link, refused (a store reads and "
                              "writes only inside its own folder; replace the link by a folder)")

    def _paths(self) -> list[tuple[int, Path]]:
        self._no_link(self.samples_dir)
        if not self.samples_dir.is_dir():
            return []
        return sorted((int(p.name[:-4]), p) for p in self.samples_dir.iterdir()
                      if RECORD_NAME.fullmatch(p.name))

    def scan(self) -> tuple[dict[int, dict], list[int]]:
        """(index -> header of every record that reads back whole, indices of the damaged
        ones). Every member of every record is read and CRC-checked."""
        good, damaged = {}, []
        for i, p in self._paths():
            try:
                good[i] = load_record(p, i, fields=False)
            except DamagedRecord:
                damaged.append(i)
        return good, damaged

    def headers(self) -> dict[int, dict]:
        """Index -> record header (inputs, outputs, status, timing, provenance) of every
        record that reads back whole; damaged ones are left out (``scan`` names them)."""
        return self.scan()[0]

    def indices(self) -> list[int]:
        """Samples with a record that reads back whole."""
        return list(self.headers())

    def read(self, index: int) -> dict:
        p = self.samples_dir / f"{index:06d}.npz"
        self._no_link(self.samples_dir)
        if not os.path.lexists(p):
            raise ConfigError(f"store: no record of sample {index} in {self.path}")
        try:
            return load_record(p, index)
        except DamagedRecord as e:
            raise ConfigError(f"store: record {p} is damaged ({e}); a run recomputes it") from None

    def records(self, status: str | None = None):
        """Every record that reads back whole (of ``status`` if given), fields included; the
        damaged ones are skipped with one warning giving their count."""
        damaged = 0
        for i, p in self._paths():
            try:
                rec = load_record(p, i)
            except DamagedRecord:
                damaged += 1
                continue
            if status is None or rec["status"] == status:
                yield rec
        if damaged:
            warnings.warn(f"store: {damaged} damaged record(s) in {self.path} skipped (unreadable "
                          "or cut short; `tpjb train run` recomputes them)", StoreWarning, stacklevel=2)

    def status(self) -> dict:
        """Counts (``ok``, ``failed``, ``damaged``, ``pending``, ``total``), timings and
        failures. A damaged record counts as pending: the next run recomputes it."""
        total = len(self.design())
        headers, damaged = self.scan()
        ok, failed, times, failures = 0, 0, [], []
        for rec in headers.values():
            times.append(rec["wall_s"])
            if rec["status"] == "ok":
                ok += 1
            else:
                failed += 1
                failures.append({"index": rec["index"], "error": rec["error"]})
        t = np.array(times) if times else np.zeros(1)
        return {"ok": ok, "failed": failed, "damaged": len(damaged),
                "pending": total - ok - failed, "total": total,
                "wall_s_mean": float(t.mean()), "wall_s_median": float(np.median(t)),
                "wall_s_max": float(t.max()), "wall_s_sum": float(t.sum()), "failures": failures}

    def to_arrays(self) -> dict:
        """The ok samples as arrays: ``index`` (n,), ``inputs`` (n, d) in the order of
        ``names``, each output (n, ...) and each field (n, pads, n_theta, n_z) when every
        sample has the same shape."""
        recs = list(self.records("ok"))
        names = self.design().space.names
        out = {"names": names, "index": np.array([r["index"] for r in recs], int),
               "inputs": np.array([[r["inputs"][k] for k in names] for r in recs], float)}
        for group in ("outputs", "fields"):
            keys = recs[0][group].keys() if recs else []
            out[group] = {}
            for k in keys:
                vals = [r[group][k] for r in recs if k in r[group]]
                if len(vals) == len(recs) and len({v.shape for v in vals}) == 1:
                    out[group][k] = np.stack(vals)
        return out

    def to_pandas(self):
        """One row per record: index, status, inputs, scalar outputs (vectors flattened as
        ``name_1, name_2, ...``), wall time and error."""
        import pandas as pd

        rows = []
        for r in self.records():
            row = {"index": r["index"], "status": r["status"], **r["inputs"]}
            for k, v in r["outputs"].items():
                v = np.atleast_1d(v)
                if v.size == 1:
                    row[k] = float(v[0])
                else:
                    row.update({f"{k}_{j + 1}": float(x) for j, x in enumerate(v.ravel())})
            row.update(wall_s=r["wall_s"], error=r["error"])
            rows.append(row)
        return pd.DataFrame(rows)


def _holder(fd: int) -> str:
    try:
        h = json.loads(os.pread(fd, 4096, 0))
        return f"pid {int(h['pid'])} on host {h['host']}, started {h['started']}"
    except (OSError, ValueError, KeyError, TypeError):
        return "its holder is still starting"


def load_record(path, index: int, fields: bool = True) -> dict:
    """Record ``index`` read back whole from ``path``: every zip member inflated and checked
    against its CRC-32, the JSON header, and each field's shape against the header's mesh
    (pads x n_theta x n_z). With ``fields=False`` the fields are checked but only the header
    is returned. Anything else raises DamagedRecord, except a record that is not a regular
    file (a link, a FIFO, a device): a one-line ConfigError (``tpjb.io.read_input``, links not
    followed), as nothing outside the store is read nor is a special file left in it."""
    try:
        data = read_input(path, "store record", MAX_RECORD_BYTES, follow_links=False)
    except (FileTooLarge, MissingFile) as e:
        raise DamagedRecord(str(e)) from None
    try:
        if (zip_entry_count(data) or 0) > MAX_RECORD_ENTRIES:
            raise DamagedRecord("too many members")
        with zipfile.ZipFile(io.BytesIO(data)) as zf:
            infos = {i.filename: i for i in zf.infolist()}
        if "meta.npy" not in infos:
            raise DamagedRecord("no header")
        meta = _npy(_inflate(data, infos.pop("meta.npy"), MAX_HEADER_BYTES))
        if meta.dtype.kind != "U" or meta.shape != ():
            raise DamagedRecord("no header")
        rec = _check_header(json.loads(str(meta[()])), index)
        shape = _mesh(rec)
        arrays = {}
        for name, info in infos.items():
            if not (name.startswith("field__") and name.endswith(".npy")) or shape is None \
                    or rec["status"] != "ok":
                raise DamagedRecord(f"unexpected member {name}")
            a = _npy(_inflate(data, info, 8 * math.prod(shape) + 4096))
            if a.dtype.kind != "f" or a.shape != shape:
                raise DamagedRecord(f"{name} of shape {a.shape}, expected {shape}")
            arrays[name[7:-4]] = a
        rec["outputs"] = {k: np.asarray(v, float) for k, v in rec["outputs"].items()}
    except DamagedRecord:
        raise
    except (OSError, ValueError, KeyError, TypeError, IndexError, RecursionError,
            NotImplementedError, zipfile.BadZipFile, zipfile.LargeZipFile, zlib.error) as e:
        # NotImplementedError: zipfile's refusal of a directory naming a later zip version
        raise DamagedRecord(f"{type(e).__name__}: {e}") from None
    if fields:
        rec["fields"] = {k: a.copy() for k, a in arrays.items()}  # writable, off the buffer
    return rec


def _inflate(data: bytes, info: zipfile.ZipInfo, limit: int) -> bytes:
    """One member's bytes, checked against its size and CRC-32. Read straight from the
    file's bytes (zip local header: 30 bytes, then name and extra field; APPNOTE 4.3.7):
    three times faster than ``ZipFile.read``, which matters on a status of 1e4 records. At
    most ``limit`` bytes are inflated, whatever the directory claims."""
    o = info.header_offset
    if data[o:o + 4] != b"PK\x03\x04" or info.flag_bits & 1 or info.file_size > limit:
        raise DamagedRecord(f"member {info.filename}: bad local header or size")
    o += 30 + int.from_bytes(data[o + 26:o + 28], "little") + int.from_bytes(data[o + 28:o + 30], "little")
    raw = data[o:o + info.compress_size]
    if info.compress_type == zipfile.ZIP_DEFLATED:
        z = zlib.decompressobj(-15)
        raw = z.decompress(raw, info.file_size + 1)
        if not z.eof:
            raise DamagedRecord(f"member {info.filename}: cut short")
    elif info.compress_type != zipfile.ZIP_STORED:
        raise DamagedRecord(f"member {info.filename}: unknown compression")
    if len(raw) != info.file_size or zlib.crc32(raw) != info.CRC:
        raise DamagedRecord(f"member {info.filename}: fails its CRC-32")
    return raw


def _npy(raw: bytes) -> np.ndarray:
    """The array of one ``.npy`` member (formats 1.0 and 2.0, no pickles), read-only."""
    if raw[:6] != b"\x93NUMPY" or raw[6:8] not in (b"\x01\x00", b"\x02\x00"):
        raise DamagedRecord("not an npy array")
    size = 2 if raw[6] == 1 else 4
    end = 8 + size + int.from_bytes(raw[8:8 + size], "little")
    shape, fortran, dtype = _npy_header(raw[:end])
    n = math.prod(shape)
    if dtype.hasobject or len(raw) - end != n * dtype.itemsize:
        raise DamagedRecord("array size or type")
    return np.frombuffer(raw, dtype, n, end).reshape(shape, order="F" if fortran else "C")


@lru_cache(maxsize=256)
def _npy_header(head: bytes):
    """(shape, fortran order, dtype) of an npy header; cached: a store's field headers are
    all alike, and parsing one (numpy's literal_eval) costs as much as inflating it."""
    fp = io.BytesIO(head)
    version = np.lib.format.read_magic(fp)
    read = np.lib.format.read_array_header_1_0 if version == (1, 0) else \
        np.lib.format.read_array_header_2_0
    return read(fp)


def _check_header(rec, index: int) -> dict:
    """The header's keys and types (what status, resume and the readers rely on)."""
    ok = (isinstance(rec, dict) and rec.get("index") == index
          and rec.get("status") in STATUSES and isinstance(rec.get("error"), str)
          and isinstance(rec.get("wall_s"), (int, float)) and isinstance(rec.get("solver"), dict)
          and isinstance(rec.get("inputs"), dict)
          and all(isinstance(v, (int, float)) for v in rec["inputs"].values())
          and isinstance(rec.get("outputs"), dict))
    if not ok:
        raise DamagedRecord("header incomplete")
    return rec


def _mesh(rec) -> tuple[int, int, int] | None:
    """(pads, n_theta, n_z) of an ok record's fields, from its header."""
    sv, tilt = rec["solver"], rec["outputs"].get("pad_tilt_rad")
    try:
        shape = (len(tilt), int(sv["n_theta"]), int(sv["n_z"]))
    except (KeyError, TypeError, ValueError):
        return None
    return shape if min(shape) > 0 else None
