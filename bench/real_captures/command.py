"""The whole command, timed as a user runs it: a subprocess ``python -m zpnlos_cl reconstruct
FILE -o OUT.h5 --json --quiet [flags]`` from this checkout, warm (the shared compile caches) or
with empty caches (a fresh temporary ``POCL_CACHE_DIR`` and ``ZPNLOS_CACHE_DIR``); its wall
time in seconds, what the reconstruction reports (device memory: ``allocated_bytes``), and the
reconstruction read back."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from zpnlos_cl.io.reconstructions import read_reconstruction

from bench.core.provenance import CHECKOUT

NO_READER = "not a capture zpnlos-cl knows"


def readable(path: Path, flags: tuple[str, ...]) -> str | None:
    """None where ``zpnlos info`` reads the file (with the format's ``flags``), else its
    one-line error."""
    done = subprocess.run([sys.executable, "-m", "zpnlos_cl", "info", str(path), *flags],
                          capture_output=True, text=True, env=_env(None), cwd=CHECKOUT)
    if done.returncode == 0:
        return None
    return last_line(done.stderr, done.returncode)


def last_line(stderr: str, returncode: int) -> str:
    """A failed command's one-line error: the last line of its stderr."""
    lines = [line for line in stderr.splitlines() if line.strip()]
    return lines[-1].strip() if lines else f"exit {returncode}"


def _env(caches: Path | None) -> dict:
    env = dict(os.environ, PYTHONPATH=str(CHECKOUT))
    if caches is not None:
        env.update(POCL_CACHE_DIR=str(caches / "pocl"), ZPNLOS_CACHE_DIR=str(caches / "zpnlos"))
    return env


def reconstruct(path: Path, out: Path, flags: list[str], empty_caches: bool = False,
                device: str | None = None) -> dict:
    """Run the command once: ``{"wall_s", "report" (its --json), "returncode", "error"}``; the
    reconstruction is left in ``out``."""
    argv = [sys.executable, "-m", "zpnlos_cl", "reconstruct", str(path), "-o", str(out),
            "--json", "--quiet", *flags, *(["--device", device] if device else [])]
    with tempfile.TemporaryDirectory(prefix="zpnlos-empty-") as empty:
        env = _env(Path(empty) if empty_caches else None)
        began = time.perf_counter()
        done = subprocess.run(argv, capture_output=True, text=True, env=env, cwd=CHECKOUT)
        wall = time.perf_counter() - began
    record = {"wall_s": wall, "returncode": done.returncode,
              "argv": ["zpnlos", *argv[3:]], "empty_caches": empty_caches}
    if done.returncode != 0:
        record["error"] = last_line(done.stderr, done.returncode)
        return record
    report = json.loads(done.stdout)
    record["report"] = {k: report.get(k) for k in (
        "lens", "storage", "fft", "sampling", "wavelength_m", "cycles", "z_range_m", "shape",
        "timings_s", "allocated_bytes", "planned_bytes", "bank_bytes", "depth_source",
        "choices")}
    return record


def volume_of(out: Path):
    """The reconstruction in ``out``: (volume [z, y, x], x, y, z) in metres."""
    recon = read_reconstruction(out)
    return recon.volume, recon.x, recon.y, recon.z
