"""The version of zpnlos-cl: written once, in pyproject.toml, and read from the installed
distribution's metadata (``importlib.metadata``)."""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

DISTRIBUTION = "zpnlos-cl"


def package_version() -> str:
    """The installed zpnlos-cl's version (``0+unknown`` for a checkout that is not installed)."""
    try:
        return version(DISTRIBUTION)
    except PackageNotFoundError:
        return "0+unknown"
