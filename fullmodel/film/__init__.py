"""The lubricant film and what carries it: the bearing's geometry and oil, the Reynolds
equation with mass-conserving cavitation on each pad, turbulence, pivots, the supply sumps,
the static equilibrium of journal and pads, K and C, and the bearing's equations of motion.

Isothermal physics only: the films read their viscosity from a temperature field that
``fullmodel.thermal`` computes. SI units, temperatures in degC.
"""
