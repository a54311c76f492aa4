"""The modes every pulse experiment runs (:mod:`.defaults`, :mod:`.confocal`): the exact model,
the default, each pulse sum, each FFT library, the last releases' fast flags, VkFFT with and
without its measured launch parameters — each timed after a warm-up and recorded against the
exact model.
"""

from __future__ import annotations

import os
from contextlib import contextmanager

import numpy as np

from bench.core.common import log, nearest
from bench.sized.run import FOCUS_Z, has_vkfft, quiet, record

QUICK_S = 10.0  # a model faster than this end to end is timed twice after its first call


def timed(capture, lens, depths, **options):
    """reconstruct() with the same options until timed: the first call compiles (PoCL's
    binaries cached on disk, VkFFT's launch parameters measured once per frame shape); the
    next finds the computations compiled in this process, as every later reconstruction of that
    size does, and one faster than QUICK_S runs once more (the other jobs on the machine make a
    single timing noisy). The fastest of those is returned, the first call's seconds in
    ``first_call_s`` and the calls timed in ``timed_calls``."""
    first = quiet(capture, lens, depths=depths, **options)
    recon = quiet(capture, lens, depths=depths, **options)
    calls = 1
    if recon.timings["total"] < QUICK_S:
        again = quiet(capture, lens, depths=depths, **options)
        calls = 2
        recon = again if again.timings["total"] < recon.timings["total"] else recon
    recon.first_call_s = first.timings["total"]
    recon.timed_calls = calls
    return recon


TUNED_FLAGS = dict(sampling="auto", storage="asm", fft="vkfft")  # the last releases' fast flags
FLAGS_NAME = "auto + asm + VkFFT flags"
REIKNA_FLAGS_NAME = "auto + asm flags, --fft reikna"
EXACT = dict(sampling="native", storage="fly", fft="reikna", pulse_sum="per-frequency")


@contextmanager
def vkfft_tuning(on: bool, device):
    """VkFFT's measured launch parameters on or off inside the block; the computations compiled
    meanwhile are dropped on the way in and out, so that no plan built one way runs the other."""
    from zpnlos_cl.backends.opencl.cache import cache_of

    previous = os.environ.get("ZPNLOS_VKFFT_TUNING")
    os.environ["ZPNLOS_VKFFT_TUNING"] = "on" if on else "off"
    cache_of(device).clear()
    try:
        yield
    finally:
        cache_of(device).clear()
        if previous is None:
            os.environ.pop("ZPNLOS_VKFFT_TUNING", None)
        else:
            os.environ["ZPNLOS_VKFFT_TUNING"] = previous


def mode_record(name: str, recon, reference, flags: dict, **extra) -> dict:
    """:func:`.sized.record` with the pulse sum, the inverse FFTs per plane and the flags."""
    return record(name, recon, reference, flags=flags, pulse_sum=recon.pulse_sum,
                  first_call_s=getattr(recon, "first_call_s", None),
                  timed_calls=getattr(recon, "timed_calls", 1),
                  inverse_ffts_per_plane=recon.inverse_ffts / len(recon.z),
                  options=recon.options.changed() if recon.options is not None else {},
                  **extra)


def pulse_modes() -> list[tuple[str, dict]]:
    """(name, flags) of the pulse and confocal runs, the exact model first."""
    modes = [("exact (native, fly, per-frequency)", EXACT), ("default", {}),
             ("default, per-frequency", dict(pulse_sum="per-frequency")),
             ("default, --fft reikna", dict(fft="reikna"))]
    modes += [(REIKNA_FLAGS_NAME, dict(TUNED_FLAGS, fft="reikna"))]
    if has_vkfft():
        modes += [("default, --fft vkfft", dict(fft="vkfft")), (FLAGS_NAME, TUNED_FLAGS),
                  (FLAGS_NAME + ", per-frequency", dict(TUNED_FLAGS, pulse_sum="per-frequency"))]
    return modes


def run_modes(capture, depths, device, **base) -> tuple[list[dict], dict]:
    """Every mode of :func:`pulse_modes` on ``capture`` at ``depths``, each against the exact
    model; VkFFT's default (untuned) launch parameters once more for the flags. (The records,
    {name: Reconstruction}, the exact model's first.)"""
    runs, recons = [], {}
    for name, flags in pulse_modes():
        log(f"{name}: {len(depths)} planes")
        recon = timed(capture, "rsd", depths, device=device, **base, **flags)
        recons[name] = recon
        runs.append(mode_record(name, recon, next(iter(recons.values())), flags, tuned=True))
    if has_vkfft():
        name = FLAGS_NAME + ", VkFFT untuned"
        with vkfft_tuning(False, device):
            log(name)
            recons[name] = timed(capture, "rsd", depths, device=device, **base, **TUNED_FLAGS)
        runs.append(mode_record(name, recons[name], next(iter(recons.values())), TUNED_FLAGS,
                                tuned=False))
    return runs, recons


def focus_plane(recon, z: float = FOCUS_Z) -> np.ndarray:
    """The plane of ``recon`` nearest depth ``z``, float64 ``[y, x]``."""
    return np.asarray(recon.volume[nearest(recon.z, z)], np.float64)

