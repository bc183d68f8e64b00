"""The film energy solves: the stacked block-tridiagonal LU against dense LAPACK, and the
pad responses it gives against SuperLU on the same films (with and without the pad)."""

import numpy as np
import pytest
from conftest import case_dict

from tpjb.fullmodel import make_case, solve_static
from tpjb.fullmodel.thermal.film_energy import BlockTridiagonalLU, pad_responses
from tpjb.fullmodel.thermal.tehd import heat_model


def test_block_lu_solves_a_stack_of_dominant_matrices():
    rng = np.random.default_rng(3)
    k, nb, m = 3, 7, 4
    lower, upper = -rng.random((2, k, nb - 1, m))  # the diagonals of the coupling blocks
    diagonal = -rng.random((k, nb, m, m))
    dense = np.zeros((k, nb * m, nb * m))
    j = np.arange(m)
    for b in range(nb):
        dense[:, b * m:(b + 1) * m, b * m:(b + 1) * m] = diagonal[:, b]
        if b < nb - 1:
            dense[:, (b + 1) * m + j, b * m + j] = lower[:, b]
            dense[:, b * m + j, (b + 1) * m + j] = upper[:, b]
    # column diagonal dominance, as the energy operator plus the wall conductances has
    col = np.abs(dense).sum(axis=1)
    i = np.arange(nb * m)
    dense[:, i, i] = col + 0.1
    diagonal[:, i // m, i % m, i % m] = col + 0.1
    rhs = rng.standard_normal((k, nb * m, 5))
    got = BlockTridiagonalLU(diagonal, lower, upper).solve(rhs)
    np.testing.assert_allclose(got, np.linalg.solve(dense, rhs), rtol=0,
                               atol=1e-12 * np.abs(got).max())


@pytest.fixture(scope="module")
def films():
    d = case_dict(model={"physics": "thd"})
    d["operating"].pop("temperature_C")
    d["operating"]["supply_temperature_C"] = 40.0
    case = make_case(d)
    res = solve_static(case)
    return heat_model(res.bearing, case.physics.thermal, case.lubricant, 40.0), res


@pytest.mark.parametrize("with_pad", [True, False])
def test_block_and_sparse_lu_give_the_same_responses(films, with_pad):
    model, res = films
    systems = [e.assemble(s, model.oil) for e, s in zip(model.energies, res.equilibrium.films)]
    factors = model.pads if with_pad else [None] * len(systems)
    blocked = pad_responses(model.energies, systems, factors)
    try:
        for e in model.energies:
            e.blocked = False  # the SuperLU path of a periodic film, pad by pad
        sparse = pad_responses(model.energies, systems, factors)
    finally:
        for e in model.energies:
            e.blocked = True
    for a, b in zip(blocked, sparse):
        for x, y in ((a.film, b.film), (a.pad, b.pad)):
            np.testing.assert_allclose(x, y, rtol=0, atol=1e-12 * np.abs(y).max())
