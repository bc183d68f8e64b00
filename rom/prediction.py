"""``Prediction``: what every surrogate's ``predict`` returns (``ReducedBearing``,
``BearingLaws``; the ``Surrogate`` protocol of ``tpjb.surrogates.protocol``).

A read-only mapping over the outputs, (n,) or (n, k) arrays per name in their own units, so
that callers index, iterate and ``dict()`` it as they did the laws' plain dict; the error
indicators and domain flags ride along as attributes. A surrogate fills what it has: the
laws have no predictive std (``std`` empty), no nearest-point distance (NaN) and no fields.
It lives in ``rom``, the lower of the two floors that return it.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

import numpy as np


class Prediction(Mapping):
    """Outputs per name (the mapping), with ``std`` (per output, where the surrogate has it),
    ``out_of_domain`` (n,) bool, ``distance`` (n,) to the nearest training point in the unit
    box of the inputs (NaN where unknown), ``out_of_box`` (n,) the L1 distance outside the
    training box in spans of each input (0 inside), and ``fields`` (per field, where asked)."""

    __slots__ = ("_outputs", "distance", "fields", "out_of_box", "out_of_domain", "std")

    def __init__(self, outputs: dict, out_of_domain, out_of_box, std=None, distance=None,
                 fields=None):
        self._outputs = MappingProxyType(dict(outputs))
        self.out_of_domain = np.asarray(out_of_domain, bool)
        self.out_of_box = np.asarray(out_of_box, float)
        self.std = {} if std is None else std
        self.distance = (np.full(self.out_of_domain.shape, np.nan) if distance is None
                         else np.asarray(distance, float))
        self.fields = {} if fields is None else fields

    @property
    def outputs(self) -> Mapping:
        """The outputs as a read-only mapping (the prediction itself maps the same)."""
        return self._outputs

    def __getitem__(self, name):
        return self._outputs[name]

    def __iter__(self):
        return iter(self._outputs)

    def __len__(self):
        return len(self._outputs)

    def __repr__(self):
        return f"Prediction({', '.join(self._outputs)}; {len(self.out_of_domain)} points)"
