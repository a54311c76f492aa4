"""VkFFT's launch parameters measured for the device, like FFTW_MEASURE, and kept on disk —
only where measuring pays.

When it runs (``ZPNLOS_VKFFT_TUNING``, :func:`tuning_mode`):

* ``auto`` (unset, the default): a frame shape is measured only on a device whose file already
  holds a measurement that paid (a gain of at least :data:`MIN_GAIN` over VkFFT's defaults on
  some frame); on a device never measured, or where every measurement gained less, nothing is
  measured (measuring builds every parameter set: on PoCL's CPU device it took tens of seconds
  of a first run for a few per cent). Stored parameters are used only where their gain reached
  MIN_GAIN.
* ``measure`` (or ``on``): frame shapes not yet stored are measured now — run one command with
  it once (``ZPNLOS_VKFFT_TUNING=measure zpnlos reconstruct …``) and later commands use the
  results that paid.
* ``off``: VkFFT's defaults, stored results ignored, nothing measured.

When a frame shape is measured, pyvkfft's tuner (``pyvkfft.tune.tune_vkfft``) builds the
transform with each parameter set of :data:`TUNE_GRID` — VkFFT's default among them —, times
forward + inverse transforms of a batch of about :data:`TUNE_BYTES` of frames (best of three
runs each; a batch that size keeps small frames from timing launches alone) and keeps the
fastest. The winner
is checked against NumPy's FFT on that batch (a parameter set that miscomputes is never kept:
VkFFT's tuning is experimental) and stored, with every set's time and the gain over the default,
in one JSON file per device (its platform, name and driver, and the pyvkfft and VkFFT versions)
in :func:`cache_folder`. Every later plan of that frame shape, in any process, uses the stored
parameters (where they paid) without measuring again.

Where the file goes: ``$ZPNLOS_CACHE_DIR/fft-tuning/`` when that is set (the backend's records
folder, :mod:`..disk_cache`); else beside PoCL's compiled kernels,
``<parent of $POCL_CACHE_DIR>/fft-tuning/`` when ``POCL_CACHE_DIR`` is set (a checkout's
``build/`` folder in the tests, the benchmark and CI); else the records folder in the user's
cache, ``$XDG_CACHE_HOME/zpnlos-cl/fft-tuning/`` (default ``~/.cache``). Deleting the file
forgets every measurement (and, under ``auto``, that the device's measuring paid).
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import re
import time
from pathlib import Path

import numpy as np

# parameter sets tried (-1: VkFFT's own choice); measured on PoCL's CPU device, the launch
# width (aimThreads) is what moves the time there
TUNE_GRID = {"aimThreads": [-1, 32, 64, 128, 256]}
TUNE_BYTES = 16 * 2**20  # bytes of the batch measured (the parameters are kept per frame shape)
ACCURACY = 1e-5  # largest error of the winner over the largest value, against NumPy
MIN_GAIN = 1.05  # the gain over VkFFT's defaults that stored parameters must reach to be used
MODES = {"auto": ("", "auto"), "measure": ("measure", "on", "1", "yes"),
         "off": ("off", "0", "no")}


def tuning_mode() -> str:
    """``auto``, ``measure`` or ``off`` from ``ZPNLOS_VKFFT_TUNING`` (module notes; an unknown
    value is ``auto``)."""
    value = os.environ.get("ZPNLOS_VKFFT_TUNING", "").strip().lower()
    return next((mode for mode, words in MODES.items() if value in words), "auto")


def tuning_enabled() -> bool:
    """Whether stored VkFFT parameters may be used at all (every mode but ``off``)."""
    return tuning_mode() != "off"


def pays(entry: dict) -> bool:
    """Whether a stored measurement's winner gained at least MIN_GAIN over VkFFT's defaults."""
    return bool(entry.get("parameters")) and float(entry.get("gain") or 1.0) >= MIN_GAIN


def cache_folder() -> Path:
    """Where the tuning files go (module notes)."""
    from .. import disk_cache

    if os.environ.get("POCL_CACHE_DIR") and not os.environ.get("ZPNLOS_CACHE_DIR"):
        return Path(os.environ["POCL_CACHE_DIR"]).resolve().parent / "fft-tuning"
    return disk_cache.cache_dir() / "fft-tuning"


def device_identity(device) -> dict:
    """What a tuning result holds for: the device, its driver and the FFT library's versions."""
    import pyvkfft.version
    from pyvkfft.opencl import vkfft_version

    return {"platform": device.platform.name.strip(), "device": device.name.strip(),
            "driver": str(device.driver_version).strip(), "pyvkfft": pyvkfft.version.__version__,
            "vkfft": str(vkfft_version())}


def cache_file(device) -> Path:
    """The tuning file of ``device`` (a pyopencl Device)."""
    identity = device_identity(device)
    digest = hashlib.sha256(json.dumps(identity, sort_keys=True).encode()).hexdigest()[:12]
    slug = re.sub(r"[^A-Za-z0-9]+", "-", identity["device"]).strip("-")[:40].lower()
    return cache_folder() / f"vkfft-{slug}-{digest}.json"


def frame_key(shape, inplace: bool) -> str:
    """The key of a frame shape: ``"512x512 in place"`` (the batch is not part of it)."""
    return f"{shape[-2]}x{shape[-1]} {'in place' if inplace else 'out of place'}"


def read_cache(path: Path) -> dict:
    """The stored results (``{"identity": ..., "frames": {key: entry}}``), empty when absent or
    unreadable."""
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return {"frames": {}}
    return data if isinstance(data.get("frames"), dict) else {"frames": {}}


def write_entry(path: Path, identity: dict, key: str, entry: dict) -> None:
    """Add ``entry`` under ``key`` to the file (read again first: another process may have added
    others), written whole under a temporary name and renamed."""
    from ....io.files import atomic_path

    path.parent.mkdir(parents=True, exist_ok=True)
    data = read_cache(path)
    data["identity"] = identity
    data["frames"][key] = entry
    with atomic_path(path) as tmp:
        Path(tmp).write_text(json.dumps(data, indent=1, sort_keys=True))


def tuned_parameters(queue, shape, inplace: bool) -> dict:
    """VkFFT's launch parameters for 2-D transforms of frames ``shape[-2:]`` on ``queue``'s
    device: stored ones that paid, else measured now and stored where the mode says so (module
    notes); {} (VkFFT's defaults) otherwise."""
    mode = tuning_mode()
    if mode == "off":
        return {}
    path = cache_file(queue.device)
    key = frame_key(shape, inplace)
    frames = read_cache(path)["frames"]
    entry = frames.get(key)
    if entry is None and (mode == "measure" or any(pays(e) for e in frames.values())):
        entry = measure(queue, shape, inplace)
        with contextlib.suppress(Exception):  # an unwritable cache only costs measuring again
            write_entry(path, device_identity(queue.device), key, entry)
    return dict(entry.get("parameters", {})) if entry is not None and pays(entry) else {}


def measure(queue, shape, inplace: bool) -> dict:
    """Time every parameter set of TUNE_GRID on a batch of about TUNE_BYTES of frames of
    ``shape``; the entry stored for it: the winner's parameters (those that differ from
    VkFFT's own choice), milliseconds per frame transform of each set, the gain of the winner
    over the default and the seconds spent."""
    from pyvkfft.tune import tune_vkfft

    frames = (max(1, TUNE_BYTES // (8 * int(shape[-2]) * int(shape[-1]))),) + tuple(shape[-2:])
    start = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()):  # the tuner prints its own failures
        best, results = tune_vkfft(dict(backend="pyopencl", **TUNE_GRID), frames, np.complex64,
                                   ndim=2, inplace=inplace, queue=queue, norm=1)
    iterations = max(1, int(1e8 // (np.prod(frames) * 8)))
    per_frame = {json.dumps(kw, sort_keys=True): 1e3 * dt / (2 * iterations * frames[0])
                 for kw, _, dt in results}
    chosen = {k: v for k, v in best.items() if v != -1} if results else {}
    if chosen and not accurate(queue, frames, inplace, chosen):
        chosen = {}
    default = per_frame.get(json.dumps({k: -1 for k in TUNE_GRID}, sort_keys=True))
    tuned = per_frame.get(json.dumps({k: best.get(k, -1) for k in TUNE_GRID}, sort_keys=True))
    return {"parameters": chosen, "frames_measured": list(frames), "ms_per_frame": per_frame,
            "default_ms": default, "tuned_ms": tuned if chosen else default,
            "gain": (default / tuned) if chosen and default and tuned else 1.0,
            "tuning_s": time.perf_counter() - start}


def accurate(queue, frames, inplace: bool, parameters: dict) -> bool:
    """Whether VkFFT with ``parameters`` transforms a random batch of ``frames`` as NumPy does
    (forward and inverse, within ACCURACY of the largest value)."""
    import pyopencl.array as cla
    from pyvkfft.opencl import VkFFTApp

    rng = np.random.default_rng(2)
    data = (rng.standard_normal(frames) + 1j * rng.standard_normal(frames)).astype(np.complex64)
    try:
        app = VkFFTApp(frames, np.complex64, queue=queue, ndim=2, inplace=inplace, norm=1,
                       **parameters)
        src = cla.to_device(queue, data)
        dst = src if inplace else cla.empty_like(src)
        app.fft(src, None if inplace else dst)
        spectrum = dst.get()
        back = src if inplace else cla.empty_like(src)
        app.ifft(dst, None if inplace else back)
        restored = back.get()
    except Exception:  # noqa: BLE001 - a set that fails to build or run is not kept
        return False
    expected = np.fft.fft2(data.astype(np.complex128))
    return bool(np.abs(spectrum - expected).max() <= ACCURACY * np.abs(expected).max()
                and np.abs(restored - data).max() <= ACCURACY * np.abs(data).max())
