"""Specification of the FFT library choice of the OpenCL backend
(``fft="reikna"|"vkfft"|"scipy"``).

reikna is the reference. On a CPU device whose memory is the host's (PoCL's) the default is
scipy's FFT on the host's cores, on the frames where they lie; elsewhere VkFFT where it is
installed, else reikna. VkFFT (pyvkfft, an optional extra) and scipy give the same volumes for
every lens and storage and keep the pairing of real lenses (two planes per forward FFT). Each
VkFFT plan is checked against NumPy on its own frames before use: where a check fails, the
default is set up again with reikna and a given ``vkfft`` is refused in one line, as it is where
pyvkfft is missing.
"""

import sys

import numpy as np
import pytest

from zpnlos_cl import DeviceError, Lens, OptionError, point_capture, reconstruct
from zpnlos_cl.backends.opencl.cache import cache_of
from zpnlos_cl.backends.opencl.fft import vkfft
from zpnlos_cl.physics.storage import storages_for

from test_cli import assert_user_error, zpnlos

TOLERANCE = 1e-4  # of the volume maximum

needs_vkfft = pytest.mark.skipif(not vkfft.can_import_pyvkfft(),
                                 reason="pyvkfft is not installed (pip install '.[vkfft]')")

LENSES = [Lens("rsd"), Lens("trimmed", window=11), Lens("bzp"), Lens("szp"), Lens("pzp", bits=3)]
PASS_LIBRARIES = [pytest.param("vkfft", marks=needs_vkfft), "scipy"]  # run between our passes


@pytest.fixture
def not_the_host(monkeypatch):
    """The device taken for one that is not the host's CPU: the default chooses between VkFFT
    and reikna, as on a GPU."""
    import zpnlos_cl.backends.opencl as backend

    monkeypatch.setattr(backend, "is_host_cpu", lambda cl_device: False)


def test_unknown_fft_library_is_refused(point_32):
    with pytest.raises(OptionError,
                       match="unknown FFT library 'fftw'; choose one of reikna, vkfft, scipy"):
        reconstruct(point_32, "rsd", fft="fftw", sampling="native")


def test_the_numpy_backend_takes_no_fft_library(point_32):
    with pytest.raises(OptionError, match="OpenCL backend only"):
        reconstruct(point_32, "rsd", backend="numpy", fft="reikna", sampling="native")


def test_the_default_on_the_hosts_cpu_is_scipy(point_32, device):
    """PoCL's CPU device holds its buffers in the host's memory: the default transforms them
    there with scipy, on as many threads as the device has compute units (the reason names no
    count: a batch's workers, one thread each, give the same summary)."""
    from zpnlos_cl.backends.opencl.device import is_host_cpu

    recon = reconstruct(point_32, "bzp", device=device, sampling="native")
    assert is_host_cpu(device.device)  # the tests' device: PoCL's CPU device
    assert recon.fft == "scipy"
    why = recon.choices["fft"]["why"]
    assert "the device is this machine's CPU: scipy.fft on its cores" in why
    assert "fft scipy (the device is this machine's CPU" in recon.modelled_line()


def test_the_default_elsewhere_is_vkfft_where_it_is_installed_and_passes_else_reikna(
        point_32, device, not_the_host):
    recon = reconstruct(point_32, "bzp", device=device, sampling="native")
    passes = vkfft.can_import_pyvkfft() and vkfft.verdict(device) is None
    assert recon.fft == ("vkfft" if passes else "reikna")
    assert recon.choices["fft"]["why"] != "given" and recon.fft in recon.modelled_line()
    given = reconstruct(point_32, "bzp", device=device, fft="reikna", sampling="native")
    assert given.choices["fft"] == {"value": "reikna", "why": "given"}  # an explicit choice wins
    if not vkfft.can_import_pyvkfft():
        assert "not installed" in recon.choices["fft"]["why"]
    assert reconstruct(point_32, "bzp", backend="numpy", sampling="native").fft == "numpy"


@pytest.fixture
def fresh_checks(device, monkeypatch):
    """No VkFFT check on record (this process, nothing on disk) and no computations cached for
    ``device``: the next run builds and checks its plans."""
    monkeypatch.setattr(vkfft, "STORE_VERDICTS", False)
    monkeypatch.setattr(vkfft, "_verdicts", {})
    monkeypatch.setattr(vkfft, "_checked_plans", set())
    cache_of(device).clear()
    yield
    cache_of(device).clear()


@needs_vkfft
def test_the_default_is_set_up_again_with_reikna_where_a_vkfft_plan_fails_its_check(
        point_32, device, fresh_checks, not_the_host, monkeypatch):
    """No self-check of frames the run does not use: the run's own first plan is checked, and
    where it transforms wrong the default's set-up is made again with reikna (its frame, its
    plan), the reason in the choices; the failure is recorded, so the next run starts on
    reikna, and ``fft="vkfft"`` is refused in one line."""
    right = reconstruct(point_32, "bzp", device=device, backend="numpy", sampling="native")
    checked = []
    monkeypatch.setattr(vkfft, "plan_error", lambda *args: checked.append(1) or 0.3)
    failed = reconstruct(point_32, "bzp", device=device, sampling="native")
    assert checked == [1]  # the first plan built, checked, failed: no other VkFFT plan checked
    assert failed.fft == "reikna" and "wrong transforms" in failed.choices["fft"]["why"]
    assert failed.fft_shape == (64, 64)  # reikna's power of two
    assert np.abs(failed.volume - right.volume).max() <= TOLERANCE * right.volume.max()
    assert "fft reikna (VkFFT computes wrong transforms" in failed.modelled_line()
    again = reconstruct(point_32, "bzp", device=device, sampling="native")
    assert again.fft == "reikna" and checked == [1]  # recorded: not tried again
    with pytest.raises(DeviceError, match=r"wrong transforms of \d+x\d+x\d+ frames.*use fft "
                                          "'reikna'"):
        reconstruct(point_32, "bzp", device=device, fft="vkfft", sampling="native")


@needs_vkfft
def test_a_reconstructor_set_up_again_keeps_its_time_window(point_32, device, fresh_checks,
                                                            not_the_host, monkeypatch):
    """A Reconstructor built on a geometry with ``t_range`` and set up again with reikna after a
    failed VkFFT plan keeps the same window (applied once, not twice): it takes the captures of
    that geometry and gives reikna's volume."""
    from zpnlos_cl import Reconstructor

    t_range = (point_32.t_start + 0.1, point_32.t_start + point_32.n_bins * point_32.delta_t)
    options = dict(device=device, sampling="native", t_range=t_range, z_min=0.4, z_max=0.6,
                   planes=6)
    reference = Reconstructor(point_32, "bzp", fft="reikna", **options)(point_32)
    monkeypatch.setattr(vkfft, "plan_error", lambda *args: 0.3)
    again = Reconstructor(point_32, "bzp", **options)
    assert again.prepared.choices["fft"].value == "reikna"
    kept = reference.prepared.capture.n_bins
    assert kept < point_32.n_bins and again.prepared.capture.n_bins == kept  # windowed once
    recon = again(point_32)
    assert np.abs(recon.volume - reference.volume).max() <= TOLERANCE * reference.volume.max()


@needs_vkfft
def test_a_given_vkfft_whose_plan_fails_its_check_is_refused_in_one_line(point_32, device,
                                                                        fresh_checks,
                                                                        monkeypatch):
    monkeypatch.setattr(vkfft, "plan_error", lambda *args: 0.3)
    with pytest.raises(DeviceError, match=r"VkFFT computes wrong transforms of .* frames on .*"
                                          r"\(error 3\.0e-01 .*\); use fft 'reikna'$"):
        reconstruct(point_32, "rsd", device=device, fft="vkfft", sampling="native")
    assert vkfft.verdict(device) is not None  # recorded for the device


@needs_vkfft
def test_a_vkfft_plan_that_does_not_build_is_a_recorded_failure(device, fresh_checks,
                                                              monkeypatch):
    """pyvkfft's error of a plan whose code does not build on the device is VkFFT failing
    there (recorded); running out of memory is not the library's fault (raised as it is)."""
    import pyvkfft.opencl

    def no_build(*args, **kwargs):
        raise RuntimeError("VkFFT error 4039: VKFFT_ERROR_FAILED_TO_BUILD_PROGRAM")

    monkeypatch.setattr(pyvkfft.opencl, "VkFFTApp", no_build)
    with pytest.raises(DeviceError, match=r"VkFFT does not run on .*FAILED_TO_BUILD_PROGRAM"):
        vkfft.vkfft_app(device.queue, (2, 16, 16), tuned=False)
    assert "does not run" in vkfft.verdict(device)
    monkeypatch.setattr(vkfft, "_verdicts", {})

    def no_memory(*args, **kwargs):
        raise RuntimeError("VkFFT error 3001: VKFFT_ERROR_FAILED_TO_ALLOCATE")

    monkeypatch.setattr(pyvkfft.opencl, "VkFFTApp", no_memory)
    with pytest.raises(RuntimeError, match="ALLOCATE"):
        vkfft.vkfft_app(device.queue, (2, 16, 16), tuned=False)
    assert vkfft.verdict(device) is None


def test_missing_pyvkfft_is_one_line_naming_the_install(point_32, device, monkeypatch):
    monkeypatch.setitem(sys.modules, "pyvkfft.opencl", None)  # import fails
    monkeypatch.setattr(vkfft, "STORE_VERDICTS", False)
    monkeypatch.setattr(vkfft, "_verdicts", {})
    with pytest.raises(OptionError, match=r"needs pyvkfft.*pip install '\.\[vkfft\]'"):
        reconstruct(point_32, "rsd", device=device, fft="vkfft", sampling="native")


def test_a_recorded_failure_refuses_vkfft_without_checking_again(point_32, device,
                                                               not_the_host, monkeypatch):
    monkeypatch.setattr(vkfft, "STORE_VERDICTS", False)
    monkeypatch.setattr(vkfft, "_verdicts", {vkfft.library_key(device.device): "VkFFT computes "
                                             "wrong transforms of 2x8x8 frames on this device"})
    if not vkfft.can_import_pyvkfft():
        pytest.skip("pyvkfft is not installed")
    monkeypatch.setattr(vkfft, "plan_error", lambda *args: pytest.fail("checked again"))
    for _ in range(2):
        with pytest.raises(DeviceError, match="wrong transforms of 2x8x8.*use fft 'reikna'"):
            reconstruct(point_32, "rsd", device=device, fft="vkfft", sampling="native")
    chosen = reconstruct(point_32, "rsd", device=device, sampling="native")
    assert chosen.fft == "reikna" and "2x8x8" in chosen.choices["fft"]["why"]


@needs_vkfft
def test_a_failure_kept_on_disk_is_read_by_a_later_process(device, monkeypatch, tmp_path):
    monkeypatch.setenv("ZPNLOS_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(vkfft, "_verdicts", {})
    monkeypatch.setattr(vkfft, "STORE_VERDICTS", True)
    assert vkfft.verdict(device) is None
    vkfft.failed(device.device, "VkFFT does not run here")
    monkeypatch.setattr(vkfft, "_verdicts", {})  # a new process: only the disk remembers
    assert vkfft.verdict(device) == "VkFFT does not run here"


@pytest.mark.parametrize("library", PASS_LIBRARIES)
@pytest.mark.parametrize("lens", LENSES, ids=lambda lens: lens.label.replace(" ", "-"))
def test_pass_library_volume_equals_reikna_and_numpy(point_32, device, lens, library):
    for storage in storages_for(lens):
        reference = reconstruct(point_32, lens, storage=storage, backend="numpy", sampling="native")
        ours = reconstruct(point_32, lens, storage=storage, device=device, fft="reikna",
                           sampling="native")
        theirs = reconstruct(point_32, lens, storage=storage, device=device, fft=library,
                             sampling="native")
        assert theirs.fft == library and theirs.bank_bytes == ours.bank_bytes
        for volume in (theirs.volume, ours.volume):
            assert np.abs(volume - reference.volume).max() <= TOLERANCE * reference.volume.max()
        assert theirs.allocated_bytes <= theirs.planned_bytes < ours.planned_bytes


@pytest.mark.parametrize("library", PASS_LIBRARIES)
@pytest.mark.parametrize("storage", ["fly", "spectral", "asm"])
def test_pass_library_pulse_equals_numpy(point_32, device, storage, library):
    reference = reconstruct(point_32, "rsd", storage=storage, cycles=4, backend="numpy",
                            sampling="native")
    result = reconstruct(point_32, "rsd", storage=storage, cycles=4, device=device, fft=library,
                         sampling="native")
    assert np.abs(result.volume - reference.volume).max() <= TOLERANCE * reference.volume.max()


@pytest.mark.parametrize("library", PASS_LIBRARIES)
@pytest.mark.parametrize("storage", ["fly", "spatial", "spectral"])
def test_pass_library_pairs_real_lenses_over_odd_plane_counts(point_32, device, storage,
                                                              library):
    """Two planes per forward FFT for real lenses, the last, odd plane without a partner, over
    several batches: the forward transforms run on half the batch's frames."""
    from zpnlos_cl.backends import Model, open_backend
    from zpnlos_cl.capture.model import laser_points
    from zpnlos_cl.physics.geometry import plane_geometry
    from zpnlos_cl.physics.phasor_field import single_frequency
    from zpnlos_cl.volume.grid import volume_grid

    depths = np.linspace(0.3, 0.7, 7)
    backend = open_backend("opencl", device, fft=library)
    freqs = single_frequency(point_32, 4 * point_32.delta)
    grid = volume_grid(point_32, depths)
    geometry = plane_geometry(point_32.shape, point_32.spacing, backend.fast_fft_size)
    model = Model(Lens("bzp"), storage, geometry, freqs, grid, laser_points(point_32), backend.fft)
    plan = backend.plan(point_32, model, batch_bytes=4 * geometry.frame_size * 8)
    propagator = backend.propagator(plan)
    assert len(propagator.batches) >= 2 and propagator.layout.paired
    if propagator.layout.quadrants:  # scipy's fly: each kernel from a quadrant (test_quadrants)
        assert (storage, library) == ("fly", "scipy")
        assert propagator.computations.kernel_frames == 0  # no forward FFT of kernel frames
    else:
        assert propagator.computations.kernel_frames == propagator.batch // 2
    propagator.generate()
    volume = propagator.propagate(backend.phasor_field(point_32, freqs, plan))
    reference = reconstruct(point_32, "bzp", storage=storage, backend="numpy",
                            depths=grid.z, sampling="native", cycles=0).volume
    assert np.abs(volume - reference).max() <= TOLERANCE * reference.max()


def test_cli_refuses_an_unknown_fft_library(tmp_path):
    capture = tmp_path / "point.h5"
    assert zpnlos("synth", "point", "-o", capture, "--wall-points", "8", "--quiet").returncode == 0
    result = zpnlos("reconstruct", capture, "-o", tmp_path / "r.h5", "--fft", "fftw", "--quiet")
    assert result.returncode == 2 and "invalid choice: 'fftw'" in result.stderr
    result = zpnlos("reconstruct", capture, "-o", tmp_path / "r.h5", "--fft", "vkfft",
                    "--backend", "numpy", "--quiet")
    assert_user_error(result, "OpenCL backend only")
    assert not (tmp_path / "r.h5").exists()


@pytest.mark.parametrize("library", PASS_LIBRARIES)
def test_pass_library_runs_its_own_smooth_frames_with_the_same_volumes(device, library):
    """VkFFT and scipy take 2·3·5-smooth frames (80² for a 40-point wall) where reikna takes
    powers of two (128²): the linear convolution does not depend on the frame, so the ``fly``
    volumes of RSD and bZP agree to float32 precision; ``asm``, whose band limit is sampled on
    its frame, agrees within its own accuracy against the sampled kernel."""
    capture = point_capture([(0.1, -0.05, 0.5)], wall_points=40)
    for lens in (Lens("rsd"), Lens("bzp")):
        ours = reconstruct(capture, lens, device=device, fft="reikna", sampling="native",
                           storage="fly")
        theirs = reconstruct(capture, lens, device=device, fft=library, sampling="native",
                             storage="fly")
        assert ours.fft_shape == (128, 128) and theirs.fft_shape == (80, 80)
        assert np.abs(theirs.volume - ours.volume).max() <= TOLERANCE * ours.volume.max()
    fly = reconstruct(capture, "rsd", device=device, sampling="native", storage="fly")
    reikna_asm = reconstruct(capture, "rsd", storage="asm", device=device, sampling="native",
                             fft="reikna")
    vkfft_asm = reconstruct(capture, "rsd", storage="asm", device=device, fft=library,
                            sampling="native")
    assert reikna_asm.fft_shape == (128, 128) and vkfft_asm.fft_shape == (80, 80)
    for result in (reikna_asm, vkfft_asm):
        error = np.abs(result.volume - fly.volume).max() / fly.volume.max()
        assert error <= 5e-2
    assert np.unravel_index(vkfft_asm.volume.argmax(), fly.volume.shape) == np.unravel_index(
        fly.volume.argmax(), fly.volume.shape)


@needs_vkfft
def test_every_plan_a_run_builds_is_checked_on_its_own_frames_once(device, monkeypatch):
    """The run's own plans are checked against NumPy the first time their shape is seen (a
    batch of 3 odd-sized frames: its middle frame must stay zero); a plan that transforms
    wrong is refused in one line naming the shape, and a shape checked is not checked again."""
    monkeypatch.setattr(vkfft, "STORE_VERDICTS", False)
    monkeypatch.setattr(vkfft, "_checked_plans", set())
    monkeypatch.setattr(vkfft, "_verdicts", {})  # the failure below is recorded here only
    shape = (3, 40, 24)
    for inplace in (True, False):
        app = vkfft.vkfft_app(device.queue, shape, inplace=inplace, tuned=False, check=False)
        assert vkfft.plan_error(app, device.queue, shape, inplace) <= vkfft.CHECK_TOLERANCE
    vkfft.vkfft_app(device.queue, shape, tuned=False)  # checked and kept
    calls = []
    monkeypatch.setattr(vkfft, "plan_error", lambda *args: calls.append(1) or 0.3)
    vkfft.vkfft_app(device.queue, shape, tuned=False)
    assert calls == []  # checked once
    with pytest.raises(DeviceError, match=r"wrong transforms of 3x40x48 frames.*use fft 'reikna'"):
        vkfft.vkfft_app(device.queue, (3, 40, 48), tuned=False)
    assert calls == [1]


@needs_vkfft
def test_a_plan_that_scrambles_the_batch_fails_its_check(device):
    """A plan of one frame given a batch's first frame still transforms it right, but the check
    of a 2-frame plan sees a wrong second frame: the batch's strides are checked too."""
    class FirstFrameOnly:  # a plan that forgets every frame but the first
        def __init__(self, app):
            self.app = app

        def fft(self, array):
            head = array[:1].copy()
            self.app.fft(head)
            array.fill(0)
            array[:1] = head

        def ifft(self, array, out=None):
            target = array if out is None else out
            head = array[:1].copy()
            self.app.ifft(head)
            target.fill(0)
            target[:1] = head

    one = vkfft.vkfft_app(device.queue, (1, 32, 32), tuned=False, check=False)
    assert vkfft.plan_error(FirstFrameOnly(one), device.queue, (2, 32, 32), True) > 0.5


@needs_vkfft
@pytest.mark.parametrize("planes", [4, 30], ids=["more-fields-than-frames", "fewer"])
def test_the_field_spectra_go_through_the_kernels_plan_with_the_same_volumes(point_32, device,
                                                                            planes,
                                                                            monkeypatch):
    """VkFFT builds one plan for a ``fly`` propagation's forward transforms: the field spectra
    (a group of frequencies) go through the kernels' plan (half a batch of frames) a chunk at a
    time — more chunks than one where the group holds more fields than the plan has frames, the
    last chunk's spare frames unused — and the volume is reikna's."""
    built = []
    plan = vkfft.vkfft_app
    monkeypatch.setattr(vkfft, "vkfft_app", lambda queue, shape, *args, **kwargs: (
        built.append(tuple(shape)), plan(queue, shape, *args, **kwargs))[1])
    for lens in (Lens("bzp"), Lens("rsd")):
        options = dict(device=device, sampling="native", storage="fly", cycles=4,
                       z_min=0.4, z_max=0.6, planes=planes)
        ours = reconstruct(point_32, lens, fft="reikna", **options)
        cache_of(device).clear()  # the VkFFT computations built here, not taken from the cache
        built.clear()
        theirs = reconstruct(point_32, lens, fft="vkfft", **options)
        assert len(built) == 1, built  # the kernels' plan alone
        half = theirs.plan.batch // (2 if lens.name == "bzp" else 1)
        assert (len(theirs.frequencies) > half) == (planes == 4)
        assert np.abs(theirs.volume - ours.volume).max() <= TOLERANCE * ours.volume.max()


@pytest.mark.parametrize("inplace", [True, False], ids=["in-place", "out-of-place"])
def test_the_host_fft_transforms_the_device_frames_as_numpy(device, inplace):
    """scipy's plan on the mapped frames: forward and inverse (1/(Fy Fx)), in place and the
    inverse into another buffer, over a batch of odd-sized frames (every frame its own)."""
    import pyopencl.array as cla

    from zpnlos_cl.backends.opencl.fft.host import HostFFT

    rng = np.random.default_rng(3)
    data = (rng.standard_normal((3, 40, 24)) + 1j * rng.standard_normal((3, 40, 24))).astype(
        np.complex64)
    plan = HostFFT(device.queue)
    array = cla.to_device(device.queue, data)
    plan.fft(array)
    spectrum = np.fft.fft2(data.astype(np.complex128))
    assert np.abs(array.get() - spectrum).max() <= 1e-5 * np.abs(spectrum).max()
    out = None if inplace else cla.zeros_like(array)
    plan.ifft(array, out)
    back = (array if inplace else out).get()
    assert np.abs(back - data).max() <= 1e-5 * np.abs(data).max()
    if not inplace:  # the input is left as it was
        assert np.abs(array.get() - spectrum).max() <= 1e-5 * np.abs(spectrum).max()


def test_the_host_fft_pads_the_fields_at_the_origin_of_its_frames(device):
    """The field spectra on scipy: the fields written into zeroed frames (whatever the frames
    held before) and transformed: the spectrum of the zero-padded fields, the fields left as
    they were."""
    import pyopencl.array as cla

    from zpnlos_cl.backends.opencl.fft.host import HostFFT

    rng = np.random.default_rng(4)
    fields = (rng.standard_normal((3, 9, 7)) + 1j * rng.standard_normal((3, 9, 7))).astype(
        np.complex64)
    source = cla.to_device(device.queue, fields)
    out = cla.to_device(device.queue, np.full((3, 18, 16), 7 + 7j, np.complex64))
    HostFFT(device.queue).fft_padded(source, out)
    spectrum = np.fft.fft2(fields.astype(np.complex128), s=(18, 16))
    assert np.abs(out.get() - spectrum).max() <= 1e-5 * np.abs(spectrum).max()
    assert np.array_equal(source.get(), fields)


def test_the_host_fft_suits_cpu_devices_with_the_hosts_memory_only():
    import pyopencl as cl

    from zpnlos_cl.backends.opencl.device import is_host_cpu

    class Fake:
        def __init__(self, kind, unified):
            self.type, self.host_unified_memory = kind, unified

    assert is_host_cpu(Fake(cl.device_type.CPU, True))
    assert not is_host_cpu(Fake(cl.device_type.GPU, False))
    assert not is_host_cpu(Fake(cl.device_type.GPU, True))  # an integrated GPU: not the host
    assert not is_host_cpu(Fake(cl.device_type.CPU, False))


@pytest.mark.parametrize("flags, opened", [
    ((), True), (("--fft", "reikna"), True), (("--backend", "numpy"), False)])
def test_the_command_opens_its_device_ahead_on_the_opencl_backend_only(
        tmp_path, monkeypatch, flags, opened):
    """Before reading the capture, ``zpnlos reconstruct`` starts opening the OpenCL device
    (the OpenCL backend only)."""
    from zpnlos_cl.apps.cli import reconstruct as command
    from zpnlos_cl.apps.cli.main import main

    calls = []
    monkeypatch.setattr(command, "open_ahead",
                        lambda spec, then=(): calls.append(("open", spec, then)))
    capture = tmp_path / "point.h5"
    assert main(["synth", "point", "-o", str(capture), "--wall-points", "8", "--quiet"]) == 0
    assert main(["reconstruct", str(capture), "-o", str(tmp_path / "r.h5"), "--quiet",
                 *flags]) == 0
    assert calls == [("open", None, ("h5py",))] * opened
