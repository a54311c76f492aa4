"""The float32 light-cone-transform port is the release's algorithm: its resampling operator is
the release's sparse one folded as the release folds it, and it focuses a confocal point where
the point is."""

import numpy as np
import pytest

from bench.peers.lct_numpy import lct, lct_depths, resampling_operator
from zpnlos_cl import point_capture


def release_mtx(M):
    """The release's ``resamplingOperator`` written out as its MATLAB does it: M² rows, then
    rows averaged in pairs log2(M) times."""
    x = np.arange(1, M * M + 1)
    mtx = np.zeros((M * M, M))
    mtx[x - 1, np.ceil(np.sqrt(x)).astype(int) - 1] = 1 / np.sqrt(x)
    for _ in range(int(round(np.log2(M)))):
        mtx = 0.5 * (mtx[0::2] + mtx[1::2])
    return mtx


@pytest.mark.parametrize("M", [8, 32])
def test_the_resampling_is_the_releases_operator(M):
    assert np.allclose(resampling_operator(M), release_mtx(M), rtol=1e-12, atol=0)


def test_the_resampling_refuses_a_bin_count_the_release_cannot_fold():
    with pytest.raises(ValueError, match="power-of-two"):
        resampling_operator(48)


def test_the_lct_port_focuses_a_confocal_point_where_it_is():
    capture = point_capture([(0.1, -0.05, 0.4)], wall_points=16, wall_size=1.0, confocal=True,
                            n_bins=128, t_start=0.0)
    volume = lct(np.asarray(capture.H), 1.0, capture.delta_t)
    assert volume.dtype == np.float32 and volume.shape == capture.H.shape
    k, iy, ix = np.unravel_index(np.argmax(volume), volume.shape)
    spacing = capture.sensor_x[1] - capture.sensor_x[0]
    assert abs(lct_depths(len(volume), capture.delta_t)[k] - 0.4) <= 2 * capture.delta_t
    assert abs(capture.sensor_x[ix] - 0.1) <= spacing
    assert abs(capture.sensor_y[iy] + 0.05) <= spacing
