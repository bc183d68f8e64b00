"""Crash-safe dataset store: one compressed ``.npz`` record per sample plus the design.

Layout::

    STORE/design.json            the design the store was run from (atomic copy)
    STORE/samples/000042.npz     sample 42: inputs, outputs, fields, status, timing, provenance

Why this format: every record is written to a temporary file and renamed into place, an
atomic step on POSIX file systems, so a crash or ``kill -9`` at any moment leaves each sample
either complete or absent, never half-written, and there is no shared index that a crash
could corrupt (the index is the directory listing). Records are not fsync'ed (that cost
~30 % of a 0.1 s sample): a process crash loses nothing written, a power loss may lose the
last records, and a record that cannot be read back counts as missing and is recomputed. Records are written by the coordinating
process only, so workers on a cluster need no access to the store. npz is numpy's own
format (no extra dependency, read back as arrays, fields keep their shapes); HDF5 or zarr
would need a single writer with journaling to give the same guarantee. The cost is one file
per sample: fine up to ~1e5 samples, and reading is a directory scan.
"""

from __future__ import annotations

import json
import os
import zipfile
from pathlib import Path

import numpy as np

from tpjb.fullmodel.errors import ConfigError

from .design import Design, load_design


class Store:
    def __init__(self, path):
        self.path = Path(path)
        self.samples_dir = self.path / "samples"

    # -- writing ----------------------------------------------------------------------
    def attach(self, design: Design) -> None:
        """Create the store for ``design``, or check that an existing store belongs to it
        (same space; the design may have been extended since)."""
        self.samples_dir.mkdir(parents=True, exist_ok=True)
        meta = self.path / "design.json"
        if meta.exists():
            old = load_design(meta)
            if old.space.hash() != design.space.hash() or len(old) > len(design) or \
                    not np.array_equal(old.points, design.points[:len(old)]):
                raise ConfigError(f"store: {self.path} was run from another design (a store "
                                  "can only grow with an extension of its own design)")
        design.save(meta)
        for stale in self.samples_dir.glob(".*.tmp.npz"):  # left by a killed writer
            stale.unlink(missing_ok=True)

    def write(self, record: dict) -> Path:
        """Write one sample record atomically."""
        i = int(record["index"])
        final = self.samples_dir / f"{i:06d}.npz"
        tmp = self.samples_dir / f".{i:06d}.{os.getpid()}.tmp.npz"
        arrays = {f"field__{k}": np.asarray(v) for k, v in record.get("fields", {}).items()}
        meta = {k: record[k] for k in ("index", "inputs", "status", "error", "traceback", "wall_s",
                                       "provenance", "config_hash", "solver")}
        # scalar and per-pad outputs go in the JSON header: repr round-trips float64 exactly
        meta["outputs"] = {k: np.asarray(v, float).tolist() for k, v in record.get("outputs", {}).items()}
        with open(tmp, "wb") as fh:
            np.savez_compressed(fh, meta=np.array(json.dumps(meta)), **arrays)
        os.replace(tmp, final)
        return final

    # -- reading ----------------------------------------------------------------------
    def design(self) -> Design:
        meta = self.path / "design.json"
        if not meta.exists():
            raise ConfigError(f"store: {self.path} is not a dataset store (no design.json)")
        return load_design(meta)

    def headers(self) -> dict[int, dict]:
        """Index -> record header (inputs, outputs, status, timing, provenance) of every
        readable record, without loading the fields; a truncated file is left out."""
        if not self.samples_dir.exists():
            return {}
        out = {}
        for p in sorted(self.samples_dir.glob("[0-9]*.npz")):
            try:
                with np.load(p) as z:
                    out[int(p.stem)] = json.loads(str(z["meta"]))
            except (OSError, ValueError, KeyError, zipfile.BadZipFile):
                continue
        return out

    def indices(self) -> list[int]:
        """Samples with a readable record."""
        return list(self.headers())

    def read(self, index: int) -> dict:
        with np.load(self.samples_dir / f"{index:06d}.npz") as z:
            rec = json.loads(str(z["meta"]))
            rec["outputs"] = {k: np.asarray(v, float) for k, v in rec["outputs"].items()}
            rec["fields"] = {k[7:]: z[k] for k in z.files if k.startswith("field__")}
        return rec

    def records(self, status: str | None = None):
        for i in self.indices():
            rec = self.read(i)
            if status is None or rec["status"] == status:
                yield rec

    def status(self) -> dict:
        """Counts (``ok``, ``failed``, ``pending``, ``total``), timings and failures."""
        total = len(self.design())
        ok, failed, times, failures = 0, 0, [], []
        for rec in self.headers().values():
            times.append(rec["wall_s"])
            if rec["status"] == "ok":
                ok += 1
            else:
                failed += 1
                failures.append({"index": rec["index"], "error": rec["error"]})
        t = np.array(times) if times else np.zeros(1)
        return {"ok": ok, "failed": failed, "pending": total - ok - failed, "total": total,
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
                vals = [r[group][k] for r in recs]
                if len({v.shape for v in vals}) == 1:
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
