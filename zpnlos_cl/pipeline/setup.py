"""What a reconstruction models, decided from its options before any work: the lens, the
wavelength and frequencies, the depth planes and voxels, the propagation lattice, the backend
and its plane geometry (FFT frame).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from ..backends import check_backend, open_backend
from ..budget import parse_size
from ..capture.model import Capture, MultiLaserCapture
from ..errors import OptionError, ZpnlosWarning
from ..physics import limits
from ..physics import phasor_field as pf
from ..physics.geometry import next_power_of_two, plane_geometry
from ..physics.lenses import Lens
from ..physics.pulse_sum import check_pulse_sum, resolve_pulse_sum
from ..physics.sampling import choose_sampling, lateral_extent
from ..physics.storage import check_storage
from ..volume.depths import depth_planes
from ..volume.grid import check_depths, VolumeGrid, check_range, volume_grid, voxel_lattice


def default_wavelength_delta(capture) -> float:
    """The default phasor-field wavelength in units of Δ: 4 (the paper's), 8 for a confocal
    capture (its kernels then work at λ/2 = 4Δ)."""
    return 8.0 if getattr(capture, "confocal", False) else 4.0


def resolve_wavelength(capture: Capture, wavelength_m: float | None,
                       wavelength_delta: float | None) -> float:
    """λ in metres (the phasor field's wavelength) from ``wavelength_m`` (metres) or
    ``wavelength_delta`` (units of the wall spacing Δ; default 4, confocal 8)."""
    if wavelength_m is not None and wavelength_delta is not None:
        raise OptionError("give the wavelength in metres or in units of Δ, not both")
    if wavelength_m is not None:
        return float(wavelength_m)
    factor = (default_wavelength_delta(capture) if wavelength_delta is None
              else float(wavelength_delta))
    if not (np.isfinite(factor) and factor > 0):
        raise OptionError(f"wavelength in units of Δ must be > 0, got {wavelength_delta}")
    return factor * capture.delta


@dataclass
class Setup:
    """What a reconstruction models, decided before any work: the lens, the frequencies, the
    voxel grid, the backend and the plane geometry (its FFT frame). :func:`plan_reconstruction`
    and :func:`reconstruct` share it."""

    capture: Capture
    lens: Lens
    storage: str
    frequencies: pf.Frequencies
    grid: VolumeGrid
    engine: object
    geometry: object
    sampling: object = None
    laser: int | None = None
    pulse_sum: str = "per-frequency"  # what runs: per-frequency or spectral

    def plan(self, budget=None, lens: Lens | None = None, storage: str | None = None):
        """The backend's plan within ``budget`` (bytes or text like ``"64MB"``; None: the
        device's limits), for this setup's or another ``lens`` / ``storage``."""
        budget = None if budget is None else parse_size(budget)
        return self.engine.plan(self.capture, lens or self.lens, storage or self.storage,
                                self.geometry, self.frequencies, self.grid, budget,
                                pulse_sum=self.pulse_sum)


def setup(capture: Capture, lens: str | Lens = "bzp", *, bits: int | None = None,
          window: int | None = None, packed: bool | None = None, storage: str = "fly",
          backend: str = "opencl", device=None, wavelength_m: float | None = None,
          wavelength_delta: float | None = None, cycles: float = 0.0, frequencies: str = "volume",
          depths=None, z_min: float | None = None, z_max: float | None = None,
          planes: int | None = None, z_auto: bool = False, x_range=None, y_range=None,
          sampling="native", fft: str | None = None, laser: int | None = None,
          pulse_sum: str | None = None) -> Setup:
    """Check the options of :func:`reconstruct` (same arguments) and decide what it models;
    warns (:class:`ZpnlosWarning`) where the lens is known to fail."""
    check_pulse_sum(pulse_sum, bool(cycles))
    capture = choose_laser(capture, laser)
    if isinstance(lens, Lens):
        if (bits, window, packed) != (None, None, None):
            raise OptionError("give bits, window and packing in the Lens, not beside it")
    else:
        lens = Lens(str(lens).lower(), bits=bits, window=window, packed=packed)
    check_storage(storage, lens)
    check_backend(backend)
    pf.check_frequency_mode(frequencies)
    lam = resolve_wavelength(capture, wavelength_m, wavelength_delta)
    pf.check_wavelength(capture, lam)
    if depths is None:
        depths = depth_planes(capture, z_min, z_max, planes, z_auto=bool(z_auto))
    elif z_auto:
        raise OptionError("give depths or z_auto, not both")
    depths = check_depths(depths)
    x_range, y_range = check_range(x_range, "x_range"), check_range(y_range, "y_range")
    lattice = choose_sampling(capture, lens, pf.highest_frequency(capture, lam, cycles), depths,
                              sampling, lateral_extent(capture, x_range, y_range))
    start, shape = voxel_lattice(lattice, x_range, y_range)
    grid = volume_grid(capture, depths, lattice, start, shape)
    freqs = pf.pulse_frequencies(capture, lam, cycles, grid, frequencies)
    for message in limits.reconstruction_warnings(capture, lens, freqs, grid.z, lattice.spacing):
        warnings.warn(message, ZpnlosWarning, stacklevel=3)  # each distinct sentence once
    engine = open_backend(backend, device, fft)
    geometry = plane_geometry(lattice.shape, lattice.spacing, frame_size(engine, storage), shape,
                              start, capture.shape)
    summed = resolve_pulse_sum(pulse_sum, freqs.is_pulse, bool(getattr(capture, "confocal", False)))
    return Setup(capture, lens, storage, freqs, grid, engine, geometry, lattice, laser, summed)


def choose_laser(capture, laser: int | None):
    """The capture to reconstruct: laser ``laser`` of a multi-laser capture (None: all of
    them, combined; a one-laser MultiLaserCapture is its laser), or ``capture`` itself
    (``laser`` 0 or None for a single-laser capture; None for a confocal one)."""
    if isinstance(capture, MultiLaserCapture):
        if laser is not None:
            return capture.laser_capture(laser)
        return capture.first if len(capture) == 1 else capture
    if not isinstance(capture, Capture):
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


def frame_size(engine, storage: str):
    """The FFT frame sizes of a reconstruction: the backend's fast sizes, except for ``asm``,
    whose band-limited transfer function depends on the frame it is sampled on: there the NumPy
    and reikna paths take the same frame (the smallest power of two ≥ N + M − 1), so they agree;
    ``fft="vkfft"`` keeps its own fast (2·3·5-smooth) frame, which is the same power of two
    wherever that is the smallest smooth size (every 2^k-point wall with M = N) and otherwise
    differs from the others' ``asm`` by the band limit's sampling (tested)."""
    if storage == "asm" and getattr(engine, "fft", "reikna") != "vkfft":
        return next_power_of_two
    return engine.fast_fft_size
