"""One self-contained HTML page per experiment (``bench report --html``).

The page ties together what ``bench report`` and ``bench plot`` produce: the experiment's
problems (each instance's registry name, table label and the suite it came from), its
configuration, the summary table, the per-run table, the figures (fronts, anytime curves,
minimum objectives, indicator boxes, attainment functions where the results offer them, and the
trajectories and arm snapshots of chosen solutions of robot problems: the figures of the figure
table, :mod:`benchmark.figures`, that it puts on the page), the reference sets and the package
versions. Figures are embedded as ``data:`` URIs and the style sheet is inline, so the file
opens from the file system, offline, in any browser, and can be mailed as one attachment.

Numbers in the tables are written with Python's shortest round-trip representation (as in the
CSV files of ``bench report``), so the page and ``report/*.csv`` agree to the last digit.
"""

from __future__ import annotations

import base64
import datetime as dt
import html
import io
import json
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from . import atomic
from .figures import PlotOptions, draw_problem
from .results import Results

_STYLE = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; margin: 2em auto;
       max-width: 1200px; color: #222; line-height: 1.4; padding: 0 1em; }
h1 { font-size: 1.6em; } h2 { margin-top: 2em; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; font-size: 0.85em; margin: 0.5em 0 1.5em; }
th, td { border: 1px solid #ddd; padding: 0.25em 0.5em; text-align: right; }
th { background: #f3f3f3; } td.text, th.text { text-align: left; }
figure { margin: 1em 0 2em; } figure img { max-width: 100%; border: 1px solid #eee; }
figcaption { font-size: 0.9em; color: #555; } pre { background: #f7f7f7; padding: 0.8em;
overflow-x: auto; font-size: 0.85em; } .note { color: #555; font-size: 0.9em; }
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


def cell(value: Any) -> str:
    """A table cell's text: floats in shortest round-trip form (as pandas writes CSV)."""
    if isinstance(value, float | np.floating):
        v = float(value)
        return "" if np.isnan(v) else repr(v)
    if isinstance(value, np.integer):
        return str(int(value))
    return html.escape(str(value))


def table(frame: pd.DataFrame, table_id: str) -> str:
    """``frame`` as an HTML table with ``id``; text columns left-aligned."""
    # pandas 3 gives text columns a string dtype, older pandas object: both are "not numeric"
    text_cols = {c for c in frame.columns if not pd.api.types.is_numeric_dtype(frame[c])}
    head = "".join(
        f'<th class="{"text" if c in text_cols else "num"}">{html.escape(str(c))}</th>'
        for c in frame.columns
    )
    rows = []
    for values in frame.itertuples(index=False):
        cells = "".join(
            f'<td class="{"text" if c in text_cols else "num"}">{cell(v)}</td>'
            for c, v in zip(frame.columns, values, strict=True)
        )
        rows.append(f"<tr>{cells}</tr>")
    return f'<table id="{table_id}"><thead><tr>{head}</tr></thead><tbody>{"".join(rows)}</tbody></table>'


def figure_html(fig: Figure, caption: str, dpi: int = 90, figure_id: str = "") -> str:
    """``fig`` as an ``<img>`` with a PNG ``data:`` URI, in a ``<figure>`` with a caption
    (and ``id="fig-<figure_id>"``: the figure's file stem in ``bench plot``'s folder)."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi, bbox_inches="tight")
    data = base64.b64encode(buffer.getvalue()).decode("ascii")
    alt = html.escape(caption)
    ident = f' id="fig-{html.escape(figure_id)}"' if figure_id else ""
    return (
        f'<figure{ident}><img alt="{alt}" src="data:image/png;base64,{data}">'
        f"<figcaption>{alt}</figcaption></figure>"
    )


#: what the page asks of the figure table: each algorithm's best-median front, and the
#: knee of each solution figure (how many of those, and which figures, is the table's
#: ``on_page`` / ``page_limit``)
PAGE_OPTIONS = PlotOptions(runs="best", picks=("knee",))


def _figures(results: Results) -> list[str]:
    """The page's figure section: per problem a heading, then what the figure table puts on
    the page (a figure with nothing to draw leaves a note saying why)."""
    parts: list[str] = []
    for label in results.problems():
        parts.append(f"<h3>{html.escape(label)}</h3>")
        for item in draw_problem(results, label, PAGE_OPTIONS, page=True):
            if item.figure is None:
                note = f"{item.caption}: not drawn ({item.reason})"
                parts.append(f'<p class="note">{html.escape(note)}</p>')
            else:
                parts.append(figure_html(item.figure, item.caption, figure_id=item.stem))
    return parts


def instances(results: Results, experiment: dict[str, Any] | None) -> pd.DataFrame:
    """The problems of the page, one row per table label in order: ``problem`` (the label),
    ``name`` (registry name), ``suite`` (``""`` when listed itself), ``member`` (the suite's
    label for it) and ``runs`` (finished runs). From ``experiment.json``'s ``instances`` (written by ``bench run`` since suites
    exist); stores written before list every label of the runs, suite unknown (``""``)."""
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
    records = results.records()
    runs = records[[c for c in RUN_COLUMNS if c in records.columns]]
    refs = results.reference_sets()
    ref_rows = pd.DataFrame(
        [
            {
                "problem": label,
                "kind": ref.kind,
                "points": len(ref.points),
                "ideal": " ".join(repr(float(v)) for v in ref.ideal),
                "nadir": " ".join(repr(float(v)) for v in ref.nadir),
            }
            for label, ref in sorted(refs.items())
        ]
    )
    env = results.runs[0].record.get("environment", {})
    versions = pd.DataFrame(
        sorted((k, str(v)) for k, v in (env.get("packages") or {}).items()),
        columns=["package", "version"],
    )
    now = dt.datetime.now(dt.UTC).strftime("%Y-%m-%d %H:%M UTC")
    failed = len(results.failed)
    body = [
        f"<h1>Experiment {html.escape(name)}</h1>",
        f'<p class="note">{len(results.runs)} finished runs, {failed} failed; page written '
        f"{now} from <code>{html.escape(str(results.directory))}</code> "
        f"(git {html.escape(str(env.get('git_commit', 'unknown')))}). Tables equal "
        "<code>report/summary.csv</code> and <code>report/indicators.csv</code>.</p>",
        "<h2>Problems</h2>",
        f'<p class="note">{len(problems)} problem instance(s)'
        + (f" from suite(s) {html.escape(', '.join(suites))}" if suites else "")
        + ": table label, registry name, the suite it came from with the suite's name for it, "
        "and its finished runs.</p>",
        table(problems, "problems"),
        "<h2>Summary</h2>",
        '<p class="note">Per problem, indicator and algorithm: median, IQR, mean, std, best; '
        "p_holm = Holm-corrected Wilcoxon rank-sum p-value against the best algorithm, a12 = "
        "Vargha–Delaney effect size, friedman_rank = mean rank over seeds. Failed and undefined "
        "runs count as the worst value.</p>",
        table(results.summary(), "summary"),
        "<h2>Runs</h2>",
        table(runs, "runs"),
        "<h2>Figures</h2>",
        *_figures(results),
        "<h2>Reference sets</h2>",
        table(ref_rows, "reference"),
        "<h2>Configuration</h2>",
        f"<pre>{html.escape(config)}</pre>",
        "<h2>Versions</h2>",
        table(versions, "versions"),
    ]
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        f"<title>trajbench: {html.escape(name)}</title><style>{_STYLE}</style></head>"
        f"<body>{''.join(body)}</body></html>\n"
    )


def write_page(results: Results) -> Path:
    """Write ``<experiment>/report/report.html`` atomically and return its path."""
    return atomic.write_text(results.directory / "report" / "report.html", render(results))
