"""Heat in the bearing: the film energy equation (film-averaged or resolved across the film),
the sumps' mixing and the bearing's heat balance, the pads' 3D thermo-elastic finite elements
and their on-disk cache, the heat path into the shaft, and the coupled TEHD solve.

Built on ``fullmodel.film``. SI units, temperatures in degC.
"""
