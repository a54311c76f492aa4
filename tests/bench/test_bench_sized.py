"""The sized-model benchmark's accuracy measure: a native volume is read at a sized model's
voxels exactly where they are shared and bilinearly between."""

from types import SimpleNamespace

import numpy as np
import pytest

from bench.sized.run import on_lattice, plane_rmse


def reference():
    x = np.linspace(-1.0, 1.0, 9)
    y = np.linspace(-0.5, 0.5, 5)
    volume = (x[None, None, :] * 2.0 + y[None, :, None] * 3.0 + 10.0) * np.ones((2, 1, 1))
    return SimpleNamespace(volume=volume.astype(np.float32), x=x, y=y, z=np.array([0.5, 1.0]))


def test_shared_voxels_are_read_exactly_and_others_bilinearly():
    ref = reference()
    shared = on_lattice(ref, ref.x[::2], ref.y[::2], 1)
    np.testing.assert_allclose(shared, ref.volume[1][::2, ::2], rtol=1e-6)
    between = on_lattice(ref, np.array([0.125]), np.array([0.125]), 0)
    np.testing.assert_allclose(between, [[0.125 * 2 + 0.125 * 3 + 10]], rtol=1e-6)


def own_max_rmse(a: np.ndarray, b: np.ndarray) -> float:
    """The RMSE of two planes each divided by its own maximum, written out here."""
    a, b = a / a.max(), b / b.max()
    return float(np.sqrt(np.mean((a - b) ** 2)))


def test_the_focus_error_is_the_rmse_of_the_planes_each_over_its_own_maximum():
    """Against the metric written out in the test: one voxel of the 1 m plane tripled shows in
    the 1 m plane's error (its value computed here), not in the 0.5 m plane's; on a sized
    lattice (every other voxel) the error is of the shared voxels."""
    ref = reference()
    changed = SimpleNamespace(**vars(ref))
    changed.volume = ref.volume.copy()
    changed.volume[1, 2, 4] *= 3
    expected = own_max_rmse(changed.volume[1].astype(np.float64), ref.volume[1])
    assert expected > 0
    assert plane_rmse(changed, ref, 1.0) == pytest.approx(expected, rel=1e-6)
    assert plane_rmse(changed, ref, 0.55) == 0.0  # the nearest plane, 0.5 m, is untouched
    assert plane_rmse(ref, ref, 1.0) == 0.0
    sized = SimpleNamespace(volume=changed.volume[:, ::2, ::2], x=ref.x[::2], y=ref.y[::2],
                            z=ref.z)
    assert plane_rmse(sized, ref, 1.0) == pytest.approx(
        own_max_rmse(sized.volume[1].astype(np.float64), ref.volume[1][::2, ::2]), rel=1e-6)


def test_the_experiment_sees_that_reconstruct_takes_sized_frequencies():
    """reconstruct() takes its options as keywords: the experiment must still find
    ``frequencies`` among them, or its "window bins" default row silently runs sized ones."""
    from bench.sized.run import has_sized_frequencies

    assert has_sized_frequencies()
