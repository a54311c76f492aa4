"""The timing experiment behind the protocol (:mod:`bench.core.experiment`): every lens ×
storage × backend on scene R, a section of ``results.json`` (reported by :mod:`bench.paper`)."""

from __future__ import annotations

from pathlib import Path

from bench.core.experiment import Context, check_section, section_of
from bench.timing.check import check_timing
from bench.timing.run import run_timing

NAME = "timing"


def run(ctx: Context) -> dict:
    return run_timing(ctx.cfg, ctx.opencl(), ctx.capture("R"))


def report(record: dict, out: Path) -> None:
    """Nothing of its own: summary.md and the charts are the paper run's (:mod:`bench.paper`)."""


def check(record: dict, out: Path) -> list[str]:
    return check_section(check_timing, NAME, record, out)


def load(out: Path) -> dict | None:
    return section_of(out, NAME)
