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

import json
import zipfile
from pathlib import Path

import numpy as np

from tpjb.errors import ConfigError, MissingFile
from tpjb.io import atomic_output
from tpjb.schema import Bool, Int, Json, List, Map, Maybe, Num, Obj, Str

from .estimator import one_line
from .pod import POD
from .regression import REGRESSIONS

FORMAT, VERSION = "tpjb-reduced-model", 2
READS = (1, 2)  # the versions this toolkit reads
PICKLE_SUFFIXES = (".pkl", ".pickle")
PODS = {"POD": POD}


def _pickle_refusal(path) -> str:
    """Why a pickled model file is refused and what to do instead, on one line."""
    return (f"{path} is a pickle file, refused: loading a pickle can run any code it holds; "
            "refit the model and save it as .npz (tpjb rom fit STORE --out MODEL.npz)")


def _is_pickle(path: Path) -> bool:
    """By its name, or by the protocol opcode a binary pickle starts with (only that byte is read)."""
    if path.suffix.lower() in PICKLE_SUFFIXES:
        return True
    with open(path, "rb") as fh:
        return fh.read(1) == b"\x80"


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
    """(header, arrays) of the file, no pickle allowed."""
    if not path.is_file():
        raise MissingFile("model file", path)
    if _is_pickle(path):
        raise ConfigError(_pickle_refusal(path))
    with open(path, "rb") as fh:
        if fh.read(2) != b"PK":
            raise ConfigError(f"{path} is not a tpjb reduced model (an .npz file)")
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as e:
        raise ConfigError(f"{path} is not a readable .npz file ({one_line(e)})") from None
    odd = [k for k, v in arrays.items() if not isinstance(v, np.ndarray)]
    if odd:
        raise ConfigError(f"{path}: the entry {odd[0]!r} is not a numpy array")
    h = arrays.pop("header", None)
    try:
        header = json.loads(str(h)) if h is not None and h.dtype.kind == "U" and h.ndim == 0 else None
    except json.JSONDecodeError as e:
        raise ConfigError(f"{path}: the header is not JSON ({e})") from None
    if not isinstance(header, dict) or header.get("format") != FORMAT:
        raise ConfigError(f"{path} is not a tpjb reduced model (no {FORMAT} header)")
    if header.get("version") not in READS:
        raise ConfigError(f"{path}: format version {header.get('version')!r}, this toolkit "
                          f"reads versions {', '.join(map(str, READS))}")
    return header, arrays


def read(path, where: str = "rom") -> tuple[dict, dict]:
    """The state (header, arrays) of a file that ``write`` wrote, its container checked (no
    pickle, a JSON header of this format and a version this toolkit reads, numeric arrays); a
    problem is a ConfigError line that starts with ``where``."""
    try:
        return _read_npz(Path(path))
    except ConfigError as e:
        raise ConfigError(f"{where}: {e}") from None
