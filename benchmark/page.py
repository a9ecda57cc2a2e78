"""One self-contained HTML page per experiment (``bench report --html``), written to be read.

From the top: the verdict (:mod:`benchmark.page_verdict`: the ranking across the problems with
its critical-difference diagram, the runtime ECDF of the experiment, the best optimiser on each
problem and whether it is significantly better), a table of contents, then per problem the
comparison table of a paper (:func:`benchmark.analysis.tables.comparison`: median (IQR) of every
indicator per optimiser, best bold, second underlined, † where the difference to the best is
significant) beside the problem's figures in a grid — two columns on a wide window, one on a
narrow one — and last the full-precision tables (summary, per-run table, reference sets), the
configuration and the package versions, folded (``<details>``). The figures are those of the
figure table (:mod:`benchmark.figures`) that it puts on the page: fronts, anytime curves,
minimum objectives, indicator boxes, attainment functions and the EAF differences of the best
optimiser (by median hypervolume) against the others, and on robot problems the trajectories
and arm snapshots of chosen solutions, and (for up to :data:`ANIMATED_PROBLEMS` robot
problems) an animated GIF of the arm along the chosen solution of ``bench trajectory``.

Figures are embedded as ``data:`` URIs and the style sheet is inline, so the file opens from the
file system, offline, in any browser, and can be mailed as one attachment. The full-precision
tables write numbers in Python's shortest round-trip form (as the CSV files of ``bench
report``), so the page and ``report/*.csv`` agree to the last digit. Wide tables scroll inside
their own box: the page is never wider than the window. A small inline script records the
layout (page and window width, anything wider than the window, images loaded) in attributes of
``<body>`` for tests; opened as ``report.html?open`` it unfolds every ``<details>``.
"""

from __future__ import annotations

import datetime as dt
import html
import json
from pathlib import Path
from typing import Any

import pandas as pd

from . import atomic
from .analysis import tables
from .analysis.report import summary_indicators
from .analysis.statistics import ALPHA, test_label
from .figures import PlotOptions, draw_problem
from .figures.output import slug
from .indicators import NORMALISATION
from .page_html import cell, figure_html, note, scroll, table
from .page_verdict import problem_sentence, verdict
from .results import Results

__all__ = ["cell", "figure_html", "instances", "render", "table", "write_page"]

_STYLE = """
* { box-sizing: border-box; }
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; margin: 0 auto;
       max-width: 1500px; padding: 1rem 1.5rem 4rem; color: #222; line-height: 1.45; }
p, li, figcaption, summary { overflow-wrap: anywhere; }
h1 { font-size: 1.7em; margin: 0.6em 0 0.2em; }
h2 { margin-top: 2.4em; border-bottom: 1px solid #ccc; padding-bottom: 0.2em; }
h3 { margin-top: 2.2em; font-size: 1.25em; }
a { color: #1f5fa8; }
a.up { float: right; font-size: 0.7em; font-weight: normal; text-decoration: none; }
.lead { font-size: 1.08em; background: #f4f7fb; border-left: 4px solid #3b6ea5;
        padding: 0.6em 1em; margin: 0.8em 0 1.2em; }
.note { color: #555; font-size: 0.9em; }
.grid { display: grid; gap: 1.2rem 1.6rem; align-items: start; grid-auto-flow: dense;
        grid-template-columns: repeat(auto-fill, minmax(min(100%, 34rem), 1fr)); }
.grid > * { min-width: 0; margin: 0; }
.grid > .wide { grid-column: 1 / -1; }
figure { margin: 0; }
figure img { display: block; max-width: 100%; max-height: 92vh; width: auto; height: auto;
             margin: 0 auto; }
figcaption { font-size: 0.88em; color: #555; margin-top: 0.3em; text-align: center; }
.scroll { overflow-x: auto; max-width: 100%; }
table { border-collapse: collapse; font-size: 0.85em; margin: 0.4em 0 1em; }
th, td { border: 1px solid #ddd; padding: 0.25em 0.55em; text-align: right;
         white-space: nowrap; font-variant-numeric: tabular-nums; }
th { background: #f3f3f3; } .text { text-align: left; }
table.cmp { font-size: 0.9em; }
table.cmp caption { caption-side: bottom; text-align: left; font-size: 0.85em; color: #555;
                    padding-top: 0.3em; white-space: normal; }
.dagger { color: #a33; padding-left: 0.15em; }
details { margin: 0.7em 0; border: 1px solid #ddd; border-radius: 4px; padding: 0.4em 0.9em; }
details[open] > summary { margin-bottom: 0.5em; }
summary { cursor: pointer; font-weight: 600; }
nav#contents { background: #fafafa; border: 1px solid #e4e4e4; border-radius: 4px;
               padding: 0.4em 1.2em; margin: 1.5em 0; }
nav#contents h2 { margin: 0.4em 0; border: none; font-size: 1.1em; }
nav#contents ol { margin: 0.2em 0; } nav#contents ol ol { columns: 16em; }
pre { background: #f7f7f7; padding: 0.8em; overflow-x: auto; font-size: 0.85em; }
"""

#: the page's own script: opened as ``report.html?open`` (or printed) it unfolds every
#: ``<details>``; once loaded it records on ``<body>`` the page's width, the window's, the
#: elements reaching past the window's edge (except inside a box that scrolls or clips), the
#: images wider than their figure, the column count of each problem's grid, the
#: ``<details>`` open and the images that loaded — what the layout test reads; it changes
#: nothing a reader sees
_SCRIPT = """
const unfold = () => document.querySelectorAll('details').forEach(d => { d.open = true; });
if (/[?&]open(&|=|$)/.test(location.search)) unfold();
addEventListener('beforeprint', unfold);  // a printed page shows every table
addEventListener('load', () => {
  const root = document.documentElement, edge = root.clientWidth + 1;
  const name = e => e.tagName.toLowerCase() + (e.id ? '#' + e.id : '');
  const clipped = e => {
    for (let a = e.parentElement; a; a = a.parentElement) {
      if (getComputedStyle(a).overflowX !== 'visible') return true;
    }
    return false;
  };
  const over = [...document.body.querySelectorAll('*')]
    .filter(e => e.getBoundingClientRect().right > edge && !clipped(e)).map(name);
  const images = [...document.images], ok = images.filter(i => i.complete && i.naturalWidth);
  const spill = images.filter(i => i.getBoundingClientRect().width >
    i.parentElement.getBoundingClientRect().width + 1).map(i => name(i.parentElement));
  const columns = [...document.querySelectorAll('section.problem .grid')].map(
    g => getComputedStyle(g).gridTemplateColumns.split(' ').length);
  const folds = [...document.querySelectorAll('details')];
  document.body.dataset.layout = JSON.stringify({page: root.scrollWidth,
    window: root.clientWidth, over: over.slice(0, 20), spill: spill, columns: columns,
    open: folds.filter(d => d.open).length + '/' + folds.length});
  document.body.dataset.images = ok.length + '/' + images.length;
});
"""

#: per-run columns of the page (those present): identity, counts, timings
RUN_COLUMNS = (
    "key",
    "problem",
    "algorithm",
    "seed",
    "counts.evaluations",
    "counts.feasible_fraction",
    "counts.front_size",
    "counts.nonfinite",
    "timings.wall_seconds",
    "details.evaluator_path",
)

#: with more problems than this, each problem's table and figures are folded under its
#: heading and verdict line, so the page can be scanned problem by problem
FOLD_PROBLEMS = 6

#: what the page asks of the figure table: each algorithm's best-median front, and the
#: knee of each solution figure (how many of those, and which figures, is the table's
#: ``on_page`` / ``page_limit``)
PAGE_OPTIONS = PlotOptions(runs="best", picks=("knee",))

#: the most robot problems whose chosen solution the page animates (each GIF is a few hundred
#: kB); beyond it, each section says which command writes the animation
ANIMATED_PROBLEMS = 6


def anchors(labels: list[str]) -> dict[str, str]:
    """Per problem label, the ``id`` of its section: ``p-<slug>``, made unique."""
    out: dict[str, str] = {}
    used: set[str] = set()
    for label in labels:
        base = f"p-{slug(label)}"
        ident, k = base, 1
        while ident in used:
            k += 1
            ident = f"{base}-{k}"
        used.add(ident)
        out[label] = ident
    return out


def comparisons(summary: pd.DataFrame) -> dict[str, pd.DataFrame]:
    """Per indicator of the summary, the paper table of :func:`tables.comparison` (problems ×
    optimisers of :class:`tables.Cell`), computed once for every problem section."""
    return {
        name: tables.comparison(summary, name, higher, ALPHA)
        for name, higher in summary_indicators(summary)
    }


def comparison_cells(
    summary: pd.DataFrame, label: str, by_indicator: dict[str, pd.DataFrame] | None = None
) -> pd.DataFrame:
    """The paper table's cells of problem ``label``: rows = optimisers best first (by median
    hypervolume, as :func:`benchmark.analysis.selection.ranked_algorithms`), columns = the summary's indicators, values =
    :class:`tables.Cell` (or ``None``). ``by_indicator``: :func:`comparisons` of ``summary``
    when already at hand."""
    by_indicator = comparisons(summary) if by_indicator is None else by_indicator
    columns = {
        name: frame.loc[label] for name, frame in by_indicator.items() if label in frame.index
    }
    cells = pd.DataFrame(columns)
    hv = summary[(summary.problem == label) & (summary.indicator == "hv")]
    order = [str(a) for a in hv.sort_values("median", ascending=False).algorithm]
    order += sorted(set(cells.index) - set(order))
    return cells.reindex(order)


def _problem_section(
    results: Results,
    summary: pd.DataFrame,
    by_indicator: dict[str, pd.DataFrame],
    label: str,
    ident: str,
    *,
    lead: bool,
    fold: bool,
    animate: bool | str = False,
) -> str:
    """A problem's section: its verdict line (``lead``; with one problem it is the page's
    verdict already), then its comparison table and figures in a grid (a figure with nothing
    to draw leaves a note saying why), with the animation of its chosen solution when
    ``animate`` is True (a string: the note saying why not), folded when ``fold``. ``by_indicator``: the :func:`comparisons` of
    ``summary``."""
    cells = comparison_cells(summary, label, by_indicator)
    n_seeds = int(summary[summary.problem == label]["n"].max())
    ref = results.reference_sets().get(label)
    normalised = f", normalisation {normalisation(ref)}" if ref is not None else ""
    tests = summary.loc[summary.problem == label, "test"] if "test" in summary else []
    legend = tables.legend(ALPHA, test_label(tests))
    caption = f"{label}, {n_seeds} seeds{normalised}. {legend[0].upper()}{legend[1:]}."
    cmp = tables.html_cells(cells, "optimiser", caption, table_id=f"cmp-{ident}")
    items = [f'<div class="cell">{scroll(cmp)}</div>']
    for item in draw_problem(results, label, PAGE_OPTIONS, page=True):
        if item.figure is None:
            items.append(note(f"{item.caption}: not drawn ({item.reason})"))
        else:
            items.append(figure_html(item.figure, item.caption, figure_id=item.stem))
    if animate is True:
        items.append(_animation(results, label, ident))
    elif animate:  # a robot problem past the page's limit: say why there is no animation
        items.append(note(f"animation: not drawn ({animate})"))
    grid = f'<div class="grid">{"".join(items)}</div>'
    if fold:
        grid = _folded(f"d-{ident}", f"{html.escape(label)}: table and figures", grid)
    sentence = f'<p class="lead">{problem_sentence(summary, label, ALPHA)}</p>' if lead else ""
    return (
        f'<section id="{ident}" class="problem"><h3>{html.escape(label)}'
        '<a class="up" href="#contents" title="back to the contents">contents ↑</a></h3>'
        f"{sentence}{grid}</section>"
    )


def _animation(results: Results, label: str, ident: str) -> str:
    """The arm moving along the problem's chosen solution, as an animated GIF in a figure."""
    import base64

    from .trajectory_files import animation_gif

    try:
        data, caption = animation_gif(results, label)
    except ValueError as exc:  # no feasible point: a note, as a figure that cannot be drawn
        return note(f"animation: not drawn ({exc})")
    alt = html.escape(caption)
    src = "data:image/gif;base64," + base64.b64encode(data).decode("ascii")
    return (
        f'<figure id="fig-animation-{html.escape(ident)}"><img alt="{alt}" src="{src}">'
        f"<figcaption>{alt} (bench trajectory writes it with the trajectory's files)"
        "</figcaption></figure>"
    )


def _animated(results: Results, labels: list[str]) -> dict[str, bool | str]:
    """Per robot problem, True when the page animates it (all of them when there are few
    enough), else the reason it does not."""
    from .figures.table import ProblemRuns

    robots = [label for label in labels if "robot" in ProblemRuns(results, label).tags]
    if len(robots) <= ANIMATED_PROBLEMS:
        return dict.fromkeys(robots, True)
    why = (
        f"{len(robots)} robot problems, more than the page's {ANIMATED_PROBLEMS}; "
        "bench trajectory --problem P writes one"
    )
    return dict.fromkeys(robots, why)


def normalisation(ref: Any) -> str:
    """How a reference set normalises, as the tables name it: its ``name`` (``"fixed: <set>"``,
    ``"analytic"``, ``"experiment union"``) where the reference set has one, else its kind,
    then the normalisation's version, e.g. ``"fixed: robot-v2, coco-v2"``."""
    return f"{getattr(ref, 'name', '') or ref.kind}, {NORMALISATION}"


def reference_row(label: str, ref: Any) -> dict[str, Any]:
    """One row of the reference-set table: problem, normalisation, kind, points, ideal and
    nadir (full precision), and the source, SHA-256 and hypervolume of the reference set
    itself where it records them."""
    row: dict[str, Any] = {
        "problem": label,
        "normalisation": normalisation(ref),
        "kind": ref.kind,
        "points": len(ref.points),
        "ideal": " ".join(repr(float(v)) for v in ref.ideal),
        "nadir": " ".join(repr(float(v)) for v in ref.nadir),
    }
    for extra in ("source", "sha256", "hv"):
        if hasattr(ref, extra):
            row[extra] = getattr(ref, extra)
    return row


def _contents(labels: list[str], ids: dict[str, str]) -> str:
    problems = "".join(
        f'<li><a href="#{ids[label]}">{html.escape(label)}</a></li>' for label in labels
    )
    return (
        '<nav id="contents"><h2>Contents</h2><ol>'
        '<li><a href="#verdict">Verdict</a></li>'
        f'<li><a href="#per-problem">Per problem</a><ol>{problems}</ol></li>'
        '<li><a href="#full-tables">Full-precision tables</a>: '
        '<a href="#d-summary">summary</a>, <a href="#d-runs">runs</a>, '
        '<a href="#d-reference">reference sets</a></li>'
        '<li><a href="#configuration">Configuration and versions</a></li>'
        "</ol></nav>"
    )


def _folded(ident: str, title: str, inner: str, *, open_: bool = False) -> str:
    flag = " open" if open_ else ""
    return f'<details id="{ident}"{flag}><summary>{title}</summary>{inner}</details>'


def instances(results: Results, experiment: dict[str, Any] | None) -> pd.DataFrame:
    """The problems of the page, one row per table label in order: ``problem`` (the label),
    ``name`` (registry name), ``suite`` (``""`` when listed itself), ``member`` (the suite's
    label for it) and ``runs`` (finished runs). From ``experiment.json``'s ``instances``
    (written by ``bench run`` since suites exist); stores written before list every label of
    the runs, suite unknown (``""``)."""
    counts: dict[str, int] = {}
    names: dict[str, str] = {}
    for run in results.runs:
        problem = run.record.get("config", {}).get("problem", {})
        label = str(problem.get("label", ""))
        counts[label] = counts.get(label, 0) + 1
        names.setdefault(label, str(problem.get("name", label)))
    listed = (experiment or {}).get("instances")
    if not isinstance(listed, list):
        listed = [{"name": names[label], "label": label, "suite": ""} for label in counts]
    rows = [
        {
            "problem": str(item.get("label", "")),
            "name": str(item.get("name", "")),
            "suite": str(item.get("suite") or ""),
            "member": str(item.get("member") or ""),
            "runs": counts.get(str(item.get("label", "")), 0),
        }
        for item in listed
        if isinstance(item, dict)
    ]
    return pd.DataFrame(rows, columns=["problem", "name", "suite", "member", "runs"])


def render(results: Results) -> str:
    """The page of ``results`` as one HTML document (a string)."""
    results.require_runs()
    name = results.directory.name
    experiment = results.directory / "experiment.json"
    recorded = json.loads(experiment.read_text()) if experiment.is_file() else None
    config = json.dumps(recorded, indent=2) if recorded is not None else "(no experiment.json)"
    problems = instances(results, recorded)
    suites = sorted({s for s in problems["suite"] if s})
    summary = results.summary()
    labels = results.problems()
    ids = anchors(labels)
    by_indicator = comparisons(summary)
    animated = _animated(results, labels)
    records = results.records()
    runs = records[[c for c in RUN_COLUMNS if c in records.columns]]
    refs = results.reference_sets()
    ref_rows = pd.DataFrame([reference_row(label, ref) for label, ref in sorted(refs.items())])
    env = results.runs[0].record.get("environment", {})
    versions = pd.DataFrame(
        sorted((k, str(v)) for k, v in (env.get("packages") or {}).items()),
        columns=["package", "version"],
    )
    now = dt.datetime.now(dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    failed = len(results.failed)
    n_algs = summary.algorithm.nunique()
    body = [
        f"<h1>Experiment {html.escape(name)}</h1>",
        f'<p class="note">{len(labels)} problem(s) × {n_algs} optimiser(s); '
        f"{len(results.runs)} finished runs, {failed} failed; page written {now} from "
        f"<code>{html.escape(str(results.directory))}</code> (git "
        f"{html.escape(str(env.get('git_commit', 'unknown')))}).</p>",
        verdict(results, summary, labels, ids, ALPHA),
        _contents(labels, ids),
        '<section id="per-problem"><h2>Per problem</h2>',
        _folded(
            "d-problems",
            f"The {len(problems)} problem instance(s)"
            + (f" from suite(s) {html.escape(', '.join(suites))}" if suites else "")
            + ": table label, registry name, suite and the suite's name for it, finished runs",
            table(problems, "problems"),
            open_=len(problems) <= 6,
        ),
        *(
            _problem_section(
                results,
                summary,
                by_indicator,
                label,
                ids[label],
                lead=len(labels) > 1,
                fold=len(labels) > FOLD_PROBLEMS,
                animate=animated.get(label, False),
            )
            for label in labels
        ),
        "</section>",
        '<section id="full-tables"><h2>Full-precision tables</h2>',
        note(
            "Every digit, as in report/summary.csv, report/indicators.csv and "
            "report/reference.json (floats in shortest round-trip form)."
        ),
        _folded(
            "d-summary",
            f"Summary ({len(summary)} rows: problem × indicator × optimiser)",
            note(
                "median, IQR, mean, std over the seeds; best = the optimiser with the best "
                "median; p_holm = Holm-corrected p-value against the best, of the test named "
                "in the test column (wilcoxon: signed-rank over the seed pairs; mann-whitney: "
                "rank-sum, where the seeds differ); a12 = "
                "Vargha–Delaney effect size; friedman_rank = mean rank over the seeds. Failed "
                "and undefined runs count as the worst value."
            )
            + table(summary, "summary"),
        ),
        _folded("d-runs", f"Runs ({len(runs)}: one row per finished run)", table(runs, "runs")),
        _folded(
            "d-reference",
            f"Reference sets ({len(ref_rows)}: the normalisation of every indicator)",
            table(ref_rows, "reference"),
        ),
        "</section>",
        '<section id="configuration"><h2>Configuration and versions</h2>',
        _folded("d-config", "experiment.json", f"<pre>{html.escape(config)}</pre>"),
        _folded("d-versions", f"Package versions ({len(versions)})", table(versions, "versions")),
        "</section>",
    ]
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>trajbench: {html.escape(name)}</title><style>{_STYLE}</style></head>"
        f"<body>{''.join(body)}<script>{_SCRIPT}</script></body></html>\n"
    )


def write_page(results: Results) -> Path:
    """Write ``<experiment>/report/report.html`` atomically and return its path."""
    return atomic.write_text(results.directory / "report" / "report.html", render(results))
