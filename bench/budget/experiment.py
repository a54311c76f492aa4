"""The memory-budget experiment behind the protocol (:mod:`bench.core.experiment`): scene R
within memory budgets, a section of ``results.json`` (reported by :mod:`bench.paper`)."""

from __future__ import annotations

from pathlib import Path

from bench.core.experiment import Context, check_section, section_of
from bench.budget.check import check_budget
from bench.budget.run import run_budget

NAME = "budget"


def run(ctx: Context) -> dict:
    return run_budget(ctx.cfg, ctx.opencl(), ctx.capture("R"))


def report(record: dict, out: Path) -> None:
    """Nothing of its own: summary.md and the charts are the paper run's (:mod:`bench.paper`)."""


def check(record: dict, out: Path) -> list[str]:
    return check_section(check_budget, NAME, record, out)


def load(out: Path) -> dict | None:
    return section_of(out, NAME)
