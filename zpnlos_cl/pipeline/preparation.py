"""The preparation of a reconstruction: what it models, decided once from its options and a
capture's geometry, before any work — the laser(s), the wavelength and frequencies, the depth
planes and voxels, the propagation lattice, the backend and its plane geometry (FFT frame) —
as one frozen record, the set-up (:class:`Setup`).

Two ways in:

* :func:`prepare` from a geometry alone (:class:`~zpnlos_cl.capture.model.CaptureGeometry`, or a
  capture whose H it does not read): the depths are given, or the time window's reach. This is
  what a :class:`~zpnlos_cl.pipeline.reconstructor.Reconstructor` is built on, once for every
  capture of that geometry.
* :func:`setup` for one capture (what :func:`~zpnlos_cl.reconstruct` does): unset depths may come
  from the capture's own signal (its first return; both ends with ``z_auto``), one pass over H.

Either warns (:class:`~zpnlos_cl.errors.ZpnlosWarning`) where the lens is known to fail.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field, replace

import numpy as np

from ..backends import Backend, Model, Propagator, open_backend
from ..capture.lazy import hold_bins
from ..capture.model import (MultiLaserCapture, WallGeometry, geometry_of, holds_histograms,
                             laser_captures, laser_points)
from ..errors import OptionError, ZpnlosWarning
from ..physics import limits
from ..physics import phasor_field as pf
from ..physics.geometry import PlaneGeometry, plane_geometry
from ..physics.lenses import Lens
from ..physics.pulse_sum import resolve_pulse_sum
from ..physics.sampling import Sampling, choose_sampling, lateral_extent
from ..volume.depths import depth_planes
from ..volume.grid import VolumeGrid, check_depths, volume_grid, voxel_lattice
from .choices import Choice, choose_pulse, choose_storage, clean_capture, sampling_choice
from .options import Options

DEPTH_SOURCES = ("given", "window", "signal", "z_auto")


@dataclass(frozen=True)
class Setup:
    """What a reconstruction models, decided before any work: a frozen record, made once by
    :func:`prepare` (or :func:`setup`) and passed on, never changed (a part of it is a new
    record, :meth:`parts`).

    Attributes:
        capture: what it was set up from, for the laser chosen: a capture or a geometry (its H,
            if any, is not read again).
        options: the :class:`~zpnlos_cl.pipeline.options.Options`.
        lens: the lens; storage: its kernel storage (``fly+asm``: the planes before ``split``
            ``fly``, the others ``asm``, :func:`~.choices.asm_split`).
        frequencies: the :class:`~zpnlos_cl.physics.phasor_field.Frequencies`.
        grid: the voxels (metres).
        engine: the backend (:class:`~zpnlos_cl.backends.Backend`), open on its device.
        geometry: the :class:`~zpnlos_cl.physics.geometry.PlaneGeometry` (FFT frame).
        sampling: the propagation lattice (:class:`~zpnlos_cl.physics.sampling.Sampling`).
        depth_source: ``given`` (depths, or both ends), ``window`` (the time window's reach),
            ``signal`` (the near end from the capture's first signal) or ``z_auto``.
        origin: the whole capture or geometry it was set up from (every laser): the captures
            it serves have this geometry.
        choices: ``{"first_bounce", "cycles", "storage", "fft", "sampling"}`` ->
            :class:`~.choices.Choice`: what was taken and why (``given`` where the option was
            given; ``first_bounce`` only where a capture was set up from, as each capture's
            own choice is made when it is reconstructed).
        cleaned: ``(capture given, capture cleaned, its first-bounce choice)`` of the capture
            :func:`setup` cleaned (a Reconstructor on this set-up takes it without cleaning it
            again), else None.
        split: storage ``fly+asm``: the first ``asm`` plane; asm_geometry: its plane geometry
            (``geometry`` is the ``fly`` planes').
        pulse_sum: where a pulse's frequencies are summed (``spectral``, ``per-frequency``),
            resolved once here from ``options.pulse_sum``
            (:func:`~zpnlos_cl.physics.pulse_sum.resolve_pulse_sum`) and handed to the backend
            in each :class:`~zpnlos_cl.backends.Model`.
    """

    capture: WallGeometry | MultiLaserCapture
    options: Options
    lens: Lens
    storage: str
    frequencies: pf.Frequencies
    grid: VolumeGrid
    engine: Backend
    geometry: PlaneGeometry
    sampling: Sampling
    depth_source: str = "given"
    origin: WallGeometry | MultiLaserCapture | None = None
    choices: dict[str, Choice] = field(default_factory=dict)
    split: int | None = None
    asm_geometry: PlaneGeometry | None = None
    cleaned: tuple[WallGeometry | MultiLaserCapture, WallGeometry | MultiLaserCapture,
                   Choice] | None = None
    pulse_sum: str = "per-frequency"

    @property
    def laser(self) -> int | None:
        """The laser chosen from a multi-laser capture (``laser=K``), else None."""
        return self.options.laser

    def plan(self, budget=None, lens: Lens | None = None, storage: str | None = None):
        """The backend's plan within ``budget`` (bytes or text like ``"64MB"``; default the
        options' memory budget, else the device's limits), for this setup's or another
        ``lens`` / ``storage``."""
        storage = storage or self.storage
        if storage == "fly+asm":  # every plane on fly: what either part holds at most
            storage = "fly"
        return self.engine.plan(self.capture, self.model(lens or self.lens, storage),
                                self.budget(budget))

    def compile(self, budget=None) -> Propagator:
        """The backend's propagator of this set-up (one storage: a part of ``fly+asm``,
        :meth:`parts`) within ``budget`` (as :meth:`plan`), compiled; its plan in ``.plan``."""
        if self.split is not None:
            raise OptionError("a fly+asm set-up is compiled a part at a time: compile each of "
                              "its parts()")
        return self.engine.compile(self.capture, self.model(self.lens, self.storage),
                                   self.budget(budget))

    def budget(self, budget=None) -> int | None:
        """Bytes of ``budget`` (a number or text like ``"64MB"``), default the options' memory
        budget (None: the device's limits)."""
        from ..budget import parse_size

        return self.options.memory_budget if budget is None else parse_size(budget)

    def model(self, lens: Lens, storage: str) -> Model:
        """What the backend propagates for ``lens`` with ``storage`` on this set-up: its
        geometry, frequencies, voxels, lasers, FFT library and pulse sum."""
        return Model(lens, storage, self.geometry, self.frequencies, self.grid,
                     laser_points(self.capture), self.engine.fft, self.pulse_sum)

    def again(self) -> "Setup":
        """This set-up made again from what it was made from (its origin, options, depths and
        cleaned capture) on the same device: what the backend decides from the device's state
        is decided anew — after a VkFFT plan failed its check there, the default FFT library is
        reikna, with its frame sizes and plan."""
        device = getattr(self.engine, "device", None)
        made = prepare(self.origin if self.origin is not None else self.capture, self.options,
                       device=device, depths=self.grid.z, depth_source=self.depth_source)
        kept = {"first_bounce": self.choices["first_bounce"]} \
            if "first_bounce" in self.choices else {}
        return replace(made, cleaned=self.cleaned, choices=kept | made.choices)

    def without_histograms(self) -> "Setup":
        """This set-up with its capture and origin as their geometries and no cleaned capture:
        what a :class:`~zpnlos_cl.pipeline.result.Reconstruction` keeps of it (no H held);
        itself where it holds none."""
        held = [c for c in (self.capture, self.origin) if c is not None and holds_histograms(c)]
        if not held and self.cleaned is None:
            return self
        return replace(self, capture=geometry_of(self.capture), cleaned=None,
                       origin=None if self.origin is None else geometry_of(self.origin))

    def parts(self) -> list[tuple[int, int, "Setup"]]:
        """The planes ``(p0, p1)`` of each storage and the set-up that propagates them: this
        set-up alone, or for ``fly+asm`` its ``fly`` planes and its ``asm`` planes (the same
        frequencies, fields and voxels' x and y)."""
        if self.split is None:
            return [(0, len(self.grid.z), self)]
        planes, k = len(self.grid.z), self.split

        def part(p0, p1, storage, geometry):
            grid = VolumeGrid(self.grid.x, self.grid.y, self.grid.z[p0:p1])
            return p0, p1, replace(self, storage=storage, grid=grid, geometry=geometry,
                                   split=None, asm_geometry=None)

        return [part(0, k, "fly", self.geometry), part(k, planes, "asm", self.asm_geometry)]


def setup(capture, lens: str | Lens = "bzp", *, device=None, options: Options | None = None,
          **kwargs) -> Setup:
    """Check the options of :func:`~zpnlos_cl.reconstruct` (same arguments) and decide what it
    models for ``capture``: unset depth ends from the capture's signal (one pass over H), or
    with ``z_auto`` from the range of its hidden-scene light. Where such scans pass over H
    before its phasor field, a file's H is read into memory once first (:func:`hold_once`),
    and the set-up's ``cleaned`` capture, made from it, holds it while the set-up lives."""
    options = build_options(lens, options, kwargs)
    given = capture
    held = hold_once(capture, options)  # the file read once where scans pass over H first
    capture, bounce = clean_capture(held, options)  # the wall's return gated, t_range...
    capture = hold_cleaned(capture, held, given)
    chosen = choose_laser(capture, options.laser)
    wavelength(chosen, options)  # a wavelength the capture cannot hold is refused first
    depths, where = signal_depths(chosen, options)
    made = prepare(capture, options, device=device, depths=depths, depth_source=where)
    if bounce is None:
        return made
    return replace(made, cleaned=(given, capture, bounce),
                   choices={"first_bounce": bounce} | made.choices)


HOLD_BYTES = 1 << 30  # H read into memory once, when scans pass over it first, up to this


def hold_once(capture, options: Options):
    """``capture`` with H read into memory first when something passes over H before its
    phasor field does (the depths from its signal; the first-bounce scan, ``auto`` by default,
    or the background's), H lives in a file and fits HOLD_BYTES: the file is then read once
    (the set-up's ``cleaned`` capture, which a Reconstructor on it takes, is made from it).
    Otherwise ``capture`` as it is."""
    from_signal = options.depths is None and (options.z_min is None or options.z_auto)
    scanned = options.first_bounce != "keep" or options.subtract_background
    return hold_bins(capture, None, HOLD_BYTES) if from_signal or scanned else capture


def hold_cleaned(cleaned, held, given):
    """``cleaned`` (the clean-up of ``held``) with its bins held in memory too, read once
    through the clean-up, where :func:`hold_once` read ``given``'s file into memory (``held``):
    the signal's scan and the phasor field then read the gated bins as they are, instead of
    gating a copy each, and the raw bins are let go. Otherwise (nothing was held, or the
    clean-up changed no bin) ``cleaned`` as it is."""
    if held is given:
        return cleaned
    if all(one.H is raw.H for one, raw in zip(laser_captures(cleaned), laser_captures(held))):
        return cleaned
    return hold_bins(cleaned, None, HOLD_BYTES)


def prepare(origin, options: Options, device=None, depths=None,
            depth_source: str = "given") -> Setup:
    """What a reconstruction of captures like ``origin`` (a capture or a geometry; H is not
    read) models with ``options``: the depths given here (metres, with where they came from),
    else the options' (``depths``, or ``z_min``/``z_max``/``planes`` with unset ends from the
    time window's reach)."""
    if not holds_histograms(origin):
        from ..capture.cleanup import window_geometry

        origin = window_geometry(origin, options.t_range)
    capture = choose_laser(origin, options.laser)
    lens = options.resolved_lens
    lam = wavelength(capture, options)
    if depths is None:
        depths, depth_source = window_depths(capture, options)
    depths = check_depths(depths)
    pulse, lam = choose_pulse(options, capture, len(depths), lam)
    cycles = float(pulse.value)
    pulse_sum = resolve_pulse_sum(options.pulse_sum, bool(cycles), capture.confocal)  # checked
    lattice = choose_sampling(capture, lens, pf.highest_frequency(capture, lam, cycles),
                              depths, options.sampling,
                              lateral_extent(capture, options.x_range, options.y_range))
    start, shape = voxel_lattice(lattice, options.x_range, options.y_range)
    grid = volume_grid(capture, depths, lattice, start, shape)
    freqs = pf.pulse_frequencies(capture, lam, cycles, grid, options.frequencies)
    for message in limits.reconstruction_warnings(capture, lens, freqs, grid.z, lattice.spacing):
        warnings.warn(message, ZpnlosWarning, stacklevel=4)  # each distinct sentence once
    engine = open_backend(options.backend, device, options.fft)

    def geometry_for(storage):
        return plane_geometry(lattice.shape, lattice.spacing, engine.fft_sizes(storage), shape,
                              start, capture.shape)

    asm_geometry = geometry_for("asm")
    storage = choose_storage(options, lens, asm_geometry, freqs.kernel_values, grid.z)
    choices: dict[str, Choice] = {
        "cycles": pulse, "storage": storage,
        "fft": Choice(engine.fft, engine.fft_reason),  # "given" where options.fft is
        "sampling": sampling_choice(options, lattice, capture.shape)}
    split = storage.value == "fly+asm"
    return Setup(capture, options, lens, storage.value, freqs, grid, engine,
                 geometry_for("fly" if split else storage.value), lattice, depth_source, origin,
                 choices, split=storage.split if split else None,
                 asm_geometry=asm_geometry if split else None, pulse_sum=pulse_sum)


def build_options(lens, options: Options | None, kwargs: dict) -> Options:
    """``options`` as given, or built from ``lens`` and keyword arguments (not both)."""
    if options is None:
        return Options.build(lens, **kwargs)
    if kwargs or (lens != "bzp" and lens != options.lens):
        raise OptionError("give the options as an Options object or as keywords, not both")
    return options


def window_depths(capture, options: Options) -> tuple[np.ndarray, str]:
    """The options' depth planes (metres) without reading H: given, or unset ends from the
    time window's reach; and where they came from."""
    if options.depths is not None:
        return np.asarray(options.depths, dtype=np.float64), "given"
    if options.z_auto:
        raise OptionError("z_auto reads the depth range from one capture's H; a set-up that "
                          "serves every capture of a geometry cannot: give z_min and z_max "
                          "(or depths), or reconstruct the capture on its own")
    depths = depth_planes(capture, options.z_min, options.z_max, options.planes, signal=False)
    given = options.z_min is not None and options.z_max is not None
    return depths, "given" if given else "window"


def signal_depths(capture, options: Options) -> tuple[np.ndarray, str]:
    """The options' depth planes (metres) for one capture: unset ends from its signal (the near
    end from its first return; both with ``z_auto``), one pass over H; and where they came
    from."""
    if options.depths is not None or (options.z_min is not None and options.z_max is not None):
        return window_depths(capture, options)
    if not holds_histograms(capture):  # a geometry: nothing to read
        return window_depths(capture, options)
    depths = depth_planes(capture, options.z_min, options.z_max, options.planes,
                          z_auto=options.z_auto)
    return depths, "z_auto" if options.z_auto else "signal"


def wavelength(capture, options: Options) -> float:
    """The phasor field's wavelength λ (metres) of ``options`` for ``capture``, refused in one
    line where the capture's wall or bins cannot hold it."""
    lam = resolve_wavelength(capture, options.wavelength_m, options.wavelength_delta)
    pf.check_wavelength(capture, lam)
    return lam


def default_wavelength_delta(capture) -> float:
    """The default phasor-field wavelength in units of Δ: 4 (the paper's), 8 for a confocal
    capture (its kernels then work at λ/2 = 4Δ)."""
    return 8.0 if getattr(capture, "confocal", False) else 4.0


def resolve_wavelength(capture, wavelength_m: float | None,
                       wavelength_delta: float | None) -> float:
    """λ in metres (the phasor field's wavelength) from ``wavelength_m`` (metres) or
    ``wavelength_delta`` (units of the wall spacing Δ; default 4, confocal 8); the options
    checked that at most one is given and that it is positive."""
    if wavelength_m is not None:
        return float(wavelength_m)
    factor = default_wavelength_delta(capture) if wavelength_delta is None else wavelength_delta
    return float(factor) * capture.delta


def choose_laser(capture, laser: int | None):
    """The capture (or geometry) to reconstruct: laser ``laser`` of a multi-laser one (None: all
    of them, combined; a one-laser MultiLaserCapture is its laser), or ``capture`` itself
    (``laser`` 0 or None for a single-laser capture; None for a confocal one)."""
    if isinstance(capture, MultiLaserCapture):
        if laser is not None:
            return capture.laser_capture(laser)
        return capture.first if len(capture) == 1 else capture
    if not isinstance(capture, WallGeometry):
        raise OptionError(f"cannot reconstruct a {type(capture).__name__}; give a Capture or a "
                          "MultiLaserCapture")
    if laser is not None:
        if capture.confocal:
            raise OptionError("a confocal capture has no separate lasers; leave the laser "
                              "option out")
        if laser != 0:
            raise OptionError(f"laser {laser} does not exist; this capture has one laser "
                              "(laser 0)")
    return capture
