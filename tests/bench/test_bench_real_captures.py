"""The real-captures experiment's judgement, on a tiny synthetic confocal capture: the
agreement with f-k follows from the front views, the findings from the numbers, and the check
refuses a record whose NCC its front views do not give or whose runs are missing."""

import copy

import numpy as np
import pytest

from bench.peers.fk_numpy import fk_depths, fk_migration
from bench.peers.lct_numpy import lct, lct_depths
from bench.real_captures import check, report
from bench.real_captures.compare import agreement, front, ncc
from bench.real_captures.findings import derive
from bench.real_captures.prepare import Prepared
from bench.real_captures.run import judge
from zpnlos_cl import point_capture

WALL = 1.0


def prepared_of(H, capture):
    """A synthetic capture as a release would hand it over: rows y descending (y up)."""
    return Prepared(np.asarray(H, np.float32)[:, ::-1], np.asarray(capture.sensor_x),
                    np.asarray(capture.sensor_y)[::-1], capture.delta_t, WALL, (0.1, 1.0))


@pytest.fixture(scope="module")
def scene():
    steps = np.arange(-0.3, 0.3001, 1 / 32)  # a smooth object: a Gaussian patch of points
    patch = [(0.05 + dx, -0.05 + dy, 0.4) for dx in steps for dy in steps]
    albedo = [np.exp(-(dx * dx + dy * dy) / (2 * 0.1 ** 2)) for dx in steps for dy in steps]
    capture = point_capture(patch, albedo, wall_points=16, wall_size=WALL, confocal=True,
                            n_bins=128, t_start=0.0)
    p = prepared_of(capture.H, capture)
    views = {"fk": front(fk_migration(p.H, WALL, p.delta_t), fk_depths(128, p.delta_t),
                         p.depth_window),
             "lct": front(lct(p.H, WALL, p.delta_t), lct_depths(128, p.delta_t),
                          p.depth_window)}
    noise = np.random.default_rng(1).poisson(3.0, capture.H.shape)
    q = prepared_of(noise, capture)
    noisy = {"fk": front(fk_migration(q.H, WALL, q.delta_t), fk_depths(128, q.delta_t),
                         q.depth_window),
             "lct": front(lct(q.H, WALL, q.delta_t), lct_depths(128, q.delta_t),
                          q.depth_window)}
    return p, views, noisy


def lens_row(p, views, lens, wall_s):
    """A lens's row as the run writes it; its front view is the LCT's (a stand-in)."""
    views = dict(views, **{lens: views["lct"]})
    run = {"wall_s": wall_s, "returncode": 0,
           "report": {"allocated_bytes": 1 << 20, "wavelength_m": 0.25}}
    return {"lens": lens, "warm": run, "cold": dict(run, wall_s=2 * wall_s),
            **judge(p, views, lens)}, views


def record_of(scene, wall_s=1.0):
    p, views, noisy = scene
    rows, kept = [], {}
    for name, v in (("point", views), ("noise", noisy)):
        row, v = lens_row(p, v, "bzp", wall_s)
        capture = {"name": name, "dataset": "lct", "range_m": None, "depth_m": 0.4,
                   "chart": False, "shape": list(p.H.shape), "wall_size_m": WALL,
                   "fk": {"time_s": 2.0, **judge(p, v, "fk")},
                   "lct": {"time_s": 3.0, **judge(p, v, "lct")}, "reader": None,
                   "lenses": [row]}
        rows.append(capture)
        for method, (image, depth) in v.items():
            kept[f"{name}/{method}/front"], kept[f"{name}/{method}/depth"] = image, depth
        kept[f"{name}/x"], kept[f"{name}/y"] = p.x, p.y
    record = {"quick": True, "lenses": ["bzp"], "default_lens": "bzp", "extra_flags": [],
              "table": ["point", "noise"], "selected": ["point", "noise"], "captures": rows}
    record["findings"] = derive(record)
    return record, kept


@pytest.fixture
def written(scene, tmp_path):
    record, kept = record_of(scene)
    np.savez(tmp_path / "front_views.npz", **kept)
    report(record, tmp_path)
    return record, tmp_path


def test_lct_and_fk_agree_on_an_object_in_front_view_and_depth(scene):
    p, views, _ = scene
    found = agreement((*views["lct"], p.x, p.y), (*views["fk"], p.x, p.y))
    assert found["ncc"] > 0.7
    assert abs(found["median_depth_difference_m"]) <= 2 * p.delta_t
    assert ncc(views["fk"][0], views["fk"][0]) == pytest.approx(1.0)


def test_fk_on_noise_is_found_to_fail_and_on_the_object_not(scene):
    record, _ = record_of(scene)
    assert [f["capture"] for f in record["findings"]["fk_fails"]] == ["noise"]


def test_a_complete_record_has_no_problems(written):
    record, out = written
    assert check(record, out) == []
    assert (out / "real_captures.png").stat().st_size > 0


def test_a_doctored_ncc_is_a_wrong_result(written):
    record, out = written
    doctored = copy.deepcopy(record)
    doctored["captures"][1]["lenses"][0]["vs_fk"]["ncc"] = 0.95
    doctored["findings"] = derive(doctored)  # findings redone to hide it
    problems = check(doctored, out)
    assert any(p.startswith("wrong result: noise: bzp NCC") for p in problems)


def test_findings_that_do_not_follow_from_the_numbers_are_a_wrong_result(written):
    record, out = written
    doctored = copy.deepcopy(record)
    doctored["findings"]["met_ncc"] = True
    assert "wrong result: the findings do not follow from the record's numbers" in \
        check(doctored, out)


def test_a_missing_lens_run_is_incomplete(written):
    record, out = written
    doctored = copy.deepcopy(record)
    doctored["lenses"] = ["bzp", "rsd"]
    doctored["findings"] = derive(doctored)
    assert "incomplete: point: no warm run of rsd" in check(doctored, out)


def test_the_targets_follow_from_the_numbers(scene):
    fast, _ = record_of(scene, wall_s=1.0)
    slow, _ = record_of(scene, wall_s=3.0)
    assert fast["findings"]["median_warm_vs_fk"] == pytest.approx(0.5)
    assert fast["findings"]["met_warm_vs_fk"] is True
    assert slow["findings"]["met_warm_vs_fk"] is False
    assert fast["findings"]["met_cold_vs_warm"] is True
    # the noise scene's stand-in (LCT on noise) does not match f-k's noise: NCC target not met
    assert fast["findings"]["lct_scenes"]["point"]["met_ncc"] is True
    assert fast["findings"]["met_ncc"] is False


def test_run_takes_the_registrys_context_and_refuses_an_unknown_capture(tmp_path):
    """The registry's ctx has only out, quick and device; the rest has defaults."""
    from types import SimpleNamespace

    from bench.real_captures import run

    ctx = SimpleNamespace(out=tmp_path, quick=False, device=None, only=("no_such_capture",))
    with pytest.raises(ValueError, match="unknown capture no_such_capture"):
        run(ctx)
    with pytest.raises(ValueError, match="unknown lens"):
        run(SimpleNamespace(out=tmp_path, quick=True, device=None, lenses=("fzq",)))


def test_a_run_without_the_default_lens_has_findings_and_no_scene_verdict(scene):
    record, _ = record_of(scene)
    for capture in record["captures"]:
        capture["lenses"][0]["lens"] = "rsd"
    record["lenses"] = ["rsd"]
    found = derive(record)
    assert found["scenes_ran"] == 0 and found["met_ncc"] is False
    assert found["per_capture"]["point"]["rsd"]["ran"] is True
