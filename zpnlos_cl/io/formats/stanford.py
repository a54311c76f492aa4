"""The confocal captures of the f-k migration release (Lindell, Wetzstein and O'Toole,
"Wave-based non-line-of-sight imaging using fast f-k migration", SIGGRAPH 2019;
github.com/computational-imaging/nlos-fk: ``cnlos_reconstruction.m``, ``demo.m``, README),
read as that code reads them.

``meas_*.mat`` holds ``meas`` (y, x, t) ("``meas(ii, jj, :)``", ``% y, x, t`` in ``demo.m``),
raw: time zero is the laser's trigger, not the wall. The calibration lives in a separate
``tof.mat`` whose ``tofgrid`` (y, x) is the time of flight to each scan point in picoseconds;
the release moves each histogram earlier by ``floor(tofgrid / bin)`` bins so that bin 0 is the
light leaving the wall, and keeps the first 512 bins (1024 for the interactive scenes) for its
reconstructions. Here the histograms are moved the same way (bins moved past the end are zeros,
where MATLAB's ``circshift`` wraps them round) and every bin is kept. A meas without its
tofgrid is refused unless the user says it is already rectified. The interactive captures are
4-D, ``meas(frame, y, x, t)`` with ``tof_32.mat`` / ``tof_64.mat``: a sequence of captures of
one geometry.

The files hold no geometry: the code's wall is square (``wall_size``, 2 m for the captured
scenes) with N scan points from −wall/2 to +wall/2 (its sample spacing is ``wall_size/(N − 1)``)
and bins of ``bin_resolution`` (32 ps), so both come from the user (``wall_size`` metres,
``bin_width`` metres of path). Wall frame: the code's front view (``permute``, both spatial
axes flipped, ``imagesc`` ticks from +width to −width) draws ``meas`` as an image, rows top to
bottom and columns left to right; drawn with x to the right and y up that is
``meas(ii, jj, :)`` at x = −wall/2 + (jj − 1)·Δ, y = +wall/2 − (ii − 1)·Δ.
"""

from __future__ import annotations

import numpy as np

from ...errors import CaptureError
from ...units import SPEED_OF_LIGHT
from .build import Layout, build
from .matlab import bins_first, histograms, numbers

FLAGS = {"wall_size": "--wall-size METRES", "bin_width": "--bin-width (e.g. 32ps)"}


def read_meas(fields: dict, source: str, handle=None, *, wall_size=None, bin_width=None,
              tof=None, rectified: bool = False):
    """The confocal capture (or sequence of captures, for a 4-D ``meas``) of an f-k file's
    variables and the conventions applied (a Reading). ``tof``: the variables of its tof.mat
    (``tofgrid``, picoseconds); ``rectified``: the meas is already aligned (bin 0 is the wall)
    and needs no tofgrid."""
    for name, value in (("wall_size", wall_size), ("bin_width", bin_width)):
        if value is None:
            raise CaptureError(f"{source} is a Stanford f-k capture, which holds no "
                               f"{name.replace('_', ' ')}; give it with {FLAGS[name]}")
        if not (np.isfinite(value) and value > 0):
            raise CaptureError(f"{name.replace('_', ' ')} is {value}; give a positive "
                               f"{FLAGS[name]}")
    ndim = len(getattr(fields.get("meas"), "shape", ()))
    if ndim not in (0, 2, 3, 4):  # (MATLAB drops a trailing singleton axis)
        raise CaptureError(f"{source}: meas has {ndim} axes; an f-k capture's meas is (y, x, t), "
                           "or (frame, y, x, t) for the interactive scenes")
    data = histograms(fields, "meas", source, 4 if ndim == 4 else 3)
    frames, (ny, nx, nt) = (data.shape[0], data.shape[1:]) if ndim == 4 else (0, data.shape)
    tofgrid, grid_source = _tofgrid(fields, tof, rectified, source)
    shifts = np.zeros((ny, nx), np.int64)
    info = {"original_format": "MAT_FK", "assumed": {"wall_size_m": wall_size,
                                                      "bin_width_m": bin_width}}
    if tofgrid is not None:
        if tofgrid.shape != (ny, nx):
            raise CaptureError(f"{grid_source}: tofgrid has shape {tofgrid.shape} but meas has "
                               f"{ny}x{nx} wall points; give the tof.mat of this capture")
        bin_ps = bin_width / SPEED_OF_LIGHT * 1e12
        shifts = np.floor(tofgrid / bin_ps + 1e-9).astype(np.int64)
        info["tofgrid_ps"] = {"min": float(tofgrid.min()), "max": float(tofgrid.max())}
    step = wall_size / (nx - 1) if nx > 1 else wall_size
    x = (np.arange(nx) - (nx - 1) / 2) * step
    y = ((ny - 1) / 2 - np.arange(ny)) * step  # row 1 at the top
    xs, ys = np.meshgrid(x, y)
    grid = np.stack([xs, ys, np.zeros_like(xs)], axis=-1)  # [row, column] like meas
    conventions = {
        "axis_order": "meas (y, x, t): rows from +y (top) down, columns from -x to +x"
                      + ("; 4-D meas (frame, y, x, t): a sequence of frames" if frames else ""),
        "rectified": (f"here, from {grid_source}: each histogram moved earlier by "
                      "floor(tofgrid / bin) bins") if tofgrid is not None else
                     "yes: --rectified (bin 0 taken as the wall)",
        "bin_width_source": "--bin-width",
        "wall": f"--wall-size {wall_size:g} m, {nx} points from -{wall_size / 2:g} to "
                f"+{wall_size / 2:g} m, confocal"}

    def reader(frame):
        def read(k0, k1):
            return _shifted(data, frame, shifts, k0, k1, nt)
        return read

    return build(Layout(source, grid, [reader(0 if frames else None)], nt, float(bin_width),
                        0.0, lasers=None, info=info, file=handle, conventions=conventions,
                        n_frames=frames, frame_read=reader if frames else None))


def _tofgrid(fields: dict, tof, rectified: bool, source: str):
    """The tofgrid to rectify with (ps, (y, x)) and where it came from; None when rectified."""
    if tof is not None and rectified:
        raise CaptureError("--tof and --rectified contradict each other: give --tof for a raw "
                           "meas, --rectified for one already aligned")
    if rectified:
        return None, None
    if tof is not None:
        return numbers(tof, "tofgrid", f"{source} (--tof)"), "--tof"
    tofgrid = numbers(fields, "tofgrid", source, required=False)
    if tofgrid is None:
        raise CaptureError(f"{source} is a raw Stanford f-k meas (time zero at the laser, not the "
                           "wall): give its calibration with --tof tof.mat (tofgrid, picoseconds "
                           "to each scan point), or --rectified if it is already aligned")
    return tofgrid, "the file's tofgrid"


def _shifted(data, frame, shifts: np.ndarray, k0: int, k1: int, nt: int) -> np.ndarray:
    """Bins k0..k1−1 of every histogram moved earlier by its shift, as (k, y, x) float32."""
    ny, nx = shifts.shape
    lo, hi = k0 + int(shifts.min()), k1 + int(shifts.max())
    a, b = max(0, lo), min(nt, hi)
    out = np.zeros((k1 - k0, ny, nx), np.float32)
    if a >= b:
        return out
    part = data[:, :, a:b] if frame is None else data[frame, :, :, a:b]
    block = bins_first(part)
    if not shifts.any():
        out[a - lo:b - lo] = block
        return out
    index = np.arange(k0, k1)[:, None, None] + shifts[None] - a  # source bin in block
    inside = (index >= 0) & (index < b - a)
    rows = np.broadcast_to(np.arange(ny)[None, :, None], index.shape)
    cols = np.broadcast_to(np.arange(nx)[None, None, :], index.shape)
    out[inside] = block[index[inside], rows[inside], cols[inside]]
    return out
