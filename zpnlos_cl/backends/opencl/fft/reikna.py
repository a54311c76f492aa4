"""reikna as the FFT library (the default and the reference): every transformation fused into
the FFT kernels that read or write it, so lens generation, unpacking, pairing and products
cost no pass of their own.
"""

from __future__ import annotations

from ....physics.geometry import PlaneGeometry
from ....physics.lenses import Lens
from ..device import BUILD_OPTIONS
from .graph import (
    Computations,
    Layout,
    bank_sum,
    field_fft,
    forward_fft,
    inverse_fft,
    lens_source,
    template_values,
    types_of,
)


def compile_reikna_computations(thread, lens: Lens, storage_mode: str, geometry: PlaneGeometry,
                                layout: Layout) -> Computations:
    """Build and compile every computation of a propagation on ``thread`` with reikna's FFT."""
    types = types_of(geometry, layout)
    common = template_values(lens, geometry, layout)
    source = lens_source(lens, storage_mode, geometry, layout, types["input"], common)
    spectral = storage_mode == "spectral"
    return Computations(
        field_fft=_compile(thread, field_fft(geometry, layout, types["phat"])),
        forward=None if storage_mode in ("spectral", "asm") else _without_scratch(_compile(
            thread, forward_fft(source, types, layout, common, with_field=True))),
        bank_fft=_compile(thread, forward_fft(source, types, layout, common,
                                              with_field=False)) if spectral else None,
        inverse=_compile(thread, inverse_fft(types, layout, storage_mode, common)),
        bank_sum=_compile(thread, bank_sum(types, layout))
        if spectral and layout.spectral_sum else None)


def _compile(thread, computation):
    return computation.compile(thread, compiler_options=BUILD_OPTIONS)


def _without_scratch(computation):
    """``computation`` called with a ``scratch`` keyword it ignores: the frames VkFFT transforms
    a spectral sum's kernels in (reikna's FFT has temporaries of its own)."""
    def forward(scratch=None, **arguments):
        return computation(**arguments)

    return forward
