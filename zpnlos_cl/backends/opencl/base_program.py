"""The base program: the kernels a device's default reconstruction runs, built as one program.

PoCL spends about 0.2 s on each program it builds beyond what its sources cost (on this
project's CPUs, with empty caches: the accumulate and quadrant programs built one after the
other took 0.23–0.27 s more than one program of both), after setting its compiler up at a
process's first build (most of a second). So the kernels every default reconstruction on a
device runs are one program, and every request for some of them is served by it:

* on a CPU device whose memory is the host's (:func:`.device.is_host_cpu`: the FFT is scipy's on
  the host, :mod:`.fft.host`, and a real lens's fly kernels come from quadrants, :mod:`.quadrants`)
  the lens quadrants
  (``lens_values.cl``, ``lens_quadrant.cl``) and the pulse's spectral sum eight samples an item
  (``quadrant_sum8.cl``); the magnitude is NumPy's there, on the mapped frames (:mod:`.magnitude`:
  a kernel fewer to build, and to make a work-group function for at its first launch);
* elsewhere the magnitude alone (``plane_magnitude.cl``; the FFT libraries build their own
  programs).

The kernels take the frame, the lattice, the lens and the batch as arguments, so the base
program is the same for every capture and real lens: a capture of a new shape builds no
program of its own. The device's probe (:func:`.device.build_problem`) builds it, and
:meth:`.device.Device.program` serves from it any request whose sources are among its own with
none or the common header (:func:`.sources.header`: the lens and format numbers, which the base
program is built with) in every process, so
the binary kept on disk (:mod:`.binaries`) is this one program's.
"""

from __future__ import annotations

from .sources import header

CPU_SOURCES = ("lens_values", "lens_quadrant", "quadrant_sum8")
OTHER_SOURCES = ("plane_magnitude",)


def base_sources(host_cpu: bool) -> tuple[str, ...]:
    """The ``kernels_cl`` sources of the base program of a device that is the host's CPU with
    the host's memory (``host_cpu``) or not."""
    return CPU_SOURCES if host_cpu else OTHER_SOURCES


def base_program(base: tuple[str, ...]) -> tuple[tuple[str, ...], str]:
    """The sources and header of the base program of sources ``base``: the common header, the
    lens and format numbers."""
    return base, header()


def serving_program(base: tuple[str, ...], names: tuple[str, ...],
                    program_header: str) -> tuple[tuple[str, ...], str]:
    """The sources and header of the program that serves a request for ``names`` with
    ``program_header``: the base program's (:func:`base_program`) where every name is one of its
    sources and the header is none or the common one, else the request's own."""
    if program_header in ("", header()) and set(names) <= set(base):
        return base_program(base)
    return names, program_header
