"""Wall-time budget of a solve (``[solver] max_time_s``).

``time_budget(seconds, key)`` opens the budget around a solve (``key``: the config key that
sets it, named when it is spent); every Newton iteration and every
outer (thermal, elastic) iteration calls ``check``, and past the budget the solve ends with
``BudgetExceeded``, a ``ConvergenceError`` (exit 3) naming the budget and the last scaled
residual. The retries inside a solve (load continuation, halved outer steps) let it through:
more time is what is spent. A budget opened inside another keeps the earlier deadline.
"""

from __future__ import annotations

import contextlib
import contextvars
import time

from .errors import BudgetExceeded

_DEADLINE = contextvars.ContextVar("tpjb_solve_deadline", default=None)


@contextlib.contextmanager
def time_budget(seconds: float, key: str = "[solver] max_time_s", since: float | None = None):
    """``since``: the ``time.perf_counter()`` the budget counts from (default: now), for one
    budget over several stretches of a command."""
    now = time.perf_counter() if since is None else since
    outer = _DEADLINE.get()
    mine = (now + seconds, seconds, key)
    token = _DEADLINE.set(mine if outer is None or mine[0] < outer[0] else outer)
    try:
        yield
    finally:
        _DEADLINE.reset(token)


def remaining() -> float | None:
    """Seconds left of the open budget (None: no budget open); for a loop that sizes its next
    uninterruptible step (an integrator call) to what is left."""
    d = _DEADLINE.get()
    return None if d is None else d[0] - time.perf_counter()


def check(what: str, residual: float | None = None) -> None:
    """Raise ``BudgetExceeded`` once the open budget is spent (no budget open: nothing);
    ``residual``, where the loop has one, is named in the message."""
    d = _DEADLINE.get()
    if d is not None and time.perf_counter() > d[0]:
        last = "" if residual is None else f", last scaled residual {residual:.3e}"
        raise BudgetExceeded(f"{what}: stopped at the wall-time budget of {d[1]:g} s "
                             f"({d[2]}){last}", float("nan") if residual is None else residual)
