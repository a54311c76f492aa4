"""Experiment: model no more than a scene needs.

On the letter R (1 m from a 2 m wall; paper size 256², 700 bins of 5 mm, laser at the centre):

* ``pulse``: a 6-cycle pulse at λ = 4Δ, RSD, volume 0.8–1.2 m, a few planes timed (``pulse_planes``,
  0.8 … 1.2 m evenly, 1.0 m among them): today's default (native lattice, every DFT bin of the
  capture's window, ``fly``) against the sized models — the frequencies sized to the volume
  (``frequencies="volume"`` where the library has it), the ``auto`` lattice, the ``asm`` storage —
  and against ``tal.pf_dev`` on the same capture (its own virtual environment, PEERS.md), per
  plane. Accuracy: focus-plane RMSE (z = 1 m) of max-normalised planes against the default.
* ``single``: single frequency at paper size (``planes`` planes, 0.5–1.5 m), RSD, sZP, bZP and the
  2-bit PZP, ``native`` and ``auto`` sampling: end-to-end time, focus-plane and whole-volume RMSE
  against the native RSD.
* ``region``: voxels over the central half of the wall's width (x, y ∈ [−0.5, 0.5] m) against the
  whole lattice, single frequency: device peak, bank, volume bytes and time, RSD ``fly`` and
  bZP ``spatial``.

Accuracy is measured on the sized model's own voxels: a native volume is interpolated (bilinear in
x and y) to them where they are not shared (the native lattice is the finer one).
"""

from __future__ import annotations

import os
import time
import warnings

import numpy as np

from zpnlos_cl import ZpnlosWarning, reconstruct, render, rmse, setup

from bench.core.common import log, nearest

PAPER_WALL = 256
BIN_WIDTH = 0.005  # m
BINS = 700
PULSE_CYCLES = 6
PULSE_Z = (0.8, 1.2)
FOCUS_Z = 1.0
SINGLE_Z = (0.5, 1.5)
REGION = (-0.5, 0.5)  # m: half of the 2 m wall's width, centred
SINGLE_LENSES = ({"lens": "rsd"}, {"lens": "szp"}, {"lens": "bzp"}, {"lens": "pzp", "bits": 2})
VKFFT_LENSES = ({"lens": "rsd", "fft": "vkfft"},)  # the same pair on VkFFT, where installed
TAL_PLANES = 2


def has_vkfft() -> bool:
    """Whether the optional VkFFT library (``fft="vkfft"``) is installed."""
    try:
        import pyvkfft.opencl  # noqa: F401
    except Exception:  # missing, or built without OpenCL
        return False
    return True


def has_sized_frequencies() -> bool:
    """Whether reconstruct() takes ``frequencies="volume"|"window"`` (frequencies sized to the
    volume): an option of :class:`zpnlos_cl.Options` (reconstruct() takes them as keywords)."""
    from zpnlos_cl.pipeline.options import OPTION_NAMES

    return "frequencies" in OPTION_NAMES


def quiet(capture, lens, **options):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ZpnlosWarning)
        return reconstruct(capture, lens, **({"cycles": 0} | options))  # the paper's model


def timed(capture, lens, depths, **options):
    """reconstruct() after a one-plane warm-up of the same model (PoCL builds and caches its
    kernels on first use), so that the timed run measures the work, not the first build."""
    quiet(capture, lens, depths=depths[:1], **options)
    return quiet(capture, lens, depths=depths, **options)


def on_lattice(reference, x: np.ndarray, y: np.ndarray, plane: int) -> np.ndarray:
    """Plane ``plane`` of a reference Reconstruction at voxels (y, x), bilinear in x and y."""
    image = np.asarray(reference.volume[plane], np.float64)
    rows = np.array([np.interp(x, reference.x, row) for row in image])  # (Ny_ref, len(x))
    return np.array([np.interp(y, reference.y, rows[:, j]) for j in range(len(x))]).T


def plane_rmse(recon, reference, z: float) -> float:
    """RMSE of max-normalised planes at depth z: ``recon``'s against the reference's, on
    ``recon``'s voxels (each plane normalised to its own maximum)."""
    mine = np.asarray(recon.volume[nearest(recon.z, z)], np.float64)
    theirs = on_lattice(reference, recon.x, recon.y, nearest(reference.z, z))
    return rmse(mine, theirs)


def volume_rmse(recon, reference) -> float:
    """RMSE of max-normalised volumes on ``recon``'s voxels (same planes)."""
    mine = np.asarray(recon.volume, np.float64)
    theirs = np.stack([on_lattice(reference, recon.x, recon.y, p) for p in range(len(reference.z))])
    return rmse(mine, theirs)


def record(name: str, recon, reference=None, z: float = FOCUS_Z, **extra) -> dict:
    """The numbers of one run."""
    t = recon.timings
    planes = len(recon.z)
    out = {"name": name, "lens": recon.lens.label + (" (VkFFT)" if recon.fft == "vkfft" else ""),
           "fft": recon.fft, "storage": recon.storage,
           "sampling": recon.sampling, "spacing_m": list(recon.spacing),
           "field_shape": list(recon.field_shape), "voxels": list(recon.volume.shape),
           "frequencies": len(recon.frequencies), "fft_shape": list(recon.fft_shape),
           "planes": planes, "timings_s": dict(t), "total_per_plane_s": t["total"] / planes,
           "propagation_per_plane_s": t["propagation"] / planes,
           "bank_bytes": int(recon.bank_bytes), "allocated_bytes": int(recon.allocated_bytes),
           "volume_bytes": int(np.asarray(recon.volume).nbytes),
           "modelled": recon.modelled_line()}
    if reference is not None:
        out["focus_rmse"] = plane_rmse(recon, reference, z)
    return out | extra


def run_pulse(capture, planes: int, tal: bool) -> dict:
    depths = np.linspace(*PULSE_Z, planes)
    window = {"frequencies": "window"} if has_sized_frequencies() else {}
    volume = {"frequencies": "volume"} if has_sized_frequencies() else {}
    base = dict(cycles=PULSE_CYCLES)
    log(f"pulse: default (native, window frequencies, fly), {planes} planes")
    default = timed(capture, "rsd", depths, **base, **window)
    runs = [record("default", default, default)]
    variants = [("sized frequencies", dict(volume, storage="fly")),
                ("sized frequencies + auto", dict(volume, storage="fly", sampling="auto")),
                ("sized frequencies + asm", dict(volume, storage="asm")),
                ("sized frequencies + auto + asm", dict(volume, storage="asm", sampling="auto"))]
    if has_vkfft():
        variants += [("sized frequencies + asm, VkFFT", dict(volume, storage="asm", fft="vkfft")),
                     ("sized frequencies + auto + asm, VkFFT",
                      dict(volume, storage="asm", sampling="auto", fft="vkfft"))]
    for name, options in variants:
        if not volume and "sized frequencies" in name:
            name = name.replace("sized frequencies", "window frequencies")
        log(f"pulse: {name}")
        runs.append(record(name, timed(capture, "rsd", depths, **base, **options), default))
    result = {"cycles": PULSE_CYCLES, "z_range": list(PULSE_Z), "planes": planes,
              "sized_frequencies_available": bool(volume), "runs": runs}
    if tal:
        result["tal"] = run_tal(capture, depths[:TAL_PLANES], 4 * capture.delta)
    return result


def run_tal(capture, depths, wavelength: float) -> dict:
    """tal.pf_dev on the same capture (a 6-cycle pulse: wl_sigma = wl_mean), a plane at a time
    (:func:`bench.peers.tal_peers.run_pf_dev`, its images left out)."""
    from bench.peers.tal_peers import run_pf_dev

    return run_pf_dev(capture, depths, wavelength)[0]


def without_lens(options: dict) -> dict:
    return {k: v for k, v in options.items() if k != "lens"}


def run_single(capture, planes: int) -> dict:
    depths = np.linspace(*SINGLE_Z, planes)
    runs, reference = [], None
    for options in SINGLE_LENSES + (VKFFT_LENSES if has_vkfft() else ()):
        native = timed(capture, options["lens"], depths, **without_lens(options))
        if reference is None:
            reference = native
        label = native.lens.label + (" (VkFFT)" if options.get("fft") == "vkfft" else "")
        log(f"single: {label} native {native.timings['total']:.1f} s")
        runs.append(record(f"{label} native", native, reference,
                           volume_rmse=volume_rmse(native, reference), model="native"))
        chosen = setup(capture, **({"cycles": 0} | options), depths=depths, sampling="auto")
        if chosen.geometry.wall_shape == capture.shape:  # auto kept the native lattice
            runs.append(dict(runs[-1], name=f"{label} auto", model="auto", sampling="auto",
                             same_as_native=True))
            continue
        auto = timed(capture, options["lens"], depths, **without_lens(options), sampling="auto")
        log(f"single: {label} auto {auto.timings['total']:.1f} s")
        runs.append(record(f"{label} auto", auto, reference,
                           volume_rmse=volume_rmse(auto, reference), model="auto",
                           speedup_total=native.timings["total"] / auto.timings["total"],
                           speedup_propagation=native.timings["propagation"]
                           / auto.timings["propagation"]))
    return {"planes": planes, "z_range": list(SINGLE_Z), "runs": runs}


def run_region(capture, planes: int) -> dict:
    depths = np.linspace(*SINGLE_Z, planes)
    runs = []
    for lens, storage in (("rsd", "fly"), ("bzp", "spatial")):
        whole = timed(capture, lens, depths, storage=storage)
        half = timed(capture, lens, depths, storage=storage, x_range=REGION, y_range=REGION)
        cut = whole.volume[:, nearest(whole.y, half.y[0]):nearest(whole.y, half.y[-1]) + 1,
                           nearest(whole.x, half.x[0]):nearest(whole.x, half.x[-1]) + 1]
        log(f"region: {lens} {storage} {whole.timings['total']:.1f} s whole, "
            f"{half.timings['total']:.1f} s half")
        runs.append({"lens": whole.lens.label, "storage": storage,
                     "whole": record("whole", whole), "half": record("half width", half),
                     "max_difference": float(np.abs(half.volume - cut).max()
                                             / whole.volume.max())})
    return {"planes": planes, "range_m": list(REGION), "runs": runs}


def run_sized(wall: int = PAPER_WALL, planes: int = 256, pulse_planes: int = 5,
              tal: bool = True, device=None) -> dict:
    """Every case; the results structure (JSON-ready)."""
    t0 = time.perf_counter()
    capture = render("R", wall_points=wall, delta_t=BIN_WIDTH, n_bins=BINS, t_start=0.0,
                     device=device)
    log(f"rendered R at {wall}² with {BINS} bins of {BIN_WIDTH * 1e3:g} mm in "
        f"{time.perf_counter() - t0:.0f} s")
    meta = {"wall": wall, "bins": BINS, "bin_width_m": BIN_WIDTH, "scene": "R",
            "load_average": list(os.getloadavg()), "cpu_count": os.cpu_count(),
            "date": time.strftime("%Y-%m-%d %H:%M")}
    results = {"meta": meta,
               "pulse": run_pulse(capture, pulse_planes, tal),
               "single": run_single(capture, planes),
               "region": run_region(capture, planes)}
    meta["load_average_end"] = list(os.getloadavg())
    meta["elapsed_s"] = time.perf_counter() - t0
    return results
