"""Reduced-order bearing models: POD bases, regressions, the reduced bearing and its report.

- ``pod``: proper orthogonal decomposition of field snapshots.
- ``regression``: Gaussian process, RBF interpolant and MLP (fit / predict / to_casadi).
- ``reduced``: ``ReducedBearing``, fitted on a training store; ``load``.
- ``report``: held-out errors against full-model runs.
- ``galerkin``: intrusive POD-Galerkin Reynolds model of one isothermal pad (a comparison).
"""
