"""The trimmed-kernel experiment behind the protocol (:mod:`bench.core.experiment`): every
memory-matched trimming of the kernel array on Table 1's targets; ``trimmings.json``,
``trimmings.md`` and its charts (and a section of ``results.json`` when the paper run is on)."""

from __future__ import annotations

import socket
import time
from pathlib import Path

from bench.core.common import log
from bench.core.experiment import Context, read_record
from bench.core.problems import Problems, check_provenance, missing_files
from bench.trimmings.check import check_trimmings
from bench.trimmings.report import write_trimmings
from bench.trimmings.run import run_trimmings

FILE = "trimmings.json"


def run(ctx: Context) -> dict:
    results, views = run_trimmings(ctx.cfg, ctx.captures())
    results["meta"].update(date=time.strftime("%Y-%m-%d %H:%M"), scenes=list(ctx.cfg.scenes),
                           machine=socket.gethostname(), versions=ctx.began["versions"],
                           command=ctx.began["command"])
    results["_views"] = views
    return results


def report(record: dict, out: Path) -> None:
    """trimmings.json, trimmings.md and the charts (the focus chart from the in-memory views)."""
    names = write_trimmings(record, record.pop("_views", None), out)
    log(f"wrote {', '.join(names)} to {out}")


def check(record: dict, out: Path) -> list[str]:
    problems = Problems()
    check_provenance(record.get("provenance"), "trimmings", problems)
    check_trimmings(record, problems)
    problems += missing_files(out, record.get("charts", []) + ["trimmings.md"])
    if not record.get("charts"):
        problems.append("trimmings: no charts listed")
    return list(problems)


def load(out: Path) -> dict | None:
    return read_record(Path(out) / FILE)
