"""OpenCL programs built once per device and kept on disk as binaries.

PoCL builds a program from its source again in every process, even with its own cache warm
(``POCL_CACHE_DIR``): it preprocesses and hashes the source first, about 30 ms a program on
this project's CPUs, and pyopencl leaves its own binary cache off for PoCL, trusting PoCL's.
Loading a program's binary skips that (about 1–2 ms). So every program the backend builds — our
``kernels_cl`` sources and the computations reikna renders — goes through :func:`build`, and a
program built a second time (in a later process) has its binary kept in the backend's cache
folder (:func:`.disk_cache.cache_dir`, ``binaries/``), named by a hash of the device (name,
driver and platform versions), the build options and the source; later builds load it. Not at
the first build: asking PoCL for a program's binary costs about a tenth of a second or more
(it finishes the program's code), which a command with empty caches would pay for every program
whether or not it is ever built again — the first build leaves only a marker. A binary that
cannot be read, loaded or built is built from its source again (and replaced); nothing fails
for want of the cache, and a build error is the source build's.
"""

from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path

from . import disk_cache

FOLDER = "binaries"


def binary_path(cl_device, source: str, options: str) -> Path:
    """Where the binary of ``source`` built with ``options`` for ``cl_device`` is kept."""
    text = "\n".join((disk_cache.cl_device_key(cl_device), options, source))
    return disk_cache.cache_dir() / FOLDER / f"{hashlib.sha256(text.encode()).hexdigest()}.bin"


def build(context, cl_device, source: str, options: str | list[str]):
    """The built pyopencl program of ``source`` for ``cl_device`` (the only device of
    ``context``) with ``options``: from its kept binary where there is one that builds, else
    from the source (its binary then kept where it was built before, else a marker left)."""
    import pyopencl as cl

    options = options if isinstance(options, str) else " ".join(options)
    path = binary_path(cl_device, source, options)
    try:
        binary = path.read_bytes()
    except OSError:
        binary = b""
    if binary:
        try:
            program = cl.Program(context, [cl_device], [binary]).build(options=options)
        except cl.Error:
            pass  # a binary this driver no longer takes: built again below
        else:
            # pyopencl looks a program's source up when it makes a kernel, and one made from a
            # binary has none: the lookup would ask the driver for a kernel of that name
            program._source = source
            return program
    program = cl.Program(context, source).build(options=options)
    seen = path.with_suffix(".seen")
    if seen.exists():  # built before: worth keeping
        keep(path, program)
    else:
        mark(seen)
    return program


def mark(path: Path) -> None:
    """Leave the empty marker ``path`` (a first build; skipped where it cannot be written)."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.touch()
    except OSError:
        pass


def keep(path: Path, program) -> None:
    """Write ``program``'s binary to ``path`` (under a temporary name, then renamed; skipped
    where the folder cannot be written or the device gives no binary)."""
    import pyopencl as cl

    try:
        binary = program.get_info(cl.program_info.BINARIES)[0]
    except cl.Error:
        return
    if not binary:
        return
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp")
        tmp.write_bytes(bytes(binary))
        os.replace(tmp, path)
    except OSError:
        pass


def reikna_thread(queue):
    """A reikna thread on ``queue`` whose programs are built through :func:`build`."""
    return _thread_class()(queue)


class ThreadOnDemand:
    """The reikna thread of one set of computations, made the first time one is compiled:
    importing reikna (its Mako templates are compiled as it loads) costs about 0.15 s, and the
    default CPU path (scipy's FFT around our own programs) compiles no reikna computation.
    ``made`` is the thread, or None where nothing asked for one."""

    def __init__(self, queue):
        self.queue = queue
        self.made = None

    def __call__(self):
        """The thread, made on the first call."""
        if self.made is None:
            self.made = reikna_thread(self.queue)
        return self.made


@functools.cache
def _thread_class():
    """reikna's OpenCL thread with its one program build (``Thread._compile``) through
    :func:`build` (made on first use: reikna is imported only where it runs)."""
    from reikna.cluda import ocl

    class Thread(ocl.Thread):
        def _compile(self, src, fast_math=False, compiler_options=None, keep=False):
            if keep:  # reikna writes the source out for inspection: its own build
                return super()._compile(src, fast_math, compiler_options, keep)
            options = "-cl-mad-enable -cl-fast-relaxed-math" if fast_math else ""
            if compiler_options is not None:
                options += " " + " ".join(compiler_options)
            return build(self._context, self._device, src, options)

    return Thread
