"""Every script in examples/ runs (in a temporary folder).

The same scripts are the tutorials of the documentation site, executed again when it is
built (``mkdocs build``). The Dask one starts a local cluster (~20 s on two busy cores),
so the default run leaves it to ``pytest -m slow`` and to the docs build.
"""

import runpy
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).parents[1] / "examples").glob("*.py"))
SLOW = {"dask_sweep"}


@pytest.mark.parametrize("path", [pytest.param(p, marks=pytest.mark.slow) if p.stem in SLOW
                                  else p for p in EXAMPLES], ids=[p.stem for p in EXAMPLES])
def test_example_runs(path, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    runpy.run_path(str(path), run_name="__main__")
    out = capsys.readouterr().out
    assert "success" in out
