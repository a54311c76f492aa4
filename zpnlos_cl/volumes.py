"""The reconstructed volume's grid: the wall lattice in x and y, a set of depth planes in z.

Depth planes default to the range the capture's time window can contain, spaced by the wall's
sampling Δ, so no plane is modelled that no recorded path can reach: a voxel at depth z has
hidden paths (laser point -> voxel -> wall) no shorter than 2z, and no longer than
sqrt(z² + D_l²) + sqrt(z² + D²) with D_l and D the largest lateral distances from the laser point
and from any wall point to a voxel.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .captures import Capture
from .errors import OptionError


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


def depth_range(capture: Capture) -> tuple[float, float]:
    """Nearest and farthest depth (m) that a path in the capture's time window can reach."""
    t_lo, t_hi = hidden_path_range(capture)
    xs, ys = capture.sensor_x, capture.sensor_y
    corners = np.array([(x, y) for x in (xs[0], xs[-1]) for y in (ys[0], ys[-1])])
    reach_laser = float(np.max(np.hypot(*(corners - capture.laser[:2]).T)))
    reach_wall = float(np.hypot(xs[-1] - xs[0], ys[-1] - ys[0]))
    floor = capture.delta

    def longest(z: float) -> float:
        return np.hypot(z, reach_laser) + np.hypot(z, reach_wall)

    z_far = t_hi / 2.0
    if z_far <= floor:
        raise OptionError(
            f"the capture's time window ends at {capture.t_end:.4g} m of path, too early to "
            "reach any depth; check t_start and delta_t or give z_min/z_max")
    lo, hi = 0.0, z_far
    if longest(0.0) >= t_lo:
        return floor, z_far
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if longest(mid) < t_lo else (lo, mid)
    return max(floor, hi), z_far


def depth_planes(capture: Capture, z_min: float | None = None, z_max: float | None = None,
                 planes: int | None = None) -> np.ndarray:
    """Depths of the reconstruction planes, metres, float64, increasing.

    Unset ends come from :func:`depth_range`; unset ``planes`` gives a spacing of about Δ.
    """
    if planes is not None and (int(planes) != planes or planes < 1):
        raise OptionError(f"planes must be a whole number >= 1, got {planes}")
    lo, hi = (None, None) if z_min is not None and z_max is not None else depth_range(capture)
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


def volume_grid(capture: Capture, depths: np.ndarray) -> VolumeGrid:
    """The grid of a volume on the capture's wall lattice at ``depths`` (m)."""
    depths = np.asarray(depths, dtype=np.float64).reshape(-1)
    if len(depths) == 0 or not np.all(np.isfinite(depths)) or np.any(depths <= 0):
        raise OptionError("depth planes must be finite depths > 0 m in front of the wall")
    return VolumeGrid(capture.sensor_x.copy(), capture.sensor_y.copy(), depths)
