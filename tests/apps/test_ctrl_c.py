"""Ctrl-C ends a command with status 130 and no output file, wherever the interpreter is when the
SIGINT lands — including inside a weakref callback, where Python reports the KeyboardInterrupt
as "Exception ignored" and goes on. Each test delivers the signal at a known point (no timing)."""

import os
import signal
import weakref

import numpy as np
import pytest

import zpnlos_cl.apps.cli.reconstructing as reconstructing
from zpnlos_cl import point_capture
from zpnlos_cl.apps.cli.main import main
from zpnlos_cl.io.formats.tal import write_capture


def sigint_inside_a_weakref_callback() -> None:
    """Deliver SIGINT while a weakref callback runs (Python drops what it raises there)."""

    class Thing:
        pass

    thing = Thing()
    ref = weakref.ref(thing, lambda _: signal.raise_signal(signal.SIGINT))
    del thing  # the callback runs here, and the signal's handler inside it
    assert ref() is None


@pytest.fixture(autouse=True)
def sigint_as_a_terminal_leaves_it():
    """Each test starts with Python's own SIGINT handler, whatever pytest inherited: a job
    started in the background by a shell has SIGINT ignored, which a command keeps (tested
    below)."""
    previous = signal.getsignal(signal.SIGINT)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


@pytest.fixture(scope="module")
def capture_path(tmp_path_factory):
    path = tmp_path_factory.mktemp("ctrl_c") / "point.h5"
    write_capture(path, point_capture([(0.05, 0.0, 0.5)], wall_points=16))
    return path


def progress_that_interrupts(at: str):
    """A ``progress_bar`` stand-in whose ``update`` (after the first batch of planes) or
    ``close`` (after the last, before the file is put in place) delivers the SIGINT."""
    calls = {"update": 0}

    def progress_bar(total, description, quiet, unit="plane"):
        def update(planes):
            calls["update"] += 1
            if at == "update" and calls["update"] == 1:
                sigint_inside_a_weakref_callback()

        def close():
            if at == "close":
                sigint_inside_a_weakref_callback()

        return update, close

    return progress_bar, calls


@pytest.mark.parametrize("backend", ["numpy", "opencl"])
@pytest.mark.parametrize("at", ["update", "close"])
def test_a_sigint_swallowed_by_a_weakref_callback_still_stops_with_130_and_no_file(
        capture_path, tmp_path, monkeypatch, capsys, backend, at):
    bar, calls = progress_that_interrupts(at)
    monkeypatch.setattr(reconstructing, "progress_bar", bar)
    out = tmp_path / "work" / "recon.h5"
    out.parent.mkdir()
    # several batches of planes, so that an interruption after the first leaves work to skip
    status = main(["reconstruct", str(capture_path), "-o", str(out), "--backend", backend,
                   "--planes", "64", "--memory-budget", "300kB", "--quiet"])
    stderr = capsys.readouterr().err
    assert status == 130, stderr
    assert os.listdir(out.parent) == []
    assert "interrupted" in stderr
    assert "Traceback" not in stderr and "Exception ignored" not in stderr
    if at == "update":  # stopped at the next batch, not after all of them (4 or more)
        assert calls["update"] == 1


def test_a_command_started_with_sigint_ignored_keeps_it_ignored(capture_path, tmp_path,
                                                                monkeypatch, capsys):
    """``nohup zpnlos ... &``: Ctrl-C was ignored when the command started, so a SIGINT during
    it changes nothing — the volume is written, exit 0 — and the disposition is left ignored."""
    bar, calls = progress_that_interrupts("update")
    monkeypatch.setattr(reconstructing, "progress_bar", bar)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    out = tmp_path / "recon.h5"
    status = main(["reconstruct", str(capture_path), "-o", str(out), "--planes", "64",
                   "--memory-budget", "300kB", "--quiet"])
    assert status == 0, capsys.readouterr().err
    assert out.exists() and calls["update"] > 1
    assert signal.getsignal(signal.SIGINT) == signal.SIG_IGN


def test_outside_a_command_a_sigint_is_python_s_own():
    from zpnlos_cl import interrupt

    # no handler installed: the flag never rises, check() does nothing, SIGINT raises as usual
    interrupt.check()
    with pytest.raises(KeyboardInterrupt):
        signal.raise_signal(signal.SIGINT)
    interrupt.check()
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_the_flag_is_checked_at_each_block_of_bins_read(tmp_path):
    """A flag raised while the phasor field reads its first block stops it before the next."""
    from zpnlos_cl import interrupt
    from zpnlos_cl.physics.phasor_field import read_bins

    capture = point_capture([(0.0, 0.0, 0.5)], wall_points=8)
    reads = []

    class Bins:  # H whose reads are counted; the first one raises the flag
        shape, dtype = capture.H.shape, capture.H.dtype

        def __getitem__(self, key):
            reads.append(key)
            interrupt.request()
            return np.asarray(capture.H)[key]

    class Held:
        H = Bins()

    with interrupt.handling():
        read_bins(Held(), 0, 4)  # the block being read when the flag rose is still returned
        with pytest.raises(KeyboardInterrupt):
            read_bins(Held(), 4, 8)
    assert len(reads) == 1
    assert not interrupt.requested()  # cleared when the command ends
