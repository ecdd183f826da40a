"""``python -m rotorsim``: the command line (same as the ``rotorsim`` script)."""

import sys

from .cli import main

sys.exit(main())
