"""Which trimmed RSD the paper's Table 1 measured: the benchmark's trimmings of the kernel array
keep what they say and cost bZP's memory, the untrimmed frame is the library's propagation, the
finding's rule turns ratios into a verdict, and ``--check`` flags a wrong trimmings result."""

import copy
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:  # the bench package lives in the checkout, beside tests/
    sys.path.insert(0, str(ROOT))

from bench.paper import check  # noqa: E402
from bench.trimmings import findings as ft  # noqa: E402
from bench.core.config import COLUMNS, PAPER_TABLE1  # noqa: E402
from bench.trimmings import run as tr  # noqa: E402
from bench.trimmings.report import trimmings_text, verdict_line  # noqa: E402
from zpnlos_cl.physics.lenses import Lens  # noqa: E402

N = 8  # a 2N = 16 frame


def kept_indices(array: np.ndarray) -> set:
    return {tuple(int(v) for v in i) for i in np.argwhere(np.abs(array) > 1e-9)}


def test_the_fft_ordered_kernel_is_the_librarys_lattice_with_offset_zero_first(point_32):
    from zpnlos_cl.physics.lenses import kernel_plane

    assert list(tr.fft_offsets(3)) == [0, 1, 2, -3, -2, -1]
    _, geometry, wavelength, _ = tr.scene_field(point_32, [0.5])
    n = geometry.wall_shape[0]
    for lens in (Lens("rsd"), Lens("bzp"), Lens("trimmed", window=15)):
        array = tr.fft_ordered_kernel(lens, geometry, 0.5, wavelength)
        lattice = kernel_plane(lens, geometry, 0.5, wavelength)  # offset −(n − 1) at index 0
        assert array.shape == (2 * n, 2 * n)
        np.testing.assert_allclose(np.roll(array, (n - 1, n - 1), axis=(0, 1))[:-1, :-1],
                                   lattice, rtol=1e-12)
    rsd = tr.fft_ordered_kernel(Lens("rsd"), geometry, 0.5, wavelength)
    assert abs(rsd[0, 0]) == pytest.approx(1 / 0.5)  # offset 0 first: 1/R at R = z
    assert abs(rsd[n, n]) > 0  # offset −n, beyond the lattice, is valued too


def test_memory_match_is_a_quarter_of_the_frame():
    assert tr.matched_side(512) == 128  # the paper's K = 128 of 512
    assert tr.matched_side(128) == 32
    k = tr.matched_side(512)
    assert k * k * tr.TRIMMED_BYTES == 512 * 512 * tr.KERNEL_BYTES


def test_keep_first_and_keep_centre_keep_k_squared_entries_where_they_say():
    ones = np.ones((2 * N, 2 * N), complex)
    first = tr.keep_first(ones, 4)
    assert kept_indices(first) == {(i, j) for i in range(4) for j in range(4)}
    centre = tr.keep_centre(ones, 4)
    frequencies = [14, 15, 0, 1]  # −2 … 1 in FFT order
    assert kept_indices(centre) == {(i, j) for i in frequencies for j in frequencies}


def test_each_trimming_keeps_k_squared_values_of_its_own_domain():
    rng = np.random.default_rng(1)
    kernel = rng.normal(size=(2 * N, 2 * N)) + 1j * rng.normal(size=(2 * N, 2 * N))
    k = 4
    spatial = {name: np.fft.ifft2(tr.trimmed_spectrum(name, kernel, k))
               for name in ("first-spatial", "first-shifted")}
    assert kept_indices(spatial["first-spatial"]) == {(i, j) for i in range(k) for j in range(k)}
    shifted = range(N, N + k)  # offsets −N … −N + k − 1 sit at indices N … N + k − 1
    assert kept_indices(spatial["first-shifted"]) == {(i, j) for i in shifted for j in shifted}
    np.testing.assert_allclose(spatial["first-spatial"][:k, :k], kernel[:k, :k], atol=1e-12)
    full = np.fft.fft2(kernel)
    low = tr.trimmed_spectrum("low-pass", kernel, k)
    first = tr.trimmed_spectrum("first-spectral", kernel, k)
    assert len(kept_indices(low)) == len(kept_indices(first)) == k * k
    assert kept_indices(first) == {(i, j) for i in range(k) for j in range(k)}
    np.testing.assert_allclose(low[-2:, :2], full[-2:, :2])
    window = tr.keep_first(kernel, 2)
    np.testing.assert_allclose(tr.trimmed_spectrum("window", kernel, k, window),
                               np.fft.fft2(window))
    with pytest.raises(ValueError, match="unknown trimming"):
        tr.trimmed_spectrum("middle", kernel, k)


def test_the_untrimmed_frame_is_the_librarys_propagation_and_the_trimmings_differ(point_32):
    z = 0.5
    field, geometry, wavelength, _ = tr.scene_field(point_32, [z])
    images = tr.plane_images(field, geometry, z, wavelength, tr.matched_side(64), 15)
    agreement = tr.library_agreement(point_32, field, geometry, z, wavelength, images)
    assert max(agreement.values()) < 1e-6  # the library keeps float32 volumes
    record = tr.plane_record(images, 0.5, z)
    assert set(record["raw_rmse"]) == {"bzp", *tr.TRIMMINGS}
    # the point (0.1, −0.05) m focuses with the centred window and the low-pass kernel, whose
    # images stay close to RSD's; the far corner of the centred kernel loses it
    for name in ("window", "low-pass"):
        assert record["correlation"][name] > 0.8
        iy, ix = np.unravel_index(np.argmax(images[name]), images[name].shape)
        assert abs(ix - np.argmax(images["rsd"].max(axis=0))) <= 1
        assert abs(iy - np.argmax(images["rsd"].max(axis=1))) <= 1
    assert record["correlation"]["first-shifted"] < 0.5
    assert record["raw_rmse"]["first-shifted"] == pytest.approx(record["reference_rms"], rel=0.2)


def made(ratio_rows: dict, bzp: float = 2.0, no_focus: float = 1.5) -> dict:
    """A trimmings structure whose trimmings have the given ratios to bZP per Table 1 column."""
    keys = list(tr.TRIMMINGS)
    targets = []
    for i, c in enumerate(COLUMNS):
        raw = {"bzp": bzp} | {k: bzp * ratio_rows.get(k, [0.5] * 7)[i] for k in keys}
        targets.append({"target": c, "raw_rmse": raw, "correlation": {k: 0.5 for k in raw},
                        "reference_rms": bzp * no_focus,
                        "planes": [{"plane_depth_m": 1.0, "reference_max": 10.0}]})
    wall = 256
    return {"meta": {"wall": wall, "planes": 256, "frame": 512, "side": 128, "window": 127,
                     "kernel_bytes": 512 ** 2, "trimmed_bytes": 16 * 128 ** 2,
                     "window_bytes": 16 * 127 ** 2, "z_min": 0.5, "z_max": 1.5,
                     "scenes": ["R", "nlos", "cube", "chair"]},
            "trimmings": [{"key": k, "label": v[0], "kept": v[1]} for k, v in tr.TRIMMINGS.items()],
            "targets": targets, "charts": [],
            "library_agreement": {s: {"rsd": 1e-8, "bzp": 1e-8}
                                  for s in ("R", "nlos", "cube", "chair")}}


PAPER = [t / b for t, b in zip(PAPER_TABLE1["trimmed"], PAPER_TABLE1["bzp"])]


def test_a_trimming_within_tolerance_of_the_papers_ratios_explains_table1():
    t = made({"first-spatial": [p * 1.1 for p in PAPER], "low-pass": [p * 1.5 for p in PAPER]})
    ft.derive_trimmings(t)
    f = t["findings"]["table1_trimming"]
    assert f["verdict"] == ft.EXPLAINED and f["explanation"] == "first-spatial"
    assert f["reproducing"] == ["first-spatial"]
    row = f["candidates"]["first-spatial"]
    assert row["worst_relative"] == pytest.approx(0.1) and row["pair_agreement"] == 1.0
    assert f["candidates"]["low-pass"]["reproduces"] is False  # 50 % off, although ordered alike
    assert "explained by the first K×K of the FFT-ordered kernel" in verdict_line(t)


def test_without_a_match_the_rule_names_the_closest_and_the_targets_beyond_no_focus():
    t = made({"first-shifted": [1.5] * 7, "window": [0.5] * 7}, no_focus=1.5)
    ft.derive_trimmings(t)
    f = t["findings"]["table1_trimming"]
    assert f["verdict"] == ft.NOT_EXPLAINED and f["explanation"] is None
    assert f["closest"] == "first-shifted" and f["unfocused"] == ["first-shifted"]
    assert f["beyond_no_focus"] == ["N", "L", "O", "S", "cube", "chair"]  # above 1.5 × 1.25
    assert f["candidates"]["window"]["wins"] == []
    assert f["candidates"][ft.NO_FOCUS]["ratios"]["R"] == pytest.approx(1.5)
    text = trimmings_text(t)
    assert "**No trimming explains Table 1**; the closest is the first K×K of the centred" in text
    assert "| **paper (Table 1)** | **1.46** | **4.19** |" in text


def test_pair_agreement_counts_pairs_ordered_alike():
    cols = ["a", "b", "c"]
    paper = {"a": 1, "b": 2, "c": 3}
    assert ft.pair_agreement({"a": 5, "b": 6, "c": 7}, paper, cols) == 1.0
    assert ft.pair_agreement({"a": 7, "b": 6, "c": 5}, paper, cols) == 0.0
    assert ft.pair_agreement({"a": 1, "b": 3, "c": 2}, paper, cols) == pytest.approx(2 / 3)
    assert ft.pair_agreement({"a": 1}, {"a": 1}, ["a"]) is None


def good_trimmings() -> dict:
    t = made({"first-shifted": [1.5] * 7})
    ft.derive_trimmings(t)
    return t


def problems_of(trimmings) -> list[str]:
    problems = check.Problems()
    check.check_trimmings(trimmings, problems)
    return list(problems)


def test_check_passes_right_trimmings():
    assert problems_of(good_trimmings()) == []


@pytest.mark.parametrize("break_it, expected", [
    (lambda t: t["meta"].update(side=181), "meta.side"),
    (lambda t: t["meta"].update(trimmed_bytes=8 * 128 ** 2), "meta.trimmed_bytes"),
    (lambda t: t["library_agreement"]["R"].update(rsd=0.01), "differs from the NumPy"),
    (lambda t: t["derived"]["ratios"]["window"].update(R=3.0), "recorded ratios"),
    (lambda t: [x["raw_rmse"].update(window=2.0 * p) for x, p in zip(t["targets"], PAPER)],
     "finding verdict"),
])
def test_check_flags_a_wrong_trimmings_result(break_it, expected):
    t = good_trimmings()
    break_it(t)
    wrong = [p for p in problems_of(t) if p.startswith(check.WRONG)]
    assert any(expected in p for p in wrong), wrong


def test_check_flags_a_missing_target_and_a_disagreement_with_the_accuracy_runs():
    t = good_trimmings()
    t["targets"] = [x for x in t["targets"] if x["target"] != "cube"]
    assert any("target cube missing" in p for p in problems_of(t))
    results = {"trimmings": good_trimmings(), "accuracy": [
        {"lens": "bzp", "targets": [{"target": "R", "raw_rmse": 2.0}]},
        {"lens": "trimmed-paper", "targets": [{"target": "R", "raw_rmse": 1.1}]}]}
    problems = check.Problems()
    check.check_trimmings_against_accuracy(results, problems)
    assert len(problems) == 1 and problems[0].startswith(check.WRONG)  # window 1.0 against 1.1


def test_the_experiment_runs_on_rendered_scenes_and_passes_its_check():
    from zpnlos_cl import render

    cfg = SimpleNamespace(wall=16, planes=16, z_min=0.5, z_max=1.5, quick=True)
    captures = {"R": render("R", wall_points=16)}
    results, views = tr.run_trimmings(cfg, captures)
    assert [t["target"] for t in results["targets"]] == ["R"]
    assert results["meta"]["side"] == 8 and results["meta"]["window"] == 7
    assert set(views) == {("R", k) for k in ["rsd", "bzp", *tr.TRIMMINGS]}
    rsd, corner = views[("R", "rsd")], views[("R", "first-shifted")]
    assert rsd["image"].max() == pytest.approx(1.0) and rsd["peak"] > 0
    assert corner["extent"] == rsd["extent"]  # the same crop around the letter
    # one scale per row: RSD's, on which the image without focus stays dark
    assert corner["scale"] == rsd["scale"]
    assert corner["gain"] == pytest.approx(corner["peak"] / rsd["peak"] * rsd["gain"])
    results["meta"]["scenes"] = ["R"]
    ft.derive_trimmings(results)
    assert problems_of(copy.deepcopy(results)) == []
