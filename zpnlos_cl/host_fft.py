"""The host's FFT: pocketfft, the C++ library scipy.fft runs, on the host's threads, loaded
without scipy.fft's import.

scipy.fft's transforms are one compiled extension, ``scipy.fft._pocketfft.pypocketfft``, that
loads in about a millisecond; importing the package around it (``import scipy.fft``) cost a
fresh interpreter 0.16–0.27 s of one core in the benchmark (docs/benchmark.md: its array-API
layer clones NumPy's namespace, importing ``numpy.f2py``, ``numpy.testing``, ``numpy.ma`` …,
and its FFTLog imports ``scipy.special``): more than the FFTs of a 64² capture take.
:func:`pocketfft` loads that extension from scipy's installed files, checks it on small
transforms against NumPy's, and where it is missing or behaves otherwise (a scipy release may
move or change it) falls back to scipy.fft's public functions: the same transforms, only the
import's time lost (:attr:`Pocketfft.source` says which). Both write their results into the
array given (``out``), so a transform of the frames mapped from a device's memory lands where
they lie.

All transforms are unnormalised forward and ``1/n``-normalised inverse (NumPy's convention).
"""

from __future__ import annotations

import functools
import importlib.machinery
import importlib.util
import os

import numpy as np

EXTENSION = "scipy.fft._pocketfft.pypocketfft"
FORWARD, INVERSE = 0, 2  # pocketfft's normalisations: none, and 1/n (NumPy's backward)


class Pocketfft:
    """pocketfft's complex transform and DCT-I on ``workers`` threads, in place or into a new
    array, through functions in the extension's calling convention (``source``: whose)."""

    def __init__(self, c2c, dct, source: str):
        self._c2c = c2c
        self._dct = dct
        self.source = source

    def fft(self, array: np.ndarray, axes: tuple[int, ...], inverse: bool = False,
            out: np.ndarray | None = None, workers: int = 1) -> np.ndarray:
        """The DFT of complex ``array`` over ``axes`` (the inverse scaled by 1/n), into ``out``
        (``array`` itself for in place; None: a new array), returned."""
        return self._c2c(array, tuple(axes), not inverse, INVERSE if inverse else FORWARD, out,
                         int(workers))

    def dct1(self, array: np.ndarray, axes: tuple[int, ...], out: np.ndarray | None = None,
             workers: int = 1) -> np.ndarray:
        """The unnormalised DCT-I of real ``array`` over ``axes`` into ``out`` (as :meth:`fft`),
        returned: the DFT of each line's even extension,
        ``x[0] + (−1)^k x[n−1] + 2 Σ x[j] cos(πjk/(n−1))``."""
        return self._dct(array, 1, tuple(axes), FORWARD, out, int(workers))


@functools.cache
def pocketfft() -> Pocketfft:
    """The host's FFT, loaded once: scipy's pocketfft extension by its file where it passes
    :func:`agrees`, else scipy.fft's public functions (module notes)."""
    module = _extension()
    if module is not None:
        candidate = Pocketfft(module.c2c, module.dct, "scipy's pocketfft extension")
        try:
            if agrees(candidate):
                return candidate
        except Exception:  # noqa: BLE001 — an extension that changed its signature
            pass
    return _public()


def _extension():
    """scipy's pocketfft extension module, loaded from its file without importing scipy, or
    None where scipy has no such file or it does not load."""
    try:
        scipy = importlib.util.find_spec("scipy")
        if scipy is None or not scipy.submodule_search_locations:
            return None
        folder = os.path.join(list(scipy.submodule_search_locations)[0], "fft", "_pocketfft")
        for suffix in importlib.machinery.EXTENSION_SUFFIXES:
            path = os.path.join(folder, "pypocketfft" + suffix)
            if os.path.isfile(path):
                spec = importlib.util.spec_from_file_location(EXTENSION, path)
                module = importlib.util.module_from_spec(spec)
                spec.loader.exec_module(module)
                return module
    except Exception:  # noqa: BLE001 — any failure to load means: use scipy.fft
        return None
    return None


def _public() -> Pocketfft:
    """scipy.fft's public functions in the extension's calling convention."""
    import scipy.fft

    def c2c(array, axes, forward, norm, out, workers):
        transform = scipy.fft.fftn if forward else scipy.fft.ifftn
        return _into(transform(array, axes=axes, workers=workers, overwrite_x=out is array), out)

    def dct(array, kind, axes, norm, out, workers):
        return _into(scipy.fft.dctn(array, type=kind, axes=axes, workers=workers,
                                    overwrite_x=out is array), out)

    return Pocketfft(c2c, dct, "scipy.fft")


def _into(result: np.ndarray, out: np.ndarray | None) -> np.ndarray:
    """``result`` written into ``out`` where it is not there already; ``out`` (or ``result``)."""
    if out is None:
        return result
    if not np.shares_memory(result, out):
        out[...] = result
    return out


def agrees(transforms: Pocketfft) -> bool:
    """Whether ``transforms`` computes NumPy's forward and inverse DFT of a small complex64
    batch in place and the DCT-I of a small float32 one (through the DFT of its even
    extension), each to float32 precision, keeping the precision."""
    values = np.sin(np.arange(60.0) * 1.7)  # varied numbers, without numpy.random's import
    frames = (values + 1j * values[::-1]).reshape(2, 6, 5).astype(np.complex64)
    done = frames.copy()
    forward = transforms.fft(done, (1, 2), out=done)
    fine = forward is done and done.dtype == np.complex64 and _close(done, np.fft.fft2(frames))
    transforms.fft(done, (1, 2), inverse=True, out=done)
    fine = fine and _close(done, frames)
    real = np.cos(np.arange(40.0) * 2.3).reshape(2, 5, 4).astype(np.float32)
    even = np.concatenate([real, real[:, -2:0:-1]], axis=1)
    even = np.concatenate([even, even[:, :, -2:0:-1]], axis=2)
    cosine = transforms.dct1(real.copy(), (1, 2))
    return bool(fine and cosine.dtype == np.float32
                and _close(cosine, np.fft.fft2(even)[:, :5, :4].real))


def _close(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.allclose(a, b, rtol=1e-4, atol=1e-4 * float(np.abs(b).max())))
