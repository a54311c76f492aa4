"""The ``asm`` storage on the device: the RSD transfer function of a batch of planes times the
field spectra, written into the inverse FFT's input frames by ``kernels_cl/asm_sum.cl``, for one
field (the per-frequency sum) or summed over a group of a confocal pulse's frequencies with their
carriers (the spectral sum). On evenly spaced planes it is stepped from plane to plane by one
complex multiplication, re-anchored every ``ANCHOR_PLANES`` planes
(:mod:`zpnlos_cl.physics.pulse_sum` derives both).
"""

from __future__ import annotations

import numpy as np

from ...physics.geometry import PlaneGeometry
from ...physics.lenses import frame_frequencies, kernel_reach
from ...physics.pulse_sum import ANCHOR_PLANES, even_step
from .sources import c_float


class AsmSum:
    """The asm pass of one propagation: a program built for its geometry, planes ``zs``
    (device float32, the depths ``depths`` in metres) and kernel frequencies ``inv_lam``
    (cycles per metre)."""

    def __init__(self, device, allocator, geometry: PlaneGeometry, depths: np.ndarray, zs,
                 inv_lam: np.ndarray):
        (fy, fx) = geometry.fft_shape
        (ry0, ry1), (rx0, rx1) = kernel_reach(geometry)
        defines = dict(FY=fy, FX=fx, REACH_Y0=c_float(ry0), REACH_Y1=c_float(ry1),
                       REACH_X0=c_float(rx0), REACH_X1=c_float(rx1), ANCHOR=ANCHOR_PLANES)
        header = "".join(f"#define {name} {value}\n" for name, value in defines.items())
        self.program = device.program("asm_sum", header=header)
        self.device, self.zs, self.planes = device, zs, len(depths)
        self.frame = fy * fx
        step = even_step(depths)
        self.stepped, self.dz = (0, 0.0) if step is None else (1, step)
        self.inv_lam = allocator.to_device(np.asarray(inv_lam, np.float32))
        self.no_carrier = allocator.to_device(np.ones((1,), np.complex64))
        frame, centre = frame_tables(geometry)
        self.frame_q, self.centre = allocator.to_device(frame), allocator.to_device(centre)

    def __call__(self, out, phat, p0: int, count: int, f0: int, fg: int, n: int = 1,
                 carrier=None, accumulate: bool = False) -> None:
        """Frames 0 … count − 1 of ``out``: planes p0 … p0 + count − 1, the fields held at
        places fg … fg + n − 1 of ``phat`` at frequencies f0 … f0 + n − 1, times ``carrier``
        (F, P) when given (then summed), added to ``out`` when ``accumulate``."""
        self.program.asm_sum(
            self.frame, out=out, phat=phat, frame=self.frame_q, centre=self.centre,
            inv_lam=self.inv_lam,
            carrier=self.no_carrier if carrier is None else carrier, zs=self.zs, f0=f0, fg=fg,
            n=n, p0=p0, count=count, planes=self.planes, dz=self.dz, stepped=self.stepped,
            use_carrier=int(carrier is not None), accumulate=int(accumulate))


def frame_tables(geometry: PlaneGeometry) -> tuple[np.ndarray, np.ndarray]:
    """What the transfer function of every plane and frequency shares, per frame sample:
    (qx, qy, |q|², 0) in cycles per metre, formed in float32 as
    :func:`zpnlos_cl.physics.lenses.rsd_band` forms them, and the amplitude's plane-independent
    factor (i / (Δy Δx)) exp(−2πi (my cy / Fy + mx cx / Fx)) (the kernel centre's place in the
    frame), in double precision, complex64; both ``(Fy · Fx,)``."""
    (fy, fx), (cy, cx), (sy, sx) = geometry.fft_shape, geometry.centre, geometry.spacing
    qy, qx = np.meshgrid(frame_frequencies(fy, sy), frame_frequencies(fx, sx), indexing="ij")
    frame = np.zeros((fy, fx, 4), np.float32)
    frame[..., 0], frame[..., 1], frame[..., 2] = qx, qy, qx * qx + qy * qy
    my, mx = np.meshgrid(np.arange(fy), np.arange(fx), indexing="ij")
    turns = np.mod(my * cy, fy) / fy + np.mod(mx * cx, fx) / fx
    centre = 1j / (sy * sx) * np.exp(-2j * np.pi * turns)
    return frame.reshape(-1, 4), centre.astype(np.complex64).reshape(-1)
