"""Plane propagation on one OpenCL device (float32): the loops over batches and frequencies.

The same pipeline as the NumPy backend, per batch of planes and per frequency: the kernels'
spectra times the field's (``forward``, the stored spectra in ``inverse``, or the ``asm`` pass,
:mod:`.asm`), an inverse FFT, then the crop to the voxels and |Φ| (:mod:`.magnitude`: one
frequency, one laser or confocal), or the weighted, phase-shifted sum over frequencies (pulse)
and lasers (multi-laser, ``kernels_cl/accumulate.cl``) and its magnitude. A confocal pulse's
spectral sum sums the frequencies on the spectra before one inverse FFT per plane
(:mod:`.spectral_sum`). Fields are laser-major: field j is laser j // F at frequency j % F; the
lenses work at the kernel frequencies (2f for a confocal capture,
:mod:`zpnlos_cl.physics.phasor_field`). Real lenses (FZP, bZP, sZP) have real, even kernels, so
one forward FFT carries two planes.

It runs a :class:`~zpnlos_cl.backends.Plan` chosen before anything was allocated: ``batch`` planes
at a time, the field spectra of ``group`` frequencies at a time (plane-outer order: for each plane
batch, each group of frequencies; when the group is not all of them, the fields wait on the host and
each group's spectra are made again per plane batch, which costs one field FFT per frequency and
batch). Each finished batch of planes goes straight to the host volume (or an HDF5 dataset): the
device never holds the volume.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING

import numpy as np

from ... import interrupt
from ...errors import DeviceError
from ...physics import storage
from ...physics.geometry import plane_batches
from ...physics.phasor_field import illumination_excess, pulse_carriers
from .. import Plan, PropagationReport
from . import banks
from .asm import AsmSum
from .binaries import ThreadOnDemand
from .cache import Compiled, cache_of
from .device import Device, build_failure
from .fft import compile_computations
from .fft.graph import Layout
from .fly_step import FlyStepper, stepped_fly
from .magnitude import magnitude_for
from .memory import Allocator, pairs_planes
from .quadrants import QuadrantKernels, takes_quadrants
from .spectral_sum import spectral_batches

if TYPE_CHECKING:
    import pyopencl.array as cl_array

    from .fft.graph import Computations


class OpenCLPropagator:
    """Propagation of phasor fields to depth planes on one OpenCL device, as ``plan`` says."""

    def __init__(self, device: Device, allocator: Allocator, plan: Plan):
        model = plan.run_model
        self.device, self.allocator, self.plan = device, allocator, plan
        self.lens, self.storage = model.lens, model.storage
        self.geometry, self.frequencies = model.geometry, model.frequencies
        self.grid, self.lasers = model.grid, model.lasers
        storage.check_storage(self.storage, self.lens)
        paired = pairs_planes(self.lens, self.geometry)
        self.batch, self.batches = plane_batches(len(self.grid.z), plan.batch,
                                                 multiple=2 if paired else 1)
        nf = len(self.frequencies)
        self.fields = nf * (1 if self.lasers is None else len(self.lasers))
        # a pulse's frequencies or several lasers are summed as complex fields
        self.coherent = self.frequencies.is_pulse or self.fields > nf
        self.pulse_sum = model.pulse_sum
        self.groups = [(g0, min(self.fields, g0 + plan.group))
                       for g0 in range(0, self.fields, plan.group)]
        spectral_sum = self.pulse_sum == "spectral"
        self.layout = Layout(planes=len(self.grid.z), frequencies=nf, batch=self.batch,
                             half=self.batch // 2 if paired else self.batch, group=plan.group,
                             paired=paired, spectral_sum=spectral_sum,
                             quadrants=takes_quadrants(self.storage, model.fft, paired,
                                                       self.geometry.fft_shape))
        self.report = PropagationReport(fft_shape=self.geometry.fft_shape, batch=self.batch,
                                        planned_bytes=plan.total)
        key = (self.lens, self.storage, self.geometry, self.layout, model.fft)
        cache = cache_of(device)
        misses = cache.misses
        compiled = cache.get(key, self._compile, exclusive=plan.budget is not None)
        self.compiled = compiled  # held: the entry lives as long as this propagator
        self.computations: Computations = compiled.computations
        allocator.use_thread(compiled.thread)
        allocator.pack_temporaries()
        self.report.compile_s = compiled.compile_s if cache.misses > misses else 0.0
        self.zs = allocator.to_device(self.grid.z.astype(np.float32))
        self.asm = AsmSum(device, allocator, self.geometry, self.grid.z, self.zs,
                          self.frequencies.kernel_values) if self.storage == "asm" else None
        self.bank: list[cl_array.Array] = []  # spatial: one per frequency; spectral: one of all
        step = stepped_fly(self.lens, self.storage, model.fft, self.pulse_sum,
                           self.frequencies.kernel_values)
        self.stepper = None if step is None else FlyStepper(
            device, allocator, self.lens, self.geometry, self.zs, self.layout.planes,
            self.layout.half, self.frequencies.kernel_values, step)
        self.quadrants = QuadrantKernels(
            device, allocator, self.lens, self.geometry, self.zs, self.layout.planes, self.batch,
            self.frequencies.kernel_values, spectral_sum) if self.layout.quadrants else None

    def _compile(self) -> Compiled:
        """Compile the computations on a reikna thread of their own (made only if one of them
        is reikna's); a build failure names the device and its first error."""
        import pyopencl as cl

        start = time.perf_counter()
        thread = ThreadOnDemand(self.device.queue)
        try:
            computations = compile_computations(thread, self.lens, self.storage, self.geometry,
                                                self.layout, self.plan.run_model.fft,
                                                queue=self.device.queue)
        except cl.Error as error:
            raise DeviceError(f"OpenCL build of the {self.lens.label} {self.storage} pipeline "
                              f"failed on {self.device.name}: "
                              f"{build_failure(str(error))}") from error
        return Compiled(thread.made, computations, time.perf_counter() - start)

    # -- generation ---------------------------------------------------------------------------
    def generate(self) -> None:
        """Build the bank of the storage mode on the device (nothing for ``fly``)."""
        start = time.perf_counter()
        if self.storage == "spatial":
            self.bank = [banks.spatial_bank(self.device, self.allocator, self.lens, self.geometry,
                                            self.zs, self.layout.planes, 1.0 / f)
                         for f in self.frequencies.kernel_values]
        elif self.storage == "spectral":
            self.bank = [banks.spectral_bank(self.device, self.allocator,
                                             self.computations.bank_fft, self.geometry, self.zs,
                                             self.frequencies, self.batches, self.batch)]
        self.device.queue.finish()
        self.report.generation_s = time.perf_counter() - start
        self.report.bank_bytes = sum(int(b.nbytes) for b in self.bank) if self.bank else 0

    # -- propagation --------------------------------------------------------------------------
    def propagate(self, fields, progress=None, out=None):
        """The volume |Φ| (or the pulse's |Σ_f …|) as float32 ``[z, y, x]`` on the host.

        ``fields``: the phasor fields (L · F, Ny, Nx) complex64, on the device, or on the host when
        the plan holds them a group at a time. ``out``: where the planes go as their batches
        finish (an array or an HDF5 dataset of the volume's shape; default a new array).
        """
        start = time.perf_counter()
        self.report.inverse_ffts = 0
        fy, fx = self.geometry.fft_shape
        ny, nx = self.geometry.voxel_shape
        out = np.empty(self.grid.shape, np.float32) if out is None else out
        phat = self.allocator.empty((self.plan.group, fy, fx), np.complex64)
        frames = (self.allocator.empty((self.batch, fy, fx), np.complex64),
                  self.allocator.empty((self.batch, fy, fx), np.complex64))
        spectra = FieldSpectra(self, fields, phat, scratch=frames[1])
        magnitude = magnitude_for(self.device, self.allocator, self.batch, (ny, nx))
        if self.pulse_sum == "spectral":
            loop = spectral_batches(self, magnitude, out, frames, spectra)
        else:
            loop = (self._coherent if self.coherent else self._single_frequency)(
                magnitude, out, frames, spectra)
        for p0, p1 in loop:
            interrupt.check()
            if progress is not None:
                progress(p1 - p0)
        self.report.propagation_s = time.perf_counter() - start
        self.report.allocated_bytes = self.allocator.peak
        return out

    def _single_frequency(self, magnitude, out, frames, spectra):
        """Each batch's |Φ| into ``out`` (by ``magnitude``, :mod:`.magnitude`); yields the
        batch's plane range when done."""
        for p0, p1 in self.batches:
            phat = spectra.group(0)
            frame = self._frame(frames, phat, p0, 0, 0)
            magnitude(frame, p0, p1, out, self._crop())
            yield p0, p1

    def _coherent(self, magnitude, out, frames, spectra):
        """Each batch's |Σ_l Σ_f W(f) e^{2πi f (z + |x_l − x_v|)} Φ_{l,f}| (confocal:
        |Σ_f W(f) e^{2πi 2f z} Φ_f|) into ``out`` (by ``magnitude``; the sum is a batch of
        frames of the voxels' shape)."""
        ny, nx = self.geometry.voxel_shape
        nf = len(self.frequencies)
        program = self.device.program("accumulate")
        total = self.allocator.empty((self.batch, ny, nx), np.complex64)
        carriers = self.allocator.to_device(
            pulse_carriers(self.frequencies, self.grid.z).astype(np.complex64))
        lasers = 1 if self.lasers is None else len(self.lasers)
        excess = self.allocator.empty((lasers, self.batch, ny, nx), np.float32)
        for p0, p1 in self.batches:
            total.fill(0)
            if self.lasers is not None:
                excess.set(self._excess(self.lasers, p0))
            for g, (g0, g1) in enumerate(self.groups):
                phat = spectra.group(g)
                for j in range(g0, g1):
                    f_index = j % nf
                    frame = self._frame(frames, phat, p0, f_index, j - g0)
                    program.accumulate_frequency(
                        self.batch * ny, acc=total, frame=frame, carrier=carriers,
                        excess=excess, laser=j // nf, f_index=f_index, p0=p0,
                        planes=self.layout.planes, freq=self.frequencies.values[f_index],
                        illuminate=int(self.lasers is not None), batch=self.batch,
                        **self._crop())
            magnitude(total, p0, p1, out, dict(ny=ny, nx=nx, fy=ny, fx=nx, oy=0, ox=0))
            yield p0, p1

    def _excess(self, lasers: np.ndarray, p0: int) -> np.ndarray:
        """The illumination path of every laser of ``lasers`` beyond the plane's depth,
        |x_l − x_v| − z = ρ²/(|x_l − x_v| + z), for the batch from plane p0 (planes past the last
        repeat it), metres, float32 ``(L, batch, My, Mx)`` (formed in double)."""
        planes = np.minimum(np.arange(p0, p0 + self.batch), self.layout.planes - 1)
        return np.stack([illumination_excess(point, self.grid.x, self.grid.y,
                                             self.grid.z[planes])
                         for point in lasers]).astype(np.float32)

    def _crop(self) -> dict:
        """Where the voxels sit in an inverse-FFT frame: sizes and offset, samples."""
        (ny, nx), (fy, fx) = self.geometry.voxel_shape, self.geometry.fft_shape
        return dict(ny=ny, nx=nx, fy=fy, fx=fx, oy=self.geometry.crop[0],
                    ox=self.geometry.crop[1])

    def _frame(self, frames, phat, p0: int, f_index: int, in_group: int):
        """The inverse-FFT frame of the batch from plane p0 at frequency ``f_index`` for the
        field held at ``in_group`` in ``phat``."""
        spectra, frame = frames
        c = self.computations
        self.report.inverse_ffts += min(self.batch, self.layout.planes - p0)
        if self.storage == "spectral":
            c.inverse(output=frame, bank=self.bank[0], phat=phat, p0=np.int32(p0),
                      f=np.int32(f_index), fg=np.int32(in_group), inverse=1)
            return frame
        if self.storage == "asm":
            assert self.asm is not None, "asm storage builds its AsmSum"
            self.asm(spectra, phat, p0, self.batch, f0=f_index, fg=in_group)
        elif self.quadrants is not None:
            self.quadrants.product(spectra, frame, phat, p0, f_index, in_group)
        else:
            assert c.forward is not None, "fly and spatial storage compile a forward pass"
            c.forward(spectra=spectra, phat=phat, f=np.int32(in_group), inverse=0,
                      **self.kernel_source(f_index, p0))
        c.inverse(output=frame, input=spectra, inverse=1)
        return frame

    def kernel_source(self, f_index: int, p0: int) -> dict:
        """The lens source's arguments of the forward FFT (``fly``: the lens formula at the
        kernel frequency; ``spatial``: that frequency's bank) for the batch from plane p0."""
        if self.storage == "fly":
            return dict(zs=self.zs, p0=np.int32(p0),
                        inv_lam=np.float32(self.frequencies.kernel_values[f_index]))
        return dict(bank=self.bank[f_index], p0=np.int32(p0))


class FieldSpectra:
    """The padded fields' spectra, a group of frequencies at a time: computed once when the plan
    holds every frequency, else made again from the host fields whenever another group is
    asked for."""

    def __init__(self, propagator: OpenCLPropagator, fields, phat, scratch=None):
        self.propagator, self.fields, self.phat = propagator, fields, phat
        # a batch of frames the field FFT may use (VkFFT: the kernels' plan, through it)
        self.scratch = {"scratch": scratch} if propagator.computations.field_scratch else {}
        self.held: int | None = None  # the group whose spectra phat holds
        if isinstance(fields, np.ndarray):
            shape = (propagator.plan.group,) + tuple(propagator.geometry.wall_shape)
            self.upload = propagator.allocator.empty(shape, np.complex64)

    def group(self, g: int):
        """The spectra ``phat`` of group ``g`` (index within the group: frequency − first)."""
        if self.held == g:
            return self.phat
        source = self.fields
        if isinstance(self.fields, np.ndarray):
            import pyopencl as cl

            g0, g1 = self.propagator.groups[g]
            cl.enqueue_copy(self.propagator.device.queue, self.upload.data,
                            np.ascontiguousarray(self.fields[g0:g1]))
            source = self.upload
        self.propagator.computations.field_fft(output=self.phat, field=source, inverse=0,
                                               **self.scratch)
        self.held = g
        return self.phat
