"""Experiment: a confocal pulse summed on its spectra against f-k migration.

The letter R 1 m from a 2 m confocal wall of ``wall``² points, 512 bins of 32 ps from t = 0 at
the wall; a 6-cycle RSD pulse (λ = 8Δ, kernels at λ/2 = 4Δ), ``planes`` planes over 0.5–1.5 m,
in every mode of :func:`.modes.pulse_modes` (the default sums the frequencies on the spectra:
one inverse FFT per plane; ``per-frequency`` one per plane and frequency), against f-k migration
as its users run it — tal's ``tal.reconstruct.fk`` (float64, :mod:`bench.peers.tal_peers`) — and the
release's algorithm in float32 NumPy (:mod:`bench.peers.fk_numpy`), each on the same capture in
memory, end to end (ours: the second call in the process, its computations compiled; the first
call's seconds, compiling, beside it).

Accuracy, on each method's own voxels: the focus plane (z = 1 m) max-normalised against the
exact model's (native lattice, ``fly``, per-frequency), the correlation of that plane with the
letter's ground-truth silhouette, and the depth of the brightest voxel. f-k's volume is |·|²
on bins of delta_t / 2 in depth: its square root (an amplitude, as |Φ|) is read at our planes,
linearly in depth; its lateral lattice is the wall's.
"""

from __future__ import annotations

import time

import numpy as np

from zpnlos_cl import render
from zpnlos_cl.analysis import metrics
from zpnlos_cl.synth.scenes import depth_from_info

from bench.core.common import log, nearest
from bench.core.config import GT_TOLERANCE_M
from bench.peers.fk_numpy import fk_depths, fk_migration
from bench.defaults.modes import focus_plane, run_modes
from bench.sized.run import FOCUS_Z, PULSE_CYCLES, volume_rmse

LIGHT_SPEED = 299792458.0  # m/s
BIN_S = 32e-12  # s
CONFOCAL_BINS = 512
CONFOCAL_Z = (0.5, 1.5)
WALL_SIZE = 2.0


def lattice_mask(truth: np.ndarray, capture, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The ground-truth silhouette at FOCUS_Z read at voxels (y, x) (nearest wall sample)."""
    mask = metrics.silhouette(truth, FOCUS_Z, GT_TOLERANCE_M)
    iy = [nearest(capture.sensor_y, v) for v in y]
    ix = [nearest(capture.sensor_x, v) for v in x]
    return mask[np.ix_(iy, ix)]


def focus_metrics(volume, x, y, z, capture, truth) -> dict:
    """Silhouette correlation of the plane nearest FOCUS_Z and the brightest voxel's depth."""
    image = np.asarray(volume[nearest(z, FOCUS_Z)], np.float64)
    peak = np.unravel_index(int(np.argmax(volume)), np.shape(volume))
    return {"gt_corr": metrics.silhouette_correlation(image, lattice_mask(truth, capture, x, y)),
            "peak_depth_m": float(z[peak[0]])}


def fk_record(name: str, seconds: float, volume: np.ndarray, capture, depths, reference,
              truth, **extra) -> dict:
    """The numbers of one f-k run: its |·|² ``volume`` ``[t, y, x]`` as amplitudes at ``depths``."""
    amplitude = np.sqrt(np.maximum(np.asarray(volume, np.float64), 0))
    at = fk_depths(len(amplitude), capture.delta_t)
    columns = amplitude.reshape(len(at), -1)
    planes = np.stack([np.interp(z, at, np.arange(len(at))) for z in depths])
    low = np.floor(planes).astype(int)
    weight = (planes - low)[:, None]
    high = np.minimum(low + 1, len(at) - 1)
    resampled = ((1 - weight) * columns[low] + weight * columns[high]).reshape(
        (len(depths),) + amplitude.shape[1:])
    x, y = capture.sensor_x, capture.sensor_y
    k = nearest(depths, FOCUS_Z)
    return {"name": name, "seconds": float(seconds), "total_s": float(seconds),
            "focus_rmse": metrics.rmse(resampled[k], focus_plane(reference)),
            "volume_rmse": metrics.rmse(resampled, np.asarray(reference.volume, np.float64)),
            "inverse_ffts_per_plane": None, "voxels": list(resampled.shape)} | focus_metrics(
        resampled, x, y, np.asarray(depths), capture, truth) | extra


def run_confocal(wall: int = 128, planes: int = 101, tal: bool = True, device=None) -> dict:
    """Every mode and both f-k runs on the confocal capture; the results structure."""
    delta_t = BIN_S * LIGHT_SPEED
    capture = render("R", wall_points=wall, wall_size=WALL_SIZE, delta_t=delta_t,
                     n_bins=CONFOCAL_BINS, t_start=0.0, confocal=True, device=device)
    log(f"rendered a confocal R at {wall}² with {CONFOCAL_BINS} bins of 32 ps")
    truth = depth_from_info(capture.scene_info)
    depths = np.linspace(*CONFOCAL_Z, planes)
    runs, recons = run_modes(capture, depths, device, cycles=PULSE_CYCLES)
    reference = next(iter(recons.values()))
    for run in runs:
        recon = recons[run["name"]]
        run.update(focus_metrics(recon.volume, recon.x, recon.y, recon.z, capture, truth),
                   total_s=recon.timings["total"],
                   volume_rmse=volume_rmse(recon, reference))
        twin = recons.get(run["name"] + ", per-frequency")
        if twin is not None:  # the same model with the reference sum
            run["volume_rmse_vs_per_frequency"] = volume_rmse(recon, twin)
            run["speedup_vs_per_frequency"] = twin.timings["total"] / recon.timings["total"]
    H = np.asarray(capture.H, np.float32)
    log("f-k migration, NumPy float32 port")
    fk_migration(H[:, :8, :8], WALL_SIZE, delta_t)  # the FFT library's first use
    start = time.perf_counter()
    volume = fk_migration(H, WALL_SIZE, delta_t)
    seconds = time.perf_counter() - start
    peers = [fk_record("f-k migration (NumPy float32 port)", seconds, volume, capture, depths,
                       reference, truth)]
    del volume
    if tal:
        from bench.peers.tal_peers import run_fk

        out, tal_volume = run_fk(capture)
        if tal_volume is None:
            peers.append({"name": "tal.reconstruct.fk", **out})
        else:  # tal's [t, x, y]
            peers.append(fk_record("tal.reconstruct.fk", out["seconds"],
                                   np.swapaxes(tal_volume, 1, 2), capture, depths, reference,
                                   truth, tal=out.get("tal")))
    return {"wall": wall, "bins": CONFOCAL_BINS, "bin_s": BIN_S, "cycles": PULSE_CYCLES,
            "z_range": list(CONFOCAL_Z), "planes": planes, "runs": runs, "peers": peers}
