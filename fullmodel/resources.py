"""Memory a case's film solves need [bytes], against what the machine has: a mesh that
cannot fit is refused up front (ConfigError, exit 2) instead of ending in a MemoryError, or
swapping, minutes later.

Each pad's film is factorised by a banded LU (``banded.BandLU``): n = n_theta n_z cells
of bandwidth n_z, so (3 n_z + 1) n doubles per pad. Measured on the 5-pad test rig, a
solve takes up to ``OVERHEAD`` (3) times the pads' factors: 2.3-3.0 times in peak resident
memory over the start (60 x 24 to 400 x 150 cells), 2.8 times in numpy's allocations
(tracemalloc, 240 x 80): the stiffness and damping solves, the active-set copies and the
assembly arrays.
"""

from __future__ import annotations

import os
import resource

from tpjb.errors import ConfigError

OVERHEAD = 3.0
BASE_BYTES = 100e6  # the interpreter, numpy and scipy


def film_memory_bytes(n_pads: int, n_theta: int, n_z: int) -> float:
    return OVERHEAD * n_pads * (3 * n_z + 1) * n_theta * n_z * 8.0 + BASE_BYTES


def available_bytes() -> float | None:
    """Memory a solve may still take: MemAvailable (Linux), capped by an address-space limit
    (ulimit -v) where one is set; None where neither is known."""
    avail = None
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    avail = float(line.split()[1]) * 1024.0
                    break
    except OSError:
        pass
    soft, _ = resource.getrlimit(resource.RLIMIT_AS)
    if soft not in (resource.RLIM_INFINITY, -1):
        used = _address_space_bytes()
        room = max(float(soft) - used, 0.0)
        avail = room if avail is None else min(avail, room)
    return avail


def _address_space_bytes() -> float:
    try:
        with open("/proc/self/statm") as fh:
            return float(fh.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError):
        return 0.0


def check_mesh_memory(n_pads: int, n_theta: int, n_z: int) -> None:
    """ConfigError naming the mesh where its films need more memory than is available."""
    need, avail = film_memory_bytes(n_pads, n_theta, n_z), available_bytes()
    if avail is not None and need > avail:
        raise ConfigError(f"solver.n_theta, solver.n_z: a {n_theta} x {n_z} mesh on {n_pads} "
                          f"pad(s) needs about {need / 1e9:.3g} GB (banded LU of each pad's "
                          f"film), more than the {avail / 1e9:.3g} GB available; use a coarser "
                          "mesh")
