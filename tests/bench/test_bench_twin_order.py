"""Specification of bench/twin_order's measures: the bowl a real lens's conjugate order puts an
object's light on, and the ghost and agreement it is measured by against RSD."""

import numpy as np
import pytest

from bench.twin_order.run import DARK, bowl_depth, ghost, markdown, ncc, projection


@pytest.mark.parametrize("distance,offset", [(0.63, 0.0), (0.63, 0.55), (1.2, 0.3), (0.4, 0.1)])
def test_the_bowl_depth_solves_the_conjugate_orders_path(distance, offset):
    """2z − √(ρ² + z²) = d, at the object's own depth on its axis and deeper off it."""
    z = bowl_depth(distance, offset)
    assert 2 * z - np.hypot(offset, z) == pytest.approx(distance, abs=1e-12)
    assert z >= distance - 1e-12 and (offset > 0) == (z > distance + 1e-12)


def test_the_ghost_is_the_brightest_light_where_the_reference_is_dark():
    reference = np.zeros((8, 8))
    reference[2, 3] = 1.0  # the object
    front = reference.copy()
    front[6, 7] = 0.6  # a ghost where RSD sees nothing
    front[2, 4] = 0.9  # bright, but beside the object: not dark there in the reference
    reference[2, 4] = DARK
    assert ghost(front, reference) == (0.6, (6, 7))
    assert ghost(reference, reference)[0] == 0.0


def test_the_agreement_is_the_correlation_of_max_projections():
    rng = np.random.default_rng(0)
    volume = rng.random((5, 6, 7))
    front = projection(volume)
    assert front.max() == 1.0 and front.shape == (6, 7)
    assert ncc(front, front) == pytest.approx(1.0)
    assert ncc(front, 2 * front + 1) == pytest.approx(1.0)  # gain and offset do not count
    assert ncc(front, -front) == pytest.approx(-1.0)


def test_the_report_has_a_row_per_scene_and_the_control():
    one = {"ncc": 0.8, "ghost": 0.6, "ghost_at": {"x_m": 0.3, "y_m": 0.3, "z_m": 0.75},
           "bowl_depth_m": 0.82, "offset_m": 0.5}
    record = {"scenes": [{"scene": "data_s_u", "lenses": {"RSD": one, "bZP": one}}],
              "control": [{"confocal": True, "lenses": {"bZP": {"ncc": 0.98, "ghost": 0.25}}}]}
    text = markdown(record)
    assert "| data_s_u | 0.80 | 0.60 (0.75, 0.82 m) |" in text
    assert "confocal: bZP NCC 0.98 ghost 0.25" in text
