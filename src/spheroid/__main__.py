"""``python -m spheroid``: the same command line as ``spheroid``."""

import sys

from .cli import main

sys.exit(main())
