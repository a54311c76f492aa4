"""The light-cone-transform release's measured captures as the standalone experiments take them:
a folder of ``data_*.mat`` files (``--data``) and the scenes chosen from it (``--scenes``)."""

from __future__ import annotations

import argparse
from pathlib import Path

DATA = Path("/work/data/lct")  # where the sessions keep the release's files


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """``--data`` (the folder) and ``--scenes`` (names; default every ``data_*.mat`` there)."""
    parser.add_argument("--data", default=str(DATA), help="folder of the LCT data_*.mat files")
    parser.add_argument("--scenes", nargs="+", default=None,
                        help="scene names (data_s_u ...; default every data_*.mat)")


def scene_names(args: argparse.Namespace) -> list[str]:
    """The scenes ``args`` name, else every ``data_*.mat`` of its folder, sorted."""
    return args.scenes or sorted(p.stem for p in Path(args.data).glob("data_*.mat"))
