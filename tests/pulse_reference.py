"""A virtual pulse's frequencies, weights and summed bins written out from their formulas (see
docs/conventions.md, "Phasor field"), for the direct-sum tests: nothing here calls the library.

A Gaussian pulse of central wavelength λ and ``cycles`` periods has σ = cycles·λ/6 (metres of
path) and the spectrum weight W(f) = exp(−(2πσ (f − 1/λ))² / 2); its frequencies lie within
±3/(2πσ) of 1/λ. The step is either the capture window's (the DFT bins j / (T·Δt), every bin
summed) or sized to the paths the voxels can receive (``volume_band``).
"""

from __future__ import annotations

import math

import numpy as np


def sigma(wavelength: float, cycles: float) -> float:
    """The pulse's standard deviation, metres of path."""
    return cycles * wavelength / 6.0


def weights(frequencies, wavelength: float, cycles: float) -> np.ndarray:
    """W(f) of each frequency (cycles per metre)."""
    s = sigma(wavelength, cycles)
    f = np.asarray(frequencies, dtype=np.float64)
    return np.exp(-(2 * math.pi * s * (f - 1.0 / wavelength)) ** 2 / 2)


def half_band(wavelength: float, cycles: float) -> float:
    """Three standard deviations of the spectrum, 3/(2πσ), cycles per metre."""
    return 3.0 / (2 * math.pi * sigma(wavelength, cycles))


def window_band(n_bins: int, delta_t: float, wavelength: float, cycles: float) -> np.ndarray:
    """The DFT frequencies j/(T·Δt) (j ≥ 1) within the band, cycles per metre."""
    step = 1.0 / (n_bins * delta_t)
    centre, reach = 1.0 / wavelength, half_band(wavelength, cycles)
    j = np.arange(1, int((centre + reach) / step) + 2)
    f = j * step
    return f[np.abs(f - centre) <= reach * (1 + 1e-12)]


def hidden_paths(capture, depths) -> np.ndarray:
    """Every hidden path laser → voxel → wall point (voxels on the wall's lattice at ``depths``),
    metres, by brute force."""
    sx, sy = (a.reshape(-1) for a in np.meshgrid(capture.sensor_x, capture.sensor_y))
    paths = []
    for z in depths:
        to_laser = np.sqrt((sx - capture.laser[0]) ** 2 + (sy - capture.laser[1]) ** 2 + z * z)
        to_wall = np.sqrt((sx[:, None] - sx[None]) ** 2 + (sy[:, None] - sy[None]) ** 2 + z * z)
        paths.append(to_laser[:, None] + to_wall)
    return np.array(paths)


def volume_band(capture, depths, wavelength: float, cycles: float):
    """The pulse sized to the volume: ``(frequencies, (k0, k1))``.

    The voxels receive hidden paths τ in [τ_min, τ_max]; only the bins within 3σ of that span are
    summed (k0 … k1 − 1). The pulse repeats every 1/Δf metres of path; with the kept bins'
    paths [a, b] the differences τ − t lie in [τ_min − b, min(τ_max, b) − a], so a period
    longer than the larger of their sizes plus 3σ keeps the kept light from wrapping onto the
    voxels: 1/Δf = max(b − τ_min, min(τ_max, b) − a) + 3σ. The frequencies are 1/λ + jΔf
    within the band."""
    paths = hidden_paths(capture, depths)
    shortest, longest = float(paths.min()), float(paths.max())
    reach = 3 * sigma(wavelength, cycles)
    t0, dt, n = capture.t_start, capture.delta_t, capture.n_bins
    k0 = max(0, math.floor((shortest - reach - t0) / dt))
    k1 = min(n, math.ceil((longest + reach - t0) / dt) + 1)
    a, b = t0 + k0 * dt, t0 + (k1 - 1) * dt
    step = 1.0 / (max(b - shortest, min(longest, b) - a) + reach)
    count = math.floor(half_band(wavelength, cycles) / step)
    return 1.0 / wavelength + np.arange(-count, count + 1) * step, (k0, k1)
