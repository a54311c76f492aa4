"""The focusing experiment behind the protocol (:mod:`bench.core.experiment`): a point
reflector off-centre found by every timing lens, a section of ``results.json`` (reported by
:mod:`bench.paper`)."""

from __future__ import annotations

from pathlib import Path

from bench.core.experiment import Context, check_section, section_of
from bench.focus.check import check_focus
from bench.focus.run import run_focus

NAME = "focus"


def run(ctx: Context) -> dict:
    return run_focus(ctx.cfg, ctx.opencl())


def report(record: dict, out: Path) -> None:
    """Nothing of its own: summary.md and the charts are the paper run's (:mod:`bench.paper`)."""


def check(record: dict, out: Path) -> list[str]:
    return check_section(check_focus, NAME, record, out)


def load(out: Path) -> dict | None:
    return section_of(out, NAME)
