"""The confocal 18 m captures of Xiao et al., "Fast non-line-of-sight imaging with hybrid
super-resolution network over 18 m" (github.com/XiaoLeping/NLOS_Code_Hybrid_Superresolution:
``demo.py``, ``parameters.py``, ``utils.py``, ``models/hdsn.py``, ``models/tfphasor.py``),
read as that code reads them.

A file (``dataset_18m/1.mat`` … ``5.mat``, MATLAB v5) holds one variable, ``sig`` (32 × 32 × 512,
double, scaled to a maximum of 1), and no geometry: the code's ``parameters.py`` states it.

* Time: ``utils.process_signal`` transposes ``sig`` to (t, first axis, second axis); the phasor
  solver pads nothing in front (``tbes = 0``, ``hdsn.py``) and its light cone starts at the wall:
  bin k is the path k·bin from the wall point and back (rectified, confocal). The bin is
  ``bin_len = 32e-12 * 3e8`` m (``parameters.py``; ``tfphasor.py`` divides by c again: 32 ps):
  read as 32 ps of light travel (``--bin-width`` replaces it).
* Wall: ``wall_size = 0.82`` m (``parameters.py``), N points from −wall/2 to +wall/2, spacing
  ``wall_size / (N − 1)`` (``tfphasor.py``'s ``s_lamda_limit``; ``--wall-size`` replaces it).
* Orientation: for this dataset (``Experiment18m``) the solver turns its (first axis, second
  axis) volume by ``rot90(k=1)``, ``transpose`` and ``rot90(k=2)`` (``tfphasor.py``), which is
  image[i, j] = volume[N − 1 − i, j], and ``demo.py`` shows it with ``imshow`` rows from the top:
  the second axis runs left to right, the first from the bottom up. ``sig(a, b, :)`` (1-based) is
  the wall point x = −wall/2 + (b − 1)·Δ, y = −wall/2 + (a − 1)·Δ.
* Preprocessing: the code divides ``sig`` by its maximum (a scale, not applied) and keeps every
  fourth point for its network's input (not applied); it applies nothing else.
"""

from __future__ import annotations

import numpy as np

from ...errors import CaptureError
from ...units import SPEED_OF_LIGHT
from .build import Layout, build
from .matlab import square_scan, time_first

RELEASE_BIN_S = 32e-12  # parameters.bin_len / c
RELEASE_WALL_M = 0.82  # parameters.wall_size
NO_WALL_RETURN = ("no wall return in the file: the release's files are gated (zeros before the "
                  "hidden scene's light) and the code trims nothing; "
                  "--remove-first-bounce would remove the hidden scene's light")


def read_xiao(fields: dict, source: str, handle=None, *, wall_size: float | None = None,
              bin_width: float | None = None):
    """The confocal capture of a Xiao et al. 18 m file's ``sig`` and the conventions applied (a
    Reading); ``wall_size`` (metres) and ``bin_width`` (metres of path) replace the release's
    0.82 m and 32 ps."""
    data = square_scan(fields, "sig", source, "Xiao et al.'s code scans square N x N walls "
                       "(it asserts it)")
    n1, n2, nt = data.shape
    for name, value in (("wall size", wall_size), ("bin width", bin_width)):
        if value is not None and not (np.isfinite(value) and value > 0):
            raise CaptureError(f"{source}: the {name} is {value}; give a positive number of "
                               "metres")
    wall = RELEASE_WALL_M if wall_size is None else float(wall_size)
    delta_t = RELEASE_BIN_S * SPEED_OF_LIGHT if bin_width is None else float(bin_width)
    wall_source = "--wall-size" if wall_size is not None else "the code's wall_size"
    step = wall / (n1 - 1) if n1 > 1 else wall
    axis = -wall / 2 + np.arange(n1) * step
    ys, xs = np.meshgrid(axis, axis, indexing="ij")
    grid = np.stack([xs, ys, np.zeros_like(xs)], axis=-1)  # [a, b] like sig: y along a
    conventions = {
        "axis_order": "sig (N, N, T): first axis y from -wall/2 (bottom) up, second x from "
                      "-wall/2 to +wall/2 (the code's Experiment18m image)",
        "rectified": "yes: t = 0 at the wall (the code pads no bins in front), confocal",
        "bin_width_source": "--bin-width" if bin_width is not None else
                            "the code's 32 ps (the file stores none; --bin-width to change it)",
        "wall": f"{wall:g} m ({wall_source}), {n1} points from -{wall / 2:g} to "
                f"+{wall / 2:g} m",
        "bounces": NO_WALL_RETURN,
    }

    def read(k0, k1):  # (k, first axis, second axis)
        return time_first(data[:, :, k0:k1])

    return build(Layout(source, grid, [read], nt, delta_t, 0.0, lasers=None, file=handle,
                        info={"original_format": "MAT_XIAO18M", "wall_size_m": wall,
                              "wall_return_in_file": False},
                        conventions=conventions))
