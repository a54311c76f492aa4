"""Experiment: the whole ``zpnlos reconstruct`` command on the light-cone-transform release's
measured captures against f-k migration on the same captures.

For each scene (``/work/data/lct/data_*.mat`` by default; ``--data``), the command

    python -m zpnlos_cl reconstruct FILE --remove-first-bounce --cycles 4 --lens rsd -o OUT --json

(the flags of the measured-capture path; storage, FFT and sampling left to the planner) is timed
as a subprocess, wall clock, from the interpreter's start to its exit:

* ``warm_s``: the median of ``repeats`` runs after ``FILL_RUNS`` runs that fill the caches
  (compiled kernels in ``POCL_CACHE_DIR``, the backend's records and program binaries in
  ``ZPNLOS_CACHE_DIR``, both this run's own temporary folders, kept between the runs);
  ``fill_runs_s`` the fill runs' times (the backend keeps a program's binary at its second build,
  so the second run pays for fetching the binaries, once);
* ``empty_s`` (``--empty``, the scenes named there; default the first two): one run with fresh,
  empty cache folders — what a first run in a new shape costs;
* ``warm_cpu_s`` and ``warm_faults``: the warm runs' medians of the CPU seconds the command
  used (user and system, every thread) and of its minor page faults (memory it touched for the
  first time): counts of its work that the noise of a shared machine moves far less than the
  wall time;
* ``breakdown``: what the warm command reports (``timings_s``: compile, preparation, phasor field,
  propagation; the rest of the wall time — start-up imports, reading and cleaning the file,
  writing the reconstruction — as ``outside_s``) and ``startup_s``, the interpreter importing the
  command's modules alone (the median of ``repeats`` runs);
* ``fk_s``: f-k migration (:mod:`bench.peers.fk_numpy`, NumPy float32 on every core) after the
  release's preparation (the first 600 bins zeroed, bins summed by 4), its FFTs and
  interpolation alone, in this process: the median of ``repeats`` runs after one on an 8 × 8
  corner (the FFT library's first use);
* ``fk_command_s``: f-k as a whole command (:mod:`bench.peers.fk_command`: a fresh process that
  imports, reads the file, prepares it, migrates and writes the volume), timed as our command is:
  the median of ``repeats`` runs after one. ``warm_over_fk_command`` is the like-for-like ratio
  beside ``warm_over_fk``, the issue's (whole command against f-k's arithmetic alone);
* ``imports``: once per run, a fresh interpreter's seconds (after NumPy's and the package's
  imports, the median of 5 runs each) for ``import scipy.fft`` (``scipy_fft_s``) and for the
  host FFT the CPU device's transforms use, :func:`zpnlos_cl.host_fft.pocketfft`
  (``host_fft_s``: scipy's pocketfft extension loaded by its file; None for code without that
  module);
* ``known_shape``: once per run, in one cache folder, the first scene's command run FILL_RUNS +
  1 times, then every other scene's command once (``first_run_s``): what a user's next capture
  costs, its caches warm for the first one (a new capture needs no build where its programs
  take the frame and the lattice as arguments; code whose programs hold them as constants builds
  them again);
* ``again_s``: the command run again in one process (:mod:`.again`: its entry point called once,
  then ``repeats`` times more, the median of those, on the warm caches): what a notebook,
  ``zpnlos watch`` or a batch worker pays per capture once the interpreter has started.
  ``again_over_fk`` is its ratio to f-k's arithmetic.

``warm_over_fk`` and ``empty_over_warm`` are the ratios per scene; the record's ``medians`` their
medians and largest values. ``--code DIR`` runs the command from another checkout (its commit is
recorded): the "before" numbers of a change.

    python -m bench.command_time.run --out DIR [--scenes data_s_u data_outdoor_s] [--repeats 2]
    python -m bench.command_time.run --out DIR --extra "--fft reikna" --name reikna
    python -m bench.command_time.run --out DIR --plain --name plain  # the defaults alone
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from bench.core import lct_files, provenance
from bench.core.common import log

FLAGS = ("--remove-first-bounce", "--cycles", "4", "--lens", "rsd")
RELEASE_TRIM_BINS, RELEASE_SUM = 600, 4  # the release's z_trim and its sum of bins by 4
BIN_S = 4e-12  # the release's bin_resolution
LIGHT_SPEED = 299792458.0
STARTUP = ("import zpnlos_cl.apps.cli.main, zpnlos_cl.apps.cli.reconstruct, "
           "zpnlos_cl.pipeline.reconstructor, zpnlos_cl.io.formats, pyopencl")


# runs that fill the caches before the warm ones: the first builds every program (a marker kept
# for each), the second keeps their binaries (zpnlos_cl.backends.opencl.binaries)
FILL_RUNS = 2
EXTRA: list[str] = []  # flags added to FLAGS (``--extra``: e.g. ``--fft reikna``)
BASE: list[str] = list(FLAGS)  # the command's own flags: FLAGS, or none (``--plain``)


def command(code: Path, scene: Path, out: Path) -> list[str]:
    """The timed command line."""
    return [sys.executable, "-m", "zpnlos_cl", "reconstruct", str(scene), *BASE, *EXTRA,
            "-o", str(out), "--json", "--quiet"]


def environment(code: Path, caches: Path) -> dict:
    """The command's environment: ``code`` first on the path, its caches under ``caches``, and
    Python's bytecode written and read as an installed package has it (``pip install`` compiles
    it; where the calling environment sets PYTHONDONTWRITEBYTECODE, as these VMs do, every
    module of the checkout would be compiled again at every start, about 0.13 s)."""
    env = dict(os.environ, PYTHONPATH=str(code), POCL_CACHE_DIR=str(caches / "pocl-cache"),
               ZPNLOS_CACHE_DIR=str(caches / "zpnlos-cache"))
    env.pop("ZPNLOS_VKFFT_TUNING", None)  # the default's tuning policy
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env


def timed(argv: list[str], env: dict) -> tuple[float, str]:
    """Wall seconds of ``argv`` run to its end, and its stdout (:func:`timed_usage`)."""
    seconds, stdout, _ = timed_usage(argv, env)
    return seconds, stdout


def timed_usage(argv: list[str], env: dict) -> tuple[float, str, dict]:
    """Wall seconds of ``argv`` run to its end, its stdout and what it used: ``cpu_s`` (user and
    system seconds over all its threads) and ``faults`` (minor page faults: memory touched for
    the first time), from the process's resource usage — counts of work that this shared
    machine's noise moves far less than the wall time. A failure is raised. It runs in the
    checkout on ``env``'s path: ``python -m`` puts the working folder first on the path, before
    PYTHONPATH, so run from another folder it would time that folder's code."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(argv, env=env, capture_output=True, text=True, cwd=env["PYTHONPATH"])
    seconds = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(argv)} failed ({done.returncode}): "
                           f"{done.stderr.strip()[-800:]}")
    usage = {"cpu_s": (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime),
             "faults": after.ru_minflt - before.ru_minflt}
    return seconds, done.stdout, usage


def command_runs(code: Path, scene: Path, caches: Path,
                 repeats: int) -> tuple[list, dict, list, list]:
    """``repeats`` warm wall times of the command (after FILL_RUNS that fill ``caches``), the
    last run's JSON summary, the fill runs' wall times and each warm run's usage
    (:func:`timed_usage`)."""
    env = environment(code, caches)
    out = caches / "out.h5"
    fills = [timed(command(code, scene, out), env)[0] for _ in range(FILL_RUNS)]
    times, summary, usages = [], {}, []
    for _ in range(repeats):
        seconds, stdout, usage = timed_usage(command(code, scene, out), env)
        times.append(seconds)
        usages.append(usage)
        summary = json.loads(stdout)
    return times, summary, fills, usages


def empty_run(code: Path, scene: Path) -> tuple[float, dict]:
    """One run with fresh, empty cache folders: its wall time and JSON summary."""
    with tempfile.TemporaryDirectory(prefix="zpnlos-empty-") as folder:
        seconds, stdout = timed(command(code, scene, Path(folder) / "out.h5"),
                                environment(code, Path(folder)))
    return seconds, json.loads(stdout)


def again_time(code: Path, scene: Path, caches: Path, repeats: int) -> tuple[float, list]:
    """The median seconds of the command run again in one process (:mod:`.again`, this
    checkout's script on ``code``'s package), and each run's."""
    script = Path(__file__).with_name("again.py")
    argv = [sys.executable, str(script), str(scene), str(caches / "again.h5"), str(repeats),
            *BASE, *EXTRA]
    times = json.loads(timed(argv, environment(code, caches))[1])
    return statistics.median(times), times


IMPORT_REPEATS = 5
SCIPY_FFT = "import scipy.fft"
HOST_FFT = "from zpnlos_cl.host_fft import pocketfft; pocketfft()"


def known_shape_runs(code: Path, scenes: list[Path]) -> dict:
    """``known_shape`` (module notes): the first scene, and each other scene's first run's wall
    seconds after it."""
    with tempfile.TemporaryDirectory(prefix="zpnlos-known-") as folder:
        caches = Path(folder)
        env, out = environment(code, caches), caches / "out.h5"
        for _ in range(FILL_RUNS + 1):
            timed(command(code, scenes[0], out), env)
        log(f"after {scenes[0].name}: each other scene's first run")
        return {"after": scenes[0].stem,
                "first_run_s": {scene.stem: timed(command(code, scene, out), env)[0]
                                for scene in scenes[1:]}}


def import_seconds(code: Path, statement: str) -> float:
    """The median seconds (IMPORT_REPEATS fresh interpreters) of ``statement`` after NumPy's
    and the package's imports, run with ``code`` first on the path; a failure is raised."""
    script = ("import time, numpy, zpnlos_cl; start = time.perf_counter(); "
              f"{statement}; print(time.perf_counter() - start)")
    env = dict(os.environ, PYTHONPATH=str(code))
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    times = []
    for _ in range(IMPORT_REPEATS):
        done = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True,
                              text=True, cwd=str(code))
        if done.returncode != 0:
            raise RuntimeError(f"{statement} failed: {done.stderr.strip()[-800:]}")
        times.append(float(done.stdout))
    return statistics.median(times)


def import_costs(code: Path) -> dict:
    """``scipy_fft_s`` and ``host_fft_s`` (module notes)."""
    has_host_fft = (code / "zpnlos_cl" / "host_fft.py").is_file()
    return {"scipy_fft_s": import_seconds(code, SCIPY_FFT),
            "host_fft_s": import_seconds(code, HOST_FFT) if has_host_fft else None}


def startup_time(code: Path, caches: Path, repeats: int) -> float:
    """The median wall time of the interpreter importing the command's modules alone."""
    env = environment(code, caches)
    return statistics.median(timed([sys.executable, "-c", STARTUP], env)[0]
                             for _ in range(repeats))


def release_histograms(scene: Path) -> tuple[np.ndarray, float, float]:
    """The release's preparation of an LCT file: H ``[t, y, x]`` float32 with the first 600
    bins zeroed and bins summed by 4; the wall's side and the summed bin (metres of path)."""
    from scipy.io import loadmat

    fields = loadmat(str(scene))
    H = np.transpose(np.asarray(fields["rect_data"], np.float32), (2, 1, 0)).copy()
    H[:RELEASE_TRIM_BINS] = 0
    bins = H.shape[0] // RELEASE_SUM
    H = H[:bins * RELEASE_SUM].reshape(bins, RELEASE_SUM, *H.shape[1:]).sum(axis=1)
    return H, 2 * float(np.squeeze(fields["width"])), RELEASE_SUM * BIN_S * LIGHT_SPEED


def fk_time(scene: Path, repeats: int) -> tuple[float, list[int]]:
    """The median seconds of f-k's FFTs and interpolation on the prepared capture, and its
    shape ``[t, y, x]``."""
    from bench.peers.fk_numpy import fk_migration

    H, wall, delta_t = release_histograms(scene)
    fk_migration(H[:, :8, :8], wall, delta_t)  # the FFT library's first use
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fk_migration(H, wall, delta_t)
        times.append(time.perf_counter() - start)
    return statistics.median(times), list(H.shape)


def fk_command_time(scene: Path, repeats: int) -> float:
    """The median wall seconds of f-k as a whole command (:mod:`bench.peers.fk_command`), after
    one run that warms the file system's and the FFT library's caches (bytecode written, as
    our command's: :func:`environment`)."""
    env = dict(os.environ, PYTHONPATH=str(provenance.CHECKOUT))
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    with tempfile.TemporaryDirectory(prefix="zpnlos-fk-") as folder:
        argv = [sys.executable, "-m", "bench.peers.fk_command", str(scene),
                str(Path(folder) / "fk.h5")]
        timed(argv, env)
        return statistics.median(timed(argv, env)[0] for _ in range(repeats))


def scene_record(code: Path, scene: Path, repeats: int, empty: bool) -> dict:
    """Every number of one scene (module notes)."""
    with tempfile.TemporaryDirectory(prefix="zpnlos-warm-") as folder:
        caches = Path(folder)
        log(f"{scene.name}: the command, warm")
        warm, summary, fills, usages = command_runs(code, scene, caches, repeats)
        startup = startup_time(code, caches, repeats)
        log(f"{scene.name}: the command again in one process")
        again, again_runs = again_time(code, scene, caches, repeats)
    timings = summary.get("timings_s", {})
    warm_s = statistics.median(warm)
    record = {"scene": scene.stem, "volume_shape": summary.get("shape"),
              "fill_runs_s": fills, "warm_runs_s": warm, "warm_s": warm_s, "startup_s": startup,
              "warm_cpu_s": statistics.median(u["cpu_s"] for u in usages),
              "warm_faults": statistics.median(u["faults"] for u in usages),
              "again_runs_s": again_runs, "again_s": again,
              "breakdown": {**timings, "outside_s": warm_s - float(timings.get("total", 0.0))},
              "storage": summary.get("storage"), "fft": summary.get("fft"),
              "choices": summary.get("choices"), "planes": summary.get("planes"),
              "frequencies": summary.get("frequencies"), "fft_shape": summary.get("fft_shape")}
    log(f"{scene.name}: f-k")
    record["fk_s"], record["fk_shape"] = fk_time(scene, repeats)
    record["warm_over_fk"] = warm_s / record["fk_s"]
    record["again_over_fk"] = again / record["fk_s"]
    record["fk_command_s"] = fk_command_time(scene, repeats)
    record["warm_over_fk_command"] = warm_s / record["fk_command_s"]
    if empty:
        log(f"{scene.name}: the command, empty caches")
        record["empty_s"], first = empty_run(code, scene)
        record["empty_breakdown"] = first.get("timings_s")
        record["empty_over_warm"] = record["empty_s"] / warm_s
    return record


def medians(scenes: list[dict]) -> dict:
    """The ratios' medians and largest values over the scenes."""
    ratio = [s["warm_over_fk"] for s in scenes]
    empty = [s["empty_over_warm"] for s in scenes if "empty_over_warm" in s]
    whole = [s["warm_over_fk_command"] for s in scenes if "warm_over_fk_command" in s]
    again = [s["again_over_fk"] for s in scenes if "again_over_fk" in s]
    return {"warm_over_fk": statistics.median(ratio), "warm_over_fk_max": max(ratio),
            "warm_over_fk_command": statistics.median(whole) if whole else None,
            "again_over_fk": statistics.median(again) if again else None,
            "empty_over_warm_max": max(empty) if empty else None}


def code_commit(code: Path) -> str | None:
    """The commit of the checkout ``code`` (None where it is no git checkout: an export)."""
    done = subprocess.run(["git", "-C", str(code), "rev-parse", "HEAD"], capture_output=True,
                          text=True)
    return done.stdout.strip() if done.returncode == 0 else None


def run(ctx: dict) -> dict:
    """The experiment's record (JSON-ready) for ``ctx``: ``scenes`` (paths), ``repeats``,
    ``empty`` (scene names run with empty caches), ``code`` (the checkout run) and
    ``code_commit`` (its commit, where known)."""
    code = Path(ctx.get("code") or provenance.CHECKOUT)
    EXTRA[:] = list(ctx.get("extra") or [])
    BASE[:] = [] if ctx.get("plain") else list(FLAGS)
    scenes = [scene_record(code, Path(s), ctx["repeats"], Path(s).stem in ctx["empty"])
              for s in ctx["scenes"]]
    known = known_shape_runs(code, [Path(s) for s in ctx["scenes"]]) \
        if len(ctx["scenes"]) > 1 else None
    return {"flags": BASE + EXTRA, "plain": bool(ctx.get("plain")), "repeats": ctx["repeats"],
            "code": str(code), "imports": import_costs(code), "known_shape": known,
            "code_commit": ctx.get("code_commit") or code_commit(code),
            "scenes": scenes, "medians": medians(scenes)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="results folder")
    lct_files.add_arguments(parser)
    parser.add_argument("--empty", nargs="*", default=None,
                        help="scenes run once with empty caches (default the first two)")
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--code", default=None, help="the checkout whose command is timed")
    parser.add_argument("--code-commit", default=None, help="its commit (an exported tree)")
    parser.add_argument("--name", default="command_time", help="result file's name")
    parser.add_argument("--plain", action="store_true", help="the plain command: no flags but "
                        "--extra's (the defaults a new user gets)")
    parser.add_argument("--extra", default="", help="flags added to the command's, one string "
                        "(e.g. '--fft reikna': the install without the VkFFT extra)")
    args = parser.parse_args(argv)
    data, names = Path(args.data), lct_files.scene_names(args)
    scenes = [data / f"{name}.mat" for name in names]
    empty = names[:2] if args.empty is None else args.empty
    from zpnlos_cl.backends.opencl.device import get_device

    began = provenance.begin(device=get_device().name)
    record = run({"scenes": scenes, "repeats": args.repeats, "empty": empty, "code": args.code,
                  "code_commit": args.code_commit, "extra": args.extra.split(),
                  "plain": args.plain})
    out = Path(args.out)
    provenance.write_json(out / f"{args.name}.json", record, began)
    from bench.command_time.report import write_report

    write_report(out, args.name)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
