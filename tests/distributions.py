"""A fake installed distribution for plug-in tests: the ``.dist-info`` folder that
``importlib.metadata`` reads its name, version and entry points from."""

from __future__ import annotations

from pathlib import Path


def write_distribution(site: Path, name: str, version: str, entry_points: str) -> Path:
    """Write ``<site>/<name>-<version>.dist-info`` (``METADATA`` and ``entry_points.txt``,
    given as the file's text) and return the folder; ``site`` must be on ``sys.path``."""
    info = site / f"{name.replace('-', '_')}-{version}.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: {version}\n")
    (info / "entry_points.txt").write_text(entry_points)
    return info
