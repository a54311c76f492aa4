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
  budget, and the volume equals the unbudgeted one to ``BACKEND_TOLERANCE``;
- the fast-defaults experiment (:mod:`.check_defaults`): a confocal pulse's default summed on
  the spectra (one inverse FFT per plane) within 1e-3 of its per-frequency sum, a laser point's
  pulse per frequency, the letter found at its depth by the default and by f-k migration;
- the trimmed-kernel experiment (``check_trimmings``): every trimming memory-matched to bZP's int8
  array, its untrimmed frame equal to the NumPy backend's reconstruction to
  ``BACKEND_TOLERANCE``, its ratios and finding those its raw numbers give, and, beside the
  accuracy runs, its bZP and centred-window errors theirs within ``TRIMMING_TOLERANCE``.

``check(results)`` works on the structure alone (tests feed it small, hand-made ones);
``check_results(folder)`` reads results.json and looks for the files too.
"""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

from bench.core.config import (BACKEND_TOLERANCE, FOCUS_TOLERANCE_VOXELS, STORAGES, TARGETS,
                     accuracy_lenses, lens_key, paper_window, predicted_bank_bytes, timing_lenses)
from bench.defaults.check import check_defaults
from bench.defaults.check import check_defaults_folder as defaults_folder_problems
from bench.trimmings.findings import derive_trimmings

WRONG = "wrong result: "
DOCS = "docs: "
# the trimmings' float64 bZP and centred-window focus errors against the accuracy runs' (OpenCL
# float32 volumes against the same complex128 reference), relative
TRIMMING_TOLERANCE = 1e-4
TRIMMING_KEYS = ("window", "first-spatial", "low-pass", "first-spectral", "first-shifted")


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
    """A result file's provenance (:mod:`bench.core.provenance`): every field there."""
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


def check_trimmings_against_accuracy(results, problems) -> None:
    """The trimmings' bZP and centred window (the paper's K) are the accuracy runs' ``bzp`` and
    ``trimmed-paper``: the same focus-plane errors within ``TRIMMING_TOLERANCE``."""
    table = {}
    for r in results.get("accuracy", []):
        for t in r.get("targets", []):
            table[(r["lens"], t["target"])] = t.get("raw_rmse")
    for t in results["trimmings"].get("targets", []):
        for ours, theirs in (("bzp", "bzp"), ("window", "trimmed-paper")):
            a, b = t.get("raw_rmse", {}).get(ours), table.get((theirs, t["target"]))
            if a is None or b is None:
                continue
            if not abs(a - b) <= TRIMMING_TOLERANCE * abs(b):
                problems.wrong(f"trimmings {t['target']}: {ours} raw RMSE {a:.6g}, the accuracy "
                               f"run's {theirs} {b:.6g} (more than {TRIMMING_TOLERANCE:g} apart)")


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
    if results.get("meta", {}).get("trimmings"):
        if not results.get("trimmings"):
            problems.append("trimmings section missing")
        else:
            check_trimmings(results["trimmings"], problems, results["meta"].get("scenes", []))
            check_trimmings_against_accuracy(results, problems)
    if results.get("meta", {}).get("defaults"):
        if not results.get("defaults"):
            problems.append("defaults section missing")
        else:
            check_defaults(results["defaults"], problems)
    if not isinstance(results.get("findings"), dict):
        problems.append("findings missing")
    elif results.get("accuracy") and "bzp_beats_trimmed_raw" not in results["findings"]:
        problems.append("findings.bzp_beats_trimmed_raw missing (Table 1 on the paper's metric)")
    return list(problems)


def check_results(out: Path) -> list[str]:
    """Problems with a results folder: ``check`` of its results.json, and its files."""
    from bench.setup_once.check import check_setup_once_folder

    path = Path(out) / "results.json"
    setup_once = check_setup_once_folder(Path(out))
    if not path.is_file() and (Path(out) / "setup_once.json").is_file():
        return setup_once
    if not path.is_file() and (Path(out) / "trimmings.json").is_file():
        return check_trimmings_folder(Path(out))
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
    if results.get("meta", {}).get("defaults"):
        for name in ("defaults.md", *results.get("defaults", {}).get("charts", [])):
            if not (Path(out) / name).is_file():
                problems.append(f"{name} missing")
    sized = Path(out) / "sized.json"
    if sized.is_file():
        check_provenance(json.loads(sized.read_text()).get("provenance"), "sized", problems)
    return problems + setup_once


def check_docs(root=None) -> list[str]:
    """The README's and docs/' numbers against their committed sources
    (:mod:`bench.core.docs_numbers`), each problem a line starting with ``DOCS``."""
    from bench.core import docs_numbers

    return [DOCS + p for p in docs_numbers.check_docs(*(() if root is None else (root,)))]


def check_defaults_folder(out: Path) -> list[str]:
    """Problems with a folder of the fast-defaults experiment alone (``--only-defaults``)."""
    problems = Problems()
    defaults_folder_problems(Path(out), problems)
    return list(problems)


def check_trimmings_folder(out: Path) -> list[str]:
    """Problems with a folder of the trimmed-kernel experiment alone (``--only-trimmings``)."""
    trimmings = json.loads((out / "trimmings.json").read_text())
    problems = Problems()
    check_provenance(trimmings.get("provenance"), "trimmings", problems)
    check_trimmings(trimmings, problems)
    for name in trimmings.get("charts", []) + ["trimmings.md"]:
        if not (out / name).is_file():
            problems.append(f"{name} missing")
    if not trimmings.get("charts"):
        problems.append("trimmings: no charts listed")
    return list(problems)


def report(problems, where: str) -> int:
    """Print the problems (stderr) and a one-line verdict (stdout); the exit status."""
    import sys

    for p in problems:
        print(p if p.startswith((WRONG, DOCS)) else f"incomplete: {p}", file=sys.stderr)
    wrong = sum(p.startswith(WRONG) for p in problems)
    print(f"{where}: " + ("complete and right" if not problems else
                          f"{len(problems)} problem(s), {wrong} wrong result(s)"))
    return 1 if problems else 0
