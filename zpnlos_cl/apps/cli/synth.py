"""``zpnlos synth``: render a scene into a capture file.
"""

from __future__ import annotations

import argparse
import time

from .common import output_path, print_json, progress_bar


def add_render_options(parser) -> None:
    parser.add_argument("--wall-size", type=float, default=2.0, help="wall side, metres")
    parser.add_argument("--wall-points", type=int, default=256, help="sensor points per side")
    parser.add_argument("--bin-width", type=float, default=None,
                        help="time bin width, metres (default: λ/8 with λ = 4Δ)")
    parser.add_argument("--bins", type=int, default=None,
                        help="number of bins (default: just enough to hold the scene)")
    parser.add_argument("--photons", type=float, default=None,
                        help="add Poisson noise with this photon budget per capture")
    parser.add_argument("--ambient", type=float, default=0.0,
                        help="constant ambient photons per bin (with --photons)")
    parser.add_argument("--seed", type=int, default=0, help="noise seed")


def add_illumination_options(parser) -> None:
    """``synth``'s confocal and multi-laser options."""
    lit = parser.add_mutually_exclusive_group()
    lit.add_argument("--confocal", action="store_true",
                     help="a confocal capture: the laser follows the sensor over the wall")
    lit.add_argument("--laser-at", action="append", default=None, dest="lasers", metavar="X,Y",
                     type=laser_point,
                     help="a laser point on the wall (metres); repeat it for a multi-laser "
                          "capture (one capture per laser on the same bins, written as tal's "
                          "T_Lx_Ly_Sx_Sy); write negative values as --laser-at=-0.3,0 "
                          "(default: one laser at 0,0)")


def laser_point(text: str) -> tuple[float, float]:
    """An ``X,Y`` laser point in metres."""
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"laser point '{text}' is not X,Y in metres (e.g. "
                                         "0.3,-0.2)") from None
    return x, y


def render_capture(args, scene: str):
    """render() with the command line's scene options and a progress bar over surface samples."""
    from ...synth.rendering import render

    lasers = getattr(args, "lasers", None)
    light = (dict(laser=lasers[0]) if lasers and len(lasers) == 1  # one laser: a plain capture
             else dict(lasers=lasers, confocal=getattr(args, "confocal", False)))
    update, close = progress_bar(None, f"rendering {scene}", args.quiet, unit="sample")
    try:
        return render(scene, wall_points=args.wall_points, wall_size=args.wall_size,
                      delta_t=args.bin_width, n_bins=args.bins, photons=args.photons,
                      ambient=args.ambient, seed=args.seed, backend=args.backend,
                      device=args.device, progress=update, **light)
    finally:
        close()


def cmd_synth(args) -> int:
    """Render a built-in scene (or a mesh) into a tal-format capture file."""
    from ...io.formats.tal import write_capture

    out = output_path(args.out, (".h5", ".hdf5"))
    start = time.perf_counter()
    capture = render_capture(args, args.scene)
    write_capture(out, capture)
    lasers = 0 if args.confocal else len(args.lasers or [None])
    summary = {"scene": args.scene, "output": str(out), "wall_points": args.wall_points,
               "bins": capture.n_bins, "delta_t_m": capture.delta_t,
               "confocal": bool(args.confocal), "lasers": lasers,
               "seconds": round(time.perf_counter() - start, 3)}
    if args.json:
        print_json(summary)
    elif not args.quiet:
        lit = "confocal" if args.confocal else f"{lasers} laser{'s' if lasers > 1 else ''}"
        print(f"wrote {out}: {args.scene}, {args.wall_points}² wall, {lit}, {capture.n_bins} "
              f"bins of {capture.delta_t * 1000:.2f} mm, {summary['seconds']:.1f} s")
    return 0


def add_parser(commands, common) -> None:
    """The ``zpnlos synth`` subcommand."""
    synth = commands.add_parser("synth", parents=[common], help="render a scene to a capture")
    synth.add_argument("scene", help="R, nlos, cube, chair, point or mesh:FILE.obj")
    synth.add_argument("-o", "--out", required=True, help="capture file (.h5)")
    synth.add_argument("--backend", default="opencl", choices=("opencl", "numpy"))
    add_render_options(synth)
    add_illumination_options(synth)
    synth.set_defaults(func=cmd_synth)
