"""Bad options and bad captures give one clear error naming the problem."""

import numpy as np
import pytest

from zpnlos_cl import Capture, CaptureError, OptionError, depth_planes, point_capture, reconstruct


@pytest.mark.parametrize("kwargs, message", [
    (dict(lens="zp"), "unknown lens 'zp'"),
    (dict(lens="pzp", bits=12), "bits must be 1 to 8"),
    (dict(storage="disk"), "unknown storage 'disk'"),
    (dict(backend="cuda"), "unknown backend 'cuda'"),
    (dict(planes=0), "planes must be a whole number >= 1"),
    (dict(z_min=-1.0, z_max=1.0), "z_min must be a depth > 0"),
    (dict(z_min=0.8, z_max=0.2), "must be at least z_min"),
    (dict(wavelength_m=-0.1), "wavelength must be a positive"),
    (dict(wavelength_m=0.1, wavelength_delta=4), "not both"),
    (dict(cycles=-2), "cycles must be a positive"),
    (dict(depths=[0.0, 0.3]), "depth planes must be finite depths > 0"),
])
def test_bad_options_are_refused_with_their_reason(point_32, kwargs, message):
    with pytest.raises(OptionError, match=message):
        reconstruct(point_32, **kwargs)


def test_capture_with_mismatched_grid_is_refused():
    with pytest.raises(CaptureError, match="sensor grid"):
        Capture(np.zeros((10, 4, 5)), np.arange(4.0), np.arange(4.0), (0, 0, 0), 0.01)


def test_capture_with_irregular_grid_is_refused():
    with pytest.raises(CaptureError, match="regular planar lattice"):
        Capture(np.zeros((10, 3, 3)), [0, 1, 3.0], [0, 1, 2.0], (0, 0, 0), 0.01)


def test_laser_off_the_wall_is_refused():
    with pytest.raises(CaptureError, match="wall plane z = 0"):
        Capture(np.zeros((10, 3, 3)), [0, 1, 2.0], [0, 1, 2.0], (0, 0, 0.5), 0.01)


def test_nan_in_histograms_is_refused(point_32):
    bad = np.array(point_32.H)
    bad[3, 2, 1] = np.nan
    capture = Capture(bad, point_32.sensor_x, point_32.sensor_y, point_32.laser,
                      point_32.delta_t)
    for backend in ("numpy", "opencl"):
        with pytest.raises(CaptureError, match="NaN or inf"):
            reconstruct(capture, "rsd", backend=backend)


def test_too_few_bins_for_the_wavelength_are_refused(point_32):
    short = Capture(np.asarray(point_32.H)[:3], point_32.sensor_x, point_32.sensor_y,
                    point_32.laser, point_32.delta_t)
    with pytest.raises(CaptureError, match="more time bins"):
        reconstruct(short, "rsd")


def test_default_depths_span_what_the_time_window_can_reach(point_32):
    depths = depth_planes(point_32)
    assert depths[0] > 0 and depths[-1] <= point_32.t_end / 2 + 1e-12
    assert depths[0] < 0.5 < depths[-1]
    assert np.allclose(np.diff(depths), point_32.delta, rtol=0.05)


def test_an_empty_capture_gets_the_depths_its_time_window_can_reach(point_32):
    """With no signal to go by (all-zero H), the range is the geometric one: the nearest plane is
    the one whose longest hidden path (laser point to a wall corner's voxel, then to the opposite
    corner) just reaches t_start; nearer planes hold no recorded path."""
    late = Capture(np.zeros(point_32.H.shape, np.float32), point_32.sensor_x, point_32.sensor_y,
                   point_32.laser, point_32.delta_t, t_start=3.0)
    depths = depth_planes(late)
    z_near = depths[0]
    xs, ys = late.sensor_x, late.sensor_y
    longest = np.hypot(z_near, np.hypot(xs[-1], ys[-1])) + np.hypot(
        z_near, np.hypot(xs[-1] - xs[0], ys[-1] - ys[0]))
    assert z_near > 0.5 and longest == pytest.approx(3.0, abs=1e-6)
    assert depths[-1] == pytest.approx(late.t_end / 2)
    empty = Capture(np.zeros(point_32.H.shape, np.float32), point_32.sensor_x, point_32.sensor_y,
                    point_32.laser, point_32.delta_t)
    assert depth_planes(empty)[0] == pytest.approx(empty.delta)  # t_start = 0: from Δ


class CountingH:
    """An array-like H that counts how often each time bin is read."""

    def __init__(self, H):
        self.H, self.shape, self.reads = np.asarray(H), np.shape(H), np.zeros(len(H), int)

    def __getitem__(self, key):
        self.reads[key[0] if isinstance(key, tuple) else key] += 1
        return self.H[key]


@pytest.mark.parametrize("laser, nearest", [((0.0, 0.0), 0.25), ((0.3, -0.2), 0.08)])
def test_default_depths_start_where_the_capture_holds_signal(laser, nearest):
    """A point 0.5 m from the wall returns nothing before the path |x_l - p| + 0.5 m: the default
    nearest plane is the nearest depth any voxel could have sent that first return from (not Δ
    in the near field), still in front of the point, found in one pass over H. (An off-centre
    laser reaches the far corner's voxels by a longer path, so their planes start nearer.)"""
    capture = point_capture([(0.05, 0.1, 0.5)], wall_points=32, laser=laser)
    counting = CountingH(capture.H)
    wrapped = Capture(counting, capture.sensor_x, capture.sensor_y, capture.laser,
                      capture.delta_t, capture.t_start)
    depths = depth_planes(wrapped)
    assert np.array_equal(counting.reads, np.ones(capture.n_bins, int))  # read once, every bin
    assert depths[0] > nearest > 2 * capture.delta and depths[0] < 0.5 - 2 * capture.delta
    assert depths[-1] > 0.5
    # the nearest plane's shortest hidden path (to the voxel farthest from the laser, then
    # straight back to the wall) reaches the first return, less a bin: nearer voxels could not
    # have sent it
    xs, ys = capture.sensor_x, capture.sensor_y
    corners = np.array([(x, y) for x in xs[[0, -1]] for y in ys[[0, -1]]]) - capture.laser[:2]
    reach = np.hypot(*corners.T).max()
    first = np.flatnonzero(np.asarray(capture.H).sum(axis=(1, 2)))[0]
    t_first = capture.t_start + (first - 1) * capture.delta_t
    assert np.hypot(depths[0], reach) + depths[0] == pytest.approx(t_first, abs=1e-9)
    # a constant ambient floor on every bin does not move the range
    ambient = Capture(np.asarray(capture.H) + np.float32(0.05 * np.asarray(capture.H).max()),
                      capture.sensor_x, capture.sensor_y, capture.laser, capture.delta_t)
    assert np.allclose(depth_planes(ambient), depths)
    # a given z_min reads no bin of H
    counting.reads[:] = 0
    assert depth_planes(wrapped, z_min=0.2)[0] == 0.2 and not counting.reads.any()


# --- the options object ----------------------------------------------------------------------

def test_the_key_hashes_the_options_that_differ_from_their_defaults():
    import hashlib
    import json

    from zpnlos_cl import Options

    def expected(changed, defaults=2):  # the documented rule, written out here
        record = {"changed": changed, "defaults": defaults}
        text = json.dumps(record, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    assert Options().key() == expected({})
    assert Options.build(lens="bzp", storage="auto", cycles=None, planes=None,
                         first_bounce="auto").key() == expected({})
    assert Options.build(cycles=0).key() == expected({"cycles": 0.0})  # the paper's, pinned
    assert Options.build(lens="PZP", bits=2, planes=4).key() == expected({"lens": "pzp",
                                                                          "planes": 4})
    assert Options.build(lens="pzp", bits=3, x_range=(-0.5, 0.5), memory_budget="1MB").key() == \
        expected({"bits": 3, "lens": "pzp", "memory_budget": 1_000_000, "x_range": [-0.5, 0.5]})
    assert Options.build(sampling="NATIVE").key() == expected({"sampling": "native"})
    assert Options.build(sampling="auto", storage="auto").key() == expected({})  # defaults


def test_a_key_made_under_the_old_defaults_is_not_taken_as_done():
    """Revision 1 keyed the bare changed options; the same options now mean a pulse and a
    gated first bounce, so no output keyed the old way matches a key of today."""
    import hashlib
    import json

    from zpnlos_cl import Options
    from zpnlos_cl.pipeline.options import DEFAULTS_REVISION

    def old_key(changed):  # how revision 1 keyed an output
        return hashlib.sha256(json.dumps(changed, sort_keys=True,
                                         separators=(",", ":")).encode()).hexdigest()

    assert DEFAULTS_REVISION == 2
    for options in (Options(), Options.build(lens="rsd"), Options.build(cycles=0, planes=8)):
        assert options.key() != old_key(options.changed())


def test_options_round_trip_through_plain_values():
    from zpnlos_cl import Lens, Options

    options = Options.build(Lens("pzp", bits=4), cycles=4, depths=[0.3, 0.5], sampling=0.02,
                            y_range=[0.1, -0.0 + 0.4], memory_budget="64MiB", laser=1)
    assert Options.from_dict(options.as_dict()) == options
    assert Options.from_dict(options.changed()) == options
    assert options.depths == (0.3, 0.5) and options.memory_budget == 64 * 2**20
    assert options.resolved_lens == Lens("pzp", bits=4)


def command_line_for_every_option():
    """(argv, values): a non-default value for every option that has a flag."""
    values = dict(lens="pzp", bits=3, packed=False, storage="spatial", backend="numpy",
                  wavelength_delta=5.0, cycles=3.0, frequencies="window", z_min=0.2, z_max=0.9,
                  planes=7, z_auto=True, x_range=(-0.4, 0.3), y_range=(-0.2, 0.1),
                  sampling="native", laser=1, memory_budget=5 * 10**6, tolerance=0.02,
                  pulse_sum="per-frequency", t_range=(0.3, 2.7), first_bounce="keep",
                  subtract_background=True)
    argv = ["--lens", "pzp", "--bits", "3", "--unpacked", "--storage", "spatial", "--backend",
            "numpy", "--wavelength-delta", "5", "--cycles", "3", "--frequencies", "window",
            "--z-min", "0.2", "--z-max", "0.9", "--planes", "7", "--z-auto", "--x-range", "-0.4",
            "0.3", "--y-range", "-0.2", "0.1", "--sampling", "native", "--laser", "1",
            "--memory-budget", "5MB", "--tolerance", "0.02", "--pulse-sum",
            "per-frequency", "--t-range", "0.3", "2.7", "--keep-first-bounce",
            "--subtract-background"]
    return argv, values


@pytest.mark.parametrize("command", ["reconstruct", "plan", "batch"])
def test_the_commands_flags_are_the_options_fields(command):
    from zpnlos_cl import Options
    from zpnlos_cl.apps.cli.main import build_parser
    from zpnlos_cl.pipeline.options import option_fields

    argv, values = command_line_for_every_option()
    positional = {"reconstruct": ["c.h5", "-o", "r.h5"], "plan": ["c.h5"],
                  "batch": ["c.h5", "-o", "out"]}[command]
    args = build_parser().parse_args([command, *positional, *argv])
    assert Options.from_args(args) == Options.build(**values)
    flagged = {f.name for f in option_fields() if f.metadata["flag"] is not None}
    # not given above: the other of the wavelength pair, the trimmed lens's window, the FFT
    assert flagged - set(values) == {"wavelength_m", "window", "fft"}
    unset = build_parser().parse_args([command, *positional])
    assert Options.from_args(unset) == Options()  # unset flags take the library's defaults


def test_the_names_the_options_accept_are_the_libraries():
    from zpnlos_cl.backends import BACKENDS
    from zpnlos_cl.backends.opencl.fft import FFT_LIBRARIES
    from zpnlos_cl.pipeline.options import BACKEND_NAMES, FFT_NAMES

    assert BACKEND_NAMES == BACKENDS and FFT_NAMES == FFT_LIBRARIES


@pytest.mark.parametrize("kwargs, message", [
    (dict(colour=1), "unknown reconstruction option"),
    (dict(planes=2.5), "planes must be a whole number"),
    (dict(laser=-1), "laser must be a whole number >= 0"),
    (dict(memory_budget="lots"), "is not a size"),
    (dict(depths=[0.5], planes=3), "depths or z_min/z_max/planes, not both"),
    (dict(backend="numpy", fft="vkfft"), "OpenCL backend only"),
    (dict(x_range=(1, 0)), "from the smaller value to the larger"),
])
def test_options_are_refused_where_they_are_built(kwargs, message):
    from zpnlos_cl import Options

    with pytest.raises(OptionError, match=message):
        Options.build(**kwargs)
