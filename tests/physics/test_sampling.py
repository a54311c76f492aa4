"""Specification of propagation lattices sized to the wavelength (``sampling``): the resampling
is exact for band-limited fields, ``auto`` propagates at λ/2 and matches the native volume,
keeps a point in focus at its position, never picks a lattice on which a quantised lens's
harmonic aliases, and every reconstruction says what it modelled."""

import math
import warnings

import numpy as np
import pytest

from zpnlos_cl import Lens, point_capture, reconstruct, setup
from zpnlos_cl.errors import OptionError
from zpnlos_cl.physics.sampling import resample_field

AUTO_RMSE = 0.02  # of max-normalised volumes at shared voxels (measured 0.005 on 32², 64²)


def quiet_reconstruct(*args, **kwargs):
    kwargs.setdefault("cycles", 0)  # the single frequency these tests specify
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return reconstruct(*args, **kwargs)


@pytest.fixture(scope="module")
def capture():
    return point_capture([(0.1, -0.05, 0.5)], wall_points=64)


@pytest.mark.parametrize("shape", [(16, 24), (32, 32), (40, 20)])
def test_resampling_a_band_limited_field_is_exact(shape):
    """A periodic field of spatial frequencies below both lattices' Nyquist limits is sampled
    exactly on the new lattice (scaled by the cell-area ratio), never by dropping samples."""
    n = (32, 32)
    y, x = (np.arange(k) / k for k in n)
    yn, xn = (np.arange(k) / k for k in shape)

    def field(yy, xx):
        return (np.exp(2j * np.pi * (3 * yy[:, None] - 5 * xx[None, :]))
                + 0.5 * np.exp(2j * np.pi * (-7 * yy[:, None] + 2 * xx[None, :])))

    out = resample_field(field(y, x)[None], shape)[0]
    area = (n[0] * n[1]) / (shape[0] * shape[1])
    np.testing.assert_allclose(out, area * field(yn, xn), atol=1e-12)


def test_device_fields_are_resampled_in_single_precision_as_the_float64_reference_is():
    """complex64 fields (the device's) stay complex64, through scipy's single-precision FFTs,
    and equal the float64 resampling of the same fields to float32 precision."""
    rng = np.random.default_rng(4)
    fields = (rng.standard_normal((3, 40, 36)) + 1j * rng.standard_normal((3, 40, 36))
              ).astype(np.complex64)
    single = resample_field(fields, (27, 25))
    double = resample_field(fields.astype(np.complex128), (27, 25))
    assert single.dtype == np.complex64 and double.dtype == np.complex128
    assert np.abs(single - double).max() <= 1e-5 * np.abs(double).max()


def test_resampling_low_passes_what_the_coarse_lattice_cannot_hold():
    """A component above the coarse Nyquist limit is removed, not aliased onto a lower one."""
    x = np.arange(32) / 32
    fine = np.exp(2j * np.pi * 12 * x)[None, :] * np.ones((1, 1))  # 12 cycles: > 16/2
    coarse = resample_field(fine[None], (1, 16))[0]
    assert np.abs(coarse).max() < 1e-12


@pytest.mark.parametrize("backend", ["numpy", "opencl"])
def test_auto_sampling_of_rsd_matches_native_at_shared_voxels(capture, backend):
    native = quiet_reconstruct(capture, "rsd", backend=backend, planes=12, sampling="native")
    auto = quiet_reconstruct(capture, "rsd", backend=backend, planes=12, sampling="auto")
    assert auto.sampling == "auto"
    assert auto.spacing == pytest.approx((2 * capture.spacing[0], 2 * capture.spacing[1]))
    assert auto.volume.shape == (12, 32, 32) and auto.fft_shape == (64, 64)
    np.testing.assert_allclose(auto.x, native.x[::2], atol=1e-12)
    shared = native.volume[:, ::2, ::2] / native.volume.max()
    error = np.sqrt(np.mean((auto.volume / auto.volume.max() - shared) ** 2))
    assert error <= AUTO_RMSE
    # the volume keeps its scale: the coarser sum is weighted by the cell area
    assert auto.volume.max() == pytest.approx(native.volume.max(), rel=0.05)


def test_auto_sampling_opencl_equals_numpy(capture):
    a = quiet_reconstruct(capture, "rsd", backend="numpy", planes=6, sampling="auto", cycles=4)
    b = quiet_reconstruct(capture, "rsd", backend="opencl", planes=6, sampling="auto", cycles=4)
    assert b.field_shape == a.field_shape and b.field_shape != capture.shape
    assert np.abs(a.volume - b.volume).max() <= 1e-4 * a.volume.max()


@pytest.mark.parametrize("lens", ["rsd", "szp"])
def test_a_point_reflector_focuses_at_its_position_on_the_auto_lattice(lens):
    point = (0.1, -0.05, 0.5)
    capture = point_capture([point], wall_points=64)
    depths = np.linspace(0.3, 0.7, 21)
    recon = quiet_reconstruct(capture, lens, depths=depths, sampling="auto", cycles=4)
    assert recon.spacing[1] > capture.spacing[1]
    z, y, x = np.unravel_index(np.argmax(recon.volume), recon.volume.shape)
    assert abs(recon.x[x] - point[0]) <= recon.spacing[1]
    assert abs(recon.y[y] - point[1]) <= recon.spacing[0]
    assert abs(recon.z[z] - point[2]) <= depths[1] - depths[0]


QUANTISED = [Lens("bzp"), Lens("fzp"), Lens("pzp", bits=1), Lens("pzp", bits=2),
             Lens("pzp", bits=3), Lens("pzp", bits=4)]
# the order of each quantised lens's first spurious harmonic, written out: the square wave of bZP
# and FZP has odd harmonics (3 first); a b-bit phase zone plate's are n = 1 + k·2^b, the lowest
# besides the twin image −1 of b = 1 being 3 for b = 1, 2 and 2^b − 1 above
FIRST_HARMONIC = {"bZP": 3, "FZP": 3, "1-bit PZP": 3, "2-bit PZP": 3, "3-bit PZP": 7,
                  "4-bit PZP": 15}


def largest_sine_of_the_geometry(capture, z_min):
    """sinθ of the steepest ray between a wall sample and a voxel, from the geometry alone: the
    voxels of a whole-wall volume sit on the wall's lattice, so the longest lateral offset is
    the wall's diagonal, first sample to last, seen from the nearest plane."""
    r = np.hypot(capture.sensor_x[-1] - capture.sensor_x[0],
                 capture.sensor_y[-1] - capture.sensor_y[0])
    return r / np.hypot(r, z_min)


@pytest.mark.parametrize("wavelength_delta", [2.5, 4, 8, 16, 32])
@pytest.mark.parametrize("z_min", [0.2, 1.0, 4.0])
@pytest.mark.parametrize("lens", QUANTISED, ids=lambda lens: lens.label)
def test_auto_never_picks_a_lattice_on_which_a_quantised_lens_aliases(lens, z_min,
                                                                       wavelength_delta):
    """Harmonic n aliases on spacing s where n·sinθ > λ/(2s). ``auto`` takes the coarsest lattice
    of the wall (N' = ceil(N·Δ/s) samples) on which the first harmonic aliases nowhere, and the
    field's own limit λ/2; where no coarser lattice is safe it stays native."""
    capture = point_capture([(0.0, 0.0, 0.5)], wall_points=32)
    chosen = setup(capture, lens, backend="numpy", wavelength_delta=wavelength_delta,
                   depths=[z_min, z_min + 0.5], sampling="auto", cycles=0)
    wavelength = wavelength_delta * capture.delta
    order = FIRST_HARMONIC[lens.label]
    sine = largest_sine_of_the_geometry(capture, z_min)
    safe = min(wavelength / (2 * order * sine), wavelength / 2)
    spacing = max(chosen.geometry.spacing)
    if chosen.geometry.wall_shape != capture.shape:  # coarser: the harmonic stays within λ/(2s)
        assert order * sine <= wavelength / (2 * spacing) * (1 + 1e-9)
        assert chosen.geometry.wall_shape == (math.ceil(32 * capture.delta / safe - 1e-9),) * 2
    else:  # native: no coarser lattice of this wall is safe
        assert math.ceil(32 * capture.delta / safe - 1e-9) >= 32


def test_auto_coarsens_a_quantised_lens_only_where_its_harmonic_allows():
    """The bounds written out here (see the test above): bZP's 3rd harmonic aliases on spacing s
    where 3·sinθ > λ/(2s), RSD only past the field's own λ/2."""
    capture = point_capture([(0.0, 0.0, 0.5)], wall_points=32)
    near = setup(capture, "bzp", backend="numpy", depths=[0.5], sampling="auto", cycles=0)
    assert near.geometry.wall_shape == capture.shape  # the paper's geometry: native
    far = setup(capture, "bzp", backend="numpy", wavelength_delta=16, depths=[1.5],
                sampling="auto", cycles=0)
    lam = 16 * capture.delta
    safe = lam / (2 * FIRST_HARMONIC["bZP"] * largest_sine_of_the_geometry(capture, 1.5))
    assert capture.delta < max(far.geometry.spacing) <= min(safe, lam / 2) * (1 + 1e-9)
    rsd = setup(capture, "rsd", backend="numpy", wavelength_delta=16, depths=[1.5],
                sampling="auto", cycles=0)
    assert max(far.geometry.spacing) < max(rsd.geometry.spacing) <= lam / 2 * (1 + 1e-9)


def test_a_given_spacing_is_used_and_checked(capture):
    chosen = setup(capture, "rsd", backend="numpy", planes=2,
                   sampling=1.5 * capture.delta, cycles=0)
    assert chosen.geometry.wall_shape == (43, 43)  # ceil(64 / 1.5)
    assert chosen.sampling.mode == "spacing"
    with pytest.raises(OptionError, match="finer than the capture"):
        setup(capture, "rsd", planes=2, sampling=0.5 * capture.delta, cycles=0)
    with pytest.raises(OptionError, match="alias"):
        setup(capture, "rsd", planes=2, sampling=2.5 * capture.delta, cycles=0)
    with pytest.raises(OptionError, match="sampling must be"):
        setup(capture, "rsd", planes=2, sampling="coarse", cycles=0)


def test_a_coarser_given_spacing_warns_a_quantised_lens_about_its_harmonics(capture):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        setup(capture, "bzp", planes=2, z_min=0.3, z_max=0.6, cycles=0)  # native: clean at 0.3 m
    with pytest.warns(Warning, match="harmonic"):
        setup(capture, "bzp", planes=2, z_min=0.3, z_max=0.6, sampling=2 * capture.delta,
              cycles=0)


def test_every_reconstruction_reports_what_it_modelled(capture):
    recon = quiet_reconstruct(capture, "rsd", planes=3, sampling="auto", cycles=4,
                              x_range=(-0.2, 0.3))
    modelled = recon.modelled()
    assert modelled["voxels"] == list(recon.volume.shape)
    assert modelled["planes"] == 3 and modelled["frequencies"] == len(recon.frequencies)
    assert modelled["x_range"] == [recon.x[0], recon.x[-1]]
    assert modelled["z_range"] == [recon.z[0], recon.z[-1]]
    assert modelled["spacing_m"] == list(recon.spacing) and modelled["sampling"] == "auto"
    assert modelled["fft_shape"] == list(recon.fft_shape)
    assert modelled["field_shape"] == list(recon.field_shape)
    assert recon.field_shape[0] < capture.shape[0]  # the pulse's band allows a coarser lattice
    assert set(modelled) <= set(recon.summary())
    line = recon.modelled_line()
    frame = f"FFT frame {recon.fft_shape[1]}x{recon.fft_shape[0]}"
    assert "\n" not in line and "3 planes" in line and frame in line


def test_the_command_prints_what_it_modelled_on_one_line_unless_quiet(tmp_path, capsys, capture):
    from zpnlos_cl.io.formats.tal import write_capture
    from zpnlos_cl.apps.cli.main import main

    path = tmp_path / "capture.h5"
    write_capture(path, capture)
    assert main(["reconstruct", str(path), "-o", str(tmp_path / "a.h5"), "--planes", "2",
                 "--lens", "rsd", "--sampling", "auto", "--cycles", "0"]) == 0
    lines = [line for line in capsys.readouterr().out.splitlines() if line.startswith("modelled")]
    assert len(lines) == 1 and "auto" in lines[0] and "32x32" in lines[0]
    assert main(["reconstruct", str(path), "-o", str(tmp_path / "b.h5"), "--planes", "2",
                 "--quiet"]) == 0
    assert capsys.readouterr().out == ""
    assert main(["reconstruct", str(path), "-o", str(tmp_path / "c.h5"), "--planes", "2",
                 "--sampling", "fine"]) == 2
    assert not (tmp_path / "c.h5").exists()
