"""Studies built on the layers below: parameter studies, phase diagrams and the
reproduction of the paper's figures.
"""

from __future__ import annotations

