"""The reikna computations of one OpenCL propagation, with the lens fused into the FFTs.

* ``field_fft``: the padded phasor fields' spectra, a group of frequencies at once
  (``field_pad.mako`` as its input transformation).
* ``forward``: the kernels' spectra of a batch of planes — an FFT whose input transformation
  produces each kernel sample (``lens_fly.mako``: from the lens formula; ``lens_unpack.mako``:
  decoded from the ``spatial`` bank), whose output transformation splits paired real lenses
  (``pair_split.mako``) and multiplies by the field's spectrum (``spectrum_multiply.mako``).
  Called as ``forward(spectra=..., p0=..., f=..., phat=..., <source arguments>)``, ``f`` the
  frequency's place in the group of field spectra ``phat``.
* ``bank_fft``: the same FFT without the field product, writing a ``spectral`` bank's frames.
* ``inverse``: the inverse FFT of a batch, reading the stored kernel spectra times the field's
  (``bank_multiply.mako``) for ``spectral`` storage and the per-frequency sum: ``f`` the
  frequency in the bank, ``fg`` its place in ``phat``; else the frames it is given (``asm``:
  written by ``kernels_cl/asm_sum.cl``, :mod:`..asm`; a spectral sum: the summed spectra).
* ``bank_sum`` (a confocal pulse's spectral sum with ``spectral`` storage): an identity pass
  writing Σ_f carrier · bank · field spectrum over a group of frequencies (``bank_sum.mako``).

A confocal pulse's spectral sum (:mod:`zpnlos_cl.physics.pulse_sum`; ``Layout.spectral_sum``)
with ``fly`` and ``spatial`` storage ends the forward FFT in ``spectrum_accumulate.mako``
instead of ``spectrum_multiply.mako``: the product times the frequency's carrier, added to the
sum of the frequencies before it.

With reikna (``fft="reikna"``, the default and the reference) every transformation is fused into
the FFT kernels that read or write it: lens generation, unpacking, pairing and products cost no
pass of their own. With VkFFT (``fft="vkfft"``, :mod:`.vkfft`) the same transformations are
built around an identity computation instead of the FFT (:func:`identity`), so each becomes a
pass of its own before or after VkFFT's in-place transform: the same snippets, the same
pairing of real lenses, one more pass over the frames per transform they border.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from ....physics import storage
from ....physics.geometry import PlaneGeometry
from ....physics.lenses import Lens, kernel_reach
from ..sources import c_float, lens_values_module, pair_twiddle_module, transformation


@dataclass(frozen=True)
class Layout:
    """The sizes the computations are built for.

    Attributes:
        planes: depth planes P; frequencies: F.
        batch: planes per FFT batch; half: frames of the forward FFT (batch / 2 when paired).
        group: frequencies whose field spectra are held at once.
        paired: two real kernels per forward FFT frame.
        spectral_sum: a confocal pulse's frequencies summed on the spectra (one inverse FFT
            per plane), not after one inverse FFT each.
        quadrants: the kernels' spectra made from one quadrant of each real kernel
            (:mod:`..quadrants`): no forward FFT of kernel frames to compile.
    """

    planes: int
    frequencies: int
    batch: int
    half: int
    group: int
    paired: bool
    spectral_sum: bool = False
    quadrants: bool = False


@dataclass
class Computations:
    """The compiled computations (None where the storage mode needs none)."""

    field_fft: Callable[..., Any]
    forward: Callable[..., Any] | None
    bank_fft: Callable[..., Any] | None
    inverse: Callable[..., Any]
    bank_sum: Callable[..., Any] | None = None
    field_scratch: bool = False  # field_fft takes ``scratch``, a batch of frames it may use


def shapes_of(geometry: PlaneGeometry, layout: Layout) -> dict[str, tuple[int, int, int]]:
    """The complex64 arrays' shapes of a propagation: a batch of frames (``frame``), the
    forward FFT's frames (``input``: half of them for paired real lenses) and a group of
    field spectra (``phat``)."""
    fy, fx = geometry.fft_shape
    return {"frame": (layout.batch, fy, fx), "input": (layout.half, fy, fx),
            "phat": (layout.group, fy, fx)}


def types_of(geometry: PlaneGeometry, layout: Layout) -> dict:
    """The reikna array types of :func:`shapes_of`'s arrays."""
    from reikna.core import Type

    return {name: Type(np.complex64, shape=shape)
            for name, shape in shapes_of(geometry, layout).items()}


def reikna_fft(array_t):
    """reikna's FFT over the last two axes of ``array_t`` (parameters output, input, inverse)."""
    from reikna.fft import FFT

    return FFT(array_t, axes=(1, 2))


def identity(array_t):
    """A computation that copies ``input`` to ``output`` (both of ``array_t``): the FFT's place
    for an FFT library that takes no transformations, so that the same transformations, connected
    to it, run as passes of their own."""
    from reikna.algorithms import PureParallel
    from reikna.core import Annotation, Parameter

    return PureParallel([Parameter("output", Annotation(array_t, "o")),
                         Parameter("input", Annotation(array_t, "i"))],
                        "${output.store_same}(${input.load_same});", guiding_array="output")


def template_values(lens: Lens, geometry: PlaneGeometry, layout: Layout) -> dict:
    """The values the lens snippets are rendered with."""
    (wy0, wx0), (wy, wx) = geometry.bank_window(lens)
    fy, fx = geometry.fft_shape
    reach = ", ".join(c_float(r) for side in kernel_reach(geometry) for r in side)
    return dict(reach=reach, planes=layout.planes, cy=geometry.centre[0], cx=geometry.centre[1],
                ky=geometry.kernel_shape[0], kx=geometry.kernel_shape[1], wy=wy, wx=wx,
                wy0=wy0, wx0=wx0,
                lens_id=lens.id, bits=lens.device_bits, sy=c_float(geometry.spacing[0]),
                sx=c_float(geometry.spacing[1]), fy=fy, fx=fx, paired=layout.paired,
                half=layout.half, lens_values=lens_values_module(),
                twiddle=pair_twiddle_module(geometry.centre, geometry.fft_shape))


def field_fft(geometry: PlaneGeometry, layout: Layout, phat_t, core=reikna_fft):
    """FFT (``core``) of a group of phasor fields placed at the origin of the zero-padded
    frame."""
    from reikna.core import Annotation, Parameter, Type

    field_t = Type(np.complex64, shape=(layout.group,) + tuple(geometry.wall_shape))
    pad = transformation("field_pad", [Parameter("output", Annotation(phat_t, "o")),
                                       Parameter("field", Annotation(field_t, "i"))],
                         ny=geometry.wall_shape[0], nx=geometry.wall_shape[1])
    fft = core(phat_t)
    fft.parameter.input.connect(pad, pad.output, field=pad.field)
    return fft


def lens_source(lens: Lens, storage_mode: str, geometry: PlaneGeometry, layout: Layout, input_t,
                common: dict):
    """The forward FFT's input transformation: the lens formula (``fly``, ``spectral``) or the
    ``spatial`` bank decoded in the lens's format."""
    from reikna.core import Annotation, Parameter, Type

    p0 = Parameter("p0", Annotation(np.int32))
    output = Parameter("output", Annotation(input_t, "o"))
    if storage_mode == "spatial":
        fmt = storage.bank_format(lens)
        length = storage.spatial_bank_length(lens, layout.planes, geometry.bank_kernel(lens))
        bank_t = Type(fmt.dtype, shape=(length,))
        return transformation(
            "lens_unpack", [output, Parameter("bank", Annotation(bank_t, "i")), p0],
            bank_format=fmt.name, code_bits=lens.code_bits,
            n_bytes=storage.spatial_bank_bytes(lens, layout.planes, geometry.bank_kernel(lens)),
            **common)
    zs_t = Type(np.float32, shape=(layout.planes,))
    return transformation("lens_fly", [output, Parameter("zs", Annotation(zs_t, "i")), p0,
                                       Parameter("inv_lam", Annotation(np.float32))], **common)


def forward_fft(source, types: dict, layout: Layout, common: dict, with_field: bool):
    """FFT of the kernels from ``source``; its output ``spectra`` (batch frames) split into plane
    pairs (real lenses) and multiplied by the field spectrum ``phat[f]`` (``with_field``; ``f``
    counts within the group of field spectra held; a spectral sum: times the carrier and added
    to ``acc``, :func:`spectra_out`)."""
    fft = kernels_in(reikna_fft(types["input"]), source)
    return spectra_out(fft, types, layout, common, with_field)


def kernels_in(computation, source):
    """``computation`` (an FFT, or :func:`identity`) reading its input from ``source``."""
    computation.parameter.input.connect(source, source.output, **_inputs_of(source, "output"))
    return computation


def spectra_out(computation, types: dict, layout: Layout, common: dict, with_field: bool):
    """``computation`` (an FFT of the kernels' frames, or :func:`identity` after one) writing
    ``spectra``: split into plane pairs (real lenses) and, ``with_field``, times ``phat[f]``;
    with ``layout.spectral_sum`` also times ``carrier[fc, p0 + b]`` and plus ``acc`` (the same
    frames as ``spectra``) when ``accumulate``."""
    from reikna.core import Annotation, Parameter, Type
    from reikna.transformations import copy

    kernels = "kernel_spectra" if with_field else "spectra"  # the kernels' own spectra
    if layout.paired:
        split = transformation(
            "pair_split", [Parameter("spectra", Annotation(types["frame"], "o")),
                           Parameter("input", Annotation(types["input"], "i"))], **common)
        computation.parameter.output.connect(split, split.input, **{kernels: split.spectra})
    else:
        rename = copy(types["frame"])
        computation.parameter.output.connect(rename, rename.input, **{kernels: rename.output})
    if with_field and layout.spectral_sum:
        carrier_t = Type(np.complex64, shape=(layout.frequencies, layout.planes))
        multiply = transformation(
            "spectrum_accumulate", [Parameter("spectra", Annotation(types["frame"], "o")),
                                    Parameter("input", Annotation(types["frame"], "i")),
                                    Parameter("phat", Annotation(types["phat"], "i")),
                                    Parameter("f", Annotation(np.int32)),
                                    Parameter("carrier", Annotation(carrier_t, "i")),
                                    Parameter("fc", Annotation(np.int32)),
                                    Parameter("p0", Annotation(np.int32)),
                                    Parameter("acc", Annotation(types["frame"], "i")),
                                    Parameter("accumulate", Annotation(np.int32))],
            planes=layout.planes)
        computation.parameter.kernel_spectra.connect(
            multiply, multiply.input, **_inputs_of(multiply, "input"))
    elif with_field:
        multiply = transformation(
            "spectrum_multiply", [Parameter("spectra", Annotation(types["frame"], "o")),
                                  Parameter("input", Annotation(types["frame"], "i")),
                                  Parameter("phat", Annotation(types["phat"], "i")),
                                  Parameter("f", Annotation(np.int32))])
        computation.parameter.kernel_spectra.connect(
            multiply, multiply.input, spectra=multiply.spectra, phat=multiply.phat, f=multiply.f)
    return computation


def inverse_fft(types: dict, layout: Layout, storage_mode: str, common: dict, core=reikna_fft):
    """Inverse FFT (``core``) of a batch; its input is the bank spectrum × field's (``spectral``
    storage, per-frequency sum), or the frames it is given (the product the forward FFT wrote,
    the asm pass's output, a spectral sum)."""
    from reikna.core import Annotation, Parameter, Type

    frame_t = types["frame"]
    fft = core(frame_t)
    if storage_mode == "spectral" and not layout.spectral_sum:
        bank_t = Type(np.complex64, shape=(layout.frequencies * layout.planes,) + frame_t.shape[1:])
        from_bank = transformation(
            "bank_multiply", [Parameter("output", Annotation(frame_t, "o")),
                              Parameter("bank", Annotation(bank_t, "i")),
                              Parameter("phat", Annotation(types["phat"], "i")),
                              Parameter("p0", Annotation(np.int32)),
                              Parameter("f", Annotation(np.int32)),
                              Parameter("fg", Annotation(np.int32))],
            planes=layout.planes)
        fft.parameter.input.connect(from_bank, from_bank.output,
                                    **_inputs_of(from_bank, "output"))
    return fft


def bank_sum(types: dict, layout: Layout):
    """The identity pass of a spectral sum with ``spectral`` storage: ``output`` (a batch's
    frames) = Σ over ``n`` frequencies from ``f0`` of carrier × bank × ``phat`` (+ ``acc``, the
    same frames, when ``accumulate``)."""
    from reikna.core import Annotation, Parameter, Type

    frame_t = types["frame"]
    bank_t = Type(np.complex64, shape=(layout.frequencies * layout.planes,) + frame_t.shape[1:])
    carrier_t = Type(np.complex64, shape=(layout.frequencies, layout.planes))
    summed = transformation(
        "bank_sum", [Parameter("output", Annotation(frame_t, "o")),
                     Parameter("bank", Annotation(bank_t, "i")),
                     Parameter("phat", Annotation(types["phat"], "i")),
                     Parameter("carrier", Annotation(carrier_t, "i")),
                     Parameter("acc", Annotation(frame_t, "i")),
                     Parameter("p0", Annotation(np.int32)), Parameter("f0", Annotation(np.int32)),
                     Parameter("n", Annotation(np.int32)),
                     Parameter("accumulate", Annotation(np.int32))],
        planes=layout.planes)
    pass_ = identity(frame_t)
    pass_.parameter.input.connect(summed, summed.output, **_inputs_of(summed, "output"))
    return pass_


def _inputs_of(tr, connected: str) -> dict:
    """Every parameter of transformation ``tr`` but the connected one, by name."""
    return {p.name: getattr(tr, p.name) for p in tr.signature.parameters.values()
            if p.name != connected}
