"""``command_time.md``: the command-time experiment's table (and, beside a "before" file of
the same experiment, the change), from its JSON."""

from __future__ import annotations

import json
from pathlib import Path

from bench.core import provenance
from bench.core.common import timing

KEYS = ("compile", "preparation", "phasor_field", "propagation", "outside_s")


def cell(value, digits: int = 2) -> str:
    return "–" if value is None else f"{value:.{digits}f}"


def faults(value) -> str:
    return "–" if value is None else f"{value:.0f}"


def table(record: dict) -> list[str]:
    """One row per scene: the whole command warm and empty, f-k, the ratios, the breakdown."""
    lines = ["| scene | storage | warm s | empty s | f-k s | warm / f-k | f-k command s | "
             "warm / f-k command | again s | again / f-k | empty / warm | start-up s | "
             "warm CPU s | warm faults | "
             + " | ".join(k.removesuffix("_s") + " s" for k in KEYS) + " |",
             "|" + "---|" * (14 + len(KEYS))]
    for s in record["scenes"]:
        b = s["breakdown"]
        lines.append(f"| {s['scene']} | {s['storage']} | {cell(s['warm_s'])} | "
                     f"{cell(s.get('empty_s'))} | {cell(s['fk_s'])} | {cell(s['warm_over_fk'])} | "
                     f"{cell(s.get('fk_command_s'))} | {cell(s.get('warm_over_fk_command'))} | "
                     f"{cell(s.get('again_s'))} | {cell(s.get('again_over_fk'))} | "
                     f"{cell(s.get('empty_over_warm'))} | {cell(s['startup_s'])} | "
                     f"{cell(s.get('warm_cpu_s'))} | {faults(s.get('warm_faults'))} | "
                     + " | ".join(cell(timing(b, k)) for k in KEYS) + " |")
    m = record["medians"]
    lines += ["", f"Median warm / f-k {cell(m['warm_over_fk'])} (largest "
                  f"{cell(m['warm_over_fk_max'])}); median warm / f-k as a whole command "
                  f"{cell(m.get('warm_over_fk_command'))}; median again in one process / f-k "
                  f"{cell(m.get('again_over_fk'))}; largest empty / warm "
                  f"{cell(m['empty_over_warm_max'])}."]
    known = record.get("known_shape")
    if known:
        shapes = {s["scene"]: s.get("fft_shape") for s in record["scenes"]}
        runs = "; ".join(f"{scene} {cell(seconds)} s (frame {shapes.get(scene)})"
                         for scene, seconds in known["first_run_s"].items())
        lines += ["", f"Each scene's first run after `{known['after']}` (frame "
                      f"{shapes.get(known['after'])}) filled the caches: {runs}."]
    imports = record.get("imports")
    if imports:
        lines += ["", "A fresh interpreter's `import scipy.fft` "
                      f"{cell(imports['scipy_fft_s'], 3)} s; the host FFT's load "
                      f"(`zpnlos_cl.host_fft.pocketfft()`) {cell(imports.get('host_fft_s'), 3)} s "
                      "(after NumPy and the package)."]
    return lines


def write_report(folder, name: str = "command_time") -> Path:
    """Write ``name.md`` in ``folder`` from ``name.json`` (and ``before.json`` when there)."""
    folder = Path(folder)
    record = json.loads((folder / f"{name}.json").read_text())
    lines = [f"# The whole command against f-k ({name})", "",
             f"Code `{(record.get('code_commit') or 'unknown')[:12]}`; flags "
             f"`{' '.join(record['flags']) or 'none (the plain command)'}`; "
             f"{record['repeats']} warm runs per scene.", "",
             *table(record), "", provenance.line(record.get("provenance"))]
    path = folder / f"{name}.md"
    path.write_text("\n".join(lines) + "\n")
    return path


if __name__ == "__main__":
    import sys

    print(write_report(sys.argv[1], *(sys.argv[2:3] or ["command_time"])))
