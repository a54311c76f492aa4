"""``--check`` of the set-up-once experiment (``setup_once.json``): complete (every size × lens
× storage, every number finite, the chart and the report there) and right: each stream's
volumes equal the one-shot reconstruction's to ``EQUAL_TOLERANCE`` of the maximum, the first
capture carries the set-up (it takes longer than the set-up alone), the recorded crossovers are
those the times give, and the targets' verdicts follow their numbers."""

from __future__ import annotations

import math

from zpnlos_cl import Lens
from zpnlos_cl.physics.storage import storages_for

from bench.core.problems import Problems
from bench.setup_once.run import crossover, label, targets

EQUAL_TOLERANCE = 1e-5
FILES = ("setup_once.json", "setup_once.md", "setup_once_per_capture.png")


def check_setup_once(results: dict) -> list[str]:
    """Problems with the experiment's results structure (empty: complete and right)."""
    problems = Problems()
    runs, meta = results.get("runs", []), results.get("meta", {})
    sizes, lenses = meta.get("sizes", []), meta.get("lenses", [])
    if not runs or not sizes or not lenses:
        return ["setup-once: no runs, sizes or lenses"]
    for size in sizes:
        for lens in lenses:
            for storage in storages_for(Lens(lens["lens"], bits=lens.get("bits"))):
                if not any((r["size"], r["lens"], r["storage"]) == (size, label(lens), storage)
                           for r in runs):
                    problems.append(f"setup-once: {size}² {label(lens)} {storage} missing")
    for r in runs:
        where = f"setup-once {r['size']}² {r['lens']} {r['storage']}"
        for key in ("first_s", "per_capture_s", "frames_per_s", "equal", "setup_s"):
            value = r.get(key)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                problems.append(f"{where}: {key} {value!r} is not a finite number")
        if not r.get("equal", 1.0) <= EQUAL_TOLERANCE:
            problems.wrong(f"{where}: the stream's volume differs from the "
                            f"one-shot one by {r.get('equal')!r} of its maximum")
        if not r.get("first_s", 0) >= r.get("setup_s", 0):
            problems.wrong(f"{where}: the first capture took less than its set-up")
        fly = next((f for f in runs if (f["size"], f["lens"], f["storage"]) ==
                    (r["size"], r["lens"], "fly")), None)
        if fly is not None and r["storage"] != "fly":
            expected = crossover(r["first_s"], r["per_capture_s"], fly["first_s"],
                                 fly["per_capture_s"])
            if r.get("overtakes_fly_after") != expected:
                problems.wrong(f"{where}: overtakes fly after "
                                f"{r.get('overtakes_fly_after')!r}, the times give {expected!r}")
    if results.get("targets") != targets(runs, results.get("baselines", [])):
        problems.wrong("setup-once: the targets are not those the runs give")
    return problems
