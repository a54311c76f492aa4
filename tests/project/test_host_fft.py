"""The host's FFT (:mod:`zpnlos_cl.host_fft`): scipy's pocketfft extension loaded from its file
computes NumPy's transforms in place, without importing scipy.fft; where the extension is
missing or has changed, scipy.fft's public functions compute the same."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from zpnlos_cl import host_fft

LOADS_ALONE = """
import sys
from zpnlos_cl.host_fft import pocketfft
print(pocketfft().source)
print("scipy.fft" in sys.modules, "scipy.special" in sys.modules)
"""


def test_the_extension_loads_without_importing_scipy_fft():
    done = subprocess.run([sys.executable, "-c", LOADS_ALONE], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0 and not done.stderr, done.stderr
    assert done.stdout.splitlines() == ["scipy's pocketfft extension", "False False"]


@pytest.fixture(params=["extension", "scipy.fft"])
def transforms(request):
    if request.param == "extension":
        chosen = host_fft.pocketfft()
        assert chosen.source == "scipy's pocketfft extension"
        return chosen
    return host_fft._public()


def test_its_transforms_are_numpys_in_place_and_in_single_precision(transforms):
    rng = np.random.default_rng(1)
    frames = (rng.standard_normal((3, 12, 10)) + 1j * rng.standard_normal((3, 12, 10))).astype(
        np.complex64)
    done = frames.copy()
    assert transforms.fft(done, (-2, -1), out=done, workers=2) is done
    spectrum = np.fft.fft2(frames.astype(np.complex128))
    assert done.dtype == np.complex64
    assert np.abs(done - spectrum).max() <= 1e-5 * np.abs(spectrum).max()
    transforms.fft(done, (-2, -1), inverse=True, out=done, workers=2)
    assert np.abs(done - frames).max() <= 1e-5 * np.abs(frames).max()
    lines = transforms.fft(frames[:, ::2], (1,), workers=1)  # a strided view, into a new array
    assert np.abs(lines - np.fft.fft(frames[:, ::2], axis=1)).max() <= 1e-4


def test_its_dct1_is_the_dft_of_each_frames_even_extension(transforms):
    rng = np.random.default_rng(2)
    real = rng.standard_normal((2, 9, 7)).astype(np.float32)
    even = np.concatenate([real, real[:, -2:0:-1]], axis=1)
    even = np.concatenate([even, even[:, :, -2:0:-1]], axis=2)
    expected = np.fft.fft2(even.astype(np.float64))[:, :9, :7].real
    done = real.copy()
    assert transforms.dct1(done, (-2, -1), out=done, workers=2) is done
    assert done.dtype == np.float32
    assert np.abs(done - expected).max() <= 1e-5 * np.abs(expected).max()


def test_a_missing_extension_falls_back_to_scipy_fft(monkeypatch):
    monkeypatch.setattr(host_fft, "_extension", lambda: None)
    host_fft.pocketfft.cache_clear()
    try:
        assert host_fft.pocketfft().source == "scipy.fft"
    finally:
        host_fft.pocketfft.cache_clear()


class Changed:
    """An extension of a later scipy whose functions take other arguments or compute otherwise."""

    def __init__(self, wrong: str):
        self.wrong = wrong

    def c2c(self, array, axes, forward, norm, out, workers):
        if self.wrong == "signature":
            raise TypeError("c2c(): incompatible function arguments")
        result = np.fft.fftn(array, axes=axes) if forward else np.fft.ifftn(array, axes=axes)
        out[...] = result.conj() if self.wrong == "values" else result
        return out

    def dct(self, array, kind, axes, norm, out, workers):
        return array


@pytest.mark.parametrize("wrong", ["signature", "values"])
def test_an_extension_that_changed_falls_back_to_scipy_fft(monkeypatch, wrong):
    monkeypatch.setattr(host_fft, "_extension", lambda: Changed(wrong))
    host_fft.pocketfft.cache_clear()
    try:
        assert host_fft.pocketfft().source == "scipy.fft"
    finally:
        host_fft.pocketfft.cache_clear()
