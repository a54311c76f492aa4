"""Where a lens fails: each warning of zpnlos_cl.physics.limits fires in its region and not outside
it, reconstruct() emits each distinct one once, and the command line still works when they fire."""

import math
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import zpnlos_cl
from zpnlos_cl import Lens, point_capture, reconstruct
from zpnlos_cl.errors import ZpnlosWarning
from zpnlos_cl.physics.limits import (HARMONIC_LIMITS, TRIMMED_APERTURE, alias_radius,
                                      aliased_fraction, first_harmonic, harmonic_depth,
                                      lens_warnings)

N = 256
DELTA = 2.0 / N  # the paper's wall: 2 m, 256² points
PAPER_PLANES = np.linspace(0.5, 1.5, 256)
NEAR_PLANES = np.linspace(0.1, 0.5, 16)
ALL_LENSES = [Lens("rsd"), Lens("trimmed", window=2 * N - 1), Lens("fzp"), Lens("bzp"),
              Lens("bzp", packed=False), Lens("szp")] + [Lens("pzp", bits=b) for b in range(1, 9)]


def warn(lens, depths, lam_d=4.0, wall=N, size=2.0, photons=None):
    return lens_warnings(lens, lam_d * size / wall, size / wall, (wall, wall), depths, photons)


def test_paper_setting_warns_only_fzp_and_the_paper_trimmed_window():
    # the paper's setting: λ = 4Δ, planes 0.5-1.5 m on a 2 m wall of 256² points
    for lens in ALL_LENSES + [Lens("trimmed")]:  # default: complex64 match K = 179, ±0.70 m
        messages = warn(lens, PAPER_PLANES)
        if lens.name == "fzp":
            assert len(messages) == 1 and messages[0].startswith("FZP")
        else:
            assert messages == [], (lens, messages)
    # the paper's own match (K = 127, ±0.49 m) cannot focus the planes beyond 0.49 / 0.4 m
    (message,) = warn(Lens("trimmed", window=127), PAPER_PLANES)
    assert "127×127" in message and "1.23 m" in message
    # RSD, sZP and the full trimmed window never warn, whatever the depth or wavelength
    for lens in (Lens("rsd"), Lens("szp"), Lens("trimmed", window=2 * N - 1)):
        for lam_d in (2.0, 2.5, 4.0, 8.0):
            assert warn(lens, np.linspace(0.01, 3.0, 50), lam_d) == []


def lowest_spurious_order(lens: Lens) -> int:
    """|n| of a quantised lens's lowest spurious harmonic, from the conventions: the square wave
    of bZP and FZP has ±3, ±5, …; a b-bit phase zone plate has n = 1 + k·2^b (k ≠ 0), of which
    −1 (b = 1) is the twin image, not a harmonic that aliases."""
    if lens.name in ("bzp", "fzp"):
        return 3
    return min({abs(1 + k * 2**lens.bits) for k in range(-3, 4) if k != 0} - {1})


def alias_depth(lens: Lens, wavelength: float, spacing: float, half_width: float) -> float:
    """The depth nearer than which harmonic n aliases inside the clean radius ρ·half_width
    (ρ: the measured ``HARMONIC_LIMITS``), written out here from the conventions: harmonic n
    aliases where n·sinθ > λ/(2Δ), with tanθ = r/z, so at r = ρ·W/2 the plane z = r / tanθ."""
    rho = HARMONIC_LIMITS[lens.bits if lens.name == "pzp" else lens.name]
    sine = wavelength / (2 * lowest_spurious_order(lens) * spacing)
    return rho * half_width * math.sqrt(1 - sine**2) / sine


def test_harmonic_aliasing_fires_for_near_planes_only():
    for lens in (Lens("bzp"), Lens("fzp"), Lens("pzp", bits=1), Lens("pzp", bits=2)):
        limit = alias_depth(lens, 4 * DELTA, DELTA, 1.0)
        assert 0.15 < limit < 0.4  # measured: 0.34 m (bZP) and 0.17 m (2-bit) on a 2 m wall
        near = [m for m in warn(lens, np.linspace(0.5 * limit, 1.5, 64)) if "harmonic" in m]
        assert len(near) == 1 and "3rd harmonic" in near[0] and f"{limit:.3g} m" in near[0]
        far = [m for m in warn(lens, np.linspace(1.01 * limit, 1.5, 64)) if "harmonic" in m]
        assert far == []
        assert harmonic_depth(lens, 4 * DELTA, DELTA, 1.0) == pytest.approx(limit, rel=1e-12)
    # more phase bits push the failure nearer (harmonics 3, 3, 7, 15); beyond 4 bits none was
    # measured
    edges = [alias_depth(Lens("pzp", bits=b), 4 * DELTA, DELTA, 1.0) for b in (1, 2, 3, 4)]
    assert [lowest_spurious_order(Lens("pzp", bits=b)) for b in (1, 2, 3, 4)] == [3, 3, 7, 15]
    assert edges == sorted(edges, reverse=True) and 0.05 < edges[3] < 0.1
    for bits, edge in zip((3, 4), edges[2:]):
        lens = Lens("pzp", bits=bits)
        assert warn(lens, [0.9 * edge, 0.5]) and not warn(lens, [1.1 * edge, 0.5])
    for bits in range(5, 9):
        assert warn(Lens("pzp", bits=bits), [0.01, 0.02]) == []


def test_harmonic_aliasing_moves_out_as_the_wavelength_nears_two_samples():
    bzp = Lens("bzp")
    depths = [harmonic_depth(bzp, lam_d * DELTA, DELTA, 1.0) for lam_d in (2.0, 2.5, 3.0, 4.0, 6.0)]
    assert depths == sorted(depths, reverse=True) and depths[-1] == 0.0  # 6Δ: 3·sinθ < 2 always
    assert warn(bzp, PAPER_PLANES, lam_d=4.0) == []
    (message,) = warn(bzp, PAPER_PLANES, lam_d=2.0)
    assert "λ = 2Δ" in message and "0.5 m" in message


def test_alias_geometry():
    # 3·sinθ > λ/(2Δ) = 2 at λ = 4Δ: sinθ > 2/3, tanθ = 2/√5
    assert alias_radius(3, 4 * DELTA, DELTA, 1.0) == pytest.approx(2 / np.sqrt(5))
    assert alias_radius(3, 6 * DELTA, DELTA, 1.0) == np.inf
    assert aliased_fraction(0.0, 1.0) == 1.0 and aliased_fraction(2.0, 1.0) == 0.0
    assert aliased_fraction(0.5, 1.0) == pytest.approx(1 - np.pi / 16)
    grid = np.linspace(-1, 1, 801)
    r = np.hypot(*np.meshgrid(grid, grid))
    assert aliased_fraction(1.2, 1.0) == pytest.approx(np.mean(r > 1.2), abs=3e-3)
    assert [first_harmonic(Lens("pzp", bits=b)) for b in (1, 2, 3, 4)] == [3, 3, 7, 15]
    assert first_harmonic(Lens("rsd")) is None and first_harmonic(Lens("szp")) is None
    assert set(HARMONIC_LIMITS) == {"bzp", "fzp", 1, 2, 3, 4}


def test_trimmed_window_too_small_to_focus():
    small = Lens("trimmed", window=31)  # reaches ±0.12 m of a 2 m wall
    (message,) = warn(small, PAPER_PLANES)
    reach = 15 * DELTA
    assert message.startswith("trimmed RSD: its 31×31 window")
    assert f"{reach / TRIMMED_APERTURE:.3g} m" in message
    # the same window is fine for planes nearer than reach / TRIMMED_APERTURE
    assert warn(small, np.linspace(0.05, 0.99 * reach / TRIMMED_APERTURE, 8)) == []
    # a window as large as the kernel is RSD: no warning at any depth
    assert warn(Lens("trimmed", window=2 * N - 1), np.linspace(0.5, 5.0, 8)) == []
    # the default (complex64 match, K = 179, ±0.70 m) holds to 1.39 m
    assert warn(Lens("trimmed"), np.linspace(0.5, 1.35, 8)) == []


def test_photon_budget():
    # measured: below about N²/1400 photons per wall point (64²: 2.9, 128²: 11.7, 256²: 47)
    (message,) = warn(Lens("rsd"), PAPER_PLANES, wall=64, photons=1e4)  # 2.4 per point: −12 %
    assert message.startswith("photon noise") and "2.9" in message
    assert warn(Lens("rsd"), PAPER_PLANES, wall=64, photons=3e4) == []  # 7.3 per point: −4 %
    assert warn(Lens("rsd"), PAPER_PLANES, wall=128, photons=1e5)  # 6.1 per point: −17 %
    assert warn(Lens("rsd"), PAPER_PLANES, wall=128, photons=3e5) == []  # 18 per point: −5 %
    assert warn(Lens("rsd"), PAPER_PLANES, wall=256, photons=1e6)  # 15 per point: −22 %
    assert warn(Lens("rsd"), PAPER_PLANES, wall=256, photons=1e7) == []
    assert warn(Lens("rsd"), PAPER_PLANES, wall=64, photons=None) == []


def test_warnings_are_distinct_sentences_in_plain_words():
    messages = warn(Lens("fzp"), NEAR_PLANES, photons=10.0)
    assert len(messages) == len(set(messages)) == 3
    for message in messages:
        assert isinstance(message, str) and message.endswith(".") and "\n" not in message


# -- reconstruct() emits them ---------------------------------------------------------------------

@pytest.fixture(scope="module")
def point_wall():
    """A point 0.3 m in front of a 1 m, 32² wall (Δ = 1/32 m)."""
    return point_capture([(0.05, 0.0, 0.3)], wall_size=1.0, wall_points=32)


def recorded(capture, lens, **options):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        recon = reconstruct(capture, lens, **options)
    return recon, [w for w in caught if issubclass(w.category, ZpnlosWarning)]


def test_reconstruct_warns_once_per_distinct_message(device, point_wall):
    near = np.linspace(0.02, 0.3, 24)  # many planes and batches, one warning each
    _, caught = recorded(point_wall, "bzp", depths=near, device=device, cycles=0)
    assert len(caught) == 1 and "harmonic" in str(caught[0].message)
    assert caught[0].filename == __file__  # points at the caller, not the library
    _, caught = recorded(point_wall, "fzp", depths=near, device=device, cycles=0)
    texts = [str(w.message) for w in caught]
    assert len(texts) == 2 == len(set(texts)) and texts[0].startswith("FZP")
    # a virtual pulse (many frequencies, the default over several planes) warns once of each,
    # the conjugate order too; NumPy and every storage alike
    for options in ({"cycles": 4, "device": device}, {}, {"backend": "numpy",
                                                           "storage": "spatial"}):
        _, caught = recorded(point_wall, "bzp", depths=near, **options)
        texts = sorted(str(w.message) for w in caught)
        assert len(texts) == 2 == len(set(texts)), options
        assert "conjugate order" in texts[0] and "harmonic" in texts[1]


def test_reconstruct_is_silent_outside_the_regions(device, point_wall):
    paper_like = np.linspace(0.25, 0.75, 16)  # the paper's 0.5-1.5 m, on a 1 m wall
    for lens in ("rsd", "bzp", "szp", "pzp"):
        recon, caught = recorded(point_wall, lens, depths=paper_like, device=device,
                                 sampling="native", cycles=0)
        assert caught == [], (lens, [str(w.message) for w in caught])
        assert recon.volume.shape == (16, 32, 32)


def test_warning_does_not_change_the_result(device, point_wall):
    near = np.linspace(0.02, 0.3, 8)
    warned, caught = recorded(point_wall, "bzp", depths=near, device=device)
    assert caught
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ZpnlosWarning)
        quiet = reconstruct(point_wall, "bzp", depths=near, device=device)
    np.testing.assert_array_equal(warned.volume, quiet.volume)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ZpnlosWarning)  # users may make them errors
        with pytest.raises(ZpnlosWarning):
            reconstruct(point_wall, "bzp", depths=near, device=device)


# -- the command line ----------------------------------------------------------------------------

ENV = dict(os.environ, PYTHONPATH=str(Path(zpnlos_cl.__file__).resolve().parent.parent))


def zpnlos(*args):
    return subprocess.run([sys.executable, "-m", "zpnlos_cl", *map(str, args)],
                          capture_output=True, text=True, timeout=300, env=ENV)


def test_cli_unaffected_by_warnings(tmp_path):
    capture = tmp_path / "point.h5"
    assert zpnlos("synth", "point", "-o", capture, "--wall-points", "16", "--quiet").returncode == 0
    out = tmp_path / "bzp.h5"
    result = zpnlos("reconstruct", capture, "-o", out, "--lens", "bzp", "--z-min", "0.05",
                    "--z-max", "0.5", "--planes", "6", "--json")
    assert result.returncode == 0, result.stderr
    assert out.is_file() and '"lens": "bzp"' in result.stdout  # stdout is the JSON, untouched
    warned = [line for line in result.stderr.splitlines() if "harmonic" in line]
    assert len(warned) == 1 and "bZP" in warned[0]  # once, on stderr only
    # a quiet lens and geometry: nothing on stderr, with every message and warning shown
    # (no --quiet; stderr is not a terminal, so there is no progress bar either)
    result = zpnlos("reconstruct", capture, "-o", tmp_path / "rsd.h5", "--lens", "rsd",
                    "--z-min", "0.5", "--z-max", "1.5", "--planes", "6")
    assert result.returncode == 0 and result.stderr == "", result.stderr
    assert result.stdout.startswith("modelled")  # not quiet: it spoke, on stdout
    # a user error is still one line on stderr, exit 2, even for a lens that would warn
    result = zpnlos("reconstruct", capture, "-o", tmp_path / "x.h5", "--lens", "fzp",
                    "--planes", "0", "--quiet")
    assert result.returncode == 2 and len(result.stderr.strip().splitlines()) == 1, result.stderr


def test_reconstruct_reads_the_photon_budget_of_rendered_captures(device):
    from zpnlos_cl import render

    noisy = render("point", wall_points=16, photons=20.0, device=device)  # 0.08 per point
    _, caught = recorded(noisy, "rsd", z_min=0.5, z_max=1.5, planes=4, device=device)
    assert [str(w.message).split(":")[0] for w in caught] == ["photon noise"]
    clean = render("point", wall_points=16, device=device)
    _, caught = recorded(clean, "rsd", z_min=0.5, z_max=1.5, planes=4, device=device)
    assert caught == []


def test_a_real_lens_under_a_pulse_warns_of_its_conjugate_order():
    """The conjugate order e^{−iπM} of bZP, sZP, FZP and the 1-bit PZP is time-gated by a pulse
    into ghosts (bench/twin_order): each warns with a pulse over several planes, and not with
    one frequency (the paper's model) or one plane; RSD, trimmed RSD and phase zone plates of 2
    bits or more hold no conjugate order and never warn of it."""
    conjugate = {"bZP", "sZP", "FZP", "1-bit PZP"}
    for lens in ALL_LENSES:
        def twin(depths, pulse):
            return [m for m in lens_warnings(lens, 4 * DELTA, DELTA, (N, N), depths, pulse=pulse)
                    if "conjugate order" in m]

        expected = 1 if lens.label in conjugate else 0
        assert len(twin(PAPER_PLANES, True)) == expected, lens
        assert twin(PAPER_PLANES, False) == [] and twin([1.0], True) == []
        if expected:
            message = twin(PAPER_PLANES, True)[0]
            assert message.startswith(f"{lens.label}: a real lens") and "pzp" in message


def test_reconstruct_warns_of_the_conjugate_order_only_with_a_pulse(point_32):
    with pytest.warns(ZpnlosWarning, match="conjugate order"):
        reconstruct(point_32, "bzp", backend="numpy", z_min=0.4, z_max=0.6, planes=5)
    with warnings.catch_warnings():
        warnings.simplefilter("error", ZpnlosWarning)
        for lens, options in (("pzp", {"bits": 2}), ("rsd", {})):
            reconstruct(point_32, lens, backend="numpy", z_min=0.4, z_max=0.6, planes=5,
                        **options)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ZpnlosWarning)
        reconstruct(point_32, "bzp", backend="numpy", z_min=0.4, z_max=0.6, planes=5, cycles=0)
    assert not [w for w in caught if "conjugate order" in str(w.message)]
