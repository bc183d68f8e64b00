"""Ctrl-C and SIGTERM held through CasADi.

CasADi looks at Python's signals inside its solvers (IPOPT, the Newton rootfinder, IDAS), and
its bindings run Python code (a shape, a conversion) inside its calls; an exception that a
signal handler raises there (KeyboardInterrupt on Ctrl-C, the CLI's ``Terminated`` on
SIGTERM) does not come out as itself: IPOPT prints a warning and ends as not converged
(``NonIpopt_Exception_Thrown``) or returns its answer, the rootfinder raises a RuntimeError,
a binding drops it. So a SIGTERM during ``network refine``'s optimisation went on as "no
optimum" (other new points than an uninterrupted run's), one during a steady solve ended in
a traceback, and one while the laws' CasADi functions were built was lost. ``interruptible()``
around such a call (the network's and the laws' CasADi graphs built, its steady solves, the
network optimisation, an IDAS segment) holds SIGINT and SIGTERM until the call is over, then
hands the first to its handler: the command stops as on an interrupt anywhere else (exit 130
or 143, its finished work kept), that call later (a solve is bounded by its wall-time
budget). ``tpjb.surrogates.rotor_opt``'s IPOPT, whose callbacks are Python (a Ctrl-C there
stops it at once, as a failed solve), is left as it is.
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
    finally:
        for sig, handler in before.items():
            signal.signal(sig, handler)
        if held:  # its handler's exception, not what the solver made of the interrupt
            before[held[0][0]](*held[0])
