"""Every capture format, read by content, gives the same Capture.

Each file here is written by a helper that follows the format's own documentation (tal's
``tal/io/capture_data.py`` and ``format.py``, the Z-NLOS dataset layout, Liu et al.'s and the
Stanford f-k MATLAB variables), not by zpnlos-cl's writer, from an analytic capture of point
reflectors computed in this file. A reader is right when it gives back that capture (H as
[t, y, x], the wall axes, the laser, the bins) and the point reflectors focus where they are.
"""

import numpy as np
import pytest
import scipy.io

import h5py

from zpnlos_cl import (Capture, CaptureError, MultiLaserCapture, ZpnlosWarning, peak_position,
                       reconstruct)
from zpnlos_cl.capture.model import wall_axis
from zpnlos_cl.io.formats import open_capture, read_capture
from upstream_files import fk_axes, fk_meas, fk_tofgrid

C = 299_792_458.0
POINTS = [(-0.12, 0.08, 0.42), (0.15, -0.1, 0.6)]
WALL, N = 1.0, 20
DELTA = WALL / N
DT = 4 * DELTA / 8  # λ/8 with λ = 4Δ


# --- the analytic captures ----------------------------------------------------------------------

def analytic_H(x, y, laser=None, devices=None, n_bins=None, t_start=0.0, points=POINTS):
    """H [t, y, x] of point reflectors: one count at the bin of each path laser -> point ->
    wall point (2 |p − x_s| when ``laser`` is None: confocal), device paths added if given."""
    xs, ys = np.meshgrid(x, y)
    wall = np.stack([xs, ys, np.zeros_like(xs)], -1)
    paths = []
    for p in np.asarray(points, float):
        d_s = np.linalg.norm(wall - p, axis=-1)
        d_l = d_s if laser is None else np.linalg.norm(np.asarray(laser, float) - p)
        t = d_l + d_s
        if devices is not None:
            ld, sd = (np.asarray(d, float) for d in devices)
            start = np.linalg.norm(wall - ld, axis=-1) if laser is None else \
                np.linalg.norm(np.asarray(laser, float) - ld)
            t = t + start + np.linalg.norm(wall - sd, axis=-1)
        paths.append(t)
    paths = np.array(paths)
    n_bins = n_bins or int(np.ceil((paths.max() - t_start) / DT * 1.1)) + 1
    H = np.zeros((n_bins, len(y), len(x)), np.float32)
    k = np.rint((paths - t_start) / DT).astype(int)
    for kk in k:
        iy, ix = np.nonzero((kk >= 0) & (kk < n_bins))
        np.add.at(H, (kk[iy, ix], iy, ix), 1.0)
    return H


def axes(nx=N, ny=N - 4):
    """A wall that is not square (a swapped axis cannot pass unnoticed)."""
    return wall_axis(WALL, nx), wall_axis(WALL * ny / nx, ny)


def grid_xy3(x, y):
    """tal's X_Y_3 grid: (Sx, Sy, 3), x along the first axis."""
    xs, ys = np.meshgrid(x, y, indexing="ij")
    return np.stack([xs, ys, np.zeros_like(xs)], -1)


def voxel_error(recon, point):
    peak = np.array(peak_position(recon.volume, recon.x, recon.y, recon.z))
    spacing = np.array([recon.x[1] - recon.x[0], recon.y[1] - recon.y[0],
                        recon.z[1] - recon.z[0]])
    return np.abs(peak - np.array(point)) / spacing


def focuses_on_both_points(capture, frame_back=lambda p: p):
    """The brightest voxel is at the first point and, with its surroundings masked, the next
    brightest at the second (positions mapped back to the file's frame by ``frame_back``)."""
    recon = reconstruct(capture, "rsd", backend="numpy", cycles=4,
                        depths=np.arange(0.3, 0.75, DELTA))
    volume = recon.volume.copy()
    found = []
    for _ in POINTS:
        iz, iy, ix = np.unravel_index(np.argmax(volume), volume.shape)
        found.append(frame_back(np.array([recon.x[ix], recon.y[iy], recon.z[iz]])))
        volume[max(0, iz - 3):iz + 4, max(0, iy - 3):iy + 4, max(0, ix - 3):ix + 4] = 0
    for point in POINTS:
        error = min(np.abs(f - point).max() for f in found)
        assert error <= 1.01 * DELTA, (point, found)


# what a reader must give exactly: the values of H, the axes, DT, no time offset
EXACT = dict(delta_t=DT, t_start=0.0, exact=True, atol=1e-6)


# --- tal HDF5 -----------------------------------------------------------------------------------

H_FORMAT = {"T_Sx_Sy": 1, "T_Lx_Ly_Sx_Sy": 2, "T_Si": 3, "T_Li_Si": 4}
GRID_FORMAT = {"N_3": 1, "X_Y_3": 2}


def write_tal(path, H, h_format, sensor_grid, laser_grid, *, devices=(None, None), t_start=0.0,
              flag=False, normal_sign=1.0):
    """A file as tal's write_hdf5 writes a capture: enums, None as empty datasets. ``H``'s bin k
    holds the paths nearest ``t_start + k DT``; tal and mitransient store the path where a bin
    starts (mitransient bins a path into floor((t − t_start) / DT)), so the file's t_start is
    half a bin earlier."""
    enum = lambda table: h5py.enum_dtype({"UNKNOWN": 0, **table}, basetype="i")  # noqa: E731
    with h5py.File(path, "w") as f:
        f["H"] = H.astype(np.float32)
        f.create_dataset("H_format", (1,), dtype=enum(H_FORMAT))[0] = H_FORMAT[h_format]
        for name, grid in (("sensor", sensor_grid), ("laser", laser_grid)):
            f[f"{name}_grid_xyz"] = grid.astype(np.float32)
            f[f"{name}_grid_normals"] = (np.zeros_like(grid)
                                         + [0, 0, normal_sign]).astype(np.float32)
            f.create_dataset(f"{name}_grid_format", (1,), dtype=enum(GRID_FORMAT))[0] = \
                GRID_FORMAT["X_Y_3" if grid.ndim == 3 else "N_3"]
        for name, device in zip(("laser_xyz", "sensor_xyz"), devices):
            f[name] = h5py.Empty(float) if device is None else np.asarray(device, np.float32)
        f["volume_format"] = h5py.Empty(float)
        f["delta_t"], f["t_start"] = DT, t_start - DT / 2
        f["t_accounts_first_and_last_bounces"] = flag
        f["scene_info"] = "original_format: HDF5_TAL\n"
    return path


def test_tal_t_sx_sy_single_laser_reads_and_focuses(assert_capture, tmp_path):
    x, y = axes()
    laser = (0.1, -0.05, 0.0)
    H = analytic_H(x, y, laser)
    path = write_tal(tmp_path / "a.hdf5", H.transpose(0, 2, 1), "T_Sx_Sy", grid_xy3(x, y),
                     np.reshape(laser, (1, 1, 3)))
    read = open_capture(path)
    assert (read.format, read.detail) == ("HDF5_TAL", "T_Sx_Sy")
    assert_capture(read.capture, H, x, y, laser, **EXACT)
    focuses_on_both_points(read.capture)


def test_tal_t_si_list_with_device_paths_reads_and_focuses(assert_capture, tmp_path):
    x, y = axes()
    laser, devices = (0.0, 0.1, 0.0), ((0.5, 0.2, 1.0), (-0.4, 0.0, 1.2))
    H = analytic_H(x, y, laser, devices)
    grid = grid_xy3(x, y).transpose(1, 0, 2).reshape(-1, 3)  # x fastest
    path = write_tal(tmp_path / "a.hdf5", H.reshape(len(H), -1), "T_Si", grid,
                     np.reshape(laser, (1, 3)), devices=devices, flag=True)
    capture = read_capture(path)
    assert_capture(capture, H, x, y, laser, **EXACT)
    assert capture.t_accounts_first_and_last_bounces
    np.testing.assert_allclose(capture.laser_device, devices[0], atol=1e-6)
    focuses_on_both_points(capture)


def test_tal_confocal_is_a_confocal_capture(assert_capture, tmp_path):
    x, y = axes()
    H = analytic_H(x, y, None)
    grid = grid_xy3(x, y)
    capture = read_capture(write_tal(tmp_path / "c.hdf5", H.transpose(0, 2, 1), "T_Sx_Sy", grid,
                                     grid))
    assert_capture(capture, H, x, y, None, **EXACT)
    listed = grid.transpose(1, 0, 2).reshape(-1, 3)
    capture = read_capture(write_tal(tmp_path / "l.hdf5", H.reshape(len(H), -1), "T_Si",
                                     listed, listed))
    assert_capture(capture, H, x, y, None, **EXACT)


def mitransient_H(x, y, laser, t_start, n_bins, points=POINTS):
    """H [t, y, x] binned as mitransient bins a path t (transient_hdr_film.py: (t − start_opl) /
    bin_width_opl, floored by transient_image_block.py): bin k holds [t_start + k DT,
    t_start + (k + 1) DT)."""
    xs, ys = np.meshgrid(x, y)
    wall = np.stack([xs, ys, np.zeros_like(xs)], -1)
    H = np.zeros((n_bins, len(y), len(x)), np.float32)
    paths = []
    for p in np.asarray(points, float):
        t = np.linalg.norm(np.asarray(laser, float) - p) + np.linalg.norm(wall - p, axis=-1)
        k = np.floor((t - t_start) / DT).astype(int)
        iy, ix = np.nonzero((k >= 0) & (k < n_bins))
        np.add.at(H, (k[iy, ix], iy, ix), 1.0)
        paths.append(t)
    return H, np.array(paths)


def test_tal_bins_are_read_at_their_centres_as_mitransient_fills_them(tmp_path):
    """A file binned the way mitransient bins (bin k holds [t_k, t_k + Δ)): each bin is read at
    its centre, so the paths read back are the paths rendered, on average (read at bin starts,
    they come out Δ/2 short: every depth Δ/4 short)."""
    x, y = axes()
    laser = (0.1, -0.05, 0.0)
    file_start = 0.3
    H, paths = mitransient_H(x, y, laser, file_start, 80, points=POINTS[:1])
    path = write_tal(tmp_path / "m.hdf5", H.transpose(0, 2, 1), "T_Sx_Sy", grid_xy3(x, y),
                     np.reshape(laser, (1, 1, 3)), t_start=file_start + DT / 2)
    with h5py.File(path, "r") as f:  # the file holds mitransient's start_opl
        assert f["t_start"][()] == pytest.approx(file_start)
    capture = read_capture(path)
    assert capture.t_start == pytest.approx(file_start + DT / 2)
    read = capture.times()[np.argmax(np.asarray(capture.H), axis=0)]  # [y, x]: the path read
    residual = read - paths[0]
    assert abs(residual.mean()) < DT / 8, residual.mean() / DT
    assert np.abs(residual).max() <= DT / 2 + 1e-9


def test_our_tal_files_say_their_bins_are_centres_and_read_back_where_they_were(tmp_path):
    """zpnlos-cl writes t_start as the centre of the first bin (the renderer rounds each path to
    its nearest bin) and marks it in the file; tal's files (no mark) hold bin starts; a file of
    an earlier zpnlos-cl (its written_by, no mark) held centres."""
    from zpnlos_cl import point_capture, write_capture

    capture = point_capture([(0.1, 0.0, 0.5)], wall_points=8, t_start=0.25)
    ours = write_capture(tmp_path / "ours.h5", capture)
    with h5py.File(ours, "r") as f:
        assert f.attrs["t_start_bin"] == "centre"
        assert f["t_start"][()] == pytest.approx(0.25)
    assert read_capture(ours).t_start == pytest.approx(0.25)
    with h5py.File(ours, "r+") as f:
        del f.attrs["t_start_bin"]  # as an earlier zpnlos-cl wrote it
    assert read_capture(ours).t_start == pytest.approx(0.25)
    with h5py.File(ours, "r+") as f:
        del f.attrs["written_by"]  # nothing says whose: tal's bin starts
    assert read_capture(ours).t_start == pytest.approx(0.25 + capture.delta_t / 2)
    with h5py.File(ours, "r+") as f:
        f.attrs["t_start_bin"] = "middle-ish"
    with pytest.raises(CaptureError, match="t_start_bin.*'middle-ish'.*centre.*start"):
        read_capture(ours)


def test_tal_normals_facing_away_from_the_devices_do_not_turn_the_scene_behind_the_wall(
        assert_capture, tmp_path):
    """tal's reconstructions ignore the normals; the devices are where the file says: the wall
    faces them (a warning names the normals), and the points focus where they are."""
    x, y = axes()
    laser, devices = (0.0, 0.1, 0.0), ((0.5, 0.2, 1.0), (-0.4, 0.0, 1.2))
    H = analytic_H(x, y, laser, devices)
    path = write_tal(tmp_path / "n.hdf5", H.transpose(0, 2, 1), "T_Sx_Sy", grid_xy3(x, y),
                     np.reshape(laser, (1, 1, 3)), devices=devices, flag=True, normal_sign=-1.0)
    with pytest.warns(ZpnlosWarning, match="normals point away from the devices"):
        capture = read_capture(path)
    assert_capture(capture, H, x, y, laser, **EXACT)
    focuses_on_both_points(capture)
    behind = (devices[0], (-0.4, 0.0, -1.2))
    with pytest.raises(CaptureError, match="devices lie on opposite sides"):
        read_capture(write_tal(tmp_path / "b.hdf5", H.transpose(0, 2, 1), "T_Sx_Sy",
                               grid_xy3(x, y), np.reshape(laser, (1, 1, 3)), devices=behind,
                               flag=True))


LASERS = [(-0.2, 0.0, 0.0), (0.2, 0.0, 0.0), (-0.2, 0.15, 0.0), (0.2, 0.15, 0.0)]


def test_tal_exhaustive_formats_give_one_capture_per_laser(assert_capture, tmp_path):
    x, y = axes()
    n_bins = 70
    Hs = [analytic_H(x, y, laser, n_bins=n_bins) for laser in LASERS]
    assert all(H.sum() == 2 * H[0].size for H in Hs)  # every path inside the bins
    # T_Lx_Ly_Sx_Sy: lasers on a 2 x 2 grid (Lx, Ly, 3), H (T, Lx, Ly, Sx, Sy)
    laser_grid = np.array(LASERS).reshape(2, 2, 3).transpose(1, 0, 2)  # [lx, ly]
    H5 = np.stack([np.stack([Hs[2 * j + i].transpose(0, 2, 1) for j in range(2)], 1)
                   for i in range(2)], 1)
    multi = read_capture(write_tal(tmp_path / "e.hdf5", H5, "T_Lx_Ly_Sx_Sy", grid_xy3(x, y),
                                   laser_grid))
    assert isinstance(multi, MultiLaserCapture) and len(multi) == 4
    found = {tuple(np.round(c.laser, 6)): np.asarray(c.H) for c in multi}
    for laser, H in zip(LASERS, Hs):
        assert np.array_equal(found[tuple(np.round(laser, 6))], H)
    # T_Li_Si: (T, Li, Si) with lists
    listed = grid_xy3(x, y).transpose(1, 0, 2).reshape(-1, 3)
    H3 = np.stack([H.reshape(n_bins, -1) for H in Hs], 1)
    multi = read_capture(write_tal(tmp_path / "l.hdf5", H3, "T_Li_Si", listed, np.array(LASERS)))
    for capture, laser, H in zip(multi, LASERS, Hs):
        assert_capture(capture, H, x, y, laser, **EXACT)


# --- Z-NLOS HDF5 --------------------------------------------------------------------------------

def rotation(a, b, c):
    """A rotation matrix from three angles (radians)."""
    rx = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    rz = np.array([[np.cos(c), -np.sin(c), 0], [np.sin(c), np.cos(c), 0], [0, 0, 1]])
    return rz @ ry @ rx


def write_znlos(path, Hs, x, y, lasers, *, devices, reverse=False, world=(np.eye(3), np.zeros(3)),
                t0=0.0):
    """A Z-NLOS file: data (colours, t, bounces, s1, s2[, l1, l2]), grids (3, s1, s2), s1 along
    x, colours and bounces splitting each count; ``reverse``: every axis order reversed (the
    spatial-first layout). ``lasers``: (L1, L2, 3) or None (confocal, 5 axes). Positions and
    normals are moved to the world frame ``(R, o)``: p_world = R p + o."""
    R, o = world
    to_world = lambda p: np.asarray(p, float) @ R.T + o  # noqa: E731
    bounces = np.array([0.0, 0.0, 0.7, 0.2, 0.1, 0.0])  # 6 bounce orders, as in the dataset
    share = np.array([0.5, 0.3, 0.2])[:, None, None, None, None] * bounces[
        None, None, :, None, None]  # (colours, 1, bounces, 1, 1)
    if lasers is None:
        data = share * Hs[0].transpose(0, 2, 1)[None, :, None]
    else:
        l1, l2 = lasers.shape[:2]
        data = np.zeros((3, Hs[0].shape[0], len(bounces), len(x), len(y), l1, l2))
        for k, H in enumerate(Hs):
            data[..., k // l2, k % l2] = share * H.transpose(0, 2, 1)[None, :, None]
    grid = np.moveaxis(to_world(grid_xy3(x, y)), -1, 0)  # (3, s1, s2)
    normals = np.moveaxis(np.broadcast_to(R @ [0, 0, 1], grid_xy3(x, y).shape), -1, 0)
    laser_grid = None if lasers is None else np.moveaxis(to_world(lasers), -1, 0)
    if reverse:
        data = data.transpose(tuple(range(data.ndim))[::-1])
        grid, normals = grid.transpose(2, 1, 0), normals.transpose(2, 1, 0)
        laser_grid = None if laser_grid is None else laser_grid.transpose(2, 1, 0)
    with h5py.File(path, "w") as f:
        f["data"] = data.astype(np.float32)
        f["cameraGridPositions"], f["cameraGridNormals"] = grid, normals
        f["laserGridPositions"] = grid if laser_grid is None else laser_grid
        f["laserGridNormals"] = normals if laser_grid is None else np.zeros_like(laser_grid)
        f["cameraPosition"] = to_world(devices[1]).reshape(3, 1)
        f["laserPosition"] = to_world(devices[0]).reshape(3, 1)
        f["deltaT"], f["t0"], f["t"] = DT, t0, Hs[0].shape[0]
        f["isConfocal"] = int(lasers is None)
        f["hiddenVolumePosition"], f["hiddenVolumeSize"] = to_world([0, 0, 0.5]), 0.6
        f["hiddenVolumeRotation"] = np.zeros(3)
    return path


DEVICES = ((0.3, -0.4, 1.1), (-0.2, -0.5, 1.0))


@pytest.mark.parametrize("reverse", [False, True], ids=["channels-first", "spatial-first"])
def test_znlos_single_laser_reads_and_focuses(tmp_path, reverse):
    x, y = axes()
    laser = (0.1, 0.05, 0.0)
    H = analytic_H(x, y, laser, DEVICES, t_start=1.0)
    path = write_znlos(tmp_path / "z.hdf5", [H], x, y, np.reshape(laser, (1, 1, 3)),
                       devices=DEVICES, reverse=reverse, t0=1.0)
    capture = read_capture(path)
    np.testing.assert_allclose(np.asarray(capture.H), H, atol=1e-6)
    np.testing.assert_allclose(capture.sensor_x, x, atol=1e-6)
    np.testing.assert_allclose(capture.sensor_y, y, atol=1e-6)
    np.testing.assert_allclose(capture.laser, laser, atol=1e-6)
    assert capture.t_accounts_first_and_last_bounces and capture.t_start == 1.0
    assert capture.scene_info["original_format"] == "HDF5_ZNLOS"
    focuses_on_both_points(capture)


@pytest.mark.parametrize("reverse", [False, True], ids=["channels-first", "spatial-first"])
def test_znlos_in_another_world_frame_focuses_at_the_world_positions(tmp_path, reverse):
    """The dataset's wall is a tilted plane away from the origin: the reader moves it to z = 0
    and records the transform; mapped back, the points are where the world put them."""
    x, y = axes()
    laser = (0.1, 0.05, 0.0)
    R, o = rotation(0.4, -1.2, 0.3), np.array([1.0, -2.0, 0.5])
    H = analytic_H(x, y, laser, DEVICES)
    path = write_znlos(tmp_path / "w.hdf5", [H], x, y, np.reshape(laser, (1, 1, 3)),
                       devices=DEVICES, reverse=reverse, world=(R, o))
    capture = read_capture(path)
    frame = capture.scene_info["wall_frame"]
    R_read, o_read = np.array(frame["rotation"]), np.array(frame["offset_m"])
    to_world = lambda p: R_read.T @ (p - o_read)  # noqa: E731
    world_points = [R @ p + o for p in np.array(POINTS)]
    recon = reconstruct(capture, "rsd", backend="numpy", cycles=4,
                        depths=np.arange(0.3, 0.75, DELTA))
    peak = to_world(np.array(peak_position(recon.volume, recon.x, recon.y, recon.z)))
    assert min(np.linalg.norm(peak - w) for w in world_points) <= 1.01 * DELTA * np.sqrt(3)
    np.testing.assert_allclose(to_world(capture.laser), R @ laser + o, atol=1e-6)
    np.testing.assert_allclose(to_world(capture.sensor_device), R @ DEVICES[1] + o, atol=1e-6)


def test_znlos_exhaustive_and_confocal(tmp_path):
    x, y = axes()
    n_bins = 200  # the device paths are inside t
    lasers = np.array(LASERS).reshape(2, 2, 3)
    Hs = [analytic_H(x, y, laser, DEVICES, n_bins=n_bins) for laser in lasers.reshape(-1, 3)]
    assert all(H.sum() == 2 * H[0].size for H in Hs)  # every path inside the bins
    for reverse in (False, True):
        multi = read_capture(write_znlos(tmp_path / f"e{reverse}.hdf5", Hs, x, y, lasers,
                                         devices=DEVICES, reverse=reverse))
        assert isinstance(multi, MultiLaserCapture) and len(multi) == 4
        found = {tuple(np.round(c.laser, 6)): np.asarray(c.H) for c in multi}
        for laser, H in zip(lasers.reshape(-1, 3), Hs):
            np.testing.assert_allclose(found[tuple(np.round(laser, 6))], H, atol=1e-6)
        H = analytic_H(x, y, None, DEVICES)
        capture = read_capture(write_znlos(tmp_path / f"c{reverse}.hdf5", [H], x, y, None,
                                           devices=DEVICES, reverse=reverse))
        assert capture.confocal and capture.laser is None
        np.testing.assert_allclose(np.asarray(capture.H), H, atol=1e-6)


# --- MATLAB files -------------------------------------------------------------------------------

def save_v73(path, variables):
    """A MATLAB v7.3 file: HDF5 behind the 512-byte MATLAB header, every array stored
    column-major (so h5py sees its shape reversed), structs as groups."""
    def put(parent, name, value):
        if isinstance(value, dict):
            group = parent.create_group(name)
            group.attrs["MATLAB_class"] = np.bytes_("struct")
            for key, item in value.items():
                put(group, key, item)
            return
        array = np.asarray(value, dtype=np.float64)
        array = array.reshape(1, 1) if array.ndim == 0 else array
        array = array.reshape(-1, 1) if array.ndim == 1 else array
        parent[name] = array.T
        parent[name].attrs["MATLAB_class"] = np.bytes_("double")

    with h5py.File(path, "w", userblock_size=512) as f:
        for name, value in variables.items():
            put(f, name, value)
    header = b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Tue Dec 15 12:00:00 2026 " \
             b"HDF5 schema 1.00 ."
    with open(path, "r+b") as stream:
        stream.write(header.ljust(116) + b"\0" * 8 + b"\x00\x02IM")
    return path


def save(path, variables, version):
    if version == "v5":
        scipy.io.savemat(path, variables, oned_as="column")
        return path
    return save_v73(path, variables)


MAT_VERSIONS = ["v5", "v7.3"]


@pytest.mark.parametrize("version", MAT_VERSIONS)
def test_liu_phasor_fields_swaps_laser_and_sensor_and_focuses(assert_capture, tmp_path, version):
    """MAT_PHASOR_FIELDS: one camera point, the laser scanning the wall: by reciprocity the scan
    is the sensor grid and the camera point the laser point."""
    x, y = axes()
    camera, origins = (0.05, -0.1, 0.0), {"camera": (0.4, 0.0, 1.0), "laser": (-0.3, 0.2, 0.9)}
    H = analytic_H(x, y, camera, (origins["camera"], origins["laser"]))
    scan = grid_xy3(x, y).transpose(1, 0, 2).reshape(-1, 3)
    dataset = {"data": H.reshape(len(H), -1).T[:, None, :], "t": len(H), "deltat": DT, "t0": 0.0,
               "laserPos": scan, "laserNorm": np.tile([0.0, 0, 1], (len(scan), 1)),
               "laserOrigin": np.array(origins["laser"]), "cameraPos": np.array([camera]),
               "cameraNorm": np.array([[0.0, 0, 1]]), "cameraOrigin": np.array(origins["camera"])}
    path = save(tmp_path / "pf.mat", {"dataset": dataset, "minimalpos": [-0.5, -0.5, 0.3],
                                      "maximalpos": [0.5, 0.5, 0.8],
                                      "sampling_grid_spacing": DELTA}, version)
    read = open_capture(path)
    assert (read.format, read.detail) == ("MAT_PHASOR_FIELDS", f"MATLAB {version}")
    assert_capture(read.capture, H, x, y, camera, **EXACT)
    np.testing.assert_allclose(read.capture.laser_device, origins["camera"])
    np.testing.assert_allclose(read.capture.sensor_device, origins["laser"])
    assert read.capture.scene_info["volume"]["maximal_pos"] == [0.5, 0.5, 0.8]
    focuses_on_both_points(read.capture)


def test_geometry_flags_are_refused_for_files_that_store_their_geometry(tmp_path):
    x, y = axes()
    path = write_tal(tmp_path / "a.hdf5", analytic_H(x, y, (0, 0, 0)).transpose(0, 2, 1),
                     "T_Sx_Sy", grid_xy3(x, y), np.zeros((1, 1, 3)))
    with pytest.raises(CaptureError, match="--wall-size is only for Stanford"):
        read_capture(path, wall_size=2.0)


def test_formats_are_detected_by_content_not_by_extension(tmp_path):
    x, y = axes()
    H = analytic_H(x, y, (0.0, 0.0, 0.0))
    mat = save(tmp_path / "capture.h5", {"rect_data": H.transpose(1, 2, 0),
                                         "sampling_spacing": DELTA, "ts": DT / C,
                                         "SPAD_index": np.array([[10, 8]])}, "v5")
    assert open_capture(mat).format == "MAT_PHASOR_FIELD_DIFFRACTION"
    tal = write_tal(tmp_path / "capture.mat", H.transpose(0, 2, 1), "T_Sx_Sy", grid_xy3(x, y),
                    np.zeros((1, 1, 3)))
    assert open_capture(tal).format == "HDF5_TAL"


# --- malformed files: one line each -------------------------------------------------------------

def malformed():
    x, y = axes(6, 5)
    H = analytic_H(x, y, (0, 0, 0), n_bins=12)
    grid = grid_xy3(x, y)
    bent = grid.copy()
    bent[2, 3, 2] = 0.05
    scan = grid.transpose(1, 0, 2).reshape(-1, 3)
    pf = {"data": H.reshape(12, -1).T[:, None, :], "t": 12, "deltat": DT, "t0": 0.0,
          "laserPos": scan, "laserOrigin": np.zeros(3), "cameraPos": np.zeros((1, 3)),
          "cameraOrigin": np.zeros(3)}
    diffraction = {"rect_data": H.transpose(1, 2, 0), "sampling_spacing": DELTA, "ts": DT / C,
                   "SPAD_index": np.array([[1, 1]])}

    def tal(**kw):
        args = dict(H=H.transpose(0, 2, 1), h_format="T_Sx_Sy", sensor_grid=grid,
                    laser_grid=np.zeros((1, 1, 3))) | kw
        return lambda p: write_tal(p, args["H"], args["h_format"], args["sensor_grid"],
                                   args["laser_grid"])

    def mat(variables, version="v5"):
        return lambda p: save(p, variables, version)

    def znlos(edit):
        def make(p):
            write_znlos(p, [H], x, y, np.zeros((1, 1, 3)), devices=DEVICES)
            with h5py.File(p, "r+") as f:
                edit(f)
        return make

    def replace(name, value):
        def edit(f):
            del f[name]
            f[name] = value
        return edit

    nan_meas = np.ones((4, 4, 8))
    nan_meas[1, 2, 3] = np.nan
    return [
        ("tal grid not a plane", tal(sensor_grid=bent), "not a plane"),
        ("tal shapes disagree", tal(H=H[:, :, :4].transpose(0, 2, 1)), "sensor_grid_xyz has shape"),
        ("tal lasers disagree with H", tal(h_format="T_Lx_Ly_Sx_Sy", H=H.transpose(0, 2, 1)[
            :, None, None], laser_grid=np.zeros((2, 1, 3))), "laser_grid_xyz has shape"),
        ("tal T_Sx_Sy with other lasers", tal(laser_grid=np.zeros((2, 1, 3))),
         "T_Lx_Ly_Sx_Sy or T_Li_Si"),
        ("pf missing field", mat({"dataset": {k: v for k, v in pf.items() if k != "deltat"}}),
         r"field 'dataset.deltat' is missing"),
        ("pf bins disagree", mat({"dataset": pf | {"t": 13}}), "says 13 bins"),
        ("pf v7.3 missing laserPos", mat({"dataset": {k: v for k, v in pf.items()
                                                      if k != "laserPos"}}, "v7.3"),
         r"'dataset.laserPos' is missing"),
        ("diffraction SPAD outside", mat(diffraction | {"SPAD_index": np.array([[9, 1]])}),
         "outside"),
        ("diffraction non-finite", mat(diffraction | {"ts": np.inf}), "NaN or inf"),
        ("fk non-finite meas", mat({"meas": nan_meas}), "NaN or inf"),
        ("fk tofgrid shape", mat({"meas": np.ones((4, 4, 8)), "tofgrid": np.ones((3, 4))}),
         "tofgrid has shape"),
        ("unknown MATLAB", mat({"foo": np.ones(3)}), "neither 'meas'"),
        ("znlos grid disagrees", znlos(replace("cameraGridPositions", np.zeros((3, 5, 5)))),
         "does not match the 5x5 cameraGridPositions"),
        ("znlos confocal flag disagrees", znlos(replace("isConfocal", 1)),
         "isConfocal is True but 'data' has 7 axes"),
        ("znlos missing deltaT", znlos(lambda f: f.__delitem__("deltaT")),
         "field 'deltaT' is missing"),
        ("znlos bent wall", znlos(lambda f: f["cameraGridPositions"].__setitem__(
            (2, 1, 1), 0.05)), "not a plane"),
        ("truncated MATLAB", lambda p: p.write_bytes(b"MATLAB 5.0 MAT-file" + b" " * 40),
         "cannot read"),
    ]


@pytest.mark.parametrize("name, make, message", malformed(), ids=[m[0] for m in malformed()])
def test_each_malformed_file_gives_its_one_line_error(tmp_path, name, make, message):
    path = tmp_path / "bad.mat"
    make(path)
    with pytest.raises(CaptureError, match=message) as error:
        read_capture(path, **({"wall_size": 1.0, "bin_width": DT} if "fk" in name else {}))
    assert "\n" not in str(error.value)


def test_a_capture_is_the_same_object_whatever_the_format(assert_capture, tmp_path):
    """The same single-laser wall through two formats (tal, Liu's MAT_PHASOR_FIELDS) gives equal
    Captures: histograms, axes, laser, bins."""
    x, y = axes()
    laser = (0.0, 0.0, 0.0)
    H = analytic_H(x, y, laser)
    tal = read_capture(write_tal(tmp_path / "t.hdf5", H.transpose(0, 2, 1), "T_Sx_Sy",
                                 grid_xy3(x, y), np.zeros((1, 1, 3))))
    scan = grid_xy3(x, y).transpose(1, 0, 2).reshape(-1, 3)
    pf = read_capture(save(tmp_path / "p.mat", {"dataset": {
        "data": H.reshape(len(H), -1).T[:, None, :], "t": len(H), "deltat": DT, "t0": 0.0,
        "laserPos": scan, "laserOrigin": np.zeros(3), "cameraPos": np.zeros((1, 3)),
        "cameraOrigin": np.zeros(3)}}, "v5"))
    for capture in (tal, pf):
        assert isinstance(capture, Capture) and capture.shape == (len(y), len(x))
        assert_capture(capture, H, x, y, laser, **EXACT)


# --- zpnlos info --------------------------------------------------------------------------------

def test_info_says_what_a_file_holds(tmp_path, capsys):
    import json

    from zpnlos_cl.apps.cli.main import main

    x, y = axes()
    lasers = np.array(LASERS).reshape(2, 2, 3)
    Hs = [analytic_H(x, y, laser, DEVICES, n_bins=200) for laser in lasers.reshape(-1, 3)]
    path = write_znlos(tmp_path / "e.hdf5", Hs, x, y, lasers, devices=DEVICES,
                       world=(rotation(0.3, 0.2, 0.1), np.array([1.0, 2.0, 3.0])))
    assert main(["info", str(path), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["format"] == "HDF5_ZNLOS" and info["lasers"] == 4 and not info["confocal"]
    assert info["wall_points"] == {"x": N, "y": N - 4} and info["bins"] == 200
    assert info["spacing_m"]["x"] == pytest.approx(DELTA)
    assert info["bin_width_m"] == pytest.approx(DT) and info["t_start_m"] == 0.0
    assert info["device_paths_included"] is True and info["wall_frame"] is not None
    assert main(["info", str(path)]) == 0
    text = capsys.readouterr().out
    assert "HDF5_ZNLOS" in text and "4 lasers (multi-laser)" in text and "20 x 16 points" in text

    fk = save(tmp_path / "fk.mat", {"meas": np.ones((4, 4, 8))}, "v5")
    assert main(["info", str(fk)]) == 2
    assert capsys.readouterr().err.count("\n") == 1  # one line, naming the flag
    assert main(["info", str(fk), "--wall-size", "2", "--bin-width", "32ps", "--rectified",
                 "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["confocal"] and info["lasers"] == 0
    assert info["bin_width_ps"] == pytest.approx(32)
    assert info["spacing_m"]["x"] == pytest.approx(2 / 3)  # 4 points from -1 to +1 m


# --- confocal and multi-laser files reconstruct their points ------------------------------------

def confocal_files(tmp_path):
    """(name, path, geometry) of the confocal formats, each holding the analytic capture."""
    x, y = axes()
    H = analytic_H(x, y, None)
    grid = grid_xy3(x, y)
    listed = grid.transpose(1, 0, 2).reshape(-1, 3)
    files = [("tal T_Sx_Sy", write_tal(tmp_path / "c.hdf5", H.transpose(0, 2, 1), "T_Sx_Sy",
                                       grid, grid), {}),
             ("tal T_Si", write_tal(tmp_path / "l.hdf5", H.reshape(len(H), -1), "T_Si", listed,
                                    listed), {})]
    devices_H = analytic_H(x, y, None, DEVICES)
    for reverse in (False, True):
        files.append((f"Z-NLOS 5-D {'spatial' if reverse else 'channels'} first",
                      write_znlos(tmp_path / f"z{reverse}.hdf5", [devices_H], x, y, None,
                                  devices=DEVICES, reverse=reverse), {}))
    xf, yf = fk_axes(WALL, N + 1, N + 1)  # the f-k release's wall: N + 1 points, spacing Δ
    shifts = np.arange((N + 1) ** 2).reshape(N + 1, N + 1) % 5
    meas = fk_meas(analytic_H(xf, yf, None), shifts)
    for version in MAT_VERSIONS:
        files.append((f"f-k {version}", save(tmp_path / f"fk{version}.mat", {
            "meas": meas, "tofgrid": fk_tofgrid(shifts, DT)}, version),
            {"wall_size": WALL, "bin_width": DT}))
    return files


def test_every_confocal_format_reconstructs_its_points_at_their_places(tmp_path):
    for name, path, geometry in confocal_files(tmp_path):
        capture = read_capture(path, **geometry)
        assert capture.confocal, name
        focuses_on_both_points(capture)


@pytest.mark.slow
def test_every_multi_laser_format_reconstructs_its_points_at_their_places(tmp_path):
    x, y = axes()
    n_bins = 200
    lasers = np.array(LASERS).reshape(2, 2, 3)
    Hs = [analytic_H(x, y, laser, n_bins=n_bins) for laser in lasers.reshape(-1, 3)]
    laser_grid = lasers.transpose(1, 0, 2)  # [lx, ly] with x along lx
    H5 = np.stack([np.stack([Hs[2 * j + i].transpose(0, 2, 1) for j in range(2)], 1)
                   for i in range(2)], 1)
    listed = grid_xy3(x, y).transpose(1, 0, 2).reshape(-1, 3)
    H3 = np.stack([H.reshape(n_bins, -1) for H in Hs], 1)
    device_Hs = [analytic_H(x, y, laser, DEVICES, n_bins=n_bins) for laser in lasers.reshape(-1, 3)]
    paths = [write_tal(tmp_path / "e.hdf5", H5, "T_Lx_Ly_Sx_Sy", grid_xy3(x, y), laser_grid),
             write_tal(tmp_path / "l.hdf5", H3, "T_Li_Si", listed, lasers.reshape(-1, 3))]
    paths += [write_znlos(tmp_path / f"z{r}.hdf5", device_Hs, x, y, lasers, devices=DEVICES,
                          reverse=r) for r in (False, True)]
    for path in paths:
        multi = read_capture(path)
        assert isinstance(multi, MultiLaserCapture) and len(multi) == 4
        focuses_on_both_points(multi)


def test_info_piped_into_a_reader_that_stops_early_is_not_a_bug(tmp_path):
    import os
    import subprocess
    import sys
    from pathlib import Path

    import zpnlos_cl

    env = dict(os.environ, PYTHONPATH=str(Path(zpnlos_cl.__file__).resolve().parent.parent))
    x, y = axes()
    path = write_tal(tmp_path / "a.hdf5", analytic_H(x, y, (0, 0, 0)).transpose(0, 2, 1),
                     "T_Sx_Sy", grid_xy3(x, y), np.zeros((1, 1, 3)))
    run = subprocess.run(f"'{sys.executable}' -m zpnlos_cl info '{path}' | head -c 1",
                         shell=True, capture_output=True, text=True, env=env, timeout=120)
    assert run.stdout == str(path)[:1]  # info ran: its first line is the file's path
    assert "bug" not in run.stderr and "Traceback" not in run.stderr


def test_an_hdf5_file_is_told_by_its_signature_as_the_hdf5_library_tells_it(tmp_path):
    """:func:`zpnlos_cl.io.hdf5.is_hdf5` (read without importing h5py) agrees with h5py's: a
    plain HDF5 file, one behind a user block (512 bytes, as MATLAB v7.3 writes, and 2048), a
    v5 MATLAB file, a text file, an empty one and one holding the signature at an offset the
    library never looks at."""
    from zpnlos_cl.io.hdf5 import SIGNATURE, is_hdf5

    files = {}
    for block in (0, 512, 2048):
        files[f"block{block}.h5"] = tmp_path / f"block{block}.h5"
        with h5py.File(files[f"block{block}.h5"], "w", userblock_size=block) as f:
            f["x"] = np.arange(3)
    files["v5.mat"] = tmp_path / "v5.mat"
    scipy.io.savemat(files["v5.mat"], {"x": np.arange(3)})
    for name, data in (("text.txt", b"not hdf5"), ("empty", b""),
                       ("odd", b"\0" * 100 + SIGNATURE + b"\0" * 600)):
        files[name] = tmp_path / name
        files[name].write_bytes(data)
    told = {name: is_hdf5(path) for name, path in files.items()}
    assert told == {name: h5py.is_hdf5(path) for name, path in files.items()}
    assert told == {"block0.h5": True, "block512.h5": True, "block2048.h5": True,
                    "v5.mat": False, "text.txt": False, "empty": False, "odd": False}
