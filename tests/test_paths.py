"""Where outputs go by default, from a folder outside the checkout: the checkout's
``results/`` for an editable install, the user data folder for a wheel (benchmark.paths)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

#: prints where an experiment, the reproduction page and a record's git fields would go
PROBE = """
import json
from benchmark import Experiment
from benchmark.paths import docs_dir, project_root
from benchmark.store.runs import environment
try:
    docs = str(docs_dir())
except ValueError as exc:
    docs = "ValueError: " + str(exc)
exp = Experiment(problems=["zdt1"], algorithms=["random"], seeds=1, budget=100, pop=10)
print(json.dumps({"directory": str(exp.directory), "root": str(project_root()), "docs": docs,
                  "commit": environment()["git_commit"], "module": __import__("benchmark").__file__}))
"""


def _probe(cwd: Path, env: dict[str, str]) -> dict[str, str]:
    done = subprocess.run(
        [sys.executable, "-c", PROBE], cwd=cwd, env=env, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    return dict(json.loads(done.stdout.strip().splitlines()[-1]))


def _env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("TRAJBENCH_RESULTS", "PYTHONPATH")}
    return env | extra


def test_editable_install_writes_into_the_checkouts_results_from_another_folder(
    tmp_path: Path,
) -> None:
    elsewhere = tmp_path / "somewhere" / "else"
    elsewhere.mkdir(parents=True)
    seen = _probe(elsewhere, _env(PYTHONPATH=str(ROOT)))
    assert Path(seen["module"]).resolve().is_relative_to(ROOT)
    assert Path(seen["directory"]) == ROOT / "results" / "default"
    assert Path(seen["docs"]) == ROOT / "docs"
    assert Path(seen["root"]) == ROOT
    assert not list(elsewhere.iterdir())  # nothing written into the current folder


def test_results_env_variable_wins(tmp_path: Path) -> None:
    seen = _probe(tmp_path, _env(PYTHONPATH=str(ROOT), TRAJBENCH_RESULTS=str(tmp_path / "r")))
    assert Path(seen["directory"]) == tmp_path / "r" / "default"


def _pip(cwd: Path, *args: str) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "pip", *args, "-q"],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=cwd,
    )
    if done.returncode != 0:
        pytest.fail(f"pip {args[0]} failed: {done.stderr[-2000:]}")


def test_wheel_install_writes_into_the_user_data_folder(tmp_path: Path) -> None:
    # setuptools builds in the source folder (build/, *.egg-info): build from a copy, so the
    # test leaves the checkout as it found it
    source = tmp_path / "source"
    shutil.copytree(
        ROOT,
        source,
        ignore=shutil.ignore_patterns(
            ".git", ".venv", "results", "build", "site", "*.egg-info", "__pycache__", ".*_cache"
        ),
    )
    wheels, site = tmp_path / "wheels", tmp_path / "site"
    _pip(tmp_path, "wheel", "--no-deps", "--no-build-isolation", "-w", str(wheels), str(source))
    (wheel,) = wheels.glob("trajbench-*.whl")
    _pip(tmp_path, "install", "--no-deps", "--target", str(site), str(wheel))
    elsewhere = tmp_path / "work"
    elsewhere.mkdir()
    data = tmp_path / "xdg"
    seen = _probe(elsewhere, _env(PYTHONPATH=str(site), XDG_DATA_HOME=str(data)))
    assert Path(seen["module"]).resolve().is_relative_to(site.resolve())
    assert seen["root"] == "None"
    assert Path(seen["directory"]) == data / "trajbench" / "results" / "default"
    assert seen["docs"].startswith("ValueError: not running from a checkout")
    assert seen["commit"] is None
    assert not list(elsewhere.iterdir())
