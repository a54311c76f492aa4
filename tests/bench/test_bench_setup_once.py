"""The set-up-once benchmark (bench/setup_once/run.py): where a bank overtakes fly, and
a check that fails on wrong results."""

import copy
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:  # the bench package lives in the checkout, beside tests/
    sys.path.insert(0, str(ROOT))

from bench.setup_once.check import check_setup_once  # noqa: E402
from bench.setup_once import run as setup_once  # noqa: E402
from bench.setup_once.run import crossover, run_setup_once  # noqa: E402


@pytest.mark.parametrize("times, after", [
    ((1.0, 0.1, 2.0, 0.2), 1),  # cheaper from the first capture on
    ((3.0, 0.1, 1.0, 0.3), 12),  # at 11 both take 4.0 s; at 12 the bank's 4.1 s < fly's 4.3 s
    ((3.0, 0.3, 1.0, 0.3), None),  # never: no cheaper per capture
    ((3.0, 0.4, 1.0, 0.3), None),
])
def test_a_bank_overtakes_fly_after_the_captures_its_set_up_costs(times, after):
    first_bank, per_bank, first_fly, per_fly = times
    n = crossover(*times)
    assert n == after
    if n is not None:  # the cumulative times: below fly's at n, not before
        def cumulative(first, per, k):
            return first + (k - 1) * per
        assert cumulative(first_bank, per_bank, n) < cumulative(first_fly, per_fly, n)
        assert n == 1 or cumulative(first_bank, per_bank, n - 1) >= \
            cumulative(first_fly, per_fly, n - 1)


@pytest.fixture(scope="module")
def small_run(device):
    return run_setup_once(device, quick=True, sizes=(16,), lenses=({"lens": "rsd"},
                                                                   {"lens": "bzp"}))


def test_a_small_run_is_complete_and_right(small_run):
    assert check_setup_once(small_run) == []
    assert {r["storage"] for r in small_run["runs"] if r["lens"] == "rsd"} == {
        "fly", "spatial", "spectral", "asm"}
    assert all(r["equal"] <= 1e-5 for r in small_run["runs"])


@pytest.mark.parametrize("break_it, words", [
    (lambda r: r["runs"][1].update(equal=1e-3), "differs from the one-shot"),
    (lambda r: r["runs"][1].update(overtakes_fly_after=999), "the times give"),
    (lambda r: r["runs"].pop(2), "missing"),
    (lambda r: r["runs"][0].update(first_s=0.0), "less than its set-up"),
    (lambda r: r["targets"][0].update(met=not r["targets"][0]["met"]), "targets are not"),
])
def test_the_check_fails_on_a_wrong_result(small_run, break_it, words):
    broken = copy.deepcopy(small_run)
    break_it(broken)
    assert any(words in p for p in check_setup_once(broken))


@pytest.mark.parametrize("size", setup_once.SIZES)
def test_every_capture_of_the_experiment_fits_its_bins(size):
    """The farthest reflector's longest path (laser at the centre, to the wall's far corner) lies
    inside the window of bins of Δ/2 (a cut response was once compared as two empty volumes)."""
    far = np.array(setup_once.point_of(setup_once.CAPTURES, setup_once.CAPTURES + 1))  # the last
    corner = np.array([-1.0, 1.0, 0.0]) * setup_once.WALL_SIZE_M / 2
    longest = np.linalg.norm(far) + np.linalg.norm(far - corner)
    window = setup_once.bins_of(size) * setup_once.WALL_SIZE_M / size / 2
    assert window > 1.05 * longest


def test_a_cut_response_is_refused(monkeypatch):
    monkeypatch.setattr(setup_once, "bins_of", lambda size: 64)
    with pytest.raises(RuntimeError, match="does not fit"):
        setup_once.captures_of(32, 2)
