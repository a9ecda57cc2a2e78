"""Where the project's files are: the checkout it runs from (if any), and the default folders
for results and generated documentation.

One rule, used by every command and the Python API:

* ``project_root()`` is the checkout holding this package (``pyproject.toml`` of the
  ``trajbench`` distribution beside ``benchmark/``, ``problems/`` and ``algorithms/``), found
  from this file's location, never from the current folder. An editable install
  (``pip install -e .``) runs from the checkout; a wheel runs from ``site-packages`` and has
  none.
* ``results_dir()``: ``$TRAJBENCH_RESULTS`` if set, else the checkout's ``results/``, else
  ``$XDG_DATA_HOME/trajbench/results`` (``~/.local/share/trajbench/results``). Outputs never
  land in the current folder unless the user points there.
* ``docs_dir()``: the checkout's ``docs/``; without a checkout there is no sensible default and
  the caller must say where pages go.
"""

from __future__ import annotations

import os
import tomllib
from functools import cache
from pathlib import Path

#: the distribution whose checkout holds this package
DISTRIBUTION = "trajbench"


@cache
def project_root() -> Path | None:
    """The checkout this package runs from, or ``None`` (installed from a wheel)."""
    root = Path(__file__).resolve().parent.parent
    pyproject = root / "pyproject.toml"
    if not all((root / d).is_dir() for d in ("benchmark", "problems", "algorithms")):
        return None
    try:
        name = tomllib.loads(pyproject.read_text()).get("project", {}).get("name")
    except (OSError, tomllib.TOMLDecodeError):
        return None
    return root if name == DISTRIBUTION else None


def user_data_dir() -> Path:
    """``$XDG_DATA_HOME/trajbench`` (default ``~/.local/share/trajbench``)."""
    base = os.environ.get("XDG_DATA_HOME") or str(Path.home() / ".local" / "share")
    return Path(base) / DISTRIBUTION


def results_dir() -> Path:
    """Where outputs go unless the user says otherwise (see the module docstring)."""
    env = os.environ.get("TRAJBENCH_RESULTS")
    if env:
        return Path(env)
    root = project_root()
    return root / "results" if root is not None else user_data_dir() / "results"


def docs_dir() -> Path:
    """The checkout's ``docs/``; ``ValueError`` when not running from a checkout (a page must
    not land in the current folder by surprise)."""
    root = project_root()
    if root is None:
        raise ValueError("not running from a checkout: say where the page goes (--docs DIR, docs=)")
    return root / "docs"
