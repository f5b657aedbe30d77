"""The documentation's internal links resolve: pages, anchors and API cross-references.

``mkdocs build --strict`` checks the same and more (it also runs the tutorials); this
test is the quick version that runs with the default suite, plus a slow test running the
strict build itself.
"""

from __future__ import annotations

import importlib
import re
import subprocess
import sys
import unicodedata
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
DOCS = ROOT / "docs"
GENERATED = {"reference/configuration.md"}
LINK = re.compile(r"(?<!!)\[[^\]]*\]\(([^)\s]+)\)")
AUTOREF = re.compile(r"\]\[(spheroid(?:\.\w+)*)\]")
IF_PAGE = re.compile(r"<!--\s*if-page:\s*([\w./-]+\.md)\s*-->(.*?)<!--\s*end-if\s*-->", re.S)


def _slug(text: str) -> str:
    """Python-Markdown's default toc slug."""
    text = re.sub(r"\{:.*?\}", "", text).replace("`", "")
    text = unicodedata.normalize("NFKD", text).encode("ascii", "ignore").decode()
    text = re.sub(r"[^\w\s-]", "", text).strip().lower()
    return re.sub(r"[-\s]+", "-", text)


def _page_text(rel: str) -> str:
    if rel == "reference/configuration.md":
        from spheroid.cli._config_reference import reference_markdown

        return reference_markdown()
    text = (DOCS / rel).read_text()
    # optional blocks for pages that are not in this tree are dropped, as the build does
    return IF_PAGE.sub(lambda m: m.group(2) if (DOCS / m.group(1)).is_file() else "", text)


def _anchors(text: str) -> set[str]:
    out = set(re.findall(r"\{:\s*#([\w-]+)\s*\}", text))
    for line in text.splitlines():
        m = re.match(r"#{1,6}\s+(.*)", line)
        if m:
            out.add(_slug(m.group(1)))
    return out


PAGES = sorted(str(p.relative_to(DOCS)) for p in DOCS.rglob("*.md")) + sorted(GENERATED)


@pytest.mark.parametrize("page", PAGES)
def test_relative_links_and_anchors_resolve(page):
    text = _page_text(page)
    text = re.sub(r"```.*?```", "", text, flags=re.S)      # not inside code blocks
    for target in LINK.findall(text):
        if "://" in target or target.startswith("mailto:"):
            continue
        path, _, anchor = target.partition("#")
        rel = page if not path else str((Path(page).parent / path).as_posix())
        rel = str(Path(rel)).replace("\\", "/")
        parts = []
        for part in rel.split("/"):        # normalise a/../b without touching the disk
            if part == "..":
                assert parts, f"{page}: link {target!r} leaves docs/"
                parts.pop()
            elif part not in ("", "."):
                parts.append(part)
        rel = "/".join(parts)
        assert rel in PAGES or (DOCS / rel).is_file(), f"{page}: broken link {target!r}"
        if anchor and rel.endswith(".md"):
            assert anchor in _anchors(_page_text(rel)), f"{page}: no anchor {target!r}"


def _resolves(dotted: str) -> bool:
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for attr in parts[i:]:
            if not hasattr(obj, attr):
                return False
            obj = getattr(obj, attr)
        return True
    return False


@pytest.mark.parametrize("page", PAGES)
def test_api_cross_references_name_real_objects(page):
    for ident in AUTOREF.findall(_page_text(page)):
        assert _resolves(ident), f"{page}: [{ident}] is not an importable object"


def test_link_check_can_fail(tmp_path, monkeypatch):
    """A page with a broken link or anchor is caught."""
    monkeypatch.setattr(sys.modules[__name__], "DOCS", tmp_path)
    (tmp_path / "a.md").write_text("# A\n\n[b](b.md) [a](#nope)\n")
    with pytest.raises(AssertionError, match="broken link"):
        test_relative_links_and_anchors_resolve("a.md")
    (tmp_path / "b.md").write_text("# B\n")
    with pytest.raises(AssertionError, match="no anchor"):
        test_relative_links_and_anchors_resolve("a.md")
    assert not _resolves("spheroid.model.constitutive.no_such_function")


@pytest.mark.slow
@pytest.mark.skipif(importlib.util.find_spec("mkdocs") is None,
                    reason="needs the docs extra: pip install '.[docs]'")
def test_mkdocs_strict_build(tmp_path):
    """The whole site builds with warnings as errors (runs every tutorial)."""
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict",
                           "--site-dir", str(tmp_path / "site")], cwd=ROOT,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]


def test_the_site_loads_no_script_or_style_from_the_network():
    """The docs work offline: every extra script and style sheet is a file of docs/
    (MathJax is bundled, with the fonts its CHTML output loads beside it)."""
    import yaml

    class _Loader(yaml.SafeLoader):
        pass

    _Loader.add_multi_constructor("", lambda loader, suffix, node: None)  # !!python tags
    conf = yaml.load((ROOT / "mkdocs.yml").read_text(), Loader=_Loader)
    assets = list(conf.get("extra_javascript", [])) + list(conf.get("extra_css", []))
    assert assets
    for a in assets:
        a = a if isinstance(a, str) else a.get("path", "")
        assert "://" not in a and (DOCS / a).is_file(), a
    mathjax = DOCS / "javascripts" / "mathjax"
    assert (mathjax / "tex-mml-chtml.js").stat().st_size > 500_000
    assert len(list((mathjax / "output" / "chtml" / "fonts" / "woff-v2").glob("*.woff"))) > 10
