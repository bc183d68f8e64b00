"""References the model is checked against: closed-form bearing solutions, the lumped flow
formulas, the measured flows of seed Table 6.1 (``data/``) and the calibration of a bearing's
supply on measured flows; ``published`` compares the model with each published source
(``checks`` holds the comparison's data types).

Built on the bearing case and its solves. SI units.
"""
