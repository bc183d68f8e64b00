"""Thread use of the toolkit's numerical libraries.

The full model's linear algebra is many small banded and dense solves (one pad film, a few
hundred unknowns). Threaded BLAS only oversubscribes the cores on them: on a busy 2-core
machine a TEHD solve took 28 s with the default threading against 6 s on one thread. So the
CLI pins BLAS / OpenMP to one thread unless the user set the variables (``pin_environment``,
before numpy loads), and the Python API limits them while it solves (``one_blas_thread``).
Parallel work goes through processes instead (``tpjb train run --workers``).
"""

from __future__ import annotations

import os
from contextlib import contextmanager

THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def pin_environment() -> None:
    """One BLAS / OpenMP thread for this process and its children, unless the user chose."""
    for var in THREAD_VARS:
        os.environ.setdefault(var, "1")


@contextmanager
def one_blas_thread():
    """BLAS and OpenMP pools limited to one thread inside the block (threadpoolctl)."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1):
        yield
