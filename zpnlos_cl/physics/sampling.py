"""The lattice a reconstruction propagates on: the capture's own (``native``), or one sized to the
wavelength (``auto``, or a spacing in metres), and the exact resampling of the field onto it.

A phasor field at frequency f holds no spatial frequency above f on the wall (a wave of
wavelength λ crosses the wall at most once per λ), so it is fully described on a lattice of
spacing 1/(2 f_max): λ/2 for a single frequency, half the shortest wavelength of a pulse's band.
At the paper's λ = 4Δ that is 2Δ: a quarter of the samples and half the FFT frame per axis.

* **The new lattice** covers the same wall: N' = ceil(N·Δ / s) samples of spacing Δ' = N·Δ / N'
  ≤ s per axis (so the wall's periodic extent N·Δ is kept and Δ' need not divide Δ), the first
  at the wall's first sample. The voxels follow it.
* **Resampling** is band-limited, in the Fourier domain: the wall field's DFT (N samples) is
  cropped (or zero-padded) to N' frequencies and transformed back; the bin at the smaller
  length's Nyquist frequency, where there is one, is split evenly between ±N'/2. No sample is
  dropped: every coarse value is the ideal low-pass of the whole field. The values are scaled by
  the cell area ratio (Δ·Δ)/(Δ'·Δ') so that the convolution sum over the coarser wall keeps the
  volume's scale. The DFT treats the wall as periodic, so the field near one edge leaks (by the
  band-limited interpolant's ringing) into the other: measured in the benchmark as the RMSE
  against the native reconstruction.
* **Quantised lenses** (bZP, FZP, phase zone plates) carry harmonics of n·f (n = 3 for bZP,
  FZP and 1–2-bit PZPs): on a lattice of spacing s harmonic n aliases wherever
  n·sinθ > λ/(2s) (:mod:`zpnlos_cl.physics.limits`). ``auto`` picks for them the coarsest lattice on
  which their first harmonic does not alias anywhere in the reconstruction (sinθ up to its
  largest value between a wall sample and a voxel); where that is not coarser than the capture's,
  it stays native (the paper's geometry: always native). A trimmed RSD's window is counted in
  samples of the capture's lattice, so ``auto`` keeps it native too.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import OptionError
from . import limits
from .lenses import Lens

SAMPLINGS = ("native", "auto")


@dataclass(frozen=True)
class Sampling:
    """The propagation lattice of one reconstruction.

    Attributes:
        mode: ``native``, ``auto`` or ``spacing`` (given in metres).
        shape: ``(Ny', Nx')`` field samples.
        spacing: ``(Δy', Δx')``, metres.
        origin: ``(y0, x0)``: the first sample, metres (the capture's first wall sample).
    """

    mode: str
    shape: tuple[int, int]
    spacing: tuple[float, float]
    origin: tuple[float, float]


def parse_sampling(value) -> str | float:
    """``native``, ``auto`` or a spacing in metres (a number or its text) from a user value."""
    if value is None:
        return "native"
    if isinstance(value, str) and value.strip().lower() in SAMPLINGS:
        return value.strip().lower()
    try:
        spacing = float(value)
    except (TypeError, ValueError):
        raise OptionError(f"sampling must be 'native', 'auto' or a spacing in metres, got "
                          f"{value!r}") from None
    if not (math.isfinite(spacing) and spacing > 0):
        raise OptionError(f"a sampling spacing must be a positive number of metres, got {value!r}")
    return spacing


def lattice(capture, target: float | None, mode: str) -> Sampling:
    """The lattice of spacing at most ``target`` metres (None: the capture's) over the capture's
    wall: N' = ceil(N·Δ / target) samples per axis (at least 1), spacing N·Δ / N'."""
    shape: list[int] = []
    spacing: list[float] = []
    for n, delta in zip(capture.shape, capture.spacing):
        if target is None or n == 1:
            shape.append(int(n))
            spacing.append(float(delta))
            continue
        count = max(1, int(math.ceil(n * delta / target * (1 - 1e-9))))
        shape.append(count)
        spacing.append(float(n * delta / count))
    origin = (float(capture.sensor_y[0]), float(capture.sensor_x[0]))
    return Sampling(mode, (shape[0], shape[1]), (spacing[0], spacing[1]), origin)


def lateral_extent(capture, x_range=None, y_range=None) -> float:
    """The largest lateral offset (m) between a wall sample and a voxel of the ranges (metres;
    None: the wall's extent)."""
    span = []
    for axis, rng in ((capture.sensor_x, x_range), (capture.sensor_y, y_range)):
        if rng is None:
            lo, hi = float(axis[0]), float(axis[-1])
        else:
            lo, hi = float(min(rng)), float(max(rng))
        span.append(max(hi - float(axis[0]), float(axis[-1]) - lo, 0.0))
    return float(np.hypot(span[0], span[1]))


def largest_sine(capture, depths, extent: float | None = None) -> float:
    """The largest sinθ between a wall sample and a voxel: lateral offset r over its distance,
    for the nearest plane and the longest offset (the wall's diagonal, or ``extent`` m)."""
    ys, xs = capture.sensor_y, capture.sensor_x
    r = float(np.hypot(ys[-1] - ys[0], xs[-1] - xs[0])) if extent is None else float(extent)
    z = float(np.min(depths))
    return r / math.hypot(r, z) if r > 0 else 0.0


def safe_spacing(lens: Lens, shortest_wavelength: float, sine: float) -> float | None:
    """The coarsest spacing (m) on which ``lens`` does not alias: λ_min / 2 for unquantised
    lenses (the field's own limit), λ_min / (2 n sinθ_max) for a quantised lens whose first
    harmonic is n (:func:`zpnlos_cl.physics.limits.alias_free_spacing`); None for a trimmed RSD (its
    window is counted in the capture's samples)."""
    if lens.name == "trimmed":
        return None
    field_limit = shortest_wavelength / 2.0
    harmonic = limits.alias_free_spacing(lens, shortest_wavelength, sine)
    return field_limit if harmonic is None else min(field_limit, harmonic)


def choose_sampling(capture, lens: Lens, highest: float, depths, sampling="native",
                    extent: float | None = None) -> Sampling:
    """The propagation lattice for ``sampling`` (``native``, ``auto`` or a spacing in metres).

    ``highest``: the highest frequency f_max of the reconstruction, cycles per metre
    (:func:`zpnlos_cl.physics.phasor_field.highest_frequency`). ``auto``: the coarsest lattice
    allowed by the band (1/(2 f_max)) and the lens
    (:func:`safe_spacing`), never finer than the capture's. A given spacing finer than the
    capture's is refused (it would only interpolate); one coarser than 1/(2 f_max) too (the
    field would alias). ``extent``: the largest lateral offset between a wall sample and a
    voxel, m (default: the wall's diagonal).
    """
    sampling = parse_sampling(sampling)
    shortest = 1.0 / float(highest)
    native = lattice(capture, None, "native")
    if sampling == "native":
        return native
    if sampling == "auto":
        spacing = safe_spacing(lens, shortest, largest_sine(capture, depths, extent))
        if spacing is None or spacing <= capture.delta * (1 + 1e-9):
            return Sampling("auto", native.shape, native.spacing, native.origin)
        return lattice(capture, spacing, "auto")
    if sampling < capture.delta * (1 - 1e-9):
        raise OptionError(
            f"sampling spacing {sampling:.4g} m is finer than the capture's wall spacing "
            f"{capture.delta:.4g} m; give a spacing of at least {capture.delta:.4g} m, or 'native'")
    if sampling > shortest / 2.0 * (1 + 1e-9):
        raise OptionError(
            f"sampling spacing {sampling:.4g} m is coarser than half the shortest wavelength "
            f"({shortest / 2.0:.4g} m), so the field would alias; give at most "
            f"{shortest / 2.0:.4g} m, or 'auto'")
    return lattice(capture, sampling, "spacing")


def resample_axis(values: np.ndarray, count: int, axis: int) -> np.ndarray:
    """Band-limited resampling of ``values`` to ``count`` samples along ``axis`` over the same
    periodic extent, scaled by the spacing ratio (module notes): the inverse DFT of the cropped
    or zero-padded spectrum, in the precision of ``values`` (complex64 through pocketfft on
    every core, else complex128)."""
    n = values.shape[axis]
    if count == n:
        return values
    fft, ifft, dtype = transforms(values.dtype)
    spectrum = np.moveaxis(fft(values, axis=axis), axis, -1)
    out = np.zeros(spectrum.shape[:-1] + (count,), dtype)
    m = min(n, count)
    keep = (m - 1) // 2  # bins 1 … keep on either side of 0, below the smaller Nyquist
    out[..., :keep + 1] = spectrum[..., :keep + 1]
    if keep:
        out[..., count - keep:] = spectrum[..., n - keep:]
    if m % 2 == 0:  # the smaller length's Nyquist bin, split evenly between ±m/2
        half = m // 2
        if n > count:  # both ±half of the fine spectrum land on the coarse Nyquist bin
            out[..., half] = 0.5 * (spectrum[..., half] + spectrum[..., n - half])
        else:
            out[..., half] = out[..., count - half] = 0.5 * spectrum[..., half]
    # the inverse DFT divides by count: the interpolated values times count / n, times the
    # cell's area ratio n / count on this axis.
    return np.moveaxis(ifft(out, axis=-1), -1, axis)


def transforms(dtype):
    """(fft, ifft, complex dtype) of one precision: pocketfft on every core for complex64
    (single precision, as the device works: :mod:`zpnlos_cl.host_fft`), NumPy's float64 FFT
    otherwise."""
    if np.dtype(dtype) == np.complex64:
        import os

        from ..host_fft import pocketfft

        host, workers = pocketfft(), os.cpu_count() or 1
        return (lambda a, axis: host.fft(a, (axis,), workers=workers),
                lambda a, axis: host.fft(a, (axis,), inverse=True, workers=workers),
                np.complex64)
    return np.fft.fft, np.fft.ifft, np.complex128


def resample_field(field: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Fields ``(..., Ny, Nx)`` resampled, band-limited, to ``(..., Ny', Nx')`` over the same wall,
    scaled by the cell area ratio (module notes); complex64 fields in single precision (the
    device's phasor fields), anything else in complex128."""
    single = np.asarray(field).dtype == np.complex64
    out = np.asarray(field, dtype=np.complex64 if single else np.complex128)
    out = resample_axis(out, int(shape[0]), out.ndim - 2)
    return resample_axis(out, int(shape[1]), out.ndim - 1)
