"""The Stanford confocal MATLAB captures (f-k migration, Lindell et al. 2019; LCT, O'Toole et al.
2018): ``meas`` (ny, nx, nt) in MATLAB index order, and where present ``tofgrid`` (ny, nx), the
calibrated time of flight of each wall point in picoseconds (also shipped as a separate
``tof.mat``).

The files hold no geometry: their code assumes a square wall (2 m for the f-k data) sampled at
pixel centres and bins of a fixed width (32 ps), so both come from the user (``wall_size``
metres, ``bin_width`` metres of path). Rows of ``meas`` are taken as increasing y and columns as
increasing x, the wall centred on the origin (not confirmed against a real file). With a
``tofgrid``, wall point p's histogram is moved earlier by floor(tof_p / bin) bins, as the f-k
code does, so that bin 0 is the light leaving the wall (bins moved past the end are zeros, not
wrapped round as MATLAB's circshift wraps them); without one, bin 0 is taken to be t = 0 at the
wall already. The capture is confocal, with no device paths.
"""

from __future__ import annotations

import numpy as np

from ...capture.model import wall_axis
from ...errors import CaptureError
from ...units import SPEED_OF_LIGHT
from .build import Layout, build
from .matlab import histograms, numbers

FLAGS = {"wall_size": "--wall-size METRES", "bin_width": "--bin-width (e.g. 32ps)"}


def read_meas(fields: dict, source: str, handle=None, *, wall_size=None, bin_width=None,
              tof=None):
    """The confocal capture of an f-k / LCT file's variables. ``tof``: the variables of a
    separate tof.mat (its ``tofgrid`` is used instead of the file's own)."""
    for name, value in (("wall_size", wall_size), ("bin_width", bin_width)):
        if value is None:
            raise CaptureError(f"{source} is a Stanford f-k / LCT capture, which holds no "
                               f"{name.replace('_', ' ')}; give it with {FLAGS[name]}")
        if not (np.isfinite(value) and value > 0):
            raise CaptureError(f"{name.replace('_', ' ')} is {value}; give a positive "
                               f"{FLAGS[name]}")
    data = histograms(fields, "meas", source, 3)
    ny, nx, nt = data.shape
    grid_source = source if tof is None else f"{source} (--tof)"
    tofgrid = numbers(tof if tof is not None else fields, "tofgrid", grid_source,
                      required=tof is not None)
    shifts = np.zeros((ny, nx), np.int64)
    info = {"original_format": "MAT_FK", "assumed": {"wall_size_m": wall_size,
                                                      "bin_width_m": bin_width}}
    if tofgrid is not None:
        if tofgrid.shape != (ny, nx):
            raise CaptureError(f"{grid_source}: tofgrid has shape {tofgrid.shape} but meas has "
                               f"{ny}x{nx} wall points; they must agree")
        bin_ps = bin_width / SPEED_OF_LIGHT * 1e12
        shifts = np.floor(tofgrid / bin_ps + 1e-9).astype(np.int64)
        info["tofgrid_ps"] = {"min": float(tofgrid.min()), "max": float(tofgrid.max())}
    x, y = wall_axis(wall_size, nx), wall_axis(wall_size * ny / nx, ny)
    xs, ys = np.meshgrid(x, y)
    grid = np.stack([xs, ys, np.zeros_like(xs)], axis=-1)  # [y, x] like meas

    def read(k0, k1):
        lo, hi = k0 + int(shifts.min()), k1 + int(shifts.max())
        a, b = max(0, lo), min(nt, hi)
        out = np.zeros((k1 - k0, ny, nx), np.float32)
        if a >= b:
            return out
        block = np.moveaxis(np.asarray(data[:, :, a:b], dtype=np.float32), -1, 0)
        if not shifts.any():
            out[a - lo:b - lo] = block
            return out
        index = np.arange(k0, k1)[:, None, None] + shifts[None] - a  # source bin in block
        inside = (index >= 0) & (index < b - a)
        rows, cols = np.broadcast_to(np.arange(ny)[None, :, None], index.shape), \
            np.broadcast_to(np.arange(nx)[None, None, :], index.shape)
        out[inside] = block[index[inside], rows[inside], cols[inside]]
        return out

    return build(Layout(source, grid, [read], nt, float(bin_width), 0.0, lasers=None, info=info,
                        file=handle))
