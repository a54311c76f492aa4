"""The fast-defaults experiment behind the protocol (:mod:`bench.core.experiment`): paper
size, or with ``--quick`` a 64² capture, 3 pulse planes and a 32² confocal capture of 21 planes
without tal; ``defaults.json`` (with its findings), ``defaults.md`` and its chart."""

from __future__ import annotations

from pathlib import Path

from bench.core.common import log
from bench.core.experiment import Context, read_record
from bench.core.problems import Problems
from bench.defaults.check import check_defaults_folder
from bench.defaults.report import write_defaults
from bench.defaults.run import run_defaults

FILE = "defaults.json"


def run(ctx: Context) -> dict:
    cfg = ctx.cfg
    sizes = dict(pulse_planes=3, confocal_wall=32, confocal_planes=21) if cfg.quick else {}
    return run_defaults(cfg.wall, cfg.planes, tal=not (ctx.no_tal or cfg.quick),
                        device=ctx.opencl(), **sizes)


def report(record: dict, out: Path) -> None:
    log(f"wrote {', '.join(write_defaults(record, out))} to {out}")


def check(record: dict, out: Path) -> list[str]:
    problems = Problems()
    check_defaults_folder(Path(out), problems)
    return list(problems)


def load(out: Path) -> dict | None:
    return read_record(Path(out) / FILE)
