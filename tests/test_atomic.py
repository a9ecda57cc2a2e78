"""benchmark.atomic: a target appears whole or not at all, and a failed write leaves nothing."""

from __future__ import annotations

from pathlib import Path

import pytest

from benchmark import atomic


def test_write_replaces_the_target_whole(tmp_path: Path) -> None:
    target = tmp_path / "sub" / "table.csv"
    atomic.write_text(target, "a,b\n1,2\n")
    atomic.write_text(target, "a,b\n3,4\n")
    assert target.read_text() == "a,b\n3,4\n"
    assert sorted(p.name for p in target.parent.iterdir()) == ["table.csv"]


def test_a_failed_write_keeps_the_old_target_and_leaves_no_temporary(tmp_path: Path) -> None:
    target = tmp_path / "figure.png"
    target.write_bytes(b"old")
    with pytest.raises(RuntimeError, match="drawing failed"), atomic.atomic_path(target) as tmp:
        assert tmp.suffix == ".png" and tmp.parent == tmp_path and tmp != target
        tmp.write_bytes(b"half")
        raise RuntimeError("drawing failed")
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["figure.png"]


def test_an_interrupt_also_cleans_up(tmp_path: Path) -> None:
    target = tmp_path / "page.html"
    with pytest.raises(KeyboardInterrupt), atomic.atomic_path(target) as tmp:
        tmp.write_text("<html>")
        raise KeyboardInterrupt
    assert not list(tmp_path.iterdir())
