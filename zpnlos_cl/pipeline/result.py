"""The result of a reconstruction: the volume, its axes, and how it was made (what was
modelled, timings, memory, the device).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..physics.lenses import Lens
from ..volume.grid import VolumeGrid


@dataclass
class Reconstruction:
    """A reconstructed volume and how it was made.

    Attributes:
        volume: image intensity |Φ|, float32, shape ``(P, Ny, Nx)`` = ``[z, y, x]``.
        x, y, z: voxel centres along each axis, metres.
        lens: the lens used (name, bits, window, packing).
        storage: ``fly``, ``spatial``, ``spectral`` or ``asm``.
        backend: ``opencl`` or ``numpy``.
        device: the device that ran it (``numpy`` for the NumPy path).
        wavelength_m: (central) wavelength λ, metres.
        cycles: virtual-pulse length in periods (0: single frequency).
        frequencies: the frequencies used, cycles per metre.
        frequency_mode: how they were chosen: ``single``, ``volume`` (a pulse's step sized to
            the paths the voxels receive) or ``window`` (the capture's time-DFT bins).
        frequency_step: the pulse's frequency step Δf, cycles per metre (0: single frequency);
            the pulse repeats every 1/Δf metres of path.
        summed_bins: the time bins ``(k0, k1)`` of H that the phasor field summed (k0 … k1 − 1).
        depth_source: where the depth planes came from: ``given`` (depths, or both ends),
            ``window`` (the time window's reach), ``signal`` (the window's reach, the near end
            from the capture's first signal) or ``z_auto``
            (the range of the capture's hidden-scene light).
        timings: seconds of ``compile``, ``generation`` (the bank) and ``setup`` (the rest of
            the set-up) — nonzero only for the first reconstruction of a
            :class:`~zpnlos_cl.pipeline.reconstructor.Reconstructor`, which carries them —,
            ``phasor_field``, ``propagation`` and ``total`` (all of these; they do not overlap).
        bank_bytes: bytes of the kernel bank, measured from its arrays (0 for ``fly``).
        planned_bytes: device bytes (host work bytes for NumPy) planned before allocating.
        allocated_bytes: the most device bytes (host work bytes for NumPy) held at once,
            the FFT library's temporaries included.
        fft_shape: FFT frame per plane.
        batch: planes per FFT batch.
        group: fields (one per laser and frequency) whose spectra were held at once (all,
            unless a budget said fewer).
        fft: the FFT library that ran it (``reikna``, ``vkfft``; ``numpy`` for the NumPy path).
        sampling: how the propagation lattice was chosen (``native``, ``auto``, ``spacing``).
        spacing: ``(Δy, Δx)`` of the propagation lattice and the voxels, metres.
        field_shape: ``(Ny, Nx)`` samples of the propagated field (the capture's wall, or its
            resampling).
        confocal: the capture was confocal (lenses at λ/2).
        lasers: the laser points whose fields were combined, metres ``(L, 3)`` (empty for a
            confocal capture).
        laser: the laser chosen from a multi-laser capture (``laser=K``), else None.
        options: the :class:`~zpnlos_cl.pipeline.options.Options` it was made with.
        choices: what the planner took where an option was left to it, and why:
            ``{"first_bounce" | "cycles" | "storage" | "fft" | "sampling": {"value", "why"}}``
            (``why`` is ``given`` for an option given).
        pulse_sum: where the frequencies were summed: ``per-frequency`` (after one inverse FFT
            each) or ``spectral`` (a confocal pulse: before one inverse FFT per plane).
        inverse_ffts: inverse FFT frames the propagation transformed (its planes', not a
            batch's padding frames).
    """

    volume: np.ndarray
    x: np.ndarray
    y: np.ndarray
    z: np.ndarray
    lens: Lens
    storage: str
    backend: str
    device: str
    wavelength_m: float
    cycles: float
    frequencies: np.ndarray
    frequency_mode: str = "single"
    frequency_step: float = 0.0
    summed_bins: tuple[int, int] = (0, 0)
    depth_source: str = "given"
    timings: dict = field(default_factory=dict)
    bank_bytes: int = 0
    planned_bytes: int = 0
    allocated_bytes: int = 0
    fft_shape: tuple[int, int] = (0, 0)
    batch: int = 0
    group: int = 1
    fft: str = ""
    sampling: str = "native"
    spacing: tuple[float, float] = (0.0, 0.0)
    field_shape: tuple[int, int] = (0, 0)
    confocal: bool = False
    lasers: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    laser: int | None = None
    options: object = None
    choices: dict = field(default_factory=dict)
    pulse_sum: str = "per-frequency"
    inverse_ffts: int = 0

    @property
    def grid(self) -> VolumeGrid:
        """The volume's grid."""
        return VolumeGrid(self.x, self.y, self.z)

    def modelled(self) -> dict:
        """What was modelled: the voxel grid (x, y, z ranges in metres and counts), the
        propagation spacing and how it was chosen, the field's samples, the frequency count,
        the FFT frame and the planes."""
        def extent(axis):
            return [float(axis[0]), float(axis[-1])] if len(axis) else [None, None]

        return {
            "x_range": extent(self.x), "y_range": extent(self.y), "z_range": extent(self.z),
            "voxels": [len(self.z), len(self.y), len(self.x)], "planes": len(self.z),
            "spacing_m": [float(v) for v in self.spacing], "sampling": self.sampling,
            "field_shape": [int(v) for v in self.field_shape],
            "frequencies": len(self.frequencies), "fft_shape": [int(v) for v in self.fft_shape],
            "frequency_mode": self.frequency_mode, "pulse_sum": self.pulse_sum,
            "inverse_ffts_per_plane": self.inverse_ffts / max(1, len(self.z)),
        }

    def modelled_line(self) -> str:
        """:meth:`modelled` on one line, for the command line."""
        m = self.modelled()
        (x0, x1), (y0, y1), (z0, z1) = m["x_range"], m["y_range"], m["z_range"]
        dy, dx = m["spacing_m"]
        spacing = f"{dx * 1e3:.4g} mm" if abs(dx - dy) <= 1e-12 * max(dx, dy) else \
            f"{dx * 1e3:.4g}x{dy * 1e3:.4g} mm"
        return (f"modelled: x {x0:.4g}..{x1:.4g} m ({len(self.x)}), y {y0:.4g}..{y1:.4g} m "
                f"({len(self.y)}), z {z0:.4g}..{z1:.4g} m ({len(self.z)} planes); spacing "
                f"{spacing} ({m['sampling']}, field {m['field_shape'][1]}x{m['field_shape'][0]}); "
                f"{m['frequencies']} frequenc{'y' if m['frequencies'] == 1 else 'ies'}"
                + (f" ({self.frequency_mode}, period {1.0 / self.frequency_step:.3g} m); "
                   if self.frequency_step else "; ")
                + f"FFT frame {m['fft_shape'][1]}x{m['fft_shape'][0]}"
                + (f"; {self.pulse_sum} pulse sum, {m['inverse_ffts_per_plane']:.3g} inverse "
                   f"FFT{'' if m['inverse_ffts_per_plane'] == 1 else 's'} per plane"
                   if self.cycles else "")
                + "".join(f"; {name.replace('_', ' ')} {c['value']} ({c['why']})" for name, c in
                          self.choices.items() if c["why"] != "given"))

    def summary(self) -> dict:
        """Everything but the arrays, as plain JSON-ready values (:meth:`modelled` included)."""
        field = self.field_shape if self.field_shape[0] else (len(self.y), len(self.x))
        return self.modelled() | {
            "lens": self.lens.name, "lens_label": self.lens.label, "bits": self.lens.bits,
            "window": None if self.lens.name != "trimmed" else int(
                self.lens.window_for((2 * field[0] - 1, 2 * field[1] - 1))[0]),
            "packed": self.lens.packed, "storage": self.storage, "backend": self.backend,
            "device": self.device, "wavelength_m": float(self.wavelength_m),
            "cycles": float(self.cycles), "frequencies": len(self.frequencies),
            "frequency_mode": self.frequency_mode,
            "frequency_step_per_m": float(self.frequency_step),
            "pulse_period_m": float(1.0 / self.frequency_step) if self.frequency_step else None,
            "summed_bins": [int(k) for k in self.summed_bins],
            "depth_source": self.depth_source,
            "z_range_m": [float(np.min(self.z)), float(np.max(self.z))],
            "shape": list(self.volume.shape), "timings_s": dict(self.timings),
            "bank_bytes": int(self.bank_bytes), "planned_bytes": int(self.planned_bytes),
            "allocated_bytes": int(self.allocated_bytes),
            "fft_shape": list(self.fft_shape), "batch": int(self.batch),
            "group": int(self.group), "fft": self.fft, "confocal": bool(self.confocal),
            "lasers": int(len(self.lasers)),
            "laser": None if self.laser is None else int(self.laser),
            "options": {} if self.options is None else self.options.changed(),
            "choices": dict(self.choices),
        }
