"""``--check`` of the trimmed-kernel experiment (``trimmings.json``): every trimming
memory-matched to bZP's int8 array, its untrimmed frame equal to the NumPy backend's
reconstruction to ``BACKEND_TOLERANCE``, its ratios and finding those its raw numbers give."""

from __future__ import annotations

import copy
import math

from bench.core.config import BACKEND_TOLERANCE, TARGETS, paper_window
from bench.trimmings.findings import derive_trimmings

TRIMMING_KEYS = ("window", "first-spatial", "low-pass", "first-spectral", "first-shifted")


def check_trimmings_memory(meta, problems) -> None:
    """Every trimming keeps the bytes of bZP's int8 2N × 2N array: K² complex128 values, K = N/2
    (the centred window the trimmed lens's odd K)."""
    wall = meta.get("wall", 0)
    frame = 2 * wall
    side = math.isqrt(frame * frame // 16)
    expected = {"frame": frame, "side": side, "window": paper_window(wall) if wall else None,
                "kernel_bytes": frame * frame, "trimmed_bytes": 16 * side * side}
    for name, value in expected.items():
        if meta.get(name) != value:
            problems.wrong(f"trimmings meta.{name} is {meta.get(name)!r}, expected {value!r} "
                           f"(memory-matched to bZP's int8 {frame}² array)")


def check_trimmings(trimmings, problems, scenes=None) -> None:
    """The trimmed-kernel experiment: complete (every target of its scenes, every trimming) and
    right (memory-matched, the library's propagation, ratios and finding from its raw numbers)."""
    meta = trimmings.get("meta", {})
    check_trimmings_memory(meta, problems)
    scenes = meta.get("scenes", []) if scenes is None else scenes
    if [t.get("key") for t in trimmings.get("trimmings", [])] != list(TRIMMING_KEYS):
        problems.append(f"trimmings: the trimmings are not {', '.join(TRIMMING_KEYS)}")
    targets = {t["target"]: t for t in trimmings.get("targets", [])}
    for column, scene, _ in TARGETS:
        if scene in scenes and column not in targets:
            problems.append(f"trimmings: target {column} missing")
    for column, t in targets.items():
        for key in ("bzp",) + TRIMMING_KEYS:
            problems.finite(t.get("raw_rmse", {}).get(key), f"trimmings {column}.raw_rmse.{key}")
            problems.finite(t.get("correlation", {}).get(key),
                            f"trimmings {column}.correlation.{key}")
        problems.finite(t.get("reference_rms"), f"trimmings {column}.reference_rms")
    for scene in scenes:
        agreement = trimmings.get("library_agreement", {}).get(scene)
        if agreement is None:
            problems.append(f"trimmings: library_agreement.{scene} missing")
            continue
        for lens, value in agreement.items():
            if not (isinstance(value, (int, float)) and value <= BACKEND_TOLERANCE):
                problems.wrong(f"trimmings {scene}: the untrimmed {lens} frame differs from the "
                               f"NumPy backend's reconstruction by {value!r} of its maximum "
                               f"(> {BACKEND_TOLERANCE:g})")
    if "table1_trimming" not in trimmings.get("findings", {}):
        problems.append("trimmings: findings.table1_trimming missing")
        return
    fresh = copy.deepcopy(trimmings)
    try:
        derive_trimmings(fresh)
    except (KeyError, TypeError, ValueError, ZeroDivisionError) as error:
        problems.append(f"trimmings: the finding cannot be derived from the numbers ({error!r})")
        return
    if not close(fresh["derived"]["ratios"], trimmings.get("derived", {}).get("ratios")):
        problems.wrong("trimmings: the recorded ratios to bZP are not the raw RMSEs' ratios")
    old, new = trimmings["findings"]["table1_trimming"], fresh["findings"]["table1_trimming"]
    for field in ("verdict", "explanation", "closest", "reproducing", "beyond_no_focus"):
        if old.get(field) != new.get(field):
            problems.wrong(f"trimmings: finding {field} is {old.get(field)!r}, but the numbers "
                           f"give {new.get(field)!r}")


def close(a, b, rel: float = 1e-9) -> bool:
    """Whether two nested dicts of numbers have the same keys and values within ``rel``."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(close(a[k], b[k], rel) for k in a)
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return math.isclose(a, b, rel_tol=rel, abs_tol=1e-300)
    return False
