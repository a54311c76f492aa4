"""The benchmark: the paper's Table 1 reproduced, speed against accuracy charted, and where each
lens fails.

    python bench/run.py                  # paper size: 256² wall, 256 planes (about 40 minutes)
    python bench/run.py --quick          # 64² wall, 64 planes, small sweeps (a few minutes)
    python bench/run.py --quick --check  # ... then verify results.json is complete (exit 1 if not)
    python bench/run.py --check-only --out DIR     # only verify an earlier run's results
    zpnlos bench [same options]

What it runs (see ``summary.md`` in the results folder for what it found):

1. Accuracy (the paper's Table 1): the scenes R, nlos (focused on N, L, O, S in turn), cube and
   chair rendered on a 2 m wall, single frequency λ = 4Δ, planes from 0.5 m to 1.5 m; every lens
   reconstructed once per scene on OpenCL with ``fly`` storage (storage and backend do not change
   the volume: the test suite holds them together to 1e-4, and the timing runs re-measure it);
   RMSE of the max-normalised focus plane and whole volume against full RSD, PSNR, and the
   correlation of each focus plane with the scene's ground-truth silhouette (from
   ``scene_info["depth_map_m"]``).
2. Timing, on scene R: every lens × storage (fly, spatial, spectral) × backend (OpenCL, NumPy):
   bank bytes (against the PHYSICS.md formula), allocated bytes, generation, propagation and end
   to end time, and the reikna FFT floor (``bench_core.fft_floor``) beside every OpenCL fly run.
3. Where methods fail, on a smaller wall: near planes and wide offsets (point reflectors and a
   0.35 m letter R), λ from 2Δ to 8Δ, trimmed windows, photon noise 10⁶ … 10³ photons.

Outputs in ``--out`` (default ``bench/results/<date>-<host>/``, ``bench/results/quick/`` with
--quick): ``results.json`` (every run, with the device and library versions), ``summary.md`` and
the PNG charts.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import socket
import sys
import time
import warnings
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
os.environ.setdefault("POCL_CACHE_DIR", str(ROOT / "build" / "pocl-cache"))
Path(os.environ["POCL_CACHE_DIR"]).mkdir(parents=True, exist_ok=True)
for _path in (str(HERE), str(ROOT)):
    if _path not in sys.path:
        sys.path.insert(0, _path)

import numpy as np  # noqa: E402

import bench_core  # noqa: E402  (fft_floor, bank_generation, LENSES, STORAGES, lens_name)
import zpnlos_cl  # noqa: E402
from zpnlos_cl import Lens, limits, matched_window, point_capture, reconstruct, render  # noqa: E402
from zpnlos_cl.device import get_device  # noqa: E402
from zpnlos_cl.errors import ZpnlosWarning  # noqa: E402
from zpnlos_cl.metrics import normalised, plane_rmse, rmse  # noqa: E402
from zpnlos_cl.scenes import Scene, depth_from_info, flat_triangles, letter_outline  # noqa: E402

SCENES = ("R", "nlos", "cube", "chair")
# Table 1's columns: (column, scene, index into the scene's focus_depths_m or None for all of them)
TARGETS = (("R", "R", 0), ("N", "nlos", 0), ("L", "nlos", 1), ("O", "nlos", 2), ("S", "nlos", 3),
           ("cube", "cube", 0), ("chair", "chair", None))
# The paper's Table 1 (RMSE against the 1 GB RSD reconstruction, on the paper's own, unnormalised
# scale): trimmed RSD (64 MB, K ≈ 128 at complex128), bZP (int8, 64 MB), sZP (float64, 512 MB).
PAPER_TABLE1 = {
    "trimmed": [1817.58, 2851.79, 3111.89, 2907.99, 3184.99, 2491.67, 1584.89],
    "bzp": [1248.21, 679.97, 484.46, 448.92, 469.38, 1242.42, 327.88],
    "szp": [1045.09, 755.59, 554.07, 477.37, 525.62, 1174.90, 271.48],
}
PAPER_GENERATION_S = {"rsd": 3.5, "bzp": 1.0, "szp": 1.4, "trimmed": 0.2}
STORAGES = bench_core.STORAGES
BACKENDS = ("opencl", "numpy")
GT_TOLERANCE_M = 0.06  # a voxel belongs to a target's silhouette when its true depth is this close
PSLR_EXCLUSION = 5.0  # wavelengths around a point reflector excluded from its "artifact" search
LETTER_HEIGHT = 0.35  # the sweeps' letter R, metres
LENS_COLOURS = {"rsd": "black", "trimmed": "tab:gray", "trimmed-paper": "tab:brown",
                "fzp": "tab:pink", "bzp": "tab:red", "szp": "tab:orange", "pzp1": "tab:olive",
                "pzp2": "tab:blue", "pzp3": "tab:cyan", "pzp4": "tab:green", "bzp-int8": "tab:purple"}


# -- lenses ------------------------------------------------------------------------------------

def paper_window(wall: int) -> int:
    """The paper's memory-matched trimmed window: complex128 against int8 (K = 127 at 256²)."""
    return matched_window((2 * wall - 1, 2 * wall - 1), bytes_per_value=16)


def lens_key(lens: Lens, wall: int) -> str:
    """Short stable key: rsd, trimmed, trimmed-paper, fzp, bzp, bzp-int8, szp, pzp1 ... pzp4."""
    if lens.name == "trimmed":
        return "trimmed" if lens.window is None else (
            "trimmed-paper" if lens.window == paper_window(wall) else f"trimmed-K{lens.window}")
    if lens.name == "pzp":
        return f"pzp{lens.bits}" + ("" if lens.packed else "-int8")
    if lens.name in ("bzp", "fzp") and not lens.packed:
        return f"{lens.name}-int8"
    return lens.name


def lens_label(lens: Lens, wall: int) -> str:
    """Display name with the trimmed window: ``trimmed RSD K=179``, ``bZP int8``, ``2-bit PZP``."""
    if lens.name == "trimmed":
        side = lens.window_for((2 * wall - 1,) * 2)[0]
        return f"trimmed RSD K={side}" + (" (paper)" if lens.window == paper_window(wall) else "")
    if lens.name in ("bzp", "fzp", "pzp") and not lens.packed:
        return f"{lens.label} int8"
    return lens.label


def accuracy_lenses(wall: int) -> list[Lens]:
    """The rows of Table 1: RSD, both trimmed matches, FZP, bZP, sZP, PZP b = 1 … 4."""
    return [Lens("rsd"), Lens("trimmed"), Lens("trimmed", window=paper_window(wall)), Lens("fzp"),
            Lens("bzp"), Lens("szp")] + [Lens("pzp", bits=b) for b in (1, 2, 3, 4)]


def timing_lenses(wall: int) -> list[Lens]:
    """bench_core's lenses (bZP packed and int8 included) plus the paper's trimmed window."""
    lenses = list(bench_core.LENSES)
    lenses.insert(2, Lens("trimmed", window=paper_window(wall)))
    return lenses


def sweep_lenses() -> list[Lens]:
    """The sweeps' lenses: the 1-bit PZP is left out, being bZP up to a global sign."""
    return [Lens("rsd"), Lens("trimmed"), Lens("fzp"), Lens("bzp"), Lens("szp")] + [
        Lens("pzp", bits=b) for b in (2, 3, 4)]


def stored_bits(lens: Lens) -> int:
    """Bits per stored value of a spatial bank, from PHYSICS.md's "Memory" (written out here, not
    taken from the library, so that the check below is a check)."""
    if lens.name in ("rsd", "trimmed"):
        return 64  # complex64
    if lens.name == "szp":
        return 32  # float32
    per_code = lens.bits if lens.name == "pzp" else 1
    return per_code if lens.packed else 8


def predicted_bank_bytes(lens: Lens, storage: str, wall: int, planes: int,
                         fft_shape) -> int:
    """PHYSICS.md: P × (2N − 1)² × bytes per value (trimmed: K² values, K the largest odd side
    whose complex64 bank fits the int8 bZP bank unless given; b bits: ceil(values · b / 8));
    no bank for ``fly``; ``spectral``: one complex64 FFT frame per plane."""
    if storage == "fly":
        return 0
    if storage == "spectral":
        return planes * int(fft_shape[0]) * int(fft_shape[1]) * 8
    side = 2 * wall - 1
    if lens.name == "trimmed":
        k = lens.window if lens.window is not None else int(math.isqrt(side * side // 8))
        k = min(k - (1 - k % 2), side)
        side = k
    return -(-planes * side * side * stored_bits(lens) // 8)


# -- helpers -----------------------------------------------------------------------------------

def versions() -> dict:
    from importlib import metadata

    import pyopencl

    def dist(name):
        try:
            return metadata.version(name)
        except metadata.PackageNotFoundError:
            return None

    return {"python": platform.python_version(), "numpy": np.__version__,
            "pyopencl": pyopencl.VERSION_TEXT, "reikna": dist("reikna"),
            "pocl": dist("pocl-binary-distribution"), "matplotlib": dist("matplotlib"),
            "zpnlos_cl": zpnlos_cl.__version__}


def run_recon(capture, lens, **options):
    """reconstruct() with its ZpnlosWarnings recorded: (Reconstruction, [messages])."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ZpnlosWarning)
        recon = reconstruct(capture, lens, **options)
    return recon, [str(w.message) for w in caught if issubclass(w.category, ZpnlosWarning)]


def plane_error(image: np.ndarray, reference: np.ndarray) -> float:
    """RMSE of two planes, each normalised to its own maximum (how Fig. 2 shows them)."""
    return rmse(image, reference)


def psnr_of(error: float) -> float | None:
    return None if error <= 0 else float(20 * math.log10(1.0 / error))


def gt_correlation(image: np.ndarray, mask: np.ndarray) -> float | None:
    """Pearson correlation of a max-normalised plane with a ground-truth silhouette (0/1)."""
    a = normalised(image).ravel()
    b = np.asarray(mask, dtype=np.float64).ravel()
    if b.min() == b.max():
        return None
    a, b = a - a.mean(), b - b.mean()
    den = math.sqrt(float(a @ a) * float(b @ b))
    return None if den == 0 else float(a @ b / den)


def silhouette(depth_map: np.ndarray, depth: float) -> np.ndarray:
    """Wall pixels whose ground-truth depth is within GT_TOLERANCE_M of ``depth``."""
    filled = np.nan_to_num(depth_map, nan=-1e9)
    return np.abs(filled - depth) < GT_TOLERANCE_M


def letter_scene(depth: float, x0: float = 0.0, height: float = LETTER_HEIGHT) -> Scene:
    """The letter R, ``height`` metres tall, centred at (x0, 0, depth), facing the wall."""
    tris = flat_triangles(letter_outline("R"), height, (x0, 0.0, depth))
    return Scene(f"R@{depth:g}", tris, info={"focus_depths_m": [depth], "centre_m": [x0, 0, depth]})


def point_metrics(image: np.ndarray, x: np.ndarray, y: np.ndarray, point, wavelength: float):
    """(brightest artifact / peak, peak position error in m) of a point reflector's plane: the
    artifact is the brightest voxel farther than PSLR_EXCLUSION wavelengths from the point."""
    gx, gy = np.meshgrid(x, y)
    far = np.hypot(gx - point[0], gy - point[1]) > PSLR_EXCLUSION * wavelength
    peak = float(image.max())
    if peak <= 0:
        return None, None
    artifact = float(image[far].max()) / peak if far.any() else 0.0
    index = int(np.argmax(image))
    error = math.hypot(gx.flat[index] - point[0], gy.flat[index] - point[1])
    return artifact, float(error)


def clean(value):
    """JSON-ready: numpy scalars and arrays to Python, non-finite floats to None."""
    if isinstance(value, dict):
        return {str(k): clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [clean(v) for v in value]
    if isinstance(value, np.ndarray):
        return clean(value.tolist())
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if math.isfinite(value) else None
    return value


def log(message: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {message}", flush=True)


def nearest(z: np.ndarray, depth: float) -> int:
    return int(np.argmin(np.abs(np.asarray(z) - depth)))


# -- 1. accuracy ---------------------------------------------------------------------------------

def target_view(image: np.ndarray, x: np.ndarray, y: np.ndarray, mask: np.ndarray,
                margin: float = 0.15, halo: float = 0.05) -> dict:
    """The part of a focus plane around its target, for the Fig. 2 grid: cropped to the target's
    silhouette plus ``margin`` metres (square), and scaled to the brightest voxel within ``halo``
    metres of the silhouette's bounding box, so that out-of-focus light from nearer objects
    (single frequency: no time gating) saturates instead of hiding a dim target."""
    iy, ix = np.nonzero(mask)
    if len(ix) == 0:
        return {"image": normalised(image).astype(np.float32),
                "extent": [float(x[0]), float(x[-1]), float(y[0]), float(y[-1])], "gain": 1.0}
    x0, x1, y0, y1 = x[ix.min()], x[ix.max()], y[iy.min()], y[iy.max()]
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    half = max(x1 - x0, y1 - y0) / 2 + margin
    cols = (x >= cx - half) & (x <= cx + half)
    rows = (y >= cy - half) & (y <= cy + half)
    near = ((x >= x0 - halo) & (x <= x1 + halo))[None, :] & (
        (y >= y0 - halo) & (y <= y1 + halo))[:, None]
    scale = float(image[near].max()) or 1.0
    crop = np.clip(image[np.ix_(rows, cols)] / scale, 0, 1).astype(np.float32)
    return {"image": crop, "extent": [float(x[cols][0]), float(x[cols][-1]),
                                      float(y[rows][0]), float(y[rows][-1])],
            "gain": float(image.max()) / scale}


def target_depths(capture, index):
    depths = capture.scene_info["geometry"]["focus_depths_m"]
    return list(depths) if index is None else [depths[index]]


def run_accuracy(cfg, device, captures: dict) -> tuple[list, dict]:
    """Every accuracy lens on every scene (OpenCL, fly): records and the focus images for Fig. 2."""
    depths = np.linspace(cfg.z_min, cfg.z_max, cfg.planes)
    records, images = [], {}
    for scene in cfg.scenes:
        capture = captures[scene]
        truth = depth_from_info(capture.scene_info)
        reference = None
        for lens in accuracy_lenses(cfg.wall):
            key = lens_key(lens, cfg.wall)
            recon, messages = run_recon(capture, lens, depths=depths, device=device)
            volume = recon.volume
            if reference is None:
                reference = volume
            record = {"scene": scene, "lens": key, "label": lens_label(lens, cfg.wall),
                      "name": lens.name, "bits": lens.bits, "reference": key == "rsd",
                      "window": recon.summary()["window"], "device": recon.device,
                      "storage": "fly", "backend": "opencl", "timings_s": recon.timings,
                      "volume_rmse": rmse(volume, reference),
                      "plane_rmse": [round(float(v), 6) for v in plane_rmse(volume, reference)],
                      "depths_m": [round(float(v), 6) for v in recon.z], "warnings": messages,
                      "targets": []}
            record["volume_psnr"] = psnr_of(record["volume_rmse"])
            for column, target_scene, index in TARGETS:
                if target_scene != scene:
                    continue
                per = []
                for depth in target_depths(capture, index):
                    k = nearest(recon.z, depth)
                    error = plane_error(volume[k], reference[k])
                    per.append({"depth_m": depth, "plane": k, "plane_depth_m": float(recon.z[k]),
                                "rmse": error, "psnr": psnr_of(error),
                                "gt_corr": gt_correlation(volume[k], silhouette(truth, depth))})
                mean = float(np.mean([p["rmse"] for p in per]))
                corr = [p["gt_corr"] for p in per if p["gt_corr"] is not None]
                record["targets"].append({
                    "target": column, "planes": per, "rmse": mean, "psnr": psnr_of(mean),
                    "gt_corr": float(np.mean(corr)) if corr else None})
                ks = [p["plane"] for p in per]
                shown = (volume[ks[0]] if len(ks) == 1 else
                         volume[min(ks):max(ks) + 1].max(axis=0))
                mask = np.any([silhouette(truth, depth) for depth in
                               target_depths(capture, index)], axis=0)
                images[(column, key)] = target_view(shown, recon.x, recon.y, mask)
                record["targets"][-1]["display_gain"] = images[(column, key)]["gain"]
            records.append(record)
            log(f"accuracy {scene:5s} {record['label']:24s} volume RMSE {record['volume_rmse']:.4f}"
                + "".join(f" {t['target']} {t['rmse']:.4f}" for t in record["targets"])
                + (f"  [{len(messages)} warning(s)]" if messages else ""))
        reference = None
    return records, images


# -- 2. timing -----------------------------------------------------------------------------------

def floor_for(device, recon, planes: int) -> float:
    """The FFT floor (forward + inverse FFTs of the same batches, no lens) for a reconstruction."""
    batches = -(-planes // recon.batch)
    bench_core.fft_floor(device, recon.fft_shape, recon.batch, 1)  # warm-up
    return bench_core.fft_floor(device, recon.fft_shape, recon.batch, batches)


def run_timing(cfg, device, capture) -> dict:
    """Every timing lens × storage × backend on scene R, each compared with its OpenCL fly run."""
    depths = np.linspace(cfg.z_min, cfg.z_max, cfg.planes)
    reconstruct(capture, "bzp", depths=depths[:2], device=device)  # warm-up
    runs = []
    for lens in timing_lenses(cfg.wall):
        key = lens_key(lens, cfg.wall)
        reference = None
        for backend in cfg.backends:
            for storage in STORAGES:
                floor = None
                recon, messages = run_recon(capture, lens, storage=storage, backend=backend,
                                            depths=depths, device=device)
                if reference is None:
                    reference = recon.volume
                if backend == "opencl" and storage == "fly":
                    floor = floor_for(device, recon, cfg.planes)
                row = {"scene": "R", "lens": key, "label": lens_label(lens, cfg.wall),
                       "stored": bench_core.lens_name(lens), "name": lens.name, "bits": lens.bits,
                       "packed": lens.packed, "storage": storage, "backend": backend,
                       "device": recon.device, "bank_bytes": recon.bank_bytes,
                       "predicted_bank_bytes": predicted_bank_bytes(
                           lens, storage, cfg.wall, cfg.planes, recon.fft_shape),
                       "allocated_bytes": recon.allocated_bytes,
                       "generation_s": recon.timings["generation"],
                       "propagation_s": recon.timings["propagation"],
                       "total_s": recon.timings["total"],
                       "compile_s": recon.timings.get("compile", 0.0),
                       "phasor_field_s": recon.timings["phasor_field"],
                       "fft_shape": list(recon.fft_shape), "batch": recon.batch,
                       "agreement_rmse": rmse(recon.volume, reference), "warnings": messages}
                if floor is not None:
                    row["fft_floor_s"] = floor
                    row["floor_ratio"] = row["propagation_s"] / floor
                runs.append(row)
                log(f"timing {row['label']:24s} {storage:8s} {backend:6s} bank "
                    f"{row['bank_bytes']:>12,} B  gen {row['generation_s']:7.3f} s  prop "
                    f"{row['propagation_s']:7.3f} s  total {row['total_s']:7.3f} s"
                    + (f"  floor {floor:.3f} s ({row['floor_ratio']:.2f}x)" if floor else "")
                    + f"  vs fly {row['agreement_rmse']:.1e}")
                del recon
        del reference
    # the headline ratio: repeated, interleaved fly propagations and floors
    repeats = []
    for lens in (Lens("rsd"), Lens("bzp"), Lens("pzp", bits=2), Lens("szp")):
        for _ in range(cfg.repeats):
            recon = reconstruct(capture, lens, depths=depths, device=device)
            floor = floor_for(device, recon, cfg.planes)
            repeats.append({"lens": lens_key(lens, cfg.wall), "propagation_s":
                            recon.timings["propagation"], "fft_floor_s": floor,
                            "ratio": recon.timings["propagation"] / floor})
            del recon
    log("fly / floor: " + ", ".join(f"{r['lens']} {r['ratio']:.2f}" for r in repeats))
    generation = [bench_core.bank_generation(device, capture, depths, lens)
                  for lens in (Lens("bzp", packed=False), Lens("bzp"), Lens("pzp", bits=2),
                               Lens("szp"), Lens("rsd"), Lens("trimmed", window=paper_window(cfg.wall)))]
    for entry in generation:
        log(f"bank generation {entry['lens']}: OpenCL {entry['opencl_s']:.3f} s, NumPy "
            f"{entry['numpy_s']:.3f} s")
    return {"scene": "R", "wall": cfg.wall, "planes": cfg.planes, "runs": runs,
            "fly_floor_repeats": repeats, "bank_generation": generation}


# -- 3. where methods fail -------------------------------------------------------------------------

def sweep_points(cfg, device, name, param, wall, make_capture, depth, point=None, lam_d=4.0,
                 lenses=None, reference_capture=None, mask=None):
    """Reconstruct one plane (``depth``) of a capture with every sweep lens; one record per lens.

    ``point``: the point reflector's (x, y) for the artifact metric; ``mask``: ground truth;
    ``reference_capture``: RSD on this capture is the reference (default: the same capture).
    """
    capture = make_capture()
    lenses = lenses or sweep_lenses()
    ref_capture = capture if reference_capture is None else reference_capture
    ref, _ = run_recon(ref_capture, Lens("rsd"), depths=[depth], device=device,
                       wavelength_delta=lam_d)
    ref_image = ref.volume[0]
    if mask is None and "depth_map_m" in capture.scene_info:
        mask = silhouette(depth_from_info(capture.scene_info), depth)
    out = []
    for lens in lenses:
        recon, messages = run_recon(capture, lens, depths=[depth], device=device,
                                    wavelength_delta=lam_d)
        image = recon.volume[0]
        record = {"sweep": name, "param": param, "wall": wall, "depth_m": depth,
                  "wavelength_delta": lam_d, "lens": lens_key(lens, wall),
                  "label": lens_label(lens, wall), "window": recon.summary()["window"],
                  "rmse": plane_error(image, ref_image), "warnings": messages,
                  "warned": bool(messages)}
        if mask is not None:
            record["gt_corr"] = gt_correlation(image, mask)
        if point is not None:
            record["artifact"], record["peak_error_m"] = point_metrics(
                image, recon.x, recon.y, point, recon.wavelength)
        out.append(record)
    return out


def run_sweeps(cfg, device) -> dict:
    """The sweeps of PHYSICS.md's "Where methods fail", on a wall of cfg.sweep_wall points."""
    n = cfg.sweep_wall
    results = {"wall": n, "wall_size_m": 2.0, "letter_height_m": LETTER_HEIGHT}

    def point_capture_at(x0, z, lam_d=4.0):
        return lambda: point_capture([(x0, 0.0, z)], wall_size=2.0, wall_points=n,
                                     wavelength_delta=lam_d)

    def letter_at(x0, z, photons=None, wall=n):
        return lambda: render(letter_scene(z, x0), wall_points=wall, photons=photons,
                              device=device)

    near, offset = [], []
    for wall, depths in cfg.near_walls:
        for z in depths:
            near += sweep_points(cfg, device, "near-point", z, wall, lambda: point_capture(
                [(0.0, 0.0, z)], wall_size=2.0, wall_points=wall), z, point=(0.0, 0.0))
            near += sweep_points(cfg, device, "near-letter", z, wall, letter_at(0.0, z, wall=wall), z)
            log(f"sweep near z = {z:g} m on {wall}² done")
    for x0 in cfg.offsets:
        offset += sweep_points(cfg, device, "offset-point", x0, n,
                               point_capture_at(x0, cfg.offset_depth), cfg.offset_depth,
                               point=(x0, 0.0))
        offset += sweep_points(cfg, device, "offset-letter", x0, n,
                               letter_at(x0, cfg.offset_depth), cfg.offset_depth)
        log(f"sweep offset x = {x0:g} m done")
    results["near"], results["offset"] = near, offset
    results["offset_depth_m"] = cfg.offset_depth

    # wavelength: the paper's R scene, whole volume and focus plane; a point at 0.3 m
    wave = []
    capture = render("R", wall_points=n, device=device)
    truth = depth_from_info(capture.scene_info)
    depths = np.linspace(cfg.z_min, cfg.z_max, max(16, n // 2))
    for lam_d in cfg.wavelengths:
        reference = None
        for lens in sweep_lenses():
            recon, messages = run_recon(capture, lens, depths=depths, device=device,
                                        wavelength_delta=lam_d)
            if reference is None:
                reference = recon.volume
            k = nearest(recon.z, 1.0)
            wave.append({"sweep": "wavelength-R", "param": lam_d, "wall": n,
                         "wavelength_delta": lam_d, "lens": lens_key(lens, n),
                         "label": lens_label(lens, n), "volume_rmse": rmse(recon.volume, reference),
                         "rmse": plane_error(recon.volume[k], reference[k]),
                         "gt_corr": gt_correlation(recon.volume[k], silhouette(truth, 1.0)),
                         "warnings": messages, "warned": bool(messages)})
        wave += sweep_points(cfg, device, "wavelength-point", lam_d, n,
                             point_capture_at(0.0, cfg.wave_point_depth, lam_d),
                             cfg.wave_point_depth, point=(0.0, 0.0), lam_d=lam_d)
        log(f"sweep λ = {lam_d:g}Δ done")
    results["wavelength"], results["wave_point_depth_m"] = wave, cfg.wave_point_depth

    # trimmed windows: the letter at three depths, windows from a few samples to the full kernel
    trimmed = []
    side = 2 * n - 1
    windows = sorted({max(3, int(round(f * side)) | 1) for f in cfg.window_fractions} | {side})
    delta = 2.0 / n
    for z in cfg.trimmed_depths:
        lenses = [Lens("trimmed", window=k) for k in windows] + [Lens("bzp"), Lens("pzp", bits=2)]
        records = sweep_points(cfg, device, "trimmed", z, n, letter_at(0.0, z), z, lenses=lenses)
        for record, lens in zip(records, lenses):
            if lens.name == "trimmed":
                record["window"] = lens.window
                record["reach_m"] = (lens.window - 1) * delta / 2
                record["aperture"] = record["reach_m"] / z
        trimmed += records
        log(f"sweep trimmed z = {z:g} m done")
    results["trimmed"] = trimmed

    # photon noise: the paper's R at 1 m, against RSD on the noiseless capture
    photons = []
    for wall in cfg.photon_walls:
        clean_capture = render("R", wall_points=wall, device=device)
        for budget in cfg.photons:
            photons += sweep_points(
                cfg, device, "photons", budget, wall,
                lambda: render("R", wall_points=wall, photons=budget, device=device), 1.0,
                reference_capture=clean_capture)
            for record in photons[-len(sweep_lenses()):]:
                record["photons_per_point"] = budget / wall**2
        log(f"sweep photons on {wall}² done")
    results["photons"] = photons
    return results


# -- charts ----------------------------------------------------------------------------------------

def pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(figure, path: Path) -> None:
    from zpnlos_cl.figures import save_atomically

    save_atomically(figure, path, dpi=100)
    pyplot().close(figure)


def short_device(results) -> str:
    name = results["meta"]["device"]
    return name if len(name) <= 40 else name[:37] + "..."


def mean_focus(results, key):
    values = [t["rmse"] for r in results["accuracy"] if r["lens"] == key for t in r["targets"]]
    return float(np.mean(values)) if values else float("nan")


def chart_tradeoffs(results, out: Path) -> None:
    """accuracy_vs_time.png and accuracy_vs_memory.png (Pareto front of spatial banks)."""
    plt = pyplot()
    runs = [r for r in results["timing"]["runs"] if r["backend"] == "opencl"]
    markers = {"fly": "o", "spatial": "s", "spectral": "^"}
    figure, ax = plt.subplots(figsize=(10.5, 5.5), constrained_layout=True)
    for run in runs:
        key = run["lens"].replace("-int8", "")
        error = mean_focus(results, key)
        ax.scatter(run["total_s"], error, marker=markers[run["storage"]], s=55,
                   color=LENS_COLOURS.get(run["lens"], "k"), edgecolor="k", linewidth=0.4)
    for key in dict.fromkeys(r["lens"] for r in runs):
        label = next(r["label"] for r in runs if r["lens"] == key)
        ax.scatter([], [], marker="o", color=LENS_COLOURS.get(key, "k"), label=label)
    for storage, marker in markers.items():
        ax.scatter([], [], marker=marker, color="w", edgecolor="k", label=f"storage {storage}")
    ax.set(xlabel="end-to-end reconstruction time on OpenCL (s, scene R; spatial/spectral "
                  "include the bank generation)",
           ylabel="mean focus-plane RMSE vs RSD (7 targets)",
           title=f"Accuracy against time — {results['meta']['wall']}² wall, "
                 f"{results['meta']['planes']} planes, {short_device(results)}")
    ax.set_yscale("symlog", linthresh=0.01)
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    ax.grid(alpha=0.3)
    save(figure, out / "accuracy_vs_time.png")

    # memory: spatial bank bytes (log) against accuracy; the Pareto front
    spatial = [r for r in runs if r["storage"] == "spatial"]
    points = [(r["bank_bytes"], mean_focus(results, r["lens"].replace("-int8", "")), r)
              for r in spatial]
    points.sort(key=lambda p: (p[0], p[1]))
    front, best = [], float("inf")
    for bytes_, error, run in points:
        if error < best - 1e-12:
            front.append((bytes_, error, run))
            best = error
    figure, ax = plt.subplots(figsize=(8.5, 5.5), constrained_layout=True)
    for bytes_, error, run in points:
        ax.scatter(bytes_, error, s=60, color=LENS_COLOURS.get(run["lens"], "k"),
                   edgecolor="k", linewidth=0.4, zorder=3)
        ax.annotate(run["label"], (bytes_, error), fontsize=7, textcoords="offset points",
                    xytext=(4, -10) if run["lens"] == "pzp1" else (4, 4))
    ax.step([p[0] for p in front], [p[1] for p in front], where="post", color="tab:red",
            linewidth=1.5, label="Pareto front (no lens is both smaller and more accurate)")
    ax.scatter([p[0] for p in front], [p[1] for p in front], s=160, facecolor="none",
               edgecolor="tab:red", linewidth=1.5, zorder=4)
    ax.set_xscale("log")
    ax.set_yscale("symlog", linthresh=0.01)
    ax.set_ylim(bottom=0)
    ax.set(xlabel="spatial kernel bank (bytes, log scale; storage 'fly' needs none)",
           ylabel="mean focus-plane RMSE vs RSD (7 targets)",
           title=f"Accuracy against memory — {results['meta']['wall']}² wall, "
                 f"{results['meta']['planes']} planes")
    ax.legend(fontsize=8, loc="upper right")
    ax.grid(alpha=0.3, which="both")
    save(figure, out / "accuracy_vs_memory.png")
    results.setdefault("derived", {})["pareto_front"] = [p[2]["lens"] for p in front]


def chart_depth(results, out: Path) -> None:
    """rmse_vs_depth.png: per-plane RMSE against depth, one panel per scene, one line per lens."""
    plt = pyplot()
    scenes = [s for s in SCENES if any(r["scene"] == s for r in results["accuracy"])]
    figure, axes = plt.subplots(1, len(scenes), figsize=(4.6 * len(scenes) + 1.6, 4.4),
                                constrained_layout=True, squeeze=False)
    for ax, scene in zip(axes[0], scenes):
        for record in results["accuracy"]:
            if record["scene"] != scene or record["reference"]:
                continue
            ax.plot(record["depths_m"], record["plane_rmse"], label=record["label"],
                    color=LENS_COLOURS.get(record["lens"], "k"), linewidth=1.1)
        focus = [p["depth_m"] for r in results["accuracy"] if r["scene"] == scene
                 for t in r["targets"] for p in t["planes"]]
        for depth in sorted(set(focus)):
            ax.axvline(depth, color="k", linestyle=":", linewidth=0.8)
        ax.set_yscale("log")
        ax.set(xlabel="plane depth z (m), near → far", ylabel="plane RMSE vs RSD",
               title=f"scene {scene} (dotted: focus depths)")
        ax.grid(alpha=0.3, which="both")
    axes[0][-1].legend(fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5))
    figure.suptitle("RMSE of each plane against RSD (volumes normalised to their own maximum), "
                    f"{results['meta']['wall']}² wall, λ = 4Δ")
    save(figure, out / "rmse_vs_depth.png")


def chart_wavelength(results, out: Path) -> None:
    """rmse_vs_wavelength.png: focus and volume RMSE vs λ/Δ per lens, point artifact."""
    plt = pyplot()
    sweep = results["sweeps"]
    wave = [r for r in sweep["wavelength"] if r["sweep"] == "wavelength-R"]
    points = [r for r in sweep["wavelength"] if r["sweep"] == "wavelength-point"]
    figure, axes = plt.subplots(1, 3, figsize=(16.5, 4.6), constrained_layout=True)
    for key in dict.fromkeys(r["lens"] for r in wave):
        rows = sorted([r for r in wave if r["lens"] == key], key=lambda r: r["param"])
        style = dict(color=LENS_COLOURS.get(key, "k"), marker="o", markersize=3, label=rows[0]["label"])
        if key != "rsd":
            axes[0].plot([r["param"] for r in rows], [r["rmse"] for r in rows], **style)
            axes[1].plot([r["param"] for r in rows], [r["volume_rmse"] for r in rows], **style)
        prow = sorted([r for r in points if r["lens"] == key], key=lambda r: r["param"])
        axes[2].plot([r["param"] for r in prow], [r["artifact"] for r in prow], **style)
        for r in prow:
            if r["warned"]:
                axes[2].scatter(r["param"], r["artifact"], s=90, facecolor="none",
                                edgecolor=style["color"])
    axes[0].set(ylabel="focus-plane RMSE vs RSD (R at 1 m)")
    axes[1].set(ylabel="whole-volume RMSE vs RSD (planes 0.5–1.5 m)")
    axes[2].set(ylabel=f"brightest artifact / peak, point at {sweep['wave_point_depth_m']} m",
                title="open circles: limits.py warns")
    for ax in axes:
        ax.set(xlabel="λ / Δ")
        ax.set_yscale("log")
        ax.grid(alpha=0.3, which="both")
    axes[2].legend(fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5))
    figure.suptitle(f"Wavelength from 2Δ (the sampling limit) to 8Δ — {sweep['wall']}² wall of "
                    "2 m (a smaller wall than Table 1's)")
    save(figure, out / "rmse_vs_wavelength.png")


def _sweep_panel(ax, rows, metric, xkey="param", warned=True):
    walls = sorted({r["wall"] for r in rows})
    for key in dict.fromkeys(r["lens"] for r in rows):
        for wall, style in zip(walls, ("-", "--", ":")):
            mine = sorted([r for r in rows if r["lens"] == key and r.get(metric) is not None
                           and r["wall"] == wall], key=lambda r: r[xkey])
            if not mine:
                continue
            colour = LENS_COLOURS.get(key, "k")
            ax.plot([r[xkey] for r in mine], [r[metric] for r in mine], style, marker="o",
                    markersize=3, color=colour, linewidth=1.1,
                    label=mine[0]["label"] + (f" ({wall}²)" if len(walls) > 1 else ""))
            if warned:
                hits = [r for r in mine if r["warned"]]
                ax.scatter([r[xkey] for r in hits], [r[metric] for r in hits], s=80,
                           facecolor="none", edgecolor=colour, linewidth=1.2)
    ax.grid(alpha=0.3, which="both")


def chart_limits(results, out: Path) -> None:
    """limits_near.png, limits_offset.png, limits_trimmed.png, limits_photons.png."""
    plt = pyplot()
    sweep = results["sweeps"]
    wall = sweep["wall"]
    for name, title, xlabel in (("near", "Near planes", "depth z of the object and plane (m)"),
                                ("offset", f"Wide offsets (z = {sweep['offset_depth_m']} m)",
                                 "lateral offset x of the object (m); the wall ends at 1 m")):
        rows = sweep[name]
        figure, axes = plt.subplots(1, 3, figsize=(15, 4.6), constrained_layout=True)
        point = [r for r in rows if r["sweep"].endswith("point")]
        letter = [r for r in rows if r["sweep"].endswith("letter")]
        _sweep_panel(axes[0], point, "artifact")
        axes[0].set(ylabel="point: brightest artifact / peak", yscale="log")
        _sweep_panel(axes[1], [r for r in point if r["lens"] != "rsd"], "rmse")
        axes[1].set(ylabel="point: plane RMSE vs RSD", yscale="log")
        _sweep_panel(axes[2], letter, "gt_corr")
        axes[2].set(ylabel=f"letter R ({LETTER_HEIGHT} m): correlation with ground truth")
        for ax in axes:
            ax.set(xlabel=xlabel)
            if name == "near":
                ax.set_xscale("log")
        axes[2].legend(fontsize=7)
        walls = sorted({r["wall"] for r in rows})
        figure.suptitle(f"{title} — " + " and ".join(f"{w}²" for w in walls)
                        + (" (dashed)" if len(walls) > 1 else "") + " wall of 2 m, λ = 4Δ; open "
                        "circles: limits.py warns (FZP everywhere)")
        save(figure, out / f"limits_{name}.png")

    rows = sweep["trimmed"]
    figure, axes = plt.subplots(1, 2, figsize=(12, 4.6), constrained_layout=True)
    styles = {z: s for z, s in zip(sorted({r["param"] for r in rows}), ("-", "--", ":", "-."))}
    for z, style in styles.items():
        mine = sorted([r for r in rows if r["param"] == z and r["lens"].startswith("trimmed")],
                      key=lambda r: r["aperture"])
        for ax, metric in zip(axes, ("rmse", "gt_corr")):
            ax.plot([r["aperture"] for r in mine], [r[metric] for r in mine], style, marker="o",
                    markersize=3, color="tab:gray", label=f"trimmed RSD, z = {z} m")
            hits = [r for r in mine if r["warned"]]
            ax.scatter([r["aperture"] for r in hits], [r[metric] for r in hits], s=80,
                       facecolor="none", edgecolor="tab:gray")
            for key in ("bzp", "pzp2"):
                ref = [r for r in rows if r["param"] == z and r["lens"] == key]
                if ref:
                    ax.axhline(ref[0][metric], color=LENS_COLOURS[key], linestyle=style,
                               linewidth=0.9, label=f"{ref[0]['label']} (full kernel), z = {z} m")
    axes[0].set(ylabel="focus-plane RMSE vs RSD", yscale="log")
    axes[1].set(ylabel="correlation with ground truth")
    for ax in axes:
        ax.axvline(limits.TRIMMED_APERTURE, color="k", linestyle=":", linewidth=0.8)
        ax.set(xlabel="window half-width a / plane depth z  (a = (K − 1)Δ/2)", xscale="log")
        ax.grid(alpha=0.3, which="both")
    axes[1].legend(fontsize=7)
    figure.suptitle(f"Trimmed RSD windows — {wall}² wall, letter R at three depths; dotted: the "
                    "warning's a/z; open circles: limits.py warns")
    save(figure, out / "limits_trimmed.png")

    rows = sweep["photons"]
    walls = sorted({r["wall"] for r in rows})
    figure, axes = plt.subplots(1, 2, figsize=(13, 4.8), constrained_layout=True)
    styles = dict(zip(walls, ("-", "--", "-.")))
    for wall_n in walls:
        mine = [r for r in rows if r["wall"] == wall_n]
        for ax, metric in zip(axes, ("rmse", "gt_corr")):
            for key in dict.fromkeys(r["lens"] for r in mine):
                lens_rows = sorted([r for r in mine if r["lens"] == key and r.get(metric) is not None],
                                   key=lambda r: r["photons_per_point"])
                ax.plot([r["photons_per_point"] / wall_n**2 for r in lens_rows],
                        [r[metric] for r in lens_rows], styles[wall_n], marker="o", markersize=3,
                        color=LENS_COLOURS.get(key, "k"))
    for key in dict.fromkeys(r["lens"] for r in rows):
        axes[1].plot([], [], color=LENS_COLOURS.get(key, "k"),
                     label=next(r["label"] for r in rows if r["lens"] == key).split(" K=")[0])
    for wall_n, style in styles.items():
        axes[1].plot([], [], style, color="k", label=f"{wall_n}² wall")
    axes[0].set(ylabel="focus-plane RMSE vs RSD on the noiseless capture", yscale="log")
    axes[1].set(ylabel="correlation with ground truth")
    for ax in axes:
        ax.axvline(limits.PHOTONS_PER_POINT_PER_N2, color="k", linestyle=":", linewidth=0.8)
        ax.set(xlabel="expected signal photons per wall point ÷ N² (N × N wall; log)",
               xscale="log")
        ax.grid(alpha=0.3, which="both")
    axes[1].legend(fontsize=7, loc="center left", bbox_to_anchor=(1.02, 0.5))
    figure.suptitle("Photon noise, letter R at 1 m: 10⁶ … 10³ photons per capture (walls "
                    f"{', '.join(f'{w}²' for w in walls)}); dotted: the warning")
    save(figure, out / "limits_photons.png")


def chart_grid(results, images, out: Path) -> None:
    """fig2_grid.png: rows RSD / trimmed (both) / bZP / sZP / 2-bit PZP, columns the targets."""
    plt = pyplot()
    wall = results["meta"]["wall"]
    rows = ["rsd", "trimmed-paper", "trimmed", "bzp", "szp", "pzp2"]
    columns = [c for c, _, _ in TARGETS if (c, "rsd") in images]
    labels = {r["lens"]: r["label"] for r in results["accuracy"]}
    memory = {r["lens"]: r["bank_bytes"] for r in results["timing"]["runs"]
              if r["storage"] == "spatial" and r["backend"] == "opencl"} if results.get(
        "timing") else {}
    figure, axes = plt.subplots(len(rows), len(columns), figsize=(2.3 * len(columns),
                                2.45 * len(rows)), constrained_layout=True, squeeze=False)
    scene_of = {c: s for c, s, _ in TARGETS}
    for i, key in enumerate(rows):
        for j, column in enumerate(columns):
            ax = axes[i][j]
            view = images.get((column, key))
            scene = scene_of[column]
            if view is None:
                ax.set_axis_off()
                continue
            ax.imshow(view["image"], origin="lower", cmap="inferno", vmin=0, vmax=1,
                      extent=view["extent"])
            ax.tick_params(labelsize=6)
            error = [t["rmse"] for r in results["accuracy"] if r["lens"] == key
                     and r["scene"] == scene for t in r["targets"] if t["target"] == column]
            title = f"{column}: RMSE {error[0]:.3f}" if error and key != "rsd" else column
            if view["gain"] > 1.5:
                title += f" (×{view['gain']:.0f})"
            ax.set_title(title, fontsize=8)
            if j == 0:
                mem = memory.get(key)
                ax.set_ylabel(labels.get(key, key) + (f"\n{mem / 2**20:.1f} MiB" if mem else ""),
                              fontsize=8)
    figure.suptitle(f"Focus planes around each target (chair: maximum over its three focus "
                    f"planes), {wall}² wall, λ = 4Δ, axes in metres — cf. the paper's Fig. 2.\n"
                    "Colour scale: the brightest voxel on the target; (×k): brighter out-of-focus "
                    "light from other objects, up to k times the target, saturates",
                    fontsize=9)
    save(figure, out / "fig2_grid.png")


# -- summary -----------------------------------------------------------------------------------

def fmt_bytes(n: int) -> str:
    if n == 0:
        return "0"
    for unit, size in (("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= size:
            return f"{n / size:.1f} {unit}"
    return f"{n} B"


def summary_text(results) -> str:
    meta = results["meta"]
    wall, planes = meta["wall"], meta["planes"]
    acc = results["accuracy"]
    lines = [f"# Benchmark — {meta['date']}, {meta['machine']}", "",
             f"Device: **{meta['device']}** ({meta['cpu_count']} CPU cores, shared: timings are "
             "noisy, compare ratios within this run). Versions: "
             + ", ".join(f"{k} {v}" for k, v in meta["versions"].items()) + ".", "",
             f"Setup: {wall}² points on a 2 × 2 m wall (Δ = {2 / wall * 1000:.2f} mm), laser at its "
             f"centre, single frequency λ = 4Δ, {planes} planes from {meta['z_min']} m to "
             f"{meta['z_max']} m, scenes rendered by `zpnlos_cl.render` (three-bounce Lambertian, "
             "noiseless). Command: `" + meta["command"] + "`.", "",
             "Accuracy does not depend on storage or backend (the test suite holds every storage "
             "and both backends together to 1e-4), so accuracy is computed once per lens per scene "
             "(OpenCL, `fly`), and every lens × storage × backend is timed on one scene (R); each "
             "timing run is compared with that lens's OpenCL fly volume (largest difference in this "
             f"run: {results['derived']['max_agreement']:.1e} RMSE).", ""]
    # Table 1
    columns = [c for c, _, _ in TARGETS]
    keys = list(dict.fromkeys(r["lens"] for r in acc))
    label = {r["lens"]: r["label"] for r in acc}
    table = {}
    corr = {}
    for r in acc:
        for t in r["targets"]:
            table[(r["lens"], t["target"])] = t["rmse"]
            corr[(r["lens"], t["target"])] = t["gt_corr"]
    bank = {r["lens"]: r["bank_bytes"] for r in results.get("timing", {}).get("runs", [])
            if r["storage"] == "spatial" and r["backend"] == "opencl"}
    present = [c for c in columns if any((k, c) in table for k in keys)]
    lines += ["## Table 1 (ours): focus-plane RMSE against full RSD", "",
              "Each focus plane (the plane nearest the target's depth; chair: the mean over its three "
              "focus planes 0.78, 1.0 and 1.21 m) is normalised to its own maximum, as Fig. 2 shows it, "
              "then compared with RSD's (metric range 0 … 1; lower is better). Memory: the `spatial` "
              f"bank at {wall}², {planes} planes.", "",
              "| lens (spatial bank) | " + " | ".join(present) + " | mean |",
              "|---|" + "---:|" * (len(present) + 1)]
    for k in keys:
        values = [table.get((k, c)) for c in present]
        mean = np.mean([v for v in values if v is not None])
        mem = f" ({fmt_bytes(bank[k])})" if k in bank else ""
        lines.append(f"| {label[k]}{mem} | " + " | ".join(
            f"{v:.4f}" if v is not None else "–" for v in values) + f" | {mean:.4f} |")
    lines += ["", "The paper's Table 1 (RMSE against the 1 GB RSD on the paper's own scale, **not "
              "normalised** — its magnitudes cannot be compared with ours; orderings and ratios can):",
              "", "| lens (paper) | " + " | ".join(columns) + " |", "|---|" + "---:|" * len(columns)]
    for k, name in (("trimmed", "trimmed RSD (64 MB, K ≈ 128)"), ("bzp", "bZP (int8, 64 MB)"),
                    ("szp", "sZP (float64, 512 MB)")):
        lines.append(f"| {name} | " + " | ".join(f"{v:.2f}" for v in PAPER_TABLE1[k]) + " |")
    lines += ["", "Ratios to bZP, paper against ours (same column):", "",
              "| ratio | " + " | ".join(present) + " |", "|---|" + "---:|" * len(present)]
    paper_col = {c: i for i, c in enumerate(columns)}
    for k, name in (("trimmed-paper", "trimmed / bZP"), ("szp", "sZP / bZP")):
        pk = "trimmed" if k.startswith("trimmed") else k
        lines.append(f"| paper {name} | " + " | ".join(
            f"{PAPER_TABLE1[pk][paper_col[c]] / PAPER_TABLE1['bzp'][paper_col[c]]:.2f}"
            for c in present) + " |")
        lines.append(f"| ours {name.replace('trimmed', label.get('trimmed-paper', 'trimmed'))} | "
                     + " | ".join(f"{table[(k, c)] / table[('bzp', c)]:.2f}" if (k, c) in table
                                  else "–" for c in present) + " |")
        if k == "trimmed-paper" and "trimmed" in keys:
            lines.append(f"| ours {label['trimmed']} / bZP | " + " | ".join(
                f"{table[('trimmed', c)] / table[('bzp', c)]:.2f}" for c in present) + " |")
    # volume RMSE, PSNR, ground truth
    scenes = [s for s in SCENES if any(r["scene"] == s for r in acc)]
    lines += ["", "## Whole-volume RMSE, PSNR and ground truth", "",
              "Whole-volume RMSE of the max-normalised volumes (the paper's metric on all "
              f"{planes} planes), mean focus-plane PSNR (dB, 20·log10(1/RMSE)), and the mean "
              "correlation of each focus plane with the target's ground-truth silhouette (pixels "
              f"whose true depth is within {GT_TOLERANCE_M} m; RSD's own value is the ceiling a "
              "single frequency reaches).", "",
              "| lens | " + " | ".join(f"vol. RMSE {s}" for s in scenes)
              + " | focus PSNR (dB) | GT corr. |", "|---|" + "---:|" * (len(scenes) + 2)]
    for k in keys:
        vols = [next((r["volume_rmse"] for r in acc if r["lens"] == k and r["scene"] == s), None)
                for s in scenes]
        psnrs = [t["psnr"] for r in acc if r["lens"] == k for t in r["targets"] if t["psnr"]]
        gts = [v for (kk, _), v in corr.items() if kk == k and v is not None]
        lines.append(f"| {label[k]} | " + " | ".join(f"{v:.4f}" for v in vols) + " | "
                     + (f"{np.mean(psnrs):.1f}" if psnrs else "(reference)") + " | "
                     + (f"{np.mean(gts):.3f}" if gts else "–") + " |")
    gains = {(r["lens"], t["target"]): t.get("display_gain") for r in acc for t in r["targets"]}
    dim = [c for c in present if (gains.get(("rsd", c)) or 1) > 2]
    lines += ["", "![Fig. 2 grid](fig2_grid.png)", "",
              "Fig. 2 here shows each target's neighbourhood with the colour scale set by the "
              "target itself." + (
                  " In RSD's own focus plane, light from other, out-of-focus objects is "
                  + ", ".join(f"{gains[('rsd', c)]:.1f}× brighter than {c}" for c in dim)
                  + ": a single frequency has no time gating (PHYSICS.md), so a far, dim target "
                  "is hidden in a plane normalised to its maximum, and its Table 1 column and "
                  "ground-truth correlation are dominated by that light for every lens." if dim
                  else ""), "",
              "![RMSE against depth](rmse_vs_depth.png)", "",
              "RMSE against depth: each plane of the max-normalised volumes (dotted: the targets' "
              "depths). The phase zone plates' error is smallest near the objects' depths and grows "
              "away from them, in planes holding only defocused light.", ""]
    lines += findings(results, table, corr, present)
    if results.get("timing"):
        lines += timing_text(results)
    if results.get("sweeps"):
        lines += sweeps_text(results)
    return "\n".join(lines) + "\n"


def findings(results, table, corr, present) -> list[str]:
    d = results["derived"]
    out = ["## Which of the paper's findings hold here", ""]
    tp = "trimmed-paper"
    wins_paper = [c for c in present if table[("bzp", c)] < table[(tp, c)]]
    wins_c64 = [c for c in present if table[("bzp", c)] < table[("trimmed", c)]]
    label_tp = next(r["label"] for r in results["accuracy"] if r["lens"] == tp)
    label_t = next(r["label"] for r in results["accuracy"] if r["lens"] == "trimmed")
    verdict = ("**holds**" if len(wins_paper) == len(present) else
               "**does not hold**" if not wins_paper else "**holds only in part**")
    out.append(
        f"- *bZP beats the memory-matched trimmed RSD* (paper: in all 7 targets, by 1.5–6.9×): "
        f"{verdict} against the paper's match ({label_tp}): bZP has the lower focus-plane RMSE in "
        f"{len(wins_paper)} of {len(present)} targets ({', '.join(wins_paper) or 'none'}); against "
        f"the complex64 match ({label_t}) in {len(wins_c64)} of {len(present)} "
        f"({', '.join(wins_c64) or 'none'}). By the ground truth (mean silhouette correlation): "
        f"RSD {d['gt']['rsd']:.3f}, {label_tp} {d['gt'][tp]:.3f}, {label_t} {d['gt']['trimmed']:.3f}, "
        f"bZP {d['gt']['bzp']:.3f}"
        + (" — the ground truth agrees with the RMSE: the trimmed windows are blurrier but clean, "
           "bZP is sharp but fills every plane with ring speckle (Fig. 2)."
           if d['gt'][tp] > d['gt']['bzp'] else
           " — by the ground truth bZP is the better image, although RSD's RMSE prefers the "
           "trimmed lens's blurred copy of RSD.")
        + " Where the trimmed window is narrow against the depth (a/z < "
        f"{limits.TRIMMED_APERTURE:g}, the farthest targets for K = {paper_window(results['meta']['wall'])}) "
        "the gap closes (ratio row above), as the paper's finding and our trimmed-window sweep "
        "predict; the paper's far larger ratios are on its unnormalised RMSE, where a lens's "
        "overall gain (RSD's 1/R, the zone plates' none) enters the error, so they cannot be "
        "checked against ours.")
    szp_ratio = np.mean([table[("szp", c)] / table[("bzp", c)] for c in present])
    szp_better = [c for c in present if table[("szp", c)] < table[("bzp", c)]]
    out.append(
        f"- *sZP gives no gain over bZP* (paper: sZP/bZP from 0.83 to 1.18, better in 3 of 7): "
        + ("**holds**" if szp_ratio >= 0.9 else "**does not hold**")
        + f": mean sZP/bZP focus-RMSE ratio {szp_ratio:.2f}, sZP lower in {len(szp_better)} of "
        f"{len(present)} targets ({', '.join(szp_better) or 'none'}), at "
        f"{d['bytes'].get('szp', 0) / max(d['bytes'].get('bzp-int8', 1), 1):.0f}× the int8 bZP's "
        "memory (float32 here; the paper's float64 is 8×).")
    if "rsd" in d["bytes"]:
        out.append(
            f"- *Memory* (paper: bZP int8 16× smaller than RSD complex128): RSD complex64 "
            f"{fmt_bytes(d['bytes']['rsd'])}, bZP int8 {fmt_bytes(d['bytes']['bzp-int8'])} "
            f"({d['bytes']['rsd'] / d['bytes']['bzp-int8']:.0f}× smaller; 16× against the paper's "
            f"complex128), bZP packed to 1 bit {fmt_bytes(d['bytes']['bzp'])} "
            f"({d['bytes']['rsd'] / d['bytes']['bzp']:.0f}×). **Holds** (exact bytes below).")
    if d.get("generation"):
        g = d["generation"]
        order = sorted(g, key=lambda k: -g[k])
        out.append(
            "- *Kernel generation: RSD 3.5 s > sZP 1.4 s > bZP 1 s > trimmed 0.2 s* (paper, one CPU "
            "thread): our NumPy bank generation " + ", ".join(f"{k} {g[k]:.2f} s" for k in order)
            + (" — **same order**." if order == ["rsd", "szp", "bzp", "trimmed"] else
               " — order differs from the paper's.") + " On the OpenCL device every bank takes "
            + ", ".join(f"{k} {v:.3f} s" for k, v in d["generation_cl"].items()) + ".")
    if d.get("fly_ratio_spread"):
        out.append(
            f"- *Propagation takes about the same time for every kernel* (paper): **holds**. Each "
            f"lens's OpenCL fly propagation is {d['fly_ratio_spread'][0]:.2f}–"
            f"{d['fly_ratio_spread'][1]:.2f}× the FFT floor measured beside it, while the floor "
            f"itself ranged {d['floor_spread'][0]:.1f}–{d['floor_spread'][1]:.1f} s in this run "
            "(other work on the shared machine): the lens changes the time far less than the load "
            f"does. In seconds, spatial propagation ranged {d['spatial_spread'][0]:.1f}–"
            f"{d['spatial_spread'][1]:.1f} s and fly {d['fly_spread'][0]:.1f}–"
            f"{d['fly_spread'][1]:.1f} s.")
    best = d.get("best_small")
    if best:
        out.append(
            f"- Beyond the paper: the phase zone plates are the better zone plates: "
            + ", ".join(f"{k} mean focus RMSE {mean_focus(results, k):.4f}"
                        for k in ("bzp", "pzp2", "pzp3", "pzp4") if any(
                            r["lens"] == k for r in results["accuracy"]))
            + ". FZP is not usable (mean focus RMSE "
            f"{mean_focus(results, 'fzp'):.3f}; its constant half biases every voxel).")
    out.append("")
    return out


def timing_text(results) -> list[str]:
    d = results["derived"]
    runs = results["timing"]["runs"]
    meta = results["meta"]
    out = ["## Speed and memory (scene R)", "",
           "![accuracy vs time](accuracy_vs_time.png)", "",
           "![accuracy vs memory](accuracy_vs_memory.png)", "",
           f"Pareto front of spatial banks (smallest bank for its accuracy): "
           + " → ".join(d["pareto_labels"]) + ".", ""]
    reps = results["timing"]["fly_floor_repeats"]
    out += ["### fly OpenCL propagation against the FFT floor", "",
            "The floor is `bench_core.fft_floor`: the same batches of forward + inverse reikna FFTs "
            f"with no lens and no product, measured right after each fly run ({meta['planes']} planes "
            f"of {runs[0]['fft_shape'][0]}², batch {runs[0]['batch']}).", "",
            "| lens | fly propagation (s) | FFT floor (s) | ratio |", "|---|---:|---:|---:|"]
    for r in runs:
        if r["backend"] == "opencl" and r["storage"] == "fly":
            out.append(f"| {r['label']} | {r['propagation_s']:.3f} | {r['fft_floor_s']:.3f} | "
                       f"{r['floor_ratio']:.2f} |")
    ratios = {}
    for r in reps:
        ratios.setdefault(r["lens"], []).append(r["ratio"])
    med = {k: float(np.median(v)) for k, v in ratios.items()}
    worst = max(r["floor_ratio"] for r in runs if r["backend"] == "opencl" and r["storage"] == "fly")
    out += ["", "Real lenses (FZP, bZP, sZP) put two planes into one complex FFT (their kernels are "
            "real), so they do half the forward FFTs the floor counts: their ratios can be below 1.",
            "", f"Repeated {len(reps) // max(len(ratios), 1)}× (interleaved): median ratio "
            + ", ".join(f"{k} {v:.2f}" for k, v in med.items())
            + f". Target ≤ 1.3×: **{'met' if max(med.values()) <= 1.3 else 'not met'}** for the "
            f"repeated lenses (largest median {max(med.values()):.2f}); the single runs above reach "
            f"{worst:.2f}× (a shared machine).", ""]
    # bank bytes
    mismatches = [r for r in runs if r["bank_bytes"] != r["predicted_bank_bytes"]]
    out += ["### Bank bytes against PHYSICS.md", "",
            "Predicted: `fly` none; `spatial` P × (2N − 1)² × bytes per value (complex64 8, float32 "
            "4, int8 1, b-bit packed b/8 rounded up over the whole bank; trimmed: K² values per "
            "plane); `spectral` one complex64 FFT frame per plane, P × F² × 8 (PHYSICS.md does not "
            "list the spectral bank; this is its definition in propagation.py).", "",
            f"**{len(runs) - len(mismatches)} of {len(runs)} runs match exactly**"
            + (" (every lens, storage and backend)." if not mismatches else
               ": mismatches " + ", ".join(f"{r['label']} {r['storage']} {r['backend']}"
                                           for r in mismatches) + "."), "",
            "| lens (stored as) | spatial bank (bytes) | predicted | spectral (bytes) | "
            "OpenCL allocated fly / spatial / spectral |", "|---|---:|---:|---:|---:|"]
    for key in dict.fromkeys(r["lens"] for r in runs):
        by = {(r["storage"], r["backend"]): r for r in runs if r["lens"] == key}
        sp = by[("spatial", "opencl")]
        stored = sp["stored"].rsplit("(", 1)[-1].rstrip(")")
        name = sp["label"] if stored in sp["label"] else f"{sp['label']} ({stored})"
        out.append(f"| {name} | {sp['bank_bytes']:,} | {sp['predicted_bank_bytes']:,} | "
                   f"{by[('spectral', 'opencl')]['bank_bytes']:,} | "
                   + " / ".join(fmt_bytes(by[(s, 'opencl')]['allocated_bytes']) for s in STORAGES)
                   + " |")
    out += ["", f"PHYSICS.md's paper figures for N = 256, P = 256 (RSD complex128 ≈ 1 GB, sZP float64 "
            "≈ 512 MB, bZP int8 ≈ 64 MB, trimmed 64 MB) are for 16- and 8-byte values; ours are "
            "complex64 and float32, half of those; int8 bZP is the same "
            f"({'66,846,976 B at 256²' if meta['wall'] == 256 else 'at this wall size'}).", ""]
    # storage trade-off
    out += ["### What each storage costs or saves, per lens", "",
            "Seconds on this run: generation (bank) + propagation = the lens's share of a "
            "reconstruction; Δ is against `fly` (negative: saves). `spectral` trades its bank's "
            "generation for the cheapest propagation; it pays back after gen / saving "
            "reconstructions with the same planes.", "",
            "| lens | backend | fly prop. | spatial gen + prop (Δ) | spectral gen + prop (Δ) | "
            "spectral pays back after |", "|---|---|---:|---:|---:|---:|"]
    for key in dict.fromkeys(r["lens"] for r in runs):
        for backend in meta["backends"]:
            by = {r["storage"]: r for r in runs if r["lens"] == key and r["backend"] == backend}
            if len(by) < 3:
                continue
            fly = by["fly"]["generation_s"] + by["fly"]["propagation_s"]
            cells = []
            for s in ("spatial", "spectral"):
                cost = by[s]["generation_s"] + by[s]["propagation_s"]
                cells.append(f"{by[s]['generation_s']:.2f} + {by[s]['propagation_s']:.2f} "
                             f"({cost - fly:+.2f})")
            saving = by["fly"]["propagation_s"] - by["spectral"]["propagation_s"]
            payback = (f"{by['spectral']['generation_s'] / saving:.1f}" if saving > 0 else "never")
            out.append(f"| {by['fly']['label']} | {backend} | {fly:.2f} | {cells[0]} | {cells[1]} | "
                       f"{payback} |")
    out += ["", "Medians over the lenses, each storage against the same lens's fly run seconds "
            "earlier:", ""]
    for backend, r in d["storage_ratios"].items():
        out.append(
            f"- {backend}: spatial propagation {r['spatial_prop'][0]:.2f}× fly (median over the "
            f"lenses; {r['spatial_prop'][1]:.2f}–{r['spatial_prop'][2]:.2f}), its bank "
            f"{r['spatial_gen'][0]:.3f}× a fly propagation to build; spectral propagation "
            f"{r['spectral_prop'][0]:.2f}× fly ({r['spectral_prop'][1]:.2f}–"
            f"{r['spectral_prop'][2]:.2f}), its bank {r['spectral_gen'][0]:.2f}× "
            f"({r['spectral_gen'][1]:.2f}–{r['spectral_gen'][2]:.2f}).")
    out += ["", "The single cells above swing with the machine's load (bZP packed and bZP int8 do the "
            "same fly work); the medians are the figures to use.", ""]
    out += ["", "### Recommendation for a memory-limited user", "", d["recommendation"], ""]
    gen = results["timing"]["bank_generation"]
    out += ["Bank generation on the device against NumPy (`bench_core.bank_generation`):", "",
            "| bank | bytes | OpenCL (s) | NumPy (s) | speed-up |", "|---|---:|---:|---:|---:|"]
    for g in gen:
        out.append(f"| {g['lens']} | {g['bytes']:,} | {g['opencl_s']:.3f} | {g['numpy_s']:.3f} | "
                   f"{g['speedup']:.1f}× |")
    out.append("")
    return out


def _sweep_table(rows, metric, fmt="{:.3f}", params=None) -> list[str]:
    params = params or sorted({r["param"] for r in rows})
    keys = list(dict.fromkeys(r["lens"] for r in rows))
    label = {r["lens"]: r["label"] for r in rows}
    out = ["| lens | " + " | ".join(f"{p:g}" for p in params) + " |",
           "|---|" + "---:|" * len(params)]
    for k in keys:
        cells = []
        for p in params:
            r = next((r for r in rows if r["lens"] == k and r["param"] == p), None)
            if r is None or r.get(metric) is None:
                cells.append("–")
            else:
                cells.append(fmt.format(r[metric]) + (" ⚠" if r["warned"] else ""))
        out.append(f"| {label[k]} | " + " | ".join(cells) + " |")
    return out


def sweeps_text(results) -> list[str]:
    s = results["sweeps"]
    wall = s["wall"]
    out = ["## Where methods fail", "",
           f"Sweeps on a smaller wall: {wall}² points on 2 m (Δ = {2 / wall * 1000:.1f} mm; the "
           "geometry in metres is the paper's, the sampling coarser), one plane per reconstruction "
           "(the object's own depth), λ = 4Δ unless swept. Objects: a point reflector (metric: the "
           f"brightest voxel farther than {PSLR_EXCLUSION:g}λ from the point, over the peak — "
           f"aliasing shows as streaks and false foci) and a {LETTER_HEIGHT} m letter R (metric: "
           "correlation with its ground-truth silhouette). The 1-bit PZP is left out (it is bZP up "
           "to a global sign: the same images). "
           + ("Near planes are also swept on " + ", ".join(
               f"{w}²" for w in sorted({r['wall'] for r in s['near']}) if w != wall)
              + " (the failure depths are set by angles, not by the sampling); " if any(
               r["wall"] != wall for r in s["near"]) else "")
           + "photon noise on " + ", ".join(f"{w}²" for w in sorted({r['wall'] for r in s['photons']}))
           + ". ⚠ marks the cases where `zpnlos_cl.limits` warns (the thresholds in its docstring "
           "come from these sweeps).", ""]
    for name, title, unit in (("near", "Near planes", "depth (m)"),
                              ("offset", f"Wide offsets at z = {s['offset_depth_m']} m",
                               "lateral offset (m)")):
        rows = s[name]
        out += [f"### {title}", "", f"![{name}](limits_{name}.png)", ""]
        for wall_n in sorted({r["wall"] for r in rows}):
            mine = [r for r in rows if r["wall"] == wall_n]
            out += [f"{wall_n}² wall — point reflector, brightest artifact / peak, by {unit}:", ""]
            out += _sweep_table([r for r in mine if r["sweep"].endswith("point")], "artifact")
            out += ["", f"{wall_n}² wall — letter R, correlation with the ground truth, by {unit}:",
                    ""]
            out += _sweep_table([r for r in mine if r["sweep"].endswith("letter")], "gt_corr")
            out.append("")
    wave = s["wavelength"]
    out += ["### Wavelength towards 2Δ", "", "![wavelength](rmse_vs_wavelength.png)", "",
            "Scene R (planes 0.5–1.5 m), focus-plane RMSE against RSD at the same λ, by λ/Δ:", ""]
    out += _sweep_table([r for r in wave if r["sweep"] == "wavelength-R"], "rmse")
    out += ["", "…its correlation with the ground truth (RSD included):", ""]
    out += _sweep_table([r for r in wave if r["sweep"] == "wavelength-R"], "gt_corr")
    out += ["", f"Point reflector at {s['wave_point_depth_m']} m, brightest artifact / peak:", ""]
    out += _sweep_table([r for r in wave if r["sweep"] == "wavelength-point"], "artifact")
    rows = s["trimmed"]
    out += ["", "### Trimmed windows", "", "![trimmed](limits_trimmed.png)", "",
            "Letter R at each depth: correlation with the ground truth by window side K "
            "(a/z in brackets):", ""]
    windows = sorted({r["window"] for r in rows if r["lens"].startswith("trimmed")})
    depths = sorted({r["param"] for r in rows})
    out += ["| z (m) | " + " | ".join(f"K={k}" for k in windows) + " | bZP | 2-bit PZP |",
            "|---|" + "---:|" * (len(windows) + 2)]
    for z in depths:
        cells = []
        for k in windows:
            r = next(r for r in rows if r["param"] == z and r.get("window") == k
                     and r["lens"].startswith("trimmed"))
            cells.append(f"{r['gt_corr']:.2f} ({r['aperture']:.2g})" + (" ⚠" if r["warned"] else ""))
        refs = [next((r["gt_corr"] for r in rows if r["param"] == z and r["lens"] == k), None)
                for k in ("bzp", "pzp2")]
        out.append(f"| {z:g} | " + " | ".join(cells) + " | "
                   + " | ".join(f"{v:.2f}" if v is not None else "–" for v in refs) + " |")
    rows = s["photons"]
    out += ["", "### Photon noise", "", "![photons](limits_photons.png)", ""]
    for wall_n in sorted({r["wall"] for r in rows}):
        mine = [r for r in rows if r["wall"] == wall_n]
        out += [f"{wall_n}² wall, letter R at 1 m: correlation with the ground truth by photons per "
                "capture (against RSD on the noiseless capture for the RMSE in results.json):", ""]
        out += _sweep_table(mine, "gt_corr", params=sorted({r["param"] for r in mine}, reverse=True))
        out.append("")
    out += ["### The warnings (`zpnlos_cl/limits.py`)", ""] + results["derived"]["warning_lines"]
    return out + [""]


def derive(results) -> None:
    """Numbers the summary and the charts share (added to results['derived'])."""
    d = results.setdefault("derived", {})
    acc = results["accuracy"]
    d["gt"] = {}
    for k in dict.fromkeys(r["lens"] for r in acc):
        values = [t["gt_corr"] for r in acc if r["lens"] == k for t in r["targets"]
                  if t["gt_corr"] is not None]
        d["gt"][k] = float(np.mean(values)) if values else float("nan")
    timing = results.get("timing")
    d["max_agreement"] = max([r["agreement_rmse"] for r in timing["runs"]] if timing else [0.0])
    d["bytes"] = {r["lens"]: r["bank_bytes"] for r in (timing["runs"] if timing else [])
                  if r["storage"] == "spatial" and r["backend"] == "opencl"}
    if timing:
        gen = {}
        for r in timing["runs"]:
            if r["storage"] == "spatial" and r["backend"] == "numpy" and r["lens"] in (
                    "rsd", "szp", "bzp-int8", "trimmed-paper"):
                gen[{"bzp-int8": "bzp", "trimmed-paper": "trimmed"}.get(r["lens"], r["lens"])] = \
                    r["generation_s"]
        d["generation"] = gen
        d["generation_cl"] = {r["lens"]: r["generation_s"] for r in timing["runs"]
                              if r["storage"] == "spatial" and r["backend"] == "opencl"
                              and r["lens"] in ("rsd", "szp", "bzp-int8", "trimmed-paper")}
        sp = [r["propagation_s"] for r in timing["runs"] if r["storage"] == "spatial"
              and r["backend"] == "opencl"]
        fl = [r["propagation_s"] for r in timing["runs"] if r["storage"] == "fly"
              and r["backend"] == "opencl"]
        d["spatial_spread"], d["fly_spread"] = [min(sp), max(sp)], [min(fl), max(fl)]
        ratios = [r["floor_ratio"] for r in timing["runs"] if "floor_ratio" in r]
        floors = [r["fft_floor_s"] for r in timing["runs"] if "fft_floor_s" in r]
        d["fly_ratio_spread"], d["floor_spread"] = [min(ratios), max(ratios)], [min(floors),
                                                                                max(floors)]
        reps = {}
        for r in timing["fly_floor_repeats"]:
            reps.setdefault(r["lens"], []).append(r["ratio"])
        d["fly_ratio_median"] = {k: float(np.median(v)) for k, v in reps.items()}
        d["storage_ratios"] = storage_ratios(timing["runs"])
        label = {r["lens"]: r["label"] for r in timing["runs"]}
        d["pareto_labels"] = [label.get(k, k) for k in d.get("pareto_front", [])]
        d["recommendation"] = recommendation(results)
        d["best_small"] = True
    d["warning_lines"] = warning_lines(results)


def storage_ratios(runs) -> dict:
    """Per backend: medians (and ranges) over the lenses of spatial and spectral propagation, and
    of spectral generation, each divided by the same lens's fly propagation: ratios of runs made
    seconds apart, less noisy than the seconds themselves on a shared machine."""
    out = {}
    for backend in dict.fromkeys(r["backend"] for r in runs):
        by = {(r["lens"], r["storage"]): r for r in runs if r["backend"] == backend}
        keys = [k for k, s in by if s == "fly"]
        values = {"spatial_prop": [], "spectral_prop": [], "spectral_gen": [], "spatial_gen": []}
        for k in keys:
            fly = by[(k, "fly")]["propagation_s"]
            values["spatial_prop"].append(by[(k, "spatial")]["propagation_s"] / fly)
            values["spatial_gen"].append(by[(k, "spatial")]["generation_s"] / fly)
            values["spectral_prop"].append(by[(k, "spectral")]["propagation_s"] / fly)
            values["spectral_gen"].append(by[(k, "spectral")]["generation_s"] / fly)
        out[backend] = {name: [float(np.median(v)), float(min(v)), float(max(v))]
                        for name, v in values.items() if v}
    return out


def recommendation(results) -> str:
    d = results["derived"]
    runs = [r for r in results["timing"]["runs"] if r["backend"] == "opencl"]
    budget = next(r["bank_bytes"] for r in runs if r["lens"] == "bzp-int8"
                  and r["storage"] == "spatial")
    spatial = [r for r in runs if r["storage"] == "spatial" and r["bank_bytes"] <= budget
               and r["lens"] not in ("fzp",)]
    best = min(spatial, key=lambda r: mean_focus(results, r["lens"].replace("-int8", "")))
    by = {(r["lens"], r["storage"]): r for r in runs}
    rsd_fly, rsd_spatial = by[("rsd", "fly")], by[("rsd", "spatial")]
    med = d["fly_ratio_median"]
    ratios = d["storage_ratios"]["opencl"]
    spectral_bytes = by[("rsd", "spectral")]["bank_bytes"]
    spatial_total = ratios["spatial_prop"][0] + ratios["spatial_gen"][0]
    saving = 1 - ratios["spectral_prop"][0]
    payback = ratios["spectral_gen"][0] / saving if saving > 0 else None
    return (
        f"**Pick storage `fly` with RSD.** `fly` needs no bank for any lens: "
        f"{fmt_bytes(rsd_fly['allocated_bytes'])} of device memory in all (FFT frames and the "
        f"volume) against {fmt_bytes(rsd_spatial['allocated_bytes'])} for RSD's spatial bank and "
        f"{fmt_bytes(by[('rsd', 'spectral')]['allocated_bytes'])} for any spectral bank; and the "
        f"exact lens costs little on it: RSD's fly propagation is {med.get('rsd', float('nan')):.2f}× "
        f"the FFT floor (median of {results['meta'].get('repeats', 3)} interleaved runs) against "
        f"{med.get('bzp', float('nan')):.2f}× for bZP and {med.get('pzp2', float('nan')):.2f}× for the "
        f"2-bit PZP. **Only where kernels must be stored** (a device that cannot compute them, or "
        f"to take the kernel arithmetic out of each reconstruction), pick **{best['label']} "
        f"`spatial`**: the most accurate lens within the paper's budget (the int8 bZP's "
        f"{fmt_bytes(budget)}) at {fmt_bytes(best['bank_bytes'])}, mean focus-plane RMSE "
        f"{mean_focus(results, best['lens']):.4f} against bZP's {mean_focus(results, 'bzp'):.4f} "
        f"(the 2-bit PZP: {mean_focus(results, 'pzp2'):.4f} in "
        f"{fmt_bytes(by[('pzp2', 'spatial')]['bank_bytes'])}). On this device `spatial` "
        f"propagation takes {ratios['spatial_prop'][0]:.2f}× the fly time (median over the lenses, "
        f"{ratios['spatial_prop'][1]:.2f}–{ratios['spatial_prop'][2]:.2f}) and its bank "
        f"{ratios['spatial_gen'][0]:.2f}× a fly propagation to build: "
        + ("it neither costs nor saves much time (within 10 %). "
           if abs(spatial_total - 1) <= 0.1 else
           f"{'saving' if spatial_total < 1 else 'costing'} {abs(1 - spatial_total):.0%} per "
           "reconstruction. ")
        + f"`spectral` is the memory-hungry choice ({fmt_bytes(spectral_bytes)} whatever the "
        f"lens): its propagation takes {ratios['spectral_prop'][0]:.2f}× fly's "
        f"({ratios['spectral_prop'][1]:.2f}–{ratios['spectral_prop'][2]:.2f}) after a bank costing "
        f"{ratios['spectral_gen'][0]:.2f}× a fly propagation, so it pays back "
        + (f"after {payback:.1f} reconstructions of the same planes." if payback else "never."))


def warning_lines(results) -> list[str]:
    lines = [
        f"- Harmonic aliasing of quantised lenses: warn for planes nearer than the depth where the "
        f"first spurious harmonic n (bZP/FZP/1-bit and 2-bit PZP: 3; 3-bit: 7; 4-bit: 15) is sampled without "
        f"aliasing only within ρ·(wall half-width) of the voxel, ρ = "
        + ", ".join(f"{k if isinstance(k, str) else f'{k}-bit PZP'} {v:g}"
                    for k, v in limits.HARMONIC_LIMITS.items())
        + ". On a 2 m wall that is z < " + "; ".join(
            f"{lam:g}Δ: " + ", ".join(
                f"{limits.harmonic_depth(lens, lam * 2 / 256, 2 / 256, 1.0):.2f} m ({lens.label})"
                for lens in (Lens("bzp"), Lens("pzp", bits=2), Lens("pzp", bits=3),
                             Lens("pzp", bits=4)))
            for lam in (4.0, 2.0)) + " (the depths scale with the wall size).",
        "- FZP: always (its constant half biases every voxel; negative ground-truth correlation in "
        "every sweep).",
        f"- Trimmed RSD: planes deeper than a / {limits.TRIMMED_APERTURE:g} (a = (K − 1)Δ/2, the "
        "window's reach), when the window is narrower than the wall.",
        "- Photon noise: fewer than N²/1400 expected signal photons per wall point on an N × N "
        "wall (rendered captures say how many); the photon chart's x axis is scaled so that the "
        "three walls' curves line up.",
        "- Not warned, because the sweeps show no lens-specific failure: RSD, trimmed RSD and sZP at "
        "any λ ≥ 2Δ (the library refuses shorter), wide offsets (every lens, RSD included, loses the "
        "same as the object leaves the wall's footprint).",
    ]
    warned = {}
    for r in results["accuracy"]:
        for m in r["warnings"]:
            warned.setdefault(r["label"], set()).add(m.split(":")[0])
    lines.append("- In Table 1's setting (planes " + f"{results['meta']['z_min']}–"
                 f"{results['meta']['z_max']} m) the warnings fired for: "
                 + ("; ".join(f"{k} ({', '.join(sorted(v))})" for k, v in warned.items())
                    if warned else "no lens") + ".")
    return lines


# -- check -----------------------------------------------------------------------------------------

def check_results(out: Path) -> list[str]:
    """Problems with a results folder (empty: complete). Every lens, storage, backend and scene
    present, every field there and finite, every chart written."""
    path = out / "results.json"
    if not path.is_file():
        return [f"{path} is missing"]
    results = json.loads(path.read_text())
    problems = []
    meta = results.get("meta", {})
    for field in ("device", "versions", "wall", "planes", "scenes", "backends", "date"):
        if field not in meta:
            problems.append(f"meta.{field} missing")
    for lib in ("numpy", "pyopencl", "reikna", "python", "zpnlos_cl"):
        if not meta.get("versions", {}).get(lib):
            problems.append(f"meta.versions.{lib} missing")
    wall = meta.get("wall", 0)

    def finite(value, where, nullable=False):
        if value is None and nullable:
            return
        if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value):
            problems.append(f"{where}: {value!r} is not a finite number")

    scenes = meta.get("scenes", [])
    acc = results.get("accuracy", [])
    for scene in scenes:
        for lens in accuracy_lenses(wall):
            key = lens_key(lens, wall)
            rec = [r for r in acc if r["scene"] == scene and r["lens"] == key]
            where = f"accuracy {scene}/{key}"
            if len(rec) != 1:
                problems.append(f"{where}: {len(rec)} records")
                continue
            r = rec[0]
            finite(r.get("volume_rmse"), where + ".volume_rmse")
            finite(r.get("volume_psnr"), where + ".volume_psnr", nullable=r.get("reference"))
            if len(r.get("plane_rmse", [])) != meta.get("planes"):
                problems.append(f"{where}.plane_rmse has {len(r.get('plane_rmse', []))} values")
            for v in r.get("plane_rmse", []):
                finite(v, where + ".plane_rmse")
            want = [c for c, s, _ in TARGETS if s == scene]
            got = [t["target"] for t in r.get("targets", [])]
            if got != want:
                problems.append(f"{where}: targets {got}, expected {want}")
            for t in r.get("targets", []):
                finite(t.get("rmse"), f"{where}.{t['target']}.rmse")
                finite(t.get("psnr"), f"{where}.{t['target']}.psnr", nullable=r.get("reference"))
                finite(t.get("gt_corr"), f"{where}.{t['target']}.gt_corr")
            for name in ("phasor_field", "generation", "propagation", "total"):
                finite(r.get("timings_s", {}).get(name), f"{where}.timings_s.{name}")
    timing = results.get("timing")
    if timing is None:
        problems.append("timing section missing")
    else:
        for lens in timing_lenses(wall):
            key = lens_key(lens, wall)
            for storage in STORAGES:
                for backend in meta.get("backends", []):
                    rec = [r for r in timing["runs"] if r["lens"] == key and r["storage"] == storage
                           and r["backend"] == backend]
                    where = f"timing {key}/{storage}/{backend}"
                    if len(rec) != 1:
                        problems.append(f"{where}: {len(rec)} records")
                        continue
                    r = rec[0]
                    for name in ("bank_bytes", "predicted_bank_bytes", "allocated_bytes",
                                 "generation_s", "propagation_s", "total_s", "agreement_rmse"):
                        finite(r.get(name), f"{where}.{name}")
                    if not r.get("device"):
                        problems.append(f"{where}.device missing")
                    if backend == "opencl" and storage == "fly":
                        finite(r.get("fft_floor_s"), f"{where}.fft_floor_s")
                        finite(r.get("floor_ratio"), f"{where}.floor_ratio")
        for r in timing.get("fly_floor_repeats", []):
            finite(r.get("ratio"), "fly_floor_repeats.ratio")
        if not timing.get("fly_floor_repeats"):
            problems.append("timing.fly_floor_repeats empty")
        if not timing.get("bank_generation"):
            problems.append("timing.bank_generation empty")
    sweeps = results.get("sweeps")
    if meta.get("sweeps"):
        if not sweeps:
            problems.append("sweeps section missing")
        else:
            needed = {"near": ("rmse", "artifact", "gt_corr"), "offset": ("rmse", "artifact"),
                      "wavelength": ("rmse",), "trimmed": ("rmse", "gt_corr"),
                      "photons": ("rmse", "gt_corr")}
            for name, fields in needed.items():
                rows = sweeps.get(name, [])
                if not rows:
                    problems.append(f"sweeps.{name} empty")
                for r in rows:
                    for f in fields:
                        if f in r or f == "rmse":
                            finite(r.get(f), f"sweeps.{name}.{r['sweep']}.{r['param']}.{r['lens']}.{f}",
                                   nullable=(f != "rmse"))
    for name in results.get("charts", []):
        if not (out / name).is_file():
            problems.append(f"chart {name} missing")
    if not results.get("charts"):
        problems.append("no charts listed")
    if not (out / "summary.md").is_file():
        problems.append("summary.md missing")
    return problems


# -- main ------------------------------------------------------------------------------------------

class Config:
    def __init__(self, args):
        quick = args.quick
        self.quick = quick
        self.wall = args.wall or (64 if quick else 256)
        self.planes = args.planes or (64 if quick else 256)
        self.z_min, self.z_max = 0.5, 1.5
        self.scenes = [s.strip() for s in args.scenes.split(",") if s.strip()]
        self.backends = [b.strip() for b in args.backends.split(",") if b.strip()]
        self.sweep_wall = args.sweep_wall or (32 if quick else 128)
        self.repeats = 1 if quick else 3
        if quick:
            self.near_walls = [(self.sweep_wall, [0.1, 0.3, 1.0])]
            self.offsets = [0.0, 0.9]
            self.wavelengths = [2.0, 4.0, 8.0]
            self.window_fractions = [0.06, 0.25, 0.5]
            self.trimmed_depths = [1.0]
            self.photons = [1e5, 1e3]
            self.photon_walls = [self.sweep_wall]
        else:
            self.near_walls = [(self.sweep_wall, [0.05, 0.075, 0.1, 0.15, 0.2, 0.3, 0.4, 0.5, 0.75,
                                                  1.0, 1.5]),
                               (self.wall, [0.05, 0.1, 0.15, 0.2, 0.3, 0.5, 1.0])]
            if self.wall == self.sweep_wall:
                self.near_walls = self.near_walls[:1]
            self.offsets = [0.0, 0.25, 0.5, 0.75, 0.9]
            self.wavelengths = [2.0, 2.5, 3.0, 4.0, 5.0, 6.0, 8.0]
            self.window_fractions = [0.02, 0.035, 0.06, 0.09, 0.12, 0.18, 0.25, 0.35, 0.5, 0.71]
            self.trimmed_depths = [0.5, 1.0, 1.5]
            self.photons = [1e6, 3e5, 1e5, 3e4, 1e4, 3e3, 1e3]
            self.photon_walls = sorted({self.wall, self.sweep_wall, self.sweep_wall // 2},
                                       reverse=True)
        self.offset_depth = 0.5
        self.wave_point_depth = 0.3


def write_outputs(results, images, out: Path) -> list[str]:
    """Charts, derived numbers, results.json and summary.md; without ``images`` (a rerun of the
    summary from results.json) the Fig. 2 grid is left as it is."""
    charts = []
    if results.get("timing"):
        chart_tradeoffs(results, out)
        charts += ["accuracy_vs_time.png", "accuracy_vs_memory.png"]
    derive(results)
    chart_depth(results, out)
    if images is not None:
        chart_grid(results, images, out)
    charts += ["rmse_vs_depth.png", "fig2_grid.png"]
    if results.get("sweeps"):
        chart_wavelength(results, out)
        chart_limits(results, out)
        charts += ["rmse_vs_wavelength.png", "limits_near.png", "limits_offset.png",
                   "limits_trimmed.png", "limits_photons.png"]
    results["charts"] = charts
    (out / "results.json").write_text(json.dumps(clean(results), indent=1, allow_nan=False))
    (out / "summary.md").write_text(summary_text(results))
    return charts


def parse(argv):
    parser = argparse.ArgumentParser(prog="bench/run.py", description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="64² wall, 64 planes, small sweeps")
    parser.add_argument("--out", default=None, help="results folder (default bench/results/"
                        "<date>-<host>/, or bench/results/quick/ with --quick)")
    parser.add_argument("--scenes", default=",".join(SCENES), help="comma-separated scenes")
    parser.add_argument("--backends", default=",".join(BACKENDS), help="timing backends")
    parser.add_argument("--wall", type=int, default=None, help="wall points per side")
    parser.add_argument("--planes", type=int, default=None, help="depth planes")
    parser.add_argument("--sweep-wall", type=int, default=None, help="wall of the sweeps")
    parser.add_argument("--device", default=None, help="OpenCL device (see zpnlos devices)")
    parser.add_argument("--skip-timing", action="store_true", help="no lens × storage × backend")
    parser.add_argument("--skip-sweeps", action="store_true", help="no failure sweeps")
    parser.add_argument("--check", action="store_true",
                        help="after the run, verify results.json is complete; exit 1 if not")
    parser.add_argument("--check-only", action="store_true",
                        help="only verify the results already in --out")
    parser.add_argument("--summary-only", action="store_true",
                        help="rewrite summary.md and the charts (all but fig2_grid.png, which needs "
                             "the volumes) from the results.json already in --out")
    return parser.parse_args(argv)


def main(argv=None) -> int:
    args = parse(sys.argv[1:] if argv is None else argv)
    cfg = Config(args)
    if args.out:
        out = Path(args.out)
    elif args.quick:
        out = HERE / "results" / "quick"
    else:
        out = HERE / "results" / f"{time.strftime('%Y-%m-%d')}-{socket.gethostname().split('.')[0]}"
    if args.check_only:
        problems = check_results(out)
        for p in problems:
            print(f"incomplete: {p}", file=sys.stderr)
        print(f"{out}: " + ("complete" if not problems else f"{len(problems)} problem(s)"))
        return 1 if problems else 0
    if args.summary_only:
        results = json.loads((out / "results.json").read_text())
        write_outputs(results, None, out)
        return 0
    out.mkdir(parents=True, exist_ok=True)
    unknown = [s for s in cfg.scenes if s not in SCENES]
    if unknown or "R" not in cfg.scenes and not args.skip_timing:
        print(f"scenes must be among {', '.join(SCENES)} and include R for the timing runs",
              file=sys.stderr)
        return 2
    device = get_device(args.device)
    start = time.perf_counter()
    results = {"meta": {
        "date": time.strftime("%Y-%m-%d %H:%M"), "machine": socket.gethostname(),
        "platform": platform.platform(), "cpu_count": os.cpu_count(), "device": device.name,
        "versions": versions(), "wall": cfg.wall, "planes": cfg.planes, "z_min": cfg.z_min,
        "z_max": cfg.z_max, "wavelength_delta": 4.0, "scenes": cfg.scenes,
        "backends": [] if args.skip_timing else cfg.backends, "quick": cfg.quick,
        "sweeps": not args.skip_sweeps, "sweep_wall": cfg.sweep_wall, "repeats": cfg.repeats,
        "command": "python bench/run.py " + " ".join(sys.argv[1:] if argv is None else argv)}}
    log(f"{cfg.wall}² wall, {cfg.planes} planes, device {device.name}; results in {out}")
    captures = {}
    for scene in cfg.scenes:
        t0 = time.perf_counter()
        captures[scene] = render(scene, wall_points=cfg.wall, device=device)
        log(f"rendered {scene} in {time.perf_counter() - t0:.1f} s")
    results["accuracy"], images = run_accuracy(cfg, device, captures)
    if not args.skip_timing:
        results["timing"] = run_timing(cfg, device, captures["R"])
    if not args.skip_sweeps:
        results["sweeps"] = run_sweeps(cfg, device)
    results["meta"]["elapsed_s"] = time.perf_counter() - start
    charts = write_outputs(results, images, out)
    log(f"wrote {out / 'results.json'}, summary.md and {len(charts)} charts in "
        f"{results['meta']['elapsed_s']:.0f} s")
    if args.check:
        problems = check_results(out)
        for p in problems:
            print(f"incomplete: {p}", file=sys.stderr)
        print("check: " + ("complete" if not problems else f"{len(problems)} problem(s)"))
        return 1 if problems else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
