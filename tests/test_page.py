"""`bench report --html`: one self-contained page that leads with the verdict, whose
full-precision numbers are the CSV tables' and whose layout fits the window (headless
Chromium at two widths)."""

from __future__ import annotations

import base64
import html
import json
import os
import re
import shutil
import subprocess
from collections.abc import Iterator
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from benchmark import Experiment, run_experiment
from benchmark.cli import main


class PageParser(HTMLParser):
    """Tables (by id: rows of cell texts, and per cell the tags inside it), image sources,
    every src/href and every id of the page."""

    def __init__(self) -> None:
        super().__init__()
        self.tables: dict[str, list[list[str]]] = {}
        self.marks: dict[str, list[list[set[str]]]] = {}
        self.images: list[str] = []
        self.links: list[str] = []
        self.ids: list[str] = []
        self._table: str | None = None
        self._row: list[str] | None = None
        self._row_marks: list[set[str]] = []
        self._cell: list[str] | None = None
        self._cell_marks: set[str] = set()

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        if a.get("id"):
            self.ids.append(a["id"] or "")
        if self._cell is not None:
            self._cell_marks.add(tag)
        if tag == "table":
            self._table = a.get("id") or f"table{len(self.tables)}"
            self.tables[self._table] = []
            self.marks[self._table] = []
        elif tag == "tr" and self._table:
            self._row, self._row_marks = [], []
        elif tag in ("td", "th") and self._row is not None:
            self._cell, self._cell_marks = [], set()
        if tag == "img":
            self.images.append(a.get("src") or "")
        for key in ("src", "href"):
            if a.get(key):
                self.links.append(a[key] or "")

    def handle_endtag(self, tag: str) -> None:
        if tag in ("td", "th") and self._cell is not None and self._row is not None:
            self._row.append("".join(self._cell))
            self._row_marks.append(self._cell_marks)
            self._cell = None
        elif tag == "tr" and self._row is not None and self._table:
            self.tables[self._table].append(self._row)
            self.marks[self._table].append(self._row_marks)
            self._row = None
        elif tag == "table":
            self._table = None

    def handle_data(self, data: str) -> None:
        if self._cell is not None:
            self._cell.append(data)


def _parse(text: str) -> PageParser:
    parser = PageParser()
    parser.feed(text)
    parser.close()
    return parser


@pytest.fixture(scope="module")
def page(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    out = tmp_path_factory.mktemp("page")
    exp = Experiment(
        name="pg",
        out=out,
        problems=["zdt1", ("paper", {"n_steps": 100})],
        algorithms=["nsga2", "mopso", "random"],  # three: the verdict ranks them
        seeds=3,
        budget=300,
        pop=20,
    )
    run_experiment(exp)
    assert main(["report", "--out", str(out), "--name", "pg", "--html"]) == 0
    path = out / "pg" / "report" / "report.html"
    return path, path.read_text(encoding="utf-8")


def test_page_parses_and_every_figure_is_inside_it(page) -> None:
    path, text = page
    parser = _parse(text)
    assert text.startswith("<!DOCTYPE html>") and text.rstrip().endswith("</html>")
    assert {"summary", "runs", "reference", "versions", "ranking", "winners"} <= set(parser.tables)
    assert len(parser.images) >= 12  # 5 per problem, the CD diagram, trajectories and arms
    gifs = [src for src in parser.images if src.startswith("data:image/gif;base64,")]
    for src in parser.images:
        if src in gifs:  # the robot problem's animation: a GIF of many frames
            data = base64.b64decode(src.split(",", 1)[1])
            assert data[:6] == b"GIF89a" and data.count(b"\x21\xf9\x04") > 10
            continue
        assert src.startswith("data:image/png;base64,"), src[:60]
        assert base64.b64decode(src.split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(gifs) == 1 and 'id="fig-animation-p-paper' in text  # one robot problem
    assert len(parser.ids) == len(set(parser.ids))  # every anchor names one element
    for link in parser.links:  # nothing fetched from elsewhere: data URIs, files beside it,
        if link.startswith("#"):  # or an anchor of the page itself
            assert link[1:] in parser.ids, link
        else:
            assert link.startswith("data:") or (path.parent / link).is_file(), link[:80]
    assert "http://" not in text and "https://" not in text
    assert "trajectory of the knee solution" in text
    assert "the arm along the knee solution" in text  # the page shows the arm figures too


def _section(text: str, ident: str) -> str:
    start = text.index(f'<section id="{ident}"')
    return text[start : text.index("</section>", start)]


def test_the_page_leads_with_the_verdict_and_the_contents_follow(page) -> None:
    """Top to bottom: verdict (ranking + CD diagram, the runtime ECDF or a note, the best per
    problem), contents linking every section and problem, the problems, the folded tables."""
    path, text = page
    order = [text.index(s) for s in ('id="verdict"', 'id="contents"', 'id="per-problem"')]
    order += [text.index('id="full-tables"'), text.index('id="configuration"')]
    assert order == sorted(order)
    verdict = _section(text, "verdict")
    ranking = pd.read_csv(path.parent / "summary.csv")  # independent: mean ranks by hand
    hv = ranking[ranking.indicator == "hv"].pivot(
        index="problem", columns="algorithm", values="median"
    )
    mean_rank = hv.rank(axis=1, ascending=False).mean().sort_values()
    first = mean_rank.index[0]
    assert f"Across 2 problems, <strong>{first}</strong> has the best mean rank" in verdict
    parser = _parse(text)
    rows = _as_frame(parser.tables["ranking"])
    assert list(rows.algorithm) == list(mean_rank.index)
    assert [float(v) for v in rows.mean_rank] == pytest.approx(list(mean_rank), abs=5e-4)
    assert 'id="fig-cd"' in verdict
    assert 'id="fig-ecdf"' in verdict or "runtime ECDF: not" in verdict
    winners = _as_frame(parser.tables["winners"])
    best = ranking[ranking.indicator == "hv"].groupby("problem").best.first()
    shown = dict(zip(winners.problem, winners["best (median hv)"], strict=True))
    assert {p: b.split(" = ")[0] for p, b in shown.items()} == best.to_dict()
    contents = text[text.index('<nav id="contents"') : text.index("</nav>")]
    for label in best.index:
        assert f">{label}</a>" in contents
    assert text.count("<details") >= 5 and '<details id="d-summary">' in text  # folded


def test_each_problem_shows_the_paper_table_beside_its_figures(page) -> None:
    """The comparison table of a problem, checked against summary.csv: median (IQR) to 4 and
    2 significant digits, the best median bold, the second underlined, † where p_holm < 0.05;
    rows best first by median hypervolume."""
    from benchmark import indicators

    path, text = page
    summary = pd.read_csv(path.parent / "summary.csv")
    parser = _parse(text)
    sections = {
        html.unescape(label): ident
        for ident, label in re.findall(r'<section id="([^"]+)" class="problem"><h3>([^<]+)<', text)
    }
    assert set(sections) == set(summary.problem)
    checked = 0
    for label, block in summary.groupby("problem"):
        section = _section(text, sections[label])
        table_id = f"cmp-{sections[label]}"
        assert f'<table class="cmp" id="{table_id}">' in section and "<figure" in section
        # the table is the first cell of the grid, the figures follow it
        assert section.index('<div class="grid">') < section.index(table_id)
        assert section.index(table_id) < section.index("<figure")
        rows, marks = parser.tables[table_id], parser.marks[table_id]
        head = rows[0]
        hv = block[block.indicator == "hv"].sort_values("median", ascending=False)
        assert [r[0] for r in rows[1:]] == list(hv.algorithm)
        for col, name in enumerate(head[1:], start=1):
            part = block[block.indicator == name].set_index("algorithm")
            higher = indicators.describe(name).higher_is_better
            order = part["median"].sort_values(ascending=not higher).index
            for row, mark in zip(rows[1:], marks[1:], strict=True):
                alg = row[0]
                med, iqr, p = part.at[alg, "median"], part.at[alg, "iqr"], part.at[alg, "p_holm"]
                assert row[col].rstrip("†") == f"{med:.4g} ({iqr:.2g})", (label, name, alg)
                assert ("strong" in mark[col]) == (alg == order[0]), (label, name, alg)
                assert ("u" in mark[col]) == (alg == order[1]), (label, name, alg)
                assert row[col].endswith("†") == bool(p < 0.05), (label, name, alg)
                checked += 1
    assert checked == 2 * 3 * 4


@pytest.mark.slow  # ~20 s of bench plot; test_figure_table checks the same on zdt1 by default
def test_the_pages_figures_are_bench_plots(page) -> None:  # type: ignore[no-untyped-def]
    """Each figure on the page is one `bench plot` writes (one table feeds both), the
    robot problem's solution figures included; only the table's page limits differ."""
    path, text = page
    out = path.parent.parent.parent
    assert (
        main(["plot", "--out", str(out), "--name", "pg", "--pick", "knee", "--pick", "min-f2"]) == 0
    )
    written = {p.stem for p in (out / "pg" / "plots").glob("*.png")}
    shown = re.findall(r'<figure id="fig-([^"]+)"', text)
    problem_figures = [s for s in shown if s not in ("cd", "ecdf")]
    assert len(shown) == text.count("<img ") and set(problem_figures) <= written
    for kind in ("trajectory", "arm"):
        ours = [s for s in shown if s.startswith(f"{kind}_paper")]
        assert ours and all(s.endswith("_knee") for s in ours)  # the page asks for the knee
        assert any(s.endswith("_min-f2") for s in written if s.startswith(f"{kind}_paper"))


def test_the_eaf_differences_shown_are_the_best_against_the_others(page) -> None:
    """The EAF differences on the page are those of the best optimiser (by median
    hypervolume, from summary.csv) against each other one, as many as the figure table's
    ``page_limit`` allows, never a duel of two others."""
    from benchmark import figures

    path, text = page
    shown = re.findall(r'<figure id="fig-(eafdiff_[^"]+)"', text)
    limit = next(e.page_limit for e in figures.entries() if e.name == "eafdiff")
    summary = pd.read_csv(path.parent / "summary.csv")
    for problem, stem in (("zdt1", "zdt1"), ("paper[n_steps=100]", "paper_n_steps_100_")):
        best = summary[(summary.problem == problem) & (summary.indicator == "hv")].best.iloc[0]
        duels = [s for s in shown if s.startswith(f"eafdiff_{stem}_")]
        assert len(duels) == min(2 if limit is None else limit, 2), duels  # 3 optimisers
        pairs = [s[len(f"eafdiff_{stem}_") :].split("_vs_") for s in duels]
        assert all(best in pair for pair in pairs), (best, pairs)
        assert len({frozenset(p) for p in pairs}) == len(pairs)


def _as_frame(rows: list[list[str]]) -> pd.DataFrame:
    return pd.DataFrame(rows[1:], columns=rows[0])


def test_page_numbers_equal_the_csv_tables(page) -> None:
    path, text = page
    parser = _parse(text)
    html_summary = _as_frame(parser.tables["summary"])
    csv_summary = pd.read_csv(path.parent / "summary.csv", keep_default_na=False)
    assert list(html_summary.columns) == list(csv_summary.columns)
    assert len(html_summary) == len(csv_summary) > 0
    numeric = 0
    for col in csv_summary.columns:
        for got, want in zip(html_summary[col], csv_summary[col].astype(str), strict=True):
            try:
                w = float(want) if want != "" else np.nan
            except ValueError:
                assert got == want, col
                continue
            g = float(got) if got != "" else np.nan
            assert (np.isnan(g) and np.isnan(w)) or g == w, (col, got, want)
            numeric += 1
    assert numeric > 50
    runs = _as_frame(parser.tables["runs"])
    tidy = pd.read_csv(path.parent / "indicators.csv")
    triples = {
        (p, a, str(s)) for p, a, s in zip(tidy.problem, tidy.algorithm, tidy.seed, strict=True)
    }
    assert len(runs) == 18
    assert set(zip(runs.problem, runs.algorithm, runs.seed, strict=True)) == triples
    refs = _as_frame(parser.tables["reference"])
    meta = json.loads((path.parent / "reference.json").read_text())
    assert sorted(refs.problem) == sorted(k for k in meta if k != "skipped_damaged_runs")
    for row in refs.itertuples(index=False):
        want = meta[row.problem]
        assert (row.kind, int(row.points)) == (want["kind"], want["points"])
        assert [float(v) for v in row.ideal.split()] == want["ideal"]  # to the last digit
        assert [float(v) for v in row.nadir.split()] == want["nadir"]


def test_one_problem_the_verdict_is_its_best_optimiser_and_whether_it_is_significant() -> None:
    """The single-problem verdict, from a summary made up so that the answer is known."""
    from benchmark.page_verdict import best_on, problem_sentence

    rows = [
        ("a", 0.9, 0.01, np.nan),
        ("b", 0.5, 0.02, 0.01),
        ("c", 0.8, 0.03, 0.2),
    ]
    summary = pd.DataFrame(
        [
            {
                "problem": "p",
                "indicator": "hv",
                "algorithm": a,
                "median": m,
                "iqr": q,
                "best": "a",
                "p_holm": p,
            }
            for a, m, q, p in rows
        ]
    )
    found = best_on(summary, "p")
    assert found is not None and found["best"] == "a"
    assert found["separated"] == [("b", 0.01)] and found["not_separated"] == [("c", 0.2)]
    text = problem_sentence(summary, "p")
    assert text.startswith("<strong>a</strong> has the best median hypervolume on p (0.9")
    assert "significantly better than b (p = 0.01), but not than c (p = 0.2)" in text
    alone = problem_sentence(summary[summary.algorithm == "a"], "p")
    assert "the only optimiser" in alone
    strong = summary.assign(p_holm=[np.nan, 0.01, 0.02])
    assert "significantly better than every other optimiser" in problem_sentence(strong, "p")
    shared = summary.assign(median=[0.9, 0.5, 0.9], p_holm=[np.nan, 0.01, 1.0])
    text = problem_sentence(shared, "p")
    assert text.startswith("<strong>a</strong> and <strong>c</strong> share the best median")
    assert "a is significantly better than b (p = 0.01)" in text
    assert "no optimiser is ahead" in problem_sentence(shared.assign(median=0.0), "p")
    weak = summary.assign(p_holm=[np.nan, 0.5, 0.2])
    assert "but not significantly better than c (p = 0.2) or b (p = 0.5)" in problem_sentence(
        weak, "p"
    )


def test_a_part_the_results_cannot_give_becomes_a_one_line_note() -> None:
    from benchmark.page_verdict import optional

    class Old:  # results of a trajbench without the method
        pass

    assert optional("runtime ECDF", lambda: Old().ecdf())[1] == (  # type: ignore[attr-defined]
        "runtime ECDF: not available in this version of trajbench"
    )

    def refuse() -> None:
        raise ValueError("needs 2 problems")

    assert optional("ranking", refuse) == (None, "ranking: not shown (needs 2 problems)")
    assert optional("x", lambda: 3) == (3, "")


def _chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


def _browser() -> str:
    """Chromium, or a skip (locally) / a failure (under CI=true) saying how to install it."""
    browser = _chromium()
    if browser is None:
        if os.environ.get("CI") == "true":
            pytest.fail("CI=true but no chromium: .ci/run should have installed it")
        pytest.skip("no chromium: `apt-get install chromium` (as root) to run this check")
    return browser


def _headless(browser: str, *args: str, offline: bool = False) -> subprocess.CompletedProcess:
    cmd = [browser, "--headless=new", "--no-sandbox", "--disable-gpu", *args]
    if offline:
        unshare = shutil.which("unshare")
        probe = unshare and subprocess.run([unshare, "-n", "true"], capture_output=True, timeout=60)
        if probe and probe.returncode == 0:
            cmd = [unshare, "-n", *cmd]  # an empty network namespace: nothing can be fetched
        else:  # no namespaces here: every host unresolvable and a dead proxy instead
            cmd[1:1] = ["--host-resolver-rules=MAP * ~NOTFOUND", "--proxy-server=127.0.0.1:9"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return proc


def test_page_renders_offline_in_a_real_browser(page) -> None:
    """Headless Chromium opens the page from the file system with no network and every image
    loads (the page's own script counts them). Mandatory under CI (``.ci/run`` installs
    Chromium); elsewhere it needs ``apt-get install chromium``."""
    browser = _browser()
    path, text = page
    proc = _headless(
        browser, "--virtual-time-budget=15000", "--dump-dom", path.as_uri(), offline=True
    )
    n_images = text.count("<img ")
    assert f'data-images="{n_images}/{n_images}"' in proc.stdout, proc.stdout[-500:]


def layout(dom: str) -> dict:
    """The layout the page's own script recorded on ``<body>`` (see benchmark.page)."""
    found = re.search(r'data-layout="([^"]*)"', dom)
    assert found, "the page's script recorded no layout: " + dom[-300:]
    return json.loads(found.group(1).replace("&quot;", '"').replace("&amp;", "&"))


@pytest.mark.parametrize(("width", "columns"), [(1400, 2), (800, 1)])
def test_nothing_is_wider_than_the_window(page, tmp_path: Path, width: int, columns: int) -> None:
    """Opened as a user would at ``width`` px, every ``<details>`` unfolded
    (``report.html?open``): the page is no wider than the window, nothing reaches past its
    edge (wide tables scroll in their own box), no image is wider than its figure, and each
    problem's grid has two columns on a wide window, one on a narrow one. A screenshot at that
    width is saved (in ``tmp_path``, or in the folder ``TRAJBENCH_PAGE_SHOTS`` names)."""
    browser = _browser()
    path, _ = page
    # TRAJBENCH_PAGE_SHOTS=<folder> keeps the screenshots (e.g. for a CI artefact)
    keep = os.environ.get("TRAJBENCH_PAGE_SHOTS")
    shot = (Path(keep) if keep else tmp_path) / f"page-{width}.png"
    shot.parent.mkdir(parents=True, exist_ok=True)
    size = f"--window-size={width},1000"
    _headless(browser, size, "--hide-scrollbars", f"--screenshot={shot}", path.as_uri())
    png = shot.read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert int.from_bytes(png[16:20], "big") == width and int.from_bytes(png[20:24], "big") == 1000
    dom = _headless(
        browser,
        size,
        "--hide-scrollbars",
        "--virtual-time-budget=15000",
        "--dump-dom",
        path.as_uri() + "?open",
    ).stdout
    got = layout(dom)
    n_folds = dom.count("<details")
    assert n_folds >= 5 and got["open"] == f"{n_folds}/{n_folds}", got  # every table laid out
    assert got["window"] == width, got
    assert got["page"] <= got["window"] and got["over"] == [], got
    assert got["spill"] == [], got
    assert got["columns"] == [columns, columns], got


def test_the_runtime_ecdf_and_its_areas_are_shown_when_the_results_have_them(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The verdict draws what ``views.ecdf(results)`` and ``results.auc()`` return (here
    stand-ins for them), and a note in the place of each one that refuses."""
    from matplotlib.figure import Figure

    from benchmark.figures import views
    from benchmark.page_verdict import _runtimes

    monkeypatch.setattr(views, "ecdf", lambda results, **kw: results.plot_ecdf(**kw))

    class WithRuntimes:
        def plot_ecdf(self) -> Figure:
            fig = Figure(figsize=(6, 4))
            fig.add_subplot().plot([1, 10, 100], [0.1, 0.5, 0.9])
            return fig

        def auc(self) -> pd.DataFrame:
            return pd.DataFrame(
                {
                    "algorithm": ["b", "a"],
                    "auc": [0.4, 0.61234567],
                    "low": [0.3, 0.5],
                    "high": [0.5, 0.7],
                    "instances": [2, 2],
                    "n_boot": [1000, 1000],
                    "confidence": [0.95, 0.95],
                }
            )

    class Refusing:
        def plot_ecdf(self) -> Figure:
            raise ValueError("no archive log and no checkpoints")

        def auc(self) -> pd.DataFrame:
            raise NotImplementedError

    shown = "".join(_runtimes(WithRuntimes()))
    assert 'id="fig-ecdf"' in shown and "data:image/png;base64," in shown
    parser = _parse(shown)
    assert parser.tables["auc"] == [  # best first, the bookkeeping columns in the sentence
        ["algorithm", "auc", "low", "high", "instances"],
        ["a", "0.6123", "0.5", "0.7", "2"],
        ["b", "0.4", "0.3", "0.5", "2"],
    ]
    assert "<strong>a</strong> leads (0.612, 95 % bootstrap interval 0.5 – 0.7" in shown
    assert "1000 draws" in shown
    assert "Runtime ECDF per" not in shown  # no grouping offered: no grouped figure

    class Grouped(WithRuntimes):
        def problem_groups(self) -> pd.DataFrame:
            return pd.DataFrame(
                {
                    "problem": ["p1", "p2", "p3"],
                    "suite": ["s", "s", "s"],  # one group: not drawn
                    "family": ["bar", "shelf", ""],
                    "tier": ["easy", "easy", "easy"],
                }
            )

        def plot_ecdf(self, by: str | None = None) -> Figure:
            assert by in (None, "family"), by
            return super().plot_ecdf()

    grouped = "".join(_runtimes(Grouped()))
    assert 'id="fig-ecdf-family"' in grouped and "Runtime ECDF per family (2 groups)" in grouped
    assert "per suite" not in grouped and "per tier" not in grouped
    refused = "".join(_runtimes(Refusing()))
    assert "runtime ECDF: not shown (no archive log and no checkpoints)" in refused
    assert "area under the ECDF: not implemented yet" in refused and "<img" not in refused


def _no_figures(*args: object, **kwargs: object) -> Iterator[object]:
    return iter(())


def test_with_one_problem_the_verdict_is_its_line_and_many_problems_fold(
    page, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The same runs seen as one problem (the zdt1 runs only): the verdict is the line of the
    best optimiser, said once, and no ranking is attempted; with the fold threshold at one
    problem, each problem's table and figures fold under its heading and line. Figures are
    left out (drawn above) to keep this fast."""
    from benchmark import page as page_module
    from benchmark.results import Results

    path, _ = page
    directory = path.parent.parent
    monkeypatch.setattr(page_module, "draw_problem", _no_figures)
    everything = Results(directory)
    zdt1 = [
        k
        for k, r in zip(everything.keys, everything.runs, strict=True)
        if "zdt" in r.config.problem.name
    ]
    one = page_module.render(Results(directory, keys=zdt1))
    verdict = _section(one, "verdict")
    best = pd.read_csv(path.parent / "summary.csv").query("problem == 'zdt1' and indicator == 'hv'")
    assert f'<p class="lead"><strong>{best.best.iloc[0]}</strong> has the best median' in verdict
    assert "Ranking across" not in verdict and 'id="ranking"' not in one
    assert one.count("has the best median hypervolume") == 1
    monkeypatch.setattr(page_module, "FOLD_PROBLEMS", 1)
    many = page_module.render(everything)
    for ident in re.findall(r'<section id="([^"]+)" class="problem">', many):
        section = _section(many, ident)
        assert f'<details id="d-{ident}"><summary>' in section, ident
        assert section.index('<p class="lead">') < section.index("<details")


def test_the_verdict_says_why_the_area_and_the_final_hypervolume_disagree() -> None:
    import types

    from benchmark.analysis.statistics import summary_table
    from benchmark.page_verdict import _agreement

    rows = [
        (p, a, s, "hv", v + 0.01 * s)
        for p in ("p1", "p2")
        for a, v in (("a", 0.5), ("b", 0.9))
        for s in range(5)
    ]
    tidy = pd.DataFrame(rows, columns=["problem", "algorithm", "seed", "indicator", "value"])
    summary = summary_table(tidy, {"hv": True})  # b best on both problems at the end

    def ranking(**_: object) -> pd.DataFrame:
        raise ValueError("two optimisers only")

    gaps = pd.DataFrame(
        [(p, a, b, g) for p in ("p1", "p2")
         for a, b, g in (("a", 10, 0.3), ("b", 10, 0.5), ("a", 10_000, 0.2), ("b", 10_000, 0.05))],
        columns=["problem", "algorithm", "budget", "median"],
    )  # fmt: skip
    fake = types.SimpleNamespace(
        auc=lambda: pd.DataFrame({"algorithm": ["a", "b"], "auc": [0.6, 0.4]}),
        ranking=ranking,
        budget=lambda: 10_000,  # default budgets 10, 100, 1000, 10000: ends 10 and 10000
        fixed_budget=lambda budgets: gaps[gaps.budget.isin(budgets)],
    )
    (text,) = _agreement(fake, summary, ["p1", "p2"], 0.05)
    assert "<strong>a</strong> has the largest area" in text
    assert "<strong>b</strong> comes first by the final hypervolume" in text
    assert "a leads at small budgets, b at the end" in text
    fake.auc = lambda: pd.DataFrame({"algorithm": ["a", "b"], "auc": [0.3, 0.4]})
    assert _agreement(fake, summary, ["p1", "p2"], 0.05) == []  # they agree: nothing to say


def test_with_more_robot_problems_than_the_limit_none_is_animated(
    page, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Each animation weighs a few hundred kB: past ANIMATED_PROBLEMS robot problems the page
    leaves them to bench trajectory."""
    from benchmark import page as page_module
    from benchmark.results import Results

    path, text = page
    assert text.count("data:image/gif") == 1
    monkeypatch.setattr(page_module, "ANIMATED_PROBLEMS", 0)
    rendered = page_module.render(Results(path.parent.parent))
    assert "data:image/gif" not in rendered
    assert "animation: not drawn (1 robot problems, more than the page&#x27;s 0" in rendered
