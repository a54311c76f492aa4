"""The planner's choices (zpnlos_cl.pipeline.choices): where an option is left to it, a
reconstruction takes the fastest model that holds its accuracy, says what it took and why, and
a given option always wins."""

import json
import warnings

import pytest

from zpnlos_cl import OptionError, point_capture, reconstruct, rmse, setup
from zpnlos_cl.pipeline.choices import DEFAULT_TOLERANCE, asm_guard

SMALL = dict(wall_points=32)  # 1 m wall: the band limit cuts much of the kernel
LARGE = dict(wall_points=128, wall_size=2.0)  # 2 m wall, the paper's spacing


def capture_of(size: dict):
    return point_capture([(0.2, -0.1, 0.9)], **size)


def quiet(call, *args, **kwargs):
    """``call`` without warnings, in the paper's single frequency (pinned: these choices are
    made for its band) unless a pulse is given."""
    if call in (setup, reconstruct):
        kwargs.setdefault("cycles", 0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return call(*args, **kwargs)


def test_rsd_takes_asm_where_it_agrees_with_the_kernel_and_fly_where_not():
    large = quiet(setup, capture_of(LARGE), "rsd", backend="numpy", z_min=0.6, z_max=1.2,
                  planes=4)
    assert large.storage == "asm" and large.choices["storage"].why.startswith("asm within")
    small = quiet(setup, capture_of(SMALL), "rsd", backend="numpy", planes=4)
    assert small.storage == "fly" and "over the tolerance 0.01" in small.choices["storage"].why
    bzp = quiet(setup, capture_of(LARGE), "bzp", backend="numpy", planes=4)
    assert bzp.storage == "fly" and "no angular spectrum" in bzp.choices["storage"].why


def test_asm_is_taken_only_where_a_scene_agrees_with_the_kernel_within_the_tolerance(device):
    capture = capture_of(LARGE)
    options = dict(z_min=0.6, z_max=1.2, planes=7, device=device)
    auto = quiet(reconstruct, capture, "rsd", **options)
    fly = quiet(reconstruct, capture, "rsd", storage="fly", **options)
    assert auto.storage == "asm"
    assert rmse(auto.volume, fly.volume) <= DEFAULT_TOLERANCE


def test_the_tolerance_moves_the_choice_and_a_given_storage_wins():
    capture = capture_of(SMALL)
    loose = quiet(setup, capture, "rsd", backend="numpy", planes=4, tolerance=0.5)
    assert loose.storage == "asm" and "(tolerance 0.5)" in loose.choices["storage"].why
    tight = quiet(setup, capture_of(LARGE), "rsd", backend="numpy", z_min=0.6, z_max=1.2,
                  planes=4, tolerance=1e-6)
    assert tight.storage == "fly"
    given = quiet(setup, capture, "rsd", backend="numpy", planes=4, storage="spectral",
                  tolerance=0.5)
    assert given.storage == "spectral" and given.choices["storage"].why == "given"


def test_the_guard_measures_what_it_says(device):
    """The guard's number is the RMSE between asm and the kernel on its point reflectors: on the
    native lattice of a coarse wall it is larger than on a fine one (more of the kernel cut)."""
    chosen = {}
    for name, size in (("small", SMALL), ("large", LARGE)):
        s = quiet(setup, capture_of(size), "rsd", backend="numpy", storage="asm",
                  sampling="native", z_min=0.4, z_max=0.9, planes=3)
        chosen[name] = asm_guard(s.geometry, s.lens, s.frequencies.kernel_values, s.grid.z)
    assert 0 < chosen["large"] < DEFAULT_TOLERANCE < chosen["small"]


def test_the_lattice_is_the_coarsest_the_lens_allows_by_default():
    capture = capture_of(SMALL)
    rsd = quiet(setup, capture, "rsd", backend="numpy", planes=4)
    assert rsd.sampling.shape == (16, 16) and rsd.choices["sampling"].value == "auto"
    bzp = quiet(setup, capture, "bzp", backend="numpy", planes=4)
    assert bzp.sampling.shape == (32, 32) and bzp.choices["sampling"].value == "native"
    assert "the lens allows no coarser one" in bzp.choices["sampling"].why
    native = quiet(setup, capture, "rsd", backend="numpy", planes=4, sampling="native")
    assert native.sampling.shape == (32, 32) and native.choices["sampling"].why == "given"


def test_the_file_and_the_modelled_line_say_what_was_chosen(tmp_path):
    from test_cli import zpnlos

    from zpnlos_cl import read_reconstruction, write_capture

    capture = write_capture(tmp_path / "c.h5", capture_of(SMALL))
    result = zpnlos("reconstruct", capture, "-o", tmp_path / "r.h5", "--lens", "rsd",
                    "--planes", "4")
    assert result.returncode == 0, result.stderr
    line = result.stdout.splitlines()[0]
    assert "storage fly (asm differs by" in line and "sampling auto (" in line
    assert "fft " in line
    choices = read_reconstruction(tmp_path / "r.h5").attrs["choices"]
    assert choices["storage"]["value"] == "fly" and choices["sampling"]["value"] == "auto"
    given = zpnlos("reconstruct", capture, "-o", tmp_path / "g.h5", "--lens", "rsd",
                   "--planes", "4", "--storage", "asm", "--sampling", "native", "--json",
                   "--quiet")
    summary = json.loads(given.stdout)
    assert summary["choices"]["storage"] == {"value": "asm", "why": "given"}
    assert summary["choices"]["sampling"] == {"value": "native", "why": "given"}


@pytest.mark.parametrize("value, words", [("0", "tolerance must be a positive number"),
                                          ("-1", "tolerance must be a positive number"),
                                          ("lots", "invalid float value: 'lots'")])
def test_a_tolerance_that_is_not_a_positive_number_is_one_line(tmp_path, value, words):
    from test_cli import assert_user_error, zpnlos

    from zpnlos_cl import write_capture

    capture = write_capture(tmp_path / "c.h5", capture_of(SMALL))
    result = zpnlos("reconstruct", capture, "-o", tmp_path / "r.h5", f"--tolerance={value}")
    assert_user_error(result, words)
    assert not (tmp_path / "r.h5").exists()
    with pytest.raises(OptionError, match="tolerance must be a positive number"):
        reconstruct(capture_of(SMALL), tolerance=0.0)
