"""The FFT library of the OpenCL backend, one choice made in one place.

* ``reikna`` (:mod:`.reikna`, the default and the reference): our lens, pairing and product
  snippets fused into its FFT kernels as transformations.
* ``vkfft`` (:mod:`.vkfft`, pyvkfft's OpenCL backend, an optional extra): the same snippets run
  as passes of their own around VkFFT's in-place transforms, each plan checked against NumPy
  on its own frames before use.

Both build from the graph pieces of :mod:`.graph`; neither imports the other.
"""

from __future__ import annotations

from ....errors import OptionError

FFT_LIBRARIES = ("reikna", "vkfft")


def check_fft(name: str) -> None:
    """Raise OptionError unless ``name`` is one of FFT_LIBRARIES."""
    if name not in FFT_LIBRARIES:
        raise OptionError(f"unknown FFT library '{name}'; choose one of {', '.join(FFT_LIBRARIES)}")


def compile_computations(thread, lens, storage_mode: str, geometry, layout, fft: str = "reikna",
                         queue=None):
    """Build and compile every computation of a propagation
    (:class:`~.graph.Computations`) on ``thread`` with the FFT library ``fft`` (``reikna``, or
    ``vkfft`` on ``queue``, the thread's command queue)."""
    check_fft(fft)
    if fft == "vkfft":
        from .vkfft import compile_vkfft_computations

        return compile_vkfft_computations(thread, queue, lens, storage_mode, geometry, layout)
    from .reikna import compile_reikna_computations

    return compile_reikna_computations(thread, lens, storage_mode, geometry, layout)
