"""The phasor-field MATLAB data of Liu et al. (tal's MAT_PHASOR_FIELDS and
MAT_PHASOR_FIELD_DIFFRACTION layouts; ``tal/io/format.py``). Arrays in MATLAB index order.

MAT_PHASOR_FIELDS: a struct ``dataset`` with ``data`` (nl, ns = 1, nt): one sensor point and nl
laser points, ``t`` (nt), ``deltat`` and ``t0`` (metres), ``laserPos`` / ``laserNorm`` (nl × 3),
``cameraPos`` / ``cameraNorm`` (1 × 3), ``laserOrigin`` / ``cameraOrigin`` (the devices), the
device paths inside t; and ``minimalpos``, ``maximalpos``, ``sampling_grid_spacing`` (the
volume). As tal does, the roles are swapped by reciprocity (a path laser → wall → scene → wall →
sensor is the same path backwards): the scanned laser points become the sensor grid and the
one camera point the laser point (the device positions swap with them).

MAT_PHASOR_FIELD_DIFFRACTION: ``rect_data`` (nsy, nsx, nt) on a grid of spacing
``sampling_spacing`` (m), x_i = (i − nsx/2)·spacing (likewise y), ``ts`` the bin width in
seconds, ``SPAD_index`` the (x, y) index of the fixed SPAD point (the laser point after the swap;
0-based, as tal reads it); t starts at 0 at the wall and holds no device paths.
"""

from __future__ import annotations

import numpy as np

from ...errors import CaptureError
from ...units import SPEED_OF_LIGHT
from .build import Layout, build
from .matlab import histograms, numbers, points, scalar


def read_phasor_fields(fields: dict, source: str, handle=None):
    """The capture of a MAT_PHASOR_FIELDS file's variables."""
    dataset = fields.get("dataset")
    if not isinstance(dataset, dict):
        raise CaptureError(f"{source}: 'dataset' is not a struct; a MAT_PHASOR_FIELDS file holds "
                           "the struct 'dataset'")
    where = "dataset."
    data = histograms(dataset, "data", source, 3, where)
    nl, ns, nt = data.shape
    if ns != 1:
        raise CaptureError(f"{source}: dataset.data has shape {data.shape}; it must be (laser "
                           "points, 1 camera point, bins)")
    n_t = scalar(dataset, "t", source, where, required=False)
    if n_t is not None and int(n_t) != nt:
        raise CaptureError(f"{source}: dataset.t says {int(n_t)} bins but dataset.data has {nt}; "
                           "the file does not agree with itself")
    scan = points(numbers(dataset, "laserPos", source, where), nl, "dataset.laserPos", source)
    scan_normals = numbers(dataset, "laserNorm", source, where, required=False)
    if scan_normals is not None:
        scan_normals = points(scan_normals, None, "dataset.laserNorm", source)
        if len(scan_normals) not in (1, nl):
            raise CaptureError(f"{source}: dataset.laserNorm has {len(scan_normals)} normals for "
                               f"{nl} laser points")
    camera = points(numbers(dataset, "cameraPos", source, where), 1, "dataset.cameraPos", source)
    origins = [points(numbers(dataset, n, source, where), 1, where + n, source).reshape(3)
               for n in ("laserOrigin", "cameraOrigin")]
    info = {"original_format": "MAT_PHASOR_FIELDS"}
    volume = {k: numbers(fields, n, source, required=False) for k, n in (
        ("minimal_pos", "minimalpos"), ("maximal_pos", "maximalpos"),
        ("sampling_grid_spacing", "sampling_grid_spacing"))}
    info["volume"] = {k: v.reshape(-1).tolist() for k, v in volume.items() if v is not None}

    def read(k0, k1):
        return np.asarray(data[:, 0, k0:k1], dtype=np.float32).T  # (k, nl)

    return build(Layout(
        source, scan, [read], nt, scalar(dataset, "deltat", source, where),
        scalar(dataset, "t0", source, where), lasers=camera, normals=scan_normals, flag=True,
        laser_device=origins[1], sensor_device=origins[0], info=info, file=handle))


def read_diffraction(fields: dict, source: str, handle=None):
    """The capture of a MAT_PHASOR_FIELD_DIFFRACTION file's variables."""
    data = histograms(fields, "rect_data", source, 3)
    ny, nx, nt = data.shape
    spacing = scalar(fields, "sampling_spacing", source)
    if not spacing > 0:
        raise CaptureError(f"{source}: sampling_spacing is {spacing}; it must be the positive "
                           "grid spacing in metres")
    bin_seconds = scalar(fields, "ts", source)
    if not bin_seconds > 0:
        raise CaptureError(f"{source}: ts is {bin_seconds}; it must be the positive bin width in "
                           "seconds")
    spad = numbers(fields, "SPAD_index", source).reshape(-1)
    if spad.size != 2 or np.any(spad != np.round(spad)):
        raise CaptureError(f"{source}: SPAD_index is {spad.tolist()}; it must be two whole "
                           "indices (x, y)")
    ix, iy = int(spad[0]), int(spad[1])
    if not (0 <= ix < nx and 0 <= iy < ny):
        raise CaptureError(f"{source}: SPAD_index ({ix}, {iy}) is outside the {nx}x{ny} grid")
    x = (np.arange(nx) - nx / 2) * spacing
    y = (np.arange(ny) - ny / 2) * spacing
    xs, ys = np.meshgrid(x, y)  # [y, x], as rect_data's first two axes
    grid = np.stack([xs, ys, np.zeros_like(xs)], axis=-1)
    info = {"original_format": "MAT_PHASOR_FIELD_DIFFRACTION",
            "volume": {"sampling_grid_spacing": spacing}}

    def read(k0, k1):
        return np.moveaxis(np.asarray(data[:, :, k0:k1], dtype=np.float32), -1, 0)

    return build(Layout(source, grid, [read], nt, bin_seconds * SPEED_OF_LIGHT, 0.0,
                        lasers=np.array([[x[ix], y[iy], 0.0]]), info=info, file=handle))
