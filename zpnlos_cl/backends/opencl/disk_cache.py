"""What the OpenCL backend keeps on disk between processes: small JSON records (the devices
that compiled the default choice's probe, VkFFT's failure per device, the VkFFT plans checked
per device and frame shape), in one
folder — ``$ZPNLOS_CACHE_DIR``, else ``$XDG_CACHE_HOME/zpnlos-cl``, else
``~/.cache/zpnlos-cl`` (the tests and CI point it inside the checkout's ignored build area).
Compiled kernels are PoCL's to keep (``POCL_CACHE_DIR``).

A record is keyed by what decides it (device name, driver and platform versions, library
version); a record that cannot be read or written is simply not there: nothing fails for want
of a cache.
"""

from __future__ import annotations

import json
import os
from pathlib import Path


def cache_dir() -> Path:
    """The folder of the records (not created until a record is stored)."""
    if os.environ.get("ZPNLOS_CACHE_DIR"):
        return Path(os.environ["ZPNLOS_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "zpnlos-cl"


def cl_device_key(cl_device) -> str:
    """What identifies a pyopencl device's behaviour: its name, driver and platform versions."""
    return " | ".join(str(v).strip() for v in (cl_device.name, cl_device.driver_version,
                                               cl_device.platform.version))


def load(name: str) -> dict:
    """The records of ``name`` (``{key: value}``; empty when there are none or they cannot be
    read)."""
    try:
        value = json.loads((cache_dir() / f"{name}.json").read_text())
    except (OSError, ValueError):
        return {}
    return value if isinstance(value, dict) else {}


def store(name: str, key: str, value) -> None:
    """Keep ``value`` under ``key`` in the records of ``name`` (written whole under a temporary
    name, then renamed; silently skipped where the folder cannot be written)."""
    records = load(name) | {key: value}
    folder = cache_dir()
    try:
        folder.mkdir(parents=True, exist_ok=True)
        tmp = folder / f".{name}.{os.getpid()}.json"
        tmp.write_text(json.dumps(records, indent=1, sort_keys=True))
        os.replace(tmp, folder / f"{name}.json")
    except OSError:
        pass
