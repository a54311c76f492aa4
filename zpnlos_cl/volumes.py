"""The reconstructed volume's grid: the wall lattice in x and y, a set of depth planes in z.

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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .captures import Capture, bin_ranges
from .errors import OptionError

SIGNAL_FRACTION = 1e-3  # of the brightest bin's wall sum (above the darkest): a bin holds signal
SCAN_BYTES = 64 * 2**20  # bytes of H summed per step when looking for the first signal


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
    corner); laterally every voxel column is evaluated.
    """
    laser = capture.laser
    sx, sy = capture.sensor_x, capture.sensor_y
    x, y = np.asarray(grid.x, dtype=np.float64), np.asarray(grid.y, dtype=np.float64)
    to_laser = (y[:, None] - laser[1]) ** 2 + (x[None, :] - laser[0]) ** 2

    def nearest(axis, wall):
        return np.abs(axis[:, None] - wall[None, :]).min(axis=1) ** 2

    def farthest(axis, wall):
        return np.maximum(np.abs(axis - wall.min()), np.abs(axis - wall.max())) ** 2

    near, far = float(np.min(grid.z)), float(np.max(grid.z))
    shortest = (np.sqrt(to_laser + near * near)
                + np.sqrt(nearest(y, sy)[:, None] + nearest(x, sx)[None, :] + near * near))
    longest = (np.sqrt(to_laser + far * far)
               + np.sqrt(farthest(y, sy)[:, None] + farthest(x, sx)[None, :] + far * far))
    return float(shortest.min()), float(longest.max())


def laser_reach(capture: Capture) -> float:
    """The largest lateral distance D_l from the laser point to a voxel (a wall corner), m."""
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
    t_first = (capture.t_start + (first - 1) * capture.delta_t
               - float(capture.bounce_paths().max()))
    reach = laser_reach(capture)
    if t_first <= reach:
        return 0.0
    return (t_first * t_first - reach * reach) / (2.0 * t_first)


def depth_range(capture: Capture, signal: bool = True) -> tuple[float, float]:
    """Nearest and farthest depth (m) of the default planes (module notes): the depths the time
    window can reach, the near end moved out to where the capture holds signal when ``signal``
    (one pass over H) and H holds any."""
    t_lo, t_hi = hidden_path_range(capture)
    xs, ys = capture.sensor_x, capture.sensor_y
    reach_laser = laser_reach(capture)
    reach_wall = float(np.hypot(xs[-1] - xs[0], ys[-1] - ys[0]))
    floor = capture.delta

    def longest(z: float) -> float:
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
    if signal:
        nearest = signal_depth(capture)
        if nearest is not None:
            z_near = min(max(z_near, nearest), z_far)
    return z_near, z_far


def depth_planes(capture: Capture, z_min: float | None = None, z_max: float | None = None,
                 planes: int | None = None) -> np.ndarray:
    """Depths of the reconstruction planes, metres, float64, increasing.

    Unset ends come from :func:`depth_range` (metres; H is scanned for the first signal only
    when ``z_min`` is unset; a given ``z_max`` nearer than that signal keeps the window's near
    end); unset ``planes`` gives a spacing of about Δ.
    """
    if planes is not None and (int(planes) != planes or planes < 1):
        raise OptionError(f"planes must be a whole number >= 1, got {planes}")
    lo = hi = None
    if z_min is None or z_max is None:
        lo, hi = depth_range(capture, signal=z_min is None)
        if z_min is None and z_max is not None and lo > z_max:
            lo = depth_range(capture, signal=False)[0]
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


def depth_source(depths=None, z_min: float | None = None, z_max: float | None = None) -> str:
    """Where a reconstruction's depth planes come from: ``given`` (explicit depths or both
    ends) or ``signal`` (the defaults of :func:`depth_range`)."""
    if depths is not None or (z_min is not None and z_max is not None):
        return "given"
    return "signal"


def volume_grid(capture: Capture, depths: np.ndarray) -> VolumeGrid:
    """The grid of a volume on the capture's wall lattice at ``depths`` (m)."""
    depths = np.asarray(depths, dtype=np.float64).reshape(-1)
    if len(depths) == 0 or not np.all(np.isfinite(depths)) or np.any(depths <= 0):
        raise OptionError("depth planes must be finite depths > 0 m in front of the wall")
    return VolumeGrid(capture.sensor_x.copy(), capture.sensor_y.copy(), depths)
