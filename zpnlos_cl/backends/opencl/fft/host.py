"""scipy's FFT on the host's cores as the FFT library of a CPU device (``fft="scipy"``).

On an OpenCL device that is this machine's CPU with the host's memory (PoCL's CPU device: a
CPU device whose memory is the host's, ``CL_DEVICE_HOST_UNIFIED_MEMORY``), a batch of frames
is mapped into the host's address space without a copy and transformed in place by scipy's
pocketfft (:mod:`zpnlos_cl.host_fft`: loaded without scipy.fft's import) on as many threads as
the device has compute units; our snippets run as passes of their own around it
(:mod:`.passes`), as around VkFFT. It has no OpenCL program to build: no plan to compile with
empty caches, none to build and check in a warm run. What it measured against VkFFT and reikna
(per 512² frame, and whole commands) is in docs/benchmark.md.

On any other device it is still correct (mapping copies the frames to the host and back), only
slower; the default takes it on CPU devices alone (:func:`..device.is_host_cpu`).
"""

from __future__ import annotations

import contextlib

import numpy as np

from ....host_fft import pocketfft
from .graph import Computations

LAST_TWO = (-2, -1)


class HostFFT:
    """2-D complex64 transforms over the last two axes of any batch of frames on ``queue``'s
    device, by pocketfft on ``workers`` threads (default: the device's compute units) on the
    mapped frames (the inverse normalised by 1/(Fy Fx), as NumPy's); nothing to build, so one
    serves every shape."""

    def __init__(self, queue, workers: int | None = None):
        self.queue = queue
        self.workers = workers or max(1, int(queue.device.max_compute_units))

    def fft(self, array, out=None) -> None:
        self._transform(array, out, inverse=False)

    def ifft(self, array, out=None) -> None:
        self._transform(array, out, inverse=True)

    def fft_padded(self, fields, out) -> None:
        """The spectra of ``fields`` (a batch of complex64 frames of the wall's shape) placed at
        the origin of ``out``'s zero-padded frames, into ``out``: the zeros and the fields
        written where ``out`` lies, then transformed in place."""
        ny, nx = fields.shape[-2:]
        with self.mapped(fields, "read") as source, self.mapped(out, "write") as frames:
            frames[...] = 0
            frames[:, :ny, :nx] = source
            self._in_place(frames, inverse=False)

    def dct1(self, array) -> None:
        """``array``'s real frames (float32) by the 2-D DCT-I over their last two axes, in
        place, unnormalised: the DFT of each frame's even extension (:mod:`..quadrants`)."""
        with self.mapped(array, "update") as frames:
            pocketfft().dct1(frames, LAST_TWO, out=frames, workers=self.workers)

    def _transform(self, array, out, inverse: bool) -> None:
        """``array``'s frames transformed in place, or into ``out`` (copied there first, then
        transformed in place: no host array of a batch's size)."""
        if out is None:
            with self.mapped(array, "update") as frames:
                self._in_place(frames, inverse)
            return
        with self.mapped(array, "read") as source, self.mapped(out, "write") as frames:
            frames[...] = source
            self._in_place(frames, inverse)

    def _in_place(self, frames: np.ndarray, inverse: bool) -> None:
        pocketfft().fft(frames, LAST_TWO, inverse=inverse, out=frames, workers=self.workers)

    def mapped(self, array, access: str):
        """``array``'s frames as a host array while the block runs (:func:`mapped`)."""
        return mapped(self.queue, array, access)


@contextlib.contextmanager
def mapped(queue, array, access: str):
    """The device array ``array`` as a host array while the block runs (blocking: after the
    kernels before it on ``queue``), then released: ``read``, ``write`` (its old contents
    dropped) or ``update``. On the host's CPU device the host array is the buffer's own memory;
    elsewhere mapping copies."""
    import pyopencl as cl

    flags = {"read": cl.map_flags.READ, "write": cl.map_flags.WRITE_INVALIDATE_REGION,
             "update": cl.map_flags.READ | cl.map_flags.WRITE}[access]
    frames = array.map_to_host(queue, flags=flags)
    try:
        yield frames
    finally:
        frames.base.release(queue)


class ScipyLibrary:
    """scipy's pocketfft as a :class:`~.passes.PassLibrary`: plans cost nothing (any shape, in
    place or not), so every transform has its own; the field spectra are padded on the host as
    they are transformed (no padding pass to build)."""

    plans_cost = False
    pads = True  # fft_padded: the fields written into zeroed frames where they lie

    def plan(self, queue, shape: tuple[int, ...], inplace: bool = True) -> HostFFT:
        return HostFFT(queue)


def compile_scipy_computations(thread, queue, lens, storage_mode: str, geometry,
                               layout) -> Computations:
    """The computations of a propagation with scipy's FFT on the frames of ``queue``'s device
    (``thread()``: the reikna thread of the passes that are reikna computations)."""
    from .passes import PassComputations

    return PassComputations(thread, queue, ScipyLibrary(), lens, storage_mode, geometry, layout)
