"""The OpenCL device: which one runs, its context and queue, and building our kernel sources.

Choice, in order: an explicit ``device`` argument (``--device`` on the command line), else the
``PYOPENCL_CTX`` environment variable (pyopencl's convention), else the first GPU, else PoCL's CPU
device (shipped by the ``pocl-binary-distribution`` wheel, or a system's PoCL), else any device.
A simulator (Oclgrind, which checks every memory access and runs thousands of times slower) is
never the default: it runs only when named.

A default device must also compile: each candidate, in that order, builds one small kernel, and
one that cannot is passed over (the reason says so). The case met in practice: the wheel's PoCL
3.0 is built on LLVM 14, which does not know CPUs newer than AMD Zen 3 (Zen 4 and 5 among them),
names them ``generic`` and then refuses to compile for that name; a system PoCL with a kernel
library per CPU family (Debian's ``pocl-opencl-icd``) compiles there. A device that is named is
not probed: its build errors say what to do. A device that compiled its probe is kept on disk
(:mod:`.disk_cache`, keyed by its name, driver and platform versions and our build options), so
a later process does not build the probe again; one that failed is probed every time.

A device is named as pyopencl does: ``"P"`` or ``"P:D"`` (platform and device indices, as
``zpnlos devices`` lists them), or a case-insensitive part of the device or platform name.
"""

from __future__ import annotations

import contextlib
import functools
import os
import re
import threading
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable

import numpy as np

from ...errors import DeviceError
from . import binaries, disk_cache, sources
from .base_program import base_program, base_sources, serving_program

if TYPE_CHECKING:
    import pyopencl as cl

# Correctly rounded float32 division and sqrt on every device, so that zone numbers (and the
# rings of quantised lenses) are the same on PoCL, GPUs and the NumPy reference.
BUILD_OPTIONS = ["-cl-std=CL1.2", "-cl-fp32-correctly-rounded-divide-sqrt"]


@dataclass(frozen=True)
class DeviceChoice:
    """A device and why it was chosen (``"--device 0:1"``, ``"PYOPENCL_CTX"``,
    ``"first GPU"``...)."""

    platform_index: int
    device_index: int
    device: cl.Device
    reason: str

    @property
    def name(self) -> str:
        """Human-readable ``device name (platform)``."""
        return f"{self.device.name.strip()} ({self.device.platform.name.strip()})"


def list_devices() -> list[tuple[int, int, cl.Device]]:
    """Every OpenCL device as ``(platform index, device index, pyopencl.Device)``."""
    import pyopencl as cl

    try:
        platforms = cl.get_platforms()
    except cl.Error:
        return []
    found: list[tuple[int, int, cl.Device]] = []
    for p_index, platform in enumerate(platforms):
        try:
            devices = platform.get_devices()
        except cl.Error:
            continue
        found.extend((p_index, d_index, device) for d_index, device in enumerate(devices))
    return found


def choose_device(spec: str | None = None) -> DeviceChoice:
    """Pick the OpenCL device by the rule in the module docstring; raise DeviceError if none."""
    devices = list_devices()
    if not devices:
        raise DeviceError(
            "no OpenCL device found; install one (pip install pocl-binary-distribution gives a "
            "CPU device)")
    if spec is not None and str(spec).strip():
        return _match(devices, str(spec).strip(), f"--device {spec}")
    env = os.environ.get("PYOPENCL_CTX", "").strip()
    if env:
        return _match(devices, env, f"PYOPENCL_CTX={env}")
    real = [(p, d, device) for p, d, device in devices if not is_simulator(device)]
    if not real:
        p, d, device = devices[0]
        raise DeviceError(
            f"only a simulator ({device.name.strip()}) is installed, never a default; name it "
            f"with --device {p}:{d} (or PYOPENCL_CTX={p}:{d}), or install a device")
    return first_compiling(default_candidates(real))


def default_candidates(devices) -> list[tuple[int, int, cl.Device, str]]:
    """``devices`` in the default rule's order, each with the reason it would be chosen: the
    GPUs, then PoCL's CPU devices, then the rest."""
    import pyopencl as cl

    def is_pocl_cpu(device) -> bool:
        return ("portable computing language" in device.platform.name.lower()
                and bool(device.type & cl.device_type.CPU))

    gpus = [(p, d, v, "first GPU") for p, d, v in devices if v.type & cl.device_type.GPU]
    pocl = [(p, d, v, "PoCL CPU device (no GPU found)") for p, d, v in devices
            if is_pocl_cpu(v) and not v.type & cl.device_type.GPU]
    taken = {(p, d) for p, d, *_ in gpus + pocl}
    rest = [(p, d, v, "first device (no GPU or PoCL found)") for p, d, v in devices
            if (p, d) not in taken]
    return gpus + pocl + rest


# The probe builds the device's base program (.base_program: the kernels its default
# reconstruction runs): a process's first build pays for setting PoCL's compiler up (most of a
# second), so none is spent on a throwaway kernel; the chosen device takes the built program over
# with the probe's context.


PROBES_NAME = "device-probes"  # the disk cache's records of the devices that compiled the probe


def build_problem(device) -> str | None:
    """None where ``device`` compiles its base program (:mod:`.base_program`) with our build
    options (now, or in an earlier process: the record on disk), else the first error line of
    its build log."""
    import pyopencl as cl

    key = f"{disk_cache.cl_device_key(device)} | {' '.join(BUILD_OPTIONS)}"
    if disk_cache.load(PROBES_NAME).get(key):
        return None
    source = base_program_source(device)
    try:
        context = cl.Context([device])
        built = binaries.build(context, device, source, BUILD_OPTIONS)
    except cl.Error as error:
        return first_build_error(str(error))
    disk_cache.store(PROBES_NAME, key, True)
    _probed[device] = Probed(context, built, source)
    return None


@dataclass(frozen=True)
class Probed:
    """What a device's probe built, this process: its context and its base program."""
    context: Any  # pyopencl.Context
    program: Any  # pyopencl.Program
    source: str


# What each device's probe built, kept for its Device (:func:`take_probed`): PoCL sets its
# compiler up at a process's first build (about half a second) and tears it down with the last
# context, so a probe whose context were dropped would have the next build pay again.
_probed: dict = {}


def take_probed(device) -> Probed | None:
    """What ``device``'s probe built, this process (None where it was not probed); handed over
    once."""
    return _probed.pop(device, None)


def first_compiling(candidates) -> DeviceChoice:
    """The first of ``candidates`` (``(platform, device, pyopencl.Device, reason)``) that
    compiles, its reason naming those passed over; DeviceError naming the cause where none does."""
    passed: list[str] = []  # the devices passed over, each with its problem
    for p, d, device, reason in candidates:
        problem = build_problem(device)
        if problem is None:
            if passed:
                reason += f"; {', '.join(passed)} cannot compile here"
            return DeviceChoice(p, d, device, reason)
        passed.append(f"{p}:{d} ({platform_version(device)}: {problem})")
    raise DeviceError(f"no OpenCL device here compiles a kernel: {'; '.join(passed)}"
                      + build_hint(" ".join(passed)))


def platform_version(device) -> str:
    """``PoCL 3.0-rc2`` and the like: the platform's version without the OpenCL version."""
    words = device.platform.version.split()
    return " ".join(words[2:4]) if len(words) > 3 and words[0] == "OpenCL" else \
        device.platform.name.strip()


UNKNOWN_CPU = "unknown target cpu"


def build_hint(problem: str) -> str:
    """What to do about a build error, where we know (else empty): the message's tail."""
    if UNKNOWN_CPU in problem.lower():
        return ("; this PoCL's LLVM does not know this CPU: install a PoCL that does (on "
                "Debian and Ubuntu: sudo apt-get install pocl-opencl-icd) or choose another "
                "device (zpnlos devices)")
    return ""


SIMULATORS = ("oclgrind",)  # platform or device names of OpenCL simulators


def is_simulator(device) -> bool:
    """Whether ``device`` is an OpenCL simulator (Oclgrind), told by its platform or name: it
    reports every device type, GPU included, so its type cannot tell."""
    names = f"{device.name} {device.platform.name}".lower()
    return any(name in names for name in SIMULATORS)


def _match(devices, spec: str, reason: str) -> DeviceChoice:
    match = re.fullmatch(r"(\d+)(?::(\d+))?", spec)
    if match:
        p, d = int(match.group(1)), int(match.group(2) or 0)
        for pi, di, device in devices:
            if (pi, di) == (p, d):
                return DeviceChoice(pi, di, device, reason)
        raise DeviceError(f"no OpenCL device {p}:{d} ({reason}); run 'zpnlos devices' to list them")
    needle = spec.lower()
    for pi, di, device in devices:
        if needle in device.name.lower() or needle in device.platform.name.lower():
            return DeviceChoice(pi, di, device, reason)
    raise DeviceError(
        f"no OpenCL device matches '{spec}' ({reason}); run 'zpnlos devices' to list them")


def base_program_source(cl_device) -> str:
    """The source of ``cl_device``'s base program (:mod:`.base_program`)."""
    return sources.program_source(*base_program(base_sources(is_host_cpu(cl_device))))


def is_host_cpu(cl_device) -> bool:
    """Whether ``cl_device`` (a pyopencl device) is the host's CPU with the host's memory
    (PoCL's CPU device), where the host's FFT transforms its buffers in place without a copy
    (:mod:`.fft.host`) and its base program holds the lens quadrants (:mod:`.base_program`)."""
    import pyopencl as cl

    return bool(cl_device.type & cl.device_type.CPU) and bool(cl_device.host_unified_memory)


HOST_PAGE = 4096  # bytes: where host memory that a CPU device uses in place starts


def host_memory(shape, dtype) -> np.ndarray:
    """An uninitialised NumPy array of ``shape`` and ``dtype`` that starts on a page boundary,
    for a buffer of the host's CPU device to use in place (``CL_MEM_USE_HOST_PTR``: PoCL runs its
    kernels on that memory). Why not PoCL's own allocation: NumPy asks Linux for huge pages for
    its large arrays (``madvise``), PoCL's buffers get 4 KiB pages, and a reconstruction's
    frames are written for the first time by its kernels — one page fault per 4 KiB page (a
    64² LCT capture's warm command faulted about 12,000 times fewer: docs/benchmark.md)."""
    dtype = np.dtype(dtype)
    size = int(np.prod(shape, dtype=np.int64)) * dtype.itemsize
    raw = np.empty(size + HOST_PAGE, np.uint8)
    start = -raw.ctypes.data % HOST_PAGE
    return raw[start:start + size].view(dtype).reshape(shape)


class Device:
    """An OpenCL context and queue on one device, with a program cache.

    Create it once per process (``get_device``) and pass it to the OpenCL paths.
    """

    def __init__(self, choice: DeviceChoice):
        import pyopencl as cl

        self.choice = choice
        self.device = choice.device
        probed = take_probed(choice.device)
        try:
            self.context = probed.context if probed else cl.Context([choice.device])
            self.queue = cl.CommandQueue(self.context)
        except cl.Error as error:
            raise DeviceError(f"cannot open OpenCL device {choice.name}: {error}") from error
        self.host_cpu = is_host_cpu(self.device)
        self.base = base_sources(self.host_cpu)  # the sources of its base program
        self._programs: dict[tuple[str, ...], object] = {}
        if probed:  # the probe's build is this device's first program: its base program
            names, header = base_program(self.base)
            self._programs[(header,) + names] = Program(self, probed.program,
                                                       kernel_signatures(probed.source))

    @property
    def name(self) -> str:
        """``device name (platform)``."""
        return self.choice.name

    @property
    def global_memory(self) -> int:
        """Global memory of the device, bytes."""
        return int(self.device.global_mem_size)

    @property
    def max_allocation(self) -> int:
        """Largest single buffer the device allows, bytes."""
        return int(self.device.max_mem_alloc_size)

    def work_group(self, kernel) -> int:
        """The preferred 1-D work-group size for ``kernel`` on this device."""
        import pyopencl as cl

        limit = kernel.get_work_group_info(cl.kernel_work_group_info.WORK_GROUP_SIZE, self.device)
        multiple = kernel.get_work_group_info(
            cl.kernel_work_group_info.PREFERRED_WORK_GROUP_SIZE_MULTIPLE, self.device)
        return int(max(1, min(limit, max(multiple, 64))))

    def program(self, *names: str, header: str = ""):
        """Build (once) the program made of ``header`` (generated ``#define`` lines) and the
        ``kernels_cl/<name>.cl`` sources, in that order; the device's base program where these
        are among its sources (:func:`.base_program.serving_program`)."""
        import pyopencl as cl

        names, header = serving_program(self.base, names, header)
        key = (header,) + names
        if key not in self._programs:
            source = sources.program_source(names, header)
            try:
                built = binaries.build(self.context, self.device, source, BUILD_OPTIONS)
            except cl.Error as error:
                raise DeviceError(
                    f"OpenCL build of {', '.join(n + '.cl' for n in names)} failed on "
                    f"{self.name}: {build_failure(str(error))}") from error
            self._programs[key] = Program(self, built, kernel_signatures(source))
        return self._programs[key]

    def work_size(self, kernel, global_size: int) -> tuple[int, int]:
        """``(padded global size, work-group size)`` of a 1-D launch over ``global_size`` items."""
        group = self.work_group(kernel)
        return -(-global_size // group) * group, group

    @functools.cached_property
    def thread(self):
        """A reikna thread on this device's queue, made at first use (reikna is imported only
        where one of its computations is compiled: :class:`.binaries.ThreadOnDemand`)."""
        return binaries.reikna_thread(self.queue)

    def empty(self, shape, dtype):
        """A pyopencl device array of ``shape`` and ``dtype``; on the host's CPU device
        (:func:`is_host_cpu`) in memory of the host's own (:func:`host_memory`)."""
        import pyopencl.array as cl_array

        dtype = np.dtype(dtype)
        if self.host_cpu and np.prod(shape, dtype=np.int64):  # a buffer holds at least a byte
            host = host_memory(shape, dtype)
            return cl_array.Array(self.queue, shape, dtype, data=self._host_buffer(host))
        return cl_array.empty(self.queue, shape, dtype)

    def to_device(self, array: np.ndarray):
        """Copy a host array to a new device array (made by :meth:`empty`)."""
        import pyopencl.array as cl_array

        array = np.ascontiguousarray(array)
        if not (self.host_cpu and array.size):
            return cl_array.to_device(self.queue, array)
        copied = self.empty(array.shape, array.dtype)
        copied.set(array)
        return copied

    def _host_buffer(self, host: np.ndarray):
        """An OpenCL buffer that uses ``host``'s memory (and keeps ``host`` alive)."""
        import pyopencl as cl

        flags = cl.mem_flags.READ_WRITE | cl.mem_flags.USE_HOST_PTR
        return cl.Buffer(self.context, flags, hostbuf=host)


# OpenCL C scalar types of kernel arguments and the NumPy type each is passed as.
SCALAR_TYPES: dict[str, Callable[[int | float | np.number], np.number]] = {
    "int": np.int32, "uint": np.uint32, "float": np.float32, "long": np.int64, "ulong": np.uint64}


def kernel_signatures(source: str) -> dict[str, tuple[tuple[str, str], ...]]:
    """``{kernel: ((name, type), ...)}`` of every ``__kernel`` in an OpenCL C source, where type
    is ``buffer`` for a pointer or the scalar's C type."""
    signatures = {}
    for match in re.finditer(r"__kernel\s+void\s+(\w+)\s*\(([^)]*)\)", source):
        params = []
        for text in match.group(2).split(","):
            words = text.replace("*", " * ").split()
            if not words:
                continue
            kind = "buffer" if "*" in words else words[-2]
            params.append((words[-1], kind))
        signatures[match.group(1)] = tuple(params)
    return signatures


class Program:
    """A built OpenCL program whose kernels are called by name with named arguments:
    ``program.kernel_name(global_size, arg=value, ...)``.

    Arguments are checked against the kernel's declaration in the source: every parameter must be
    given, no other; buffers (device arrays or ``cl.Buffer``) go to pointers, Python or NumPy
    numbers to scalars, converted to the declared C type.
    """

    def __init__(self, device: Device, program, signatures: dict):
        self._device = device
        self._program = program
        self._signatures = signatures
        self._kernels: dict[str, NamedKernel] = {}

    def __getattr__(self, name: str):
        if name.startswith("_"):
            raise AttributeError(name)
        if name not in self._signatures:
            raise AttributeError(f"no kernel '{name}' in this program")
        if name not in self._kernels:
            import pyopencl as cl

            self._kernels[name] = NamedKernel(self._device, cl.Kernel(self._program, name), name,
                                              self._signatures[name])
        return self._kernels[name]


class NamedKernel:
    """One kernel of a :class:`Program`, launched 1-D with checked, named arguments."""

    def __init__(self, device: Device, kernel, name: str, params: tuple[tuple[str, str], ...]):
        self.device, self.kernel, self.name, self.params = device, kernel, name, params

    def arguments(self, values: dict) -> list:
        """The positional argument list for ``values`` (checked against the declaration)."""
        names = [name for name, _ in self.params]
        missing = [n for n in names if n not in values]
        extra = [n for n in values if n not in names]
        if missing or extra:
            raise TypeError(f"kernel {self.name}: missing {missing}, unexpected {extra}")
        out = []
        for name, kind in self.params:
            value = values[name]
            if kind == "buffer":
                buffer = getattr(value, "data", value)
                if isinstance(value, (int, float, np.number)):
                    raise TypeError(f"kernel {self.name}: '{name}' is a buffer, got {value!r}")
                out.append(buffer)
            else:
                if not isinstance(value, (int, float, np.number)) or isinstance(value, bool):
                    raise TypeError(f"kernel {self.name}: '{name}' is a {kind}, got {value!r}")
                out.append(SCALAR_TYPES[kind](value))
        return out

    def __call__(self, global_size: int, **values) -> None:
        """Enqueue over ``global_size`` work items (rounded up to the work group)."""
        padded, group = self.device.work_size(self.kernel, global_size)
        self.kernel(self.device.queue, (padded,), (group,), *self.arguments(values))


def build_failure(log: str) -> str:
    """A failed build in one line: :func:`first_build_error` and, where we know it,
    :func:`build_hint`'s what to do."""
    return first_build_error(log) + build_hint(log)


def first_build_error(log: str) -> str:
    """The first line of an OpenCL build log that reports an error (or the log's first line)."""
    lines = [line.strip() for line in log.splitlines() if line.strip()]
    for line in lines:
        lower = line.lower()
        if lower.startswith("build on") or "clbuildprogram" in lower:  # pyopencl's own framing
            continue
        if "error" in lower:
            return line
    return lines[0] if lines else "unknown error"


@functools.lru_cache(maxsize=None)
def _cached_device(spec: str | None, env: str) -> Device:
    return Device(choose_device(spec))


_opening = threading.RLock()  # one device opened at a time: a caller waits for one opened ahead


def get_device(spec: str | None = None) -> Device:
    """The process-wide :class:`Device` for ``spec`` (see the module docstring for the rule)."""
    with _opening:
        return _cached_device(spec, os.environ.get("PYOPENCL_CTX", ""))


def open_ahead(spec: str | None = None, then: tuple[str, ...] = ()) -> None:
    """Start opening the device for ``spec`` (:func:`get_device`) on a thread of its own and
    return at once: for a command about to read a capture, so that loading the OpenCL platforms
    and, with empty caches, the probe's build (the process's first, most of a second) overlap
    the reading and the clean-up. The command's own :func:`get_device` then waits for it and
    takes its Device; a failure is left for that call to raise. The modules ``then`` are
    imported on the same thread once the device is open (what the command needs later, such as
    its writer's h5py: its import overlaps the clean-up instead of delaying the writer)."""
    threading.Thread(target=_open_quietly, args=(spec, then), name="zpnlos-open-ahead").start()


def _open_quietly(spec: str | None, then: tuple[str, ...]) -> None:
    import importlib

    with contextlib.suppress(Exception):  # the command's own get_device reports it
        get_device(spec)
    for name in then:
        with contextlib.suppress(ImportError):  # the command's own import reports it
            importlib.import_module(name)
