"""VkFFT's launch parameters measured once per device and frame shape and kept on disk, only
where measuring pays.

By default a device never measured is not measured (a first run pays no tuning), nor one whose
measurements all gained under MIN_GAIN; a device where one paid is measured for each new frame
shape; ``measure`` measures what is not stored. A measured frame shape is stored and never
measured again; stored parameters are used only where they paid; a winner that miscomputes is
never kept; reconstructions with the stored parameters equal NumPy's.
"""

import json

import numpy as np
import pytest

pytest.importorskip("pyvkfft.opencl")

from zpnlos_cl import reconstruct  # noqa: E402
from zpnlos_cl.backends.opencl.fft import tuning  # noqa: E402
from zpnlos_cl.backends.opencl.fft.vkfft import vkfft_app  # noqa: E402


@pytest.fixture()
def tuning_cache(tmp_path, monkeypatch):
    """Tuning on, its files in a fresh folder, measured on 1 MiB batches over two parameter
    sets, VkFFT's default and one other (quick: each set is a plan to build)."""
    monkeypatch.setattr(tuning, "TUNE_BYTES", 2**20)
    monkeypatch.setattr(tuning, "TUNE_GRID", {"aimThreads": [-1, 64]})
    monkeypatch.setenv("ZPNLOS_VKFFT_TUNING", "on")
    monkeypatch.setenv("ZPNLOS_CACHE_DIR", str(tmp_path))
    return tmp_path / "fft-tuning"


def test_the_cache_goes_beside_the_compiled_kernels_or_to_the_users_cache(tmp_path,
                                                                         monkeypatch):
    monkeypatch.delenv("ZPNLOS_CACHE_DIR", raising=False)
    monkeypatch.setenv("POCL_CACHE_DIR", str(tmp_path / "build" / "pocl-cache"))
    assert tuning.cache_folder() == tmp_path / "build" / "fft-tuning"
    monkeypatch.delenv("POCL_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    assert tuning.cache_folder() == tmp_path / "cache" / "zpnlos-cl" / "fft-tuning"
    monkeypatch.setenv("ZPNLOS_CACHE_DIR", str(tmp_path / "mine"))
    assert tuning.cache_folder() == tmp_path / "mine" / "fft-tuning"


def test_a_frame_shape_is_measured_once_and_the_result_is_reused(device, tuning_cache,
                                                                  monkeypatch):
    vkfft_app(device.queue, (3, 32, 32))
    files = list(tuning_cache.glob("vkfft-*.json"))
    assert len(files) == 1
    stored = json.loads(files[0].read_text())
    entry = stored["frames"]["32x32 in place"]
    assert stored["identity"]["device"] == device.device.name.strip()
    assert len(entry["ms_per_frame"]) == len(tuning.TUNE_GRID["aimThreads"])
    assert entry["frames_measured"][1:] == [32, 32] and entry["gain"] >= 1.0
    assert set(entry["parameters"]) <= set(tuning.TUNE_GRID)

    def measure_again(*args, **kwargs):
        raise AssertionError("a stored frame shape was measured again")

    monkeypatch.setattr(tuning, "measure", measure_again)
    used = entry["parameters"] if tuning.pays(entry) else {}
    assert tuning.tuned_parameters(device.queue, (5, 32, 32), True) == used
    with pytest.raises(AssertionError, match="measured again"):
        tuning.tuned_parameters(device.queue, (3, 32, 32), False)  # out of place: another plan


def never_measure(*args, **kwargs):
    raise AssertionError("measured")


def stored(folder, device, frames: dict) -> None:
    """A tuning file for ``device`` in ``folder`` holding ``frames``."""
    path = tuning.cache_file(device.device)
    for key, entry in frames.items():
        tuning.write_entry(path, tuning.device_identity(device.device), key, entry)


def test_by_default_a_device_never_measured_is_not_measured(device, tmp_path, monkeypatch):
    monkeypatch.delenv("ZPNLOS_VKFFT_TUNING", raising=False)
    monkeypatch.setenv("ZPNLOS_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(tuning, "measure", never_measure)
    assert tuning.tuning_mode() == "auto"
    assert tuning.tuned_parameters(device.queue, (2, 16, 16), True) == {}
    assert not (tmp_path / "fft-tuning").exists()


def test_by_default_only_a_device_where_measuring_paid_is_measured_and_only_paying_sets_used(
        device, tmp_path, monkeypatch):
    monkeypatch.delenv("ZPNLOS_VKFFT_TUNING", raising=False)
    monkeypatch.setenv("ZPNLOS_CACHE_DIR", str(tmp_path))
    small = {"parameters": {"aimThreads": 64}, "gain": 1.02}
    stored(tmp_path, device, {"16x16 in place": small})
    monkeypatch.setattr(tuning, "measure", never_measure)
    assert tuning.tuned_parameters(device.queue, (2, 16, 16), True) == {}  # stored, under 5 %
    assert tuning.tuned_parameters(device.queue, (2, 24, 24), True) == {}  # not measured
    paid = {"parameters": {"aimThreads": 128}, "gain": 1.3}
    stored(tmp_path, device, {"32x32 in place": paid})
    assert tuning.tuned_parameters(device.queue, (4, 32, 32), True) == {"aimThreads": 128}
    measured = []
    monkeypatch.setattr(tuning, "measure", lambda queue, shape, inplace: measured.append(
        tuple(shape[-2:])) or {"parameters": {"aimThreads": 32}, "gain": 1.1})
    assert tuning.tuned_parameters(device.queue, (2, 40, 40), True) == {"aimThreads": 32}
    assert measured == [(40, 40)]
    assert tuning.tuned_parameters(device.queue, (2, 40, 40), True) == {"aimThreads": 32}
    assert measured == [(40, 40)]  # stored: not measured again


def test_measure_mode_measures_what_is_not_stored(device, tmp_path, monkeypatch):
    monkeypatch.setenv("ZPNLOS_VKFFT_TUNING", "measure")
    monkeypatch.setenv("ZPNLOS_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(tuning, "measure", lambda queue, shape, inplace: {
        "parameters": {"aimThreads": 256}, "gain": 1.5})
    assert tuning.tuning_mode() == "measure"
    assert tuning.tuned_parameters(device.queue, (2, 16, 16), True) == {"aimThreads": 256}
    assert list((tmp_path / "fft-tuning").glob("vkfft-*.json"))


def test_a_winner_that_miscomputes_is_not_kept(device, tuning_cache, monkeypatch):
    monkeypatch.setattr(tuning, "accurate", lambda *args: False)
    monkeypatch.setattr(tuning, "TUNE_GRID", {"aimThreads": [32, 64]})  # no default: a winner
    entry = tuning.measure(device.queue, (2, 16, 16), True)
    assert entry["parameters"] == {} and entry["gain"] == 1.0


def test_tuning_off_keeps_vkffts_defaults(device, tmp_path, monkeypatch):
    monkeypatch.setenv("ZPNLOS_VKFFT_TUNING", "off")
    monkeypatch.setenv("ZPNLOS_CACHE_DIR", str(tmp_path))
    assert tuning.tuned_parameters(device.queue, (2, 16, 16), True) == {}
    assert not (tmp_path / "fft-tuning").exists()


def test_reconstructions_with_measured_parameters_equal_numpy(point_32, device, tuning_cache):
    tuned = reconstruct(point_32, "rsd", storage="asm", fft="vkfft", device=device,
                        depths=[0.45, 0.5, 0.55], sampling="native")
    assert list(tuning_cache.glob("vkfft-*.json"))
    reference = reconstruct(point_32, "rsd", storage="asm", backend="numpy",
                            depths=[0.45, 0.5, 0.55], sampling="native").volume
    assert np.abs(tuned.volume - reference).max() <= 1e-4 * reference.max()
