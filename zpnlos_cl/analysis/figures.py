"""Pictures of reconstructions: one volume's views, and the lens comparison grid (paper Fig. 2).

Images are drawn as seen from the wall looking into the hidden scene: x to the right, y up
(``origin="lower"``), axes in metres. Every figure is written to a temporary file beside its
target and renamed, so an interrupted run leaves no half-written PNG.
"""

from __future__ import annotations

import os

import numpy as np

from .metrics import normalised


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_atomically(figure, path: str | os.PathLike, dpi: int = 110) -> None:
    """Save a matplotlib figure as PNG to ``path`` through a temporary file and a rename
    (:func:`zpnlos_cl.io.files.atomic_path`: the file gets the user's normal permissions)."""
    from ..io.files import atomic_path

    with atomic_path(path) as temporary:
        figure.savefig(temporary, dpi=dpi, format="png")


def extent(x: np.ndarray, y: np.ndarray) -> list[float]:
    """imshow extent of pixel centres x, y (metres)."""
    dx, dy = x[1] - x[0], y[1] - y[0]
    return [x[0] - dx / 2, x[-1] + dx / 2, y[0] - dy / 2, y[-1] + dy / 2]


def brightest_plane(volume: np.ndarray) -> int:
    """Index of the plane holding the volume's maximum."""
    return int(np.unravel_index(int(np.argmax(volume)), volume.shape)[0])


def nearest_plane(z: np.ndarray, depth: float) -> int:
    """Index of the plane nearest to ``depth`` metres."""
    return int(np.argmin(np.abs(np.asarray(z) - depth)))


DEPTH_THRESHOLD = 0.3  # the depth panel shows pixels whose maximum is at least this of the peak
DEPTH_NEIGHBOURS = 2  # ... and that have at least this many of their 8 neighbours shown too
NO_DEPTH = "0.88"  # the neutral grey of pixels without a depth


def depth_of_maximum(image: np.ndarray, z: np.ndarray, threshold: float = DEPTH_THRESHOLD,
                     neighbours: int = DEPTH_NEIGHBOURS) -> np.ndarray:
    """The depth (m) of each pixel's maximum along z, NaN where there is no object to speak of.

    ``image`` is a max-normalised volume ``[z, y, x]``. A pixel keeps its depth where its maximum
    is at least ``threshold`` of the peak and at least ``neighbours`` of its 8 neighbours pass
    too: noise around an object (defocused light, near-wall clutter) and isolated bright pixels
    are left without a depth.
    """
    peak = image.max(axis=0)
    shown = peak >= threshold * max(float(peak.max()), np.finfo(np.float64).tiny)
    padded = np.pad(shown, 1).astype(np.int8)
    ny, nx = shown.shape
    around = sum(padded[1 + dy:1 + dy + ny, 1 + dx:1 + dx + nx]
                 for dy in (-1, 0, 1) for dx in (-1, 0, 1) if dy or dx)
    shown &= around >= neighbours
    return np.where(shown, np.asarray(z, dtype=np.float64)[np.argmax(image, axis=0)], np.nan)


def show_volume(volume: np.ndarray, x: np.ndarray, y: np.ndarray, z: np.ndarray,
                path: str | os.PathLike, plane: int | None = None, title: str = "") -> int:
    """Write a PNG of the maximum projection along z, one plane (default: the brightest) and the
    depth of the maximum per pixel (:func:`depth_of_maximum`: only where the maximum is at least
    DEPTH_THRESHOLD of the peak, without isolated pixels; grey elsewhere; colours span the
    volume's depths); return the plane index shown."""
    import matplotlib

    plt = _pyplot()
    plane = brightest_plane(volume) if plane is None else plane
    image = normalised(volume)
    box = extent(x, y)
    z = np.asarray(z, dtype=np.float64)
    depth_colours = matplotlib.colormaps["turbo"].with_extremes(bad=NO_DEPTH)
    figure, axes = plt.subplots(1, 3, figsize=(13, 4.4), layout="constrained")
    views = [(image.max(axis=0), "max over z", "viridis", "|Φ| / max", (None, None)),
             (image[plane], f"plane z = {z[plane]:.3f} m", "viridis", "|Φ| / max", (None, None)),
             (depth_of_maximum(image, z), f"depth of max (≥ {DEPTH_THRESHOLD:g} peak)",
              depth_colours, "z (m)", (z[0], z[-1]) if z[-1] > z[0] else (z[0] - 0.5, z[0] + 0.5))]
    for ax, (data, name, cmap, label, (low, high)) in zip(axes, views):
        shown = ax.imshow(data, origin="lower", extent=box, cmap=cmap, aspect="equal",
                          vmin=low, vmax=high, interpolation="nearest")
        ax.set_title(name, fontsize=11)
        ax.set(xlabel="x (m)", ylabel="y (m)")
        figure.colorbar(shown, ax=ax, label=label, shrink=0.85)
    if title:
        figure.suptitle(title)
    save_atomically(figure, path)
    plt.close(figure)
    return plane


def lens_grid(rows: list[dict], x: np.ndarray, y: np.ndarray, z: np.ndarray,
              path: str | os.PathLike, plane: int) -> None:
    """Write the lens comparison figure: one row per lens, its focus plane and its maximum
    projection side by side, titled with bank memory and RMSE against RSD.

    ``rows``: dicts with ``label``, ``volume``, ``memory`` (text) and ``rmse`` (float).
    """
    plt = _pyplot()
    box = extent(x, y)
    figure, axes = plt.subplots(len(rows), 2, figsize=(7.4, 3.3 * len(rows)),
                                constrained_layout=True, squeeze=False)
    for (left, right), row in zip(axes, rows):
        volume = row["volume"]
        caption = f"{row['label']} — {row['memory']}, RMSE {row['rmse']:.4f}"
        for ax, data, view in ((left, normalised(volume[plane]),
                                f"plane z = {z[plane]:.2f} m (its own max)"),
                               (right, normalised(volume.max(axis=0)), "max projection along z")):
            ax.imshow(data, origin="lower", extent=box, cmap="inferno", vmin=0, vmax=1)
            ax.set(title=f"{caption}\n{view}", xlabel="x (m)", ylabel="y (m)")
            ax.title.set_fontsize(9)
    save_atomically(figure, path)
    plt.close(figure)
