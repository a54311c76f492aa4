"""``zpnlos bench``: the benchmark under bench/ of a checkout.
"""

from __future__ import annotations

import argparse
import os
import runpy
import sys
from pathlib import Path

from ...errors import OptionError


def cmd_bench(args) -> int:
    """Run the benchmark under bench/ (a checkout of zpnlos-cl is needed)."""
    if os.environ.get("ZPNLOS_BENCH_DIR"):
        candidates = [Path(os.environ["ZPNLOS_BENCH_DIR"])]
    else:
        candidates = [Path.cwd() / "bench", Path(__file__).resolve().parents[3] / "bench"]
    for folder in candidates:
        script = folder / "run.py"
        if script.is_file():
            sys.argv = [str(script)] + args.rest
            runpy.run_path(str(script), run_name="__main__")
            return 0
    raise OptionError("no bench/run.py found; run 'zpnlos bench' from a checkout of zpnlos-cl "
                      "or set ZPNLOS_BENCH_DIR")


def add_parser(commands, common) -> None:
    """The ``zpnlos bench`` subcommand."""
    bench = commands.add_parser("bench", help="run the benchmark (bench/run.py); "
                                "arguments are passed on", add_help=False)
    bench.add_argument("rest", nargs=argparse.REMAINDER)
    bench.set_defaults(func=cmd_bench)
