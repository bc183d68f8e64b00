"""Guards that keep an exported surrogate finite at any input and leave it exactly as fitted
inside its box (the reduced models here, the heuristic laws in ``surrogates.laws``).

* ``generous_box``: the box the inputs are clipped to: positive inputs (those entering as
  logarithms or factors) to [low / GENEROUS, high * GENEROUS], the supply temperature to the
  full model's lubricant range (``fullmodel.lubricant``, where every fitted box lies), the
  others to GENEROUS spans beyond the box.
* ``saturate``: a coordinate's identity for |x| <= a, bent smoothly (C2) beyond and bounded
  by c: a normalised feature (+-1 at the fitted range's ends) beyond XI_LINEAR, so that no
  polynomial, kernel tail or network grows without bound.

``lib`` is numpy, casadi or ``surrogates.oil.Ops``: anything with fmin, fmax and tanh.
"""

from __future__ import annotations

import numpy as np

from tpjb.fullmodel.film.lubricant import _T_MAX_C, _T_MIN_C

GENEROUS = 1e3
XI_LINEAR, XI_MAX = 3.0, 5.0


def saturate(x, a=XI_LINEAR, c=XI_MAX, lib=np):
    """x for |x| <= a, a + (c - a) tanh((x - a) / (c - a)) beyond (and its mirror below -a):
    exactly the identity inside, C2 at +-a, bounded by c in magnitude (0 < a < c)."""
    inner = lib.fmin(lib.fmax(x, -a), a)
    return inner + (c - a) * lib.tanh((x - inner) / (c - a))


def generous_box(names, low, high, positive) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) arrays of the clip box of inputs ``names`` fitted over [low, high];
    ``positive`` (bool per input) marks those clipped by ratio."""
    low, high = np.asarray(low, float), np.asarray(high, float)
    span = high - low
    lo = np.where(positive, low / GENEROUS, low - GENEROUS * span)
    hi = np.where(positive, high * GENEROUS, high + GENEROUS * span)
    if "supply_temperature_C" in names:  # the density and viscosity laws' range
        j = list(names).index("supply_temperature_C")
        lo[j], hi[j] = min(low[j], _T_MIN_C), max(high[j], _T_MAX_C)
    return lo, hi
