"""Comparing reconstructions: the paper's metric and a few more, on volumes of the same grid.

Each volume is normalised to its own maximum first (lenses differ in overall gain: a ±1 zone
plate has no 1/R), then compared to the reference (the full RSD reconstruction in the paper).
"""

from __future__ import annotations

import numpy as np


def normalised(volume: np.ndarray) -> np.ndarray:
    """``volume / max(volume)`` in float64 (all zeros stay zeros)."""
    volume = np.asarray(volume, dtype=np.float64)
    peak = float(np.max(volume)) if volume.size else 0.0
    return volume / peak if peak > 0 else np.zeros_like(volume)


def rmse(volume: np.ndarray, reference: np.ndarray) -> float:
    """Root-mean-square error of the max-normalised volumes (paper Table 1's metric, on [0, 1])."""
    return float(np.sqrt(np.mean((normalised(volume) - normalised(reference)) ** 2)))


def plane_rmse(volume: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """RMSE of each plane ``[z]`` of the max-normalised volumes, shape (P,)."""
    diff = normalised(volume) - normalised(reference)
    return np.sqrt(np.mean(diff.reshape(diff.shape[0], -1) ** 2, axis=1))


def psnr(volume: np.ndarray, reference: np.ndarray) -> float:
    """Peak signal-to-noise ratio in dB of the max-normalised volumes (peak 1); inf if equal."""
    error = rmse(volume, reference)
    return float("inf") if error == 0 else float(20 * np.log10(1.0 / error))


def correlation(volume: np.ndarray, reference: np.ndarray) -> float:
    """Pearson correlation of the two volumes' voxels (1: same up to gain and offset)."""
    a = np.asarray(volume, dtype=np.float64).ravel()
    b = np.asarray(reference, dtype=np.float64).ravel()
    a, b = a - a.mean(), b - b.mean()
    denominator = np.sqrt(np.dot(a, a) * np.dot(b, b))
    return float(np.dot(a, b) / denominator) if denominator > 0 else 0.0


def peak_index(volume: np.ndarray) -> tuple[int, int, int]:
    """``(iz, iy, ix)`` of the brightest voxel."""
    return tuple(int(i) for i in np.unravel_index(int(np.argmax(volume)), volume.shape))


def peak_position(volume: np.ndarray, x: np.ndarray, y: np.ndarray,
                  z: np.ndarray) -> tuple[float, float, float]:
    """``(x, y, z)`` in metres of the brightest voxel."""
    iz, iy, ix = peak_index(volume)
    return float(x[ix]), float(y[iy]), float(z[iz])
