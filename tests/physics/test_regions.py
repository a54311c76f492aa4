"""Specification of voxel grids of their own (x and y ranges): a region is the same region cut
from the whole reconstruction, on both backends and every storage; a region beyond the wall is
the direct sum of eq. 6; the FFT frame is the smallest fast size >= N + M − 1; banks hold the
N + M − 1 lattice; a region's file is smaller; ranges snap to the lattice."""

import warnings

import h5py
import numpy as np
import pytest

from zpnlos_cl import Lens, point_capture, reconstruct, setup
from zpnlos_cl.errors import OptionError
from zpnlos_cl.physics.geometry import plane_geometry
from zpnlos_cl.physics.lenses import plane_carrier
from zpnlos_cl.physics.storage import KERNEL_STORAGES, bank_bytes

TOLERANCE = 1e-4  # of the whole volume's maximum: float32 against float64
ASM_RMSE = 0.02  # asm against the sampled kernel, max-normalised
CUT = (slice(3, 31), slice(5, 21))  # y 3..30, x 5..20 of a 32² wall: off-centre, asymmetric
LENSES = [Lens("rsd"), Lens("bzp"), Lens("pzp", bits=2), Lens("trimmed", window=11),
          Lens("szp")]


def lens_id(lens):
    return f"{lens.name}-{lens.bits}-{lens.window}"


@pytest.fixture(scope="module")
def capture():
    return point_capture([(0.1, -0.05, 0.5), (-0.3, 0.2, 0.7)], wall_points=32)


def ranges(capture):
    """The x and y ranges (m) of CUT on the capture's wall."""
    return (dict(x_range=(capture.sensor_x[CUT[1].start], capture.sensor_x[CUT[1].stop - 1]),
                 y_range=(capture.sensor_y[CUT[0].start], capture.sensor_y[CUT[0].stop - 1])))


def quiet_reconstruct(*args, **kwargs):
    """reconstruct() without warnings, on the capture's own lattice (regions are specified on
    it; the coarser lattices of sampling="auto" are test_sampling's)."""
    kwargs.setdefault("cycles", 0)  # the single frequency these tests specify
    kwargs.setdefault("sampling", "native")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return reconstruct(*args, **kwargs)


@pytest.mark.parametrize("backend", ["numpy", "opencl"])
@pytest.mark.parametrize("storage", KERNEL_STORAGES)
@pytest.mark.parametrize("lens", LENSES, ids=lens_id)
def test_a_region_equals_the_same_region_cut_from_the_whole_volume(capture, lens, storage,
                                                                     backend):
    options = dict(storage=storage, backend=backend, planes=6)
    whole = quiet_reconstruct(capture, lens, **options)
    region = quiet_reconstruct(capture, lens, **options, **ranges(capture))
    cut = whole.volume[(slice(None),) + CUT]
    assert region.volume.shape == cut.shape
    np.testing.assert_array_equal(region.x, whole.x[CUT[1]])
    np.testing.assert_allclose(region.y, whole.y[CUT[0]], atol=1e-12)
    assert np.abs(region.volume - cut).max() <= TOLERANCE * whole.volume.max()


@pytest.mark.parametrize("backend", ["numpy", "opencl"])
def test_an_asm_region_matches_the_sampled_kernel_as_on_the_whole_wall(capture, backend):
    """``asm`` band-limits the RSD spectrum to the kernel lattice's reach, which a region
    changes, so a region is not bit for bit the cut of the whole; it stands for the region's
    sampled kernel as closely as the whole wall's asm stands for the whole kernel (measured
    RMSE 0.007 whole, 0.011 for this region, of max-normalised volumes)."""
    from zpnlos_cl import rmse

    for extent in ({}, ranges(capture)):
        asm = quiet_reconstruct(capture, "rsd", storage="asm", backend=backend, planes=6, **extent)
        fly = quiet_reconstruct(capture, "rsd", storage="fly", backend=backend, planes=6, **extent)
        assert rmse(asm.volume, fly.volume) <= ASM_RMSE


@pytest.mark.parametrize("backend", ["numpy", "opencl"])
@pytest.mark.parametrize("lens", [Lens("rsd"), Lens("bzp")], ids=lens_id)
def test_a_pulse_region_equals_the_same_region_cut_from_the_whole_volume(capture, lens, backend):
    options = dict(backend=backend, planes=6, cycles=4, storage="fly")
    whole = quiet_reconstruct(capture, lens, **options)
    region = quiet_reconstruct(capture, lens, **options, **ranges(capture))
    cut = whole.volume[(slice(None),) + CUT]
    assert np.abs(region.volume - cut).max() <= TOLERANCE * whole.volume.max()


@pytest.mark.parametrize("backend", ["numpy", "opencl"])
def test_a_region_beyond_the_wall_is_the_direct_sum_of_eq6(backend):
    capture = point_capture([(0.05, 0.1, 0.4)], wall_points=16)
    depths = np.array([0.3, 0.45])
    recon = quiet_reconstruct(capture, "rsd", backend=backend, depths=depths,
                              x_range=(0.6, 1.2), y_range=(-0.2, 0.1))
    assert recon.x[0] > capture.sensor_x[-1]  # wholly beyond the wall, M ≠ N
    assert len(recon.x) != capture.shape[1] and len(recon.y) != capture.shape[0]
    lam = recon.wavelength_m
    chosen = setup(capture, "rsd", backend="numpy", depths=depths, sampling="native", cycles=0)
    fields = chosen.engine.phasor_field(capture, chosen.frequencies, chosen.plan())
    xs, ys = np.meshgrid(capture.sensor_x, capture.sensor_y)
    for p, z in enumerate(depths):
        direct = np.empty((len(recon.y), len(recon.x)))
        for iy, yv in enumerate(recon.y):
            for ix, xv in enumerate(recon.x):
                distance = np.sqrt((xv - xs) ** 2 + (yv - ys) ** 2 + z ** 2)
                direct[iy, ix] = abs(np.sum(fields[0] * np.exp(2j * np.pi * distance / lam)
                                            / distance))
        assert np.abs(recon.volume[p] - direct).max() <= TOLERANCE * direct.max()


def test_the_fft_convolution_of_m_voxels_equals_the_direct_sum(capture):
    """Frame >= N + M − 1: the NumPy backend's smallest 2·3·5-smooth frame for the region; the
    field's and kernels' FFT product is the direct sum, including a lattice offset by more than
    the wall's width."""
    chosen = setup(capture, "rsd", backend="numpy", depths=[0.4], x_range=(-2.0, -1.2),
                   y_range=(-0.1, 0.2), sampling="native")
    g = chosen.geometry
    assert g.voxel_shape == (len(chosen.grid.y), len(chosen.grid.x))
    assert all(f >= n + m - 1 for f, n, m in zip(g.fft_shape, g.wall_shape, g.voxel_shape))
    assert not 0 <= g.centre[1] < g.kernel_shape[1]  # offset 0 lies outside this lattice
    propagator = chosen.engine.propagator(chosen.plan())
    field = chosen.engine.phasor_field(capture, chosen.frequencies, chosen.plan())[0]
    planes = propagator.plane_fields(np.fft.fft2(field, s=g.fft_shape), 0, 0, 1)[0]
    lam = chosen.frequencies.wavelength_m
    xs, ys = np.meshgrid(capture.sensor_x, capture.sensor_y)
    direct = np.array([[np.sum(field * np.exp(2j * np.pi * np.sqrt((xv - xs) ** 2 + (yv - ys) ** 2
                                                                   + 0.16) / lam)
                               / np.sqrt((xv - xs) ** 2 + (yv - ys) ** 2 + 0.16))
                        for xv in chosen.grid.x] for yv in chosen.grid.y])
    with_carrier = planes * plane_carrier(0.4, 1 / lam)
    assert np.abs(with_carrier - direct).max() <= 1e-9 * np.abs(direct).max()


def test_the_frame_is_the_smallest_fast_size_of_n_plus_m_minus_1():
    from zpnlos_cl.physics.geometry import next_power_of_two

    half = plane_geometry((256, 256), (1.0, 1.0), next_power_of_two, voxel_shape=(128, 128),
                          voxel_start=(64, 64))
    assert half.kernel_shape == (383, 383) and half.fft_shape == (512, 512)
    assert half.symmetric
    small = plane_geometry((256, 256), (1.0, 1.0), next_power_of_two, voxel_shape=(1, 1),
                           voxel_start=(300, -40))
    assert small.fft_shape == (256, 256) and not small.symmetric
    assert list(small.offsets(1)[[0, -1]]) == [-40 - 255, -40]


@pytest.mark.parametrize("storage", ["spatial", "spectral"])
@pytest.mark.parametrize("lens", [Lens("bzp"), Lens("rsd"), Lens("trimmed", window=11)],
                         ids=lens_id)
def test_a_region_bank_holds_the_n_plus_m_minus_1_lattice(capture, lens, storage):
    recon = quiet_reconstruct(capture, lens, storage=storage, planes=4, **ranges(capture))
    g = setup(capture, lens, storage=storage, planes=4, sampling="native",
              **ranges(capture)).geometry
    assert g.kernel_shape == (32 + 28 - 1, 32 + 16 - 1)
    assert recon.bank_bytes == bank_bytes(lens, storage, 4, g.bank_kernel(lens), g.fft_shape)
    whole = quiet_reconstruct(capture, lens, storage=storage, planes=4)
    assert recon.bank_bytes <= whole.bank_bytes
    if lens.name != "trimmed" and storage == "spatial":  # (spectral: the same 64² frames)
        assert recon.bank_bytes < whole.bank_bytes


def test_ranges_snap_to_the_nearest_lattice_points(capture):
    dx = capture.spacing[1]
    x0 = capture.sensor_x[0]
    grid = setup(capture, "rsd", planes=1, x_range=(x0 + 2.4 * dx, x0 + 7.6 * dx),
                 sampling="native").grid
    np.testing.assert_allclose(grid.x, x0 + dx * np.arange(2, 9))
    one = setup(capture, "rsd", planes=1, x_range=(0.01, 0.01), y_range=(0.3, 0.3),
                sampling="native").grid
    assert one.shape == (1, 1, 1)


@pytest.mark.parametrize("bad", [(0.3, 0.1), (0.0, np.inf), ("a", 1)])
def test_a_bad_range_is_a_one_line_error(capture, bad):
    with pytest.raises(OptionError, match="x_range"):
        setup(capture, "rsd", planes=1, x_range=bad, sampling="native")


def test_a_region_file_is_smaller_and_says_what_was_modelled(tmp_path, capture):
    from zpnlos_cl.io.formats.tal import write_capture
    from zpnlos_cl.physics.geometry import next_power_of_two, next_smooth
    from zpnlos_cl.apps.cli.main import main

    path = tmp_path / "capture.h5"
    write_capture(path, capture)
    whole, region = tmp_path / "whole.h5", tmp_path / "region.h5"
    native = ["--quiet", "--planes", "8", "--sampling", "native", "--cycles", "0"]
    assert main(["reconstruct", str(path), "-o", str(whole), *native]) == 0
    assert main(["reconstruct", str(path), "-o", str(region), *native,
                 "--x-range", "-0.2", "0.2", "--y-range", "0", "0.3"]) == 0
    assert region.stat().st_size < whole.stat().st_size
    with h5py.File(region) as f:
        assert f["volume"].shape == (8, len(f["y"]), len(f["x"]))
        assert f["x"][0] == pytest.approx(-0.2, abs=capture.spacing[1] / 2)
        assert list(f.attrs["voxels"]) == [8, len(f["y"]), len(f["x"])]
        fast = next_smooth if f.attrs["fft"] in ("vkfft", "scipy") else next_power_of_two
        assert list(f.attrs["fft_shape"]) == [fast(32 + len(f["y"]) - 1),
                                              fast(32 + len(f["x"]) - 1)]
        assert f.attrs["sampling"] == "native"
