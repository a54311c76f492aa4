"""One definition of each fact: the backends' names, the storages, the byte formatter, the
version (pyproject.toml's, read through importlib.metadata, never ``from .. import``)."""

from __future__ import annotations

import re
import sys
import tomllib
from pathlib import Path

import zpnlos_cl
from zpnlos_cl import budget
from zpnlos_cl.apps.cli.common import human_bytes
from zpnlos_cl.backends import BACKENDS
from zpnlos_cl.physics.storage import STORAGES

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))


def sources(*folders: str) -> dict[Path, str]:
    return {p: p.read_text() for folder in folders for p in sorted((ROOT / folder).rglob("*.py"))}


def test_the_backends_are_named_once():
    from zpnlos_cl.pipeline import options

    from bench.core import config

    assert options.BACKEND_NAMES is BACKENDS  # the renderer asks the registry (check_backend)
    assert config.BACKENDS is BACKENDS
    defined = [p.relative_to(ROOT).as_posix() for p, text in sources("zpnlos_cl", "bench").items()
               if re.search(r"^BACKENDS\s*=", text, re.M)]
    assert defined == ["zpnlos_cl/backends/__init__.py"]


def test_the_benchmarks_storages_are_the_librarys_but_asm():
    from bench.core import config

    assert set(config.STORAGES) == set(STORAGES) - {"asm"}
    assert config.STORAGES == tuple(s for s in STORAGES if s != "asm")


def test_one_byte_formatter_in_binary_or_decimal_units():
    from bench.timing.report import fmt_bytes

    assert budget.human(3 * 2**20) == "3.0 MiB" and budget.human(100) == "100 B"
    assert human_bytes(64 * 10**6) == budget.human(64 * 10**6, decimal=True) == "64.0 MB"
    assert fmt_bytes(0) == "0" and fmt_bytes(5 * 2**30) == budget.human(5 * 2**30) == "5.0 GiB"
    tables = [p.relative_to(ROOT).as_posix() for p, text in sources("zpnlos_cl", "bench").items()
              if re.search(r"\(\"[GMk]i?B\", (2\*\*|1e|10\*\*)", text)]
    assert tables == ["zpnlos_cl/budget.py"]


def test_the_version_is_written_once_and_read_from_the_metadata():
    declared = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert zpnlos_cl.__version__ == declared
    for path, text in sources("zpnlos_cl").items():
        assert "import __version__" not in text, path
        assert not re.search(r"^__version__\s*=\s*[\"']", text, re.M), path
