"""What the planner picks where an option is left to it, and why — once, at set-up.

* ``storage="auto"`` (the default): for RSD, ``asm`` (its angular spectrum: one FFT per plane
  and frequency instead of two) for the planes where it agrees with the sampled kernel
  (``fly``) within ``tolerance`` on this geometry, ``fly`` for the others (:func:`asm_split`):
  ``asm`` for all of them, ``fly`` for all, or ``fly+asm`` — the nearer planes ``fly``, the
  farther ``asm``; every other lens ``fly`` (nothing to store, no bank to make).
* ``fft=None`` (the default): the fastest FFT library installed that has not failed its checks
  on the device — scipy.fft on the host's cores on a CPU device whose memory is the host's
  (PoCL's), else VkFFT where the extra is installed, else reikna (the OpenCL backend decides
  it: :func:`zpnlos_cl.backends.opencl.choose_fft`); each VkFFT plan is checked against NumPy
  on its own frames before use, and where one fails the set-up is made again with reikna
  (:meth:`~zpnlos_cl.pipeline.preparation.Setup.again`).
* ``sampling="auto"`` (the default): the coarsest propagation lattice the band and the lens
  allow, the capture's own where the lens rules say so (:mod:`zpnlos_cl.physics.sampling`).

* ``first_bounce="auto"`` (the default): the wall's own return gated out where the capture
  holds one (its first returns begin before any hidden light can: a measured capture, e.g. at
  t = 0 in a rectified confocal file, as every release removes it), else kept (a rendered
  capture's first light is the hidden scene's); "first return not found: kept" or "no lit wall
  point: kept" say why nothing was gated (:func:`clean_capture`,
  :func:`zpnlos_cl.capture.cleanup.wall_return`).
* ``cycles=None`` (the default): a virtual pulse of PULSE_CYCLES periods whenever the volume
  has more than one plane (a single frequency has no time gating: it cannot say where along z
  the light came from), at the default wavelength raised where the capture's time resolution
  (its bins, a jitter it states) asks for a longer one (:func:`choose_pulse`); one plane: the
  paper's single frequency.

A choice is a :class:`Choice` (what was taken and why, in words); a given option is taken as
given. The reconstruction's modelled line and its file's attributes carry them.

The ``asm`` guard is a property of the geometry, not of one capture (a Reconstructor is set up
before it sees any H): it reconstructs point reflectors at the nearest and at the farthest
requested plane — at the voxels' centre and near their four corners, so that the widest angles
the volume holds are tested — at the band's lowest and highest kernel frequencies, with the
sampled RSD kernel and with ``asm``'s band-limited transfer function, both in float64 on the
frame ``asm`` would run on, and takes the largest max-normalised RMSE of |Φ| between them. (A
field filling the whole band, like speckle, would weigh the band edge that no focused image
depends on: on the paper's geometry it put asm 3e-2 from the kernel where these points put it
at 4e-3.)

Per plane (:func:`asm_split`): ``asm`` departs from the kernel most at the nearest planes (the
widest angles), so the guard measures the farthest plane and the nearest: both within the
tolerance, every plane is ``asm``; the farthest over it, every plane is ``fly``; else it bisects
for the nearest plane that is within the tolerance (log₂ P more planes measured), and the planes
from there on are ``asm`` — the same two-end check as the whole volume's, applied to the ``asm``
part — and the nearer ones ``fly``. A cliff of an order of magnitude in time at the threshold
becomes a share of the planes.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Generic, TypeVar

import numpy as np

DEFAULT_TOLERANCE = 1e-2  # max-normalised RMSE between asm and fly that asm may differ by


V = TypeVar("V")  # what was chosen: a pulse's periods (float), a storage mode's name (str)...


@dataclass(frozen=True)
class Choice(Generic[V]):
    """One choice of the planner: the ``value`` taken and ``why``, in a few words."""

    value: V
    why: str
    split: int | None = None  # storage ``fly+asm``: the first ``asm`` plane (nearer ones fly)

    def as_dict(self) -> dict:
        extra = {} if self.split is None else {"first_asm_plane": self.split}
        return {"value": self.value, "why": self.why} | extra


GUARD_POINTS = ((0.5, 0.5), (0.1, 0.1), (0.1, 0.9), (0.9, 0.1), (0.9, 0.9))  # of the voxels


def point_field(geometry, frequency: float, depth: float) -> np.ndarray:
    """The field on the wall (``geometry``'s lattice, complex128) whose propagation with the RSD
    kernel of plane ``depth`` at kernel ``frequency`` (cycles per metre) focuses on point
    reflectors there: at the voxels' centre and near their four corners (GUARD_POINTS, in
    fractions of the voxel extent), Σ_p exp(−2πi f R_p)/R_p."""
    (sy, sx), (ay, ax), (my, mx) = geometry.spacing, geometry.voxel_start, geometry.voxel_shape
    ys = sy * np.arange(geometry.wall_shape[0])[:, None]
    xs = sx * np.arange(geometry.wall_shape[1])[None, :]
    field = np.zeros(geometry.wall_shape, np.complex128)
    for fy, fx in GUARD_POINTS:
        py, px = (ay + fy * (my - 1)) * sy, (ax + fx * (mx - 1)) * sx
        r = np.sqrt((ys - py) ** 2 + (xs - px) ** 2 + depth * depth)
        field += np.exp(-2j * np.pi * np.mod(frequency * r, 1.0)) / r
    return field


def plane_error(geometry, lens, kernel_frequencies, depth: float) -> float:
    """The largest max-normalised RMSE of |Φ| between ``asm`` and the sampled RSD kernel at
    plane ``depth`` (metres) on ``geometry`` (the frame ``asm`` runs on), at the band's lowest
    and highest kernel frequencies (module notes)."""
    from ..physics.lenses import RsdTransfer, kernel_plane
    from ..volume.metric import rmse

    (cy, cx), (ny, nx) = geometry.crop, geometry.voxel_shape
    worst = 0.0
    for f in sorted(set(float(v) for v in (np.min(kernel_frequencies),
                                           np.max(kernel_frequencies)))):
        transfer = RsdTransfer(geometry, 1.0 / f)
        field = np.fft.fft2(point_field(geometry, f, depth), s=geometry.fft_shape)
        sampled = np.fft.fft2(kernel_plane(lens, geometry, depth, 1.0 / f), s=geometry.fft_shape)
        a = np.abs(np.fft.ifft2(field * transfer(depth))[cy:cy + ny, cx:cx + nx])
        b = np.abs(np.fft.ifft2(field * sampled)[cy:cy + ny, cx:cx + nx])
        worst = max(worst, rmse(a, b))
    return float(worst)


def asm_guard(geometry, lens, kernel_frequencies, depths) -> float:
    """The largest max-normalised RMSE of |Φ| between ``asm`` and the sampled RSD kernel on
    ``geometry`` (the frame ``asm`` runs on) at the nearest and farthest of ``depths`` (module
    notes)."""
    ends = sorted({float(np.min(depths)), float(np.max(depths))})
    return max(plane_error(geometry, lens, kernel_frequencies, z) for z in ends)


@dataclass(frozen=True)
class Split:
    """Where ``asm`` holds (:func:`asm_split`): ``first``, the first plane given to ``asm``
    (0: every plane; P: none), and the guard's errors measured at the nearest ``asm`` plane
    (``asm_error``, None where no plane is ``asm``) and at the farthest ``fly`` one (``fly_error``,
    None where none is ``fly``)."""

    first: int
    asm_error: float | None
    fly_error: float | None


def asm_split(geometry, lens, kernel_frequencies, depths, tolerance: float) -> Split:
    """The planes of ``depths`` (metres, increasing) that ``asm`` takes within ``tolerance``
    (module notes): the farthest and nearest measured, then a bisection between them."""
    z = np.asarray(depths, np.float64)
    error = lambda k: plane_error(geometry, lens, kernel_frequencies, float(z[k]))  # noqa: E731
    last = len(z) - 1
    if last > 0 and not np.all(np.diff(z) > 0):  # planes in no depth order: the whole volume's
        worst = asm_guard(geometry, lens, kernel_frequencies, z)
        return Split(0, worst, None) if worst <= tolerance else Split(len(z), None, worst)
    far = error(last)
    if far > tolerance:
        return Split(len(z), None, far)
    near = far if last == 0 else error(0)
    if near <= tolerance:
        return Split(0, max(near, far), None)
    fails, passes = 0, last  # error(fails) > tolerance >= error(passes)
    at_fail, at_pass = near, far
    while passes - fails > 1:
        mid = (fails + passes) // 2
        e = error(mid)
        if e <= tolerance:
            passes, at_pass = mid, max(e, far)
        else:
            fails, at_fail = mid, e
    return Split(passes, at_pass, at_fail)


def choose_storage(options, lens, asm_geometry, kernel_frequencies, depths) -> Choice[str]:
    """The storage for ``options.storage`` (module notes): ``asm``, ``fly`` or ``fly+asm`` (its
    ``split``: the first ``asm`` plane); ``asm_geometry``: the plane geometry on ``asm``'s
    frame; ``depths``: the planes (metres, increasing)."""
    if options.storage != "auto":
        return Choice(options.storage, "given")
    if lens.name != "rsd":
        return Choice("fly", f"{lens.label} has no angular spectrum; fly needs no bank")
    tolerance = DEFAULT_TOLERANCE if options.tolerance is None else options.tolerance
    split = asm_split(asm_geometry, lens, kernel_frequencies, depths, tolerance)
    if split.first == 0:
        return Choice("asm", f"asm within {split.asm_error:.1e} of the sampled kernel at the "
                             f"nearest and farthest planes (tolerance {tolerance:g})")
    if split.asm_error is None:
        return Choice("fly", f"asm differs by {split.fly_error:.1e} from the sampled kernel "
                             f"here, over the tolerance {tolerance:g}")
    z = np.asarray(depths, np.float64)
    return Choice("fly+asm", f"fly for the {split.first} planes nearer than {z[split.first]:.3g} m "
                             f"(asm differs by {split.fly_error:.1e} there), asm for the "
                             f"{len(z) - split.first} from there on (within "
                             f"{split.asm_error:.1e}; tolerance {tolerance:g})", split.first)


PULSE_CYCLES = 4.0  # the default pulse's length in periods (Liu et al.'s phasor fields use 4-5)
BIN_WAVELENGTHS = 2.0  # the band's shortest wavelength spans at least 2 bins (their Nyquist)


def band_edge_factor(cycles: float) -> float:
    """λ_c over the shortest wavelength of a ``cycles``-period pulse's band (its ±3 standard
    deviations): 1 + 9 / (π · cycles)."""
    return 1.0 + 9.0 / (np.pi * cycles)


def capture_jitter(capture) -> float | None:
    """The system jitter a capture states (its FWHM in ``scene_info[JITTER_KEY]``, metres of
    path, :data:`zpnlos_cl.capture.model.JITTER_KEY`; a multi-laser capture's largest), or
    None."""
    from ..capture.model import JITTER_KEY, laser_captures

    values = [float(v) for one in laser_captures(capture)
              if (v := (getattr(one, "scene_info", None) or {}).get(JITTER_KEY)) is not None]
    return max(values) if values else None


def choose_pulse(options, capture, planes: int,
                 wavelength: float) -> tuple[Choice[float], float]:
    """The pulse length (periods, 0: a single frequency) for ``options.cycles`` and the
    wavelength (metres) it is taken at: given as given; unset, PULSE_CYCLES for more than one
    plane, the default ``wavelength`` lengthened (when none was given) until the band's
    shortest wavelength spans BIN_WAVELENGTHS bins and the jitter the capture states."""
    if options.cycles is not None:
        return Choice(float(options.cycles), "given"), wavelength
    if planes <= 1:
        return Choice(0.0, "one plane: the paper's single frequency"), wavelength
    factor = band_edge_factor(PULSE_CYCLES)
    jitter = capture_jitter(capture)
    floor = factor * max(BIN_WAVELENGTHS * capture.delta_t, jitter or 0.0)
    why = f"{planes} planes and no frequency given: a single frequency cannot tell depth"
    given = options.wavelength_m is not None or options.wavelength_delta is not None
    if floor > wavelength and not given:
        source = "the stated jitter" if jitter and jitter * factor >= floor else "the bins"
        return Choice(PULSE_CYCLES, why + f"; λ {floor:.4g} m, the shortest {source} "
                                          "support"), floor
    return Choice(PULSE_CYCLES, why + f"; λ {wavelength:.4g} m"), wavelength


BOUNCE_WORDS = {"removed": "the wall's own return, before any hidden light: gated out",
                "not found": "first return not found",
                "not in file": "the file holds no wall return (its release gates it out)",
                "dark": "no lit wall point, too dark to find a first return"}


def clean_capture(capture, options) -> tuple[object, Choice | None]:
    """``capture`` after the options' clean-up (``t_range``, ``first_bounce``,
    ``subtract_background``; a lazy view) and the choice made for its first bounce (None for
    a geometry, which holds no H)."""
    from ..capture.cleanup import clean
    from ..capture.model import holds_histograms, laser_captures

    if not holds_histograms(capture):
        return capture, None
    remove = {"auto": None, "remove": True, "keep": False}[options.first_bounce]
    cleaned = clean(capture, t_range=options.t_range, remove_first_bounce=remove,
                    subtract_background=options.subtract_background)
    if options.first_bounce != "auto":
        return cleaned, Choice(options.first_bounce, "given")
    found = [(one.scene_info.get("cleanup") or {}).get("first_bounce", "not found")
             for one in laser_captures(cleaned)]
    kind = "removed" if "removed" in found else ("dark" if all(f == "dark" for f in found) else
                                                 "not in file" if all(f == "not in file"
                                                                      for f in found)
                                                 else "not found")
    if kind == "removed":
        return cleaned, Choice("gated", BOUNCE_WORDS[kind] + "; --keep-first-bounce keeps it")
    return cleaned, Choice("kept", BOUNCE_WORDS[kind])


def sampling_choice(options, lattice,
                    capture_shape: tuple[int, int]) -> Choice[str | float]:
    """What the propagation lattice is (``native``, ``auto``, a spacing), and why."""
    if options.sampling != "auto":
        return Choice(options.sampling, "given")
    if tuple(lattice.shape) != tuple(capture_shape):
        return Choice("auto", f"the coarsest lattice the band and the lens allow "
                              f"({lattice.shape[1]}x{lattice.shape[0]})")
    return Choice("native", "the capture's lattice: the band or the lens allows no coarser one")
