"""LAPACK's banded LU (dgbtrf / dgbtrs, zgbtrf / zgbtrs for the complex impedance) of the
pad films' finite-volume matrices: a pad's cells couple at most ``n_z`` apart, so its LU is
banded and three times cheaper than a sparse one at the default mesh.
"""

from __future__ import annotations

import functools
import importlib.machinery
import importlib.util
import sys
from pathlib import Path

import numpy as np

from tpjb.errors import ConvergenceError


@functools.cache
def _lapack():
    """scipy's compiled LAPACK wrappers (the module ``scipy.linalg.lapack`` re-exports).

    Loaded from their extension file: importing ``scipy.linalg`` first sets up scipy's
    array-API layer, which clones numpy's namespace (f2py, testing, random...) and costs
    0.25 s, half an isothermal ``tpjb solve``; the films need four Fortran routines of it.
    ``import scipy`` comes first all the same, for the wheel's own library-path set-up. Where
    the file is not found (another scipy layout), the public module serves.
    """
    import scipy

    name = "scipy.linalg._flapack"
    if name in sys.modules:
        return sys.modules[name]
    folder = Path(scipy.__file__).parent / "linalg"
    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        path = folder / ("_flapack" + suffix)
        if path.is_file():
            loader = importlib.machinery.ExtensionFileLoader(name, str(path))
            module = importlib.util.module_from_spec(
                importlib.util.spec_from_file_location(name, path, loader=loader))
            loader.exec_module(module)
            # out of sys.modules again, so that a later ``import scipy.linalg`` binds its own
            sys.modules.pop(name, None)
            return module
    from scipy.linalg import lapack

    return lapack


class BandLU:
    """LAPACK banded LU (dgbtrf, or zgbtrf for a complex ``ab``) with a ``solve`` like
    SuperLU's (vectors or matrices)."""

    def __init__(self, ab, kl, ku):
        self.kl, self.ku = kl, ku
        self.complex = np.iscomplexobj(ab)
        trf = _lapack().zgbtrf if self.complex else _lapack().dgbtrf
        self.lu, self.piv, info = trf(ab, kl, ku, overwrite_ab=1)
        if info > 0:
            raise ConvergenceError(f"singular film matrix (zero pivot at cell {info - 1})",
                                   residual=float(info))

    def solve(self, b):
        b = np.asarray(b, complex if self.complex else float)
        trs = _lapack().zgbtrs if self.complex else _lapack().dgbtrs
        x, info = trs(self.lu, self.kl, self.ku, b if b.ndim == 2 else b[:, None], self.piv)
        return x if b.ndim == 2 else x[:, 0]
