"""The sized-model benchmark's accuracy measure: a native volume is read at a sized model's
voxels exactly where they are shared and bilinearly between."""

from types import SimpleNamespace

import numpy as np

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


def test_a_volume_against_itself_has_no_error_and_a_changed_one_has_some():
    ref = reference()
    assert plane_rmse(ref, ref, 1.0) == 0.0
    changed = SimpleNamespace(**vars(ref))
    changed.volume = ref.volume.copy()
    changed.volume[1, 2, 4] *= 3
    assert plane_rmse(changed, ref, 1.0) > 0.01


def test_the_experiment_sees_that_reconstruct_takes_sized_frequencies():
    """reconstruct() takes its options as keywords: the experiment must still find
    ``frequencies`` among them, or its "window bins" default row silently runs sized ones."""
    from bench.sized.run import has_sized_frequencies

    assert has_sized_frequencies()
