"""Device limits as GPUs have them: every buffer under the device's largest allocation
(CL_DEVICE_MAX_MEM_ALLOC_SIZE; a bank too large for one is split with the volume's planes),
every launch within the device's work-group limit, and no kernel needing fp64. The limits are
faked on the test device (PoCL's CPU device), or Oclgrind's (a 128 MiB buffer, 1024 work items
per group)."""

from __future__ import annotations

import re

import numpy as np
import pytest

from device_buffers import counted_buffers
from zpnlos_cl import point_capture, reconstruct, setup
from zpnlos_cl.backends.opencl.device import Device
from zpnlos_cl.backends.opencl.sources import KERNEL_DIRS
from zpnlos_cl.capture.model import CaptureGeometry, wall_axis
from zpnlos_cl.physics import storage as storages
from zpnlos_cl.physics.lenses import LENS_NAMES, Lens

MiB = 2**20
OCLGRIND_ALLOCATION = 128 * MiB  # what Oclgrind's device reports, as many GPUs of 512 MiB


def limit_allocation(monkeypatch, size: int) -> None:
    """Make the device report ``size`` bytes as its largest single buffer."""
    monkeypatch.setattr(Device, "max_allocation", property(lambda self: size))


def paper_geometry() -> CaptureGeometry:
    """The paper's capture without its histograms: a 2 m wall of 256² points, bins of λ/8."""
    axis = wall_axis(2.0, 256)
    delta = 2.0 / 256
    return CaptureGeometry(axis, axis, np.array([0.0, 0.0, 0.0]), delta / 2, 1200)


@pytest.mark.parametrize("cycles", [0, 4])
def test_a_paper_shape_plan_holds_no_buffer_over_a_128_mib_device_limit(monkeypatch, device,
                                                                        cycles):
    limit_allocation(monkeypatch, OCLGRIND_ALLOCATION)
    chosen = setup(paper_geometry(), "bzp", z_min=0.5, z_max=1.5, planes=256, fft="reikna",
                   cycles=cycles, sampling="native", device=device)
    assert chosen.geometry.fft_shape == (512, 512)
    planned = []
    for name in LENS_NAMES:
        lens = Lens(name)
        for mode in storages.storages_for(lens):
            if cycles and mode == "spectral":
                continue  # one plane's spectra of 103 frequencies is 206 MiB: refused, below
            plan = chosen.plan(lens=lens, storage=mode)
            largest = plan.largest()
            assert largest[1] <= OCLGRIND_ALLOCATION, (name, mode, largest)
            planned.append((name, mode, plan.pieces))
    # the banks of every plane that exceed one buffer are split with the planes
    pieces = {(name, mode): count for name, mode, count in planned}
    assert pieces[("bzp", "fly")] == 1
    if not cycles:
        assert pieces[("bzp", "spectral")] >= 4  # 512 MiB of spectra in pieces of 128 MiB
        assert pieces[("rsd", "spatial")] >= 4  # 510 MiB of float kernels


def test_a_bank_no_plane_split_fits_is_refused_in_one_line(monkeypatch, device):
    from zpnlos_cl import DeviceError

    limit_allocation(monkeypatch, OCLGRIND_ALLOCATION)
    chosen = setup(paper_geometry(), "bzp", z_min=0.5, z_max=1.5, planes=256, fft="reikna",
                   cycles=4, sampling="native", device=device)
    with pytest.raises(DeviceError, match="allows 128.0 MiB per buffer"):
        chosen.plan(lens=Lens("rsd"), storage="spectral")


@pytest.mark.parametrize("lens, storage, options", [
    ("rsd", "spectral", {"cycles": 0}),  # the paper's single frequency
    ("rsd", "spatial", {"cycles": 0}),
    ("rsd", "spatial", {"cycles": 2}),
])
def test_a_bank_split_under_a_small_buffer_limit_gives_the_same_volume(
        monkeypatch, device, lens, storage, options):
    capture = point_capture([(0.1, -0.05, 0.5)], wall_points=32)
    depths = dict(z_min=0.4, z_max=0.6, planes=9, fft="reikna", sampling="native", **options)
    whole = reconstruct(capture, lens, storage=storage, device=device, **depths)
    limit = whole.bank_bytes // len(whole.frequencies) // 3  # no bank of every plane fits one
    limit_allocation(monkeypatch, limit)
    with counted_buffers() as counted:
        split = reconstruct(capture, lens, storage=storage, device=device, **depths)
    assert counted.largest <= limit  # no buffer allocated over the device's limit
    assert split.bank_bytes < whole.bank_bytes  # each piece's banks (one per frequency)
    scale = float(whole.volume.max())
    assert float(np.abs(split.volume - whole.volume).max()) <= 1e-5 * scale


def test_a_reconstructor_of_a_split_bank_gives_every_capture_its_volume(monkeypatch, device):
    from zpnlos_cl import Reconstructor

    captures = [point_capture([(x, -0.05, 0.5)], wall_points=32) for x in (-0.1, 0.1)]
    depths = dict(z_min=0.4, z_max=0.6, planes=9, fft="reikna", sampling="native")
    alone = [reconstruct(c, "rsd", storage="spectral", device=device, **depths) for c in captures]
    limit_allocation(monkeypatch, alone[0].bank_bytes // 3)
    rec = Reconstructor(captures[0].geometry, "rsd", storage="spectral", device=device, **depths)
    assert rec.plan.pieces > 1
    for capture, whole in zip(captures, alone):
        split = rec(capture)
        scale = float(whole.volume.max())
        assert float(np.abs(split.volume - whole.volume).max()) <= 1e-5 * scale
        assert split.timings["total"] >= split.timings["propagation"] > 0


def test_no_kernel_needs_double_precision_or_local_memory():
    sources = [path for folder in KERNEL_DIRS if folder.is_dir()
               for path in sorted(folder.iterdir()) if path.suffix in (".cl", ".mako")]
    assert len(sources) >= 10
    for path in sources:
        code = re.sub(r"//.*|##.*", "", path.read_text())
        assert not re.search(r"\bdouble\d*\b|cl_khr_fp64", code), path.name
        # local memory (whose limit GPUs set low) is reikna's FFT's alone, sized by the device
        assert not re.search(r"__local\b|\blocal\s", code), path.name


def test_launches_stay_within_the_kernels_work_group_limit(monkeypatch, device):
    import pyopencl as cl

    program = device.program("plane_magnitude")
    kernel = program.plane_magnitude.kernel
    # a device whose kernels allow groups of 48 at most and prefer multiples of 32
    real = kernel.get_work_group_info

    def limited(param, dev):
        if param == cl.kernel_work_group_info.WORK_GROUP_SIZE:
            return 48
        if param == cl.kernel_work_group_info.PREFERRED_WORK_GROUP_SIZE_MULTIPLE:
            return 32
        return real(param, dev)

    fake = type("Kernel", (), {"get_work_group_info": staticmethod(limited)})()
    padded, group = device.work_size(fake, 1000)
    assert group <= 48 and padded % group == 0 and padded >= 1000
