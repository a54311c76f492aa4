"""``--check`` of the accuracy runs (Table 1, ``results.json``'s ``accuracy`` and
``raw_reference``): every scene × lens there once, every number finite, every target."""

from __future__ import annotations

from bench.core.config import TARGETS, accuracy_lenses, lens_key


def check_accuracy(results, problems) -> None:
    meta = results.get("meta", {})
    wall = meta.get("wall", 0)
    acc = results.get("accuracy", [])
    for scene in meta.get("scenes", []):
        if scene not in results.get("raw_reference", {}):
            problems.append(f"raw_reference.{scene} missing (the paper's metric needs it)")
        for lens in accuracy_lenses(wall):
            key = lens_key(lens, wall)
            rec = [r for r in acc if r["scene"] == scene and r["lens"] == key]
            where = f"accuracy {scene}/{key}"
            if len(rec) != 1:
                problems.append(f"{where}: {len(rec)} records")
                continue
            r = rec[0]
            problems.finite(r.get("volume_rmse"), where + ".volume_rmse")
            problems.finite(r.get("raw_volume_rmse"), where + ".raw_volume_rmse")
            problems.finite(r.get("volume_psnr"), where + ".volume_psnr",
                            nullable=r.get("reference"))
            if len(r.get("plane_rmse", [])) != meta.get("planes"):
                problems.append(f"{where}.plane_rmse has {len(r.get('plane_rmse', []))} values")
            for v in r.get("plane_rmse", []):
                problems.finite(v, where + ".plane_rmse")
            want = [c for c, s, _ in TARGETS if s == scene]
            got = [t["target"] for t in r.get("targets", [])]
            if got != want:
                problems.append(f"{where}: targets {got}, expected {want}")
            for t in r.get("targets", []):
                for name in ("rmse", "raw_rmse", "gt_corr"):
                    problems.finite(t.get(name), f"{where}.{t['target']}.{name}")
                problems.finite(t.get("psnr"), f"{where}.{t['target']}.psnr",
                                nullable=r.get("reference"))
            for name in ("phasor_field", "generation", "propagation", "total"):
                problems.finite(r.get("timings_s", {}).get(name), f"{where}.timings_s.{name}")
