"""The confocal captures of the light-cone-transform release (O'Toole, Lindell and Wetzstein,
"Confocal non-line-of-sight imaging based on the light-cone transform", Nature 555, 2018; its
``confocal_nlos_code/cnlos_reconstruction.m`` and ``data_*.mat``), read as that code reads them.

A file holds ``rect_data`` (N × N × M, uint16 in the release, MATLAB v5 or v7.3) and ``width``
(half the scanned wall's side, metres), and nothing else: the histograms are "pre-rectified
(i.e., direct component starts at the first time bin) and cropped", the scan is confocal, and
the code's ``bin_resolution = 4e-12`` is the bin width (4 ps; ``--bin-width`` overrides it).
The code sets the first 600 bins to zero before reconstructing (``z_trim``, the direct light of
its gated detector); that is a processing choice, named in the conventions, not applied here: a
reconstruction gates the wall's own return by default (its ``first_bounce`` option).

Wall frame: the code draws its front view with ``data = permute(rect_data, [3 2 1])``, the first
axis reversed (``vol(:, :, end:-1:1)``) and ``imagesc`` ticks from −width to +width, so that the
picture has ``rect_data``'s first axis running right to left and its second axis top to bottom.
Drawn with x to the right and y up, that picture is x = +width … −width along the first axis and
y = +width … −width along the second: ``rect_data(i, j, :)`` is the wall point
x = width − (i − 1)·Δ, y = width − (j − 1)·Δ with Δ = 2·width/(N − 1) (the code's ticks span
−width to +width with N samples).
"""

from __future__ import annotations

import numpy as np

from ...errors import CaptureError
from ...units import SPEED_OF_LIGHT
from .build import Layout, build
from .matlab import scalar, square_scan, time_first

RELEASE_BIN_S = 4e-12  # the release's bin_resolution
RELEASE_TRIM_BINS = 600  # the release's z_trim


def read_lct(fields: dict, source: str, handle=None, *, bin_width: float | None = None):
    """The confocal capture of an LCT release file's variables and the conventions applied (a
    Reading); ``bin_width`` (metres of path) replaces the release's 4 ps."""
    data = square_scan(fields, "rect_data", source, "the light-cone transform release scans "
                       "square N x N walls (its code assumes it)")
    n1, n2, nt = data.shape
    width = scalar(fields, "width", source)
    if not width > 0:
        raise CaptureError(f"{source}: width is {width:g}; it must be half the scanned wall's "
                           "side in metres (the release's files hold 0.2 to 0.4)")
    source_of_bin = "--bin-width" if bin_width is not None else \
        "the release's 4 ps (the file stores none; --bin-width to change it)"
    delta_t = RELEASE_BIN_S * SPEED_OF_LIGHT if bin_width is None else float(bin_width)
    axis = np.linspace(width, -width, n1)  # along each of rect_data's first two axes
    xs, ys = np.meshgrid(axis, axis, indexing="ij")
    grid = np.stack([xs, ys, np.zeros_like(xs)], axis=-1)
    trim = (f"the release sets the first {RELEASE_TRIM_BINS} bins "
            f"({RELEASE_TRIM_BINS * RELEASE_BIN_S * 1e9:.3g} ns at its 4 ps) to zero before "
            "reconstructing (the direct light); read as stored, and a reconstruction gates each "
            "wall point's own return by default (--keep-first-bounce keeps it, --t-range trims)")
    conventions = {
        "axis_order": "rect_data (N, N, T): first axis x from +width to -width, second y from "
                      "+width to -width (the release's front view)",
        "rectified": "yes: the release's files are pre-rectified (t = 0 at the wall)",
        "bin_width_source": source_of_bin,
        "wall": f"2 x width = {2 * width:g} m, confocal",
        "direct_light": trim if nt > RELEASE_TRIM_BINS else f"{trim} (this file has {nt} bins)"}

    def read(k0, k1):  # (k, first axis, second axis)
        return time_first(data[:, :, k0:k1])

    return build(Layout(source, grid, [read], nt, delta_t, 0.0, lasers=None, file=handle,
                        info={"original_format": "MAT_LCT", "width_m": width},
                        conventions=conventions))
