"""The phasor-field MATLAB data of Liu et al.: the struct ``dataset`` of "Non-line-of-sight
imaging using phasor-field virtual wave optics" (Nature 572, 2019; MAT_PHASOR_FIELDS) and the
``rect_data`` files of "Phasor field diffraction based reconstruction for fast non-line-of-sight
imaging systems" (Nature Communications 11, 1645, 2020; MAT_PHASOR_FIELD_DIFFRACTION). Arrays in
MATLAB index order.

MAT_PHASOR_FIELDS, with the fields as the authors' backprojection code reads them (a copy of it:
github.com/Wu-Jingcheng/codes, ``S&patch/backprojectprep.m``: ``dataset.data(i, k, :)`` for laser
point i and camera point k): a struct ``dataset`` with ``data`` (nl, ns = 1, nt): one sensor
point and nl laser points, ``t`` (nt), ``deltat`` and ``t0`` (metres), ``laserPos`` /
``laserNorm`` (nl × 3), ``cameraPos`` / ``cameraNorm`` (1 × 3), ``laserOrigin`` /
``cameraOrigin`` (the devices), the device paths inside t; and ``minimalpos``, ``maximalpos``,
``sampling_grid_spacing`` (the volume). The roles are swapped by reciprocity (a path laser → wall →
scene → wall → sensor is the same path backwards): the scanned laser points become the sensor grid
and the one camera point the laser point (the device positions swap with them). The devices are
measured positions: the wall faces them, whatever the stored normals say.

MAT_PHASOR_FIELD_DIFFRACTION, read as the 2020 release's MATLAB code reads and draws it (the
paper's supplementary code and data, ``nlos_rsd_fast``; docs/captures.md cites the lines):
``[M, N, T] = size(rect_data)`` (``generate_fourierDhist.m``), each wall point's spectrum kept
at ``u_total(ii, jj, :)`` of ``rect_data(ii, jj, :)``, every focused plane drawn as
``imagesc`` of ``fliplr`` of the propagated field (``main_focusing.m``): the first axis top to
bottom, the second right to left, and a voxel's distance to the SPAD is
``norm([i j] - SPAD_index)`` before the same ``fliplr`` (``main_focusing_disjoint_largeFOV.m``).
So ``rect_data(i, j, :)`` is the wall point x = ((N + 1)/2 − j)·spacing,
y = ((M + 1)/2 − i)·spacing (1-based i, j; the grid centred on the origin): a reconstruction
drawn with x to the right and y up shows the release's picture. ``sampling_spacing`` (m),
``ts`` the bin width in seconds, ``SPAD_index`` the 1-based (i, j) of the fixed SPAD point (the
laser point after the swap) in ``rect_data``'s axis order, placed the same way. t starts at 0
at the wall (the histograms are calibrated) and holds no device paths. The release's scripts zero
the first 500 bins (700 for the corrected office scenes) as a gate artefact and add a 0.1 m
electrical delay to the office scene's depths; those are processing choices, named in a warning,
not applied here.
"""

from __future__ import annotations

import warnings

import numpy as np

from ...errors import CaptureError, ZpnlosWarning
from ...units import SPEED_OF_LIGHT
from .build import Layout, build
from .matlab import histograms, numbers, points, scalar, time_first


def read_phasor_fields(fields: dict, source: str, handle=None):
    """The capture of a MAT_PHASOR_FIELDS file's variables and the conventions applied (a
    Reading)."""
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
    info: dict = {"original_format": "MAT_PHASOR_FIELDS"}
    volume = {k: numbers(fields, n, source, required=False) for k, n in (
        ("minimal_pos", "minimalpos"), ("maximal_pos", "maximalpos"),
        ("sampling_grid_spacing", "sampling_grid_spacing"))}
    info["volume"] = {k: v.reshape(-1).tolist() for k, v in volume.items() if v is not None}

    def read(k0, k1):
        return np.asarray(data[:, 0, k0:k1], dtype=np.float32).T  # (k, nl)

    return build(Layout(
        source, scan, [read], nt, scalar(dataset, "deltat", source, where),
        scalar(dataset, "t0", source, where), lasers=camera, normals=scan_normals, flag=True,
        laser_device=origins[1], sensor_device=origins[0], info=info, file=handle,
        trust_devices=True, conventions={
            "axis_order": "dataset.data (laser points, 1 camera point, t); laser and camera "
                          "swapped by reciprocity",
            "rectified": "no: the device paths are inside t (removed per wall point)",
            "bin_width_source": "the file's dataset.deltat (metres)"}))


GATE_BINS = 500  # the release's scripts zero rect_data(:, :, 1:500) (700 for the office scenes)
OFFICE_DELAY_M = 0.1  # the release's electrical delay for the office scene


def read_diffraction(fields: dict, source: str, handle=None):
    """The capture of a MAT_PHASOR_FIELD_DIFFRACTION file's variables and the conventions
    applied (a Reading)."""
    data = histograms(fields, "rect_data", source, 3)
    rows, columns, nt = data.shape  # the release's M, N, T: drawn rows (−y) and columns (−x)
    spacing = scalar(fields, "sampling_spacing", source)
    if not spacing > 0:
        raise CaptureError(f"{source}: sampling_spacing is {spacing}; it must be the positive "
                           "grid spacing in metres")
    bin_seconds = scalar(fields, "ts", source)
    if not bin_seconds > 0:
        raise CaptureError(f"{source}: ts is {bin_seconds}; it must be the positive bin width in "
                           "seconds")
    i, j = spad_index(numbers(fields, "SPAD_index", source), rows, columns, source)
    x = ((columns - 1) / 2 - np.arange(columns)) * spacing  # along j: right to left
    y = ((rows - 1) / 2 - np.arange(rows)) * spacing  # along i: top to bottom
    xs, ys = np.meshgrid(x, y)  # [i, j], as rect_data's first two axes
    grid = np.stack([xs, ys, np.zeros_like(xs)], axis=-1)
    info = {"original_format": "MAT_PHASOR_FIELD_DIFFRACTION",
            "volume": {"sampling_grid_spacing": spacing}}
    conventions = {
        "index_base": "SPAD_index 1-based (MATLAB), in rect_data's axis order",
        "axis_order": "rect_data (M, N, T) as the release draws it (imagesc of fliplr): first "
                      "axis from +y down, second from +x to the left, grid centred",
        "rectified": "yes: t = 0 at the wall (calibrated histograms), no device paths",
        "bin_width_source": "the file's ts (seconds) times c"}
    gate = (f"gate them with --t-range {GATE_BINS * bin_seconds * 1e9:.4g}ns "
            f"{nt * bin_seconds * 1e9:.4g}ns" if nt > GATE_BINS else f"this file has {nt} bins")
    warnings.warn(
        f"{source}: Liu et al.'s scripts zero the first {GATE_BINS} bins of rect_data (a gate "
        f"artefact; 700 for the corrected office scenes) and add a {OFFICE_DELAY_M:g} m "
        f"electrical delay to the office scene; the bins are read as stored ({gate})",
        ZpnlosWarning, stacklevel=2)

    def read(k0, k1):  # (k, M, N)
        return time_first(data[:, :, k0:k1])

    return build(Layout(source, grid, [read], nt, bin_seconds * SPEED_OF_LIGHT, 0.0,
                        lasers=np.array([[x[j - 1], y[i - 1], 0.0]]), info=info, file=handle,
                        conventions=conventions))


def spad_index(value: np.ndarray, rows: int, columns: int, source: str) -> tuple[int, int]:
    """The 1-based (i, j) of ``SPAD_index`` on rect_data's rows × columns; CaptureError
    outside it."""
    value = value.reshape(-1)
    if value.size != 2 or np.any(value != np.round(value)):
        raise CaptureError(f"{source}: SPAD_index is {value.tolist()}; it must be two whole "
                           "indices (i, j) into rect_data's first two axes")
    i, j = int(value[0]), int(value[1])
    if not (1 <= i <= rows and 1 <= j <= columns):
        raise CaptureError(f"{source}: SPAD_index ({i}, {j}) is outside the {rows}x{columns} "
                           "grid of rect_data (1-based, as Liu et al.'s MATLAB code indexes it: "
                           f"1 to {rows}, 1 to {columns})")
    return i, j
