"""``--check`` of the focusing runs (``results.json``'s ``focus``): a point reflector
off-centre found within ``FOCUS_TOLERANCE_VOXELS`` in x and y by every timing lens."""

from __future__ import annotations

from bench.core.config import FOCUS_TOLERANCE_VOXELS, lens_key, timing_lenses


def check_focus(results, problems) -> None:
    wall = results.get("meta", {}).get("wall", 0)
    focus = results.get("focus")
    if not focus:
        problems.append("focus section missing")
        return
    runs = {r["lens"]: r for r in focus.get("runs", [])}
    for lens in timing_lenses(wall):
        key = lens_key(lens, wall)
        r = runs.get(key)
        if r is None:
            problems.append(f"focus {key} missing")
            continue
        offsets = r.get("offset_voxels") or []
        for axis, value in zip("xyz", offsets):
            problems.finite(value, f"focus {key}.offset_voxels.{axis}")
        if len(offsets) != 3:
            problems.append(f"focus {key}.offset_voxels has {len(offsets)} values, expected 3")
        elif not all(isinstance(v, (int, float)) and v <= FOCUS_TOLERANCE_VOXELS
                     for v in offsets[:2]):
            problems.wrong(f"focus {key}: the point's peak is off by {offsets[0]!r}, "
                           f"{offsets[1]!r} voxels in x, y (at most {FOCUS_TOLERANCE_VOXELS:g})")
