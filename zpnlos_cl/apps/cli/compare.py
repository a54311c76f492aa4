"""``zpnlos compare`` and ``zpnlos show``: two reconstruction files side by side, one drawn.
"""

from __future__ import annotations

from pathlib import Path

from ...errors import OptionError
from .common import input_path, output_path, print_json


def comparison(a, b) -> dict:
    """The paper's metric and more for two reconstructions of the same grid."""
    import numpy as np

    from ...analysis import metrics

    if a.volume.shape != b.volume.shape or not all(
            np.allclose(getattr(a, axis), getattr(b, axis)) for axis in ("x", "y", "z")):
        raise OptionError(
            f"the reconstructions have different grids ({a.volume.shape} and {b.volume.shape}, or "
            "other axes); reconstruct both with the same --z-min/--z-max/--planes")
    return {"rmse": metrics.rmse(a.volume, b.volume), "psnr_db": metrics.psnr(a.volume, b.volume),
            "correlation": metrics.correlation(a.volume, b.volume),
            "plane_rmse": metrics.plane_rmse(a.volume, b.volume).tolist(),
            "z": [float(v) for v in a.z]}


def read_frame(path, frame: int | None):
    """The reconstruction file ``path``, as one volume: frame ``frame`` of a file of frames
    (``zpnlos reconstruct`` of a sequence), which needs it; a one-line error otherwise."""
    import dataclasses

    from ...io.reconstructions import read_reconstruction

    recon = read_reconstruction(input_path(path))
    count = recon.volume.shape[0] if recon.volume.ndim == 4 else None
    if count is None:
        if frame is not None:
            raise OptionError(f"{path} holds one volume, not frames; leave --frame out")
        return recon
    if frame is None:
        raise OptionError(f"{path} holds {count} frames; give --frame K (0 to {count - 1})")
    if not 0 <= frame < count:
        raise OptionError(f"frame {frame} does not exist; {path} holds frames 0 to {count - 1}")
    return dataclasses.replace(recon, volume=recon.volume[frame])


def add_frame_option(parser) -> None:
    parser.add_argument("--frame", type=int, default=None, metavar="K",
                        help="frame K of a file of frames (a reconstructed sequence)")


def cmd_compare(args) -> int:
    """Compare two reconstruction files of the same grid."""
    a = read_frame(args.a, args.frame)
    b = read_frame(args.b, args.frame)
    result = comparison(a, b)
    if args.json:
        print_json(result)
        return 0
    worst = int(max(range(len(result["plane_rmse"])), key=result["plane_rmse"].__getitem__))
    print(f"RMSE (max-normalised) {result['rmse']:.5f}, PSNR {result['psnr_db']:.2f} dB, "
          f"correlation {result['correlation']:.4f}; worst plane z = {result['z'][worst]:.3f} m "
          f"(RMSE {result['plane_rmse'][worst]:.5f})")
    return 0


def cmd_show(args) -> int:
    """Draw a reconstruction file: maximum projection, one plane, depth map."""
    from ...analysis.figures import nearest_plane, show_volume

    recon = read_frame(args.reconstruction, args.frame)
    out = output_path(args.out, (".png",))
    plane = None if args.z is None else nearest_plane(recon.z, args.z)
    shown = show_volume(recon.volume, recon.x, recon.y, recon.z, out, plane=plane,
                        title=Path(args.reconstruction).name)
    if not args.quiet:
        print(f"wrote {out} (plane z = {recon.z[shown]:.3f} m)")
    return 0


def add_parser(commands, common) -> None:
    """The ``zpnlos compare`` subcommand."""
    compare = commands.add_parser("compare", parents=[common],
                                  help="RMSE, PSNR, correlation of two reconstructions")
    compare.add_argument("a")
    compare.add_argument("b")
    add_frame_option(compare)
    compare.set_defaults(func=cmd_compare)


def add_show_parser(commands, common) -> None:
    """The ``zpnlos show`` subcommand."""
    show = commands.add_parser("show", parents=[common], help="draw a reconstruction")
    show.add_argument("reconstruction")
    show.add_argument("-o", "--out", required=True, help="figure file (.png)")
    show.add_argument("--z", type=float, default=None, help="plane depth, metres "
                      "(default: the brightest)")
    add_frame_option(show)
    show.set_defaults(func=cmd_show)
