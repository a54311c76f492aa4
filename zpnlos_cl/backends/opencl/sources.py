"""The device sources of the OpenCL backend and the definitions they share with Python.

The numbers that name lenses and bank formats in OpenCL C (``LENS_<NAME>``, ``FORMAT_<NAME>``)
are generated from the Python tables (:data:`zpnlos_cl.physics.lenses.LENS_KINDS`,
:data:`zpnlos_cl.physics.storage.FORMATS`) into a header put before every source, so the two
sides cannot drift apart. Reikna transformations are the ``kernels_cl/*.mako`` snippets. The
files are found here (:func:`kernel_source`) and made into programs' sources
(:func:`program_source`).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...errors import DeviceError
from ...physics import storage
from ...physics.lenses import LENS_IDS

PACKAGE = Path(__file__).resolve().parents[2]  # zpnlos_cl/
# installed: zpnlos_cl/kernels_cl (pyproject's package-dir); in a checkout: kernels_cl/ beside it
KERNEL_DIRS = (PACKAGE / "kernels_cl", PACKAGE.parent / "kernels_cl")


def kernel_source(name: str, suffix: str = ".cl") -> str:
    """The text of device source ``kernels_cl/<name><suffix>`` (inside the installed package):
    OpenCL C (``.cl``) or a reikna transformation snippet (``.mako``)."""
    for folder in KERNEL_DIRS:
        path = folder / f"{name}{suffix}"
        if path.is_file():
            return path.read_text()
    raise DeviceError(f"device source {name}{suffix} is missing; reinstall zpnlos-cl")


def program_source(names, header: str = "") -> str:
    """The source of the program made of ``header`` (generated ``#define`` lines) and the
    ``kernels_cl/<name>.cl`` sources, in that order."""
    return "\n".join([header] + [kernel_source(name) for name in names])


def header(**defines: int | str) -> str:
    """``#define`` lines: every lens and bank format number, then ``defines``."""
    names: dict[str, int | str] = {f"LENS_{name.upper()}": index
                                   for name, index in LENS_IDS.items()}
    names |= {f"FORMAT_{fmt.name.upper()}": fmt.id for fmt in storage.FORMATS.values()}
    names |= defines
    return "".join(f"#define {name} {value}\n" for name, value in names.items())


def lens_values_module():
    """A reikna Module with the lens formulas (``kernels_cl/lens_values.cl``) and the header."""
    from reikna.cluda import Module
    from reikna.helpers import template_def

    text = header() + kernel_source("lens_values")
    return Module(template_def(["prefix"], "<%text>" + text + "</%text>"))


def pair_twiddle_module(centre: tuple[int, int], fft_shape: tuple[int, int]):
    """A reikna Module of two ``__constant float2`` tables, ``${prefix}y[my]`` =
    e^{2πi my cy / Fy} and ``${prefix}x[mx]`` = e^{2πi mx cx / Fx}: the factors of
    e^{iθ} = e^{2πi (my cy / Fy + mx cx / Fx)} that ``pair_split.mako`` turns a pair's spectrum
    by, formed in double precision and rounded to float32 once (a product of two table values
    costs a complex multiplication per sample instead of two divisions, a sine and a cosine)."""
    from reikna.cluda import Module
    from reikna.helpers import template_def

    def table(name: str, c: int, n: int) -> str:
        values = ", ".join(f"(float2)({c_float(v.real)}, {c_float(v.imag)})"
                           for v in np.conj(shift_table(c, n)))
        return f"__constant float2 ${{prefix}}{name}[{n}] = {{{values}}};\n"

    (cy, cx), (fy, fx) = centre, fft_shape
    text = table("y", cy, fy) + table("x", cx, fx)
    return Module(template_def(["prefix"], text))


def shift_table(centre: int, size: int) -> np.ndarray:
    """e^{-2πi m c / F} for m = 0 … F − 1: the DFT's phase of a kernel centred at sample ``c``
    of a frame of ``F`` (complex128, formed from the exact integer m c mod F before the one
    division; :func:`pair_twiddle_module` holds its conjugate, :mod:`.quadrants` itself)."""
    turns = 2.0 * ((np.arange(size) * centre) % size) / size
    return np.cos(np.pi * turns) - 1j * np.sin(np.pi * turns)


def transformation(name: str, parameters: list, **render_kwds):
    """A reikna Transformation from snippet ``kernels_cl/<name>.mako``."""
    from reikna.core import Transformation

    body = kernel_source(name, ".mako")
    connectors = ["output"] if any(p.name == "output" for p in parameters) else None
    return Transformation(parameters, body, render_kwds=render_kwds, connectors=connectors)


def c_float(value: float) -> str:
    """A float32 literal for a template: ``1.000000000e-02f``."""
    return f"{float(value):.9e}f"
