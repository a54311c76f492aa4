"""The transient renderer and the built-in scenes: transport, backends, noise, ground truth."""

import json

import numpy as np
import pytest

from zpnlos_cl import OptionError, correlation, reconstruct, render
from zpnlos_cl.synth.scenes import (depth_from_info, points_scene, sample_scene, scene,
                                    triangle_areas)


def expected_transient(point, normal, area, capture):
    """Bin and weight of one sample at every wall pixel, from the model's formula written out."""
    point, normal = np.asarray(point, float), np.asarray(normal, float)
    normal = normal / np.linalg.norm(normal)
    xs, ys = np.meshgrid(capture.sensor_x, capture.sensor_y)
    to_laser = capture.laser - point
    d_l = np.linalg.norm(to_laser)
    to_wall = np.stack([xs - point[0], ys - point[1], -np.full_like(xs, point[2])], axis=-1)
    d_s = np.linalg.norm(to_wall, axis=-1)
    cos_wall_l, cos_surface_l = point[2] / d_l, normal @ to_laser / d_l
    cos_surface_s, cos_wall_s = (to_wall @ normal) / d_s, point[2] / d_s
    weight = area * cos_wall_l * cos_surface_l * cos_surface_s * cos_wall_s / (d_l**2 * d_s**2)
    bins = np.rint((d_l + d_s - capture.t_start) / capture.delta_t).astype(int)
    return bins, np.where(cos_surface_s > 0, weight, 0.0)


@pytest.mark.parametrize("backend, rtol", [("numpy", 1e-6), ("opencl", 2e-5)])
def test_point_histogram_peaks_at_its_path_length(backend, rtol):
    point, normal, area = (0.1, -0.05, 0.6), (0.8, 0.0, -0.6), 2e-4
    capture = render(points_scene([point], [normal], area), wall_points=16, wall_size=1.0,
                     backend=backend)
    H = np.asarray(capture.H)
    bins, weight = expected_transient(point, normal, area, capture)
    lit = weight > 0
    assert 0 < lit.sum() < lit.size  # the tilted sample faces part of the wall only
    iy, ix = np.nonzero(lit)
    assert np.array_equal(H.argmax(axis=0)[lit], bins[lit])
    np.testing.assert_allclose(H[bins[lit], iy, ix], weight[lit], rtol=rtol)
    np.testing.assert_allclose(H.sum(axis=0), weight, rtol=rtol, atol=0)  # nothing elsewhere
    assert np.all(H[:, ~lit] == 0)


def test_samples_facing_away_from_the_laser_are_culled():
    facing = points_scene([(0.0, 0.1, 0.5)])
    both = points_scene([(0.0, 0.1, 0.5), (0.1, 0.0, 0.5)], [(0, 0, -1), (0, 0, 1)])
    a = render(facing, wall_points=8, backend="numpy", n_bins=200, t_start=0.9)
    b = render(both, wall_points=8, backend="numpy", n_bins=200, t_start=0.9)
    assert np.array_equal(a.H, b.H)
    with pytest.raises(OptionError, match="faces the laser"):
        render(points_scene([(0.0, 0.0, 0.5)], [(0, 0, 1)]), wall_points=8)


@pytest.mark.parametrize("name, points", [("R", 32), ("cube", 24), ("chair", 16), ("nlos", 16)])
def test_opencl_renderer_matches_numpy(device, name, points):
    ref = render(name, wall_points=points, backend="numpy")
    got = render(name, wall_points=points, device=device)
    H_ref, H_got = np.asarray(ref.H), np.asarray(got.H)
    assert H_got.dtype == np.float32 and H_got.shape == H_ref.shape
    # float32 paths move an occasional sample into the neighbouring bin; nothing else differs
    assert np.abs(H_got - H_ref).sum() / H_ref.sum() < 2e-4
    np.testing.assert_allclose(H_got.sum(axis=0), H_ref.sum(axis=0), rtol=1e-5, atol=1e-12)


def test_fixed_seed_reproduces_a_noisy_capture_exactly():
    options = dict(wall_points=16, backend="numpy", photons=2e5, ambient=0.01)
    a = np.asarray(render("R", seed=7, **options).H)
    b = np.asarray(render("R", seed=7, **options).H)
    c = np.asarray(render("R", seed=8, **options).H)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert np.array_equal(a, np.rint(a)) and a.min() >= 0  # photon counts
    expected = 2e5 + 0.01 * a.size
    assert abs(a.sum() - expected) < 5 * np.sqrt(expected)


def test_noiseless_render_is_reproducible_and_seed_moves_the_samples():
    a = np.asarray(render("cube", wall_points=16, backend="numpy", seed=1).H)
    b = np.asarray(render("cube", wall_points=16, backend="numpy", seed=1).H)
    c = np.asarray(render("cube", wall_points=16, backend="numpy", seed=2).H)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert abs(a.sum() - c.sum()) / a.sum() < 0.02  # the same surfaces, sampled differently


def test_default_bins_resolve_the_wavelength_and_just_hold_the_scene():
    capture = render("R", wall_points=32, backend="numpy")
    wavelength = 4 * capture.delta
    assert capture.delta_t <= wavelength / 6
    H = np.asarray(capture.H)
    per_bin = H.sum(axis=(1, 2))
    lit = np.nonzero(per_bin)[0]
    # empty margins of about two wavelengths on both sides, no more
    for margin in (lit[0], capture.n_bins - 1 - lit[-1]):
        assert wavelength <= margin * capture.delta_t <= 3 * wavelength
    assert 2 * 1.0 - capture.delta_t < capture.t_start + lit[0] * capture.delta_t


def test_sampling_covers_each_surface_by_its_area():
    for name in ("R", "nlos", "cube", "chair"):
        built = scene(name)
        samples = sample_scene(built, 0.01, np.random.default_rng(0))
        assert samples.areas.sum() == pytest.approx(triangle_areas(built.triangles).sum())
        np.testing.assert_allclose(np.linalg.norm(samples.normals, axis=1), 1.0)
        assert np.all(samples.points[:, 2] > 0)


def test_letters_face_the_wall_at_their_recorded_depths():
    info = render("nlos", wall_points=64, backend="numpy").scene_info
    letters = info["geometry"]["letters"]
    assert [item["letter"] for item in letters] == ["N", "L", "O", "S"]
    depths = [item["depth_m"] for item in letters]
    assert depths == sorted(depths) and len(set(depths)) == 4
    assert info["geometry"]["focus_depths_m"] == depths
    depth = depth_from_info(info)
    assert set(np.unique(depth[~np.isnan(depth)]).round(9)) == set(depths)
    samples = sample_scene(scene("nlos"), 0.02, np.random.default_rng(0))
    np.testing.assert_allclose(samples.normals, np.tile([0, 0, -1.0], (len(samples), 1)))


def test_letter_r_reads_with_x_right_and_y_up():
    capture = render("R", wall_points=64, backend="numpy")
    mask = ~np.isnan(depth_from_info(capture.scene_info))

    def covered(x, y):
        return mask[np.argmin(abs(capture.sensor_y - y)), np.argmin(abs(capture.sensor_x - x))]

    assert covered(-0.19, 0.3) and covered(-0.19, -0.3)  # the stem on the left
    assert covered(0.19, -0.3) and not covered(0.19, 0.3)  # the leg lower right, no arm above
    assert covered(0.12, 0.175)  # the bowl's right side
    rows = np.nonzero(mask.any(axis=1))[0]
    height = (rows[-1] - rows[0] + 1) * capture.delta
    assert 0.6 <= height <= 0.8
    assert set(np.unique(depth_from_info(capture.scene_info)[mask])) == {1.0}


def test_cube_is_turned_15_degrees_about_the_vertical():
    capture = render("cube", wall_points=64, backend="numpy")
    depth = depth_from_info(capture.scene_info)
    row = depth[32][~np.isnan(depth[32])]  # the faces seen along a row through the middle
    slope = np.median(np.diff(row)) / capture.delta  # mostly the front face
    assert capture.scene_info["geometry"]["rotation_y_deg"] == 15.0
    assert abs(abs(np.degrees(np.arctan(slope))) - 15.0) < 1.0
    nearest_edge = 1.0 - 0.2 * (np.cos(np.radians(15)) + np.sin(np.radians(15)))
    assert np.nanmin(depth) == pytest.approx(nearest_edge, abs=0.02)


def test_chair_is_built_from_boxes_and_cylinders():
    parts = scene("chair").info["parts"]
    kinds = {part["kind"] for part in parts}
    assert kinds == {"box", "cylinder"}
    assert {"seat", "backrest", "column"} <= {part["name"] for part in parts}
    assert sum(part["name"].startswith("leg") for part in parts) == 5


def test_mesh_scene_reads_a_wavefront_obj(tmp_path):
    obj = tmp_path / "square.obj"
    obj.write_text("# a 0.4 m square 0.9 m from the wall, facing it\n"
                   "v -0.2 -0.2 0.9\nv -0.2 0.2 0.9\nv 0.2 0.2 0.9\nv 0.2 -0.2 0.9\n"
                   "vn 0 0 -1\nf 1//1 2//1 3//1 4//1\n")
    capture = render(f"mesh:{obj}", wall_points=16, wall_size=1.0, backend="numpy")
    depth = depth_from_info(capture.scene_info)
    assert np.nanmin(depth) == np.nanmax(depth) == 0.9
    assert np.count_nonzero(~np.isnan(depth)) == 36  # 6 x 6 pixel centres of 62.5 mm inside
    assert capture.scene_info["geometry"]["triangles"] == 2
    assert np.asarray(capture.H).sum() > 0


@pytest.mark.parametrize("text, message", [
    ("v 0 0 1\nv 1 0 1\nf 1 2 3\n", "cannot read"),
    ("v 0 0 1\nv 1 0 1\nv 0 1 1\n", "no faces"),
    ("v 0 0 -1\nv 1 0 1\nv 0 1 1\nf 1 2 3\n", "in front of the wall"),
])
def test_bad_mesh_gives_one_clear_error(tmp_path, text, message):
    obj = tmp_path / "bad.obj"
    obj.write_text(text)
    with pytest.raises(OptionError, match=message) as error:
        render(f"mesh:{obj}", wall_points=8)
    assert "\n" not in str(error.value)
    with pytest.raises(OptionError, match="does not exist"):
        render(f"mesh:{tmp_path / 'missing.obj'}", wall_points=8)


@pytest.mark.parametrize("options, message", [
    ({"scene": "teapot"}, "unknown scene"),
    ({"wall_points": 1}, "wall_points"),
    ({"wall_size": -2.0}, "wall_size"),
    ({"ambient": 0.5}, "photon budget"),
    ({"photons": 0}, "photons"),
    ({"bins_per_wavelength": 1}, "bins_per_wavelength"),
    ({"backend": "cuda"}, "unknown backend"),
])
def test_bad_render_options_give_one_clear_error(options, message):
    options = {"scene": "R", "wall_points": 8, **options}
    with pytest.raises(OptionError, match=message) as error:
        render(options.pop("scene"), **options)
    assert "\n" not in str(error.value)


def test_scene_info_is_json_with_the_geometry_and_the_options():
    capture = render("R", wall_points=16, backend="numpy", photons=1e4)
    info = json.loads(json.dumps(capture.scene_info, allow_nan=False))
    assert info["scene"] == "R" and info["geometry"]["depth_m"] == 1.0
    assert len(info["geometry"]["triangles_m"]) == len(scene("R").triangles)
    assert info["wall"] == {"size_m": 2.0, "points": 16}
    assert info["noise"]["photons"] == 1e4 and info["seed"] == 0
    assert "no occlusion" in info["model"]


def test_rendered_r_reconstructed_with_rsd_shows_the_letter_at_its_depth(device):
    capture = render("R", wall_points=64, device=device)
    spacing = capture.delta
    depths = 1.0 + spacing * np.arange(-10, 11)
    recon = reconstruct(capture, "rsd", cycles=4, depths=depths, device=device, sampling="native")
    peak = int(np.argmax(recon.volume.reshape(len(depths), -1).max(axis=1)))
    assert abs(depths[peak] - 1.0) <= spacing
    mask = ~np.isnan(depth_from_info(capture.scene_info))
    focus = correlation(recon.volume[10], mask)
    assert focus > 0.85  # measured 0.90 on PoCL
    # the pulse gates depth: ±0.3 m away the letter is gone (measured 2.6 % and 0.5 % of the
    # focus plane's peak; its shape is still there, so this is a test of brightness: the
    # window's DFT bins, of period 1.67 m, wrapped light into the far plane at 2.7 %)
    defocused = max(recon.volume[0].max(), recon.volume[-1].max())
    assert defocused < 0.05 * recon.volume[10].max()
