"""The FFT library of the OpenCL backend, one choice made in one place.

* ``reikna`` (:mod:`.reikna`, the default and the reference): our lens, pairing and product
  snippets fused into its FFT kernels as transformations.
* ``vkfft`` (:mod:`.vkfft`, pyvkfft's OpenCL backend, an optional extra): the same snippets run
  as passes of their own around VkFFT's in-place transforms (:mod:`.passes`), each plan checked
  against NumPy on its own frames before use.
* ``scipy`` (:mod:`.host`, scipy.fft on the host's cores): the same passes around transforms
  of the frames mapped into the host's memory, for a CPU device whose memory is the host's.

All build from the graph pieces of :mod:`.graph`; none imports another.
"""

from __future__ import annotations

from ....errors import OptionError

FFT_LIBRARIES = ("reikna", "vkfft", "scipy")
PASS_LIBRARIES = ("vkfft", "scipy")  # run between our passes, not fused with them


def check_fft(name: str) -> None:
    """Raise OptionError unless ``name`` is one of FFT_LIBRARIES."""
    if name not in FFT_LIBRARIES:
        raise OptionError(f"unknown FFT library '{name}'; choose one of {', '.join(FFT_LIBRARIES)}")


def compile_computations(thread, lens, storage_mode: str, geometry, layout, fft: str = "reikna",
                         queue=None):
    """Build and compile every computation of a propagation
    (:class:`~.graph.Computations`) with the FFT library ``fft`` (``reikna``, or ``vkfft`` or
    ``scipy`` on ``queue``); ``thread()`` gives the reikna thread to compile reikna's
    computations on (:class:`~..binaries.ThreadOnDemand`: made only where one is compiled)."""
    check_fft(fft)
    if fft == "scipy":
        from .host import compile_scipy_computations

        return compile_scipy_computations(thread, queue, lens, storage_mode, geometry, layout)
    if fft == "vkfft":
        from .vkfft import compile_vkfft_computations

        return compile_vkfft_computations(thread, queue, lens, storage_mode, geometry, layout)
    from .reikna import compile_reikna_computations

    return compile_reikna_computations(thread(), lens, storage_mode, geometry, layout)
