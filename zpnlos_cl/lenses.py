"""Virtual lenses: the kernels that focus the phasor field on a plane at depth z.

This module is the single definition of every lens. Its NumPy functions are the reference; the
OpenCL path (``kernels_cl/lens_values.cl``) implements the same formulas in float32, and the tests
hold the two together.

For an offset (dx, dy) between a voxel and a sensor on a plane at depth z, with r² = dx² + dy²,
R = sqrt(r² + z²) and the zone number M = (2/λ)(R − z) (paper eq. 1), computed without
cancellation as 2r² / (λ(R + z)):

==========  ====================================  ==============  ==============================
lens        value                                  values          stored (``spatial`` bank)
==========  ====================================  ==============  ==============================
rsd         exp(iπM) / R                           complex         complex64
trimmed     rsd inside a centred K × K window      complex         complex64, K × K per plane
fzp         floor(M) mod 2                         {0, 1}          1 bit (or int8)
bzp         2 (floor(M) mod 2) − 1                 {−1, +1}        1 bit (or int8)
szp         cos(πM)                                [−1, 1]         float32
pzp         exp(iφ), φ = 2π floor(2^(b−1) M) / 2^b  complex, 2^b    b bits (or one byte)
==========  ====================================  ==============  ==============================

The RSD kernel of paper eq. 7 is exp(+2πi R/λ)/R = exp(2πi z/λ) · exp(iπM)/R. The plane's carrier
exp(2πi z/λ) is the same for every offset, so it is factored out of every lens and applied once per
plane in double precision (see :func:`plane_carrier`); it changes nothing for a single frequency
(I = |Φ|) and gives the zone plates the same time gating as RSD when several frequencies are summed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import OptionError

LENS_NAMES = ("rsd", "trimmed", "fzp", "bzp", "szp", "pzp")
LENS_IDS = {name: index for index, name in enumerate(LENS_NAMES)}
QUANTISED = ("fzp", "bzp", "pzp")


@dataclass(frozen=True)
class Lens:
    """A virtual lens and how its ``spatial`` bank is stored.

    Attributes:
        name: one of ``LENS_NAMES``.
        bits: bits of the phase zone plate ``pzp`` (1 to 8); ignored by the other lenses.
        window: side K (odd, in samples) of the ``trimmed`` RSD window; None means the window
            whose complex64 bank matches the int8 bZP bank's bytes (:func:`matched_window`).
        packed: store quantised lenses (fzp, bzp, pzp) at their bit depth (True) or one byte
            per value (False, the paper's int8 bZP).
    """

    name: str
    bits: int = 2
    window: int | None = None
    packed: bool = True

    def __post_init__(self) -> None:
        if self.name not in LENS_NAMES:
            raise OptionError(
                f"unknown lens '{self.name}'; choose one of {', '.join(LENS_NAMES)}")
        if self.name == "pzp" and not (isinstance(self.bits, (int, np.integer)) and 1 <= self.bits <= 8):
            raise OptionError(f"phase zone plate bits must be 1 to 8, got {self.bits}")
        if self.name == "trimmed" and self.window is not None and (
                self.window < 1 or self.window % 2 == 0):
            raise OptionError(
                f"trimmed window must be an odd number of samples >= 1, got {self.window}")

    @property
    def id(self) -> int:
        """The lens number used by the OpenCL sources (``LENS_*`` in lens_values.cl)."""
        return LENS_IDS[self.name]

    @property
    def label(self) -> str:
        """Short display name: ``RSD``, ``trimmed RSD (K=179)``, ``bZP``, ``2-bit PZP``, ..."""
        return {"rsd": "RSD", "trimmed": "trimmed RSD", "fzp": "FZP", "bzp": "bZP",
                "szp": "sZP"}.get(self.name, f"{self.bits}-bit PZP")

    @property
    def is_complex(self) -> bool:
        """Whether the lens values are complex (rsd, trimmed, pzp)."""
        return self.name in ("rsd", "trimmed", "pzp")

    @property
    def code_bits(self) -> int:
        """Bits of one stored code of a quantised lens (1 for fzp/bzp, b for pzp)."""
        return self.bits if self.name == "pzp" else 1

    @property
    def stored_bits(self) -> int:
        """Bits per value in the ``spatial`` bank."""
        if self.name in ("rsd", "trimmed"):
            return 64
        if self.name == "szp":
            return 32
        return self.code_bits if self.packed else 8

    @property
    def stored_type(self) -> str:
        """Storage type of the ``spatial`` bank, for reports."""
        if self.name in QUANTISED:
            return f"{self.code_bits}-bit packed" if self.packed else "int8"
        return "complex64" if self.is_complex else "float32"

    def window_for(self, kernel_shape: tuple[int, int]) -> tuple[int, int]:
        """The stored window ``(Wy, Wx)`` in samples of a kernel of ``kernel_shape``."""
        if self.name != "trimmed":
            return kernel_shape
        side = self.window if self.window is not None else matched_window(kernel_shape)
        return (min(side, kernel_shape[0]), min(side, kernel_shape[1]))


def matched_window(kernel_shape: tuple[int, int], bytes_per_value: int = 8,
                   target_bytes_per_value: int = 1) -> int:
    """Largest odd K whose K² values at ``bytes_per_value`` fit the bytes of the full kernel
    stored at ``target_bytes_per_value`` (default: complex64 trimmed RSD against the int8 bZP).

    For a 256² wall (kernel 511²) this is 179 (the paper's complex128 match is K ≈ 128).
    """
    budget = kernel_shape[0] * kernel_shape[1] * target_bytes_per_value
    side = int(np.floor(np.sqrt(budget / bytes_per_value)))
    side -= 1 - side % 2
    return max(side, 1)


def zone_number(r2: np.ndarray, z: float, wavelength: float) -> tuple[np.ndarray, np.ndarray]:
    """Zone number M = (2/λ)(R − z) and distance R = sqrt(r² + z²), float64 (paper eq. 1).

    Args:
        r2: squared lateral offsets r², m².
        z: plane depth, m.
        wavelength: λ, m.
    """
    distance = np.sqrt(r2 + z * z)
    return 2.0 * r2 / (wavelength * np.maximum(distance + z, np.finfo(np.float64).tiny)), distance


def zone_number_float32(dy: np.ndarray, dx: np.ndarray, z: float, wavelength: float) -> np.ndarray:
    """The zone number in float32, operation for operation as ``kernels_cl/lens_values.cl``.

    Quantised lenses (fzp, bzp, pzp) take their rings from this value on both paths, so that the
    NumPy reference and the device store the same codes even for samples that sit within float32
    rounding of a ring boundary (a float64 zone number would flip a few of those).
    """
    dy, dx = np.float32(dy), np.float32(dx)
    z, inv_lam = np.float32(z), np.float32(1.0 / wavelength)
    r2 = dx * dx + dy * dy
    distance = np.sqrt(r2 + z * z)
    return np.float32(2.0) * r2 * inv_lam / np.maximum(distance + z, np.finfo(np.float32).tiny)


def lens_codes(lens: Lens, zone: np.ndarray) -> np.ndarray:
    """Integer codes of a quantised lens from zone numbers M: ring parity (fzp, bzp) or the
    phase level floor(2^(b−1) M) mod 2^b (pzp)."""
    if lens.name in ("fzp", "bzp"):
        return (np.floor(zone).astype(np.int64) & 1).astype(np.uint8)
    levels = 1 << lens.bits
    scaled = zone * np.asarray(levels // 2, dtype=zone.dtype)
    return (np.floor(scaled).astype(np.int64) % levels).astype(np.uint8)


def code_values(lens: Lens, codes: np.ndarray) -> np.ndarray:
    """Lens values of quantised codes (inverse of :func:`lens_codes`)."""
    if lens.name == "fzp":
        return codes.astype(np.float64)
    if lens.name == "bzp":
        return 2.0 * codes.astype(np.float64) - 1.0
    return np.exp(2j * np.pi * codes.astype(np.float64) / (1 << lens.bits))


def lens_values(lens: Lens, dy: np.ndarray, dx: np.ndarray, z: float,
                wavelength: float) -> np.ndarray:
    """Lens values at lateral offsets (dy, dx) in metres for a plane at depth z (float64/complex128).

    Offsets are given as the device forms them (float32 sample index times float32 spacing).
    The trimmed window is not applied here (it depends on the sample grid, see
    ``propagation.kernel_plane``); ``trimmed`` gives the RSD values.
    """
    if lens.name in QUANTISED:
        return code_values(lens, lens_codes(lens, zone_number_float32(dy, dx, z, wavelength)))
    dy, dx = np.asarray(dy, dtype=np.float64), np.asarray(dx, dtype=np.float64)
    zone, distance = zone_number(dx * dx + dy * dy, z, wavelength)
    if lens.name in ("rsd", "trimmed"):
        safe = np.maximum(distance, np.finfo(np.float64).tiny)
        return np.exp(1j * np.pi * zone) / safe
    return np.cos(np.pi * zone)


def window_mask(lens: Lens, offsets_y: np.ndarray, offsets_x: np.ndarray,
                kernel_shape: tuple[int, int]) -> np.ndarray:
    """Boolean mask of the kernel samples a lens keeps (all, or the centred trimmed window).

    ``offsets_y``/``offsets_x`` are integer sample offsets from the kernel centre.
    """
    wy, wx = lens.window_for(kernel_shape)
    return (np.abs(offsets_y)[:, None] <= (wy - 1) // 2) & (np.abs(offsets_x)[None, :] <= (wx - 1) // 2)


def plane_carrier(z: np.ndarray, frequency: float) -> np.ndarray:
    """The plane carrier exp(2πi f z) factored out of every lens (f = 1/λ in cycles per metre)."""
    return np.exp(2j * np.pi * np.mod(np.asarray(z, dtype=np.float64) * frequency, 1.0))


def pack_codes(codes: np.ndarray, bits: int) -> np.ndarray:
    """Pack integer codes of ``bits`` bits into one little-endian bit stream of bytes.

    Code j occupies bits j·b … j·b + b − 1 of the stream; bit g is bit (g mod 8) of byte g // 8.
    The result has exactly ceil(len(codes) · b / 8) bytes.
    """
    flat = np.ascontiguousarray(codes, dtype=np.uint8).reshape(-1)
    bit_planes = ((flat[:, None] >> np.arange(bits, dtype=np.uint8)) & 1).astype(np.uint8)
    return np.packbits(bit_planes.reshape(-1), bitorder="little")


def unpack_codes(stream: np.ndarray, bits: int, count: int) -> np.ndarray:
    """Inverse of :func:`pack_codes`: ``count`` codes of ``bits`` bits from a byte stream."""
    bit_stream = np.unpackbits(np.asarray(stream, dtype=np.uint8), bitorder="little",
                               count=count * bits)
    weights = (1 << np.arange(bits)).astype(np.uint8)
    return (bit_stream.reshape(count, bits) * weights).sum(axis=1).astype(np.uint8)


def bank_bytes(lens: Lens, planes: int, kernel_shape: tuple[int, int]) -> int:
    """Exact bytes of a ``spatial`` bank of ``planes`` planes (PHYSICS.md, "Memory")."""
    wy, wx = lens.window_for(kernel_shape)
    return -(-planes * wy * wx * lens.stored_bits // 8)
