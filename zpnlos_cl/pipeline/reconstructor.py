"""Set up once, reconstruct many: :class:`Reconstructor`.

A lens kernel depends on the imaging set-up, not on the hidden scene (the paper's premise), so
everything that depends on the set-up alone is done once, from a capture's *geometry* (its wall
axes, laser point(s) or confocal, bins and device paths; H is not read): the depths (given, or
the time window's reach), the propagation lattice, the frequencies, the plan within the memory
budget, the compiled computations (cached per device, :mod:`zpnlos_cl.backends.opencl.cache`)
and, for ``spatial`` and ``spectral`` storage, the kernel bank, which stays on the device.
Each call then does only a capture's own work: its phasor field (one pass over H) and the
propagation.

>>> rec = Reconstructor(first_capture, "bzp", storage="spectral", z_min=0.5, z_max=1.5)
>>> for recon in rec.stream(captures):          # the next capture read while this one runs
...     print(recon.timings["total"])

A capture of another geometry is refused in one line naming the first difference
(:func:`~zpnlos_cl.capture.model.geometry_difference`). :func:`~zpnlos_cl.reconstruct` is a
Reconstructor used once (it may also take the depths from that capture's own signal).
"""

from __future__ import annotations

import queue
import threading
import time
from dataclasses import replace
from typing import Iterable, Iterator

import numpy as np

from ..capture.lazy import hold_bins
from ..capture.model import geometry_difference, geometry_of
from ..errors import CaptureError, DeviceError, FFTLibraryError, OptionError
from ..physics.lenses import Lens
from .choices import Choice
from .options import Options
from .result import Reconstruction
from .preparation import Setup, build_options, choose_laser, prepare

PREFETCH_BYTES = 1 << 30  # the next capture's bins are read ahead while they fit in this


def compiled_parts(prepared: Setup) -> list:
    """``(p0, p1, plan, propagator)`` of each storage part of ``prepared`` (one, or ``fly+asm``'s
    two): planned, compiled (cached per device) and its bank generated on the device."""
    parts = []
    for p0, p1, part in prepared.parts():
        propagator = part.compile()
        propagator.generate()  # the bank, kept on the device
        parts.append((p0, p1, propagator.plan, propagator))
    return parts


class Reconstructor:
    """Reconstructions of every capture of one geometry, set up once.

    Args:
        source: a capture or a :class:`~zpnlos_cl.capture.model.CaptureGeometry` (H is not
            read): the geometry every capture given later must have.
        lens: lens name or :class:`~zpnlos_cl.physics.lenses.Lens`.
        device: OpenCL device spec or :class:`~zpnlos_cl.backends.opencl.device.Device`.
        options: an :class:`~zpnlos_cl.pipeline.options.Options`, or the same options as
            keywords (those of :func:`~zpnlos_cl.reconstruct`). ``z_auto`` is refused: it reads
            one capture's H.

    Attributes:
        prepared: what is modelled, the set-up
            (:class:`~zpnlos_cl.pipeline.preparation.Setup`); also read as ``setup``, its
            former name.
        plan: the backend's plan (the resident bank counted in its budget).
        setup_timings: seconds of the set-up: ``compile``, ``generation`` (the bank) and
            ``preparation`` (the rest: depths, frequencies, plan, opening the backend).
    """

    def __init__(self, source, lens: str | Lens = "bzp", *, device=None,
                 options: Options | None = None, **kwargs):
        start = time.perf_counter()
        options = build_options(lens, options, kwargs)
        self._begin(prepare(geometry_of(source), options, device=device), start)  # t_range too

    @classmethod
    def from_setup(cls, setup: Setup, started: float | None = None) -> "Reconstructor":
        """A Reconstructor on an existing set-up
        (:class:`~zpnlos_cl.pipeline.preparation.Setup`; ``started``: when its set-up began,
        for the first reconstruction's timings)."""
        reconstructor = cls.__new__(cls)
        reconstructor._begin(setup, time.perf_counter() if started is None else started)
        return reconstructor

    def _begin(self, prepared: Setup, started: float) -> None:
        try:
            self._parts = compiled_parts(prepared)
        except FFTLibraryError:  # a VkFFT plan failed its check on this device (recorded)
            if prepared.options.fft is not None:  # given: refused in its own line
                raise
            prepared = prepared.again()  # the default's choice made again: reikna
            self._parts = compiled_parts(prepared)
        self.prepared = prepared
        self.options = prepared.options
        self._kept = prepared.without_histograms()  # what each result holds of the set-up
        # the fields are made once for every part, as the plan holding the fewest at a time does
        self.plan = min((plan for _, _, plan, _ in self._parts), key=lambda p: p.group)
        compile_s = sum(p.report.compile_s for *_, p in self._parts)
        generation_s = sum(p.report.generation_s for *_, p in self._parts)
        whole = time.perf_counter() - started
        self.setup_timings = {"compile": compile_s, "generation": generation_s,
                              "preparation": whole - compile_s - generation_s}
        self._reported = False
        self._closed = False

    # -- properties ------------------------------------------------------------------------------
    @property
    def setup(self) -> Setup:
        """:attr:`prepared`, by the name it had before (read-only)."""
        return self.prepared

    @property
    def shape(self) -> tuple[int, int, int]:
        """``[z, y, x]`` shape of every volume it makes."""
        return self.prepared.grid.shape

    @property
    def grid(self):
        """The voxels (metres)."""
        return self.prepared.grid

    # -- reconstructing ----------------------------------------------------------------------------
    def __call__(self, capture, out=None, progress=None) -> Reconstruction:
        """The reconstruction of ``capture`` (of this set-up's geometry): its phasor field and
        the propagation. ``out``: where the planes go as their batches finish (an array or HDF5
        dataset of :attr:`shape`; default a new array); ``progress``: a callable receiving the
        planes finished at each step."""
        start = time.perf_counter()
        capture, bounce = self.clean(capture)
        self.check(capture, out)
        engine, plan = self.prepared.engine, self.plan
        try:
            fields = engine.phasor_field(choose_laser(capture, self.options.laser),
                                         self.prepared.frequencies, plan)
            phasor_s = time.perf_counter() - start
            volume = self._propagate(fields, progress, out)
        except Exception as error:  # the device failing mid-run is the device's error
            failed = engine.device_error(error)  # what it means, in the backend's words
            if failed is not None:
                raise failed from error
            raise
        total = time.perf_counter() - start
        timings = {"compile": 0.0, "generation": 0.0, "preparation": 0.0,
                   "phasor_field": phasor_s,
                   "propagation": sum(p.report.propagation_s for *_, p in self._parts)}
        if not self._reported:  # the first reconstruction carries the set-up's costs
            timings |= self.setup_timings
            total += sum(self.setup_timings.values())
            self._reported = True
        timings["total"] = total
        return self._result(volume, timings, bounce)

    def _propagate(self, fields, progress, out):
        """Every part's planes (one part, or ``fly+asm``'s two) into ``out`` (default a new
        array), from the same fields."""
        if len(self._parts) == 1:
            return self._parts[0][3].propagate(fields, progress=progress, out=out)
        volume = np.empty(self.shape, np.float32) if out is None else out
        for p0, p1, _, propagator in self._parts:
            target = volume[p0:p1] if isinstance(volume, np.ndarray) else PlaneRange(volume, p0)
            propagator.propagate(fields, progress=progress, out=target)
        return volume

    def stream(self, captures: Iterable, outs: Iterable | None = None,
               progress=None) -> Iterator[Reconstruction]:
        """Reconstructions of ``captures`` (any iterable of captures of this geometry, e.g. a
        generator fed by an acquisition), in order, each as soon as it is there: a reader
        thread takes the next capture from ``captures`` and reads its bins from its file (when
        they fit PREFETCH_BYTES) while this one propagates. ``outs``: an iterable of ``out``
        targets, one per capture (default new arrays)."""
        outs = iter(outs) if outs is not None else None
        needed = self.prepared.frequencies.bins
        ready: queue.Queue = queue.Queue(maxsize=1)  # one capture read ahead at most
        stop = threading.Event()

        def read_ahead():
            try:
                for capture in captures:
                    item = ("capture", hold_bins(capture, needed, PREFETCH_BYTES))
                    while not stop.is_set():
                        try:
                            ready.put(item, timeout=0.1)
                            break
                        except queue.Full:
                            continue
                    if stop.is_set():
                        return
                ready.put(("end", None))
            except BaseException as error:  # handed to the consumer, raised there
                ready.put(("error", error))

        reader = threading.Thread(target=read_ahead, name="zpnlos-read-ahead", daemon=True)
        reader.start()
        try:
            while True:
                kind, item = ready.get()
                if kind == "end":
                    return
                if kind == "error":
                    raise item
                yield self(item, out=next(outs) if outs is not None else None,
                           progress=progress)
        finally:
            stop.set()

    def clean(self, capture):
        """``capture`` after the options' clean-up (the wall's return gated where it holds one,
        ``t_range``, background) and its first-bounce choice; the capture this set-up was made
        from is taken as :func:`~zpnlos_cl.pipeline.preparation.setup` cleaned it."""
        from .choices import clean_capture

        made = self.prepared.cleaned
        if made is not None and capture is made[0]:
            return made[1], made[2]
        return clean_capture(capture, self.options)

    def check(self, capture, out=None) -> None:
        """Refuse, in one line, a capture of another geometry than this set-up's, an ``out`` of
        another shape, or use after :meth:`close`."""
        if self._closed:
            raise DeviceError("this Reconstructor was closed (its device memory is released); "
                              "build a new one")
        difference = geometry_difference(self.prepared.origin, capture)
        if difference is not None:
            raise CaptureError(f"the capture's geometry is not the one this Reconstructor was set "
                               f"up for: {difference}; build a Reconstructor for it")
        if out is not None and tuple(getattr(out, "shape", ())) != self.shape:
            raise OptionError(f"the output array has shape {getattr(out, 'shape', None)} but the "
                              f"volume is {self.shape}; give an array of the volume's shape")

    def close(self) -> None:
        """Release the bank and the device buffers (a later call is refused)."""
        self._parts = []
        self._closed = True

    def __enter__(self) -> "Reconstructor":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- the result --------------------------------------------------------------------------------
    def _result(self, volume, timings: dict, bounce=None) -> Reconstruction:
        """The volume with the records that made it: the set-up (without H), the plan, the
        propagation report, this capture's choices and the timings."""
        return Reconstruction(volume, self._kept, self.plan, self._report(),
                              choices_of(self.prepared, bounce), timings)

    def _report(self):
        """The propagation report of every part together: the first part's frame and batch,
        the sums of bank bytes and inverse FFTs, the largest planned and allocated bytes."""
        reports = [p.report for *_, p in self._parts]
        return replace(reports[0], bank_bytes=sum(r.bank_bytes for r in reports),
                       planned_bytes=max(r.planned_bytes for r in reports),
                       allocated_bytes=max(r.allocated_bytes for r in reports),
                       inverse_ffts=sum(r.inverse_ffts for r in reports))


class PlaneRange:
    """Planes ``p0 …`` of ``target`` (an array or HDF5 dataset ``[z, y, x]``) as a part's own
    volume: ``view[a:b] = planes`` writes ``target[p0 + a:p0 + b]``."""

    def __init__(self, target, p0: int):
        self.target, self.p0 = target, p0

    def __setitem__(self, key: slice, value) -> None:
        self.target[self.p0 + key.start:self.p0 + key.stop] = value


def choices_of(prepared: Setup, bounce) -> dict[str, Choice]:
    """The set-up's choices with this capture's first-bounce choice (``bounce``) first."""
    choices = {k: v for k, v in prepared.choices.items() if k != "first_bounce"}
    return choices if bounce is None else {"first_bounce": bounce} | choices
