"""``zpnlos watch``: reconstruct every capture file that appears in a folder, as it appears."""

from __future__ import annotations

from .common import add_read_options, load_capture
from .reconstructing import add_arguments, command_options


def cmd_watch(args) -> int:
    """Watch ``INDIR`` and reconstruct each capture that settles there into ``OUTDIR``; one line
    per frame (latency, frames/s); Ctrl-C stops it (no half file)."""
    import json
    import sys
    from pathlib import Path

    from ..watch import watch

    options = command_options(args)  # refused in one line before anything is watched
    if options.z_auto:
        from ...errors import OptionError

        raise OptionError("z_auto reads each capture's own depth range; a watch reconstructs "
                          "every capture on one set-up: give --z-min and --z-max")

    def read(path):
        return load_capture(args, path)[1]

    def report(frame) -> None:
        if args.json:
            print(json.dumps(frame.__dict__), flush=True)
        elif frame.status == "done" and not args.quiet:
            print(f"{Path(frame.capture).name} -> {Path(frame.output).name}: latency "
                  f"{frame.latency_s:.2f} s (reconstruction {frame.seconds:.2f} s), "
                  f"{frame.frames_per_s:.2f} frames/s", flush=True)
        elif frame.status == "skipped" and not args.quiet:
            print(f"{Path(frame.capture).name}: skipped, {Path(frame.output).name} already "
                  "holds it", flush=True)
        elif frame.status == "failed":
            sys.stderr.write(f"zpnlos watch: {Path(frame.capture).name}: {frame.error}\n")
            sys.stderr.flush()

    if not args.quiet and not args.json:
        print(f"watching {args.indir} (Ctrl-C stops)", flush=True)
    summary = watch(args.indir, args.out, options, device=args.device, read=read,
                    poll_s=args.poll, settle_s=args.settle, idle_exit_s=args.idle_exit,
                    max_frames=args.max_frames, report=report)
    if not args.quiet and not args.json:
        done = summary.done
        mean = summary.as_dict()["mean_latency_s"]
        print(f"{len(done)} frames in {summary.elapsed_s:.1f} s"
              + (f", mean latency {mean:.2f} s" if mean is not None else ""))
    return 0


def add_parser(commands, common) -> None:
    """The ``zpnlos watch`` subcommand."""
    from ..watch import POLL_S, SETTLE_S

    watch = commands.add_parser("watch", parents=[common], help="reconstruct every capture "
                                "file that appears in a folder (a live acquisition)")
    watch.add_argument("indir", metavar="INDIR", help="the folder an acquisition writes "
                       "captures into (whole: renamed into place, or left to settle)")
    watch.add_argument("-o", "--out", required=True, help="output folder: NAME.recon.h5 per "
                       "capture (created; its parent must exist)")
    watch.add_argument("--poll", type=float, default=POLL_S, metavar="S",
                       help=f"seconds between looks at the folder (default {POLL_S})")
    watch.add_argument("--settle", type=float, default=SETTLE_S, metavar="S",
                       help="seconds a file must keep its size and time before it is taken "
                            f"(default {SETTLE_S})")
    watch.add_argument("--idle-exit", type=float, default=None, metavar="S",
                       help="stop after S seconds without a new file (default: never)")
    watch.add_argument("--max-frames", type=int, default=None, metavar="N",
                       help="stop after N files (default: never)")
    add_arguments(watch, exclude=("z_auto",))
    add_read_options(watch)
    watch.set_defaults(func=cmd_watch)
