"""Device choice follows --device, then PYOPENCL_CTX, then the first GPU, then PoCL's CPU."""

from types import SimpleNamespace

import pytest

from zpnlos_cl import DeviceError
from zpnlos_cl.backends.opencl import device as devices


def test_default_device_is_found_and_named():
    choice = devices.choose_device()
    assert choice.name and choice.reason


def test_explicit_device_wins_over_the_environment(monkeypatch):
    monkeypatch.setenv("PYOPENCL_CTX", "99:0")
    choice = devices.choose_device("0:0")
    assert (choice.platform_index, choice.device_index) == (0, 0)
    assert "--device" in choice.reason


def fake_device(name: str, platform: str, gpu: bool, kind=None, problem=None,
                version="OpenCL 3.0 PoCL 3.0-rc2 Linux"):
    """A stand-in for a pyopencl.Device: its name, platform and type are all the choice reads;
    ``problem`` is the first line of the build log of its compile probe (None: it compiles)."""
    import pyopencl as cl

    kind = kind if kind is not None else cl.device_type.GPU if gpu else cl.device_type.CPU
    return SimpleNamespace(name=name, type=kind, problem=problem,
                           platform=SimpleNamespace(name=platform, version=version))


@pytest.fixture(autouse=True)
def fake_probes(monkeypatch):
    """A fake device's compile probe answers with its ``problem``; a real one builds."""
    real = devices.build_problem
    monkeypatch.setattr(devices, "build_problem", lambda device: device.problem
                        if isinstance(device, SimpleNamespace) else real(device))


@pytest.fixture
def two_devices(monkeypatch):
    """Two platforms: PoCL's CPU device first (0:0), then a GPU (1:0)."""
    cpu = fake_device("cpu-haswell", "Portable Computing Language", gpu=False)
    gpu = fake_device("Radeon Pro W7800", "AMD Accelerated Parallel Processing", gpu=True)
    monkeypatch.setattr(devices, "list_devices", lambda: [(0, 0, cpu), (1, 0, gpu)])
    monkeypatch.delenv("PYOPENCL_CTX", raising=False)
    return cpu, gpu


def test_without_anything_set_the_first_gpu_is_chosen(two_devices):
    cpu, gpu = two_devices
    choice = devices.choose_device()
    assert choice.device is gpu and (choice.platform_index, choice.device_index) == (1, 0)
    assert choice.reason == "first GPU"


def test_without_a_gpu_pocl_is_chosen(two_devices, monkeypatch):
    cpu, _ = two_devices
    other = fake_device("some accelerator", "Vendor CL", gpu=False)
    monkeypatch.setattr(devices, "list_devices", lambda: [(0, 0, other), (1, 0, cpu)])
    assert devices.choose_device().device is cpu


UNKNOWN_CPU = "error: unknown target CPU 'generic'"


def test_a_default_device_that_cannot_compile_is_passed_over(monkeypatch):
    """The wheel's PoCL (LLVM 14) on a CPU its LLVM does not know, listed before a system PoCL
    that compiles there: the default is the second, and its reason names the first."""
    wheel = fake_device("pthread-AMD EPYC", "Portable Computing Language", gpu=False,
                        problem=UNKNOWN_CPU)
    system = fake_device("pthread-skylake-avx512-AMD EPYC", "Portable Computing Language",
                         gpu=False, version="OpenCL 3.0 PoCL 3.1+debian Linux")
    monkeypatch.setattr(devices, "list_devices", lambda: [(0, 0, wheel), (1, 0, system)])
    monkeypatch.delenv("PYOPENCL_CTX", raising=False)
    choice = devices.choose_device()
    assert choice.device is system
    assert "0:0 (PoCL 3.0-rc2: error: unknown target CPU 'generic') cannot compile" in choice.reason


def test_no_device_that_compiles_is_one_line_saying_what_to_install(monkeypatch):
    wheel = fake_device("pthread-AMD EPYC", "Portable Computing Language", gpu=False,
                        problem=UNKNOWN_CPU)
    monkeypatch.setattr(devices, "list_devices", lambda: [(0, 0, wheel)])
    monkeypatch.delenv("PYOPENCL_CTX", raising=False)
    with pytest.raises(DeviceError) as error:
        devices.choose_device()
    message = str(error.value)
    assert "\n" not in message and "unknown target CPU" in message
    assert "apt-get install pocl-opencl-icd" in message


def test_a_named_device_is_not_probed(monkeypatch):
    """--device and PYOPENCL_CTX are followed as given: their build errors say what to do."""
    wheel = fake_device("pthread-AMD EPYC", "Portable Computing Language", gpu=False,
                        problem=UNKNOWN_CPU)
    monkeypatch.setattr(devices, "list_devices", lambda: [(0, 0, wheel)])
    assert devices.choose_device("0:0").device is wheel
    assert "pocl-opencl-icd" in devices.build_hint(UNKNOWN_CPU)
    assert devices.build_hint("error: use of undeclared identifier 'b'") == ""


def test_environment_is_followed_without_an_explicit_device(two_devices, monkeypatch):
    cpu, gpu = two_devices
    monkeypatch.setenv("PYOPENCL_CTX", "0:0")  # the CPU, although a GPU is there
    choice = devices.choose_device()
    assert choice.device is cpu and "PYOPENCL_CTX" in choice.reason
    monkeypatch.setenv("PYOPENCL_CTX", "amd")  # part of a platform name
    assert devices.choose_device().device is gpu


def test_an_explicit_device_wins_over_the_environment_of_two(two_devices, monkeypatch):
    cpu, gpu = two_devices
    monkeypatch.setenv("PYOPENCL_CTX", "1:0")
    choice = devices.choose_device("0:0")
    assert choice.device is cpu and "--device" in choice.reason


def oclgrind():
    """Oclgrind's simulated device as it describes itself: every device type at once (ALL)."""
    import pyopencl as cl

    return fake_device("Oclgrind Simulator", "Oclgrind", gpu=True, kind=cl.device_type.ALL)


def test_a_simulator_is_never_the_default_even_listed_first(two_devices, monkeypatch):
    cpu, gpu = two_devices
    sim = oclgrind()
    monkeypatch.setattr(devices, "list_devices", lambda: [(0, 0, sim), (1, 0, cpu), (2, 0, gpu)])
    choice = devices.choose_device()
    assert choice.device is gpu and choice.reason == "first GPU"
    monkeypatch.setattr(devices, "list_devices", lambda: [(0, 0, sim), (1, 0, cpu)])
    choice = devices.choose_device()
    assert choice.device is cpu and "PoCL" in choice.reason


def test_a_simulator_alone_is_refused_as_default_but_runs_when_named(monkeypatch):
    sim = oclgrind()
    monkeypatch.setattr(devices, "list_devices", lambda: [(0, 0, sim)])
    monkeypatch.delenv("PYOPENCL_CTX", raising=False)
    with pytest.raises(DeviceError, match="only a simulator.*--device 0:0"):
        devices.choose_device()
    assert devices.choose_device("oclgrind").device is sim
    monkeypatch.setenv("PYOPENCL_CTX", "0:0")
    assert devices.choose_device().device is sim


def test_simulators_are_told_by_platform_or_name():
    assert devices.is_simulator(oclgrind())
    assert not devices.is_simulator(fake_device("Radeon Pro W7800", "AMD APP", gpu=True))
    assert not devices.is_simulator(fake_device("cpu-haswell", "Portable Computing Language",
                                                gpu=False))


def test_device_by_name_part(two_devices):
    cpu, gpu = two_devices
    assert devices.choose_device("radeon").device is gpu
    assert devices.choose_device("Haswell").device is cpu


@pytest.mark.parametrize("spec", ["7:3", "no-such-device-name"])
def test_unknown_device_is_a_clear_error(spec):
    with pytest.raises(DeviceError, match="zpnlos devices"):
        devices.choose_device(spec)


def test_no_device_at_all_is_a_clear_error(monkeypatch):
    monkeypatch.setattr(devices, "list_devices", lambda: [])
    with pytest.raises(DeviceError, match="no OpenCL device found"):
        devices.choose_device()


def test_a_kernel_that_fails_to_build_names_the_device_and_first_error(device, monkeypatch):
    monkeypatch.setattr(devices.sources, "kernel_source",
                        lambda name, suffix=".cl":
                        "__kernel void k(__global float *a) { a[0] = b; }")
    with pytest.raises(DeviceError) as error:
        device.program("broken_for_test")
    message = str(error.value)
    assert device.name in message and "broken_for_test.cl" in message
    assert "error" in message.lower() and "\n" not in message


def test_first_build_error_picks_the_first_error_line():
    log = "Build on <device>:\n\n<source>:3:5: error: use of undeclared identifier 'b'\nmore"
    assert devices.first_build_error(log) == "<source>:3:5: error: use of undeclared identifier 'b'"


def test_first_build_error_skips_pyopencls_framing_whatever_the_cache_path():
    """PoCL names its temporary source by path: a checkout in /tmp/ci puts "build" within the
    error line's first characters (a check on them once hid the error)."""
    log = ("clBuildProgram failed: BUILD_PROGRAM_FAILURE - clBuildProgram failed: "
           "BUILD_PROGRAM_FAILURE\n\nBuild on <pyopencl.Device 'cpu'>:\n\n"
           "error: /tmp/ci/build/pocl-cache/tempfile_x.cl:1:45: use of undeclared identifier 'b'\n"
           "Device cpu failed to build the program")
    assert devices.first_build_error(log) == (
        "error: /tmp/ci/build/pocl-cache/tempfile_x.cl:1:45: use of undeclared identifier 'b'")


def test_missing_kernel_source_is_a_clear_error():
    with pytest.raises(DeviceError, match="missing; reinstall"):
        devices.sources.kernel_source("no_such_kernel")


def test_the_default_device_opens_in_its_probes_context(monkeypatch, tmp_path):
    """PoCL sets its compiler up at a process's first build and tears it down with the last
    context, so the context the probe built in is the chosen device's (handed over once): its
    programs do not pay that set-up again. The probe's build is the device's base program, the
    kernels its default reconstruction runs, which the device then holds: built once."""
    from zpnlos_cl.backends.opencl.base_program import base_sources

    monkeypatch.setenv("ZPNLOS_CACHE_DIR", str(tmp_path))  # no record: the probe builds
    monkeypatch.delenv("PYOPENCL_CTX", raising=False)
    choice = devices.choose_device()
    kept = devices._probed.get(choice.device)
    assert kept is not None
    assert kept.source == devices.base_program_source(choice.device)
    opened = devices.Device(choice)
    assert opened.context is kept.context
    assert devices.take_probed(choice.device) is None
    builds = []
    monkeypatch.setattr(devices.binaries, "build", lambda *a: builds.append(a))
    assert opened.base == base_sources(devices.is_host_cpu(choice.device))
    program = opened.program(*opened.base[-1:])
    assert builds == [] and getattr(program, opened.base[-1]) is not None  # the probe's build
    assert opened.program(*opened.base) is program


def test_every_request_among_the_base_programs_sources_is_served_by_it(device, monkeypatch):
    """One program build costs PoCL about 0.2 s beyond its sources: the kernels a default
    reconstruction runs are one program (on the CPU device: the lens quadrants and the spectral
    sum; the magnitude is NumPy's there), and every request for some of them, with no header or
    the common one, gets it; another header or a source outside it builds its own."""
    from zpnlos_cl.backends.opencl import base_program
    from zpnlos_cl.backends.opencl.sources import header

    assert device.base == base_program.CPU_SOURCES  # the tests' device: PoCL's CPU device
    base = device.program(*device.base)
    assert device.program("quadrant_sum8") is base
    assert device.program("lens_values", "lens_quadrant", "quadrant_sum8", header=header()) is base
    assert base.lens_quadrant is not None and base.quadrant_sum8 is not None
    assert device.program("quadrant_sum8", header=header(FY=128)) is not base
    other = device.program("lens_values", "lens_quadrant", "quadrant_sum", "quadrant_product",
                           header=header())
    assert other is not base and other.quadrant_product is not None
    with pytest.raises(AttributeError):
        other.quadrant_sum8
    assert device.program("plane_magnitude") is not base  # a source outside it
    assert base_program.serving_program(("a", "b"), ("b",), "") == (("a", "b"), header())
    assert base_program.serving_program(("a", "b"), ("b", "c"), "") == (("b", "c"), "")
    own = header(FY=128)
    assert base_program.serving_program(("a", "b"), ("a", "b"), own) == (("a", "b"), own)
    assert device.program(*device.base, header=own) is not base  # its own header kept


def test_a_device_that_compiled_its_probe_is_not_probed_again(device, monkeypatch, tmp_path):
    """The probe's success is kept on disk (keyed by the device's name, driver and platform
    versions and our build options): a later process takes the record and builds nothing; a
    failure is not kept, so a device that was mended is probed again."""
    import pyopencl as cl

    monkeypatch.setenv("ZPNLOS_CACHE_DIR", str(tmp_path))
    real = device.device
    assert devices.build_problem(real) is None  # built, and kept
    assert (tmp_path / f"{devices.PROBES_NAME}.json").exists()

    class NoBuild:
        def __init__(self, *args):
            raise cl.Error("clBuildProgram failed: error: unknown target CPU 'generic'")

    monkeypatch.setattr(cl, "Program", NoBuild)
    assert devices.build_problem(real) is None  # the record: no build
    (tmp_path / f"{devices.PROBES_NAME}.json").unlink()
    assert "unknown target CPU" in devices.build_problem(real)
    assert not (tmp_path / f"{devices.PROBES_NAME}.json").exists()  # a failure is not kept


def ahead_threads():
    import threading

    return [t for t in threading.enumerate() if t.name == "zpnlos-open-ahead"]


def test_a_device_opened_ahead_is_the_one_get_device_gives_opened_once(monkeypatch, tmp_path):
    """A command starts opening its device on a thread while it reads the capture; its own
    get_device then waits for that and takes the same Device: the device is chosen, probed
    and opened once."""
    monkeypatch.setenv("ZPNLOS_CACHE_DIR", str(tmp_path))  # no record: the probe builds
    p, d, _ = devices.list_devices()[0]
    spec = f"{p}:{d} "  # a spec of its own: a Device no other test holds
    calls = []
    real = devices.choose_device
    monkeypatch.setattr(devices, "choose_device", lambda s=None: calls.append(s) or real(s))
    devices.open_ahead(spec)
    device = devices.get_device(spec)
    for thread in ahead_threads():
        thread.join()
    assert calls == [spec] and devices.get_device(spec) is device


def test_the_modules_a_command_needs_later_are_imported_ahead_once_the_device_is_open(
        device, monkeypatch, tmp_path):
    """``then``: modules imported on the opening thread after the device (the command's writer's
    h5py): their import overlaps the command's clean-up; one that cannot be imported is left
    for the command's own import to report."""
    import sys

    (tmp_path / "zpnlos_ahead_probe.py").write_text("LOADED = True\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "zpnlos_ahead_probe", raising=False)
    devices.open_ahead(None, then=("zpnlos_no_such_module", "zpnlos_ahead_probe"))
    for thread in ahead_threads():
        thread.join()
    assert sys.modules["zpnlos_ahead_probe"].LOADED
    assert "zpnlos_no_such_module" not in sys.modules


def test_a_device_that_cannot_be_opened_ahead_is_refused_by_get_device(capsys):
    devices.open_ahead("97:97")
    for thread in ahead_threads():
        thread.join()
    assert capsys.readouterr().err == ""  # nothing printed from the thread
    with pytest.raises(DeviceError, match="no OpenCL device 97:97"):
        devices.get_device("97:97")


def test_a_host_cpu_devices_arrays_are_host_memory_used_in_place(device):
    """On the host's CPU device (PoCL's) a device array is a buffer over host memory of NumPy's
    that starts on a page (PoCL's kernels run on it in place; NumPy asks for huge pages for its
    large arrays): mapping it gives that very memory, what a kernel writes is read back, and a
    copy to the device holds the array copied."""
    import numpy as np
    import pyopencl as cl

    if not device.host_cpu:
        pytest.skip("the default device is not the host's CPU")
    frames = device.empty((3, 1000), np.complex64)
    host = frames.base_data.hostbuf
    assert frames.base_data.flags & cl.mem_flags.USE_HOST_PTR
    assert host.ctypes.data % devices.HOST_PAGE == 0 and host.nbytes == frames.nbytes
    frames.fill(np.complex64(1 + 2j))
    mapped, _ = cl.enqueue_map_buffer(device.queue, frames.base_data, cl.map_flags.READ, 0,
                                      frames.shape, frames.dtype)
    assert mapped.ctypes.data == host.ctypes.data and np.all(mapped == 1 + 2j)
    del mapped
    values = np.arange(12, dtype=np.float32).reshape(3, 4)
    copied = device.to_device(values)
    assert copied.base_data.flags & cl.mem_flags.USE_HOST_PTR
    assert np.array_equal(copied.get(), values)
    assert device.empty((0, 4), np.float32).size == 0  # no buffer of no bytes
