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
from ...physics.lenses import kernel_reach
from ...physics.pulse_sum import ANCHOR_PLANES, even_step
from .sources import c_float


class AsmSum:
    """The asm pass of one propagation: a program built for its geometry, planes ``zs``
    (device float32, the depths ``depths`` in metres) and kernel frequencies ``inv_lam``
    (cycles per metre)."""

    def __init__(self, device, allocator, geometry: PlaneGeometry, depths: np.ndarray, zs,
                 inv_lam: np.ndarray):
        (fy, fx), (cy, cx), (sy, sx) = geometry.fft_shape, geometry.centre, geometry.spacing
        (ry0, ry1), (rx0, rx1) = kernel_reach(geometry)
        defines = dict(FY=fy, FX=fx, CY=cy, CX=cx, SY=c_float(sy), SX=c_float(sx),
                       REACH_Y0=c_float(ry0), REACH_Y1=c_float(ry1), REACH_X0=c_float(rx0),
                       REACH_X1=c_float(rx1), ANCHOR=ANCHOR_PLANES)
        header = "".join(f"#define {name} {value}\n" for name, value in defines.items())
        self.program = device.program("asm_sum", header=header)
        self.device, self.zs, self.planes = device, zs, len(depths)
        self.frame = fy * fx
        step = even_step(depths)
        self.stepped, self.dz = (0, 0.0) if step is None else (1, step)
        self.inv_lam = allocator.to_device(np.asarray(inv_lam, np.float32))
        self.no_carrier = allocator.to_device(np.ones((1,), np.complex64))

    def __call__(self, out, phat, p0: int, count: int, f0: int, fg: int, n: int = 1,
                 carrier=None, accumulate: bool = False) -> None:
        """Frames 0 … count − 1 of ``out``: planes p0 … p0 + count − 1, the fields held at
        places fg … fg + n − 1 of ``phat`` at frequencies f0 … f0 + n − 1, times ``carrier``
        (F, P) when given (then summed), added to ``out`` when ``accumulate``."""
        self.program.asm_sum(
            self.frame, out=out, phat=phat, inv_lam=self.inv_lam,
            carrier=self.no_carrier if carrier is None else carrier, zs=self.zs, f0=f0, fg=fg,
            n=n, p0=p0, count=count, planes=self.planes, dz=self.dz, stepped=self.stepped,
            use_carrier=int(carrier is not None), accumulate=int(accumulate))
