"""The accuracy experiment (the paper's Table 1) behind the protocol
(:mod:`bench.core.experiment`): every lens on every scene; its record is ``results.json``'s
``accuracy`` (as ``runs``) and ``raw_reference``, with the focus images for Fig. 2 in memory."""

from __future__ import annotations

from pathlib import Path

from bench.accuracy.check import check_accuracy
from bench.accuracy.run import run_accuracy
from bench.core.experiment import Context, results_file
from bench.core.problems import Problems


def run(ctx: Context) -> dict:
    runs, images, raw_reference = run_accuracy(ctx.cfg, ctx.opencl(), ctx.captures())
    return {"runs": runs, "raw_reference": raw_reference, "_images": images}


def report(record: dict, out: Path) -> None:
    """Nothing of its own: Table 1, summary.md and Fig. 2 are the paper run's
    (:mod:`bench.paper`)."""


def check(record: dict, out: Path) -> list[str]:
    problems = Problems()
    check_accuracy({"meta": results_file(out).get("meta", {}), "accuracy": record.get("runs", []),
                    "raw_reference": record.get("raw_reference", {})}, problems)
    return list(problems)


def load(out: Path) -> dict | None:
    results = results_file(out)
    if "accuracy" not in results:
        return None
    return {"runs": results["accuracy"], "raw_reference": results.get("raw_reference", {})}
