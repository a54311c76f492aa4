"""``--check``: is a results folder complete, and are its results right?

Complete: the run's provenance recorded (commit, clean tree, versions, device, load before and
after, command), every scene, lens, storage and backend present, every number finite, every
chart and summary.md written. Right (each a "wrong result" problem):

- every timing run's ``bank_bytes`` equals ``predicted_bank_bytes``, and that prediction is
  the formula of docs/conventions.md, "Memory" (``config.predicted_bank_bytes``) for the run's
  lens;
- for every lens × storage run on both backends, max |V_OpenCL − V_NumPy| / max V_NumPy is at most
  ``BACKEND_TOLERANCE`` (1e-4);
- a point reflector off-centre focuses within ``FOCUS_TOLERANCE_VOXELS`` (one voxel) in x and y
  with every timing lens;
- within a memory budget, the measured device peak is at most the plan and the plan at most the
  budget, and the volume equals the unbudgeted one to ``BACKEND_TOLERANCE``.

``check(results)`` works on the structure alone (tests feed it small, hand-made ones);
``check_results(folder)`` reads results.json and looks for the files too.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from .config import (BACKEND_TOLERANCE, FOCUS_TOLERANCE_VOXELS, STORAGES, TARGETS,
                     accuracy_lenses, lens_key, predicted_bank_bytes, timing_lenses)

WRONG = "wrong result: "
DOCS = "docs: "


class Problems(list):
    """The problems found, each a line of text; wrong results start with ``WRONG``."""

    def finite(self, value, where, nullable=False):
        if value is None and nullable:
            return
        if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
            self.append(f"{where}: {value!r} is not a finite number")

    def wrong(self, text):
        self.append(WRONG + text)


PROVENANCE = ("commit", "clean", "versions", "device", "load_before", "load_after", "command")


def check_provenance(record, where: str, problems) -> None:
    """A result file's provenance (:mod:`bench.provenance`): every field there."""
    if not isinstance(record, dict):
        problems.append(f"{where}.provenance missing (the commit, versions, device and load)")
        return
    for field in PROVENANCE:
        if field not in record:
            problems.append(f"{where}.provenance.{field} missing")


def check_meta(results, problems) -> None:
    check_provenance(results.get("provenance"), "results", problems)
    meta = results.get("meta", {})
    for field in ("device", "versions", "wall", "planes", "scenes", "backends", "date"):
        if field not in meta:
            problems.append(f"meta.{field} missing")
    for lib in ("numpy", "pyopencl", "reikna", "python", "zpnlos_cl"):
        if not meta.get("versions", {}).get(lib):
            problems.append(f"meta.versions.{lib} missing")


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
            problems.finite(r.get("volume_psnr"), where + ".volume_psnr", nullable=r.get("reference"))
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


def check_timing(results, problems) -> None:
    meta = results.get("meta", {})
    wall, planes = meta.get("wall", 0), meta.get("planes", 0)
    timing = results.get("timing")
    if timing is None:
        problems.append("timing section missing")
        return
    backends = meta.get("backends", [])
    agreement = {(r["lens"], r["storage"]): r for r in timing.get("backend_agreement", [])}
    for lens in timing_lenses(wall):
        key = lens_key(lens, wall)
        for storage in STORAGES:
            for backend in backends:
                rec = [r for r in timing["runs"] if r["lens"] == key and r["storage"] == storage
                       and r["backend"] == backend]
                where = f"timing {key}/{storage}/{backend}"
                if len(rec) != 1:
                    problems.append(f"{where}: {len(rec)} records")
                    continue
                r = rec[0]
                for name in ("bank_bytes", "predicted_bank_bytes", "allocated_bytes",
                             "generation_s", "propagation_s", "total_s", "agreement_rmse"):
                    problems.finite(r.get(name), f"{where}.{name}")
                if not r.get("device"):
                    problems.append(f"{where}.device missing")
                if backend == "opencl" and storage == "fly":
                    problems.finite(r.get("fft_floor_s"), f"{where}.fft_floor_s")
                    problems.finite(r.get("floor_ratio"), f"{where}.floor_ratio")
                if r.get("bank_bytes") != r.get("predicted_bank_bytes"):
                    problems.wrong(f"{where}: bank of {r.get('bank_bytes')} bytes, predicted "
                                   f"{r.get('predicted_bank_bytes')}")
                formula = predicted_bank_bytes(lens, storage, wall, planes,
                                               r.get("fft_shape") or (0, 0))
                if r.get("predicted_bank_bytes") != formula:
                    problems.wrong(f"{where}: recorded prediction {r.get('predicted_bank_bytes')} "
                                   f"is not the documented formula ({formula})")
            if {"opencl", "numpy"} <= set(backends):
                pair = agreement.get((key, storage))
                where = f"timing {key}/{storage}: OpenCL against NumPy"
                if pair is None:
                    problems.append(f"{where} missing (timing.backend_agreement)")
                elif not (isinstance(pair.get("relative"), (int, float))
                          and pair["relative"] <= BACKEND_TOLERANCE):
                    problems.wrong(f"{where}: max difference {pair.get('relative')!r} of the "
                                   f"maximum, above {BACKEND_TOLERANCE:g}")
    for r in timing.get("fly_floor_repeats", []):
        problems.finite(r.get("ratio"), "fly_floor_repeats.ratio")
    if not timing.get("fly_floor_repeats"):
        problems.append("timing.fly_floor_repeats empty")
    if not timing.get("bank_generation"):
        problems.append("timing.bank_generation empty")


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


def check_sweeps(results, problems) -> None:
    sweeps = results.get("sweeps")
    if not results.get("meta", {}).get("sweeps"):
        return
    if not sweeps:
        problems.append("sweeps section missing")
        return
    needed = {"near": ("rmse", "artifact", "gt_corr"), "offset": ("rmse", "artifact"),
              "wavelength": ("rmse",), "trimmed": ("rmse", "gt_corr"),
              "photons": ("rmse", "gt_corr")}
    for name, fields in needed.items():
        rows = sweeps.get(name, [])
        if not rows:
            problems.append(f"sweeps.{name} empty")
        for r in rows:
            for f in fields:
                if f in r or f == "rmse":
                    problems.finite(r.get(f), f"sweeps.{name}.{r['sweep']}.{r['param']}."
                                    f"{r['lens']}.{f}", nullable=(f != "rmse"))


def check_budget(results, problems) -> None:
    """Within a budget, the measured device peak never exceeds it (nor the plan), and the volume
    equals the unbudgeted one."""
    budget = results.get("budget")
    if budget is None:
        return
    if {r.get("case") for r in budget.get("runs", [])} != {"single", "pulse", "file"}:
        problems.append("budget: the single, pulse and file cases are not all there")
    for r in budget.get("runs", []):
        where = f"budget {r.get('case')}/{r.get('lens')}"
        for name in ("allocated_bytes", "planned_bytes", "budget_bytes", "budget_s", "free_s",
                     "max_difference"):
            problems.finite(r.get(name), f"{where}.{name}")
        if not (r.get("allocated_bytes", 0) <= r.get("planned_bytes", 0) <= r.get("budget_bytes", 0)):
            problems.wrong(f"{where}: allocated {r.get('allocated_bytes')} B, planned "
                           f"{r.get('planned_bytes')} B, budget {r.get('budget_bytes')} B")
        if not r.get("max_difference", 1.0) <= BACKEND_TOLERANCE:
            problems.wrong(f"{where}: the budgeted volume differs from the unbudgeted one by "
                           f"{r.get('max_difference')} of its maximum (> {BACKEND_TOLERANCE})")


def check(results) -> list[str]:
    """Problems with a results structure (empty: complete and right)."""
    problems = Problems()
    check_meta(results, problems)
    check_accuracy(results, problems)
    if results.get("meta", {}).get("backends"):
        check_timing(results, problems)
    elif "timing" in results:
        problems.append("timing present but meta.backends empty")
    check_focus(results, problems)
    check_sweeps(results, problems)
    check_budget(results, problems)
    if not isinstance(results.get("findings"), dict):
        problems.append("findings missing")
    elif results.get("accuracy") and "bzp_beats_trimmed_raw" not in results["findings"]:
        problems.append("findings.bzp_beats_trimmed_raw missing (Table 1 on the paper's metric)")
    return list(problems)


def check_results(out: Path) -> list[str]:
    """Problems with a results folder: ``check`` of its results.json, and its files."""
    path = Path(out) / "results.json"
    if not path.is_file():
        return [f"{path} is missing"]
    results = json.loads(path.read_text())
    problems = check(results)
    for name in results.get("charts", []):
        if not (Path(out) / name).is_file():
            problems.append(f"chart {name} missing")
    if not results.get("charts"):
        problems.append("no charts listed")
    if not (Path(out) / "summary.md").is_file():
        problems.append("summary.md missing")
    sized = Path(out) / "sized.json"
    if sized.is_file():
        check_provenance(json.loads(sized.read_text()).get("provenance"), "sized", problems)
    return problems


def check_docs(root=None) -> list[str]:
    """The README's and docs/' numbers against their committed sources
    (:mod:`bench.docs_numbers`), each problem a line starting with ``DOCS``."""
    from . import docs_numbers

    return [DOCS + p for p in docs_numbers.check_docs(*(() if root is None else (root,)))]


def report(problems, where: str) -> int:
    """Print the problems (stderr) and a one-line verdict (stdout); the exit status."""
    import sys

    for p in problems:
        print(p if p.startswith((WRONG, DOCS)) else f"incomplete: {p}", file=sys.stderr)
    wrong = sum(p.startswith(WRONG) for p in problems)
    print(f"{where}: " + ("complete and right" if not problems else
                          f"{len(problems)} problem(s), {wrong} wrong result(s)"))
    return 1 if problems else 0
