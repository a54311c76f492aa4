"""Compiled computations kept per device, so that every reconstruction of the same sizes in a
process compiles them once.

An entry is keyed by what the compiled code depends on — the lens, the storage mode, the plane
geometry (field, voxels, kernel lattice, FFT frame), the :class:`~.fft.graph.Layout` (planes,
frequencies, batch, group) and the FFT library — and holds a reikna thread of its own with the
computations compiled on it: their FFT temporaries belong to that thread, so a reconstruction's
device-memory count (:class:`~.memory.Allocator`) sees its own temporaries and no one else's.
(The ``kernels_cl`` programs are cached by the :class:`~.device.Device` itself, and PoCL keeps
built binaries on disk in ``POCL_CACHE_DIR``.)

The most recent ``ENTRIES`` entries are kept; an entry in use by a reconstruction lives as long
as that reconstruction. A reconstruction with a memory budget first drops every entry it does
not use, so that the cache never holds device memory a budget did not plan for.
"""

from __future__ import annotations

import weakref
from collections import OrderedDict
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from reikna.cluda.api import Thread

    from .fft.graph import Computations

ENTRIES = 8

_caches: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


@dataclass
class Compiled:
    """The computations of one key, compiled on their own reikna ``thread`` (None where none
    of them is reikna's: the default CPU path)."""

    thread: Thread | None
    computations: Computations
    compile_s: float


class ComputationCache:
    """The compiled computations of one device, most recently used last."""

    def __init__(self, entries: int = ENTRIES):
        self.entries = entries
        self._compiled: OrderedDict = OrderedDict()
        self.hits = self.misses = 0

    def get(self, key, build, exclusive: bool = False) -> Compiled:
        """The entry of ``key``, built by ``build()`` when missing; ``exclusive`` drops every
        other entry first (a budgeted reconstruction)."""
        if exclusive:
            for other in [k for k in self._compiled if k != key]:
                del self._compiled[other]
        if key in self._compiled:
            self.hits += 1
            self._compiled.move_to_end(key)
            return self._compiled[key]
        self.misses += 1
        entry = build()
        self._compiled[key] = entry
        while len(self._compiled) > self.entries:
            self._compiled.popitem(last=False)
        return entry

    def clear(self) -> None:
        """Forget every entry (those in use stay alive with their reconstructions)."""
        self._compiled.clear()

    def __len__(self) -> int:
        return len(self._compiled)


def cache_of(device) -> ComputationCache:
    """The :class:`ComputationCache` of ``device`` (made on first use, gone with the device)."""
    if device not in _caches:
        _caches[device] = ComputationCache()
    return _caches[device]
