"""Lube-oil network plant model in CasADi: components, steady solve, dynamics, optimisation.

* ``load_network(path)`` / ``make_network(dict, root)``: a ``Network`` from its TOML;
* ``Network.solve(case)``: the steady state (``SteadyResult``) by a CasADi rootfinder;
* ``dynamics.simulate(net)``: IDAS DAE integration through events (pump trip, start, set);
* ``optimise.optimise(net)``: IPOPT sizing of the bearings' restrictors and the set-points.

Units: SI (Pa gauge, m3/s, kg/s, W, m); temperatures in degC.
"""

from .network import Network, SteadyResult, load_network, make_network

__all__ = ["Network", "SteadyResult", "load_network", "make_network"]
