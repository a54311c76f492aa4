"""The benchmark: the paper's Table 1 reproduced, speed against accuracy charted, and where each
lens fails.

    python bench/run.py                  # paper size: 256² wall, 256 planes (about 40 minutes)
    python bench/run.py --quick          # 64² wall, 64 planes, small sweeps (a few minutes)
    python bench/run.py --quick --check  # ... then verify every result: complete and right
    python bench/run.py --only timing,budget -o DIR  # some experiments (into DIR's results.json)
    python bench/run.py --skip sweeps,setup_once     # all but some
    python bench/run.py --only paper -o DIR          # redo summary.md, findings and charts
    python bench/run.py --check-only -o DIR          # only verify an earlier run's results
    python bench/run.py --check-docs                 # only verify the docs' numbers
    python bench/run.py --scheduler tcp://head:8786  # the failure sweeps' points on Dask
    zpnlos bench [same options]

The experiments, each a folder of ``bench/`` behind one protocol (``run(ctx) → record``,
``report(record, out)``, ``check(record, out) → problems``), are listed in ``bench/registry.py``;
docs/benchmark.md says what each measures, docs/benchmark-experiments.md how to add one. Outputs
in ``-o/--out`` (default ``bench/results/<date>-<host>/``, ``bench/results/quick/`` with --quick).
"""

from __future__ import annotations

import argparse
import socket
import sys
import time
from pathlib import Path

# run as a script (``python bench/run.py``, or ``zpnlos bench`` through runpy): the package
# ``bench`` is imported from the checkout this file is in, and bench/ itself leaves sys.path (its
# modules are ``bench.core.config``..., never a top-level ``config``). Importing the package sets
# POCL_CACHE_DIR's default.
_HERE = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _HERE]
sys.path.insert(0, str(_HERE.parent))

import bench  # noqa: E402  (POCL_CACHE_DIR before pyopencl)
from bench import registry  # noqa: E402
from bench.core import provenance  # noqa: E402
from bench.core.common import log  # noqa: E402
from bench.core.config import BACKENDS, SCENES, Config  # noqa: E402
from bench.core.experiment import Context, ExperimentError  # noqa: E402
from bench.core.problems import report  # noqa: E402
from bench.paper.check import check_docs  # noqa: E402


def parse(argv):
    parser = argparse.ArgumentParser(prog="bench/run.py", description=__doc__.splitlines()[0])
    add = parser.add_argument
    add("--quick", action="store_true", help="64² wall, 64 planes, small sweeps")
    add("-o", "--out", default=None, help="results folder (default bench/results/<date>-<host>/, "
        "or bench/results/quick/ with --quick)")
    add("--only", default=None, metavar="A,B", help="run only these experiments, of "
        f"{', '.join(registry.NAMES)} (the paper run comes with any of its sections)")
    add("--skip", default=None, metavar="A,B", help="run all experiments but these")
    add("--scenes", default=",".join(SCENES), help="comma-separated scenes")
    add("--backends", default=",".join(BACKENDS), help="timing backends")
    add("--wall", type=int, default=None, help="wall points per side")
    add("--planes", type=int, default=None, help="depth planes")
    add("--sweep-wall", type=int, default=None, help="wall of the sweeps")
    add("--device", default=None, help="OpenCL device (see zpnlos devices)")
    add("--no-tal", action="store_true", help="the sized and fast-defaults experiments without tal")
    add("--scheduler", default=None, metavar="ADDRESS", help="run the failure sweeps' points as "
        "tasks of this running Dask scheduler (its workers import this checkout's bench package "
        "and each opens its own device, ZPNLOS_DEVICE); the results equal the serial run's")
    add("--check", action="store_true", help="after the run, verify each experiment's results "
        "are complete and right and the docs' numbers match their sources; exit 1 if not")
    add("--check-only", action="store_true", help="only verify the results already in --out "
        "(those of --only's experiments, or all it holds) and the docs' numbers")
    add("--check-docs", action="store_true", help="only verify that every measured number of "
        "the README and docs/ links to the committed result file and key it comes from")
    return parser.parse_args(argv)


def output_folder(args) -> Path:
    if args.out:
        return Path(args.out)
    here = Path(bench.__file__).resolve().parent
    if args.quick:
        return here / "results" / "quick"
    return here / "results" / f"{time.strftime('%Y-%m-%d')}-{socket.gethostname().split('.')[0]}"


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    args = parse(argv)
    if args.check_docs:
        return report(check_docs(), "docs")
    out = output_folder(args)
    try:
        entries = registry.select(args.only, args.skip)
    except ValueError as error:
        print(f"bench/run.py: {error}", file=sys.stderr)
        return 2
    if args.check_only:
        problems = registry.check_all(entries, out, found_only=not args.only)
        return report(problems + check_docs(), str(out))
    cfg = Config(args)
    unknown = [s for s in cfg.scenes if s not in SCENES]
    if unknown:
        print(f"bench/run.py: scenes must be among {', '.join(SCENES)}", file=sys.stderr)
        return 2
    ctx = Context(out=out, quick=cfg.quick, device=args.device, cfg=cfg, no_tal=args.no_tal,
                  command="python bench/run.py " + " ".join(argv), scheduler=args.scheduler)
    try:
        run_all(entries, ctx)
    except ExperimentError as error:
        print(f"bench/run.py: {error}", file=sys.stderr)
        return 2
    return report(registry.check_all(entries, out) + check_docs(), "check") if args.check else 0


def run_all(entries, ctx: Context) -> None:
    """Each experiment in turn: run, its record stamped with its provenance, then reported."""
    ctx.out.mkdir(parents=True, exist_ok=True)
    ctx.run_began = provenance.begin(device=ctx.opencl().name, command=ctx.command)
    log(f"{ctx.cfg.wall}² wall, {ctx.cfg.planes} planes, device {ctx.opencl().name}; "
        f"{', '.join(e.name for e in entries)}; results in {ctx.out}")
    for entry in entries:
        t0 = time.perf_counter()
        ctx.began = provenance.begin(device=ctx.opencl().name, command=ctx.command)
        record = entry.experiment.run(ctx)
        record.setdefault("provenance", provenance.finish(ctx.began))
        entry.experiment.report(record, ctx.out)
        ctx.records[entry.name] = record
        log(f"{entry.name} done in {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    sys.exit(main())
