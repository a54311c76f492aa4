"""The ``zpnlos`` parser (one subcommand per module of this package) and its entry point."""

from __future__ import annotations

import argparse
import os
import sys
import traceback

from ...errors import ZpnlosError
from .batch import cmd_batch
from .bench import cmd_bench
from .common import EXIT_USAGE, Parser, add_cleanup_options, add_read_options
from .compare import cmd_compare, cmd_show
from .demo import cmd_demo
from .devices import cmd_devices
from .info import cmd_info
from .plan import cmd_plan
from .reconstruct import cmd_reconstruct
from .reconstructing import add_lens_options
from .synth import add_illumination_options, add_render_options, cmd_synth

BUG_REPORT = "this is a bug in zpnlos-cl; please report it with the command line and the traceback above"


def build_parser() -> Parser:
    parser = Parser(prog="zpnlos", description="Non-line-of-sight imaging with Phasor Fields and "
                    "zone-plate virtual lenses on OpenCL.")
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--device", default=None,
                        help="OpenCL device: P:D or a part of its name (default: PYOPENCL_CTX, "
                             "else the first GPU, else PoCL's CPU)")
    common.add_argument("--quiet", action="store_true", help="no progress bars or messages")
    common.add_argument("--json", action="store_true", help="print the result as JSON")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    commands.required = True

    demo = commands.add_parser("demo", parents=[common], help="render R, reconstruct it with "
                               "four lenses, write files, a figure and a table")
    demo.add_argument("-o", "--out", default="zpnlos-demo", help="output folder")
    demo.add_argument("--backend", default="opencl", choices=("opencl", "numpy"))
    add_render_options(demo)
    demo.set_defaults(wall_points=128)
    demo.add_argument("--z-min", type=float, default=0.5, help="nearest plane, metres "
                      "(default 0.5, the paper's range around the R at 1 m)")
    demo.add_argument("--z-max", type=float, default=1.5, help="farthest plane, metres")
    demo.add_argument("--planes", type=int, default=None, help="number of depth planes "
                      "(default: spaced by Δ)")
    demo.set_defaults(func=cmd_demo)

    devices = commands.add_parser("devices", parents=[common], help="list OpenCL devices")
    devices.set_defaults(func=cmd_devices)

    synth = commands.add_parser("synth", parents=[common], help="render a scene to a capture")
    synth.add_argument("scene", help="R, nlos, cube, chair, point or mesh:FILE.obj")
    synth.add_argument("-o", "--out", required=True, help="capture file (.h5)")
    synth.add_argument("--backend", default="opencl", choices=("opencl", "numpy"))
    add_render_options(synth)
    add_illumination_options(synth)
    synth.set_defaults(func=cmd_synth)

    recon = commands.add_parser("reconstruct", parents=[common], help="reconstruct a capture")
    recon.add_argument("capture", help="capture file (any format zpnlos info reads)")
    recon.add_argument("-o", "--out", required=True, help="reconstruction file (.h5)")
    recon.add_argument("--png", default=None, help="also draw the result to this PNG")
    add_lens_options(recon)
    add_read_options(recon)
    add_cleanup_options(recon)
    recon.set_defaults(func=cmd_reconstruct)

    plan = commands.add_parser("plan", parents=[common], help="what fits a memory budget: "
                               "every lens x storage, its device bytes and relative time")
    plan.add_argument("capture", help="capture file (any format zpnlos info reads)")
    add_lens_options(plan)
    add_read_options(plan)
    add_cleanup_options(plan)
    plan.set_defaults(func=cmd_plan)

    info = commands.add_parser("info", parents=[common], help="what a capture file holds: "
                               "format, confocal, lasers, wall, bins, device paths")
    info.add_argument("capture", help="capture file: tal or Z-NLOS HDF5, Liu et al. or Stanford "
                      "f-k MATLAB (detected by content)")
    add_read_options(info)
    info.set_defaults(func=cmd_info)

    batch = commands.add_parser("batch", parents=[common], help="reconstruct many captures "
                                "with the same options on a Dask cluster")
    batch.add_argument("inputs", nargs="+", metavar="INPUT",
                       help="capture files, glob patterns (quoted: 'data/*.h5') or @LIST (a text "
                            "file of paths, one a line)")
    batch.add_argument("-o", "--out", required=True, help="output folder: one NAME.recon.h5 per "
                       "capture, summary.csv and summary.json (created; its parent must exist)")
    batch.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="a running Dask scheduler (tcp://host:8786); default: a local "
                            "cluster")
    batch.add_argument("--workers", type=int, default=None, help="local workers (default: one "
                       "per OpenCL GPU, else one)")
    batch.add_argument("--cpu-threads", type=int, default=None, help="PoCL CPU threads per local "
                       "worker on a machine without a GPU (default: cores / workers)")
    batch.add_argument("--verbose", action="store_true", help="one line per finished capture")
    add_lens_options(batch)
    batch.set_defaults(func=cmd_batch)

    compare = commands.add_parser("compare", parents=[common],
                                  help="RMSE, PSNR, correlation of two reconstructions")
    compare.add_argument("a")
    compare.add_argument("b")
    compare.set_defaults(func=cmd_compare)

    show = commands.add_parser("show", parents=[common], help="draw a reconstruction")
    show.add_argument("reconstruction")
    show.add_argument("-o", "--out", required=True, help="figure file (.png)")
    show.add_argument("--z", type=float, default=None, help="plane depth, metres "
                      "(default: the brightest)")
    show.set_defaults(func=cmd_show)

    bench = commands.add_parser("bench", help="run the benchmark (bench/run.py); "
                                "arguments are passed on", add_help=False)
    bench.add_argument("rest", nargs=argparse.REMAINDER)
    bench.set_defaults(func=cmd_bench)
    return parser


def show_warnings_plainly(prog: str, quiet: bool) -> None:
    """Print library warnings (a lens used where it is known to fail) as ``PROG: warning: ...``
    lines on stderr, without Python's source-line decoration; none with ``--quiet``."""
    import warnings

    from ...errors import ZpnlosWarning

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, ZpnlosWarning) and not quiet:
            sys.stderr.write(f"{prog}: warning: {message}\n")
        elif not issubclass(category, ZpnlosWarning):
            sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))

    warnings.showwarning = show


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``zpnlos`` console script; returns the exit status."""
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    show_warnings_plainly(f"zpnlos {args.command}", quiet=getattr(args, "quiet", False))
    if args.command == "bench":
        args.rest = extra + args.rest  # the benchmark parses its own options
    elif extra:
        parser.error(f"unrecognized arguments: {' '.join(extra)}")
    try:
        return args.func(args)
    except ZpnlosError as error:
        sys.stderr.write(f"zpnlos {args.command}: error: {error}\n")
        return EXIT_USAGE
    except KeyboardInterrupt:
        sys.stderr.write(f"zpnlos {args.command}: interrupted; no partial output was kept\n")
        return 130
    except BrokenPipeError:  # the reader of our output went away (zpnlos info FILE | head)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except Exception:  # noqa: BLE001 - a bug: show it and ask for a report
        traceback.print_exc()
        sys.stderr.write(f"zpnlos {args.command}: {BUG_REPORT}\n")
        return 1
