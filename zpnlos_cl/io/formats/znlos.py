"""Z-NLOS HDF5 captures (HDF5_ZNLOS, the Zaragoza dataset; tal's ``format.py`` converter).

``data`` holds the histograms in one of two orders, channels first or spatial first (the whole
axis order reversed, as a column-major writer stores it):

* exhaustive / single laser, 7 axes: (colours, t, bounces, s1, s2, l1, l2) or
  (l2', l1', s2', s1', bounces, t, colours);
* confocal, 5 axes: (colours, t, bounces, s1, s2) or (s2', s1', bounces, t, colours).

Colours and bounces are summed. The sensor axes map to ``cameraGridPositions`` in the order they
are stored: ``data[..., i, j, ...]`` is the sensor point ``cameraGridPositions[:, i, j]`` (a
grid stored (3, s1, s2), or (s1, s2, 3) in the reversed layout); the laser axes map to
``laserGridPositions`` the same way. Positions, ``cameraPosition`` / ``laserPosition`` (the
devices), ``deltaT`` and ``t0`` are metres in the dataset's world frame, with the device paths
inside t; the wall normals are ``cameraGridNormals``. The layout is told apart by which end of
``data`` matches the stored grids' shapes (never by the file name).
"""

from __future__ import annotations

import numpy as np

from ...errors import CaptureError
from ..hdf5 import _array, _scalar
from .build import Layout, build
from .tal import histogram_dataset


def _spatial(grid: np.ndarray, name: str, source: str) -> np.ndarray:
    """A stored (3, A, B) or (A, B, 3) position grid as (A, B, 3), its axes in stored order."""
    if grid.ndim == 3 and grid.shape[-1] == 3 and grid.shape[0] != 3:
        return grid
    if grid.ndim == 3 and grid.shape[0] == 3:
        return np.moveaxis(grid, 0, -1)
    if grid.ndim == 2 and 3 in grid.shape:  # a single point or a list: (3, 1) / (1, 3)
        points = grid if grid.shape[-1] == 3 else grid.T
        return points.reshape(points.shape[0], 1, 3)
    if grid.size == 3:
        return grid.reshape(1, 1, 3)
    raise CaptureError(f"{source}: {name} has shape {grid.shape}; it must be (3, A, B) or "
                       "(A, B, 3) positions")


def read_znlos(f, source: str):
    """The capture of an open Z-NLOS HDF5 file (confocal, single laser or exhaustive)."""
    data = histogram_dataset(f, "data", source)
    sensors = _spatial(_array(f, "cameraGridPositions", source), "cameraGridPositions", source)
    normals = _array(f, "cameraGridNormals", source, required=False)
    laser_grid = _array(f, "laserGridPositions", source, required=False)
    shape, s = data.shape, sensors.shape[:2]
    if data.ndim == 5:
        forward, backward = shape[3:5] == s, shape[0:2] == s
        lasers = None
    elif data.ndim == 7:
        if laser_grid is None:
            raise CaptureError(f"{source}: field 'laserGridPositions' is missing; a 7-axis "
                               "Z-NLOS capture needs its laser points")
        lasers = _spatial(laser_grid, "laserGridPositions", source)
        ls = lasers.shape[:2]
        forward = shape[3:5] == s and shape[5:7] == ls
        backward = shape[2:4] == s and shape[0:2] == ls
    else:
        raise CaptureError(f"{source}: Z-NLOS 'data' has shape {shape}; it must have 5 axes "
                           "(confocal) or 7 (single laser or exhaustive)")
    if forward == backward:
        raise CaptureError(f"{source}: Z-NLOS 'data' of shape {shape} does not match the "
                           f"{s[0]}x{s[1]} cameraGridPositions in either layout"
                           if not forward else
                           f"{source}: Z-NLOS 'data' of shape {shape} fits both layouts; the "
                           "file is ambiguous")
    n_bins = shape[1] if forward else shape[-2]
    if data.ndim == 5:
        reads = [_confocal_read(data, forward)]
    else:
        reads = [_laser_read(data, forward, i, j) for i in range(lasers.shape[0])
                 for j in range(lasers.shape[1])]
        lasers = lasers.reshape(-1, 3)
    confocal_flag = _scalar(f, "isConfocal", source, required=False)
    if confocal_flag is not None and bool(confocal_flag) != (data.ndim == 5):
        raise CaptureError(f"{source}: isConfocal is {bool(confocal_flag)} but 'data' has "
                           f"{data.ndim} axes; the file does not agree with itself")
    info = {"original_format": "HDF5_ZNLOS",
            "layout": f"{data.ndim} axes, {'channels' if forward else 'spatial'} first"}
    volume = {k: _array(f, n, source, required=False) for k, n in (
        ("center", "hiddenVolumePosition"), ("rotation", "hiddenVolumeRotation"),
        ("size", "hiddenVolumeSize"))}
    info["volume"] = {k: v.reshape(-1).tolist() for k, v in volume.items() if v is not None}
    devices = [_array(f, n, source) for n in ("laserPosition", "cameraPosition")]
    for name, value in zip(("laserPosition", "cameraPosition"), devices):
        if value.size != 3:
            raise CaptureError(f"{source}: {name} must be one point (x, y, z), got shape "
                               f"{value.shape}")
    return build(Layout(
        source, sensors, reads, int(n_bins), _scalar(f, "deltaT", source),
        _scalar(f, "t0", source), lasers=lasers, normals=normals, flag=True,
        laser_device=devices[0].reshape(3), sensor_device=devices[1].reshape(3), info=info,
        file=f))


def _confocal_read(data, forward: bool):
    def read(k0, k1):
        if forward:  # (colours, t, bounces, s1, s2)
            return np.asarray(data[:, k0:k1], dtype=np.float32).sum(axis=(0, 2))
        block = np.asarray(data[:, :, :, k0:k1], dtype=np.float32).sum(axis=(2, 4))  # (s1, s2, k)
        return np.moveaxis(block, -1, 0)
    return read


def _laser_read(data, forward: bool, i: int, j: int):
    def read(k0, k1):
        if forward:  # (colours, t, bounces, s1, s2, l1, l2)
            return np.asarray(data[:, k0:k1, :, :, :, i, j], dtype=np.float32).sum(axis=(0, 2))
        block = np.asarray(data[i, j, :, :, :, k0:k1], dtype=np.float32).sum(axis=(2, 4))
        return np.moveaxis(block, -1, 0)
    return read
