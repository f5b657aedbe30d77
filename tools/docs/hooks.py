"""MkDocs hooks of the spheroid documentation (``hooks:`` in mkdocs.yml).

* **Optional pages.** A nav entry whose Markdown file does not exist (a page that another
  branch adds) is dropped from the navigation instead of failing the build; so is a block
  ``<!-- if-page: NAME.md --> ... <!-- end-if -->`` in a page when NAME.md is missing. A
  page that exists but is not in the nav is listed under "More".
* **Generated pages.** ``reference/configuration.md`` is rendered from the TOML readers'
  own declarations (:func:`spheroid.cli._config_reference.reference_markdown`).
* **Executed tutorials.** ``<!-- example: NAME.py -->`` in a page runs ``examples/NAME.py``
  in a fresh temporary folder when the site is built and is replaced by the script, its
  printed output and the figures it saved (``*.png``). A script that fails fails the
  build. ``<!-- include: PATH -->`` inserts a file of the repository as a code block.
* **Relative links.** Links from pages to repository files outside ``docs/`` (e.g.
  ``../benchmarks/README.md``) are refused: mkdocs cannot check them and they break on
  the published site.
"""

from __future__ import annotations

import json
import logging
import os
import re
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from mkdocs.exceptions import PluginError
from mkdocs.structure.files import File, Files

log = logging.getLogger("mkdocs.hooks.spheroid")

ROOT = Path(__file__).resolve().parents[2]
# document this checkout, whatever spheroid is installed
sys.path.insert(0, str(ROOT / "src"))
EXAMPLES = ROOT / "examples"
GENERATED = {"reference/configuration.md"}
EXAMPLE_RE = re.compile(r"<!--\s*example:\s*([\w.-]+\.py)\s*-->")
INCLUDE_RE = re.compile(r"<!--\s*include:\s*([\w./-]+)\s*-->")
IF_PAGE_RE = re.compile(r"<!--\s*if-page:\s*([\w./-]+\.md)\s*-->(.*?)<!--\s*end-if\s*-->",
                        re.S)
SLOW_EXAMPLES = {"dask_sweep.py"}
FENCE = {".toml": "toml", ".py": "python", ".csv": "text", ".json": "json"}

_results: dict[str, dict] = {}


# ------------------------------------------------------------------ optional nav pages
def _filter_nav(nav, docs_dir: Path):
    out = []
    for item in nav:
        if isinstance(item, dict):
            (title, value), = item.items()
            if isinstance(value, list):
                sub = _filter_nav(value, docs_dir)
                if sub:
                    out.append({title: sub})
            elif _exists(value, docs_dir):
                out.append(item)
            else:
                log.info("nav: %s (%s) is not in this build; left out", title, value)
        elif _exists(item, docs_dir):
            out.append(item)
    return out


def _exists(path: str, docs_dir: Path) -> bool:
    return "://" in path or path in GENERATED or (docs_dir / path).is_file()


def _nav_paths(nav) -> set[str]:
    out: set[str] = set()
    for item in nav:
        value = next(iter(item.values())) if isinstance(item, dict) else item
        out |= _nav_paths(value) if isinstance(value, list) else {value}
    return out


def _title(path: Path) -> str:
    for line in path.read_text().splitlines():
        if line.startswith("# "):
            return line[2:].strip()
    return path.stem.replace("-", " ").capitalize()


def on_config(config, **kwargs):
    if config.nav:
        docs_dir = Path(config.docs_dir)
        config.nav = _filter_nav(config.nav, docs_dir)
        # a page another branch adds without a nav entry still gets one, under "More"
        listed = _nav_paths(config.nav)
        extra = [{_title(p): p.relative_to(docs_dir).as_posix()}
                 for p in sorted(docs_dir.rglob("*.md"))
                 if p.relative_to(docs_dir).as_posix() not in listed]
        if extra:
            log.info("nav: pages not in mkdocs.yml's nav listed under 'More': %s",
                     ", ".join(next(iter(e.values())) for e in extra))
            config.nav.append({"More": extra})
    return config


# ------------------------------------------------------------------ generated files
def _run_group(names: list[str]) -> dict[str, dict]:
    """Run ``examples/NAME`` for each name, in one Python process, each in a fresh
    temporary folder; return stdout, figures and wall time per name."""
    folders = {}
    for name in names:
        if not (EXAMPLES / name).is_file():
            raise PluginError(f"<!-- example: {name} -->: examples/{name} does not exist")
        folders[name] = Path(tempfile.mkdtemp(prefix=f"spheroid-docs-{Path(name).stem}-"))
    results = Path(tempfile.mkdtemp(prefix="spheroid-docs-")) / "walls.json"
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONHASHSEED="0")
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "src"), env.get("PYTHONPATH", "")])
    args = [a for name in names for a in (str(EXAMPLES / name), str(folders[name]))]
    proc = subprocess.run([sys.executable, str(Path(__file__).with_name("run_examples.py")),
                           str(results), *args], env=env, capture_output=True, text=True,
                          timeout=600)
    if proc.returncode != 0:
        raise PluginError("an example failed while building the docs:\n"
                          f"{proc.stdout[-2000:]}\n{proc.stderr[-4000:]}")
    walls = json.loads(results.read_text())
    out = {}
    for name in names:
        tmp = folders[name]
        stdout = (tmp / "_stdout.txt").read_text()
        figures = sorted(tmp.rglob("*.png"))
        wall = walls[str(EXAMPLES / name)]
        log.info("ran examples/%s in %.1f s (%d figures)", name, wall, len(figures))
        out[name] = {"stdout": stdout, "figures": figures, "wall": wall, "tmp": tmp}
    return out


def on_files(files: Files, config, **kwargs):
    from spheroid.cli._config_reference import reference_markdown

    files.append(File.generated(config, "reference/configuration.md",
                                content=reference_markdown()))
    wanted: list[str] = []
    for f in files.documentation_pages():
        if f.abs_src_path:
            for name in EXAMPLE_RE.findall(Path(f.abs_src_path).read_text()):
                if name not in wanted:
                    wanted.append(name)
    # two processes (the machine's cores); the slowest example (a Dask cluster) alone
    slow = [n for n in wanted if n in SLOW_EXAMPLES]
    groups = [g for g in (slow, [n for n in wanted if n not in SLOW_EXAMPLES]) if g]
    t0 = time.perf_counter()
    with ThreadPoolExecutor(max_workers=2) as pool:
        for res in pool.map(_run_group, groups):
            _results.update(res)
    if wanted:
        log.info("ran %d examples in %.1f s", len(wanted), time.perf_counter() - t0)
    for name, res in _results.items():
        stem = Path(name).stem
        res["uris"] = []
        for png in res["figures"]:
            uri = f"tutorials/figures/{stem}/{png.relative_to(res['tmp']).as_posix()}"
            files.append(File.generated(config, uri, abs_src_path=str(png)))
            res["uris"].append(uri)
    return files


# ------------------------------------------------------------------ page markdown
def _relative(uri: str, page_uri: str) -> str:
    return os.path.relpath(uri, os.path.dirname(page_uri) or ".").replace(os.sep, "/")


def _example_block(name: str, page_uri: str) -> str:
    res = _results[name]
    code = (EXAMPLES / name).read_text().rstrip()
    out = res["stdout"].rstrip() or "(no output)"
    parts = [f'```python title="examples/{name}"', code, "```", "",
             f"Output (run when this page was built, {res['wall']:.1f} s):", "",
             "```text", out, "```", ""]
    for uri in res["uris"]:
        parts += [f"![{Path(uri).stem}]({_relative(uri, page_uri)})", ""]
    return "\n".join(parts)


def _include_block(path: str) -> str:
    p = ROOT / path
    if not p.is_file():
        raise PluginError(f"<!-- include: {path} -->: {path} does not exist")
    lang = FENCE.get(p.suffix, "text")
    return f'```{lang} title="{path}"\n{p.read_text().rstrip()}\n```\n'


def on_page_markdown(markdown: str, page, config, files, **kwargs):
    docs_dir = Path(config.docs_dir)

    def if_page(m):
        return m.group(2) if (docs_dir / m.group(1)).is_file() else ""

    markdown = IF_PAGE_RE.sub(if_page, markdown)
    markdown = EXAMPLE_RE.sub(lambda m: _example_block(m.group(1), page.file.src_uri),
                              markdown)
    markdown = INCLUDE_RE.sub(lambda m: _include_block(m.group(1)), markdown)
    if page.file.src_uri == "api/index.md":
        import spheroid

        missing = [n for n in spheroid.__all__ if f"`{n}`" not in markdown]
        if missing:
            raise PluginError(f"api/index.md does not list {', '.join(missing)} of "
                              "spheroid.__all__")
    for target in re.findall(r"\]\((\.\./[^)#\s]+)", markdown):
        resolved = (docs_dir / Path(page.file.src_uri).parent / target).resolve()
        if docs_dir.resolve() not in resolved.parents:
            raise PluginError(f"{page.file.src_uri}: link {target!r} leaves docs/; link to "
                              "a page of the site or to the repository URL instead")
    return markdown
