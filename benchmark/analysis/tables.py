"""The comparison table of a paper: problems as rows, optimisers as columns, one table per
indicator, in LaTeX (booktabs), Markdown and HTML (the page of ``bench report --html``).

Each cell is the median and the IQR of the indicator over the seeds (from the summary of
:mod:`benchmark.analysis.statistics`). Per row the best median is bold and the second best
underlined (the indicator's direction decides); a dagger marks an optimiser whose values
differ significantly from the best's (the summary's ``p_holm`` < ``alpha``: Wilcoxon's
signed-rank test over the seed pairs, or Mann–Whitney where the seeds differ; the caption
says which). Every text that reaches LaTeX — labels such as ``my_module:make`` or
``trajectory-v1[instance="paper/bar/hard/0"]``, column names such as ``p_holm`` — is escaped by
:func:`latex_escape`, so the output compiles as it is (``\\usepackage{booktabs}``).
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass

import pandas as pd

from .statistics import ALPHA, test_label

#: LaTeX's special characters and what stands for each in text mode (forms that need no
#: font encoding beyond LaTeX's default OT1)
_LATEX = {
    "\\": r"$\backslash$",
    "&": r"\&",
    "%": r"\%",
    "$": r"\$",
    "#": r"\#",
    "_": r"\_",
    "{": r"\{",
    "}": r"\}",
    "~": r"\~{}",
    "^": r"\^{}",
    "<": r"$<$",
    ">": r"$>$",
}


def latex_escape(text: str) -> str:
    """``text`` with every LaTeX special character replaced, for text mode."""
    return "".join(_LATEX.get(ch, ch) for ch in str(text))


@dataclass(frozen=True)
class Cell:
    """One (problem, optimiser) entry: median and IQR, its rank by median in the row (1 =
    best, 2 = second best, else 0) and whether it differs significantly from the best."""

    median: float
    iqr: float
    rank: int
    significant: bool

    def text(self) -> str:
        if math.isnan(self.median):
            return "–"
        return f"{self.median:.4g} ({self.iqr:.2g})"


def comparison(
    summary: pd.DataFrame, indicator: str, higher_is_better: bool, alpha: float = ALPHA
) -> pd.DataFrame:
    """Rows = problems (in the summary's order), columns = optimisers (sorted), values =
    :class:`Cell` (``None`` where an optimiser did not run a problem)."""
    part = summary[summary.indicator == indicator]
    if part.empty:
        raise ValueError(f"the summary has no {indicator!r} rows")
    algorithms = sorted(part.algorithm.unique())
    rows = {}
    for problem, group in part.groupby("problem", sort=False):
        group = group.set_index("algorithm")
        finite = group["median"].dropna()
        ordered = finite.sort_values(ascending=not higher_is_better).index.tolist()
        ranks = {name: i + 1 for i, name in enumerate(ordered[:2])}
        row: dict[str, Cell | None] = {}
        for name in algorithms:
            if name not in group.index:
                row[name] = None
                continue
            p = group.at[name, "p_holm"]
            row[name] = Cell(
                median=float(group.at[name, "median"]),
                iqr=float(group.at[name, "iqr"]),
                rank=ranks.get(name, 0),
                significant=bool(pd.notna(p) and p < alpha),
            )
        rows[problem] = row
    table = pd.DataFrame.from_dict(rows, orient="index", columns=algorithms)
    table.attrs["test"] = test_label(part["test"]) if "test" in part else test_label([])
    return table


def _test(table: pd.DataFrame) -> str:
    return str(table.attrs.get("test") or test_label([]))


def latex_table(table: pd.DataFrame, indicator: str, alpha: float = ALPHA) -> str:
    """One booktabs ``table`` environment of :func:`comparison`'s ``table``."""

    def cell(c: Cell | None) -> str:
        if c is None or math.isnan(c.median):
            return "--"
        text = latex_escape(c.text())
        if c.rank == 1:
            text = rf"\textbf{{{text}}}"
        elif c.rank == 2:
            text = rf"\underline{{{text}}}"
        return text + (r"$^\dagger$" if c.significant else "")

    head = " & ".join(["problem", *map(latex_escape, table.columns)])
    body = [
        " & ".join([latex_escape(problem), *(cell(c) for c in row)]) + r" \\"
        for problem, row in zip(table.index, table.itertuples(index=False), strict=True)
    ]
    caption = (
        f"{latex_escape(indicator)}: median (IQR) over the seeds; best in bold, second best "
        rf"underlined; $^\dagger$: differs from the best "
        rf"({latex_escape(_test(table)).replace('–', '--')}, $p < {alpha:g}$)."
    )
    return "\n".join(
        [
            r"\begin{table}[htbp]",
            r"\centering",
            rf"\caption{{{caption}}}",
            r"\begin{tabular}{l" + "r" * len(table.columns) + "}",
            r"\toprule",
            head + r" \\",
            r"\midrule",
            *body,
            r"\bottomrule",
            r"\end{tabular}",
            r"\end{table}",
        ]
    )


def markdown_table(table: pd.DataFrame, indicator: str, alpha: float = ALPHA) -> str:
    """:func:`comparison`'s ``table`` in Markdown: bold best, italic second best, † marks."""

    def cell(c: Cell | None) -> str:
        if c is None:
            return "–"
        text = c.text()
        if c.rank == 1:
            text = f"**{text}**"
        elif c.rank == 2:
            text = f"_{text}_"
        return text + (" †" if c.significant else "")

    def md(text: object) -> str:
        return str(text).replace("|", r"\|")

    lines = [
        f"**{indicator}**: median (IQR); best bold, second best italic; †: differs from the "
        f"best ({_test(table)}, p < {alpha:g})",
        "",
        "| problem | " + " | ".join(map(md, table.columns)) + " |",
        "|---|" + "---|" * len(table.columns),
    ]
    for problem, row in zip(table.index, table.itertuples(index=False), strict=True):
        lines.append(f"| {md(problem)} | " + " | ".join(md(cell(c)) for c in row) + " |")
    return "\n".join(lines)


def legend(alpha: float = ALPHA, test: str = "") -> str:
    """What the marks of an HTML comparison table mean (plain text); ``test``: how the
    p-values were obtained (:func:`~.statistics.test_label`)."""
    return (
        "median (IQR) over the seeds; best in bold, second best underlined; †: differs from "
        f"the best ({test or test_label([])}, p < {alpha:g})"
    )


def html_cells(frame: pd.DataFrame, corner: str, caption: str = "", table_id: str = "") -> str:
    """Any frame of :class:`Cell` (or ``None``) as an HTML ``<table class="cmp">``: the index
    labels the rows (``corner`` heads their column), the columns label the columns; the best
    is ``<strong>``, the second best ``<u>``, a significant difference a ``†`` (with a tooltip).
    ``caption`` (plain text) becomes the table's ``<caption>``."""

    def cell(c: Cell | None) -> str:
        if c is None or math.isnan(c.median):
            return '<td class="num">–</td>'
        text = html.escape(c.text())
        if c.rank == 1:
            text = f"<strong>{text}</strong>"
        elif c.rank == 2:
            text = f"<u>{text}</u>"
        if c.significant:
            text += '<span class="dagger" title="differs significantly from the best">†</span>'
        return f'<td class="num">{text}</td>'

    def esc(text: object) -> str:
        return html.escape(str(text))

    head = f'<th class="text">{esc(corner)}</th>' + "".join(
        f'<th class="num">{esc(c)}</th>' for c in frame.columns
    )
    body = "".join(
        f'<tr><th class="text" scope="row">{esc(label)}</th>{"".join(cell(c) for c in row)}</tr>'
        for label, row in zip(frame.index, frame.itertuples(index=False), strict=True)
    )
    ident = f' id="{esc(table_id)}"' if table_id else ""
    cap = f"<caption>{esc(caption)}</caption>" if caption else ""
    return (
        f'<table class="cmp"{ident}>{cap}<thead><tr>{head}</tr></thead><tbody>{body}</tbody>'
        "</table>"
    )


def html_table(table: pd.DataFrame, indicator: str, alpha: float = ALPHA) -> str:
    """:func:`comparison`'s ``table`` (problems × optimisers) in HTML, with the legend as
    its caption."""
    return html_cells(table, "problem", f"{indicator}: {legend(alpha, _test(table))}")


def paper_tables(
    summary: pd.DataFrame, fmt: str, indicators: list[tuple[str, bool]], alpha: float = ALPHA
) -> str:
    """The comparison table of each of ``indicators`` (name, higher is better) in ``fmt``
    (``"latex"`` or ``"markdown"``), in that order."""
    if fmt not in ("latex", "markdown"):
        raise ValueError(f"fmt={fmt!r} is not allowed; use 'latex' or 'markdown'")
    render = latex_table if fmt == "latex" else markdown_table
    return "\n\n".join(
        render(comparison(summary, name, higher, alpha), name, alpha) for name, higher in indicators
    )
