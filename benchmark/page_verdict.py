"""The answer first: the verdict at the top of the experiment page (:mod:`benchmark.page`).

With at least two problems and three optimisers the verdict is the ranking across the
problems (Friedman, then pairwise Wilcoxon signed-rank tests with Holm's correction,
:meth:`Results.ranking <benchmark.results.Results.ranking>`, with its critical-difference
diagram); with two problems or more, the runtime ECDF of the whole experiment and the area
under it (:func:`benchmark.figures.views.ecdf`, :meth:`Results.auc`), the ECDF per group of problems
where the suites' members are grouped (by suite, arm, family, tier:
``Results.problem_groups()``; folded), a paragraph when the area and the final hypervolume
put different optimisers first (saying whose gap leads at the smallest and the largest
default budget), and a line per problem: which optimiser has the best median hypervolume and
whether the difference to each other one is significant (the summary's ``p_holm``,
Holm-corrected Wilcoxon signed-rank over the seed pairs, or Mann–Whitney where the seeds
differ). With one problem, that line is the verdict.

A part that cannot be computed (an experiment a method refuses, or a trajbench without the
method) leaves a one-line note saying why in its place: the page never fails for it.
"""

from __future__ import annotations

import functools
import html
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, TypeVar

import pandas as pd

from .analysis import aggregates
from .analysis.statistics import ALPHA, test_label
from .figures import views
from .page_html import figure_html, note, table

if TYPE_CHECKING:
    from .results import Results

T = TypeVar("T")

#: the ranking across problems needs at least this many problems and optimisers
MIN_PROBLEMS, MIN_OPTIMISERS = 2, 3
#: a per-problem list longer than this is folded
FOLD_ROWS = 12


def optional(what: str, call: Callable[[], T]) -> tuple[T | None, str]:
    """``(call(), "")``, or ``(None, note)`` when ``call`` raises ``ValueError`` (the data does
    not allow it), ``NotImplementedError`` or ``AttributeError`` (this trajbench has no such
    method yet): the note is one line saying why ``what`` is not shown."""
    try:
        return call(), ""
    except AttributeError:
        return None, f"{what}: not available in this version of trajbench"
    except NotImplementedError as exc:
        return None, f"{what}: not implemented yet{f' ({exc})' if str(exc) else ''}"
    except ValueError as exc:
        return None, f"{what}: not shown ({exc})"


def best_on(summary: pd.DataFrame, label: str, alpha: float = ALPHA) -> dict[str, Any] | None:
    """The hypervolume verdict on problem ``label``: ``best`` (the summary's best median, ties
    broken by name: the one the summary's tests compare with), its ``median`` and ``iqr``,
    ``shared`` (the other optimisers with exactly the same median, by name) and the rest split
    into ``separated`` and ``not_separated`` lists of (name, p_holm) by ``p_holm < alpha``,
    best first; ``None`` when the summary has no hypervolume row for ``label``."""
    hv = summary[(summary.problem == label) & (summary.indicator == "hv")]
    if hv.empty:
        return None
    best = str(hv["best"].iloc[0])
    rows = hv.set_index("algorithm")
    median = float(rows.at[best, "median"])
    others = rows.drop(index=best).sort_values("median", ascending=False, na_position="last")
    same = others["median"] == median  # NaN never equals: an undefined best shares nothing
    pairs = [(str(a), float(p)) for a, p in others.loc[~same, "p_holm"].items()]
    return {
        "best": best,
        "median": median,
        "iqr": float(rows.at[best, "iqr"]),
        "shared": sorted(str(a) for a in others.index[same]),
        "separated": [(a, p) for a, p in pairs if p < alpha],
        "not_separated": [(a, p) for a, p in pairs if not p < alpha],
    }


def _names(pairs: list[tuple[str, float]], last: str) -> str:
    """``a (p = 0.01), b (p = 0.2) <last> c (p = 0.3)``."""
    return _join([f"{html.escape(a)} (p = {p:.2g})" for a, p in pairs], last)


def _join(texts: list[str], last: str) -> str:
    """``a, b <last> c``."""
    return texts[0] if len(texts) == 1 else f"{', '.join(texts[:-1])} {last} {texts[-1]}"


def problem_sentence(summary: pd.DataFrame, label: str, alpha: float = ALPHA) -> str:
    """One HTML sentence: the best optimiser on ``label`` by median hypervolume (or those that
    share the best median) and whether its difference to each other optimiser is significant
    at ``alpha``."""
    found = best_on(summary, label, alpha)
    if found is None:
        return f"No hypervolume for {html.escape(label)}."
    best = f"<strong>{html.escape(found['best'])}</strong>"
    where = html.escape(label)
    sep, tied = found["separated"], found["not_separated"]
    tests = summary.loc[summary.problem == label, "test"] if "test" in summary else []
    test = f"{test_label(tests)} at α = {alpha:g}"
    if found["shared"]:
        names = [best, *(f"<strong>{html.escape(a)}</strong>" for a in found["shared"])]
        head = (
            f"{_join(names, 'and')} share the best median hypervolume on {where} "
            f"({found['median']:.4g})"
        )
        if not sep and not tied:
            return head + "; no optimiser is ahead."
        rest = [f"significantly better than {_names(sep, 'and')}"] if sep else []
        rest += [f"not significantly better than {_names(tied, 'or')}"] if tied else []
        return f"{head}; {html.escape(found['best'])} is {', '.join(rest)}; {test}."
    head = (
        f"{best} has the best median hypervolume on {where} "
        f"({found['median']:.4g}, IQR {found['iqr']:.2g})"
    )
    if not sep and not tied:
        return head + "; it is the only optimiser."
    if not tied:
        return f"{head}, significantly better than every other optimiser ({test})."
    if not sep:
        return f"{head}, but not significantly better than {_names(tied, 'or')}; {test}."
    return (
        f"{head}: significantly better than {_names(sep, 'and')}, but not than "
        f"{_names(tied, 'or')}; {test}."
    )


def _winners(summary: pd.DataFrame, labels: list[str], anchors: dict[str, str]) -> str:
    """Per problem: the best optimiser and the ones it is (not) separated from, linked to the
    problem's section."""
    rows = []
    for label in labels:
        found = best_on(summary, label)
        if found is None:
            continue
        link = f'<a href="#{anchors[label]}">{html.escape(label)}</a>'
        rows.append(
            f'<tr><td class="text">{link}</td><td class="text"><strong>'
            f"{' = '.join(html.escape(a) for a in [found['best'], *found['shared']])}"
            f"</strong></td><td>{found['median']:.4g}</td>"
            f'<td class="text">{", ".join(html.escape(a) for a, _ in found["separated"])}</td>'
            f'<td class="text">{", ".join(html.escape(a) for a, _ in found["not_separated"])}'
            "</td></tr>"
        )
    head = (
        '<tr><th class="text">problem</th><th class="text">best (median hv)</th>'
        '<th class="num">median hv</th><th class="text">significantly better than</th>'
        '<th class="text">not separated from</th></tr>'
    )
    body = (
        f'<div class="scroll"><table id="winners"><thead>{head}</thead>'
        f"<tbody>{''.join(rows)}</tbody></table></div>"
    )
    title = f"The best optimiser on each of the {len(labels)} problems"
    if len(rows) > FOLD_ROWS:
        return f"<details><summary>{title}</summary>{body}</details>"
    return f"<h3>{title}</h3>{body}"


def _ranking(results: Results, alpha: float) -> list[str]:
    ranking, why = optional("ranking across problems", lambda: results.ranking(alpha=alpha))
    if ranking is None:
        return [note(why)]
    a = ranking.attrs
    first = str(ranking.algorithm.iloc[0])
    tied = str(ranking.not_separated_from.iloc[0])
    if a["friedman_p"] >= alpha:
        tail = (
            f"; Friedman's test finds no difference among the optimisers over these problems "
            f"(p = {a['friedman_p']:.2g})."
        )
    elif tied:
        tail = (
            f" (Friedman p = {a['friedman_p']:.2g}); {a['pairwise_test']} do not separate it "
            f"from {html.escape(tied)}."
        )
    else:
        tail = (
            f" (Friedman p = {a['friedman_p']:.2g}), separated from every other optimiser by "
            f"{a['pairwise_test']}."
        )
    lead = (
        f'<p class="lead">Across {a["n_problems"]} problems, <strong>{html.escape(first)}'
        f"</strong> has the best mean rank by hypervolume "
        f"({float(ranking.mean_rank.iloc[0]):.2f} of {len(ranking)}){tail}</p>"
    )
    cells = [f'<div class="cell">{table(ranking, "ranking", digits="short")}</div>']
    lead = "<h3>Ranking across the problems</h3>" + lead
    fig, why = optional("critical-difference diagram", lambda: views.cd(results, alpha=alpha))
    cells.append(
        note(why)
        if fig is None
        else figure_html(fig, "Critical-difference diagram (hypervolume)", "cd", wide=False)
    )
    return [lead, f'<div class="grid">{"".join(cells)}</div>']


def _runtimes(results: Any) -> list[str]:
    """The runtime ECDF of the experiment and the areas under it (or notes saying why not).
    ``results`` is a :class:`Results`, typed ``Any`` because results without runtimes or
    ``auc`` still draw the page (a note stands in for them)."""
    cells = []
    fig, why = optional("runtime ECDF", lambda: views.ecdf(results))
    cells.append(
        note(why)
        if fig is None
        else figure_html(fig, "Runtime ECDF over problems, targets and seeds", "ecdf", wide=False)
    )
    auc, why = optional("area under the ECDF", lambda: results.auc())
    cells.append(note(why) if auc is None else _areas(auc))
    head = "<h3>Runtimes: how soon each optimiser reaches the hypervolume targets</h3>"
    return [head, f'<div class="grid">{"".join(cells)}</div>', *_grouped_ecdfs(results)]


def _grouped_ecdfs(results: Any) -> list[str]:
    """Per grouping of the problems with two groups or more (the suite, or a tag of the
    suites' members such as ``arm``, ``family``, ``tier``: ``Results.problem_groups()``), the
    runtime ECDF per group, folded."""
    groups, _ = optional("problem groups", lambda: results.problem_groups())
    if groups is None:
        return []
    parts = []
    for column in groups.columns:
        values = sorted({str(v) for v in groups[column] if str(v)})
        if column == "problem" or len(values) < 2:
            continue
        draw = functools.partial(views.ecdf, results, by=column)
        fig, why = optional(f"runtime ECDF per {column}", draw)
        inner = (
            note(why)
            if fig is None
            else figure_html(fig, f"Runtime ECDF per {column}", f"ecdf-{column}", wide=True)
        )
        title = f"Runtime ECDF per {html.escape(str(column))} ({len(values)} groups)"
        parts.append(
            f'<details id="d-ecdf-{html.escape(str(column))}"><summary>{title}</summary>'
            f"{inner}</details>"
        )
    return parts


#: the columns of ``Results.auc()`` the page shows (the others go into the caption)
AUC_COLUMNS = ("algorithm", "auc", "low", "high", "instances")


def _areas(auc: pd.DataFrame) -> str:
    """The cell of the areas under the ECDFs: the leader in a sentence, then the table (the
    columns of :data:`AUC_COLUMNS` when present, best first; otherwise every column)."""
    frame = auc if isinstance(auc.index, pd.RangeIndex) else auc.reset_index()
    if not set(AUC_COLUMNS[:4]) <= set(frame.columns):
        return (
            '<div class="cell"><p class="note">Area under each ECDF.</p>'
            f"{table(frame, 'auc', digits='short')}</div>"
        )
    frame = frame.sort_values("auc", ascending=False, kind="stable")
    first = frame.iloc[0]

    def one(column: str) -> str:
        values = frame[column].unique() if column in frame.columns else []
        return f"{values[0]:g}" if len(values) == 1 else ""

    level, draws, budget = one("confidence"), one("n_boot"), one("budget")
    interval = f"{float(level) * 100:g} % bootstrap interval" if level else "bootstrap interval"
    text = (
        "By the area under its runtime ECDF (normalised to [0, 1] over log evaluations up to "
        f"the budget), <strong>{html.escape(str(first['algorithm']))}</strong> leads "
        f"({float(first['auc']):.3g}, {interval} {float(first['low']):.3g} – "
        f"{float(first['high']):.3g} over the instances"
        + (f", {draws} draws" if draws else "")
        + (f"; budget {budget} evaluations" if budget else "")
        + ")."
    )
    shown = frame[[c for c in AUC_COLUMNS if c in frame.columns]]
    return f'<div class="cell"><p>{text}</p>{table(shown, "auc", digits="short")}</div>'


def _final_leader(results: Any, summary: pd.DataFrame, labels: list[str], alpha: float) -> str:
    """The optimiser the final hypervolume puts first: the ranking's first when there is a
    ranking, else the one best (by median hv) on the most problems (ties: by name)."""
    ranking, _ = optional("ranking", lambda: results.ranking(alpha=alpha))
    if ranking is not None and len(ranking):
        return str(ranking.algorithm.iloc[0])
    wins: dict[str, int] = {}
    for label in labels:
        found = best_on(summary, label, alpha)
        if found is not None:
            wins[found["best"]] = wins.get(found["best"], 0) + 1
    return min(wins, key=lambda a: (-wins[a], a)) if wins else ""


def _agreement(results: Any, summary: pd.DataFrame, labels: list[str], alpha: float) -> list[str]:
    """When the area under the ECDF and the final hypervolume put different optimisers
    first, one paragraph that says so and why, from the gaps at the smallest and the
    largest default budget (the median over the problems of each optimiser's median gap);
    nothing when they agree or either cannot be computed."""
    auc, _ = optional("area under the ECDF", lambda: results.auc())
    if auc is None or "auc" not in auc or not len(auc):
        return []
    by_area = str(auc.sort_values("auc", ascending=False, kind="stable").algorithm.iloc[0])
    final = _final_leader(results, summary, labels, alpha)
    if not final or final == by_area:
        return []
    budgets, _ = optional("budgets", lambda: aggregates.default_budgets(results.budget()))
    gaps = None
    if budgets:
        ends = [budgets[0], budgets[-1]]
        gaps, _ = optional("fixed budgets", lambda: results.fixed_budget(ends))
    why = ""
    if budgets and gaps is not None and len(gaps):
        typical = gaps.groupby(["budget", "algorithm"])["median"].median()
        early, late = typical.loc[budgets[0]], typical.loc[budgets[-1]]
        first, last = str(early.idxmin()), str(late.idxmin())
        why = (
            f" The median over the problems of each optimiser's median gap is smallest for "
            f"<strong>{html.escape(first)}</strong> at {budgets[0]:,} evaluations and for "
            f"<strong>{html.escape(last)}</strong> at {budgets[-1]:,}"
            + (
                f": {html.escape(by_area)} leads at small budgets, {html.escape(final)} at the end."
                if (first, last) == (by_area, final)
                else "."
            )
        )
    return [
        '<p class="lead">The two verdicts differ: <strong>'
        f"{html.escape(by_area)}</strong> has the largest area under the runtime ECDF, which "
        "counts every target from the first generation to the budget, while <strong>"
        f"{html.escape(final)}</strong> comes first by the final hypervolume.{why}</p>"
    ]


def verdict(
    results: Results,
    summary: pd.DataFrame,
    labels: list[str],
    anchors: dict[str, str],
    alpha: float = ALPHA,
) -> str:
    """The verdict section (``<section id="verdict">``) of the page: see the module's text.
    ``labels`` are the problems in page order, ``anchors`` their sections' ids."""
    parts = ['<section id="verdict"><h2>Verdict</h2>']
    algorithms = sorted(summary.algorithm.unique())
    if len(labels) == 1:
        parts.append(f'<p class="lead">{problem_sentence(summary, labels[0], alpha)}</p>')
    else:
        if len(labels) >= MIN_PROBLEMS and len(algorithms) >= MIN_OPTIMISERS:
            parts += _ranking(results, alpha)
        else:
            parts.append(
                note(
                    f"A ranking across problems needs at least {MIN_PROBLEMS} problems and "
                    f"{MIN_OPTIMISERS} optimisers; this experiment has {len(labels)} problems "
                    f"and {len(algorithms)} optimisers."
                )
            )
        parts += _runtimes(results)
        parts += _agreement(results, summary, labels, alpha)
        parts.append(_winners(summary, labels, anchors))
    parts.append("</section>")
    return "".join(parts)
