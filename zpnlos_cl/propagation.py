"""Plane-to-plane propagation (paper eq. 8) with a virtual lens: the NumPy reference path and the
pieces both paths share.

Φ(x_v, y_v; z) = Σ_s P(x_s, y_s) · K(x_v − x_s, y_v − y_s; z) is a 2-D *linear* convolution, done
with FFTs of a frame of at least N + M − 1 samples per axis (N wall samples, M voxels; here
M = N, the volume sits on the wall lattice). Kernel sample i sits at offset (i − (N − 1)) · Δ,
i = 0 … 2N − 2. The field goes at the frame's origin, the kernel at the frame's origin; voxel v is
frame sample v + N − 1. The image of one frequency is I = |Φ|; a pulse sums
W(f) · exp(2πi f |x_l − x_v|) · exp(2πi f z) · Φ_f over its frequencies before the magnitude.

Kernel storage (``storage``):

* ``fly``: each plane's kernel is generated when the FFT reads it; no bank.
* ``spatial``: a bank of every plane's kernel in the lens's compact type, unpacked when used.
* ``spectral``: a bank of the kernels' FFTs (complex64), the least work per reconstruction.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from . import lenses
from .errors import OptionError
from .lenses import Lens
from .phasor_field import Frequencies
from .volumes import VolumeGrid

STORAGES = ("fly", "spatial", "spectral")


@dataclass(frozen=True)
class PlaneGeometry:
    """Sampling of the wall, the kernel and the FFT frame for one reconstruction.

    Attributes:
        wall_shape: ``(Ny, Nx)`` wall samples (also the voxels of each plane).
        spacing: ``(Δy, Δx)``, metres.
        fft_shape: ``(Fy, Fx)`` FFT frame, each at least 2N − 1.
    """

    wall_shape: tuple[int, int]
    spacing: tuple[float, float]
    fft_shape: tuple[int, int]

    @property
    def kernel_shape(self) -> tuple[int, int]:
        """``(2Ny − 1, 2Nx − 1)`` kernel samples."""
        return (2 * self.wall_shape[0] - 1, 2 * self.wall_shape[1] - 1)

    @property
    def centre(self) -> tuple[int, int]:
        """Kernel sample of offset 0, also the frame sample of voxel 0: ``(Ny − 1, Nx − 1)``."""
        return (self.wall_shape[0] - 1, self.wall_shape[1] - 1)

    def offsets(self, axis: int) -> np.ndarray:
        """Integer sample offsets of the kernel along ``axis`` (0: y, 1: x)."""
        return np.arange(self.kernel_shape[axis]) - self.centre[axis]


def next_power_of_two(n: int) -> int:
    """Smallest power of two >= n (reikna's fast FFT sizes)."""
    return 1 << max(0, int(n - 1).bit_length())


def next_smooth(n: int) -> int:
    """Smallest 2·3·5-smooth number >= n (NumPy's pocketfft fast sizes)."""
    best = next_power_of_two(n)
    p5 = 1
    while p5 < best:
        p35 = p5
        while p35 < best:
            p = p35
            while p < n:
                p *= 2
            best = min(best, p)
            p35 *= 3
        p5 *= 5
    return best


def plane_geometry(wall_shape: tuple[int, int], spacing: tuple[float, float],
                   backend: str) -> PlaneGeometry:
    """The geometry with the smallest fast FFT frame >= N + M − 1 for ``backend``."""
    fast = next_power_of_two if backend == "opencl" else next_smooth
    need = (2 * wall_shape[0] - 1, 2 * wall_shape[1] - 1)
    return PlaneGeometry(tuple(wall_shape), tuple(spacing), (fast(need[0]), fast(need[1])))


def plane_batches(planes: int, largest: int, multiple: int = 1) -> tuple[int, list[tuple[int, int]]]:
    """Split ``planes`` planes into even batches of about ``largest`` at most, the batch size a
    multiple of ``multiple``: (batch size, plane ranges)."""
    count = -(-planes // max(1, largest))
    size = -(-planes // count)
    size = -(-size // multiple) * multiple
    return size, [(p0, min(planes, p0 + size)) for p0 in range(0, planes, size)]


def check_storage(storage: str) -> None:
    """Raise OptionError unless ``storage`` is one of STORAGES."""
    if storage not in STORAGES:
        raise OptionError(f"unknown storage '{storage}'; choose one of {', '.join(STORAGES)}")


def pulse_carriers(frequencies: Frequencies, depths: np.ndarray) -> np.ndarray:
    """W(f) · exp(2πi f · 2z): weight, plane carrier and the z part of the laser path, (F, P)."""
    turns = np.mod(np.outer(frequencies.values, 2.0 * np.asarray(depths)), 1.0)
    return frequencies.weights[:, None] * np.exp(2j * np.pi * turns)


def spectral_bank_bytes(frequencies: Frequencies, planes: int, geometry: PlaneGeometry) -> int:
    """Bytes of a ``spectral`` bank: one complex64 frame per plane and frequency."""
    return len(frequencies) * planes * geometry.fft_shape[0] * geometry.fft_shape[1] * 8


def bank_bytes(lens: Lens, storage: str, frequencies: Frequencies, planes: int,
               geometry: PlaneGeometry) -> int:
    """Exact bank bytes of a storage mode (0 for ``fly``)."""
    if storage == "fly":
        return 0
    if storage == "spectral":
        return spectral_bank_bytes(frequencies, planes, geometry)
    return len(frequencies) * lenses.bank_bytes(lens, planes, geometry.kernel_shape)


@dataclass
class PropagationReport:
    """What a propagation cost: seconds of bank generation and of propagation, bytes of bank and
    of device (or host work) memory allocated, the FFT frame and plane batch used."""

    generation_s: float = 0.0
    propagation_s: float = 0.0
    bank_bytes: int = 0
    allocated_bytes: int = 0
    fft_shape: tuple[int, int] = (0, 0)
    batch: int = 0


# ---------------------------------------------------------------------------------------------
# NumPy reference path


def kernel_plane(lens: Lens, geometry: PlaneGeometry, z: float, wavelength: float) -> np.ndarray:
    """The lens's kernel of one plane on the kernel lattice, (2Ny − 1, 2Nx − 1), float64/complex128."""
    oy, ox = geometry.offsets(0), geometry.offsets(1)
    dy, dx = sample_offsets(oy, ox, geometry.spacing)
    values = lenses.lens_values(lens, dy, dx, z, wavelength)
    if lens.name == "trimmed":
        values = values * lenses.window_mask(lens, oy, ox, geometry.kernel_shape)
    return values


def sample_offsets(oy: np.ndarray, ox: np.ndarray,
                   spacing: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """Offsets in metres of integer sample offsets, formed in float32 as the device does:
    a column ``dy`` (len(oy), 1) and a row ``dx`` (1, len(ox))."""
    dy = oy.astype(np.float32) * np.float32(spacing[0])
    dx = ox.astype(np.float32) * np.float32(spacing[1])
    return dy[:, None], dx[None, :]


def spatial_bank_numpy(lens: Lens, geometry: PlaneGeometry, depths: np.ndarray,
                       wavelength: float) -> np.ndarray:
    """The ``spatial`` bank of one wavelength as stored bytes (complex64, float32, int8 or packed).

    Layout (as ``kernels_cl/lens_bank.cl``): plane-major, each plane its (Wy, Wx) window row-major;
    packed codes form one little-endian bit stream over the whole bank.
    """
    wy, wx = lens.window_for(geometry.kernel_shape)
    dy, dx = sample_offsets(np.arange(wy) - (wy - 1) // 2, np.arange(wx) - (wx - 1) // 2,
                            geometry.spacing)
    planes = []
    for z in depths:
        if lens.name in lenses.QUANTISED:
            codes = lenses.lens_codes(lens, lenses.zone_number_float32(dy, dx, z, wavelength))
            planes.append(codes if lens.packed or lens.name == "pzp" else
                          lenses.code_values(lens, codes).real.astype(np.int8))
        else:
            stored = np.complex64 if lens.is_complex else np.float32
            planes.append(lenses.lens_values(lens, dy, dx, z, wavelength).astype(stored))
    bank = np.stack(planes)
    if lens.name in lenses.QUANTISED and lens.packed:
        return lenses.pack_codes(bank, lens.code_bits)
    if lens.name == "pzp":
        return bank.astype(np.uint8)
    return bank


def decode_bank_planes(lens: Lens, bank: np.ndarray, geometry: PlaneGeometry, p0: int,
                       p1: int) -> np.ndarray:
    """Planes p0..p1−1 of a ``spatial`` bank as kernels on the full kernel lattice (complex128)."""
    wy, wx = lens.window_for(geometry.kernel_shape)
    count = wy * wx
    if lens.name in lenses.QUANTISED and lens.packed:
        first = p0 * count * lens.code_bits
        codes = lenses.unpack_codes(bank[first // 8:], lens.code_bits, (p1 - p0) * count)
        window = lenses.code_values(lens, codes).reshape(p1 - p0, wy, wx)
    elif lens.name == "pzp":
        window = lenses.code_values(lens, bank[p0:p1])
    else:
        window = bank[p0:p1].astype(np.complex128)
    ky, kx = geometry.kernel_shape
    cy, cx = geometry.centre
    full = np.zeros((p1 - p0, ky, kx), np.complex128)
    full[:, cy - (wy - 1) // 2: cy + wy // 2 + 1, cx - (wx - 1) // 2: cx + wx // 2 + 1] = window
    return full


class NumpyPropagator:
    """Propagation of phasor fields to depth planes with NumPy (float64 lens values, pocketfft).

    This is the plain reference the OpenCL path is tested against.
    """

    def __init__(self, lens: Lens, storage: str, geometry: PlaneGeometry,
                 frequencies: Frequencies, grid: VolumeGrid, laser: np.ndarray,
                 batch_bytes: int = 256 * 2**20):
        check_storage(storage)
        self.lens, self.storage, self.geometry = lens, storage, geometry
        self.frequencies, self.grid, self.laser = frequencies, grid, laser
        frame = geometry.fft_shape[0] * geometry.fft_shape[1] * 16
        self.batch, self.batches = plane_batches(len(grid.z), batch_bytes // (4 * frame))
        self.report = PropagationReport(fft_shape=geometry.fft_shape, batch=self.batch)
        self.bank = None

    def generate(self) -> None:
        """Build the bank of the storage mode (nothing for ``fly``)."""
        start = time.perf_counter()
        if self.storage == "spatial":
            self.bank = [spatial_bank_numpy(self.lens, self.geometry, self.grid.z, 1.0 / f)
                         for f in self.frequencies.values]
        elif self.storage == "spectral":
            self.bank = [np.concatenate([
                np.fft.fft2(self._kernels(f_index, p0, p1), s=self.geometry.fft_shape).astype(
                    np.complex64) for p0, p1 in self.batches]) for f_index in
                range(len(self.frequencies))]
        self.report.generation_s = time.perf_counter() - start
        self.report.bank_bytes = sum(int(b.nbytes) for b in self.bank) if self.bank else 0

    def _kernels(self, f_index: int, p0: int, p1: int) -> np.ndarray:
        wavelength = 1.0 / self.frequencies.values[f_index]
        if self.storage == "spatial":
            return decode_bank_planes(self.lens, self.bank[f_index], self.geometry, p0, p1)
        return np.stack([kernel_plane(self.lens, self.geometry, z, wavelength)
                         for z in self.grid.z[p0:p1]])

    def _spectra(self, f_index: int, p0: int, p1: int) -> np.ndarray:
        if self.storage == "spectral":
            return self.bank[f_index][p0:p1]
        return np.fft.fft2(self._kernels(f_index, p0, p1), s=self.geometry.fft_shape)

    def fields(self, fields: np.ndarray, p0: int, p1: int,
               spectra: np.ndarray | None = None) -> np.ndarray:
        """Complex fields Φ_f of planes p0..p1−1 for every frequency, (F, p1 − p0, Ny, Nx).

        ``spectra``: the padded fields' FFTs, if already computed (``propagate`` does it once).
        """
        ny, nx = self.geometry.wall_shape
        cy, cx = self.geometry.centre
        if spectra is None:
            spectra = np.fft.fft2(fields, s=self.geometry.fft_shape)
        out = np.empty((len(self.frequencies), p1 - p0, ny, nx), np.complex128)
        for f_index in range(len(self.frequencies)):
            frame = np.fft.ifft2(self._spectra(f_index, p0, p1) * spectra[f_index][None])
            out[f_index] = frame[:, cy:cy + ny, cx:cx + nx]
        return out

    def propagate(self, fields: np.ndarray, progress=None) -> np.ndarray:
        """The volume |Φ| (or the pulse's |Σ_f …|), float32 ``[z, y, x]``."""
        start = time.perf_counter()
        volume = np.empty(self.grid.shape, np.float32)
        spectra = np.fft.fft2(fields, s=self.geometry.fft_shape)
        for p0, p1 in self.batches:
            planes = self.fields(fields, p0, p1, spectra)
            if self.frequencies.is_pulse:
                planes = (planes * self._pulse_phases(p0, p1)).sum(axis=0)
            else:
                planes = planes[0]
            volume[p0:p1] = np.abs(planes)
            if progress is not None:
                progress(p1 - p0)
        self.report.propagation_s = time.perf_counter() - start
        self.report.allocated_bytes = self.report.bank_bytes + 4 * self.batch * int(
            np.prod(self.geometry.fft_shape)) * 16
        return volume

    def _pulse_phases(self, p0: int, p1: int) -> np.ndarray:
        """W(f) · exp(2πi f (z + |x_l − x_v|)) for planes p0..p1−1, (F, P, Ny, Nx)."""
        z = self.grid.z[p0:p1][:, None, None]
        rx = (self.grid.x - self.laser[0])[None, None, :]
        ry = (self.grid.y - self.laser[1])[None, :, None]
        path = z + np.sqrt(rx * rx + ry * ry + z * z)
        f = self.frequencies.values[:, None, None, None]
        weights = self.frequencies.weights[:, None, None, None]
        return weights * np.exp(2j * np.pi * np.mod(f * path[None], 1.0))
