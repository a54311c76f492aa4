"""Files laid out the way the measured-capture releases of Wu et al. 2021 (1.43 km), Xiao et al.
(18 m) and Ahn et al. 2019 (ConvNLOS) store them, from an H [t, y, x] on increasing wall axes x
and y (the test's own frame: x to the right, y up, as the authors' figures draw the wall). Each
function says which upstream code its layout follows (docs/captures.md has the lines); the
readers must give back the H, the axes and the bins."""

import os
from pathlib import Path

import numpy as np

C = 299_792_458.0
# the releases' own files (absent in CI), where bench/real_captures/captures.py finds them
DATA = Path(os.environ.get("ZPNLOS_MEASURED_DIR", Path(__file__).resolve().parents[1] / "build"
                           / "measured"))


def confocal_point_H(x, y, point, n_bins, delta_t, t_start=0.0):
    """H [t, y, x] of one point reflector seen confocally: one count at the bin of the path
    2 |p − x_s| from each wall point (t_k = t_start + k·delta_t)."""
    xs, ys = np.meshgrid(x, y)
    p = np.asarray(point, float)
    path = 2 * np.sqrt((xs - p[0]) ** 2 + (ys - p[1]) ** 2 + p[2] ** 2)
    k = np.rint((path - t_start) / delta_t).astype(int)
    H = np.zeros((n_bins, len(y), len(x)), np.float32)
    iy, ix = np.nonzero((k >= 0) & (k < n_bins))
    H[k[iy, ix], iy, ix] = 1.0
    return H


def wu_axis(width, n):
    """Wu et al.'s scan axis (``tic_x = linspace(-width, width, size(data, 1))``), increasing."""
    return np.linspace(-width, width, n)


def wu_sig_in(H):
    """``sig_in(a, b, t)``: the first axis drawn right to left in the code's 3-D view from the
    wall, the second upwards: sig_in[a, b, k] = H[k, b, N − 1 − a]."""
    return np.ascontiguousarray(np.asarray(H)[:, :, ::-1].transpose(2, 1, 0))


def wu_fields(H, width, time_res_s, pulsewidth_ps=794.45, radius=0.14):
    """A Wu et al. file's variables (H.mat / mannequin.mat): sig_in double, timeRes seconds,
    width metres (half the side), pulsewidth picoseconds, radius metres."""
    return {"sig_in": wu_sig_in(H).astype(np.float64), "timeRes": float(time_res_s),
            "width": float(width), "pulsewidth": float(pulsewidth_ps), "radius": float(radius)}


def xiao_axis(wall, n):
    """Xiao et al.'s scan axis: n points from −wall/2 to +wall/2 (``wall_size / (N − 1)``)."""
    return -wall / 2 + np.arange(n) * wall / (n - 1)


def xiao_sig(H):
    """``sig(a, b, t)``: the code's Experiment18m image has the second axis left to right and
    the first from the bottom up: sig[a, b, k] = H[k, a, b]."""
    return np.ascontiguousarray(np.asarray(H).transpose(1, 2, 0)).astype(np.float64)


def ahn_confocal(H, x, y, *, z_wall, delta, t_start, obj_name="test"):
    """An Ahn et al. ``NLOSDATA`` (confocal, as the release's files): transient (N, N, T) with
    transient[i, j, k] = H[k, j, i] and l row i·N + j (0-based) the wall point
    (x[i], y[j], z_wall); the hidden object towards −z (at the origin, target_dist = z_wall)."""
    xs, ys = np.meshgrid(x, y, indexing="ij")
    l = np.stack([xs, ys, np.full_like(xs, z_wall)], -1).reshape(-1, 3)  # noqa: E741 (their name)
    n_t = len(H)
    return {"NLOSDATA": {
        "obj_name": obj_name, "is_confocal": np.uint8(1),
        "transient": np.ascontiguousarray(np.asarray(H).transpose(2, 1, 0)).astype(np.uint8),
        "l": l, "s": l.copy(), "times": (t_start + delta * np.arange(n_t)).reshape(1, -1),
        "delta": float(delta), "target_dist": float(z_wall)}}


def ahn_5d(Hs, x, y, lasers, *, z_wall, delta, t_start):
    """An Ahn et al. ``NLOSDATA`` of a non-confocal scan: transient (n_l, n_s, T) with
    transient[l, s, :] the histogram of laser row l at sensor row s; s lists the wall points
    x fastest (row r is (x[r % nx], y[r // nx]))."""
    xs, ys = np.meshgrid(x, y)  # [y, x]
    s = np.stack([xs, ys, np.full_like(xs, z_wall)], -1).reshape(-1, 3)
    l = np.array([(lx, ly, z_wall) for lx, ly, *_ in lasers], float)  # noqa: E741 (their name)
    n_t = len(Hs[0])
    transient = np.stack([np.asarray(H).reshape(n_t, -1).T for H in Hs])
    return {"NLOSDATA": {
        "obj_name": "test5d", "is_confocal": np.uint8(0), "transient": transient,
        "l": l, "s": s, "times": (t_start + delta * np.arange(n_t)).reshape(1, -1),
        "delta": float(delta), "target_dist": float(z_wall)}}
