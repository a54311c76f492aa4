"""tal's HDF5 captures (HDF5_TAL, as ``tal`` / ``mitransient`` write them).

One dataset per field (``tal/io/capture_data.py``): ``H`` with ``H_format``

* T_Sx_Sy (1): H (T, Sx, Sy), sensor grid X_Y_3 (Sx, Sy, 3);
* T_Si (3): H (T, Si), sensor grid N_3 (Si, 3);
* T_Lx_Ly_Sx_Sy (2): H (T, Lx, Ly, Sx, Sy), laser grid (Lx, Ly, 3): one histogram grid per laser;
* T_Li_Si (4): H (T, Li, Si), laser grid (Li, 3), sensor grid (Si, 3);

T_Sx_Sy and T_Si are confocal when the laser grid equals the sensor grid (tal's
``is_confocal``), else they hold one laser point. Also ``*_grid_normals``, the device positions
``sensor_xyz`` / ``laser_xyz``, ``delta_t`` and ``t_start`` in metres,
``t_accounts_first_and_last_bounces`` and ``scene_info`` (YAML text). Enums are HDF5 enum types
of shape (1,) (or tal's integer values); None is an empty dataset.

Bins. mitransient bins a path t into floor((t − start_opl) / bin_width_opl)
(``films/transient_hdr_film.py``, ``render/transient_image_block.py``) and tal writes start_opl
as ``t_start`` (``render/render.py``); tal's backprojection truncates the same way
(``reconstruct/bp/backprojection.py``). So bin k of a tal file holds [t_start + k·delta_t,
t_start + (k + 1)·delta_t), and it is read at its centre: the capture's t_start is the file's
plus delta_t / 2. zpnlos-cl's own files store the centre of the first bin (its renderer rounds
each path to the nearest bin centre) and say so in the root attribute ``t_start_bin =
"centre"``; a file an earlier zpnlos-cl wrote (its ``written_by`` attribute, no mark) held
centres too.

Normals. tal's reconstructions ignore the stored normals; the device positions are where the
render put them. A file not written by zpnlos-cl therefore faces its devices: normals that point
away from them are not followed (a warning), devices on both sides are refused (``frame``).
zpnlos-cl's files face +z as written (the frame of the capture they came from).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ...capture.lazy import bin_blocks
from ...capture.model import MultiLaserCapture, laser_captures
from ...errors import CaptureError
from ..files import atomic_path, json_ready, package_version
from ..hdf5 import (
    GRID_FORMATS,
    H_FORMATS,
    _array,
    _dataset,
    _enum,
    _enum_dataset,
    _point_or_none,
    _scalar,
    _text,
    parse_scene_info,
)
from .build import Layout, build

BIN_MARK = "t_start_bin"  # root attribute: where in its bin t_start lies ("centre" or "start")
WRITER = "zpnlos-cl"  # the start of the written_by attribute of our files

# H_format -> (sensor axes, laser axes) after the time axis
H_AXES = {"T_Sx_Sy": (2, 0), "T_Si": (1, 0), "T_Lx_Ly_Sx_Sy": (2, 2), "T_Li_Si": (1, 1)}


def histogram_dataset(f, name: str, source: str):
    ds = _dataset(f, name, source)
    if ds.dtype.kind not in "fiu":
        raise CaptureError(f"{source}: '{name}' has dtype {ds.dtype}; it must hold real numbers "
                           "(float32 as tal writes it)")
    return ds


def read_tal(f, source: str):
    """The capture of an open tal HDF5 file and the conventions applied (a Reading)."""
    H = histogram_dataset(f, "H", source)
    h_format = _enum(f, "H_format", H_FORMATS, source)
    if h_format is None:
        raise CaptureError(f"{source}: field 'H_format' is missing; the file is not a complete "
                           "tal capture")
    if h_format not in H_AXES:
        raise CaptureError(f"{source}: H_format {h_format} is not a known layout; tal's T_Sx_Sy "
                           "(1), T_Lx_Ly_Sx_Sy (2), T_Si (3) or T_Li_Si (4) is needed")
    sensor_axes, laser_axes = H_AXES[h_format]
    if H.ndim != 1 + sensor_axes + laser_axes:
        raise CaptureError(f"{source}: H has shape {H.shape}; H_format {h_format} needs "
                           f"{1 + sensor_axes + laser_axes} dimensions")
    sensor = _array(f, "sensor_grid_xyz", source)
    laser_grid = _array(f, "laser_grid_xyz", source)
    grid_format = _enum(f, "sensor_grid_format", GRID_FORMATS, source)
    if grid_format not in (None, "UNKNOWN", ("X_Y_3" if sensor_axes == 2 else "N_3")):
        raise CaptureError(f"{source}: sensor_grid_format {grid_format} does not match H_format "
                           f"{h_format}; (T, Sx, Sy) goes with X_Y_3 and (T, Si) with N_3")
    sensor_shape = H.shape[1 + laser_axes:]
    if sensor.shape != sensor_shape + (3,):
        raise CaptureError(f"{source}: sensor_grid_xyz has shape {sensor.shape} but H has "
                           f"{H.shape}; the grid needs one (x, y, z) per histogram")
    normals = _array(f, "sensor_grid_normals", source, required=False)
    for name, expected in (("sensor_grid_normals", sensor.shape),
                           ("laser_grid_normals", laser_grid.shape)):
        value = normals if name.startswith("sensor") else _array(f, name, source, required=False)
        if value is not None and value.shape != expected:
            raise CaptureError(f"{source}: {name} has shape {value.shape}, expected {expected}")
    if laser_axes:
        laser_shape = H.shape[1:1 + laser_axes]
        if laser_grid.shape != laser_shape + (3,):
            raise CaptureError(f"{source}: laser_grid_xyz has shape {laser_grid.shape} but H "
                               f"({h_format}) has {laser_shape} laser points")
        lasers = laser_grid.reshape(-1, 3)
        reads = [_laser_read(H, np.unravel_index(k, laser_shape)) for k in range(len(lasers))]
    elif laser_grid.shape == sensor.shape and np.allclose(laser_grid, sensor, atol=1e-6):
        lasers, reads = None, [lambda k0, k1: H[k0:k1]]  # confocal (tal's is_confocal)
    elif laser_grid.size == 3:
        lasers, reads = laser_grid.reshape(1, 3), [lambda k0, k1: H[k0:k1]]
    else:
        raise CaptureError(f"{source}: H_format {h_format} with {laser_grid.size // 3} laser "
                           "points that are not the sensor points; a multi-laser capture is "
                           "T_Lx_Ly_Sx_Sy or T_Li_Si")
    delta_t = _scalar(f, "delta_t", source)
    t_start = _scalar(f, "t_start", source, required=False)
    flag = bool(_scalar(f, "t_accounts_first_and_last_bounces", source, required=False))
    devices = [_array(f, n, source, required=flag) for n in ("laser_xyz", "sensor_xyz")]
    for name, value in zip(("laser_xyz", "sensor_xyz"), devices):
        if value is not None and value.size != 3:
            raise CaptureError(f"{source}: {name} must be one point (x, y, z), got shape "
                               f"{value.shape}")
    if not delta_t > 0:
        raise CaptureError(f"{source}: delta_t is {delta_t}; it must be a positive bin width in "
                           "metres")
    centres, bins = bin_convention(f, source)
    return build(Layout(
        source, sensor, reads, int(H.shape[0]), delta_t,
        (t_start or 0.0) + (0.0 if centres else delta_t / 2), lasers=lasers,
        normals=normals, flag=flag, trust_devices=not ours(f),
        laser_device=None if devices[0] is None else devices[0].reshape(3),
        sensor_device=None if devices[1] is None else devices[1].reshape(3),
        info=parse_scene_info(_text(f, "scene_info")), file=f, conventions={
            "axis_order": f"H {h_format}, each histogram at its stored sensor_grid_xyz point",
            "rectified": "no: the device paths are inside t (removed per wall point)" if flag
                         else "yes: t_accounts_first_and_last_bounces is false",
            "bin_width_source": f"the file's delta_t (metres); {bins}"}))


def ours(f) -> bool:
    """Whether zpnlos-cl wrote the open file (its ``written_by`` attribute)."""
    value = f.attrs.get("written_by", "")
    value = value.decode("utf-8", "replace") if isinstance(value, bytes) else str(value)
    return value.startswith(WRITER)


def bin_convention(f, source: str) -> tuple[bool, str]:
    """(whether the file's t_start is the first bin's centre, the convention in words)."""
    mark = f.attrs.get(BIN_MARK)
    if mark is None:
        if ours(f):
            return True, "t_start is the first bin's centre (an earlier zpnlos-cl's file)"
        return False, ("bin k holds [t_start + k delta_t, t_start + (k + 1) delta_t) (tal / "
                       "mitransient), read at its centre")
    mark = mark.decode("utf-8", "replace") if isinstance(mark, bytes) else str(mark)
    if mark == "centre":
        return True, f"t_start is the first bin's centre (the file's {BIN_MARK})"
    if mark == "start":
        return False, f"t_start is the first bin's start (the file's {BIN_MARK}), read at centres"
    raise CaptureError(f"{source}: the root attribute {BIN_MARK} is {mark!r}; it must be "
                       "'centre' (zpnlos-cl's files) or 'start' (tal's bins)")


def _laser_read(H, index: tuple):
    """Bins k0..k1−1 of one laser's histograms of a (T, L..., S...) dataset."""
    index = tuple(int(i) for i in index)
    return lambda k0, k1: H[(slice(k0, k1),) + index]


# --- writing -----

def write_capture(path, capture) -> Path:
    """Write ``capture`` as a tal HDF5 capture (HDF5_TAL, X_Y_3 grids) at ``path``.

    A single-laser capture is ``T_Sx_Sy`` with a (1, 1, 3) laser grid; a confocal one is
    ``T_Sx_Sy`` with the laser grid equal to the sensor grid (tal's ``is_confocal()``); a
    :class:`~zpnlos_cl.capture.model.MultiLaserCapture` of L lasers is ``T_Lx_Ly_Sx_Sy`` with H
    (T, L, 1, Nx, Ny) and an (L, 1, 3) laser grid (its scene_info is the first laser's).
    H is written (T, Nx, Ny) float32 per laser, a block of bins at a time, checked for NaN/inf;
    device positions the capture lacks are written as tal's None (an empty dataset). Exactly
    tal's fields are written (its reader refuses any other key); scene_info is stored as JSON
    text. ``t_start`` is the capture's (the first bin's centre, as the renderer bins), marked so
    by the root attribute ``t_start_bin = "centre"`` (tal's own files hold bin starts).
    """
    import h5py

    path = Path(path)
    lasers = laser_captures(capture)
    first = lasers[0]
    multi = isinstance(capture, MultiLaserCapture)
    t, ny, nx = first.H.shape
    xs, ys = np.meshgrid(first.sensor_x, first.sensor_y, indexing="ij")
    grid = np.stack([xs, ys, np.zeros_like(xs)], axis=-1).astype(np.float32)
    normals = np.ascontiguousarray(np.broadcast_to(np.array([0, 0, 1], np.float32), grid.shape))
    with atomic_path(path) as tmp, h5py.File(tmp, "w") as f:
        shape = (t, len(lasers), 1, nx, ny) if multi else (t, nx, ny)
        H = f.create_dataset("H", shape, dtype=np.float32)
        for index, one in enumerate(lasers):
            for k0, k1 in bin_blocks(t, 4 * nx * ny):
                block = np.asarray(one.H[k0:k1], dtype=np.float32)
                if not np.all(np.isfinite(block)):
                    raise CaptureError(f"H holds NaN or inf values (bins {k0} to {k1 - 1}); clean "
                                       "the capture before writing it")
                if multi:
                    H[k0:k1, index, 0] = block.transpose(0, 2, 1)
                else:
                    H[k0:k1] = block.transpose(0, 2, 1)
        _enum_dataset(f, "H_format", H_FORMATS, "T_Lx_Ly_Sx_Sy" if multi else "T_Sx_Sy")
        _point_or_none(f, "sensor_xyz", first.sensor_device)
        f["sensor_grid_xyz"] = grid
        f["sensor_grid_normals"] = normals
        _enum_dataset(f, "sensor_grid_format", GRID_FORMATS, "X_Y_3")
        _point_or_none(f, "laser_xyz", first.laser_device)
        if first.confocal:
            f["laser_grid_xyz"] = grid
            f["laser_grid_normals"] = normals
        else:
            points = np.stack([one.laser for one in lasers]).astype(np.float32)
            f["laser_grid_xyz"] = points.reshape(len(lasers), 1, 3)
            f["laser_grid_normals"] = np.tile(np.array([0, 0, 1], np.float32),
                                              (len(lasers), 1, 1))
        _enum_dataset(f, "laser_grid_format", GRID_FORMATS, "X_Y_3")
        f["volume_format"] = h5py.Empty(np.float64)
        f["delta_t"] = np.float64(first.delta_t)
        f["t_start"] = np.float64(first.t_start)
        f["t_accounts_first_and_last_bounces"] = bool(first.t_accounts_first_and_last_bounces)
        f["scene_info"] = json.dumps(json_ready(first.scene_info))
        f.attrs["written_by"] = f"{WRITER} {package_version()}"
        f.attrs[BIN_MARK] = "centre"
    return path
