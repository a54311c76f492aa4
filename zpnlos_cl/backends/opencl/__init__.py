"""The OpenCL backend: lenses generated on the device, FFTs through reikna, VkFFT or scipy, float32.

One :class:`OpenCLBackend` serves one reconstruction: its phasor field and its propagator share
one :class:`~.memory.Allocator`, so the report counts every device byte the reconstruction held.

Modules: ``device`` (device choice, context, building ``kernels_cl`` sources), ``phasor_field``
(the DFT of H on the device), ``memory`` (the plan, checked before allocating, and the counting
allocator), ``fft/`` (the FFT library: reikna with the lens fused in, or VkFFT or scipy's FFT on
the host's cores with our snippets around it), ``banks`` (``spatial`` and ``spectral`` bank
writers), ``propagator`` (the loops over batches and frequencies), ``sources`` (the generated
defines and the ``kernels_cl`` snippets), ``render`` (the renderer's accumulation of
three-bounce transport).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Callable

from ...budget import choose
from ...errors import DeviceError, first_line
from ...physics.geometry import next_power_of_two, next_smooth
from .. import Model, Plan
from .device import is_host_cpu
from .fft import PASS_LIBRARIES, check_fft
from .fft.vkfft import can_import_pyvkfft, require_vkfft, verdict
from .memory import Allocator, default_batch_bytes, plans
from .phasor_field import phasor_field
from .pieces import PiecewisePropagator
from .propagator import OpenCLPropagator
from .render import OpenCLRenderer


def open_backend(device=None, fft: str | None = None) -> "OpenCLBackend":
    """The OpenCL backend on ``device`` (a Device, a spec such as ``"0:1"``, or None: default)
    with the FFT library ``fft`` (None: :func:`choose_fft`; ``reikna``; ``scipy``; or
    ``vkfft``: refused in one line unless pyvkfft is installed and has not failed its checks
    on the device)."""
    from .device import Device, get_device

    chosen = device if isinstance(device, Device) else get_device(device)
    if fft is None:
        fft, reason = choose_fft(chosen)
    else:
        fft, reason = str(fft).lower(), "given"
        check_fft(fft)
        if fft == "vkfft":
            require_vkfft(chosen)
    return OpenCLBackend(chosen, fft, reason)


def open_renderer(device=None) -> OpenCLRenderer:
    """The OpenCL renderer on ``device`` (a Device, a spec such as ``"0:1"``, or None: default)."""
    from .device import Device, get_device

    return OpenCLRenderer(device if isinstance(device, Device) else get_device(device))


def choose_fft(device) -> tuple[str, str]:
    """The fastest FFT library installed that has not failed its checks on ``device``, and
    why: on a CPU device whose memory is the host's (PoCL's), scipy's FFT on its cores
    (:mod:`.fft.host`: the frames transformed where they lie, faster than VkFFT there and no
    OpenCL FFT to build; measured in docs/benchmark.md); elsewhere VkFFT where pyvkfft is
    installed and no check of its plans failed there (:func:`~.fft.vkfft.verdict`; each plan is
    checked on its own frames before use), else reikna."""
    if is_host_cpu(device.device):
        return "scipy", ("the device is this machine's CPU: scipy.fft on its cores, in the "
                         "device's memory")
    if not can_import_pyvkfft():
        return "reikna", "VkFFT is not installed (the vkfft extra)"
    failure = verdict(device)
    if failure is None:
        return "vkfft", "installed; each plan checked against NumPy before use"
    return "reikna", failure


class OpenCLBackend:
    """Phasor field and propagation on one OpenCL device, for one reconstruction."""

    name = "opencl"

    def __init__(self, device, fft: str = "reikna", fft_reason: str = "given"):
        self.device = device
        self.device_name = device.name
        self.fft = fft
        self.fft_reason = fft_reason
        # an allocator of its own, so that its FFT temporaries are this reconstruction's alone
        self.allocator = Allocator(device)

    def fast_fft_size(self, n: int) -> int:
        """The FFT library's fast sizes: for reikna powers of two (others use Bluestein, 4–15×
        slower on PoCL); for VkFFT and scipy 2·3·5-smooth sizes (VkFFT's radix-3 and -5
        kernels: a 384² frame ran about 1.7× faster than 512² here; pocketfft has the same
        radices). The linear convolution does not depend on the frame, so ``fly``, ``spatial``
        and ``spectral`` volumes are the same with each library; ``asm`` follows its frame
        (:meth:`fft_sizes`)."""
        return next_smooth(n) if self.fft in PASS_LIBRARIES else next_power_of_two(n)

    def fft_sizes(self, storage_mode: str) -> Callable[[int], int]:
        """The FFT library's fast sizes, whatever the storage: for reikna they are the powers of
        two that ``asm`` takes on every backend; VkFFT and scipy keep their 2·3·5-smooth frame, the
        same power of two wherever that is the smallest smooth size (every 2^k-point wall with
        M = N) and otherwise differing from the others' ``asm`` by the band limit's sampling
        (tested)."""
        return self.fast_fft_size

    def device_error(self, error: Exception) -> DeviceError | None:
        """pyopencl's errors (the OpenCL runtime failing mid-run) as one DeviceError line naming
        the device, else None."""
        import pyopencl as cl

        if not isinstance(error, cl.Error):
            return None
        return DeviceError(f"the OpenCL device {self.device_name} failed: {first_line(error)}; "
                           "check the device, then build a new Reconstructor")

    def plan(self, capture, model: Model, budget: int | None = None,
             batch_bytes: int | None = None) -> Plan:
        """The fastest plan of ``model`` within ``budget`` (bytes; None: the device's memory)
        and the device's limits, before anything is allocated; ``batch_bytes`` caps a batch's
        frames (default: what suits the device, see :func:`~.memory.default_batch_bytes`)."""
        lens, storage_mode, geometry = model.lens, model.storage, model.geometry
        largest = (batch_bytes or default_batch_bytes(self.device)) // (geometry.frame_size * 8)
        candidates = plans(lens, storage_mode, geometry, model.frequencies, model.grid, capture,
                           max(1, largest), fft=self.fft, pulse_sum=model.pulse_sum, model=model)
        plan = choose(candidates, budget, self.device.global_memory, self.device.max_allocation,
                      self.device.name, f"the {lens.label} {storage_mode} reconstruction")
        return replace(plan, budget=budget)

    def compile(self, capture, model: Model, budget: int | None = None,
                batch_bytes: int | None = None):
        """The propagator of ``model``'s plan within ``budget`` (:meth:`plan`), ready to run:
        its plan in ``.plan``."""
        return self.propagator(self.plan(capture, model, budget, batch_bytes))

    def propagator(self, plan: Plan) -> OpenCLPropagator | PiecewisePropagator:
        """The propagator that runs ``plan`` (compiles its computations): one plane range
        after the other where the plan splits its bank (:mod:`.pieces`)."""
        if plan.pieces > 1:
            return PiecewisePropagator(self.device, self.allocator, plan)
        return OpenCLPropagator(self.device, self.allocator, plan)

    def phasor_field(self, capture, frequencies, plan: Plan):
        """The phasor field ``(L · F, Ny, Nx)`` complex64 (laser-major): on the device, or on
        the host when the plan holds a group of fields at a time."""
        return phasor_field(self.device, self.allocator, capture, frequencies, plan)
