"""The tables of docs/ are written from the CSVs under docs/data/ (studies/doc_tables.py):
every table is marked, every results table equals its CSV, and the check fails on a changed
cell, an unmarked table or a CSV no page uses."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from studies import doc_tables


def test_every_table_in_docs_is_marked_and_equals_its_csv() -> None:
    assert doc_tables.problems() == []
    used = [
        b.what
        for page in doc_tables.pages()
        for b in doc_tables.blocks(page, page.read_text(encoding="utf-8").split("\n"))
        if b.what != doc_tables.DEFINITIONS
    ]
    assert len(used) >= 40  # the results tables of the pages, one CSV each at least


@pytest.fixture
def docs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    copy = tmp_path / "docs"
    shutil.copytree(doc_tables.DOCS, copy)
    monkeypatch.setattr(doc_tables, "DOCS", copy)
    monkeypatch.setattr(doc_tables, "DATA", copy / "data")
    return copy


def test_a_changed_number_is_found_and_rewritten_from_the_csv(docs: Path) -> None:
    csv = docs / "data" / "suite" / "the-aggregate-verdict-runtimes-across-th.csv"
    rows = doc_tables.read_csv(csv)
    rows[1][1] = "9.999"
    doc_tables.write_csv(csv, rows)
    (found,) = doc_tables.problems()
    assert found.startswith("suite.md:") and found.endswith(
        "differs from data/suite/the-aggregate-verdict-runtimes-across-th.csv"
    )
    assert doc_tables.rewrite() == [docs / "suite.md"]
    assert doc_tables.problems() == []
    assert "| 9.999 |" in (docs / "suite.md").read_text(encoding="utf-8")


def test_an_unmarked_table_and_a_stray_csv_are_found(docs: Path) -> None:
    page = docs / "install.md"
    page.write_text(page.read_text() + "\n| a | b |\n|---|--:|\n| x | 1 |\n", encoding="utf-8")
    doc_tables.write_csv(docs / "data" / "nobody.csv", [["a"], ["1"]])
    found = doc_tables.problems()
    assert any(f.startswith("install.md:") and f.endswith("table not marked") for f in found)
    assert "data/nobody.csv: no table renders it" in found
    (docs / "data" / "nobody.csv").unlink()
    index = len(doc_tables.unmarked(page.read_text().split("\n"))) - 1
    doc_tables.adopt(page, index, "install/new.csv", "none", commit="0123abc")
    assert doc_tables.problems() == []
    assert doc_tables.provenance()["install/new.csv"]["normalisation"] == "none"
    assert (
        "*No reference set: nothing in this table is normalised · recorded at commit 0123abc.*"
        in page.read_text()
    )
    assert doc_tables.read_csv(docs / "data" / "install" / "new.csv") == [["a", "b"], ["x", "1"]]
    assert "<!-- table: install/new.csv align=lr -->" in page.read_text()


def test_rows_round_trip_with_empty_cells_and_escaped_bars() -> None:
    rows = [["", "a \\| b", "c"], ["x", "", "1"]]
    lines = doc_tables.render(rows, "lrc")
    assert lines == ["| | a \\| b | c |", "|---|--:|:-:|", "| x | | 1 |"]
    assert [doc_tables.split_row(line) for line in (lines[0], lines[2])] == rows
    with pytest.raises(ValueError, match="ragged"):
        doc_tables.render([["a", "b"], ["x"]])
