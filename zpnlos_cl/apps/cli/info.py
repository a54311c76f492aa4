"""``zpnlos info``: what a capture file holds.
"""

from __future__ import annotations

from .common import add_read_options, input_path, load_capture, print_json


def cmd_info(args) -> int:
    """What a capture file holds: format, confocal or not, lasers, wall, bins, device paths."""
    from ...io.formats.info import describe, lines

    read, _ = load_capture(args, input_path(args.capture),
                           sequence_ok=True)
    info = describe(read) | {"file": str(args.capture)}
    if args.json:
        print_json(info)
    else:
        print(f"{args.capture}")
        for line in lines(info):
            print("  " + line)
    return 0


def add_parser(commands, common) -> None:
    """The ``zpnlos info`` subcommand."""
    info = commands.add_parser("info", parents=[common], help="what a capture file holds: "
                               "format, confocal, lasers, wall, bins, device paths")
    info.add_argument("capture", help="capture file: tal or Z-NLOS HDF5, Liu et al. or Stanford "
                      "f-k MATLAB (detected by content)")
    add_read_options(info)
    info.set_defaults(func=cmd_info)
