"""``python -m zpnlos_cl`` runs the ``zpnlos`` command."""

import sys

from .apps.cli.main import main

sys.exit(main())
