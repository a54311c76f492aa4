"""The reconstructed volume's grid: voxels on the propagation lattice in x and y (the whole wall,
or a region of it given by x and y ranges), a set of depth planes in z.

The lattice is the wall's (or the coarser one of :mod:`zpnlos_cl.sampling`): samples
x_0 + j·Δ', x_0 the wall's first sample, for every integer j (beyond the wall too). A range
[A, B] (metres) is snapped to it: its voxels are j = round((A − x_0)/Δ') … round((B − x_0)/Δ'),
the lattice points nearest to A and to B and every one between (at least one voxel).

Depth planes default to the depths where the capture can hold a reflector, spaced by the wall's
sampling Δ (all lengths in metres of optical path). Voxels sit on the wall lattice, at depth z
over their own wall point. A voxel v at depth z has hidden paths (laser point -> voxel -> wall)
from |x_l − v| + z (back to the wall point below it) up to sqrt(z² + D_l²) + sqrt(z² + D²), with
D_l and D the largest lateral distances from the laser point and from any wall point to a voxel;
the shortest is at least 2z and at most sqrt(z² + D_l²) + z.

* Far end: a path of length t reaches depth t/2 at most, so the last path of the time window
  (t_end less the shortest device paths) bounds the volume.
* Near end, from the window: planes whose longest path ends before t_start (less the longest
  device paths) cannot be recorded; never nearer than Δ.
* Near end, from the signal (the default when H holds any): a reflector at v returns light from
  its shortest path on, so if the first time bin with significant energy is at t_first, every
  voxel whose shortest path is shorter than t_first is empty. Depths z with
  sqrt(z² + D_l²) + z < t_first hold no such voxel: the nearest plane is
  z = (t_first² − D_l²) / (2 t_first) (t_first less one bin and less the longest device path, to
  stay on the safe side). A bin is significant when its histogram summed over the wall exceeds
  SIGNAL_FRACTION of the brightest bin's, both above the darkest bin's (a constant ambient floor
  does not count as signal). This costs one pass over H, summed over the wall a block of bins at
  a time, and only when the nearest plane is not given.
* Both ends from the signal (``z_auto``, :func:`signal_depth_range`): the range of the capture's
  hidden-scene light. Per wall point, the bins whose hidden path is shorter than the wall-plane
  path |x_l − x_s| plus a guard (FIRST_BOUNCE_GUARD_DELTAS Δ and two bins) hold only first-bounce
  light (no hidden point can send light sooner: the triangle inequality) and are left out; the
  rest is averaged over the wall points that count, in windows of SMOOTH_DELTAS Δ of bins.
  The noise floor is an ambient level, its noise estimated from the bins of the quietest
  windows; the light is the core of windows standing CORE_SIGMAS noise deviations (and
  SIGNAL_FRACTION of the brightest) above it, grown by ever longer windows beside it while they
  stand EXTEND_SIGMAS out (:func:`lit_bins`). From the first and last lit bins t_first and
  t_last: the near end as above from t_first, the far end t_last / 2 (a reflector at depth z sends no light shorter than 2z, so
  any reflector deeper than t_last / 2 would have sent all its light after the last lit bin),
  each widened by AUTO_MARGIN_DELTAS Δ and kept within the window's reach. Both bounds hold for
  every reflector whose light rises above the floor. A capture whose brightest light stands
  less than TRUST_SIGMAS deviations out (so faint that an object's fainter parts may stay
  below the floor: at 32², 10³ photons on an ambient floor of 0.2 per bin and wall point, the
  cube's and the chair's far parts did) keeps the window's reach, with a warning. One pass
  over H.

Confocal captures: the hidden path of voxel v seen from wall point x_s is 2 |x_v − x_s|, with no
laser reach: the shortest is 2z (from the wall point below the voxel, for every voxel of the
plane), the longest 2 sqrt(z² + D²). So the far end is t/2 as before, the window's near end is
where 2 sqrt(z² + D²) reaches t_start, and the signal's nearest plane is z = t_first / 2 (the
laser-reach formula with D_l = 0). Multi-laser captures: the union of their lasers' ranges (each
laser's H scanned once for its first signal).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

import warnings

from .captures import Capture, MultiLaserCapture, bin_ranges
from .errors import OptionError, ZpnlosWarning

SIGNAL_FRACTION = 1e-3  # of the brightest bin's wall sum (above the darkest): a bin holds signal
SCAN_BYTES = 64 * 2**20  # bytes of H summed per step when looking for the first signal
FIRST_BOUNCE_GUARD_DELTAS = 2.0  # first-bounce light: hidden path < |x_l − x_s| + 2Δ (+ 2 bins)
SMOOTH_DELTAS = 2.0  # the hidden light's time profile is smoothed over 2Δ of path
QUIET_FRACTION = 0.1  # the quietest tenth of the bins gives the noise floor and its spread
CORE_SIGMAS = 6.0  # a window of the light's core stands 6 noise deviations above the floor
EXTEND_SIGMAS = 4.0  # the light beside the core: 4 deviations (a few false windows in 10⁴)
TRUST_SIGMAS = 30.0  # z_auto trusts light whose brightest window stands 30 deviations out
AUTO_MARGIN_DELTAS = 2.0  # z_auto widens its range by 2Δ (half the default wavelength) each side


@dataclass(frozen=True)
class VolumeGrid:
    """Voxel centres of a volume ``[z, y, x]``, metres (x and y are the wall's columns and rows)."""

    x: np.ndarray
    y: np.ndarray
    z: np.ndarray

    @property
    def shape(self) -> tuple[int, int, int]:
        """``(P, Ny, Nx)``."""
        return (len(self.z), len(self.y), len(self.x))


def hidden_path_range(capture: Capture) -> tuple[float, float]:
    """Shortest and longest hidden path (laser point -> scene -> wall) the time window holds, m."""
    paths = capture.bounce_paths()
    return capture.t_start - float(paths.max()), capture.t_end - float(paths.min())


def path_span(capture: Capture, grid: VolumeGrid) -> tuple[float, float]:
    """Shortest and longest hidden path (laser point -> voxel -> wall point), metres, over every
    voxel of ``grid`` and every wall point.

    Both legs grow with the depth, so the shortest is at the nearest plane (each voxel to its
    nearest wall point) and the longest at the farthest plane (each voxel to its farthest wall
    corner); laterally every voxel column is evaluated. Confocal: the path 2 |x_v − x_s|;
    several lasers: the span of all of them.
    """
    if isinstance(capture, MultiLaserCapture):
        spans = [path_span(one, grid) for one in capture.captures]
        return min(s[0] for s in spans), max(s[1] for s in spans)
    sx, sy = capture.sensor_x, capture.sensor_y
    x, y = np.asarray(grid.x, dtype=np.float64), np.asarray(grid.y, dtype=np.float64)

    def nearest(axis, wall):
        return np.abs(axis[:, None] - wall[None, :]).min(axis=1) ** 2

    def farthest(axis, wall):
        return np.maximum(np.abs(axis - wall.min()), np.abs(axis - wall.max())) ** 2

    near, far = float(np.min(grid.z)), float(np.max(grid.z))
    if capture.confocal:
        shortest = 2 * np.sqrt(nearest(y, sy)[:, None] + nearest(x, sx)[None, :] + near * near)
        longest = 2 * np.sqrt(farthest(y, sy)[:, None] + farthest(x, sx)[None, :] + far * far)
        return float(shortest.min()), float(longest.max())
    laser = capture.laser
    to_laser = (y[:, None] - laser[1]) ** 2 + (x[None, :] - laser[0]) ** 2
    shortest = (np.sqrt(to_laser + near * near)
                + np.sqrt(nearest(y, sy)[:, None] + nearest(x, sx)[None, :] + near * near))
    longest = (np.sqrt(to_laser + far * far)
               + np.sqrt(farthest(y, sy)[:, None] + farthest(x, sx)[None, :] + far * far))
    return float(shortest.min()), float(longest.max())


def laser_reach(capture: Capture) -> float:
    """The largest lateral distance D_l from the laser point to a voxel (a wall corner), m;
    0 for a confocal capture (its laser is at the sensor: no separate illumination path)."""
    if capture.confocal:
        return 0.0
    xs, ys = capture.sensor_x, capture.sensor_y
    corners = np.array([(x, y) for x in (xs[0], xs[-1]) for y in (ys[0], ys[-1])])
    return float(np.max(np.hypot(*(corners - capture.laser[:2]).T)))


def first_signal_bin(capture: Capture, fraction: float = SIGNAL_FRACTION) -> int | None:
    """The first time bin whose histogram summed over the wall exceeds ``fraction`` of the
    brightest bin's (both measured above the darkest bin's); None when H holds no signal.

    Reads H once, a block of bins at a time; bins holding NaN/inf are not counted (the
    reconstruction refuses them when it reads H).
    """
    ny, nx = capture.shape
    sums = np.empty(capture.n_bins)
    for k0, k1 in bin_ranges(capture.n_bins, 4 * ny * nx, SCAN_BYTES):
        block = np.asarray(capture.H[k0:k1])
        sums[k0:k1] = block.reshape(k1 - k0, -1).sum(axis=1, dtype=np.float64)
    finite = np.isfinite(sums)
    if not finite.any():
        return None
    excess = sums - sums[finite].min()
    peak = excess[finite].max()
    if not peak > 0:
        return None
    return int(np.flatnonzero(finite & (excess > fraction * peak))[0])


def signal_depth(capture: Capture) -> float | None:
    """The nearest depth (m) at which a reflector could have sent the capture's first
    significant return (see the module notes); None when H holds no signal."""
    first = first_signal_bin(capture)
    if first is None:
        return None
    return nearest_depth(capture, first, capture.bounce_paths())


def nearest_depth(capture: Capture, first: int, paths: np.ndarray) -> float:
    """The nearest depth (m) whose shortest path reaches bin ``first`` (less one bin and the
    longest device path in ``paths``, to stay on the safe side): z = (t² − D_l²) / (2t), 0 when
    t ≤ D_l (module notes)."""
    t_first = capture.t_start + (first - 1) * capture.delta_t - float(paths.max())
    reach = laser_reach(capture)
    if t_first <= reach:
        return 0.0
    return (t_first * t_first - reach * reach) / (2.0 * t_first)


def first_hidden_bins(capture: Capture) -> np.ndarray:
    """Per wall point, the first time bin that can hold hidden-scene light rather than first
    bounce: hidden path (t less the device paths) at least |x_l − x_s| plus the guard (module
    notes; confocal: x_l = x_s, the guard alone), int ``(Ny · Nx,)``."""
    xs, ys = np.meshgrid(capture.sensor_x, capture.sensor_y)
    wall_path = (np.zeros_like(xs) if capture.confocal
                 else np.hypot(xs - capture.laser[0], ys - capture.laser[1]))
    guard = FIRST_BOUNCE_GUARD_DELTAS * capture.delta + 2 * capture.delta_t
    earliest = wall_path + guard + capture.bounce_paths()
    return np.ceil((earliest - capture.t_start) / capture.delta_t).astype(np.int64).reshape(-1)


def hidden_light(capture: Capture) -> tuple[np.ndarray, np.ndarray]:
    """The capture's hidden-scene light per bin: H summed over the wall points whose
    first-bounce bins are past (:func:`first_hidden_bins`), and how many wall points count, both
    float64 ``(T,)`` (bins holding NaN/inf count none). One pass over H, a block of bins at a
    time."""
    ny, nx = capture.shape
    first = first_hidden_bins(capture)
    sums, counts = np.zeros(capture.n_bins), np.zeros(capture.n_bins)
    for k0, k1 in bin_ranges(capture.n_bins, 4 * ny * nx, SCAN_BYTES):
        block = np.asarray(capture.H[k0:k1], dtype=np.float64).reshape(k1 - k0, -1)
        counting = np.arange(k0, k1)[:, None] >= first[None, :]
        sums[k0:k1] = np.where(counting, block, 0.0).sum(axis=1)
        counts[k0:k1] = counting.sum(axis=1)
    bad = ~np.isfinite(sums)
    sums[bad], counts[bad] = 0.0, 0.0
    return sums, counts


@dataclass(frozen=True)
class LitBins:
    """Where a capture's hidden-scene light lies in time (:func:`lit_bins`).

    Attributes:
        first, last: the first and last time bin holding light above the noise floor.
        significance: the largest excess of a window over the floor, in noise deviations
            (inf for a capture without noise).
    """

    first: int
    last: int
    significance: float

    @property
    def trusted(self) -> bool:
        """Whether the light stands far enough above the noise (TRUST_SIGMAS) for its faint
        parts to have been found too."""
        return self.significance >= TRUST_SIGMAS


def lit_bins(capture: Capture) -> LitBins | None:
    """The time bins holding the capture's hidden-scene light above its noise floor (module
    notes), or None when none does.

    Noise model: each value (one wall point, one bin) carries noise of variance v, so the mean
    of N values has variance v / N. v is estimated from the residuals inside the quiet windows
    of w = SMOOTH_DELTAS Δ of bins (at least 2): Σ_k n_k (m_k − M)² / (w − 1) for bin means m_k
    of n_k values around the window's mean M; unlike the windows' own spread, these do not
    depend on having picked the windows for their low M.

    1. The core: the first and last window of w bins whose excess over the floor (the median
       of the quiet windows' means) exceeds CORE_SIGMAS sqrt(v / N) and SIGNAL_FRACTION of the
       brightest window's excess.
    2. The floor again, as the median of the windows outside the core (where most bins are
       quiet this is the ambient level itself, not the quiet tenth's low tail).
    3. Faint light beside the core: windows of w, 2w, 4w, … bins just before and after it are
       added while their excess passes EXTEND_SIGMAS sqrt(v / N) (a tail too faint for w bins
       can pass for more, its noise falling as the square root of their number); before the
       core, SIGNAL_FRACTION of the brightest excess too (as for the default near end), after
       it not (a far object may be far fainter than a near one).
    """
    sums, counts = hidden_light(capture)
    width = max(2, int(round(SMOOTH_DELTAS * capture.delta / capture.delta_t)))
    if capture.n_bins < 2 * width or counts.sum() == 0:
        return None
    total = np.concatenate([[0.0], np.cumsum(sums)])
    number = np.concatenate([[0.0], np.cumsum(counts)])

    def window(k0, k1):  # mean of the values of bins k0 … k1 − 1, and their number
        n = number[k1] - number[k0]
        return ((total[k1] - total[k0]) / n if n > 0 else np.nan), n

    starts = np.arange(capture.n_bins - width + 1)
    n_w = number[starts + width] - number[starts]
    good = starts[n_w > 0]
    if len(good) < 3:
        return None
    mean = (total[good + width] - total[good]) / n_w[good]
    with np.errstate(invalid="ignore", divide="ignore"):
        bin_means = np.where(counts > 0, sums / counts, 0.0)
    order = np.argsort(mean)[:max(3, int(np.ceil(QUIET_FRACTION * len(good))))]
    residuals = [np.sum(counts[j:j + width] * (bin_means[j:j + width] - mean[i]) ** 2)
                 for i, j in zip(order, good[order])]
    variance = float(np.mean(residuals)) / (width - 1)
    floor = float(np.median(mean[order]))
    peak = float(mean.max()) - floor
    if not peak > 0:
        return None

    def excess(k0, k1, sigmas, fraction):
        value, n = window(k0, k1)
        return n > 0 and value - floor > max(sigmas * np.sqrt(variance / n), fraction * peak)

    deviation = np.sqrt(variance / n_w[good])
    significance = (float(np.max((mean - floor) / deviation)) if variance > 0 else np.inf)
    core = [j for j in good if excess(j, j + width, CORE_SIGMAS, SIGNAL_FRACTION)]
    if not core:
        return None
    first, last = core[0], core[-1] + width  # bins first … last − 1
    outside = mean[(good + width <= first) | (good >= last)]
    if len(outside) >= 3:
        floor = float(np.median(outside))
    first = grow(first, -1, width, lambda k0, k1: excess(k0, k1, EXTEND_SIGMAS, SIGNAL_FRACTION))
    last = grow(last, capture.n_bins + 1, width, lambda k0, k1: excess(k0, k1, EXTEND_SIGMAS, 0.0))
    return LitBins(int(first), int(last - 1), significance)


def grow(edge: int, limit: int, width: int, lit) -> int:
    """Move an edge of the lit bins outward (towards ``limit``, exclusive: −1 or T + 1) over the
    windows beside it that ``lit(k0, k1)`` accepts: windows of ``width``, 2 ``width``, …
    bins; a lit window is first halved while its nearer half is lit too, and after each step
    the windows start again at ``width`` bins."""
    step = 1 if limit > edge else -1

    def span(size):
        return (edge, edge + size) if step > 0 else (edge - size, edge)

    size = width
    while (limit - edge) * step > size:
        if lit(*span(size)):
            while size > width and lit(*span(size // 2)):
                size //= 2
            edge, size = edge + step * size, width
        else:
            size *= 2
    return edge


def signal_depth_range(capture: Capture) -> tuple[float, float] | None:
    """Nearest and farthest depth (m) that can hold the reflectors whose light the capture
    records above its noise floor, widened by the margin (module notes: ``z_auto``), before
    clipping to the window's reach; None when H holds no such light."""
    bins = lit_bins(capture)
    if bins is None:
        return None
    if not bins.trusted:
        warnings.warn(
            f"z_auto: the capture's hidden-scene light stands only {bins.significance:.3g} noise "
            f"deviations above its floor (under {TRUST_SIGMAS:g}), too faint to tell where its "
            "faintest parts end; the depth range is what the time window can reach. Give "
            "z_min/z_max, or collect more photons.", ZpnlosWarning, stacklevel=4)
        return None
    paths = capture.bounce_paths()
    margin = AUTO_MARGIN_DELTAS * capture.delta
    t_last = capture.t_start + (bins.last + 1) * capture.delta_t - float(paths.min())
    return nearest_depth(capture, bins.first, paths) - margin, t_last / 2.0 + margin


def depth_range(capture: Capture, signal: bool = True, auto: bool = False) -> tuple[float, float]:
    """Nearest and farthest depth (m) of the default planes (module notes): the depths the time
    window can reach, the near end moved out to where the capture holds signal when ``signal``
    (one pass over H) and H holds any; with ``auto`` both ends from the range of the capture's
    hidden-scene light (:func:`signal_depth_range`, one pass over H) instead. A multi-laser
    capture's is the union of its lasers'."""
    if isinstance(capture, MultiLaserCapture):
        ranges = [depth_range(one, signal, auto) for one in capture.captures]
        return min(r[0] for r in ranges), max(r[1] for r in ranges)
    t_lo, t_hi = hidden_path_range(capture)
    xs, ys = capture.sensor_x, capture.sensor_y
    reach_laser = laser_reach(capture)
    reach_wall = float(np.hypot(xs[-1] - xs[0], ys[-1] - ys[0]))
    floor = capture.delta

    def longest(z: float) -> float:
        if capture.confocal:
            return 2.0 * np.hypot(z, reach_wall)
        return np.hypot(z, reach_laser) + np.hypot(z, reach_wall)

    z_far = t_hi / 2.0
    if z_far <= floor:
        raise OptionError(
            f"the capture's time window ends at {capture.t_end:.4g} m of path, too early to "
            "reach any depth; check t_start and delta_t or give z_min/z_max")
    z_near = floor
    if longest(0.0) < t_lo:
        lo, hi = 0.0, z_far
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if longest(mid) < t_lo else (lo, mid)
        z_near = max(floor, hi)
    if auto:
        found = signal_depth_range(capture)
        if found is not None:
            near, far = max(z_near, found[0]), min(z_far, found[1])
            if near <= far:
                return near, far
        return z_near, z_far
    if signal:
        nearest = signal_depth(capture)
        if nearest is not None:
            z_near = min(max(z_near, nearest), z_far)
    return z_near, z_far


def depth_planes(capture: Capture, z_min: float | None = None, z_max: float | None = None,
                 planes: int | None = None, z_auto: bool = False) -> np.ndarray:
    """Depths of the reconstruction planes, metres, float64, increasing.

    Unset ends come from :func:`depth_range` (metres; H is scanned for the first signal only
    when ``z_min`` is unset; a given ``z_max`` nearer than that signal keeps the window's near
    end), or with ``z_auto`` from the range of the hidden-scene light (a given end beyond the
    other keeps the window's reach there); unset ``planes`` gives a spacing of about Δ.
    """
    if planes is not None and (int(planes) != planes or planes < 1):
        raise OptionError(f"planes must be a whole number >= 1, got {planes}")
    lo = hi = None
    if z_min is None or z_max is None:
        lo, hi = depth_range(capture, signal=z_min is None, auto=z_auto)
        if (z_min is None and z_max is not None and lo > z_max) or (
                z_max is None and z_min is not None and hi < z_min):
            lo, hi = depth_range(capture, signal=False)
    z_min = lo if z_min is None else float(z_min)
    z_max = hi if z_max is None else float(z_max)
    if not (np.isfinite(z_min) and z_min > 0):
        raise OptionError(f"z_min must be a depth > 0 m in front of the wall, got {z_min}")
    if not (np.isfinite(z_max) and z_max >= z_min):
        raise OptionError(f"z_max ({z_max}) must be at least z_min ({z_min})")
    if planes is None:
        planes = int(round((z_max - z_min) / capture.delta)) + 1
    if planes == 1:
        return np.array([0.5 * (z_min + z_max)]) if z_max > z_min else np.array([z_min])
    return np.linspace(z_min, z_max, int(planes))


def depth_source(depths=None, z_min: float | None = None, z_max: float | None = None,
                 z_auto: bool = False) -> str:
    """Where a reconstruction's depth planes come from: ``given`` (explicit depths or both
    ends), ``z_auto`` (:func:`signal_depth_range`) or ``signal`` (the defaults of
    :func:`depth_range`)."""
    if depths is not None or (z_min is not None and z_max is not None):
        return "given"
    return "z_auto" if z_auto else "signal"


def check_depths(depths) -> np.ndarray:
    """``depths`` (m) as a float64 vector; OptionError unless they are finite and > 0."""
    depths = np.asarray(depths, dtype=np.float64).reshape(-1)
    if len(depths) == 0 or not np.all(np.isfinite(depths)) or np.any(depths <= 0):
        raise OptionError("depth planes must be finite depths > 0 m in front of the wall")
    return depths


def check_range(value_range, name: str) -> tuple[float, float] | None:
    """``(A, B)`` metres, A ≤ B, both finite, from a user's range (None stays None)."""
    if value_range is None:
        return None
    try:
        lo, hi = (float(v) for v in value_range)
    except (TypeError, ValueError):
        raise OptionError(f"{name} must be two numbers A B in metres, got {value_range!r}") from None
    if not (np.isfinite(lo) and np.isfinite(hi)):
        raise OptionError(f"{name} must be finite, got {lo} {hi}")
    if hi < lo:
        raise OptionError(f"{name} must run from the smaller value to the larger, got {lo} {hi}")
    return lo, hi


def snap_range(value_range, first: float, spacing: float, count: int,
               name: str) -> tuple[int, int]:
    """Lattice index of the first voxel and the number of voxels of ``value_range`` = (A, B)
    metres on the lattice first + j·spacing (module notes); None: the ``count`` field samples."""
    if value_range is None:
        return 0, int(count)
    lo, hi = check_range(value_range, name)
    j0 = int(np.round((lo - first) / spacing))
    j1 = int(np.round((hi - first) / spacing))
    return j0, max(1, j1 - j0 + 1)


def voxel_lattice(sampling, x_range=None, y_range=None) -> tuple[tuple[int, int], tuple[int, int]]:
    """``(voxel_start (ay, ax), voxel_shape (My, Mx))`` of the ranges (metres) snapped to a
    :class:`~zpnlos_cl.sampling.Sampling` lattice."""
    ay, my = snap_range(y_range, sampling.origin[0], sampling.spacing[0], sampling.shape[0],
                        "y_range")
    ax, mx = snap_range(x_range, sampling.origin[1], sampling.spacing[1], sampling.shape[1],
                        "x_range")
    return (ay, ax), (my, mx)


def volume_grid(capture: Capture, depths: np.ndarray, sampling=None,
                voxel_start: tuple[int, int] = (0, 0),
                voxel_shape: tuple[int, int] | None = None) -> VolumeGrid:
    """The grid of a volume at ``depths`` (m): the capture's wall lattice, or ``voxel_shape``
    voxels from lattice index ``voxel_start`` of a :class:`~zpnlos_cl.sampling.Sampling`."""
    depths = check_depths(depths)
    if sampling is None or (sampling.shape == capture.shape and voxel_shape in (None, capture.shape)
                            and tuple(voxel_start) == (0, 0)):
        return VolumeGrid(capture.sensor_x.copy(), capture.sensor_y.copy(), depths)
    my, mx = sampling.shape if voxel_shape is None else voxel_shape
    y = sampling.origin[0] + (voxel_start[0] + np.arange(my)) * sampling.spacing[0]
    x = sampling.origin[1] + (voxel_start[1] + np.arange(mx)) * sampling.spacing[1]
    return VolumeGrid(x, y, depths)
