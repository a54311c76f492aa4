"""What every experiment's ``check`` returns: :class:`Problems`, a list of one-line texts (wrong
results start with ``WRONG``, the docs' numbers with ``DOCS``, anything else is something
missing), and the check of a result file's provenance that every experiment shares."""

from __future__ import annotations

import math
import sys

WRONG = "wrong result: "
DOCS = "docs: "
PROVENANCE = ("commit", "clean", "versions", "device", "load_before", "load_after", "command")


class Problems(list):
    """The problems found, each a line of text; wrong results start with ``WRONG``."""

    def finite(self, value, where: str, nullable: bool = False) -> None:
        """A problem unless ``value`` is a finite number (or None, when ``nullable``)."""
        if value is None and nullable:
            return
        number = isinstance(value, (int, float)) and not isinstance(value, bool)
        if not number or not math.isfinite(value):
            self.append(f"{where}: {value!r} is not a finite number")

    def wrong(self, text: str) -> None:
        """A wrong result (the run finished, but its numbers say the library is wrong)."""
        self.append(WRONG + text)


def check_provenance(record, where: str, problems: list) -> None:
    """A result file's provenance (:mod:`bench.core.provenance`): every field there."""
    if not isinstance(record, dict):
        problems.append(f"{where}.provenance missing (the commit, versions, device and load)")
        return
    for field in PROVENANCE:
        if field not in record:
            problems.append(f"{where}.provenance.{field} missing")


def missing_files(out, names) -> list[str]:
    """``NAME missing`` for each of ``names`` that is not a file in the folder ``out``."""
    from pathlib import Path

    return [f"{name} missing" for name in names if not (Path(out) / name).is_file()]


def report(problems: list[str], where: str) -> int:
    """Print the problems (stderr) and a one-line verdict (stdout); the exit status."""
    for p in problems:
        print(p if p.startswith((WRONG, DOCS)) else f"incomplete: {p}", file=sys.stderr)
    wrong = sum(p.startswith(WRONG) for p in problems)
    print(f"{where}: " + ("complete and right" if not problems else
                          f"{len(problems)} problem(s), {wrong} wrong result(s)"))
    return 1 if problems else 0
