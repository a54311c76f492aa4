"""The sized-model experiment behind the protocol (:mod:`bench.core.experiment`): regions,
``auto`` sampling, sized frequencies and tal.pf_dev at the run's wall and planes; ``sized.json``,
``sized.md`` and ``sized_speed_accuracy.png``."""

from __future__ import annotations

from pathlib import Path

from bench.core.common import log
from bench.core.experiment import Context, read_record
from bench.core.problems import Problems, check_provenance, missing_files
from bench.sized.report import write_sized
from bench.sized.run import run_sized

FILE = "sized.json"


def run(ctx: Context) -> dict:
    return run_sized(ctx.cfg.wall, ctx.cfg.planes, tal=not ctx.no_tal, device=ctx.opencl())


def report(record: dict, out: Path) -> None:
    log(f"wrote {', '.join(write_sized(record, out))} to {out}")


def check(record: dict, out: Path) -> list[str]:
    problems = Problems()
    check_provenance(record.get("provenance"), "sized", problems)
    return problems + missing_files(out, ("sized.md", "sized_speed_accuracy.png"))


def load(out: Path) -> dict | None:
    return read_record(Path(out) / FILE)
