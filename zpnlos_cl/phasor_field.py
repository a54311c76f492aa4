"""The phasor field: the capture's histograms transformed to the frequencies that image the scene.

Single frequency (the paper's setting): P(x_s) = Σ_k H[k, x_s] · exp(−2πi t_k / λ).

Virtual pulse (``cycles`` > 0): a Gaussian-windowed carrier of central wavelength λ_c and
``cycles`` periods, σ = cycles · λ_c / 6 (metres). Its spectrum weight is
W(f) = exp(−σ² (2π (f − 1/λ_c))² / 2); the frequencies used are those of the capture's time DFT,
f_j = j / (T · delta_t), within ±3 standard deviations 1/(2πσ) of 1/λ_c.

When the capture's ``t`` includes the device paths, the per-sensor phase exp(+2πi f d_s) removes
them. Frequencies are in cycles per metre of optical path.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .captures import Capture, bin_ranges
from .errors import CaptureError, OptionError

CHUNK_BYTES = 64 * 2**20  # histogram bytes read (and sent to the device) per step


@dataclass(frozen=True)
class Frequencies:
    """The frequencies of a reconstruction and their weights.

    Attributes:
        values: frequencies f, cycles per metre, shape (F,).
        weights: virtual-pulse weights W(f) (all 1 for a single frequency), shape (F,).
        wavelength: the (central) wavelength λ, metres.
        cycles: pulse length in periods; 0 for a single frequency.
    """

    values: np.ndarray
    weights: np.ndarray
    wavelength: float
    cycles: float = 0.0

    @property
    def is_pulse(self) -> bool:
        """True for a virtual pulse (several frequencies summed after propagation)."""
        return self.cycles > 0

    def __len__(self) -> int:
        return len(self.values)


def check_wavelength(capture: Capture, wavelength: float) -> None:
    """Raise OptionError when λ is below the wall's sampling limit 2Δ or the time sampling 2·delta_t."""
    if not (np.isfinite(wavelength) and wavelength > 0):
        raise OptionError(f"wavelength must be a positive number of metres, got {wavelength}")
    limit = 2.0 * capture.delta
    if wavelength < limit * (1 - 1e-9):
        raise OptionError(
            f"wavelength {wavelength:.4g} m is below the wall's sampling limit 2Δ = {limit:.4g} m; "
            "use a wavelength of at least 2Δ (default 4Δ)")
    if wavelength < 2.0 * capture.delta_t * (1 - 1e-9):
        raise CaptureError(
            f"the capture's bins (delta_t = {capture.delta_t:.4g} m) are too wide for wavelength "
            f"{wavelength:.4g} m; it needs delta_t <= λ/2 (more time bins)")
    if capture.n_bins * capture.delta_t < wavelength:
        raise CaptureError(
            f"the capture's time window ({capture.n_bins} bins, {capture.n_bins * capture.delta_t:.4g} m)"
            f" is shorter than one wavelength ({wavelength:.4g} m); it needs more time bins")


def single_frequency(capture: Capture, wavelength: float) -> Frequencies:
    """The single frequency f = 1/λ (paper's setting); λ in metres."""
    check_wavelength(capture, wavelength)
    return Frequencies(np.array([1.0 / wavelength]), np.ones(1), float(wavelength), 0.0)


def virtual_pulse(capture: Capture, wavelength: float, cycles: float) -> Frequencies:
    """The DFT frequencies and weights of a Gaussian pulse of central λ (m) and ``cycles`` periods."""
    if not (np.isfinite(cycles) and cycles > 0):
        raise OptionError(f"cycles must be a positive number of periods, got {cycles}")
    check_wavelength(capture, wavelength)
    sigma = cycles * wavelength / 6.0
    centre = 1.0 / wavelength
    spread = 1.0 / (2.0 * np.pi * sigma)
    step = 1.0 / (capture.n_bins * capture.delta_t)
    lo = max(1, int(np.ceil((centre - 3 * spread) / step)))
    hi = int(np.floor((centre + 3 * spread) / step))
    nyquist = 0.5 / capture.delta_t
    values = np.arange(lo, hi + 1) * step
    values = values[values < nyquist]
    if len(values) == 0:
        raise CaptureError(
            f"the capture's time window ({capture.n_bins} bins) holds no DFT frequency of a "
            f"{cycles:g}-cycle pulse at {wavelength:.4g} m; it needs more time bins or more cycles")
    weights = np.exp(-(sigma * 2 * np.pi * (values - centre)) ** 2 / 2)
    return Frequencies(values, weights, float(wavelength), float(cycles))


def dft_table(capture: Capture, frequencies: Frequencies) -> np.ndarray:
    """exp(−2πi f t_k) for every frequency and bin, complex128, shape (F, T)."""
    turns = np.mod(np.outer(frequencies.values, capture.times()), 1.0)
    return np.exp(-2j * np.pi * turns)


def sensor_phase(capture: Capture, frequencies: Frequencies) -> np.ndarray | None:
    """exp(+2πi f d_s) removing the device paths d_s, shape (F, Ny, Nx), or None when not needed."""
    if not capture.t_accounts_first_and_last_bounces:
        return None
    paths = capture.bounce_paths()
    return np.exp(2j * np.pi * np.mod(frequencies.values[:, None, None] * paths[None], 1.0))


def time_chunks(capture: Capture):
    """Bin ranges ``(k0, k1)`` holding about CHUNK_BYTES of float32 histograms each."""
    ny, nx = capture.shape
    return bin_ranges(capture.n_bins, 4 * ny * nx, CHUNK_BYTES)


def read_bins(capture: Capture, k0: int, k1: int) -> np.ndarray:
    """Histograms of bins k0..k1−1 as C-contiguous float32 (T_chunk, Ny·Nx); checks for NaN/inf."""
    block = np.ascontiguousarray(np.asarray(capture.H[k0:k1], dtype=np.float32))
    if not np.all(np.isfinite(block)):
        raise CaptureError(
            f"H holds NaN or inf values (bins {k0} to {k1 - 1}); clean the capture before "
            "reconstructing")
    return block.reshape(k1 - k0, -1)


def phasor_field_numpy(capture: Capture, frequencies: Frequencies) -> np.ndarray:
    """The phasor field of every frequency, complex128, shape (F, Ny, Nx) (reference path)."""
    table = dft_table(capture, frequencies)
    field = np.zeros((len(frequencies), capture.shape[0] * capture.shape[1]), np.complex128)
    for k0, k1 in time_chunks(capture):
        field += table[:, k0:k1] @ read_bins(capture, k0, k1).astype(np.float64)
    field = field.reshape((len(frequencies),) + capture.shape)
    shift = sensor_phase(capture, frequencies)
    return field if shift is None else field * shift


def phasor_field_opencl(device, capture: Capture, frequencies: Frequencies):
    """The phasor field on the device, complex64 device array of shape (F, Ny, Nx).

    The histograms go to the device in chunks of about CHUNK_BYTES, so H is read once and never
    held whole on the device.
    """
    program = device.program("phasor_field")
    n_freqs, n_sensors = len(frequencies), capture.shape[0] * capture.shape[1]
    table = device.to_device(dft_table(capture, frequencies).astype(np.complex64))
    field = device.to_device(np.zeros((n_freqs,) + capture.shape, np.complex64))
    for k0, k1 in time_chunks(capture):
        block = device.to_device(read_bins(capture, k0, k1))
        device.run(program.accumulate_phasor, n_freqs * n_sensors, field.data, block.data,
                   table.data, np.int32(k0), np.int32(k1 - k0), np.int32(capture.n_bins),
                   np.int32(n_sensors), np.int32(n_freqs))
        device.queue.finish()
        del block
    shift = sensor_phase(capture, frequencies)
    if shift is not None:
        shift_dev = device.to_device(shift.astype(np.complex64))
        device.run(program.apply_sensor_phase, field.size, field.data, shift_dev.data,
                   np.int32(field.size))
    return field
