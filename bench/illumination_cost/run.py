"""What confocal and multi-laser reconstructions cost against a single-laser one of the same wall.

    python bench/illumination_cost/run.py                      # 128² wall, 32 planes, 1 repeat
    python bench/illumination_cost/run.py --wall 64 --planes 32 --repeats 3 --json out.json

One point reflector in front of a 2 m wall (point_capture, analytic), reconstructed on the
default OpenCL device with ``fly`` storage at the same planes:

* ``laser``: one laser point at the wall's centre, λ = 4Δ;
* ``confocal``: the same wall scanned confocally, λ = 8Δ (its default: the kernels work at
  λ/2 = 4Δ, the same kernels as the laser row's, so the two differ only in their phasor field
  and its time window);
* ``L lasers``: L laser points on the wall combined coherently (one propagation per laser), and
  the time and memory of reconstructing laser 0 alone from the same capture.

Each row is printed as soon as it is measured.

Reported per case: the median total seconds over ``--repeats`` (after one warm-up run that
compiles), the propagation seconds, the time against the single-laser run, and the device bytes
held at the peak (measured) and planned. Single frequency and a 4-cycle pulse.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from pathlib import Path

_HERE = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _HERE]
sys.path.insert(0, str(_HERE.parents[1]))

import bench  # noqa: E402,F401  (POCL_CACHE_DIR before pyopencl)
from bench.core import provenance  # noqa: E402

POINT = (0.2, -0.1, 1.0)
LASER_SETS = {2: [(-0.5, 0.0), (0.5, 0.0)], 4: [(-0.5, -0.5), (0.5, -0.5), (-0.5, 0.5), (0.5, 0.5)]}


def timed(capture, depths, cycles, repeats, device, **options):
    """Median total and propagation seconds and the memory of ``repeats`` runs (after a warm-up)."""
    from zpnlos_cl import reconstruct

    options = {"sampling": "native", "storage": "fly"} | options  # the paper's model
    reconstruct(capture, "bzp", depths=depths, cycles=cycles, device=device, **options)
    runs = [reconstruct(capture, "bzp", depths=depths, cycles=cycles, device=device, **options)
            for _ in range(repeats)]
    return {"total_s": statistics.median(r.timings["total"] for r in runs),
            "propagation_s": statistics.median(r.timings["propagation"] for r in runs),
            "allocated_bytes": max(r.allocated_bytes for r in runs),
            "planned_bytes": runs[0].planned_bytes, "fields": len(runs[0].frequencies) * max(
                1, len(runs[0].lasers))}


HEADER = (f"{'case':<28}{'cycles':>7}{'fields':>7}{'total s':>9}{'prop. s':>9}{'× laser':>9}"
          f"{'MiB':>8}{'× laser':>9}")


def line(r: dict) -> str:
    return (f"{r['case']:<28}{r['cycles']:>7g}{r['fields']:>7}{r['total_s']:>9.2f}"
            f"{r['propagation_s']:>9.2f}{r['time_vs_laser']:>9.2f}"
            f"{r['allocated_bytes'] / 2**20:>8.1f}{r['memory_vs_laser']:>9.2f}")


def measure(wall: int, planes: int, repeats: int, pulses=(0, 4), show=None) -> list[dict]:
    import numpy as np

    from zpnlos_cl import point_capture
    from zpnlos_cl.backends.opencl.device import get_device

    device = get_device()
    depths = np.linspace(0.8, 1.2, planes)
    options = dict(wall_size=2.0, wall_points=wall)
    laser = point_capture([POINT], **options)
    confocal = point_capture([POINT], confocal=True, **options)
    rows = []
    for cycles in pulses:
        base = None

        def case(name, capture, **extra):
            nonlocal base
            result = timed(capture, depths, cycles, repeats, device, **extra)
            base = base or result
            row = {"case": name, "cycles": cycles, "wall": wall, "planes": planes,
                   "device": device.name, **result,
                   "time_vs_laser": result["total_s"] / base["total_s"],
                   "memory_vs_laser": result["allocated_bytes"] / base["allocated_bytes"]}
            rows.append(row)
            if show is not None:
                show(row)

        case("laser", laser)
        case("confocal", confocal)
        for count, spots in LASER_SETS.items():
            multi = point_capture([POINT], lasers=spots, **options)
            case(f"{count} lasers", multi)
            case(f"{count} lasers, laser 0 alone", multi, laser=0)
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--wall", type=int, default=128)
    parser.add_argument("--planes", type=int, default=32)
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument("--cycles", type=float, nargs="+", default=[0, 4],
                        help="pulse lengths to measure (0: single frequency)")
    parser.add_argument("--json", default=None, help="also write the rows to this file")
    args = parser.parse_args(argv)
    from zpnlos_cl.backends.opencl.device import get_device

    began = provenance.begin(device=get_device().name)
    print(HEADER, flush=True)
    rows = measure(args.wall, args.planes, args.repeats, args.cycles,
                   show=lambda row: print(line(row), flush=True))
    if args.json:
        provenance.write_json(args.json, rows, began)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
