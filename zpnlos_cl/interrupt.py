"""Ctrl-C that always stops: a SIGINT remembered as a flag that the long loops check.

Python turns SIGINT into a ``KeyboardInterrupt`` raised wherever the interpreter is at that
moment. Where that is a weakref callback, a ``__del__`` or a library's ``except BaseException``,
the exception is printed as "Exception ignored ..." (or dropped) and the work goes on to the end.
Inside :func:`handling` (the command line runs every command inside it) a SIGINT therefore also
sets a flag that is never lost:

* the first SIGINT sets the flag and raises ``KeyboardInterrupt`` at once, as Python would; later
  ones only keep the flag (a second Ctrl-C cannot break the clean-up of the first);
* :func:`check` raises ``KeyboardInterrupt`` again while the flag is set. The loops call it at
  each block of bins read and each batch of planes, a file is renamed into place only after it
  (:func:`zpnlos_cl.io.files.atomic_path`), and the command line calls it when a command returns,
  so an interruption whose first ``KeyboardInterrupt`` was swallowed still ends the command with
  no output file;
* a swallowed ``KeyboardInterrupt`` is not reported as "Exception ignored" (the flag carries it).

Outside :func:`handling` nothing changes: :func:`check` is a read of a flag that stays False.
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
from collections.abc import Iterator

_requested = threading.Event()


def requested() -> bool:
    """True once a SIGINT arrived inside :func:`handling` (until it ends)."""
    return _requested.is_set()


def check() -> None:
    """Raise ``KeyboardInterrupt`` if a SIGINT arrived inside :func:`handling`; else nothing.
    Cheap (one flag read): call it once per block or batch of planes."""
    if _requested.is_set():
        raise KeyboardInterrupt


def request() -> None:
    """Mark an interruption as if SIGINT had arrived (without raising); :func:`check` raises."""
    _requested.set()


def _on_sigint(signum, frame) -> None:
    first = not _requested.is_set()
    _requested.set()
    if first:
        raise KeyboardInterrupt


@contextlib.contextmanager
def handling() -> Iterator[None]:
    """Run a block with SIGINT remembered as a flag (see the module's docstring); the previous
    SIGINT handler and unraisable-exception hook come back when it ends, and the flag is cleared
    on entry and exit. In a thread other than the main one (no signal can be handled there) only
    the flag is managed."""
    _requested.clear()
    if threading.current_thread() is not threading.main_thread():
        try:
            yield
        finally:
            _requested.clear()
        return
    previous_handler = signal.getsignal(signal.SIGINT)
    previous_hook = sys.unraisablehook
    keep_ignored = previous_handler == signal.SIG_IGN  # a job started with Ctrl-C ignored

    def unraisable(report) -> None:
        if isinstance(report.exc_value, KeyboardInterrupt):
            _requested.set()  # the flag carries it; nothing to print
            return
        previous_hook(report)

    if not keep_ignored:
        signal.signal(signal.SIGINT, _on_sigint)
    sys.unraisablehook = unraisable
    try:
        yield
    finally:
        if not keep_ignored:
            signal.signal(signal.SIGINT, previous_handler)
        sys.unraisablehook = previous_hook
        _requested.clear()
