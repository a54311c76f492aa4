"""The OpenCL device: which one runs, its context and queue, and building our kernel sources.

Choice, in order: an explicit ``device`` argument (``--device`` on the command line), else the
``PYOPENCL_CTX`` environment variable (pyopencl's convention), else the first GPU, else PoCL's CPU
device (shipped by the ``pocl-binary-distribution`` wheel), else any device.

A device is named as pyopencl does: ``"P"`` or ``"P:D"`` (platform and device indices, as
``zpnlos devices`` lists them), or a case-insensitive part of the device or platform name.
"""

from __future__ import annotations

import functools
import os
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .errors import DeviceError

# Correctly rounded float32 division and sqrt on every device, so that zone numbers (and the
# rings of quantised lenses) are the same on PoCL, GPUs and the NumPy reference.
BUILD_OPTIONS = ["-cl-std=CL1.2", "-cl-fp32-correctly-rounded-divide-sqrt"]

KERNEL_DIRS = (Path(__file__).parent / "kernels_cl", Path(__file__).parent.parent / "kernels_cl")


@dataclass(frozen=True)
class DeviceChoice:
    """A device and why it was chosen (``"--device 0:1"``, ``"PYOPENCL_CTX"``, ``"first GPU"``...)."""

    platform_index: int
    device_index: int
    device: object  # pyopencl.Device
    reason: str

    @property
    def name(self) -> str:
        """Human-readable ``device name (platform)``."""
        return f"{self.device.name.strip()} ({self.device.platform.name.strip()})"


def list_devices() -> list[tuple[int, int, object]]:
    """Every OpenCL device as ``(platform index, device index, pyopencl.Device)``."""
    import pyopencl as cl

    try:
        platforms = cl.get_platforms()
    except cl.Error:
        return []
    found = []
    for p_index, platform in enumerate(platforms):
        try:
            devices = platform.get_devices()
        except cl.Error:
            continue
        found.extend((p_index, d_index, device) for d_index, device in enumerate(devices))
    return found


def choose_device(spec: str | None = None) -> DeviceChoice:
    """Pick the OpenCL device by the rule in the module docstring; raise DeviceError if none."""
    import pyopencl as cl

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
    for p, d, device in devices:
        if device.type & cl.device_type.GPU:
            return DeviceChoice(p, d, device, "first GPU")
    for p, d, device in devices:
        if "portable computing language" in device.platform.name.lower() and (
                device.type & cl.device_type.CPU):
            return DeviceChoice(p, d, device, "PoCL CPU device (no GPU found)")
    p, d, device = devices[0]
    return DeviceChoice(p, d, device, "first device (no GPU or PoCL found)")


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


def kernel_source(name: str, suffix: str = ".cl") -> str:
    """The text of device source ``kernels_cl/<name><suffix>`` (inside the installed package):
    OpenCL C (``.cl``) or a reikna transformation snippet (``.mako``)."""
    for folder in KERNEL_DIRS:
        path = folder / f"{name}{suffix}"
        if path.is_file():
            return path.read_text()
    raise DeviceError(f"device source {name}{suffix} is missing; reinstall zpnlos-cl")


class Device:
    """An OpenCL context, queue and reikna thread on one device, with a program cache.

    Create it once per process (``get_device``) and pass it to the OpenCL paths.
    """

    def __init__(self, choice: DeviceChoice):
        import pyopencl as cl
        from reikna.cluda import ocl_api

        self.choice = choice
        self.device = choice.device
        try:
            self.context = cl.Context([choice.device])
            self.queue = cl.CommandQueue(self.context)
        except cl.Error as error:
            raise DeviceError(f"cannot open OpenCL device {choice.name}: {error}") from error
        self.thread = ocl_api().Thread(self.queue)
        self._programs: dict[tuple[str, ...], object] = {}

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

    def program(self, *names: str):
        """Build (once) the program made of ``kernels_cl/<name>.cl`` sources, in that order."""
        import pyopencl as cl

        if names not in self._programs:
            source = "\n".join(kernel_source(name) for name in names)
            try:
                self._programs[names] = Program(
                    cl.Program(self.context, source).build(options=BUILD_OPTIONS))
            except cl.Error as error:
                raise DeviceError(
                    f"OpenCL build of {', '.join(n + '.cl' for n in names)} failed on "
                    f"{self.name}: {first_build_error(str(error))}") from error
        return self._programs[names]

    def run(self, kernel, global_size: int, *args) -> None:
        """Enqueue a 1-D ``kernel`` over ``global_size`` items (rounded up to the work group)."""
        group = self.work_group(kernel)
        padded = -(-global_size // group) * group
        kernel(self.queue, (padded,), (group,), *args)

    def empty(self, shape, dtype):
        """A device array (reikna / pyopencl) of ``shape`` and ``dtype``."""
        return self.thread.array(shape, np.dtype(dtype))

    def to_device(self, array: np.ndarray):
        """Copy a host array to a new device array."""
        return self.thread.to_device(np.ascontiguousarray(array))


class Program:
    """A built OpenCL program whose kernels are looked up once (``program.kernel_name``)."""

    def __init__(self, program):
        self._program = program
        self._kernels = {}

    def __getattr__(self, name: str):
        import pyopencl as cl

        if name.startswith("_"):
            raise AttributeError(name)
        if name not in self._kernels:
            self._kernels[name] = cl.Kernel(self._program, name)
        return self._kernels[name]


def first_build_error(log: str) -> str:
    """The first line of an OpenCL build log that reports an error (or the log's first line)."""
    lines = [line.strip() for line in log.splitlines() if line.strip()]
    for line in lines:
        if "error" in line.lower() and "build" not in line.lower()[:20]:
            return line
    return lines[0] if lines else "unknown error"


@functools.lru_cache(maxsize=None)
def _cached_device(spec: str | None, env: str) -> Device:
    return Device(choose_device(spec))


def get_device(spec: str | None = None) -> Device:
    """The process-wide :class:`Device` for ``spec`` (see the module docstring for the rule)."""
    return _cached_device(spec, os.environ.get("PYOPENCL_CTX", ""))
