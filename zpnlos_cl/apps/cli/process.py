"""The ``zpnlos`` process: how it starts and how it ends (the console script and
``python -m zpnlos_cl`` run :func:`run`; :func:`~zpnlos_cl.apps.cli.main.main` is the command).

A process that runs one command and exits pays three costs of a general-purpose interpreter
that buy it nothing. Measured on ``zpnlos reconstruct`` of the light-cone-transform release's
``data_s_u.mat`` (a 2-core VM, PoCL's CPU device; ``docs/benchmark.md``):

* **OpenBLAS's idle threads spin.** Numpy's OpenBLAS and scipy's (each its own copy) start
  worker threads that busy-wait about 0.1 s (2^28 cycles, the default of
  ``OPENBLAS_THREAD_TIMEOUT``) after the library loads and after every product before they
  sleep: a fifth of the command's CPU time, taken from the OpenCL device's threads where the
  device is this CPU. :func:`start` sets ``OPENBLAS_THREAD_TIMEOUT`` to 4 (OpenBLAS's least,
  16 cycles) before numpy loads, unless the environment gives it. The threads still share each
  product (the host's DFT of H); between products they sleep.
* **The garbage collector scans the modules as they import** (123 passes, 0.05 s, one of
  them over every object). :func:`start` pauses it while the command line's own modules (numpy
  among them) import and then freezes them (``gc.freeze``: later passes skip them) before
  turning it on again for the command, which runs with it on (``zpnlos watch`` and ``batch`` run
  for hours): 68 passes, 0.015 s, are left, over what the command imports and makes itself.
* **The interpreter's teardown** (passes over every module's objects, the OpenCL drivers'
  destructors; 0.05–0.1 s). :func:`finish` runs Python's exit handlers, flushes the output and
  ends the process at once (``os._exit``). Where a thread that Python's exit would wait for is
  still running, it leaves through ``sys.exit`` instead, which waits for it.
"""

from __future__ import annotations

import gc
import os
import sys
from typing import NoReturn

BLAS_SPIN = ("OPENBLAS_THREAD_TIMEOUT", "4")  # 2^4 cycles of spinning before a thread sleeps


def start() -> None:
    """Before the command line's modules import (numpy among them): OpenBLAS's threads told to
    sleep when idle (unless the environment says otherwise), the collector paused."""
    os.environ.setdefault(*BLAS_SPIN)
    gc.disable()


def started() -> None:
    """Once the command line's modules have imported: freeze them and turn the collector on."""
    gc.freeze()
    gc.enable()


def finish(status: int | None) -> NoReturn:
    """End the process with ``status`` once the command has returned: exit handlers run,
    Python's and C's output flushed, then ``os._exit`` (no teardown), unless a non-daemon
    thread is still running (then ``sys.exit``, which waits for it)."""
    import threading

    if any(thread.is_alive() and not thread.daemon for thread in threading.enumerate()
           if thread is not threading.main_thread()):
        sys.exit(status)
    import atexit

    atexit._run_exitfuncs()  # what libraries registered (h5py, pyopencl, dask) still runs
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # the reader went away, or the stream was closed
            pass
    _flush_c_streams()
    os._exit(0 if status is None else status)


def _flush_c_streams() -> None:
    """Flush C's stdio buffers (what a driver printed), which ``os._exit`` would drop."""
    try:
        import ctypes

        ctypes.CDLL(None).fflush(None)
    except (OSError, AttributeError, TypeError):  # no C library to ask (Windows): nothing held
        pass


def run(argv: list[str] | None = None) -> NoReturn:
    """The ``zpnlos`` console script: start, the command, finish."""
    start()
    from .main import main

    started()
    finish(main(argv))
