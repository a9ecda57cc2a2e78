"""Equal time for every optimiser: ``time_budget`` stops each run at its first generation
boundary past that many seconds of its own clock, with the evaluation budget as a cap."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from benchmark import ConfigError, Experiment, open_results, run_experiment
from benchmark.experiments.cells import plan


def _experiment(tmp_path: Path, **kwargs) -> Experiment:  # type: ignore[no-untyped-def]
    options = dict(
        name="t", out=tmp_path, problems=["zdt1"], algorithms=["nsga2", "random"], seeds=2,
        pop=20, time_budget=0.4,
    ) | kwargs  # fmt: skip
    return Experiment(**options)


def test_each_run_ends_within_one_generation_of_its_time_budget(tmp_path: Path) -> None:
    exp = _experiment(tmp_path)
    assert exp.budget == 10**9  # no budget asked for: the time ends the runs
    run_experiment(exp)
    results = open_results(tmp_path, "t")
    assert len(results.runs) == 4
    for run in results.runs:
        details = run.record["details"]
        assert details["stopped_by"] == "time" and details["time_budget"] == 0.4
        # the first generation boundary past the budget: the one before was still short of it
        assert details["clock_before"] < 0.4 <= details["clock_seconds"], run.key
        assert details["clock_before"] > 0.0  # it ran generations before that one
        assert run.record["counts"]["evaluations"] > 20
    assert results.budget() == max(r.record["counts"]["evaluations"] for r in results.runs)


def test_the_evaluation_budget_caps_a_time_budgeted_run(tmp_path: Path) -> None:
    exp = _experiment(tmp_path, budget=200, time_budget=600.0)
    run_experiment(exp)
    for run in open_results(tmp_path, "t").runs:
        assert run.record["details"]["stopped_by"] == "evaluations"
        assert run.record["counts"]["evaluations"] == 200


def test_a_time_budget_is_part_of_a_runs_key_and_record(tmp_path: Path) -> None:
    timed, plain = (
        _experiment(tmp_path, budget=200),
        _experiment(tmp_path, budget=200, time_budget=None),
    )
    keys_timed = {c.key for c in plan(timed)}
    keys_plain = {c.key for c in plan(plain)}
    assert not keys_timed & keys_plain
    cell = plan(timed)[0]
    assert cell.config.time_budget == 0.4
    again = type(cell.config).from_json(cell.config.to_json())
    assert again == cell.config and again.key() == cell.key
    # without a time budget the record and the key are what they always were
    assert "time_budget" not in plan(plain)[0].config.to_json()
    assert dataclasses.replace(cell.config, time_budget=None).key() in keys_plain


@pytest.mark.parametrize("bad", [0, -1.0, float("inf"), "3", 1e8])
def test_a_bad_time_budget_is_refused_with_the_rule(tmp_path: Path, bad: object) -> None:
    with pytest.raises(ConfigError, match=r"time_budget=.* it must be a finite number > 0"):
        _experiment(tmp_path, time_budget=bad)


def test_time_budget_from_the_command_line_and_a_file(tmp_path: Path) -> None:
    from benchmark.cli import main

    config = tmp_path / "e.toml"
    config.write_text(
        'name = "f"\nproblems = ["zdt1"]\nalgorithms = ["random"]\nseeds = 1\npop = 20\n'
        "time_budget = 0.2\n"
    )
    assert main(["run", "--config", str(config), "--out", str(tmp_path), "--quiet"]) == 0
    assert main(["run", "--problem", "zdt1", "--algo", "random", "--seeds", "1", "--pop", "20",
                 "--time-budget", "0.2", "--name", "c", "--out", str(tmp_path), "--quiet"]) == 0  # fmt: skip
    for name in ("f", "c"):
        (run,) = open_results(tmp_path, name).runs
        assert run.config.time_budget == 0.2 and run.record["details"]["stopped_by"] == "time"


def test_only_optimisers_tagged_warm_up_are_warmed_up_once_per_process(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from benchmark.experiments import runner

    exp = _experiment(tmp_path, algorithms=["nsga2", "agemoea"], budget=200, time_budget=None)
    stand_ins: list[str] = []
    monkeypatch.setattr(runner, "_WARM", set())
    monkeypatch.setattr(
        runner, "minimize", lambda problem, *a, **k: stand_ins.append(type(problem).__name__)
    )
    for cell in plan(exp) * 2:  # every cell twice: the second time nothing is warmed up
        runner.warm_up(cell.config, runner.build_problem(cell.config))
    assert stand_ins == ["_StandIn"]  # AGE-MOEA once, on the stand-in; NSGA-II never
