"""``--check`` of the command-time experiment: complete (every scene's numbers finite, the
report there, provenance recorded) and right (the ratios and medians are those the times give).
The targets are reported, not asserted: a verdict is what the numbers say."""

from __future__ import annotations

import json
import math
import statistics
from pathlib import Path

TARGETS = {"warm_over_fk": 1.0, "empty_over_warm_max": 3.0}


def finite(value) -> bool:
    return isinstance(value, (int, float)) and math.isfinite(value)


def check_command_time(record: dict) -> list[str]:
    """Problems with the record (empty: complete and right)."""
    problems = []
    scenes = record.get("scenes") or []
    if not scenes:
        return ["command-time: no scenes"]
    if not record.get("provenance"):
        problems.append("command-time: no provenance")
    for s in scenes:
        where = f"command-time {s.get('scene')}"
        for key in ("warm_s", "fk_s", "warm_over_fk", "startup_s"):
            if not finite(s.get(key)):
                problems.append(f"{where}: {key} {s.get(key)!r} is not a finite number")
        if finite(s.get("warm_s")) and finite(s.get("fk_s")) and \
                not math.isclose(s["warm_over_fk"], s["warm_s"] / s["fk_s"], rel_tol=1e-9):
            problems.append(f"{where}: warm_over_fk is not warm_s / fk_s")
        if "fk_command_s" in s and not (finite(s["fk_command_s"]) and math.isclose(
                s.get("warm_over_fk_command", math.nan), s["warm_s"] / s["fk_command_s"],
                rel_tol=1e-9)):
            problems.append(f"{where}: warm_over_fk_command is not warm_s / fk_command_s")
        if "again_s" in s:
            if not math.isclose(s["again_s"], statistics.median(s.get("again_runs_s") or
                                                                 [math.nan]), rel_tol=1e-9):
                problems.append(f"{where}: again_s is not the median of its runs")
            if not math.isclose(s.get("again_over_fk", math.nan), s["again_s"] / s["fk_s"],
                                rel_tol=1e-9):
                problems.append(f"{where}: again_over_fk is not again_s / fk_s")
        if "empty_s" in s and not math.isclose(s["empty_over_warm"], s["empty_s"] / s["warm_s"],
                                               rel_tol=1e-9):
            problems.append(f"{where}: empty_over_warm is not empty_s / warm_s")
        if finite(s.get("warm_s")) and not math.isclose(
                s["warm_s"], statistics.median(s.get("warm_runs_s") or [math.nan]), rel_tol=1e-9):
            problems.append(f"{where}: warm_s is not the median of its runs")
    ratios = [s.get("warm_over_fk") for s in scenes]
    if all(finite(r) for r in ratios) and not math.isclose(
            record["medians"]["warm_over_fk"], statistics.median(ratios), rel_tol=1e-9):
        problems.append("command-time: the median warm / f-k is not the scenes' median")
    return problems


def verdicts(record: dict) -> dict:
    """Each target and whether the numbers meet it."""
    m = record["medians"]
    return {key: {"target": bound, "value": m.get(key),
                  "met": m.get(key) is not None and m[key] <= bound}
            for key, bound in TARGETS.items()}


def main(folder: str, name: str = "command_time") -> int:
    record = json.loads((Path(folder) / f"{name}.json").read_text())
    problems = check_command_time(record)
    if not (Path(folder) / f"{name}.md").exists():
        problems.append(f"command-time: {name}.md missing")
    for line in problems:
        print(line)
    print(json.dumps(verdicts(record)))
    return 1 if problems else 0


if __name__ == "__main__":
    import sys

    raise SystemExit(main(*sys.argv[1:3]))
