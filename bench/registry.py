"""Every experiment ``python bench/run.py`` runs, in the order it runs them: one line each.

An entry names the experiment (for ``--only``/``--skip``), the object holding its ``run``,
``report`` and ``check`` (:mod:`bench.core.experiment`) and the file its record is written to in
the results folder (``results.json#NAME``: a section of the paper run's results.json). How to add
one: docs/benchmark-experiments.md.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

from bench.accuracy import experiment as accuracy
from bench.budget import experiment as budget
from bench.core.experiment import read_record, section_of
from bench.defaults import experiment as defaults
from bench.focus import experiment as focus
from bench.paper import experiment as paper
from bench import real_captures
from bench.setup_once import experiment as setup_once
from bench.sized import experiment as sized
from bench.sweeps import experiment as sweeps
from bench.timing import experiment as timing
from bench.trimmings import experiment as trimmings


@dataclass(frozen=True)
class Entry:
    """One experiment: its name, what runs it, where its record is written."""

    name: str
    experiment: ModuleType
    file: str
    opt_in: bool = False  # runs only when named in --only (it needs files a checkout lacks)


EXPERIMENTS = (
    Entry("accuracy", accuracy, "results.json#accuracy"),
    Entry("trimmings", trimmings, "trimmings.json"),
    Entry("timing", timing, "results.json#timing"),
    Entry("focus", focus, "results.json#focus"),
    Entry("sweeps", sweeps, "results.json#sweeps"),
    Entry("budget", budget, "results.json#budget"),
    Entry("sized", sized, "sized.json"),
    Entry("defaults", defaults, "defaults.json"),
    Entry("setup_once", setup_once, "setup_once.json"),
    Entry("paper", paper, "results.json"),  # last: gathers the sections above
    Entry("real_captures", real_captures, "real_captures.json", opt_in=True),  # measured files
)
NAMES = tuple(entry.name for entry in EXPERIMENTS)


def select(only: str | None = None, skip: str | None = None) -> list[Entry]:
    """The entries ``--only a,b`` and ``--skip a,b`` leave, in the registry's order; the paper
    run comes with any of its sections unless skipped. ValueError naming an unknown name."""
    known = [entry.name for entry in EXPERIMENTS]
    names = {n.strip() for text in (only, skip) if text for n in text.split(",") if n.strip()}
    unknown = sorted(names - set(known))
    if unknown:
        raise ValueError(f"unknown experiment {', '.join(unknown)}; the experiments are "
                         f"{', '.join(known)}")
    wanted = ({n.strip() for n in only.split(",")} if only
              else {entry.name for entry in EXPERIMENTS if not entry.opt_in})
    wanted -= {n.strip() for n in (skip or "").split(",")}
    if wanted & set(paper.PARTS) and "paper" not in {n.strip() for n in (skip or "").split(",")}:
        wanted.add("paper")
    return [entry for entry in EXPERIMENTS if entry.name in wanted]


def load(entry, out: Path) -> dict | None:
    """An experiment's record as written in ``out`` (None where it is not there)."""
    loader = getattr(entry.experiment, "load", None)
    if loader is not None:
        return loader(out)
    name, _, section = entry.file.partition("#")
    return section_of(out, section) if section else read_record(out / name)


def check_all(entries, out: Path, found_only: bool = False) -> list[str]:
    """Every experiment's problems with its record as written; with ``found_only`` those whose
    record is not in ``out`` are left out (a problem only when none is there)."""
    problems, found = [], 0
    for entry in entries:
        record = load(entry, out)
        if record is None and not found_only:
            problems.append(f"{entry.name}: {out / entry.file.partition('#')[0]} holds no record")
        elif record is not None:
            found += 1
            problems += entry.experiment.check(record, out)
    if found_only and not found:
        problems.append(f"{out}: no experiment's results there")
    return problems
