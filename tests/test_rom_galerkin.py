"""POD-Galerkin pad film: exactness in its own basis, convergence in modes, forces against
the full JFO solve at held-out points, and input checks."""

import numpy as np
import pytest

from tpjb.errors import ConfigError
from tpjb.fullmodel.film.geometry import build_geometry
from tpjb.fullmodel.film.reynolds import FilmConditions, PadFilm, PadGrid
from tpjb.fullmodel.film.turbulence import TurbulenceModel
from tpjb.rom.galerkin import GalerkinROM, default_box, force_error, rbf_forces, sample_box

CB = 1.24e-4
OMEGA = 8000 * np.pi / 30
K_TOL = 2e-3  # force tolerance at k = 10 over the default box (measured max 4e-4 at 50 points)


def pad_grid():
    geo = build_geometry("tilting_pad", 0.07, 0.056, CB, n_pads=5, pad_clearance=1.94e-4,
                         pad_arc=np.radians(56.3), pad_thickness=0.019)
    return PadGrid(geo.pads[0], 0.07, 0.056, CB, 30, 12)


@pytest.fixture(scope="module")
def rom():
    film = PadFilm(pad_grid(), FilmConditions(0.02, OMEGA))
    return GalerkinROM.train(film, default_box(CB), n_train=60, seed=0)


@pytest.fixture(scope="module")
def held_out(rom):
    q = sample_box(rom.box, 20, seed=7)
    return q, np.array([rom.film.solve(qi).generalized_force for qi in q])


@pytest.mark.parametrize("assembly", ["affine", "direct"])
def test_exact_in_own_basis_on_flooded_pad(assembly):
    # 2 MPa on every edge: the whole film stays above the cavitation pressure
    cond = FilmConditions(0.02, OMEGA, p_leading_Pa=2e6, p_trailing_Pa=2e6, p_side_Pa=2e6)
    film = PadFilm(pad_grid(), cond)
    rom = GalerkinROM.train(film, default_box(CB), n_train=12, seed=3)
    q = rom.q_train[5]
    ref = film.solve(q)
    assert ref.full.all()
    red = rom.solve(q, rom.max_modes, assembly=assembly)
    assert red.full.all() and red.sweeps == 1
    err = np.abs(red.pressure_Pa - ref.pressure_Pa).max() / np.abs(ref.pressure_Pa).max()
    assert err < 1e-8
    assert force_error(red.generalized_force, ref.generalized_force, film.grid) < 1e-8


def test_error_decreases_with_modes(rom, held_out):
    q, ref = held_out
    med = [np.median(force_error([rom.forces(qi, k) for qi in q], ref, rom.grid)) for k in (2, 5, 10)]
    assert med[0] > med[1] > med[2]


def test_forces_match_full_jfo_at_held_out_points(rom, held_out):
    q, ref = held_out
    err = force_error([rom.forces(qi, 10) for qi in q], ref, rom.grid)
    assert err.max() < K_TOL
    # the cavitated region is part of the answer: it must match the full solve too
    red, full = rom.solve(q[0], 10), rom.film.solve(q[0])
    assert np.mean(red.full != full.full.ravel()) < 0.02


def test_affine_decomposition_is_exact(rom):
    q = sample_box(rom.box, 3, seed=11)
    for qi in q:
        A, b = rom.reduced_system(qi, 10, "affine")
        Ad, bd = rom.reduced_system(qi, 10, "direct")
        assert np.abs(A - Ad).max() < 1e-10 * np.abs(Ad).max()
        assert np.abs(b - bd).max() < 1e-10 * np.abs(bd).max()


def test_rbf_baseline_interpolates_training_set(rom):
    f = rbf_forces(rom.q_train, rom.forces_train, rom.box)
    assert np.allclose(f(rom.q_train), rom.forces_train, rtol=1e-6, atol=1e-6)


@pytest.mark.parametrize("call, match", [
    (lambda r: r.solve(r.q_train[0], 0), "k:"),
    (lambda r: r.solve(r.q_train[0], 10_000), "k:"),
    (lambda r: r.solve(r.q_train[0], 2.5), "k:"),
    (lambda r: r.solve(np.zeros(5), 5), "q:"),
    (lambda r: r.solve(np.array([0, -0.9 * CB, 0, 0, 2e-4, 0]), 5), r"q\[1\] \(y\)"),
    (lambda r: r.solve(r.q_train[0], 5, cavitation="jfo"), "cavitation:"),
    (lambda r: r.solve(r.q_train[0], 5, assembly="deim"), "assembly:"),
    (lambda r: GalerkinROM.train(r.film, r.box, n_train=1), "n_train:"),
    (lambda r: GalerkinROM.train(r.film, np.zeros((6, 2))), "box:"),
    (lambda r: GalerkinROM.train(r.film, np.ones((5, 2))), "box:"),
    (lambda r: GalerkinROM.train("film", r.box), "film:"),
    (lambda r: GalerkinROM.train(PadFilm(r.grid, FilmConditions(
        0.02, OMEGA, turbulence=TurbulenceModel("ng_pan"))), r.box), "turbulence"),
    (lambda r: default_box(-1.0), "clearance:"),
])
def test_bad_input_raises_config_error(rom, call, match):
    with pytest.raises(ConfigError, match=match):
        call(rom)
