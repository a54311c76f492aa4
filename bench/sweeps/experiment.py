"""The failure sweeps behind the protocol (:mod:`bench.core.experiment`): near planes, wide
offsets, wavelengths, trimmed windows and photon noise, a section of ``results.json`` (reported by
:mod:`bench.paper`); with ``--scheduler`` their points run on a Dask cluster."""

from __future__ import annotations

from pathlib import Path

from bench.core.common import log
from bench.core.experiment import Context, check_section, section_of
from bench.sweeps.check import check_sweeps
from bench.sweeps.run import run_sweeps

NAME = "sweeps"


def run(ctx: Context) -> dict:
    if not ctx.scheduler:
        return run_sweeps(ctx.cfg, ctx.opencl())
    from distributed import Client

    with Client(ctx.scheduler, set_as_default=False) as client:
        log(f"sweeps on the Dask cluster at {ctx.scheduler} "
            f"({len(client.scheduler_info()['workers'])} workers)")
        return run_sweeps(ctx.cfg, ctx.opencl(), client=client, device_spec=ctx.device)


def report(record: dict, out: Path) -> None:
    """Nothing of its own: summary.md and the charts are the paper run's (:mod:`bench.paper`)."""


def check(record: dict, out: Path) -> list[str]:
    return check_section(check_sweeps, NAME, record, out)


def load(out: Path) -> dict | None:
    return section_of(out, NAME)
