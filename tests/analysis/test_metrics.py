"""The comparisons the benchmark reports: each test names the property and fails without it."""

import numpy as np
import pytest

from zpnlos_cl.analysis import metrics


def square_mask(n=16, lo=4, hi=10):
    mask = np.zeros((n, n), bool)
    mask[lo:hi, lo:hi] = True
    return mask


def test_an_image_bright_exactly_on_the_silhouette_correlates_one():
    mask = square_mask()
    assert metrics.silhouette_correlation(3.5 * mask, mask) == pytest.approx(1.0, abs=1e-12)


def test_the_inverted_image_correlates_minus_one():
    mask = square_mask()
    assert metrics.silhouette_correlation(1.0 - mask, mask) == pytest.approx(-1.0, abs=1e-12)


def test_a_partly_overlapping_image_correlates_by_pearsons_formula():
    mask = np.zeros((8, 8), bool)
    mask[0:4] = True                     # rows 0..3: p = 1/2
    image = np.zeros((8, 8))
    image[1:5] = 1.0                     # rows 1..4: q = 1/2, both on rows 1..3 (3/8)
    # r = (P(both) − p q) / sqrt(p (1 − p) q (1 − q)) = (3/8 − 1/4) / (1/4) = 0.5
    assert metrics.silhouette_correlation(image, mask) == pytest.approx(0.5, abs=1e-12)


def test_correlation_is_undefined_for_an_empty_or_full_silhouette_or_a_flat_image():
    mask = square_mask()
    assert metrics.silhouette_correlation(np.ones((16, 16)), mask) is None
    assert metrics.silhouette_correlation(mask * 1.0, np.zeros((16, 16), bool)) is None
    assert metrics.silhouette_correlation(mask * 1.0, np.ones((16, 16), bool)) is None


def test_silhouette_keeps_the_pixels_within_the_tolerance_of_the_depth_and_never_nan():
    depth_map = np.array([[1.0, 1.05, 1.2], [np.nan, 0.96, 0.5]])
    got = metrics.silhouette(depth_map, 1.0, tolerance=0.06)
    assert got.tolist() == [[True, True, False], [False, True, False]]
    assert not metrics.silhouette(depth_map, 1.0, tolerance=0.01)[0, 1]


def test_point_artifact_is_the_brightest_far_voxel_over_the_peak():
    x = np.linspace(-1, 1, 21)          # 0.1 m spacing
    y = np.linspace(-1, 1, 21)
    image = np.zeros((21, 21))
    image[10, 12] = 8.0                  # the peak at (0.2, 0.0)
    image[10, 13] = 7.0                  # a side lobe 0.1 m away: inside 5 λ = 0.5 m
    image[3, 3] = 2.0                    # an artifact at (−0.7, −0.7), far
    artifact, error = metrics.point_artifact(image, x, y, (0.2, 0.0), wavelength=0.1)
    assert artifact == pytest.approx(2.0 / 8.0)
    assert error == pytest.approx(0.0, abs=1e-12)
    # the peak away from the point: the error is the distance in metres
    _, error = metrics.point_artifact(image, x, y, (0.0, 0.0), wavelength=0.01)
    assert error == pytest.approx(0.2)


def test_point_artifact_of_an_empty_plane_is_undefined_and_a_clean_one_zero():
    x = y = np.linspace(-1, 1, 11)
    assert metrics.point_artifact(np.zeros((11, 11)), x, y, (0, 0), 0.1) == (None, None)
    image = np.zeros((11, 11))
    image[5, 5] = 1.0
    assert metrics.point_artifact(image, x, y, (0, 0), 0.1)[0] == 0.0
    assert metrics.point_artifact(image, x, y, (0, 0), 1.0)[0] == 0.0   # nothing far: 0


def test_raw_rmse_keeps_the_gain_that_the_normalised_rmse_removes():
    rng = np.random.default_rng(1)
    reference = rng.random((4, 8, 8)) + 0.1
    assert metrics.rmse(3 * reference, reference) == pytest.approx(0.0, abs=1e-12)
    assert metrics.raw_rmse(3 * reference, reference) == pytest.approx(
        2 * np.sqrt(np.mean(reference ** 2)))
    assert metrics.raw_rmse(reference + 0.5, reference) == pytest.approx(0.5)


def test_max_relative_difference_is_the_largest_error_over_the_reference_peak():
    reference = np.array([[0.0, 2.0], [4.0, 1.0]])
    other = reference + np.array([[0.0, 0.0], [0.0, 1e-3]])
    assert metrics.max_relative_difference(other, reference) == pytest.approx(1e-3 / 4.0)
    assert metrics.max_relative_difference(reference, reference) == 0.0
    assert metrics.max_relative_difference(np.zeros(3), np.zeros(3)) == 0.0
    assert metrics.max_relative_difference(np.ones(3), np.zeros(3)) == float("inf")
    with pytest.raises(ValueError):
        metrics.max_relative_difference(np.zeros(3), np.zeros(4))
