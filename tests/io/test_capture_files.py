"""Capture and reconstruction files: tal in and out, validation, atomic writes (every other
format: test_formats.py)."""

import hashlib
import json
import os

import h5py
import numpy as np
import pytest

import zpnlos_cl
from zpnlos_cl import (Capture, CaptureError, OptionError, point_capture, read_capture,
                       read_reconstruction, reconstruct, render, write_capture,
                       write_reconstruction)
from zpnlos_cl.capture.lazy import LazyH

# What tal writes (tal/enums.py, tal/io/capture_data.py): these are the spec, not our constants.
TAL_KEYS = {"H", "H_format", "sensor_xyz", "sensor_grid_xyz", "sensor_grid_normals",
            "sensor_grid_format", "laser_xyz", "laser_grid_xyz", "laser_grid_normals",
            "laser_grid_format", "volume_format", "delta_t", "t_start",
            "t_accounts_first_and_last_bounces", "scene_info"}
TAL_H_FORMAT = {"UNKNOWN": 0, "T_Sx_Sy": 1, "T_Lx_Ly_Sx_Sy": 2, "T_Si": 3, "T_Li_Si": 4}
TAL_GRID_FORMAT = {"UNKNOWN": 0, "N_3": 1, "X_Y_3": 2}


@pytest.fixture(scope="module")
def rendered():
    """A rendered R on a 24 x 20 wall (not square, so a transposed axis cannot pass unnoticed)."""
    full = render("R", wall_points=24, backend="numpy")
    return Capture(np.asarray(full.H)[:, 2:22, :], full.sensor_x, full.sensor_y[2:22], full.laser,
                   full.delta_t, full.t_start, scene_info=full.scene_info)


def files_in(folder):
    return sorted(p.name for p in folder.iterdir())


def write_tal_like(path, H_txy, x, y, *, laser=(0.0, 0.0, 0.0), delta_t=0.01, t_start=0.5,
                   h_format=1, grid=None, laser_grid=None, scene_info="config:\n  name: test\n",
                   drop=(), **overrides):
    """A file laid out the way tal's write_hdf5 writes one (enums, None as empty datasets)."""
    if grid is None:
        xs, ys = np.meshgrid(x, y, indexing="ij")
        grid = np.stack([xs, ys, np.zeros_like(xs)], axis=-1).astype(np.float32)
    if laser_grid is None:
        laser_grid = np.asarray(laser, np.float32).reshape(1, 1, 3)
    fields = {
        "H": np.asarray(H_txy), "sensor_xyz": np.array([0, -0.5, 1.0], np.float32),
        "sensor_grid_xyz": grid, "sensor_grid_normals": np.zeros_like(grid) + [0, 0, 1],
        "laser_xyz": np.array([0, -0.5, 1.0], np.float32), "laser_grid_xyz": laser_grid,
        "laser_grid_normals": np.zeros_like(laser_grid) + [0, 0, 1], "volume_format": None,
        "delta_t": delta_t, "t_start": t_start, "t_accounts_first_and_last_bounces": False,
        "scene_info": scene_info}
    fields.update(overrides)
    with h5py.File(path, "w") as f:
        for key, value in fields.items():
            if key in drop:
                continue
            f[key] = h5py.Empty(float) if value is None else value
        grid_format = 2 if grid.ndim == 3 else 1
        for key, table, value in (("H_format", TAL_H_FORMAT, h_format),
                                  ("sensor_grid_format", TAL_GRID_FORMAT, grid_format),
                                  ("laser_grid_format", TAL_GRID_FORMAT, 2)):
            if key not in drop:
                f.create_dataset(key, (1,), dtype=h5py.enum_dtype(table, basetype="i"))[0] = value
    return path


def test_round_trip_write_read_is_lossless(tmp_path, rendered):
    path = write_capture(tmp_path / "r.hdf5", rendered)
    back = read_capture(path)
    assert np.array_equal(np.asarray(back.H), np.asarray(rendered.H))
    np.testing.assert_allclose(back.sensor_x, rendered.sensor_x, rtol=0, atol=1e-7)  # float32
    np.testing.assert_allclose(back.sensor_y, rendered.sensor_y, rtol=0, atol=1e-7)
    assert np.array_equal(back.laser, rendered.laser)
    assert (back.delta_t, back.t_start) == (rendered.delta_t, rendered.t_start)
    assert back.t_accounts_first_and_last_bounces is False and back.laser_device is None
    assert back.scene_info == rendered.scene_info
    assert files_in(tmp_path) == ["r.hdf5"]


def test_round_trip_keeps_the_device_paths(tmp_path):
    capture = point_capture([(0.1, 0.0, 0.5)], wall_points=8,
                            devices=((0.0, -0.5, -1.0), (0.25, -0.5, -1.0)))
    back = read_capture(write_capture(tmp_path / "d.h5", capture))
    assert back.t_accounts_first_and_last_bounces is True
    assert np.array_equal(back.laser_device, capture.laser_device)
    assert np.array_equal(back.sensor_device, capture.sensor_device)
    assert np.array_equal(np.asarray(back.H), capture.H)


def test_written_file_has_tal_field_names_dtypes_and_enum_types(tmp_path, rendered):
    path = write_capture(tmp_path / "r.hdf5", rendered)
    t, ny, nx = rendered.H.shape
    with h5py.File(path, "r") as f:
        assert set(f.keys()) == TAL_KEYS  # tal refuses any other key
        assert f["H"].dtype == np.float32 and f["H"].shape == (t, nx, ny)  # (T, Sx, Sy)
        assert np.array_equal(f["H"][()], np.asarray(rendered.H).transpose(0, 2, 1))
        for key, table, member in (("H_format", TAL_H_FORMAT, 1),
                                   ("sensor_grid_format", TAL_GRID_FORMAT, 2),
                                   ("laser_grid_format", TAL_GRID_FORMAT, 2)):
            assert h5py.check_enum_dtype(f[key].dtype) == table
            assert f[key].dtype == np.int32 and f[key].shape == (1,) and f[key][0] == member
        grid = f["sensor_grid_xyz"][()]
        assert grid.dtype == np.float32 and grid.shape == (nx, ny, 3)
        np.testing.assert_allclose(grid[:, 0, 0], rendered.sensor_x, atol=1e-7)  # x on axis 0
        np.testing.assert_allclose(grid[0, :, 1], rendered.sensor_y, atol=1e-7)
        assert np.all(grid[..., 2] == 0)
        assert f["sensor_grid_normals"].shape == (nx, ny, 3)
        assert f["laser_grid_xyz"].shape == f["laser_grid_normals"].shape == (1, 1, 3)
        assert f["laser_grid_xyz"].dtype == np.float32
        for key in ("volume_format", "sensor_xyz", "laser_xyz"):  # tal's None
            assert f[key].shape is None
        assert f["delta_t"].dtype == f["t_start"].dtype == np.float64 and f["delta_t"].shape == ()
        assert f["t_accounts_first_and_last_bounces"].dtype == np.bool_
        text = f["scene_info"][()].decode()
        assert json.loads(text)["scene"] == "R"  # JSON is valid YAML


@pytest.mark.parametrize("layout", ["X_Y_3", "old Y_X", "N_3 list"])
def test_reads_what_tal_writes(tmp_path, layout):
    x, y = np.linspace(-0.5, 0.5, 5), np.linspace(-0.4, 0.4, 4)
    rng = np.random.default_rng(0)
    H_tyx = rng.random((6, 4, 5)).astype(np.float32)
    xs, ys = np.meshgrid(x, y)  # [y, x]
    grid_yx = np.stack([xs, ys, np.zeros_like(xs)], -1).astype(np.float32)
    if layout == "X_Y_3":  # tal: grid (X, Y, 3), H (T, Sx, Sy)
        grid, H, h_format = grid_yx.transpose(1, 0, 2), H_tyx.transpose(0, 2, 1), 1
    elif layout == "old Y_X":  # x along the grid's second axis
        grid, H, h_format = grid_yx, H_tyx, 1
    else:  # N_3 list, x fastest, H (T, Si)
        grid, H, h_format = grid_yx.reshape(-1, 3), H_tyx.reshape(6, -1), 3
    path = write_tal_like(tmp_path / "tal.hdf5", H, x, y, grid=grid, h_format=h_format,
                          laser=(0.1, 0.0, 0.0))
    capture = read_capture(path)
    assert isinstance(capture.H, LazyH)
    assert np.array_equal(np.asarray(capture.H), H_tyx)
    assert np.array_equal(capture.H[2:4], H_tyx[2:4]) and np.array_equal(capture.H[-1], H_tyx[-1])
    np.testing.assert_allclose(capture.sensor_x, x, atol=1e-7)
    np.testing.assert_allclose(capture.sensor_y, y, atol=1e-7)
    np.testing.assert_allclose(capture.laser, (0.1, 0, 0), atol=1e-7)
    assert capture.delta_t == 0.01
    assert capture.t_start == pytest.approx(0.5 + 0.01 / 2)  # tal's bin 0 holds [0.5, 0.51)
    assert capture.scene_info == {"yaml": "config:\n  name: test\n"}  # not JSON: kept as text


def test_reconstruction_from_a_file_equals_the_one_from_memory(tmp_path, point_32):
    back = read_capture(write_capture(tmp_path / "p.h5", point_32))
    a = reconstruct(point_32, "rsd", backend="numpy", planes=8)
    b = reconstruct(back, "rsd", backend="numpy", planes=8)
    np.testing.assert_allclose(b.volume, a.volume, rtol=1e-6, atol=1e-6 * a.volume.max())


def bad_files():
    """(name, how to make it, expected message) for each kind of bad capture file."""
    x, y = np.linspace(-0.5, 0.5, 4), np.linspace(-0.5, 0.5, 4)
    H = np.ones((6, 4, 4), np.float32)
    xs, ys = np.meshgrid(x, y, indexing="ij")
    grid = np.stack([xs, ys, np.zeros_like(xs)], -1).astype(np.float32)

    def tal(**kw):
        return lambda p: write_tal_like(p, kw.pop("H", H), x, y, **kw)

    def text(content):
        return lambda p: p.write_bytes(content)

    def truncated(p):
        write_tal_like(p, np.ones((200, 4, 4), np.float32), x, y)
        p.write_bytes(p.read_bytes()[: os.path.getsize(p) // 2])

    irregular, raised = grid.copy(), grid.copy()
    irregular[2, 1, 1] += 0.01
    raised[..., 2] = 0.1
    return [
        ("missing field", tal(drop=("delta_t",)), "field 'delta_t' is missing"),
        ("wrong shape", tal(grid=grid[:3]), "shape"),
        ("wrong dtype", tal(H=H.astype(np.complex64)), "dtype complex64"),
        ("irregular grid", tal(grid=irregular), "regular planar"),
        ("laser off a raised wall", tal(grid=raised), "laser point lies 0.1 m off the relay wall"),
        ("two lasers", tal(laser_grid=np.zeros((2, 1, 3), np.float32)),
         "a multi-laser capture is T_Lx_Ly_Sx_Sy or T_Li_Si"),
        ("exhaustive H_format", tal(h_format=2), "needs 5 dimensions"),
        ("one time bin", tal(H=H[:1]), "at least 2"),
        ("not HDF5", text(b"time,x,y,value\n0,0,0,1\n"), "not an HDF5 file"),
        ("empty file", text(b""), "not an HDF5 file"),
        ("truncated", truncated, "truncated"),
    ]


@pytest.mark.parametrize("name, make, message", bad_files(), ids=[b[0] for b in bad_files()])
def test_each_bad_file_gives_its_one_line_error(tmp_path, name, make, message):
    path = tmp_path / "bad.hdf5"
    make(path)
    with pytest.raises(CaptureError, match=message) as error:
        read_capture(path)
    assert "\n" not in str(error.value)


@pytest.fixture
def bin_reads(monkeypatch):
    """How many times each time bin of the file's dataset 'H' is read: a counter over the bins
    that every h5py read of '/H' adds to (the returned dict's "bins", made on the first read)."""
    counts = {}
    original = h5py.Dataset.__getitem__

    def counting(self, key):
        if self.name == "/H":
            bins = counts.setdefault("bins", np.zeros(self.shape[0], np.int64))
            bins[key[0] if isinstance(key, tuple) else key] += 1
        return original(self, key)

    monkeypatch.setattr(h5py.Dataset, "__getitem__", counting)
    return counts


@pytest.mark.parametrize("backend", ["numpy", "opencl"])
def test_a_capture_file_is_scanned_for_nan_once_by_the_reconstruction(tmp_path, bin_reads,
                                                                       device, backend):
    """read_capture does not read H at all (it stays lazy); a reconstruction reads every bin once,
    and that single read is where NaN/inf is refused, with a one-line CaptureError."""
    capture = point_capture([(0.05, 0.0, 0.3)], wall_points=8)
    clean = write_capture(tmp_path / "clean.h5", capture)
    back = read_capture(clean)
    assert bin_reads.get("bins") is None, "read_capture read H"
    reconstruct(back, "rsd", backend=backend, device=device, depths=[0.25, 0.3])
    assert np.array_equal(bin_reads["bins"], np.ones(capture.n_bins, np.int64))

    H = np.asarray(capture.H).transpose(0, 2, 1).copy()  # tal's (t, x, y)
    H[5, 3, 2] = np.nan
    dirty = write_tal_like(tmp_path / "nan.h5", H, capture.sensor_x, capture.sensor_y,
                           delta_t=capture.delta_t, t_start=capture.t_start)
    bad = read_capture(dirty)  # lazy: reading the file does not look at H's values
    with pytest.raises(CaptureError, match="NaN or inf") as error:
        reconstruct(bad, "rsd", backend=backend, device=device, depths=[0.25, 0.3])
    assert "\n" not in str(error.value)


def test_missing_file_is_named(tmp_path):
    with pytest.raises(CaptureError, match="does not exist"):
        read_capture(tmp_path / "nowhere.hdf5")


def test_too_few_time_bins_for_the_wavelength_fail_at_reconstruction(tmp_path):
    capture = point_capture([(0.0, 0.0, 0.3)], wall_points=8, n_bins=3)
    back = read_capture(write_capture(tmp_path / "short.h5", capture))
    with pytest.raises(CaptureError, match="more time bins"):
        reconstruct(back, "rsd", backend="numpy", planes=2)


class Exploding:
    """A histogram source that is interrupted on its first read."""

    def __init__(self, shape):
        self.shape = shape

    def __getitem__(self, key):
        raise KeyboardInterrupt


def test_interrupted_capture_write_leaves_no_file_and_keeps_the_old_one(tmp_path, rendered):
    path = write_capture(tmp_path / "c.hdf5", rendered)
    before = path.read_bytes()
    broken = Capture(Exploding(rendered.H.shape), rendered.sensor_x, rendered.sensor_y,
                     rendered.laser, rendered.delta_t)
    with pytest.raises(KeyboardInterrupt):
        write_capture(path, broken)
    with pytest.raises(KeyboardInterrupt):
        write_capture(tmp_path / "new.hdf5", broken)
    assert files_in(tmp_path) == ["c.hdf5"] and path.read_bytes() == before


def test_capture_with_nan_is_not_written(tmp_path, rendered):
    H = np.asarray(rendered.H).copy()
    H[1, 2, 3] = np.inf
    bad = Capture(H, rendered.sensor_x, rendered.sensor_y, rendered.laser, rendered.delta_t)
    with pytest.raises(CaptureError, match="NaN or inf"):
        write_capture(tmp_path / "bad.hdf5", bad)
    assert files_in(tmp_path) == []


@pytest.fixture(scope="module")
def recon(point_32):
    return reconstruct(point_32, "bzp", storage="spatial", backend="numpy", planes=6)


def test_reconstruction_round_trip_keeps_volume_axes_and_attributes(tmp_path, point_32, recon):
    capture_path = write_capture(tmp_path / "p.hdf5", point_32)
    path = write_reconstruction(tmp_path / "v.h5", recon, capture_path=capture_path)
    back = read_reconstruction(path)
    assert back.volume.dtype == np.float32 and np.array_equal(back.volume, recon.volume)
    for axis in ("x", "y", "z"):
        assert np.array_equal(getattr(back, axis), getattr(recon, axis))
    attrs = back.attrs
    assert (attrs["lens"], attrs["storage"], attrs["backend"]) == ("bzp", "spatial", "numpy")
    assert attrs["device"] == "numpy" and attrs["wavelength_m"] == recon.wavelength_m
    assert attrs["timings_s"] == recon.timings and attrs["bank_bytes"] == recon.bank_bytes
    assert attrs["capture_file"] == "p.hdf5"
    assert attrs["capture_sha256"] == hashlib.sha256(capture_path.read_bytes()).hexdigest()
    assert attrs["version"] == zpnlos_cl.__version__
    with h5py.File(path, "r") as f:
        assert f["volume"].shape == recon.volume.shape  # [z, y, x]
        assert set(f.keys()) == {"volume", "x", "y", "z"}


class ExplodingVolume:
    """A volume whose second block of planes cannot be produced (an interrupted run)."""

    def __init__(self, volume):
        self.volume, self.shape = volume, volume.shape

    def __getitem__(self, key):
        if key.start:
            raise KeyboardInterrupt
        return self.volume[key]


def test_failed_reconstruction_write_leaves_no_file(tmp_path, recon, monkeypatch):
    path = write_reconstruction(tmp_path / "v.h5", recon)
    before = path.read_bytes()
    monkeypatch.setattr("zpnlos_cl.capture.lazy.BLOCK_BYTES", 4 * 32 * 32)  # one plane a block
    monkeypatch.setattr(recon, "volume", ExplodingVolume(recon.volume))
    with pytest.raises(KeyboardInterrupt):
        write_reconstruction(path, recon)
    assert files_in(tmp_path) == ["v.h5"] and path.read_bytes() == before
    with pytest.raises(OptionError, match="does not exist"):
        write_reconstruction(tmp_path / "no" / "such" / "v.h5", recon)
    with pytest.raises(CaptureError, match="does not exist"):
        write_reconstruction(tmp_path / "w.h5", recon, capture_path=tmp_path / "gone.h5")
    assert files_in(tmp_path) == ["v.h5"]


def test_reading_a_capture_file_as_a_reconstruction_names_the_missing_volume(tmp_path, rendered):
    path = write_capture(tmp_path / "c.h5", rendered)
    with pytest.raises(CaptureError, match="'volume' is missing"):
        read_reconstruction(path)


@pytest.mark.parametrize("umask", [0o022, 0o002, 0o077], ids=oct)
def test_written_files_get_the_users_normal_permissions(tmp_path, point_32, recon, umask):
    """Capture, reconstruction and figure files are created 0666 & ~umask, like any file a tool
    writes (not 0600, the mode of the temporary file they are written through)."""
    from zpnlos_cl.analysis.figures import show_volume

    old = os.umask(umask)
    try:
        capture_path = write_capture(tmp_path / "p.h5", point_32)
        volume_path = write_reconstruction(tmp_path / "v.h5", recon, capture_path=capture_path)
        figure_path = tmp_path / "v.png"
        show_volume(recon.volume, recon.x, recon.y, recon.z, figure_path)
    finally:
        os.umask(old)
    for path in (capture_path, volume_path, figure_path):
        assert oct(path.stat().st_mode & 0o777) == oct(0o666 & ~umask), path.name
