"""``python -m spheroid.cli``: the same command line as ``spheroid``."""

import sys

from . import main

sys.exit(main())
