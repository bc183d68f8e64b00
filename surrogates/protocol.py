"""``Surrogate``: what the plant models (``network``, ``rotor_opt``) need of a fitted bearing
surrogate, and ``load_surrogate``, the one place a file is mapped to one.

``ReducedBearing`` (``rom.reduced``) and ``BearingLaws`` (``laws.bearing``) both satisfy the
protocol: the parameter names and training box (``names_``, ``low_``, ``high_``), a numpy
``predict`` that returns a ``rom.prediction.Prediction``, and ``to_casadi(outputs)``, a
``casadi.Function`` with one named scalar input per name. A plant is handed either such a
surrogate or a bare ``casadi.Function`` (a ``.casadi`` file, an analytic law), which knows
no training box; ``casadi_of`` is where the two part ways.
"""

from __future__ import annotations

from pathlib import Path
from typing import Protocol, runtime_checkable

from tpjb.errors import ConfigError, MissingFile


@runtime_checkable
class Surrogate(Protocol):
    """A fitted bearing surrogate (module docstring). ``isinstance`` checks that the members
    exist, as ``runtime_checkable`` does, not their signatures."""

    names_: list
    low_: object   # (d,) array: the training box's lower corner, in ``names_`` order
    high_: object

    def predict(self, points, *args, **kwargs):
        """A ``Prediction`` at ``points`` ((n, d) in ``names_`` order, or a dict of arrays)."""

    def to_casadi(self, outputs=None):
        """A ``casadi.Function``: one named scalar input per name, one named output each."""


# file suffix -> how it is read; a pickle goes to the reduced model's reader, which refuses it
# unread with the reason (rom.model_file)
SUFFIXES = (".casadi", ".npz", ".pkl", ".pickle", ".json")


def load_surrogate(path, where: str, allow_external: bool = False):
    """The bearing law of a file: a ``Surrogate`` for a reduced model (``.npz``) or laws
    (``.json``), a bare ``casadi.Function`` for a ``.casadi`` file. ``allow_external``: a
    .casadi file may hold compiled or external code, which CasADi loads and runs (see
    casadi_files)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if not path.exists():
        raise MissingFile(where, path)
    if suffix not in SUFFIXES:
        raise ConfigError(f"{where}: must end in .casadi, .npz or .json, got {path.name!r}")
    if suffix == ".casadi":
        from tpjb.surrogates.casadi_files import load_function

        return load_function(path, where, allow_external, "allow_external_code = true")
    if suffix == ".json":
        from tpjb.surrogates.laws.bearing import BearingLaws

        return BearingLaws.load(path)
    from tpjb.rom.reduced import ReducedBearing

    return ReducedBearing.load(path, where)


def training_box(law: Surrogate) -> dict[str, tuple[float, float]]:
    """Name -> (low, high) of a surrogate's parameter space: its validity box."""
    return {n: (float(lo), float(hi)) for n, lo, hi in zip(law.names_, law.low_, law.high_)}


def casadi_of(law, outputs=None):
    """(casadi.Function, training box or None) of a ``Surrogate`` (its ``to_casadi(outputs)``
    and ``training_box``) or of a bare ``casadi.Function`` (itself as it is, no box)."""
    if not isinstance(law, Surrogate):
        return law, None
    return law.to_casadi(outputs), training_box(law)
