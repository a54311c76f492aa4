"""Depth from the signal: ``z_auto`` finds the depths that hold the capture's
hidden-scene light, after the first bounce and above the noise floor, with a margin.

Specifications: it never cuts an object away (the paper's scenes, clean and with Poisson noise
on an ambient floor, and with a bright first bounce); it ignores the first bounce and a window
longer than the scene; it falls back to the window's reach where H holds no light.
"""

import warnings

import numpy as np
import pytest

from zpnlos_cl import Capture, point_capture, reconstruct
from zpnlos_cl.errors import OptionError, ZpnlosWarning
from zpnlos_cl.synth.rendering import render
from zpnlos_cl.synth.scenes import scene
from zpnlos_cl.volume.depths import depth_planes, depth_range

SCENES = ("R", "nlos", "cube", "chair")
NOISE = {"clean": {}, "1e5 photons": dict(photons=1e5),
         "1e4 photons": dict(photons=1e4, ambient=0.05),
         "1e3 photons": dict(photons=1e3, ambient=0.2)}


def object_depths(name):
    """Nearest and farthest depth of a built-in scene's surfaces, metres."""
    z = scene(name).triangles[..., 2]
    return float(z.min()), float(z.max())


def with_first_bounce(capture, gain=1e3):
    """The capture plus first-bounce light: at each wall point, from the hidden path
    |x_l − x_s| on (the wall plane itself), a peak ``gain`` times the scene's brightest bin
    falling off over four bins, strongest near the laser spot."""
    H = np.array(capture.H, dtype=np.float32)
    xs, ys = np.meshgrid(capture.sensor_x, capture.sensor_y)
    wall_path = np.hypot(xs - capture.laser[0], ys - capture.laser[1])
    first = np.rint((wall_path - capture.t_start) / capture.delta_t).astype(int)
    iy, ix = np.indices(first.shape)
    peak = gain * H.max() * np.exp(-wall_path ** 2 / 0.02)
    for lag, amplitude in enumerate((1.0, 0.3, 0.1, 0.03, 0.01)):
        k = first + lag
        inside = (k >= 0) & (k < capture.n_bins)
        H[k[inside], iy[inside], ix[inside]] += (amplitude * peak[inside]).astype(np.float32)
    return Capture(H, capture.sensor_x, capture.sensor_y, capture.laser, capture.delta_t,
                   capture.t_start)


@pytest.mark.parametrize("noise", NOISE)
@pytest.mark.parametrize("name", SCENES)
def test_z_auto_keeps_every_object_of_the_paper_scenes(device, name, noise):
    """At 10³ photons (one per wall point, on 20 times as many ambient ones) the light is too
    faint to trust (the cube's and the chair's far parts stay below the floor): the window's
    reach, with a warning. Otherwise a range inside the window's that holds the object."""
    capture = render(name, wall_points=32, device=device, **NOISE[noise])
    window = depth_range(capture, signal=False)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ZpnlosWarning)
        near, far = depth_range(capture, auto=True)
    faint = [w for w in caught if "too faint" in str(w.message)]
    lo, hi = object_depths(name)
    assert window[0] <= near <= lo and hi <= far <= window[1]
    if noise == "1e3 photons":
        assert faint and (near, far) == window
    else:
        assert not faint and far < window[1]


@pytest.mark.parametrize("noise", ["clean", "1e4 photons"])
@pytest.mark.parametrize("name", SCENES)
def test_a_window_longer_than_the_scene_does_not_lengthen_the_auto_range(device, name, noise):
    """Bins after the scene's light hold nothing or only the ambient floor's noise."""
    capture = render(name, wall_points=32, device=device, n_bins=600, **NOISE[noise])
    lo, hi = object_depths(name)
    near, far = depth_range(capture, auto=True)
    assert near <= lo and hi <= far < hi + 0.8  # measured: at most 0.77 m beyond (nlos, clean)
    assert depth_range(capture)[1] > 9.0  # what the window alone can reach


@pytest.mark.parametrize("name", ["R", "cube"])
def test_a_bright_first_bounce_is_not_taken_for_the_scene(device, name):
    plain = render(name, wall_points=32, device=device, t_start=0.0, n_bins=150)
    bright = with_first_bounce(plain)
    assert np.asarray(bright.H).max() > 100 * np.asarray(plain.H).max()
    assert depth_range(bright, auto=True) == depth_range(plain, auto=True)
    lo, hi = object_depths(name)
    near, far = depth_range(bright, auto=True)
    assert near <= lo and hi <= far
    # the first significant bin of the plain default is the first bounce here
    assert depth_range(bright)[0] == pytest.approx(bright.delta)


def test_a_faint_far_reflector_behind_a_bright_near_one_is_kept():
    """The far point returns 10⁻⁴ of the near one's light (a tenth of the fraction that marks
    the default's first signal): what follows the core needs only to stand above the noise."""
    capture = point_capture([(0.0, 0.0, 0.3), (0.2, 0.1, 1.5)], [1.0, 0.05], wall_points=32,
                            n_bins=900)
    H = np.asarray(capture.H)
    times = capture.times()
    assert H[times > 2.9].sum() < 1e-3 * H.sum()
    near, far = depth_range(capture, auto=True)
    assert near <= 0.3 and 1.5 <= far < 2.0


def test_z_auto_removes_the_device_paths():
    point = (0.05, 0.1, 0.6)
    capture = point_capture([point], wall_points=32, n_bins=400,
                            devices=((0.0, -0.5, -1.0), (0.2, 0.0, -1.2)))
    near, far = depth_range(capture, auto=True)
    assert near <= 0.6 <= far < 0.6 + 1.0


def test_without_light_z_auto_keeps_the_window_reach(point_32):
    rng = np.random.default_rng(3)
    ambient = rng.poisson(2.0, point_32.H.shape).astype(np.float32)
    for H in (np.zeros(point_32.H.shape, np.float32), ambient):
        capture = Capture(H, point_32.sensor_x, point_32.sensor_y, point_32.laser,
                          point_32.delta_t)
        assert depth_range(capture, auto=True) == depth_range(capture, signal=False)


def test_z_auto_reconstructs_the_letter_at_its_depth(device):
    capture = render("R", wall_points=32, device=device, n_bins=300)
    recon = reconstruct(capture, "rsd", cycles=4, z_auto=True, device=device)
    assert recon.depth_source == "z_auto" and recon.summary()["depth_source"] == "z_auto"
    assert recon.z[0] < 1.0 < recon.z[-1] < 2.0
    peak = recon.z[int(np.argmax(recon.volume.reshape(len(recon.z), -1).max(axis=1)))]
    assert abs(peak - 1.0) <= 2 * capture.delta
    assert len(recon.z) < len(depth_planes(capture))


def test_z_auto_fills_only_the_ends_not_given(point_32):
    near, far = depth_range(point_32, auto=True)
    assert depth_planes(point_32, z_min=0.3, z_auto=True)[[0, -1]] == pytest.approx([0.3, far])
    assert depth_planes(point_32, z_max=0.7, z_auto=True)[[0, -1]] == pytest.approx([near, 0.7])
    with pytest.raises(OptionError, match="depths or z_auto, not both"):
        reconstruct(point_32, "rsd", depths=[0.4], z_auto=True, backend="numpy")


def test_batches_take_z_auto():
    from zpnlos_cl.pipeline.options import Options

    assert "z_auto" not in Options.build().changed()  # earlier batches' keys are unchanged
    assert Options.build(z_auto=True).changed()["z_auto"] is True
