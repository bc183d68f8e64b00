"""On-disk cache of the condensed pad operators (``pad_fem.CondensedPad``).

Building a pad's FE model (mesh, assembly, two sparse factorisations, a few hundred solves)
costs a TEHD run about a second and a half, more than the coupled solve itself, and a CLI
run pays it in every process. The operators depend only on the pad's geometry, film grid,
material and FE mesh, so they are kept in a file keyed by a SHA-256 of every one of those
inputs, of the source of ``pad_fem`` and this module, and of the numpy, scipy and scikit-fem
versions: a change to any of them is a new key, never a stale hit.

The file is untrusted input like any other the toolkit reads: an ``.npz`` loaded with
``allow_pickle=False`` (plain float arrays only), whose key, names, dtypes, shapes and
finiteness are checked against the grid before use. Anything else is a miss: the model is
rebuilt and the file rewritten (through a unique temporary name and a rename).

Folder: ``$TPJB_CACHE_DIR``, else ``$XDG_CACHE_HOME/tpjb``, else ``~/.cache/tpjb``. Set
``TPJB_NO_CACHE=1`` to neither read nor write it. One file per pad geometry, about 13 MB at
the default meshes; the ``MAX_ENTRIES`` most recently used are kept (a sweep over pad
geometries would otherwise fill the disk), and deleting the folder is always safe.
"""

from __future__ import annotations

import hashlib
import io
import os
import zipfile
from dataclasses import fields
from pathlib import Path

import numpy as np

from tpjb.errors import ConfigError
from tpjb.io import atomic_output, read_input
from .pad_fem import CondensedPad, PadFEM, PadMaterial, PadMesh

FORMAT = "tpjb-pad-operators-2"  # 2: with the heat-capacity modes
MAX_ENTRIES = 8


def cache_dir() -> Path | None:
    """The cache folder, or None when caching is switched off."""
    if os.environ.get("TPJB_NO_CACHE", "") not in ("", "0"):
        return None
    if os.environ.get("TPJB_CACHE_DIR"):
        return Path(os.environ["TPJB_CACHE_DIR"])
    try:
        base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    except RuntimeError:  # no home folder: no cache
        return None
    return Path(base) / "tpjb"


def _grid_arrays(grid):
    """Every grid quantity ``PadFEM`` reads, angles relative to the pivot."""
    pad, piv = grid.pad, grid.pad.pivot_rad
    return [np.array([grid.radius, grid.length, pad.pad_clearance_m, pad.arc_rad,
                      pad.leading_rad - piv, grid.n]),
            grid.theta_faces - piv, grid.z_faces, grid.theta_c - piv, grid.z_c,
            grid.f_theta - piv, grid.f_z, grid.v_theta - piv, grid.v_z]


def cache_key(grid, thickness_m: float, material: PadMaterial, mesh: PadMesh) -> str:
    import scipy

    h = hashlib.sha256(FORMAT.encode())
    for a in _grid_arrays(grid):
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    for obj in (material, mesh):
        h.update(repr([(f.name, getattr(obj, f.name)) for f in fields(obj)]).encode())
    h.update(float(thickness_m).hex().encode())
    for src in (Path(__file__).with_name("pad_fem.py"), Path(__file__)):
        h.update(src.read_bytes())
    h.update(f"numpy {np.__version__} scipy {scipy.__version__} "
             f"scikit-fem {_skfem_version()}".encode())
    return h.hexdigest()


def _skfem_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("scikit-fem")
    except PackageNotFoundError:
        return "unknown"


def _load(path: Path, key: str, grid) -> CondensedPad | None:
    """The stored operators if the file is a valid entry for ``key`` and ``grid``, else None."""
    names = [f.name for f in fields(CondensedPad)]
    try:  # a regular file of the cache's own, never a link or a FIFO planted there
        data = read_input(path, "pad cache", 1 << 30, follow_links=False)
    except ConfigError:
        return None
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as z:
            if sorted(z.files) != sorted(names + ["key"]) or str(z["key"][()]) != key:
                return None
            arrays = {n: z[n] for n in names}
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
        return None  # missing, truncated, not an npz, or holding pickled objects
    n, n_pts = grid.n, grid.n + grid.fa.size + grid.v_theta.size
    split = arrays.pop("split")
    if split.dtype.kind != "i" or split.tolist() != [n, n + grid.fa.size]:
        return None
    n_nodes = arrays["node_rpz"].shape[-1]
    m = arrays["mode_rate_1_s"].shape[0]
    shapes = {"thermal_influence": (n, n), "temperature": (n_nodes, n),
              "deflection_pressure": (n_pts, n), "deflection_heat": (n_pts, n),
              "deflection_uniform": (n_pts,), "node_rpz": (3, n_nodes),
              "mode_rate_1_s": (m,), "mode_temperature": (n_nodes, m), "mode_face": (n, m),
              "mode_deflection": (n_pts, m), "node_capacity_J_K": (n_nodes,)}
    for name, a in arrays.items():
        if a.dtype != np.float64 or a.shape != shapes[name] or not np.isfinite(a).all():
            return None
    return CondensedPad(split=split, **arrays)


def _store(path: Path, key: str, pad: CondensedPad) -> None:
    """Best effort: an unwritable cache only costs the next run the build."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with atomic_output(path, "pad operator cache") as tmp:
            with open(tmp, "wb") as f:
                np.savez(f, key=np.array(key), **{fl.name: getattr(pad, fl.name)
                                                  for fl in fields(CondensedPad)})
        entries = sorted(path.parent.glob("pad-*.npz"), key=lambda p: p.stat().st_mtime,
                         reverse=True)
        for old in entries[MAX_ENTRIES:]:
            old.unlink(missing_ok=True)
    except (OSError, ConfigError):
        pass


def condensed_pad(grid, thickness_m: float, material: PadMaterial = PadMaterial(),
                  mesh: PadMesh = PadMesh()) -> CondensedPad:
    """The pad's condensed operators, from the cache when a valid entry exists."""
    folder = cache_dir()
    if folder is None:
        return PadFEM(grid, thickness_m, material, mesh).condensed
    key = cache_key(grid, thickness_m, material, mesh)
    path = folder / f"pad-{key[:32]}.npz"
    pad = _load(path, key, grid)
    if pad is None:
        pad = PadFEM(grid, thickness_m, material, mesh).condensed
        _store(path, key, pad)
    else:
        try:
            os.utime(path)  # most recently used: the last to be evicted
        except OSError:
            pass
    return pad
