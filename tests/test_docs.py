"""The documentation: links resolve, `§` citations resolve, nothing cites a file outside the
project, the README stays short, and the site builds with warnings as errors, offline."""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
import unicodedata
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
README = ROOT / "README.md"
#: the README's limit in bytes (issue 16: "README ≤ 12 KB")
README_MAX_BYTES = 12_000
#: the two commands a newcomer types first; CI checks that the README shows the test command
FIRST_COMMANDS = (
    "python3 -m venv .venv && . .venv/bin/activate && pip install -e '.[dev]' && bench run",
    "python -m pytest",
)
#: folders that are not the project's own text
SKIP_DIRS = {".git", ".venv", "venv", "results", "site", "build", "dist", "node_modules"}
SCANNED_SUFFIXES = {".py", ".md", ".toml", ".yml", ".yaml", ".cfg", ".txt"}

FENCE = re.compile(r"^(\s*)(```|~~~).*?^\1\2[ \t]*$", re.M | re.S)
CODE_SPAN = re.compile(r"(`+)(?:(?!\1).)+?\1", re.S)
LINK = re.compile(r"!?\[(?:[^\]\[]|\[[^\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
HEADING = re.compile(r"^(#{1,6})\s+(.+?)\s*#*\s*$", re.M)
#: `docs/<page>.md §N`, `docs/<page>.md §N–§M`, with or without backticks around the path
CITATION = re.compile(r"docs/([\w./-]+?\.md)`{0,2}\s*§(\d+)(?:\s*[–-]\s*§?(\d+))?")
PAGE_MENTION = re.compile(r"(?<![\w./-])docs/([\w./-]+?\.md)\b")
SECTION_HEADING = re.compile(r"^#{1,6}\s+§(\d+)\b", re.M)


def _project_files(suffixes: set[str]) -> list[Path]:
    out = []
    for folder, dirs, files in os.walk(ROOT):
        dirs[:] = [
            d
            for d in dirs
            if d not in SKIP_DIRS and not d.startswith(".") and not d.endswith(".egg-info")
        ]
        for name in files:
            path = Path(folder) / name
            if path.suffix in suffixes:
                out.append(path)
    ci = ROOT / ".ci" / "run"
    if ci.is_file():
        out.append(ci)
    return sorted(out)


def _markdown_files() -> list[Path]:
    return [README, *sorted(DOCS.rglob("*.md"))]


def _prose(text: str) -> str:
    """Markdown without fenced blocks and code spans (links there are not links)."""
    return CODE_SPAN.sub("", FENCE.sub("", text))


def _slug(heading: str) -> str:
    """The anchor MkDocs (Python-Markdown's toc) gives a heading."""
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # a link's text stays
    text = re.sub(r"<[^>]+>", "", text).replace("`", "").replace("*", "")
    text = unicodedata.normalize("NFKD", text).encode("ascii", "ignore").decode("ascii")
    text = re.sub(r"[^\w\s-]", "", text).strip().lower()
    return re.sub(r"[-\s]+", "-", text)


@cache
def _anchors(path: Path) -> frozenset[str]:
    seen: dict[str, int] = {}
    out = set()
    for match in HEADING.finditer(FENCE.sub("", path.read_text(encoding="utf-8"))):
        slug = _slug(match.group(2))
        n = seen.get(slug, 0)
        seen[slug] = n + 1
        out.add(slug if n == 0 else f"{slug}_{n}")
    return frozenset(out)


def _line(text: str, pos: int) -> int:
    return text.count("\n", 0, pos) + 1


def _rel(path: Path) -> str:
    return str(path.relative_to(ROOT))


def test_readme_is_short_and_opens_with_the_two_commands() -> None:
    size = README.stat().st_size
    assert size <= README_MAX_BYTES, f"README.md is {size} bytes; move text into docs/"
    text = README.read_text(encoding="utf-8")
    first = re.search(r"^```bash\n(.*?)^```", text, re.M | re.S)
    assert first is not None, "README.md has no bash block"
    assert tuple(first.group(1).strip().splitlines()) == FIRST_COMMANDS, (
        "the README's first bash block must be exactly the two commands a newcomer types"
    )


def test_every_relative_link_resolves() -> None:
    broken = []
    for page in _markdown_files():
        text = page.read_text(encoding="utf-8")
        prose = _prose(text)
        for match in LINK.finditer(prose):
            target = match.group(1)
            if re.match(r"^[a-z][a-z0-9+.-]*:", target, re.I):  # http:, mailto:, ...
                continue
            where = f"{_rel(page)}: ({target})"
            path_part, _, anchor = target.partition("#")
            dest = (page.parent / path_part).resolve() if path_part else page
            if not dest.exists():
                broken.append(f"{where}: no file {dest}")
                continue
            if anchor and dest.suffix == ".md" and anchor not in _anchors(dest):
                broken.append(f"{where}: no heading with anchor #{anchor} in {_rel(dest)}")
    assert not broken, "broken links:\n" + "\n".join(broken)


def test_slug_follows_mkdocs() -> None:
    assert _slug("§4 Inverse kinematics with the null-space joint-limit term") == (
        "4-inverse-kinematics-with-the-null-space-joint-limit-term"
    )
    assert _slug("Grid convergence — `bench convergence`") == "grid-convergence-bench-convergence"


def test_the_specification_has_sections_1_to_9() -> None:
    found = [int(n) for n in SECTION_HEADING.findall((DOCS / "spec.md").read_text("utf-8"))]
    assert found == list(range(1, 10)), f"docs/spec.md § headings: {found}"


def test_every_section_citation_resolves() -> None:
    """Every `docs/<page>.md §N` (or §N–§M) in the project's code and text names a page that
    exists and has a heading that starts with §N."""
    bad, count = [], 0
    for path in _project_files({".py", ".md"}):
        text = path.read_text(encoding="utf-8", errors="replace")
        for match in CITATION.finditer(text):
            count += 1
            page = DOCS / match.group(1)
            where = f"{_rel(path)}:{_line(text, match.start())}: {match.group(0)!r}"
            if not page.is_file():
                bad.append(f"{where}: no page {_rel(page)}")
                continue
            first = int(match.group(2))
            last = int(match.group(3)) if match.group(3) else first
            sections = {int(n) for n in SECTION_HEADING.findall(page.read_text("utf-8"))}
            missing = [n for n in range(first, last + 1) if n not in sections]
            if missing or last < first:
                bad.append(f"{where}: {_rel(page)} has no heading § {missing or [first, last]}")
    assert not bad, "unresolved citations:\n" + "\n".join(bad)
    assert count > 0, "no `docs/<page>.md §N` citation found: is the pattern still right?"


def test_every_mentioned_docs_page_exists() -> None:
    bad = []
    for path in _project_files({".py", ".md", ".toml"}):
        text = path.read_text(encoding="utf-8", errors="replace")
        for match in PAGE_MENTION.finditer(text):
            if not (DOCS / match.group(1)).is_file():
                bad.append(f"{_rel(path)}:{_line(text, match.start())}: docs/{match.group(1)}")
    assert not bad, "mentions of missing pages:\n" + "\n".join(bad)


def test_nothing_cites_a_file_outside_the_project() -> None:
    """The specification and the reference values live in docs/; the project never cites the
    folder they were first written in, nor a bare "spec §N"."""
    own = Path(__file__).resolve()
    outside = re.compile(r"shared/|(?<![\w/.])spec §")
    bad = []
    for path in _project_files(SCANNED_SUFFIXES):
        if path.resolve() == own:  # this file's patterns
            continue
        text = path.read_text(encoding="utf-8", errors="replace")
        for match in outside.finditer(text):
            line = text.splitlines()[_line(text, match.start()) - 1].strip()
            bad.append(f"{_rel(path)}:{_line(text, match.start())}: {line[:100]}")
    assert not bad, "cite docs/spec.md §N or docs/reference-values.md instead:\n" + "\n".join(bad)


def test_the_site_builds_strict_and_offline(tmp_path: Path) -> None:
    """`mkdocs build --strict` (every warning an error: broken links and anchors, pages left
    out of the navigation, docstrings mkdocstrings cannot render) into a temporary folder, and
    the pages load nothing from the network."""
    missing = [m for m in ("mkdocs", "mkdocstrings_handlers.python") if not _importable(m)]
    if missing:
        if os.environ.get("CI") == "true":
            pytest.fail(f"CI=true but {missing} cannot be imported: install '.[dev]'")
        pytest.skip(f"{missing} missing: pip install 'mkdocs>=1.6,<2' 'mkdocstrings[python]'")
    site = tmp_path / "site"
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    proc = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(site)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    log = proc.stdout + proc.stderr
    assert proc.returncode == 0, f"mkdocs build --strict failed:\n{log}"
    assert "WARNING" not in log, log
    assert (site / "index.html").is_file() and (site / "api.html").is_file()
    remote = re.compile(
        r"<(?:script|img)\b[^>]*\bsrc=\"(?:https?:)?//|<link\b[^>]*\bhref=\"(?:https?:)?//"
    )
    fetched = [
        _rel_site(page, site) for page in site.rglob("*.html") if remote.search(page.read_text())
    ]
    assert not fetched, f"pages that load remote assets: {fetched}"
    api = (site / "api.html").read_text(encoding="utf-8")
    for name in ("benchmark.api.run_experiment", "benchmark.results.Results", "problems.register"):
        assert f'id="{name}"' in api, f"the API reference lacks {name}"


def _rel_site(page: Path, site: Path) -> str:
    return str(page.relative_to(site))


def _importable(module: str) -> bool:
    try:
        return importlib.util.find_spec(module) is not None
    except ModuleNotFoundError:
        return False
