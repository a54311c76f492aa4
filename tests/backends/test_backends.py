"""Specification of the backend seam: one interface, device memory planned and checked before
anything is allocated, kernel arguments named and checked, host memory bounded."""

import pkgutil
import tracemalloc
import warnings

import numpy as np
import pytest

import zpnlos_cl.backends as backends
from zpnlos_cl import (Capture, DeviceError, Lens, OptionError, ZpnlosWarning, point_capture,
                       reconstruct)
from zpnlos_cl.backends import BACKENDS, Model, open_backend, open_renderer
from zpnlos_cl.backends.opencl import memory
from zpnlos_cl.capture.model import laser_points
from zpnlos_cl.backends.opencl.sources import header
from zpnlos_cl.backends.opencl.device import Device, kernel_signatures
from zpnlos_cl.backends.opencl.sources import kernel_source
from zpnlos_cl.physics.geometry import plane_geometry
from zpnlos_cl.physics.lenses import LENS_IDS
from zpnlos_cl.physics.phasor_field import virtual_pulse
from zpnlos_cl.volume.grid import volume_grid


def test_every_backend_module_is_registered_and_gives_the_interface(device):
    modules = {m.name for m in pkgutil.iter_modules(backends.__path__)}
    assert modules == set(BACKENDS)
    for name in BACKENDS:
        backend = open_backend(name, device)
        assert backend.name == name and backend.device_name
        assert backend.fft and backend.fft_reason  # the FFT choice and why, in the protocol
        for method in ("fast_fft_size", "fft_sizes", "plan", "propagator", "phasor_field",
                       "device_error"):
            assert callable(getattr(backend, method))
        renderer = open_renderer(name, device)  # rendering behind the same registry
        assert renderer.name == name and renderer.device_name and callable(renderer.transient)


def test_asm_takes_the_same_frame_on_numpy_and_reikna(device):
    numpy, reikna = open_backend("numpy"), open_backend("opencl", device, fft="reikna")
    for n in (24, 33, 100):
        assert numpy.fft_sizes("asm")(n) == reikna.fft_sizes("asm")(n) == 2 ** (n - 1).bit_length()
        assert numpy.fft_sizes("fly")(n) == numpy.fast_fft_size(n)


def test_the_backend_says_what_its_runtime_errors_mean(device):
    import pyopencl as cl

    failure = cl.RuntimeError("clEnqueueNDRangeKernel failed: OUT_OF_RESOURCES\nmore")
    translated = open_backend("opencl", device).device_error(failure)
    assert isinstance(translated, DeviceError)
    assert str(translated).startswith(f"the OpenCL device {device.name} failed: "
                                      "clEnqueueNDRangeKernel failed: OUT_OF_RESOURCES; ")
    assert open_backend("opencl", device).device_error(ValueError("not the device")) is None
    assert open_backend("numpy").device_error(failure) is None


def test_unknown_backend_is_refused():
    with pytest.raises(OptionError, match="unknown backend 'cuda'"):
        open_backend("cuda")


def test_generated_header_numbers_every_lens_as_the_python_table():
    defines = dict(line.split()[1:] for line in header().splitlines())
    assert {name: int(defines[f"LENS_{name.upper()}"]) for name in LENS_IDS} == LENS_IDS
    assert "#define LENS_" not in kernel_source("lens_values")  # no second copy to drift


def test_kernel_arguments_are_named_and_checked(device):
    signatures = kernel_signatures(kernel_source("plane_magnitude"))
    assert [name for name, _ in signatures["plane_magnitude"]] == [
        "volume", "frame", "p0", "valid", "ny", "nx", "fy", "fx", "oy", "ox"]
    program = device.program("plane_magnitude")
    volume = device.empty((4,), np.float32)
    frame = device.to_device(np.full(4, 3 + 4j, np.complex64))
    whole = dict(fy=2, fx=2, oy=0, ox=0)
    with pytest.raises(TypeError, match="missing \\['nx'\\]"):
        program.plane_magnitude(4, volume=volume, frame=frame, p0=0, valid=1, ny=2, **whole)
    with pytest.raises(TypeError, match="'ny' is a int"):
        program.plane_magnitude(4, volume=volume, frame=frame, p0=0, valid=1, ny=volume, nx=2,
                                **whole)
    program.plane_magnitude(4, volume=volume, frame=frame, p0=0, valid=1, ny=2, nx=2, **whole)
    np.testing.assert_allclose(volume.get(), 5.0)


def pulse_setup(device, wall=24, planes=6, cycles=4):
    capture = point_capture([(0.05, 0.0, 0.4)], wall_points=wall)
    backend = open_backend("opencl", device)
    freqs = virtual_pulse(capture, 4 * capture.delta, cycles)  # reconstructed with "window"
    grid = volume_grid(capture, np.linspace(0.3, 0.5, planes))
    geometry = plane_geometry(capture.shape, capture.spacing, backend.fast_fft_size)
    return capture, backend, freqs, grid, geometry


def model_of(backend, capture, lens, storage_mode, geometry, freqs, grid) -> Model:
    """What a backend propagates for one lens and storage of ``capture`` (one pulse sum)."""
    return Model(lens, storage_mode, geometry, freqs, grid, laser_points(capture), backend.fft)


def roomiest_plan(capture, lens, storage_mode, freqs, grid, geometry):
    """The plan of the largest batch, group and block (what an unlimited budget picks)."""
    return memory.plans(lens, storage_mode, geometry, freqs, grid, capture, 6)[0]


def test_pulse_banks_are_separate_buffers_and_a_run_that_fits_is_not_refused(device, monkeypatch):
    capture, backend, freqs, grid, geometry = pulse_setup(device)
    plan = roomiest_plan(capture, Lens("szp"), "spatial", freqs, grid, geometry)
    banks = [size for name, size in plan.buffers.items() if name.startswith("spatial bank")]
    assert len(banks) == len(freqs) > 5
    # a device whose largest buffer holds one bank (and every other buffer) but not all banks
    largest = max(size for name, size in plan.buffers.items())
    assert sum(banks) > largest
    monkeypatch.setattr(Device, "max_allocation", property(lambda self: largest))
    recon = reconstruct(capture, "szp", storage="spatial", cycles=4, frequencies="window",
                        depths=grid.z, device=device, sampling="native")
    assert recon.bank_bytes == sum(banks)
    assert 0 < recon.allocated_bytes <= recon.planned_bytes


def test_a_run_that_does_not_fit_is_refused_before_any_allocation(device, monkeypatch):
    capture, backend, freqs, grid, geometry = pulse_setup(device)
    allocations = []
    monkeypatch.setattr(memory.Allocator, "_count", lambda self, array: allocations.append(array))
    candidates = memory.plans(Lens("szp"), "spatial", geometry, freqs, grid, capture, 6)
    smallest = min(plan.total for plan in candidates)
    monkeypatch.setattr(Device, "global_memory", property(lambda self: smallest // 2))
    with pytest.raises(DeviceError, match="needs at least .* of device memory"):
        backend.plan(capture, model_of(backend, capture, Lens("szp"), "spatial", geometry,
                                      freqs, grid))
    with pytest.raises(DeviceError):
        reconstruct(capture, "szp", storage="spatial", cycles=4, frequencies="window",
                    depths=grid.z, device=device, sampling="native")
    assert allocations == [] and backend.allocator.temporaries == 0


@pytest.mark.parametrize("lens, storage, cycles", [("rsd", "fly", 0), ("bzp", "spatial", 4),
                                                   ("pzp", "spectral", 4), ("szp", "fly", 4)])
def test_the_plan_covers_every_device_byte_allocated(point_32, device, lens, storage, cycles):
    recon = reconstruct(point_32, lens, storage=storage, cycles=cycles, device=device,
                        sampling="native")
    assert recon.allocated_bytes <= recon.planned_bytes
    assert recon.allocated_bytes >= recon.bank_bytes + 4 * recon.volume.size


def test_numpy_pulse_memory_is_bounded_whatever_the_frequency_count():
    capture = point_capture([(0.0, 0.0, 0.4)], wall_points=16, n_bins=400)
    freqs = virtual_pulse(capture, 4 * capture.delta, 4)  # a long window: many frequencies
    assert len(freqs) >= 50
    grid = volume_grid(capture, np.linspace(0.3, 0.5, 40))
    backend = open_backend("numpy")
    geometry = plane_geometry(capture.shape, capture.spacing, backend.fast_fft_size)
    budget = 4 * 2**20
    plan = backend.plan(capture, model_of(backend, capture, Lens("rsd"), "fly", geometry, freqs,
                                          grid), budget=budget)
    assert plan.total <= budget
    propagator = backend.propagator(plan)
    fields = backend.phasor_field(capture, freqs, plan)
    tracemalloc.start()
    volume = propagator.propagate(fields)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak <= 1.5 * budget + volume.nbytes, (peak, budget)


def test_an_anisotropic_wall_checks_the_sampling_limit_on_its_coarser_axis(device):
    square = point_capture([(0.0, 0.0, 0.4)], wall_points=16)
    fine_x = Capture(np.asarray(square.H)[:, ::2, :], square.sensor_x, square.sensor_y[::2],
                     square.laser, square.delta_t)
    coarse = fine_x.spacing[0]
    assert coarse == pytest.approx(2 * fine_x.spacing[1])
    with pytest.raises(OptionError, match="sampling limit 2Δ"):
        reconstruct(fine_x, "rsd", wavelength_m=1.1 * coarse, device=device, sampling="native")
    reconstruct(fine_x, "rsd", wavelength_m=2.0 * coarse, depths=[0.4], device=device,
                sampling="native")


def test_a_pulse_band_below_the_sampling_limit_is_trimmed_with_a_warning():
    capture = point_capture([(0.0, 0.0, 0.4)], wall_points=16)
    with pytest.warns(ZpnlosWarning, match="below the wall's sampling limit 2Δ.*left out"):
        trimmed = virtual_pulse(capture, 2 * capture.delta, 4)
    assert 1 / trimmed.values.max() >= 2 * capture.delta * (1 - 1e-9)
    assert trimmed.values.min() < 1 / (2 * capture.delta)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ZpnlosWarning)
        whole = virtual_pulse(capture, 4 * capture.delta, 4)  # the paper's band: nothing cut
    assert 1 / whole.values.max() > 2 * capture.delta
