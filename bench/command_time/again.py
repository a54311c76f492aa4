"""The command run again in the process that ran it: imports loaded, the device open, its
programs and computations built — what a notebook, ``zpnlos watch`` or a batch worker pays per
capture, where the whole command (:mod:`.run`) also pays the interpreter's start.

    python bench/command_time/again.py FILE OUT REPEATS [FLAG ...]

runs ``zpnlos reconstruct FILE [FLAG ...] -o OUT`` through the command's entry point once, then
``REPEATS`` times more, timed from the call to its return (the output file removed before each,
untimed), and prints the timed runs' seconds as a JSON list. It is a script, not a module of
``bench``, so that it runs with another checkout's ``zpnlos_cl`` first on the path (``--code``).
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path


def runs(scene: str, out: str, repeats: int, flags: list[str]) -> list[float]:
    """Seconds of each of ``repeats`` calls after the first."""
    from zpnlos_cl.apps.cli.main import main as zpnlos

    argv = ["reconstruct", scene, *flags, "-o", out, "--quiet"]
    times = []
    for index in range(repeats + 1):
        Path(out).unlink(missing_ok=True)
        start = time.perf_counter()
        status = zpnlos(argv)
        seconds = time.perf_counter() - start
        if status != 0:
            raise SystemExit(f"zpnlos {' '.join(argv)} exited {status}")
        if index:
            times.append(seconds)
    return times


if __name__ == "__main__":
    scene, out, repeats, *flags = sys.argv[1:]
    print(json.dumps(runs(scene, out, int(repeats), flags)))
