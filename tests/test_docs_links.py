"""Every relative link in the repository's Markdown resolves to a file of the repository.

A user has a clone and nothing else: a link into ``../shared`` (where the working specs of
the project's authors live) or anywhere above the repository root is broken for them, and so
is a link to a file git ignores (a run directory, the virtual environment). Links to web
addresses are not checked (no network in the tests); links to a section of a Markdown file
(``file.md#section``) must name one of its headings, as GitHub makes their anchors.
"""

from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path
from urllib.parse import unquote

import pytest

pytestmark = pytest.mark.unit

ROOT = Path(__file__).resolve().parents[1]
_IGNORED_DIRS = {".git", ".venv", "runs", "build", "dist", "__pycache__", ".pytest_cache"}


def repo_files() -> set[str]:
    """Repository paths (POSIX, relative to the root) a clone would have: the files git
    tracks plus new ones it does not ignore; without git, every file outside the usual
    generated directories."""
    try:
        out = subprocess.run(
            ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
            cwd=ROOT, capture_output=True, text=True, check=True).stdout
        return {p for p in out.split("\0") if p and (ROOT / p).is_file()}
    except (OSError, subprocess.CalledProcessError):
        return {p.relative_to(ROOT).as_posix() for p in ROOT.rglob("*")
                if p.is_file() and not any(part in _IGNORED_DIRS or part.endswith(".egg-info")
                                           for part in p.relative_to(ROOT).parts)}


FILES = repo_files()
DIRS = {parent.as_posix() for f in FILES for parent in Path(f).parents}
MARKDOWN = sorted(f for f in FILES if f.endswith(".md"))

_FENCE = re.compile(r"^ {0,3}(```|~~~).*?^ {0,3}\1[^\n]*$", re.M | re.S)
_CODE_SPAN = re.compile(r"(`+)(.+?)\1", re.S)
_INLINE = re.compile(r"\]\(\s*<?([^)\s>]*)>?(?:\s+[\"'(][^)]*)?\)")      # [text](target)
_REFERENCE = re.compile(r"^ {0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s|$)", re.M)  # [name]: target
_HTML = re.compile(r"\b(?:href|src)\s*=\s*[\"']([^\"']+)[\"']", re.I)
_SCHEME = re.compile(r"^[a-zA-Z][a-zA-Z0-9+.-]*:")


def without_code(text: str) -> str:
    """Text with fenced blocks removed and code spans blanked (links inside are examples)."""
    text = _FENCE.sub("", text)
    return _CODE_SPAN.sub(lambda m: "code", text)


def links(text: str) -> list[str]:
    """Every link target of a Markdown text: inline links and images, reference
    definitions, HTML href / src."""
    body = without_code(text)
    return [m.group(1) for pattern in (_INLINE, _REFERENCE, _HTML)
            for m in pattern.finditer(body)]


def anchors(text: str) -> set[str]:
    """The section anchors GitHub gives a Markdown file's headings (and explicit ids)."""
    seen: dict[str, int] = {}
    out = set()
    for line in _FENCE.sub("", text).splitlines():
        m = re.match(r"^ {0,3}#{1,6}\s+(.*?)\s*#*\s*$", line)
        if not m:
            continue
        title = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", m.group(1))   # links -> their text
        title = title.replace("`", "").replace("*", "")
        slug = re.sub(r"[^\w\- ]", "", title.strip().lower()).replace(" ", "-")
        n = seen.get(slug, 0)
        seen[slug] = n + 1
        out.add(slug if n == 0 else f"{slug}-{n}")
    out.update(re.findall(r"<a\s+(?:name|id)=[\"']([^\"']+)[\"']", text))
    return out


def problems(md: str) -> list[str]:
    """What is wrong with the links of one repository Markdown file."""
    text = (ROOT / md).read_text(encoding="utf-8")
    here = Path(md).parent
    found = []
    for target in links(text):
        if not target or _SCHEME.match(target) or target.startswith("//"):
            continue   # web addresses, mailto: ...
        path, _, fragment = target.partition("#")
        path = unquote(path)
        if path.startswith("/"):
            found.append(f"{target}: an absolute path; link relative to {md} instead")
            continue
        resolved = os.path.normpath((here / path).as_posix()) if path else md
        resolved = Path(resolved).as_posix()
        if "shared/" in path or resolved == ".." or resolved.startswith("../"):
            found.append(f"{target}: points outside the repository (a clone does not have "
                         f"it; describe it in docs/ and link there)")
            continue
        if resolved not in FILES and resolved.rstrip("/") not in DIRS:
            found.append(f"{target}: no such file in the repository ({resolved})")
            continue
        if fragment and resolved.endswith(".md"):
            if fragment not in anchors((ROOT / resolved).read_text(encoding="utf-8")):
                found.append(f"{target}: {resolved} has no section with the anchor "
                             f"#{fragment}")
    return found


def test_the_repository_has_markdown_to_check():
    assert "README.md" in MARKDOWN and len(MARKDOWN) > 3, MARKDOWN


@pytest.mark.parametrize("md", MARKDOWN)
def test_every_relative_link_resolves_inside_the_repository(md):
    found = problems(md)
    assert not found, f"{md}:\n  " + "\n  ".join(found)


@pytest.mark.parametrize("md", MARKDOWN)
def test_no_markdown_sends_users_to_the_working_specs(md):
    """Not even as plain text: the specs are not part of the repository."""
    lines = (ROOT / md).read_text(encoding="utf-8").splitlines()
    hits = [n for n, line in enumerate(lines, 1) if "shared/spec" in line]
    assert not hits, f"{md} names shared/spec on lines {hits}; point at docs/ instead"


def test_every_docs_page_is_linked_from_the_readme_or_the_docs_index():
    pages = {f for f in FILES if f.startswith("docs/") and f.endswith(".md")}
    linked = set()
    for md in ("README.md", "docs/README.md"):
        if md in FILES:
            here = Path(md).parent
            for target in links((ROOT / md).read_text(encoding="utf-8")):
                path = unquote(target.partition("#")[0])
                if path and not _SCHEME.match(path):
                    linked.add(Path(os.path.normpath((here / path).as_posix())).as_posix())
    assert pages, "docs/ has no Markdown pages"
    assert pages <= linked, f"not linked from README.md or docs/README.md: {sorted(pages - linked)}"


def test_the_link_checker_catches_what_it_must():
    """The checker itself, on made-up text: outside links, missing files, bad anchors."""
    text = ("[a](../shared/spec/method.md) [b](README.md#no-such-heading) "
            "![c](experiments/results/scenario_f.gif) [d](https://example.org/x) "
            "`[e](ignored.md)` [f](docs/)\n\n[g]: nowhere.md\n<img src=\"../x.png\">\n"
            "```\n[h](also_ignored.md)\n```\n")
    assert links(text) == ["../shared/spec/method.md", "README.md#no-such-heading",
                           "experiments/results/scenario_f.gif", "https://example.org/x",
                           "docs/", "nowhere.md", "../x.png"]
    assert anchors("# The robot's physics (`simulate`)\n## A\n## A\n") == {
        "the-robots-physics-simulate", "a", "a-1"}
