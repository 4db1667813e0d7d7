"""The repository holds its own science: citations point into docs/ and tests/, and they resolve.

Code, tests, scenarios and the README cite sections of the project's documentation as
``docs/<folder>/<page>.md#<anchor>``, and the tests that check a claim by their path
(``tests/<folder>/test_<topic>.py``). These tests check that every cited test file exists
(tests move between folders: a citation must move with them), that every docs citation names a
page that exists and a heading of that page (the anchor is the heading's GitHub-style slug, the one
the docs build gives it: ``myst_heading_anchors`` with MyST's default slug function), and that
the development notes the model was worked out from are named nowhere but in the one
paragraph that says where the material came from (``docs/reference/design.md``).
"""

from __future__ import annotations

import re
import shutil
import subprocess
from functools import cache
from pathlib import Path

import pytest
from _support import ROOT

DOCS = ROOT / "docs"

#: Names of the notes outside the repository. Written with a character class so that this
#: file does not match its own search.
OUTSIDE_NOTES = r"MODEL[.]md|EQUATIONS[.]md|shared[/]"
#: The one place allowed to name them: a page and the heading of its provenance section.
PROVENANCE_PAGE = "docs/reference/design.md"
PROVENANCE_HEADING = "Where the material came from"

CITATION = re.compile(r"docs/(?:[\w.-]+/)*[\w.-]+\.md(?:#[\w-]+)?")
#: A test file by its path from the repository root (not a path that merely ends so).
TEST_CITATION = re.compile(r"(?<![\w./-])tests/(?:[\w.-]+/)*[\w.-]+\.py")
_SLUG_DROP = re.compile(r"[^\w\u4e00-\u9fff\- ]")


def github_slug(title: str) -> str:
    """MyST's default heading slug (``myst_parser.slugs.github_slugify``): lower case,
    spaces to hyphens, every other character that is not a word character dropped."""
    return _SLUG_DROP.sub("", title.lower().replace(" ", "-"))


def _headings(text: str) -> list[tuple[int, int, str]]:
    """(line number, level, title) of every Markdown heading outside fenced code blocks."""
    out = []
    fence: str | None = None
    for i, line in enumerate(text.splitlines(), start=1):
        stripped = line.lstrip()
        if stripped.startswith(("```", "~~~")):
            mark = stripped[:3]
            if fence is None:
                fence = mark
            elif mark == fence:
                fence = None
            continue
        if fence is None:
            m = re.match(r"^(#{1,6})\s+(.*?)\s*#*\s*$", line)
            if m:
                out.append((i, len(m.group(1)), m.group(2)))
    return out


@cache
def _anchors(page: Path) -> frozenset[str]:
    return frozenset(github_slug(title) for _, _, title in _headings(page.read_text("utf-8")))


def _git(*args: str) -> list[str]:
    if shutil.which("git") is None or not (ROOT / ".git").exists():
        pytest.skip("not a git checkout")
    done = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, check=False)
    if done.returncode not in (0, 1):  # 1: git grep found nothing
        pytest.fail(f"git {' '.join(args)} failed: {done.stderr.strip()}")
    return done.stdout.splitlines()


def _text_files() -> list[Path]:
    files = []
    for name in _git("ls-files"):
        path = ROOT / name
        if path.suffix in {".py", ".md", ".yaml", ".yml", ".toml", ".txt", ".cfg"} or (
            name.startswith(".ci/")
        ):
            if path.is_file():
                files.append(path)
    return files


def test_the_outside_notes_are_named_only_where_the_material_came_from() -> None:
    hits = _git("grep", "-n", "-E", OUTSIDE_NOTES)
    provenance = ROOT / PROVENANCE_PAGE
    lines = provenance.read_text("utf-8").splitlines()
    heads = _headings("\n".join(lines))
    start = next(n for n, _, t in heads if t == PROVENANCE_HEADING)
    end = next((n for n, _, _ in heads if n > start), len(lines) + 1)
    allowed = {n for n in range(start + 1, end)}
    for hit in hits:
        if hit.startswith("Binary file"):
            pytest.fail(f"{hit} (a committed binary still names the notes: regenerate it)")
        name, line_no, _ = hit.split(":", 2)
        assert name == PROVENANCE_PAGE and int(line_no) in allowed, (
            f"{name}:{line_no} names a note outside the repository; cite a docs section "
            "(docs/<folder>/<page>.md#<anchor>) instead"
        )
    # The provenance paragraph does say where the material came from.
    paragraph = " ".join(lines[start:end])
    assert "paper" in paragraph and "never part of the repository" in paragraph


def test_every_cited_docs_section_exists() -> None:
    cited = 0
    missing = []
    for path in _text_files():
        text = path.read_text("utf-8", errors="replace")
        for match in CITATION.finditer(text):
            cited += 1
            page, _, anchor = match.group(0).partition("#")
            target = ROOT / page
            where = f"{path.relative_to(ROOT)}: {match.group(0)}"
            if page.startswith("docs/_generated/"):
                # Written by the docs build itself (docs/_ext), which fails if it cannot
                # write them; on a clean checkout they do not exist before the build.
                continue
            if not target.is_file():
                missing.append(f"{where} (no such page)")
            elif anchor and anchor not in _anchors(target):
                missing.append(f"{where} (no heading with that anchor)")
    assert not missing, "\n".join(missing)
    assert cited > 50  # the sweep replaced about a hundred citations; this finds them


def test_every_cited_test_file_exists() -> None:
    cited = 0
    missing = []
    for path in _text_files():
        text = path.read_text("utf-8", errors="replace")
        for match in TEST_CITATION.finditer(text):
            cited += 1
            if not (ROOT / match.group(0)).is_file():
                missing.append(f"{path.relative_to(ROOT)}: {match.group(0)} (no such file)")
    assert not missing, "\n".join(missing)
    assert cited > 50  # docs/ and dropsim/ cite about eighty of them; this finds them


def test_github_slug_matches_the_docs_build() -> None:
    # MyST's own slug corpus, for the shapes our headings take.
    assert github_slug("Fig. 5 case") == "fig-5-case"
    assert github_slug("Why it differs from 16.8 m") == "why-it-differs-from-168-m"
    assert github_slug("Eq. 35 input scale") == "eq-35-input-scale"
    myst = pytest.importorskip("myst_parser.slugs")
    for title in ("Fig. 5 case", "Why it differs from 16.8 m", "Same seed, same results"):
        assert github_slug(title) == myst.github_slugify(title)


def test_every_docs_page_has_one_title() -> None:
    for page in sorted(DOCS.rglob("*.md")):
        if "_build" in page.parts or "_generated" in page.parts:
            continue
        heads = _headings(page.read_text("utf-8"))
        titles = [t for _, level, t in heads if level == 1]
        assert len(titles) == 1, f"{page.relative_to(ROOT)}: expected one '# Title', got {titles}"
        assert heads[0][1] == 1, f"{page.relative_to(ROOT)}: the page must begin with its title"
