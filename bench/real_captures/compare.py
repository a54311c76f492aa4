"""Agreement of two reconstructions of one capture, as the releases draw them: the maximum over
depth (the front view) on the same x, y, and the depth of that maximum.

* ``ncc``: the normalised cross-correlation (Pearson) of the two front views on the peer's wall
  points (ours interpolated there, bilinearly), in [−1, 1].
* ``depth``: the median over the wall points where the peer sees the object (its front view at
  least ``SEEN`` of its maximum) of our depth minus the peer's, metres.

Every image here is ``[row, column]`` on a :class:`~.prepare.Prepared`'s rows (``y``) and
columns (``x``).
"""

from __future__ import annotations

import numpy as np

from zpnlos_cl.analysis.metrics import correlation

SEEN = 0.5  # share of the peer's front-view maximum where it "sees the object"


def front(volume: np.ndarray, depths: np.ndarray, window=None) -> tuple[np.ndarray, np.ndarray]:
    """The front view (max over depth) of a ``[z, row, column]`` volume and the depth (m) of
    each maximum; ``window`` (z0, z1) keeps the planes between them (the release's crop)."""
    depths = np.asarray(depths, np.float64)
    keep = np.ones(len(depths), bool) if window is None else \
        (depths >= window[0] - 1e-9) & (depths <= window[1] + 1e-9)
    part = np.asarray(volume)[keep]
    return part.max(axis=0).astype(np.float64), depths[keep][np.argmax(part, axis=0)]


def resample(image: np.ndarray, x: np.ndarray, y: np.ndarray, to_x: np.ndarray,
             to_y: np.ndarray, nearest: bool = False) -> np.ndarray:
    """``image`` [row, column] on (y, x) sampled at (to_y, to_x) (bilinear; ``nearest`` for
    depths); points outside take the nearest edge."""
    from scipy.interpolate import RegularGridInterpolator

    x, y = np.asarray(x, float), np.asarray(y, float)
    rows, cols = np.argsort(y), np.argsort(x)
    grid = RegularGridInterpolator((y[rows], x[cols]), np.asarray(image)[rows][:, cols],
                                   method="nearest" if nearest else "linear")
    ty = np.clip(np.asarray(to_y, float), y.min(), y.max())
    tx = np.clip(np.asarray(to_x, float), x.min(), x.max())
    yy, xx = np.meshgrid(ty, tx, indexing="ij")
    return grid(np.stack([yy, xx], axis=-1))


def ncc(a: np.ndarray, b: np.ndarray) -> float:
    """Pearson correlation of two images of one shape (0 where either is constant):
    :func:`zpnlos_cl.analysis.metrics.correlation` of their pixels, in float64."""
    return correlation(a, b)


def agreement(ours: tuple, peer: tuple) -> dict:
    """``ours`` (front, depth, x, y) against ``peer`` (front, depth, x, y): ncc, the median
    depth difference (ours − peer, m) where the peer sees the object, and how many points."""
    front_o, depth_o, xo, yo = ours
    front_p, depth_p, xp, yp = peer
    on_peer = resample(front_o, xo, yo, xp, yp)
    depth_on_peer = resample(depth_o, xo, yo, xp, yp, nearest=True)
    seen = front_p >= SEEN * front_p.max() if front_p.max() > 0 else np.zeros_like(front_p, bool)
    difference = (depth_on_peer - depth_p)[seen]
    return {"ncc": ncc(on_peer, front_p),
            "median_depth_difference_m": float(np.median(difference)) if seen.any() else None,
            "seen_points": int(seen.sum())}


def noise_share(image: np.ndarray) -> float:
    """The share of a front view's variance that a 3 × 3 mean does not keep (its finest detail):
    near 0 for an object, high for a front view of noise (0 for a constant image)."""
    from scipy.ndimage import uniform_filter

    image = np.asarray(image, np.float64)
    variance = image.var()
    detail = image - uniform_filter(image, 3, mode="nearest")
    return float(detail.var() / variance) if variance > 0 else 0.0


def bar_contrast(image: np.ndarray, x: np.ndarray, y: np.ndarray, group) -> dict:
    """A bar group's profile on a front view normalised to its maximum: the bars' centres and the
    gaps between them at ``group.bars`` equal steps from ``start`` to ``end``; the contrast is
    (mean of bars − mean of gaps) / (mean of bars + mean of gaps), the period the step (m)."""
    n = group.bars
    start, end = np.asarray(group.start, float), np.asarray(group.end, float)
    t_bars = (np.arange(n) + 0.5) / n
    t_gaps = np.arange(1, n) / n
    image = np.asarray(image, float) / max(float(np.max(image)), 1e-30)

    def at(ts):
        points = start + np.outer(ts, end - start)
        return np.array([resample(image, x, y, [px], [py])[0, 0] for px, py in points])

    bars, gaps = at(t_bars).mean(), at(t_gaps).mean()
    return {"group": group.name, "period_m": float(np.linalg.norm(end - start) / n),
            "contrast": float((bars - gaps) / (bars + gaps)) if bars + gaps > 0 else 0.0}
