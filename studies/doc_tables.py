"""The tables of docs/ written from data: one study, one set of numbers.

Every table in a page of ``docs/`` sits between two markers. A *results* table names the CSV
under ``docs/data/`` it is written from (and, optionally, its columns' alignment: ``l`` left,
``r`` right, ``c`` centred)::

    <!-- table: comparison/panda.csv align=lrrrrrr -->
    | algorithm | hv at equal evaluations | ... |
    |---|--:|...|
    | agemoea | 1.124 (0.003) | ... |
    <!-- /table -->

Under each results table a caption names its provenance, from ``docs/data/provenance.toml``
(one entry per CSV): the reference set its normalised numbers are computed against, the
normalisation, and the commit at which its numbers were first recorded in the docs::

    *Reference set: fixed: robot-v2, coco-v2 normalisation · recorded at commit 418bf72.*

A study that writes new numbers into a CSV updates its entry too (the commit is the one that
first holds the new numbers); the check refuses a results table without a valid entry.

A table of definitions (settings, names, file layouts: nothing measured) is marked
``<!-- table: definitions -->`` instead, so that every table has been classified and a new
results table cannot slip in unmarked. The CSVs hold the cells as printed (strings: the study
scripts format the numbers when they write them), so a page quoting a study and the study's
own page render the same file and cannot disagree.

    python studies/doc_tables.py            # rewrite every results table from its CSV
    python studies/doc_tables.py --check    # exit 1 naming each table that differs
    python studies/doc_tables.py --adopt docs/suite.md 3 suite/speed.csv --reference none
                                            # move the 4th unmarked table of a page to a CSV

``tests/test_doc_tables.py`` runs the check.
"""

from __future__ import annotations

import argparse
import csv
import io
import re
import subprocess
import sys
import tomllib
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

#: the documentation folder and the data folder of its results tables
DOCS = Path(__file__).resolve().parent.parent / "docs"
DATA = DOCS / "data"

PROVENANCE = "provenance.toml"
DEFINITIONS = "definitions"
#: what a provenance entry's ``normalisation`` may be (docs/references.md, docs/indicators.md)
NORMALISATIONS = ("coco-v2", "union-min-max", "none")
_COMMIT = re.compile(r"^[0-9a-f]{7}$")
_OPEN = re.compile(r"^<!-- table: (?P<what>\S+)(?: align=(?P<align>[lrc]+))? -->$")
_CLOSE = "<!-- /table -->"
_RULE = re.compile(r"^\|(?:\s*:?-+:?\s*\|)+$")
_ALIGN = {"l": "---", "r": "--:", "c": ":-:"}


@dataclass(frozen=True)
class Block:
    """One marked table of a page: its source (a CSV path under DATA, or DEFINITIONS), the
    alignment letters (empty: all left), and the lines of the page it spans (``start`` is
    the opening marker, ``stop`` the closing one)."""

    page: Path
    what: str
    align: str
    start: int
    stop: int
    indent: str = ""

    @property
    def where(self) -> str:
        return f"{self.page.relative_to(DOCS)}:{self.start + 1}"


def blocks(page: Path, lines: list[str]) -> Iterator[Block]:
    """The marked tables of ``page`` (its ``lines``); ``ValueError`` names an unclosed one."""
    i = 0
    while i < len(lines):
        found = _OPEN.match(lines[i].strip())
        if found:
            stop = next((j for j in range(i + 1, len(lines)) if lines[j].strip() == _CLOSE), None)
            if stop is None:
                raise ValueError(f"{page.relative_to(DOCS)}:{i + 1}: table marker never closed")
            indent = lines[i][: len(lines[i]) - len(lines[i].lstrip())]
            yield Block(page, found["what"], found["align"] or "", i, stop, indent)
            i = stop
        i += 1


def unmarked(lines: list[str]) -> list[int]:
    """The first line of every table of ``lines`` (indented ones too) outside the markers."""
    inside, out = False, []
    for i, raw in enumerate(lines):
        line = raw.strip()
        if _OPEN.match(line):
            inside = True
        elif line == _CLOSE:
            inside = False
        elif (
            not inside and _RULE.match(line) and i > 0 and lines[i - 1].strip().startswith("|")
        ):  # a header row above a rule row
            out.append(i - 1)
    return out


def split_row(line: str) -> list[str]:
    """The cells of one Markdown table row (``\\|`` is a literal bar inside a cell)."""
    body = line.strip()
    if not (body.startswith("|") and body.endswith("|")):
        raise ValueError(f"not a table row: {line!r}")
    cells = re.split(r"(?<!\\)\|", body[1:-1])
    return [c.strip() for c in cells]


def render(rows: list[list[str]], align: str = "") -> list[str]:
    """The Markdown lines of a table: ``rows[0]`` is the header; ``align`` one letter per
    column (empty: every column left)."""
    width = len(rows[0])
    letters = align or "l" * width
    if len(letters) != width or any(len(r) != width for r in rows):
        raise ValueError(f"a table of {width} columns with alignment {align!r} and ragged rows")
    rule = "|" + "|".join(_ALIGN[a] for a in letters) + "|"
    lines = ["| " + " | ".join(rows[0]) + " |", rule]
    lines += ["| " + " | ".join(r) + " |" for r in rows[1:]]
    return [line.replace("|  |", "| |") for line in lines]


def read_csv(path: Path) -> list[list[str]]:
    with path.open(newline="", encoding="utf-8") as f:
        return [list(row) for row in csv.reader(f)]


def write_csv(path: Path, rows: list[list[str]]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerows(rows)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(buffer.getvalue(), encoding="utf-8")
    tmp.replace(path)


def pages() -> list[Path]:
    return sorted(DOCS.rglob("*.md"))


def provenance() -> dict[str, dict[str, str]]:
    """The entries of ``DATA/provenance.toml`` by CSV path (relative to ``DATA``)."""
    path = DATA / PROVENANCE
    if not path.is_file():
        return {}
    with path.open("rb") as f:
        return {k: dict(v) for k, v in tomllib.load(f).items()}


def check_entry(what: str, entry: dict[str, str]) -> None:
    """``ValueError`` naming the field of ``what``'s provenance that is missing or not allowed."""
    for name in ("reference", "normalisation", "commit"):
        if not isinstance(entry.get(name), str) or not entry[name]:
            raise ValueError(f'{PROVENANCE}: [{what!r}] needs {name} = "..."')
    reference = entry["reference"]
    kinds = ("none", "analytic", "experiment union")
    if reference not in kinds and not reference.startswith("fixed: "):
        raise ValueError(
            f"{PROVENANCE}: [{what!r}] reference = {reference!r}; use one of "
            f"{', '.join(kinds)} or 'fixed: <collection>'"
        )
    if entry["normalisation"] not in NORMALISATIONS:
        raise ValueError(
            f"{PROVENANCE}: [{what!r}] normalisation = {entry['normalisation']!r}; use one "
            f"of {', '.join(NORMALISATIONS)}"
        )
    if not _COMMIT.match(entry["commit"]):
        raise ValueError(
            f"{PROVENANCE}: [{what!r}] commit = {entry['commit']!r}; give 7 lower-case hex digits"
        )


def caption(entry: dict[str, str]) -> str:
    """The line under a results table: its reference set, normalisation and commit."""
    where = f"recorded at commit {entry['commit']}"
    if entry["reference"] == "none":
        return f"*No reference set: nothing in this table is normalised · {where}.*"
    scale = entry["normalisation"]
    return f"*Reference set: {entry['reference']}, {scale} normalisation · {where}.*"


def expected(block: Block, sources: dict[str, dict[str, str]] | None = None) -> list[str]:
    """The lines a results block must have: the table from its CSV, a blank line, and the
    caption from its provenance entry (``sources``: :func:`provenance`, read when omitted)."""
    path = DATA / block.what
    if not path.is_file():
        raise ValueError(f"{block.where}: {path.relative_to(DOCS)} does not exist")
    entries = provenance() if sources is None else sources
    if block.what not in entries:
        raise ValueError(f"{block.where}: data/{block.what} has no entry in data/{PROVENANCE}")
    check_entry(block.what, entries[block.what])
    lines = [*render(read_csv(path), block.align), "", caption(entries[block.what])]
    return [block.indent + line if line else line for line in lines]


def problems() -> list[str]:
    """Every table that is unmarked or differs from its CSV, and every CSV no table uses."""
    found, used = [], set()
    sources = provenance()
    for page in pages():
        lines = page.read_text(encoding="utf-8").split("\n")
        found += [f"{page.relative_to(DOCS)}:{i + 1}: table not marked" for i in unmarked(lines)]
        for b in blocks(page, lines):
            if b.what == DEFINITIONS:
                continue
            used.add(b.what)
            try:
                want = expected(b, sources)
            except ValueError as exc:
                found.append(str(exc))
                continue
            if _body(lines, b) != want:
                found.append(f"{b.where}: the table differs from data/{b.what}")
    stray = sorted(str(p.relative_to(DATA)) for p in DATA.rglob("*.csv")) if DATA.is_dir() else []
    found += [f"data/{p}: no table renders it" for p in stray if p not in used]
    found += [f"data/{PROVENANCE}: [{w!r}] names no table's CSV" for w in sources if w not in used]
    return found


def rewrite() -> list[Path]:
    """Write every results table from its CSV; the pages that changed."""
    changed = []
    sources = provenance()
    for page in pages():
        text = page.read_text(encoding="utf-8")
        lines = text.split("\n")
        for b in reversed(list(blocks(page, lines))):
            if b.what != DEFINITIONS:
                top, bottom = _padding(lines, b)
                lines[b.start + 1 + top : b.stop - bottom] = expected(b, sources)
        new = "\n".join(lines)
        if new != text:
            page.write_text(new, encoding="utf-8")
            changed.append(page)
    return changed


def adopt(
    page: Path,
    index: int,
    what: str,
    reference: str | None = None,
    normalisation: str = "coco-v2",
    commit: str | None = None,
) -> None:
    """Mark the ``index``-th unmarked table of ``page``: as definitions, or as results
    written to ``DATA/what`` (its cells as they stand, its alignment kept) with a provenance
    entry: ``reference`` (required for results; ``"none"`` sets the normalisation to none),
    ``normalisation``, ``commit`` (default: HEAD's)."""
    entry: dict[str, str] = {}
    if what != DEFINITIONS:
        if reference is None:
            raise ValueError(f"adopting {what!r} as results needs its reference set (--reference)")
        entry = {
            "reference": reference,
            "normalisation": "none" if reference == "none" else normalisation,
            "commit": commit or _head(),
        }
        check_entry(what, entry)
    lines = page.read_text(encoding="utf-8").split("\n")
    starts = unmarked(lines)
    if not 0 <= index < len(starts):
        raise ValueError(f"{page}: table index {index} not in 0..{len(starts) - 1}")
    start = starts[index]
    indent = lines[start][: len(lines[start]) - len(lines[start].lstrip())]
    stop = start
    while stop < len(lines) and lines[stop].strip().startswith("|"):
        stop += 1
    table = [line.strip() for line in lines[start:stop]]
    if what == DEFINITIONS:
        opening = f"<!-- table: {DEFINITIONS} -->"
    else:
        rows = [split_row(table[0])] + [split_row(r) for r in table[2:]]
        letters = "".join(_letter(c) for c in split_row(table[1]))
        align = "" if set(letters) == {"l"} else letters
        write_csv(DATA / what, rows)
        _add_provenance(what, entry)
        table = [*render(rows, align), "", caption(entry)]
        opening = f"<!-- table: {what}" + (f" align={align}" if align else "") + " -->"
    lines[start:stop] = [indent + line if line else line for line in (opening, *table, _CLOSE)]
    page.write_text("\n".join(lines), encoding="utf-8")


def _head() -> str:
    out = subprocess.run(
        ["git", "rev-parse", "--short=7", "HEAD"],
        cwd=DOCS,
        capture_output=True,
        text=True,
        check=True,
        timeout=30,
    )
    return out.stdout.strip()


def _add_provenance(what: str, entry: dict[str, str]) -> None:
    path = DATA / PROVENANCE
    text = path.read_text(encoding="utf-8") if path.is_file() else ""
    fields = "".join(f'{k} = "{v}"\n' for k, v in entry.items())
    path.write_text(f'{text.rstrip()}\n\n["{what}"]\n{fields}'.lstrip(), encoding="utf-8")


def _padding(lines: list[str], b: Block) -> tuple[int, int]:
    """The blank lines after the opening and before the closing marker (inside an
    admonition a marker needs one, or Markdown reads it into the table's paragraph)."""
    inner = lines[b.start + 1 : b.stop]
    top = next((i for i, line in enumerate(inner) if line.strip()), len(inner))
    bottom = next((i for i, line in enumerate(reversed(inner)) if line.strip()), len(inner))
    return top, bottom


def _body(lines: list[str], b: Block) -> list[str]:
    top, bottom = _padding(lines, b)
    return lines[b.start + 1 + top : b.stop - bottom]


def _letter(rule: str) -> str:
    if rule.startswith(":") and rule.endswith(":"):
        return "c"
    return "r" if rule.endswith(":") else "l"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only compare; exit 1 on a change")
    parser.add_argument(
        "--adopt", nargs=3, metavar=("PAGE", "INDEX", "CSV"), help="mark an unmarked table"
    )
    parser.add_argument(
        "--reference", help="with --adopt: the table's reference set (none, analytic, ...)"
    )
    parser.add_argument(
        "--normalisation", default="coco-v2", choices=NORMALISATIONS, help="with --adopt"
    )
    parser.add_argument("--commit", help="with --adopt: where its numbers come from (HEAD)")
    args = parser.parse_args(argv)
    if args.adopt:
        page, index, what = args.adopt
        try:
            adopt(
                Path(page).resolve(),
                int(index),
                what,
                args.reference,
                args.normalisation,
                args.commit,
            )
        except ValueError as exc:
            parser.error(str(exc))
        return 0
    if args.check:
        found = problems()
        for line in found:
            print(line, file=sys.stderr)
        return 1 if found else 0
    for page in rewrite():
        print(f"rewrote {page.relative_to(DOCS)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
