"""``zpnlos reconstruct``: a capture file into a reconstruction file.
"""

from __future__ import annotations

import time

from ...backends.opencl.device import open_ahead
from .common import (
    add_read_options,
    human_bytes,
    input_path,
    load_capture,
    output_path,
    print_json,
)
from .reconstructing import add_arguments, command_options, command_setup, run_setup


def cmd_reconstruct(args) -> int:
    """Reconstruct a capture file into a reconstruction file (and optionally a PNG), each plane
    written to the file as its batch finishes (the volume is never held whole on the device)."""
    import numpy as np

    from ...analysis.figures import show_volume
    from ...io.reconstructions import reconstruction_writer

    from ...capture.sequence import CaptureSequence

    source = input_path(args.capture)
    out = output_path(args.out, (".h5", ".hdf5"))
    png = output_path(args.png, (".png",)) if args.png else None
    options = command_options(args)  # refused in one line before the file is read
    if options.backend == "opencl":  # the device's opening (and the writer's h5py) overlap
        open_ahead(args.device, then=("h5py",))  # the reading
    _, capture = load_capture(args, source, sequence_ok=True)  # lazy: reads refuse NaN/inf
    if isinstance(capture, CaptureSequence):
        return reconstruct_sequence(args, options, capture, source, out, png)
    chosen = command_setup(capture, args, options=options)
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
    recon.set_defaults(func=cmd_reconstruct)


def reconstruct_sequence(args, options, sequence, source, out, png) -> int:
    """Every frame of a file of frames into one file, ``volume`` [frame, z, y, x], on one
    Reconstructor: set up once from the frames' geometry (depths given, or the time window's
    reach), each frame's planes written as they finish, the next frame read while one
    propagates."""
    import numpy as np

    from ...analysis.figures import show_volume
    from ...io.reconstructions import reconstruction_writer
    from ...pipeline.reconstructor import Reconstructor
    from .common import progress_bar

    start = time.perf_counter()
    rec = Reconstructor(sequence.first.geometry, options=options, device=args.device)
    frames = iter(sequence)  # each cleaned by the Reconstructor (the options' clean-up)
    update, close = progress_bar(len(sequence) * rec.shape[0], "frames", args.quiet)
    times = []
    try:
        with rec, reconstruction_writer(out, (len(sequence),) + rec.shape, source) as writer:
            outs = (writer.frame(k) for k in range(len(sequence)))
            for recon in rec.stream(frames, outs=outs, progress=update):
                times.append(recon.timings["total"])
            writer.finish(recon, attrs={"frames": len(sequence),
                                        "frame_seconds": json_list(times)})
            if png is not None:
                last = np.asarray(writer.frame(len(sequence) - 1))
                show_volume(last, recon.x, recon.y, recon.z, png,
                            title=f"{recon.lens.label}, frame {len(sequence) - 1}")
    finally:
        close()
    elapsed = time.perf_counter() - start
    summary = recon.summary() | {"output": str(out), "frames": len(sequence),
                                 "frame_seconds": times, "elapsed_s": elapsed,
                                 "png": None if png is None else str(png)}
    if args.json:
        print_json(summary)
    elif not args.quiet:
        later = times[1:] or times
        print(recon.modelled_line())
        print(f"wrote {out}: {len(sequence)} frames of {len(recon.z)} planes, {recon.lens.label}, "
              f"{recon.storage} on {recon.device}; first frame {times[0]:.2f} s (set-up "
              f"included), then {np.mean(later):.3f} s a frame; {len(sequence) / elapsed:.2f} "
              "frames/s in all")
    return 0


def json_list(values) -> str:
    import json

    return json.dumps([round(float(v), 6) for v in values])
