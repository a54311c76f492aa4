"""Every public name of ``zpnlos_cl`` is importable and does its work on a small case: the API
the README documents stays as it is while the package's insides move."""

from __future__ import annotations

import numpy as np
import pytest

import zpnlos_cl as z

EXPECTED = {
    "BACKENDS", "BatchRow", "BatchSummary", "Capture", "CaptureError", "CaptureFile",
    "CaptureGeometry", "CaptureSequence", "Options", "Reconstructor", "DeviceError",
    "KERNEL_STORAGES", "LENS_NAMES", "Lens", "MultiLaserCapture", "OptionError",
    "Reconstruction", "ReconstructionFile", "SCENE_NAMES", "STORAGES", "Scene", "VolumeGrid",
    "ZpnlosError", "ZpnlosWarning", "clean", "correlation", "depth_from_info", "depth_planes",
    "matched_window", "open_capture", "parse_size", "peak_position", "plane_rmse",
    "point_capture", "points_scene", "psnr", "read_capture", "read_reconstruction",
    "reconstruct", "render", "rmse", "run_batch", "scene", "setup", "wall_axis",
    "write_capture", "write_reconstruction"}
NUMPY = dict(backend="numpy", depths=[0.45, 0.5, 0.55], sampling="native")


def test_the_public_names_are_the_documented_ones():
    assert set(z.__all__) == EXPECTED
    assert all(hasattr(z, name) for name in z.__all__)
    assert isinstance(z.__version__, str) and z.__version__


def test_the_constants_and_errors():
    assert z.BACKENDS == ("opencl", "numpy") and "asm" in z.STORAGES
    assert set(z.KERNEL_STORAGES) <= set(z.STORAGES) and "bzp" in z.LENS_NAMES
    assert "R" in z.SCENE_NAMES
    for error in (z.CaptureError, z.DeviceError, z.OptionError):
        assert issubclass(error, z.ZpnlosError)
    assert issubclass(z.ZpnlosWarning, Warning)
    assert z.parse_size("64MB") == 64 * 10**6
    assert z.matched_window((63, 63), bytes_per_value=16) % 2 == 1
    assert z.Lens("pzp", bits=2).bits == 2 and z.Options(lens="rsd").lens == "rsd"


@pytest.fixture(scope="module")
def capture():
    return z.point_capture([(0.1, -0.05, 0.5)], wall_points=16)


def test_a_capture_reconstructs_and_is_measured(capture, tmp_path):
    assert isinstance(capture, z.Capture) and isinstance(capture.geometry, z.CaptureGeometry)
    recon = z.reconstruct(capture, "rsd", **NUMPY)
    assert isinstance(recon, z.Reconstruction) and recon.volume.shape[0] == 3
    other = z.reconstruct(capture, "bzp", **NUMPY)
    assert 0 <= z.rmse(other.volume, recon.volume) <= 1
    assert z.plane_rmse(other.volume, recon.volume).shape == (3,)
    assert z.psnr(recon.volume, recon.volume) == np.inf
    assert z.correlation(recon.volume, recon.volume) == pytest.approx(1.0)
    x, y, depth = z.peak_position(recon.volume, recon.x, recon.y, recon.z)
    assert abs(x - 0.1) < 0.1 and abs(y + 0.05) < 0.1 and 0.45 <= depth <= 0.55
    assert isinstance(z.VolumeGrid(recon.x, recon.y, recon.z), z.VolumeGrid)
    assert z.setup(capture, "rsd", **NUMPY) is not None
    reconstructor = z.Reconstructor(capture, "rsd", **NUMPY)
    try:
        assert np.allclose(reconstructor(capture).volume, recon.volume)
    finally:
        reconstructor.close()
    path = z.write_reconstruction(tmp_path / "recon.h5", recon)
    stored = z.read_reconstruction(path)
    assert isinstance(stored, z.ReconstructionFile) and stored.volume.shape == recon.volume.shape


def test_captures_go_to_files_and_back(capture, tmp_path):
    path = z.write_capture(tmp_path / "capture.h5", capture)
    opened = z.open_capture(path)
    assert isinstance(opened, z.CaptureFile)
    assert np.allclose(np.asarray(z.read_capture(path).H), np.asarray(capture.H))
    assert z.clean(capture, t_range=None) is not None
    assert len(z.depth_planes(capture, z_min=0.4, z_max=0.6, planes=3)) == 3
    assert len(z.wall_axis(1.0, 16)) == 16
    sequence = z.CaptureSequence(capture, 2, lambda k: np.asarray(capture.H))
    assert len(sequence) == 2
    two = z.MultiLaserCapture((capture, capture))
    assert len(two.captures) == 2


def test_scenes_render_and_batches_run(tmp_path):
    letter = z.scene("R")
    assert isinstance(letter, z.Scene)
    points = z.points_scene([(0.0, 0.0, 0.5)])
    rendered = z.render(points, wall_points=8, backend="numpy")
    assert rendered.H.shape[1:] == (8, 8)
    assert z.depth_from_info(rendered.scene_info) is not None
    # run_batch starts a Dask cluster (half a minute): tests/apps/ runs it; here its rows
    assert callable(z.run_batch)
    row = z.BatchRow(capture="one.h5", output="one.recon.h5", status="done")
    summary = z.BatchSummary([row], tmp_path, options={}, options_key="", scheduler="local")
    assert summary.rows[0].status == "done"
