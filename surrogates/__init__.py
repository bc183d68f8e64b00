"""Surrogates fitted on full-model data and the plant models built on them.

- ``laws``: heuristic flow / sump-pressure / stiffness / damping laws (``BearingLaws``),
  with their CasADi export, their file and their held-out and measured errors
  (``laws.report``).
- ``network``: the lube-oil network plant model in CasADi (solve, simulate, optimise).
- ``protocol``: ``Surrogate``, what the plants need of a fitted bearing surrogate, and
  ``load_surrogate``, the one reader of a bearing-law file.
- ``rotor_opt``: rotor-bearing optimisation with CasADi bearings.
"""
