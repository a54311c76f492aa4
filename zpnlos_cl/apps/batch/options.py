"""A batch's reconstruction options in canonical form and their key.
"""

from __future__ import annotations

import hashlib
import json

from ...errors import OptionError

RECONSTRUCT_OPTIONS = ("lens", "bits", "window", "packed", "storage", "backend", "wavelength_m",
                       "wavelength_delta", "cycles", "frequencies", "depths", "z_min", "z_max",
                       "planes", "z_auto", "x_range", "y_range", "sampling", "laser",
                       "memory_budget", "fft", "pulse_sum")


def batch_options(**options) -> dict:
    """The reconstruction options of a batch, checked and in canonical form (defaults filled in,
    the lens's own defaults included), JSON-ready: the options key is computed from this."""
    from ...backends import check_backend
    from ...budget import parse_size
    from ...physics.lenses import Lens
    from ...physics.phasor_field import check_frequency_mode
    from ...physics.sampling import parse_sampling
    from ...physics.storage import check_storage

    unknown = sorted(set(options) - set(RECONSTRUCT_OPTIONS))
    if unknown:
        raise OptionError(f"unknown reconstruction option(s) {', '.join(unknown)}; the options "
                          f"are {', '.join(RECONSTRUCT_OPTIONS)}")
    lens = options.get("lens", "bzp")
    if isinstance(lens, Lens):
        if any(options.get(k) is not None for k in ("bits", "window", "packed")):
            raise OptionError("give bits, window and packing in the Lens, not beside it")
    else:
        lens = Lens(str(lens).lower(), bits=options.get("bits"), window=options.get("window"),
                    packed=options.get("packed"))
    storage = options.get("storage", "fly")
    backend = options.get("backend", "opencl")
    frequencies = options.get("frequencies", "volume")
    check_storage(storage, lens)
    check_backend(backend)
    check_frequency_mode(frequencies)
    fft = options.get("fft")
    if fft is not None:
        from ...backends.opencl.fft import check_fft

        check_fft(str(fft).lower())
        if backend != "opencl":
            raise OptionError(f"fft '{fft}' applies to the OpenCL backend only; leave fft out")
    pulse_sum = options.get("pulse_sum")
    if pulse_sum is not None:
        from ...physics.pulse_sum import check_pulse_sum

        check_pulse_sum(pulse_sum, bool(options.get("cycles")))
    if options.get("wavelength_m") is not None and options.get("wavelength_delta") is not None:
        raise OptionError("give the wavelength in metres or in units of Δ, not both")

    def number(name, kind=float):
        value = options.get(name)
        if value is None:
            return None
        try:
            return kind(value)
        except (TypeError, ValueError):
            raise OptionError(f"{name} must be a number, got {value!r}") from None

    def value_range(name):
        from ...volume.grid import check_range

        checked = check_range(options.get(name), name)
        return None if checked is None else list(checked)

    planes = number("planes", int)
    if planes is not None and (planes < 1 or planes != options["planes"]):
        raise OptionError(f"planes must be a whole number >= 1, got {options['planes']}")
    depths = options.get("depths")
    if depths is not None:
        depths = [float(z) for z in depths]
    # options added later (fft, z_auto, laser, pulse_sum) are absent at their defaults: earlier
    # keys still match
    extra = ({} if fft is None else {"fft": str(fft).lower()}) | (
        {"z_auto": True} if options.get("z_auto") else {}) | (
        {} if pulse_sum is None else {"pulse_sum": pulse_sum})
    laser = number("laser", int)
    if laser is not None:  # likewise
        if laser < 0 or laser != options["laser"]:
            raise OptionError(f"laser must be a whole number >= 0, got {options['laser']}")
        extra["laser"] = laser
    return {"lens": lens.name, "bits": lens.bits, "window": lens.window, "packed": lens.packed,
            "storage": storage, "backend": backend, "wavelength_m": number("wavelength_m"),
            "wavelength_delta": number("wavelength_delta"), "cycles": number("cycles") or 0.0,
            "frequencies": frequencies, "depths": depths, "z_min": number("z_min"),
            "z_max": number("z_max"), "planes": planes, "x_range": value_range("x_range"),
            "y_range": value_range("y_range"),
            "sampling": parse_sampling(options.get("sampling", "native")),
            "memory_budget": None if options.get("memory_budget") is None
            else parse_size(options["memory_budget"])} | extra


def options_key(options: dict) -> str:
    """Hex SHA-256 of canonical options (:func:`batch_options`), stored in every output."""
    text = json.dumps(options, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()
