"""Is a real-captures record complete and right? Each problem is one line: ``incomplete: …``
(something the plan says must be there is missing) or ``wrong result: …`` (a number that does
not follow from the run: an NCC its front views do not give, findings its numbers do not give,
a reconstruction that failed)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from . import compare
from .findings import derive

TOLERANCE = 1e-4  # an NCC recomputed from the stored float32 front views


def _views(out: Path) -> dict | None:
    path = Path(out) / "front_views.npz"
    if not path.exists():
        return None
    with np.load(path) as npz:
        return {k: npz[k] for k in npz.files}


def _check_capture(capture: dict, lenses: list[str], views: dict | None, problems: list[str]):
    name = capture["name"]
    for method in ("fk", "lct"):
        if not capture.get(method, {}).get("time_s", 0) > 0:
            problems.append(f"incomplete: {name}: no {method} time")
    if capture.get("reader"):
        if capture.get("lenses"):
            problems.append(f"wrong result: {name}: has no reader yet has lens runs")
        return
    rows = {r["lens"]: r for r in capture.get("lenses", [])}
    for lens in lenses:
        row = rows.get(lens)
        if row is None or "warm" not in row:
            problems.append(f"incomplete: {name}: no warm run of {lens}")
            continue
        if row["warm"].get("returncode") != 0:
            problems.append(f"wrong result: {name}: {lens} failed: {row['warm'].get('error')}")
            continue
        memory = row["warm"].get("report", {}).get("allocated_bytes")
        if not isinstance(memory, int) or memory <= 0:
            problems.append(f"incomplete: {name}: {lens} reports no device memory")
        ncc = row.get("vs_fk", {}).get("ncc")
        if ncc is None or not -1 <= ncc <= 1:
            problems.append(f"wrong result: {name}: {lens} NCC with f-k is {ncc}")
        elif views is not None:
            try:
                again = compare.ncc(views[f"{name}/{lens}/front"], views[f"{name}/fk/front"])
            except KeyError:
                problems.append(f"incomplete: {name}: no front view of {lens} or f-k kept")
                continue
            if not math.isclose(again, ncc, abs_tol=TOLERANCE):
                problems.append(f"wrong result: {name}: {lens} NCC with f-k recorded {ncc:.4f}, "
                                f"its front views give {again:.4f}")


def check(record: dict, out) -> list[str]:
    """The problems of ``record`` (module notes), whose files are in ``out`` (the front views,
    the report and its figures)."""
    problems: list[str] = []
    out = Path(out)
    views = _views(out)
    if views is None:
        problems.append("incomplete: no front_views.npz beside the record")
    names = [c["name"] for c in record.get("captures", [])]
    missing = [n for n in record.get("selected", []) if n not in names]
    if missing:
        problems.append(f"incomplete: no record of {', '.join(missing)}")
    if not record.get("quick") and not record.get("only"):
        absent = [n for n in record.get("table", []) if n not in names]
        if absent:
            problems.append(f"incomplete: the full run left out {', '.join(absent)}")
    for capture in record.get("captures", []):
        _check_capture(capture, record.get("lenses", []), views, problems)
    stored = record.get("findings")
    fresh = derive({k: v for k, v in record.items()
                    if k not in ("findings", "provenance", "findings_from")})
    if json.loads(json.dumps(stored)) != json.loads(json.dumps(fresh)):
        problems.append("wrong result: the findings do not follow from the record's numbers")
    for name in ("real_captures.md", "real_captures.png"):
        if not (out / name).exists():
            problems.append(f"incomplete: no {name}")
    return problems
