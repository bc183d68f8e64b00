"""Ctrl-C and SIGTERM held through a CasADi solver call.

CasADi's solvers (IPOPT, the Newton rootfinder, IDAS) look at Python's signals as they
iterate, and the exception that a handler raises there (KeyboardInterrupt on Ctrl-C, the
CLI's ``Terminated`` on SIGTERM) does not come out as itself: IPOPT prints a warning and ends
as not converged (``NonIpopt_Exception_Thrown``) or returns its answer, the rootfinder raises
a RuntimeError. So a SIGTERM during ``network refine``'s optimisation went on as "no optimum"
(other new points than an uninterrupted run's), and one during a steady solve ended in a
traceback. ``interruptible()`` around such a call holds SIGINT and SIGTERM until the call is
over, then hands the first to its handler: the command stops as on an interrupt anywhere
else (exit 130 or 143, its finished work kept), one solver call later (each is bounded by its
wall-time budget).
"""

from __future__ import annotations

import contextlib
import signal
import threading

SIGNALS = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def interruptible():
    """Around a CasADi solver call: a SIGINT or SIGTERM that arrives during it goes to its
    handler once the call has returned or failed (whose failure it then replaces). Handlers
    run in the main thread only: elsewhere, and for a signal without a Python handler,
    nothing is changed."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    held, before = [], {}
    for sig in SIGNALS:
        handler = signal.getsignal(sig)
        if callable(handler):
            before[sig] = handler
            signal.signal(sig, lambda signum, frame: held.append((signum, frame)))
    try:
        yield
    except BaseException:
        _restore(before)
        if held:  # its handler's exception, not what the solver made of the interrupt
            before[held[0][0]](*held[0])
        raise
    _restore(before)
    if held:
        before[held[0][0]](*held[0])


def _restore(before: dict) -> None:
    for sig, handler in before.items():
        signal.signal(sig, handler)
