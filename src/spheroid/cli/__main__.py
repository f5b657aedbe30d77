"""``python -m spheroid.cli``: the same command line as ``spheroid``."""

import sys

from ..core.plugins import strip_current_folder
from . import main

strip_current_folder()  # a .py file beside a configuration is never imported implicitly
sys.exit(main())
