"""The ``zpnlos`` command: demo, devices, synth, reconstruct, plan, info, batch, compare, show,
bench.

A user mistake (bad file, bad option, missing folder, no device) prints one line on stderr that
names the problem and the fix and exits with status 2, leaving no output file. Ctrl-C stops
cleanly (status 130) without half-written files. Anything else is a bug: it shows its traceback
and asks for a report.
"""

from __future__ import annotations

import argparse
import json
import os
import runpy
import sys
import time
import traceback
from pathlib import Path

from .errors import OptionError, ZpnlosError

EXIT_USAGE = 2
BUG_REPORT = "this is a bug in zpnlos-cl; please report it with the command line and the traceback above"


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line and exit with status 2, and that takes no
    abbreviated options (``--wavelength`` is neither ``--wavelength-delta`` nor ``-m``)."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("allow_abbrev", False)
        super().__init__(*args, **kwargs)

    def error(self, message: str):  # noqa: D102 - argparse hook
        sys.stderr.write(f"{self.prog}: error: {message}; see '{self.prog} --help'\n")
        sys.exit(EXIT_USAGE)


# -- small helpers ---------------------------------------------------------------------------


def output_path(text: str, suffixes: tuple[str, ...]) -> Path:
    """Check an output path: its folder exists and its name ends in one of ``suffixes``."""
    path = Path(text)
    if not path.parent.exists() or not path.parent.is_dir():
        raise OptionError(f"output folder '{path.parent}' does not exist; create it first")
    if path.exists() and path.is_dir():
        raise OptionError(f"output path '{path}' is a folder; give a file name")
    if suffixes and path.suffix.lower() not in suffixes:
        raise OptionError(f"output file '{path}' should end in {' or '.join(suffixes)}")
    return path


def input_path(text: str) -> Path:
    """Check an input file exists."""
    path = Path(text)
    if not path.is_file():
        raise OptionError(f"input file '{path}' does not exist; check the path")
    return path


def progress_bar(total: int | None, description: str, quiet: bool, unit: str = "plane"):
    """``(update, close)`` of a tqdm bar on stderr; ``update`` is None when quiet or when stderr
    is not a terminal (then nothing is drawn)."""
    if quiet or not sys.stderr.isatty():
        return None, lambda: None
    from tqdm import tqdm

    bar = tqdm(total=total, desc=description, unit=unit, leave=False, file=sys.stderr)
    return bar.update, bar.close


def human_bytes(count: int) -> str:
    """``0 B``, ``129 kB``, ``64.0 MB`` (powers of 1000, as the paper's MB)."""
    for unit, size in (("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if count >= size:
            return f"{count / size:.1f} {unit}"
    return f"{count} B"


def print_json(data) -> None:
    print(json.dumps(data, indent=1, default=float))


# -- commands --------------------------------------------------------------------------------


def cmd_devices(args) -> int:
    """List every OpenCL platform and device, and which is the default and why."""
    from .device import choose_device, list_devices

    found = list_devices()
    try:
        default = choose_device(args.device)
    except ZpnlosError as error:
        default = None
        reason = str(error)
    rows = []
    for p, d, device in found:
        chosen = default is not None and (p, d) == (default.platform_index, default.device_index)
        rows.append({"id": f"{p}:{d}", "name": device.name.strip(),
                     "platform": device.platform.name.strip(),
                     "version": device.version.strip(),
                     "memory_gib": round(device.global_mem_size / 2**30, 2),
                     "default": chosen})
    if args.json:
        print_json({"devices": rows, "default": None if default is None else {
            "id": f"{default.platform_index}:{default.device_index}", "reason": default.reason}})
        return 0
    for row in rows:
        mark = "*" if row["default"] else " "
        print(f"{mark} {row['id']}  {row['name']}  [{row['platform']}, {row['version']}, "
              f"{row['memory_gib']} GiB]")
    if default is None:
        print(f"no default device: {reason}")
        return EXIT_USAGE
    print(f"default: {default.platform_index}:{default.device_index} ({default.reason}); "
          "choose another with --device P:D or PYOPENCL_CTX")
    return 0


def add_render_options(parser) -> None:
    parser.add_argument("--wall-size", type=float, default=2.0, help="wall side, metres")
    parser.add_argument("--wall-points", type=int, default=256, help="sensor points per side")
    parser.add_argument("--bin-width", type=float, default=None,
                        help="time bin width, metres (default: λ/8 with λ = 4Δ)")
    parser.add_argument("--bins", type=int, default=None,
                        help="number of bins (default: just enough to hold the scene)")
    parser.add_argument("--photons", type=float, default=None,
                        help="add Poisson noise with this photon budget per capture")
    parser.add_argument("--ambient", type=float, default=0.0,
                        help="constant ambient photons per bin (with --photons)")
    parser.add_argument("--seed", type=int, default=0, help="noise seed")


def add_illumination_options(parser) -> None:
    """``synth``'s confocal and multi-laser options."""
    lit = parser.add_mutually_exclusive_group()
    lit.add_argument("--confocal", action="store_true",
                     help="a confocal capture: the laser follows the sensor over the wall")
    lit.add_argument("--laser-at", action="append", default=None, dest="lasers", metavar="X,Y",
                     type=laser_point,
                     help="a laser point on the wall (metres); repeat it for a multi-laser "
                          "capture (one capture per laser on the same bins, written as tal's "
                          "T_Lx_Ly_Sx_Sy); write negative values as --laser-at=-0.3,0 "
                          "(default: one laser at 0,0)")


def laser_point(text: str) -> tuple[float, float]:
    """An ``X,Y`` laser point in metres."""
    try:
        x, y = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"laser point '{text}' is not X,Y in metres (e.g. "
                                         "0.3,-0.2)") from None
    return x, y


def render_capture(args, scene: str):
    """render() with the command line's scene options and a progress bar over surface samples."""
    from .rendering import render

    lasers = getattr(args, "lasers", None)
    light = (dict(laser=lasers[0]) if lasers and len(lasers) == 1  # one laser: a plain capture
             else dict(lasers=lasers, confocal=getattr(args, "confocal", False)))
    update, close = progress_bar(None, f"rendering {scene}", args.quiet, unit="sample")
    try:
        return render(scene, wall_points=args.wall_points, wall_size=args.wall_size,
                      delta_t=args.bin_width, n_bins=args.bins, photons=args.photons,
                      ambient=args.ambient, seed=args.seed, backend=args.backend,
                      device=args.device, progress=update, **light)
    finally:
        close()


def cmd_synth(args) -> int:
    """Render a built-in scene (or a mesh) into a tal-format capture file."""
    from .capture_files import write_capture

    out = output_path(args.out, (".h5", ".hdf5"))
    start = time.perf_counter()
    capture = render_capture(args, args.scene)
    write_capture(out, capture)
    lasers = 0 if args.confocal else len(args.lasers or [None])
    summary = {"scene": args.scene, "output": str(out), "wall_points": args.wall_points,
               "bins": capture.n_bins, "delta_t_m": capture.delta_t,
               "confocal": bool(args.confocal), "lasers": lasers,
               "seconds": round(time.perf_counter() - start, 3)}
    if args.json:
        print_json(summary)
    elif not args.quiet:
        lit = "confocal" if args.confocal else f"{lasers} laser{'s' if lasers > 1 else ''}"
        print(f"wrote {out}: {args.scene}, {args.wall_points}² wall, {lit}, {capture.n_bins} "
              f"bins of {capture.delta_t * 1000:.2f} mm, {summary['seconds']:.1f} s")
    return 0


def add_lens_options(parser) -> None:
    from .backends import BACKENDS
    from .lenses import LENS_NAMES
    from .storage import STORAGES
    from .backends.opencl.vkfft import FFT_LIBRARIES

    parser.add_argument("--lens", default="bzp", type=str.lower, choices=LENS_NAMES)
    parser.add_argument("--bits", type=int, default=None,
                        help="bits of the phase zone plate 'pzp' (1-8, default 2)")
    parser.add_argument("--window", type=int, default=None,
                        help="window side of the 'trimmed' lens (odd samples; default "
                             "memory-matched)")
    parser.add_argument("--unpacked", action="store_const", const=False, default=None,
                        dest="packed", help="store a quantised lens (fzp, bzp, pzp) one byte "
                        "per value (int8) instead of packed bits")
    parser.add_argument("--storage", default="fly", choices=STORAGES)
    parser.add_argument("--backend", default="opencl", choices=BACKENDS)
    parser.add_argument("--fft", default=None, type=str.lower, choices=FFT_LIBRARIES,
                        help="FFT library of the OpenCL backend: reikna (default) or vkfft "
                             "(pyvkfft, an optional extra)")
    wave = parser.add_mutually_exclusive_group()
    wave.add_argument("--wavelength-delta", type=float, default=None,
                      help="wavelength in units of the wall spacing Δ (default 4; 8 for a "
                           "confocal capture, whose lenses work at λ/2)")
    wave.add_argument("--wavelength-m", type=float, default=None, help="wavelength in metres")
    parser.add_argument("--cycles", type=float, default=0.0,
                        help="virtual pulse length in periods (0: single frequency)")
    parser.add_argument("--frequencies", default="volume", choices=("volume", "window"),
                        help="a pulse's frequencies: 'volume' (default) steps them by the paths "
                             "the requested depths can receive and sums only those bins of H; "
                             "'window' uses the DFT bins of the capture's whole time window")
    parser.add_argument("--z-min", type=float, default=None, help="nearest plane, metres")
    parser.add_argument("--z-max", type=float, default=None, help="farthest plane, metres")
    parser.add_argument("--planes", type=int, default=None, help="number of depth planes")
    parser.add_argument("--z-auto", action="store_true",
                        help="unset depth ends from the range of the capture's hidden-scene "
                             "light (after the first bounce, above the noise floor, 2Δ margin) "
                             "instead of the window's reach")
    parser.add_argument("--x-range", type=float, nargs=2, default=None, metavar=("A", "B"),
                        help="voxels from x = A to B metres (snapped to the propagation "
                             "lattice; may be smaller than the wall, offset or beyond it; "
                             "default: the wall)")
    parser.add_argument("--y-range", type=float, nargs=2, default=None, metavar=("A", "B"),
                        help="voxels from y = A to B metres (as --x-range)")
    parser.add_argument("--sampling", default="native", metavar="native|auto|SPACING",
                        help="propagation lattice: the capture's (native, default), the "
                             "coarsest the band and lens allow (auto), or a spacing in metres; "
                             "the field is resampled band-limited and the voxels follow")
    parser.add_argument("--laser", type=int, default=None, metavar="K",
                        help="reconstruct laser K (0-based) of a multi-laser capture alone "
                             "(default: all lasers combined coherently, one propagation each)")
    parser.add_argument("--memory-budget", default=None, metavar="SIZE",
                        help="device memory to keep within, e.g. 64MB, 512MiB, 1.5GiB (every "
                             "buffer counts; default: the device's own limits)")


def run_reconstruction(capture, args, lens: str | None = None, storage: str | None = None,
                       description: str = "propagating", depths=None, out=None):
    """reconstruct() with the command line's options and a progress bar over planes."""
    from .reconstruction import reconstruct

    from .volumes import depth_source

    depths = command_depths(capture, args) if depths is None else depths
    update, close = progress_bar(len(depths), description, args.quiet)
    try:
        recon = reconstruct(capture, lens or args.lens, storage=storage or args.storage,
                            depths=depths, progress=update, out=out,
                            **reconstruct_options(args))
    finally:
        close()
    recon.depth_source = depth_source(None, args.z_min, args.z_max, args.z_auto)
    return recon


def reconstruct_options(args) -> dict:
    """The lens, wavelength, pulse, device and budget options of ``reconstruct`` from the
    command line (those that every reconstructing command shares)."""
    return dict(bits=args.bits, window=args.window, packed=args.packed, backend=args.backend,
                device=args.device, wavelength_m=args.wavelength_m,
                wavelength_delta=args.wavelength_delta, cycles=args.cycles,
                frequencies=args.frequencies, x_range=args.x_range, y_range=args.y_range,
                sampling=args.sampling, laser=args.laser, memory_budget=args.memory_budget,
                fft=args.fft)


def add_read_options(parser) -> None:
    """The flags of formats that do not store their geometry (Stanford f-k / LCT)."""
    group = parser.add_argument_group("geometry the file does not hold (Stanford f-k / LCT)")
    group.add_argument("--wall-size", type=float, default=None, metavar="METRES",
                       help="side of the square wall, metres (the f-k data: 2)")
    group.add_argument("--bin-width", default=None, metavar="WIDTH",
                       help="bin width: a time (32ps) or metres of path (0.0096)")
    group.add_argument("--tof", default=None, metavar="FILE",
                       help="tof.mat with the per-point tofgrid calibration (picoseconds)")


def add_cleanup_options(parser) -> None:
    """Raw-data clean-up flags (zpnlos_cl.cleanup), all off by default."""
    group = parser.add_argument_group("raw-data clean-up (off by default)")
    group.add_argument("--t-range", nargs=2, default=None, metavar=("A", "B"),
                       help="keep the bins with A <= t < B (metres of path, or times: 3ns)")
    group.add_argument("--remove-first-bounce", action="store_true",
                       help="gate out each wall point's first return (the direct light)")
    group.add_argument("--subtract-background", action="store_true",
                       help="subtract each wall point's level before its first return")


def load_capture(args, path, cleanup: bool = True):
    """The capture file ``path`` read with the command line's geometry flags (and clean-up
    flags, when the command has them); returns ``(CaptureFile, capture)``."""
    from .cleanup import clean
    from .formats import open_capture
    from .units import path_length

    bin_width = None if args.bin_width is None else path_length(args.bin_width, "--bin-width")
    tof = None if args.tof is None else input_path(args.tof)
    read = open_capture(path, wall_size=args.wall_size, bin_width=bin_width, tof=tof)
    capture = read.capture
    if cleanup:
        t_range = None if args.t_range is None else [path_length(v, "--t-range")
                                                     for v in args.t_range]
        capture = clean(capture, t_range=t_range, remove_first_bounce=args.remove_first_bounce,
                        subtract_background=args.subtract_background)
    return read, capture


def command_depths(capture, args):
    """The depth planes the command line asks for (m), of the laser it chose (``--laser``)."""
    from .reconstruction import choose_laser
    from .volumes import depth_planes

    return depth_planes(choose_laser(capture, args.laser), args.z_min, args.z_max, args.planes,
                        z_auto=args.z_auto)


def cmd_reconstruct(args) -> int:
    """Reconstruct a capture file into a reconstruction file (and optionally a PNG), each plane
    written to the file as its batch finishes (the volume is never held whole on the device)."""
    import numpy as np

    from .capture_files import reconstruction_writer
    from .figures import show_volume

    source = input_path(args.capture)
    out = output_path(args.out, (".h5", ".hdf5"))
    png = output_path(args.png, (".png",)) if args.png else None
    _, capture = load_capture(args, source)  # lazy: the block reads refuse NaN/inf
    depths = command_depths(capture, args)
    shape = volume_shape(capture, args, depths)
    with reconstruction_writer(out, shape, source) as writer:
        recon = run_reconstruction(capture, args, depths=depths, out=writer.volume)
        writer.finish(recon)
        summary = recon.summary() | {"output": str(out), "png": None if png is None else str(png)}
        if png is not None:
            show_volume(np.asarray(writer.volume), recon.x, recon.y, recon.z, png,
                        title=f"{recon.lens.label}")
    if args.json:
        print_json(summary)
    elif not args.quiet:
        t = recon.timings
        print(recon.modelled_line())
        print(f"wrote {out}: {recon.lens.label}, {args.storage}, {len(depths)} planes "
              f"on {recon.device}; bank {human_bytes(recon.bank_bytes)}, device memory "
              f"{human_bytes(recon.allocated_bytes)} (planned {human_bytes(recon.planned_bytes)}); "
              f"generation {t['generation']:.2f} s, propagation {t['propagation']:.2f} s, "
              f"total {t['total']:.2f} s")
    return 0


def volume_shape(capture, args, depths) -> tuple[int, int, int]:
    """The ``[z, y, x]`` shape of the volume the command line asks for (its voxel grid, decided
    as reconstruct() will; its warnings are left to the reconstruction)."""
    import warnings

    from .reconstruction import setup

    options = reconstruct_options(args)
    options.pop("memory_budget")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return setup(capture, args.lens, storage=args.storage, depths=depths, **options).grid.shape


def cmd_plan(args) -> int:
    """Without reconstructing: every lens × storage that fits the budget, its predicted device
    bytes, bank bytes and relative time (FFT passes), and the plan it would pick."""
    from . import storage as storages
    from .budget import parse_size
    from .lenses import LENS_NAMES, Lens
    from .reconstruction import setup

    _, capture = load_capture(args, input_path(args.capture))
    options = reconstruct_options(args)
    budget = options.pop("memory_budget")
    chosen = setup(capture, args.lens, storage=args.storage, depths=command_depths(capture, args),
                   **options)
    lenses = [chosen.lens] + [Lens(name) for name in LENS_NAMES if name != chosen.lens.name]
    rows = [plan_row(chosen, lens, mode, budget) for lens in lenses
            for mode in storages.storages_for(lens)]
    fitting = [r for r in rows if r["fits"]]
    fastest = min((r["passes"] for r in fitting), default=1.0)
    for row in fitting:
        row["relative_time"] = row["passes"] / fastest
    mine = [r for r in fitting if r["lens"] == chosen.lens.label]
    pick = min(mine, key=lambda r: (r["passes"], r["device_bytes"])) if mine else None
    report = {"device": chosen.engine.device_name,
              "budget_bytes": None if budget is None else parse_size(budget),
              "planes": len(chosen.grid.z), "frequencies": len(chosen.frequencies),
              "confocal": bool(getattr(chosen.capture, "confocal", False)),
              "lasers": len(getattr(chosen.capture, "captures", [None])),
              "fft_shape": list(chosen.geometry.fft_shape), "rows": rows, "pick": pick}
    if args.json:
        print_json(report)
        return 0 if pick else EXIT_USAGE
    print(f"{capture.shape[1]}x{capture.shape[0]} wall, {report['planes']} planes, "
          f"{report['frequencies']} frequencies"
          + (", confocal" if report["confocal"] else
             f" × {report['lasers']} lasers" if report["lasers"] > 1 else "")
          + f", FFT frame {chosen.geometry.fft_shape[1]}x"
          f"{chosen.geometry.fft_shape[0]}, on {report['device']}"
          + ("" if budget is None else f", budget {human_bytes(report['budget_bytes'])}"))
    print(f"{'lens':<14}{'storage':<10}{'device memory':>15}{'bank':>12}{'batch':>7}"
          f"{'group':>7}{'time':>7}")
    for row in fitting:
        mark = "*" if row is pick else " "
        print(f"{mark}{row['lens']:<13}{row['storage']:<10}{human_bytes(row['device_bytes']):>15}"
              f"{human_bytes(row['bank_bytes']):>12}{row['batch']:>7}{row['group']:>7}"
              f"{row['relative_time']:>6.2f}x")
    refused = [f"{r['lens']} {r['storage']}" for r in rows if not r["fits"]]
    if refused:
        print("do not fit: " + ", ".join(refused))
    if pick is None:
        raise OptionError(f"no storage of {chosen.lens.label} fits; "
                          + next(r["reason"] for r in rows if r["lens"] == chosen.lens.label))
    print(f"would pick: {pick['lens']} {pick['storage']}, batch {pick['batch']}, "
          f"{pick['group']} frequencies at a time, {human_bytes(pick['device_bytes'])}")
    return 0


def cmd_info(args) -> int:
    """What a capture file holds: format, confocal or not, lasers, wall, bins, device paths."""
    from .formats.info import describe, lines

    read, _ = load_capture(args, input_path(args.capture), cleanup=False)
    info = describe(read) | {"file": str(args.capture)}
    if args.json:
        print_json(info)
    else:
        print(f"{args.capture}")
        for line in lines(info):
            print("  " + line)
    return 0


def plan_row(chosen, lens, mode: str, budget) -> dict:
    """One row of ``zpnlos plan``: the plan of ``lens`` with storage ``mode``, or why none fits."""
    from . import storage as storages

    row = {"lens": lens.label, "storage": mode, "fits": False,
           "bank_bytes": storages.bank_bytes(lens, mode, len(chosen.grid.z),
                                             chosen.geometry.bank_kernel(lens),
                                             chosen.geometry.fft_shape, len(chosen.frequencies))}
    try:
        plan = chosen.plan(budget, lens=lens, storage=mode)
    except ZpnlosError as error:
        return row | {"reason": str(error)}
    return row | {"fits": True, "device_bytes": plan.total, "batch": plan.batch,
                  "group": plan.group, "passes": plan.passes}


def cmd_batch(args) -> int:
    """Reconstruct many captures on a Dask cluster (zpnlos_cl.batch); exit 1 if any failed."""
    from .batch import format_row, run_batch

    out = Path(args.out)
    bars = []  # the bar, once the number of captures is known

    def progress(row, done: int, total: int) -> None:
        if args.quiet:
            return
        if not bars and sys.stderr.isatty():
            from tqdm import tqdm

            bars.append(tqdm(total=total, desc="batch", unit="capture", leave=False,
                             file=sys.stderr))
        if row is None:  # the tasks are submitted
            return
        if args.verbose:
            line = format_row(row, done, total)
            if bars:
                bars[0].write(line, file=sys.stderr)
            else:
                print(line, file=sys.stderr, flush=True)
        if bars:
            bars[0].update(1)

    try:
        options = reconstruct_options(args)  # the same options as zpnlos reconstruct
        summary = run_batch(args.inputs, out, scheduler=args.scheduler, workers=args.workers,
                            device=options.pop("device"), cpu_threads=args.cpu_threads,
                            progress=progress, lens=args.lens, storage=args.storage,
                            z_min=args.z_min, z_max=args.z_max, planes=args.planes,
                            z_auto=args.z_auto, **options)
    finally:
        for bar in bars:
            bar.close()
    if args.json:
        print_json(summary.as_dict())
    elif not args.quiet:
        counts = summary.counts
        print(f"{len(summary.rows)} captures: {counts['done']} done, {counts['skipped']} skipped, "
              f"{counts['failed']} failed in {summary.elapsed_s:.1f} s on {summary.scheduler}; "
              f"summary in {out / 'summary.csv'} and summary.json")
        for row in summary.failed:
            print(f"failed: {row.capture}: {row.error}")
    return 0 if summary.ok else 1


def comparison(a, b) -> dict:
    """The paper's metric and more for two reconstructions of the same grid."""
    import numpy as np

    from . import metrics

    if a.volume.shape != b.volume.shape or not all(
            np.allclose(getattr(a, axis), getattr(b, axis)) for axis in ("x", "y", "z")):
        raise OptionError(
            f"the reconstructions have different grids ({a.volume.shape} and {b.volume.shape}, or "
            "other axes); reconstruct both with the same --z-min/--z-max/--planes")
    return {"rmse": metrics.rmse(a.volume, b.volume), "psnr_db": metrics.psnr(a.volume, b.volume),
            "correlation": metrics.correlation(a.volume, b.volume),
            "plane_rmse": metrics.plane_rmse(a.volume, b.volume).tolist(),
            "z": [float(v) for v in a.z]}


def cmd_compare(args) -> int:
    """Compare two reconstruction files of the same grid."""
    from .capture_files import read_reconstruction

    a = read_reconstruction(input_path(args.a))
    b = read_reconstruction(input_path(args.b))
    result = comparison(a, b)
    if args.json:
        print_json(result)
        return 0
    worst = int(max(range(len(result["plane_rmse"])), key=result["plane_rmse"].__getitem__))
    print(f"RMSE (max-normalised) {result['rmse']:.5f}, PSNR {result['psnr_db']:.2f} dB, "
          f"correlation {result['correlation']:.4f}; worst plane z = {result['z'][worst]:.3f} m "
          f"(RMSE {result['plane_rmse'][worst]:.5f})")
    return 0


def cmd_show(args) -> int:
    """Draw a reconstruction file: maximum projection, one plane, depth map."""
    from .capture_files import read_reconstruction
    from .figures import nearest_plane, show_volume

    recon = read_reconstruction(input_path(args.reconstruction))
    out = output_path(args.out, (".png",))
    plane = None if args.z is None else nearest_plane(recon.z, args.z)
    shown = show_volume(recon.volume, recon.x, recon.y, recon.z, out, plane=plane,
                        title=Path(args.reconstruction).name)
    if not args.quiet:
        print(f"wrote {out} (plane z = {recon.z[shown]:.3f} m)")
    return 0


DEMO_LENSES = (("rsd", {}), ("bzp", {}), ("szp", {}), ("pzp", {"bits": 2}))


def cmd_demo(args) -> int:
    """Render the R scene, reconstruct it with four lenses, write files, figure and a table."""
    import numpy as np

    from . import metrics
    from .capture_files import write_capture, write_reconstruction
    from .figures import lens_grid, nearest_plane
    from .lenses import Lens
    from .reconstruction import reconstruct
    from .volumes import depth_planes

    folder = Path(args.out)
    if not folder.parent.exists():
        raise OptionError(f"folder '{folder.parent}' does not exist; create it first")
    if folder.exists() and not folder.is_dir():
        raise OptionError(f"'{folder}' exists and is not a folder; choose another -o")
    folder.mkdir(exist_ok=True)
    capture = render_capture(args, "R")
    capture_path = folder / "capture-R.h5"
    write_capture(capture_path, capture)
    depths = depth_planes(capture, args.z_min, args.z_max, args.planes)
    rows = []
    for name, options in DEMO_LENSES:
        lens = Lens(name, **options)
        update, close = progress_bar(len(depths), f"{lens.label}", args.quiet)
        try:
            recon = reconstruct(capture, lens, storage="spatial", backend=args.backend,
                                device=args.device, depths=depths, progress=update)
        finally:
            close()
        path = folder / f"recon-{name}{options.get('bits', '')}.h5"
        write_reconstruction(path, recon, capture_path=capture_path)
        rows.append({"label": lens.label, "lens": name, "volume": recon.volume,
                     "bank_bytes": recon.bank_bytes, "memory": human_bytes(recon.bank_bytes),
                     "seconds": recon.timings["total"], "file": str(path),
                     "device": recon.device})
    for row in rows:
        row["rmse"] = metrics.rmse(row["volume"], rows[0]["volume"])
    depth = float((capture.scene_info.get("geometry", {}).get("focus_depths_m") or [1.0])[0])
    plane = nearest_plane(recon.z, depth)
    figure = folder / "demo.png"
    lens_grid(rows, recon.x, recon.y, recon.z, figure, plane)
    table = [{k: row[k] for k in ("label", "bank_bytes", "seconds", "rmse", "file")}
             for row in rows]
    if args.json:
        print_json({"capture": str(capture_path), "figure": str(figure), "device": rows[0]["device"],
                    "lenses": table})
        return 0
    print(f"R scene, {capture.shape[1]}² wall, {len(depths)} planes, on {rows[0]['device']}")
    print(f"{'lens':<14}{'bank memory':>14}{'time (s)':>10}{'RMSE vs RSD':>14}")
    for row in rows:
        print(f"{row['label']:<14}{row['memory']:>14}{row['seconds']:>10.2f}{row['rmse']:>14.5f}")
    print(f"wrote {capture_path}, {len(rows)} reconstructions and {figure}")
    return 0 if np.isfinite([r["rmse"] for r in rows]).all() else 1


def cmd_bench(args) -> int:
    """Run the benchmark under bench/ (a checkout of zpnlos-cl is needed)."""
    if os.environ.get("ZPNLOS_BENCH_DIR"):
        candidates = [Path(os.environ["ZPNLOS_BENCH_DIR"])]
    else:
        candidates = [Path.cwd() / "bench", Path(__file__).resolve().parent.parent / "bench"]
    for folder in candidates:
        script = folder / "run.py"
        if script.is_file():
            sys.argv = [str(script)] + args.rest
            runpy.run_path(str(script), run_name="__main__")
            return 0
    raise OptionError("no bench/run.py found; run 'zpnlos bench' from a checkout of zpnlos-cl "
                      "or set ZPNLOS_BENCH_DIR")


# -- parser ----------------------------------------------------------------------------------


def build_parser() -> Parser:
    parser = Parser(prog="zpnlos", description="Non-line-of-sight imaging with Phasor Fields and "
                    "zone-plate virtual lenses on OpenCL.")
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--device", default=None,
                        help="OpenCL device: P:D or a part of its name (default: PYOPENCL_CTX, "
                             "else the first GPU, else PoCL's CPU)")
    common.add_argument("--quiet", action="store_true", help="no progress bars or messages")
    common.add_argument("--json", action="store_true", help="print the result as JSON")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    commands.required = True

    demo = commands.add_parser("demo", parents=[common], help="render R, reconstruct it with "
                               "four lenses, write files, a figure and a table")
    demo.add_argument("-o", "--out", default="zpnlos-demo", help="output folder")
    demo.add_argument("--backend", default="opencl", choices=("opencl", "numpy"))
    add_render_options(demo)
    demo.set_defaults(wall_points=128)
    demo.add_argument("--z-min", type=float, default=0.5, help="nearest plane, metres "
                      "(default 0.5, the paper's range around the R at 1 m)")
    demo.add_argument("--z-max", type=float, default=1.5, help="farthest plane, metres")
    demo.add_argument("--planes", type=int, default=None, help="number of depth planes "
                      "(default: spaced by Δ)")
    demo.set_defaults(func=cmd_demo)

    devices = commands.add_parser("devices", parents=[common], help="list OpenCL devices")
    devices.set_defaults(func=cmd_devices)

    synth = commands.add_parser("synth", parents=[common], help="render a scene to a capture")
    synth.add_argument("scene", help="R, nlos, cube, chair, point or mesh:FILE.obj")
    synth.add_argument("-o", "--out", required=True, help="capture file (.h5)")
    synth.add_argument("--backend", default="opencl", choices=("opencl", "numpy"))
    add_render_options(synth)
    add_illumination_options(synth)
    synth.set_defaults(func=cmd_synth)

    recon = commands.add_parser("reconstruct", parents=[common], help="reconstruct a capture")
    recon.add_argument("capture", help="capture file (any format zpnlos info reads)")
    recon.add_argument("-o", "--out", required=True, help="reconstruction file (.h5)")
    recon.add_argument("--png", default=None, help="also draw the result to this PNG")
    add_lens_options(recon)
    add_read_options(recon)
    add_cleanup_options(recon)
    recon.set_defaults(func=cmd_reconstruct)

    plan = commands.add_parser("plan", parents=[common], help="what fits a memory budget: "
                               "every lens x storage, its device bytes and relative time")
    plan.add_argument("capture", help="capture file (any format zpnlos info reads)")
    add_lens_options(plan)
    add_read_options(plan)
    add_cleanup_options(plan)
    plan.set_defaults(func=cmd_plan)

    info = commands.add_parser("info", parents=[common], help="what a capture file holds: "
                               "format, confocal, lasers, wall, bins, device paths")
    info.add_argument("capture", help="capture file: tal or Z-NLOS HDF5, Liu et al. or Stanford "
                      "f-k MATLAB (detected by content)")
    add_read_options(info)
    info.set_defaults(func=cmd_info)


    batch = commands.add_parser("batch", parents=[common], help="reconstruct many captures "
                                "with the same options on a Dask cluster")
    batch.add_argument("inputs", nargs="+", metavar="INPUT",
                       help="capture files, glob patterns (quoted: 'data/*.h5') or @LIST (a text "
                            "file of paths, one a line)")
    batch.add_argument("-o", "--out", required=True, help="output folder: one NAME.recon.h5 per "
                       "capture, summary.csv and summary.json (created; its parent must exist)")
    batch.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="a running Dask scheduler (tcp://host:8786); default: a local "
                            "cluster")
    batch.add_argument("--workers", type=int, default=None, help="local workers (default: one "
                       "per OpenCL GPU, else one)")
    batch.add_argument("--cpu-threads", type=int, default=None, help="PoCL CPU threads per local "
                       "worker on a machine without a GPU (default: cores / workers)")
    batch.add_argument("--verbose", action="store_true", help="one line per finished capture")
    add_lens_options(batch)
    batch.set_defaults(func=cmd_batch)

    compare = commands.add_parser("compare", parents=[common],
                                  help="RMSE, PSNR, correlation of two reconstructions")
    compare.add_argument("a")
    compare.add_argument("b")
    compare.set_defaults(func=cmd_compare)

    show = commands.add_parser("show", parents=[common], help="draw a reconstruction")
    show.add_argument("reconstruction")
    show.add_argument("-o", "--out", required=True, help="figure file (.png)")
    show.add_argument("--z", type=float, default=None, help="plane depth, metres "
                      "(default: the brightest)")
    show.set_defaults(func=cmd_show)

    bench = commands.add_parser("bench", help="run the benchmark (bench/run.py); "
                                "arguments are passed on", add_help=False)
    bench.add_argument("rest", nargs=argparse.REMAINDER)
    bench.set_defaults(func=cmd_bench)
    return parser


def show_warnings_plainly(prog: str, quiet: bool) -> None:
    """Print library warnings (a lens used where it is known to fail) as ``PROG: warning: ...``
    lines on stderr, without Python's source-line decoration; none with ``--quiet``."""
    import warnings

    from .errors import ZpnlosWarning

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, ZpnlosWarning) and not quiet:
            sys.stderr.write(f"{prog}: warning: {message}\n")
        elif not issubclass(category, ZpnlosWarning):
            sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))

    warnings.showwarning = show


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``zpnlos`` console script; returns the exit status."""
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    show_warnings_plainly(f"zpnlos {args.command}", quiet=getattr(args, "quiet", False))
    if args.command == "bench":
        args.rest = extra + args.rest  # the benchmark parses its own options
    elif extra:
        parser.error(f"unrecognized arguments: {' '.join(extra)}")
    try:
        return args.func(args)
    except ZpnlosError as error:
        sys.stderr.write(f"zpnlos {args.command}: error: {error}\n")
        return EXIT_USAGE
    except KeyboardInterrupt:
        sys.stderr.write(f"zpnlos {args.command}: interrupted; no partial output was kept\n")
        return 130
    except BrokenPipeError:  # the reader of our output went away (zpnlos info FILE | head)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except Exception:  # noqa: BLE001 - a bug: show it and ask for a report
        traceback.print_exc()
        sys.stderr.write(f"zpnlos {args.command}: {BUG_REPORT}\n")
        return 1


if __name__ == "__main__":
    sys.exit(main())
