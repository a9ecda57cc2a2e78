"""`bench run` and the run store: resume after a kill, concurrency, errors, Dask, bad input."""

from __future__ import annotations

import io
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from benchmark.cli import main
from benchmark.experiments import runner
from benchmark.experiments.campaign import run_campaign
from benchmark.experiments.cells import plan
from benchmark.experiments.config import build_experiment, run_seed
from benchmark.store import RunStore

BENCH = [sys.executable, "-m", "benchmark.cli"]


def small(out: Path, name: str = "t", **kw) -> object:
    args = dict(
        problems=["zdt1"],
        algorithms=["mopso", "nsga2", "random"],
        seeds=3,
        budget=600,
        pop=20,
    )
    args.update(kw)
    return build_experiment(name=name, out=str(out), **args)


def fronts(root: Path) -> dict[str, pd.DataFrame]:
    store = RunStore(root)
    return {k: store.load(k).front for k in store.keys()}


def test_keys_follow_the_resolved_configuration(tmp_path: Path) -> None:
    a = plan(small(tmp_path))
    b = plan(small(tmp_path))
    c = plan(small(tmp_path, budget=700))
    assert [x.key for x in a] == [x.key for x in b]
    assert not {x.key for x in a} & {x.key for x in c}
    assert len({x.key for x in a}) == len(a) == 9
    assert a[0].config.run_seed == run_seed(0, 0)


def test_keys_are_pinned_zdt1_since_the_typed_configuration_robot_since_numerics_2(
    tmp_path: Path,
) -> None:
    """Run keys must not change by accident, or existing stores stop matching their campaigns.

    The zdt1 keys are those computed before plug-ins and typed configurations existed (commit
    c23df87). The paper keys changed deliberately with numerics version 2 (issue 8): the robot
    problems' resolved configuration gained the ``numerics`` field, so runs of the old (libm
    sin/cos) evaluator are never mixed with new ones, and ``numerics=1`` gives a third set."""
    experiment = {
        "problems": [{"name": "paper", "options": {"n_steps": 40}}, "zdt1"],
        "algorithms": ["nsga2", {"name": "mopso", "options": {"archive_size": 30}}],
    }
    exp = build_experiment(experiment, name="k", out=str(tmp_path), seeds=2, budget=600, pop=20)
    keys = [c.key for c in plan(exp)]
    assert keys == [
        "ea54e58002f7963e", "06a20014920efa24", "8f95daa9ab69c7ca", "f00fe25a25775f1d",  # paper
        "3c0cd8cb95f31a58", "ed5df9f1e99754d7", "fc282622133eecf0", "157cfd4c26b25112",  # zdt1
    ]  # fmt: skip
    # the paper keys before numerics version 2
    before = {"ef8d4a16fcae9747", "4ac1062a0d4d5f22", "764d3e1c24be03d7", "9da0eb85843dc706"}
    assert not before & set(keys)
    experiment["problems"][0]["options"]["numerics"] = 1
    v1 = build_experiment(experiment, name="k", out=str(tmp_path), seeds=2, budget=600, pop=20)
    v1_keys = [c.key for c in plan(v1)]
    assert v1_keys[4:] == keys[4:]
    assert not set(v1_keys[:4]) & (set(keys) | before)


def test_run_then_skip_and_records_are_complete(tmp_path: Path) -> None:
    exp = small(tmp_path)
    first = run_campaign(exp)
    assert (first.ran, first.errors) == (9, 0)
    second = run_campaign(exp)
    assert (second.ran, second.skipped_done) == (0, 9)
    store = RunStore(exp.directory)
    run = store.load(store.keys()[0])
    rec = run.record
    assert rec["status"] == "ok" and rec["counts"]["evaluations"] == 600
    timings = rec["timings"]
    assert set(timings) == {
        "wall_seconds", "setup_seconds", "evaluation_seconds", "harness_seconds", "algorithm_seconds"
    }  # fmt: skip
    parts = ("setup_seconds", "evaluation_seconds", "harness_seconds", "algorithm_seconds")
    assert sum(timings[k] for k in parts) == pytest.approx(timings["wall_seconds"], abs=1e-6)
    kinds = {
        store.load(k).record["config"]["algorithm"]["name"]: store.load(k).record["details"][
            "implementation"
        ]
        for k in store.keys()
    }
    assert kinds == {"mopso": "trajbench", "nsga2": "native", "random": "native"}
    assert rec["environment"]["packages"]["pymoo"] and rec["environment"]["machine"]["cpus"]
    assert rec["config"]["algorithm"]["resolved"]["pop_size"] == 20
    f = run.objectives()
    assert len(f) == rec["counts"]["front_size"] > 0
    ck = run.checkpoints
    assert ck["n_eval"].max() == 600 and ck["checkpoint"].nunique() > 3


def test_same_seed_index_gives_every_algorithm_the_same_start(tmp_path: Path, monkeypatch) -> None:
    first_batches: dict[str, np.ndarray] = {}
    original = runner.ArchivingProblem._evaluate

    def spy(self, x, out, *a, **k):
        first_batches.setdefault(self._tag, np.array(x))
        return original(self, x, out, *a, **k)

    monkeypatch.setattr(runner.ArchivingProblem, "_evaluate", spy)
    real_init = runner.ArchivingProblem.__init__
    counter = iter(range(100))

    def init(self, *a, **k):
        real_init(self, *a, **k)
        self._tag = next(counter)

    monkeypatch.setattr(runner.ArchivingProblem, "__init__", init)
    exp = small(tmp_path, algorithms=["mopso", "nsga2", "smsemoa", "random", "moead"], seeds=1)
    run_campaign(exp)
    batches = [first_batches[i] for i in sorted(first_batches)]
    n = min(len(b) for b in batches)
    for b in batches[1:]:
        np.testing.assert_array_equal(b[:n], batches[0][:n])


def test_a_failing_run_is_recorded_and_the_campaign_goes_on(tmp_path: Path, monkeypatch) -> None:
    real = runner.minimize

    def flaky(problem, algorithm, *a, **k):
        if type(algorithm).__name__ == "RandomSearch":
            raise RuntimeError("boom in random search")
        return real(problem, algorithm, *a, **k)

    monkeypatch.setattr(runner, "minimize", flaky)
    exp = small(tmp_path)
    summary = run_campaign(exp)
    assert (summary.ran, summary.errors) == (9, 3)
    store = RunStore(exp.directory)
    assert len(store.keys()) == 6
    errors = store.errors()
    assert len(errors) == 3 and all("boom in random search" in e["error"] for e in errors)
    monkeypatch.setattr(runner, "minimize", real)
    again = run_campaign(exp)  # errors are retried, finished runs kept
    assert (again.ran, again.errors, again.skipped_done) == (3, 0, 6)
    assert store.errors() == []


def _bench(args: list[str], cwd: Path) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(Path(__file__).resolve().parent.parent))
    return subprocess.Popen(
        [*BENCH, *args], cwd=cwd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )


def _two_processes(
    args: list[str], cwd: Path
) -> tuple[list[subprocess.Popen], list[str], list[int]]:
    """Run the same `bench` command twice at once; (processes, stdouts, runs each did)."""
    procs = [_bench(args, cwd) for _ in range(2)]
    outs = [p.communicate(timeout=300)[0] for p in procs]
    ran = [int(o.split(" run(s) done")[0].split()[-1]) for o in outs]
    return procs, outs, ran


def test_killed_campaign_resumes_to_the_same_tables(tmp_path: Path) -> None:
    args = [
        "run",
        "--problem",
        "zdt1",
        "--algo",
        "mopso,nsga2",
        "--seeds",
        "6",
        "--budget",
        "3000",
        "--pop",
        "20",
        "--quiet",
    ]
    ref = _bench([*args, "--out", str(tmp_path / "ref")], tmp_path)
    assert ref.wait(timeout=300) == 0
    proc = _bench([*args, "--out", str(tmp_path / "cut")], tmp_path)
    runs = tmp_path / "cut" / "default" / "runs"
    deadline = time.time() + 120

    def finished() -> int:  # records renamed into place, not temporary folders (".tmp-...")
        return sum(1 for p in runs.glob("*/record.json") if not p.parent.name.startswith("."))

    while time.time() < deadline and finished() < 3:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    partial = finished()
    assert 0 < partial < 12
    resumed = _bench([*args, "--out", str(tmp_path / "cut")], tmp_path)
    out, _ = resumed.communicate(timeout=300)
    assert resumed.returncode == 0 and f"{partial} already stored" in out
    a, b = fronts(tmp_path / "ref" / "default"), fronts(tmp_path / "cut" / "default")
    assert a.keys() == b.keys() and len(a) == 12
    for k in a:
        pd.testing.assert_frame_equal(a[k], b[k])


def test_two_processes_on_one_store(tmp_path: Path) -> None:
    args = [
        "run",
        "--problem",
        "zdt1",
        "--algo",
        "mopso,random",
        "--seeds",
        "8",
        "--budget",
        "2000",
        "--pop",
        "20",
        "--quiet",
        "--out",
        str(tmp_path),
    ]
    procs, outs, ran = _two_processes(args, tmp_path)
    assert all(p.returncode == 0 for p in procs), outs
    store = RunStore(tmp_path / "default")
    assert len(store.keys()) == 16
    for k in store.keys():
        run = store.load(k)
        assert run.record["counts"]["evaluations"] == 2000
    assert sum(ran) == 16  # no cell ran twice
    assert not list((tmp_path / "default" / "runs").glob(".tmp-*"))


def test_dask_cluster_gives_the_same_results_as_local_processes(tmp_path: Path) -> None:
    distributed = pytest.importorskip("distributed")
    exp_local = small(tmp_path / "local", seeds=2)
    run_campaign(exp_local, jobs=2)
    exp_dask = small(tmp_path / "dask", seeds=2)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        with distributed.Client(cluster) as client:
            summary = run_campaign(exp_dask, scheduler=client)
    assert summary.ran == 6 and summary.errors == 0
    a, b = fronts(exp_local.directory), fronts(exp_dask.directory)
    assert a.keys() == b.keys()
    for k in a:
        pd.testing.assert_frame_equal(a[k], b[k])


def test_robot_problem_run_records_its_counts(tmp_path: Path) -> None:
    exp = build_experiment(
        {"problems": [{"name": "paper", "options": {"n_steps": 40}}]},
        name="robot", out=str(tmp_path), algorithms=["mopso"], seeds=1, budget=200, pop=50,
    )  # fmt: skip
    run_campaign(exp)
    store = RunStore(exp.directory)
    rec = store.load(store.keys()[0]).record
    assert rec["counts"]["evaluations"] == 200 and "nonfinite" in rec["counts"]
    assert rec["config"]["problem"]["resolved"]["n_steps"] == 40
    assert rec["config"]["problem"]["resolved"]["obstacles"] == [
        {"center": [-0.5, 0.3, 1.25], "radius": 0.2}
    ]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--algo", "nope"], "unknown algorithm 'nope'"),
        (["--problem", "zdt9"], "unknown problem 'zdt9'"),
        (["--seeds", "0"], "seeds=0 is out of range"),
        (["--seeds", "-3"], "seeds=-3 is out of range"),
        (["--budget", "0"], "budget=0 is out of range"),
        (["--seed-list", "1,x"], "seed list '1,x' must be comma-separated integers"),
        (["--pop", "1"], "pop=1 is out of range"),
        (["--preset", "huge"], "preset='huge' is not allowed; it must be one of 'paper'"),
        (["--name", "a/b"], "name='a/b' is not allowed"),
    ],
)
def test_bad_input_exits_2_with_one_line_and_writes_nothing(
    tmp_path: Path, capsys, argv, message
) -> None:
    out = tmp_path / "out"
    assert main(["run", "--out", str(out), *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1, err
    assert not out.exists()


def test_bad_config_files_and_unwritable_output(tmp_path: Path, capsys) -> None:
    cases = {
        "missing": (tmp_path / "none.toml", "does not exist"),
        "syntax": (tmp_path / "bad.toml", "is not valid TOML"),
        "key": (tmp_path / "key.toml", "unknown key(s) budgett"),
        "option": (tmp_path / "opt.toml", "has no option(s) 'colour'"),
    }
    (tmp_path / "bad.toml").write_text("budget = \n")
    (tmp_path / "key.toml").write_text("budgett = 3\n")
    (tmp_path / "opt.toml").write_text('[[algorithms]]\nname = "nsga2"\noptions = { colour = 1 }\n')
    for path, message in cases.values():
        assert main(["run", "--config", str(path), "--out", str(tmp_path / "o")]) == 2
        err = capsys.readouterr().err.strip()
        assert message in err and len(err.splitlines()) == 1, err
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert main(["run", "--out", str(blocker), "--seeds", "1"]) == 2
    assert "cannot be written" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_config_file_and_flags_override(tmp_path: Path) -> None:
    cfg = tmp_path / "exp.toml"
    cfg.write_text(
        'name = "filed"\nbudget = 500\npop = 20\nseeds = 2\n[[problems]]\nname = "zdt2"\n'
        '[[algorithms]]\nname = "mopso"\noptions = { archive_size = 30 }\n'
    )
    assert (
        main(
            [
                "run",
                "--config",
                str(cfg),
                "--out",
                str(tmp_path / "r"),
                "--budget",
                "400",
                "--quiet",
            ]
        )
        == 0
    )
    store = RunStore(tmp_path / "r" / "filed")
    recs = [store.load(k).record for k in store.keys()]
    assert len(recs) == 2 and all(r["config"]["budget"] == 400 for r in recs)
    assert all(r["config"]["algorithm"]["options"]["archive_size"] == 30 for r in recs)
    saved = json.loads((tmp_path / "r" / "filed" / "experiment.json").read_text())
    assert saved["budget"] == 400


def test_two_processes_share_the_work(tmp_path: Path) -> None:
    """Cells are claimed one at a time, so a second process takes cells the first has not
    reached yet rather than waiting for the first to finish everything."""
    args = [
        "run",
        "--problem",
        "zdt1",
        "--algo",
        "nsga2",
        "--seeds",
        "10",
        "--budget",
        "10000",
        "--pop",
        "20",
        "--quiet",
        "--out",
        str(tmp_path),
    ]
    _, outs, ran = _two_processes(args, tmp_path)
    assert sum(ran) == 10 and min(ran) >= 1, outs


def test_progress_line_shows_counts_best_objectives_and_eta(capsys) -> None:
    from benchmark.experiments.cells import Cell
    from benchmark.experiments.progress import Progress
    from benchmark.store import RunResult

    bar = Progress(2, enabled=True)
    cfg = plan(small(Path("unused"), algorithms=["mopso"], seeds=1))[0].config
    bar.update(
        Cell("k", cfg),
        RunResult("k", cfg, "ok", f=np.array([[0.5, 0.2], [0.1, 0.9]]), counts={"front_size": 2}),
    )
    bar.update(Cell("k", cfg), RunResult("k", cfg, "error"))
    bar.close()
    err = capsys.readouterr().err
    assert "[1/2] 0 error(s) | best f of zdt1 so far (0.1, 0.2)" in err
    assert "[2/2] 1 error(s)" in err and "ERROR" in err and "ETA" in err
    quiet = Progress(1, enabled=False)
    quiet.update(Cell("k", cfg), RunResult("k", cfg, "error"))
    assert capsys.readouterr().err == ""


def test_list_valued_options_from_toml_and_execution_options_are_honoured(tmp_path: Path) -> None:
    cfg = tmp_path / "robot.toml"
    cfg.write_text(
        'name = "obs"\nbudget = 100\npop = 50\nseeds = 1\n'
        '[[problems]]\nname = "paper"\n'
        'options = { n_steps = 120, backend = "vm", obstacles = [{ center = [-0.5, 0.3, 1.25], radius = 0.25 }], joint_limits_deg = [-95, 95] }\n'
        '[[algorithms]]\nname = "random"\n'
    )
    assert main(["run", "--config", str(cfg), "--out", str(tmp_path), "--quiet"]) == 0
    store = RunStore(tmp_path / "obs")
    rec = store.load(store.keys()[0]).record
    assert rec["details"]["evaluator_backend"] == "vm"
    assert rec["config"]["problem"]["resolved"]["obstacles"] == [
        {"center": [-0.5, 0.3, 1.25], "radius": 0.25}
    ]
    assert rec["config"]["problem"]["resolved"]["joint_limits_deg"] == [-95.0, 95.0]
    assert "backend" not in rec["config"]["problem"]["resolved"]


def test_spelled_out_defaults_are_the_same_record_and_entry_populations_hold(
    tmp_path: Path,
) -> None:
    plain = plan(small(tmp_path, algorithms=["mopso"], seeds=1))
    explicit = plan(
        build_experiment(
            {"algorithms": [{"name": "mopso", "options": {"c1": 2.05}}], "problems": [{"name": "zdt1", "options": {"n_var": 30}}]},
            name="t", out=str(tmp_path), seeds=1, budget=600, pop=20,
        )
    )  # fmt: skip
    assert [c.key for c in plain] == [c.key for c in explicit]
    assert explicit[0].config.algorithm.label == "mopso"
    paper_scale = plan(
        build_experiment(
            name="p",
            out=str(tmp_path),
            problems=["zdt1"],
            algorithms=["mopso-paper", "nsga2"],
            seeds=1,
            budget=5000,
        )
    )
    sizes = {c.config.algorithm.name: c.config.algorithm.resolved["pop_size"] for c in paper_scale}
    assert sizes == {"mopso-paper": 1000, "nsga2": 100}


def test_mixed_objective_counts_in_one_campaign(tmp_path: Path, capsys) -> None:
    exp = small(tmp_path, problems=["zdt1", "dtlz2"], algorithms=["random"], seeds=2, budget=200)
    summary = run_campaign(exp, progress=True)
    assert (summary.ran, summary.errors) == (4, 0)
    assert "best f of dtlz2 so far (" in capsys.readouterr().err
    assert main(["report", "--out", str(tmp_path), "--name", "t", "--format", "csv"]) == 0
    table = pd.read_csv(io.StringIO(capsys.readouterr().out))
    assert set(table["problem"]) == {"zdt1", "dtlz2"}


def test_report_uses_the_last_configuration_of_the_experiment(tmp_path: Path, capsys) -> None:
    run_campaign(small(tmp_path, algorithms=["random"], seeds=2, budget=400))
    run_campaign(small(tmp_path, algorithms=["random", "nsga2"], seeds=2, budget=600))
    assert len(RunStore(tmp_path / "t").keys()) == 6  # both configurations are kept
    assert main(["report", "--out", str(tmp_path), "--name", "t", "--format", "csv"]) == 0
    table = pd.read_csv(io.StringIO(capsys.readouterr().out))
    assert len(table) == 2 * 2 * 4  # only the 600-evaluation runs
    assert main(["plot", "--out", str(tmp_path), "--name", "t"]) == 0


def test_runs_evaluate_with_blas_single_threaded(tmp_path: Path, monkeypatch) -> None:
    """OpenBLAS threads spin after each call and would take the evaluator's cores."""
    from threadpoolctl import threadpool_info

    seen: list[int] = []
    original = runner.ArchivingProblem._evaluate

    def spy(self, x, out, *a, **k):
        seen.extend(i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas")
        return original(self, x, out, *a, **k)

    monkeypatch.setattr(runner.ArchivingProblem, "_evaluate", spy)
    run_campaign(small(tmp_path, algorithms=["nsga2"], seeds=1, budget=100))
    assert seen and set(seen) == {1}
    assert any(i["num_threads"] > 1 for i in threadpool_info() if i["user_api"] == "blas") or (
        os.cpu_count() == 1
    )  # and the limit is lifted after the run


PREPARE_SECONDS = 1.0
#: the problems ``slow_to_prepare``'s algorithms were prepared for
PREPARED: list[object] = []


def slow_to_prepare(pop_size: int = 20) -> object:
    """A plug-in factory whose algorithm spends PREPARE_SECONDS in ``prepare`` (as a
    Jacobian's compile would) and records the problem it was given."""
    from pymoo.algorithms.moo.nsga2 import NSGA2

    class Prepared(NSGA2):
        def prepare(self, problem: object) -> None:
            PREPARED.append(problem)
            time.sleep(PREPARE_SECONDS)

    return Prepared(pop_size=pop_size)


def test_an_algorithms_prepare_is_set_up_time_not_run_time(tmp_path: Path) -> None:
    """What ``prepare(problem)`` costs (``ipopt-ms`` compiles its Jacobian there) is counted
    in ``setup_seconds``; the run's clock (algorithm time, the batch log) starts after it."""
    exp = build_experiment(
        {"problems": ["zdt1"], "algorithms": ["tests.test_campaign:slow_to_prepare"]},
        name="prep", out=str(tmp_path), seeds=1, budget=200, pop=20,
    )  # fmt: skip
    cell = plan(exp)[0]
    PREPARED.clear()
    result = runner.execute(cell.key, cell.config)
    assert result.status == "ok", result.error
    assert len(PREPARED) == 1 and type(PREPARED[0]).__name__ != "ArchivingProblem"
    assert result.timings["setup_seconds"] >= PREPARE_SECONDS
    assert result.timings["algorithm_seconds"] < PREPARE_SECONDS / 2


def test_labels_of_a_grid_over_two_options_are_distinct_and_name_each_setting(
    tmp_path: Path,
) -> None:
    """A grid over pop_size × another option: every configuration gets its own label, naming
    the option that differs from the default too (a grid once merged max_iter=30 and 100 into
    one label when pop_size was its default)."""
    grid = [
        {"name": "moead", "options": {"pop_size": p, "n_neighbors": k}}
        for p in (20, 100)
        for k in (5, 15)
    ]
    exp = build_experiment(
        {"algorithms": grid}, name="g", out=str(tmp_path), problems=["zdt1"], seeds=1, budget=100
    )
    labels = {c.config.algorithm.label: c.config.algorithm.resolved for c in plan(exp)}
    assert len(labels) == 4
    for label, resolved in labels.items():
        assert f"pop_size={resolved['pop_size']}" in label
        assert ("n_neighbors=5" in label) == (resolved["n_neighbors"] == 5)
