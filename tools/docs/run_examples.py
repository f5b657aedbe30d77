"""Run example scripts one after the other in one Python process (imports paid once).

``python run_examples.py RESULTS.json SCRIPT DIR [SCRIPT DIR ...]`` runs each SCRIPT with
``runpy`` as ``__main__`` in its own working directory DIR, writes what it printed to
``DIR/_stdout.txt`` and the wall times to RESULTS.json. Exits non-zero at the first
script that raises, after printing its traceback (used by ``hooks.py``).
"""

import contextlib
import json
import os
import runpy
import sys
import time
import traceback

import matplotlib

matplotlib.use("Agg")


def main(argv: list[str]) -> int:
    results_path, rest = argv[0], argv[1:]
    walls = {}
    start = os.getcwd()
    for script, folder in zip(rest[::2], rest[1::2], strict=True):
        os.chdir(folder)
        t0 = time.perf_counter()
        try:
            with open("_stdout.txt", "w") as fh, contextlib.redirect_stdout(fh):
                runpy.run_path(script, run_name="__main__")
        except BaseException:
            print(f"{script} failed:", file=sys.stderr)
            traceback.print_exc()
            return 1
        finally:
            import matplotlib.pyplot as plt

            plt.close("all")
            os.chdir(start)
        walls[script] = time.perf_counter() - t0
    with open(results_path, "w") as fh:
        json.dump(walls, fh)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
