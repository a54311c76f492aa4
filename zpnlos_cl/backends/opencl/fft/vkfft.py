"""VkFFT as the FFT library of the OpenCL backend (``fft="vkfft"``), through pyvkfft's OpenCL
backend, an optional extra (``pip install ".[vkfft]"``).

reikna stays the default and the reference. VkFFT takes no reikna transformations, so the lens
generation, the bank unpacking, the pairing of real lenses (two planes per forward FFT, split
after it) and the spectrum products stay in our snippets, built around an identity computation
(:func:`~.graph.identity`) and run as passes of their own: per forward transform, one pass
writing the kernels' frames before it and one splitting and multiplying them after it; per
inverse transform of ``spectral`` storage, one pass writing its input (``asm`` writes its own,
``kernels_cl/asm_sum.cl``). VkFFT then transforms in place (out of place for the inverse of
``asm``). Where a forward plan exists, the inverse of a batch reuses it: the frames copied to
the output, then transformed in place ``half`` frames at a time on sub-buffers (paired real
lenses: two chunks), so each propagation builds two plans, not three (a plan's build costs
about half a second on PoCL's CPU device even with its compiled kernels cached).

VkFFT has been miscompiled by some OpenCL compilers (PoCL versions among them), so every plan a
run builds is checked against NumPy's FFT on its own frames, the first time its device, frame
shape and placement are seen (:func:`vkfft_app`, :func:`check_plan`), before it transforms
anything; a plan checked is kept on disk, so a device and a frame shape are checked once, not
once per process. A plan that transforms wrong (or does not build or run) is refused in one
line (:class:`~zpnlos_cl.errors.FFTLibraryError`) and the failure is recorded for the device
(:func:`verdict`, on disk too): from then on the default takes reikna there, and
``fft="vkfft"`` is refused (:func:`require_vkfft`); a reconstruction whose FFT library was the
default's choice is set up again with reikna at once
(:meth:`~zpnlos_cl.pipeline.reconstructor.Reconstructor`). No separate self-check runs before:
each VkFFT plan is an OpenCL build (a second or more on PoCL's CPU device with empty caches),
and a check of frames the run does not use would build one more.

Each plan's launch parameters are measured for the device once per frame shape and kept on disk
(:mod:`.tuning`, like FFTW_MEASURE); the self-check uses VkFFT's defaults.
"""

from __future__ import annotations

import numpy as np

from ....errors import DeviceError, FFTLibraryError, OptionError, first_line
from .. import disk_cache
from ..device import BUILD_OPTIONS
from .graph import (
    Computations,
    bank_sum,
    field_fft,
    identity,
    inverse_fft,
    kernels_in,
    lens_source,
    spectra_out,
    template_values,
    types_of,
)
from .tuning import tuned_parameters

CHECK_TOLERANCE = 1e-5  # largest error over the largest value of NumPy's float64 transform
INSTALL_HINT = ("pip install '.[vkfft]' (with VKFFT_BACKEND=opencl; it builds against the OpenCL "
                "headers: apt-get install opencl-headers ocl-icd-opencl-dev)")

_verdicts: dict = {}  # library_key(device) -> the sentence of VkFFT's failure there (or None)
VERDICTS_NAME = "vkfft-self-check"  # the disk cache's records of the verdicts
STORE_VERDICTS = True  # keep verdicts and checked plans on disk between processes
PLANS_NAME = "vkfft-plan-checks"  # the disk cache's records of the plans checked
_checked_plans: set = set()  # the plans' keys checked in this process


def needs_pyvkfft(error: ImportError) -> OptionError:
    """The one-line error of ``fft="vkfft"`` where pyvkfft does not import."""
    return OptionError(f"fft 'vkfft' needs pyvkfft ({error}); {INSTALL_HINT}; or use fft "
                       "'reikna'")


def can_import_pyvkfft() -> bool:
    """Whether pyvkfft's OpenCL backend imports here."""
    try:
        import pyvkfft.opencl  # noqa: F401
    except ImportError:
        return False
    return True


def vkfft_app(queue, shape: tuple[int, ...], inplace: bool = True, tuned: bool = True,
              check: bool = True):
    """A pyvkfft OpenCL plan of 2-D complex64 transforms over the last two axes of ``shape``
    (the inverse normalised by 1/(Fy Fx), as reikna's and NumPy's), with the launch parameters
    measured for the device and frame shape (``tuned``, :func:`.tuning.tuned_parameters`) or
    VkFFT's defaults; checked against NumPy (``check``, :func:`plan_error`) the first time its
    device, shape and placement are seen. An FFTLibraryError (one line, recorded for the device:
    :func:`failed`) where it does not build or computes wrong."""
    try:
        from pyvkfft.opencl import VkFFTApp
    except ImportError as error:
        raise needs_pyvkfft(error) from None
    parameters = tuned_parameters(queue, shape, inplace) if tuned else {}
    try:
        app = VkFFTApp(tuple(shape), np.complex64, queue=queue, ndim=2, inplace=inplace, norm=1,
                       **parameters)
    except RuntimeError as error:  # pyvkfft's: VkFFT's code did not build on this device
        if "ALLOCATE" in str(error).upper():  # out of memory: not the library's fault
            raise
        raise failed(queue.device, f"VkFFT does not run on {queue.device.name.strip()} "
                                   f"({first_line(error)})") from error
    if check:
        check_plan(app, queue, tuple(int(n) for n in shape), inplace, parameters)
    return app


def check_plan(app, queue, shape: tuple[int, ...], inplace: bool, parameters: dict) -> None:
    """Raise FFTLibraryError (:func:`failed`) unless ``app`` runs and transforms within
    CHECK_TOLERANCE of NumPy; the plans
    that passed are kept (this process, and on disk where STORE_VERDICTS says so)."""
    key = (f"{library_key(queue.device)} | {'x'.join(map(str, shape))} "
           f"{'in' if inplace else 'out of'} place | {sorted(parameters.items())}")
    if key in _checked_plans or (STORE_VERDICTS and disk_cache.load(PLANS_NAME).get(key)):
        _checked_plans.add(key)
        return
    name = queue.device.name.strip()
    try:
        error = plan_error(app, queue, shape, inplace)
    except (RuntimeError, ValueError) as launch:  # pyopencl's and pyvkfft's launch failures
        raise failed(queue.device, f"VkFFT does not run on {name} ({first_line(launch)})") \
            from launch
    if not error <= CHECK_TOLERANCE:
        raise failed(queue.device, f"VkFFT computes wrong transforms of "
                                   f"{'x'.join(map(str, shape))} frames on {name} (error "
                                   f"{error:.1e} of the largest value against NumPy, over "
                                   f"{CHECK_TOLERANCE:.0e})")
    _checked_plans.add(key)
    if STORE_VERDICTS:
        disk_cache.store(PLANS_NAME, key, True)


def plan_error(app, queue, shape: tuple[int, ...], inplace: bool) -> float:
    """Largest relative error of ``app``'s forward and inverse transforms (in place, or the
    inverse out of place) against NumPy (float64), on a batch whose first and last frames are
    random and the others zero (they must stay zero: the batch's strides are checked too),
    so the reference costs two frames whatever the batch."""
    import pyopencl.array as cla

    rng = np.random.default_rng(1)
    ends = sorted({0, shape[0] - 1})
    data = np.zeros(shape, np.complex64)
    data[ends] = rng.standard_normal((len(ends),) + shape[1:]) \
        + 1j * rng.standard_normal((len(ends),) + shape[1:])
    spectrum = np.zeros(shape, np.complex128)
    spectrum[ends] = np.fft.fft2(data[ends].astype(np.complex128))
    if not inplace:  # the inverse from NumPy's spectrum into another buffer
        array = cla.to_device(queue, spectrum.astype(np.complex64))
        out = cla.empty_like(array)
        app.ifft(array, out)
        return relative_error(out.get(), data, ends)
    array = cla.to_device(queue, data)
    app.fft(array)
    worst = relative_error(array.get(), spectrum, ends)
    app.ifft(array)
    return max(worst, relative_error(array.get(), data, ends))


def relative_error(got: np.ndarray, expected: np.ndarray, ends: list[int]) -> float:
    """Largest |got − expected| over the largest |expected| of the frames ``ends``."""
    scale = float(np.abs(expected[ends]).max())
    return float(np.abs(got - expected).max()) / scale


def verdict(device) -> str | None:
    """The sentence of VkFFT's failure on ``device`` where a check of one of its plans failed
    there (in this process, or kept on disk by an earlier one: keyed by the device, its driver
    and pyvkfft's version), else None: VkFFT may be taken, and each plan a run builds is checked
    on its own frames before use (:func:`check_plan`)."""
    key = library_key(device.device)
    if key not in _verdicts:  # read from disk once per process and device
        _verdicts[key] = disk_cache.load(VERDICTS_NAME).get(key) if STORE_VERDICTS else None
    return _verdicts[key]


def failed(cl_device, sentence: str) -> FFTLibraryError:
    """The error of VkFFT failing on ``cl_device`` (``sentence``: how), recorded for the
    device first (:func:`verdict`) so the default takes reikna there from now on."""
    key = library_key(cl_device)
    _verdicts[key] = sentence
    if STORE_VERDICTS:
        disk_cache.store(VERDICTS_NAME, key, sentence)
    return FFTLibraryError(f"{sentence}; use fft 'reikna'")


def library_key(cl_device) -> str:
    """What a VkFFT check's record holds for: the pyopencl device (name, driver, platform) and
    pyvkfft's version."""
    return f"{disk_cache.cl_device_key(cl_device)} | pyvkfft {pyvkfft_version()}"


def pyvkfft_version() -> str:
    from importlib import metadata

    try:
        return metadata.version("pyvkfft")
    except metadata.PackageNotFoundError:
        return "unknown"


def require_vkfft(device) -> None:
    """Raise (one line) unless pyvkfft is installed and no check of VkFFT has failed on
    ``device`` (:func:`verdict`)."""
    try:
        import pyvkfft.opencl  # noqa: F401
    except ImportError as error:
        raise needs_pyvkfft(error) from None
    failure = verdict(device)
    if failure is not None:
        raise DeviceError(f"{failure}; use fft 'reikna'")


class VkFFTComputations(Computations):
    """The computations of :class:`~.graph.Computations`, called the same way, with
    VkFFT's transforms between our snippets' passes."""

    def __init__(self, thread, queue, lens, storage_mode: str, geometry, layout):
        types = types_of(geometry, layout)
        common = template_values(lens, geometry, layout)
        self.layout, self.storage = layout, storage_mode
        self.kernel_frames = 0  # frames per forward transform (half a batch: paired real lenses)

        def compile_(computation):
            return computation.compile(thread, compiler_options=BUILD_OPTIONS)

        self.pad = compile_(field_fft(geometry, layout, types["phat"], core=identity))
        self.generate = self.split = self.inverse_input = self.batch_ifft = None
        self.half_fft = self.group_fft = None
        spectral = storage_mode == "spectral"
        if storage_mode != "asm":
            source = lens_source(lens, storage_mode, geometry, layout, types["input"], common)
            self.generate = compile_(kernels_in(identity(types["input"]), source))
            self.half_fft = vkfft_app(queue, types["input"].shape)
            self.kernel_frames = types["input"].shape[0]
            self.split = compile_(spectra_out(identity(types["input"]), types, layout, common,
                                              with_field=storage_mode != "spectral"))
        if self.half_fft is None:  # asm: the field spectra have a plan of their own
            self.group_fft = vkfft_app(queue, types["phat"].shape)
        if spectral and not layout.spectral_sum:
            self.inverse_input = compile_(inverse_fft(types, layout, storage_mode, common,
                                                      core=identity))
        self.chunked = self.half_fft is not None and self.inverse_input is None and aligned(
            queue, layout.half * int(np.prod(types["input"].shape[1:])) * 8)
        if not self.chunked:  # an inverse plan of its own
            self.batch_ifft = vkfft_app(queue, types["frame"].shape,
                                        inplace=self.inverse_input is not None)
        summed = compile_(bank_sum(types, layout)) if spectral and layout.spectral_sum else None
        super().__init__(field_fft=self._field_fft,
                         forward=None if storage_mode in ("spectral", "asm") else self._forward,
                         bank_fft=self._bank_fft if spectral else None, inverse=self._inverse,
                         bank_sum=summed, field_scratch=self.group_fft is None)

    def kernel_frames_of(self, spectra):
        """The first ``half`` frames of ``spectra``: where the kernels are generated and
        transformed in place before the split writes every frame of the batch."""
        return spectra if self.layout.half == self.layout.batch else spectra[:self.layout.half]

    def _field_fft(self, output, field, inverse=0, scratch=None):
        """The padded fields' spectra into ``output`` (a group of frames): with a plan of their
        own (``asm``), else with the kernels' forward plan, ``half`` frames at a time through
        the first frames of ``scratch`` (a batch of frames free meanwhile): one plan to build
        instead of two, for two copies of the group."""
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


def compile_vkfft_computations(thread, queue, lens, storage_mode: str, geometry,
                               layout) -> Computations:
    """The computations of a propagation with VkFFT on ``queue`` (the queue of reikna's
    ``thread``; pyvkfft must be installed and not have failed its checks on the device:
    :func:`require_vkfft`, called by the backend)."""
    return VkFFTComputations(thread, queue, lens, storage_mode, geometry, layout)
