"""What every command shares: the one-line argument parser, paths in and out, progress bars,
sizes and JSON on stdout, and reading a capture file with the flags of what it does not hold.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ...budget import human
from ...errors import OptionError

EXIT_USAGE = 2


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line and exit with status 2, and that takes no
    abbreviated options (``--wavelength`` is neither ``--wavelength-delta`` nor ``-m``)."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def error(self, message: str):  # noqa: D102 - argparse hook
        sys.stderr.write(f"{self.prog}: error: {message}; see '{self.prog} --help'\n")
        sys.exit(EXIT_USAGE)


def output_path(text: str, suffixes: tuple[str, ...]) -> Path:
    """Check an output path: its folder exists and its name ends in one of ``suffixes``."""
    path = Path(text)
    if not path.parent.exists() or not path.parent.is_dir():
        raise OptionError(f"output folder '{path.parent}' does not exist; create it first")
    if path.exists() and path.is_dir():
        raise OptionError(f"output path '{path}' is a folder; give a file name")
    if suffixes and path.suffix.lower() not in suffixes:
        raise OptionError(f"output file '{path}' should end in {' or '.join(suffixes)}")
    return path


def input_path(text: str) -> Path:
    """Check an input file exists."""
    path = Path(text)
    if not path.is_file():
        raise OptionError(f"input file '{path}' does not exist; check the path")
    return path


def progress_bar(total: int | None, description: str, quiet: bool, unit: str = "plane"):
    """``(update, close)`` of a tqdm bar on stderr; ``update`` is None when quiet or when stderr
    is not a terminal (then nothing is drawn)."""
    if quiet or not sys.stderr.isatty():
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(total=total, desc=description, unit=unit, leave=False, file=sys.stderr)
    return bar.update, bar.close


def human_bytes(count: int) -> str:
    """``0 B``, ``129.0 kB``, ``64.0 MB``: :func:`zpnlos_cl.budget.human` in powers of 1000."""
    return human(count, decimal=True)


def print_json(data) -> None:
    print(json.dumps(data, indent=1, default=float))


def add_read_options(parser) -> None:
    """The flags of formats that do not store their geometry (Stanford f-k, the light-cone
    transform release's bin width) and of files that hold a sequence of frames."""
    group = parser.add_argument_group("what the file does not hold (Stanford f-k, LCT)")
    group.add_argument("--wall-size", type=float, default=None, metavar="METRES",
                       help="side of the square wall, metres (the f-k data: 2)")
    group.add_argument("--bin-width", default=None, metavar="WIDTH",
                       help="bin width: a time (32ps) or metres of path (0.0096); f-k files need "
                            "it, LCT files default to the release's 4ps")
    group.add_argument("--tof", default=None, metavar="FILE",
                       help="tof.mat with the per-point tofgrid calibration (picoseconds) that "
                            "rectifies a raw f-k meas")
    group.add_argument("--rectified", action="store_true",
                       help="the f-k meas is already aligned (bin 0 is the wall): no --tof")
    group.add_argument("--frame", type=int, default=None, metavar="K",
                       help="frame K (0-based) of a file of frames (the f-k interactive meas)")


def load_capture(args, path, sequence_ok: bool = False):
    """The capture file ``path`` read with the command line's reading flags; returns
    ``(CaptureFile, capture)``. A file of frames gives frame ``--frame``, else the whole
    CaptureSequence when ``sequence_ok``, else a one-line error asking for ``--frame``. The
    clean-up (``--t-range``, the first bounce, the background) is a reconstruction option,
    applied where the capture is reconstructed."""
    from ...capture.sequence import CaptureSequence
    from ...errors import CaptureError
    from ...io.formats import open_capture
    from ...units import path_length

    bin_width = None if args.bin_width is None else path_length(args.bin_width, "--bin-width")
    tof = None if args.tof is None else input_path(args.tof)
    read = open_capture(path, wall_size=args.wall_size, bin_width=bin_width, tof=tof,
                        rectified=getattr(args, "rectified", False))
    capture = read.capture
    frame = getattr(args, "frame", None)
    if isinstance(capture, CaptureSequence):
        if frame is not None:
            capture = capture.frame(frame)
        elif not sequence_ok:
            raise CaptureError(f"{path} holds {len(capture)} frames (a sequence of captures); "
                               f"give --frame K (0 to {len(capture) - 1}) to use one")
    elif frame is not None:
        raise CaptureError(f"{path} holds one capture, not a sequence of frames; leave --frame "
                           "out")
    return read, capture
