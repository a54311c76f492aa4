"""f-k migration (Lindell, O'Toole and Wetzstein, "Wave-based non-line-of-sight imaging using
fast f-k migration", 2019) for confocal captures: the release's algorithm (its MATLAB
``cnlos_reconstruction``, f-k branch) in float32 NumPy, written here as a fair second peer
beside tal's ``tal.reconstruct.fk`` (float64, ``scipy.interpolate.interpn`` over the whole
padded volume).

The steps, as the release takes them: scale each bin by the square of its normalised time and take
the square root (the radiometric fall-off); pad to 2T × 2N × 2N; 3-D FFT; Stolt's change of
variable kz → sqrt(a² (kx² + ky²) + kz²), a = N · range / (4 T · half-width), by linear
interpolation along kz (values outside the grid are 0), times kz / sqrt(…) on kz > 0; inverse
FFT; |·|²; the first octant. Only kz > 0 is interpolated (the rest is multiplied by 0 in the
release). FFTs are scipy.fft's on every core (``workers``), as our device path uses every core.

Units: metres of path (c = 1): ``delta_t`` metres per bin, t = 0 at the wall. Output bin k of
the volume lies at depth k · delta_t / 2.
"""

from __future__ import annotations

import os

import numpy as np


def fk_migration(H: np.ndarray, wall_size: float, delta_t: float,
                 workers: int | None = None) -> np.ndarray:
    """The f-k volume |·|² ``[t, y, x]`` float32 of a confocal capture ``H`` ``[t, y, x]``
    (T bins of ``delta_t`` metres from the wall, an N × N square wall ``wall_size`` metres
    wide)."""
    from scipy import fft as sfft

    workers = os.cpu_count() if workers is None else workers
    f32 = np.float32
    T, N = int(H.shape[0]), int(H.shape[1])
    width = wall_size / 2.0
    reach = T * delta_t  # the release's range: T bins of c · bin resolution
    grid_z = np.linspace(0, 1, T, dtype=f32)[:, None, None]
    padded = np.zeros((2 * T, 2 * N, 2 * N), np.complex64)
    padded[:T, :N, :N] = np.sqrt(np.maximum(np.asarray(H, f32), 0) * grid_z ** 2)
    spectrum = sfft.fftshift(sfft.fftn(padded, workers=workers, overwrite_x=True))
    del padded
    kz = (np.arange(2 * T, dtype=f32) - T) / f32(T)
    ky = (np.arange(2 * N, dtype=f32) - N) / f32(N)
    a2 = f32((N * reach / (T * width * 4)) ** 2)
    lateral = a2 * (ky[None, :] ** 2 + ky[:, None] ** 2)  # (2N, 2N): a² (kx² + ky²)
    columns = np.arange(4 * N * N).reshape(2 * N, 2 * N)
    flat = spectrum.reshape(2 * T, -1)
    out = np.zeros_like(spectrum)
    for i in range(T + 1, 2 * T):  # kz > 0
        target = np.sqrt(lateral + kz[i] ** 2)
        index = target * f32(T) + f32(T)  # fractional row of the kz grid (−T … T − 1) / T
        valid = index <= 2 * T - 1  # within the grid (interpn: 0 outside it)
        low = np.minimum(np.floor(index).astype(np.int64), 2 * T - 2)
        weight = (index - low).astype(f32)  # 1 at the grid's last row
        values = ((1 - weight) * flat.reshape(-1)[low * 4 * N * N + columns]
                  + weight * flat.reshape(-1)[(low + 1) * 4 * N * N + columns])
        values = np.where(valid, values, 0)
        out[i] = values * (kz[i] / np.maximum(target, f32(1e-6)))
    del spectrum, flat
    volume = sfft.ifftn(sfft.ifftshift(out), workers=workers, overwrite_x=True)
    return (np.abs(volume[:T, :N, :N]) ** 2).astype(f32)


def fk_depths(n_bins: int, delta_t: float) -> np.ndarray:
    """The depth (m) of each bin of an f-k volume: k · delta_t / 2."""
    return np.arange(n_bins) * delta_t / 2.0
