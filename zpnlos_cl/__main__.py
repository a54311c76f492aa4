"""``python -m zpnlos_cl`` runs the ``zpnlos`` command."""

import sys

from .cli import main

sys.exit(main())
