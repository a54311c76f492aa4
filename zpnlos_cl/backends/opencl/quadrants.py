"""A real lens's kernel spectra from one quadrant of each kernel (FZP, bZP, sZP with ``fly``
storage and scipy's FFT on the host's cores).

A real lens's kernel is even: its value depends on the offset only through r² = dx² + dy², so
on a lattice symmetric about offset 0 (the one :func:`~.memory.pairs_planes` pairs planes on)
the kernel of a frame of even size F is its even extension from one quadrant of F/2 + 1 samples
a side, and the DFT of an even sequence is the DCT-I of its quadrant (real, even):

    K̂[m] = e^{-iθ(m)} C[fold(m)],  C = DCT-I(quadrant),  fold(m) = min(m, F − m),

with e^{-iθ} = e^{-2πi (my cy / Fy + mx cx / Fx)} the kernel's place in its frame (centred at
``(cy, cx)``: ``pair_split.mako`` uses the same phase). So per plane and frequency the lens
formula runs on a quarter of the frame (``kernels_cl/lens_quadrant.cl``) and the transform is a
real DCT-I of a quarter of the samples instead of half a complex FFT (the paired planes). A
confocal pulse's spectral sum (:meth:`QuadrantKernels.add_to_sum`,
``kernels_cl/quadrant_sum.cl``) adds several frequencies' products to the planes' spectra in one
read and write of them (the paired path reads and writes the whole sum once per frequency), eight
samples of a row per work item where the frame's side is a multiple of 16
(``kernels_cl/quadrant_sum8.cl``), else four where it is a multiple of 8
(``kernels_cl/quadrant_sum4.cl``: about half the time of one on PoCL's CPU device, and eight
a third less than four's in a reconstruction: :func:`samples_per_item`);
every other propagation (one frequency, a laser point's per-frequency sum) takes one
frequency's products as the inverse FFT's input (:meth:`QuadrantKernels.product`,
``kernels_cl/quadrant_product.cl``). The quadrants are written into frames the propagation has
free meanwhile (the inverse FFT's output): no device memory of their own.

It runs where scipy's FFT transforms the frames in the device's memory (:mod:`.fft.host`),
which has the DCT-I; reikna has none, and VkFFT's is not wired up here. The volume is the paired
path's to float32 rounding (the tests hold it to NumPy's); what it measured is in
docs/benchmark.md.
"""

from __future__ import annotations

import numpy as np

from ...physics.geometry import PlaneGeometry
from ...physics.lenses import Lens
from .fft.host import HostFFT
from .sources import header, shift_table

# frequencies per pass over a spectral sum, at most; also bounded by the frames the quadrants
# are made in (a batch of complex64 frames holds 7 frequencies' float32 quadrants at 128²)
MAX_FREQUENCIES = 8


def takes_quadrants(storage_mode: str, fft: str, paired: bool,
                    fft_shape: tuple[int, int]) -> bool:
    """Whether a propagation makes its kernels' spectra from quadrants: ``fly`` storage,
    scipy's FFT, real lenses paired on a symmetric lattice (``paired``) and an FFT frame of even
    sides."""
    return (storage_mode == "fly" and fft == "scipy" and paired
            and all(n % 2 == 0 for n in fft_shape))


SUM_KERNELS = {8: "quadrant_sum8", 4: "quadrant_sum4", 1: "quadrant_sum"}  # by samples an item
LENS_LANES = 8  # quadrant samples a work item of lens_quadrant.cl writes (its float8)


def samples_per_item(fft_shape: tuple[int, int]) -> int:
    """Frame samples of a row the spectral sum takes per work item: 8 on frames whose rows are
    a multiple of 16 samples (``kernels_cl/quadrant_sum8.cl``), 4 on a multiple of 8
    (``quadrant_sum4.cl``), else 1 (``quadrant_sum.cl``): where k neighbouring samples fold onto
    k neighbouring quadrant samples, never across the fold."""
    side = fft_shape[1]
    return 8 if side % 16 == 0 else 4 if side % 8 == 0 else 1


class QuadrantKernels:
    """The kernel spectra of one propagation from quadrants: ``lens`` on ``geometry``,
    ``planes`` planes at depths ``zs`` (device float32, m), batches of ``batch`` planes, kernel
    frequencies ``inv_lam`` (1/m); for a pulse's spectral sum (``spectral``: :meth:`add_to_sum`)
    or one frequency's products at a time (:meth:`product`)."""

    def __init__(self, device, allocator, lens: Lens, geometry: PlaneGeometry, zs, planes: int,
                 batch: int, inv_lam: np.ndarray, spectral: bool):
        fy, fx = geometry.fft_shape
        self.quadrant = (fy // 2 + 1, fx // 2 + 1)
        # a real lens keeps the whole lattice, symmetric where planes pair: it reaches as far
        # on either side of offset 0 as its centre sample lies from the lattice's edge
        assert geometry.symmetric and not lens.is_complex, "a real lens on a symmetric lattice"
        reach = geometry.centre
        assert all(r < q - 1 for r, q in zip(reach, self.quadrant)), "a kernel inside its frame"
        quadrant_size = self.quadrant[0] * self.quadrant[1]
        # the quadrants (float32) of per_pass frequencies fit in a batch of complex64 frames
        self.per_pass = max(1, min(MAX_FREQUENCIES, 2 * fy * fx // quadrant_size))
        # the frame, the lattice, the lens and the batch are the kernels' arguments: one program
        # (and one binary kept) for every capture and real lens, the spectral sum's the device's
        # base program (.base_program)
        self.frame = dict(fy=fy, fx=fx)
        self.lens_args = dict(sy=np.float32(geometry.spacing[0]),
                              sx=np.float32(geometry.spacing[1]), ry=reach[0], rx=reach[1],
                              lens=lens.id)
        per_item = samples_per_item(geometry.fft_shape)
        # the program holds the one kernel that uses the spectra (quadrant_sum.cl has the
        # helpers of quadrant_product.cl) beside lens_quadrant: each kernel more costs PoCL a
        # build of its own when the program's binary is kept (binaries.keep); the eight-sample
        # spectral sum's is the device's base program
        use = SUM_KERNELS[per_item] if spectral else "quadrant_product"
        files = ("quadrant_sum", use) if use == "quadrant_product" else (use,)
        self.program = device.program("lens_values", "lens_quadrant", *files, header=header())
        self.queue, self.zs, self.planes, self.batch = device.queue, zs, planes, batch
        self.frame_size = fy * fx
        # the spectral sum's kernel and work items, several frame samples an item where they can be
        self.sum_kernel = getattr(self.program, use) if spectral else None
        self.sum_items = batch * self.frame_size // per_item
        # the kernels' work items: LENS_LANES samples of a quadrant row each (lens_quadrant.cl)
        self.lens_items = batch * self.quadrant[0] * -(-self.quadrant[1] // LENS_LANES)
        self.inv_lam = allocator.to_device(np.asarray(inv_lam, np.float32))
        self.shift_y = allocator.to_device(shift_table(geometry.centre[0], fy).astype(np.complex64))
        self.shift_x = allocator.to_device(shift_table(geometry.centre[1], fx).astype(np.complex64))
        self.transform = HostFFT(device.queue)

    def quadrants(self, frames, f0: int, n: int, p0: int):
        """The DCT-I of the quadrants of ``n`` frequencies from ``f0`` for the batch from plane
        ``p0``, made in ``frames`` (a batch of frames free meanwhile): float32
        ``(n · batch, Fy/2 + 1, Fx/2 + 1)``, frequency-major."""
        import pyopencl.array as cla

        quadrants = cla.Array(self.queue, (n * self.batch,) + self.quadrant, np.float32,
                              data=frames.data)
        self.program.lens_quadrant(self.lens_items, output=quadrants, zs=self.zs,
                                   inv_lam=self.inv_lam, f0=f0, n=n, p0=p0, planes=self.planes,
                                   batch=self.batch, **self.lens_args, **self.frame)
        self.transform.dct1(quadrants)
        return quadrants

    def product(self, spectra, frames, phat, p0: int, f_index: int, in_group: int) -> None:
        """``spectra`` (a batch of frames) = the kernel spectra of the batch from plane ``p0`` at
        kernel frequency ``f_index`` times the field spectrum held at ``in_group`` in ``phat``;
        the kernels made in ``frames`` (free meanwhile)."""
        quadrants = self.quadrants(frames, f_index, 1, p0)
        self.program.quadrant_product(self.batch * self.frame_size, spectra=spectra,
                                      quadrants=quadrants, phat=phat, shift_y=self.shift_y,
                                      shift_x=self.shift_x, g=in_group, batch=self.batch,
                                      **self.frame)

    def add_to_sum(self, total, frames, phat, carriers, p0: int, group: tuple[int, int],
                   first: bool) -> None:
        """Add the frequencies of ``group`` (``(g0, g1)``: their field spectra in ``phat`` from
        place 0) to the batch's sum ``total`` (frames, written over when ``first``), the kernels
        of the batch from plane ``p0`` made in ``frames`` (a batch of frames free meanwhile);
        ``carriers``: the sum's weights and plane carriers, (frequencies, planes)."""
        g0, g1 = group
        assert self.sum_kernel is not None, "QuadrantKernels made for a spectral sum"
        for f0 in range(g0, g1, self.per_pass):
            n = min(self.per_pass, g1 - f0)
            quadrants = self.quadrants(frames, f0, n, p0)
            self.sum_kernel(self.sum_items, acc=total, quadrants=quadrants, phat=phat,
                            carrier=carriers, shift_y=self.shift_y, shift_x=self.shift_x,
                            g=f0 - g0, f0=f0, n=n, p0=p0, planes=self.planes,
                            accumulate=int(not (first and f0 == g0)), batch=self.batch,
                            **self.frame)
