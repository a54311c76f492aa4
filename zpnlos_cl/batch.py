"""Many captures on a Dask cluster: :func:`run_batch` (``zpnlos batch``).

Every capture is reconstructed with the same options by one Dask task, into one file per
capture in the output folder, named after it (``frame007.h5`` → ``frame007.recon.h5``); the
folder also gets ``summary.csv`` and ``summary.json``, one row per capture: its status
(``done``, ``skipped`` or ``failed``), the one-line error of a failed one, its timings, bank and
device bytes, the device and the worker that ran it.

>>> from zpnlos_cl.batch import run_batch
>>> summary = run_batch(["captures/*.h5"], "recons", lens="bzp", planes=64)   # local cluster
>>> summary.counts, summary.failed                   # {'done': 40, ...}, [rows that failed]
>>> run_batch(["@frames.txt"], "recons", scheduler="tcp://head:8786", lens="pzp", bits=2)

**Inputs** are capture files, glob patterns (``data/*.h5``, ``**`` recursing; a match whose name
ends in ``.recon.h5`` is an output, not a capture, and is left out) or ``@LIST``: a text file of
paths or patterns, one a line (blank lines and ``#`` comments ignored, relative paths relative to
the list's folder). A path that does not exist is a failed row; a pattern that matches nothing
adds nothing, and no capture at all is an :class:`~zpnlos_cl.errors.OptionError`, as are two
captures whose outputs would have the same name.

**Cluster.** ``scheduler="tcp://host:8786"`` uses a running Dask cluster (its workers must see
the same paths). Without it a local cluster is started (:func:`local_cluster`): one worker
process per OpenCL GPU found, else one on the default device, or ``workers=N``; one thread per
worker; it is closed at the end.

**Devices.** A worker opens its OpenCL context once and keeps it (:func:`worker_device`, cached
per process, with its compiled programs); one reconstruction at a time runs on it. A worker is
bound to its device by the environment variable ``ZPNLOS_DEVICE`` (``P:D`` as ``zpnlos devices``
lists them, or a part of the device's name; unset: ``PYOPENCL_CTX``, then the default rule of
:mod:`zpnlos_cl.device`). The local cluster gives each worker a GPU of its own
(``ZPNLOS_DEVICE`` and ``PYOPENCL_CTX`` in its environment) and refuses more workers than GPUs;
on a machine without a GPU its workers share PoCL's CPU device, each limited to
``cpu_threads`` threads (default: cores / workers) by ``POCL_MAX_PTHREAD_COUNT`` (PoCL ≤ 3) and
``POCL_CPU_MAX_CU_NUM`` (PoCL ≥ 4). On a running cluster, start each worker with its own
``ZPNLOS_DEVICE`` (``ZPNLOS_DEVICE=0:1 dask worker tcp://head:8786 --nthreads 1``); before any
task runs, the batch asks every worker which device it would open and refuses two workers of
one host on the same GPU.

**Nothing lost, nothing half-written.** Outputs are written to a temporary name and renamed
when complete; temporaries a killed worker left behind are removed at the end. An output that
exists and matches — its ``capture_sha256`` attribute is the capture file's SHA-256 and its
``batch_options_key`` the key of these options (:func:`options_key`; the device is not part
of it) — is not redone: its row says ``skipped``, so a batch re-run after a crash does only the
rest. A capture that fails (a bad file, a bad option for it, a device error) is a ``failed`` row
with its one-line error and the others go on. A worker that dies mid-task has its task run again
on another worker by the scheduler (up to Dask's ``distributed.scheduler.allowed-failures``, 3 by
default; a capture that kills that many workers is a failed row).
"""

from __future__ import annotations

import csv
import glob
import hashlib
import io
import json
import logging
import os
import socket
import sys
import threading
import time
import uuid
import warnings
from dataclasses import asdict, dataclass, field
from pathlib import Path

from .errors import CaptureError, DeviceError, OptionError, ZpnlosError, ZpnlosWarning

__all__ = ["BatchRow", "BatchSummary", "DEVICE_ENV", "OUTPUT_SUFFIX", "POCL_THREAD_ENVS",
           "assign_devices", "batch_options", "can_import", "check_workers", "expand_inputs",
           "format_row", "local_cluster", "local_environments", "matching_output",
           "options_key", "output_name", "reconstruct_file", "run_batch", "worker_device"]

DEVICE_ENV = "ZPNLOS_DEVICE"
# PoCL's CPU threads: POCL_MAX_PTHREAD_COUNT up to PoCL 3 (checked: 3.0 reports that many compute
# units), POCL_CPU_MAX_CU_NUM from PoCL 4 on; both are set, each PoCL reads its own
POCL_THREAD_ENVS = ("POCL_MAX_PTHREAD_COUNT", "POCL_CPU_MAX_CU_NUM")
OUTPUT_SUFFIX = ".recon.h5"
SUMMARY_NAMES = ("summary.csv", "summary.json")
RECONSTRUCT_OPTIONS = ("lens", "bits", "window", "packed", "storage", "backend", "wavelength_m",
                       "wavelength_delta", "cycles", "frequencies", "depths", "z_min", "z_max",
                       "planes", "z_auto", "x_range", "y_range", "sampling", "laser",
                       "memory_budget", "fft")
STATUSES = ("done", "skipped", "failed")
WORKER_START_TIMEOUT_S = 120

# one reconstruction at a time per process on the device it holds, however many threads a
# worker runs
_DEVICE_LOCK = threading.Lock()


# --- rows and the summary -----------------------------------------------------------------------

@dataclass
class BatchRow:
    """One capture of a batch.

    Attributes:
        capture: the capture file (as given or expanded); output: its reconstruction file.
        status: ``done`` (reconstructed now), ``skipped`` (a matching output was there) or
            ``failed``.
        error: the one-line reason of a failed row (empty otherwise).
        task_s: seconds of the task on its worker (hashing, reading, reconstructing, writing);
            ``compile_s`` ... ``total_s``: the reconstruction's own timings (of the earlier run
            for a skipped row).
        bank_bytes, allocated_bytes: the kernel bank and the most device bytes held at once.
        device: the device that ran it; compute_units: its compute units as this worker sees
            them (PoCL CPU: its thread limit); worker: the Dask worker's address (``local`` outside
            a cluster); warnings: lens warnings, joined by `` | ``.
    """

    capture: str
    output: str
    status: str = "failed"
    error: str = ""
    task_s: float | None = None
    compile_s: float | None = None
    phasor_field_s: float | None = None
    generation_s: float | None = None
    propagation_s: float | None = None
    total_s: float | None = None
    bank_bytes: int | None = None
    allocated_bytes: int | None = None
    device: str = ""
    compute_units: int | None = None
    worker: str = ""
    warnings: str = ""


FIELDS = tuple(BatchRow.__dataclass_fields__)


@dataclass
class BatchSummary:
    """The result of :func:`run_batch`: one :class:`BatchRow` per capture, in input order."""

    rows: list[BatchRow]
    out_dir: Path
    options: dict
    options_key: str
    scheduler: str
    workers: list[dict] = field(default_factory=list)
    elapsed_s: float = 0.0

    @property
    def counts(self) -> dict:
        """``{"done": n, "skipped": n, "failed": n}``."""
        return {status: sum(row.status == status for row in self.rows) for status in STATUSES}

    @property
    def failed(self) -> list[BatchRow]:
        """The rows that failed."""
        return [row for row in self.rows if row.status == "failed"]

    @property
    def ok(self) -> bool:
        """Whether every capture is done or skipped."""
        return not self.failed

    def as_dict(self) -> dict:
        """Plain JSON-ready values (what ``summary.json`` holds)."""
        return {"total": len(self.rows), **self.counts, "elapsed_s": round(self.elapsed_s, 3),
                "out_dir": str(self.out_dir), "scheduler": self.scheduler,
                "workers": self.workers, "options": self.options, "options_key": self.options_key,
                "rows": [asdict(row) for row in self.rows]}

    def write(self) -> tuple[Path, Path]:
        """Write ``summary.csv`` and ``summary.json`` in the output folder (each atomically)."""
        from .capture_files import atomic_path

        text = io.StringIO()
        writer = csv.DictWriter(text, fieldnames=FIELDS, lineterminator="\n")
        writer.writeheader()
        for row in self.rows:
            writer.writerow({k: "" if v is None else f"{v:.6g}" if isinstance(v, float) else v
                             for k, v in asdict(row).items()})
        paths = tuple(self.out_dir / name for name in SUMMARY_NAMES)
        for path, content in zip(paths, (text.getvalue(),
                                         json.dumps(self.as_dict(), indent=1) + "\n")):
            with atomic_path(path) as tmp:
                Path(tmp).write_text(content)
        return paths


# --- inputs, outputs, options -------------------------------------------------------------------

def _first_line(error: BaseException) -> str:
    text = str(error).strip()
    return text.splitlines()[0] if text else type(error).__name__


def _expand(item: str, base: Path | None) -> list[Path]:
    path = Path(item) if base is None or Path(item).is_absolute() else base / item
    if glob.has_magic(str(path)) and not path.exists():
        matches = sorted(glob.glob(str(path), recursive=True))
        return [Path(m) for m in matches if Path(m).is_file() and not m.endswith(OUTPUT_SUFFIX)]
    return [path]


def expand_inputs(inputs) -> list[Path]:
    """The capture paths of ``inputs`` (files, glob patterns, ``@LIST`` files; see the module
    docstring), in order, each once; OptionError when nothing matches or two outputs collide."""
    if isinstance(inputs, (str, os.PathLike)):
        inputs = [inputs]
    paths = []
    for item in map(str, inputs):
        if item.startswith("@"):
            listing = Path(item[1:])
            if not listing.is_file():
                raise OptionError(f"list file {listing} does not exist; give @FILE with one "
                                  "capture path a line")
            for line in listing.read_text().splitlines():
                line = line.strip()
                if line and not line.startswith("#"):
                    paths += _expand(line, listing.parent)
        else:
            paths += _expand(item, None)
    seen, unique = set(), []
    for path in paths:
        key = os.path.realpath(path)
        if key not in seen:
            seen.add(key)
            unique.append(path)
    if not unique:
        raise OptionError(f"no capture matched {' '.join(map(str, inputs)) or 'the inputs'}; "
                          "give capture files, quoted globs or @LIST")
    names = {}
    for path in unique:
        other = names.setdefault(output_name(path), path)
        if other is not path:
            raise OptionError(f"captures {other} and {path} would both write "
                              f"{output_name(path)}; give captures with different names")
    return unique


def output_name(capture) -> str:
    """The output file name of a capture: its name without the suffix, then ``.recon.h5``."""
    return Path(capture).stem + OUTPUT_SUFFIX


def batch_options(**options) -> dict:
    """The reconstruction options of a batch, checked and in canonical form (defaults filled in,
    the lens's own defaults included), JSON-ready: the options key is computed from this."""
    from .backends import check_backend
    from .budget import parse_size
    from .lenses import Lens
    from .phasor_field import check_frequency_mode
    from .sampling import parse_sampling
    from .storage import check_storage

    unknown = sorted(set(options) - set(RECONSTRUCT_OPTIONS))
    if unknown:
        raise OptionError(f"unknown reconstruction option(s) {', '.join(unknown)}; the options "
                          f"are {', '.join(RECONSTRUCT_OPTIONS)}")
    lens = options.get("lens", "bzp")
    if isinstance(lens, Lens):
        if any(options.get(k) is not None for k in ("bits", "window", "packed")):
            raise OptionError("give bits, window and packing in the Lens, not beside it")
    else:
        lens = Lens(str(lens).lower(), bits=options.get("bits"), window=options.get("window"),
                    packed=options.get("packed"))
    storage = options.get("storage", "fly")
    backend = options.get("backend", "opencl")
    frequencies = options.get("frequencies", "volume")
    check_storage(storage, lens)
    check_backend(backend)
    check_frequency_mode(frequencies)
    fft = options.get("fft")
    if fft is not None:
        from .backends.opencl.vkfft import check_fft

        check_fft(str(fft).lower())
        if backend != "opencl":
            raise OptionError(f"fft '{fft}' applies to the OpenCL backend only; leave fft out")
    if options.get("wavelength_m") is not None and options.get("wavelength_delta") is not None:
        raise OptionError("give the wavelength in metres or in units of Δ, not both")

    def number(name, kind=float):
        value = options.get(name)
        if value is None:
            return None
        try:
            return kind(value)
        except (TypeError, ValueError):
            raise OptionError(f"{name} must be a number, got {value!r}") from None

    def value_range(name):
        from .volumes import check_range

        checked = check_range(options.get(name), name)
        return None if checked is None else list(checked)

    planes = number("planes", int)
    if planes is not None and (planes < 1 or planes != options["planes"]):
        raise OptionError(f"planes must be a whole number >= 1, got {options['planes']}")
    depths = options.get("depths")
    if depths is not None:
        depths = [float(z) for z in depths]
    # options added later (fft, z_auto, laser) are absent at their defaults: earlier keys still match
    extra = ({} if fft is None else {"fft": str(fft).lower()}) | (
        {"z_auto": True} if options.get("z_auto") else {})
    laser = number("laser", int)
    if laser is not None:  # likewise
        if laser < 0 or laser != options["laser"]:
            raise OptionError(f"laser must be a whole number >= 0, got {options['laser']}")
        extra["laser"] = laser
    return {"lens": lens.name, "bits": lens.bits, "window": lens.window, "packed": lens.packed,
            "storage": storage, "backend": backend, "wavelength_m": number("wavelength_m"),
            "wavelength_delta": number("wavelength_delta"), "cycles": number("cycles") or 0.0,
            "frequencies": frequencies, "depths": depths, "z_min": number("z_min"),
            "z_max": number("z_max"), "planes": planes, "x_range": value_range("x_range"),
            "y_range": value_range("y_range"),
            "sampling": parse_sampling(options.get("sampling", "native")),
            "memory_budget": None if options.get("memory_budget") is None
            else parse_size(options["memory_budget"])} | extra


def options_key(options: dict) -> str:
    """Hex SHA-256 of canonical options (:func:`batch_options`), stored in every output."""
    text = json.dumps(options, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def matching_output(output, digest: str, key: str) -> dict | None:
    """The root attributes of ``output`` when it is a complete reconstruction of the capture of
    SHA-256 ``digest`` with options ``key``; else None (missing, unreadable or different)."""
    import h5py

    if not Path(output).is_file():
        return None
    try:
        with h5py.File(output, "r") as f:
            attrs = {k: v for k, v in f.attrs.items() if not isinstance(v, h5py.Empty)}
            volume = f.get("volume")
            complete = isinstance(volume, h5py.Dataset) and volume.ndim == 3
    except (OSError, ValueError):
        return None
    text = {k: v.decode() if isinstance(v, bytes) else v for k, v in attrs.items()}
    if complete and text.get("capture_sha256") == digest and \
            text.get("batch_options_key") == key:
        return text
    return None


# --- the task -----------------------------------------------------------------------------------

def worker_device(spec: str | None = None):
    """This process's :class:`~zpnlos_cl.device.Device`: ``spec``, else ``$ZPNLOS_DEVICE``, else
    the default rule; opened once per process and kept (compiled programs with it)."""
    from .device import get_device

    return get_device(spec or os.environ.get(DEVICE_ENV) or None)


def can_import(module: str) -> bool:
    """Whether this process can import ``module`` (run on workers to check what they have)."""
    import importlib

    try:
        importlib.import_module(module)
    except ImportError:
        return False
    return True


def _worker_address() -> str:
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return "local"


def _fill_from(row: BatchRow, summary: dict) -> None:
    timings = summary.get("timings_s") or {}
    if isinstance(timings, str):
        timings = json.loads(timings) if timings else {}
    for name in ("compile", "phasor_field", "generation", "propagation", "total"):
        if timings.get(name) is not None:
            setattr(row, f"{name}_s", float(timings[name]))
    for name in ("bank_bytes", "allocated_bytes"):
        if summary.get(name) is not None:
            setattr(row, name, int(summary[name]))
    row.device = str(summary.get("device") or "")


def reconstruct_file(capture, output, options: dict, key: str, device=None) -> dict:
    """Reconstruct one capture file into ``output`` (the task of a batch; runs anywhere).

    ``options``: canonical options (:func:`batch_options`), ``key`` their :func:`options_key`;
    ``device``: a device spec overriding the worker's binding. A matching output is left as it
    is (status ``skipped``); any error becomes a ``failed`` row with its first line. Returns the
    row as a dict (:class:`BatchRow`'s fields).
    """
    from .capture_files import file_sha256, read_capture, write_reconstruction
    from .lenses import Lens
    from .reconstruction import reconstruct

    start = time.perf_counter()
    row = BatchRow(capture=str(capture), output=str(output), worker=_worker_address())
    try:
        if not Path(capture).is_file():
            raise CaptureError(f"capture file {capture} does not exist"
                               + ("" if not Path(capture).exists() else " as a file"))
        digest = file_sha256(capture)
        existing = matching_output(output, digest, key)
        if existing is not None:
            row.status = "skipped"
            _fill_from(row, existing)
        else:
            data = read_capture(capture)
            try:
                lens = Lens(options["lens"], bits=options["bits"], window=options["window"],
                            packed=options["packed"])
                # every option but the lens's own goes to reconstruct() as it is
                kwargs = {k: options.get(k) for k in RECONSTRUCT_OPTIONS
                          if k not in ("lens", "bits", "window", "packed")}
                kwargs["z_auto"] = bool(kwargs["z_auto"])
                with _DEVICE_LOCK:
                    engine = None
                    if options["backend"] == "opencl":
                        engine = worker_device(device)
                        row.compute_units = int(engine.device.max_compute_units)
                    with warnings.catch_warnings(record=True) as caught:
                        warnings.simplefilter("always", ZpnlosWarning)
                        recon = reconstruct(data, lens, device=engine, **kwargs)
                row.warnings = " | ".join(dict.fromkeys(
                    str(w.message) for w in caught if issubclass(w.category, ZpnlosWarning)))
                write_reconstruction(output, recon, capture_path=capture, attrs={
                    "batch_options": json.dumps(options, sort_keys=True),
                    "batch_options_key": key})
            finally:
                file = getattr(data.H, "file", None)
                if file is not None:
                    file.close()
            row.status = "done"
            _fill_from(row, recon.summary())
    except ZpnlosError as error:
        row.status, row.error = "failed", _first_line(error)
    except Exception as error:  # noqa: BLE001 - one capture's failure must not stop the others
        row.status, row.error = "failed", f"{type(error).__name__}: {_first_line(error)}"
    row.task_s = time.perf_counter() - start
    return asdict(row)


# --- devices and the local cluster --------------------------------------------------------------

def assign_devices(found, workers: int | None, spec_device=None, cpu_threads: int | None = None,
                   cpu_count: int | None = None, environ=None) -> list[dict]:
    """The environment of each local worker.

    ``found``: the devices as ``(platform index, device index, is_gpu)``; ``spec_device``: the
    chosen ``(p, d, is_gpu)`` when a device was named (``device=`` or ``PYOPENCL_CTX``), else
    None. GPUs (and accelerators) are one worker each, never shared: more workers than GPUs is an
    OptionError. CPU devices are shared, each worker limited to ``cpu_threads`` PoCL threads
    (default: an existing limit in ``environ``, else ``cpu_count // workers``, at least 1).
    """
    environ = os.environ if environ is None else environ
    cpu_count = cpu_count or os.cpu_count() or 1
    if workers is not None and workers < 1:
        raise OptionError(f"workers must be >= 1, got {workers}")
    if cpu_threads is not None and cpu_threads < 1:
        raise OptionError(f"cpu threads per worker must be >= 1, got {cpu_threads}")
    if spec_device is not None:
        targets = [spec_device]
    else:
        targets = [(p, d, gpu) for p, d, gpu in found if gpu]
        if not targets:
            cpus = [(p, d, gpu) for p, d, gpu in found if not gpu]
            targets = cpus[:1]
    if not targets:
        raise DeviceError("no OpenCL device found; install one (pip install "
                          "pocl-binary-distribution gives a CPU device)")
    exclusive = [t for t in targets if t[2]]
    n = workers or len(targets)
    if exclusive and n > len(exclusive):
        names = ", ".join(f"{p}:{d}" for p, d, _ in exclusive)
        raise OptionError(f"{n} workers but {len(exclusive)} GPU(s) ({names}); two workers never "
                          f"share a GPU: use --workers {len(exclusive)} or fewer")
    envs = []
    for i in range(n):
        p, d, gpu = targets[i % len(targets)]
        env = {DEVICE_ENV: f"{p}:{d}", "PYOPENCL_CTX": f"{p}:{d}"}
        if not gpu:
            threads = cpu_threads
            if threads is None:
                present = [environ.get(k) for k in POCL_THREAD_ENVS if environ.get(k)]
                threads = int(present[0]) if present else max(1, cpu_count // n)
            env.update({k: str(threads) for k in POCL_THREAD_ENVS})
        envs.append(env)
    return envs


def local_environments(workers: int | None = None, device=None,
                       cpu_threads: int | None = None) -> list[dict]:
    """:func:`assign_devices` for the OpenCL devices of this machine (``device`` or
    ``PYOPENCL_CTX`` names one)."""
    import pyopencl as cl

    from .device import choose_device, list_devices

    def is_gpu(dev):
        return bool(dev.type & (cl.device_type.GPU | cl.device_type.ACCELERATOR))

    found = [(p, d, is_gpu(dev)) for p, d, dev in list_devices()]
    spec = device if device is not None and str(device).strip() else \
        os.environ.get("PYOPENCL_CTX", "").strip() or None
    chosen = None
    if spec is not None:
        choice = choose_device(spec)
        chosen = (choice.platform_index, choice.device_index, is_gpu(choice.device))
    return assign_devices(found, workers, chosen, cpu_threads)


def local_cluster(workers: int | None = None, device=None, cpu_threads: int | None = None,
                  silence_logs: int = logging.ERROR, environments: list[dict] | None = None):
    """A Dask ``LocalCluster`` of worker processes (one thread each), each bound to its device
    by its environment (``environments``, default :func:`local_environments`); close it when
    done (it is a context manager)."""
    from distributed import LocalCluster, Nanny
    from distributed.system import MEMORY_LIMIT

    envs = environments or local_environments(workers, device, cpu_threads)
    cluster = LocalCluster(n_workers=0, threads_per_worker=1, processes=True, host="127.0.0.1",
                           dashboard_address=None, silence_logs=silence_logs,
                           memory_limit=MEMORY_LIMIT // len(envs))
    template = next(iter(cluster.new_worker_spec().values()))["options"]
    for i, env in enumerate(envs):
        cluster.worker_spec[f"zpnlos-{i}"] = {"cls": Nanny, "options": dict(template, env=env)}
    cluster.scale(len(envs))
    return cluster


def _describe_worker(spec=None, dask_worker=None) -> dict:
    """What a worker would run on (run on every worker before the batch)."""
    import pyopencl as cl

    from .device import choose_device

    binding = spec or os.environ.get(DEVICE_ENV) or None
    info = {"host": socket.gethostname(), "pid": os.getpid(), "binding": binding or "",
            "nthreads": getattr(getattr(dask_worker, "state", None), "nthreads", None)}
    try:
        choice = choose_device(binding)
    except ZpnlosError as error:
        return dict(info, error=_first_line(error))
    return dict(info, device=choice.name, device_id=f"{choice.platform_index}:"
                f"{choice.device_index}", compute_units=int(choice.device.max_compute_units),
                gpu=bool(choice.device.type & (cl.device_type.GPU | cl.device_type.ACCELERATOR)))


def check_workers(client, device=None, opencl: bool = True) -> list[dict]:
    """Each worker's device (``[{"worker", "host", "device", ...}]``); OptionError when a worker
    has no device or two workers of one host would open the same GPU."""
    if not opencl:
        return [{"worker": address} for address in sorted(client.scheduler_info()["workers"])]
    described = client.run(_describe_worker, device)
    rows = [dict(info, worker=address) for address, info in sorted(described.items())]
    for row in rows:
        if "error" in row:
            raise OptionError(f"worker {row['worker']}: {row['error']}")
    claimed = {}
    for row in rows:
        if row["gpu"]:
            other = claimed.setdefault((row["host"], row["device_id"]), row["worker"])
            if other != row["worker"]:
                raise OptionError(
                    f"workers {other} and {row['worker']} on {row['host']} would share GPU "
                    f"{row['device_id']} ({row['device']}); start each worker with its own "
                    f"{DEVICE_ENV}=P:D")
    return rows


# --- the batch ----------------------------------------------------------------------------------

def format_row(row: BatchRow, done: int, total: int) -> str:
    """The one-line report of a finished capture (``--verbose``)."""
    head = f"[{done}/{total}] {row.status:<7} {row.capture}"
    if row.status == "failed":
        return f"{head}: {row.error}"
    seconds = "" if row.task_s is None else f" {row.task_s:.2f} s"
    return f"{head} -> {row.output}{seconds} on {row.device or '?'} ({row.worker})"


def _remove_temporaries(out_dir: Path, names) -> None:
    for name in names:
        for stale in out_dir.glob(f".{glob.escape(name)}.*.part"):
            try:
                stale.unlink()
            except OSError:
                pass


def run_batch(inputs, out_dir, *, scheduler: str | None = None, workers: int | None = None,
              device=None, cpu_threads: int | None = None, verbose: bool = False,
              progress=None, **reconstruct_options) -> BatchSummary:
    """Reconstruct every capture of ``inputs`` into ``out_dir`` on a Dask cluster.

    Args:
        inputs: capture files, glob patterns or ``@LIST`` files (see the module docstring).
        out_dir: output folder (created if missing; its parent must exist): one
            ``<name>.recon.h5`` per capture, ``summary.csv`` and ``summary.json``.
        scheduler: address of a running Dask scheduler; None starts a local cluster of
            ``workers`` processes (default: one per OpenCL GPU, else one).
        device: a device spec for every task (on a local cluster: its workers' one device).
        cpu_threads: PoCL CPU threads per local worker (default: cores / workers).
        verbose: print one line per finished capture on stderr (:func:`format_row`).
        progress: optional callable ``progress(row, done, total)``: called once with ``row``
            None when the tasks are submitted, then as each capture finishes (``row`` its
            :class:`BatchRow`, ``done`` of ``total`` captures finished).
        reconstruct_options: :func:`~zpnlos_cl.reconstruct`'s options (``lens``, ``bits``,
            ``window``, ``packed``, ``storage``, ``backend``, ``wavelength_m`` or
            ``wavelength_delta``, ``cycles``, ``depths`` or ``z_min``, ``z_max``, ``planes``).

    Returns the :class:`BatchSummary` (also written to ``out_dir``); failed captures are rows,
    not exceptions. Raises OptionError (bad inputs, options or folder) before anything runs.
    """
    options = batch_options(**reconstruct_options)
    key = options_key(options)
    if scheduler is not None and (workers is not None or cpu_threads is not None):
        raise OptionError("workers and cpu threads are for the local cluster; a running cluster "
                          "(scheduler) has its own workers")
    out_dir = Path(out_dir)
    if not out_dir.parent.is_dir():
        raise OptionError(f"output folder's parent '{out_dir.parent}' does not exist; create it "
                          "first")
    if out_dir.exists() and not out_dir.is_dir():
        raise OptionError(f"'{out_dir}' exists and is not a folder; choose another output folder")
    captures = expand_inputs(inputs)
    envs = local_environments(workers, device, cpu_threads) if scheduler is None else None
    outputs = [out_dir / output_name(path) for path in captures]
    start = time.perf_counter()

    from distributed import Client, as_completed

    cluster, completed = None, False
    if scheduler is None:
        cluster = local_cluster(environments=envs)
        # the local workers are already bound; a device given names their one device
        task_device = None
    else:
        task_device = device
    try:
        try:
            client = Client(cluster if cluster is not None else scheduler, set_as_default=False)
        except (OSError, TimeoutError) as error:
            where = scheduler or "the local cluster"
            raise OptionError(f"cannot reach the Dask scheduler at {where}: "
                              f"{_first_line(error)}; check the scheduler address") from error
        with client:
            if cluster is not None:
                try:
                    client.wait_for_workers(len(cluster.worker_spec),
                                            timeout=WORKER_START_TIMEOUT_S)
                except TimeoutError as error:
                    raise ZpnlosError(f"the local Dask workers did not start in "
                                      f"{WORKER_START_TIMEOUT_S} s: {_first_line(error)}") \
                        from error
            described = check_workers(client, task_device, options["backend"] == "opencl")
            out_dir.mkdir(exist_ok=True)
            token = uuid.uuid4().hex[:8]
            futures = {}
            for index, (capture, output) in enumerate(zip(captures, outputs)):
                future = client.submit(
                    reconstruct_file, str(Path(capture).resolve()), str(output.resolve()),
                    options, key, task_device, pure=False,
                    key=f"zpnlos-batch-{token}-{index}-{Path(capture).name}")
                futures[future] = index
            rows = [None] * len(captures)
            if progress is not None:
                progress(None, 0, len(captures))
            for done, future in enumerate(as_completed(futures, loop=client.loop), start=1):
                index = futures[future]
                try:
                    row = BatchRow(**future.result())
                    row.capture, row.output = str(captures[index]), str(outputs[index])
                except Exception as error:  # noqa: BLE001 - KilledWorker, lost connection...
                    row = BatchRow(capture=str(captures[index]), output=str(outputs[index]),
                                   error=_task_error(error))
                rows[index] = row
                if verbose:
                    print(format_row(row, done, len(captures)), file=sys.stderr, flush=True)
                if progress is not None:
                    progress(row, done, len(captures))
        completed = True
    finally:
        if cluster is not None:
            cluster.close()
        # a running cluster may still be writing after an interruption: leave its temporaries
        if cluster is not None or completed:
            _remove_temporaries(out_dir, [p.name for p in outputs])
    summary = BatchSummary(rows=rows, out_dir=out_dir, options=options, options_key=key,
                           scheduler=scheduler or f"local ({len(described)} workers)",
                           workers=described, elapsed_s=time.perf_counter() - start)
    summary.write()
    return summary


def _task_error(error: BaseException) -> str:
    name = type(error).__name__
    if name == "KilledWorker":
        return ("KilledWorker: the workers running it died too many times (see Dask's "
                "distributed.scheduler.allowed-failures); it may need more memory than a worker "
                "has")
    return f"{name}: {_first_line(error)}"
