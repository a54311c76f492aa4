"""Raw-data clean-up: a time window, the first return gated out, the background subtracted.

Each option is off by default here (the reconstruction's options choose them:
:mod:`zpnlos_cl.pipeline.choices`) and returns a new capture whose H is a lazy view of the old one
(``clean``): nothing is loaded whole; the analysis reads H a block of bins at a time (three passes
when the first return is needed; two where only its start is, to decide whether a capture holds
the wall's own return; the searches for the returns' starts and ends stop once they have found
every lit point's, which on a measured capture is a few hundred bins of its thousands, and only
the background's sums read every bin again) and the view applies the result to each block it is
asked for.

* ``t_range = (A, B)``, metres of path: only the bins with A ≤ t_k < B are kept (t_start moves
  to the first kept bin).
* The *first return* of a wall point is where its histogram first rises half way from its mean
  to its peak (``LEVEL``), within the window: in a real capture the direct / first-bounce light,
  far brighter than the hidden scene's. It ends at the first later bin that falls back below
  background + ``FALL`` (10⁻³) of the peak above the background, so a bright return's tail goes
  with it; a hidden return that follows it without a gap goes too.
* ``remove_first_bounce``: every bin up to the end of that first return is set to 0, per wall
  point. ``None`` (auto): only where the capture holds a wall return (:func:`wall_return`): the
  first returns of most lit wall points begin before the earliest bin that hidden light can
  reach (:func:`~zpnlos_cl.capture.signal.first_hidden_bins`: the wall-plane path plus a guard
  of 2Δ and two bins), which no hidden reflector can do (the triangle inequality) — the wall's
  own light, e.g. at t = 0 in a rectified confocal capture. A capture whose returns begin later
  (its first light is the hidden scene's, as in a rendered capture) or that has no lit point
  keeps its bins, as does one whose reader states that the file holds none
  (``scene_info["wall_return_in_file"]`` False: the releases that gate it before saving); the
  record says which (``first_bounce``: ``removed``, ``not found``, ``dark``, ``not in file``).
* ``subtract_background``: each wall point's mean over the bins before its first return (less a
  guard of ``GUARD_BINS`` bins on the rising edge) is subtracted from all its bins: the ambient
  level of that point. A point with fewer than ``MIN_BINS`` such bins (its "first return" can
  be a noise spike where the hidden light is weaker than the ambient noise, or the window can
  start inside it) takes the mean of all its bins outside the first return instead; a capture
  where no point has them is refused.

A wall point whose histogram is flat (all zeros, say) has no first return and is left as it is.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..errors import CaptureError, OptionError
from . import lazy
from .lazy import LazyH
from .model import Capture, CaptureGeometry, MultiLaserCapture, bin_ranges, geometry_of
from .signal import first_hidden_bins

LEVEL = 0.5  # of the way from the mean to the peak: where the first return starts
FALL = 1e-3  # of the peak above the background: where it has ended
GUARD_BINS = 2  # bins before the first return's start left out of the background
MIN_BINS = 8  # fewer bins than this before the first return: the background is the mean
WALL_SHARE = 0.5  # of the lit wall points whose first return begins before any hidden light
SEARCH_BYTES = 4 * 2**20  # bytes of H per step of the searches, which stop once all is found


def clean(capture, *, t_range=None, remove_first_bounce: bool | None = False,
          subtract_background: bool = False):
    """``capture`` (a Capture or a MultiLaserCapture, each laser cleaned on its own) with the
    chosen clean-up applied lazily; the same object when no option is given.
    ``remove_first_bounce=None``: gate the first returns only where they are the wall's own
    (module notes); the capture's ``scene_info["cleanup"]["first_bounce"]`` says what was
    done."""
    if isinstance(capture, MultiLaserCapture):
        return MultiLaserCapture([clean(c, t_range=t_range,
                                        remove_first_bounce=remove_first_bounce,
                                        subtract_background=subtract_background)
                                  for c in capture])
    if t_range is None and remove_first_bounce is False and not subtract_background:
        return capture
    k0, k1 = window(capture, t_range)
    source, shape = capture.H, (k1 - k0,) + capture.shape
    record: dict = {"t_range_m": [capture.t_start + k0 * capture.delta_t,
                                  capture.t_start + k1 * capture.delta_t]}
    background = gate = None
    if remove_first_bounce is not False or subtract_background:
        starts = None
        if remove_first_bounce is None:
            in_file = capture.scene_info.get("wall_return_in_file") is not False
            starts = first_starts(source, k0, k1, capture.shape) if in_file else None
            found = wall_return(capture, starts, k0) if starts is not None else "not in file"
            record["first_bounce"] = found
            remove_first_bounce = found == "removed"
            if not remove_first_bounce and t_range is None and not subtract_background:
                info = dict(capture.scene_info, cleanup={"first_bounce": found})
                return dataclasses.replace(capture, scene_info=info)  # H itself: nothing to do
        needed = remove_first_bounce or subtract_background  # the returns' ends or background
        returns = first_returns(source, k0, k1, capture.shape, starts,
                                background=subtract_background) if needed else {}
        if subtract_background:
            background = returns["background"]
            if background is None:
                raise CaptureError("no wall point has bins before its first return, so there "
                                   "is no background to measure; widen --t-range or leave out "
                                   "--subtract-background")
            record["background_median"] = float(np.median(background))
        if remove_first_bounce:
            record.setdefault("first_bounce", "removed")
            gate = returns["end"]
            record["first_return_end_median_m"] = float(
                capture.t_start + (k0 + np.median(gate)) * capture.delta_t)

    gate_end = 0 if gate is None else int(gate.max())

    def read(a: int, b: int) -> np.ndarray:
        # a block of its own to change (a held H gives views of its memory, a file fresh arrays)
        block = np.require(source[k0 + a:k0 + b], np.float32, ["C", "W", "O"])
        if background is not None:
            block -= background[None]
        top = min(b, gate_end)  # no bin from the last return's end on is gated
        if gate is not None and top > a:
            block[:top - a][np.arange(a, top)[:, None, None] < gate[None]] = 0.0
        return block

    info = dict(capture.scene_info, cleanup=record)
    return dataclasses.replace(capture, H=LazyH(shape, read, getattr(source, "source", ""),
                                                getattr(source, "file", None)),
                               t_start=capture.t_start + k0 * capture.delta_t, scene_info=info)


def window_geometry(geometry, t_range):
    """The geometry (:func:`~zpnlos_cl.capture.model.geometry_of` of a capture or a geometry)
    that :func:`clean` with ``t_range`` leaves: the bins with A <= t < B (None: as it is)."""
    geometry = geometry_of(geometry)
    if t_range is None:
        return geometry
    if isinstance(geometry, MultiLaserCapture):
        return MultiLaserCapture(tuple(window_geometry(one, t_range) for one in geometry))
    k0, k1 = window(geometry, t_range)
    assert isinstance(geometry, CaptureGeometry)
    return dataclasses.replace(geometry, t_start=geometry.t_start + k0 * geometry.delta_t,
                               n_bins=k1 - k0)


def wall_return(capture: Capture, starts: dict, k0: int = 0) -> str:
    """Whether the first returns (:func:`first_starts` of the bins from ``k0`` on) are the
    wall's own light: ``removed`` when at least WALL_SHARE of the lit wall points have theirs
    begin before the earliest bin hidden light can reach, ``not found`` when they begin later,
    ``dark`` when no wall point is lit (module notes)."""
    lit = starts["lit"]
    if not lit.any():
        return "dark"
    earliest = first_hidden_bins(capture).reshape(capture.shape) - k0
    early = (starts["start"] < earliest) & lit
    return "removed" if early.sum() >= WALL_SHARE * lit.sum() else "not found"


def window(capture: Capture, t_range) -> tuple[int, int]:
    """Bins ``(k0, k1)`` with A ≤ t_k < B (all bins without a range); OptionError if fewer than
    2 are left."""
    if t_range is None:
        return 0, capture.n_bins
    a, b = (float(v) for v in t_range)
    if not (np.isfinite(a) and np.isfinite(b) and a < b):
        raise OptionError(f"--t-range {a:g} {b:g} is not an interval; give A < B in metres of "
                          "path")
    k0 = int(np.clip(np.ceil((a - capture.t_start) / capture.delta_t - 1e-9), 0, capture.n_bins))
    k1 = int(np.clip(np.ceil((b - capture.t_start) / capture.delta_t - 1e-9), 0, capture.n_bins))
    if k1 - k0 < 2:
        raise OptionError(f"--t-range {a:g} {b:g} keeps {max(0, k1 - k0)} bins of this capture, "
                          f"whose bins cover {capture.t_start:g} .. {capture.t_end:g} m; give a "
                          "range inside it")
    return k0, k1


def _blocks(H, k0: int, k1: int, shape, whole: bool = False):
    """``(a, b, block)``: bins k0 + a … k0 + b − 1 of H as float32, SEARCH_BYTES at a time (a
    search that stops once it has found all it looks for), or BLOCK_BYTES (``whole``: a pass
    over every bin)."""
    budget = lazy.BLOCK_BYTES if whole else SEARCH_BYTES
    for a, b in bin_ranges(k1 - k0, 4 * shape[0] * shape[1], budget):
        yield a, b, np.asarray(H[k0 + a:k0 + b], dtype=np.float32)


def float32_ceiling(values: np.ndarray) -> np.ndarray:
    """The smallest float32 ≥ each value: a float32 x is ≥ (or <) a float64 t exactly where it
    is ≥ (or <) the ceiling of t, so the bins are compared in their own precision."""
    rounded = values.astype(np.float32)
    return np.where(rounded < values, np.nextafter(rounded, np.float32(np.inf)), rounded)


def bin_indices(a: int, b: int, n: int) -> np.ndarray:
    """Bins a … b − 1 as a ``(b − a, 1, 1)`` column of the smallest integer type that holds n
    (the comparisons over a block cost a quarter of int64's in int16)."""
    return np.arange(a, b, dtype=np.int16 if n < 2**15 - 1 else np.int32)[:, None, None]


def first_true(mask: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """Per point, the first of ``indices`` (bins, along axis 0) where ``mask`` holds, else
    ``indices``' end: a minimum, which NumPy reduces along axis 0 far faster than argmax."""
    past = indices.dtype.type(indices[-1, 0, 0] + 1)
    return np.where(mask, indices, past).min(axis=0).astype(np.int64)


def first_starts(H, k0: int, k1: int, shape) -> dict:
    """Per wall point (arrays of ``shape``): ``peak`` and ``mean`` of bins k0..k1−1, ``lit``
    (peak above the mean) and ``start``, the first return's first bin within the window (k1 − k0
    where the point is not lit), from two block-wise passes over those bins of H (the first
    refuses NaN and inf, through the points' sums) — all that :func:`wall_return` needs."""
    n = k1 - k0
    peak = np.full(shape, -np.inf, np.float32)
    mean = np.zeros(shape)
    for a, b, block in _blocks(H, k0, k1, shape, whole=True):
        np.maximum(peak, block.max(axis=0), out=peak)
        sums = block.sum(axis=0, dtype=np.float64)  # finite float32 bins never overflow it
        if not np.all(np.isfinite(sums)):  # so a NaN or inf bin is a point's sum that is not
            raise CaptureError(f"H holds NaN or inf values (bins {k0 + a} to {k0 + b - 1}); "
                               "clean the capture before reconstructing")
        mean += sums / n
    lit = peak > mean
    rise = float32_ceiling(mean + LEVEL * (peak - mean))
    start = np.full(shape, n, np.int64)
    searching = lit.copy()
    for a, b, block in _blocks(H, k0, k1, shape):
        if not searching.any():
            break  # every lit point's start is found: the later bins cannot change it
        crossed = (block >= rise[None]) & searching[None]
        first = first_true(crossed, bin_indices(a, b, n))
        found = first < b
        start[found] = first[found]
        searching &= ~found
    return {"peak": peak, "mean": mean, "lit": lit, "start": start}


def first_returns(H, k0: int, k1: int, shape, starts: dict | None = None,
                  background: bool = True) -> dict:
    """Per wall point (arrays of ``shape``): ``start`` and ``end`` of the first return (bin
    indices within the window; ``end`` = k1 − k0 when it never falls back) and, with
    ``background``, ``background`` (None when no point has bins before its first return):
    :func:`first_starts` (two passes, or ``starts``, their result) and one more block-wise pass
    over bins k0..k1−1 of H (the bins after each return summed only for the background)."""
    n = k1 - k0
    starts = starts if starts is not None else first_starts(H, k0, k1, shape)
    peak, mean, lit, start = (starts[key] for key in ("peak", "mean", "lit", "start"))
    sums, counts = np.zeros(shape), np.zeros(shape, np.int64)  # bins before the return
    after, after_counts = np.zeros(shape), np.zeros(shape, np.int64)  # bins after it
    end = np.where(lit, n, 0).astype(np.int64)
    open_ = lit.copy()
    # no bin from here on is before a lit point's return (only lit points' sums set levels)
    last_before = int(start[lit].max()) - GUARD_BINS if lit.any() else 0
    for a, b, block in _blocks(H, k0, k1, shape):
        if not background and not open_.any() and a >= last_before:
            break  # every return has ended and every bin before one is summed
        k = bin_indices(a, b, n)
        before = k < (start - GUARD_BINS).astype(k.dtype)[None]
        sums += np.where(before, block, np.float32(0)).sum(axis=0, dtype=np.float64)
        counts += before.sum(axis=0)
        level = np.where(counts > 0, sums / np.maximum(counts, 1), 0.0)
        threshold = float32_ceiling(level + FALL * (peak - level))
        fallen = (k > start.astype(k.dtype)[None]) & (block < threshold[None]) & open_[None]
        first = first_true(fallen, k)
        found = first < b
        end[found] = first[found]
        open_ &= ~found
        if background:
            later = (k >= end.astype(k.dtype)[None]) & (~open_ & lit)[None]
            after += np.where(later, block, np.float32(0)).sum(axis=0, dtype=np.float64)
            after_counts += later.sum(axis=0)
    if not background:
        return {"start": start, "end": end}
    known = counts >= MIN_BINS
    measured = None  # no point has bins before its first return: nothing to measure
    if known.any():
        outside = np.where(after_counts + counts > 0, (sums + after) /
                           np.maximum(after_counts + counts, 1), mean)
        measured = np.where(known, sums / np.maximum(counts, 1), outside).astype(np.float32)
    return {"start": start, "end": end, "background": measured}
