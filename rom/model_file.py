"""The reduced model's file: one ``.npz`` of numeric arrays and a JSON header, never a pickle.

``np.load(path, allow_pickle=False)`` reads it, so loading a file cannot run code. Entries:

* ``header``: one string, the JSON header: ``format`` and ``version``; the fit ``settings``
  (POD energy, fields, outputs, region); the ``estimator`` the model was fitted with; the
  parameter ``space`` (base case, varied parameters with their box and scale, fixed values)
  and its ``names``; the ``inputs``, how each enters the regressions (``log``, ``linear``,
  ``ln_viscosity``); per scalar output its ``shape``, ``transform`` and ``columns`` in the
  scalar regressions' outputs; the ``sump_outputs`` (``sump<i>_fraction``, their columns
  after those) and ``weakest_sump_input`` (whether the other regressions take the weakest
  predicted sump fraction as one more input); ``n_fed``, the runs the scalars and fields
  were fitted on; per field its
  ``shape``; the fitted ``estimators`` per block (``scalar``, ``sump``, ``coef.FIELD``: the
  regressions of the scalars, of the sump fractions and of each field's POD coefficients)
  and the ``pods`` per field, each as its class name (one of the toolkit's own:
  ``rom.regression.REGRESSIONS``, ``POD``) and hyper-parameters; the store's
  ``provenance``; the fit time [s].
* ``features`` (n, d): the training inputs as the regressions see them (log-scale
  parameters as logarithms), for the nearest-point indicator;
* ``scalar.0.x_low_``, ``coef.pressure_Pa.0.weights_``, ``pod.pressure_Pa.modes_``, ...: the
  fitted arrays of each estimator (its ``to_state``), under its block name and index.

This module holds the container: ``write`` puts a model's state (``ReducedBearing.to_state``:
the header and the arrays) into the file, ``read`` takes it out, and the checks of the
state's entries that ``ReducedBearing.from_state`` builds the model with (``HEADERS``,
``fitted``, ``block``) live here with the estimator classes a file may name;
it never imports the model, which imports it.

Reading checks everything before use: the keys the header names, finite real arrays of
consistent shapes, known class names and transforms, the space. Any problem is one
ConfigError line naming the file and what is wrong. A pickle (``.pkl``, ``.pickle``, or
pickle content under any name) is refused before any of it is read.

Version 1 files (before the regimes and the input transforms) are read as they were
fitted: every output on every run (``region = "all"``), no sump fractions, only log-scale
parameters as logarithms.
"""

from __future__ import annotations

import io
import json
import math
import zipfile
import zlib
from pathlib import Path

import numpy as np

from tpjb.errors import ConfigError
from tpjb.io import atomic_output, loads_json, read_input, zip_entry_count
from tpjb.schema import Bool, Int, Json, List, Map, Maybe, Num, Obj, Str

from .estimator import one_line
from .pod import POD
from .regression import REGRESSIONS

FORMAT, VERSION = "tpjb-reduced-model", 2
READS = (1, 2)  # the versions this toolkit reads
PICKLE_SUFFIXES = (".pkl", ".pickle")
PODS = {"POD": POD}
# caps of what a model file may hold: the bundled model is 0.5 MB; a POD of 6 fields on a
# 5-pad 200 x 60 mesh with 50 modes is about 150 MB
FILE_MAX_BYTES = 1 << 30
MEMBER_MAX_BYTES = 512 << 20
TOTAL_MAX_BYTES = 1 << 30
MAX_ENTRIES = 10000  # the bundled model has 88


def _pickle_refusal(path) -> str:
    """Why a pickled model file is refused and what to do instead, on one line."""
    return (f"{path} is a pickle file, refused: loading a pickle can run any code it holds; "
            "refit the model and save it as .npz (tpjb rom fit STORE --out MODEL.npz)")


def _is_pickle(path: Path, data: bytes) -> bool:
    """By its name, or by the protocol opcode a binary pickle starts with."""
    return path.suffix.lower() in PICKLE_SUFFIXES or data[:1] == b"\x80"


# -- writing ----------------------------------------------------------------------------
def known(est, classes: dict) -> str:
    """The class name of ``est`` if it is one of ``classes``, else the one-line refusal."""
    name = type(est).__name__
    if classes.get(name) is not type(est):
        raise ConfigError(f"rom.save: the estimator {name} is not one of the toolkit's "
                          f"({', '.join(classes)}), so the model cannot be stored without pickle; "
                          "fit with one of them to save it")
    return name


def estimator_state(est, prefix: str, classes: dict) -> tuple[dict, dict]:
    """Header entry and prefixed arrays of one fitted estimator of a known class."""
    name = known(est, classes)
    params, arrays = est.to_state()
    return {"class": name, "params": params}, {f"{prefix}.{k}": v for k, v in arrays.items()}


def write(header: dict, arrays: dict, path) -> Path:
    """A model's state (``header``, plain JSON values, and its named ``arrays``) into
    ``path``, which must end in .npz."""
    path = Path(path)
    if path.suffix.lower() != ".npz":
        raise ConfigError(f"rom.save: the model file must end in .npz, got {path.name!r}")
    try:
        text = json.dumps(header, allow_nan=False)
    except (TypeError, ValueError) as e:
        raise ConfigError(f"rom.save: the model's settings are not plain JSON values ({e})") from None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ConfigError(f"rom.save: cannot create the folder {path.parent} ({e.strerror})") from None
    with atomic_output(path, "rom.save") as tmp:
        with open(tmp, "wb") as fh:  # by handle: np.savez would append .npz to the temporary name
            np.savez(fh, header=np.array(text), **arrays)
    return path


# -- reading ----------------------------------------------------------------------------
# The header's tables (tpjb.schema): every key named, an unknown one refused with the closest
# suggested; the values' meaning (transforms, regions, the space) is checked by the model.
OBJECT, ARRAY = Json(dict, "an object"), Json(list, "a list")
ENTRY = Obj({"class": Str(), "params": OBJECT})  # one fitted estimator: its class and settings
SHAPE = List(Int(ge=1))
_SETTINGS = {"energy": Num(gt=0.0, le=1.0), "fields": Bool(), "outputs": Maybe(List(Str())),
             "region": Str()}
_COMMON = {"format": Str((FORMAT,)), "version": Int(ge=1), "estimator": ENTRY, "space": OBJECT,
           "names": List(Str()),
           "outputs": Map(Obj({"shape": SHAPE, "transform": Str(),
                               "columns": List(Int(ge=0), 2, max_len=2)})),
           "fields": Map(Obj({"shape": SHAPE})), "estimators": Map(ARRAY), "pods": Map(ENTRY),
           "provenance": OBJECT,
           "fit_time_s": Num(ge=0.0)}
HEADERS = {  # per format version
    1: Obj({**_COMMON, "settings": Obj({k: v for k, v in _SETTINGS.items() if k != "region"})}),
    2: Obj({**_COMMON, "settings": Obj(_SETTINGS), "inputs": Map(Str()),
            "sump_outputs": List(Str()), "weakest_sump_input": Bool(), "n_fed": Int(ge=0)}),
}


def checked_header(h: dict) -> dict:
    """The header's tables checked against its version's (``HEADERS``)."""
    return HEADERS[h.get("version", VERSION)](h, "header")


def fitted(entry, prefix: str, classes: dict, arrays: dict):
    """The fitted estimator of one header entry and its prefixed arrays."""
    entry = ENTRY(entry, prefix)
    name = entry["class"]
    if name not in classes:
        raise ConfigError(f"{prefix}: unknown estimator class {name!r} (known: {', '.join(classes)})")
    own = {k[len(prefix) + 1:]: v for k, v in arrays.items() if k.startswith(prefix + ".")}
    try:
        return classes[name].from_state(entry["params"], own)
    except ConfigError as e:
        raise ConfigError(f"{prefix}: {e}") from None


def block(blocks: dict, name: str, arrays: dict, d: int, m: int) -> list:
    """The fitted regressions of one block, checked to map d inputs to m outputs in all."""
    if name not in blocks:
        raise ConfigError(f"estimators.{name}: required (a list of fitted estimators)")
    entries = blocks[name]
    models = [fitted(e, f"{name}.{i}", REGRESSIONS, arrays) for i, e in enumerate(entries)]
    if any(est.n_features_in_ != d for est in models) or sum(est.n_outputs_ for est in models) != m:
        raise ConfigError(f"estimators.{name}: must map {d} inputs to {m} outputs, got "
                          f"{[(est.n_features_in_, est.n_outputs_) for est in models]}")
    return models


def _read_npz(path: Path) -> tuple[dict, dict]:
    """(header, arrays) of the file, no pickle allowed. Read through ``tpjb.io.read_input``
    (a regular file of at most ``FILE_MAX_BYTES``); each member's declared size is checked
    against ``MEMBER_MAX_BYTES`` and their sum against ``TOTAL_MAX_BYTES`` before any is
    inflated, inflation stops at the declared size, and each array's declared shape must
    match its bytes: a crafted file is refused before it can take the memory it claims."""
    data = read_input(path, "model file", FILE_MAX_BYTES)
    if _is_pickle(path, data):
        raise ConfigError(_pickle_refusal(path))
    if data[:2] != b"PK":
        raise ConfigError(f"{path} is not a tpjb reduced model (an .npz file)")
    try:
        arrays = _members(path, data)
    except ConfigError:
        raise
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, zipfile.LargeZipFile,
            zlib.error, NotImplementedError) as e:
        raise ConfigError(f"{path} is not a readable .npz file ({one_line(e)})") from None
    h = arrays.pop("header", None)
    text = str(h) if h is not None and h.dtype.kind == "U" and h.ndim == 0 else None
    header = None if text is None else loads_json(text, f"{path}: the header")
    if not isinstance(header, dict) or header.get("format") != FORMAT:
        raise ConfigError(f"{path} is not a tpjb reduced model (no {FORMAT} header)")
    if header.get("version") not in READS:
        raise ConfigError(f"{path}: format version {header.get('version')!r}, this toolkit "
                          f"reads versions {', '.join(map(str, READS))}")
    return header, arrays


def _members(path: Path, data: bytes) -> dict:
    """Name -> array of every ``.npy`` member, within the caps (see ``_read_npz``)."""
    n = zip_entry_count(data)
    if n is not None and n > MAX_ENTRIES:
        raise ConfigError(f"{path}: declares {n} entries, more than the {MAX_ENTRIES} a model "
                          "holds at most")
    arrays = {}
    with zipfile.ZipFile(io.BytesIO(data)) as zf:
        infos = zf.infolist()
        total = sum(i.file_size for i in infos)
        big = max(infos, key=lambda i: i.file_size, default=None)
        if big is not None and big.file_size > MEMBER_MAX_BYTES:
            raise ConfigError(f"{path}: the entry {big.filename!r} inflates to {big.file_size} "
                              f"bytes, over the cap of {MEMBER_MAX_BYTES >> 20} MiB per entry")
        if total > TOTAL_MAX_BYTES:
            raise ConfigError(f"{path}: its entries inflate to {total} bytes, over the cap of "
                              f"{TOTAL_MAX_BYTES >> 20} MiB")
        for info in infos:
            if not info.filename.endswith(".npy"):
                raise ConfigError(f"{path}: the entry {info.filename!r} is not a numpy array")
            with zf.open(info) as fh:
                raw = fh.read(info.file_size + 1)
            arrays[info.filename[:-4]] = _npy(path, info.filename[:-4], raw)
    return arrays


def _npy(path: Path, name: str, raw: bytes) -> np.ndarray:
    """The array of one ``.npy`` member; a shape its bytes do not hold is refused (before
    anything is allocated for it), and so is an object array."""
    fp = io.BytesIO(raw)
    try:
        version = np.lib.format.read_magic(fp)
        read = np.lib.format.read_array_header_1_0 if version == (1, 0) else \
            np.lib.format.read_array_header_2_0
        shape, fortran, dtype = read(fp)
    except (ValueError, SyntaxError, TypeError) as e:
        raise ConfigError(f"{path}: the entry {name!r} is not a numpy array ({one_line(e)})") \
            from None
    if dtype.hasobject:
        raise ConfigError(f"{path}: the entry {name!r} is an object array, refused (reading it "
                          "needs allow_pickle, and unpickling can run code)")
    if (dtype.kind, dtype.itemsize) not in (("f", 8), ("i", 8)) and not (
            name == "header" and dtype.kind == "U"):
        raise ConfigError(f"{path}: the entry {name!r} is an array of {dtype}; a model holds "
                          "float64 and int64 arrays (and its header)")
    n = math.prod(shape)
    if len(raw) - fp.tell() != n * dtype.itemsize:
        raise ConfigError(f"{path}: the entry {name!r} declares a shape {shape} of {dtype} "
                          f"that its {len(raw) - fp.tell()} bytes do not hold")
    a = np.frombuffer(raw, dtype, n, fp.tell())
    return a.reshape(shape, order="F" if fortran else "C").copy()


def read(path, where: str = "rom") -> tuple[dict, dict]:
    """The state (header, arrays) of a file that ``write`` wrote, its container checked (no
    pickle, a JSON header of this format and a version this toolkit reads, numeric arrays); a
    problem is a ConfigError line that starts with ``where``."""
    try:
        return _read_npz(Path(path))
    except ConfigError as e:
        raise ConfigError(f"{where}: {e}") from None
