"""``python -m spheroid``: the same command line as ``spheroid``."""

import sys

from .cli import main
from .core.plugins import strip_current_folder

strip_current_folder()  # a .py file beside a configuration is never imported implicitly
sys.exit(main())
