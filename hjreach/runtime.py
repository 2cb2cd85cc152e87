"""Process settings a *program* using hjreach may choose; importing hjreach changes none.

:func:`configure_threads` is what the ``hjreach`` command and the benchmarks call first:

* it checks ``NUMBA_NUM_THREADS`` (a positive integer) before numba reads it, so that a bad
  value ends in one line naming the variable instead of numba's warning and traceback;
* it sets the OpenMP workers' wait policy ``GOMP_SPINCOUNT=50000`` unless the user set
  ``OMP_WAIT_POLICY`` or ``GOMP_SPINCOUNT``.

About the wait policy.  Numba's OpenMP threading layer (GNU libgomp on Linux) decides how a
worker thread waits between parallel regions: spinning (``OMP_WAIT_POLICY=ACTIVE``),
sleeping at once (``PASSIVE``) or spinning ``GOMP_SPINCOUNT`` times and then sleeping
(libgomp's default, 300000).  A solve runs a few regions per time step (5-15 ms each at
101^3).  Measured on a 2-core virtual machine, Air3D 101^3 RK3 with 2 threads, ms per step:
idle machine, passive 22-24, spin count 50000 20-22.6, active 23-25; with two other busy
processes, passive 35-38 and 50000 spins 35.5-38.8 in one series, passive 44, 30000 spins
42-43, 200000 spins 50 and active 49-52 in another.  A sleeping thread is slow to wake in a
virtual machine, an endlessly spinning one takes the time a busy machine's other work needs;
a bounded spin (50000 pause loops: a fraction of a millisecond to a few, by CPU) does well in
both.  It only takes effect if set before numba starts its thread pool (the first parallel
kernel call), so call :func:`configure_threads` early.
"""
from __future__ import annotations

import os

from .errors import InputError

__all__ = ["configure_threads", "check_thread_environment", "SPINCOUNT"]

#: The spin count :func:`configure_threads` sets.
SPINCOUNT = "50000"


def check_thread_environment(environ=None) -> None:
    """Raise ``ValueError`` naming ``NUMBA_NUM_THREADS`` if it is set but not an integer >= 1."""
    env = os.environ if environ is None else environ
    text = env.get("NUMBA_NUM_THREADS")
    if text is None or text.strip() == "":
        return
    try:
        n = int(text.strip())
    except ValueError:
        raise InputError(f"environment variable NUMBA_NUM_THREADS must be an integer >= 1, got {text!r}") from None
    if n < 1:
        raise InputError(f"environment variable NUMBA_NUM_THREADS must be an integer >= 1, got {text!r}")


def configure_threads(wait_policy: bool = True) -> None:
    """Check the thread environment and (``wait_policy``) set the bounded spin wait."""
    check_thread_environment()
    if wait_policy and "OMP_WAIT_POLICY" not in os.environ and "GOMP_SPINCOUNT" not in os.environ:
        os.environ["GOMP_SPINCOUNT"] = SPINCOUNT
