"""The light-cone transform (O'Toole, Lindell and Wetzstein, "Confocal non-line-of-sight imaging
based on the light-cone transform", Nature 555, 2018) for confocal captures: the release's
algorithm (its MATLAB ``cnlos_reconstruction``, LCT branch with the Wiener filter) in float32
NumPy, a second peer beside the f-k port (:mod:`bench.peers.fk_numpy`).

The steps, as the release takes them: scale each bin by the square of its normalised time (the
fourth power for a diffuse scene); resample the time axis to t² (the release's sparse operator
``mtx``: row x of M² rows has 1/sqrt(x) at column ceil(sqrt(x)), then its rows averaged in pairs
log2(M) times, so M × M); pad to 2M × 2N × 2N; convolve with the inverse (Wiener) filter of the
light cone's blur, conj(F) / (|F|² + 1/snr), by FFTs; unpad; resample back with ``mtxi`` (the
transpose of the M² operator, its columns averaged in pairs log2(M) times); the positive real
part. The binning to 16 ps and the zeroed first bins are the release's *preparation* of its
files, done by the caller (``bench.real_captures.prepare``).

Units: metres of path (c = 1): ``delta_t`` metres per bin, t = 0 at the wall. Output bin k of
the volume lies at depth k · (M · delta_t / 2) / (M − 1) (the release's ``tic_z``).
"""

from __future__ import annotations

import os

import numpy as np


def resampling_operator(M: int) -> np.ndarray:
    """The release's ``mtx`` (M × M, float64): t → t² resampling, each of its M² rows averaged
    over the M consecutive rows that fold into one (M a power of two, as the release assumes)."""
    halvings = int(round(np.log2(M)))
    if 2 ** halvings != M:
        raise ValueError(f"the light-cone transform's resampling needs a power-of-two number of "
                         f"bins; got {M}")
    x = np.arange(1, M * M + 1, dtype=np.float64)
    rows, columns = (x - 1).astype(np.int64) // M, np.ceil(np.sqrt(x)).astype(np.int64) - 1
    mtx = np.zeros((M, M))
    np.add.at(mtx, (rows, columns), 1.0 / np.sqrt(x) / M)
    return mtx


def light_cone_psf(N: int, M: int, slope: float) -> np.ndarray:
    """The release's ``definePsf``: the light cone's blur on the padded 2M × 2N × 2N grid
    (depth, y, x), normalised and circularly shifted by N along x and y."""
    x = np.linspace(-1, 1, 2 * N)
    z = np.linspace(0, 2, 2 * M)
    grid_z, grid_y, grid_x = np.meshgrid(z, x, x, indexing="ij")
    cone = np.abs((4 * slope) ** 2 * (grid_x ** 2 + grid_y ** 2) - grid_z)
    psf = (cone == cone.min(axis=0, keepdims=True)).astype(np.float64)
    psf /= psf[:, N - 1, N - 1].sum()
    psf /= np.linalg.norm(psf)
    return np.roll(psf, (N, N), axis=(1, 2))


def lct(H: np.ndarray, wall_size: float, delta_t: float, snr: float = 0.8,
        diffuse: bool = False, workers: int | None = None) -> np.ndarray:
    """The LCT volume ``[t, y, x]`` float32 of a confocal capture ``H`` ``[t, y, x]`` (M bins of
    ``delta_t`` metres from the wall, M a power of two, an N × N square wall ``wall_size``
    metres wide); ``snr`` the Wiener filter's (the release's 0.8, 0.08 for its diffuse scene)."""
    from scipy import fft as sfft

    workers = os.cpu_count() if workers is None else workers
    f32 = np.float32
    M, N = int(H.shape[0]), int(H.shape[1])
    reach = M * delta_t  # the release's range
    psf = light_cone_psf(N, M, (wall_size / 2.0) / reach)
    spectrum = sfft.fftn(psf.astype(np.complex64), workers=workers)
    del psf
    inverse = (np.conj(spectrum) / (np.abs(spectrum) ** 2 + f32(1.0 / snr))).astype(np.complex64)
    del spectrum
    mtx = resampling_operator(M).astype(f32)
    grid_z = np.linspace(0, 1, M, dtype=f32)[:, None, None]
    data = np.asarray(H, f32) * grid_z ** (4 if diffuse else 2)
    padded = np.zeros((2 * M, 2 * N, 2 * N), np.complex64)
    padded[:M, :N, :N] = (mtx @ data.reshape(M, -1)).reshape(M, N, N)
    del data
    volume = sfft.ifftn(sfft.fftn(padded, workers=workers, overwrite_x=True) * inverse,
                        workers=workers, overwrite_x=True)
    del padded, inverse
    folded = np.ascontiguousarray(volume[:M, :N, :N].real)
    back = (mtx.T @ folded.reshape(M, -1)).reshape(M, N, N)
    return np.maximum(back, 0).astype(f32)


def lct_depths(n_bins: int, delta_t: float) -> np.ndarray:
    """The depth (m) of each bin of an LCT volume: the release's linspace(0, range / 2, M)."""
    return np.linspace(0, n_bins * delta_t / 2.0, n_bins)
