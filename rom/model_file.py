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
import math
import zipfile
from pathlib import Path

import numpy as np

from tpjb.errors import ConfigError, MissingFile
from tpjb.io import atomic_output

from .estimator import one_line
from .pod import POD
from .reduced import INPUT_TRANSFORMS, REGIONS
from .regression import REGRESSIONS

FORMAT, VERSION = "tpjb-reduced-model", 2
READS = (1, 2)  # the versions this toolkit reads
PICKLE_SUFFIXES = (".pkl", ".pickle")
TRANSFORMS = ("orifice", "log", "kelvin", "linear")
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
def _known(est, classes: dict) -> str:
    """The class name of ``est`` if it is one of ``classes``, else the one-line refusal."""
    name = type(est).__name__
    if classes.get(name) is not type(est):
        raise ConfigError(f"rom.save: the estimator {name} is not one of the toolkit's "
                          f"({', '.join(classes)}), so the model cannot be stored without pickle; "
                          "fit with one of them to save it")
    return name


def _state(est, prefix: str, classes: dict) -> tuple[dict, dict]:
    """Header entry and prefixed arrays of one fitted estimator of a known class."""
    name = _known(est, classes)
    params, arrays = est.to_state()
    return {"class": name, "params": params}, {f"{prefix}.{k}": v for k, v in arrays.items()}


def write(model, path) -> Path:
    """``model`` (a fitted ``ReducedBearing``) into ``path``, which must end in .npz."""
    path = Path(path)
    if path.suffix.lower() != ".npz":
        raise ConfigError(f"rom.save: the model file must end in .npz, got {path.name!r}")
    template = {"class": _known(model.estimator, REGRESSIONS),
                "params": model.estimator.plain_params()}
    arrays = {"features": model.features_}
    blocks = {}
    for block, models in [("scalar", model.scalar_models_), ("sump", model.sump_models_)] + \
            [(f"coef.{k}", m) for k, m in model.coef_models_.items()]:
        blocks[block] = []
        for i, est in enumerate(models):
            entry, a = _state(est, f"{block}.{i}", REGRESSIONS)
            blocks[block].append(entry)
            arrays.update(a)
    pods = {}
    for k, pod in model.pods_.items():
        pods[k], a = _state(pod, f"pod.{k}", PODS)
        arrays.update(a)
    header = {
        "format": FORMAT, "version": VERSION,
        "settings": {"energy": model.energy, "fields": bool(model.with_fields),
                     "outputs": None if model.outputs is None else list(model.outputs),
                     "region": model.region},
        "estimator": template, "space": model.space_.to_dict(), "names": model.names_,
        "inputs": model.input_transforms_,
        "outputs": {k: {"shape": list(model.output_shapes_[k]), "transform": model.transforms_[k],
                        "columns": [sl.start, sl.stop]} for k, sl in model.columns_.items()
                    if k not in model.sump_names_},
        "sump_outputs": model.sump_names_, "weakest_sump_input": model.weakest_sump_input_,
        "n_fed": model.n_fed_,
        "fields": {k: {"shape": list(model.field_shapes_[k])} for k in model.pods_},
        "estimators": blocks, "pods": pods,
        "provenance": model.provenance_, "fit_time_s": model.fit_time_s_}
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
def _need(d: dict, key: str, kind, where: str):
    if not isinstance(d, dict) or key not in d:
        raise ConfigError(f"{where}: missing {key!r}")
    v = d[key]
    if not isinstance(v, kind) or (isinstance(v, bool) and kind is not bool):
        raise ConfigError(f"{where}.{key}: wrong type {type(v).__name__}")
    return v


def _shape_of(entry: dict, where: str) -> tuple:
    shape = _need(entry, "shape", list, where)
    if not all(isinstance(n, int) and not isinstance(n, bool) and n >= 1 for n in shape):
        raise ConfigError(f"{where}.shape: must be a list of integers >= 1, got {shape}")
    return tuple(shape)


def _fitted(entry, prefix: str, classes: dict, arrays: dict):
    """The fitted estimator of one header entry and its prefixed arrays."""
    name = _need(entry, "class", str, prefix)
    if name not in classes:
        raise ConfigError(f"{prefix}: unknown estimator class {name!r} (known: {', '.join(classes)})")
    own = {k[len(prefix) + 1:]: v for k, v in arrays.items() if k.startswith(prefix + ".")}
    try:
        return classes[name].from_state(_need(entry, "params", dict, prefix), own)
    except ConfigError as e:
        raise ConfigError(f"{prefix}: {e}") from None


def _block(blocks: dict, name: str, arrays: dict, d: int, m: int) -> list:
    """The fitted regressions of one block, checked to map d inputs to m outputs in all."""
    entries = _need(blocks, name, list, "estimators")
    models = [_fitted(e, f"{name}.{i}", REGRESSIONS, arrays) for i, e in enumerate(entries)]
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


def read(path, where: str = "rom"):
    """The fitted ``ReducedBearing`` of a file that ``write`` wrote, every entry checked; a
    problem is a ConfigError line that starts with ``where``."""
    path = Path(path)
    try:
        header, arrays = _read_npz(path)
    except ConfigError as e:
        raise ConfigError(f"{where}: {e}") from None
    try:
        return _model(header, arrays)
    except ConfigError as e:
        raise ConfigError(f"{where}: {path}: {e}") from None


def _model(h: dict, arrays: dict):
    from tpjb.training.space import make_space

    from .reduced import ReducedBearing

    settings = _need(h, "settings", dict, "header")
    template = _need(h, "estimator", dict, "header")
    cls = REGRESSIONS.get(_need(template, "class", str, "estimator"))
    if cls is None:
        raise ConfigError(f"estimator: unknown class {template['class']!r} (known: "
                          f"{', '.join(REGRESSIONS)})")
    est = cls.from_params(_need(template, "params", dict, "estimator"))
    outputs = settings.get("outputs")
    if outputs is not None and not (isinstance(outputs, list) and all(isinstance(k, str) for k in outputs)):
        raise ConfigError("settings.outputs: must be null or a list of names")
    v1 = h["version"] == 1
    region = "all" if v1 else _need(settings, "region", str, "settings")
    if region not in REGIONS:
        raise ConfigError(f"settings.region: must be one of {', '.join(REGIONS)}, got {region!r}")
    model = ReducedBearing(est, energy=_need(settings, "energy", (int, float), "settings"),
                           fields=_need(settings, "fields", bool, "settings"), outputs=outputs,
                           region=region)
    sp = _need(h, "space", dict, "header")
    if not isinstance(sp.get("base"), dict) or "case" in sp["base"]:
        raise ConfigError("space.base: must hold the case tables themselves (a model file names "
                          "no other file)")
    try:
        space = make_space(sp)
    except (KeyError, TypeError, AttributeError) as e:
        raise ConfigError(f"space: malformed ({type(e).__name__}: {e})") from None
    except ConfigError as e:
        raise ConfigError(f"space: {e}") from None
    if _need(h, "names", list, "header") != space.names:
        raise ConfigError(f"names: {h['names']} differ from the space's {space.names}")
    model._set_space(space, _input_transforms(h, space, v1))
    if not v1 and model.input_transforms_.get("supply_temperature_C") == "ln_viscosity" and \
            model.lubricant_.law != "walther":
        raise ConfigError("inputs.supply_temperature_C: ln_viscosity needs a Walther lubricant, "
                          f"the base case's is {model.lubricant_.law}")
    d = len(space.names)
    Z = arrays.get("features")
    if Z is None or Z.dtype.kind != "f" or Z.ndim != 2 or Z.shape[0] < 2 or Z.shape[1] != d \
            or not np.all(np.isfinite(Z)):
        raise ConfigError(f"features: must be a finite float array (n >= 2, {d})"
                          + ("" if Z is None else f", got {Z.dtype} {Z.shape}"))
    model._set_training_points(Z)

    model.output_shapes_, model.transforms_, model.columns_ = {}, {}, {}
    m = 0
    for k, o in _need(h, "outputs", dict, "header").items():
        where = f"outputs.{k}"
        shape = _shape_of(o, where)
        kind = _need(o, "transform", str, where)
        if kind not in TRANSFORMS or (kind == "orifice" and not model.orifice_CdA_):
            raise ConfigError(f"{where}.transform: {kind!r} is not one of {', '.join(TRANSFORMS)} "
                              "(orifice needs a supply section in the base case)")
        cols = _need(o, "columns", list, where)
        if cols != [m, m + math.prod(shape)]:
            raise ConfigError(f"{where}.columns: must be {[m, m + math.prod(shape)]}, got {cols}")
        model.output_shapes_[k], model.transforms_[k] = shape, kind
        model.columns_[k] = slice(m, m + math.prod(shape))
        m += math.prod(shape)
    if m == 0:
        raise ConfigError("outputs: none")
    blocks = _need(h, "estimators", dict, "header")
    sumps = [] if v1 else _need(h, "sump_outputs", list, "header")
    if sumps != [f"sump{i + 1}_fraction" for i in range(len(sumps))]:
        raise ConfigError(f"sump_outputs: must be sump1_fraction, sump2_fraction, ..., got {sumps}")
    if sumps and not model.orifice_CdA_:
        raise ConfigError("sump_outputs: sump fractions need a supply section in the base case")
    weakest = False if v1 else _need(h, "weakest_sump_input", bool, "header")
    if weakest and not sumps:
        raise ConfigError("weakest_sump_input: true needs sump_outputs")
    model.sump_names_, model.weakest_sump_input_ = sumps, weakest
    model.sump_models_ = _block(blocks, "sump", arrays, d, len(sumps)) if sumps else []
    d_r = d + weakest  # the inputs of the other regressions
    model.scalar_models_ = _block(blocks, "scalar", arrays, d_r, m)
    for i, k in enumerate(sumps):
        model.columns_[k] = slice(m + i, m + i + 1)
        model.output_shapes_[k], model.transforms_[k] = (), "linear"

    pods = _need(h, "pods", dict, "header")
    model.pods_, model.coef_models_, model.field_shapes_ = {}, {}, {}
    for k, f in _need(h, "fields", dict, "header").items():
        shape = _shape_of(f, f"fields.{k}")
        pod = _fitted(pods.get(k), f"pod.{k}", PODS, arrays)
        if pod.n_features_in_ != math.prod(shape):
            raise ConfigError(f"pod.{k}: {pod.n_features_in_} features, the field shape {list(shape)} "
                              f"has {math.prod(shape)}")
        model.field_shapes_[k], model.pods_[k] = shape, pod
        model.coef_models_[k] = _block(blocks, f"coef.{k}", arrays, d_r, pod.n_modes_)
    model.provenance_ = _need(h, "provenance", dict, "header")
    n = _need(model.provenance_, "n_samples", int, "provenance")
    n_fed = n if v1 else _need(h, "n_fed", int, "header")
    if not 2 <= n_fed <= n or (region == "all" and n_fed != n):
        raise ConfigError(f"n_fed: must be in 2..{n} (n_samples)" + (" and equal n_samples for "
                          "region 'all'" if region == "all" else "") + f", got {n_fed}")
    model._set_fed(n_fed, n)
    model.fit_time_s_ = float(_need(h, "fit_time_s", (int, float), "header"))
    return model


def _input_transforms(h: dict, space, v1: bool) -> dict:
    """How each input enters the regressions: as the header says (checked), or, in a version 1
    file, a logarithm for the log-scale parameters alone."""
    if v1:
        return {p.name: "log" if p.scale == "log" else "linear" for p in space.parameters}
    t = _need(h, "inputs", dict, "header")
    if list(t) != space.names:
        raise ConfigError(f"inputs: must name the space's parameters {space.names}, got {list(t)}")
    for p in space.parameters:
        kind = t[p.name]
        if kind not in INPUT_TRANSFORMS or (kind == "log" and not p.low > 0) or \
                (kind == "ln_viscosity" and p.name != "supply_temperature_C"):
            raise ConfigError(f"inputs.{p.name}: {kind!r} is not one of {', '.join(INPUT_TRANSFORMS)} "
                              "(log needs a positive box, ln_viscosity is the supply temperature's)")
    return t
