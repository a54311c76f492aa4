"""Where a virtual pulse's frequencies are summed: after one inverse FFT per frequency
(``per-frequency``, the reference), or on the spectra before one inverse FFT per plane
(``spectral``), the ``asm`` transfer function stepped from plane to plane, and the ``fly`` RSD
kernel stepped from frequency to frequency.

The spectral sum (confocal captures)
------------------------------------
A pulse images voxel x_v of plane z as |Σ_f c_f(z) Φ_f(x_v, z)| with Φ_f the field propagated at
frequency f and c_f(z) the factor each frequency is restored with before the sum. Per plane the
propagation is a linear convolution done with FFTs (N + M − 1 ≤ F_y, F_x, see
:mod:`zpnlos_cl.physics.geometry`): Φ_f(·, z) = C[IDFT(K̂_f(z) · P̂_f)], K̂_f(z) the kernel's
spectrum on the frame (the DFT of the sampled kernel, a stored bank, or the ``asm`` transfer
function), P̂_f the padded field's DFT, C the crop to the voxels.

For a **confocal** capture, c_f(z) = W(f) e^{2πi (2f) z}: the weight and the plane carrier of the
kernel at 2f (:func:`zpnlos_cl.physics.phasor_field.pulse_carriers`). It depends on the plane, not
on the voxel. C and the IDFT are linear, so

    Σ_f c_f(z) C[IDFT(K̂_f(z) P̂_f)] = C[IDFT(Σ_f c_f(z) K̂_f(z) P̂_f)],

exactly: the weighted sum of the products moves into the spectral domain, and each plane needs
one inverse FFT whatever the number of frequencies F (``per-frequency``: F per plane). What is
left per frequency is a multiply-add over the frame — for ``asm`` the transfer function is
generated there, for ``spectral`` banks read there; ``fly`` and ``spatial`` still need every
kernel's forward FFT (F per plane, or F/2 for paired real lenses), so they go from 2F (1.5F)
transforms per plane to F + 1 (F/2 + 1). In floating point the two orders round differently:
they agree to float32 precision (tested), not bit for bit.

With **one laser** (or several) the factor is W(f) e^{2πi f (z + |x_l − x_v|)}: the illumination
path's phase e^{2πi f ρ²/(|x_l − x_v| + z)} (ρ the voxel's lateral distance from the laser point)
changes across the plane. A product with a function of x_v is a convolution in the spectral
domain, not a product, so it does not commute with the IDFT: the sum stays after the inverse
FFT, one per plane *and frequency* (and laser). ``auto`` therefore takes the spectral sum for a
confocal pulse and the per-frequency sum for every other capture.

Stepping the ``asm`` transfer function
--------------------------------------
The transfer function of plane z at kernel frequency k = 1/λ is
T(z, q) = A(q) e^{−2πi z r(q)}, with r = |q|² / (s + k), s = √(k² − |q|²) and A(q) the
plane-independent amplitude (i/s over the sample area, times the kernel centre's phase,
:func:`zpnlos_cl.physics.lenses.rsd_transfer`). On planes z_p = z_0 + pΔz (evenly spaced),

    T(z_{p+1}, q) = T(z_p, q) · e^{−2πi Δz r(q)},

so after one sine and cosine for the step and one for the first plane, each further plane costs
one complex multiplication per frame sample and frequency instead of a square root, a division
and a sine and cosine; the band limit (:func:`zpnlos_cl.physics.lenses.rsd_band`) is still
tested per plane, with the same float32 operations as the direct formula. Each multiplication
rounds (about one float32 ulp in magnitude and phase), so the product is re-anchored — evaluated
directly — every :data:`ANCHOR_PLANES` planes: its error stays within a few tens of ulp, the
precision the direct formula's float32 phase already has at these depths. Planes that are not
evenly spaced are evaluated directly, each one (``kernels_cl/asm_sum.cl``).

Stepping the ``fly`` kernel from frequency to frequency
-------------------------------------------------------
The RSD kernel (and the trimmed RSD's, within its window) at kernel frequency k = 1/λ on the
plane at depth z is K_k(x) = e^{iπ M} / R with M = 2 k r² / (R + z) = 2 k (R − z) the zone
number (:mod:`zpnlos_cl.physics.lenses`; the plane carrier e^{2πi k z} is left out): its
amplitude does not depend on k, its phase is 2π k (R − z). On kernel frequencies
k_j = k_0 + jΔk (a pulse's evenly spaced band, :func:`even_step` of them),

    K_{k_{j+1}}(x) = K_{k_j}(x) · e^{iπ M_Δ},  M_Δ = 2 Δk r² / (R + z),

so each further frequency costs one complex multiplication per kernel sample (with the step
factor e^{iπ M_Δ}, held per sample while a batch of planes goes over its frequencies) instead of
a square root, two divisions and a sine and cosine. The propagation's loops go over the
frequencies in order within each batch of planes (:mod:`zpnlos_cl.backends.opencl.spectral_sum`),
so a state frame per kernel frame carries the value from one frequency to the next. Each
multiplication rounds, so the value is re-anchored — evaluated directly — at every
:data:`ANCHOR_FREQUENCIES`-th frequency and at the first of each batch (the step factor is made
there, once per batch: it does not depend on the frequency): the
error stays within the float32 precision the direct phase already has (tested against the
direct float32 and the float64 kernel, :func:`stepped_rsd_kernels`). Quantised lenses (FZP,
bZP, PZP) take their codes from a float32 zone number the NumPy reference forms operation for
operation; a stepped phase would flip codes near ring boundaries, so they are evaluated
directly, as is SZP (cos πM is no phase factor) and every band that is not evenly spaced.
"""

from __future__ import annotations

import numpy as np

from ..errors import OptionError

PULSE_SUMS = ("auto", "per-frequency")  # what a user may ask for
SUM_MODES = ("spectral", "per-frequency")  # what runs
ANCHOR_PLANES = 32  # planes between direct evaluations of a stepped asm transfer function
ANCHOR_FREQUENCIES = 8  # frequencies between direct evaluations of a stepped fly kernel
STEPPED_LENSES = ("rsd", "trimmed")  # lenses whose fly kernel is a phase factor times 1/R
EVEN_TOLERANCE = 1e-6  # relative spread of the plane steps that still counts as even


def check_pulse_sum(mode: str | None, is_pulse: bool) -> None:
    """Raise OptionError unless ``mode`` is None (not given) or one of PULSE_SUMS given for a
    pulse (a single frequency has nothing to sum)."""
    if mode is None:
        return
    if mode not in PULSE_SUMS:
        raise OptionError(f"unknown pulse sum '{mode}'; choose 'auto' (the spectral sum where "
                          "it is exact, default) or 'per-frequency'")
    if not is_pulse:
        raise OptionError("the pulse sum applies to a virtual pulse only; give --cycles, or "
                          "leave --pulse-sum out for a single frequency")


def resolve_pulse_sum(mode: str | None, is_pulse: bool, confocal: bool) -> str:
    """What runs for the requested ``mode``: ``spectral`` for a confocal pulse under ``auto``
    (exact there, module notes), else ``per-frequency`` (a single frequency: the default has
    nothing to sum; anything else is refused, :func:`check_pulse_sum`)."""
    if mode not in (None, "auto"):
        check_pulse_sum(mode, is_pulse)
    if (mode or "auto") == "auto" and is_pulse and confocal:
        return "spectral"
    return "per-frequency"


def check_sum_mode(mode: str, is_pulse: bool, confocal: bool) -> None:
    """Raise OptionError unless ``mode`` (what runs: SUM_MODES) is exact for the capture: the
    spectral sum only for a confocal pulse."""
    if mode not in SUM_MODES:
        raise OptionError(f"unknown sum mode '{mode}'; one of {', '.join(SUM_MODES)}")
    if mode == "spectral" and not (is_pulse and confocal):
        raise OptionError("the spectral pulse sum is exact for a confocal pulse only (a laser "
                          "point's illumination phase varies over each plane); use "
                          "'per-frequency'")


def inverse_ffts_per_plane(mode: str, fields: int) -> int:
    """Inverse FFTs per plane of a sum ``mode`` over ``fields`` fields (laser × frequency)."""
    return 1 if mode == "spectral" else int(fields)


def even_step(depths: np.ndarray) -> float | None:
    """The step Δz (m) of evenly spaced ``depths`` (within EVEN_TOLERANCE of the mean step, or a
    single plane: 0), else None: the planes an ``asm`` transfer function may be stepped over."""
    z = np.asarray(depths, dtype=np.float64)
    if len(z) < 2:
        return 0.0
    steps = np.diff(z)
    mean = float(steps.mean())
    if mean == 0 or np.abs(steps - mean).max() > EVEN_TOLERANCE * abs(mean):
        return None
    return mean


def fly_step(lens_name: str, kernel_values: np.ndarray) -> float | None:
    """The kernel-frequency step Δk (1/m) a ``fly`` kernel of lens ``lens_name`` is stepped by
    from frequency to frequency (module notes): the even step of ``kernel_values`` for a lens of
    STEPPED_LENSES over more than one frequency, else None (evaluated directly)."""
    values = np.asarray(kernel_values, dtype=np.float64)
    if lens_name not in STEPPED_LENSES or len(values) < 2:
        return None
    return even_step(values)


def is_anchor(index: int) -> bool:
    """Whether the ``index``-th frequency of a batch's pass (from 0) is evaluated directly."""
    return index % ANCHOR_FREQUENCIES == 0


def zone_float32(dy: np.ndarray, dx: np.ndarray, z: float,
                 inv_lam: float) -> tuple[np.ndarray, np.ndarray]:
    """The zone number M = 2 k r² / (R + z) at kernel frequency k = ``inv_lam`` (1/m) and the
    distance R (m), float32, operation for operation as ``kernels_cl/lens_values.cl``, at offsets
    (dy, dx) m on the plane at depth z (m)."""
    dy, dx = np.float32(dy), np.float32(dx)
    z32, k = np.float32(z), np.float32(inv_lam)
    r2 = dx * dx + dy * dy
    distance = np.sqrt(r2 + z32 * z32)
    zone = np.float32(2.0) * r2 * k / np.maximum(distance + z32, np.finfo(np.float32).tiny)
    return zone, distance


def phase_float32(zone: np.ndarray) -> np.ndarray:
    """e^{iπ M} of float32 zone numbers, complex64 (the device's cospi and sinpi)."""
    return np.exp(1j * np.pi * zone.astype(np.float64)).astype(np.complex64)


def rsd_kernel_float32(dy: np.ndarray, dx: np.ndarray, z: float, inv_lam: float) -> np.ndarray:
    """The RSD kernel e^{iπ M} / R at offsets (dy, dx) m on the plane at depth z (m), at kernel
    frequency ``inv_lam`` (1/m), complex64, as the device forms it directly."""
    zone, distance = zone_float32(dy, dx, z, inv_lam)
    return phase_float32(zone) / np.maximum(distance, np.finfo(np.float32).tiny)


def step_factor_float32(dy: np.ndarray, dx: np.ndarray, z: float, step: float) -> np.ndarray:
    """The step factor e^{iπ M_Δ}, M_Δ = 2 Δk r² / (R + z), complex64, as the device forms it
    (``step``: Δk, 1/m)."""
    return phase_float32(zone_float32(dy, dx, z, step)[0])


def stepped_rsd_kernels(dy: np.ndarray, dx: np.ndarray, z: float,
                        kernel_values: np.ndarray) -> np.ndarray:
    """The RSD kernels of every kernel frequency of an evenly spaced band (``kernel_values``,
    1/m) as the device steps them (module notes), complex64 ``(F,) + offsets' shape``: direct at
    the anchors (:func:`is_anchor`), else the previous frequency's value times the step factor
    (:func:`step_factor_float32`), each product rounded to complex64."""
    values = np.asarray(kernel_values, dtype=np.float64)
    step = even_step(values) if len(values) > 1 else 0.0
    if step is None:
        raise ValueError("a stepped kernel needs evenly spaced kernel frequencies")
    factor = step_factor_float32(dy, dx, z, step)
    out = np.empty((len(values),) + np.shape(factor), np.complex64)
    for j, k in enumerate(values):
        out[j] = rsd_kernel_float32(dy, dx, z, k) if is_anchor(j) else out[j - 1] * factor
    return out
