"""Benchmark of the transient renderer: a capture of ``R`` at default settings, OpenCL and NumPy.

Renders the scene once on the OpenCL device end to end (``render``: sampling, transport, ground
truth) and times the transport alone on both backends with the same surface samples; the NumPy
end-to-end time is its transport plus the same host work (sampling, ground truth) as OpenCL's.
The NumPy renderer's cost is linear in the number of samples, so by default it is timed on every
k-th sample (k chosen to keep it under about a minute) and extrapolated to all samples; the JSON
says which fraction was measured. Both backends render that subset; their difference is reported.

    python bench/render/run.py                     # 256² wall, scene R (about a minute)
    python bench/render/run.py --numpy-every 1     # time NumPy on every sample (minutes)
    python bench/render/run.py --json out.json

Targets: the OpenCL render under 60 s and at least 10x faster than NumPy.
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

_HERE = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _HERE]
sys.path.insert(0, str(_HERE.parents[1]))

import numpy as np  # noqa: E402

import bench  # noqa: E402,F401  (POCL_CACHE_DIR before pyopencl)
from bench.core import provenance  # noqa: E402

from zpnlos_cl.capture.model import wall_axis  # noqa: E402
from zpnlos_cl.backends.opencl.device import get_device  # noqa: E402
from zpnlos_cl.backends import open_renderer  # noqa: E402
from zpnlos_cl.synth.rendering import laser_side, render, transient  # noqa: E402
from zpnlos_cl.synth.scenes import SurfaceSamples, sample_scene, scene  # noqa: E402

NUMPY_NS_PER_EVAL = 80.0  # rough NumPy cost per sample x wall point, to choose the subset


def subset(samples: SurfaceSamples, every: int) -> SurfaceSamples:
    """Every ``every``-th sample."""
    return SurfaceSamples(samples.points[::every], samples.normals[::every],
                          samples.areas[::every], samples.albedo[::every])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="R")
    parser.add_argument("--wall-points", type=int, default=256)
    parser.add_argument("--wall-size", type=float, default=2.0)
    parser.add_argument("--numpy-every", type=int, default=None,
                        help="time NumPy on every k-th sample (default: keep it near 60 s)")
    parser.add_argument("--device", default=None)
    parser.add_argument("--json", default=None, help="also write the summary to this file")
    args = parser.parse_args()

    device = get_device(args.device)
    began = provenance.begin(device=device.name)
    render(args.scene, wall_points=8, device=device)  # warm-up: kernel build

    start = time.perf_counter()
    capture = render(args.scene, wall_points=args.wall_points, wall_size=args.wall_size,
                     device=device)
    render_s = time.perf_counter() - start

    delta = args.wall_size / args.wall_points
    axis = wall_axis(args.wall_size, args.wall_points)
    laser = np.zeros(3)
    samples = sample_scene(scene(args.scene), delta / 2, np.random.default_rng([0, 0]))
    lit = subset_lit(samples, laser)  # the same samples render() used (same seed)
    t_start, n_bins = capture.t_start, capture.n_bins

    start = time.perf_counter()
    on_device, reference = open_renderer("opencl", device), open_renderer("numpy")
    transient(on_device, lit, axis, axis, laser, capture.delta_t, n_bins, t_start)
    opencl_s = time.perf_counter() - start

    evals = len(lit) * args.wall_points**2
    every = args.numpy_every or max(1, int(np.ceil(evals * NUMPY_NS_PER_EVAL * 1e-9 / 60.0)))
    part = subset(lit, every)
    start = time.perf_counter()
    h_numpy = transient(reference, part, axis, axis, laser, capture.delta_t, n_bins, t_start)
    numpy_part_s = time.perf_counter() - start
    numpy_s = numpy_part_s * len(lit) / len(part)
    h_opencl = transient(on_device, part, axis, axis, laser, capture.delta_t, n_bins, t_start)
    difference = float(np.abs(h_opencl - h_numpy).sum() / np.abs(h_numpy).sum())

    summary = {
        "benchmark": "render", "scene": args.scene, "wall_points": args.wall_points,
        "wall_size_m": args.wall_size, "bins": n_bins, "delta_t_m": capture.delta_t,
        "samples_lit": len(lit), "evaluations": evals,
        "device": device.name, "host": platform.processor() or platform.machine(),
        "cpu_count": os.cpu_count(),
        "opencl_render_s": round(render_s, 3),
        "opencl_transport_s": round(opencl_s, 3),
        "opencl_ns_per_evaluation": round(opencl_s / evals * 1e9, 3),
        "numpy_measured_fraction": round(len(part) / len(lit), 4),
        "numpy_measured_s": round(numpy_part_s, 3),
        "numpy_transport_s": round(numpy_s, 3),
        "numpy_transport_extrapolated": every > 1,
        "numpy_ns_per_evaluation": round(numpy_part_s / (len(part) * args.wall_points**2) * 1e9, 3),
        "speedup_transport": round(numpy_s / opencl_s, 2),
        "numpy_render_s_estimated": round(numpy_s + render_s - opencl_s, 3),
        "speedup_render": round((numpy_s + render_s - opencl_s) / render_s, 2),
        "opencl_vs_numpy_relative_l1": difference,
        "target_render_under_60_s": render_s < 60.0,
        "target_speedup_at_least_10": min(numpy_s / opencl_s,
                                          (numpy_s + render_s - opencl_s) / render_s) >= 10.0,
    }
    print(json.dumps(summary, indent=1))
    if args.json:
        provenance.write_json(args.json, summary, began)
    return 0


def subset_lit(samples: SurfaceSamples, laser: np.ndarray) -> SurfaceSamples:
    """The samples that face the laser point (the others are culled by both renderers)."""
    keep = laser_side(samples, laser)[1] > 0
    return SurfaceSamples(samples.points[keep], samples.normals[keep], samples.areas[keep],
                          samples.albedo[keep])


if __name__ == "__main__":
    sys.exit(main())
