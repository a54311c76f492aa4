"""Our snippets as passes of their own around an FFT library that takes no reikna
transformations: VkFFT (:mod:`.vkfft`) and scipy's FFT on the host's cores (:mod:`.host`).

Such a library transforms whole frames in place (out of place for the inverse of ``asm``), so
the lens generation, the bank unpacking, the pairing of real lenses (two planes per forward
FFT, split after it) and the spectrum products stay in our snippets, built around an identity
computation (:func:`~.graph.identity`): per forward transform, one pass writing the kernels'
frames before it and one splitting and multiplying them after it; per inverse transform of
``spectral`` storage, one pass writing its input (``asm`` writes its own,
``kernels_cl/asm_sum.cl``).

A library says what a plan costs (:class:`PassLibrary`). Where a plan is an OpenCL build of its
own (VkFFT: about half a second on PoCL's CPU device even with its compiled kernels cached),
each propagation builds one: the inverse of a batch reuses the forward plan (the frames copied
to the output, then transformed in place ``half`` frames at a time on sub-buffers: paired real
lenses, two chunks), and the field spectra go through it half a batch at a time through frames
free meanwhile. Where plans cost nothing (scipy) every transform has its own.
"""

from __future__ import annotations

import functools
from typing import Any, Protocol

import numpy as np

from ..device import BUILD_OPTIONS
from .graph import (
    Computations,
    bank_sum,
    field_fft,
    identity,
    inverse_fft,
    kernels_in,
    lens_source,
    shapes_of,
    spectra_out,
    template_values,
    types_of,
)


class PassLibrary(Protocol):
    """An FFT library run between our passes: ``plan(queue, shape, inplace)`` gives a plan of
    2-D complex64 transforms over the last two axes of ``shape`` with ``fft(array)`` and
    ``ifft(array, out=None)`` (in place, or the inverse into ``out``; the inverse normalised by
    1/(Fy Fx), as reikna's and NumPy's); ``plans_cost``: whether each plan is a build worth
    sharing between transforms; ``pads``: whether its plans also have ``fft_padded(fields,
    out)``, the spectra of fields placed at the origin of zero-padded frames (no padding pass of
    ours to build)."""

    plans_cost: bool
    pads: bool

    def plan(self, queue, shape: tuple[int, ...], inplace: bool = True) -> Any: ...


class PassComputations(Computations):
    """The computations of :class:`~.graph.Computations`, called the same way, with
    ``library``'s transforms between our snippets' passes; those passes that are reikna
    computations are compiled on ``thread()`` (asked for only where one is built)."""

    def __init__(self, thread, queue, library: PassLibrary, lens, storage_mode: str, geometry,
                 layout):
        shapes = shapes_of(geometry, layout)
        self.layout, self.storage = layout, storage_mode
        self.kernel_frames = 0  # frames per forward transform (half a batch: paired real lenses)

        def compile_(computation):
            return computation.compile(thread(), compiler_options=BUILD_OPTIONS)

        @functools.cache
        def types() -> dict:  # reikna's types, made where a pass is a reikna computation
            return types_of(geometry, layout)

        self.pad = None if library.pads else compile_(
            field_fft(geometry, layout, types()["phat"], core=identity))
        self.generate = self.split = self.inverse_input = self.batch_ifft = None
        self.half_fft = self.group_fft = None
        spectral = storage_mode == "spectral"
        needs_lens = storage_mode != "asm" and not layout.quadrants
        inverse_input = spectral and not layout.spectral_sum  # the bank's products: a pass
        # the lens snippets' values (formula and twiddle modules), for the passes that use them
        common = template_values(lens, geometry, layout) if needs_lens or inverse_input else {}
        if needs_lens:
            source = lens_source(lens, storage_mode, geometry, layout, types()["input"], common)
            self.generate = compile_(kernels_in(identity(types()["input"]), source))
            self.half_fft = library.plan(queue, shapes["input"])
            self.kernel_frames = shapes["input"][0]
            self.split = compile_(spectra_out(identity(types()["input"]), types(), layout, common,
                                              with_field=storage_mode != "spectral"))
        if self.half_fft is None or not library.plans_cost:  # the field spectra's own plan
            self.group_fft = library.plan(queue, shapes["phat"])
        if inverse_input:
            self.inverse_input = compile_(inverse_fft(types(), layout, storage_mode, common,
                                                      core=identity))
        half_bytes = layout.half * int(np.prod(shapes["input"][1:])) * 8
        self.chunked = (library.plans_cost and self.half_fft is not None
                        and self.inverse_input is None and aligned(queue, half_bytes))
        if not self.chunked:  # an inverse plan of its own
            self.batch_ifft = library.plan(queue, shapes["frame"],
                                           inplace=self.inverse_input is not None)
        summed = compile_(bank_sum(types(), layout)) if spectral and layout.spectral_sum else None
        super().__init__(field_fft=self._field_fft,
                         forward=None if storage_mode in ("spectral", "asm") or layout.quadrants
                         else self._forward,
                         bank_fft=self._bank_fft if spectral else None, inverse=self._inverse,
                         bank_sum=summed, field_scratch=self.group_fft is None)

    def kernel_frames_of(self, spectra):
        """The first ``half`` frames of ``spectra``: where the kernels are generated and
        transformed in place before the split writes every frame of the batch."""
        return spectra if self.layout.half == self.layout.batch else spectra[:self.layout.half]

    def _field_fft(self, output, field, inverse=0, scratch=None):
        """The padded fields' spectra into ``output`` (a group of frames): with a plan of their
        own, else with the kernels' forward plan, ``half`` frames at a time through the first
        frames of ``scratch`` (a batch of frames free meanwhile): one plan to build instead of
        two, for two copies of the group."""
        if self.pad is None:  # the library pads as it transforms
            assert self.group_fft is not None, "a library that pads plans the field spectra"
            self.group_fft.fft_padded(field, output)
            return
        self.pad(output=output, field=field)
        if self.group_fft is not None:
            self.group_fft.fft(output)
            return
        assert self.half_fft is not None and scratch is not None, "a forward plan and frames"
        through_plan(self.half_fft, output, self.kernel_frames_of(scratch))

    def _forward(self, spectra, phat, f, inverse=0, scratch=None, **source):
        frames = self.kernel_frames_of(spectra if scratch is None else scratch)
        summed = {name: source.pop(name) for name in ("carrier", "fc", "acc", "accumulate")
                  if name in source}
        if summed:  # a spectral sum: the split writes the sum's frames (acc), not the kernels'
            summed["p0"] = source["p0"]
        self.generate(output=frames, **source)
        self.half_fft.fft(frames)
        self.split(spectra=spectra, input=frames, phat=phat, f=f, **summed)

    def forward_written(self, spectra, phat, f, scratch, **summed):
        """A spectral sum's forward step (:meth:`_forward`) of kernel frames already written in
        :meth:`kernel_frames_of` ``scratch`` (stepped ones: :mod:`..fly_step`): the transform
        and the split, with the sum's arguments ``summed`` (carrier, fc, acc, accumulate, p0)."""
        frames = self.kernel_frames_of(scratch)
        self.half_fft.fft(frames)
        self.split(spectra=spectra, input=frames, phat=phat, f=f, **summed)

    def _bank_fft(self, spectra, inverse=0, **source):
        frames = self.kernel_frames_of(spectra)
        self.generate(output=frames, **source)
        self.half_fft.fft(frames)
        self.split(spectra=spectra, input=frames)

    def _inverse(self, output, inverse=1, input=None, **sources):
        if self.inverse_input is not None:
            self.inverse_input(output=output, **sources)
            self.batch_ifft.ifft(output)
        elif not self.chunked:
            self.batch_ifft.ifft(input, output)
        else:  # the forward plan's frames, in place, over the batch a chunk at a time
            import pyopencl as cl

            if input.base_data.int_ptr != output.base_data.int_ptr:
                cl.enqueue_copy(output.queue, output.base_data, input.base_data,
                                byte_count=output.nbytes, src_offset=input.offset,
                                dst_offset=output.offset)
            for chunk in frame_chunks(output, self.layout.half):
                self.half_fft.ifft(chunk)


def through_plan(app, frames, scratch) -> None:
    """``frames`` transformed in place by ``app``, a plan of ``scratch``'s frame count, that
    many frames at a time copied through ``scratch`` (offset-free device arrays of the same
    frame shape; the last chunk's other frames of ``scratch`` are transformed unused)."""
    import pyopencl as cl

    per, frame = scratch.shape[0], int(np.prod(frames.shape[1:])) * frames.dtype.itemsize
    total, queue = frames.shape[0], frames.queue
    for start in range(0, total, per):
        nbytes = min(per, total - start) * frame
        at = frames.offset + start * frame
        cl.enqueue_copy(queue, scratch.base_data, frames.base_data, byte_count=nbytes,
                        src_offset=at, dst_offset=scratch.offset)
        app.fft(scratch)
        cl.enqueue_copy(queue, frames.base_data, scratch.base_data, byte_count=nbytes,
                        src_offset=scratch.offset, dst_offset=at)


def aligned(queue, nbytes: int) -> bool:
    """Whether a buffer may start ``nbytes`` into another on ``queue``'s device (OpenCL's
    base-address alignment of a sub-buffer)."""
    import pyopencl as cl

    bits = queue.device.get_info(cl.device_info.MEM_BASE_ADDR_ALIGN)
    return nbytes % max(1, bits // 8) == 0


def frame_chunks(frames, per: int) -> list:
    """``frames`` (an offset-free device array of frames) as arrays of ``per`` frames each, on
    sub-buffers of its buffer (a VkFFT plan takes whole buffers only)."""
    import pyopencl as cl
    import pyopencl.array as cla

    if per == frames.shape[0]:
        return [frames]
    size = per * int(np.prod(frames.shape[1:])) * frames.dtype.itemsize
    return [cla.Array(frames.queue, (per,) + frames.shape[1:], frames.dtype,
                      data=frames.base_data.get_sub_region(start * size // per, size,
                                                           cl.mem_flags.READ_WRITE))
            for start in range(0, frames.shape[0], per)]
