"""VkFFT as the FFT library of the OpenCL backend (``fft="vkfft"``), through pyvkfft's OpenCL
backend, an optional extra (``pip install ".[vkfft]"``).

VkFFT takes no reikna transformations: our snippets run as passes of their own around its
in-place transforms (:mod:`.passes`). Each plan is an OpenCL build (about half a second on
PoCL's CPU device even with its compiled kernels cached), so a propagation builds one and shares
it between the kernels' spectra, the field spectra and the inverse (:class:`VkFFTLibrary`:
``plans_cost``).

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
from .graph import Computations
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


class VkFFTLibrary:
    """VkFFT as a :class:`~.passes.PassLibrary`: each plan an OpenCL build of its own, checked
    against NumPy on its own frames before use (:func:`vkfft_app`)."""

    plans_cost = True
    pads = False

    def plan(self, queue, shape: tuple[int, ...], inplace: bool = True):
        return vkfft_app(queue, shape, inplace=inplace)


def compile_vkfft_computations(thread, queue, lens, storage_mode: str, geometry,
                               layout) -> Computations:
    """The computations of a propagation with VkFFT on ``queue`` (``thread()``: the reikna
    thread of the passes that are reikna computations; pyvkfft must be installed and not have
    failed its checks on the device: :func:`require_vkfft`, called by the backend)."""
    from .passes import PassComputations

    return PassComputations(thread, queue, VkFFTLibrary(), lens, storage_mode, geometry, layout)
