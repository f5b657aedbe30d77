"""Files in and out: the run configuration (TOML) and the experimental data readers.
"""

from __future__ import annotations

