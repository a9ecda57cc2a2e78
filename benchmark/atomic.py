"""Atomic file output: every file the benchmark writes (records, tables, pages, figures)
appears whole or not at all, and a failed write leaves nothing behind.

A temporary file is created beside the target with a unique name (so concurrent writers of
one target never mix their bytes), filled, flushed to disk, and renamed onto the target
(atomic on POSIX). On any failure, an interrupt included, the temporary file is removed and
the target is left as it was.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

__all__ = ["atomic_path", "write_bytes", "write_text"]


@contextlib.contextmanager
def atomic_path(target: Path | str, *, mode: int = 0o644) -> Iterator[Path]:
    """A fresh temporary path beside ``target`` for the block to write; renamed onto
    ``target`` when the block succeeds, removed when it raises. The parent folder is created
    if missing. The temporary name keeps ``target``'s suffix (writers that infer the format
    from it, such as matplotlib's ``savefig``, see the right one)."""
    target = Path(target)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(dir=target.parent, prefix=f".{target.stem}.", suffix=target.suffix)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, mode)
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_bytes(target: Path | str, data: bytes) -> Path:
    """Write ``data`` to ``target`` atomically (fsynced before the rename); returns the path."""
    with atomic_path(target) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
    return Path(target)


def write_text(target: Path | str, text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``target`` atomically; returns the path."""
    return write_bytes(target, text.encode(encoding))
