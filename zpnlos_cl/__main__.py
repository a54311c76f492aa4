"""``python -m zpnlos_cl`` runs the ``zpnlos`` command."""

from .apps.cli.process import run

run()
