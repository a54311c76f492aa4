"""The wall frame: stored positions (any world frame) -> the frame where the relay wall is z = 0.

Captures store their sensor grid, laser points and device positions in the frame of whoever
made them (Z-NLOS scenes may put the wall anywhere). A reconstruction needs the wall to be the
plane z = 0 with the hidden scene at z > 0 and the lattice along x and y (docs/conventions.md). The
rigid transform here does that from the stored positions and normals alone:

* the wall plane is fitted to the sensor points (a least-squares plane; points more than
  ``GRID_TOLERANCE`` off it are "not a plane" and refused);
* its normal, pointing into the hidden scene, becomes +z: it is oriented along the stored wall
  normals, else towards the devices (they look at the wall from the scene's side), else +z. A
  reader whose devices are measured or rendered positions (``trust_devices``: Z-NLOS, Liu et
  al.'s dataset, tal files that zpnlos-cl did not write) orients it towards the devices and the
  hidden volume instead, warns when the stored normals point the other way, and refuses devices
  on both sides: never a mirrored scene;
* the sensor lattice's first step (between the first two stored points) becomes +x or +y.

A grid already on z = 0, facing +z and along x/y is left as it is (identity); a grid on another
plane z = c facing +z is only shifted to z = 0; any other is rotated and centred on the origin.
Lengths are metres throughout.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from ...errors import CaptureError, ZpnlosWarning

GRID_TOLERANCE = 1e-5  # metres: how far a sensor point may sit off its regular lattice / plane
ANGLE_TOLERANCE = 1e-9  # radians: a lattice step this close to x or y is along it


@dataclass(frozen=True)
class Frame:
    """p_wall = rotation @ p_world + offset (metres)."""

    rotation: np.ndarray
    offset: np.ndarray

    @property
    def identity(self) -> bool:
        return bool(np.array_equal(self.rotation, np.eye(3)) and not np.any(self.offset))

    def points(self, p):
        """World points (..., 3) in the wall frame; None stays None."""
        if p is None:
            return None
        return np.asarray(p, dtype=np.float64) @ self.rotation.T + self.offset

    def describe(self) -> dict:
        """The transform as plain lists (for scene_info and ``zpnlos info``)."""
        return {"rotation": self.rotation.tolist(), "offset_m": self.offset.tolist()}


def _rotation_to_z(n: np.ndarray) -> np.ndarray:
    """The rotation taking unit vector n to +z (Rodrigues; a half turn about x for n = −z)."""
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(n, z)
    s, c = np.linalg.norm(axis), float(np.dot(n, z))
    if s < 1e-15:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    k = axis / s
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * K + (1 - c) * (K @ K)


def _rotation_about_z(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def wall_frame(points, normals=None, toward=(), source: str = "", trust_devices: bool = False,
               scene=None) -> Frame:
    """The frame of the wall through ``points`` (stored order, (..., 3), metres).

    ``normals``: the stored wall normals (any shape (..., 3); zeros or None if unknown);
    ``toward``: device positions (None entries skipped), used to orient the normal when no
    normals are stored, or before the normals with ``trust_devices`` (then ``scene``, the hidden
    volume's centre, must be on their side too). CaptureError when the points are not a plane
    or the devices and the scene are on different sides.
    """
    P = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if len(P) < 4:
        raise CaptureError(f"{source}: the sensor grid has {len(P)} points; it needs at least 2 "
                           "per axis")
    centre = P.mean(axis=0)
    extent = float(np.max(np.ptp(P, axis=0)))
    tolerance = GRID_TOLERANCE + 1e-6 * extent
    if np.ptp(P[:, 2]) <= tolerance:
        n = np.array([0.0, 0.0, 1.0])
    else:
        n = np.linalg.svd(P - centre, full_matrices=False)[2][2]
    off = float(np.max(abs((P - centre) @ n)))
    if off > tolerance:
        raise CaptureError(f"{source}: the sensor grid is not a plane (a point lies {off:.3g} m "
                           "off the best-fitting plane); the relay wall must be planar")
    n = n if _side(n, centre, normals, toward, source, trust_devices, scene) >= 0 else -n
    rotation = _rotation_to_z(n)
    step = rotation @ (P[1] - P[0])
    angle = float(np.arctan2(step[1], step[0]))
    turn = angle - (np.pi / 2) * round(angle / (np.pi / 2))
    if abs(turn) > ANGLE_TOLERANCE:
        rotation = _rotation_about_z(-turn) @ rotation
    if np.array_equal(rotation, np.eye(3)):
        return Frame(np.eye(3), np.array([0.0, 0.0, -centre[2]]) + 0.0)
    return Frame(rotation, -(rotation @ centre))


def _side(n, centre, normals, toward, source: str, trust_devices: bool, scene) -> float:
    """+1 when the hidden scene is on the side of ``n``, −1 when it is on the other."""
    mean_normal = None if normals is None else \
        np.asarray(normals, np.float64).reshape(-1, 3).mean(0)
    by_normals = None
    if mean_normal is not None and np.linalg.norm(mean_normal) > 1e-6:
        by_normals = float(np.sign(np.dot(n, mean_normal)))
    heights = [float(np.dot(n, np.asarray(d, np.float64).reshape(3) - centre))
               for d in toward if d is not None]
    sides = [float(np.sign(h)) for h in heights if abs(h) > 1e-9]
    if not trust_devices:
        return by_normals if by_normals is not None else (sides[0] if sides else 1.0)
    if scene is not None:
        height = float(np.dot(n, np.asarray(scene, np.float64).reshape(3) - centre))
        if abs(height) > 1e-9:
            if sides and np.sign(height) != sides[0]:
                raise CaptureError(f"{source}: the hidden volume and the devices lie on opposite "
                                   "sides of the relay wall; the file does not say on which side "
                                   "the hidden scene is")
            sides.append(float(np.sign(height)))
    if len(set(sides)) > 1:
        raise CaptureError(f"{source}: the laser and sensor devices lie on opposite sides of the "
                           "relay wall; the file does not say on which side the hidden scene is")
    if not sides:
        return by_normals if by_normals is not None else 1.0
    if by_normals is not None and by_normals != sides[0]:
        warnings.warn(f"{source}: the stored wall normals point away from the devices"
                      + (" and the hidden volume" if scene is not None else "")
                      + "; the devices' side is taken as the hidden scene's (the normals are not "
                      "followed)", ZpnlosWarning, stacklevel=2)
    return sides[0]


def on_wall(points: np.ndarray, extent: float, what: str, source: str) -> np.ndarray:
    """Wall-frame points with z set to 0; CaptureError for a point off the wall plane."""
    points = np.array(points, dtype=np.float64)
    worst = float(np.max(abs(points[..., 2]))) if points.size else 0.0
    if worst > GRID_TOLERANCE + 1e-6 * extent:
        raise CaptureError(f"{source}: the {what} lies {worst:.4g} m off the relay wall's plane; "
                           "it must be a point on the wall")
    points[..., 2] = 0.0
    return points


# --- the sensor lattice -------------------------------------------------------------------------

def _axis(values: np.ndarray, name: str, source: str) -> tuple[np.ndarray, bool]:
    """A regular float64 axis fitted to grid coordinates, and whether they decrease."""
    flip = len(values) > 1 and values[-1] < values[0]
    values = values[::-1] if flip else values
    if len(values) < 2:
        raise CaptureError(f"{source}: the sensor grid has a single {name} value; it needs at "
                           "least 2 points per axis")
    step = (values[-1] - values[0]) / (len(values) - 1)
    middle = 0.5 * (values[0] + values[-1])
    lattice = middle + step * (np.arange(len(values)) - (len(values) - 1) / 2)
    if step <= 0 or np.max(abs(values - lattice)) > GRID_TOLERANCE + 1e-4 * step:
        raise CaptureError(f"{source}: the sensor grid's {name} coordinates are not evenly "
                           "spaced; zpnlos-cl needs a regular planar sensor grid")
    return lattice, flip


def grid_layout(grid: np.ndarray, source: str):
    """Regular axes of an (A, B, 3) wall-frame sensor grid and the map from H's (k, A, B) to
    (k, ny, nx).

    Returns ``(x, y, arrange)``; raises CaptureError for a grid that is not a regular lattice
    aligned with x and y (the grid is already in the wall frame, z = 0: :func:`on_wall`).
    """
    extent = float(np.ptp(grid[..., :2])) if grid.size else 0.0
    gx, gy = grid[..., 0], grid[..., 1]
    tol = GRID_TOLERANCE + 1e-4 * max(extent, 1e-9) / max(grid.shape[:2])
    if np.allclose(gx, gx[:, :1], atol=tol) and np.allclose(gy, gy[:1, :], atol=tol):
        x_first = True  # x changes along the grid's first axis (tal's X_Y_3)
        x, flip_x = _axis(gx[:, 0], "x", source)
        y, flip_y = _axis(gy[0, :], "y", source)
    elif np.allclose(gx, gx[:1, :], atol=tol) and np.allclose(gy, gy[:, :1], atol=tol):
        x_first = False
        x, flip_x = _axis(gx[0, :], "x", source)
        y, flip_y = _axis(gy[:, 0], "y", source)
    else:
        raise CaptureError(f"{source}: the sensor grid is not a regular planar grid (its rows and "
                           "columns do not follow x and y); zpnlos-cl needs a regular lattice")

    def arrange(block: np.ndarray) -> np.ndarray:
        if x_first:
            block = block.transpose(0, 2, 1)
        if flip_y:
            block = block[:, ::-1]
        if flip_x:
            block = block[:, :, ::-1]
        return block

    return x, y, arrange


def list_grid(points: np.ndarray, source: str) -> tuple[np.ndarray, tuple[int, int]]:
    """An (N, 3) wall-frame sensor list (tal's N_3) as an (A, B, 3) grid, with the shape to
    reshape H's point axis to."""
    n = len(points)
    nx = len(np.unique(np.round(points[:, 0] / GRID_TOLERANCE)))
    ny = len(np.unique(np.round(points[:, 1] / GRID_TOLERANCE)))
    if nx * ny != n or n < 4:
        raise CaptureError(f"{source}: the {n} sensor points are not a regular planar grid "
                           f"({nx} x values, {ny} y values); zpnlos-cl needs a regular lattice")
    shape = (ny, nx) if abs(points[1, 0] - points[0, 0]) > abs(points[1, 1] - points[0, 1]) \
        else (nx, ny)
    return points.reshape(shape + (3,)), shape
