"""Where a lens fails: plain-words warnings for a lens, a wavelength and a geometry.

``lens_warnings`` is a pure function: given the lens, the wavelength, the wall's sampling and the
depth planes it returns the sentences that describe the failures the benchmark measured for that
combination (an empty list where none applies). ``reconstruct`` emits each distinct sentence once
as a :class:`~zpnlos_cl.errors.ZpnlosWarning`.

Every threshold below comes from the "where methods fail" sweeps of ``bench/run.py``: point
reflectors and a 0.35 m letter R on a 2 m wall of 128² (and 256²) points, λ = 2Δ … 8Δ, planes
from 0.05 m to 1.5 m, photon budgets 10⁶ … 10³ (``bench/results/*/summary.md`` has the tables and
charts). Two measures of failure: a point reflector's brightest artifact (farther than 5λ from it)
over its peak, and the correlation of the letter's focus plane with its ground-truth silhouette.

* **Harmonic aliasing of quantised lenses** (bZP, FZP, b-bit phase zone plates). A lens quantised
  to 2^b phase levels is the ideal lens exp(iπM) plus spurious harmonics exp(i n π M),
  n = 1 + k·2^b (k ≠ 0), of amplitude 1/|n| (bZP and FZP: n = ±3, ±5, …). Harmonic n has the local
  spatial frequency n·sinθ/λ at a wall point seen from the voxel at angle θ, so it aliases on the
  wall grid where n·sinθ > λ/(2Δ): beyond the offset r_n = z·tanθ_n, sinθ_n = λ/(2nΔ), which
  shrinks with the depth z and as λ → 2Δ. Once r_n is below a fraction ρ of the wall's half-width
  h the aliased harmonic covers nearly all of the wall and the plane fills with streaks. Measured
  at λ = 4Δ (128²): bZP's letter correlation falls from 0.88 of RSD's (its usual deficit) to
  0.70–0.78 for z ≤ 0.3 m and its point artifact doubles (0.04 → 0.07–0.24); the 2-bit PZP holds
  0.99 of RSD's down to 0.2 m and drops to 0.89 at 0.15 m, 0.80 at 0.1 m; the 3-bit PZP to 0.85 at
  0.1 m; the 4-bit PZP to 0.78 at 0.05 m only. ρ (``HARMONIC_LIMITS``) puts the warning's edge
  between the last good and the first bad depth: z < 0.34 m (bZP, FZP, 1-bit), 0.17 m (2-bit),
  0.13 m (3-bit), 0.07 m (4-bit) on a 2 m wall at 4Δ. The same ρ moves the edge out as λ → 2Δ
  (bZP: 0.85 m at 2Δ), where the point at 0.3 m measured 2.7× (bZP) and 2.2× (2-bit) the artifact
  of its far-plane value, while RSD, sZP and trimmed RSD stay clean down to 2Δ (no warning).
* **Coarser propagation lattices** (``sampling``, :mod:`zpnlos_cl.physics.sampling`). On a lattice
  of spacing s the same rule holds with s for Δ: harmonic n aliases where n·sinθ > λ/(2s), so a
  lattice twice as coarse moves every edge above out (λ/(2nΔ) halves). The fundamental itself
  aliases nowhere while s ≤ λ/2 (RSD, sZP, trimmed RSD: their limit is the field's). A
  quantised lens is alias-free on s ≤ λ/(2 n sinθ_max) (:func:`alias_free_spacing`, sinθ_max
  the largest between a wall sample and a voxel); ``sampling="auto"`` never goes past it, and
  the warnings below are computed with the propagation spacing, so a coarser lattice given by
  hand is warned about where it makes the harmonics alias.
* **Real lenses under a pulse** (bZP, sZP, FZP). A real lens is the ideal lens plus its complex
  conjugate, e^{−iπM}, of the same amplitude (bZP: (2/π)(e^{iπM} + e^{−iπM}) + odd harmonics); a
  phase zone plate of b ≥ 2 bits has no conjugate order (its orders are 1 + k·2^b), nor has RSD.
  With the plane carrier e^{ikz} (πM = k(R − z)) the conjugate order propagates the path 2z − R
  instead of R, so a pulse's time gating puts an object's light at distance d into the voxels
  where 2z − √(ρ² + z²) = d: a bowl rising from the object. ``bench/twin_order`` measured it on the
  eight light-cone-transform captures against RSD on the same voxels: bZP's maximum projections
  correlated 0.73–0.92 with RSD's and sZP's 0.54–0.87, with ghosts of 0.50–0.87 (bZP) of the peak
  where RSD's projection is under 0.2, the 2-bit PZP 0.88–0.99 and at most 0.39
  (``bench/results/2026-12-25-twin-order``); two point reflectors leave almost none (NCC 0.98).
  With one frequency there is no gating and the order is the paper's defocused background.
* **FZP everywhere.** FZP = (1 + bZP)/2: its constant half adds the sum of the field over the
  whole wall, one complex number, to every voxel of every plane. Its letter images correlated
  with the ground truth between −0.58 and +0.27 in every sweep; bZP has the same memory.
* **Trimmed RSD windows too small to focus.** A centred K × K window reaches ±a = ±(K − 1)Δ/2 of
  the wall, so a plane at depth z is imaged through a half-angle atan(a/z) only. Measured at
  z = 0.5, 1 and 1.5 m (the curves against a/z coincide): the letter's correlation falls below
  bZP's once a/z < 0.4 (``TRIMMED_APERTURE``) and to 0.84 of RSD's at a/z ≈ 0.35, 0.77 at 0.23.
* **Photon noise.** Below about N²/1400 expected signal photons per wall point on an N × N wall
  (``PHOTONS_PER_POINT_PER_N2`` × N²: 3 per point at 64², 12 at 128², 46 at 256²) every lens,
  RSD included, lost more than a tenth of the letter correlation it has without noise (RSD:
  −4 % at 7.3 and −12 % at 2.4 photons per point on 64², −5 % at 18 and −17 % at 6.1 on 128²,
  −22 % at 15 on 256²). The budget a fixed loss needs grows as N² per point (N⁴ in all), an
  empirical fit over these three walls. No lens's fault, but reconstruct() knows the budget of
  rendered captures (``scene_info["noise"]``).

What the sweeps showed does *not* fail, so no warning is given: RSD, trimmed RSD and sZP at every
λ down to the 2Δ limit (``reconstruct`` refuses shorter wavelengths); wide lateral offsets (every
lens, RSD included, loses the same as an object leaves the wall's footprint: the aperture, not the
lens); the paper's setting (λ = 4Δ, planes 0.5–1.5 m on a 2 m wall) for every lens but FZP and
trimmed windows narrower than 0.4 × 1.5 m (the paper's own K = 127 at 256² among them).
"""

from __future__ import annotations

import math

import numpy as np

from .lenses import Lens

# Clean-radius fraction ρ per quantised lens (bZP, FZP, or the phase zone plate's bits): warn for
# the planes where its first spurious harmonic is sampled without aliasing only within r_n < ρ·h
# of the voxel (h: the wall's half-width); see the module docstring for the measurements.
HARMONIC_LIMITS = {"bzp": 0.3, "fzp": 0.3, 1: 0.3, 2: 0.15, 3: 0.04, 4: 0.01}

# Trimmed RSD: warn for planes deeper than a / TRIMMED_APERTURE (a: the window's reach).
TRIMMED_APERTURE = 0.4

# Photon budget: warn below PHOTONS_PER_POINT_PER_N2 × N² expected photons per wall point.
PHOTONS_PER_POINT_PER_N2 = 1.0 / 1400


def first_harmonic(lens: Lens) -> int | None:
    """The order |n| of the lowest spurious harmonic that can alias, or None for unquantised lenses.

    bZP and FZP: 3 (the ±3 harmonics of the square wave). A b-bit phase zone plate: the harmonics
    n = 1 + k·2^b; the lowest besides the twin −1 of b = 1 is 3 for b ≤ 2, else 2^b − 1.
    """
    if lens.name in ("bzp", "fzp"):
        return 3
    if lens.name == "pzp":
        return max(3, (1 << lens.code_bits) - 1)
    return None


def alias_radius(order: int, wavelength: float, spacing: float, depth: float) -> float:
    """Lateral offset r_n (m) beyond which harmonic ``order`` of a lens aliases on a wall sampled
    every ``spacing`` metres, for the plane at ``depth``: n·sinθ > λ/(2Δ) with tanθ = r/z.
    ``inf`` where it never aliases (λ/(2nΔ) >= 1)."""
    s = wavelength / (2.0 * order * spacing)
    if s >= 1.0:
        return math.inf
    return depth * s / math.sqrt(1.0 - s * s)


def alias_free_spacing(lens: Lens, wavelength: float, sine: float) -> float | None:
    """The coarsest wall spacing (m) on which the first spurious harmonic n of a quantised
    ``lens`` does not alias anywhere the reconstruction looks: n·sinθ_max ≤ λ/(2s), i.e.
    s = λ / (2 n sinθ_max) for the shortest wavelength λ (m) and the largest sinθ between a wall
    sample and a voxel. None for unquantised lenses (their limit is the field's, λ/2). A
    propagation lattice coarser than this (``zpnlos_cl.physics.sampling``) makes the harmonic alias
    on part of the wall; :func:`lens_warnings` with that spacing says where."""
    order = first_harmonic(lens)
    if order is None:
        return None
    return math.inf if sine <= 0 else wavelength / (2.0 * order * float(sine))


def aliased_fraction(radius: float, half_width: float) -> float:
    """Fraction of a square wall of half-width ``half_width`` lying farther than ``radius`` from
    its centre (the part of the wall where a harmonic aliases, seen from the central voxel)."""
    r, h = float(radius), float(half_width)
    if r <= 0:
        return 1.0
    if r >= h * math.sqrt(2.0):
        return 0.0
    inside = math.pi * r * r
    if r > h:
        inside -= 4.0 * (r * r * math.acos(h / r) - h * math.sqrt(r * r - h * h))
    return 1.0 - inside / (4.0 * h * h)


def harmonic_limit(lens: Lens) -> float | None:
    """The measured clean-radius fraction ρ of a quantised lens (None: no failure measured)."""
    if lens.name in ("bzp", "fzp"):
        return HARMONIC_LIMITS[lens.name]
    if lens.name == "pzp":
        return HARMONIC_LIMITS.get(lens.code_bits)
    return None


def harmonic_depth(lens: Lens, wavelength: float, spacing: float, half_width: float) -> float:
    """Depth (m) nearer than which ``lens`` is warned about for harmonic aliasing (0: never)."""
    order, rho = first_harmonic(lens), harmonic_limit(lens)
    if order is None or rho is None:
        return 0.0
    s = wavelength / (2.0 * order * spacing)
    if s >= 1.0:
        return 0.0
    return rho * half_width * math.sqrt(1.0 - s * s) / s


def _ordinal(n: int) -> str:
    return f"{n}{'th' if 10 <= n % 100 <= 20 else {1: 'st', 2: 'nd', 3: 'rd'}.get(n % 10, 'th')}"


def lens_warnings(lens: Lens, wavelength: float, spacing, wall_shape, depths,
                  photons: float | None = None, name: str = "λ",
                  sensors: tuple[int, int] | None = None, pulse: bool = False) -> list[str]:
    """Plain-words warnings for reconstructing with ``lens`` at ``wavelength`` (m) on a wall of
    ``wall_shape`` = (Ny, Nx) points spaced ``spacing`` = (Δy, Δx) (or one Δ) metres, on the planes
    at ``depths`` (m); ``photons``: the capture's expected signal photons, if known, spread over
    its ``sensors`` = (Ny, Nx) wall points (default ``wall_shape``: the photon budget is the
    measurement's, whatever lattice it is propagated on); ``name``: what the sentences call the
    lens's wavelength (``λ/2`` for a confocal capture); ``pulse``: a virtual pulse (several
    frequencies summed with time gating) rather than one frequency.

    Returns the distinct sentences (possibly none), in a fixed order. Pure: no device, no capture.
    """
    spacing = np.broadcast_to(np.asarray(spacing, dtype=np.float64), (2,))
    ny, nx = (int(v) for v in np.broadcast_to(np.asarray(wall_shape), (2,)))
    depths = np.asarray(depths, dtype=np.float64).reshape(-1)
    if len(depths) == 0:
        return []
    delta = float(spacing.max())  # the coarser axis aliases first
    half = 0.5 * min(ny * spacing[0], nx * spacing[1])
    z_near, z_far = float(depths.min()), float(depths.max())
    lam_d = wavelength / delta
    out = []
    if lens.name == "fzp":
        out.append(
            "FZP: its 0/1 rings are bZP plus a constant half, which adds the sum of the field over "
            "the whole wall (one number) to every voxel of every plane; in the benchmark FZP "
            "images correlated negatively with the hidden scene. Use lens 'bzp': the same rings "
            "and the same memory, without the constant.")
    if pulse and has_conjugate_order(lens) and len(depths) > 1:
        out.append(
            f"{lens.label}: a real lens holds its conjugate order (the twin image, as strong as "
            "its focus), and a pulse's time gating puts that order's light on a bowl rising from "
            "each bright object (the depth z where 2z − √(ρ² + z²) is the object's distance, ρ "
            "the lateral offset from it): on the light-cone-transform release's measured "
            "captures the benchmark found ghosts of half the peak or more where RSD sees "
            "nothing. Lens 'pzp' (bits ≥ 2) and RSD have no conjugate order; with one "
            "frequency (cycles 0) it is a defocused haze instead.")
    limit_z = harmonic_depth(lens, wavelength, delta, half)
    if z_near < limit_z:
        order = first_harmonic(lens)
        assert order is not None  # limit_z > 0: a quantised lens, which has a first harmonic
        radius = alias_radius(order, wavelength, delta, z_near)
        out.append(
            f"{lens.label}: its {_ordinal(order)} harmonic (amplitude 1/{order}) aliases on the "
            f"wall grid wherever {order}·sinθ > {name}/(2Δ) ({name} = {lam_d:.3g}Δ): beyond "
            f"{radius:.3g} m "
            f"of offset at the nearest plane z = {z_near:.3g} m, i.e. on "
            f"{aliased_fraction(radius, half):.0%} of the wall. Planes nearer than {limit_z:.3g} m "
            "fill with streak artifacts (measured by the benchmark); use more phase bits "
            "(lens 'pzp', bits=4), RSD, or a longer wavelength there.")
    if lens.name == "trimmed":
        kernel = (2 * ny - 1, 2 * nx - 1)
        wy, wx = lens.window_for(kernel)
        reach = 0.5 * min((wy - 1) * spacing[0], (wx - 1) * spacing[1])
        onset = reach / TRIMMED_APERTURE
        if (wy, wx) != kernel and reach < half and z_far > onset:
            out.append(
                f"trimmed RSD: its {wy}×{wx} window reaches only ±{reach:.3g} m of the wall, "
                f"less than {TRIMMED_APERTURE:g} × the depth of the planes beyond {onset:.3g} m "
                f"(up to {z_far:.3g} m), so it cannot focus them as RSD does: their half-angle "
                f"of view is under {math.degrees(math.atan(TRIMMED_APERTURE)):.0f}° (at "
                f"{z_far:.3g} m, {math.degrees(math.atan(reach / z_far)):.0f}°) and the "
                "benchmark measured them blurrier than bZP of the same memory. Use a larger "
                "window, a phase zone plate, or storage 'fly' (no bank at all).")
    if photons is not None and np.isfinite(photons) and photons > 0:
        sy, sx = (ny, nx) if sensors is None else (int(v) for v in sensors)
        per_point = float(photons) / (sy * sx)
        needed = PHOTONS_PER_POINT_PER_N2 * sy * sx
        if per_point < needed:
            out.append(
                f"photon noise: the capture has about {per_point:.2g} expected signal photons per "
                f"wall point, fewer than the {needed:.2g} (N²/1400 on an N × N wall) below which "
                "the benchmark measured every lens, RSD included, losing more than a tenth of its "
                "correlation with the hidden scene. Collect more photons or use a coarser wall "
                "grid.")
    return out


def has_conjugate_order(lens: Lens) -> bool:
    """Whether ``lens`` holds the conjugate e^{−iπM} of the ideal lens at the ideal's
    amplitude: every real lens (bZP, sZP, FZP) and the 1-bit PZP (bZP's rings), not RSD,
    trimmed RSD or a phase zone plate of 2 bits or more."""
    return not lens.is_complex or (lens.name == "pzp" and lens.bits == 1)


def capture_photons(capture) -> float | None:
    """The expected signal photons of a rendered capture (``scene_info["noise"]``), else None."""
    info = getattr(capture, "scene_info", None)
    noise = info.get("noise") if isinstance(info, dict) else None
    value = noise.get("photons") if isinstance(noise, dict) else None
    try:
        return None if value is None else float(value)
    except (TypeError, ValueError):
        return None


def reconstruction_warnings(capture, lens: Lens, frequencies, depths,
                            spacing=None) -> list[str]:
    """:func:`lens_warnings` for a reconstruction of ``capture``: the shortest wavelength of its
    ``frequencies``' kernels (the first to alias; λ/2 for a confocal capture, whose lenses work
    at twice the frequency, so every limit above applies to λ/2), the propagation lattice's
    ``spacing`` (m; default the capture's: a coarser lattice moves the harmonics' aliasing
    nearer), the capture's wall extent and photon budget."""
    wavelength = 1.0 / float(np.max(frequencies.kernel_values))
    name = "λ" if frequencies.path_factor == 1 else f"λ/{frequencies.path_factor:g}"
    spacing = capture.spacing if spacing is None else tuple(spacing)
    extent = (capture.shape[0] * capture.spacing[0], capture.shape[1] * capture.spacing[1])
    shape = tuple(max(1, int(round(e / s))) for e, s in zip(extent, spacing))
    return lens_warnings(lens, wavelength, spacing, shape, depths, capture_photons(capture),
                         name, sensors=capture.shape, pulse=frequencies.is_pulse)
