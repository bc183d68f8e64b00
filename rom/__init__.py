"""Reduced-order bearing models: POD bases, regressions, the reduced bearing and its report.

- ``pod``: proper orthogonal decomposition of field snapshots.
- ``regression``: Gaussian process, RBF interpolant and MLP (scikit-learn regressors with
  fit / predict / to_casadi).
- ``estimator``: what those share (scikit-learn's input checks, the fitted state as arrays).
- ``prediction``: ``Prediction``, what ``ReducedBearing.predict`` and ``BearingLaws.predict`` return.
- ``reduced``: ``ReducedBearing(estimator)``, fitted on a training store; its state, ``save``, ``load``.
- ``model_file``: its file, one ``.npz`` of arrays with a JSON header (no pickle).
- ``report``: held-out errors against full-model runs.
- ``galerkin``: intrusive POD-Galerkin Reynolds model of one isothermal pad (a comparison).
"""
