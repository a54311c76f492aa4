"""|Φ| of a batch of inverse-FFT frames, cropped to the voxels, into the volume: the device's
kernel (``plane_magnitude.cl``) and, on the host's CPU device, NumPy on the mapped frames agree
to float32 rounding, into an array or any volume that takes plane slices (an HDF5 dataset)."""

from types import SimpleNamespace

import numpy as np
import pytest

from zpnlos_cl.backends.opencl.magnitude import DeviceMagnitude, HostMagnitude, magnitude_for
from zpnlos_cl.backends.opencl.memory import Allocator

CROP = dict(ny=5, nx=7, fy=12, fx=16, oy=3, ox=6)  # the voxels at rows 3..7, columns 6..12


class SlicedVolume:
    """A volume that, as an HDF5 dataset, only takes whole plane slices."""

    def __init__(self, shape):
        self.data = np.zeros(shape, np.float32)

    def __setitem__(self, key, value):
        assert isinstance(key, slice)
        self.data[key] = value


@pytest.fixture()
def frames(device):
    rng = np.random.default_rng(3)
    values = (rng.normal(size=(4, 12, 16)) + 1j * rng.normal(size=(4, 12, 16)))
    return values.astype(np.complex64), device.to_device(values.astype(np.complex64))


def expected(values, planes):
    c = CROP
    return np.abs(values[:planes, c["oy"]:c["oy"] + c["ny"], c["ox"]:c["ox"] + c["nx"]])


@pytest.mark.parametrize("kind", [DeviceMagnitude, HostMagnitude])
def test_each_magnitude_writes_the_cropped_planes_of_a_batch_where_they_go(device, frames, kind):
    values, on_device = frames
    if kind is HostMagnitude and not device.host_cpu:
        pytest.skip("the host's magnitude maps the frames of the host's CPU device")
    magnitude = (DeviceMagnitude(device, Allocator(device), 4, (5, 7)) if kind is DeviceMagnitude
                 else HostMagnitude(device.queue, 4, (5, 7)))
    volume = np.full((9, 5, 7), -1.0, np.float32)
    magnitude(on_device, 2, 5, volume, CROP)  # a last batch of three planes of four
    assert np.allclose(volume[2:5], expected(values, 3), rtol=2e-7, atol=0)
    assert np.all(volume[:2] == -1) and np.all(volume[5:] == -1)  # no other plane
    sliced = SlicedVolume((9, 5, 7))
    magnitude(on_device, 5, 9, sliced, CROP)
    assert np.allclose(sliced.data[5:9], expected(values, 4), rtol=2e-7, atol=0)


def test_the_host_cpu_device_takes_the_magnitude_on_the_host_and_other_devices_by_kernel(device):
    allocator = Allocator(device)
    assert isinstance(magnitude_for(device, allocator, 4, (5, 7)),
                      HostMagnitude if device.host_cpu else DeviceMagnitude)
    other = SimpleNamespace(host_cpu=False, program=device.program, queue=device.queue,
                            empty=device.empty)
    assert isinstance(magnitude_for(other, Allocator(other), 4, (5, 7)), DeviceMagnitude)
