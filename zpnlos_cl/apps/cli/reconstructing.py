"""The reconstruction flags that ``reconstruct``, ``plan``, ``batch`` and ``watch`` share — made
from :class:`~zpnlos_cl.pipeline.options.Options`' fields, so they cannot drift from the library
— and running a set-up with a progress bar.
"""

from __future__ import annotations

from ...pipeline.options import Options, add_arguments
from .common import progress_bar

__all__ = ["add_arguments", "command_options", "command_setup", "run_setup"]


def command_options(args, **overrides) -> Options:
    """The command line's reconstruction options (one OptionError line if any is wrong)."""
    return Options.from_args(args, **overrides)


def command_setup(capture, args, options: Options | None = None):
    """What the command line's options (``options``, already made from ``args``, or made here)
    model for ``capture`` (one set-up, its depths from the capture's signal where unset, the
    file read once; see :func:`zpnlos_cl.pipeline.preparation.setup`)."""
    from ...pipeline.preparation import setup

    if options is None:
        options = command_options(args)
    return setup(capture, options=options, device=args.device)


def run_setup(chosen, capture, args, out=None, description: str = "propagating"):
    """Reconstruct ``capture`` on the set-up ``chosen`` with a progress bar over planes."""
    from ...pipeline.reconstructor import Reconstructor

    update, close = progress_bar(len(chosen.grid.z), description, args.quiet)
    try:
        with Reconstructor.from_setup(chosen) as reconstructor:
            return reconstructor(capture, out=out, progress=update)
    finally:
        close()
