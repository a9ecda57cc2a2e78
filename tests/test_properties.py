"""Property tests of the boundary (hypothesis): any experiment file or flag combination is
either accepted and planned into cells or refused with exit 2 and nothing written, never a
traceback; any changed byte of a stored run is found by `bench verify`."""

from __future__ import annotations

import json
import shutil
import tempfile
from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import benchmark.api
from benchmark import Experiment, run_experiment
from benchmark.cli import main
from benchmark.experiments.cells import plan
from benchmark.experiments.config import TOML_KEYS

NAMES = ["zdt1", "dtlz2", "nsga2", "mopso", "random", "nope", "zdt1:x", ""]


#: the same examples in every run (a fast, reproducible default suite); fixtures are reset by hand
BOUNDARY = settings(
    max_examples=60,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)


class Planned(Exception):
    """Raised by the stand-in for run_experiment: the experiment was accepted and planned."""


def toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int | float):
        return repr(v) if v == v and abs(v) != float("inf") else ("nan" if v != v else "inf")
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return "{" + ", ".join(f"{json.dumps(k)} = {toml_value(x)}" for k, x in v.items()) + "}"


scalars = st.one_of(
    st.integers(-3, 300),
    st.integers(-(2**40), 2**40),
    st.floats(allow_nan=True, allow_infinity=True, width=32),
    st.booleans(),
    st.sampled_from(NAMES),
    st.text(max_size=8),
)
components = st.one_of(
    st.sampled_from(NAMES),
    st.fixed_dictionaries(
        {"name": st.sampled_from(NAMES)},
        optional={
            "options": st.dictionaries(
                st.sampled_from(["pop_size", "n_var", "x"]), scalars, max_size=2
            )
        },
    ),
)
values = st.one_of(scalars, st.lists(components, max_size=3), st.lists(scalars, max_size=3))
files = st.dictionaries(st.sampled_from([*TOML_KEYS, "junk"]), values, max_size=6).map(
    lambda d: "\n".join(f"{json.dumps(k)} = {toml_value(v)}" for k, v in d.items())
)
raw_files = st.one_of(files, st.text(max_size=60))


def refused_or_planned(argv: list[str], out: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    def stand_in(exp: Experiment, **_: Any) -> None:
        assert plan(exp)  # validated into cells
        raise Planned

    monkeypatch.setattr(benchmark.api, "run_experiment", stand_in)
    try:
        code = main(argv)
    except Planned:
        return
    except SystemExit as exc:  # argparse's own refusal, exit 2
        code = int(exc.code or 0)
    assert code == 2
    assert not out.exists() or not any(out.rglob("*")), "a refused experiment wrote files"


@BOUNDARY
@given(text=raw_files)
def test_any_experiment_file_is_planned_or_refused(
    text: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "exp.toml"
        path.write_text(text, encoding="utf-8")
        out = Path(tmp) / "out"
        refused_or_planned(
            ["run", "--config", str(path), "--out", str(out), "--quiet"], out, monkeypatch
        )


flag_values = st.one_of(
    st.sampled_from(["0", "1", "3", "-2", "20", "1e3", "x", "", "paper"]), st.text(max_size=5)
)
flags = st.lists(
    st.tuples(
        st.sampled_from(["--seeds", "--budget", "--pop", "--checkpoints", "--preset", "--problem",
                         "--algo", "--seed-list", "--master-seed", "--name", "--jobs"]),
        st.one_of(flag_values, st.sampled_from(NAMES)),
    ),
    max_size=5,
)  # fmt: skip


@BOUNDARY
@given(pairs=flags)
def test_any_flag_combination_is_planned_or_refused(
    pairs: list[tuple[str, str]], monkeypatch: pytest.MonkeyPatch
) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out"
        argv = ["run", "--out", str(out), "--quiet"]
        if not any(f == "--problem" for f, _ in pairs):
            argv += ["--problem", "zdt1"]  # keep the robot problem's build out of most examples
        for flag, value in pairs:
            argv += [flag, value]
        refused_or_planned(argv, out, monkeypatch)


def make_store(out: Path) -> Path:
    """A small store under ``out``: experiment "p", one NSGA-II run on ZDT1 (a second)."""
    run_experiment(
        Experiment(name="p", out=out, problems=["zdt1"], algorithms=["nsga2"], seeds=1,
                   budget=100, pop=20)
    )  # fmt: skip
    return out


def store_files(out: Path) -> dict[str, bytes]:
    return {str(p.relative_to(out)): p.read_bytes() for p in sorted(out.rglob("*")) if p.is_file()}


@pytest.fixture(scope="module")
def pristine(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A store made for this module and never changed: every example damages its own copy."""
    return make_store(tmp_path_factory.mktemp("prop"))


@settings(BOUNDARY, max_examples=40)
@given(data=st.data())
def test_any_changed_byte_of_a_run_is_detected(
    pristine: Path, data: st.DataObject, capsys: pytest.CaptureFixture[str]
) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        stored = Path(shutil.copytree(pristine, Path(tmp) / "store"))
        # the copy is clean, so a refusal below is the damage's doing
        assert main(["verify", "--out", str(stored), "--name", "p"]) == 0
        capsys.readouterr()
        run = next(p for p in (stored / "p" / "runs").iterdir() if not p.name.startswith("."))
        files = sorted(p for p in run.iterdir() if p.is_file())
        path = data.draw(st.sampled_from(files))
        original = path.read_bytes()
        i = data.draw(st.integers(0, len(original) - 1))
        new = data.draw(st.integers(0, 255).filter(lambda b: b != original[i]))
        damaged = bytearray(original)
        damaged[i] = new
        path.write_bytes(bytes(damaged))
        code = main(["verify", "--out", str(stored), "--name", "p"])
        out = capsys.readouterr().out
        assert code == 1 and f"damaged     {run.name}" in out, (path.name, i, new)


def test_a_fresh_store_verifies_clean_and_verify_writes_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    stored = make_store(tmp_path / "store")
    before = store_files(stored)
    assert main(["verify", "--out", str(stored), "--name", "p"]) == 0
    assert "1 ok, 0 unverified, 0 damaged" in capsys.readouterr().out
    assert store_files(stored) == before
