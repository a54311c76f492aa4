"""Specification of the lenses (zpnlos_cl.physics.lenses, kernels_cl/lens_values.cl)."""

import numpy as np
import pytest

from zpnlos_cl import Lens, OptionError, matched_window
from zpnlos_cl.physics.geometry import PlaneGeometry
from zpnlos_cl.physics.lenses import (code_values, kernel_plane, lens_codes, lens_values,
                                      zone_number)

GEOMETRY = PlaneGeometry((16, 16), (1 / 32, 1 / 32), (32, 32))
LAM = 4 / 32


def test_zone_number_is_eq1_without_cancellation():
    r2 = np.array([0.0, 1e-6, 0.01, 0.5])
    zone, distance = zone_number(r2, 0.7, 0.1)
    direct = (2 / 0.1) * (np.sqrt(r2 + 0.49) - 0.7)
    np.testing.assert_allclose(zone, direct, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(distance, np.sqrt(r2 + 0.49))


def test_rsd_is_eq7_up_to_the_plane_carrier():
    z = 0.4
    kernel = kernel_plane(Lens("rsd"), GEOMETRY, z, LAM)
    oy, ox = np.meshgrid(GEOMETRY.offsets(0) / 32, GEOMETRY.offsets(1) / 32, indexing="ij")
    distance = np.sqrt(ox ** 2 + oy ** 2 + z ** 2)
    eq7 = np.exp(2j * np.pi * distance / LAM) / distance
    np.testing.assert_allclose(kernel * np.exp(2j * np.pi * z / LAM), eq7, rtol=1e-6)


@pytest.mark.parametrize("name, allowed", [("fzp", {0, 1}), ("bzp", {-1, 1})])
def test_binary_zone_plates_take_two_values_with_rings_from_floor_m(name, allowed):
    kernel = kernel_plane(Lens(name), GEOMETRY, 0.3, LAM).real
    assert set(np.unique(kernel).tolist()) == allowed
    # M = 0 at the centre, floor(0) mod 2 = 0: FZP 0, bZP -1
    assert kernel[GEOMETRY.centre] == (0 if name == "fzp" else -1)


def test_szp_is_the_real_part_of_the_phase_only_rsd():
    z = 0.3
    szp = kernel_plane(Lens("szp"), GEOMETRY, z, LAM)
    rsd = kernel_plane(Lens("rsd"), GEOMETRY, z, LAM)
    distance = 1 / np.abs(rsd)
    np.testing.assert_allclose(szp, (rsd * distance).real, atol=1e-9)


def test_one_bit_phase_zone_plate_equals_minus_bzp():
    pzp = kernel_plane(Lens("pzp", bits=1), GEOMETRY, 0.35, LAM)
    bzp = kernel_plane(Lens("bzp"), GEOMETRY, 0.35, LAM)
    np.testing.assert_allclose(pzp, -bzp, atol=1e-12)


def test_phase_zone_plate_tends_to_phase_only_rsd_as_bits_grow():
    rsd = kernel_plane(Lens("rsd"), GEOMETRY, 0.35, LAM)
    phase_only = rsd / np.abs(rsd)
    errors = [np.abs(kernel_plane(Lens("pzp", bits=b), GEOMETRY, 0.35, LAM) - phase_only).max()
              for b in range(1, 9)]
    assert all(later < earlier for earlier, later in zip(errors, errors[1:]))
    assert errors[-1] < 2 * np.pi / 2 ** 8 + 1e-9


def test_code_values_invert_codes():
    lens = Lens("pzp", bits=3)
    values = code_values(lens, np.arange(8, dtype=np.uint8))
    np.testing.assert_allclose(np.angle(values) % (2 * np.pi), 2 * np.pi * np.arange(8) / 8,
                               atol=1e-12)
    zone = np.array([0.0, 0.26, 0.5, 1.99])
    np.testing.assert_array_equal(lens_codes(lens, zone), [0, 1, 2, 7])


def test_matched_window_matches_the_int8_bzp_bank():
    assert matched_window((511, 511)) == 179
    assert matched_window((511, 511), bytes_per_value=16) == 127  # the paper's complex128 K ~ 128


@pytest.mark.parametrize("kwargs, message", [
    (dict(name="lens9"), "unknown lens"), (dict(name="pzp", bits=0), "bits must be 1 to 8"),
    (dict(name="pzp", bits=9), "bits must be 1 to 8"),
    (dict(name="trimmed", window=10), "odd number"),
    (dict(name="rsd", bits=3), "bits apply to the phase zone plate 'pzp' only"),
    (dict(name="bzp", window=11), "window applies to the 'trimmed' lens only"),
    (dict(name="szp", packed=False), "packing applies to the quantised lenses")])
def test_bad_lens_options_name_the_problem(kwargs, message):
    with pytest.raises(OptionError, match=message):
        Lens(**kwargs)


def test_lens_values_have_no_nan_at_the_wall():
    values = lens_values(Lens("rsd"), np.zeros((1, 1)), np.zeros((1, 1)), 0.0, LAM)
    assert np.all(np.isfinite(values))


def test_options_default_only_where_a_lens_takes_them():
    assert Lens("pzp").bits == 2 and Lens("rsd").bits is None
    assert Lens("bzp").packed is True and Lens("rsd").packed is None
    assert Lens("pzp", bits=3).label == "3-bit PZP"


@pytest.mark.parametrize("z, wavelength", [(0.4, 0.05), (0.1, 4 / 32), (1.0, 0.02)])
@pytest.mark.parametrize("name", ["fzp", "bzp"])
def test_zone_plate_rings_change_exactly_where_the_path_grows_by_half_wavelengths(name, z,
                                                                                  wavelength):
    """Ring n ends at the radius r_n where sqrt(r² + z²) − z = nλ/2, i.e.
    r_n = sqrt((z + nλ/2)² − z²), computed here in float64 from that formula: along a radial line
    the lens value flips between just inside and just outside every r_n (± 1e-4 of the ring
    width) and holds still across each ring; the centre ring is FZP 0, bZP −1."""
    n = np.arange(1, 16)
    edges = np.sqrt((z + n * wavelength / 2) ** 2 - z ** 2)
    widths = np.diff(np.concatenate([[0.0], edges]))
    epsilon = 1e-4 * np.minimum(widths, np.append(widths[1:], widths[-1]))
    angle = np.radians(37.0)  # an oblique line: both offsets matter

    def along(radii):
        radii = np.asarray(radii, dtype=np.float64)
        return lens_values(Lens(name), radii * np.sin(angle), radii * np.cos(angle), z,
                           wavelength).real

    inside, outside = along(edges - epsilon), along(edges + epsilon)
    low, high = (0, 1) if name == "fzp" else (-1, 1)
    assert set(inside) | set(outside) == {low, high}
    assert np.all(inside != outside), n[inside == outside]  # a flip at every boundary
    # within each ring (from the centre to r_1, r_1 to r_2, ...) the value is constant
    starts = np.concatenate([[0.0], edges[:-1]])
    inner = starts[:, None] + (edges - starts)[:, None] * np.linspace(0.01, 0.99, 25)[None]
    values = along(inner)
    assert np.all(values == values[:, :1])
    assert values[0, 0] == low  # ring 0 (M < 1): floor(M) mod 2 = 0
    np.testing.assert_array_equal(values[:, 0], np.where(n % 2 == 1, low, high))
    np.testing.assert_array_equal(values[:, 0], inside)
