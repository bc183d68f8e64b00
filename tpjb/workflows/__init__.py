"""Workflows that span every layer: the full model, the training store, the surrogates and
the plant together.

- ``demo``: the toolkit's main job end to end on the bundled Step-1 bearing and test plant;
- ``verify``: a network optimum re-solved bearing by bearing with the full model;
- ``refine``: full-model runs added where a network optimum goes, until the full model
  confirms it;
- ``validation``: every published comparison (bearing and rotor) as one report.
"""
