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

import json
from pathlib import Path

from bench.accuracy.check import check_accuracy
from bench.budget.check import check_budget
from bench.core.problems import (DOCS, PROVENANCE, WRONG, Problems,  # noqa: F401 (the checks' API)
                                 check_provenance, report)
from bench.defaults.check import check_defaults
from bench.focus.check import check_focus
from bench.sweeps.check import check_sweeps
from bench.timing.check import check_timing
from bench.trimmings.check import TRIMMING_KEYS, check_trimmings  # noqa: F401

# the trimmings' float64 bZP and centred-window focus errors against the accuracy runs' (OpenCL
# float32 volumes against the same complex128 reference), relative
TRIMMING_TOLERANCE = 1e-4


def check_meta(results, problems) -> None:
    check_provenance(results.get("provenance"), "results", problems)
    meta = results.get("meta", {})
    for field in ("device", "versions", "wall", "planes", "scenes", "backends", "date"):
        if field not in meta:
            problems.append(f"meta.{field} missing")
    for lib in ("numpy", "pyopencl", "reikna", "python", "zpnlos_cl"):
        if not meta.get("versions", {}).get(lib):
            problems.append(f"meta.versions.{lib} missing")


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


def check_paper(results) -> list[str]:
    """Problems of the paper run's own part of a results structure: its provenance and meta,
    every section its meta promises there, the trimmings against the accuracy runs, the
    findings (each section's own numbers are its experiment's ``check``)."""
    problems = Problems()
    check_meta(results, problems)
    meta = results.get("meta", {})
    if not meta.get("backends") and "timing" in results:
        problems.append("timing present but meta.backends empty")
    for name, promised in (("timing", meta.get("backends")), ("focus", meta.get("focus", True)),
                           ("sweeps", meta.get("sweeps")), ("trimmings", meta.get("trimmings")),
                           ("defaults", meta.get("defaults"))):
        if promised and not results.get(name):
            problems.append(f"{name} section missing")
    if meta.get("trimmings") and results.get("trimmings"):
        check_trimmings_against_accuracy(results, problems)
    if not isinstance(results.get("findings"), dict):
        problems.append("findings missing")
    elif results.get("accuracy") and "bzp_beats_trimmed_raw" not in results["findings"]:
        problems.append("findings.bzp_beats_trimmed_raw missing (Table 1 on the paper's metric)")
    return list(problems)


def check_sections(results) -> list[str]:
    """Problems of each section of a results structure, by its experiment's check."""
    problems = Problems()
    check_accuracy(results, problems)
    if results.get("meta", {}).get("backends") and results.get("timing"):
        check_timing(results, problems)
    if results.get("focus"):
        check_focus(results, problems)
    if results.get("sweeps"):
        check_sweeps(results, problems)
    check_budget(results, problems)
    meta = results.get("meta", {})
    if meta.get("trimmings") and results.get("trimmings"):
        check_trimmings(results["trimmings"], problems, meta.get("scenes", []))
    if meta.get("defaults") and results.get("defaults"):
        check_defaults(results["defaults"], problems)
    return list(problems)


def check(results) -> list[str]:
    """Problems with a results structure (empty: complete and right)."""
    return check_paper(results) + check_sections(results)


def check_files(results, out: Path) -> list[str]:
    """The files results.json names (charts, summary.md, defaults.md) in the folder ``out``."""
    problems = [f"chart {name} missing" for name in results.get("charts", [])
                if not (Path(out) / name).is_file()]
    if not results.get("charts"):
        problems.append("no charts listed")
    if not (Path(out) / "summary.md").is_file():
        problems.append("summary.md missing")
    if results.get("meta", {}).get("defaults"):
        for name in ("defaults.md", *results.get("defaults", {}).get("charts", [])):
            if not (Path(out) / name).is_file():
                problems.append(f"{name} missing")
    return problems


def check_results(out: Path) -> list[str]:
    """Problems with a results folder's results.json: ``check`` of it, and its files."""
    path = Path(out) / "results.json"
    if not path.is_file():
        return [f"{path} is missing"]
    results = json.loads(path.read_text())
    return check(results) + check_files(results, out)


def check_docs(root=None) -> list[str]:
    """The README's and docs/' numbers against their committed sources
    (:mod:`bench.core.docs_numbers`), each problem a line starting with ``DOCS``."""
    from bench.core import docs_numbers

    return [DOCS + p for p in docs_numbers.check_docs(*(() if root is None else (root,)))]
