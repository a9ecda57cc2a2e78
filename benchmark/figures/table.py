"""The table of figures: every figure ``bench plot``, :func:`benchmark.reporting.save_plots`
and the HTML page (``bench report --html``) draw,
registered once with :func:`register`.

An entry says what the figure is called (its file stems start with the name), which problems
it applies to (a tag of the problem's registry entry, e.g. ``robot``: problems with
trajectories to draw; ``None``: every problem), how it is drawn, and how much of it the page
shows. The drawing function takes a :class:`ProblemRuns` (the results, one problem, the
plot options) and returns one ``Figure`` or an iterable of :class:`Drawn` (a figure per
algorithm, per pair, per solution...), drawn lazily so only one figure is in memory at a
time. It never touches pyplot's global state; saving is the caller's business. When the data
holds nothing to draw (e.g. no feasible point) it raises :class:`NotDrawn`: ``bench plot``
leaves the figure out, the page says why in its place.

This module imports neither matplotlib nor the problems, so reading the table is cheap.
"""

from __future__ import annotations

import functools
import itertools
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

from algorithms.core.options import check_int
from algorithms.core.registry import Registry

from ..analysis.picks import DEFAULT_PICKS, PICKS

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from ..results import Results
    from ..store import StoredRun


class NotDrawn(ValueError):
    """The data holds nothing this figure can draw (the message says why): ``bench plot``
    leaves the figure out, the HTML page shows the message in its place."""


@dataclass(frozen=True)
class PlotOptions:
    """How the figures are drawn: ``runs`` — the fronts of each algorithm's best-median run
    (``"best"``) or of all its runs (``"all"``); ``picks`` — the solutions whose trajectory
    is drawn (``knee``, ``min-f1``, ``min-f2``, ``min-f3``)."""

    runs: str = "best"
    picks: tuple[str, ...] = DEFAULT_PICKS

    def __post_init__(self) -> None:
        if self.runs not in ("best", "all"):
            raise ValueError(f"runs={self.runs!r}; use 'best' or 'all'")
        picks = tuple(self.picks)
        unknown = [p for p in picks if p not in PICKS]
        if unknown:
            raise ValueError(f"picks {unknown} unknown; use some of {', '.join(PICKS)}")
        object.__setattr__(self, "picks", picks)


@dataclass(frozen=True)
class ProblemRuns:
    """What a drawing function draws from: the stored runs of problem ``problem`` (a label of
    ``results.problems()``) in ``results``, and the ``options`` of this drawing. Every table
    and figure of :class:`~benchmark.results.Results` is at hand through ``results``."""

    results: Results
    problem: str
    options: PlotOptions = field(default_factory=PlotOptions)
    #: drawn for the HTML page: a drawing function may draw only what the page should show
    #: (e.g. the EAF differences of the best algorithm only), first what matters most
    page: bool = False

    @property
    def runs(self) -> list[StoredRun]:
        """The problem's finished runs, in key order."""
        from ..analysis.report import problem_label

        return [r for r in self.results.runs if problem_label(r) == self.problem]

    @functools.cached_property
    def tags(self) -> frozenset[str]:
        """The tags of the problem's registry entry (empty for a plug-in not installed here)."""
        from .. import plugins

        name = self.runs[0].config.problem.name
        try:
            return frozenset(plugins.resolve("problems", name).tags)
        except ValueError:  # unknown here (PluginError is one): no tag, generic figures only
            return frozenset()


@dataclass(frozen=True)
class Drawn:
    """One figure a drawing function returns: ``figure``, the ``suffix`` of its file stem
    after ``<name>_<problem>_`` (``""``: none; characters other than letters, digits, ``-``
    and ``_`` become ``_``) and the page's ``caption`` (``""``: the entry's)."""

    figure: Figure
    suffix: str = ""
    caption: str = ""


#: a drawing function: one figure, or several, of one problem's runs
DrawFunction = Callable[[ProblemRuns], "Figure | Iterable[Drawn]"]


@dataclass(frozen=True)
class FigureEntry:
    """One row of the table (see :func:`register` for the fields)."""

    name: str
    draw: DrawFunction
    caption: str
    applies_to: str | None
    on_page: bool
    page_limit: int | None
    origin: str = "plug-in"

    def applies(self, tags: frozenset[str]) -> bool:
        """Whether the figure is drawn for a problem with registry ``tags``."""
        return self.applies_to is None or self.applies_to in tags

    def drawn(self, data: ProblemRuns) -> Iterator[Rendered]:
        """The figures of ``data``, one at a time (a :class:`NotDrawn` becomes a
        :class:`Rendered` without a figure, carrying the reason)."""
        from .output import slug

        stem = f"{self.name}_{slug(data.problem)}"
        caption = self.caption.replace("{problem}", data.problem)  # other braces stay as written
        try:
            out: Any = self.draw(data)
            # a Figure is told from an iterable by duck type: no matplotlib import here
            items: Iterable[Drawn] = [Drawn(out)] if hasattr(out, "savefig") else out
            for item in items:
                # the suffix only made file-safe, not shortened: stems must stay distinct
                suffix = "".join(c if c.isalnum() or c in "-_" else "_" for c in item.suffix)
                yield Rendered(
                    self,
                    data.problem,
                    f"{stem}_{suffix}" if suffix else stem,
                    item.caption or caption,
                    item.figure,
                )
        except NotDrawn as exc:
            yield Rendered(self, data.problem, stem, caption, None, str(exc))


@dataclass(frozen=True)
class Rendered:
    """A figure of the table drawn for one problem: its entry, problem label, file ``stem``,
    ``caption`` and ``figure`` — or ``figure=None`` and the ``reason`` it was not drawn."""

    entry: FigureEntry
    problem: str
    stem: str
    caption: str
    figure: Figure | None
    reason: str = ""


#: the table: the project's one registry type, the built-in figures registered on first use
#: (:mod:`.builtin` says how)
REGISTRY: Registry[FigureEntry] = Registry("figure", FigureEntry)


def register(
    name: str,
    draw: DrawFunction,
    *,
    caption: str = "",
    applies_to: str | None = None,
    on_page: bool = True,
    page_limit: int | None = None,
    origin: str = "plug-in",
    replace: bool = False,
) -> FigureEntry:
    """Add a figure to ``bench plot``, :func:`benchmark.reporting.save_plots` and the HTML
    page.

    ``name`` starts each file stem (``<name>_<problem>[_<suffix>]``; letters, digits, ``-``
    and ``_``); ``draw(data: ProblemRuns)`` returns a ``Figure`` or an iterable of
    :class:`Drawn`, or raises :class:`NotDrawn`; ``caption`` is the page's caption, with
    ``{problem}`` replaced by the problem's label (default: ``"{problem}: <name>"``);
    ``applies_to`` a problem registry tag (e.g. ``"robot"``), ``None`` for every problem;
    ``on_page=False`` keeps the figure off the page, ``page_limit`` shows at most that many of
    its figures per problem there (the first ones ``draw`` yields). Figures are drawn in the
    table's order, the registries' rule: the built-in ones in their order, then the others by
    name. Returns the entry; a name already in the table raises ``ValueError`` (unless
    ``replace``; or :func:`unregister` it first).
    """
    if not isinstance(name, str) or not name or any(not (c.isalnum() or c in "-_") for c in name):
        raise ValueError(f"figure name {name!r}: use letters, digits, '-' and '_' (a file stem)")
    if not callable(draw):
        raise ValueError(f"draw={draw!r} for figure {name!r} is not callable")
    if applies_to is not None and not (isinstance(applies_to, str) and applies_to):
        raise ValueError(f"applies_to={applies_to!r}: a problem tag such as 'robot', or None")
    if page_limit is not None:
        check_int("page_limit", page_limit, 0, remedy="or None for all")
    entry = FigureEntry(
        name,
        draw,
        caption or f"{{problem}}: {name}",
        applies_to,
        bool(on_page),
        page_limit,
        origin,
    )
    return REGISTRY.add(entry, replace=replace)


def unregister(name: str) -> FigureEntry:
    """Remove figure ``name`` from the table and return its entry."""
    return REGISTRY.remove(name)


def entries() -> tuple[FigureEntry, ...]:
    """The table, in its order (built-in figures first, in their order; then the others)."""
    return tuple(REGISTRY.entries().values())


def names() -> list[str]:
    """The figure names, in the table's order."""
    return [e.name for e in entries()]


def select(only: Iterable[str] | None = None) -> tuple[FigureEntry, ...]:
    """The entries named in ``only`` (all when ``None``), in table order; an unknown name
    raises ``ValueError`` listing the registered ones."""
    table = entries()
    if only is None:
        return table
    wanted = list(only)
    unknown = [n for n in wanted if n not in {e.name for e in table}]
    if unknown:
        raise ValueError(
            f"unknown figure(s) {', '.join(map(repr, unknown))}; registered: "
            f"{', '.join(e.name for e in table)}"
        )
    return tuple(e for e in table if e.name in wanted)


def select_for(results: Results, only: Iterable[str] | None = None) -> tuple[FigureEntry, ...]:
    """:func:`select` once everything that may register figures for ``results`` is loaded:
    the installed entry points and each ``module:callable`` plug-in the stored runs name (one
    no longer importable here only loses its figures, as :attr:`ProblemRuns.tags` says)."""
    from .. import plugins

    plugins.load_entry_points()
    paths = {
        (kind, part.name)
        for run in results.runs
        for kind, part in (("problems", run.config.problem), ("algorithms", run.config.algorithm))
        if ":" in part.name
    }
    for kind, name in sorted(paths):
        try:
            plugins.resolve(kind, name)
        except ValueError:
            pass
    return select(only)


def draw_problem(
    results: Results,
    problem: str,
    options: PlotOptions | None = None,
    *,
    page: bool = False,
    only: Iterable[str] | None = None,
) -> Iterator[Rendered]:
    """Every figure of the table (or of ``only``) that applies to ``problem`` in
    ``results``, one at a time; with ``page=True`` only what the page shows (``on_page``,
    at most ``page_limit`` per entry)."""
    return _draw(results, problem, options, select_for(results, only), page)


def draw_all(
    results: Results,
    options: PlotOptions | None = None,
    *,
    page: bool = False,
    only: Iterable[str] | None = None,
) -> Iterator[Rendered]:
    """:func:`draw_problem` for every problem of ``results``, in label order."""
    chosen = select_for(results, only)  # unknown names fail now, before anything is drawn
    for problem in results.problems():
        yield from _draw(results, problem, options, chosen, page)


def _draw(
    results: Results,
    problem: str,
    options: PlotOptions | None,
    chosen: tuple[FigureEntry, ...],
    page: bool,
) -> Iterator[Rendered]:
    data = ProblemRuns(results, problem, options or PlotOptions(), page)
    tags = data.tags
    for entry in chosen:
        if (page and not entry.on_page) or not entry.applies(tags):
            continue
        items: Iterator[Rendered] = entry.drawn(data)
        if page and entry.page_limit is not None:
            items = itertools.islice(items, entry.page_limit)
        yield from items
