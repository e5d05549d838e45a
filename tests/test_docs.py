"""The README stays a front page and the docs/ pages hold together: every relative link (and its
#anchor) in README.md, docs/*.md, reference/README.md and the config's comments points at something
that exists, every page says in its first line under the title what it covers, and tables stay short."""
import re

import pytest

from conftest import ROOT

README = ROOT / "README.md"
PAGES = sorted((ROOT / "docs").glob("*.md"))
LINKED = [README, *PAGES, ROOT / "reference" / "README.md"]
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")
ANCHOR = re.compile(r'<a id="([^"]+)"></a>')


def slug(heading):
    """GitHub's anchor of a markdown heading."""
    text = heading.strip().lower().replace("`", "")
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def anchors(path):
    """Anchors a markdown file defines: its headings' slugs and explicit <a id>s."""
    text = path.read_text()
    heads = {slug(line.lstrip("#")) for line in text.splitlines() if line.startswith("#")}
    return heads | set(ANCHOR.findall(text))


def prose_lines(path):
    """(line number, line) outside fenced code blocks."""
    fenced = False
    for n, line in enumerate(path.read_text().splitlines(), 1):
        if line.startswith("```"):
            fenced = not fenced
        elif not fenced:
            yield n, line


def test_slug_follows_github():
    assert slug("Rolling at a turning wall (`[numerics] wall_spin`)") == "rolling-at-a-turning-wall-numerics-wall_spin"
    assert slug("The rig's assumptions, one at a time") == "the-rigs-assumptions-one-at-a-time"


def test_readme_is_a_front_page():
    lines = README.read_text().splitlines()
    assert len(lines) <= 200
    assert [n for n, line in enumerate(lines, 1) if len(line) > 120] == []
    top = "\n".join(lines[:10])
    assert "./run_all.sh" in top and "./run_tests.sh" in top


def test_readme_links_every_docs_page():
    linked = {(README.parent / t.split("#")[0]).resolve() for t in LINK.findall(README.read_text())}
    assert PAGES and [p.name for p in PAGES if p.resolve() not in linked] == []


@pytest.mark.parametrize("path", LINKED, ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_resolve(path):
    bad = []
    for n, line in prose_lines(path):
        for target in LINK.findall(line):
            if re.match(r"[a-z]+:", target):
                continue
            file, _, frag = target.partition("#")
            dest = (path.parent / file).resolve() if file else path
            if not dest.exists():
                bad.append((n, target, "no such file"))
            elif frag and dest.suffix == ".md" and frag not in anchors(dest):
                bad.append((n, target, "no such anchor"))
    assert bad == []


@pytest.mark.parametrize("path", PAGES, ids=lambda p: p.name)
def test_page_says_what_it_covers_and_keeps_tables_short(path):
    lines = [line for line in path.read_text().splitlines() if line.strip()]
    assert lines[0].startswith("# ") and lines[1].startswith("What this page covers:")
    long_prose, wide = [], []
    for n, line in prose_lines(path):
        if line.startswith("|"):
            cells = line.strip().strip("|").replace("\\|", "/").split("|")
            if len(cells) > 8 or max(len(c.strip()) for c in cells) > 150:
                wide.append(n)
        elif len(line) > 120:
            long_prose.append(n)
    assert (long_prose, wide) == ([], [])


def test_config_comments_point_at_existing_pages():
    targets = set(re.findall(r"docs/[\w.]+\.md", (ROOT / "config" / "study.toml").read_text()))
    assert targets and [t for t in sorted(targets) if not (ROOT / t).exists()] == []
