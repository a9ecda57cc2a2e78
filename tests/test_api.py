"""The Python API: validated like the CLI, the same numbers as `bench report`, data tables
with predictable columns, figures returned (not shown or saved), the example script."""

from __future__ import annotations

import dataclasses
import io
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from matplotlib.figure import Figure

from benchmark import ConfigError, Experiment, open_results, reporting, run_experiment
from benchmark.analysis import selection
from benchmark.cli import main
from benchmark.figures import views

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory):  # type: ignore[no-untyped-def]
    out = tmp_path_factory.mktemp("api")
    exp = Experiment(
        name="api",
        out=out,
        problems=["zdt1", ("dtlz2", {"n_obj": 3})],
        algorithms=["nsga2", ("mopso", {"archive_size": 30})],
        seeds=2,
        budget=600,
        pop=20,
    )
    return run_experiment(exp)


def test_experiment_fields_are_the_toml_keys_and_resolve(tmp_path: Path) -> None:
    exp = Experiment(out=tmp_path, problems="zdt1", algorithms=["nsga2"], seed_list=[3, 5])
    assert exp.seed_indices == (3, 5) and exp.seeds is None and exp.budget == 20_000
    assert dataclasses.replace(exp, budget=500).budget == 500  # resolved values re-validate
    counted = dataclasses.replace(exp, seeds=4, seed_list=None)
    assert counted.seed_indices == (0, 1, 2, 3) and counted.seed_list is None
    with pytest.raises(ConfigError, match="set the other one to None"):
        dataclasses.replace(counted, seed_list=[1])
    with pytest.raises(
        ConfigError, match=r"option tag=<object object at .*> is not a TOML/JSON value"
    ):
        Experiment(out=tmp_path, problems="zdt1", algorithms=[("nsga2", {"tag": object()})])
    paper = Experiment(out=tmp_path, problems="zdt1", algorithms="mopso", preset="paper", seeds=1)
    assert (paper.pop, paper.budget) == (1000, 101_000)
    assert paper.algorithm_components[0].options == {"archive_size": 1500}


@pytest.mark.parametrize(
    ("kwargs", "argv"),
    [
        ({"seeds": 0}, ["--seeds", "0"]),
        ({"budget": 0}, ["--budget", "0"]),
        ({"algorithms": ["nsga"]}, ["--algo", "nsga"]),
        ({"name": "a/b"}, ["--name", "a/b"]),
        ({"preset": "huge"}, ["--preset", "huge"]),
    ],
)
def test_invalid_values_raise_the_message_the_cli_prints(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], kwargs: dict, argv: list[str]
) -> None:
    with pytest.raises(ConfigError) as info:
        Experiment(out=tmp_path, problems=["zdt1"], **kwargs).validate()
    assert main(["run", "--out", str(tmp_path), "--problem", "zdt1", *argv]) == 2
    assert capsys.readouterr().err.strip() == f"bench: error: {info.value}"
    assert isinstance(info.value, ValueError)


def test_constructing_an_experiment_builds_nothing(tmp_path: Path) -> None:
    """An experiment is plain values: a bad option value is found when the components are
    built, by ``validate()`` (which ``plan`` and ``bench run`` call), not at construction."""
    import problems

    built: list[str] = []
    real = problems.get_problem

    def counting(name: str, **options: object) -> object:
        built.append(name)
        return real(name, **options)

    exp = Experiment(out=tmp_path, problems=[("zdt1", {"n_var": -3})], algorithms=["nsga2"])
    problems.get_problem = counting  # type: ignore[assignment]
    try:
        again = Experiment(out=tmp_path, problems=["zdt1"], algorithms=["nsga2"])
        assert built == []
        assert again.validate() is again and built == ["zdt1"]
        again.validate()
        assert built == ["zdt1"]  # once per experiment
    finally:
        problems.get_problem = real  # type: ignore[assignment]
    with pytest.raises(ConfigError, match="n_var"):
        exp.validate()


def test_tables_equal_bench_report(results, capsys: pytest.CaptureFixture[str]) -> None:  # type: ignore[no-untyped-def]
    out, name = results.directory.parent, results.directory.name
    assert main(["report", "--out", str(out), "--name", name, "--format", "csv"]) == 0
    cli = pd.read_csv(io.StringIO(capsys.readouterr().out))
    api = results.tidy()
    assert list(api.columns) == ["problem", "algorithm", "seed", "indicator", "value"]
    pd.testing.assert_frame_equal(api.reset_index(drop=True), cli, check_dtype=False)
    again = open_results(out, name).summary()
    pd.testing.assert_frame_equal(results.summary(), again)
    written = pd.read_csv(results.directory / "report" / "summary.csv")  # by bench report
    pd.testing.assert_frame_equal(again.reset_index(drop=True), written, check_dtype=False)
    assert {"n_undefined", "median", "p_holm", "a12", "friedman_rank"} <= set(again.columns)


def test_fronts_records_and_anytime_are_long_tables(results) -> None:  # type: ignore[no-untyped-def]
    fronts = results.fronts()
    assert list(fronts.columns[:4]) == ["problem", "algorithm", "seed", "key"]
    assert {"f0", "f1", "x0"} <= set(fronts.columns)
    sizes = fronts.groupby("key").size()
    records = results.records().set_index("key")
    assert (records.loc[sizes.index, "counts.front_size"] == sizes).all()
    assert (records["counts.evaluations"] == 600).all() and len(records) == 8
    assert "environment.packages.pymoo" in records.columns
    anytime = results.anytime()
    assert {"problem", "algorithm", "seed", "n_eval", "hv", "min_f0"} <= set(anytime.columns)
    assert anytime.n_eval.max() == 600


def test_figures_are_returned_and_bench_plot_saves_the_same_set(results) -> None:  # type: ignore[no-untyped-def]
    import matplotlib.pyplot as plt

    before = plt.get_fignums()
    for fig in (
        views.fronts(results, "zdt1"),
        views.anytime(results, "zdt1"),
        views.min_objectives(results, "zdt1"),
        views.boxes(results, "zdt1"),
    ):
        assert isinstance(fig, Figure) and fig.axes
    assert plt.get_fignums() == before  # pyplot's global state is untouched
    with pytest.raises(ValueError, match="choose a problem: one of"):
        views.fronts(results)
    paths = reporting.save_plots(results)
    assert {p.name for p in paths} >= {"fronts_zdt1.png", "box_dtlz2.pdf"}


def test_compare_example_writes_a_summary_and_a_figure(tmp_path: Path) -> None:
    out = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "compare.py"), "--budget", "400", "--seeds", "2",
         "--out", str(tmp_path)],
        cwd=tmp_path, capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    folder = tmp_path / "compare"
    summary = pd.read_csv(folder / "summary.csv")
    assert set(summary.algorithm) == {"nsga2", "mopso"}
    assert (folder / "fronts.png").stat().st_size > 5000


def test_plots_and_tables_read_the_same_runs_after_a_reconfiguration(tmp_path: Path) -> None:
    """A store keeps the runs of an earlier budget; `bench plot` and `bench report` both read
    only the experiment's current cells, so a figure never mixes budgets."""
    common = {"name": "re", "out": tmp_path, "problems": ["zdt1"], "algorithms": ["nsga2"]}
    run_experiment(Experiment(**common, seeds=2, budget=300, pop=20))
    current = run_experiment(Experiment(**common, seeds=2, budget=500, pop=20))
    opened = open_results(tmp_path, "re")
    assert len(list((tmp_path / "re" / "runs").glob("*/record.json"))) == 4
    assert opened.keys == current.keys and len(opened.keys) == 2
    assert set(opened.anytime()["n_eval"].groupby(opened.anytime()["seed"]).max()) == {500}
    assert main(["plot", "--out", str(tmp_path), "--name", "re"]) == 0
    assert main(["report", "--out", str(tmp_path), "--name", "re", "--format", "csv"]) == 0
    tidy = pd.read_csv(tmp_path / "re" / "report" / "indicators.csv")
    assert sorted(set(tidy.seed)) == [0, 1] and len(tidy) == 2 * tidy.indicator.nunique()
    drawn = {r.key for r in selection.best_median_runs(opened).values()}
    assert drawn <= set(current.keys)


def test_results_are_data_and_open_without_the_figures_stack(results) -> None:  # type: ignore[no-untyped-def]
    """``Results`` returns tables; the figures, selections and writers are functions beside
    it. Opening and summarising a ZDT experiment in a fresh interpreter imports neither
    CasADi nor matplotlib."""
    from benchmark.results import Results

    public = [n for n in dir(Results) if not n.startswith("_")]
    assert len(public) <= 25, public
    assert not [n for n in public if n.startswith(("plot_", "save_", "write_"))], public
    source = ROOT / "benchmark" / "results.py"
    assert len(source.read_text().splitlines()) <= 400
    code = (
        "import sys\n"
        "from benchmark import open_results\n"
        f"r = open_results({str(results.directory.parent)!r}, {results.directory.name!r})\n"
        "assert len(r.summary()) and len(r.runtimes())\n"
        "print(sorted({m.split('.')[0] for m in sys.modules} & {'casadi', 'matplotlib'}))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=300, cwd=ROOT
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


def test_the_moved_members_forward_with_a_warning(results) -> None:  # type: ignore[no-untyped-def]
    """For one release the old ``Results`` members still work, and say where they went."""
    with pytest.warns(DeprecationWarning, match=r"use benchmark\.figures\.views\.fronts"):
        fig = results.plot_fronts("zdt1")
    assert isinstance(fig, Figure) and fig.axes
    with pytest.warns(DeprecationWarning, match="benchmark.analysis.selection.best_median_runs"):
        old = results.best_median_runs("zdt1")
    assert old == selection.best_median_runs(results, "zdt1")
    with pytest.warns(DeprecationWarning, match="benchmark._moved.default_budgets"):
        assert results.default_budgets() == [6, 60, 600]  # 600 / 1000 < 1: left out
    with pytest.raises(AttributeError, match="has no attribute 'plot_nothing'"):
        results.plot_nothing  # noqa: B018
