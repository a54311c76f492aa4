"""``--check`` of the fast-defaults experiment (``experiments/defaults.py``): complete — every
section, mode and number, the chart and defaults.md — and right:

- a confocal pulse's default sums on the spectra: one inverse FFT per plane, its per-frequency
  twin one per plane and frequency, and the two volumes within CONFOCAL_RMSE_GOAL (whole volume,
  max-normalised);
- a laser point's pulse is summed per frequency in every mode (one inverse FFT per plane and
  frequency);
- the exact model is its own reference (focus RMSE 0), and the default and both f-k runs find
  the letter at its depth (the brightest voxel within DEPTH_TOLERANCE_M of it);
- the stored findings are the ones the results give (:func:`.findings_defaults.derive_defaults`).
"""

from __future__ import annotations

import json
from pathlib import Path

from bench.core.common import clean
from bench.core.problems import check_provenance
from bench.defaults.findings import CONFOCAL_RMSE_GOAL, derive_defaults
from bench.defaults.report import CHART

DEPTH_TOLERANCE_M = 0.05
LETTER_DEPTH_M = 1.0
SECTIONS = ("fft", "pulse", "confocal", "single")


def check_runs(section: str, runs: list[dict], problems) -> None:
    if not runs:
        problems.append(f"defaults.{section}: no runs")
    for r in runs:
        where = f"defaults.{section} {r.get('name')}"
        for key in ("propagation_per_plane_s", "focus_rmse", "inverse_ffts_per_plane"):
            problems.finite(r.get(key), f"{where} {key}")
        problems.finite(r.get("timings_s", {}).get("total"), f"{where} total")


def check_sums(defaults: dict, problems) -> None:
    """The pulse sums: spectral for the confocal default, per frequency for a laser point."""
    for r in defaults["pulse"]["runs"]:
        if r["pulse_sum"] != "per-frequency" or r["inverse_ffts_per_plane"] != r["frequencies"]:
            problems.wrong(f"defaults.pulse {r['name']}: a laser point's pulse summed "
                           f"{r['pulse_sum']} with {r['inverse_ffts_per_plane']} inverse FFTs "
                           f"per plane for {r['frequencies']} frequencies")
    runs = {r["name"]: r for r in defaults["confocal"]["runs"]}
    default, twin = runs.get("default"), runs.get("default, per-frequency")
    if default is None or twin is None:
        problems.append("defaults.confocal: the default or its per-frequency run is missing")
        return
    if default["pulse_sum"] != "spectral" or default["inverse_ffts_per_plane"] != 1:
        problems.wrong(f"defaults.confocal default: {default['pulse_sum']} sum with "
                       f"{default['inverse_ffts_per_plane']} inverse FFTs per plane (want "
                       "spectral, 1)")
    if twin["inverse_ffts_per_plane"] != twin["frequencies"]:
        problems.wrong(f"defaults.confocal per-frequency: {twin['inverse_ffts_per_plane']} "
                       f"inverse FFTs per plane for {twin['frequencies']} frequencies")
    for r in runs.values():
        error = r.get("volume_rmse_vs_per_frequency")
        if error is not None and not error <= CONFOCAL_RMSE_GOAL:
            problems.wrong(f"defaults.confocal {r['name']}: the spectral sum is {error:.2e} from "
                           f"its per-frequency sum (more than {CONFOCAL_RMSE_GOAL:g})")


def check_focus(defaults: dict, problems) -> None:
    """The exact model is its own reference; the default and the f-k runs find the letter."""
    for section in ("pulse", "confocal", "single"):
        first = defaults[section]["runs"][0]
        if first["focus_rmse"] != 0:
            problems.wrong(f"defaults.{section} {first['name']}: focus RMSE {first['focus_rmse']}"
                           " against itself")
    confocal = defaults["confocal"]
    found = [r for r in confocal["runs"] if r["name"] == "default"]
    found += [p for p in confocal.get("peers", []) if "peak_depth_m" in p]
    for r in found:
        if abs(r["peak_depth_m"] - LETTER_DEPTH_M) > DEPTH_TOLERANCE_M:
            problems.wrong(f"defaults.confocal {r['name']}: brightest voxel at "
                           f"{r['peak_depth_m']:.3f} m, the letter is at {LETTER_DEPTH_M} m")


def check_defaults(defaults: dict, problems) -> None:
    """Problems of the experiment's results structure (``defaults.json``)."""
    check_provenance(defaults.get("provenance"), "defaults", problems)
    missing = [s for s in SECTIONS if s not in defaults]
    if missing:
        problems.append(f"defaults: sections missing: {', '.join(missing)}")
        return
    for section in ("pulse", "confocal", "single"):
        check_runs(section, defaults[section].get("runs", []), problems)
    for name, ms in defaults["fft"].get("ms_per_frame", {}).items():
        problems.finite(ms, f"defaults.fft {name}")
    check_sums(defaults, problems)
    check_focus(defaults, problems)
    stored = defaults.get("findings")
    if stored is None:
        problems.append("defaults: findings missing")
    elif canonical(stored) != canonical(clean(derive_defaults(defaults))):
        problems.wrong("defaults: the stored findings are not the ones its results give")


def canonical(value) -> str:
    return json.dumps(value, sort_keys=True)


def check_defaults_folder(out: Path, problems) -> None:
    """Problems of a folder holding defaults.json, defaults.md and the chart."""
    path = Path(out) / "defaults.json"
    if not path.is_file():
        problems.append(f"{path} is missing")
        return
    check_defaults(json.loads(path.read_text()), problems)
    for name in ("defaults.md", CHART):
        if not (Path(out) / name).is_file():
            problems.append(f"{name} missing")
