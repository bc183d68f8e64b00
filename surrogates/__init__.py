"""Surrogates fitted on full-model data and the plant models built on them.

- ``laws``: heuristic flow / sump-pressure / stiffness / damping laws (``BearingLaws``),
  with their CasADi export; ``laws_report``: their held-out and measured errors.
- ``network``: the lube-oil network plant model in CasADi (solve, simulate, optimise).
- ``rotor_opt``: rotor-bearing optimisation with CasADi bearings.
- ``demo``: the end-to-end job behind ``tpjb demo``.
"""
