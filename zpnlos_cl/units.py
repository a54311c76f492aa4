"""Lengths of optical path from the command line: metres, or a time that light travels.

Every time in zpnlos-cl is metres of optical path (c = 1, docs/conventions.md). A user may give a
bin width or a time as the instrument states it: ``32ps``, ``4ns``, ``0.5e-9s``, or as a path:
``0.0096``, ``9.6mm``, ``1.2m``.
"""

from __future__ import annotations

import re

from .errors import OptionError

SPEED_OF_LIGHT = 299_792_458.0  # m/s
UNITS = {"": 1.0, "m": 1.0, "cm": 1e-2, "mm": 1e-3, "um": 1e-6,
         "s": SPEED_OF_LIGHT, "ms": SPEED_OF_LIGHT * 1e-3, "us": SPEED_OF_LIGHT * 1e-6,
         "ns": SPEED_OF_LIGHT * 1e-9, "ps": SPEED_OF_LIGHT * 1e-12, "fs": SPEED_OF_LIGHT * 1e-15}
PATTERN = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([a-zA-Z]*)\s*$")


def path_length(text, name: str = "value") -> float:
    """Metres of optical path from ``text``: a number (metres) or a number with a unit of
    length (m, cm, mm, um) or of time (s, ms, us, ns, ps, fs; times c). OptionError otherwise."""
    if isinstance(text, (int, float)):
        return float(text)
    match = PATTERN.match(str(text))
    unit = match.group(2).lower() if match else None
    if match is None or unit not in UNITS:
        raise OptionError(f"{name} {text!r} is not a length; give metres of path (0.0096, "
                          "9.6mm) or a time (32ps)")
    return float(match.group(1)) * UNITS[unit]
