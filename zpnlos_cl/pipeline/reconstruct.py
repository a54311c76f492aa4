"""One call from a capture to a reconstructed volume: ``reconstruct(capture, lens="bzp", ...)``,
a :class:`~zpnlos_cl.pipeline.reconstructor.Reconstructor` used once.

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

For many captures of one geometry, build the Reconstructor once instead: its set-up (compiling,
the bank) is then paid once, not per capture.
"""

from __future__ import annotations

import time

from ..capture.lazy import hold_bins
from ..physics.lenses import Lens
from .reconstructor import Reconstructor
from .result import Reconstruction
from .setup import build_options, setup

HOLD_BYTES = 1 << 30  # H read into memory once, when the signal decides the depths, up to this


def reconstruct(capture, lens: str | Lens = "bzp", *, device=None, out=None, progress=None,
                **options) -> Reconstruction:
    """Reconstruct a hidden scene from a capture.

    Args:
        capture: the transient capture: a :class:`~zpnlos_cl.capture.model.Capture` (one laser
            point, or confocal) or a :class:`~zpnlos_cl.capture.model.MultiLaserCapture`.
        lens: lens name (``rsd``, ``trimmed``, ``fzp``, ``bzp``, ``szp``, ``pzp``) or a Lens.
        device: OpenCL device spec (``"0:1"``, a name part) or a
            :class:`~zpnlos_cl.backends.opencl.device.Device`.
        out: where the volume's planes go as their batches finish: an array or HDF5 dataset of
            the volume's shape (default: a new host array). ``Reconstruction.volume`` is it.
        progress: optional callable receiving the number of planes finished at each step.
        options: the reconstruction options (:class:`~zpnlos_cl.pipeline.options.Options`; or
            ``options=Options(...)`` itself):

            * ``bits`` (``pzp``: 1 to 8, default 2), ``window`` (``trimmed``: odd samples,
              default memory-matched to the int8 bZP bank), ``packed`` (quantised lenses: bit
              depth, True, or one byte per value);
            * ``storage``: ``fly``, ``spatial``, ``spectral``, or ``asm`` (RSD only: its
              band-limited angular spectrum, one FFT per plane instead of two);
            * ``backend``: ``opencl`` (default) or ``numpy`` (the float64 reference); ``fft``:
              the OpenCL backend's FFT library, ``reikna`` (default) or ``vkfft`` (refused in
              one line where it is missing or fails its self-check on the device);
            * ``wavelength_m`` (metres) or ``wavelength_delta`` (units of Δ; default 4Δ, 8Δ for
              a confocal capture, whose lenses work at λ/2); ``cycles``: 0 for a single
              frequency (the paper's), else the virtual pulse's length in periods; unset, a
              4-period pulse for more than one plane, a single frequency for one
              (:func:`~zpnlos_cl.pipeline.choices.choose_pulse`); ``frequencies``: a pulse's
              ``volume`` (default: the step sized to the paths the voxels can receive, only
              those bins of H summed; :func:`~zpnlos_cl.physics.phasor_field.volume_pulse`) or
              ``window`` (the DFT bins of the capture's whole time window);
            * ``depths`` (metres), or ``z_min``, ``z_max``, ``planes``: unset ends from the
              depths the capture holds signal for (the near end from its first return), spaced
              by Δ; ``z_auto``: both unset ends from the range of its hidden-scene light
              (:func:`~zpnlos_cl.capture.signal.signal_depth_range`);
            * the clean-up (:mod:`zpnlos_cl.capture.cleanup`): ``t_range`` ``(A, B)`` metres
              of path, the bins kept; ``first_bounce``: ``auto`` (default: the wall's own
              return gated out where the capture holds one, else kept, the modelled line
              saying which), ``remove`` or ``keep``; ``subtract_background``;
            * ``x_range``, ``y_range``: ``(A, B)`` metres, the voxels' extent, snapped to the
              propagation lattice (smaller than the wall, offset or beyond it);
            * ``sampling``: ``native`` (the capture's lattice, default), ``auto`` (the coarsest
              the band, 1/(2 f_max), and the lens allow; :mod:`zpnlos_cl.physics.sampling`) or
              a spacing in metres; the field is resampled band-limited, the voxels follow;
            * ``laser``: laser K (0-based) of a multi-laser capture alone; None (default)
              combines every laser coherently (one propagation per laser);
            * ``pulse_sum``: where a pulse's frequencies are summed: ``auto`` (default: on the
              spectra, before one inverse FFT per plane, for a confocal capture, where that is
              exact; after one inverse FFT per frequency for a laser point, whose illumination
              phase varies over each plane; :mod:`zpnlos_cl.physics.pulse_sum`) or
              ``per-frequency`` (the reference); a value other than ``auto`` is refused for a
              single frequency;
            * ``memory_budget``: device memory to hold at most (bytes, or text such as
              ``"64MB"``, ``"1.5GiB"``; host work memory for NumPy); every buffer counts, FFT
              temporaries included; a budget no plan meets is refused before any work, naming
              the smallest that would.
    """
    start = time.perf_counter()
    chosen = build_options(lens, options.pop("options", None), options)
    capture = hold_once(capture, chosen)
    reconstructor = Reconstructor.from_setup(setup(capture, options=chosen, device=device),
                                             started=start)
    try:
        return reconstructor(capture, out=out, progress=progress)
    finally:
        reconstructor.close()


def hold_once(capture, options):
    """``capture`` with H read into memory first when the depths come from its signal (one
    pass over H) and then its phasor field (another), H lives in a file and fits HOLD_BYTES:
    the file is then read once. Otherwise ``capture`` as it is."""
    from_signal = options.depths is None and (options.z_min is None or options.z_auto)
    return hold_bins(capture, None, HOLD_BYTES) if from_signal else capture
