"""Experiment: set up once, reconstruct many.

For each wall size (64², 128², paper size 256²; 2 m wall, 64 planes over 0.5–1.5 m, λ = 4Δ,
single frequency) and each lens × storage, a sequence of captures of one geometry (a point
reflector that moves from capture to capture, so every capture is another scene; bins of Δ/2 and
enough of them, 512 or 4 per wall point, to hold every path — 3.7 m at most — whole; the paper's
model: the field on the wall's own lattice, ``sampling="native"``; the FFT library the planner's):

* ``first_s``: the first capture of a fresh :class:`~zpnlos_cl.Reconstructor` with nothing
  compiled in the process (the compile cache cleared): set-up (compiling, the bank) and the
  capture's own work — what a new process pays;
* ``per_capture_s``: the median time of each of the next ``captures`` captures, reconstructed as
  a stream (:meth:`~zpnlos_cl.Reconstructor.stream`), and ``frames_per_s``: those captures over
  the stream's wall time;
* ``one_shot_s`` (per size and lens, ``fly``): ``reconstruct()`` of one capture with nothing
  compiled — the one-shot baseline;
* ``equal``: the stream's last volume against a one-shot ``reconstruct()`` of that capture, the
  largest difference over the maximum.

From these, the cumulative time of n captures is ``first_s + (n − 1) · per_capture_s`` for each
storage: the captures after which each bank overtakes ``fly`` (:func:`crossover`).
"""

from __future__ import annotations

import time
import warnings

import numpy as np

from zpnlos_cl import Lens, Reconstructor, ZpnlosWarning, point_capture, reconstruct
from zpnlos_cl.backends.opencl.cache import cache_of
from zpnlos_cl.physics.storage import storages_for

from bench.core.common import log

WALL_SIZE_M = 2.0
SIZES = (64, 128, 256)
QUICK_SIZES = (32, 64)
PLANES, QUICK_PLANES = 64, 16
CAPTURES, QUICK_CAPTURES = 8, 3  # captures after the first
BINS = 512  # at least; 4 per wall point where that is more (bins_of)
DEPTHS = (0.5, 1.5)
SAMPLING = "native"  # the paper's lattice (auto would coarsen RSD's and sZP's at λ = 4Δ)
LENSES = ({"lens": "rsd"}, {"lens": "trimmed"}, {"lens": "bzp"}, {"lens": "szp"},
          {"lens": "pzp", "bits": 2})


def label(lens: dict) -> str:
    return lens["lens"] + (f"{lens['bits']}" if "bits" in lens else "")


def bins_of(size: int) -> int:
    """Bins of a ``size``² capture: the bin is Δ/2, so a fixed count holds ever less path."""
    return max(BINS, 4 * size)


def point_of(k: int, count: int) -> tuple[float, float, float]:
    """The reflector of capture ``k`` of ``count`` (m), from (−0.4, 0.3, 0.7) to (0.4, −0.3,
    1.3)."""
    t = k / max(1, count - 1)
    return (-0.4 + 0.8 * t, 0.3 - 0.6 * t, 0.7 + 0.6 * t)


def captures_of(size: int, count: int) -> list:
    """``count`` captures of one geometry (``size``² wall, :func:`bins_of` bins): a point that
    moves. Each holds its whole response (refused otherwise: a cut one would be compared empty)."""
    captures = [point_capture([point_of(k, count)], wall_size=WALL_SIZE_M, wall_points=size,
                              n_bins=bins_of(size)) for k in range(count)]
    for k, capture in enumerate(captures):
        H = np.asarray(capture.H)
        if not H.any() or H[-1].any():
            raise RuntimeError(f"capture {k} of {size}²: its response does not fit "
                               f"{bins_of(size)} bins")
    return captures


def quiet(call, *args, **kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ZpnlosWarning)
        return call(*args, **kwargs)


def one_run(device, captures, lens: dict, storage: str, planes: int) -> dict:
    """One lens × storage on a sequence of captures (module notes)."""
    options = dict(lens, storage=storage, z_min=DEPTHS[0], z_max=DEPTHS[1], planes=planes,
                   sampling=SAMPLING, cycles=0)  # the paper's single frequency, pinned
    cache_of(device).clear()
    start = time.perf_counter()
    rec = quiet(Reconstructor, captures[0].geometry, device=device, **options)
    first = quiet(rec, captures[0])
    first_s = time.perf_counter() - start
    stream, last = [], None
    start = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ZpnlosWarning)
        for recon in rec.stream(captures[1:]):
            stream.append(recon.timings["total"])
            last = recon.volume
    stream_s = time.perf_counter() - start
    alone = quiet(reconstruct, captures[-1], device=device, **options).volume
    if not np.max(np.abs(alone)) > 0:
        raise RuntimeError(f"{label(lens)} {storage}: the one-shot volume is empty")
    return {"lens": label(lens), "storage": storage, "first_s": first_s,
            "setup_s": sum(rec.setup_timings.values()), "compile_s": rec.setup_timings["compile"],
            "generation_s": rec.setup_timings["generation"],
            "first_capture_s": first.timings["phasor_field"] + first.timings["propagation"],
            "per_capture_s": float(np.median(stream)), "stream_s": stream,
            "frames_per_s": len(stream) / stream_s, "bank_bytes": int(first.bank_bytes),
            "equal": float(np.max(np.abs(last - alone)) / np.max(alone))}


def one_shot(device, capture, lens: dict, planes: int) -> float:
    """Seconds of ``reconstruct()`` with ``fly`` and nothing compiled in the process."""
    cache_of(device).clear()
    start = time.perf_counter()
    quiet(reconstruct, capture, device=device, storage="fly", z_min=DEPTHS[0], z_max=DEPTHS[1],
          planes=planes, sampling=SAMPLING, cycles=0, **lens)
    return time.perf_counter() - start


def crossover(first_bank: float, per_bank: float, first_fly: float,
              per_fly: float) -> int | None:
    """The fewest captures n after which a bank's cumulative time first_bank + (n − 1) per_bank
    is below fly's; 1 when it is from the first; None when it never is (per_bank ≥ per_fly)."""
    if first_bank < first_fly:
        return 1
    if per_bank >= per_fly:
        return None
    return int(np.floor((first_bank - first_fly) / (per_fly - per_bank))) + 2


def run_setup_once(device, quick: bool = False, sizes=None, lenses=LENSES) -> dict:
    """Every size × lens × storage (module notes); results as plain data."""
    sizes = sizes or (QUICK_SIZES if quick else SIZES)
    planes = QUICK_PLANES if quick else PLANES
    count = 1 + (QUICK_CAPTURES if quick else CAPTURES)
    runs, baselines = [], []
    for size in sizes:
        captures = captures_of(size, count)
        for lens in lenses:  # PoCL's own disk cache warmed: what a new process pays once run
            quiet(reconstruct, captures[0], device=device, storage="fly", z_min=DEPTHS[0],
                  z_max=DEPTHS[1], planes=planes, sampling=SAMPLING, cycles=0, **lens)
        for lens in lenses:
            baselines.append({"size": size, "lens": label(lens),
                              "one_shot_s": one_shot(device, captures[0], lens, planes)})
            for storage in storages_for(Lens(lens["lens"], bits=lens.get("bits"))):
                run = one_run(device, captures, lens, storage, planes) | {"size": size}
                runs.append(run)
                log(f"setup-once {size}² {run['lens']} {storage}: first {run['first_s']:.2f} s, "
                    f"then {run['per_capture_s']:.3f} s a capture ({run['frames_per_s']:.1f}/s)")
    for run in runs:
        fly = next(r for r in runs if (r["size"], r["lens"], r["storage"]) ==
                   (run["size"], run["lens"], "fly"))
        run["overtakes_fly_after"] = None if run["storage"] == "fly" else crossover(
            run["first_s"], run["per_capture_s"], fly["first_s"], fly["per_capture_s"])
    return {"meta": {"planes": planes, "captures": count - 1,
                     "bins": {str(size): bins_of(size) for size in sizes},
                     "wall_size_m": WALL_SIZE_M, "sampling": SAMPLING,
                     "depths_m": list(DEPTHS), "quick": quick,
                     "device": device.name, "sizes": list(sizes),
                     "lenses": [dict(lens) for lens in lenses]},
            "runs": runs, "baselines": baselines, "targets": targets(runs, baselines)}


def find(runs, size, lens, storage):
    return next((r for r in runs if (r["size"], r["lens"], r["storage"]) == (size, lens, storage)),
                None)


def targets(runs: list, baselines: list) -> list[dict]:
    """The set-up-once targets, each with what was measured and whether it is met (None when
    the run does not have the sizes it needs)."""
    out = []
    base = next((b for b in baselines if (b["size"], b["lens"]) == (64, "bzp")), None)
    for storage, goal in (("fly", 2.0), ("spectral", 3.0)):
        run = find(runs, 64, "bzp", storage)
        ratio = None if run is None or base is None else base["one_shot_s"] / run["per_capture_s"]
        out.append({"target": f"64², {storage}: per-capture time in a stream vs one-shot "
                              "reconstruct() with fly (bZP)",
                    "goal": goal, "measured": ratio,
                    "met": None if ratio is None else bool(ratio >= goal)})
    same = [r["equal"] for r in runs if r["size"] == 64 and r["lens"] == "bzp"]
    out.append({"target": "64², bZP: stream volumes equal the one-shot ones (largest difference "
                          "over the maximum)", "goal": 1e-5,
                "measured": max(same) if same else None,
                "met": None if not same else bool(max(same) <= 1e-5)})
    fly, spectral = find(runs, 256, "rsd", "fly"), find(runs, 256, "rsd", "spectral")
    ratio = None if fly is None or spectral is None else \
        fly["per_capture_s"] / spectral["per_capture_s"]
    out.append({"target": "256², RSD: spectral per capture vs fly per capture, once the bank "
                          "exists", "goal": 1.6, "measured": ratio,
                "met": None if ratio is None else bool(ratio >= 1.6)})
    return out
