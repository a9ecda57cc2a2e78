"""Plug-ins end to end: the example package installed by the test itself, entry points in
`bench list`/`run`/`report` (local processes and Dask), broken plug-ins, `module:callable`
paths with their provenance, and the registries' refusals."""

from __future__ import annotations

import dataclasses
import io
import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pandas as pd
import pytest

import algorithms
import problems
from benchmark import Experiment, PluginError, indicators, open_results, run_experiment
from benchmark.experiments.backends.dask import check_worker_versions, installed_version
from benchmark.experiments.cells import Cell, plan
from benchmark.store import RunConfig, RunStore

from .distributions import write_distribution

ROOT = Path(__file__).resolve().parent.parent
EXAMPLE = ROOT / "examples" / "trajbench-example-plugin"


def _env(*paths: Path) -> dict[str, str]:
    extra = [str(p) for p in paths] + [str(ROOT)]
    return dict(os.environ, PYTHONPATH=os.pathsep.join(extra))


def _bench(args: list[str], cwd: Path, *paths: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "benchmark.cli", *args],
        cwd=cwd,
        env=_env(*paths),
        capture_output=True,
        text=True,
        timeout=600,
    )


@pytest.fixture(scope="module")
def installed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The example plug-in installed into a temporary target, plus a broken distribution
    (an entry point to a missing module, and one whose name clashes with a built-in)."""
    target = tmp_path_factory.mktemp("site")
    source = (
        tmp_path_factory.mktemp("src") / EXAMPLE.name
    )  # the build never writes into the checkout
    shutil.copytree(
        EXAMPLE, source, ignore=shutil.ignore_patterns("build", "*.egg-info", "__pycache__")
    )
    subprocess.run(
        [sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation",
         "--no-index", "--target", str(target), str(source)],
        check=True, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    write_distribution(
        target,
        "broken-plugin",
        "1.0",
        "[trajbench.algorithms]\nbroken-algo = no_such_module_here:make\n"
        "[trajbench.problems]\nzdt1 = trajbench_example:make_truss\n",
    )
    return target


def test_bench_list_shows_plugins_their_origin_and_the_broken_ones(
    installed: Path, tmp_path: Path
) -> None:
    out = _bench(["list"], tmp_path, installed)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    origin = "[trajbench-example-plugin 0.1.0]"
    for name in ("pareto-es", "truss", "eps_plus"):
        assert any(line.split()[0] == name and origin in line for line in lines if line.strip())
    assert any(
        line.split()[0] == "nsga2" and "[built-in]" in line for line in lines if line.strip()
    )
    broken = [line for line in lines if line.startswith("broken plug-in:")]
    assert len(broken) == 2
    assert any(
        "'broken-algo'" in b and "broken-plugin 1.0" in b and "failed to load" in b for b in broken
    )
    assert any("'zdt1'" in b and "clashes with the built-in" in b for b in broken)


def test_asking_for_a_broken_plugin_exits_2_and_the_rest_works(
    installed: Path, tmp_path: Path
) -> None:
    out = _bench(
        ["run", "--algo", "broken-algo", "--problem", "zdt1", "--out", str(tmp_path)],
        tmp_path,
        installed,
    )
    assert out.returncode == 2
    err = out.stderr.strip().splitlines()
    assert len(err) == 1 and "broken-plugin 1.0" in err[0] and "no_such_module_here" in err[0]
    assert not (tmp_path / "default").exists()


def test_installed_plugins_run_next_to_builtins_with_jobs_2_and_are_reported(
    installed: Path, tmp_path: Path
) -> None:
    args = ["run", "--algo", "pareto-es,nsga2", "--problem", "truss,zdt1", "--seeds", "2",
            "--budget", "400", "--pop", "20", "--jobs", "2", "--out", str(tmp_path), "--name", "p"]  # fmt: skip
    out = _bench(args, tmp_path, installed)
    assert out.returncode == 0, out.stderr
    assert "8 run(s) done (0 error(s))" in out.stdout
    assert out.stderr.count("bench: warning:") == 2  # the broken distribution, one line each
    rep = _bench(
        ["report", "--out", str(tmp_path), "--name", "p", "--format", "csv"], tmp_path, installed
    )
    assert rep.returncode == 0, rep.stderr
    table = pd.read_csv(io.StringIO(rep.stdout))
    assert set(table.problem) == {"truss", "zdt1"} and set(table.algorithm) == {
        "pareto-es",
        "nsga2",
    }
    assert "eps_plus" in set(table.indicator)  # the plug-in indicator is computed too
    store = RunStore(tmp_path / "p")
    recs = [store.load(k).record for k in store.keys()]
    mine = [r for r in recs if r["config"]["algorithm"]["name"] == "pareto-es"]
    assert all(r["counts"]["evaluations"] == 400 for r in recs)
    plugin = mine[0]["config"]["algorithm"]["plugin"]
    assert plugin["distribution"] == "trajbench-example-plugin" and plugin["version"] == "0.1.0"
    assert len(plugin["source_sha256"]) == 64
    builtin = [r for r in recs if r["config"]["algorithm"]["name"] == "nsga2"]
    assert "plugin" not in builtin[0]["config"]["algorithm"]


def test_an_installed_plugin_runs_on_a_dask_local_cluster(installed: Path, tmp_path: Path) -> None:
    pytest.importorskip("distributed")
    script = textwrap.dedent(
        f"""
        import distributed
        from benchmark import Experiment, run_experiment
        exp = Experiment(name="d", out={str(tmp_path)!r}, problems=["truss"],
                         algorithms=["pareto-es"], seeds=2, budget=300, pop=20)
        if __name__ == "__main__":
            with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                          dashboard_address=None) as cluster:
                with distributed.Client(cluster) as client:
                    res = run_experiment(exp, scheduler=client)
            print("ran", res.campaign.ran, "errors", res.campaign.errors)
        """
    )
    (tmp_path / "dask_run.py").write_text(script)
    out = subprocess.run(
        [sys.executable, "dask_run.py"], cwd=tmp_path, env=_env(installed),
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr[-3000:]
    assert "ran 2 errors 0" in out.stdout


def test_the_example_plugins_own_tests_pass_with_the_kits(installed: Path, tmp_path: Path) -> None:
    out = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(EXAMPLE / "tests")],
        cwd=tmp_path, env=_env(installed), capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert out.returncode == 0, out.stdout[-3000:]
    assert " passed" in out.stdout


MODULE = '''
from pymoo.algorithms.moo.nsga2 import NSGA2


def make(pop_size=20, eta=15):
    """NSGA-II from a plain file{marker}"""
    from pymoo.operators.crossover.sbx import SBX
    return NSGA2(pop_size=pop_size, crossover=SBX(eta=eta))


def not_an_algorithm(pop_size=20):
    return 42


def explodes(pop_size=20):
    class Boom(NSGA2):
        def _infill(self):
            raise RuntimeError("plug-in exploded mid-run")
    return Boom(pop_size=pop_size)
'''


def test_module_callable_paths_are_traced_to_their_code(tmp_path: Path) -> None:
    (tmp_path / "my_algo.py").write_text(MODULE.format(marker=""))
    args = ["run", "--algo", "my_algo:make", "--problem", "zdt1", "--seeds", "1", "--budget",
            "200", "--out", str(tmp_path), "--quiet"]  # fmt: skip
    first = _bench(args, tmp_path)
    assert first.returncode == 0, first.stderr
    store = RunStore(tmp_path / "default")
    (key,) = store.keys()
    plugin = store.load(key).record["config"]["algorithm"]["plugin"]
    assert plugin["import_path"] == "my_algo:make" and plugin["distribution"] is None
    assert plugin["file"] == str((tmp_path / "my_algo.py").resolve())
    again = _bench(args, tmp_path)
    assert "0 run(s) done" in again.stdout and "1 already stored" in again.stdout
    (tmp_path / "my_algo.py").write_text(MODULE.format(marker=" (edited)"))
    edited = _bench(args, tmp_path)
    assert "1 run(s) done" in edited.stdout, edited.stderr  # new code, new key: not reused
    assert len(store.keys()) == 2


@pytest.mark.parametrize(
    ("algo", "message"),
    [
        ("no_module_here:make", "cannot import module 'no_module_here'"),
        ("my_algo:missing", "module 'my_algo' has no attribute 'missing'"),
        ("my_algo:not_an_algorithm", "returned int, not a pymoo Algorithm"),
    ],
)
def test_bad_import_paths_are_one_line_usage_errors(
    tmp_path: Path, algo: str, message: str
) -> None:
    (tmp_path / "my_algo.py").write_text(MODULE.format(marker=""))
    out = _bench(
        ["run", "--algo", algo, "--problem", "zdt1", "--out", str(tmp_path / "o")], tmp_path
    )
    assert out.returncode == 2
    err = out.stderr.strip().splitlines()
    assert len(err) == 1 and message in err[0], out.stderr
    assert not (tmp_path / "o").exists()


def test_a_plugin_that_raises_during_a_run_is_recorded_and_the_campaign_goes_on(
    tmp_path: Path,
) -> None:
    (tmp_path / "my_algo.py").write_text(MODULE.format(marker=""))
    args = ["run", "--algo", "my_algo:explodes,random", "--problem", "zdt1", "--seeds", "2",
            "--budget", "200", "--pop", "20", "--out", str(tmp_path), "--quiet"]  # fmt: skip
    out = _bench(args, tmp_path)
    assert out.returncode == 1 and "4 run(s) done (2 error(s))" in out.stdout
    # the end of the run: the hypervolume of what finished, the failures, the next command
    *_, hv, failed, after = out.stdout.strip().splitlines()
    summary = open_results(tmp_path, "default").summary().query("indicator == 'hv'")
    median = float(summary.set_index("algorithm").loc["random", "median"])
    assert hv == f"hv (median over seeds): zdt1: random {median:.3f}, my_algo:explodes –", hv
    assert failed.startswith("failed: 2 run(s), each recorded with its traceback"), failed
    assert after == f"next: bench report --name default --out {tmp_path} --html"
    errors = RunStore(tmp_path / "default").errors()
    assert len(errors) == 2 and all("plug-in exploded mid-run" in e["error"] for e in errors)


def test_registries_refuse_duplicates_and_malformed_factories() -> None:
    with pytest.raises(
        ValueError, match=r"'nsga2' is already registered \(built-in\).*replace=True"
    ):
        algorithms.register("nsga2", lambda pop_size=10: None)
    with pytest.raises(TypeError, match="has no pop_size parameter"):
        algorithms.register("t-no-pop", lambda size=10: None)
    with pytest.raises(
        TypeError, match="parameter 'eta' must be usable as a keyword and have a default"
    ):
        algorithms.register("t-required", lambda eta, pop_size=10: None)
    with pytest.raises(TypeError, match=r"takes \*\*options; declare them"):
        problems.register("t-kwargs", lambda **options: None)
    with pytest.raises(
        ValueError, match=r"unknown problem 'zdt7'. Did you mean 'zdt6'.*Valid problems: paper, "
    ):
        problems.describe("zdt7")
    with pytest.raises(ValueError, match=r"'hv' is already registered"):
        indicators.register("hv", lambda f, r: 0.0, higher_is_better=True, pareto_compliant=True)


def test_a_plain_function_with_keyword_parameters_is_an_algorithm_entry() -> None:
    from pymoo.algorithms.moo.nsga2 import NSGA2

    def make(pop_size=100, eta=20):
        from pymoo.operators.mutation.pm import PM

        return NSGA2(pop_size=pop_size, mutation=PM(eta=eta))

    entry = algorithms.register("t-plain", make, description="test entry", replace=True)
    assert dict(entry.options) == {"pop_size": 100, "eta": 20}
    assert isinstance(algorithms.create("t-plain", pop_size=10, eta=5), NSGA2)
    replaced = algorithms.register("t-plain", make, description="again", replace=True)
    assert algorithms.describe("t-plain") is replaced


def test_registering_first_does_not_hide_the_builtins() -> None:
    code = (
        "from algorithms import register\n"
        "from pymoo.algorithms.moo.nsga2 import NSGA2\n"
        "register('early', lambda pop_size=10: NSGA2(pop_size=pop_size))\n"
        "import algorithms, json; print(json.dumps(algorithms.names()))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], env=_env(), capture_output=True, text=True, check=True,
        timeout=300,
    )  # fmt: skip
    names = json.loads(out.stdout)
    assert "early" in names and "mopso" in names and "nsga2" in names


def test_import_paths_in_toml_and_a_factory_that_raises_when_built(tmp_path: Path) -> None:
    (tmp_path / "my_algo.py").write_text(
        MODULE.format(marker="")
        + "\n\ndef refuses(pop_size=20):\n    raise KeyError('no such thing')\n"
    )
    (tmp_path / "exp.toml").write_text(
        'name = "t"\nbudget = 200\nseeds = 1\n[[problems]]\nname = "zdt1"\n'
        '[[algorithms]]\nname = "my_algo:make"\noptions = { eta = 30 }\n'
    )
    ok = _bench(["run", "--config", "exp.toml", "--out", str(tmp_path), "--quiet"], tmp_path)
    assert ok.returncode == 0, ok.stderr
    (key,) = RunStore(tmp_path / "t").keys()
    algo = RunStore(tmp_path / "t").load(key).record["config"]["algorithm"]
    assert (
        algo["label"] == "my_algo:make[eta=30]" and algo["plugin"]["import_path"] == "my_algo:make"
    )
    bad = _bench(
        ["run", "--algo", "my_algo:refuses", "--problem", "zdt1", "--out", str(tmp_path / "o")],
        tmp_path,
    )
    assert bad.returncode == 2 and not (tmp_path / "o").exists()
    (line,) = bad.stderr.strip().splitlines()
    assert "my_algo:refuses" in line and "the factory raised KeyError" in line


DASK_SCRIPT = """
import os, sys
import distributed
from benchmark import Experiment, PluginError, run_experiment

if __name__ == "__main__":
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        os.chdir("mods")  # the workers started elsewhere: only an upload brings them my_algo
        exp = Experiment(name="u", out="../out", problems=["zdt1"], algorithms=["my_algo:make"],
                         seeds=1, budget=200)
        res = run_experiment(exp, scheduler=client)
        print("ran", res.campaign.ran, "errors", res.campaign.errors, res.errors())
        packaged = Experiment(name="p", out="../out", problems=["zdt1"],
                              algorithms=["pkg.algo:make"], seeds=1, budget=200)
        try:
            run_experiment(packaged, scheduler=client)
        except PluginError as exc:
            print("refused:", exc)
        print("written:", os.path.exists("../out/p"))
"""


def test_dask_workers_receive_a_single_file_module_and_a_package_module_is_refused(
    tmp_path: Path,
) -> None:
    pytest.importorskip("distributed")
    mods = tmp_path / "mods"
    (mods / "pkg").mkdir(parents=True)
    (mods / "my_algo.py").write_text(MODULE.format(marker=""))
    (mods / "pkg" / "__init__.py").write_text("")
    (mods / "pkg" / "algo.py").write_text(MODULE.format(marker=""))
    (tmp_path / "run.py").write_text(DASK_SCRIPT)
    out = subprocess.run(
        [sys.executable, "run.py"],
        cwd=tmp_path,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    assert "ran 1 errors 0 []" in out.stdout, out.stdout
    assert "refused: algorithm 'pkg.algo:make' is a module of a package folder" in out.stdout
    assert "install it as a package" in out.stdout and "written: False" in out.stdout


def test_a_dask_campaign_is_refused_when_a_worker_lacks_the_planned_plugin_version(
    tmp_path: Path,
) -> None:
    exp = Experiment(out=tmp_path, problems=["zdt1"], algorithms=["random"], seeds=1, budget=100)
    (cell,) = plan(exp)
    plugin = {"distribution": "trajbench", "version": installed_version("trajbench")}
    algorithm = dataclasses.replace(cell.config.algorithm, plugin=plugin)
    planned = Cell(cell.key, dataclasses.replace(cell.config, algorithm=algorithm))

    class Workers:  # stands in for a distributed.Client: what client.run returns per worker
        def __init__(self, versions: dict[str, str | None]) -> None:
            self.versions = versions

        def run(self, probe, dist):  # type: ignore[no-untyped-def]
            assert probe(dist) == plugin["version"]  # the probe reads the environment it runs in
            return self.versions

    check_worker_versions(Workers({"w1": plugin["version"], "w2": plugin["version"]}), [planned])
    with pytest.raises(PluginError, match=r"w2: not installed.*install that version"):
        check_worker_versions(Workers({"w1": plugin["version"], "w2": None}), [planned])
    with pytest.raises(PluginError, match=r"w1: 9\.9"):
        check_worker_versions(Workers({"w1": "9.9"}), [planned])


def test_a_campaign_whose_every_run_raises_reports_errors_not_a_crash(tmp_path: Path) -> None:
    (tmp_path / "my_algo.py").write_text(MODULE.format(marker=""))
    args = ["run", "--algo", "my_algo:explodes", "--problem", "zdt1", "--seeds", "2",
            "--budget", "200", "--pop", "20", "--out", str(tmp_path), "--quiet"]  # fmt: skip
    out = _bench(args, tmp_path)
    assert out.returncode == 1, out.stderr
    assert "2 run(s) done (2 error(s))" in out.stdout and "Traceback" not in out.stderr
    report = _bench(["report", "--out", str(tmp_path)], tmp_path)
    assert report.returncode == 2 and "no finished runs" in report.stderr


FLAKY = """
from pymoo.algorithms.moo.nsga2 import NSGA2


def make(pop_size=20):
    class Flaky(NSGA2):
        def _setup(self, problem, **kwargs):
            if self.seed % 3 != 1:  # most seeds raise (4 of the first 6 of master seed 0)
                raise RuntimeError("flaky plug-in")
            super()._setup(problem, **kwargs)
    return Flaky(pop_size=pop_size)
"""


def test_runs_that_raise_count_as_the_worst_value_in_the_summary(tmp_path: Path) -> None:
    (tmp_path / "flaky.py").write_text(FLAKY)
    args = ["run", "--algo", "flaky:make,random", "--problem", "zdt1", "--seeds", "6",
            "--budget", "200", "--pop", "20", "--out", str(tmp_path), "--quiet"]  # fmt: skip
    _bench(args, tmp_path)
    store = RunStore(tmp_path / "default")
    n_failed = len(store.errors())
    assert 1 <= n_failed < 6  # some seeds raised, some ran
    rep = _bench(["report", "--out", str(tmp_path)], tmp_path)
    assert rep.returncode == 0 and f"note: {n_failed} run(s) raised" in rep.stderr
    summary = pd.read_csv(tmp_path / "default" / "report" / "summary.csv")
    hv = summary[summary.indicator == "hv"].set_index("algorithm")
    assert hv.loc["flaky:make", "n_failed"] == n_failed and hv.loc["random", "n_failed"] == 0
    assert hv.loc["flaky:make", "n"] == 6  # failed runs are counted, not dropped
    if n_failed >= 3:  # the flaky one mostly fails: it must not come out best
        assert hv.loc["random", "best"] == "random"


def test_a_module_edited_during_a_session_runs_its_new_code_under_a_new_key(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """As in a notebook: run, edit the plug-in's file, run again in the same process."""
    import hashlib

    monkeypatch.chdir(tmp_path)
    path = tmp_path / "session_algo_7.py"
    path.write_text(MODULE.format(marker=""))
    exp = Experiment(
        out=tmp_path, problems=["zdt1"], algorithms=["session_algo_7:make"], seeds=1, budget=200
    )
    first = run_experiment(exp)
    path.write_text(MODULE.format(marker=" (edited)"))
    second = run_experiment(exp, jobs=2)
    assert (first.campaign.ran, second.campaign.ran, second.campaign.errors) == (1, 1, 0)
    hashes = {
        r.record["config"]["algorithm"]["plugin"]["source_sha256"]
        for r in RunStore(tmp_path / "default").load_all()
    }
    assert hashlib.sha256(path.read_bytes()).hexdigest() in hashes and len(hashes) == 2


def test_reports_do_not_need_the_plugin_code_of_a_problem_without_analytic_front(
    tmp_path: Path,
) -> None:
    code = tmp_path / "code"
    code.mkdir()
    (code / "bars.py").write_text(
        f"import sys\nsys.path.insert(0, {str(EXAMPLE)!r})\nfrom trajbench_example import Truss\n\n\n"
        "def make(max_stress=1e5):\n    return Truss(max_stress)\n\n\n"
        "make.trajbench_info = {'objectives': ('volume (m³)', 'stress (kPa)')}\n"
    )
    args = ["run", "--algo", "random", "--problem", "bars:make", "--seeds", "2", "--budget", "200",
            "--pop", "20", "--out", str(tmp_path / "out"), "--quiet"]  # fmt: skip
    assert _bench(args, code).returncode == 0
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    rep = _bench(["report", "--out", str(tmp_path / "out"), "--format", "csv"], elsewhere)
    assert rep.returncode == 0, rep.stderr
    assert set(pd.read_csv(io.StringIO(rep.stdout)).problem) == {"bars:make"}
    assert _bench(["plot", "--out", str(tmp_path / "out")], elsewhere).returncode == 0


def test_a_plugin_indicator_that_raises_is_nan_with_one_warning(tmp_path: Path) -> None:
    script = textwrap.dedent(
        f"""
        from benchmark import Experiment, indicators, run_experiment
        from benchmark.cli import main

        def broken(front, reference):
            raise ZeroDivisionError("bad indicator")

        indicators.register("broken", broken, higher_is_better=True, pareto_compliant=False,
                            origin="test plug-in")
        if __name__ == "__main__":
            run_experiment(Experiment(out={str(tmp_path)!r}, problems=["zdt1"],
                                      algorithms=["random"], seeds=2, budget=100))
            raise SystemExit(main(["report", "--out", {str(tmp_path)!r}, "--format", "csv"]))
        """
    )
    (tmp_path / "ind.py").write_text(script)
    out = subprocess.run(
        [sys.executable, "ind.py"],
        cwd=tmp_path,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr
    warnings = [line for line in out.stderr.splitlines() if line.startswith("bench: warning:")]
    assert (
        len(warnings) == 1
        and "indicator 'broken' (test plug-in) raised ZeroDivisionError" in warnings[0]
    )
    table = pd.read_csv(io.StringIO(out.stdout))
    assert table[table.indicator == "broken"].value.isna().all()
    assert table[table.indicator == "hv"].value.notna().all()


def test_plugin_version_and_source_hash_are_in_the_key_labels_and_facts_are_not(
    tmp_path: Path,
) -> None:
    (cell,) = plan(
        Experiment(out=tmp_path, problems=["zdt1"], algorithms=["random"], seeds=1, budget=100)
    )
    base = cell.config

    def with_plugin(**plugin: str) -> RunConfig:
        return dataclasses.replace(
            base, algorithm=dataclasses.replace(base.algorithm, plugin=plugin)
        )

    v1 = with_plugin(distribution="x", version="1.0", source_sha256="a" * 64)
    keys = {
        base.key(),
        v1.key(),
        with_plugin(distribution="x", version="1.1", source_sha256="a" * 64).key(),
        with_plugin(distribution="x", version="1.0", source_sha256="b" * 64).key(),
    }
    assert len(keys) == 4
    renamed = dataclasses.replace(v1, algorithm=dataclasses.replace(v1.algorithm, label="other"))
    assert renamed.key() == v1.key()
    assert base.key() == cell.key and RunConfig.from_json(base.to_json()) == base


def test_a_worker_refuses_to_run_other_code_than_was_planned(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from benchmark.experiments.runner import execute

    monkeypatch.chdir(tmp_path)
    (tmp_path / "planned_algo_7.py").write_text(MODULE.format(marker=""))
    exp = Experiment(
        out=tmp_path, problems=["zdt1"], algorithms=["planned_algo_7:make"], seeds=1, budget=100
    )
    (cell,) = plan(exp)
    plugin = dict(cell.config.algorithm.plugin or {}) | {"source_sha256": "0" * 64}
    other = dataclasses.replace(
        cell.config, algorithm=dataclasses.replace(cell.config.algorithm, plugin=plugin)
    )
    result = execute(cell.key, other)
    assert result.status == "error" and "differs from the code this run was planned with" in (
        result.error or ""
    )
    assert execute(cell.key, cell.config).status == "ok"


def test_a_pop_size_default_that_is_not_an_integer_is_refused() -> None:
    with pytest.raises(
        TypeError,
        match=r"bad pop_size default: pop_size=None is not an integer; it must be an "
        r"integer in \[2, 10000000\]",
    ):
        algorithms.register("t-none-pop", lambda pop_size=None: None)


def test_the_trajbench_info_keys_are_the_register_keywords_and_entry_fields() -> None:
    import inspect

    from benchmark import plugins

    assert plugins.facts("algorithms") == ("description", "constraints", "tags",
                                           "execution_options", "reference")  # fmt: skip
    entry_types = {"algorithms": algorithms.AlgorithmEntry, "problems": problems.ProblemEntry,
                   "indicators": indicators.IndicatorEntry,
                   "suites": problems.SuiteEntry}  # fmt: skip
    registers = {"algorithms": algorithms.register, "problems": problems.register,
                 "indicators": indicators.register, "suites": problems.register_suite}  # fmt: skip
    for kind in plugins.KINDS:
        keywords = [
            p.name
            for p in inspect.signature(registers[kind]).parameters.values()
            if p.kind is p.KEYWORD_ONLY
        ]
        assert plugins.facts(kind) == tuple(k for k in keywords if k not in ("origin", "replace"))
        # what a plug-in declares is a field of its entry, so `bench list -v` shows it
        fields = {f.name for f in dataclasses.fields(entry_types[kind])}
        assert set(plugins.facts(kind)) <= fields


def test_unknown_trajbench_info_keys_name_the_valid_ones(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from benchmark import plugins

    def make_truss(n_var: int = 3) -> None: ...

    make_truss.trajbench_info = {"objective": ("a", "b"), "origin": "mine"}  # type: ignore[attr-defined]
    with pytest.raises(ValueError) as err:
        plugins.declared_facts("problems", make_truss)
    assert str(err.value) == (
        "trajbench_info has unknown key(s) 'objective', 'origin' (did you mean 'objectives'?); "
        "valid keys for problem plug-ins: description, options, objectives, analytic_front, "
        "execution_options, tags"
    )
    make_truss.trajbench_info = ["tags"]  # type: ignore[attr-defined]
    with pytest.raises(TypeError, match=r"trajbench_info must be a mapping .*, not list"):
        plugins.declared_facts("problems", make_truss)

    # a module:callable path goes through the same check as an entry point
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    (tmp_path / "t_info_typo.py").write_text(
        MODULE.format(marker="") + "\nmake.trajbench_info = {'tag': ('x',)}\n"
    )
    with pytest.raises(PluginError, match=r"'tag' \(did you mean 'tags'\?\); valid keys for "
                                          r"algorithm plug-ins: description, constraints"):  # fmt: skip
        plugins.resolve("algorithms", "t_info_typo:make")
    assert "t_info_typo:make" not in algorithms.names()


def test_an_installed_indicator_resolves_by_name(installed: Path, tmp_path: Path) -> None:
    code = (
        "from benchmark import plugins\n"
        "print(plugins.resolve('indicators', 'eps_plus').origin)\n"
        "print(plugins.resolve('problems', 'truss').origin)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, env=_env(installed), capture_output=True,
        text=True, timeout=600,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr[-3000:]
    assert out.stdout.split("\n")[:2] == ["trajbench-example-plugin 0.1.0"] * 2


def test_bench_list_verbose_prints_each_entrys_own_facts(
    capsys: pytest.CaptureFixture[str],
) -> None:
    from benchmark.cli import main

    assert main(["list", "-v"]) == 0
    blocks: dict[str, list[str]] = {}
    printed = capsys.readouterr().out
    # the arms come last, and one of them is named as a problem is ("paper")
    for line in printed[: printed.index("\narms")].splitlines():
        if line.startswith("  ") and not line.startswith("   "):
            blocks[line.split()[0]] = current = []
        elif line.startswith("      "):
            current.append(line.strip())
    assert "constraints: constrained domination in survival and tournaments" in blocks["nsga2"]
    assert "pop_size = 100" in blocks["nsga2"]
    assert blocks["hv"] == ["higher_is_better: True", "pareto_compliant: True", "empty_value: -inf"]
    assert "empty_value: nan" in blocks["gspread"]
    assert {"analytic_front: True", "n_var = 30"} <= set(blocks["zdt1"])
    assert {"tags: graph, robot", "backend = 'auto'  (execution only)"} <= set(blocks["paper"])
