"""The confocal long-range captures of Wu et al., "Non-line-of-sight imaging over 1.43 km"
(PNAS 118, 2021; github.com/nzhang1218/NLOS_imaging_over_1.43km: ``demo_NLOS_over_1400m.m``,
``fcns/sp1400.m``, ``fcns/draw3D.m``, README), read as that code reads them.

A file (``H.mat``, ``mannequin.mat``; MATLAB v5) holds ``sig_in`` (N × N × T, double or uint8:
"the temporal distribution (histogram) of arrival photons at each pixel", README), ``timeRes``
(the TDC's bin, seconds: 3.2e-11), ``width`` (half the scanned side, metres: 0.425),
``pulsewidth`` (the whole system's timing jitter, a full width at half maximum; the README says
seconds but ``sp1400.m`` multiplies it by 1e-12 and the files hold 702 and 794: picoseconds) and
``radius`` (the laser spot's radius on the wall, metres, for the code's Gaussian beam spot).

* Time: the code's depth axis is ``tic_z = linspace(0, timeRes·(T − 1)·c/2, T)`` (demo, line 40)
  and its forward model is the light cone from t = 0 at the wall (``definePsf``): bin k is the
  path t = k·timeRes·c from the wall point and back (rectified, confocal, no device paths).
* Wall: ``tic_x = linspace(-width, width, size(data, 1))``, ``tic_y`` the same along the second
  axis (demo, lines 38–39): N points, spacing 2·width/(N − 1).
* Orientation: ``sp1400`` hands back ``ximage(t, b, a)`` for ``sig_in(a, b, t)`` (its two
  permutes, lines 8–10, and ``spiral_tap``'s last two); ``draw3D`` takes ``max`` over t and plots
  ``scatter3(depth, tic_X, tic_Y)`` with ``meshgrid(tic_x, tic_y)``: the first axis on tic_x,
  the second on tic_y, vertical. MATLAB's default 3-D view (azimuth −37.5°, the code sets no
  other) looks from the wall's side into the scene with tic_y up and tic_x running to the left.
  Seen so with x to the right and y up: ``sig_in(a, b, :)`` (1-based) is the wall point
  x = width − (a − 1)·Δ, y = −width + (b − 1)·Δ.
* Preprocessing the code always applies: ``data(data < 0) = 0`` (``sp1400.m`` line 6; ``H.mat``
  holds a few negative counts): applied here, as the data's own clean-up. Its t² weighting
  (line 9) and beam-spot and jitter kernels belong to its reconstruction and are not applied;
  the jitter and the spot are recorded in ``scene_info`` (``system_jitter_fwhm_m``/``_ps``,
  ``beam_radius_m``) for the defaults to use.
"""

from __future__ import annotations

import numpy as np

from ...capture.model import JITTER_KEY
from ...errors import CaptureError
from ...units import SPEED_OF_LIGHT
from .build import Layout, build
from .matlab import bins_first, scalar, square_scan

JITTER_PS = (1.0, 1e5)  # a plausible system jitter, picoseconds (the files: 702 and 794)
TIME_RES_S = (1e-14, 1e-8)  # a plausible TDC bin, seconds (the files: 3.2e-11)
NO_WALL_RETURN = ("no wall return in the file: the release's files are gated (their first light is "
                  "the hidden scene's) and sp1400.m trims nothing; "
                  "--remove-first-bounce would remove the hidden scene's light")


def read_wu(fields: dict, source: str, handle=None):
    """The confocal capture of a Wu et al. 2021 file's variables and the conventions applied
    (a Reading)."""
    data = square_scan(fields, "sig_in", source, "Wu et al.'s code scans square N x N walls "
                       "(one width for both axes)")
    n1, n2, nt = data.shape
    time_res = scalar(fields, "timeRes", source)
    if not TIME_RES_S[0] <= time_res <= TIME_RES_S[1]:
        raise CaptureError(f"{source}: timeRes is {time_res:g}; Wu et al.'s files give the TDC "
                           "bin in seconds (3.2e-11 for 32 ps): it looks like another unit "
                           "(picoseconds?)")
    width = scalar(fields, "width", source)
    if not width > 0:
        raise CaptureError(f"{source}: width is {width:g}; it must be half the scanned wall's "
                           "side in metres (the release's files hold 0.425)")
    info = {"original_format": "MAT_WU2021", "width_m": width, "wall_return_in_file": False}
    jitter = scalar(fields, "pulsewidth", source, required=False)
    if jitter is not None:
        if not JITTER_PS[0] <= jitter <= JITTER_PS[1]:
            raise CaptureError(f"{source}: pulsewidth is {jitter:g}; Wu et al.'s code reads it "
                               "as picoseconds (pulseWidth*1e-12, sp1400.m), the files hold 702 "
                               "and 794: give the jitter in picoseconds")
        info["system_jitter_fwhm_ps"] = jitter
        info[JITTER_KEY] = jitter * 1e-12 * SPEED_OF_LIGHT
    radius = scalar(fields, "radius", source, required=False)
    if radius is not None:
        if not 0 < radius <= 10 * width:
            raise CaptureError(f"{source}: radius is {radius:g}; it must be the laser spot's "
                               f"radius on the wall in metres (the files hold 0.14 for a "
                               f"{2 * width:g} m wall)")
        info["beam_radius_m"] = radius
    step = 2 * width / (n1 - 1) if n1 > 1 else 2 * width
    a = np.arange(n1)
    xs, ys = np.meshgrid(width - a * step, -width + a * step, indexing="ij")
    grid = np.stack([xs, ys, np.zeros_like(xs)], axis=-1)  # [a, b] like sig_in
    conventions = {
        "axis_order": "sig_in (N, N, T): first axis x from +width to -width, second y from "
                      "-width to +width (the code's 3-D view from the wall, tic_y up)",
        "rectified": "yes: t = 0 at the wall (the code's tic_z starts at 0), confocal",
        "bin_width_source": f"the file's timeRes ({time_res * 1e12:.4g} ps)",
        "wall": f"2 x width = {2 * width:g} m, {n1} points from -{width:g} to +{width:g} m",
        "preprocessing": "negative counts set to 0 (sp1400.m does so always)",
        "bounces": NO_WALL_RETURN,
    }
    if jitter is not None:
        conventions["jitter"] = (f"{jitter:.4g} ps FWHM (pulsewidth), "
                                 f"{info[JITTER_KEY] * 1000:.4g} mm of path")

    def read(k0, k1):  # (k, first axis, second axis)
        block = bins_first(data[:, :, k0:k1])
        return np.maximum(block, 0.0)

    return build(Layout(source, grid, [read], nt, time_res * SPEED_OF_LIGHT, 0.0, lasers=None,
                        file=handle, info=info, conventions=conventions))
