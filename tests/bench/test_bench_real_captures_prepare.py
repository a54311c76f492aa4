"""Each release's preparation puts a wall point where that release draws it: one bright wall
point in a small file of each format lands on the wall point (x, y) of our frame that the
authors' drawing code shows."""

import numpy as np
import pytest
from scipy.io import savemat

from bench.real_captures.prepare import lct_release, wu, xiao


def bright(shape, a, b):
    data = np.zeros(shape)
    data[a, b, shape[2] // 2] = 1.0
    return data


def where(p):
    """(x, y) of the brightest wall point of a Prepared."""
    _, row, column = np.unravel_index(np.argmax(p.H), p.H.shape)
    return p.x[column], p.y[row]


def test_lct_first_wall_point_is_top_right(tmp_path):
    savemat(tmp_path / "c.mat", {"rect_data": bright((8, 8, 2048), 0, 0), "width": 0.4})
    p = lct_release(tmp_path / "c.mat", 350)
    assert where(p) == pytest.approx((0.4, 0.4))
    assert p.H.shape == (512, 8, 8) and p.delta_t == pytest.approx(16e-12 * 299792458)


def test_wu_first_axis_runs_right_to_left_and_second_upwards(tmp_path):
    savemat(tmp_path / "w.mat", {"sig_in": bright((8, 8, 64), 0, 7), "width": 0.425,
                                 "timeRes": 32e-12})
    assert where(wu(tmp_path / "w.mat", (0.5, 1.0))) == pytest.approx((0.425, 0.425))


def test_xiao_first_axis_runs_upwards_and_second_left_to_right(tmp_path):
    savemat(tmp_path / "x.mat", {"sig": bright((8, 8, 64), 7, 0)})
    assert where(xiao(tmp_path / "x.mat")) == pytest.approx((-0.41, 0.41))
