"""The built-in rows of the figure table (registered once, when :mod:`benchmark.figures` is
imported), in the order ``bench plot`` and the page draw them; per problem ``<p>``:

* ``fronts_<p>``: feasible fronts (the best-median run of each algorithm, or all runs);
* ``anytime_<p>``: normalised hypervolume against evaluations;
* ``minobj_<p>``: the minimum of each objective in the archive (the paper's Fig. 6);
* ``box_<p>``: every indicator over seeds;
* ``eaf_<p>``: attainment surfaces (best, median, worst);
* ``eafdiff_<p>_<a>_vs_<b>``: the EAF differences of the duels that matter
  (:func:`benchmark.analysis.selection.eaf_duels`); the page shows the first, the two best;
* ``trajectory_<p>_<a>_<pick>`` and ``arm_<p>_<a>_<pick>`` (problems tagged ``robot``): one
  solution over time (Figs. 8, 10-12) and the arm along it at true scale (Fig. 9), for each
  pick of each algorithm's best-median run, best algorithm (by median hypervolume) first;
  the page shows those of the three best (it asks for the knee only).

Every drawing function is a figure of :mod:`.views` (functions of a ``Results``), so a
notebook draws the same pictures.
"""

from __future__ import annotations

import functools
from collections.abc import Iterator
from types import ModuleType

from algorithms.core.registry import BUILTIN

from .table import REGISTRY, Drawn, NotDrawn, ProblemRuns
from .table import register as _register


def _views() -> ModuleType:
    # the views import pandas and the analysis: only when a figure is drawn, so that the
    # command line can read the table's names at once
    from . import views

    return views


def _fronts(data: ProblemRuns) -> list[Drawn]:
    which = "best-median run" if data.options.runs == "best" else "all runs"
    fig = _views().fronts(data.results, data.problem, runs=data.options.runs)
    return [Drawn(fig, caption=f"{data.problem}: feasible fronts ({which})")]


def _eaf_diffs(data: ProblemRuns) -> Iterator[Drawn]:
    from ..analysis import selection
    from .output import slug

    results, label = data.results, data.problem
    groups = selection.eaf_runs(results, label)
    if not any(len(f) for runs in groups.values() for f in runs):
        raise NotDrawn(f"no run on {label} has a feasible point: no attainment to draw")
    ranked = selection.ranked_algorithms(results, label)
    duels = selection.eaf_duels(sorted(groups), ranked)
    if data.page:  # the page shows the duels that matter: the best against the others
        duels = [pair for pair in duels if ranked and ranked[0] in pair]
    for a, b in duels:
        yield Drawn(
            _views().eaf_diff(results, label, a, b),
            f"{slug(a)}_vs_{slug(b)}",
            f"{label}: EAF differences, {a} vs {b} (where each attains more often)",
        )


def _solutions(data: ProblemRuns) -> Iterator[tuple[str, int, str]]:
    """(algorithm, seed, pick) of each solution figure: every pick of each algorithm's
    best-median run with a feasible point, best algorithm first."""
    from ..analysis import selection

    best = selection.best_median_runs(data.results, data.problem)
    by_rank = selection.ranked_algorithms(data.results, data.problem)
    for alg in selection.ranked(list(best), by_rank):
        run = best[alg]
        if len(run.front):
            for pick in data.options.picks:
                yield alg, run.config.seed_index, pick


def _trajectories(data: ProblemRuns) -> Iterator[Drawn]:
    from .output import slug

    for alg, seed, pick in _solutions(data):
        fig = _views().trajectory(data.results, data.problem, alg, seed=seed, pick=pick)
        caption = f"{data.problem}, {alg} seed {seed}: trajectory of the {pick} solution"
        yield Drawn(fig, f"{slug(alg)}_{pick}", caption)


def _arms(data: ProblemRuns) -> Iterator[Drawn]:
    from .output import slug

    for alg, seed, pick in _solutions(data):
        fig = _views().arm(data.results, data.problem, alg, seed=seed, pick=pick)
        caption = f"{data.problem}, {alg} seed {seed}: the arm along the {pick} solution"
        yield Drawn(fig, f"{slug(alg)}_{pick}", caption)


def register_builtins() -> None:
    """Register the built-in figures (once per process: the table does, when first read)."""
    register = functools.partial(_register, origin=BUILTIN)
    register("fronts", _fronts)
    register(
        "anytime",
        lambda d: _views().anytime(d.results, d.problem),
        caption="{problem}: hypervolume against evaluations",
    )
    register(
        "minobj",
        lambda d: _views().min_objectives(d.results, d.problem),
        caption="{problem}: minimum objectives in the archive",
    )
    register(
        "box",
        lambda d: _views().boxes(d.results, d.problem),
        caption="{problem}: indicators over seeds",
    )
    register(
        "eaf",
        lambda d: _views().eaf(d.results, d.problem),
        caption="{problem}: empirical attainment surfaces (best, median, worst)",
    )
    # on the page, the duels that matter and no more: the best against its three runners-up
    # (selection.EAFDIFF_RIVALS; not imported here, the analysis costs a second to import)
    register("eafdiff", _eaf_diffs, caption="{problem}: EAF differences", page_limit=3)
    # on the page, the knee of the three best algorithms: a page of tens of solutions is
    # too long to read and too heavy to mail
    register("trajectory", _trajectories, applies_to="robot", page_limit=3)
    register("arm", _arms, applies_to="robot", page_limit=3)


REGISTRY.register_later(register_builtins)
