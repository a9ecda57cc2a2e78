"""`bench overhead --algo`: any registered algorithm's own time, split per generation into
the harness and the algorithm, measured on the run a campaign makes."""

from __future__ import annotations

import re
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import algorithms
from algorithms.random_search import RandomSearch
from benchmark.cli import main
from benchmark.experiments import runner
from benchmark.measure.overhead import algorithm_names, markdown_table, measure_algorithms

PLUGIN = "t-overhead-sleeper"
SLEEP = 0.004  # seconds of the plug-in's own work per generation


class Sleeper(RandomSearch):
    """Random search whose every generation costs SLEEP of its own."""

    implementation = "native"

    def _infill(self) -> Any:
        time.sleep(SLEEP)
        return super()._infill()


def make(pop_size: int = 20) -> Sleeper:
    return Sleeper(pop_size=pop_size)


def make_reference(pop_size: int = 20) -> RandomSearch:
    return RandomSearch(pop_size=pop_size)


@pytest.fixture
def plugin() -> Iterator[str]:
    algorithms.register(PLUGIN, make, description="test: sleeps", reference=make_reference)
    yield PLUGIN
    # other tests list every registered algorithm
    algorithms.unregister(PLUGIN)


def test_a_plugins_own_time_is_reported_as_a_builtins(plugin: str) -> None:
    rows = measure_algorithms([plugin, "random"], "zdt1", pop=20, budget=400, implementation="both")
    assert [(r.algorithm, r.implementation) for r in rows] == [
        (plugin, "default"),
        (plugin, "reference"),
        ("random", "default"),
        ("random", "reference"),
    ]
    sleeper, reference, *_ = rows
    assert [r.kind for r in rows] == ["native", "pymoo", "native", "pymoo"]
    for r in rows:
        assert r.generations == 20 and r.evaluations == 400 and r.pop_size == 20
        parts = r.evaluation_seconds + r.harness_seconds + r.algorithm_seconds
        assert parts == pytest.approx(r.wall_seconds, abs=1e-9)
        assert min(r.evaluation_seconds, r.harness_seconds, r.store_seconds) > 0
        assert r.setup_seconds >= 0
        # the generations cover the run but the algorithm's set-up before the first batch
        assert r.per_generation.shape == (20, 3)
        assert r.per_generation.sum() <= r.wall_seconds
        np.testing.assert_allclose(r.per_generation[:, 0].sum(), r.evaluation_seconds)
        np.testing.assert_allclose(r.per_generation[:, 1].sum(), r.harness_seconds)
    # the sleep is the algorithm's, in every generation but the initial one
    assert np.all(sleeper.per_generation[:-1, 2] >= SLEEP)
    assert sleeper.algorithm_seconds >= 19 * SLEEP > reference.algorithm_seconds
    assert sleeper.harness_seconds < 19 * SLEEP
    table = markdown_table(rows)
    assert f"| {plugin} | default (native) |" in table and "| random | reference (pymoo) |" in table


def test_the_run_is_a_campaigns_run(monkeypatch: pytest.MonkeyPatch) -> None:
    """The study goes through the runner's run_algorithm with the campaign's configuration:
    its seed, budget and checkpoints."""
    seen: list[tuple[int, int, tuple[int, ...]]] = []
    real = runner.run_algorithm

    def spy(problem: Any, algorithm: Any, budget: int, seed: int, checkpoints: Any) -> Any:
        seen.append((budget, seed, tuple(checkpoints)))
        return real(problem, algorithm, budget, seed, checkpoints)

    monkeypatch.setattr("benchmark.measure.overhead.run_algorithm", spy)
    (row,) = measure_algorithms(["nsga2"], "zdt1", pop=20, budget=300, warm_up=False)
    from benchmark.experiments.cells import plan
    from benchmark.experiments.config import Experiment

    cell = plan(Experiment(problems=["zdt1"], algorithms=["nsga2"], seeds=1, budget=300, pop=20))[0]
    assert seen == [(300, cell.config.run_seed, cell.config.checkpoints)]
    assert row.generations == 15


def test_algo_all_is_every_entry_but_the_paper_scale_ones(plugin: str) -> None:
    names = algorithm_names("all")
    assert plugin in names and "nsga2" in names and "mopso-paper" not in names
    assert algorithm_names(" nsga2, random ") == ["nsga2", "random"]
    with pytest.raises(ValueError, match=r"unknown algorithm 'nope'.*Valid algorithms: mopso"):
        algorithm_names("nsga2,nope")


def test_overhead_command_prints_one_row_per_algorithm(
    plugin: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["overhead", "--algo", f"{plugin},random", "--problem", "zdt1", "--pop", "20"]
    assert main([*args, "--budget", "200"]) == 0
    out = capsys.readouterr().out
    header = next(line for line in out.splitlines() if line.startswith("algorithm"))
    for column in ("wall s", "evaluation s", "harness s", "algorithm s", "own/evaluation"):
        assert column in header
    assert re.search(rf"^{plugin}\s+default \(native\)\s+[\d.]+", out, re.M)
    assert re.search(r"^random\s+default \(native\)", out, re.M)
    table = tmp_path / "overhead.md"
    assert main([*args, "--budget", "200", "--markdown", str(table)]) == 0
    printed = capsys.readouterr().out
    assert table.read_text().strip() in printed and table.read_text().count("\n") == 4


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--algo", "nope"], "unknown algorithm 'nope'"),
        (["--algo", ","], "names no algorithm"),
        (["--algo", "random", "--budget", "50"], "budget=50 is smaller than one population"),
        (["--algo", "random", "--implementation", "new"], "invalid choice: 'new'"),
        (["--algo", "random", "--iterations", "2"], "unrecognized arguments: --iterations"),
    ],
)
def test_overhead_command_refuses_bad_input(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    try:
        code = main(["overhead", "--problem", "zdt1", *argv])
    except SystemExit as exc:  # argparse's own refusals
        code = exc.code
    assert code == 2
    assert message in capsys.readouterr().err


def test_repeats_keep_the_fastest_run(monkeypatch: pytest.MonkeyPatch) -> None:
    from benchmark.measure import overhead

    walls = iter([3.0, 1.0, 2.0])
    real = overhead._measure_cell

    def fake(*args: Any) -> Any:
        import dataclasses

        return dataclasses.replace(real(*args), wall_seconds=next(walls))

    monkeypatch.setattr(overhead, "_measure_cell", fake)
    (row,) = measure_algorithms(["random"], "zdt1", pop=20, budget=100, repeats=3, warm_up=False)
    assert row.wall_seconds == 1.0


def test_against_pymoo_times_both_loops_for_every_seed(capsys: pytest.CaptureFixture[str]) -> None:
    from studies.cli import main as studies_main
    from studies.overhead import against_pymoo

    report = against_pymoo("nsga2", "zdt1", seeds=3, pop=20, budget=200)
    assert len(report.seeds) == 3 and len(set(report.seeds)) == 3
    assert report.pymoo_seconds.shape == report.ours_seconds.shape == (3,)
    assert (report.pymoo_seconds > 0).all() and (report.ours_seconds > 0).all()
    argv = ["against-pymoo", "--algo", "nsga2", "--pop", "20", "--budget", "200", "--seeds", "2"]
    assert studies_main([*argv[:2], "random,nsga2"]) == 2
    assert "names 2 algorithms; give one" in capsys.readouterr().err
    assert studies_main(argv) == 0
    out = capsys.readouterr().out
    assert "pymoo's loop" in out and "trajbench's cell" in out
    assert re.search(r"speed-up: [\d.]+x", out)
