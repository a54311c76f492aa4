"""A confocal pulse's spectral sum on the device: per batch of planes, Σ_f W(f) e^{2πi (2f) z}
K̂_f(z) P̂_f summed into one batch of frames over every group of field spectra, then one inverse
FFT per plane, the crop and |Φ| (:mod:`zpnlos_cl.physics.pulse_sum` derives it).

Where the sum is formed, by storage: ``asm`` — the transfer functions generated and stepped from
plane to plane in the sum itself (``kernels_cl/asm_sum.cl``, :mod:`.asm`), the field spectra
read once per batch; ``spectral`` — an identity pass over the stored spectra
(``bank_sum.mako``); ``fly`` and ``spatial`` — each frequency's forward FFT ends by adding its
product to the sum (``spectrum_accumulate.mako``), in the frames the per-frequency sum keeps its
kernels' spectra in (VkFFT and scipy transform the kernels in the inverse FFT's frames
meanwhile); with scipy's FFT, a real lens's ``fly`` kernels are made and transformed one
quadrant each, several frequencies a pass (:mod:`.quadrants`). With VkFFT or scipy's FFT, RSD
and trimmed RSD kernels over an evenly spaced band are stepped from frequency to frequency
(:mod:`.fly_step`) instead of evaluated each time: the frequencies run in order within each
batch of planes, so the state carries from one to the next.
"""

from __future__ import annotations

import numpy as np

from ...physics.phasor_field import pulse_carriers


def spectral_batches(propagator, magnitude, out, frames, spectra):
    """Each batch's |Σ_f …| into the volume ``out`` (one inverse FFT per plane, then
    ``magnitude``: :mod:`.magnitude`); yields the batch's plane range when done. ``frames``:
    (the sum's frames, the inverse FFT's output)."""
    p = propagator
    c = p.computations
    total, frame = frames
    carriers = p.allocator.to_device(
        pulse_carriers(p.frequencies, p.grid.z).astype(np.complex64))
    for p0, p1 in p.batches:
        for g, (g0, g1) in enumerate(p.groups):
            phat = spectra.group(g)
            if p.storage == "asm":
                p.asm(total, phat, p0, p.batch, f0=g0, fg=0, n=g1 - g0, carrier=carriers,
                      accumulate=g > 0)
            elif p.storage == "spectral":
                c.bank_sum(output=total, bank=p.bank[0], phat=phat, carrier=carriers, acc=total,
                           p0=np.int32(p0), f0=np.int32(g0), n=np.int32(g1 - g0),
                           accumulate=np.int32(g > 0))
            elif p.quadrants is not None:
                p.quadrants.add_to_sum(total, frame, phat, carriers, p0, (g0, g1),
                                       first=g == 0)
            else:
                for j in range(g0, g1):
                    summed = dict(spectra=total, acc=total, phat=phat, f=np.int32(j - g0),
                                  carrier=carriers, fc=np.int32(j), accumulate=np.int32(j > 0))
                    if p.stepper is not None:  # the kernels stepped from the frequency before
                        p.stepper(c.kernel_frames_of(frame), p0, j)
                        c.forward_written(scratch=frame, p0=np.int32(p0), **summed)
                    else:
                        c.forward(scratch=frame, inverse=0, **summed, **p.kernel_source(j, p0))
        c.inverse(output=frame, input=total, inverse=1)
        p.report.inverse_ffts += p1 - p0
        magnitude(frame, p0, p1, out, p._crop())
        yield p0, p1
