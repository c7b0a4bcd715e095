"""``python -m armcap`` runs the ``armcap`` command."""

import sys

from .cli import main

sys.exit(main())
