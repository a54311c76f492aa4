"""Batches on Dask (zpnlos_cl.batch, ``zpnlos batch``): a local cluster of 2 worker processes
reconstructs small captures (16² walls, few planes) as one process would, a corrupt capture is a
failed row, a killed worker loses nothing, a re-run skips what is done, and the benchmark's sweeps
give the serial run's results on the cluster."""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import zpnlos_cl
from zpnlos_cl import point_capture, read_capture, read_reconstruction, reconstruct
from zpnlos_cl.apps.batch.cluster import POCL_THREAD_ENVS, assign_devices, local_cluster
from zpnlos_cl.apps.batch.inputs import expand_inputs, output_name
from zpnlos_cl.pipeline.options import Options
from zpnlos_cl.apps.batch.run import run_batch
from zpnlos_cl.apps.batch.task import reconstruct_file
from zpnlos_cl import write_capture
from zpnlos_cl.errors import DeviceError, OptionError

ROOT = Path(__file__).resolve().parents[2]
ENV = dict(os.environ, PYTHONPATH=str(Path(zpnlos_cl.__file__).resolve().parent.parent))
OPTIONS = {"planes": 4, "z_min": 0.3, "z_max": 0.7}
CLI_OPTIONS = ["--planes", "4", "--z-min", "0.3", "--z-max", "0.7"]


def zpnlos(*args, timeout=180):
    return subprocess.run([sys.executable, "-m", "zpnlos_cl", *map(str, args)],
                          capture_output=True, text=True, timeout=timeout, env=ENV)


def make_captures(folder: Path, count: int, wall: int = 16, prefix: str = "frame") -> list[Path]:
    """``count`` point-reflector captures, each with its point elsewhere."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for i in range(count):
        point = (-0.2 + 0.08 * i, 0.05 * (i % 3) - 0.05, 0.4 + 0.05 * i)
        paths.append(write_capture(folder / f"{prefix}{i:02d}.h5",
                                   point_capture([point], wall_points=wall)))
    return paths


def assert_same_as_one_process(capture: Path, output: Path, lens="bzp", **options) -> None:
    """The output holds the volume an in-process reconstruct() of the capture gives."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        expected = reconstruct(read_capture(capture), lens, **options).volume
    got = read_reconstruction(output)
    assert got.volume.shape == expected.shape
    assert np.max(np.abs(got.volume - expected)) <= 1e-6 * np.max(expected)
    assert got.attrs["capture_sha256"] and got.attrs["batch_options_key"]


# the checkout's bench package on the path before any worker starts (spawned workers inherit
# sys.path), whichever test starts the cluster first
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))


@pytest.fixture(scope="module")
def cluster():
    """A local cluster of 2 worker processes (each bound by zpnlos_cl.batch) and a client."""
    from distributed import Client

    local = local_cluster(workers=2)
    client = Client(local, set_as_default=False)
    client.wait_for_workers(2, timeout=120)
    yield SimpleNamespace(address=local.scheduler_address, client=client, cluster=local)
    client.close()
    local.close()


# --- no cluster -------------------------------------------------------------------------------

def test_inputs_are_files_globs_and_lists(tmp_path):
    a, b, c = make_captures(tmp_path / "data", 3, wall=4)
    (tmp_path / "data" / "frame00.recon.h5").write_text("an output, not a capture")
    listing = tmp_path / "data" / "list.txt"
    listing.write_text("# captures\nframe02.h5\n\nframe00.h5\n")
    got = expand_inputs([str(tmp_path / "data" / "*.h5"), f"@{listing}", str(b)])
    assert got == [a, b, c]  # each once, in order; the .recon.h5 left out
    assert expand_inputs([f"@{listing}"]) == [c, a]  # relative to the list's folder
    missing = tmp_path / "missing.h5"  # a plain path that does not exist becomes a failed row
    assert expand_inputs([missing]) == [missing]
    with pytest.raises(OptionError, match="no capture matched"):
        expand_inputs([str(tmp_path / "none" / "*.h5")])
    with pytest.raises(OptionError, match="list file"):
        expand_inputs([f"@{tmp_path / 'nolist.txt'}"])
    twin = make_captures(tmp_path / "other", 1, wall=4)[0]
    with pytest.raises(OptionError, match="both write frame00.recon.h5"):
        expand_inputs([a, twin])
    assert output_name("x/frame07.hdf5") == "frame07.recon.h5"


def test_options_are_checked_and_keyed_before_anything_runs(tmp_path):
    base = Options.build(lens="pzp", planes=4)
    assert base.resolved_lens.bits == 2 and base.resolved_lens.packed is True  # lens defaults
    assert base.key() == Options.build(lens="PZP", bits=2, packed=True, planes=4.0).key()
    assert base.key() != Options.build(lens="pzp", planes=5).key()
    for bad, words in [({"lens": "pzp", "bits": 9}, "bits must be 1 to 8"),
                       ({"planes": 0}, "planes must be"), ({"storage": "disk"}, "storage"),
                       ({"wavelength_m": 0.1, "wavelength_delta": 4}, "not both"),
                       ({"colour": 1}, "unknown reconstruction option")]:
        with pytest.raises(OptionError, match=words):
            Options.build(**bad)
    with pytest.raises(OptionError, match="parent"):
        run_batch(["x.h5"], tmp_path / "no" / "out")
    with pytest.raises(OptionError, match="local cluster"):
        run_batch(["x.h5"], tmp_path / "out", scheduler="tcp://127.0.0.1:1", workers=2)


def test_workers_get_their_own_gpu_or_a_share_of_the_cpu():
    gpus = [(0, 0, True), (0, 1, True), (1, 0, False)]
    envs = assign_devices(gpus, None)
    assert [e["ZPNLOS_DEVICE"] for e in envs] == ["0:0", "0:1"]  # one worker per GPU
    assert all(e["PYOPENCL_CTX"] == e["ZPNLOS_DEVICE"] for e in envs)
    assert not any(k in e for e in envs for k in POCL_THREAD_ENVS)
    assert len(assign_devices(gpus, 1)) == 1
    with pytest.raises(OptionError, match="never share a GPU"):
        assign_devices(gpus, 3)
    with pytest.raises(OptionError, match="never share a GPU"):
        assign_devices(gpus, 2, spec_device=(0, 1, True))
    cpu = [(0, 0, False)]
    envs = assign_devices(cpu, 2, cpu_count=8, environ={})
    assert [e["ZPNLOS_DEVICE"] for e in envs] == ["0:0", "0:0"]  # PoCL's CPU is shared...
    assert all(e[k] == "4" for e in envs for k in POCL_THREAD_ENVS)  # ... by threads
    assert assign_devices(cpu, 3, cpu_count=2, environ={})[0]["POCL_MAX_PTHREAD_COUNT"] == "1"
    assert assign_devices(cpu, 2, cpu_threads=3, cpu_count=8,
                                environ={})[1]["POCL_CPU_MAX_CU_NUM"] == "3"
    assert assign_devices(cpu, 2, cpu_count=8, environ={"POCL_MAX_PTHREAD_COUNT": "2"})[
        0]["POCL_MAX_PTHREAD_COUNT"] == "2"
    with pytest.raises(DeviceError):
        assign_devices([], None)


def test_pocl_thread_limit_reaches_the_device(tmp_path):
    """The environment variable set per worker limits PoCL's CPU device in a fresh process."""
    code = ("import pyopencl as cl; d = [d for p in cl.get_platforms() for d in p.get_devices()]; "
            "print(min(x.max_compute_units for x in d))")
    env = dict(ENV, **{k: "1" for k in POCL_THREAD_ENVS})
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env,
                            timeout=60)
    assert result.returncode == 0 and result.stdout.strip() == "1", result.stderr


def test_a_task_skips_only_a_matching_output(tmp_path, device):
    capture = make_captures(tmp_path, 1)[0]
    out = tmp_path / "out.recon.h5"
    options = Options.build(**OPTIONS)
    key = options.key()
    first = reconstruct_file(capture, out, options, key)
    assert first["status"] == "done" and first["error"] == "" and first["worker"] == "local"
    assert first["compute_units"] == device.device.max_compute_units
    assert_same_as_one_process(capture, out, **OPTIONS)
    stamp = out.stat().st_mtime_ns
    again = reconstruct_file(capture, out, options, key)
    assert again["status"] == "skipped" and out.stat().st_mtime_ns == stamp
    assert again["total_s"] == first["total_s"]  # the timings of the run that made it
    other = Options.build(**dict(OPTIONS, planes=5))
    assert reconstruct_file(capture, out, other, other.key())[
        "status"] == "done"
    assert read_reconstruction(out).volume.shape[0] == 5
    out.write_bytes(out.read_bytes()[:200])  # damaged: redone, not trusted
    assert reconstruct_file(capture, out, other, other.key())[
        "status"] == "done"
    bad = tmp_path / "bad.h5"
    bad.write_text("not a capture")
    row = reconstruct_file(bad, tmp_path / "bad.recon.h5", options, key)
    assert row["status"] == "failed" and "not an HDF5 file" in row["error"]
    assert "\n" not in row["error"] and not (tmp_path / "bad.recon.h5").exists()


def test_a_task_passes_a_region_and_sampling_on(tmp_path, device):
    """Region and sampling options reach reconstruct(): the output is the region's volume."""
    capture = make_captures(tmp_path, 1, wall=32)[0]
    out = tmp_path / "region.recon.h5"
    region = dict(OPTIONS, x_range=(-0.3, 0.2), y_range=(-0.1, 0.3), sampling="auto")
    options = Options.build(**region)
    row = reconstruct_file(capture, out, options, options.key())
    assert row["status"] == "done", row["error"]
    assert_same_as_one_process(capture, out, **region)
    assert read_reconstruction(out).volume.shape[1:] != read_capture(capture).shape


# --- a local cluster of 2 worker processes -----------------------------------------------------

def test_two_workers_reconstruct_as_one_process_and_a_rerun_skips(cluster, tmp_path):
    captures = make_captures(tmp_path / "in", 6)
    out = tmp_path / "out"
    seen = []
    summary = run_batch([str(tmp_path / "in" / "*.h5")], out, scheduler=cluster.address,
                              progress=lambda row, done, total: seen.append((done, total)),
                              **OPTIONS)
    assert summary.counts == {"done": 6, "skipped": 0, "failed": 0} and summary.ok
    assert seen == [(0, 6)] + [(k, 6) for k in range(1, 7)]
    workers = {w["worker"]: w for w in summary.workers}
    assert len(workers) == 2
    for capture, row in zip(captures, summary.rows):
        assert row.capture == str(capture) and row.output == str(out / output(capture))
        assert_same_as_one_process(capture, Path(row.output), **OPTIONS)
        assert row.worker in workers and row.device and row.task_s > 0
        if not workers[row.worker]["gpu"]:  # PoCL's CPU: this worker's share of the threads
            assert row.compute_units == max(1, (os.cpu_count() or 1) // 2)
    table = (out / "summary.csv").read_text().splitlines()
    assert len(table) == 7 and table[0].startswith("capture,output,status,error")
    assert json.loads((out / "summary.json").read_text())["done"] == 6
    stamps = {p.name: p.stat().st_mtime_ns for p in out.glob("*.recon.h5")}
    again = run_batch([str(tmp_path / "in" / "*.h5")], out, scheduler=cluster.address,
                            **OPTIONS)
    assert [row.status for row in again.rows] == ["skipped"] * 6
    assert {p.name: p.stat().st_mtime_ns for p in out.glob("*.recon.h5")} == stamps
    assert json.loads((out / "summary.json").read_text())["skipped"] == 6


# Every reconstruction option with a value other than its default, in three sets (some options
# exclude others: a lens's own options, the wavelength in metres or in Δ, depths or a range, the
# NumPy backend or an FFT library). Each set's capture is written to a file and run as a batch.
EVERY_OPTION = {
    "pulse, multi-laser": ("two lasers", dict(
        lens="pzp", bits=3, packed=False, storage="spatial", wavelength_delta=5, cycles=3,
        frequencies="window", planes=5, z_auto=True, x_range=(-0.3, 0.2), y_range=(-0.2, 0.25),
        laser=1, memory_budget="BINDING")),
    "trimmed, numpy": ("one laser", dict(
        lens="trimmed", window=5, storage="spectral", backend="numpy", wavelength_m=0.3,
        depths=[0.35, 0.45, 0.55], memory_budget="BINDING")),
    # the storage left to the planner, with a tolerance that lets asm in; the FFT library the
    # planner would not take
    "rsd, native lattice": ("one laser", dict(
        lens="rsd", tolerance=0.2, sampling="native", z_min=0.35, z_max=0.6, planes=6,
        fft="OTHER", t_range=(0.2, 3.0), first_bounce="keep", subtract_background=True)),
    "confocal pulse, summed per frequency": ("confocal", dict(
        lens="rsd", cycles=4, pulse_sum="per-frequency", depths=[0.4, 0.45])),
}
IGNORED = ("timings_s", "device", "allocated_bytes")  # what may differ from run to run


def reconstruction_options() -> dict:
    """Every reconstruction option (the fields of zpnlos_cl.Options) with its default."""
    import dataclasses

    from zpnlos_cl.pipeline.options import OPTION_NAMES

    defaults = {f.name: f.default for f in dataclasses.fields(zpnlos_cl.Options)}
    return {name: defaults[name] for name in OPTION_NAMES}


def quiet_reconstruct(capture, **options):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return reconstruct(capture, **options)


def json_values(value):
    """A summary value as JSON would hold it (arrays and tuples as lists)."""
    from zpnlos_cl.io.files import json_ready

    return json.loads(json.dumps(json_ready(np.asarray(value).tolist()
                                            if isinstance(value, np.ndarray) else value)))


def outcome(recon) -> tuple[np.ndarray, dict]:
    """What a reconstruction produced: its volume and its summary, less the run-to-run parts."""
    summary = {k: json_values(v) for k, v in recon.summary().items() if k not in IGNORED}
    return np.asarray(recon.volume), summary


def same_outcome(a, b) -> bool:
    (va, sa), (vb, sb) = a, b
    return (va.shape == vb.shape and np.max(np.abs(va - vb)) <= 1e-6 * np.max(vb)
            and sa.keys() == sb.keys() and all(
                sa[k] == pytest.approx(sb[k]) if isinstance(sb[k], (int, float, list))
                and not isinstance(sb[k], bool) else sa[k] == sb[k] for k in sb))


def test_every_option_set_gives_every_reconstruction_option_a_non_default_value():
    defaults = reconstruction_options()
    given = set().union(*(options for _, options in EVERY_OPTION.values()))
    assert given == set(defaults)
    for _, options in EVERY_OPTION.values():
        assert all(value != defaults[name] for name, value in options.items())


@pytest.mark.parametrize("name", list(EVERY_OPTION))
def test_a_batch_passes_every_reconstruction_option_on(cluster, tmp_path, name):
    """A batch's output is what reconstruct() gives with the same options: its volume and its
    summary (lens, storage, backend, FFT library, wavelength, frequencies, voxels, laser, bank and
    planned bytes...). Each option matters here: left at its default, reconstruct() gives
    another volume or summary (or refuses the rest), so a batch that dropped one would fail."""
    kind, options = EVERY_OPTION[name]
    if options.get("fft") == "OTHER":  # the library the default (fft=None) does not choose
        from zpnlos_cl.backends.opencl.fft.vkfft import can_import_pyvkfft

        if not can_import_pyvkfft():
            pytest.skip("pyvkfft is not installed (the vkfft extra): one library only")
        chosen = quiet_reconstruct(point_capture([(0, 0, 0.5)], wall_points=8), planes=1).fft
        options = dict(options, fft="reikna" if chosen == "vkfft" else "vkfft")
    point = (0.05, -0.1, 0.45)
    capture = (point_capture([point], wall_points=16, lasers=[(-0.3, 0.0), (0.3, 0.1)])
               if kind == "two lasers" else
               point_capture([point], wall_points=16, confocal=True) if kind == "confocal" else
               point_capture([point], wall_points=16))
    options = dict(options)
    if options.get("memory_budget") == "BINDING":  # a budget below what the run plans freely
        free = quiet_reconstruct(capture, **{k: v for k, v in options.items()
                                             if k != "memory_budget"})
        options["memory_budget"] = free.planned_bytes * 3 // 4
    expected = outcome(quiet_reconstruct(capture, **options))
    for option in options:
        try:
            dropped = outcome(quiet_reconstruct(capture, **{k: v for k, v in options.items()
                                                            if k != option}))
        except zpnlos_cl.ZpnlosError:
            continue  # the others are refused without it: it matters
        assert not same_outcome(dropped, expected), f"{option} changes nothing here"
    path = write_capture(tmp_path / "capture.h5", capture)
    summary = run_batch([str(path)], tmp_path / "out", scheduler=cluster.address, **options)
    assert summary.counts["done"] == 1, [row.error for row in summary.failed]
    got = read_reconstruction(summary.rows[0].output)
    attrs = {k: json_values(got.attrs[k]) for k in expected[1]}
    assert same_outcome((got.volume, attrs), expected)


def output(capture: Path) -> str:
    return output_name(capture)


def executing(dask_worker):
    """The keys a worker is running now (run on the workers)."""
    return [str(task.key) for task in dask_worker.state.executing]


def test_a_killed_worker_loses_nothing(cluster, tmp_path):
    options = {"planes": 150, "z_min": 0.3, "z_max": 0.7, "lens": "rsd", "cycles": 1}
    captures = make_captures(tmp_path / "in", 4)
    out = tmp_path / "out"
    result = {}
    thread = threading.Thread(target=lambda: result.update(summary=run_batch(
        captures, out, scheduler=cluster.address, **options)))
    thread.start()
    client, killed = cluster.client, None
    deadline = time.monotonic() + 60
    while killed is None and time.monotonic() < deadline:
        running = {w: keys for w, keys in client.run(executing).items()
                   if any(k.startswith("zpnlos-batch") for k in keys)}
        if running:
            address, keys = next(iter(running.items()))
            pid = client.run(os.getpid, workers=[address])[address]
            os.kill(pid, signal.SIGKILL)
            killed = (address, keys[0])
        else:
            time.sleep(0.05)
    thread.join(timeout=120)
    assert killed is not None, "no task ran on a worker"
    summary = result["summary"]
    assert summary.ok, [row.error for row in summary.rows]
    capture_index = int(killed[1].split("-")[3])  # zpnlos-batch-TOKEN-INDEX-NAME
    assert summary.rows[capture_index].worker != killed[0]  # run again on another worker
    for capture, row in zip(captures, summary.rows):
        reopened = read_reconstruction(row.output)  # complete: it reads
        assert reopened.volume.shape == (150, 16, 16)
        assert reopened.attrs["capture_sha256"]
    assert_same_as_one_process(captures[capture_index], out / output(captures[capture_index]),
                               **options)
    assert sorted(p.name for p in out.iterdir()) == sorted(
        [output(c) for c in captures] + ["summary.csv", "summary.json"])  # no .part left
    client.wait_for_workers(2, timeout=60)  # the nanny restarted the killed worker


def test_the_sweeps_on_the_cluster_equal_the_serial_run(cluster, device):
    from bench.core.config import Config
    from bench.sweeps import run as sweeps

    cfg = Config(SimpleNamespace(quick=True, wall=None, planes=None, scenes="R",
                                 backends="opencl", sweep_wall=16))
    cfg.near_walls, cfg.offsets, cfg.wavelengths = [], [], []
    cfg.window_fractions, cfg.trimmed_depths = [0.5], [1.0]
    cfg.photons, cfg.photon_walls = [1e3], [16]
    serial = sweeps.run_sweeps(cfg, device)
    assert len(serial["trimmed"]) == 4 and len(serial["photons"]) == 8
    assert sweeps.run_sweeps(cfg, device, client=cluster.client) == serial


# --- the command ------------------------------------------------------------------------------

def test_the_command_records_a_corrupt_capture_and_writes_the_others(tmp_path):
    captures = make_captures(tmp_path / "in", 6)
    corrupt = captures[3]
    corrupt.write_bytes(corrupt.read_bytes()[:3000])  # truncated
    out = tmp_path / "out"
    result = zpnlos("batch", tmp_path / "in" / "*.h5", "-o", out, "--workers", "2", "--json",
                    "--verbose", *CLI_OPTIONS)
    assert result.returncode == 1, result.stderr
    summary = json.loads(result.stdout)
    rows = {Path(row["capture"]).name: row for row in summary["rows"]}
    assert summary["failed"] == 1 and summary["done"] == 5 and len(rows) == 6
    assert rows[corrupt.name]["status"] == "failed" and "truncated" in rows[corrupt.name]["error"]
    lines = [line for line in result.stderr.splitlines() if line.startswith("[")]
    assert len(lines) == 6 and sum("failed" in line for line in lines) == 1
    for capture in captures:
        assert (out / output(capture)).exists() == (capture != corrupt)
    for capture in captures[:3]:
        assert_same_as_one_process(capture, out / output(capture), **OPTIONS)
    table = (out / "summary.csv").read_text().splitlines()
    assert len(table) == 7 and sum(",failed," in line for line in table) == 1


@pytest.mark.parametrize("args, words", [
    (["{tmp}/none/*.h5", "-o", "{tmp}/out"], ["no capture matched"]),
    (["{tmp}/a.h5", "-o", "{tmp}/no/such/out"], ["does not exist"]),
    (["{tmp}/a.h5", "-o", "{tmp}/out", "--colour", "red"], ["unrecognized"]),
    (["{tmp}/a.h5", "-o", "{tmp}/out", "--lens", "pzp", "--bits", "9"], ["bits must be 1 to 8"]),
    (["{tmp}/a.h5", "-o", "{tmp}/out", "--workers", "0"], ["workers must be"]),
    (["{tmp}/a.h5", "-o", "{tmp}/out", "--scheduler", "tcp://127.0.0.1:1", "--workers", "2"],
     ["local cluster"]),
])
def test_command_mistakes_exit_2_with_one_line(tmp_path, args, words):
    result = zpnlos("batch", *[a.replace("{tmp}", str(tmp_path)) for a in args])
    assert result.returncode == 2, (result.stdout, result.stderr)
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.stderr, result.stderr
    assert all(word in lines[0] for word in words), lines[0]
    assert not (tmp_path / "out").exists()


def test_a_worker_sets_up_once_per_geometry_and_keeps_the_bank(tmp_path, device):
    """Tasks of one worker reuse its Reconstructor: the spectral bank is made for the first
    capture of a geometry only, and every output is the one-shot volume."""
    (tmp_path / "in").mkdir()
    captures = [write_capture(tmp_path / "in" / f"frame{k}.h5", point_capture(
        [(-0.2 + 0.1 * k, 0.05 * k, 0.4 + 0.05 * k)], wall_points=16, n_bins=96))
        for k in range(3)]  # one geometry: the same wall and bins, scenes of their own
    small = make_captures(tmp_path / "small", 1, wall=8, prefix="small")[0]
    options = Options.build(storage="spectral", **OPTIONS)
    rows = [reconstruct_file(c, tmp_path / f"{Path(c).stem}.recon.h5", options, options.key())
            for c in [*captures, small]]
    assert [r["status"] for r in rows] == ["done"] * 4, [r["error"] for r in rows]
    generation = [r["generation_s"] for r in rows]
    assert generation[0] > 0 and generation[1] == 0 and generation[2] == 0
    assert generation[3] > 0  # another geometry: a set-up of its own
    for capture in [*captures, small]:
        assert_same_as_one_process(capture, tmp_path / f"{Path(capture).stem}.recon.h5",
                                   storage="spectral", **OPTIONS)
