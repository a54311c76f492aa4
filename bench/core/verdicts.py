"""The words a finding's verdict is given in, shared by every experiment's findings."""

from __future__ import annotations

HOLDS, PARTLY, FAILS = "holds", "holds only in part", "does not hold"
VERDICTS = (HOLDS, PARTLY, FAILS)
MET, NOT_MET = "met", "not met"


def share(wins: int, of: int) -> str | None:
    """The verdict of a claim that should hold in every case: all, none, or some."""
    if of == 0:
        return None
    return HOLDS if wins == of else FAILS if wins == 0 else PARTLY
