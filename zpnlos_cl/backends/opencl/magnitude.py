"""|Φ| of a batch of inverse-FFT frames, cropped to the voxels, into the reconstruction's volume.

Two ways, chosen once per device (:func:`magnitude_for`):

* :class:`DeviceMagnitude` — the ``plane_magnitude`` kernel (``kernels_cl/plane_magnitude.cl``)
  writes the batch's planes into a device array, which is then copied into the volume;
* :class:`HostMagnitude` — on the host's CPU device (:func:`.device.is_host_cpu`: its buffers
  are the host's memory, mapped without a copy) NumPy takes |Φ| of the mapped frames straight into
  the volume. One kernel fewer on that device: its base program (:mod:`.base_program`) leaves the
  magnitude out, so a run with empty caches builds a smaller program and PoCL makes one
  work-group function fewer at a kernel's first launch (what the first propagation with empty
  caches pays beyond a warm one, docs/benchmark.md), and no batch of planes is copied back.

Both take the same frames: ``frames`` (a batch of complex64 device frames, ``(b, Fy, Fx)``)
whose plane ``b`` is volume plane ``p0 + b``, the voxel ``(y, x)`` at frame sample
``(y + oy, x + ox)`` (``crop``: :meth:`.propagator.OpenCLPropagator._crop`). The two round |Φ|
alike to float32 (the kernel's ``hypot``, NumPy's ``hypotf``): the tests hold both to the NumPy
backend's volume.
"""

from __future__ import annotations

import numpy as np

from .fft.host import mapped


class DeviceMagnitude:
    """|Φ| by ``plane_magnitude.cl`` into a device batch of planes, then copied into the volume
    (``batch`` planes of ``voxels`` = ``(My, Mx)`` at most; the batch's device array is counted by
    ``allocator``)."""

    def __init__(self, device, allocator, batch: int, voxels: tuple[int, int]):
        self.program = device.program("plane_magnitude")
        self.planes = allocator.empty((batch,) + tuple(voxels), np.float32)
        self.host = np.empty((batch,) + tuple(voxels), np.float32)

    def __call__(self, frames, p0: int, p1: int, out, crop: dict) -> None:
        """Planes ``p0 … p1 − 1`` of ``out`` (an array or an HDF5 dataset) from ``frames``
        (module notes)."""
        ny, nx = crop["ny"], crop["nx"]
        self.program.plane_magnitude((p1 - p0) * ny * nx, volume=self.planes, frame=frames,
                                     p0=0, valid=p1 - p0, **crop)
        self.planes.get(ary=self.host)
        out[p0:p1] = self.host[:p1 - p0]


class HostMagnitude:
    """|Φ| by NumPy on the frames mapped into the host's memory: straight into the volume where
    it is an array, else (an HDF5 dataset) through a host batch of ``batch`` planes of
    ``voxels``."""

    def __init__(self, queue, batch: int, voxels: tuple[int, int]):
        self.queue = queue
        self.shape = (batch,) + tuple(voxels)
        self.host: np.ndarray | None = None  # made for the first volume that is no array

    def __call__(self, frames, p0: int, p1: int, out, crop: dict) -> None:
        """Planes ``p0 … p1 − 1`` of ``out`` from ``frames`` (module notes)."""
        oy, ox, ny, nx = crop["oy"], crop["ox"], crop["ny"], crop["nx"]
        direct = isinstance(out, np.ndarray)
        target = out[p0:p1] if direct else self._host()[:p1 - p0]
        with mapped(self.queue, frames, "read") as host_frames:
            np.abs(host_frames[:p1 - p0, oy:oy + ny, ox:ox + nx], out=target)
        if not direct:
            out[p0:p1] = target

    def _host(self) -> np.ndarray:
        """The host batch a volume that is no array is written through (made once)."""
        if self.host is None:
            self.host = np.empty(self.shape, np.float32)
        return self.host


def magnitude_for(device, allocator, batch: int, voxels: tuple[int, int]):
    """The magnitude of ``device``: :class:`HostMagnitude` on the host's CPU device, else
    :class:`DeviceMagnitude`."""
    if device.host_cpu:
        return HostMagnitude(device.queue, batch, voxels)
    return DeviceMagnitude(device, allocator, batch, voxels)
