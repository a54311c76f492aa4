"""Experiment: fast by default — what the defaults cost against the flags a user had to know, and
the FFTs each pulse sum needs.

* ``fft``: one batched 512² FFT on the device, VkFFT with the launch parameters measured for it
  (``zpnlos_cl.backends.opencl.fft.tuning``) against VkFFT's defaults, reikna, scipy's pocketfft
  on the mapped frames (the default FFT of a CPU device) and NumPy's pocketfft (complex64, one
  core), interleaved rounds, median.
* ``pulse``: the benchmark capture (the letter R 1 m from a 2 m wall of 256² points, 700 bins of
  5 mm, laser at the centre), a 6-cycle RSD pulse at λ = 4Δ, volume 0.8–1.2 m, ``pulse_planes``
  planes timed: the default, the default on reikna, the flags of the last releases
  (``--sampling auto --storage asm --fft vkfft``), VkFFT untuned, each sum; seconds of
  propagation per plane against ``tal.pf_dev``'s per plane; focus RMSE (z = 1 m) against the
  exact model (native lattice, ``fly`` kernels, per-frequency sum); inverse FFTs per plane.
* ``confocal``: :mod:`.confocal` (the spectral sum against f-k migration).
* ``single``: single frequency, RSD, ``planes`` planes 0.6–1.4 m: the default (``auto``
  sampling) against ``--sampling native``, end to end, with each stage's seconds.

Every model runs twice (:func:`.modes.timed`): the first call compiles (PoCL's binaries cached
on disk; VkFFT measures its launch parameters once per frame shape), the second, reported, finds
its computations compiled in the process (``first_call_s`` keeps the first call's seconds);
accuracy is the RMSE of max-normalised planes on the model's own voxels (:mod:`.sized`).
"""

from __future__ import annotations

import os
import time

import numpy as np

from zpnlos_cl import render

from bench.core.common import log
from bench.defaults import confocal
from bench.defaults.modes import focus_plane, mode_record, run_modes, timed, vkfft_tuning
from bench.sized.run import BIN_WIDTH, BINS, FOCUS_Z, PULSE_CYCLES, PULSE_Z, has_vkfft, volume_rmse

SINGLE_Z = (0.6, 1.4)
FFT_FRAME = (8, 512, 512)  # frames of the FFT timing: a batch of the paper's frame
TAL_DEPTHS = (FOCUS_Z, 0.9)  # tal.pf_dev planes: the focus plane (accuracy) and one more


def run_pulse(capture, planes: int, tal: bool, device) -> dict:
    """The benchmark capture's 6-cycle pulse in every mode, and tal.pf_dev."""
    depths = np.linspace(*PULSE_Z, planes)
    runs, recons = run_modes(capture, depths, device, cycles=PULSE_CYCLES)
    reference = next(iter(recons.values()))
    result = {"cycles": PULSE_CYCLES, "z_range": list(PULSE_Z), "planes": planes, "runs": runs}
    if tal:
        from zpnlos_cl.analysis.metrics import rmse

        from bench.peers.tal_peers import run_pf_dev

        out, images = run_pf_dev(capture, TAL_DEPTHS, 4 * capture.delta)
        if images is not None:  # [z, x, y] on the wall's lattice, the exact model's too
            out["focus_rmse"] = rmse(images[0].T.astype(np.float64), focus_plane(reference))
        result["tal"] = out
    return result


def run_single(capture, planes: int, device) -> dict:
    """Single-frequency RSD: ``--sampling native`` against the default and ``auto``."""
    depths = np.linspace(*SINGLE_Z, planes)
    log(f"single: native, {planes} planes")
    native = timed(capture, "rsd", depths, device=device, sampling="native")
    runs = [mode_record("--sampling native", native, native, dict(sampling="native"),
                        volume_rmse=0.0)]
    modes = [("default", {}), ("--sampling auto", dict(sampling="auto"))]
    if has_vkfft():  # the fast flags' model, native against auto
        modes += [("asm + VkFFT flags, --sampling native",
                   dict(storage="asm", fft="vkfft", sampling="native")),
                  ("asm + VkFFT flags, --sampling auto",
                   dict(storage="asm", fft="vkfft", sampling="auto"))]
    reference: dict = {}
    for name, flags in modes:
        log(f"single: {name}")
        recon = timed(capture, "rsd", depths, device=device, **flags)
        base = reference.get(flags.get("storage"), native)  # the same model, native
        if flags.get("sampling") == "native":
            reference[flags.get("storage")] = recon
        runs.append(mode_record(name, recon, native, flags,
                                volume_rmse=volume_rmse(recon, native),
                                speedup_total=base.timings["total"] / recon.timings["total"],
                                speedup_propagation=base.timings["propagation"]
                                / recon.timings["propagation"]))
    return {"planes": planes, "z_range": list(SINGLE_Z), "runs": runs}


def fft_timing(device, frames=FFT_FRAME, rounds: int = 5) -> dict:
    """Milliseconds per frame of a batched 2-D complex64 FFT (forward + inverse, halved): VkFFT
    with its measured launch parameters and with its defaults, reikna, scipy's pocketfft on the
    device's frames mapped to the host (``fft="scipy"``, as many threads as the device has
    compute units), NumPy's pocketfft (one core, a new array per transform); interleaved
    rounds, median; the tuning entry of the frame shape."""
    import pyopencl.array as cla

    rng = np.random.default_rng(3)
    host = (rng.standard_normal(frames) + 1j * rng.standard_normal(frames)).astype(np.complex64)
    data = cla.to_device(device.queue, host)
    transforms = {"reikna": reikna_transform(device, frames, data)}
    entry = None
    if has_vkfft():
        from zpnlos_cl.backends.opencl.fft import tuning
        from zpnlos_cl.backends.opencl.fft.vkfft import vkfft_app

        with vkfft_tuning(True, device):
            tuned = vkfft_app(device.queue, frames)
            entry = tuning.read_cache(tuning.cache_file(device.device))["frames"].get(
                tuning.frame_key(frames, True))
        default = vkfft_app(device.queue, frames, tuned=False)
        transforms["VkFFT tuned"] = lambda: (tuned.fft(data), tuned.ifft(data))
        transforms["VkFFT default"] = lambda: (default.fft(data), default.ifft(data))
    from zpnlos_cl.backends.opencl.fft.host import HostFFT

    mapped = HostFFT(device.queue)

    def scipy_both() -> None:
        mapped.fft(data)
        mapped.ifft(data)

    transforms["scipy (mapped, the device's cores)"] = scipy_both
    transforms["NumPy (complex64, 1 core)"] = lambda: np.fft.ifft2(np.fft.fft2(host))
    samples: dict[str, list] = {name: [] for name in transforms}
    for _ in range(rounds):
        for name, run in transforms.items():
            run()
            device.queue.finish()
            start = time.perf_counter()
            run()
            device.queue.finish()
            samples[name].append(1e3 * (time.perf_counter() - start) / (2 * frames[0]))
    ms = {name: float(np.median(v)) for name, v in samples.items()}
    return {"frames": list(frames), "ms_per_frame": ms, "samples_ms": samples,
            "tuning_entry": entry, "load_average": list(os.getloadavg())}


def reikna_transform(device, frames, data):
    """reikna's FFT of ``frames`` as a callable (forward then inverse, in place)."""
    from reikna.cluda import ocl_api
    from reikna.core import Type
    from reikna.fft import FFT

    from zpnlos_cl.backends.opencl.device import BUILD_OPTIONS

    thread = ocl_api().Thread(device.queue)
    fft = FFT(Type(np.complex64, shape=frames), axes=(1, 2)).compile(
        thread, compiler_options=BUILD_OPTIONS)
    out = thread.array(frames, np.complex64)
    return lambda: (fft(out, data, inverse=0), fft(data, out, inverse=1))


def run_defaults(wall: int = 256, planes: int = 256, pulse_planes: int = 5,
                 confocal_wall: int = 128, confocal_planes: int = 101, tal: bool = True,
                 device=None) -> dict:
    """Every section; the results structure (JSON-ready after ``clean``)."""
    from zpnlos_cl.backends.opencl.device import get_device

    device = device or get_device()
    t0 = time.perf_counter()
    meta = {"wall": wall, "bins": BINS, "bin_width_m": BIN_WIDTH, "scene": "R",
            "load_average": list(os.getloadavg()), "cpu_count": os.cpu_count(),
            "device": device.name, "date": time.strftime("%Y-%m-%d %H:%M"),
            "vkfft": has_vkfft()}
    results = {"meta": meta, "fft": fft_timing(device)}
    capture = render("R", wall_points=wall, delta_t=BIN_WIDTH, n_bins=BINS, t_start=0.0,
                     device=device)
    log(f"rendered R at {wall}² with {BINS} bins of {BIN_WIDTH * 1e3:g} mm")
    results["pulse"] = run_pulse(capture, pulse_planes, tal, device)
    results["confocal"] = confocal.run_confocal(confocal_wall, confocal_planes, tal, device)
    results["single"] = run_single(capture, planes, device)
    meta["load_average_end"] = list(os.getloadavg())
    meta["elapsed_s"] = time.perf_counter() - t0
    return results
