"""The leave-one-out sensitivity of a study's verdicts to its reference sets
(studies/sensitivity.py): one row per study and left-out algorithm, the same
references as `bench reference build --without-algo` makes, and no change where the left-out
algorithm gave the union no point."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from benchmark.analysis import references
from benchmark.cli import main
from benchmark.experiments.campaign import run_campaign
from benchmark.experiments.config import build_experiment
from benchmark.results import Results
from studies.sensitivity import leave_one_out, verdicts

PROBLEMS = ["c3dtlz1", "zdt1"]


@pytest.fixture(scope="module")
def store(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("loo")
    for name, algorithms, seeds in (("ref", ["nsga2"], 2), ("s", ["nsga2", "moead", "random"], 4)):
        exp = build_experiment(
            name=name, out=str(out), problems=PROBLEMS, algorithms=algorithms, seeds=seeds,
            budget=400, pop=20, master_seed=7 if name == "ref" else 0,
        )  # fmt: skip
        run_campaign(exp)
    return out


def test_each_algorithm_is_left_out_in_turn_as_the_cli_would(store: Path, tmp_path: Path) -> None:
    table = leave_one_out({"s": store / "s"}, [store / "ref"], tmp_path / "refs")
    assert list(table.left_out) == ["moead", "nsga2", "random"]
    assert set(table.study) == {"s"} and set(table.problems) == {len(PROBLEMS)}
    # the reference without moead is the one `bench reference build --without-algo` makes
    cli = tmp_path / "cli.json"
    args = ["reference", "build", "--from", str(store / "ref"), "--from", str(store / "s")]
    assert main([*args, "--without-algo", "moead", "--collection", "c", "--out", str(cli)]) == 0
    ours = references.load_file(tmp_path / "refs" / "loo-moead.json").entries
    for key, entry in references.load_file(cli).entries.items():
        np.testing.assert_array_equal(ours[key].points, entry.points)
    full = verdicts(Results(store / "s"), references=[tmp_path / "refs" / "loo-all.json"])
    loo = verdicts(Results(store / "s"), references=[cli])
    # the hv-only verdicts are the full report's
    summary = Results(store / "s", references=[tmp_path / "refs" / "loo-all.json"]).summary()
    hv = summary[summary.indicator == "hv"]
    assert full.best == {str(p): str(g.best.iloc[0]) for p, g in hv.groupby("problem")}
    row = table.set_index("left_out").loc["moead"]
    assert row.best_changed == sum(full.best[p] != loo.best[p] for p in full.best)
    assert row.top_changed == sum(full.top[p] != loo.top[p] for p in full.top)
    assert row.pairs_flipped == len(full.separated ^ loo.separated)


def test_an_algorithm_without_a_point_in_the_union_changes_nothing(
    store: Path, tmp_path: Path
) -> None:
    table = leave_one_out({"s": store / "s"}, [store / "ref"], tmp_path / "refs")
    full = references.load_file(tmp_path / "refs" / "loo-all.json").entries
    idle = []
    for label in table.left_out:
        loo = references.load_file(tmp_path / "refs" / f"loo-{label}.json").entries
        if all(np.array_equal(loo[k].points, e.points) for k, e in full.items()):
            idle.append(label)
    assert "random" in idle  # uniform sampling at 400 evaluations reaches no front point
    rows = table[table.left_out.isin(idle)]
    assert (rows.best_changed == 0).all() and (rows.top_changed == 0).all()
    assert (rows.pairs_flipped == 0).all() and (rows.changes == "").all()
    assert not rows.leader_changed.any()
