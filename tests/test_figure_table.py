"""The one table of figures: a figure registered once is drawn by `bench plot` and shown on
the HTML page; which problems it applies to is a registry tag; the page's limits are
properties of the table; what the page shows is what `bench plot` writes."""

from __future__ import annotations

import re
from collections.abc import Iterator

import pytest
from matplotlib.figure import Figure

from benchmark import Experiment, Results, figures, run_experiment
from benchmark.cli import main


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory) -> Results:
    exp = Experiment(
        name="tab",
        out=tmp_path_factory.mktemp("table"),
        problems=["zdt1"],
        algorithms=["nsga2", "mopso"],
        seeds=2,
        budget=300,
        pop=20,
    )
    return run_experiment(exp)


def _hv_bars(data: figures.ProblemRuns) -> Figure:
    """Final hypervolume of every run, one bar per run (a figure a user might add)."""
    tidy = data.results.tidy()
    hv = tidy[(tidy.problem == data.problem) & (tidy.indicator == "hv")]
    fig = Figure(figsize=(4, 3))
    ax = fig.add_subplot()
    ax.bar([f"{a} {s}" for a, s in zip(hv.algorithm, hv.seed, strict=True)], hv.value)
    ax.set_ylabel("hv")
    return fig


@pytest.fixture
def registered() -> Iterator[list[str]]:
    """Figures registered by a test, removed afterwards (the table is process-wide)."""
    names: list[str] = []
    yield names
    for name in names:
        figures.unregister(name)


def _page(results: Results) -> str:
    out, name = results.directory.parent, results.directory.name
    assert main(["report", "--out", str(out), "--name", name, "--html"]) == 0
    return (results.directory / "report" / "report.html").read_text(encoding="utf-8")


def _plot(results: Results, *argv: str) -> set[str]:
    out, name = results.directory.parent, results.directory.name
    folder = results.directory / "plots"
    for old in folder.glob("*"):
        old.unlink()
    assert main(["plot", "--out", str(out), "--name", name, *argv]) == 0
    return {p.stem for p in folder.glob("*.png")}


def test_one_registration_puts_a_figure_in_bench_plot_and_on_the_page(
    results: Results, registered: list[str]
) -> None:
    figures.register("hvbars", _hv_bars, caption="{problem}: final hypervolume per run")
    registered.append("hvbars")
    stems = _plot(results)
    assert "hvbars_zdt1" in stems and (results.directory / "plots" / "hvbars_zdt1.pdf").is_file()
    page = _page(results)
    assert 'id="fig-hvbars_zdt1"' in page and "zdt1: final hypervolume per run" in page
    assert _plot(results, "--figure", "hvbars") == {"hvbars_zdt1"}


def test_the_page_shows_what_bench_plot_writes_within_the_tables_limits(
    results: Results,
) -> None:
    stems = _plot(results)
    shown = set(re.findall(r'<figure id="fig-([^"]+)"', _page(results)))
    assert shown <= stems
    assert {"fronts_zdt1", "anytime_zdt1", "minobj_zdt1", "box_zdt1", "eaf_zdt1"} <= shown
    diffs = {s for s in stems if s.startswith("eafdiff_")}
    assert diffs == {"eafdiff_zdt1_mopso_vs_nsga2"} and diffs <= shown  # page_limit=1
    assert not any(s.startswith(("trajectory_", "arm_")) for s in stems)  # zdt1: no robot tag


def test_a_figure_applies_to_the_problems_with_its_tag(
    results: Results, registered: list[str]
) -> None:
    figures.register("suite_only", _hv_bars, applies_to="test-suite")
    figures.register("robot_only", _hv_bars, applies_to="robot")
    registered += ["suite_only", "robot_only"]
    stems = _plot(results, "--figure", "suite_only", "--figure", "robot_only")
    assert stems == {"suite_only_zdt1"}


def test_the_page_limits_are_properties_of_the_table(
    results: Results, registered: list[str]
) -> None:
    def three(data: figures.ProblemRuns) -> Iterator[figures.Drawn]:
        for k in range(3):
            yield figures.Drawn(_hv_bars(data), f"n{k}", f"{data.problem}: copy {k}")

    figures.register("three", three, page_limit=2)
    figures.register("offpage", _hv_bars, on_page=False)
    registered += ["three", "offpage"]
    assert {"three_zdt1_n0", "three_zdt1_n1", "three_zdt1_n2", "offpage_zdt1"} <= _plot(results)
    shown = set(re.findall(r'<figure id="fig-([^"]+)"', _page(results)))
    assert {"three_zdt1_n0", "three_zdt1_n1"} <= shown
    assert not shown & {"three_zdt1_n2", "offpage_zdt1"}


def test_nothing_to_draw_is_left_out_of_bench_plot_and_explained_on_the_page(
    results: Results, registered: list[str]
) -> None:
    def empty(data: figures.ProblemRuns) -> Figure:
        raise figures.NotDrawn(f"nothing to draw for {data.problem}")

    figures.register("empty", empty, caption="{problem}: an empty figure")
    registered.append("empty")
    assert not any(s.startswith("empty") for s in _plot(results))
    assert "zdt1: an empty figure: not drawn (nothing to draw for zdt1)" in _page(results)


def test_drawing_leaves_pyplots_state_alone(results: Results) -> None:
    import matplotlib.pyplot as plt

    before = plt.get_fignums()
    drawn = list(figures.draw_all(results))
    assert [d.entry.name for d in drawn if d.figure is not None][:5] == [
        "fronts", "anytime", "minobj", "box", "eaf",
    ]  # fmt: skip
    assert all(isinstance(d.figure, Figure) for d in drawn)
    assert plt.get_fignums() == before


def test_registrations_are_validated(registered: list[str]) -> None:
    with pytest.raises(
        ValueError, match=r"figure 'fronts' is already registered \(built-in\); pass"
    ):
        figures.register("fronts", _hv_bars)
    with pytest.raises(ValueError, match=r"figure name 'a b': use letters, digits"):
        figures.register("a b", _hv_bars)
    with pytest.raises(
        ValueError,
        match="page_limit=-1 is out of range; it must be an integer >= 0; or None for all",
    ):
        figures.register("neg", _hv_bars, page_limit=-1)
    with pytest.raises(ValueError, match="applies_to=3: a problem tag"):
        figures.register("tag", _hv_bars, applies_to=3)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="not callable"):
        figures.register("nodraw", "draw")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="runs='some'; use 'best' or 'all'"):
        figures.PlotOptions(runs="some")
    assert figures.names()[:8] == [
        "fronts", "anytime", "minobj", "box", "eaf", "eafdiff", "trajectory", "arm",
    ]  # fmt: skip


def test_an_unknown_figure_is_a_usage_error_naming_the_registered_ones(
    results: Results, capsys: pytest.CaptureFixture[str]
) -> None:
    out, name = results.directory.parent, results.directory.name
    assert main(["plot", "--out", str(out), "--name", name, "--figure", "front"]) == 2
    err = capsys.readouterr().err
    assert "unknown figure(s) 'front'; registered: fronts, anytime" in err


def test_problem_tags_come_from_the_registry(results: Results) -> None:
    data = figures.ProblemRuns(results, "zdt1")
    assert "test-suite" in data.tags and "robot" not in data.tags
    assert len(data.runs) == 4 and {r.config.problem.name for r in data.runs} == {"zdt1"}


def test_a_figure_asked_for_and_not_drawn_says_why(
    results: Results, capsys: pytest.CaptureFixture[str]
) -> None:
    """One problem cannot be ranked across problems: `--figure cd` writes no diagram and
    says so in one line, instead of nothing."""
    capsys.readouterr()
    assert _plot(results, "--figure", "cd") == set()
    err = capsys.readouterr().err
    assert "note: not drawn: cd_hv: a ranking across problems needs at least 2 problems" in err
