"""What the planner picks where an option is left to it, and why — once, at set-up.

* ``storage="auto"`` (the default): for RSD, ``asm`` (its angular spectrum: one FFT per plane
  and frequency instead of two) when it agrees with the sampled kernel (``fly``) within
  ``tolerance`` on this geometry (:func:`asm_guard`), else ``fly``; every other lens ``fly``
  (nothing to store, no bank to make).
* ``fft=None`` (the default): the fastest FFT library installed that passes its self-check on
  the device — VkFFT where the extra is installed, else reikna (the OpenCL backend decides it:
  :func:`zpnlos_cl.backends.opencl.choose_fft`).
* ``sampling="auto"`` (the default): the coarsest propagation lattice the band and the lens
  allow, the capture's own where the lens rules say so (:mod:`zpnlos_cl.physics.sampling`).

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
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

DEFAULT_TOLERANCE = 1e-2  # max-normalised RMSE between asm and fly that asm may differ by


@dataclass(frozen=True)
class Choice:
    """One choice of the planner: the ``value`` taken and ``why``, in a few words."""

    value: object
    why: str

    def as_dict(self) -> dict:
        return {"value": self.value, "why": self.why}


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


def asm_guard(geometry, lens, kernel_frequencies, depths) -> float:
    """The largest max-normalised RMSE of |Φ| between ``asm`` and the sampled RSD kernel on
    ``geometry`` (the frame ``asm`` runs on) at the nearest and farthest of ``depths`` (module
    notes)."""
    from ..analysis.metrics import rmse
    from ..backends.numpy import kernel_plane
    from ..physics.lenses import RsdTransfer

    (cy, cx), (ny, nx) = geometry.crop, geometry.voxel_shape
    worst = 0.0
    for f in sorted(set(float(v) for v in (np.min(kernel_frequencies),
                                           np.max(kernel_frequencies)))):
        transfer = RsdTransfer(geometry, 1.0 / f)
        for z in sorted({float(np.min(depths)), float(np.max(depths))}):
            field = np.fft.fft2(point_field(geometry, f, z), s=geometry.fft_shape)
            sampled = np.fft.fft2(kernel_plane(lens, geometry, z, 1.0 / f), s=geometry.fft_shape)
            a = np.abs(np.fft.ifft2(field * transfer(z))[cy:cy + ny, cx:cx + nx])
            b = np.abs(np.fft.ifft2(field * sampled)[cy:cy + ny, cx:cx + nx])
            worst = max(worst, rmse(a, b))
    return float(worst)


def choose_storage(options, lens, asm_geometry, kernel_frequencies, depths) -> Choice:
    """The storage for ``options.storage`` (module notes); ``asm_geometry``: the plane geometry
    on ``asm``'s frame."""
    if options.storage != "auto":
        return Choice(options.storage, "given")
    if lens.name != "rsd":
        return Choice("fly", f"{lens.label} has no angular spectrum; fly needs no bank")
    tolerance = DEFAULT_TOLERANCE if options.tolerance is None else options.tolerance
    error = asm_guard(asm_geometry, lens, kernel_frequencies, depths)
    if error <= tolerance:
        return Choice("asm", f"asm within {error:.1e} of the sampled kernel at the nearest and "
                             f"farthest planes (tolerance {tolerance:g})")
    return Choice("fly", f"asm differs by {error:.1e} from the sampled kernel here, over the "
                         f"tolerance {tolerance:g}")


def sampling_choice(options, lattice, capture_shape: tuple[int, int]) -> Choice:
    """What the propagation lattice is (``native``, ``auto``, a spacing), and why."""
    if options.sampling != "auto":
        return Choice(options.sampling, "given")
    if tuple(lattice.shape) != tuple(capture_shape):
        return Choice("auto", f"the coarsest lattice the band and the lens allow "
                              f"({lattice.shape[1]}x{lattice.shape[0]})")
    return Choice("native", "the capture's lattice: the band or the lens allows no coarser one")
