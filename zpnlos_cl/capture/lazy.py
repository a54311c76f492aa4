"""H read lazily from a capture file, a block of time bins at a time: ``capture.H[k0:k1]`` reads
those bins once and rearranges them (transpose, flips, sums of colour and bounce axes) into
``[t, y, x]`` float32. Nothing reads H whole; :func:`hold_bins` reads the bins a
reconstruction needs into memory once, ahead of it (a stream of captures reads the next one
while the current one propagates).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..errors import CaptureError, first_line
from .model import MultiLaserCapture, bin_ranges, holds_histograms, laser_captures

BLOCK_BYTES = 64 * 2**20  # bytes of H read or written per step


class LazyH:
    """H as ``[t, y, x]`` float32, read from a file a block of bins at a time.

    ``view[k0:k1]`` reads bins k0..k1−1 once and rearranges them (transpose, flips, sums of
    colour/bounce axes); any other index reads the bins it needs the same way.
    """

    dtype = np.dtype(np.float32)
    ndim = 3

    def __init__(self, shape: tuple[int, int, int], read, source: str = "", file=None):
        self.shape = tuple(int(s) for s in shape)
        self._read = read  # (k0, k1) -> real array (k1 - k0, ny, nx), any type and strides
        self.source = source
        self.file = file  # the open h5py.File the blocks come from (kept open while in use)

    def __len__(self) -> int:
        return self.shape[0]

    def __getitem__(self, key):
        first, rest = (key[0], key[1:]) if isinstance(key, tuple) else (key, ())
        if isinstance(first, slice) and first.step in (None, 1):
            k0, k1, _ = first.indices(self.shape[0])
            block = self.read(k0, max(k0, k1))
        elif isinstance(first, (int, np.integer)):
            k = int(first) + (self.shape[0] if first < 0 else 0)
            if not 0 <= k < self.shape[0]:
                raise IndexError(f"bin {first} is outside H's {self.shape[0]} bins")
            block = self.read(k, k + 1)[0]
        else:
            block = self.read(0, self.shape[0])[first]
        return block[rest] if rest else block

    def read(self, k0: int, k1: int) -> np.ndarray:
        """Bins k0..k1−1 as float32 (k1 − k0, ny, nx), C-contiguous: the reader's block cast
        and copied in one pass; a damaged file gives a CaptureError."""
        try:
            return np.ascontiguousarray(self._read(k0, k1), dtype=np.float32)
        except OSError as error:
            raise CaptureError(f"cannot read H from {self.source}: {first_line(error)}; the file "
                               "may be truncated or damaged") from error

    def __array__(self, dtype=None, copy=None):
        block = self.read(0, self.shape[0])
        return block if dtype is None else block.astype(dtype)


def bin_blocks(n_bins: int, bytes_per_bin: int):
    """Ranges ``(k0, k1)`` of about BLOCK_BYTES each."""
    return bin_ranges(n_bins, bytes_per_bin, BLOCK_BYTES)


def hold_bins(capture, span: tuple[int, int] | None, limit: int):
    """``capture`` with the bins ``span`` = (k0, k1) of its H (None: every bin) held in memory,
    when H lives in a file (not a NumPy array) and those bins of every laser fit ``limit``
    bytes; else ``capture`` as it is. The reading happens here, once."""
    if not holds_histograms(capture):
        return capture
    parts = laser_captures(capture)
    if all(isinstance(part.H, np.ndarray) for part in parts):
        return capture
    k0, k1 = (0, parts[0].n_bins) if span is None else span
    ny, nx = parts[0].shape
    if (k1 - k0) * ny * nx * 4 * len(parts) > limit:
        return capture
    held = tuple(dataclasses.replace(part, H=held_view(part.H, k0, k1)) for part in parts)
    return MultiLaserCapture(held) if isinstance(capture, MultiLaserCapture) else held[0]


def held_view(source, k0: int, k1: int) -> LazyH:
    """``source`` (an H) as a :class:`LazyH` whose bins k0 … k1 − 1 are read now, once, and
    kept in memory; any other bin is read from ``source`` when asked for (when every bin is
    kept, ``source`` itself is not kept: a clean-up's view and the bins it read from can go).
    The file handle, if any, stays ``source``'s."""
    ny, nx = (int(n) for n in source.shape[1:])
    blocks = list(bin_blocks(k1 - k0, 4 * ny * nx))
    if len(blocks) == 1:  # one read: its block is kept as it is, if it is one of its own
        kept = np.require(source[k0:k1], np.float32, ["C", "O"])
    else:
        kept = np.empty((k1 - k0, ny, nx), np.float32)
        for b0, b1 in blocks:
            kept[b0:b1] = np.asarray(source[k0 + b0:k0 + b1], dtype=np.float32)

    def read(a: int, b: int) -> np.ndarray:
        if k0 <= a and b <= k1:
            return kept[a - k0:b - k0]
        return np.asarray(source[a:b], dtype=np.float32)

    def read_kept(a: int, b: int) -> np.ndarray:  # every bin kept: ``source`` is let go
        return kept[a:b]

    whole = (k0, k1) == (0, int(source.shape[0]))
    return LazyH(source.shape, read_kept if whole else read, source=getattr(source, "source", ""),
                 file=getattr(source, "file", None))
