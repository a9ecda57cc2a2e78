"""The commands the README and the user guides tell a reader to type, run as written on a
small experiment, and no passage of the docs starting in the middle of a sentence.

Each ``bash`` block's commands run in order in one folder (``TRAJBENCH_RESULTS`` points into
it), with flags appended that make the experiment small (:data:`SMALL`: later flags win, so
the command is otherwise the reader's). The Python files a page asks the reader to write (a
block whose first line is ``# name.py``) are written into that folder first, and the other
Python blocks run there too. What cannot run here is named in :data:`NOT_HERE`, with where
it is tested instead.
"""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

#: flags appended per command to make its experiment small (the reader's flags stay; a run
#: of a suite gets one seed)
SMALL = {
    "run": ["--budget", "240", "--seeds", "2", "--pop", "20", "--quiet"],
    "calibrate": ["--samples", "40"],
    "trajectory": ["--frames", "4"],
    "plot": ["--pick", "knee"],  # every figure kind, one chosen solution per robot run
}
#: commands these tests do not run, each with the reason and where it is tested instead
NOT_HERE = {
    "python3 -m venv": "installs the project (what .ci/run does on a clean clone)",
    ". .venv/bin/activate": "the same installation",
    "pip install": "the same installation",
    "python -m pytest": "the test suite itself",
    "python -m studies": "our studies, not the product (tests/test_reproduction.py and others)",
    "dask ": "starts a cluster (the Dask backend is tested against a LocalCluster)",
    "--scheduler": "needs that cluster (tests/test_campaign.py runs on a LocalCluster)",
    "my_arm.urdf": "the reader's own URDF (bench arm check runs in tests/test_arms.py)",
}
#: the first words of a paragraph that are names, not a sentence's middle
NAMES = {"trajbench", "pymoo", "moocore", "jmetalpy", "numpy", "pandas", "casadi", "bench"}

BLOCK = re.compile(r"^```(\w+)\n(.*?)^```", re.S | re.M)


def _blocks(page: Path, language: str) -> list[str]:
    return [body for lang, body in BLOCK.findall(page.read_text()) if lang == language]


def _commands(block: str) -> list[str]:
    """The commands of a bash block: continuation lines joined, comments dropped, ``&&``
    chains split."""
    joined = block.replace("\\\n", " ")
    out = []
    for line in joined.splitlines():
        line = line.split("  #")[0].split(" # ")[0].strip()
        if line and not line.startswith("#"):
            out += [part.strip() for part in line.split("&&")]
    return out


def _run(command: str, folder: Path) -> subprocess.CompletedProcess[str]:
    words = shlex.split(command)
    if words[0] == "bench":
        small = SMALL.get(words[1], [])
        if words[1] == "run" and {"--suite", "--suite-file"} & set(words):
            small = [*small, "--seeds", "1"]  # a suite is many problems: one seed each
        words = [sys.executable, "-m", "benchmark.cli", *words[1:], *small]
    env = {**os.environ, "TRAJBENCH_RESULTS": str(folder / "results"), "MPLBACKEND": "Agg"}
    return subprocess.run(
        words, cwd=folder, env=env, capture_output=True, text=True, timeout=900, check=False
    )


def _python_files(page: Path, folder: Path) -> list[str]:
    """Write the page's ``# name.py`` blocks into ``folder``; return the other Python blocks."""
    rest = []
    for body in _blocks(page, "python"):
        first = body.splitlines()[0]
        if re.fullmatch(r"# [\w-]+\.py", first):
            (folder / first[2:]).write_text(body)
        else:
            rest.append(body)
    return rest


def _small_python(code: str) -> str:
    """A Python block at the small experiment's size."""
    code = re.sub(r"seeds=\d+", "seeds=2", code)
    return re.sub(r"budget=\d+", "budget=240, pop=20", code)


@pytest.mark.parametrize(
    "page", ["README.md", "docs/guide-own-optimiser.md", "docs/guide-own-arm.md"]
)
def test_every_command_of_the_page_runs_as_written(page: str, tmp_path: Path) -> None:
    path = ROOT / page
    # the pages' paths are a checkout's: its example files are where they say
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    python_blocks = _python_files(path, tmp_path)
    ran = 0
    for block in _blocks(path, "bash"):
        for command in _commands(block):
            if any(marker in command for marker in NOT_HERE):
                continue
            out = _run(command, tmp_path)
            assert out.returncode == 0, (
                f"{page}: `{command}` exited {out.returncode}:\n{out.stderr}"
            )
            ran += 1
    assert ran >= 3, f"{page}: only {ran} command(s) ran"
    env = {**os.environ, "TRAJBENCH_RESULTS": str(tmp_path / "results"), "MPLBACKEND": "Agg"}
    for code in python_blocks:
        if "import algorithms.testing" in code:
            code = "from my_algo import make\n" + code
        out = subprocess.run(
            [sys.executable, "-c", _small_python(code)],
            cwd=tmp_path, env=env, capture_output=True, text=True, timeout=900, check=False,
        )  # fmt: skip
        assert out.returncode == 0, f"{page}: a Python block failed:\n{code}\n{out.stderr}"


def test_the_cluster_guides_study_file_is_a_valid_experiment(tmp_path: Path) -> None:
    """The cluster page's commands need a cluster; its study file must at least be one that
    `bench run --config` accepts, with the run count the page states."""
    from benchmark.experiments.config import build_experiment

    page = ROOT / "docs" / "guide-cluster.md"
    (toml,) = _blocks(page, "toml")
    exp = build_experiment(tomllib.loads(toml), source=str(page), out=tmp_path)
    runs = len(exp.cells())
    assert f"is {runs:,} runs" in page.read_text(), runs


def _paragraphs(text: str) -> list[tuple[int, str, str]]:
    """(line, first line, kind of the block before it) of every prose paragraph outside
    code; the kinds: "code" (fenced or indented), "prose", "other" (a heading, list, table)."""
    out: list[tuple[int, str, str]] = []
    fence, previous, current, start = False, "other", [], 0
    for number, line in enumerate([*text.splitlines(), ""], start=1):
        if line.lstrip().startswith("```"):
            fence, current, previous = not fence, [], "code"
            continue
        if fence:
            continue
        if not line.strip():
            if current:
                first = current[0]
                if first.startswith("    "):
                    previous = "code"
                elif re.match(r"[#|<>*\-+\d!\[:]", first.lstrip()):
                    previous = "other"
                else:
                    out.append((start, first, previous))
                    previous = "prose"
            current = []
            continue
        if not current:
            start = number
        current.append(line)
    return out


def test_no_passage_starts_in_the_middle_of_a_sentence() -> None:
    """A paragraph that opens with a lower-case word, after prose, is the tail of a sentence
    whose head was cut (after a formula or code, a sentence may go on: "so u runs from 0")."""
    cut = []
    for page in [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]:
        for number, first, previous in _paragraphs(page.read_text()):
            word = re.split(r"[\s'’`(,.:;]", first.strip(), maxsplit=1)[0]
            lower = word.isalpha() and word.islower() and len(word) > 1
            if lower and word not in NAMES and previous != "code":
                cut.append(f"{page.relative_to(ROOT)}:{number}: {first.strip()[:70]}")
    assert not cut, "passages cut mid-sentence:\n" + "\n".join(cut)
