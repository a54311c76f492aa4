"""``zpnlos watch``: every capture that appears in a folder is reconstructed, once, into its
own file, on one set-up; files renamed into place and files left to settle are both taken; a
file that is not a capture or a capture of another geometry is one line and the watch goes on;
a folder that disappears, or Ctrl-C, stops it with nothing half written."""

import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import zpnlos_cl
from zpnlos_cl import (Options, point_capture, read_reconstruction, reconstruct,
                       write_capture)
from zpnlos_cl.apps.watch import Folder, is_capture_name, watch

ENV = dict(os.environ, PYTHONPATH=str(Path(zpnlos_cl.__file__).resolve().parent.parent))
DEPTHS = dict(z_min=0.3, z_max=0.7, planes=5)
FLAGS = ["--z-min", "0.3", "--z-max", "0.7", "--planes", "5"]


def frame(k: int, wall: int = 16):
    return point_capture([(-0.2 + 0.1 * k, 0.05 * k, 0.4 + 0.05 * k)], wall_points=wall,
                         n_bins=96)


def deliver(folder: Path, name: str, capture, staging: Path) -> Path:
    """Write a capture elsewhere and rename it into the watched folder (complete at once)."""
    written = write_capture(staging / name, capture)
    return Path(shutil.move(str(written), str(folder / name)))


def zpnlos_watch(*args, **popen):
    return subprocess.Popen([sys.executable, "-m", "zpnlos_cl", "watch", *map(str, args)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
                            **popen)


def test_capture_names_and_settling_files():
    assert is_capture_name(Path("frame01.h5")) and is_capture_name(Path("meas.MAT"))
    for name in (".frame01.h5", "frame01.h5.part", "frame01.recon.h5", "notes.txt", "x.tmp"):
        assert not is_capture_name(Path(name)), name


def test_a_file_is_taken_once_it_has_settled(tmp_path):
    folder = Folder(tmp_path, settle_s=0.2)
    growing = tmp_path / "frame.h5"
    growing.write_bytes(b"x" * 10)
    assert folder.settled() == []  # first seen
    time.sleep(0.25)
    growing.write_bytes(b"x" * 20)  # still being written
    assert folder.settled() == []
    time.sleep(0.25)
    assert folder.settled() == [growing]
    folder.take(growing)
    time.sleep(0.25)
    assert folder.settled() == []  # taken as it is
    growing.write_bytes(b"y" * 30)  # written again: taken again once it settles
    folder.settled()
    time.sleep(0.25)
    assert folder.settled() == [growing]


def test_every_capture_that_appears_is_reconstructed_on_a_set_up_of_its_geometry(tmp_path,
                                                                                 device):
    inbox, out, staging = tmp_path / "in", tmp_path / "out", tmp_path / "staging"
    for path in (inbox, staging):
        path.mkdir()
    write_capture(inbox / "frame00.h5", frame(0))  # there before the watch starts
    (inbox / "notes.h5").write_text("not a capture")

    def acquisition():
        time.sleep(1.0)
        deliver(inbox, "frame01.h5", frame(1), staging)  # renamed into place
        time.sleep(0.5)
        write_capture(inbox / "frame02.h5", frame(2))  # written in place, then settles
        time.sleep(0.5)
        deliver(inbox, "wide.h5", frame(3, wall=12), staging)  # another geometry
        time.sleep(0.5)
        deliver(inbox, "frame03.h5", frame(3), staging)

    writer = threading.Thread(target=acquisition)
    writer.start()
    seen = []
    summary = watch(inbox, out, Options.build("bzp", **DEPTHS), device=device,
                    idle_exit_s=3.0, report=seen.append)
    writer.join()
    by_name = {Path(f.capture).name: f for f in summary.frames}
    assert set(by_name) == {"frame00.h5", "notes.h5", "frame01.h5", "frame02.h5", "wide.h5",
                            "frame03.h5"}
    assert [f.capture for f in seen] == [f.capture for f in summary.frames]  # reported each
    assert by_name["notes.h5"].status == "failed" and "is not an HDF5 file" in \
        by_name["notes.h5"].error
    assert by_name["wide.h5"].status == "done"  # another geometry: set up again
    expected = reconstruct(frame(3, wall=12), "bzp", device=device, **DEPTHS).volume
    got = read_reconstruction(by_name["wide.h5"].output).volume
    assert np.max(np.abs(got - expected)) <= 1e-5 * np.max(expected)
    for k in range(4):
        done = by_name[f"frame{k:02d}.h5"]
        assert done.status == "done" and done.latency_s >= 0 and done.frames_per_s > 0
        expected = reconstruct(frame(k), "bzp", device=device, **DEPTHS).volume
        got = read_reconstruction(done.output).volume
        assert np.max(np.abs(got - expected)) <= 1e-5 * np.max(expected)
    assert sorted(os.listdir(out)) == [f"frame{k:02d}.recon.h5" for k in range(4)] + \
        ["wide.recon.h5"]
    again = watch(inbox, out, Options.build("bzp", **DEPTHS), device=device, idle_exit_s=0.5)
    assert {f.status for f in again.frames if "frame" in f.capture} == {"skipped"}


def test_a_watch_keeps_a_few_set_ups_one_per_geometry(tmp_path):
    from zpnlos_cl.apps.watch import KEPT_SETUPS, Run

    run = Run(Options.build("bzp", backend="numpy", **DEPTHS), None, tmp_path, None, None)
    walls = [8, 10, 12, 14][:KEPT_SETUPS + 1]
    first = run.reconstructor_for(frame(0, wall=walls[0]))
    assert run.reconstructor_for(frame(1, wall=walls[0])) is first  # the same geometry
    made = [run.reconstructor_for(frame(0, wall=w)) for w in walls[1:KEPT_SETUPS]]
    assert run.reconstructor_for(frame(2, wall=walls[0])) is first  # kept, most recent now
    run.reconstructor_for(frame(0, wall=walls[KEPT_SETUPS]))  # one more: the oldest goes
    assert len(run.kept) == KEPT_SETUPS and made[0] not in run.kept and first in run.kept


def test_a_watch_takes_the_clean_up_options(tmp_path):
    inbox, out = tmp_path / "in", tmp_path / "out"
    inbox.mkdir()
    write_capture(inbox / "frame00.h5", frame(0))
    flags = ["--backend", "numpy", "--t-range", "0.5", "3", "--keep-first-bounce",
             "--subtract-background", "--cycles", "0", "--max-frames", "1", "--json"]
    done = subprocess.run([sys.executable, "-m", "zpnlos_cl", "watch", str(inbox), "-o",
                           str(out), *FLAGS, *flags], capture_output=True, text=True, env=ENV,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout.splitlines()[0])["status"] == "done"
    options = read_reconstruction(out / "frame00.recon.h5").attrs["options"]
    assert options["t_range"] == [0.5, 3.0] and options["first_bounce"] == "keep"
    assert options["subtract_background"] is True


def test_the_command_reports_each_frame_and_stops_on_ctrl_c(tmp_path):
    inbox, out = tmp_path / "in", tmp_path / "out"
    inbox.mkdir()
    for k in range(2):
        write_capture(inbox / f"frame{k:02d}.h5", frame(k))
    process = zpnlos_watch(inbox, "-o", out, *FLAGS, "--json")
    lines = []
    deadline = time.time() + 90
    while len(lines) < 2 and time.time() < deadline:
        line = process.stdout.readline()
        if line:
            lines.append(json.loads(line))
    assert [Path(f["capture"]).name for f in lines] == ["frame00.h5", "frame01.h5"]
    assert all(f["status"] == "done" and f["latency_s"] >= 0 for f in lines)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130 and "interrupted" in stderr and "Traceback" not in stderr
    assert not [n for n in os.listdir(out) if n.endswith(".part")]
    assert read_reconstruction(out / "frame01.recon.h5").volume.shape == (5, 16, 16)


def test_a_watched_folder_that_disappears_stops_it_in_one_line(tmp_path):
    inbox = tmp_path / "in"
    inbox.mkdir()
    process = zpnlos_watch(inbox, "-o", tmp_path / "out", *FLAGS)
    time.sleep(3)
    inbox.rmdir()
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 2, stderr
    lines = stderr.strip().splitlines()
    assert len(lines) == 1 and "is gone" in lines[0] and "Traceback" not in stderr


@pytest.mark.parametrize("args, words", [
    (["--z-auto"], "unrecognized arguments: --z-auto"),
    (["--lens", "bzp", "--storage", "asm"], "lens 'rsd' only"),
])
def test_bad_watch_options_are_one_line_before_any_watching(tmp_path, args, words):
    inbox = tmp_path / "in"
    inbox.mkdir()
    result = subprocess.run([sys.executable, "-m", "zpnlos_cl", "watch", str(inbox), "-o",
                             str(tmp_path / "out"), *args], capture_output=True, text=True,
                            env=ENV, timeout=60)
    assert result.returncode == 2 and words in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()
