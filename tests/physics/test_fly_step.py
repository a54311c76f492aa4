"""Specification of the ``fly`` kernel stepped from frequency to frequency
(:mod:`zpnlos_cl.physics.pulse_sum`): RSD and trimmed RSD over an evenly spaced band only, and
equal to the direct kernel to the float32 precision the direct evaluation has."""

import numpy as np
import pytest

from zpnlos_cl.physics.pulse_sum import (
    ANCHOR_FREQUENCIES,
    fly_step,
    is_anchor,
    rsd_kernel_float32,
    stepped_rsd_kernels,
)

# the light-cone-transform release's 64 x 64 wall: 11.1 mm samples, kernel of 127 x 127 offsets;
# a band of kernel frequencies (2f) around a 0.089 m wavelength, over several anchor spans
OFFSETS = np.arange(-63, 64) * 0.01111
BAND = np.linspace(0.4, 1.6, 5 * ANCHOR_FREQUENCIES + 3) * 2 / 0.0889


def direct_float64(dy, dx, z: float, k: float) -> np.ndarray:
    """e^{2πi k (R − z)} / R in double precision."""
    distance = np.sqrt(dy * dy + dx * dx + z * z)
    return np.exp(2j * np.pi * k * (distance - z)) / distance


@pytest.mark.parametrize("z", [0.072, 0.6, 1.228])
def test_stepped_kernel_equals_the_direct_one_to_float32_precision(z):
    dy, dx = np.meshgrid(OFFSETS, OFFSETS, indexing="ij")
    stepped = stepped_rsd_kernels(dy, dx, z, BAND)
    exact = np.stack([direct_float64(dy, dx, z, k) for k in BAND])
    direct = np.stack([rsd_kernel_float32(dy, dx, z, k) for k in BAND])
    scale = np.abs(exact).max()
    direct_error = np.abs(direct - exact).max() / scale
    assert direct_error < 3e-5  # the float32 phase of a kernel some 30 zones wide
    assert np.abs(stepped - exact).max() / scale <= 1.5 * direct_error
    assert np.abs(stepped - direct).max() / scale <= 2 * direct_error
    anchors = [j for j in range(len(BAND)) if is_anchor(j)]
    assert anchors == list(range(0, len(BAND), ANCHOR_FREQUENCIES))
    np.testing.assert_array_equal(stepped[anchors], direct[anchors])


def test_only_phase_lenses_over_an_even_band_are_stepped():
    assert fly_step("rsd", BAND) == pytest.approx(BAND[1] - BAND[0])
    assert fly_step("trimmed", BAND) == pytest.approx(BAND[1] - BAND[0])
    for lens in ("bzp", "pzp", "fzp", "szp"):  # codes from the float32 zone number; cos πM
        assert fly_step(lens, BAND) is None
    assert fly_step("rsd", BAND[:1]) is None  # one frequency: nothing to step
    uneven = BAND.copy()
    uneven[3] += 0.1 * (BAND[1] - BAND[0])
    assert fly_step("rsd", uneven) is None
    with pytest.raises(ValueError, match="evenly spaced"):
        stepped_rsd_kernels(OFFSETS, OFFSETS, 0.5, uneven)
