"""Raw-data clean-up: each option recovers a hidden object that the raw capture hides, reads H a
block at a time, and does nothing when it is not asked for."""

import dataclasses

import numpy as np
import pytest

from zpnlos_cl import CaptureError, OptionError, peak_position, reconstruct, render, write_capture
from zpnlos_cl.capture import cleanup, lazy
from zpnlos_cl.io.reconstructions import read_reconstruction
from zpnlos_cl.capture.cleanup import clean
from zpnlos_cl.apps.cli.main import main
from zpnlos_cl.synth.scenes import points_scene

OBJECT = (0.15, -0.1, 0.5)  # a small patch of 3 x 3 samples, off-centre
WALL_POINTS, WALL = 24, 1.0
DELTA = WALL / WALL_POINTS
DEPTHS = np.arange(0.35, 0.66, DELTA)


@pytest.fixture(scope="module")
def scene():
    """The rendered patch (noiseless, t from 0), its signal scaled to 10⁶ photons."""
    samples = [(OBJECT[0] + dx, OBJECT[1] + dy, OBJECT[2]) for dx in (-0.01, 0, 0.01)
               for dy in (-0.01, 0, 0.01)]
    base = render(points_scene(samples), wall_points=WALL_POINTS, wall_size=WALL, t_start=0.0,
                  n_bins=204, backend="numpy")
    signal = np.asarray(base.H, np.float64)
    return base, signal * (1e6 / signal.sum())


def with_H(base, H):
    return dataclasses.replace(base, H=np.asarray(H, np.float32))


def first_bounce(base, brightness):
    """A bright return at each wall point before the hidden one: a light path from the laser
    spot along the wall, |x_s − x_l| + 5 cm, with a decaying tail of three bins."""
    xs, ys = np.meshgrid(base.sensor_x, base.sensor_y)
    k = np.rint((np.hypot(xs - base.laser[0], ys - base.laser[1]) + 0.05) / base.delta_t)
    H = np.zeros((base.n_bins,) + xs.shape)
    iy, ix = np.indices(xs.shape)
    for j, w in enumerate([1.0, 0.5, 0.2, 0.05]):
        np.add.at(H, (k.astype(int) + j, iy, ix), brightness * w)
    return H


def lateral_error(capture):
    """|peak − object| in x and y, in voxels (single frequency: no depth gating to help; the
    capture as it is: no first bounce gated unless the capture was cleaned)."""
    recon = reconstruct(capture, "rsd", backend="numpy", depths=DEPTHS, sampling="native",
                        cycles=0, first_bounce="keep")
    x, y, _ = peak_position(recon.volume, recon.x, recon.y, recon.z)
    return max(abs(x - OBJECT[0]), abs(y - OBJECT[1])) / DELTA


@pytest.fixture(scope="module")
def bounced(scene):
    """Photon counts of the patch with a dark level of 2 and a first bounce 100 x brighter
    than the brightest bin of the hidden patch."""
    base, signal = scene
    rng = np.random.default_rng(1)
    return with_H(base, rng.poisson(signal + first_bounce(base, 100 * signal.max()) + 2.0))


def test_removing_the_first_bounce_recovers_the_hidden_object(bounced):
    assert lateral_error(bounced) >= 3  # the first bounce hides it (measured 4.1 voxels off)
    cleaned = clean(bounced, remove_first_bounce=True)
    assert lateral_error(cleaned) <= 1
    assert cleaned.scene_info["cleanup"]["first_return_end_median_m"] < 0.9


def test_a_time_window_after_the_first_bounce_recovers_the_hidden_object(bounced):
    cleaned = clean(bounced, t_range=(0.85, 10.0))
    assert cleaned.t_start >= 0.85 and cleaned.t_start - bounced.delta_t < 0.85
    assert cleaned.n_bins == bounced.n_bins - round(cleaned.t_start / bounced.delta_t)
    assert np.array_equal(np.asarray(cleaned.H), np.asarray(bounced.H)[-cleaned.n_bins:])
    assert lateral_error(cleaned) <= 1


def test_subtracting_the_background_recovers_the_hidden_object(scene):
    """Ambient light 10 x the patch's brightest bin, its level varying over the wall."""
    base, signal = scene
    rng = np.random.default_rng(2)
    ambient = 10 * signal.max() * (0.5 + rng.random(base.shape))
    capture = with_H(base, rng.poisson(signal + ambient[None]))
    assert lateral_error(capture) >= 3  # measured 7.9 voxels off
    cleaned = clean(capture, subtract_background=True)
    assert lateral_error(cleaned) <= 1
    level = np.asarray(cleaned.H)[:20].mean(axis=0)  # bins before the patch's first return
    assert np.all(abs(level) < 0.05 * ambient)


def test_no_option_is_the_capture_itself(bounced):
    assert clean(bounced) is bounced


@pytest.mark.parametrize("held", [False, True], ids=["array", "held-bins"])
def test_gating_changes_blocks_of_its_own_never_the_bins_it_reads(bounced, held):
    """The gate and the background are applied to blocks of their own: the capture's H (an
    array, or bins held in memory, whose reads are views of them) is the same after every bin
    of the cleaned capture was read, and so is a second reading."""
    before = np.array(bounced.H, copy=True)
    source = bounced
    if held:  # H read lazily, then held: its blocks are views of the held bins
        lazy_h = lazy.LazyH(before.shape, lambda a, b: before[a:b].copy())
        source = lazy.hold_bins(dataclasses.replace(bounced, H=lazy_h), None, 2**30)
        assert np.shares_memory(source.H[0:4], source.H[0:8])
    kept = np.array(source.H[0:source.n_bins], copy=True)
    cleaned = clean(source, remove_first_bounce=True, subtract_background=True)
    first = np.array(cleaned.H[0:cleaned.n_bins], copy=True)
    held_cleaned = lazy.hold_bins(cleaned, None, 2**30)  # the gated bins kept as read
    assert np.array_equal(np.asarray(held_cleaned.H[0:cleaned.n_bins]), first)
    assert np.array_equal(np.asarray(cleaned.H[0:cleaned.n_bins]), first)
    assert np.array_equal(np.asarray(source.H[0:source.n_bins]), kept)
    assert np.array_equal(np.asarray(bounced.H), before)
    assert not np.array_equal(first, kept)  # the gate did change the bins it gave


class CountingH:
    """``capture``'s H that records how many bins each read asks for."""

    def __init__(self, capture):
        self.shape, self.dtype = capture.H.shape, np.float32
        self.H, self.reads = np.asarray(capture.H), []

    def __getitem__(self, key):
        self.reads.append(key.stop - key.start)
        return self.H[key]


def counted(capture):
    return dataclasses.replace(capture, H=CountingH(capture))


def test_clean_up_reads_H_a_block_of_bins_at_a_time(bounced, monkeypatch):
    big = clean(bounced, remove_first_bounce=True, subtract_background=True)
    monkeypatch.setattr(lazy, "BLOCK_BYTES", 16 * 4 * WALL_POINTS**2)  # 16 bins: whole passes
    monkeypatch.setattr(cleanup, "SEARCH_BYTES", 8 * 4 * WALL_POINTS**2)  # 8 bins: searches
    source = counted(bounced)
    small = clean(source, remove_first_bounce=True, subtract_background=True)
    reads, n = source.H.reads, bounced.n_bins
    assert reads and max(reads) <= 16
    # every bin for the peaks and means, every bin for the background, and the search for the
    # returns' starts stopped at the last of them
    assert 2 * n < sum(reads) < 3 * n
    reads.clear()
    np.testing.assert_allclose(np.asarray(small.H[40:56]), np.asarray(big.H)[40:56])
    assert reads == [16]  # the view reads only the bins asked for


def test_the_searches_stop_once_every_first_return_is_found(bounced, monkeypatch):
    whole = clean(bounced, remove_first_bounce=True)  # H in one block: nothing to stop early
    monkeypatch.setattr(cleanup, "SEARCH_BYTES", 8 * 4 * WALL_POINTS**2)  # 8 bins a step
    source = counted(bounced)
    gated = clean(source, remove_first_bounce=True)
    ends = cleanup.first_returns(bounced.H, 0, bounced.n_bins, bounced.shape,
                                 background=False)["end"]
    last = int(ends.max())
    assert last < bounced.n_bins / 2  # the first bounce ends early in this capture
    # one pass over every bin, then the two searches each up to the block holding the last end
    assert sum(source.H.reads) <= bounced.n_bins + 2 * (last + 1 + 8)
    np.testing.assert_array_equal(np.asarray(gated.H), np.asarray(whole.H))


def test_a_time_window_outside_the_capture_is_one_line(bounced):
    with pytest.raises(OptionError, match="keeps 0 bins") as error:
        clean(bounced, t_range=(50.0, 60.0))
    assert "\n" not in str(error.value)
    with pytest.raises(OptionError, match="not an interval"):
        clean(bounced, t_range=(2.0, 1.0))


def test_background_with_no_bins_before_the_first_return_is_refused(scene):
    base, _ = scene
    H = np.ones((50,) + base.shape)
    H[1] = 100.0  # every wall point's first return in its second bin
    with pytest.raises(CaptureError, match="no background to measure"):
        clean(with_H(base, H), subtract_background=True)
    assert clean(with_H(base, H), remove_first_bounce=True).H[1].max() == 0


def test_the_command_line_takes_the_clean_up_flags(tmp_path, bounced, capsys):
    path = write_capture(tmp_path / "b.h5", bounced)
    out = tmp_path / "r.h5"
    assert main(["reconstruct", str(path), "-o", str(out), "--backend", "numpy", "--lens", "rsd",
                 "--remove-first-bounce", "--subtract-background", "--t-range", "0.1", "10",
                 "--cycles", "0",
                 "--z-min", "0.35", "--z-max", "0.65", "--sampling", "native", "--quiet"]) == 0
    recon = read_reconstruction(out)
    x, y, _ = peak_position(recon.volume, recon.x, recon.y, recon.z)
    assert max(abs(x - OBJECT[0]), abs(y - OBJECT[1])) <= DELTA
    assert main(["reconstruct", str(path), "-o", str(tmp_path / "s.h5"), "--t-range", "1ns",
                 "x", "--quiet"]) == 2
    assert "--t-range 'x' is not a length" in capsys.readouterr().err
    assert not (tmp_path / "s.h5").exists()


def test_by_default_the_wall_return_is_gated_where_it_comes_before_any_hidden_light(bounced):
    """The first bounce of ``bounced`` begins 5 cm after the wall-plane path, before any
    hidden light can (the guard of 2Δ and two bins): found and gated, as the option would."""
    auto = clean(bounced, remove_first_bounce=None)
    assert auto.scene_info["cleanup"]["first_bounce"] == "removed"
    given = clean(bounced, remove_first_bounce=True)
    assert np.array_equal(np.asarray(auto.H[:]), np.asarray(given.H[:]))
    assert lateral_error(auto) <= 1


def test_by_default_a_capture_whose_first_light_is_hidden_keeps_it(scene):
    base, signal = scene
    kept = clean(with_H(base, signal), remove_first_bounce=None)
    assert kept.scene_info["cleanup"]["first_bounce"] == "not found"
    assert np.array_equal(np.asarray(kept.H[:]), signal.astype(np.float32))
    dark = clean(with_H(base, np.zeros_like(signal)), remove_first_bounce=None)
    assert dark.scene_info["cleanup"]["first_bounce"] == "dark"


def test_deciding_that_nothing_is_gated_reads_the_bins_twice_gating_three_times(scene, bounced,
                                                                              monkeypatch):
    """The automatic choice needs only where each first return starts (two passes over the
    bins: peak and mean, then the rise); its end and the background (a third pass) are measured
    only where something is gated or subtracted."""
    from zpnlos_cl.capture import cleanup

    passes = []
    blocks = cleanup._blocks
    monkeypatch.setattr(cleanup, "_blocks", lambda *args, **kwargs: (
        passes.append(1), blocks(*args, **kwargs))[1])
    base, signal = scene
    assert clean(with_H(base, signal), remove_first_bounce=None).scene_info["cleanup"][
        "first_bounce"] == "not found"
    assert len(passes) == 2
    passes.clear()
    assert clean(bounced, remove_first_bounce=None).scene_info["cleanup"][
        "first_bounce"] == "removed"
    assert len(passes) == 3
    passes.clear()
    clean(with_H(base, signal), remove_first_bounce=None, subtract_background=True)
    assert len(passes) == 3


def test_by_default_a_file_that_states_it_holds_no_wall_return_keeps_its_bins(bounced):
    """A reader that states the file holds no wall return (the releases that gate it before
    saving: Wu, Xiao, Ahn) is believed: the early light is the hidden scene's, kept whole, and
    the choice says why."""
    import dataclasses

    from zpnlos_cl.pipeline.choices import clean_capture
    from zpnlos_cl.pipeline.options import Options

    stated = dataclasses.replace(bounced, scene_info=dict(bounced.scene_info,
                                                          wall_return_in_file=False))
    kept = clean(stated, remove_first_bounce=None)
    assert kept.scene_info["cleanup"]["first_bounce"] == "not in file"
    assert np.array_equal(np.asarray(kept.H[:]), np.asarray(bounced.H[:]))
    _, choice = clean_capture(stated, Options())
    assert choice.value == "kept" and "holds no wall return" in choice.why


def plain_first_returns(H, k0, k1):
    """first_returns' rules written point by point, all bins at once, in float64."""
    from zpnlos_cl.capture.cleanup import FALL, GUARD_BINS, LEVEL, MIN_BINS

    bins = np.asarray(H[k0:k1], np.float64)
    n = len(bins)
    start, end = np.full(bins.shape[1:], n), np.zeros(bins.shape[1:], int)
    background = np.zeros(bins.shape[1:])
    for iy, ix in np.ndindex(*bins.shape[1:]):
        h = bins[:, iy, ix]
        peak, mean = h.max(), h.sum() / n
        lit = peak > mean
        s = next((k for k in range(n) if lit and h[k] >= mean + LEVEL * (peak - mean)), n)
        before = h[:max(0, s - GUARD_BINS)]
        level = before.mean() if len(before) else 0.0
        e = next((k for k in range(s + 1, n) if h[k] < level + FALL * (peak - level)),
                 n if lit else 0) if lit else 0
        after = h[e:] if lit and e < n else h[:0]
        outside = np.concatenate([before, after])
        start[iy, ix], end[iy, ix] = s, e
        background[iy, ix] = (before.mean() if len(before) >= MIN_BINS else
                              outside.mean() if len(outside) else mean)
    return start, end, background


@pytest.mark.parametrize("k0", [0, 13])
def test_first_returns_follow_their_rules_point_by_point_whatever_the_blocks(monkeypatch, k0):
    """The block-wise passes (float32 comparisons against float32 ceilings, first bins by a
    minimum) give the start, end and background of a plain point-by-point reading in float64,
    with blocks of 37 bins that cut returns in two."""
    from zpnlos_cl.capture import cleanup

    rng = np.random.default_rng(7)
    H = rng.poisson(0.3, (300, 6, 7)).astype(np.float32)
    H[40:46] += rng.uniform(20, 60, (6, 6, 7)).astype(np.float32)  # a return across a block edge
    H[:, 0, 0] = 0  # a dark point
    H[150:152, 1, 1] += 500  # a late, bright one
    monkeypatch.setattr(cleanup, "bin_ranges",  # the searches stop early, mid-way too
                        lambda n, per, budget: [(a, min(n, a + 37)) for a in range(0, n, 37)])
    found = cleanup.first_returns(H, k0, 300, H.shape[1:])
    start, end, background = plain_first_returns(H, k0, 300)
    assert np.array_equal(found["start"], start) and np.array_equal(found["end"], end)
    np.testing.assert_allclose(found["background"], background, rtol=1e-6)
    ends_only = cleanup.first_returns(H, k0, 300, H.shape[1:], background=False)
    assert "background" not in ends_only  # the bins after the returns are not summed
    assert np.array_equal(ends_only["start"], start) and np.array_equal(ends_only["end"], end)


def test_bins_are_compared_to_float64_levels_exactly():
    from zpnlos_cl.capture.cleanup import float32_ceiling

    levels = np.array([3.0, 3.0000001, 2.9999999, 1e-3, 0.0])
    ceilings = float32_ceiling(levels)
    assert ceilings.dtype == np.float32
    x = np.float32(3.0)
    assert [bool(x >= c) for c in ceilings[:3]] == [bool(3.0 >= v) for v in levels[:3]]
    assert np.all(ceilings >= levels) and np.all(
        np.nextafter(ceilings, np.float32(-np.inf)) < levels)


def test_holding_every_bin_of_a_clean_up_lets_go_of_the_bins_it_read(bounced):
    """A clean-up's bins held in memory, every one of them, are read once through the clean-up
    and kept; the clean-up's view and the bins it read (held raw bins, say) are no longer
    needed and are not kept alive by the held ones. Held in part, the rest still comes from the
    view."""
    import gc
    import weakref

    raw = np.array(bounced.H, copy=True)
    lazy_h = lazy.LazyH(raw.shape, lambda a, b: raw[a:b].copy())
    source = lazy.hold_bins(dataclasses.replace(bounced, H=lazy_h), None, 2**30)
    cleaned = clean(source, remove_first_bounce=True)
    expected = np.array(cleaned.H[0:cleaned.n_bins], copy=True)
    held = lazy.hold_bins(cleaned, None, 2**30)
    assert np.shares_memory(held.H[0:4], held.H[2:8])  # views of one array: no gating again
    assert np.array_equal(held.H[0:held.n_bins], expected)
    view = weakref.ref(cleaned.H)
    del source, cleaned
    gc.collect()
    assert view() is None
    part = lazy.hold_bins(clean(bounced, remove_first_bounce=True), (10, 30), 2**30)
    assert np.array_equal(part.H[0:part.n_bins], expected)  # bins outside 10..29 from the view
