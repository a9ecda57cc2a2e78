"""Empirical attainment functions: surfaces and differences against cases worked by hand and
a brute-force count of the runs attaining each point, empty runs, the pairwise projection of
three objectives, and the figures ``Results`` draws and ``bench plot`` saves."""

from __future__ import annotations

import dataclasses

import matplotlib.pyplot as plt
import moocore
import numpy as np
import pytest
from matplotlib.figure import Figure

from benchmark import Experiment, reporting, run_experiment
from benchmark.analysis import attainment as at
from benchmark.analysis import selection
from benchmark.figures import attainment as eaf_plots
from benchmark.figures import views
from benchmark.results import Results

EMPTY = np.empty((0, 2))

# three runs of two points each (minimised): r1 = {(1,4), (3,2)}, r2 = {(2,3), (4,1)},
# r3 = {(2,5), (5,2)}
RUNS = [
    np.array([[1.0, 4.0], [3.0, 2.0]]),
    np.array([[2.0, 3.0], [4.0, 1.0]]),
    np.array([[2.0, 5.0], [5.0, 2.0]]),
]
# by hand: best = the non-dominated union; median (2 of 3) = the minimal points weakly
# dominated by points of two runs: (2,4) from (1,4)+(2,3), (3,3) from (3,2)+(2,3), (4,2) from
# (3,2)+(4,1) (r3's (2,5) and (5,2) only add dominated ones); worst (3 of 3): r3's points,
# each weakly dominated by a point of r1 and of r2
BEST = [[1, 4], [2, 3], [3, 2], [4, 1]]
MEDIAN = [[2, 4], [3, 3], [4, 2]]
WORST = [[2, 5], [5, 2]]


def test_best_median_worst_surfaces_equal_the_hand_computed_ones() -> None:
    surfaces = at.attainment_surfaces(RUNS)
    assert [(s.level, s.n_runs) for s in surfaces.values()] == [(1, 3), (2, 3), (3, 3)]
    np.testing.assert_array_equal(surfaces["best"].points, BEST)
    np.testing.assert_array_equal(surfaces["median"].points, MEDIAN)
    np.testing.assert_array_equal(surfaces["worst"].points, WORST)
    # the order of the runs and of the points in a run does not matter (moocore needs each
    # run's points contiguous: the module groups them)
    shuffled = [RUNS[2][::-1], RUNS[0], RUNS[1][::-1]]
    np.testing.assert_array_equal(at.attainment_surface(shuffled, 2).points, MEDIAN)


def test_empty_runs_count_as_runs_that_attain_nothing() -> None:
    four = at.attainment_surfaces([*RUNS, EMPTY])  # median of 4 runs: level 2
    assert [s.level for s in four.values()] == [1, 2, 4]
    np.testing.assert_array_equal(four["best"].points, BEST)
    np.testing.assert_array_equal(four["median"].points, MEDIAN)
    assert four["worst"].points.shape == (0, 2)  # no point is attained by all four runs
    five = at.attainment_surfaces([EMPTY, *RUNS, np.empty((0,))])  # median of 5: level 3
    assert five["median"].level == 3
    np.testing.assert_array_equal(five["median"].points, WORST)  # lowered by the empty runs
    nothing = at.attainment_surfaces([EMPTY, EMPTY])
    assert all(s.points.shape == (0, 2) for s in nothing.values())


def test_levels_follow_moocores_percentile_convention() -> None:
    assert [at.attainment_level(50, n) for n in (1, 2, 3, 4, 5, 10)] == [1, 1, 2, 2, 3, 5]
    assert at.attainment_level(0, 7) == 1 and at.attainment_level(100, 7) == 7
    rng = np.random.default_rng(3)
    for n in (1, 2, 3, 4, 5, 7):
        runs = [rng.uniform(0, 1, size=(6, 2)) for _ in range(n)]
        points = np.vstack(runs)
        sets = np.repeat(np.arange(n), 6)
        for p in (0.0, 10.0, 25.0, 100 / 3, 50.0, 200 / 3, 75.0, 100.0):
            theirs = moocore.eaf(points, sets, percentiles=[p])[:, :2]
            ours = at.attainment_surface(runs, at.attainment_level(p, n)).points
            np.testing.assert_allclose(ours, theirs[np.argsort(theirs[:, 0])])
    with pytest.raises(ValueError, match="percentile=101"):
        at.attainment_level(101, 3)
    with pytest.raises(ValueError, match=r"level=4: use 1..3"):
        at.attainment_surface(RUNS, 4)


def test_difference_by_hand_where_a_dominates_b() -> None:
    # A's runs both {(1,3), (3,1)}; B's both {(2,4), (4,2)}: B's attained region lies inside
    # A's, so A attains more often (by the whole share, 1) exactly on A's region minus B's;
    # clipped at (5,5) that is 12 - 5 = 7 square units (A: 8 + 8 - 4, B: 3 + 3 - 1)
    a = [np.array([[1.0, 3.0], [3.0, 1.0]])] * 2
    b = [np.array([[2.0, 4.0], [4.0, 2.0]])] * 2
    d = at.eaf_difference(a, b)
    assert (d.n_a, d.n_b) == (2, 2)
    assert d.a_better.all() and not d.b_better.any()
    np.testing.assert_array_equal(d.diff, 1.0)
    lower, upper = d.clipped((5.0, 5.0))
    assert np.prod(upper - lower, axis=1).sum() == pytest.approx(7.0)
    np.testing.assert_array_equal(d.grand_best, [[1, 3], [3, 1]])
    np.testing.assert_array_equal(d.grand_worst, [[2, 4], [4, 2]])
    np.testing.assert_array_equal(d.median_b, [[2, 4], [4, 2]])
    # swapping the sides flips the sign; one of A's runs as good as B's halves the share
    assert (at.eaf_difference(b, a).diff == -1.0).all()
    half = at.eaf_difference([a[0], b[0]], b)
    np.testing.assert_array_equal(half.diff, 0.5)


def _attains(run: np.ndarray, z: np.ndarray) -> bool:
    return bool(len(run)) and bool((run <= z).all(axis=1).any())


@pytest.mark.parametrize(
    ("sizes_a", "sizes_b"),
    [((3, 1, 4), (2, 5, 1)), ((3, 0, 2, 4), (1, 2, 2, 3)), ((2, 3, 1), (4, 2)), ((0, 0), (2, 3))],
    ids=["equal", "an-empty-run", "3-vs-2-runs", "a-side-all-empty"],
)
def test_difference_equals_a_brute_force_count(sizes_a: tuple, sizes_b: tuple) -> None:
    rng = np.random.default_rng(sum(sizes_a) * 10 + sum(sizes_b))
    a = [rng.uniform(0, 5, size=(k, 2)) for k in sizes_a]
    b = [rng.uniform(0, 5, size=(k, 2)) for k in sizes_b]
    d = at.eaf_difference(a, b)
    for z in rng.uniform(0, 6, size=(1500, 2)):
        expected = np.mean([_attains(r, z) for r in a]) - np.mean([_attains(r, z) for r in b])
        inside = (d.lower <= z).all(axis=1) & (z < d.upper).all(axis=1)
        assert inside.sum() == (expected != 0)  # the rectangles tile without overlapping
        assert d.diff[inside].sum() == pytest.approx(expected)


def test_three_objectives_are_projected_pairwise_to_non_dominated_sets() -> None:
    run = np.array([[1.0, 2.0, 3.0], [2.0, 1.0, 1.0], [3.0, 3.0, 0.0], [1.0, 2.0, 3.0]])
    projected = {pair: at.project([run], pair)[0] for pair in at.objective_pairs(3)}
    assert list(projected) == [(0, 1), (0, 2), (1, 2)]
    np.testing.assert_array_equal(
        projected[(0, 1)][np.argsort(projected[(0, 1)][:, 0])], [[1, 2], [2, 1]]
    )  # (3,3) dominated
    assert len(projected[(0, 2)]) == 3  # (1,3), (2,1), (3,0): no point dominated, duplicate gone
    np.testing.assert_array_equal(
        projected[(1, 2)][np.argsort(projected[(1, 2)][:, 0])], [[1, 1], [3, 0]]
    )
    other = np.array([[0.5, 3.0, 2.0]])
    surfaces = at.pairwise_surfaces([run, other, np.empty((0, 3))])
    assert set(surfaces) == {(0, 1), (0, 2), (1, 2)}
    np.testing.assert_array_equal(surfaces[(0, 1)]["best"].points, [[0.5, 3], [1, 2], [2, 1]])
    np.testing.assert_array_equal(surfaces[(0, 1)]["median"].points, [[1, 3]])  # (2,3) is dominated
    assert surfaces[(1, 2)]["worst"].points.shape == (0, 2)  # the empty run
    none = at.pairwise_surfaces([np.empty((0, 3))], m=3)  # an algorithm that found nothing
    assert all(s.points.shape == (0, 2) for p in none.values() for s in p.values())
    diffs = at.pairwise_differences([run, other], [other, other])
    assert set(diffs) == {(0, 1), (0, 2), (1, 2)} and diffs[(1, 2)].objectives == (1, 2)
    with pytest.raises(ValueError, match="needs 2"):
        at.attainment_surface([run], 1)


def test_invalid_runs_are_refused_with_the_reason() -> None:
    with pytest.raises(ValueError, match="non-finite"):
        at.attainment_surfaces([np.array([[1.0, np.inf]])])
    with pytest.raises(ValueError, match="different numbers of objectives"):
        at.pairwise_surfaces([np.ones((1, 2)), np.ones((1, 3))])
    with pytest.raises(ValueError, match="runs on both sides"):
        at.eaf_difference(RUNS, [])


def test_staircase_and_figures_from_data() -> None:
    verts = eaf_plots.staircase(np.array([[3.0, 1.0], [1.0, 2.0]]), (4.0, 5.0))
    np.testing.assert_array_equal(verts, [[1, 5], [1, 2], [3, 2], [3, 1], [4, 1]])
    before = plt.get_fignums()
    surfaces = {"A": {(0, 1): at.attainment_surfaces([*RUNS, EMPTY])}}
    fig = eaf_plots.attainment_figure(surfaces, ["cost (€)", "time (s)"], overlay=True)
    assert isinstance(fig, Figure) and fig.axes[0].get_xlabel() == "cost (€)"
    legend = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert legend[-1] == "A: worst (4/4 runs): none"
    d = at.eaf_difference(RUNS, [RUNS[2]] * 3)
    fig = eaf_plots.eafdiff_figure({(0, 1): d}, ["f1", "f2"], ("A", "B"), bounds=([0, 0], [6, 6]))
    left, right = fig.axes[:2]
    assert len(left.collections) == 1 and not right.collections  # B is never better here
    assert left.get_xlim() == (0.0, 6.0) and len(fig.axes) == 3  # and the colour bar
    assert plt.get_fignums() == before
    lo, hi = at.default_bounds(RUNS, [EMPTY])  # the points' range (1..5) widened by 5%
    np.testing.assert_allclose([lo, hi], [[0.8, 0.8], [5.2, 5.2]])
    with pytest.raises(ValueError, match="one value per objective"):
        eaf_plots.eafdiff_figure({(0, 1): d}, ["f1", "f2"], ("A", "B"), bounds=([0], [6]))


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory) -> Results:
    exp = Experiment(
        name="eaf",
        out=tmp_path_factory.mktemp("eaf"),
        problems=["zdt1", ("dtlz2", {"n_obj": 3})],
        algorithms=["nsga2", "mopso"],
        seeds=2,
        budget=400,
        pop=20,
    )
    return run_experiment(exp)


def test_results_draw_the_eaf_figures(results: Results) -> None:
    before = plt.get_fignums()
    runs = selection.eaf_runs(results, "zdt1")
    assert sorted(runs) == ["mopso", "nsga2"] and all(len(r) == 2 for r in runs.values())
    fig = views.eaf(results, "zdt1")
    assert len(fig.axes) == 2 and fig.axes[0].get_title() == "mopso"
    assert len(views.eaf(results, "dtlz2").axes) == 3 * 2  # a row per objective pair
    diff = views.eaf_diff(results, "dtlz2", a="nsga2")
    assert len(diff.axes) == 3 * 2 + 3  # two panels and a colour bar per pair
    assert diff.axes[0].get_title().startswith("nsga2 attains more often than mopso")
    assert plt.get_fignums() == before


def test_save_plots_writes_the_eaf_figures(results: Results) -> None:
    zdt1 = Results(
        results.directory, keys=[r.key for r in results.runs if r.config.problem.name == "zdt1"]
    )  # one problem keeps the test short; save_plots draws every figure of bench plot
    paths = reporting.save_plots(zdt1)
    names = {p.name for p in paths}
    assert {"eaf_zdt1.png", "eaf_zdt1.pdf", "eafdiff_zdt1_mopso_vs_nsga2.png"} <= names
    assert all(p.parent == results.directory / "plots" and p.stat().st_size for p in paths)


def test_results_eaf_errors_name_the_valid_algorithms(results: Results) -> None:
    with pytest.raises(ValueError, match=r"algorithm 'nsga3' has no runs on zdt1; one of mopso, "):
        views.eaf_diff(results, "zdt1", a="nsga3")
    with pytest.raises(ValueError, match="choose two different algorithms"):
        views.eaf_diff(results, "zdt1", a="nsga2", b="nsga2")
    only = Results(
        results.directory, keys=[r.key for r in results.runs if r.config.algorithm.name == "nsga2"]
    )
    with pytest.raises(ValueError, match="compares two algorithms; zdt1 has runs of nsga2 only"):
        views.eaf_diff(only, "zdt1")
    # a run that raised counts as an empty run: it lowers every level
    failed = Results(results.directory)
    failed.failed = [dataclasses.replace(only.runs[0].config, seed_index=9)]
    counted = selection.eaf_runs(failed, only.runs[0].config.problem.label)["nsga2"]
    assert [len(f) > 0 for f in counted] == [True, True, False]


def test_many_algorithms_get_the_best_against_its_runners_up(
    results: Results, monkeypatch: pytest.MonkeyPatch
) -> None:
    from benchmark.analysis import selection

    monkeypatch.setattr(selection, "EAFDIFF_ALL_PAIRS", 1)
    zdt1 = Results(
        results.directory, keys=[r.key for r in results.runs if r.config.problem.name == "zdt1"]
    )
    hv = zdt1.summary().query("indicator == 'hv'").sort_values("median", ascending=False)
    best, rival = list(hv.algorithm)
    paths = reporting.save_plots(zdt1, figures=["eafdiff"])
    assert {p.name for p in paths} == {
        f"eafdiff_zdt1_{best}_vs_{rival}.png",
        f"eafdiff_zdt1_{best}_vs_{rival}.pdf",
    }


def test_the_duels_of_the_two_best_come_first() -> None:
    from benchmark.analysis.selection import eaf_duels

    by_rank = ["c", "a", "d", "b"]  # best first
    assert eaf_duels(["a", "b", "c", "d"], by_rank) == [
        ("a", "c"), ("c", "d"), ("b", "c"), ("a", "d"), ("a", "b"), ("b", "d"),
    ]  # fmt: skip
    many = ["a", "b", "c", "d", "e"]
    assert eaf_duels(many, ["e", "d", "c", "b", "a"]) == [("e", "d"), ("e", "c"), ("e", "b")]
    assert eaf_duels(["a"], ["a"]) == []
