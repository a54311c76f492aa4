"""The benchmark: the paper's Table 1 reproduced, speed against accuracy charted, and where each
lens fails.

    python bench/run.py                  # paper size: 256² wall, 256 planes (about 40 minutes)
    python bench/run.py --quick          # 64² wall, 64 planes, small sweeps (a few minutes)
    python bench/run.py --quick --check  # ... then verify results.json: complete and right
    python bench/run.py --check-only -o DIR        # only verify an earlier run's results
    python bench/run.py --check-docs               # only verify the docs' numbers
    python bench/run.py --summary-only -o DIR      # redo summary.md, findings and charts
    python bench/run.py --scheduler tcp://head:8786  # the failure sweeps' points on Dask
    zpnlos bench [same options]

What it runs (see ``summary.md`` in the results folder for what it found; the package layout is in
``bench/__init__.py``):

1. Accuracy (the paper's Table 1, ``experiments/accuracy.py``): the scenes R, nlos (focused on N,
   L, O, S in turn), cube and chair rendered on a 2 m wall, single frequency λ = 4Δ, planes from
   0.5 m to 1.5 m; every lens reconstructed once per scene on OpenCL with ``fly`` storage; RMSE of
   the max-normalised focus plane and whole volume against full RSD, PSNR, the correlation of each
   focus plane with the scene's ground-truth silhouette, and the paper's own metric: RMSE of the
   raw |Φ| against a complex128 RSD (the NumPy backend's).
2. Timing (``experiments/timing.py``), on scene R: every lens × storage (fly, spatial, spectral) ×
   backend (OpenCL, NumPy): bank bytes (against the documented formula), allocated bytes,
   generation, propagation and end-to-end time, the reikna FFT floor beside every OpenCL fly run,
   and the OpenCL-against-NumPy difference of each lens and storage.
3. Focusing (``experiments/focus.py``): a point reflector off-centre, every timing lens.
4. Where methods fail (``experiments/sweeps.py``), on a smaller wall: near planes and wide offsets
   (point reflectors and a 0.35 m letter R), λ from 2Δ to 8Δ, trimmed windows, photon noise.
5. Which trimmed RSD Table 1 measured (``experiments/trimmings.py``): every memory-matched
   trimming of the 2N × 2N kernel array (K = N/2: a centred window, the first K × K entries of
   the FFT-ordered or the centred kernel, the central or the first K × K of its spectrum) on the
   seven targets' focus planes, on the paper's metric, against the paper's ratios to bZP
   (``trimmings.json``, ``trimmings.md`` and two charts; ``--only-trimmings`` alone).
6. Fast by default (``experiments/defaults.py``, ``experiments/confocal.py``): the defaults
   against the last releases' fast flags, each pulse sum (inverse FFTs per plane) and VkFFT with
   and without its measured launch parameters on the benchmark capture against tal.pf_dev; a
   confocal capture's spectral sum against f-k migration (tal's and a float32 NumPy port);
   single-frequency ``auto`` against ``native`` (``defaults.json``, ``defaults.md`` and
   ``defaults_time_accuracy.png``; ``--only-defaults`` alone).

Outputs in ``-o/--out`` (default ``bench/results/<date>-<host>/``, ``bench/results/quick/`` with
--quick): ``results.json`` (every run, the derived numbers and the findings as data, with the
device and library versions), ``summary.md`` and the PNG charts.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import socket
import sys
import time
from pathlib import Path

# run as a script (``python bench/run.py``, or ``zpnlos bench`` through runpy): the package
# ``bench`` is imported from the checkout this file is in, and bench/ itself leaves sys.path (its
# modules are ``bench.core.config``..., never a top-level ``config``). Importing the package sets
# POCL_CACHE_DIR's default.
_HERE = Path(__file__).resolve().parent
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != _HERE]
sys.path.insert(0, str(_HERE.parent))

import bench  # noqa: E402,F401  (POCL_CACHE_DIR before pyopencl)
from bench.paper import charts; from bench.paper import check; from bench.paper import findings  # noqa: E402
from bench.core import provenance  # noqa: E402
from bench.core.common import clean, log  # noqa: E402
from bench.core.config import BACKENDS, SCENES, Config  # noqa: E402
from bench.paper.report import summary_text  # noqa: E402


def write_outputs(results, images, out: Path, began: dict | None = None) -> list[str]:
    """Derived numbers and findings, charts, results.json and summary.md; without ``images`` (a
    rerun of the summary from results.json) the Fig. 2 grid is left as it is. ``began``: the
    run's provenance (:func:`bench.core.provenance.begin`); None keeps the one results.json holds."""
    findings.derive(results)
    names = []
    if results.get("timing"):
        charts.chart_tradeoffs(results, out)
        names += ["accuracy_vs_time.png", "accuracy_vs_memory.png"]
    charts.chart_depth(results, out)
    if images is not None:
        charts.chart_grid(results, images, out)
    names += ["rmse_vs_depth.png", "fig2_grid.png"]
    if results.get("trimmings"):
        from bench.trimmings.report import chart_ratios

        chart_ratios(results["trimmings"], out)
        names += results["trimmings"].get("charts", [])
    if results.get("sweeps"):
        charts.chart_wavelength(results, out)
        charts.chart_limits(results, out)
        names += ["rmse_vs_wavelength.png", "limits_near.png", "limits_offset.png",
                  "limits_trimmed.png", "limits_photons.png"]
    results["charts"] = names
    if began is not None:
        results["provenance"] = provenance.finish(began)
    results = clean(results)
    (out / "results.json").write_text(json.dumps(results, indent=1, allow_nan=False) + "\n")
    (out / "summary.md").write_text(summary_text(results))
    return names


def parse(argv):
    parser = argparse.ArgumentParser(prog="bench/run.py", description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="64² wall, 64 planes, small sweeps")
    parser.add_argument("-o", "--out", default=None, help="results folder (default bench/"
                        "results/<date>-<host>/, or bench/results/quick/ with --quick)")
    parser.add_argument("--scenes", default=",".join(SCENES), help="comma-separated scenes")
    parser.add_argument("--backends", default=",".join(BACKENDS), help="timing backends")
    parser.add_argument("--wall", type=int, default=None, help="wall points per side")
    parser.add_argument("--planes", type=int, default=None, help="depth planes")
    parser.add_argument("--sweep-wall", type=int, default=None, help="wall of the sweeps")
    parser.add_argument("--device", default=None, help="OpenCL device (see zpnlos devices)")
    parser.add_argument("--skip-timing", action="store_true", help="no lens × storage × backend")
    parser.add_argument("--skip-sweeps", action="store_true", help="no failure sweeps")
    parser.add_argument("--skip-budget", action="store_true", help="no memory-budget runs")
    parser.add_argument("--skip-sized", action="store_true", help="no sized-model runs")
    parser.add_argument("--skip-trimmings", action="store_true",
                        help="no trimmed-kernel runs (which trimming Table 1 measured)")
    parser.add_argument("--only-trimmings", action="store_true",
                        help="run only the trimmed-kernel experiment (every memory-matched "
                             "trimming of the kernel array on Table 1's targets) and write "
                             "trimmings.json, trimmings.md and its charts to --out")
    parser.add_argument("--only-sized", action="store_true",
                        help="run only the sized-model experiment (regions, auto sampling, "
                             "sized frequencies, tal.pf_dev) and write sized.json, "
                             "sized.md and sized_speed_accuracy.png to --out")
    parser.add_argument("--skip-setup-once", action="store_true",
                        help="no set-up-once runs (first and per-capture times of a stream)")
    parser.add_argument("--only-setup-once", action="store_true",
                        help="run only the set-up-once experiment (every lens × storage at "
                             "64², 128² and 256²: the first capture of a fresh Reconstructor, "
                             "then a stream of captures of its geometry) and write "
                             "setup_once.json, setup_once.md and its chart to --out")
    parser.add_argument("--no-tal", action="store_true",
                        help="the sized-model and fast-defaults experiments without tal")
    parser.add_argument("--skip-defaults", action="store_true",
                        help="no fast-defaults runs (the defaults against the fast flags, each "
                             "pulse sum, VkFFT tuned, f-k migration on a confocal capture)")
    parser.add_argument("--only-defaults", action="store_true",
                        help="run only the fast-defaults experiment and write defaults.json, "
                             "defaults.md and defaults_time_accuracy.png to --out")
    parser.add_argument("--only-budget", action="store_true",
                        help="run only the memory-budget experiment and add it to the "
                             "results.json already in --out (then redo the summary)")
    parser.add_argument("--only-timing", action="store_true",
                        help="run only the lens × storage × backend timing runs and put them "
                             "in the results.json already in --out (then redo the summary)")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="run the failure sweeps' points as tasks of this running Dask "
                             "scheduler (its workers import this checkout's bench package and "
                             "each opens its own device, ZPNLOS_DEVICE; --device names one for "
                             "all); the results equal the serial run's")
    parser.add_argument("--check", action="store_true",
                        help="after the run, verify results.json is complete and right (bank "
                             "bytes, OpenCL against NumPy, focusing) and the docs' numbers "
                             "match their committed sources; exit 1 if not")
    parser.add_argument("--check-only", action="store_true",
                        help="only verify the results already in --out (and the docs' numbers)")
    parser.add_argument("--check-docs", action="store_true",
                        help="only verify that every measured number of the README and docs/ "
                             "links to the committed result file and key it comes from, and "
                             "equals it")
    parser.add_argument("--summary-only", action="store_true",
                        help="rewrite summary.md, the findings and the charts (all but "
                             "fig2_grid.png, which needs the volumes) from the results.json "
                             "already in --out")
    return parser.parse_args(argv)


def output_folder(args) -> Path:
    if args.out:
        return Path(args.out)
    here = Path(bench.__file__).resolve().parent
    if args.quick:
        return here / "results" / "quick"
    return here / "results" / f"{time.strftime('%Y-%m-%d')}-{socket.gethostname().split('.')[0]}"


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    args = parse(argv)
    cfg = Config(args)
    out = output_folder(args)
    if args.check_docs:
        return check.report(check.check_docs(), "docs")
    if args.check_only:
        return check.report(check.check_results(out) + check.check_docs(), str(out))
    if args.only_sized:
        run_sized_experiment(cfg, args, out)
        return 0
    if args.only_defaults:
        run_defaults_experiment(cfg, args, out)
        return check.report(check.check_defaults_folder(out), "check") if args.check else 0
    if args.only_setup_once:
        run_setup_once_experiment(cfg, args, out)
        return check.report(check.check_results(out), "check") if args.check else 0
    unknown = [s for s in cfg.scenes if s not in SCENES]
    if args.only_trimmings:
        if unknown:
            print(f"scenes must be among {', '.join(SCENES)}", file=sys.stderr)
            return 2
        run_trimmings_experiment(cfg, args, argv, out)
        return check.report(check.check_results(out), "check") if args.check else 0
    if args.summary_only or args.only_budget or args.only_timing:
        results = json.loads((out / "results.json").read_text())
        for wanted, name, experiment in ((args.only_budget, "budget", run_budget_experiment),
                                         (args.only_timing, "timing", run_timing_experiment)):
            if wanted:
                began = provenance.begin(device=results.get("meta", {}).get("device"))
                results[name] = experiment(cfg, args)
                results[name]["provenance"] = provenance.finish(began)
        write_outputs(results, None, out)
        return (check.report(check.check_results(out) + check.check_docs(), "check")
                if args.check else 0)
    if unknown or "R" not in cfg.scenes and not args.skip_timing:
        print(f"scenes must be among {', '.join(SCENES)} and include R for the timing runs",
              file=sys.stderr)
        return 2
    out.mkdir(parents=True, exist_ok=True)
    from bench.sweeps.run import ClusterError

    try:
        results = run(cfg, args, argv, out)
    except ClusterError as error:
        print(f"bench/run.py: {error}", file=sys.stderr)
        return 2
    if args.check:
        return check.report(check.check_results(out) + check.check_docs(), "check")
    return 0


def run(cfg, args, argv, out: Path) -> dict:
    """Every experiment, then the outputs; the results structure."""
    from zpnlos_cl.backends.opencl.device import get_device

    from bench.accuracy import run as accuracy; from bench.budget import run as budget; from bench.focus import run as focus; from bench.sweeps import run as sweeps; from bench.timing import run as timing

    device = get_device(args.device)
    began = provenance.begin(device=device.name, command="python bench/run.py " + " ".join(argv))
    start = time.perf_counter()
    results = {"meta": {
        "date": time.strftime("%Y-%m-%d %H:%M"), "machine": socket.gethostname(),
        "platform": platform.platform(), "cpu_count": os.cpu_count(), "device": device.name,
        "versions": began["versions"], "wall": cfg.wall, "planes": cfg.planes, "z_min": cfg.z_min,
        "z_max": cfg.z_max, "wavelength_delta": 4.0, "scenes": cfg.scenes,
        "backends": [] if args.skip_timing else cfg.backends, "quick": cfg.quick,
        "sweeps": not args.skip_sweeps, "trimmings": not args.skip_trimmings,
        "defaults": not args.skip_defaults,
        "sweep_wall": cfg.sweep_wall, "repeats": cfg.repeats,
        "command": "python bench/run.py " + " ".join(argv)}}
    log(f"{cfg.wall}² wall, {cfg.planes} planes, device {device.name}; results in {out}")
    captures = render_captures(cfg, device)
    results["accuracy"], images, results["raw_reference"] = accuracy.run_accuracy(
        cfg, device, captures)
    if not args.skip_trimmings:
        results["trimmings"] = run_trimmings_experiment(cfg, args, argv, out, captures)
    if not args.skip_timing:
        results["timing"] = timing.run_timing(cfg, device, captures["R"])
    results["focus"] = focus.run_focus(cfg, device)
    if not args.skip_sweeps and args.scheduler:
        from distributed import Client

        results["meta"]["scheduler"] = args.scheduler
        with Client(args.scheduler, set_as_default=False) as client:
            log(f"sweeps on the Dask cluster at {args.scheduler} "
                f"({len(client.scheduler_info()['workers'])} workers)")
            results["sweeps"] = sweeps.run_sweeps(cfg, device, client=client,
                                                  device_spec=args.device)
    elif not args.skip_sweeps:
        results["sweeps"] = sweeps.run_sweeps(cfg, device)
    if not args.skip_budget:
        results["budget"] = budget.run_budget(cfg, device, captures["R"])
    if not args.skip_sized:
        run_sized_experiment(cfg, args, out)
    if not args.skip_defaults:
        results["defaults"] = run_defaults_experiment(cfg, args, out)
    if not args.skip_setup_once:
        run_setup_once_experiment(cfg, args, out)
    results["meta"]["elapsed_s"] = time.perf_counter() - start
    names = write_outputs(results, images, out, began)
    log(f"wrote {out / 'results.json'}, summary.md and {len(names)} charts in "
        f"{results['meta']['elapsed_s']:.0f} s")
    return results


def render_captures(cfg, device) -> dict:
    """Table 1's scenes rendered on the run's wall: {scene: Capture}."""
    from zpnlos_cl import render

    captures = {}
    for scene in cfg.scenes:
        t0 = time.perf_counter()
        captures[scene] = render(scene, wall_points=cfg.wall, device=device)
        log(f"rendered {scene} in {time.perf_counter() - t0:.1f} s")
    return captures


def run_trimmings_experiment(cfg, args, argv, out: Path, captures: dict | None = None) -> dict:
    """The trimmed-kernel experiment (``experiments/trimmings.py``) on the run's scenes (rendered
    here unless ``captures`` are given), its files written to ``out``; its results."""
    from zpnlos_cl.backends.opencl.device import get_device

    from bench.trimmings import run as trimmings
    from bench.trimmings.report import write_trimmings

    device = get_device(args.device)
    began = provenance.begin(device=device.name, command="python bench/run.py " + " ".join(argv))
    if captures is None:
        captures = render_captures(cfg, device)
    results, views = trimmings.run_trimmings(cfg, captures)
    results["meta"].update(date=time.strftime("%Y-%m-%d %H:%M"), scenes=list(cfg.scenes),
                           machine=socket.gethostname(), versions=began["versions"],
                           command=began["command"])
    names = write_trimmings(results, views, out, began)
    log(f"wrote {', '.join(names)} to {out}")
    return results


def run_sized_experiment(cfg, args, out: Path) -> dict:
    """The sized-model experiment (``experiments/sized.py``) at the run's wall and planes
    (``--quick``: 64², 64 planes), its files written to ``out``."""
    from zpnlos_cl.backends.opencl.device import get_device

    from bench.sized import run as sized
    from bench.sized.report import write_sized

    device = get_device(args.device)
    began = provenance.begin(device=device.name)
    results = sized.run_sized(cfg.wall, cfg.planes, tal=not args.no_tal, device=device)
    names = write_sized(results, out, began)
    log(f"wrote {', '.join(names)} to {out}")
    return results


def run_defaults_experiment(cfg, args, out: Path) -> dict:
    """The fast-defaults experiment (``experiments/defaults.py``): paper size, or with
    ``--quick`` a 64² capture, 3 pulse planes and a 32² confocal capture of 21 planes without
    tal; its files written to ``out``; its results (with their findings)."""
    from zpnlos_cl.backends.opencl.device import get_device

    from bench.defaults import run as defaults
    from bench.defaults.report import write_defaults

    device = get_device(args.device)
    began = provenance.begin(device=device.name)
    sizes = dict(pulse_planes=3, confocal_wall=32, confocal_planes=21) if cfg.quick else {}
    results = defaults.run_defaults(cfg.wall, cfg.planes, tal=not (args.no_tal or cfg.quick),
                                    device=device, **sizes)
    names = write_defaults(results, out, began)
    log(f"wrote {', '.join(names)} to {out}")
    return json.loads((out / "defaults.json").read_text())


def run_setup_once_experiment(cfg, args, out: Path) -> dict:
    """The set-up-once experiment (``experiments/setup_once.py``; ``--quick``: 32² and 64²),
    its files written to ``out``."""
    from zpnlos_cl.backends.opencl.device import get_device

    from bench.setup_once.run import run_setup_once
    from bench.setup_once.report import write_setup_once

    out.mkdir(parents=True, exist_ok=True)
    device = get_device(args.device)
    began = provenance.begin(device=device.name)
    results = run_setup_once(device, quick=cfg.quick)
    results["meta"].update(date=time.strftime("%Y-%m-%d %H:%M"), machine=socket.gethostname(),
                           versions=began["versions"], load_average=began["load_before"])
    names = write_setup_once(results, out, began)
    log(f"wrote {', '.join(names)} to {out}")
    return results


def run_budget_experiment(cfg, args) -> dict:
    """The memory-budget experiment alone, on a fresh render of scene R."""
    from zpnlos_cl import render
    from zpnlos_cl.backends.opencl.device import get_device

    from bench.budget import run as budget

    device = get_device(args.device)
    return budget.run_budget(cfg, device, render("R", wall_points=cfg.wall, device=device))


def run_timing_experiment(cfg, args) -> dict:
    """The lens × storage × backend timing runs alone, on a fresh render of scene R."""
    from zpnlos_cl import render
    from zpnlos_cl.backends.opencl.device import get_device

    from bench.timing import run as timing

    device = get_device(args.device)
    return timing.run_timing(cfg, device, render("R", wall_points=cfg.wall, device=device))


if __name__ == "__main__":
    sys.exit(main())
