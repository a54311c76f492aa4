"""The captures of Ahn et al., "Convolutional approximations to the general non-line-of-sight
imaging operator" (ICCV 2019; github.com/ByeongjooAhn/conv_nlos: README, ``demo.m``,
``lib/lib_convnlos/computeBP.m``, ``computeLCT.m``, ``saveAlbedo.m`` and the mex back-projections
``mex/mexComputeBackprojection_timedelay[_confocal].cpp``), read as that code reads them.

A file (``data/*_transient.mat``, MATLAB v5) holds a struct ``NLOSDATA`` with ``transient``,
``l`` (illumination points, n_l × 3, metres), ``s`` (sensing points, n_s × 3), ``times`` (1 × T,
metres of path), ``delta`` ("ToF resolution (m)"), ``is_confocal`` and ``target_dist`` (the
wall's distance from the hidden object, which sits at the origin), with the code's voxel grids.

* ``transient``: the code flattens ``permute(transient, [3 2 1])`` and the mex reads histogram
  (l, s) at ``n_t·(s + n_s·l)`` (0-based): ``transient(l, s, :)`` for a non-confocal capture
  (n_l × n_s × T), and for a confocal one (the release's files: N × N × T with N² rows of ``l``)
  ``transient(i, j, :)`` is laser row ``(i − 1)·N + j`` of ``l`` (1-based).
* Time: bin k (0-based) is the path ``times(1) + k·delta`` (the mex: ``idx_r = (r − tbin1) /
  delta`` with ``tbin1 = times(1)`` and r the wall → voxel → wall path); the README asks for
  transients rectified so that the direct component starts at t = 0 (no device paths).
* Wall: the mex puts the wall at ``z_wall = l(1, 3)`` and the hidden scene below it
  (``lastz = z_wall − t/2``); ``saveAlbedo`` draws the front view x to the right and y up
  (``max`` over z of ``rho(:, end:-1:1, :)``, transposed). Kept so: a wall point (x, y, z_wall)
  is (x, y) on the wall and a depth z_wall − z is z here (the file's x and y, not mirrored).
"""

from __future__ import annotations

import numpy as np

from ...capture.plausibility import check_bin_width
from ...errors import CaptureError
from .build import Layout, build
from .matlab import field, histograms, numbers, points, scalar, time_first

WHERE = "NLOSDATA."
WALL_TOLERANCE = 1e-6  # metres: how far a point may sit off the wall plane z = z_wall
NO_WALL_RETURN = ("no wall return in the file: the release's transients hold no direct light "
                  "(zeros "
                  "before the hidden scene's); --remove-first-bounce would remove the hidden "
                  "scene's light")


def read_convnlos(fields: dict, source: str, handle=None):
    """The capture (confocal, or one per illumination point) of an Ahn et al. file's
    ``NLOSDATA`` and the conventions applied (a Reading)."""
    data = field(fields, "NLOSDATA", source)
    if not isinstance(data, dict):
        raise CaptureError(f"{source}: NLOSDATA is not a struct; the file is not a ConvNLOS "
                           "capture")
    confocal = scalar(data, "is_confocal", source, WHERE)
    if confocal not in (0.0, 1.0):
        raise CaptureError(f"{source}: NLOSDATA.is_confocal is {confocal:g}; it must be 1 "
                           "(confocal) or 0 (5-D scan)")
    transient = histograms(data, "transient", source, 3, WHERE)
    n1, n2, nt = transient.shape
    lasers = points(numbers(data, "l", source, WHERE), n1 * n2 if confocal else n1,
                    "NLOSDATA.l", source)
    sensors = None if confocal else points(numbers(data, "s", source, WHERE), n2,
                                           "NLOSDATA.s", source)
    if confocal:
        numbers(data, "s", source, WHERE)  # the code's layout has it (equal to l)
    delta = scalar(data, "delta", source, WHERE)
    check_bin_width(delta, source, "NLOSDATA.delta (metres of path)")
    t_start = _t_start(numbers(data, "times", source, WHERE), delta, nt, source)
    z_wall = float(lasers[0, 2])
    for name, p in (("l", lasers), ("s", sensors)):
        if p is not None and np.max(abs(p[:, 2] - z_wall)) > WALL_TOLERANCE:
            raise CaptureError(f"{source}: NLOSDATA.{name} does not lie on the wall plane "
                               f"z = {z_wall:g} m (l(1, 3)); the code needs a planar wall "
                               "parallel to x and y")
    target = scalar(data, "target_dist", source, WHERE, required=False)
    info = {"original_format": "MAT_CONVNLOS", "wall_z_m": z_wall, "wall_return_in_file": False}
    if target is not None:
        info["target_dist_m"] = target
    def flat(p):
        return np.concatenate([p[:, :2], np.zeros((len(p), 1))], axis=1)
    conventions = {
        "axis_order": ("transient (N, N, T): transient(i, j, :) is l((i-1)*N + j, :)"
                       if confocal else "transient (n_l, n_s, T): transient(l, s, :)"),
        "rectified": f"yes: bin k at times(1) + k*delta = {t_start:.4g} m + k*{delta:.4g} m",
        "bin_width_source": "the file's delta (metres of path)",
        "wall": f"z = {z_wall:g} m in the file (l(1, 3)); the hidden scene below it, its depth "
                "z_wall - z here; x and y as stored",
        "bounces": NO_WALL_RETURN,
    }
    if confocal:
        grid = flat(lasers).reshape(n1, n2, 3)  # [i, j] like transient

        def read(k0, k1):  # (k, i, j)
            return time_first(transient[:, :, k0:k1])

        return build(Layout(source, grid, [read], nt, delta, t_start, lasers=None, file=handle,
                            info=info, conventions=conventions))

    def reader(li):
        def read(k0, k1):  # (k, s)
            return np.asarray(transient[li, :, k0:k1], dtype=np.float32).T
        return read

    return build(Layout(source, flat(sensors), [reader(li) for li in range(n1)], nt, delta,
                        t_start, lasers=flat(lasers), file=handle, info=info,
                        conventions=conventions))


def _t_start(times: np.ndarray, delta: float, nt: int, source: str) -> float:
    """times(1), after checking that ``times`` holds the T bins, ``delta`` apart."""
    times = times.reshape(-1)
    if len(times) != nt:
        raise CaptureError(f"{source}: NLOSDATA.times has {len(times)} values but transient "
                           f"has {nt} bins; they must agree")
    steps = np.diff(times)
    if nt > 1 and np.max(abs(steps - delta)) > 1e-6 * delta + 1e-12:
        raise CaptureError(f"{source}: NLOSDATA.times is not evenly spaced by delta "
                           f"({delta:g} m; its steps run {steps.min():g} to {steps.max():g}); "
                           "they must be the same unit, metres of path")
    return float(times[0])
