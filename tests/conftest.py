import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

# worker processes and subprocesses of the tests unpickle the test doubles of
# tests/sweep_doubles.py: put this folder on their import path
_HERE = str(Path(__file__).resolve().parent)
if _HERE not in os.environ.get("PYTHONPATH", "").split(os.pathsep):
    os.environ["PYTHONPATH"] = os.pathsep.join(
        p for p in (_HERE, os.environ.get("PYTHONPATH", "")) if p)
