"""One call from a capture to a reconstructed volume: ``reconstruct(capture, lens="bzp", ...)``.

Data flows one way: capture -> phasor field -> propagation with a lens -> volume. The result
holds the volume, its axes, the timings, the memory figures and the device that ran it.

Three kinds of capture are reconstructed (:mod:`zpnlos_cl.phasor_field` derives the physics):

* one laser point: the lenses at λ, a pulse's illumination phase per voxel;
* confocal (``Capture(confocal=True)``): every path is travelled twice, so the lenses work at
  λ/2 (zone number, plane carrier, the 2Δ limit: λ ≥ 4Δ) with no illumination term; the user's
  λ stays the phasor field's wavelength and defaults to 8Δ (kernels at λ/2 = 4Δ, the paper's
  sampling);
* several lasers (:class:`~zpnlos_cl.captures.MultiLaserCapture`): ``laser=K`` reconstructs
  laser K alone; by default every laser's fields are propagated (one propagation per laser: L
  times the FFTs of one) and summed coherently, each with its own illumination phase
  exp(+2πi f |x_l − x_v|), before the magnitude, so the virtual illumination focuses on every
  voxel. The sum is a complex accumulator of one batch of planes.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from . import limits
from . import phasor_field as pf
from .backends import BACKENDS, check_backend, open_backend
from .budget import parse_size
from .captures import Capture, MultiLaserCapture, laser_points
from .errors import OptionError, ZpnlosWarning
from .geometry import next_power_of_two, plane_geometry
from .lenses import Lens
from .storage import check_storage
from .sampling import choose_sampling, lateral_extent
from .volumes import (VolumeGrid, check_depths, check_range, depth_planes, depth_source,
                      volume_grid, voxel_lattice)

__all__ = ["BACKENDS", "Reconstruction", "Setup", "reconstruct", "resolve_wavelength", "setup"]


@dataclass
class Reconstruction:
    """A reconstructed volume and how it was made.

    Attributes:
        volume: image intensity |Φ|, float32, shape ``(P, Ny, Nx)`` = ``[z, y, x]``.
        x, y, z: voxel centres along each axis, metres.
        lens: the lens used (name, bits, window, packing).
        storage: ``fly``, ``spatial``, ``spectral`` or ``asm``.
        backend: ``opencl`` or ``numpy``.
        device: the device that ran it (``numpy`` for the NumPy path).
        wavelength_m: (central) wavelength λ, metres.
        cycles: virtual-pulse length in periods (0: single frequency).
        frequencies: the frequencies used, cycles per metre.
        frequency_mode: how they were chosen: ``single``, ``volume`` (a pulse's step sized to
            the paths the voxels receive) or ``window`` (the capture's time-DFT bins).
        frequency_step: the pulse's frequency step Δf, cycles per metre (0: single frequency);
            the pulse repeats every 1/Δf metres of path.
        summed_bins: the time bins ``(k0, k1)`` of H that the phasor field summed (k0 … k1 − 1).
        depth_source: where the depth planes came from: ``given`` (depths, or both ends),
            ``signal`` (the window's reach, the near end from the first signal) or ``z_auto``
            (the range of the capture's hidden-scene light).
        timings: seconds of ``compile``, ``phasor_field``, ``generation`` (bank),
            ``propagation`` and ``total``.
        bank_bytes: bytes of the kernel bank, measured from its arrays (0 for ``fly``).
        planned_bytes: device bytes (host work bytes for NumPy) planned before allocating.
        allocated_bytes: the most device bytes (host work bytes for NumPy) held at once,
            the FFT library's temporaries included.
        fft_shape: FFT frame per plane.
        batch: planes per FFT batch.
        group: fields (one per laser and frequency) whose spectra were held at once (all,
            unless a budget said fewer).
        fft: the FFT library that ran it (``reikna``, ``vkfft``; ``numpy`` for the NumPy path).
        sampling: how the propagation lattice was chosen (``native``, ``auto``, ``spacing``).
        spacing: ``(Δy, Δx)`` of the propagation lattice and the voxels, metres.
        field_shape: ``(Ny, Nx)`` samples of the propagated field (the capture's wall, or its
            resampling).
        confocal: the capture was confocal (lenses at λ/2).
        lasers: the laser points whose fields were combined, metres ``(L, 3)`` (empty for a
            confocal capture).
        laser: the laser chosen from a multi-laser capture (``laser=K``), else None.
    """

    volume: np.ndarray
    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    lens: Lens
    storage: str
    backend: str
    device: str
    wavelength_m: float
    cycles: float
    frequencies: np.ndarray
    frequency_mode: str = "single"
    frequency_step: float = 0.0
    summed_bins: tuple[int, int] = (0, 0)
    depth_source: str = "given"
    timings: dict = field(default_factory=dict)
    bank_bytes: int = 0
    planned_bytes: int = 0
    allocated_bytes: int = 0
    fft_shape: tuple[int, int] = (0, 0)
    batch: int = 0
    group: int = 1
    fft: str = ""
    sampling: str = "native"
    spacing: tuple[float, float] = (0.0, 0.0)
    field_shape: tuple[int, int] = (0, 0)
    confocal: bool = False
    lasers: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    laser: int | None = None

    @property
    def grid(self) -> VolumeGrid:
        """The volume's grid."""
        return VolumeGrid(self.x, self.y, self.z)

    def modelled(self) -> dict:
        """What was modelled: the voxel grid (x, y, z ranges in metres and counts), the
        propagation spacing and how it was chosen, the field's samples, the frequency count,
        the FFT frame and the planes."""
        def extent(axis):
            return [float(axis[0]), float(axis[-1])] if len(axis) else [None, None]

        return {
            "x_range": extent(self.x), "y_range": extent(self.y), "z_range": extent(self.z),
            "voxels": [len(self.z), len(self.y), len(self.x)], "planes": len(self.z),
            "spacing_m": [float(v) for v in self.spacing], "sampling": self.sampling,
            "field_shape": [int(v) for v in self.field_shape],
            "frequencies": len(self.frequencies), "fft_shape": [int(v) for v in self.fft_shape],
            "frequency_mode": self.frequency_mode,
        }

    def modelled_line(self) -> str:
        """:meth:`modelled` on one line, for the command line."""
        m = self.modelled()
        (x0, x1), (y0, y1), (z0, z1) = m["x_range"], m["y_range"], m["z_range"]
        dy, dx = m["spacing_m"]
        spacing = f"{dx * 1e3:.4g} mm" if abs(dx - dy) <= 1e-12 * max(dx, dy) else \
            f"{dx * 1e3:.4g}x{dy * 1e3:.4g} mm"
        return (f"modelled: x {x0:.4g}..{x1:.4g} m ({len(self.x)}), y {y0:.4g}..{y1:.4g} m "
                f"({len(self.y)}), z {z0:.4g}..{z1:.4g} m ({len(self.z)} planes); spacing "
                f"{spacing} ({m['sampling']}, field {m['field_shape'][1]}x{m['field_shape'][0]}); "
                f"{m['frequencies']} frequenc{'y' if m['frequencies'] == 1 else 'ies'}"
                + (f" ({self.frequency_mode}, period {1.0 / self.frequency_step:.3g} m); "
                   if self.frequency_step else "; ")
                + f"FFT frame {m['fft_shape'][1]}x{m['fft_shape'][0]}")

    def summary(self) -> dict:
        """Everything but the arrays, as plain JSON-ready values (:meth:`modelled` included)."""
        field = self.field_shape if self.field_shape[0] else (len(self.y), len(self.x))
        return self.modelled() | {
            "lens": self.lens.name, "lens_label": self.lens.label, "bits": self.lens.bits,
            "window": None if self.lens.name != "trimmed" else int(
                self.lens.window_for((2 * field[0] - 1, 2 * field[1] - 1))[0]),
            "packed": self.lens.packed, "storage": self.storage, "backend": self.backend,
            "device": self.device, "wavelength_m": float(self.wavelength_m),
            "cycles": float(self.cycles), "frequencies": len(self.frequencies),
            "frequency_mode": self.frequency_mode,
            "frequency_step_per_m": float(self.frequency_step),
            "pulse_period_m": float(1.0 / self.frequency_step) if self.frequency_step else None,
            "summed_bins": [int(k) for k in self.summed_bins],
            "depth_source": self.depth_source,
            "z_range_m": [float(np.min(self.z)), float(np.max(self.z))],
            "shape": list(self.volume.shape), "timings_s": dict(self.timings),
            "bank_bytes": int(self.bank_bytes), "planned_bytes": int(self.planned_bytes),
            "allocated_bytes": int(self.allocated_bytes),
            "fft_shape": list(self.fft_shape), "batch": int(self.batch),
            "group": int(self.group), "fft": self.fft, "confocal": bool(self.confocal),
            "lasers": int(len(self.lasers)),
            "laser": None if self.laser is None else int(self.laser),
        }


def default_wavelength_delta(capture) -> float:
    """The default phasor-field wavelength in units of Δ: 4 (the paper's), 8 for a confocal
    capture (its kernels then work at λ/2 = 4Δ)."""
    return 8.0 if getattr(capture, "confocal", False) else 4.0


def resolve_wavelength(capture: Capture, wavelength_m: float | None,
                       wavelength_delta: float | None) -> float:
    """λ in metres (the phasor field's wavelength) from ``wavelength_m`` (metres) or
    ``wavelength_delta`` (units of the wall spacing Δ; default 4, confocal 8)."""
    if wavelength_m is not None and wavelength_delta is not None:
        raise OptionError("give the wavelength in metres or in units of Δ, not both")
    if wavelength_m is not None:
        return float(wavelength_m)
    factor = (default_wavelength_delta(capture) if wavelength_delta is None
              else float(wavelength_delta))
    if not (np.isfinite(factor) and factor > 0):
        raise OptionError(f"wavelength in units of Δ must be > 0, got {wavelength_delta}")
    return factor * capture.delta


@dataclass
class Setup:
    """What a reconstruction models, decided before any work: the lens, the frequencies, the
    voxel grid, the backend and the plane geometry (its FFT frame). :func:`plan_reconstruction`
    and :func:`reconstruct` share it."""

    capture: Capture
    lens: Lens
    storage: str
    frequencies: pf.Frequencies
    grid: VolumeGrid
    engine: object
    geometry: object
    sampling: object = None
    laser: int | None = None

    def plan(self, budget=None, lens: Lens | None = None, storage: str | None = None):
        """The backend's plan within ``budget`` (bytes or text like ``"64MB"``; None: the
        device's limits), for this setup's or another ``lens`` / ``storage``."""
        budget = None if budget is None else parse_size(budget)
        return self.engine.plan(self.capture, lens or self.lens, storage or self.storage,
                                self.geometry, self.frequencies, self.grid, budget)


def setup(capture: Capture, lens: str | Lens = "bzp", *, bits: int | None = None,
          window: int | None = None, packed: bool | None = None, storage: str = "fly",
          backend: str = "opencl", device=None, wavelength_m: float | None = None,
          wavelength_delta: float | None = None, cycles: float = 0.0, frequencies: str = "volume",
          depths=None, z_min: float | None = None, z_max: float | None = None,
          planes: int | None = None, z_auto: bool = False, x_range=None, y_range=None,
          sampling="native", fft: str | None = None, laser: int | None = None) -> Setup:
    """Check the options of :func:`reconstruct` (same arguments) and decide what it models;
    warns (:class:`ZpnlosWarning`) where the lens is known to fail."""
    capture = choose_laser(capture, laser)
    if isinstance(lens, Lens):
        if (bits, window, packed) != (None, None, None):
            raise OptionError("give bits, window and packing in the Lens, not beside it")
    else:
        lens = Lens(str(lens).lower(), bits=bits, window=window, packed=packed)
    check_storage(storage, lens)
    check_backend(backend)
    pf.check_frequency_mode(frequencies)
    lam = resolve_wavelength(capture, wavelength_m, wavelength_delta)
    pf.check_wavelength(capture, lam)
    if depths is None:
        depths = depth_planes(capture, z_min, z_max, planes, z_auto=bool(z_auto))
    elif z_auto:
        raise OptionError("give depths or z_auto, not both")
    depths = check_depths(depths)
    x_range, y_range = check_range(x_range, "x_range"), check_range(y_range, "y_range")
    lattice = choose_sampling(capture, lens, pf.highest_frequency(capture, lam, cycles), depths,
                              sampling, lateral_extent(capture, x_range, y_range))
    start, shape = voxel_lattice(lattice, x_range, y_range)
    grid = volume_grid(capture, depths, lattice, start, shape)
    freqs = pf.pulse_frequencies(capture, lam, cycles, grid, frequencies)
    for message in limits.reconstruction_warnings(capture, lens, freqs, grid.z, lattice.spacing):
        warnings.warn(message, ZpnlosWarning, stacklevel=3)  # each distinct sentence once
    engine = open_backend(backend, device, fft)
    geometry = plane_geometry(lattice.shape, lattice.spacing, frame_size(engine, storage), shape,
                              start, capture.shape)
    return Setup(capture, lens, storage, freqs, grid, engine, geometry, lattice, laser)


def choose_laser(capture, laser: int | None):
    """The capture to reconstruct: laser ``laser`` of a multi-laser capture (None: all of
    them, combined; a one-laser MultiLaserCapture is its laser), or ``capture`` itself
    (``laser`` 0 or None for a single-laser capture; None for a confocal one)."""
    if isinstance(capture, MultiLaserCapture):
        if laser is not None:
            return capture.laser_capture(laser)
        return capture.first if len(capture) == 1 else capture
    if not isinstance(capture, Capture):
        raise OptionError(f"cannot reconstruct a {type(capture).__name__}; give a Capture or a "
                          "MultiLaserCapture")
    if laser is not None:
        if capture.confocal:
            raise OptionError("a confocal capture has no separate lasers; leave the laser "
                              "option out")
        if laser != 0:
            raise OptionError(f"laser {laser} does not exist; this capture has one laser "
                              "(laser 0)")
    return capture


def frame_size(engine, storage: str):
    """The FFT frame sizes of a reconstruction: the backend's fast sizes, except for ``asm``,
    whose band-limited transfer function depends on the frame it is sampled on: there the NumPy
    and reikna paths take the same frame (the smallest power of two ≥ N + M − 1), so they agree;
    ``fft="vkfft"`` keeps its own fast (2·3·5-smooth) frame, which is the same power of two
    wherever that is the smallest smooth size (every 2^k-point wall with M = N) and otherwise
    differs from the others' ``asm`` by the band limit's sampling (tested)."""
    if storage == "asm" and getattr(engine, "fft", "reikna") != "vkfft":
        return next_power_of_two
    return engine.fast_fft_size


def reconstruct(capture: Capture, lens: str | Lens = "bzp", *, bits: int | None = None,
                window: int | None = None, packed: bool | None = None, storage: str = "fly",
                backend: str = "opencl", device=None, wavelength_m: float | None = None,
                wavelength_delta: float | None = None, cycles: float = 0.0,
                frequencies: str = "volume", depths=None, z_min: float | None = None,
                z_max: float | None = None, planes: int | None = None, z_auto: bool = False,
                x_range=None, y_range=None, sampling="native", laser: int | None = None,
                memory_budget: int | str | None = None, out=None,
                progress=None, fft: str | None = None) -> Reconstruction:
    """Reconstruct a hidden scene from a capture.

    Args:
        capture: the transient capture: a :class:`~zpnlos_cl.captures.Capture` (one laser
            point, or confocal) or a :class:`~zpnlos_cl.captures.MultiLaserCapture`.
        lens: lens name (``rsd``, ``trimmed``, ``fzp``, ``bzp``, ``szp``, ``pzp``) or a Lens.
        bits: bits of the phase zone plate (``pzp`` only), 1 to 8 (default 2).
        window: trimmed RSD window side in samples, odd (``trimmed`` only; default
            memory-matched to the int8 bZP bank).
        packed: store quantised lenses at their bit depth (True, default) or one byte per value
            (quantised lenses only).
        storage: kernel storage, ``fly``, ``spatial`` or ``spectral``; or ``asm`` (RSD only:
            its band-limited angular spectrum, one FFT per plane instead of two).
        backend: ``opencl`` (default) or ``numpy`` (the float64 reference).
        device: OpenCL device spec (``"0:1"``, a name part) or a :class:`~zpnlos_cl.device.Device`.
        fft: the OpenCL backend's FFT library, ``reikna`` (default, the reference) or ``vkfft``
            (pyvkfft, an optional extra; refused in one line where it is missing or fails its
            self-check on the device); the NumPy backend takes none.
        wavelength_m: λ in metres; or ``wavelength_delta``: λ in units of Δ (default 4Δ; 8Δ
            for a confocal capture, whose lenses work at λ/2).
        cycles: 0 for a single frequency, else the virtual pulse's length in periods.
        frequencies: a pulse's frequencies: ``volume`` (default: the step sized to the paths the
            requested voxels can receive, only the bins of H on those paths summed; see
            :func:`~zpnlos_cl.phasor_field.volume_pulse`) or ``window`` (the DFT bins of the
            capture's whole time window). No effect on a single frequency.
        depths: explicit plane depths (m); else ``z_min``, ``z_max``, ``planes`` (defaults: the
            depths the capture holds signal for, spaced by Δ).
        z_auto: unset ends of the depth range from the range of the capture's hidden-scene
            light (after the first bounce, above the noise floor, with a margin of 2Δ; see
            :func:`~zpnlos_cl.volumes.signal_depth_range`) instead of the window's reach.
        x_range, y_range: ``(A, B)`` metres: the voxels' extent along x / y, snapped to the
            propagation lattice (the lattice points nearest A and B and those between); it may
            be smaller than the wall, offset from it or reach beyond it. Default: the wall.
        sampling: the propagation lattice: ``native`` (the capture's, default), ``auto`` (the
            coarsest that the band, 1/(2 f_max), and the lens allow; see
            :mod:`zpnlos_cl.sampling`) or a spacing in metres. The field is resampled
            band-limited; the voxels follow the lattice.
        laser: reconstruct laser K (0-based) of a multi-laser capture alone; None (default)
            combines every laser coherently (one propagation per laser).
        memory_budget: device memory the reconstruction may hold at once (bytes, or text such as
            ``"64MB"``, ``"1.5GiB"``; host work memory for the NumPy backend); None: the
            device's own limits. Every buffer counts, the FFT library's temporaries included;
            a budget no plan meets is refused before any work, naming the smallest that would.
        out: where the volume's planes go as their batches finish: an array or HDF5 dataset of
            the volume's shape (default: a new host array). ``Reconstruction.volume`` is it.
        progress: optional callable receiving the number of planes finished at each step.
    """
    start = time.perf_counter()
    chosen = setup(capture, lens, bits=bits, window=window, packed=packed, storage=storage,
                   backend=backend, device=device, wavelength_m=wavelength_m,
                   wavelength_delta=wavelength_delta, cycles=cycles, frequencies=frequencies,
                   depths=depths, z_min=z_min, z_max=z_max, planes=planes, z_auto=z_auto,
                   x_range=x_range, y_range=y_range, sampling=sampling, fft=fft, laser=laser)
    grid, freqs, engine = chosen.grid, chosen.frequencies, chosen.engine
    plan = chosen.plan(memory_budget)
    if out is not None and tuple(getattr(out, "shape", ())) != grid.shape:
        raise OptionError(f"the output array has shape {getattr(out, 'shape', None)} but the "
                          f"volume is {grid.shape}; give an array of the volume's shape")
    propagator = engine.propagator(plan)
    t0 = time.perf_counter()
    fields = engine.phasor_field(chosen.capture, freqs, plan)
    phasor_s = time.perf_counter() - t0
    propagator.generate()
    volume = propagator.propagate(fields, progress=progress, out=out)
    report = propagator.report
    timings = {"compile": report.compile_s, "phasor_field": phasor_s,
               "generation": report.generation_s, "propagation": report.propagation_s,
               "total": time.perf_counter() - start}
    points = laser_points(chosen.capture)
    return Reconstruction(
        volume=volume, x=grid.x, y=grid.y, z=grid.z, lens=chosen.lens, storage=storage,
        backend=backend, device=engine.device_name, wavelength_m=freqs.wavelength_m,
        cycles=float(cycles), frequencies=freqs.values, frequency_mode=freqs.mode,
        frequency_step=freqs.step,
        summed_bins=freqs.bins if freqs.bins is not None else (0, capture.n_bins),
        depth_source=depth_source(depths, z_min, z_max, z_auto), timings=timings,
        bank_bytes=report.bank_bytes, planned_bytes=report.planned_bytes,
        allocated_bytes=report.allocated_bytes, fft_shape=report.fft_shape, batch=report.batch,
        group=plan.group, fft=engine.fft, sampling=chosen.sampling.mode,
        spacing=chosen.geometry.spacing, field_shape=chosen.geometry.wall_shape,
        confocal=bool(getattr(chosen.capture, "confocal", False)),
        lasers=np.zeros((0, 3)) if points is None else points, laser=laser)
