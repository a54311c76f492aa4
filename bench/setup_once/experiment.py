"""The set-up-once experiment behind the protocol (:mod:`bench.core.experiment`): every lens ×
storage at 64², 128² and 256² (``--quick``: 32² and 64²), the first capture of a fresh
Reconstructor then a stream of its geometry; ``setup_once.json``, ``setup_once.md`` and its
chart."""

from __future__ import annotations

import socket
import time
from pathlib import Path

from bench.core.common import log
from bench.core.experiment import Context, read_record
from bench.core.problems import check_provenance, missing_files
from bench.setup_once.check import FILES, check_setup_once
from bench.setup_once.report import write_setup_once
from bench.setup_once.run import run_setup_once


def run(ctx: Context) -> dict:
    results = run_setup_once(ctx.opencl(), quick=ctx.quick)
    results["meta"].update(date=time.strftime("%Y-%m-%d %H:%M"), machine=socket.gethostname(),
                           versions=ctx.began["versions"], load_average=ctx.began["load_before"])
    return results


def report(record: dict, out: Path) -> None:
    log(f"wrote {', '.join(write_setup_once(record, out))} to {out}")


def check(record: dict, out: Path) -> list[str]:
    problems = check_setup_once(record)
    check_provenance(record.get("provenance"), "setup_once", problems)
    return problems + missing_files(out, FILES[1:])


def load(out: Path) -> dict | None:
    return read_record(Path(out) / FILES[0])
