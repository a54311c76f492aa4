"""A point reflector focuses at its own position."""

import numpy as np
import pytest

from zpnlos_cl import Lens, peak_position, point_capture, reconstruct

POINT = (0.1, -0.05, 0.5)
LENSES = [Lens("rsd"), Lens("szp"), Lens("bzp"), Lens("pzp", bits=2), Lens("pzp", bits=4)]


def voxel_error(recon, point):
    """|peak − point| in units of the voxel spacing along x, y and z."""
    peak = np.array(peak_position(recon.volume, recon.x, recon.y, recon.z))
    spacing = np.array([recon.x[1] - recon.x[0], recon.y[1] - recon.y[0],
                        recon.z[1] - recon.z[0]])
    return np.abs(peak - np.array(point)) / spacing


@pytest.mark.parametrize("lens", LENSES, ids=lambda lens: lens.label)
def test_point_reflector_focuses_within_one_voxel_in_x_and_y(point_32, device, lens):
    error = voxel_error(reconstruct(point_32, lens, device=device), POINT)
    assert error[0] <= 1 and error[1] <= 1


@pytest.mark.parametrize("lens", LENSES, ids=lambda lens: lens.label)
def test_point_reflector_focuses_within_one_voxel_in_z_with_a_pulse(point_32, device, lens):
    error = voxel_error(reconstruct(point_32, lens, cycles=4, device=device), POINT)
    assert np.all(error <= 1), error


def test_two_points_at_different_depths_each_focus_on_their_own_plane(device):
    points = [(-0.2, 0.15, 0.4), (0.2, -0.1, 0.7)]
    capture = point_capture(points, wall_points=32)
    recon = reconstruct(capture, "rsd", cycles=4, device=device)
    for x, y, z in points:
        ix = np.argmin(abs(recon.x - x))
        iy = np.argmin(abs(recon.y - y))
        column = recon.volume[:, iy, ix]
        assert abs(recon.z[np.argmax(column)] - z) <= recon.z[1] - recon.z[0]


def test_device_paths_inside_t_are_removed(device):
    plain = point_capture([POINT], wall_points=32)
    with_devices = point_capture([POINT], wall_points=32,
                                 devices=((0.6, 0.1, -1.5), (-0.4, 0.3, -1.2)))
    assert with_devices.t_accounts_first_and_last_bounces
    depths = np.linspace(0.3, 0.7, 13)
    a = reconstruct(plain, "rsd", cycles=4, depths=depths, device=device)
    b = reconstruct(with_devices, "rsd", cycles=4, depths=depths, device=device)
    assert peak_position(a.volume, a.x, a.y, a.z) == peak_position(b.volume, b.x, b.y, b.z)
    assert np.all(voxel_error(b, POINT)[:2] <= 1)


def test_t_start_shifts_are_honoured(device):
    late = point_capture([POINT], wall_points=32, t_start=0.6)
    recon = reconstruct(late, "rsd", cycles=4, device=device)
    assert np.all(voxel_error(recon, POINT) <= 1)
