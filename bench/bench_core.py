"""Benchmark of the reconstruction core: every lens and storage, OpenCL and NumPy, in one run.

For each lens x storage x backend: bank bytes, device (or host) bytes allocated, generation time
(bank), propagation time, and the FFT floor (the forward + inverse FFTs alone on the same frames,
with no lens and no product: the floor the OpenCL propagation cannot beat on that device).
Also the device generation of a full bZP bank against NumPy's.

    python bench/bench_core.py                 # paper size: 256² wall, 256 planes (minutes)
    python bench/bench_core.py --quick         # 64² wall, 64 planes
    python bench/bench_core.py --json out.json

Timings are wall-clock seconds on a shared machine: compare ratios measured in the same run.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
os.environ.setdefault("POCL_CACHE_DIR", str(ROOT / "build" / "pocl-cache"))
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

from zpnlos_cl import Lens, point_capture, reconstruct  # noqa: E402
from zpnlos_cl.device import get_device  # noqa: E402
from zpnlos_cl.phasor_field import single_frequency  # noqa: E402
from zpnlos_cl.propagation import plane_batches, plane_geometry, spatial_bank_numpy  # noqa: E402
from zpnlos_cl.propagation_opencl import OpenCLPropagator  # noqa: E402
from zpnlos_cl.volumes import volume_grid  # noqa: E402

LENSES = [Lens("rsd"), Lens("trimmed"), Lens("fzp"), Lens("bzp"), Lens("bzp", packed=False),
          Lens("szp"), Lens("pzp", bits=1), Lens("pzp", bits=2), Lens("pzp", bits=3),
          Lens("pzp", bits=4)]
STORAGES = ("fly", "spatial", "spectral")


def lens_name(lens: Lens) -> str:
    """``bZP (1-bit packed)``, ``trimmed RSD (complex64)``..."""
    return f"{lens.label} ({lens.stored_type})"


def fft_floor(device, fft_shape, batch: int, batches: int) -> float:
    """Seconds of ``batches`` forward + inverse FFTs of (batch, Fy, Fx) complex64 frames."""
    from reikna.core import Type
    from reikna.fft import FFT

    frame_t = Type(np.complex64, shape=(batch,) + tuple(fft_shape))
    fft = FFT(frame_t, axes=(1, 2)).compile(device.thread)
    a = device.to_device(np.zeros(frame_t.shape, np.complex64))
    b = device.empty(frame_t.shape, np.complex64)
    fft(b, a, 0)
    device.queue.finish()
    start = time.perf_counter()
    for _ in range(batches):
        fft(b, a, 0)
        fft(a, b, 1)
    device.queue.finish()
    return time.perf_counter() - start


def bank_generation(device, capture, depths, lens: Lens) -> dict:
    """Seconds to generate a ``spatial`` bank on the device and with NumPy."""
    freqs = single_frequency(capture, 4 * capture.delta)
    grid = volume_grid(capture, depths)
    geometry = plane_geometry(capture.shape, capture.spacing, "opencl")
    propagator = OpenCLPropagator(device, lens, "spatial", geometry, freqs, grid, capture.laser)
    propagator.generate()  # warm-up: kernel build
    propagator.generate()
    start = time.perf_counter()
    bank = spatial_bank_numpy(lens, geometry, depths, freqs.wavelength)
    numpy_s = time.perf_counter() - start
    return {"lens": lens_name(lens), "opencl_s": propagator.report.generation_s,
            "numpy_s": numpy_s, "bytes": int(bank.nbytes),
            "speedup": numpy_s / max(propagator.report.generation_s, 1e-12)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="64² wall, 64 planes")
    parser.add_argument("--wall", type=int, default=None, help="wall points per side")
    parser.add_argument("--planes", type=int, default=None, help="depth planes")
    parser.add_argument("--backends", default="opencl,numpy")
    parser.add_argument("--json", default=None, help="write the raw results here")
    args = parser.parse_args(argv)
    wall = args.wall or (64 if args.quick else 256)
    planes = args.planes or (64 if args.quick else 256)
    backends = args.backends.split(",")

    capture = point_capture([(0.0, 0.0, 1.0), (0.3, -0.2, 0.8), (-0.4, 0.3, 1.3)],
                            wall_size=2.0, wall_points=wall)
    depths = np.linspace(0.5, 1.5, planes)
    device = get_device()
    print(f"# {wall}² wall, {planes} planes, λ = 4Δ, device: {device.name}", flush=True)
    results = {"wall": wall, "planes": planes, "device": device.name,
               "machine": platform.node(), "cpu_count": os.cpu_count(),
               "date": time.strftime("%Y-%m-%d %H:%M"), "runs": []}

    geometry = plane_geometry(capture.shape, capture.spacing, "opencl")
    probe = OpenCLPropagator(device, Lens("rsd"), "fly", geometry,
                             single_frequency(capture, 4 * capture.delta),
                             volume_grid(capture, depths), capture.laser)
    fft_floor(device, geometry.fft_shape, probe.batch, 1)
    results["fft_floor_s"] = fft_floor(device, geometry.fft_shape, probe.batch,
                                       len(probe.batches))
    results["fft_shape"], results["batch"] = list(geometry.fft_shape), probe.batch
    print(f"FFT floor (forward + inverse, {planes} planes of {geometry.fft_shape}): "
          f"{results['fft_floor_s']:.2f} s", flush=True)

    reconstruct(capture, "bzp", depths=depths[:2], device=device)  # warm-up
    print("| lens | storage | backend | bank bytes | allocated bytes | generation s | "
          "propagation s | total s |")
    print("|---|---|---|---:|---:|---:|---:|---:|")
    for lens in LENSES:
        for storage in STORAGES:
            for backend in backends:
                recon = reconstruct(capture, lens, storage=storage, backend=backend,
                                    depths=depths, device=device)
                row = {"lens": lens_name(lens), "name": lens.name, "bits": lens.bits,
                       "packed": lens.packed, "storage": storage, "backend": backend,
                       "bank_bytes": recon.bank_bytes, "allocated_bytes": recon.allocated_bytes,
                       "generation_s": recon.timings["generation"],
                       "propagation_s": recon.timings["propagation"],
                       "total_s": recon.timings["total"],
                       "peak": [float(v) for v in np.unravel_index(
                           int(np.argmax(recon.volume)), recon.volume.shape)]}
                results["runs"].append(row)
                print(f"| {row['lens']} | {storage} | {backend} | {row['bank_bytes']:,} | "
                      f"{row['allocated_bytes']:,} | {row['generation_s']:.3f} | "
                      f"{row['propagation_s']:.3f} | {row['total_s']:.3f} |", flush=True)

    results["bank_generation"] = [bank_generation(device, capture, depths, lens)
                                  for lens in (Lens("bzp", packed=False), Lens("bzp"),
                                               Lens("pzp", bits=2), Lens("szp"), Lens("rsd"))]
    for entry in results["bank_generation"]:
        print(f"bank generation {entry['lens']}: OpenCL {entry['opencl_s']:.3f} s, NumPy "
              f"{entry['numpy_s']:.3f} s, {entry['speedup']:.1f}x", flush=True)
    fly = {r["backend"]: r["propagation_s"] for r in results["runs"]
           if r["name"] == "bzp" and r["packed"] and r["storage"] == "fly"}
    if "opencl" in fly:
        print(f"bZP fly propagation: OpenCL {fly['opencl']:.2f} s = "
              f"{fly['opencl'] / results['fft_floor_s']:.2f}x the FFT floor"
              + (f"; NumPy {fly['numpy']:.2f} s ({fly['numpy'] / fly['opencl']:.1f}x slower)"
                 if "numpy" in fly else ""))
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
