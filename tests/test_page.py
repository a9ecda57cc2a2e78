"""`bench report --html`: one self-contained page whose numbers are the CSV tables'."""

from __future__ import annotations

import base64
import os
import re
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from benchmark import Experiment, run_experiment
from benchmark.cli import main


class PageParser(HTMLParser):
    """Tables (by id: rows of cell texts), image sources and every src/href of the page."""

    def __init__(self) -> None:
        super().__init__()
        self.tables: dict[str, list[list[str]]] = {}
        self.images: list[str] = []
        self.links: list[str] = []
        self._table: str | None = None
        self._row: list[str] | None = None
        self._cell: list[str] | None = None

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        if tag == "table":
            self._table = a.get("id") or f"table{len(self.tables)}"
            self.tables[self._table] = []
        elif tag == "tr" and self._table:
            self._row = []
        elif tag in ("td", "th") and self._row is not None:
            self._cell = []
        if tag == "img":
            self.images.append(a.get("src") or "")
        for key in ("src", "href"):
            if a.get(key):
                self.links.append(a[key] or "")

    def handle_endtag(self, tag: str) -> None:
        if tag in ("td", "th") and self._cell is not None and self._row is not None:
            self._row.append("".join(self._cell))
            self._cell = None
        elif tag == "tr" and self._row is not None and self._table:
            self.tables[self._table].append(self._row)
            self._row = None
        elif tag == "table":
            self._table = None

    def handle_data(self, data: str) -> None:
        if self._cell is not None:
            self._cell.append(data)


@pytest.fixture(scope="module")
def page(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    out = tmp_path_factory.mktemp("page")
    exp = Experiment(
        name="pg",
        out=out,
        problems=["zdt1", ("paper", {"n_steps": 100})],
        algorithms=["nsga2", "mopso"],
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
    parser = PageParser()
    parser.feed(text)
    parser.close()
    assert text.startswith("<!DOCTYPE html>") and text.rstrip().endswith("</html>")
    assert {"summary", "runs", "reference", "versions"} <= set(parser.tables)
    assert len(parser.images) >= 9  # 4 per problem, a trajectory, EAFs where available
    for src in parser.images:
        assert src.startswith("data:image/png;base64,"), src[:60]
        assert base64.b64decode(src.split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"
    for link in parser.links:  # nothing fetched from elsewhere: data URIs or files beside it
        assert link.startswith("data:") or (path.parent / link).is_file(), link[:80]
    assert "http://" not in text and "https://" not in text
    assert "trajectory of the knee solution" in text
    assert "the arm along the knee solution" in text  # the page shows the arm figures too


def test_the_pages_figures_are_bench_plots(page) -> None:  # type: ignore[no-untyped-def]
    """Each figure on the page is one `bench plot` writes (one table feeds both), the
    robot problem's solution figures included; only the table's page limits differ."""
    path, text = page
    out = path.parent.parent.parent
    assert main(["plot", "--out", str(out), "--name", "pg"]) == 0
    written = {p.stem for p in (out / "pg" / "plots").glob("*.png")}
    shown = re.findall(r'<figure id="fig-([^"]+)"', text)
    assert len(shown) == text.count("<img ") and set(shown) <= written
    for kind in ("trajectory", "arm"):
        ours = [s for s in shown if s.startswith(f"{kind}_paper")]
        assert ours and all(s.endswith("_knee") for s in ours)  # the page asks for the knee
        assert any(s.endswith("_min-f2") for s in written if s.startswith(f"{kind}_paper"))
    assert sum(s.startswith("eafdiff_zdt1") for s in shown) == 1


def _as_frame(rows: list[list[str]]) -> pd.DataFrame:
    return pd.DataFrame(rows[1:], columns=rows[0])


def test_page_numbers_equal_the_csv_tables(page) -> None:
    path, text = page
    parser = PageParser()
    parser.feed(text)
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
    assert len(runs) == 12
    assert set(zip(runs.problem, runs.algorithm, runs.seed, strict=True)) == triples


def _chromium() -> str | None:
    return shutil.which("chromium") or shutil.which("chromium-browser")


def test_page_renders_offline_in_a_real_browser(page, tmp_path: Path) -> None:
    """Headless Chromium opens the page from the file system with no network and every image
    loads. Mandatory under CI (``.ci/run`` installs Chromium); elsewhere it needs
    ``apt-get install chromium``."""
    browser = _chromium()
    if browser is None:
        if os.environ.get("CI") == "true":
            pytest.fail("CI=true but no chromium: .ci/run should have installed it")
        pytest.skip("no chromium: `apt-get install chromium` (as root) to run this check")
    _, text = page
    probe = (
        "<script>window.addEventListener('load', () => { const all = [...document.images];"
        " const ok = all.filter(i => i.complete && i.naturalWidth > 0);"
        " document.body.setAttribute('data-images', ok.length + '/' + all.length); });</script>"
    )
    copy = tmp_path / "probe.html"
    copy.write_text(text.replace("</body>", probe + "</body>"), encoding="utf-8")
    cmd = [browser, "--headless=new", "--no-sandbox", "--disable-gpu"]
    cmd += ["--virtual-time-budget=15000", "--dump-dom", copy.as_uri()]
    offline = shutil.which("unshare")
    if offline and subprocess.run([offline, "-n", "true"], capture_output=True).returncode == 0:
        cmd = [offline, "-n", *cmd]  # an empty network namespace: nothing can be fetched
    else:  # no namespaces here: every host unresolvable and a dead proxy instead
        cmd[1:1] = ["--host-resolver-rules=MAP * ~NOTFOUND", "--proxy-server=127.0.0.1:9"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    n_images = text.count("<img ")
    assert f'data-images="{n_images}/{n_images}"' in proc.stdout, proc.stdout[-500:]
