"""Z-NLOS HDF5 captures (HDF5_ZNLOS, the Zaragoza NLOS dataset), read as the dataset's own
readers read them: the C++ loader (github.com/mjgalindo/nlos_loader, ``dataset_loader.hpp``,
``nlos_loader.hpp``, README) and the MATLAB ``NLOSData`` class (a copy in
github.com/computational-imaging/nlos-dlct, ``matlab/NLOSData.m``).

``data`` holds the histograms with their axes in one of two orders. The root attribute
``data order`` says which: ``column-major`` (a MATLAB writer; h5py sees every axis reversed) or
``row-major`` (a C/NumPy writer); without it the order is the one whose axes match the stored
grids. In h5py's view:

* column-major, "channels first": ``([colours,] t, bounces, s1, s2[, l1, l2])``;
* row-major, "spatial first": ``([l1, l2,] s1, s2, bounces, t[, colours])``.

The colour axis is absent in 4-D (confocal) and 6-D (exhaustive) data and present in 5-D and
7-D data. Some writers put the laser axes next to the bounces instead (``(c, t, b, l1, l2, s1,
s2)``); the grids' shapes decide, and where both orders fit (equal grids) the documented one is
taken. ``data[..., i, j, ...]`` is the sensor point stored at ``[i, j]`` of
``cameraGridPositions`` (a grid stored (3, s1, s2), or (s1, s2, 3) row-major), and likewise for
the laser axes and ``laserGridPositions``. Colours are summed; bounces are summed from the
element ``third_bounce`` (an attribute of ``data``, 1 if absent) on, leaving out the element
before it (the wall's own return), as the readers' "sum" does. Positions, ``cameraPosition`` /
``laserPosition`` (the devices), ``deltaT`` and ``t0`` are metres in the dataset's world frame,
with the device paths inside t. The wall faces the devices and the hidden volume
(``hiddenVolumePosition``); stored normals that face away are not followed (a warning).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...errors import CaptureError
from ..hdf5 import _array, _scalar
from .build import Layout, build
from .tal import histogram_dataset

ORDERS = {"column-major": False, "row-major": True}  # 'data order' -> spatial axes first


@dataclass(frozen=True)
class Axes:
    """Where each axis of ``data`` is (None: absent)."""

    spatial_first: bool
    time: int
    bounce: int
    colour: int | None
    sensor: tuple
    laser: tuple | None

    def describe(self, ndim: int) -> str:
        names = [""] * ndim
        names[self.time], names[self.bounce] = "t", "bounces"
        if self.colour is not None:
            names[self.colour] = "colours"
        names[self.sensor[0]], names[self.sensor[1]] = "s1", "s2"
        if self.laser is not None:
            names[self.laser[0]], names[self.laser[1]] = "l1", "l2"
        return f"({', '.join(names)}), {'spatial' if self.spatial_first else 'channels'} first"


def _axes(ndim: int, spatial_first: bool, lasers_inward: bool) -> Axes:
    colour = ndim in (5, 7)
    pairs = [(0, 1), (2, 3)] if ndim in (6, 7) else [(0, 1)]
    if spatial_first:  # (l1, l2, s1, s2, b, t[, c]) or (s1, s2, l1, l2, b, t[, c])
        outer, inner = pairs[0], pairs[-1]
        start = 0
        time, bounce = 2 * len(pairs) + 1, 2 * len(pairs)
        col = ndim - 1 if colour else None
    else:  # ([c,] t, b, s1, s2, l1, l2) or ([c,] t, b, l1, l2, s1, s2)
        start = 3 if colour else 2
        inner, outer = pairs[0], pairs[-1]
        time, bounce = (1, 2) if colour else (0, 1)
        col = 0 if colour else None
    inner = tuple(start + a for a in inner)
    outer = tuple(start + a for a in outer)
    if len(pairs) == 1:
        return Axes(spatial_first, time, bounce, col, inner, None)
    sensor, laser = (outer, inner) if lasers_inward else (inner, outer)
    return Axes(spatial_first, time, bounce, col, sensor, laser)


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


def _data_order(f, source: str) -> str | None:
    value = f.attrs.get("data order")
    if value is None:
        return None
    if isinstance(value, np.ndarray):
        value = value.reshape(-1)[0] if value.size else ""
    text = (value.decode("utf-8", "replace") if isinstance(value, bytes) else str(value))
    text = text.strip().lower()
    if text not in ORDERS:
        raise CaptureError(f"{source}: the 'data order' attribute is {text!r}; the Z-NLOS "
                           "readers know 'row-major' and 'column-major'")
    return text


def find_axes(shape: tuple, sensors: tuple, lasers: tuple | None, order: str | None,
              source: str) -> Axes:
    """The axes of a ``data`` of ``shape`` whose grids have ``sensors`` / ``lasers`` points."""
    ndim = len(shape)
    if ndim not in (4, 5, 6, 7):
        raise CaptureError(f"{source}: Z-NLOS 'data' has shape {shape}; it must have 4 or 5 "
                           "axes (confocal) or 6 or 7 (single laser or exhaustive)")
    if ndim in (6, 7) and lasers is None:
        raise CaptureError(f"{source}: field 'laserGridPositions' is missing; a {ndim}-axis "
                           "Z-NLOS capture needs its laser points")
    firsts = (False, True) if order is None else (ORDERS[order],)
    fits = [a for first in firsts for inward in ((False, True) if ndim in (6, 7) else (False,))
            for a in [_axes(ndim, first, inward)]
            if tuple(shape[i] for i in a.sensor) == sensors
            and (a.laser is None or tuple(shape[i] for i in a.laser) == lasers)]
    if not fits:
        said = "" if order is None else f" (its 'data order' attribute says {order})"
        raise CaptureError(f"{source}: Z-NLOS 'data' of shape {shape} does not match the "
                           f"{sensors[0]}x{sensors[1]} cameraGridPositions"
                           + ("" if lasers is None else f" and {lasers[0]}x{lasers[1]} "
                              "laserGridPositions") + f" in any layout{said}")
    if len({a.spatial_first for a in fits}) > 1:
        raise CaptureError(f"{source}: Z-NLOS 'data' of shape {shape} fits both layouts (channels "
                           "first and spatial first) and the file has no 'data order' attribute "
                           "to say which; the file is ambiguous")
    return fits[0]  # the documented laser order where both fit


def read_znlos(f, source: str):
    """The capture of an open Z-NLOS HDF5 file (confocal, single laser or exhaustive) and the
    conventions applied (a Reading)."""
    data = histogram_dataset(f, "data", source)
    sensors = _spatial(_array(f, "cameraGridPositions", source), "cameraGridPositions", source)
    normals = _array(f, "cameraGridNormals", source, required=False)
    laser_grid = _array(f, "laserGridPositions", source, required=False)
    lasers = None if laser_grid is None or data.ndim in (4, 5) else \
        _spatial(laser_grid, "laserGridPositions", source)
    order = _data_order(f, source)
    axes = find_axes(data.shape, sensors.shape[:2], None if lasers is None else lasers.shape[:2],
                     order, source)
    confocal_flag = _scalar(f, "isConfocal", source, required=False)
    if confocal_flag is not None and bool(confocal_flag) != (axes.laser is None):
        raise CaptureError(f"{source}: isConfocal is {bool(confocal_flag)} but 'data' has "
                           f"{data.ndim} axes; the file does not agree with itself")
    third = int(np.asarray(data.attrs.get("third_bounce", 1)).reshape(-1)[0])
    first_bounce = third if 0 <= third < data.shape[axes.bounce] else 0
    if axes.laser is None:
        reads = [_reader(data, axes, None, first_bounce)]
    else:
        reads = [_reader(data, axes, (i, j), first_bounce) for i in range(lasers.shape[0])
                 for j in range(lasers.shape[1])]
        lasers = lasers.reshape(-1, 3)
    layout = axes.describe(data.ndim)
    info = {"original_format": "HDF5_ZNLOS", "layout": f"{data.ndim} axes, {layout}"}
    volume = {k: _array(f, n, source, required=False) for k, n in (
        ("center", "hiddenVolumePosition"), ("rotation", "hiddenVolumeRotation"),
        ("size", "hiddenVolumeSize"))}
    info["volume"] = {k: v.reshape(-1).tolist() for k, v in volume.items() if v is not None}
    devices = [_array(f, n, source) for n in ("laserPosition", "cameraPosition")]
    for name, value in zip(("laserPosition", "cameraPosition"), devices):
        if value.size != 3:
            raise CaptureError(f"{source}: {name} must be one point (x, y, z), got shape "
                               f"{value.shape}")
    scene = volume["center"].reshape(3) if volume["center"] is not None and \
        volume["center"].size == 3 else None
    conventions = {
        "axis_order": f"data {layout}, "
                      + (f"as its 'data order' attribute ({order}) says" if order else
                         "decided by the grids' shapes (no 'data order' attribute)"),
        "bounces": f"summed from element {first_bounce} on (third_bounce); colours summed",
        "rectified": "no: the device paths are inside t (removed per wall point)",
        "bin_width_source": "the file's deltaT (metres)"}
    return build(Layout(
        source, sensors, reads, int(data.shape[axes.time]), _scalar(f, "deltaT", source),
        _scalar(f, "t0", source), lasers=lasers, normals=normals, flag=True,
        laser_device=devices[0].reshape(3), sensor_device=devices[1].reshape(3), info=info,
        file=f, trust_devices=True, scene=scene, conventions=conventions))


def _reader(data, axes: Axes, laser: tuple | None, first_bounce: int):
    """Bins k0..k1−1 of one laser's histograms (all, when confocal) as (k, s1, s2)."""
    def read(k0, k1):
        key = [slice(None)] * data.ndim
        key[axes.time] = slice(k0, k1)
        key[axes.bounce] = slice(first_bounce, None)
        if laser is not None:
            key[axes.laser[0]], key[axes.laser[1]] = laser
        kept = [a for a in range(data.ndim) if laser is None or a not in axes.laser]
        block = np.asarray(data[tuple(key)], dtype=np.float32)
        summed = [a for a in (axes.colour, axes.bounce) if a is not None]
        block = block.sum(axis=tuple(kept.index(a) for a in summed))
        rest = [a for a in kept if a not in summed]
        return np.transpose(block, [rest.index(a) for a in (axes.time, *axes.sensor)])
    return read
