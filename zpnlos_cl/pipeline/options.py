"""Every reconstruction option in one frozen object, checked once where it is built.

:class:`Options` is built from keyword arguments (``Options.build(lens="pzp", bits=2)``, what
:func:`~zpnlos_cl.reconstruct` and :class:`~zpnlos_cl.Reconstructor` take), from the command line
(:func:`add_arguments` generates the flags of ``zpnlos reconstruct``, ``plan``, ``batch`` and
``watch`` from the fields, so they cannot drift; :meth:`Options.from_args`) and from a batch row
or stored JSON (:meth:`Options.from_dict`). Its values are canonical: lens names lower case,
lengths float metres, ranges ``(A, B)`` tuples, ``sampling`` ``native``/``auto``/a spacing,
``memory_budget`` bytes. Nothing downstream checks an option again.

:meth:`Options.key` is the key a batch stores with each output to know it need not be redone: the
SHA-256 of the options that differ from their defaults (a lens's own defaults included: ``pzp``
with ``bits=2`` is ``pzp``) and of :data:`DEFAULTS_REVISION`, so an option added later, with its
default, leaves every earlier key as it was, and a default that comes to mean another
reconstruction (revision 2: ``cycles`` unset became a 4-period pulse wherever the volume has
more than one plane, ``first_bounce`` a gate) makes every output of the old defaults be redone.

Adding an option: a field here (default, check, flag and help in its metadata), the code that
uses it, and its line in the docs. What is not an option of the result — the device, where the
volume goes, a progress callback — is an argument of the call instead.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass, field
from typing import Any

from ..backends import BACKENDS
from ..budget import parse_size
from ..units import path_length
from ..errors import OptionError
from ..physics.lenses import LENS_NAMES, Lens
from ..physics.phasor_field import FREQUENCY_MODES
from ..physics.pulse_sum import PULSE_SUMS, check_pulse_sum
from ..physics.sampling import parse_sampling
from ..physics.storage import STORAGES, check_storage
from ..volume.grid import check_range

BACKEND_NAMES = BACKENDS  # the backends' one list
# Bumped whenever what an unset option does changes (a new default value, or a default whose
# meaning changes): the batch outputs made under other defaults are then not taken as done.
# 1: the paper's single frequency, every bin kept; 2: the pulse and first-bounce defaults.
DEFAULTS_REVISION = 2
# zpnlos_cl.backends.opencl.fft.FFT_LIBRARIES (tested equal)
FFT_NAMES = ("reikna", "vkfft", "scipy")


def option(default=None, *, help: str, flag: str | None = "", check=None, **argparse_kwargs):
    """A field of :class:`Options`: its default, the function that checks and canonicalises a
    given value (``check(value, name)``; None values skip it), and its command-line flag
    (``""``: ``--name-with-dashes``; None: no flag) with argparse's keywords."""
    return field(default=default, metadata=dict(help=help, flag=flag, check=check,
                                                argparse=argparse_kwargs))


# --- checks of single values (value, option name) -> canonical value ------------------------------

def choice(names, label: str | None = None, says: str | None = None):
    """One of ``names`` (case-insensitive), refused as "unknown ``label`` 'value'; ``says``"
    (default: choose one of the names)."""
    def check(value, name):
        text = str(value).strip().lower()
        if text not in names:
            hint = says or f"choose one of {', '.join(names)}"
            raise OptionError(f"unknown {label or name.replace('_', ' ')} '{value}'; {hint}")
        return text
    return check


def number(kind=float, low=None, strict=False, says: str | None = None):
    """A finite number (``kind``), above ``low`` (``strict``) or at least it; ``says`` is the
    refusal's sentence (``{value}`` is the value given)."""
    def check(value, name):
        try:
            return checked(value, name)
        except OptionError:
            if says is None:
                raise
            raise OptionError(says.format(value=repr(value))) from None

    def checked(value, name):
        if isinstance(value, bool):
            raise OptionError(f"{name} must be a number, got {value!r}")
        try:
            converted = kind(value)
        except (TypeError, ValueError):
            raise OptionError(f"{name} must be a number, got {value!r}") from None
        if kind is int and converted != float(value):
            raise OptionError(f"{name} must be a whole number, got {value!r}")
        if not math.isfinite(converted) or (low is not None and (
                converted <= low if strict else converted < low)):
            bound = f"> {low}" if strict else f">= {low}"
            raise OptionError(f"{name} must be a {'whole ' if kind is int else ''}number "
                              f"{bound}, got {value!r}")
        return converted
    return check


def path_range(value, name):
    """``(A, B)`` metres of path, A < B, from numbers or texts with units (``3ns``, ``0.6m``)."""
    try:
        a, b = (path_length(v, f"--{name.replace('_', '-')}") for v in value)
    except TypeError:
        raise OptionError(f"{name} must be two lengths A B (metres of path or times), got "
                          f"{value!r}") from None
    if not (math.isfinite(a) and math.isfinite(b) and a < b):
        raise OptionError(f"--{name.replace('_', '-')} {a:g} {b:g} is not an interval; give "
                          "A < B in metres of path")
    return a, b


FIRST_BOUNCE = ("auto", "remove", "keep")


def flag_value(value, name):
    if not isinstance(value, (bool, int)) or value not in (0, 1):
        raise OptionError(f"{name} must be true or false, got {value!r}")
    return bool(value)


def depth_list(value, name):
    try:
        depths = tuple(float(z) for z in value)
    except (TypeError, ValueError):
        raise OptionError(f"{name} must be depths in metres, got {value!r}") from None
    if not depths or not all(math.isfinite(z) and z > 0 for z in depths):
        raise OptionError("depth planes must be finite depths > 0 m in front of the wall")
    return depths


def value_range(value, name):
    return check_range(value, name)


def sampling_value(value, name):
    return parse_sampling(value)


def size_value(value, name):
    return parse_size(value)


# --- the options ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class Options:
    """The options of one reconstruction (see :func:`~zpnlos_cl.reconstruct` for each)."""

    lens: str = option("bzp", check=choice(LENS_NAMES), choices=LENS_NAMES, type=str.lower,
                       help="the virtual lens")
    bits: int | None = option(check=number(int), type=int,
                              help="bits of the phase zone plate 'pzp' (1-8, default 2)")
    window: int | None = option(check=number(int), type=int,
                                help="window side of the 'trimmed' lens (odd samples; default "
                                     "memory-matched)")
    packed: bool | None = option(check=flag_value, flag="--unpacked", action="store_const",
                                 const=False, help="store a quantised lens (fzp, bzp, pzp) one "
                                 "byte per value (int8) instead of packed bits")
    storage: str = option("auto", check=choice(("auto",) + STORAGES),
                          choices=("auto",) + STORAGES,
                          help="where the kernels come from: fly (made where they are used), "
                               "spatial or spectral (a bank made once), asm (RSD's angular "
                               "spectrum, one FFT per plane); auto (default): asm for RSD where "
                               "it agrees with the sampled kernel within --tolerance, else fly")
    tolerance: float | None = option(check=number(float, 0, strict=True, says=(
        "tolerance must be a positive number (a max-normalised RMSE, e.g. 0.01), got {value}")),
        type=float, metavar="RMSE",
        help="storage auto: the largest max-normalised RMSE between asm and the sampled kernel "
             "at the nearest and farthest planes for asm to be taken (default 0.01)")
    backend: str = option("opencl", check=choice(BACKEND_NAMES), choices=BACKEND_NAMES,
                          help="opencl (default) or numpy (the float64 reference)")
    fft: str | None = option(check=choice(FFT_NAMES, "FFT library"), choices=FFT_NAMES,
                             type=str.lower,
                             help="FFT library of the OpenCL backend: reikna, vkfft (pyvkfft, "
                                  "an optional extra) or scipy (scipy.fft on the host's cores); "
                                  "default: scipy on a CPU device whose memory is the host's, "
                                  "else vkfft where it is installed and none of its plans failed "
                                  "its check against NumPy on the device, else reikna")
    wavelength_m: float | None = option(check=number(float, 0, strict=True, says=(
        "wavelength must be a positive number of metres, got {value}")), type=float,
                                        help="wavelength in metres", group="wavelength")
    wavelength_delta: float | None = option(check=number(float, 0, strict=True, says=(
        "wavelength in units of Δ must be > 0, got {value}")), type=float,
                                            group="wavelength",
                                            help="wavelength in units of the wall spacing Δ "
                                                 "(default 4; 8 for a confocal capture, whose "
                                                 "lenses work at λ/2)")
    cycles: float | None = option(check=number(float, 0, says=(
        "cycles must be a positive number of periods (0: a single frequency), got {value}")),
        type=float,
        help="virtual pulse length in periods (0: the paper's single frequency); default: a "
             "pulse of 4 periods whenever the volume has more than one plane (a single "
             "frequency cannot tell depth), its wavelength no shorter than the bins and a "
             "jitter the capture states allow; one plane: a single frequency")
    frequencies: str = option("volume", check=choice(FREQUENCY_MODES, says=(
        "choose 'volume' (sized to the requested depths, default) or 'window' (the capture's "
        "DFT bins)")), choices=FREQUENCY_MODES,
                              help="a pulse's frequencies: 'volume' (default) steps them by the "
                                   "paths the requested depths can receive and sums only those "
                                   "bins of H; 'window' uses the DFT bins of the capture's whole "
                                   "time window")
    pulse_sum: str = option("auto", check=choice(PULSE_SUMS, "pulse sum", says=(
        "choose 'auto' (on the spectra where that is exact: a confocal capture; default) or "
        "'per-frequency'")), choices=PULSE_SUMS,
                            help="where a pulse's frequencies are summed: auto (on the spectra, "
                                 "one inverse FFT per plane, for a confocal capture, where that "
                                 "is exact; one per frequency for a laser point, whose "
                                 "illumination phase varies over each plane) or per-frequency "
                                 "(the reference)")
    depths: tuple[float, ...] | None = option(check=depth_list, flag=None,
                                              help="explicit plane depths, metres")
    z_min: float | None = option(check=number(float), type=float, help="nearest plane, metres")
    z_max: float | None = option(check=number(float), type=float, help="farthest plane, metres")
    planes: int | None = option(check=number(int, 1), type=int, help="number of depth planes")
    z_auto: bool = option(False, check=flag_value, action="store_true",
                          help="unset depth ends from the range of the capture's hidden-scene "
                               "light (after the first bounce, above the noise floor, 2Δ "
                               "margin) instead of the window's reach")
    t_range: tuple[float, float] | None = option(
        check=path_range, type=str, nargs=2, metavar=("A", "B"),
        help="keep only the bins with A <= t < B (metres of path; a time with its unit, ns or "
             "ps, is converted)")
    first_bounce: str = option("auto", check=choice(FIRST_BOUNCE, "first bounce"),
                               flag="--remove-first-bounce", action="store_const",
                               const="remove", group="first_bounce",
                               also=(("--keep-first-bounce", "keep",
                                      "keep the wall's own return (the first bounce) in H"),),
                               help="gate out each wall point's first return (the wall's own "
                                    "light) whatever the capture; default: gated where the "
                                    "capture holds one (it begins before any hidden light "
                                    "can), else kept")
    subtract_background: bool = option(False, check=flag_value, action="store_true",
                                       help="subtract each wall point's level before its "
                                            "first return")
    x_range: tuple[float, float] | None = option(
        check=value_range, type=float, nargs=2, metavar=("A", "B"),
        help="voxels from x = A to B metres (snapped to the propagation lattice; may be "
             "smaller than the wall, offset or beyond it; default: the wall)")
    y_range: tuple[float, float] | None = option(
        check=value_range, type=float, nargs=2, metavar=("A", "B"),
        help="voxels from y = A to B metres (as --x-range)")
    sampling: str | float = option("auto", check=sampling_value,
                                   metavar="native|auto|SPACING",
                                   help="propagation lattice: the coarsest the band and lens "
                                        "allow (auto, default; the capture's where the lens "
                                        "rules say so), the capture's (native), or a spacing in "
                                        "metres; the field is resampled band-limited and the "
                                        "voxels follow")
    laser: int | None = option(check=number(int, 0), type=int, metavar="K",
                               help="reconstruct laser K (0-based) of a multi-laser capture alone "
                                    "(default: all lasers combined coherently, one propagation "
                                    "each)")
    memory_budget: int | None = option(check=size_value, metavar="SIZE",
                                       help="device memory to keep within, e.g. 64MB, 512MiB, "
                                            "1.5GiB (every buffer counts; default: the device's "
                                            "own limits)")
    resolved_lens: Lens = field(init=False, repr=False, compare=False)  # by __post_init__

    def __post_init__(self) -> None:
        for spec in option_fields():
            value = getattr(self, spec.name)
            check = spec.metadata["check"]
            if value is not None and check is not None:
                object.__setattr__(self, spec.name, check(value, spec.name))
        lens = Lens(self.lens, bits=self.bits, window=self.window, packed=self.packed)
        object.__setattr__(self, "resolved_lens", lens)
        for name in ("bits", "packed"):  # canonical: the lens's own value (pzp's 2 bits...)
            object.__setattr__(self, name, getattr(lens, name))
        if self.storage != "auto":
            check_storage(self.storage, self.resolved_lens)
        if self.wavelength_m is not None and self.wavelength_delta is not None:
            raise OptionError("give the wavelength in metres or in units of Δ, not both")
        if self.fft is not None and self.backend != "opencl":
            raise OptionError(f"fft '{self.fft}' applies to the OpenCL backend only (the NumPy "
                              "backend uses NumPy's FFT); leave fft out")
        if self.pulse_sum != "auto" and self.cycles is not None:
            check_pulse_sum(self.pulse_sum, bool(self.cycles))  # unset cycles: at set-up
        if self.depths is not None and self.z_auto:
            raise OptionError("give depths or z_auto, not both")
        if self.depths is not None and (self.z_min, self.z_max, self.planes) != (None,) * 3:
            raise OptionError("give depths or z_min/z_max/planes, not both")
        if self.z_min is not None and self.z_min <= 0:
            raise OptionError(f"z_min must be a depth > 0 m in front of the wall, got {self.z_min}")
        if self.z_min is not None and self.z_max is not None and self.z_max < self.z_min:
            raise OptionError(f"z_max ({self.z_max}) must be at least z_min ({self.z_min})")

    # -- building ------------------------------------------------------------------------------
    @classmethod
    def build(cls, lens: str | Lens = "bzp", **options) -> "Options":
        """Options from keyword arguments; ``lens`` may be a :class:`Lens` (then bits, window
        and packing come from it). An unknown keyword is an OptionError naming the options."""
        if isinstance(lens, Lens):
            if any(options.get(k) is not None for k in ("bits", "window", "packed")):
                raise OptionError("give bits, window and packing in the Lens, not beside it")
            options.update(bits=lens.bits if "bits" in lens.kind.options else None,
                           window=lens.window, packed=lens.packed if lens.is_quantised else None)
            lens = lens.name
        unknown = sorted(set(options) - set(OPTION_NAMES))
        if unknown:
            raise OptionError(f"unknown reconstruction option(s) {', '.join(unknown)}; the "
                              f"options are {', '.join(OPTION_NAMES)}")
        return cls(lens=lens, **options)

    @classmethod
    def from_dict(cls, values: dict) -> "Options":
        """Options from plain values (a batch row, :meth:`as_dict`, stored JSON); None and
        missing entries take their defaults."""
        return cls.build(**{k: v for k, v in values.items() if v is not None})

    @classmethod
    def from_args(cls, args, **overrides) -> "Options":
        """Options from an argparse namespace made by a parser with :func:`add_arguments`."""
        values = {spec.name: getattr(args, spec.name) for spec in option_fields()
                  if getattr(args, spec.name, None) is not None}  # unset flags: the defaults
        cycles = (values | overrides).get("cycles")
        if "pulse_sum" in values and cycles is not None:  # the flag given needs a pulse
            check_pulse_sum(values["pulse_sum"], bool(cycles))
        return cls.build(**(values | overrides))

    def replace(self, **changes) -> "Options":
        """A copy with ``changes``, checked again."""
        return dataclasses.replace(self, **changes)

    # -- reading ---------------------------------------------------------------------------------
    def as_dict(self) -> dict[str, Any]:
        """Every option as plain JSON-ready values."""
        return {spec.name: plain(getattr(self, spec.name)) for spec in option_fields()}

    def changed(self) -> dict[str, Any]:
        """The options that differ from their defaults (a lens's defaults count as defaults),
        as plain values: what :meth:`key` hashes and what a reader of a file needs."""
        lens, default_lens = self.resolved_lens, Lens(self.lens)
        out = {}
        for spec in option_fields():
            value = getattr(self, spec.name)
            if spec.name in ("bits", "window", "packed"):
                if getattr(lens, spec.name) == getattr(default_lens, spec.name):
                    continue
                value = getattr(lens, spec.name)
            elif value == spec.default:
                continue
            out[spec.name] = plain(value)
        return out

    def key(self) -> str:
        """Hex SHA-256 of :meth:`changed` with :data:`DEFAULTS_REVISION` (JSON
        ``{"changed": …, "defaults": revision}``): the same for the same reconstruction,
        whatever defaults are spelled out and whatever options later versions add; another
        when the defaults come to mean another reconstruction."""
        record = {"changed": self.changed(), "defaults": DEFAULTS_REVISION}
        text = json.dumps(record, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()


def plain(value):
    """A JSON-ready copy of an option's value (tuples become lists)."""
    if isinstance(value, tuple):
        return [plain(v) for v in value]
    return value


def option_fields():
    """The fields of :class:`Options` that are options (in order)."""
    return [f for f in dataclasses.fields(Options) if f.init]


OPTION_NAMES = tuple(f.name for f in option_fields())


def add_arguments(parser, exclude: tuple[str, ...] = ()) -> None:
    """Add a flag for every option with one (but ``exclude``) to ``parser``, from the fields'
    metadata; options of one ``group`` are mutually exclusive. Every flag defaults to None
    (unset), so :meth:`Options.from_args` lets :class:`Options` fill in the defaults."""
    groups = {}
    for spec in option_fields():
        meta = spec.metadata
        if meta["flag"] is None or spec.name in exclude:
            continue
        kwargs = dict(meta["argparse"])
        group = kwargs.pop("group", None)
        also = kwargs.pop("also", ())
        target = parser
        if group is not None:
            if group not in groups:  # one group per name (an empty group breaks --help)
                groups[group] = parser.add_mutually_exclusive_group()
            target = groups[group]
        flag = meta["flag"] or "--" + spec.name.replace("_", "-")
        if kwargs.get("action") == "store_true":
            kwargs.update(action="store_const", const=True)
        default = spec.default
        shown = f" (default {default})" if default not in (None, False, "") and \
            "default" not in meta["help"] else ""
        target.add_argument(flag, dest=spec.name, default=None, help=meta["help"] + shown,
                            **kwargs)
        for other, const, words in also:  # more constants of the same option, same group
            target.add_argument(other, dest=spec.name, default=None, action="store_const",
                                const=const, help=words)
