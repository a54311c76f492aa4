"""Specification of a real lens's spectral pulse sum from kernel quadrants
(:mod:`zpnlos_cl.backends.opencl.quadrants`).

A real lens's kernel is even on a lattice symmetric about offset 0, so the DFT of its frame is
the DCT-I of one quadrant, folded and turned by the kernel's place in the frame. With ``fly``
storage and scipy's FFT a real lens's spectra are made that way — a confocal pulse's spectral
sum several frequencies a pass, every other propagation one frequency at a time — and give the
paired path's volume (reikna) and NumPy's to float32 precision, over several batches of planes,
groups of field spectra and passes with a remainder.
"""

import dataclasses
import subprocess
import sys

import numpy as np
import pytest
import scipy.fft

from zpnlos_cl import point_capture, reconstruct, setup
from zpnlos_cl.backends.opencl import quadrants
from zpnlos_cl.backends.opencl.quadrants import takes_quadrants
from zpnlos_cl.backends.opencl.sources import shift_table

TOLERANCE = 1e-5  # of the volume maximum: the same sum in another float32 order
NUMPY_TOLERANCE = 1e-4  # OpenCL (float32) against NumPy (float64)
NATIVE = dict(sampling="native")


@pytest.fixture(scope="module")
def confocal_16():
    """A point 0.3 m in front of a 1 m, 16 × 16 confocal wall."""
    return point_capture([(0.05, -0.1, 0.3)], wall_points=16, confocal=True)


def max_error(volume, reference) -> float:
    reference = np.asarray(reference, np.float64)
    return float(np.abs(np.asarray(volume, np.float64) - reference).max() / reference.max())


def test_the_dft_of_an_even_kernel_is_the_dct1_of_its_quadrant():
    fy, fx, (cy, cx), reach = 24, 32, (9, 7), (9, 7)
    rng = np.random.default_rng(1)
    quadrant = np.zeros((fy // 2 + 1, fx // 2 + 1))
    quadrant[:reach[0] + 1, :reach[1] + 1] = rng.standard_normal((reach[0] + 1, reach[1] + 1))
    frame = np.zeros((fy, fx))  # the kernel at frame sample (cy + oy, cx + ox)
    for oy in range(-reach[0], reach[0] + 1):
        for ox in range(-reach[1], reach[1] + 1):
            frame[cy + oy, cx + ox] = quadrant[abs(oy), abs(ox)]
    spectrum = np.fft.fft2(frame)
    folded = scipy.fft.dctn(quadrant, type=1)
    my, mx = np.arange(fy), np.arange(fx)
    fold = folded[np.minimum(my, fy - my)][:, np.minimum(mx, fx - mx)]
    turned = shift_table(cy, fy)[:, None] * shift_table(cx, fx)[None, :] * fold
    assert np.abs(turned - spectrum).max() <= 1e-6 * np.abs(spectrum).max()


def test_quadrants_take_a_real_lenss_fly_kernels_on_scipy_with_an_even_frame():
    assert takes_quadrants("fly", "scipy", paired=True, fft_shape=(80, 80))
    assert not takes_quadrants("fly", "scipy", True, (75, 80))  # an odd side
    assert not takes_quadrants("fly", "scipy", False, (80, 80))  # complex, or not symmetric
    assert not takes_quadrants("fly", "reikna", True, (80, 80))  # no DCT there
    assert not takes_quadrants("fly", "vkfft", True, (80, 80))
    assert not takes_quadrants("spatial", "scipy", True, (80, 80))  # a bank to read


LOADS_REIKNA = """
import sys
from zpnlos_cl import point_capture, reconstruct
capture = point_capture([(0.05, -0.1, 0.3)], wall_points=16, confocal=True)
reconstruct(capture, "bzp", storage="fly", cycles=4, fft=sys.argv[1], sampling="native")
print("reikna" in sys.modules)
"""


@pytest.mark.parametrize("fft, loaded", [("scipy", False), ("reikna", True)])
def test_the_quadrant_path_never_loads_reikna(fft, loaded):
    """Quadrants and scipy's FFT compile no reikna computation, so reikna (about 0.15 s of
    imports and template compiling) stays unloaded; reikna's FFT loads it."""
    done = subprocess.run([sys.executable, "-c", LOADS_REIKNA, fft], capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split()[-1] == str(loaded)


@pytest.mark.parametrize("lens", ["fzp", "bzp", "szp"])
def test_a_real_lenss_quadrant_sum_equals_the_paired_path_and_numpy(confocal_16, device, lens):
    options = dict(storage="fly", cycles=4, device=device, **NATIVE)
    chosen = setup(confocal_16, lens, fft="scipy", **options)
    assert chosen.engine.propagator(chosen.plan()).layout.quadrants
    ours = reconstruct(confocal_16, lens, fft="scipy", **options)
    paired = reconstruct(confocal_16, lens, fft="reikna", **options)
    numpy = reconstruct(confocal_16, lens, storage="fly", cycles=4, backend="numpy",
                        pulse_sum="per-frequency", **NATIVE).volume
    assert ours.pulse_sum == "spectral" and ours.fft == "scipy"
    assert max_error(ours.volume, paired.volume) <= TOLERANCE
    assert max_error(ours.volume, numpy) <= NUMPY_TOLERANCE
    assert ours.allocated_bytes <= ours.planned_bytes


@pytest.mark.parametrize("side, per_item", [(16, 8), (12, 4), (17, 1)], ids=["32", "24", "36"])
def test_the_spectral_sum_takes_as_many_samples_a_work_item_as_its_rows_fold_whole(
        device, monkeypatch, side, per_item):
    """Rows of a multiple of 16 samples (a 16-point wall: 32² frames) take the sum eight
    samples a work item, of a multiple of 8 (a 12-point wall: 24²) four, the volume of one
    sample a work item to float32 rounding; others (a 17-point wall: 36², whose rows fold
    mid-quadruple) take one. Each is the paired path's."""
    capture = point_capture([(0.05, -0.1, 0.3)], wall_points=side, confocal=True)
    options = dict(storage="fly", cycles=4, device=device, fft="scipy", **NATIVE)
    shape = setup(capture, "bzp", **options).geometry.fft_shape
    assert quadrants.samples_per_item(shape) == per_item
    ours = reconstruct(capture, "bzp", **options)
    paired = reconstruct(capture, "bzp", **dict(options, fft="reikna"))
    assert max_error(ours.volume, paired.volume) <= TOLERANCE
    if per_item > 1:
        monkeypatch.setattr(quadrants, "samples_per_item", lambda shape: 1)
        one_by_one = reconstruct(capture, "bzp", **options)
        assert max_error(ours.volume, one_by_one.volume) <= 1e-6


def test_the_eight_sample_sum_equals_the_four_sample_sum(device, monkeypatch):
    """On 32² frames the eight-sample kernel adds the same products in the same order as the
    four-sample one: the same volume, bit for bit."""
    capture = point_capture([(0.05, -0.1, 0.3), (-0.1, 0.05, 0.4)], wall_points=16,
                            confocal=True)
    options = dict(storage="fly", cycles=4, device=device, fft="scipy", **NATIVE)
    eight = reconstruct(capture, "bzp", **options)
    monkeypatch.setattr(quadrants, "samples_per_item", lambda shape: 4)
    four = reconstruct(capture, "bzp", **options)
    assert np.array_equal(eight.volume, four.volume)


def test_quadrants_over_batches_groups_and_passes_with_a_remainder(confocal_16, device,
                                                                  monkeypatch):
    """Several batches of planes (the last shorter), the field spectra a group at a time (the
    fields waiting on the host, three of them) and two frequencies a pass, the last pass of
    each group shorter: the same volume as the whole sum on the paired path."""
    from zpnlos_cl.backends.opencl.memory import plans

    monkeypatch.setattr(quadrants, "MAX_FREQUENCIES", 2)
    options = dict(storage="fly", cycles=4, device=device, depths=np.linspace(0.2, 0.4, 9),
                   **NATIVE)
    whole = reconstruct(confocal_16, "bzp", fft="reikna", **options)
    chosen = setup(confocal_16, "bzp", fft="scipy", **options)
    plan = chosen.plan()
    nf = len(chosen.frequencies)
    candidates = plans(chosen.lens, "fly", chosen.geometry, chosen.frequencies, chosen.grid,
                       confocal_16, 4, pulse_sum="spectral")
    grouped = next(p for p in candidates if p.batch == 4 and p.group == 3)
    assert grouped.fields_on_host and nf == 9
    grouped = dataclasses.replace(grouped, model=plan.model)
    propagator = chosen.engine.propagator(grouped)
    assert propagator.layout.quadrants and propagator.quadrants.per_pass == 2
    assert len(propagator.batches) == 3  # 4 + 4 + 1 planes
    propagator.generate()
    volume = propagator.propagate(chosen.engine.phasor_field(confocal_16, chosen.frequencies,
                                                             grouped))
    assert max_error(volume, whole.volume) <= TOLERANCE


@pytest.mark.parametrize("cycles", [0, 4], ids=["one-frequency", "pulse"])
@pytest.mark.parametrize("lens", ["bzp", "szp"])
def test_a_laser_points_real_lens_takes_one_frequencys_quadrants_at_a_time(point_32, device,
                                                                          lens, cycles):
    """A laser point's capture (one frequency, or a pulse summed per frequency after each
    inverse FFT): each frequency's spectra from its quadrants, as the paired path and NumPy."""
    options = dict(storage="fly", cycles=cycles, device=device, depths=[0.45, 0.5, 0.55],
                   **NATIVE)
    chosen = setup(point_32, lens, fft="scipy", **options)
    assert chosen.engine.propagator(chosen.plan()).layout.quadrants
    ours = reconstruct(point_32, lens, fft="scipy", **options)
    paired = reconstruct(point_32, lens, fft="reikna", **options)
    numpy = reconstruct(point_32, lens, storage="fly", cycles=cycles, backend="numpy",
                        depths=[0.45, 0.5, 0.55], **NATIVE).volume
    assert not cycles or ours.pulse_sum == "per-frequency"
    assert max_error(ours.volume, paired.volume) <= TOLERANCE
    assert max_error(ours.volume, numpy) <= NUMPY_TOLERANCE


def test_a_complex_lens_keeps_the_direct_path(device):
    capture = point_capture([(0.05, -0.1, 0.3)], wall_points=16, confocal=True)
    chosen = setup(capture, "rsd", storage="fly", cycles=4, fft="scipy", device=device, **NATIVE)
    assert not chosen.engine.propagator(chosen.plan()).layout.quadrants


def test_the_planner_counts_quadrant_forward_passes_at_their_share_of_paired_frames():
    from zpnlos_cl.backends.opencl.memory import QUADRANT_FORWARD, frame_passes

    planes, frequencies = 172, 67  # one batch of 172 planes, 86 paired frames, every frequency
    paired = frame_passes("fly", planes, frequencies, planes, planes // 2, frequencies,
                          pulse_sum="spectral")
    quadrants = frame_passes("fly", planes, frequencies, planes, planes // 2, frequencies,
                             pulse_sum="spectral", quadrants=True)
    saved = frequencies * (planes // 2) * (1 - QUADRANT_FORWARD)
    assert 0 < QUADRANT_FORWARD < 1 and quadrants == pytest.approx(paired - saved)


@pytest.mark.parametrize("lens", ["fzp", "bzp", "szp"])
def test_the_quadrant_kernels_hold_the_lens_values_of_numpys_lens_table(confocal_16, device,
                                                                        lens):
    """``lens_quadrant.cl`` (eight samples an item) writes each plane's and frequency's lens
    values at the quadrant's offsets as :func:`zpnlos_cl.physics.lenses.lens_values` forms them
    — the same codes for a quantised lens, to float32 for sZP — and zero beyond the kernel's
    reach, over a row whose last group of eight is partial."""
    import pyopencl.array as cla

    from zpnlos_cl.physics.lenses import lens_values

    chosen = setup(confocal_16, lens, fft="scipy", storage="fly", cycles=4, device=device,
                   **NATIVE)
    kernels = chosen.engine.propagator(chosen.plan()).quadrants
    qy, qx = kernels.quadrant
    assert qx % 8 != 0  # a partial last group
    inv_lam = kernels.inv_lam.get()
    n = min(3, len(inv_lam))
    out = cla.zeros(kernels.queue, (n * kernels.batch, qy, qx), np.float32)
    kernels.program.lens_quadrant(kernels.lens_items, output=out, zs=kernels.zs,
                                  inv_lam=kernels.inv_lam, f0=0, n=n, p0=0,
                                  planes=kernels.planes, batch=kernels.batch, **kernels.lens_args,
                                  **kernels.frame)
    values = out.get().reshape(n, kernels.batch, qy, qx)
    spacing = [np.float32(s) for s in chosen.geometry.spacing]  # as NumPy's kernels form them
    dy = np.arange(qy, dtype=np.float32)[:, None] * spacing[0]
    dx = np.arange(qx, dtype=np.float32)[None, :] * spacing[1]
    reach_y, reach_x = chosen.geometry.centre
    inside = (np.arange(qy)[:, None] <= reach_y) & (np.arange(qx)[None, :] <= reach_x)
    assert not inside.all()
    zs = kernels.zs.get()
    for f in range(n):
        for b in range(min(kernels.batch, kernels.planes)):
            expected = np.where(inside, lens_values(chosen.lens, dy, dx, float(zs[b]),
                                                    1.0 / float(inv_lam[f])), 0.0)
            if chosen.lens.is_quantised:
                assert np.array_equal(values[f, b], expected.astype(np.float32))
            else:
                assert np.abs(values[f, b] - expected).max() <= 1e-5


def test_one_quadrant_program_serves_every_frame_shape_and_real_lens(device):
    """The frame, the lattice's spacing and reach, the lens and the batch are the kernels'
    arguments, not the program's: captures of other frame shapes and walls (other spacings),
    with other real lenses, share one program — the device's base program, which its probe
    builds — and each still equals NumPy's volume."""
    built = []
    for points, side, lens in ((16, 0.8, "bzp"), (24, 1.2, "fzp")):
        capture = point_capture([(0.05, -0.1, 0.3)], wall_points=points, wall_size=side,
                                confocal=True)
        chosen = setup(capture, lens, fft="scipy", storage="fly", cycles=4, device=device,
                       **NATIVE)
        kernels = chosen.engine.propagator(chosen.plan()).quadrants
        built.append((kernels.program, chosen.geometry.fft_shape))
        ours = reconstruct(capture, lens, fft="scipy", storage="fly", cycles=4, device=device,
                           **NATIVE)
        numpy = reconstruct(capture, lens, storage="fly", cycles=4, backend="numpy",
                            pulse_sum="per-frequency", **NATIVE).volume
        assert max_error(ours.volume, numpy) <= NUMPY_TOLERANCE
    (first, frame_a), (second, frame_b) = built
    assert frame_a != frame_b
    assert first is second is device.program(*device.base)  # built once, as the base program
