"""Shared asserts of the readers' tests (``tests/io/``), as fixtures."""

from __future__ import annotations

import numpy as np
import pytest


def capture_holds(capture, H, x, y, laser=None, *, delta_t=None, t_start=0.0, exact=False,
                  atol=1e-9):
    """The capture holds H (followed by zero bins, where the file has more; ``exact``: the very
    values, else within 1e-5), the wall axes and the laser point (None: confocal) within ``atol``
    metres, its first bin's path ``t_start`` (m; None: not checked) and, where given, its bin width
    ``delta_t``."""
    H = np.asarray(H)
    H = np.pad(H, [(0, capture.n_bins - len(H))] + [(0, 0)] * (H.ndim - 1))
    if exact:
        assert np.array_equal(np.asarray(capture.H), H)
    else:
        np.testing.assert_allclose(np.asarray(capture.H), H, atol=1e-5)
    np.testing.assert_allclose(capture.sensor_x, x, atol=atol)
    np.testing.assert_allclose(capture.sensor_y, y, atol=atol)
    if laser is None:
        assert capture.confocal and capture.laser is None
    else:
        np.testing.assert_allclose(capture.laser, laser, atol=atol)
    if delta_t is not None:
        assert capture.delta_t == pytest.approx(delta_t, rel=1e-9)
    if t_start is not None:
        assert capture.t_start == pytest.approx(t_start, abs=1e-9)


@pytest.fixture
def assert_capture():
    """:func:`capture_holds`: what a capture read from a file must hold."""
    return capture_holds
