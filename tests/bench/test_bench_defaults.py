"""The fast-defaults benchmark's pieces: the float32 f-k port is the release's algorithm and
focuses a confocal point where it is; the check refuses a wrong pulse sum; the findings follow
from the numbers."""

import copy
import json
from pathlib import Path

import numpy as np
import pytest

from bench.paper.check import Problems
from bench.defaults.check import check_defaults
from bench.peers.fk_numpy import fk_depths, fk_migration
from bench.defaults.findings import derive_defaults
from zpnlos_cl import point_capture

RESULTS = Path(__file__).resolve().parents[2] / "bench" / "results"


def release_fk(H, wall_size, delta_t):
    """The release's f-k branch written out plainly in float64 (interpn over the whole padded
    volume, as its MATLAB does)."""
    from scipy.interpolate import interpn

    M, N = H.shape[0], H.shape[1]
    width, reach = wall_size / 2, M * delta_t
    z, y, x = np.mgrid[-M:M, -N:N, -N:N].astype(np.float64)
    z, y, x = z / M, y / N, x / N
    padded = np.zeros((2 * M, 2 * N, 2 * N))
    padded[:M, :N, :N] = np.sqrt(H * np.linspace(0, 1, M)[:, None, None] ** 2)
    spectrum = np.fft.fftshift(np.fft.fftn(padded))
    target = np.sqrt(np.abs((N * reach / (M * width * 4)) ** 2 * (x ** 2 + y ** 2) + z ** 2))
    stolt = interpn((z[:, 0, 0], y[0, :, 0], x[0, 0, :]), spectrum, np.stack([target, y, x], -1),
                    method="linear", bounds_error=False, fill_value=0)
    stolt = stolt * (z > 0) * np.abs(z) / np.maximum(target, 1e-6)
    return (np.abs(np.fft.ifftn(np.fft.ifftshift(stolt))) ** 2)[:M, :N, :N]


@pytest.fixture(scope="module")
def confocal_point():
    return point_capture([(0.1, -0.05, 0.4)], wall_points=16, wall_size=1.0, confocal=True,
                         n_bins=64, t_start=0.0)


def test_the_fk_port_is_the_releases_algorithm_in_float32(confocal_point):
    H = np.asarray(confocal_point.H, np.float64)
    ours = fk_migration(H, 1.0, confocal_point.delta_t)
    theirs = release_fk(H, 1.0, confocal_point.delta_t)
    assert ours.dtype == np.float32
    assert np.abs(ours - theirs).max() <= 1e-5 * theirs.max()


def test_the_fk_port_focuses_a_confocal_point_where_it_is(confocal_point):
    volume = fk_migration(np.asarray(confocal_point.H), 1.0, confocal_point.delta_t)
    k, iy, ix = np.unravel_index(np.argmax(volume), volume.shape)
    spacing = confocal_point.sensor_x[1] - confocal_point.sensor_x[0]
    assert abs(fk_depths(len(volume), confocal_point.delta_t)[k] - 0.4) <= confocal_point.delta_t
    assert abs(confocal_point.sensor_x[ix] - 0.1) <= spacing
    assert abs(confocal_point.sensor_y[iy] + 0.05) <= spacing


def committed_defaults() -> dict:
    found = sorted(RESULTS.glob("*/defaults.json"))
    if not found:
        pytest.skip("no committed fast-defaults run")
    return json.loads(found[-1].read_text())


def test_the_committed_run_is_complete_and_right():
    problems = Problems()
    check_defaults(committed_defaults(), problems)
    assert list(problems) == []


def test_a_confocal_default_summed_per_frequency_is_a_wrong_result():
    results = copy.deepcopy(committed_defaults())
    default = next(r for r in results["confocal"]["runs"] if r["name"] == "default")
    default.update(pulse_sum="per-frequency", inverse_ffts_per_plane=default["frequencies"])
    problems = Problems()
    check_defaults(results, problems)
    assert any("confocal default" in p and p.startswith("wrong result") for p in problems)


def test_a_spectral_sum_far_from_its_reference_is_a_wrong_result():
    results = copy.deepcopy(committed_defaults())
    default = next(r for r in results["confocal"]["runs"] if r["name"] == "default")
    default["volume_rmse_vs_per_frequency"] = 0.01
    results["findings"] = derive_defaults(results)
    problems = Problems()
    check_defaults(results, problems)
    assert any("per-frequency sum" in p for p in problems)


def test_findings_follow_from_the_numbers():
    results = copy.deepcopy(committed_defaults())
    found = derive_defaults(results)["confocal"]["default"]
    runs = {r["name"]: r for r in results["confocal"]["runs"]}
    assert found["speedup"] == pytest.approx(runs["default, per-frequency"]["total_s"]
                                             / runs["default"]["total_s"])
    runs["default"]["total_s"] = runs["default, per-frequency"]["total_s"]  # no faster
    assert derive_defaults(results)["confocal"]["default"]["met_speedup"] is False
