"""``python -m sb3_magac``: the ``sb3-magac`` command line."""

import sys

from .cli import main

sys.exit(main())
