"""Backends: one implementation each of the two steps that touch the numbers.

A backend receives plain descriptions — the capture, the :class:`~zpnlos_cl.physics.lenses.Lens`, the
storage mode, the :class:`~zpnlos_cl.physics.geometry.PlaneGeometry`, the
:class:`~zpnlos_cl.physics.phasor_field.Frequencies` and the :class:`~zpnlos_cl.volume.grid.VolumeGrid` — and
gives the same small interface (:class:`Backend`, :class:`Propagator`), so that
:func:`zpnlos_cl.reconstruct` never asks which one it runs:

* ``numpy``: the plain float64 reference (``backends/numpy.py``);
* ``opencl``: lenses generated on the device, FFTs through reikna or VkFFT
  (``backends/opencl/``).

A new backend is one new module here that defines ``open_backend(device)`` and its name in
``BACKENDS``.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Protocol

from ..budget import Plan
from ..errors import OptionError

if TYPE_CHECKING:  # the types of a Model's fields, for the type checker only
    import numpy as np

    from ..physics.geometry import PlaneGeometry
    from ..physics.lenses import Lens
    from ..physics.phasor_field import Frequencies
    from ..volume.grid import VolumeGrid

BACKENDS = ("opencl", "numpy")


@dataclass(frozen=True)
class Model:
    """What one propagation models, decided before it runs: the plain data a backend's plan
    carries to its propagator and phasor field.

    Attributes:
        lens: the :class:`~zpnlos_cl.physics.lenses.Lens`; storage: its kernel storage mode.
        geometry: the :class:`~zpnlos_cl.physics.geometry.PlaneGeometry` (FFT frame).
        frequencies: the :class:`~zpnlos_cl.physics.phasor_field.Frequencies`.
        grid: the :class:`~zpnlos_cl.volume.grid.VolumeGrid` of the voxels.
        lasers: the laser points ``(L, 3)`` m whose fields are combined (None: confocal).
        fft: the FFT library that runs it (``reikna``, ``vkfft``, ``numpy``).
        options: the reconstruction's :class:`~zpnlos_cl.pipeline.options.Options` (None when a
            plan is made without them, as tests of a backend alone do).
        pulse_sum: where a pulse's frequencies are summed: ``per-frequency`` (after one inverse
            FFT each) or ``spectral`` (a confocal pulse: on the spectra, before one inverse FFT
            per plane; :mod:`zpnlos_cl.physics.pulse_sum`).
    """

    lens: Lens
    storage: str
    geometry: PlaneGeometry
    frequencies: Frequencies
    grid: VolumeGrid
    lasers: np.ndarray | None = None
    fft: str = ""
    options: Any = None  # pipeline's Options: a layer above, so not named here
    pulse_sum: str = "per-frequency"


@dataclass
class PropagationReport:
    """What a propagation cost.

    Attributes:
        compile_s: seconds building the backend's computations.
        generation_s: seconds building the kernel bank (0 for ``fly``).
        propagation_s: seconds propagating every plane.
        bank_bytes: bytes of the kernel bank, measured from the arrays that hold it.
        planned_bytes: device bytes (host bytes for NumPy) planned before any allocation.
        allocated_bytes: device bytes actually allocated at the peak, the FFT library's
            temporaries included (measured by the OpenCL backend; the NumPy backend reports its
            planned host work bytes, which tests bound with tracemalloc).
        fft_shape: FFT frame per plane.
        batch: planes per FFT batch.
        inverse_ffts: inverse FFT frames transformed (F per plane and laser for the
            per-frequency sum, one per plane for a confocal pulse's spectral sum).
    """

    compile_s: float = 0.0
    generation_s: float = 0.0
    propagation_s: float = 0.0
    bank_bytes: int = 0
    planned_bytes: int = 0
    allocated_bytes: int = 0
    fft_shape: tuple[int, int] = (0, 0)
    batch: int = 0
    inverse_ffts: int = 0


class Propagator(Protocol):
    """Propagation of one reconstruction's phasor fields to its depth planes, as its plan says."""

    report: PropagationReport

    def generate(self) -> None:
        """Build the kernel bank of the storage mode (nothing for ``fly``)."""

    def propagate(self, fields: Any, progress: Callable[[int], None] | None = None,
                  out: Any = None) -> Any:
        """The volume |Φ| (or a pulse's |Σ_f …|), float32 ``[z, y, x]``, from the fields that
        this backend's ``phasor_field`` returned, written a batch of planes at a time to ``out``
        (an array or HDF5 dataset of the volume's shape; default a new host array), which it
        returns; ``progress`` gets the planes done."""


class Backend(Protocol):
    """A way to compute: plan, phasor field and propagator, on one device."""

    name: str
    device_name: str

    def fast_fft_size(self, n: int) -> int:
        """Smallest FFT length >= n that this backend's FFT library runs fast."""

    def plan(self, capture, lens, storage: str, geometry, frequencies, grid,
             budget: int | None = None, options=None) -> Plan:
        """The fastest :class:`~zpnlos_cl.budget.Plan` within ``budget`` bytes (None: the
        device's own limits), chosen before anything is allocated; raises when none fits.
        Its model's ``pulse_sum`` follows ``options.pulse_sum``
        (:func:`zpnlos_cl.physics.pulse_sum.resolve_pulse_sum`)."""

    def propagator(self, plan: Plan) -> Propagator:
        """The propagator that runs ``plan``."""

    def phasor_field(self, capture, frequencies, plan: Plan) -> Any:
        """The phasor field of every frequency, (F, Ny, Nx) complex, where ``plan`` keeps it."""


def check_backend(name: str) -> None:
    """Raise OptionError unless ``name`` is one of BACKENDS."""
    if name not in BACKENDS:
        raise OptionError(f"unknown backend '{name}'; choose one of {', '.join(BACKENDS)}")


def open_backend(name: str, device=None, fft: str | None = None) -> Backend:
    """The backend ``name`` on ``device`` (an OpenCL spec or Device; ignored by ``numpy``) with
    the FFT library ``fft`` (OpenCL: ``reikna``, the default, or ``vkfft``; the NumPy backend
    takes none: it uses pocketfft)."""
    check_backend(name)
    return importlib.import_module(f"{__name__}.{name}").open_backend(device, fft=fft)
