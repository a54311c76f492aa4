"""One call from a capture to a reconstructed volume: ``reconstruct(capture, lens="bzp", ...)``.

Data flows one way: capture -> phasor field -> propagation with a lens -> volume. The result
holds the volume, its axes, the timings, the memory figures and the device that ran it.

Three kinds of capture are reconstructed (:mod:`zpnlos_cl.physics.phasor_field` derives the physics):

* one laser point: the lenses at λ, a pulse's illumination phase per voxel;
* confocal (``Capture(confocal=True)``): every path is travelled twice, so the lenses work at
  λ/2 (zone number, plane carrier, the 2Δ limit: λ ≥ 4Δ) with no illumination term; the user's
  λ stays the phasor field's wavelength and defaults to 8Δ (kernels at λ/2 = 4Δ, the paper's
  sampling);
* several lasers (:class:`~zpnlos_cl.capture.model.MultiLaserCapture`): ``laser=K`` reconstructs
  laser K alone; by default every laser's fields are propagated (one propagation per laser: L
  times the FFTs of one) and summed coherently, each with its own illumination phase
  exp(+2πi f |x_l − x_v|), before the magnitude, so the virtual illumination focuses on every
  voxel. The sum is a complex accumulator of one batch of planes.
"""

from __future__ import annotations

import time

import numpy as np

from ..capture.model import Capture, laser_points
from ..errors import OptionError
from ..physics.lenses import Lens
from ..volume.depths import depth_source
from .result import Reconstruction
from .setup import setup


def reconstruct(capture: Capture, lens: str | Lens = "bzp", *, bits: int | None = None,
                window: int | None = None, packed: bool | None = None, storage: str = "fly",
                backend: str = "opencl", device=None, wavelength_m: float | None = None,
                wavelength_delta: float | None = None, cycles: float = 0.0,
                frequencies: str = "volume", depths=None, z_min: float | None = None,
                z_max: float | None = None, planes: int | None = None, z_auto: bool = False,
                x_range=None, y_range=None, sampling="native", laser: int | None = None,
                memory_budget: int | str | None = None, out=None,
                progress=None, fft: str | None = None,
                pulse_sum: str | None = None) -> Reconstruction:
    """Reconstruct a hidden scene from a capture.

    Args:
        capture: the transient capture: a :class:`~zpnlos_cl.capture.model.Capture` (one laser
            point, or confocal) or a :class:`~zpnlos_cl.capture.model.MultiLaserCapture`.
        lens: lens name (``rsd``, ``trimmed``, ``fzp``, ``bzp``, ``szp``, ``pzp``) or a Lens.
        bits: bits of the phase zone plate (``pzp`` only), 1 to 8 (default 2).
        window: trimmed RSD window side in samples, odd (``trimmed`` only; default
            memory-matched to the int8 bZP bank).
        packed: store quantised lenses at their bit depth (True, default) or one byte per value
            (quantised lenses only).
        storage: kernel storage, ``fly``, ``spatial`` or ``spectral``; or ``asm`` (RSD only:
            its band-limited angular spectrum, one FFT per plane instead of two).
        backend: ``opencl`` (default) or ``numpy`` (the float64 reference).
        device: OpenCL device spec (``"0:1"``, a name part) or a :class:`~zpnlos_cl.backends.opencl.device.Device`.
        fft: the OpenCL backend's FFT library, ``reikna`` (default, the reference) or ``vkfft``
            (pyvkfft, an optional extra; refused in one line where it is missing or fails its
            self-check on the device); the NumPy backend takes none.
        wavelength_m: λ in metres; or ``wavelength_delta``: λ in units of Δ (default 4Δ; 8Δ
            for a confocal capture, whose lenses work at λ/2).
        cycles: 0 for a single frequency, else the virtual pulse's length in periods.
        frequencies: a pulse's frequencies: ``volume`` (default: the step sized to the paths the
            requested voxels can receive, only the bins of H on those paths summed; see
            :func:`~zpnlos_cl.physics.phasor_field.volume_pulse`) or ``window`` (the DFT bins of the
            capture's whole time window). No effect on a single frequency.
        depths: explicit plane depths (m); else ``z_min``, ``z_max``, ``planes`` (defaults: the
            depths the capture holds signal for, spaced by Δ).
        z_auto: unset ends of the depth range from the range of the capture's hidden-scene
            light (after the first bounce, above the noise floor, with a margin of 2Δ; see
            :func:`~zpnlos_cl.capture.signal.signal_depth_range`) instead of the window's reach.
        x_range, y_range: ``(A, B)`` metres: the voxels' extent along x / y, snapped to the
            propagation lattice (the lattice points nearest A and B and those between); it may
            be smaller than the wall, offset from it or reach beyond it. Default: the wall.
        sampling: the propagation lattice: ``native`` (the capture's, default), ``auto`` (the
            coarsest that the band, 1/(2 f_max), and the lens allow; see
            :mod:`zpnlos_cl.physics.sampling`) or a spacing in metres. The field is resampled
            band-limited; the voxels follow the lattice.
        laser: reconstruct laser K (0-based) of a multi-laser capture alone; None (default)
            combines every laser coherently (one propagation per laser).
        pulse_sum: where a pulse's frequencies are summed: ``auto`` (None, the default: on the
            spectra, before one inverse FFT per plane, for a confocal capture, where that is
            exact; after one inverse FFT per frequency for a laser point, whose illumination
            phase varies over each plane; :mod:`zpnlos_cl.physics.pulse_sum`) or
            ``per-frequency`` (the reference). Refused for a single frequency.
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
                   x_range=x_range, y_range=y_range, sampling=sampling, fft=fft, laser=laser,
                   pulse_sum=pulse_sum)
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
        pulse_sum=chosen.pulse_sum, inverse_ffts=report.inverse_ffts,
        spacing=chosen.geometry.spacing, field_shape=chosen.geometry.wall_shape,
        confocal=bool(getattr(chosen.capture, "confocal", False)),
        lasers=np.zeros((0, 3)) if points is None else points, laser=laser)
