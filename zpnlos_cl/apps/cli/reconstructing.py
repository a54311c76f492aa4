"""The reconstruction flags that ``reconstruct``, ``plan`` and ``batch`` share, and running
``reconstruct()`` with them.
"""

from __future__ import annotations

from .common import progress_bar


def add_lens_options(parser) -> None:
    from ...backends import BACKENDS
    from ...backends.opencl.fft import FFT_LIBRARIES
    from ...physics.lenses import LENS_NAMES
    from ...physics.storage import STORAGES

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
    parser.add_argument("--pulse-sum", default=None, type=str.lower,
                        choices=("auto", "per-frequency"),
                        help="where a pulse's frequencies are summed: auto (default: on the "
                             "spectra, one inverse FFT per plane, for a confocal capture; per "
                             "frequency for a laser point, whose illumination phase varies over "
                             "each plane) or per-frequency (the reference); pulses only")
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


def check_early(args) -> None:
    """The option checks that need no capture, made before the capture is read (one line each):
    ``--pulse-sum`` needs a pulse."""
    from ...physics.pulse_sum import check_pulse_sum

    check_pulse_sum(args.pulse_sum, bool(args.cycles))


def run_reconstruction(capture, args, lens: str | None = None, storage: str | None = None,
                       description: str = "propagating", depths=None, out=None):
    """reconstruct() with the command line's options and a progress bar over planes."""
    from ...pipeline.reconstruct import reconstruct
    from ...volume.depths import depth_source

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
                fft=args.fft, pulse_sum=args.pulse_sum)


def command_depths(capture, args):
    """The depth planes the command line asks for (m), of the laser it chose (``--laser``)."""
    from ...pipeline.setup import choose_laser
    from ...volume.depths import depth_planes

    return depth_planes(choose_laser(capture, args.laser), args.z_min, args.z_max, args.planes,
                        z_auto=args.z_auto)


def volume_shape(capture, args, depths) -> tuple[int, int, int]:
    """The ``[z, y, x]`` shape of the volume the command line asks for (its voxel grid, decided
    as reconstruct() will; its warnings are left to the reconstruction)."""
    import warnings

    from ...pipeline.setup import setup

    options = reconstruct_options(args)
    options.pop("memory_budget")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return setup(capture, args.lens, storage=args.storage, depths=depths, **options).grid.shape
