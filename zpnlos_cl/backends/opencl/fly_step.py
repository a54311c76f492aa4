"""A ``fly`` kernel stepped from frequency to frequency on the device (RSD and trimmed RSD over
an evenly spaced band, with VkFFT or scipy's FFT: :func:`zpnlos_cl.physics.pulse_sum.fly_step`):
the kernel frames of a batch of planes written by ``kernels_cl/lens_step.cl`` — directly at an
anchor (every ``ANCHOR_FREQUENCIES``-th frequency, and the first of each batch), else as the
previous frequency's value times a step factor held per sample (made with the batch's first
anchor) — in place of the lens formula's pass. On the light-cone-transform release's 64 × 64
capture (43 frequencies, 106 planes a batch, PoCL's CPU device) it writes the kernel frames in
about a third of the direct pass's time.
"""

from __future__ import annotations

import numpy as np

from ...physics.geometry import PlaneGeometry
from ...physics.lenses import Lens
from ...physics.pulse_sum import fly_step, is_anchor
from .fft import PASS_LIBRARIES
from .sources import c_float, header


def stepped_fly(lens: Lens, storage_mode: str, fft: str, pulse_sum: str,
                kernel_values: np.ndarray) -> float | None:
    """The step Δk (1/m) a propagation's ``fly`` kernels are stepped by on the device, or None
    where they are evaluated directly: stepped for a spectral pulse sum with ``fly`` storage and
    an FFT library run between our passes (VkFFT, scipy: :data:`.fft.PASS_LIBRARIES`; reikna
    fuses the lens formula into its FFT, with no pass of its own to replace) on the lenses and
    bands :func:`zpnlos_cl.physics.pulse_sum.fly_step` allows."""
    if storage_mode != "fly" or fft not in PASS_LIBRARIES or pulse_sum != "spectral":
        return None
    return fly_step(lens.name, kernel_values)


class FlyStepper:
    """The stepped kernels of one propagation: ``frames`` kernel frames (a batch's forward FFT
    frames) of ``planes`` planes at depths ``zs`` (device float32, m), kernel frequencies
    ``inv_lam`` (1/m) stepped by ``step`` (1/m). Holds two frame batches: the values carried
    from frequency to frequency and their step factors."""

    def __init__(self, device, allocator, lens: Lens, geometry: PlaneGeometry, zs, planes: int,
                 frames: int, inv_lam: np.ndarray, step: float):
        (wy0, wx0), (wy, wx) = geometry.bank_window(lens)
        fy, fx = geometry.fft_shape
        defines: dict[str, int | str] = dict(
            FY=fy, FX=fx, KY=geometry.kernel_shape[0], KX=geometry.kernel_shape[1],
            CY=geometry.centre[0], CX=geometry.centre[1], WY0=wy0, WY=wy, WX0=wx0, WX=wx,
            SY=c_float(geometry.spacing[0]), SX=c_float(geometry.spacing[1]), LENS=lens.id)
        self.program = device.program("lens_values", "lens_step", header=header(**defines))
        self.zs, self.planes, self.step = zs, planes, float(step)
        self.inv_lam = np.asarray(inv_lam, np.float64)
        self.size = frames * fy * fx
        self.state = allocator.empty((frames, fy, fx), np.complex64)
        self.factors = allocator.empty((frames, fy, fx), np.complex64)
        self.last: tuple[int, int] | None = None  # (p0, frequency) the state holds
        self.factors_p0: int | None = None  # the batch the step factors are of

    def __call__(self, output, p0: int, f_index: int) -> None:
        """The kernel frames of the batch from plane p0 at kernel frequency ``f_index`` into
        ``output``: stepped from the frequency before when the state holds it, else direct."""
        follows = self.last == (p0, f_index - 1)
        if not follows or is_anchor(f_index):  # the step factors once per batch of planes
            self.program.lens_anchor(self.size, output=output, state=self.state,
                                     step=self.factors, zs=self.zs, p0=p0, planes=self.planes,
                                     n=self.size, inv_lam=self.inv_lam[f_index],
                                     step_inv_lam=self.step,
                                     with_step=int(self.factors_p0 != p0))
            self.factors_p0 = p0
        else:
            self.program.lens_step(self.size, output=output, state=self.state,
                                   step=self.factors, n=self.size)
        self.last = (p0, f_index)
