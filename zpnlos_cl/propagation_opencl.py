"""Plane propagation on an OpenCL device: lenses generated on the device, FFTs through reikna.

The same pipeline as :class:`zpnlos_cl.propagation.NumpyPropagator`, in float32, per batch of
planes and per frequency:

1. kernel spectra: a forward FFT whose *input transformation* produces each kernel sample — from
   the lens formula (``fly``) or unpacked from the compact bank (``spatial``) — and whose *output
   transformation* multiplies by the padded field's spectrum; (``spectral`` reads the stored
   kernel spectra in the inverse FFT's input transformation instead);
2. an inverse FFT;
3. a crop to the voxels, then |Φ| (single frequency) or the pulse sum and its magnitude.

Real lenses (FZP, bZP, sZP) have real, even kernels, so one forward FFT carries two planes
(K1 + i K2) and ``pair_split.mako`` separates their spectra pointwise: half the forward FFTs.

The transformations are the Mako snippets ``kernels_cl/*.mako``; the lens formulas are
``kernels_cl/lens_values.cl``, shared with the bank writer ``kernels_cl/lens_bank.cl``.
"""

from __future__ import annotations

import time

import numpy as np

from . import lenses
from .device import BUILD_OPTIONS, Device, first_build_error, kernel_source
from .errors import DeviceError, OptionError
from .lenses import Lens
from .phasor_field import Frequencies
from .propagation import (PlaneGeometry, PropagationReport, bank_bytes, check_storage,
                          plane_batches, pulse_carriers)
from .volumes import VolumeGrid


def _lens_values_module():
    from reikna.cluda import Module
    from reikna.helpers import template_def

    return Module(template_def(["prefix"], "<%text>" + kernel_source("lens_values") + "</%text>"))


def _transformation(name: str, parameters: list, **render_kwds):
    """A reikna Transformation from snippet ``kernels_cl/<name>.mako``."""
    from reikna.core import Transformation

    body = kernel_source(name, ".mako")
    return Transformation(parameters, body, render_kwds=render_kwds, connectors=["output"]
                          if any(p.name == "output" for p in parameters) else None)


def _c_float(value: float) -> str:
    return f"{float(value):.9e}f"


def _storage_kind(lens: Lens) -> str:
    if lens.name in ("rsd", "trimmed"):
        return "complex"
    if lens.name == "szp":
        return "real"
    return "packed" if lens.packed else "byte"


class OpenCLPropagator:
    """Propagation of phasor fields to depth planes on one OpenCL device (float32)."""

    def __init__(self, device: Device, lens: Lens, storage: str, geometry: PlaneGeometry,
                 frequencies: Frequencies, grid: VolumeGrid, laser: np.ndarray,
                 batch_bytes: int | None = None):
        check_storage(storage)
        self.device, self.lens, self.storage, self.geometry = device, lens, storage, geometry
        self.frequencies, self.grid, self.laser = frequencies, grid, laser
        frame_bytes = geometry.fft_shape[0] * geometry.fft_shape[1] * 8
        if batch_bytes is None:
            batch_bytes = default_batch_bytes(device)
        # real, even lenses put two planes in one forward FFT (see pair_split.mako)
        self.paired = not lens.is_complex
        self.batch, self.batches = plane_batches(len(grid.z), batch_bytes // frame_bytes,
                                                 multiple=2 if self.paired else 1)
        self.half = self.batch // 2 if self.paired else self.batch
        self.report = PropagationReport(fft_shape=geometry.fft_shape, batch=self.batch)
        self.planes = len(grid.z)
        self._allocated = 0
        self.zs = self._alloc_from(grid.z.astype(np.float32))
        self.bank = None
        self._check_memory()
        self._compile_on_device()

    # -- memory -------------------------------------------------------------------------------
    def _alloc(self, shape, dtype):
        array = self.device.empty(shape, dtype)
        self._allocated += int(array.nbytes)
        return array

    def _alloc_from(self, host: np.ndarray):
        array = self.device.to_device(host)
        self._allocated += int(array.nbytes)
        return array

    def _check_memory(self) -> None:
        need = bank_bytes(self.lens, self.storage, self.frequencies, self.planes, self.geometry)
        frames = 3 * self.batch * self.geometry.fft_shape[0] * self.geometry.fft_shape[1] * 8
        volume = 4 * int(np.prod(self.grid.shape))
        total = need + frames + volume
        if total > self.device.global_memory:
            raise DeviceError(
                f"the {self.storage} bank and buffers need {total / 2**30:.2f} GiB but "
                f"{self.device.name} has {self.device.global_memory / 2**30:.2f} GiB; use "
                "storage 'fly' or fewer planes")
        if need > self.device.max_allocation:
            raise DeviceError(
                f"the {self.storage} bank needs one buffer of {need / 2**30:.2f} GiB but "
                f"{self.device.name} allows {self.device.max_allocation / 2**30:.2f} GiB per buffer; "
                "use storage 'fly' or 'spatial', or fewer planes")

    # -- reikna computations ------------------------------------------------------------------
    def _compile_on_device(self) -> None:
        """Compile the computations; a build failure names the device and its first error."""
        import pyopencl as cl

        try:
            self._compile()
        except cl.Error as error:
            raise DeviceError(f"OpenCL build of the {self.lens.label} {self.storage} pipeline "
                              f"failed on {self.device.name}: {first_build_error(str(error))}"
                              ) from error

    def _compile(self) -> None:
        from reikna.core import Annotation, Parameter, Type
        from reikna.fft import FFT

        g, lens = self.geometry, self.lens
        fy, fx = g.fft_shape
        nf = len(self.frequencies)
        frame_t = Type(np.complex64, shape=(self.batch, fy, fx))
        input_t = Type(np.complex64, shape=(self.half, fy, fx))
        self._phat_t = Type(np.complex64, shape=(nf, fy, fx))
        wy, wx = lens.window_for(g.kernel_shape)
        self._common = dict(
            planes=self.planes, cy=g.centre[0], cx=g.centre[1], ky=g.kernel_shape[0],
            kx=g.kernel_shape[1], wy=wy, wx=wx, lens_id=lens.id, bits=lens.bits,
            sy=_c_float(g.spacing[0]), sx=_c_float(g.spacing[1]), fy=fy, fx=fx,
            paired=self.paired, half=self.half, lens_values=_lens_values_module())
        thread = self.device.thread

        # spectra of the padded fields, all frequencies at once
        field_t = Type(np.complex64, shape=(nf,) + g.wall_shape)
        pad = _transformation(
            "field_pad", [Parameter("output", Annotation(self._phat_t, "o")),
                          Parameter("field", Annotation(field_t, "i"))],
            ny=g.wall_shape[0], nx=g.wall_shape[1])
        field_fft = FFT(self._phat_t, axes=(1, 2))
        field_fft.parameter.input.connect(pad, pad.output, field=pad.field)
        self._field_fft = field_fft.compile(thread, compiler_options=BUILD_OPTIONS)

        if self.storage == "spatial":
            self._prepare_spatial_bank()
        source = self._lens_source(input_t)
        if self.storage == "spectral":
            self._bank_fft = self._forward_fft(input_t, frame_t, source, with_field=False)
        else:
            self._forward = self._forward_fft(input_t, frame_t, source, with_field=True)

        inverse = FFT(frame_t, axes=(1, 2))
        if self.storage == "spectral":
            bank_t = Type(np.complex64, shape=(nf * self.planes, fy, fx))
            from_bank = _transformation(
                "bank_multiply", [Parameter("output", Annotation(frame_t, "o")),
                                  Parameter("bank", Annotation(bank_t, "i")),
                                  Parameter("phat", Annotation(self._phat_t, "i")),
                                  Parameter("p0", Annotation(np.int32)),
                                  Parameter("f", Annotation(np.int32))],
                planes=self.planes)
            inverse.parameter.input.connect(from_bank, from_bank.output, bank=from_bank.bank,
                                            phat=from_bank.phat, p0=from_bank.p0, f=from_bank.f)
        self._inverse = inverse.compile(thread, compiler_options=BUILD_OPTIONS)
        self._program = self.device.program("accumulate")

    def _lens_source(self, input_t):
        """The forward FFT's input transformation: lens formula (fly, spectral) or bank (spatial)."""
        from reikna.core import Annotation, Parameter, Type

        p0 = Parameter("p0", Annotation(np.int32))
        output = Parameter("output", Annotation(input_t, "o"))
        if self.storage == "spatial":
            bank_t = Type(self._bank_dtype, shape=(self._bank_length,))
            return _transformation(
                "lens_unpack", [output, Parameter("bank", Annotation(bank_t, "i")), p0],
                storage_kind=_storage_kind(self.lens), code_bits=self.lens.code_bits,
                n_bytes=self._bank_nbytes, **self._common)
        zs_t = Type(np.float32, shape=(self.planes,))
        return _transformation(
            "lens_fly", [output, Parameter("zs", Annotation(zs_t, "i")), p0,
                         Parameter("inv_lam", Annotation(np.float32))], **self._common)

    def _forward_fft(self, input_t, frame_t, source, with_field: bool):
        """Forward FFT of the kernels from ``source``, written as ``spectra`` (batch frames):
        split into plane pairs (real lenses) and/or multiplied by the field spectrum."""
        from reikna.core import Annotation, Parameter
        from reikna.fft import FFT

        forward = FFT(input_t, axes=(1, 2))
        names = {p.name: getattr(source, p.name) for p in source.signature.parameters.values()
                 if p.name != "output"}
        forward.parameter.input.connect(source, source.output, **names)
        field = [Parameter("phat", Annotation(self._phat_t, "i")),
                 Parameter("f", Annotation(np.int32))] if with_field else []
        if self.paired:
            unused = {} if with_field else {"phat": None, "f": None}  # Mako names, not used
            split = _transformation(
                "pair_split", [Parameter("spectra", Annotation(frame_t, "o")),
                               Parameter("input", Annotation(input_t, "i"))] + field,
                with_field=with_field, **unused, **self._common)
        elif with_field:
            split = _transformation(
                "spectrum_multiply", [Parameter("spectra", Annotation(frame_t, "o")),
                                      Parameter("input", Annotation(frame_t, "i"))] + field)
        else:
            return _renamed_output(forward.compile(self.device.thread,
                                                   compiler_options=BUILD_OPTIONS))
        outputs = {p.name: getattr(split, p.name) for p in split.signature.parameters.values()
                   if p.name != "input"}
        forward.parameter.output.connect(split, split.input, **outputs)
        return forward.compile(self.device.thread, compiler_options=BUILD_OPTIONS)

    # -- generation ---------------------------------------------------------------------------
    def generate(self) -> None:
        """Build the bank of the storage mode on the device (nothing for ``fly``)."""
        start = time.perf_counter()
        if self.storage == "spatial":
            self.bank = [self._spatial_bank(1.0 / f) for f in self.frequencies.values]
        elif self.storage == "spectral":
            self.bank = self._spectral_bank()
        self.device.queue.finish()
        self.report.generation_s = time.perf_counter() - start
        self.report.bank_bytes = bank_bytes(self.lens, self.storage, self.frequencies,
                                            self.planes, self.geometry)

    def _prepare_spatial_bank(self) -> None:
        g, lens = self.geometry, self.lens
        wy, wx = lens.window_for(g.kernel_shape)
        self._bank_count = wy * wx * self.planes
        self._bank_nbytes = lenses.bank_bytes(lens, self.planes, g.kernel_shape)
        if self._bank_count * max(lens.code_bits, 8) >= 2**32:
            raise OptionError(
                f"a spatial bank of {self.planes} planes of {wy}x{wx} values is too large to "
                "index (2^32 bits or more); use storage 'fly' or fewer planes")
        self._bank_dtype = {"complex": np.complex64, "real": np.float32, "byte": np.int8,
                            "packed": np.uint8}[_storage_kind(lens)]
        self._bank_length = self._bank_nbytes // np.dtype(self._bank_dtype).itemsize

    def _spatial_bank(self, wavelength: float):
        g, lens = self.geometry, self.lens
        wy, wx = lens.window_for(g.kernel_shape)
        bank = self._alloc((self._bank_length,), self._bank_dtype)
        program = self.device.program("lens_values", "lens_bank")
        bank_args = (np.uint32(self._bank_count), np.int32(lens.id), np.int32(lens.bits),
                     np.int32(wy), np.int32(wx), np.float32(g.spacing[0]),
                     np.float32(g.spacing[1]), np.int32(self.planes), self.zs.data,
                     np.float32(1.0 / wavelength))
        groups = -(-self._bank_count // 32)  # each work item writes GROUP = 32 values
        kind = _storage_kind(lens)
        if kind == "packed":
            self.device.run(program.write_packed_bank, groups, bank.data,
                            np.uint32(self._bank_nbytes), np.int32(lens.code_bits), *bank_args)
        else:
            kernel = {"complex": program.write_complex_bank, "real": program.write_real_bank,
                      "byte": program.write_byte_bank}[kind]
            self.device.run(kernel, groups, bank.data, *bank_args)
        return bank

    def _spectral_bank(self):
        import pyopencl as cl

        fy, fx = self.geometry.fft_shape
        bank = self._alloc((len(self.frequencies) * self.planes, fy, fx), np.complex64)
        frame = self._alloc((self.batch, fy, fx), np.complex64)
        plane_bytes = fy * fx * 8
        for f_index, f in enumerate(self.frequencies.values):
            for p0, p1 in self.batches:
                self._bank_fft(spectra=frame, zs=self.zs, p0=np.int32(p0),
                               inv_lam=np.float32(f), inverse=0)
                offset = (f_index * self.planes + p0) * plane_bytes
                cl.enqueue_copy(self.device.queue, bank.data, frame.data,
                                byte_count=(p1 - p0) * plane_bytes, dst_offset=offset)
        return bank

    # -- propagation --------------------------------------------------------------------------
    def propagate(self, fields, progress=None) -> np.ndarray:
        """The volume |Φ| (or the pulse's |Σ_f …|) from device fields (F, Ny, Nx) complex64,
        returned as a host float32 array ``[z, y, x]``."""
        start = time.perf_counter()
        g = self.geometry
        fy, fx = g.fft_shape
        ny, nx = g.wall_shape
        nf = len(self.frequencies)
        phat = self._alloc((nf, fy, fx), np.complex64)
        self._field_fft(output=phat, field=fields, inverse=0)
        spectra = self._alloc((self.batch, fy, fx), np.complex64)
        frame = self._alloc((self.batch, fy, fx), np.complex64)
        volume = self._alloc(self.grid.shape, np.float32)
        pulse = self.frequencies.is_pulse
        if pulse:
            acc = self._alloc((self.batch, ny, nx), np.complex64)
            carriers = pulse_carriers(self.frequencies, self.grid.z).astype(np.complex64)
            carriers_dev = self._alloc_from(carriers)
            rel_x0 = np.float32(self.grid.x[0] - self.laser[0])
            rel_y0 = np.float32(self.grid.y[0] - self.laser[1])
        program = self._program
        for p0, p1 in self.batches:
            if pulse:
                acc.fill(0)
            for f_index, f in enumerate(self.frequencies.values):
                self._frame(frame, spectra, phat, p0, f_index, f)
                if pulse:
                    self.device.run(
                        program.accumulate_frequency, self.batch * ny * nx, acc.data, frame.data,
                        carriers_dev.data, self.zs.data, np.int32(f_index), np.int32(p0),
                        np.int32(self.planes), np.float32(f), rel_x0, rel_y0,
                        np.float32(g.spacing[1]), np.float32(g.spacing[0]), np.int32(self.batch),
                        np.int32(ny), np.int32(nx), np.int32(fy), np.int32(fx),
                        np.int32(g.centre[0]), np.int32(g.centre[1]))
                else:
                    self.device.run(
                        program.plane_magnitude, (p1 - p0) * ny * nx, volume.data, frame.data,
                        np.int32(p0), np.int32(p1 - p0), np.int32(ny), np.int32(nx),
                        np.int32(fy), np.int32(fx), np.int32(g.centre[0]), np.int32(g.centre[1]))
            if pulse:
                self.device.run(program.batch_magnitude, (p1 - p0) * ny * nx, volume.data,
                                acc.data, np.int32(p0), np.int32(p1 - p0), np.int32(ny),
                                np.int32(nx))
            if progress is not None:
                self.device.queue.finish()
                progress(p1 - p0)
        host = volume.get()
        self.report.propagation_s = time.perf_counter() - start
        self.report.allocated_bytes = self._allocated
        return host

    def _frame(self, frame, spectra, phat, p0: int, f_index: int, f: float) -> None:
        """Inverse-FFT frame of the batch starting at plane p0 for frequency f (into ``frame``)."""
        if self.storage == "fly":
            self._forward(spectra=spectra, zs=self.zs, p0=np.int32(p0), inv_lam=np.float32(f),
                          phat=phat, f=np.int32(f_index), inverse=0)
            self._inverse(output=frame, input=spectra, inverse=1)
        elif self.storage == "spatial":
            self._forward(spectra=spectra, bank=self.bank[f_index], p0=np.int32(p0), phat=phat,
                          f=np.int32(f_index), inverse=0)
            self._inverse(output=frame, input=spectra, inverse=1)
        else:
            self._inverse(output=frame, bank=self.bank, phat=phat, p0=np.int32(p0),
                          f=np.int32(f_index), inverse=1)


def _renamed_output(computation):
    """Call ``computation`` with ``spectra=`` for its ``output`` argument."""
    def call(spectra, **kwargs):
        return computation(output=spectra, **kwargs)
    return call


def default_batch_bytes(device: Device) -> int:
    """Bytes of one batch of FFT frames: about 16 frames of 512² on a CPU (they stay in its
    caches; measured best on PoCL), up to 256 MiB on a GPU (enough work to fill it)."""
    import pyopencl as cl

    target = 32 * 2**20 if device.device.type & cl.device_type.CPU else 256 * 2**20
    return int(min(target, device.global_memory // 16, device.max_allocation // 2))
