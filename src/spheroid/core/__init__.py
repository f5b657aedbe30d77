"""The vocabulary every layer shares: the version, errors, run statuses, plug-in
resolution, and the declarations and messages of the configuration readers. Imports
nothing of spheroid.
"""

from __future__ import annotations

