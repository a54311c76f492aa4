"""Capture files laid out the way the upstream code writes or reads them, from an H [t, y, x] on
increasing wall axes x and y (the test's own frame, y up, x to the right). Each function says
which upstream file its layout follows; the readers must give back the H, axes and laser."""

import numpy as np

C = 299_792_458.0


def liu_rect_data(H):
    """Liu et al. 2020, as the release draws it (``[M, N, T] = size(rect_data)``; its
    ``main_focusing.m`` shows ``imagesc`` of ``fliplr`` of each focused plane: the first axis runs
    top to bottom, the second right to left): rect_data[i, j, k] = H[k, M − 1 − i, N − 1 − j],
    the first axis along −y (M = ny points), the second along −x (N = nx)."""
    return np.ascontiguousarray(np.asarray(H)[:, ::-1, ::-1].transpose(1, 2, 0))


def liu_axes(nx, ny, spacing):
    """The grid a rect_data of nx × ny wall points stands for: centred pixel centres,
    increasing (the test's own frame)."""
    return (np.arange(nx) - (nx - 1) / 2) * spacing, (np.arange(ny) - (ny - 1) / 2) * spacing


def liu_spad_index(x, y, laser):
    """The 1-based MATLAB (i, j) of the laser point in rect_data's axis order: i counts rows
    from +y down, j columns from +x to the left (``liu_rect_data``)."""
    iy = int(np.argmin(abs(y - laser[1])))
    ix = int(np.argmin(abs(x - laser[0])))
    assert abs(x[ix] - laser[0]) < 1e-9 and abs(y[iy] - laser[1]) < 1e-9
    return np.array([[len(y) - iy, len(x) - ix]], float)


def lct_rect_data(H):
    """The light-cone transform release (``cnlos_reconstruction.m``: front view of
    ``permute(rect_data, [3 2 1])`` with the first axis reversed): rect_data[i, j, k] =
    H[k, N − 1 − j, N − 1 − i], the first axis from +x to −x, the second from +y to −y."""
    return np.ascontiguousarray(np.asarray(H)[:, ::-1, ::-1].transpose(2, 1, 0))


def lct_axis(width, n):
    """The release's scan points along either axis, increasing: −width … +width."""
    return np.linspace(-width, width, n)


def fk_meas(H, shifts=None, extra=0):
    """The f-k release (``meas(ii, jj, :)``, ``% y, x, t``; front view rows top to bottom):
    meas[ii, jj] = H[:, ny − 1 − ii, jj], raw: each histogram delayed by ``shifts`` [ii, jj]
    bins (the light's time of flight to the wall), ``extra`` bins appended."""
    H = np.asarray(H)
    nt, ny, nx = H.shape
    shifts = np.zeros((ny, nx), int) if shifts is None else np.asarray(shifts)
    meas = np.zeros((ny, nx, nt + int(shifts.max()) + extra), np.float32)
    for ii in range(ny):
        for jj in range(nx):
            s = shifts[ii, jj]
            meas[ii, jj, s:s + nt] = H[:, ny - 1 - ii, jj]
    return meas


def fk_tofgrid(shifts, bin_m, rng=None):
    """A tof.mat tofgrid (picoseconds to each scan point) whose floor(tof / bin) is ``shifts``."""
    rng = np.random.default_rng(0) if rng is None else rng
    bin_ps = bin_m / C * 1e12
    return (np.asarray(shifts) + rng.uniform(0.05, 0.95, size=np.shape(shifts))) * bin_ps


def fk_axes(wall, nx, ny):
    """The f-k release's scan points, increasing: nx from −wall/2 to +wall/2, spacing
    wall/(nx − 1), ny rows at the same spacing."""
    step = wall / (nx - 1)
    return (np.arange(nx) - (nx - 1) / 2) * step, (np.arange(ny) - (ny - 1) / 2) * step
