"""Suites: the registry (``problems.register_suite`` and friends), their expansion into an
experiment's problems in every interface (Python, TOML, ``bench run --suite``, ``bench
list``), plug-in suites from entry points, the HTML page's problem table and the campaign's
compile log."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path
from typing import Any

import pytest

import problems
from benchmark import Experiment, plugins, run_experiment
from benchmark.cli import main
from benchmark.experiments.config import ConfigError, build_experiment, load_toml
from problems import SuiteMember

from .distributions import write_distribution

ROOT = Path(__file__).resolve().parent.parent

#: a small suite of built-in problems with options, registered once for this module
SMALL = "test-small"
SMALL_MEMBERS = (
    SuiteMember("zdt1", {"n_var": 5}, "zdt1/5"),
    SuiteMember("zdt2", {}, "zdt2"),
    SuiteMember("dtlz2", {"n_obj": 2, "n_var": 6}, "dtlz2/2"),
)


@pytest.fixture(scope="module", autouse=True)
def small_suite() -> None:
    problems.register_suite(SMALL, SMALL_MEMBERS, description="three small problems", replace=True)


# --------------------------------------------------------------------------------------------
# the registry


def test_a_registered_suite_lists_its_members_in_order() -> None:
    assert SMALL in problems.suite_names()
    entry = problems.describe_suite(SMALL)
    assert entry.description == "three small problems" and entry.origin == "built-in"
    assert problems.suite_members(SMALL) == SMALL_MEMBERS
    assert problems.suite_names()[:6] == ["zdt", "dtlz", "wfg", "mw", "dascmop", "cdtlz"]


def test_an_unknown_suite_names_the_closest_and_the_valid_ones() -> None:
    with pytest.raises(ValueError, match=r"unknown suite 'dtl'\. Did you mean 'dtlz'") as exc:
        problems.describe_suite("dtl")
    assert "Valid suites: zdt, dtlz, wfg, mw, dascmop, cdtlz" in str(exc.value)


def test_members_are_checked_at_registration() -> None:
    with pytest.raises(
        ValueError, match=r"suite 'bad', member 1 \('zdt9'\): unknown problem 'zdt9'"
    ):
        problems.register_suite("bad", [SuiteMember("zdt1"), SuiteMember("zdt9")])
    with pytest.raises(
        ValueError,
        match=r"suite 'bad', member 0 \('z'\): problem 'zdt1' has no option\(s\) 'n_obj'; "
        r"valid options: n_var",
    ):
        problems.register_suite("bad", [SuiteMember("zdt1", {"n_obj": 3}, "z")])
    with pytest.raises(ValueError, match=r"suite 'bad' has no members"):
        problems.register_suite("bad", [])
    with pytest.raises(ValueError, match=r"member label\(s\) 'x' repeat"):
        problems.register_suite("bad", [SuiteMember("zdt1", {}, "x"), SuiteMember("zdt2", {}, "x")])
    with pytest.raises(TypeError, match=r"member 0 is str, not a SuiteMember"):
        problems.register_suite("bad", ["zdt1"])  # type: ignore[list-item]
    with pytest.raises(ValueError, match=r"suite 'zdt' is already registered \(built-in\)"):
        problems.register_suite("zdt", [SuiteMember("zdt1")])
    assert "bad" not in problems.suite_names()


def test_a_lazy_suite_is_read_and_checked_on_first_expansion_only() -> None:
    calls: list[int] = []

    def members() -> list[SuiteMember]:
        calls.append(1)
        return [SuiteMember("zdt3"), SuiteMember("zdt4", {"n_var": 4})]

    problems.register_suite("test-lazy", members, replace=True)
    assert calls == []  # registering reads nothing
    assert [m.problem for m in problems.suite_members("test-lazy")] == ["zdt3", "zdt4"]
    problems.suite_members("test-lazy")
    assert calls == [1]

    problems.register_suite("test-lazy-bad", lambda: [SuiteMember("zdt1", {"k": 1})])
    with pytest.raises(ValueError, match=r"suite 'test-lazy-bad', member 0 .*no option\(s\) 'k'"):
        problems.suite_members("test-lazy-bad")

    def boom() -> list[SuiteMember]:
        raise RuntimeError("data file missing")

    problems.register_suite("test-lazy-raises", boom)
    with pytest.raises(ValueError, match=r"suite 'test-lazy-raises'.*RuntimeError: data file"):
        problems.suite_members("test-lazy-raises")
    for name in ("test-lazy-bad", "test-lazy-raises"):  # leave only sound suites behind
        problems.register_suite(name, [SuiteMember("zdt1")], replace=True)


# --------------------------------------------------------------------------------------------
# experiments


def _exp(**kw: Any) -> Experiment:
    return Experiment(**({"algorithms": ["nsga2"], "seeds": 1, "budget": 200, "pop": 20} | kw))


def test_suites_expand_into_problem_components_in_member_order() -> None:
    exp = _exp(problems=["zdt6"], suites=[SMALL, "zdt"][:1])
    assert [c.label() for c in exp.problem_components] == [
        "zdt6",
        "zdt1[n_var=5]",
        "zdt2",
        "dtlz2[n_obj=2,n_var=6]",
    ]
    assert exp.problem_suites == ("", SMALL, SMALL, SMALL)
    assert exp.suites == (SMALL,)
    # without problems, a suite alone: the paper's problem is not added
    assert [c.name for c in _exp(suites="zdt").problem_components] == [
        "zdt1", "zdt2", "zdt3", "zdt4", "zdt6"
    ]  # fmt: skip


def test_replace_keeps_the_expansion_and_can_drop_the_suite() -> None:
    exp = _exp(problems=["zdt6"], suites=[SMALL])
    again = dataclasses.replace(exp, seeds=2)
    assert again.problems == exp.problems and again.problem_suites == exp.problem_suites
    plain = dataclasses.replace(exp, suites=None)
    assert [c.name for c in plain.problem_components] == ["zdt6"]
    # problems given anew replace the listed ones; the suite's members follow again
    other = dataclasses.replace(exp, problems=["zdt3"])
    assert [c.label() for c in other.problem_components][:2] == ["zdt3", "zdt1[n_var=5]"]
    assert other.problem_suites == ("", SMALL, SMALL, SMALL)


def test_a_problem_in_a_suite_and_listed_itself_is_an_error() -> None:
    with pytest.raises(ConfigError, match=r"problem zdt2 is listed twice: as a problem itself"):
        _exp(problems=["zdt2"], suites=[SMALL])
    with pytest.raises(ConfigError, match=r"listed twice: in suite 'zdt' and in suite 'test-ov"):
        problems.register_suite("test-overlap", [SuiteMember("zdt2")], replace=True)
        _exp(suites=["zdt", "test-overlap"])
    with pytest.raises(ConfigError, match=r"suite\(s\) 'zdt' listed twice"):
        _exp(suites=["zdt", "zdt"])


def test_a_member_with_a_bad_option_value_names_the_suite() -> None:
    problems.register_suite("test-badvalue", [SuiteMember("zdt1", {"n_var": 1}, "tiny")])
    with pytest.raises(ConfigError, match=r"suite 'test-badvalue': problem zdt1\[n_var=1\]: "
                       r"option 'n_var' must be an integer in \[2"):  # fmt: skip
        _exp(suites=["test-badvalue"]).validate()


def test_toml_takes_suite_or_suites(tmp_path: Path) -> None:
    one = tmp_path / "one.toml"
    one.write_text('suite = "zdt"\nbudget = 200\nseeds = 1\n[[algorithms]]\nname = "nsga2"\n')
    exp = build_experiment(load_toml(one))
    assert exp.suites == ("zdt",) and len(exp.problems) == 5
    two = tmp_path / "two.toml"
    two.write_text(f'suites = ["dtlz", "{SMALL}"]\nproblems = ["zdt1"]\nbudget = 200\nseeds = 1\n')
    exp = build_experiment(load_toml(two), algorithms=["nsga2"], suites=["wfg"])
    assert exp.suites == ("dtlz", SMALL, "wfg")  # flags add to the file's suites
    assert len(exp.problems) == 1 + 7 + 3 + 9
    both = tmp_path / "both.toml"
    both.write_text('suite = "zdt"\nsuites = ["dtlz"]\n')
    with pytest.raises(
        ConfigError, match=r"give one of suite = \"NAME\", suite_file = \"FILE\" or suites"
    ):
        load_toml(both)
    many = tmp_path / "many.toml"
    many.write_text('suite = ["zdt"]\n')
    with pytest.raises(ConfigError, match=r"must be one name; use suites"):
        load_toml(many)


def test_bench_run_suite_flags_run_every_member(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    from benchmark import page as page_module

    # the page's Problems table is checked here, not its figures (tests/test_page.py)
    monkeypatch.setattr(page_module, "draw_problem", lambda *a, **k: iter(()))
    code = main(["run", "--suite", f"{SMALL},dtlz", "--problem", "zdt6", "--algo", "nsga2",
                 "--seeds", "1", "--budget", "100", "--pop", "20", "--out", str(tmp_path),
                 "--name", "s", "--quiet"])  # fmt: skip
    assert code == 0
    assert "11 run(s) done (0 error(s))" in capsys.readouterr().out
    record = json.loads((tmp_path / "s" / "experiment.json").read_text())
    assert record["suites"] == [SMALL, "dtlz"]
    got = [(i["name"], i["label"], i["suite"]) for i in record["instances"]]
    assert got[:4] == [
        ("zdt6", "zdt6", ""),
        ("zdt1", "zdt1[n_var=5]", SMALL),
        ("zdt2", "zdt2", SMALL),
        ("dtlz2", "dtlz2[n_obj=2,n_var=6]", SMALL),
    ]
    assert [i["suite"] for i in record["instances"][4:]] == ["dtlz"] * 7
    # the page lists them, with their suites
    assert main(["report", "--out", str(tmp_path), "--name", "s", "--html"]) == 0
    page = (tmp_path / "s" / "report" / "report.html").read_text()
    start = page.index('<table id="problems">')
    rows = page[start : page.index("</table>", start)]
    assert rows.count("<tr>") == 1 + 11
    assert (
        f'<td class="text">zdt1[n_var=5]</td><td class="text">zdt1</td><td class="text">{SMALL}'
        '</td><td class="text">zdt1/5</td><td class="num">1</td>'
    ) in rows


def test_an_unknown_suite_is_one_line_exit_2_and_nothing_written(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    code = main(["run", "--suite", "wfgg", "--algo", "nsga2", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1
    assert "unknown suite 'wfgg'. Did you mean 'wfg'?" in err[0] and "Valid suites: zdt" in err[0]
    assert not (tmp_path / "o").exists()


def test_bench_list_shows_suites_with_their_size_and_members(
    capsys: pytest.CaptureFixture[str],
) -> None:
    assert main(["list"]) == 0
    text = capsys.readouterr().out
    suites = text[text.index("\nsuites:\n") :].splitlines()
    assert suites[2].split()[:3] == ["zdt", "5", "problems:"]
    assert any(line.split()[:2] == ["mw", "14"] for line in suites)
    small = next(line for line in suites if line.split()[:1] == [SMALL])
    assert small.split()[1:3] == ["3", "problems:"]
    assert main(["list", "-v"]) == 0
    verbose = capsys.readouterr().out
    block = verbose[verbose.index(f"  {SMALL} ") :].splitlines()[1:4]
    assert [line.strip() for line in block] == [
        "zdt1/5 = zdt1[n_var=5]",
        "zdt2",
        "dtlz2/2 = dtlz2[n_obj=2, n_var=6]",
    ]


def test_bench_list_stays_light() -> None:
    code = (
        "import sys; from benchmark.cli import main; main(['list']); "
        "heavy = [m for m in sys.modules if m.startswith(('pymoo.problems', 'scipy', 'casadi'))]; "
        "print(heavy)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        env=dict(os.environ, PYTHONPATH=str(ROOT)),
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip().splitlines()[-1] == "[]"


def test_the_api_lists_suites_with_their_members() -> None:
    from benchmark.api import suites

    table = suites()
    assert list(table)[:6] == ["zdt", "dtlz", "wfg", "mw", "dascmop", "cdtlz"]
    assert table[SMALL] == SMALL_MEMBERS


# --------------------------------------------------------------------------------------------
# plug-in suites (entry points)


def test_an_entry_point_suite_is_listed_and_runs_with_jobs_2(tmp_path: Path) -> None:
    site = tmp_path / "site"
    site.mkdir()
    (site / "suite_plugin.py").write_text(
        textwrap.dedent(
            """
            from problems import SuiteMember

            PAIR = [SuiteMember("zdt1", {"n_var": 4}, "zdt1-4"), SuiteMember("zdt3", {}, "zdt3")]

            def lazy():
                return [SuiteMember("dtlz1", {"n_obj": 2, "n_var": 4}, "d1")]

            lazy.trajbench_info = {"description": "one DTLZ1, read on first use"}
            """
        )
    )
    write_distribution(
        site,
        "suite-plugin",
        "2.0",
        "[trajbench.suites]\npair = suite_plugin:PAIR\nlazy-one = suite_plugin:lazy\n"
        "zdt = suite_plugin:PAIR\nbroken-suite = suite_plugin:MISSING\n",
    )
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(site), str(ROOT)]))

    def bench(*args: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            [sys.executable, "-m", "benchmark.cli", *args],
            cwd=tmp_path,
            env=env,
            capture_output=True,
            text=True,
            timeout=600,
        )

    listed = bench("list")
    assert listed.returncode == 0, listed.stderr
    lines = listed.stdout.splitlines()
    assert any(ln.split()[:3] == ["pair", "2", "problems:"] and "[suite-plugin 2.0]" in ln
               for ln in lines)  # fmt: skip
    assert any(ln.split()[:2] == ["lazy-one", "1"] and "read on first use" in ln for ln in lines)
    broken = [ln for ln in lines if ln.startswith("broken plug-in:")]
    assert any("'zdt'" in b and "clashes with the built-in" in b for b in broken)
    assert any("'broken-suite'" in b and "failed to load" in b for b in broken)

    run = bench("run", "--suite", "pair,lazy-one", "--algo", "nsga2", "--seeds", "2",
                "--budget", "100", "--pop", "20", "--jobs", "2", "--out", str(tmp_path),
                "--name", "pl", "--quiet")  # fmt: skip
    assert run.returncode == 0, run.stderr
    assert "6 run(s) done (0 error(s))" in run.stdout
    record = json.loads((tmp_path / "pl" / "experiment.json").read_text())
    assert [(i["label"], i["suite"], i["member"]) for i in record["instances"]] == [
        ("zdt1[n_var=4]", "pair", "zdt1-4"),
        ("zdt3", "pair", "zdt3"),
        ("dtlz1[n_obj=2,n_var=4]", "lazy-one", "d1"),
    ]
    provenance = record["instances"][0]["suite_plugin"]
    assert provenance["distribution"] == "suite-plugin" and provenance["version"] == "2.0"
    asked = bench("run", "--suite", "broken-suite", "--algo", "nsga2", "--out", str(tmp_path))
    assert asked.returncode == 2
    assert "suite-plugin 2.0" in asked.stderr and "failed to load" in asked.stderr


def test_suites_are_a_plugin_kind_with_description_as_their_fact() -> None:
    assert "suites" in plugins.KINDS and plugins.GROUP["suites"] == "trajbench.suites"
    assert plugins.facts("suites") == ("description",)


# --------------------------------------------------------------------------------------------
# the compile log

COUNTED = '''
import numpy as np
from pymoo.core.problem import Problem

import problems.planning.toolchain as toolchain

SEEN = set()
COUNTS = {"compiled": 0, "loaded": 0}
# stands in for the toolchain's counter of this process (each worker imports this anew)
toolchain.build_counts = lambda: dict(COUNTS)


class Counted(Problem):
    def __init__(self, kind, scale):
        super().__init__(n_var=2, n_obj=2, xl=0.0, xu=1.0)
        self.scale = scale
        self.kind = kind

    def evaluator_facts(self):  # the declared hook (algorithms.core.hooks.EvaluatorFacts)
        return {"signature": f"kind {self.kind}"}

    def _evaluate(self, x, out, *args, **kwargs):
        out["F"] = self.scale * np.column_stack([x[:, 0], 1.0 - x[:, 0] + x[:, 1]])


def make(kind=0, scale=1.0):
    """two objectives whose evaluator is counted as compiled once per kind and process"""
    signature = f"kind {kind}"
    COUNTS["loaded" if signature in SEEN else "compiled"] += 1
    SEEN.add(signature)
    return Counted(kind, scale)
'''


@pytest.mark.parametrize("jobs", [1, 2])
def test_the_compile_log_counts_instances_signatures_and_builds(
    jobs: int, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import problems.planning.toolchain as toolchain

    (tmp_path / f"counted{jobs}.py").write_text(COUNTED)
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(toolchain, "build_counts", lambda: {}, raising=False)  # restored after
    name = f"counted{jobs}:make"
    plugins.resolve("problems", name)
    members = [SuiteMember(name, {"kind": 0, "scale": 1.0}, "a"),
               SuiteMember(name, {"kind": 0, "scale": 2.0}, "b"),
               SuiteMember(name, {"kind": 1, "scale": 1.0}, "c")]  # fmt: skip
    problems.register_suite(f"test-counted{jobs}", members, replace=True)
    exp = _exp(suites=[f"test-counted{jobs}"], seeds=2, out=tmp_path, name="c")
    results = run_experiment(exp, jobs=jobs)
    log = results.campaign.builds
    assert results.campaign.ran == 6 and results.campaign.errors == 0
    assert len(log.instances) == 3 and log.signatures == {"kind 0", "kind 1"}
    # every run builds its problem once, and says whether that compiled or loaded
    assert log.counted and log.compiled + log.loaded == 6
    if jobs == 1:  # validation built both kinds in this process already
        assert (log.compiled, log.loaded) == (0, 6)
    else:  # each worker compiles a kind once at most
        assert 2 <= log.compiled <= 4
    assert log.line() == (
        f"evaluators: 3 problem instance(s), 2 evaluator signature(s); libraries: "
        f"{log.compiled} compiled, {log.loaded} loaded from the cache"
    )
    recorded = [r.record["details"] for r in results.runs]
    assert all(d["evaluator_signature"] in {"kind 0", "kind 1"} for d in recorded)
    assert sum(d["builds"]["compiled"] + d["builds"]["loaded"] for d in recorded) == 6


def test_no_compile_log_without_compiled_evaluators(tmp_path: Path) -> None:
    results = run_experiment(_exp(suites=["zdt"], out=tmp_path, name="z"))
    assert results.campaign.builds.line() is None
    assert all(r.record["details"]["evaluator_signature"] is None for r in results.runs)
