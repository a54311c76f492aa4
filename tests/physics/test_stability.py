"""Where methods fail numerically, the reconstruction still returns finite values."""

import numpy as np
import pytest

from zpnlos_cl import Capture, OptionError, point_capture, reconstruct
from zpnlos_cl.physics.storage import KERNEL_STORAGES


@pytest.mark.parametrize("lens", ["rsd", "szp", "bzp", "pzp", "trimmed", "fzp"])
def test_planes_very_close_to_the_wall_stay_finite(point_32, device, lens):
    depths = np.array([1e-6, 1e-4, 1e-3, point_32.delta / 4])
    for backend in ("opencl", "numpy"):
        recon = reconstruct(point_32, lens, depths=depths, backend=backend, device=device)
        assert np.all(np.isfinite(recon.volume))


@pytest.mark.parametrize("storage", KERNEL_STORAGES)
def test_wavelength_at_the_sampling_limit_stays_finite(point_32, device, storage):
    recon = reconstruct(point_32, "bzp", wavelength_delta=2.0, storage=storage, device=device)
    assert np.all(np.isfinite(recon.volume))


def test_wavelength_below_the_sampling_limit_is_refused(point_32):
    with pytest.raises(OptionError, match="sampling limit 2Δ"):
        reconstruct(point_32, "rsd", wavelength_delta=1.5)


@pytest.mark.parametrize("cycles", [0, 4])
def test_all_zero_capture_gives_an_all_zero_volume(point_32, device, cycles):
    empty = Capture(np.zeros_like(point_32.H), point_32.sensor_x, point_32.sensor_y,
                    point_32.laser, point_32.delta_t)
    for backend in ("opencl", "numpy"):
        recon = reconstruct(empty, "rsd", cycles=cycles, backend=backend, device=device)
        assert np.all(recon.volume == 0)


def test_far_planes_with_large_phase_keep_float32_accuracy(device):
    far = point_capture([(0.0, 0.0, 4.0)], wall_points=32)
    depths = np.array([3.9, 4.0, 4.1])
    a = reconstruct(far, "rsd", depths=depths, backend="numpy")
    b = reconstruct(far, "rsd", depths=depths, device=device)
    assert np.abs(a.volume - b.volume).max() <= 1e-4 * a.volume.max()
