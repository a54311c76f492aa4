"""Device memory of an OpenCL reconstruction: every way to run it planned buffer by buffer
before anything is allocated (:func:`plans`, chosen by :func:`zpnlos_cl.budget.choose`), and
counted as it is allocated (:class:`Allocator`).

Every buffer a reconstruction holds at its peak is in a plan — the phasor-field stage (DFT
table, one block of histograms, the device-path phase) as well as the propagation (fields and
their spectra, the FFT frames, one batch of planes — the volume itself streams to the host —, a
pulse's sum and carriers, the banks) and the FFT library's temporaries. Each buffer must fit the
device's largest allocation on its own (a pulse's per-frequency banks are separate buffers), and
their sum the budget and the device's global memory.
"""

from __future__ import annotations

import dataclasses
import weakref

import numpy as np

from ...capture.model import laser_points
from ...physics import storage
from ...physics.geometry import PlaneGeometry, plane_batches
from ...physics.lenses import Lens
from ...physics.phasor_field import CHUNK_BYTES, Frequencies
from ...volume.grid import VolumeGrid
from .. import Model, Plan
from .fly_step import stepped_fly
from .quadrants import takes_quadrants

COMPLEX64 = 8
FLOAT32 = 4
# reikna's FFT of a power-of-two frame keeps up to two temporaries of its array's size (measured:
# a (16, 512, 512) complex64 FFT allocates 2 × 32 MiB); they are shared between computations.
FFT_TEMPORARIES = 2
# relative time of one launch of the phasor-field DFT over a block of bins, in FFT-frame passes
DFT_LAUNCH = 0.1
# relative time of one frequency's multiply-add (or asm transfer function) over one frame
MULTIPLY_ADD = 0.25
# a real lens's forward transforms made from quadrants (.quadrants), relative to the paired
# frames' FFT: the value with which the model's quadrant and paired plans of the light-cone
# transform release's charts differ as their measured propagations do, about twice
# (bench/results/2026-12-25-quadrants: 1.28-1.48 s paired, 0.64-0.66 s from quadrants)
QUADRANT_FORWARD = 0.45
# relative time of each plane range beyond the first (its set-up: a bank of its own, maybe a
# compile), so that a bank of every plane is preferred wherever it fits
PIECE_SETUP = 1.0
BANKED = ("spatial", "spectral")  # storage modes that hold a bank of every plane


def candidate_batches(planes: int, largest: int, multiple: int) -> list[int]:
    """Plane batch sizes to try, from ``largest`` down to ``multiple`` (each an even split)."""
    sizes, size = [], max(largest, multiple)
    while True:
        batch, _ = plane_batches(planes, size, multiple)
        if batch not in sizes:
            sizes.append(batch)
        if size <= multiple:
            return sizes
        size //= 2


def candidate_pieces(planes: int, storage_mode: str) -> list[int]:
    """Plane ranges to split a banked reconstruction into (each range's bank a buffer of its
    own planes only): 1, then ranges of half as many planes, down to one plane each."""
    if storage_mode not in BANKED:
        return [1]
    counts, per = [], planes
    while True:
        count = -(-planes // per)
        if count not in counts:
            counts.append(count)
        if per == 1:
            return counts
        per = -(-per // 2)


def piece_ranges(planes: int, pieces: int) -> list[tuple[int, int]]:
    """The plane ranges ``[(p0, p1), ...]`` of a plan of ``pieces`` pieces."""
    per = -(-planes // pieces)
    return [(p0, min(planes, p0 + per)) for p0 in range(0, planes, per)]


def candidate_groups(frequencies: int) -> list[int]:
    """Frequency group sizes to try: all of them, then halves down to one."""
    sizes, size = [], frequencies
    while size >= 1:
        group = -(-frequencies // -(-frequencies // size))  # even groups
        if group not in sizes:
            sizes.append(group)
        size //= 2
    return sizes


def plan_buffers(lens: Lens, storage_mode: str, geometry: PlaneGeometry, frequencies: Frequencies,
                 grid: VolumeGrid, batch: int, half: int, group: int, block_bins: int,
                 device_paths: bool, n_bins: int, fft: str = "reikna",
                 lasers: int = 1, pulse_sum: str = "per-frequency") -> dict[str, int]:
    """Every device buffer a reconstruction holds at its peak, in bytes, for one way to run it:
    ``batch`` planes per FFT batch (``half`` forward frames: batch / 2 for paired real lenses),
    field spectra of ``group`` fields at once (one field per laser and frequency; they wait on
    the host when that is fewer than all), ``block_bins`` time bins of H on the device at once.
    VkFFT and scipy (``fft``) transform in place and keep no temporaries of ours (VkFFT's own,
    none for frames up to 4096 per axis in single precision, and pocketfft's few rows of host
    scratch per thread are not counted). ``lasers`` > 1 (a
    multi-laser combination) adds one laser's fields while they are made (when every field
    stays on the device) and the complex sum of a batch of planes. A pulse or a combination
    holds that sum and each laser's illumination path beyond the planes' depths for a batch;
    a spectral ``pulse_sum`` sums in the kernel-spectra frames and needs neither; where its
    ``fly`` kernels are stepped from frequency to frequency (:mod:`.fly_step`) it holds their
    values and step factors, a forward batch of frames each."""
    nf, planes = len(frequencies), len(grid.z)
    sy, sx = geometry.capture_shape  # the capture's sensors: the field is made there
    my, mx = geometry.voxel_shape
    frame = geometry.frame_size * COMPLEX64
    per_pass = min(group, nf)  # frequencies of one pass over one laser's H
    buffers = {
        "phasor fields": group * sy * sx * COMPLEX64,
        "DFT table": per_pass * n_bins * COMPLEX64,
        "histogram block": block_bins * sy * sx * FLOAT32,
        "depths": planes * FLOAT32,
        "field spectra": group * frame,
        "kernel spectra": batch * frame,
        "FFT frames": batch * frame,
        "plane batch": batch * my * mx * FLOAT32,
    }
    if geometry.resampled:
        wall_y, wall_x = geometry.wall_shape
        buffers["resampled fields"] = group * wall_y * wall_x * COMPLEX64
    buffers |= {f"FFT temporary {i + 1}": max(group, batch, half) * frame
                for i in range(FFT_TEMPORARIES if fft == "reikna" else 0)}
    if device_paths:
        buffers["device-path phase"] = per_pass * sy * sx * COMPLEX64
    if lasers > 1 and group >= nf * lasers and not geometry.resampled:
        buffers["one laser's fields"] = nf * sy * sx * COMPLEX64
    if frequencies.is_pulse or lasers > 1:
        if pulse_sum != "spectral":
            buffers["pulse sum"] = batch * my * mx * COMPLEX64
            buffers["illumination paths"] = lasers * batch * my * mx * FLOAT32
        buffers["pulse carriers"] = nf * planes * COMPLEX64
    if storage_mode == "spatial":
        one = storage.spatial_bank_bytes(lens, planes, geometry.bank_kernel(lens))
        buffers.update({f"spatial bank {i + 1} of {nf}": one for i in range(nf)})
    elif storage_mode == "spectral":
        buffers["spectral bank"] = storage.spectral_bank_bytes(planes, geometry.fft_shape, nf)
    if stepped_fly(lens, storage_mode, fft, pulse_sum, frequencies.kernel_values) is not None:
        buffers["stepped kernels"] = half * frame  # the values carried between frequencies
        buffers["kernel steps"] = half * frame  # their step factors
    return buffers


def frame_passes(storage_mode: str, planes: int, frequencies: int, batch: int, half: int,
                 group: int, bank_frequencies: int | None = None,
                 pulse_sum: str = "per-frequency", quadrants: bool = False) -> float:
    """Relative time of a plan: FFT passes over one frame, plus one per FFT launch (small
    batches cost launches), a multiply-add over a frame MULTIPLY_ADD. Kernels: forward
    (``half`` frames) and inverse per plane batch and field (``frequencies``: one per laser and
    frequency; ``spectral`` storage: inverse only, its bank of ``bank_frequencies`` (default
    all) made once; ``asm``: inverse only, after its transfer functions' pass); a spectral
    ``pulse_sum``: one inverse per plane batch, after every field's multiply-add; fields: once
    for all, or per plane batch when held a group at a time; ``quadrants``: the forward
    transforms made from kernel quadrants, QUADRANT_FORWARD of the paired frames' time."""
    batches = -(-planes // batch)
    forward = 0.0 if storage_mode in ("spectral", "asm") else float(half)
    forward *= QUADRANT_FORWARD if quadrants else 1.0
    products = 0 if forward else batch * MULTIPLY_ADD  # asm, spectral: the product's own pass
    if pulse_sum == "spectral":
        kernel = batches * (frequencies * (forward + (1 if forward else 0) + products)
                            + batch + 1)
    else:
        kernel = batches * frequencies * (forward + batch + (1 if forward else 0) + 1 + products)
    groups = -(-frequencies // group)
    field = frequencies + 1 if group >= frequencies else batches * (frequencies + groups)
    nb = frequencies if bank_frequencies is None else bank_frequencies
    bank = nb * planes + batches * nb if storage_mode == "spectral" else 0
    return float(kernel + field + bank)


def plans(lens: Lens, storage_mode: str, geometry: PlaneGeometry, frequencies: Frequencies,
          grid: VolumeGrid, capture, largest_batch: int, fft: str = "reikna",
          pulse_sum: str = "per-frequency", model: Model | None = None) -> list[Plan]:
    """Every way to run a reconstruction on the OpenCL backend, as :class:`Plan` candidates:
    each plane batch size, field group size and histogram block (the default of about
    CHUNK_BYTES, or one bin at a time). A multi-laser capture has one field per laser and
    frequency, each propagated on its own: L lasers cost L times the kernel FFTs of one.
    ``pulse_sum``: ``per-frequency`` or ``spectral`` (a confocal pulse). A banked storage also
    splits its planes into ranges (:func:`candidate_pieces`), each with a bank of its own
    planes: the way a bank too large for the device's largest buffer still runs. Each holds
    ``model`` (what they run, the backend's :meth:`~.OpenCLBackend.plan` gives it)."""
    paired = pairs_planes(lens, geometry)
    quadrants = takes_quadrants(storage_mode, fft, paired, geometry.fft_shape)
    ny, nx = geometry.capture_shape
    points = laser_points(capture)
    lasers = 1 if points is None else len(points)
    nf = len(frequencies) * lasers  # fields
    blocks = sorted({min(capture.n_bins, max(1, CHUNK_BYTES // (FLOAT32 * ny * nx))), 1},
                    reverse=True)
    out = []
    for pieces in candidate_pieces(len(grid.z), storage_mode):
        per = -(-len(grid.z) // pieces)
        pieces = len(piece_ranges(len(grid.z), pieces))
        piece = dataclasses.replace(grid, z=grid.z[:per])  # the largest range's planes
        for batch in candidate_batches(per, largest_batch, 2 if paired else 1):
            half = batch // 2 if paired else batch
            for group in candidate_groups(nf):
                for block_bins in blocks:
                    buffers = plan_buffers(lens, storage_mode, geometry, frequencies, piece,
                                           batch, half, group, block_bins,
                                           capture.t_accounts_first_and_last_bounces,
                                           capture.n_bins, fft, lasers, pulse_sum)
                    # one pass over H per group and laser it holds
                    launches = -(-capture.n_bins // block_bins) * (-(-nf // group) + lasers - 1)
                    passes = pieces * frame_passes(storage_mode, per, nf, batch, half, group,
                                                   len(frequencies), pulse_sum, quadrants)
                    out.append(Plan(batch=batch, group=group, fields_on_host=group < nf,
                                    block_bins=block_bins, pieces=pieces, buffers=buffers,
                                    passes=passes + DFT_LAUNCH * launches
                                    + PIECE_SETUP * (pieces - 1), model=model))
    return out


def pairs_planes(lens: Lens, geometry: PlaneGeometry) -> bool:
    """Whether one forward FFT carries two planes' kernels: real lenses on a kernel lattice
    symmetric about offset 0 (see ``pair_split.mako``; voxels off the wall's centre are
    propagated one plane per frame)."""
    return not lens.is_complex and geometry.symmetric


def default_batch_bytes(device) -> int:
    """Bytes of one batch of FFT frames: about 16 frames of 512² on a CPU (they stay in its
    caches; measured best on PoCL), up to 256 MiB on a GPU (enough work to fill it)."""
    import pyopencl as cl

    target = 32 * 2**20 if device.device.type & cl.device_type.CPU else 256 * 2**20
    return int(min(target, device.global_memory // 16, device.max_allocation // 2))


class Allocator:
    """Device arrays of one reconstruction on ``device``, with the bytes alive at once counted:
    ``peak`` is the most held together, FFT temporaries included. Arrays are the device's
    (pyopencl's) until the reconstruction's computations were compiled on a reikna thread
    (:meth:`use_thread`); from then on they are that thread's, whose temporaries are counted
    too."""

    def __init__(self, device):
        self.device = device
        self.thread = None
        self.live = 0
        self.peak = 0

    def use_thread(self, thread) -> None:
        """Allocate on reikna's ``thread`` from now on and count its FFT temporaries (the
        thread the reconstruction's computations were compiled on, :mod:`.cache`; None where
        they were compiled without reikna: the device's arrays, no temporaries)."""
        self.thread = thread

    def empty(self, shape, dtype):
        if self.thread is None:
            return self._count(self.device.empty(shape, dtype))
        return self._count(self.thread.array(shape, np.dtype(dtype)))

    def to_device(self, host: np.ndarray):
        maker = self.device if self.thread is None else self.thread
        return self._count(maker.to_device(np.ascontiguousarray(host)))

    @property
    def temporaries(self) -> int:
        """Bytes of the FFT library's temporary buffers on this reconstruction's thread."""
        if self.thread is None:
            return 0
        return int(self.thread.temp_alloc._statistics()["real_size_total"])

    def pack_temporaries(self) -> None:
        """Let the computations compiled on this thread share their temporaries (reikna packs
        them largest first: two of the largest FFT array's size), and count them."""
        if self.thread is not None:
            self.thread.temp_alloc.pack()
        self.peak = max(self.peak, self.live + self.temporaries)

    def _count(self, array):
        size = int(array.nbytes)
        self.live += size
        self.peak = max(self.peak, self.live + self.temporaries)
        weakref.finalize(array, self._release, size)
        return array

    def _release(self, size: int) -> None:
        self.live -= size
