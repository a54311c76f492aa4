"""``zpnlos reconstruct``: a capture file into a reconstruction file.
"""

from __future__ import annotations

from .common import (
    add_cleanup_options,
    add_read_options,
    human_bytes,
    input_path,
    load_capture,
    output_path,
    print_json,
)
from .reconstructing import add_arguments, command_setup, run_setup


def cmd_reconstruct(args) -> int:
    """Reconstruct a capture file into a reconstruction file (and optionally a PNG), each plane
    written to the file as its batch finishes (the volume is never held whole on the device)."""
    import numpy as np

    from ...analysis.figures import show_volume
    from ...io.reconstructions import reconstruction_writer

    source = input_path(args.capture)
    out = output_path(args.out, (".h5", ".hdf5"))
    png = output_path(args.png, (".png",)) if args.png else None
    _, capture = load_capture(args, source)  # lazy: the block reads refuse NaN/inf
    chosen = command_setup(capture, args)
    with reconstruction_writer(out, chosen.grid.shape, source) as writer:
        recon = run_setup(chosen, capture, args, out=writer.volume)
        writer.finish(recon)
        summary = recon.summary() | {"output": str(out), "png": None if png is None else str(png)}
        if png is not None:
            show_volume(np.asarray(writer.volume), recon.x, recon.y, recon.z, png,
                        title=f"{recon.lens.label}")
    if args.json:
        print_json(summary)
    elif not args.quiet:
        t = recon.timings
        print(recon.modelled_line())
        print(f"wrote {out}: {recon.lens.label}, {recon.storage}, {len(recon.z)} planes "
              f"on {recon.device}; bank {human_bytes(recon.bank_bytes)}, device memory "
              f"{human_bytes(recon.allocated_bytes)} (planned {human_bytes(recon.planned_bytes)}); "
              f"generation {t['generation']:.2f} s, propagation {t['propagation']:.2f} s, "
              f"total {t['total']:.2f} s")
    return 0


def add_parser(commands, common) -> None:
    """The ``zpnlos reconstruct`` subcommand."""
    recon = commands.add_parser("reconstruct", parents=[common], help="reconstruct a capture")
    recon.add_argument("capture", help="capture file (any format zpnlos info reads)")
    recon.add_argument("-o", "--out", required=True, help="reconstruction file (.h5)")
    recon.add_argument("--png", default=None, help="also draw the result to this PNG")
    add_arguments(recon)
    add_read_options(recon)
    add_cleanup_options(recon)
    recon.set_defaults(func=cmd_reconstruct)
