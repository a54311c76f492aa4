"""Set up once, reconstruct many (zpnlos_cl.Reconstructor): a Reconstructor set up from a
capture's geometry alone gives every capture of that geometry the volume a one-shot
reconstruct() gives, compiles and makes its bank once, refuses another geometry in one line,
and streams captures in order."""

import contextlib
import dataclasses
import re

import numpy as np
import pytest

from zpnlos_cl import (CaptureError, CaptureGeometry, DeviceError, OptionError, Options,
                       Reconstructor, point_capture, reconstruct)
from zpnlos_cl.backends.opencl.cache import cache_of
from device_buffers import counted_buffers

BINS = 96  # one time window for every scene, so that they share a geometry
DEPTHS = dict(z_min=0.3, z_max=0.7, planes=6)


def scene(k: int, **kwargs):
    """Capture k of a sequence: one point reflector that moves from capture to capture."""
    point = (-0.2 + 0.07 * k, 0.1 - 0.05 * k, 0.4 + 0.04 * k)
    return point_capture([point], wall_points=kwargs.pop("wall_points", 16), n_bins=BINS,
                         **kwargs)


def peak(volume):
    return np.unravel_index(np.argmax(volume), volume.shape)


@pytest.mark.parametrize("lens, storage, cycles", [("bzp", "fly", 0), ("bzp", "spectral", 0),
                                                   ("pzp", "spatial", 0), ("rsd", "asm", 4)])
def test_every_capture_of_the_geometry_gets_the_one_shot_volume(device, lens, storage, cycles):
    captures = [scene(k) for k in range(3)]
    rec = Reconstructor(captures[0].geometry, lens, storage=storage, cycles=cycles,
                        device=device, **DEPTHS)
    got = list(rec.stream(captures))
    assert len(got) == 3
    for capture, recon in zip(captures, got):
        alone = reconstruct(capture, lens, storage=storage, cycles=cycles, device=device,
                            **DEPTHS)
        assert recon.volume.shape == alone.volume.shape
        assert np.max(np.abs(recon.volume - alone.volume)) <= 1e-5 * np.max(alone.volume)
    assert len({peak(r.volume) for r in got}) == 3  # three scenes, three focal spots


@contextlib.contextmanager
def counted_work():
    """Count, through wrappers installed here, the OpenCL programs built and kernels launched
    (``pyopencl.Program.build``, ``pyopencl.Kernel.__call__``) and the device buffers created
    (by size, :func:`device_buffers.counted_buffers`); yields a dict of the counts."""
    import pyopencl as cl

    counts = {"builds": 0, "launches": 0, "sizes": []}
    build, launch = cl.Program.build, cl.Kernel.__call__

    def counted_build(self, *args, **kwargs):
        counts["builds"] += 1
        return build(self, *args, **kwargs)

    def counted_launch(self, *args, **kwargs):
        counts["launches"] += 1
        return launch(self, *args, **kwargs)

    original = cl.Buffer.__init__
    cl.Program.build, cl.Kernel.__call__ = counted_build, counted_launch
    try:
        with counted_buffers():
            made = cl.Buffer  # the counting subclass: note each buffer's size as it is made

            def sized(self, *args, **kwargs):
                original_init(self, *args, **kwargs)
                counts["sizes"].append(int(self.size))

            original_init, made.__init__ = made.__init__, sized
            yield counts
    finally:
        cl.Program.build, cl.Kernel.__call__ = build, launch
        assert cl.Buffer.__init__ is original


def test_the_bank_is_made_once_and_compiling_is_paid_once(device):
    """Counted outside the library: the spectral bank of a pulse (F × P complex64 frames of the
    FFT size, computed here; larger than any batch of planes) is allocated once, at set-up; the
    captures after the first build no program, allocate nothing that large and launch the same
    kernels as each other, fewer than the set-up and first capture did."""
    captures = [scene(k) for k in range(3)]
    with counted_work() as setup_work:
        rec = Reconstructor(captures[0], "bzp", storage="spectral", cycles=4, device=device,
                            **DEPTHS)
        first = rec(captures[0])
    fy, fx = rec.prepared.geometry.fft_shape
    frequencies = len(rec.prepared.frequencies)
    bank = frequencies * DEPTHS["planes"] * fy * fx * 8
    assert frequencies > 1 and first.bank_bytes == bank
    assert setup_work["sizes"].count(bank) == 1 and max(setup_work["sizes"]) == bank
    later = []
    for capture in captures[1:]:
        with counted_work() as work:
            rec(capture)
        later.append(work)
    for work in later:
        assert work["builds"] == 0 and max(work["sizes"], default=0) < bank
        assert 0 < work["launches"] < setup_work["launches"]
    assert later[0]["launches"] == later[1]["launches"]


def test_a_second_reconstructor_of_the_same_sizes_compiles_nothing(device):
    capture = scene(0)
    options = Options.build("szp", storage="fly", **DEPTHS)
    Reconstructor(capture, options=options, device=device)
    cache = cache_of(device)
    hits = cache.hits
    again = Reconstructor(capture, options=options, device=device)
    assert cache.hits == hits + 1 and again.setup_timings["compile"] == 0
    other = Reconstructor(capture, options=options.replace(planes=7), device=device)
    assert other.setup_timings["compile"] > 0  # other sizes: compiled for them


def test_the_geometry_alone_sets_it_up_and_h_is_not_read(device):
    capture = scene(1)

    class Untouchable:
        shape, dtype, ndim = capture.H.shape, np.float32, 3

        def __getitem__(self, key):
            raise AssertionError("the set-up read H")

    blind = dataclasses.replace(capture, H=Untouchable())
    rec = Reconstructor(blind, "bzp", device=device, **DEPTHS)
    geometry = CaptureGeometry(capture.sensor_x, capture.sensor_y, capture.laser,
                               capture.delta_t, capture.n_bins)
    same = Reconstructor(geometry, "bzp", device=device, **DEPTHS)
    assert np.array_equal(rec(capture).volume, same(capture).volume)
    assert rec(capture).depth_source == "given"


def test_default_depths_are_the_time_windows_reach_for_every_capture(device):
    captures = [scene(k) for k in range(2)]
    rec = Reconstructor(captures[0].geometry, "bzp", device=device)
    a, b = rec(captures[0]), rec(captures[1])
    assert a.depth_source == "window" and np.array_equal(a.z, b.z)
    # the window's reach: a path of t_end reaches t_end / 2 at most
    assert a.z[-1] == pytest.approx(captures[0].t_end / 2)


@pytest.mark.parametrize("change, words", [
    (dict(wall_points=8), "its wall is 8x8 points, not 16x16"),
    (dict(laser=(0.1, 0.0)), "its laser is at"),
    (dict(confocal=True), "it is confocal, not one laser"),
])
def test_a_capture_of_another_geometry_is_refused_naming_the_difference(device, change, words):
    rec = Reconstructor(scene(0).geometry, "bzp", device=device, **DEPTHS)
    with pytest.raises(CaptureError, match=words) as refused:
        rec(scene(1, **change))
    assert "\n" not in str(refused.value) and "build a Reconstructor for it" in str(refused.value)


def test_other_bins_are_another_geometry(device):
    rec = Reconstructor(scene(0), "bzp", device=device, **DEPTHS)
    longer = point_capture([(0.0, 0.0, 0.5)], wall_points=16, n_bins=BINS + 8)
    with pytest.raises(CaptureError, match=f"it has {BINS + 8} time bins, not {BINS}"):
        rec(longer)


def test_z_auto_and_use_after_close_are_refused_in_one_line(device):
    with pytest.raises(OptionError, match="z_auto reads the depth range from one capture's H"):
        Reconstructor(scene(0), "bzp", z_auto=True, device=device)
    rec = Reconstructor(scene(0), "bzp", device=device, **DEPTHS)
    rec.close()
    with pytest.raises(DeviceError, match="was closed"):
        rec(scene(0))
    with pytest.raises(OptionError, match="as an Options object or as keywords, not both"):
        Reconstructor(scene(0), options=Options(), planes=3)


def test_the_device_failing_mid_run_is_refused_in_the_backends_words(device, monkeypatch):
    import pyopencl as cl

    rec = Reconstructor(scene(0), "bzp", device=device, **DEPTHS)

    def fail(*args, **kwargs):
        raise cl.RuntimeError("clEnqueueReadBuffer failed: OUT_OF_RESOURCES")

    monkeypatch.setattr(rec.prepared.engine, "phasor_field", fail)
    words = (f"the OpenCL device {device.name} failed: clEnqueueReadBuffer failed: "
             "OUT_OF_RESOURCES; check the device, then build a new Reconstructor")
    with pytest.raises(DeviceError, match=re.escape(words)):
        rec(scene(0))


def test_an_out_array_of_another_shape_is_refused(device):
    rec = Reconstructor(scene(0), "bzp", device=device, **DEPTHS)
    with pytest.raises(OptionError, match="the output array has shape"):
        rec(scene(0), out=np.zeros((2, 2, 2), np.float32))
    out = np.zeros(rec.shape, np.float32)
    assert rec(scene(0), out=out).volume is out


def test_a_stream_takes_a_generator_in_order_and_passes_its_error_on(device):
    rec = Reconstructor(scene(0), "bzp", device=device, **DEPTHS)
    expected = [peak(rec(scene(k)).volume) for k in range(3)]

    def feed():
        for k in range(3):
            yield scene(k)
        raise CaptureError("the acquisition stopped")

    got = []
    with pytest.raises(CaptureError, match="the acquisition stopped"):
        for recon in rec.stream(feed()):
            got.append(peak(recon.volume))
    assert got == expected


@pytest.mark.parametrize("kind", ["confocal", "two lasers"])
def test_confocal_and_multi_laser_set_ups_serve_their_captures(device, kind):
    light = dict(confocal=True) if kind == "confocal" else dict(lasers=[(-0.3, 0.0), (0.3, 0.0)])
    captures = [scene(k, **light) for k in range(2)]
    rec = Reconstructor(captures[1].geometry if kind == "confocal" else captures[1], "rsd",
                        device=device, **DEPTHS)
    for capture in captures:
        alone = reconstruct(capture, "rsd", device=device, **DEPTHS).volume
        got = rec(capture).volume
        assert np.max(np.abs(got - alone)) <= 1e-5 * np.max(alone)


def test_a_budget_plans_for_the_bank_that_stays(device):
    capture = scene(0)
    single = dict(DEPTHS, cycles=0)  # the paper's single frequency: one bank of every plane
    whole = Reconstructor(capture, "rsd", storage="spectral", device=device, **single)
    bank = whole.plan.buffers["spectral bank"]
    with pytest.raises(OptionError, match="cannot fit a memory budget"):
        Reconstructor(capture, "rsd", storage="spectral", memory_budget=bank // 2,
                      device=device, **single)
    fits = Reconstructor(capture, "rsd", storage="spectral", memory_budget=whole.plan.total,
                         device=device, **single)
    recon = fits(capture)
    assert recon.allocated_bytes <= whole.plan.total and recon.bank_bytes == bank


def test_a_one_shot_reconstruction_reads_each_bin_of_its_file_once(tmp_path, device):
    """Default depths come from the capture's signal (one pass over H) and the phasor field
    needs H again: the file is read once, not twice."""
    from zpnlos_cl import read_capture, write_capture

    capture = read_capture(write_capture(tmp_path / "c.h5", scene(2)))
    reads = np.zeros(capture.n_bins, int)
    source = capture.H._read

    def counting(k0, k1):
        reads[k0:k1] += 1
        return source(k0, k1)

    capture.H._read = counting
    recon = reconstruct(capture, "bzp", device=device)
    assert recon.depth_source == "signal"
    assert reads.min() == 1 and reads.max() == 1


def test_the_set_up_is_a_frozen_record_and_compiles_its_propagator_with_its_plan(device):
    from zpnlos_cl import setup

    chosen = setup(scene(0), "bzp", device=device, **DEPTHS)
    with pytest.raises(dataclasses.FrozenInstanceError):
        chosen.storage = "spatial"
    propagator = chosen.compile()
    model = propagator.plan.model
    assert (model.lens, model.storage, model.fft, model.pulse_sum) == (
        chosen.lens, chosen.storage, chosen.engine.fft, chosen.pulse_sum)
    assert model.grid is chosen.grid and model.frequencies is chosen.frequencies


def test_a_gated_file_capture_is_gated_once_and_its_gated_bins_held(tmp_path, device):
    """The default set-up of a file's capture that holds the wall's return gates it and holds
    the gated bins: the signal's scan and the phasor field read them as views of one array (no
    read gates a copy again), equal to the capture gated lazily, and the reconstruction is the
    one of that lazily gated capture."""
    from zpnlos_cl import read_capture, setup, write_capture
    from zpnlos_cl.capture.cleanup import clean

    from test_defaults import with_wall_return

    wall = with_wall_return(point_capture([(0.05, 0.0, 0.4)], wall_points=16, confocal=True,
                                          n_bins=220))
    capture = read_capture(write_capture(tmp_path / "c.h5", wall))
    chosen = setup(capture, "bzp", device=device)
    assert chosen.choices["first_bounce"].value == "gated"
    held = chosen.cleaned[1].H
    assert np.shares_memory(held[0:4], held[2:9])
    lazily = clean(wall, remove_first_bounce=True).H
    assert np.array_equal(held[0:len(held)], lazily[0:len(lazily)])
    recon = reconstruct(capture, "bzp", device=device)
    gated = reconstruct(dataclasses.replace(wall, H=np.asarray(lazily)), "bzp", device=device,
                        first_bounce="keep", z_min=float(recon.z[0]), z_max=float(recon.z[-1]),
                        planes=len(recon.z))
    assert np.array_equal(recon.volume, gated.volume)
