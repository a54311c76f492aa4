"""The version of zpnlos-cl: written once, in pyproject.toml, and read from the installed
distribution's metadata (``importlib.metadata``) when first asked for: that module and the
``email`` package it imports cost about 35 ms, which the package's import does not pay (the
command asks only when it writes a file, and pyopencl's pytools imports it meanwhile on the
thread that opens the device)."""

from __future__ import annotations

import functools

DISTRIBUTION = "zpnlos-cl"


@functools.cache
def package_version() -> str:
    """The installed zpnlos-cl's version (``0+unknown`` for a checkout that is not installed)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(DISTRIBUTION)
    except PackageNotFoundError:
        return "0+unknown"
