"""The rotor on its bearings: the finite-element rotor, linear rotordynamics (modes, Campbell,
unbalance response, API 617 figures), nonlinear transients with full-model bearings, the
Morton effect (the journal's hot spot and its thermal bow) and the rotor TOML.

Built on the bearing case and its solves (``fullmodel.config``, ``fullmodel.static``). SI
units, speeds in rpm where a file or a table gives them.
"""
