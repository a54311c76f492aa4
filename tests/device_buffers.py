"""Device memory counted where it is allocated: every ``pyopencl.Buffer`` made while
``counted_buffers()`` is active (the library's own arrays, reikna's and VkFFT's temporaries alike)
is counted when it is created and uncounted when it is released or collected. Independent of the
library's own allocation counter."""

from __future__ import annotations

import contextlib
import gc
import weakref

import pyopencl as cl


class BufferCount:
    """Bytes of the counted buffers alive now (``live``), at most at once (``peak``) and of the
    largest one (``largest``)."""

    def __init__(self):
        self.live = 0
        self.peak = 0
        self.buffers = 0
        self.largest = 0

    def add(self, size: int) -> None:
        self.live += size
        self.buffers += 1
        self.largest = max(self.largest, size)
        self.peak = max(self.peak, self.live)

    def remove(self, size: int) -> None:
        self.live -= size


@contextlib.contextmanager
def counted_buffers():
    """Patch ``pyopencl.Buffer`` with a counting subclass for the duration; yields the count."""
    count = BufferCount()
    original = cl.Buffer

    class CountedBuffer(original):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            size = int(self.size)
            count.add(size)
            self._uncount = weakref.finalize(self, count.remove, size)

        def release(self):
            self._uncount()
            return super().release()

    cl.Buffer = CountedBuffer
    try:
        yield count
    finally:
        cl.Buffer = original
        gc.collect()
