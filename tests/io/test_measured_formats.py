"""The measured captures of Wu et al. 2021 (1.43 km), Xiao et al. (18 m) and Ahn et al. 2019
(ConvNLOS), each read the way its authors' code reads it, from files written in that layout
(``measured_files``): a planted point lands at its wall position (as the authors' figures draw
the wall: x to the right, y up) and its path (t_start and the bin width both), the stated jitter
is kept, malformed files are refused in one line with exit 2 and no output, and the real files
on disk (when there) are read and described."""

import json

import numpy as np
import pytest
from measured_files import (
    DATA,
    C,
    ahn_5d,
    ahn_confocal,
    confocal_point_H,
    wu_axis,
    wu_fields,
    xiao_axis,
    xiao_sig,
)
from test_formats import (
    DT,
    MAT_VERSIONS,
    analytic_H,
    axes,
    focuses_on_both_points,
    save,
)

from zpnlos_cl import CaptureError, MultiLaserCapture
from zpnlos_cl.apps.cli.main import main
from zpnlos_cl.io.formats import open_capture, read_capture

BIN_32PS = 32e-12 * C


def earliest_return(capture):
    """(x, y, t) of the first count in a confocal capture of one point: the centre of the wall
    points whose count comes first (those nearest the point, around the point under it), and
    that path, 2z."""
    H = np.asarray(capture.H)
    first = np.where(H.any(0), H.argmax(0), H.shape[0])  # first non-zero bin (one count each)
    iy, ix = np.nonzero(first == first.min())
    return (np.mean(capture.sensor_x[ix]), np.mean(capture.sensor_y[iy]),
            capture.t_start + first.min() * capture.delta_t)


def assert_planted(capture, point, H, x, y):
    np.testing.assert_array_equal(np.asarray(capture.H), H)
    np.testing.assert_allclose(capture.sensor_x, x, atol=1e-12)
    np.testing.assert_allclose(capture.sensor_y, y, atol=1e-12)
    fx, fy, ft = earliest_return(capture)
    assert (fx, fy) == pytest.approx(point[:2], abs=1e-9)
    assert abs(ft - 2 * point[2]) <= capture.delta_t / 2


# --- Wu et al. 2021: sig_in (x from +width, y up, t), timeRes s, width, pulsewidth ps -----------

@pytest.mark.parametrize("version", MAT_VERSIONS)
def test_wu_sig_in_is_x_reversed_y_up_t_with_bins_of_time_res(tmp_path, capsys, version):
    width, n = 0.35, 15
    x = y = wu_axis(width, n)
    point = (x[10], y[4], 0.3)  # (0.15, -0.15): off-centre, so a flip or a swap moves it
    H = confocal_point_H(x, y, point, 160, BIN_32PS)
    fields = wu_fields(H, width, 32e-12)
    fields["sig_in"][3, 7, 5] = -0.6  # a negative count, as H.mat holds: the code sets it to 0
    read = open_capture(save(tmp_path / "H.mat", fields, version))
    assert read.format == "MAT_WU2021"
    capture = read.capture
    assert capture.confocal and capture.t_start == 0.0
    assert capture.delta_t == pytest.approx(BIN_32PS, rel=1e-12)
    assert_planted(capture, point, H, x, y)
    assert capture.scene_info["system_jitter_fwhm_ps"] == pytest.approx(794.45)
    assert capture.scene_info["system_jitter_fwhm_m"] == pytest.approx(794.45e-12 * C)
    assert capture.scene_info["beam_radius_m"] == pytest.approx(0.14)
    assert "negative counts set to 0" in read.conventions["preprocessing"]
    assert capture.scene_info["wall_return_in_file"] is False
    with pytest.raises(CaptureError, match="--wall-size is only for"):
        read_capture(tmp_path / "H.mat", wall_size=1.0)
    assert main(["info", str(tmp_path / "H.mat")]) == 0
    shown = capsys.readouterr().out
    assert "MAT_WU2021" in shown and "jitter        794.5 ps FWHM" in shown


def test_wu_capture_reconstructs_its_points_at_their_places(tmp_path):
    x = y = wu_axis(0.5, 21)  # spacing 0.05, the analytic captures' Δ
    H = analytic_H(x, y, None)
    capture = read_capture(save(tmp_path / "m.mat", wu_fields(H, 0.5, DT / C), "v5"))
    focuses_on_both_points(capture)


# --- Xiao et al. 18 m: sig (y up, x, t), the code's 0.82 m wall and 32 ps ----------------------

@pytest.mark.parametrize("version", MAT_VERSIONS)
def test_xiao_sig_is_y_up_x_t_on_the_codes_wall_and_bins(tmp_path, version):
    x = y = xiao_axis(0.82, 32)
    point = (x[24], y[9], 0.35)
    H = confocal_point_H(x, y, point, 128, BIN_32PS)
    read = open_capture(save(tmp_path / "4.mat", {"sig": xiao_sig(H)}, version))
    assert read.format == "MAT_XIAO18M" and read.capture.confocal
    assert read.capture.t_start == 0.0
    assert read.capture.delta_t == pytest.approx(BIN_32PS, rel=1e-12)
    assert_planted(read.capture, point, H, x, y)
    assert "32 ps" in read.conventions["bin_width_source"]
    assert "0.82 m (the code's wall_size)" in read.conventions["wall"]


def test_xiao_wall_size_and_bin_width_can_be_given(tmp_path):
    x = y = xiao_axis(0.5, 12)
    point = (x[8], y[3], 0.3)
    H = confocal_point_H(x, y, point, 100, 0.012)
    capture = read_capture(save(tmp_path / "s.mat", {"sig": xiao_sig(H)}, "v5"), wall_size=0.5,
                           bin_width=0.012)
    assert capture.delta_t == 0.012
    assert_planted(capture, point, H, x, y)


# --- Ahn et al. 2019: NLOSDATA, confocal (N, N, T) or 5-D (n_l, n_s, T), times and delta (m) --

def test_ahn_confocal_transient_follows_l_and_starts_at_times_1(tmp_path):
    x = y = np.linspace(-0.35, 0.35, 15)
    point = (x[3], y[11], 0.4)  # (-0.2, 0.2)
    delta, t_start = 0.0192, 0.0012  # the release's 64 ps bins, its times(1)
    H = confocal_point_H(x, y, point, 90, delta, t_start)
    read = open_capture(save(tmp_path / "TX_transient.mat",
                             ahn_confocal(H, x, y, z_wall=1.08, delta=delta, t_start=t_start),
                             "v5"))
    assert read.format == "MAT_CONVNLOS" and read.capture.confocal
    assert read.capture.t_start == pytest.approx(t_start, abs=1e-15)
    assert read.capture.delta_t == pytest.approx(delta)
    assert_planted(read.capture, point, H, x, y)
    assert read.capture.scene_info["target_dist_m"] == pytest.approx(1.08)


def test_ahn_5d_transient_is_one_capture_per_illumination_point(tmp_path):
    x, y = axes()  # 20 x 16: a swapped axis cannot fit
    lasers = [(x[4], y[10], 0.0), (x[15], y[3], 0.0)]
    Hs = [analytic_H(x, y, laser, t_start=0.05, n_bins=140) for laser in lasers]
    path = save(tmp_path / "five.mat",
                ahn_5d(Hs, x, y, lasers, z_wall=0.8, delta=DT, t_start=0.05), "v5")
    capture = read_capture(path)
    assert isinstance(capture, MultiLaserCapture) and len(capture) == 2
    for one, H, laser in zip(capture, Hs, lasers):
        np.testing.assert_array_equal(np.asarray(one.H), H)
        np.testing.assert_allclose(one.sensor_x, x, atol=1e-12)
        np.testing.assert_allclose(one.sensor_y, y, atol=1e-12)
        np.testing.assert_allclose(one.laser, laser, atol=1e-12)
        assert one.t_start == pytest.approx(0.05) and one.delta_t == pytest.approx(DT)
    focuses_on_both_points(capture[0])


# --- malformed files: one line, exit 2, no output ----------------------------------------------

def wu_good():
    x = wu_axis(0.35, 8)
    return wu_fields(confocal_point_H(x, x, (0.05, 0.05, 0.3), 64, BIN_32PS), 0.35, 32e-12)


def ahn_good():
    x = np.linspace(-0.35, 0.35, 8)
    return ahn_confocal(confocal_point_H(x, x, (0.05, 0.05, 0.3), 64, 0.0192, 0.0012), x, x,
                        z_wall=1.08, delta=0.0192, t_start=0.0012)


def edited(make, name, value):
    fields = make()
    target = fields.get("NLOSDATA", fields)
    if value is None:
        del target[name]
    else:
        target[name] = value(target[name]) if callable(value) else value
    return fields


BAD = [
    ("wu missing timeRes", lambda: edited(wu_good, "timeRes", None), (), "'timeRes' is missing"),
    ("wu 2-D sig_in", lambda: edited(wu_good, "sig_in", lambda a: a[:, :, 0]), (), "1 time bin"),
    ("wu non-square", lambda: edited(wu_good, "sig_in", lambda a: a[:6]), (), "6x8 wall points"),
    ("wu timeRes in ps", lambda: edited(wu_good, "timeRes", 32.0), (), "picoseconds?"),
    ("wu pulsewidth in s", lambda: edited(wu_good, "pulsewidth", 7.9e-10), (),
     "give the jitter in picoseconds"),
    ("wu width in mm", lambda: edited(wu_good, "width", 425.0), (), "millimetres"),
    ("xiao 2-D sig", lambda: {"sig": np.ones((8, 8))}, (), "1 time bin"),
    ("xiao non-square", lambda: {"sig": np.ones((8, 6, 64))}, (), "8x6 wall points"),
    ("xiao wall in mm", lambda: {"sig": np.ones((8, 8, 64))}, ("--wall-size", "820"),
     "millimetres"),
    ("ahn missing times", lambda: edited(ahn_good, "times", None), (),
     "'NLOSDATA.times' is missing"),
    ("ahn l of the wrong shape", lambda: edited(ahn_good, "l", lambda a: a[:60]), (),
     "NLOSDATA.l has shape (60, 3)"),
    ("ahn delta in seconds", lambda: edited(ahn_good, "delta", 6.4e-11), (),
     "looks like seconds"),
    ("ahn times in seconds", lambda: edited(ahn_good, "times", lambda t: t / C), (),
     "not evenly spaced by delta"),
    ("ahn wall not a plane", lambda: edited(ahn_good, "l", lambda a: a + [0, 0, 0.01] * (
        np.arange(len(a))[:, None] % 2)), (), "does not lie on the wall plane"),
]


@pytest.mark.parametrize("name, make, flags, words", BAD, ids=[b[0] for b in BAD])
def test_each_malformed_file_is_one_line_exit_2_and_no_output(tmp_path, capsys, name, make,
                                                             flags, words):
    path = save(tmp_path / "bad.mat", make(), "v5")
    out = tmp_path / "out.h5"
    assert main(["reconstruct", str(path), "-o", str(out), "--backend", "numpy", "--quiet",
                 *flags]) == 2
    error = capsys.readouterr().err.strip()
    assert "\n" not in error and "Traceback" not in error, error
    assert words in error, error
    assert not out.exists() and list(tmp_path.iterdir()) == [path]


# --- the releases' own files (absent in CI) -----------------------------------------------------

REAL = [("wu/H.mat", "MAT_WU2021", (64, 64, 512), 32.0),
        ("wu/mannequin.mat", "MAT_WU2021", (64, 64, 512), 32.0),
        *[(f"xiao/{k}.mat", "MAT_XIAO18M", (32, 32, 512), 32.0) for k in range(1, 6)],
        ("ahn/2019_transient.mat", "MAT_CONVNLOS", (51, 51, 223), 0.0192 / C * 1e12),
        ("ahn/TX_transient.mat", "MAT_CONVNLOS", (51, 51, 226), 0.0192 / C * 1e12),
        ("ahn/bunny_transient.mat", "MAT_CONVNLOS", (64, 64, 300), 0.0048 / C * 1e12),
        ("ahn/toy_transient.mat", "MAT_CONVNLOS", (26, 26, 223), 0.0192 / C * 1e12)]


@pytest.mark.skipif(not DATA.is_dir(), reason="the releases' files are not on this machine")
@pytest.mark.parametrize("name, fmt, shape, bin_ps", REAL, ids=[r[0] for r in REAL])
def test_the_releases_files_are_read_and_described(capsys, name, fmt, shape, bin_ps):
    path = DATA / name
    if not path.exists():
        pytest.skip(f"{path} is not on this machine")
    assert main(["info", str(path), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["format"] == fmt and info["confocal"] and info["lasers"] == 0
    assert (info["wall_points"]["x"], info["wall_points"]["y"], info["bins"]) == shape
    assert info["bin_width_ps"] == pytest.approx(bin_ps, rel=1e-6)
    assert not info["device_paths_included"]
    assert "no wall return in the file" in info["conventions"]["bounces"]
    assert main(["info", str(path)]) == 0
    assert fmt in capsys.readouterr().out
    capture = read_capture(path)  # gated: no light in the first 0.5 m of path, none of the wall
    assert not np.asarray(capture.H[:int(0.5 / capture.delta_t)]).any()
    assert capture.scene_info["wall_return_in_file"] is False
