"""Fixed reference sets (docs/references.md): the package's collection, the order fixed →
analytic → experiment union, refusal of damaged files and of other identities, and the
property they exist for — adding an algorithm leaves every other algorithm's numbers
unchanged."""

from __future__ import annotations

import dataclasses
import gzip
import json
import os
import platform
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import problems
from benchmark.analysis import last_bits, references
from benchmark.analysis.reference_build import analytic_members, union_entries
from benchmark.analysis.report import reference_set, summarise, tidy_table
from benchmark.cli import main
from benchmark.experiments.campaign import run_campaign
from benchmark.experiments.config import build_experiment
from benchmark.reporting import write_report_files as write_report
from benchmark.results import Results

#: a cheap problem without an analytic front (every point feasible): its reference is the
#: experiment union unless a fixed one exists
UNION_PROBLEM = "c3dtlz1"


def _run(out: Path, name: str, algorithms: list[str], problem: str = UNION_PROBLEM) -> Path:
    exp = build_experiment(
        name=name, out=str(out), problems=[problem], algorithms=algorithms, seeds=2,
        budget=200, pop=20,
    )  # fmt: skip
    run_campaign(exp)
    return out / name


@pytest.fixture(scope="module")
def store(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A reference campaign ("ref": NSGA-II on c3dtlz1) and an experiment ("e": random search
    on it), run once; each test copies what it writes into."""
    out = tmp_path_factory.mktemp("refs")
    _run(out, "ref", ["nsga2"])
    _run(out, "e", ["random"])
    return out


@pytest.fixture
def collection(store: Path, tmp_path: Path) -> Path:
    """A collection "test-v1" built by `bench reference build` from the reference campaign."""
    path = tmp_path / "test-v1.json"
    args = ["reference", "build", "--from", str(store / "ref"), "--collection", "test-v1"]
    assert main([*args, "--out", str(path)]) == 0
    return path


def _values(tidy: pd.DataFrame, algorithm: str) -> pd.DataFrame:
    rows = tidy[tidy.algorithm == algorithm]
    return rows.drop(columns="algorithm").reset_index(drop=True)


# --- the package's analytic collection --------------------------------------------------------


def test_the_analytic_collection_is_every_suite_front_up_to_the_last_bits() -> None:
    coll = references.load_package("analytic-v1")
    members = analytic_members()
    assert len(members) == len(coll.entries) >= 30
    identical = 0
    for _, cfg in members:
        entry = coll.entries[references.identity_key(cfg)]
        front = problems.get_problem(cfg.name, **cfg.options).pareto_front()
        found = last_bits.compare(entry.points, front)  # in pymoo's order, shape and all
        assert found.same, f"{cfg.name}: {found.describe()}"
        assert entry.kind == "analytic"
        if found.state == "identical":
            identical += 1
            assert entry.sha256 == references.points_sha256(front)
    # NumPy's dispatch touches only fronts drawn through sin/cos/power (WFG1 on AVX2)
    assert identical >= len(members) - 2
    assert references.check_collection(coll) == []


def test_last_bits_tells_another_cpu_from_another_front() -> None:
    rng = np.random.default_rng(3)
    front = rng.uniform(0.0, 6.0, (200, 3))
    front[0, 0] = 0.0
    assert last_bits.compare(front, front.copy()).state == "identical"
    near = front.copy()
    near[5, 1] = np.nextafter(np.nextafter(near[5, 1], 9.0), 9.0)  # two ulp up
    near[0, 0] = np.spacing(front[:, 0].max())  # zero becomes one ulp of the column's scale
    found = last_bits.compare(front, near)
    assert (found.state, found.n_differing, found.same) == ("last bits", 2, True)
    assert 1.0 <= found.max_ulps <= 2.0 and "2 of 600 values" in found.describe()
    for changed in (
        front + 1e-9,  # a changed formula: far beyond the last bits
        front[::-1],  # the same points in another order
        front[:-1],  # a point fewer
        np.where(np.arange(200)[:, None] == 7, np.nan, front),  # a value lost
    ):
        assert not last_bits.compare(front, changed).same
    far = front.copy()
    far[9, 2] += 10 * np.spacing(front[:, 2].max())
    assert last_bits.compare(front, far).state == "different"


#: NumPy's dispatch levels of an x86-64 CPU, named as NPY_DISABLE_CPU_FEATURES takes them:
#: the default (AVX-512 where the CPU has it), AVX2 and SSE4.2
DISPATCH_LEVELS = {"default": "", "avx2": "X86_V4 AVX512_ICL AVX512_SPR",
                   "sse": "X86_V3 X86_V4 AVX512_ICL AVX512_SPR"}  # fmt: skip


@pytest.mark.skipif(platform.machine() != "x86_64", reason="NumPy's x86-64 dispatch levels")
@pytest.mark.parametrize("level", DISPATCH_LEVELS)
def test_reference_check_passes_at_every_numpy_dispatch_level(level: str) -> None:
    env = dict(os.environ, NPY_DISABLE_CPU_FEATURES=DISPATCH_LEVELS[level])
    out = subprocess.run(
        [sys.executable, "-m", "benchmark.cli", "reference", "check", "--collection",
         "analytic-v1"], capture_output=True, text=True, env=env, timeout=300,
    )  # fmt: skip
    assert out.returncode == 0, out.stdout + out.stderr
    assert "analytic-v1: 32 reference sets, ok" in out.stdout
    assert "FAIL" not in out.stdout
    for note in [line for line in out.stdout.splitlines() if line.startswith("note ")]:
        assert "differs in the last bits" in note and "stay the reference" in note


def test_analytic_problems_keep_their_numbers_bit_identical(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    runs = Results(_run(tmp_path, "z", ["random"], problem="zdt1")).runs
    fixed, refs = tidy_table(runs)
    assert refs["zdt1"].kind == "fixed" and refs["zdt1"].source == "analytic-v1"
    monkeypatch.setattr(references, "PACKAGE_FILES", {})  # no collection: today's analytic path
    analytic, before = tidy_table(runs)
    assert before["zdt1"].kind == "analytic"
    np.testing.assert_array_equal(fixed.value.to_numpy(), analytic.value.to_numpy())
    assert fixed.drop(columns="value").equals(analytic.drop(columns="value"))
    assert refs["zdt1"].hv == before["zdt1"].hv and refs["zdt1"].sha256 == before["zdt1"].sha256


# --- the property: numbers do not depend on who else is in the experiment ---------------------


def test_adding_an_algorithm_leaves_the_others_unchanged_with_a_fixed_reference(
    store: Path, collection: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = Path(shutil.copytree(store, tmp_path / "out"))
    monkeypatch.setenv(references.ENV_VAR, str(collection))
    before = Results(out / "e")
    assert before.reference_sets()[UNION_PROBLEM].name == "fixed: test-v1"
    union_before, _ = tidy_table(before.runs, reference="union")
    _run(out, "e", ["random", "moead"])  # the same experiment with one more algorithm
    after = Results(out / "e")
    assert {r.config.algorithm.name for r in after.runs} == {"random", "moead"}
    pd.testing.assert_frame_equal(_values(before.tidy(), "random"), _values(after.tidy(), "random"))
    s0, s1 = before.summary(), after.summary()
    rows = [s[(s.algorithm == "random")].drop(columns=["best", "p_holm", "test", "a12", "friedman_rank"])
            for s in (s0, s1)]  # fmt: skip
    pd.testing.assert_frame_equal(rows[0].reset_index(drop=True), rows[1].reset_index(drop=True))
    # the control: against the experiment union, the same runs' numbers move
    union_after, _ = tidy_table(after.runs, reference="union")
    assert not _values(union_before, "random").equals(_values(union_after, "random"))


def test_a_reference_for_another_problem_identity_is_not_applied(
    store: Path, collection: Path, tmp_path: Path
) -> None:
    runs = Results(store / "e").runs
    cfg = runs[0].config.problem
    assert references.find(cfg, [collection]) is not None
    other = dataclasses.replace(cfg, resolved={**cfg.resolved, "n_var": 13})
    assert references.find(other, [collection]) is None
    # a run of that other configuration is normalised by its own experiment's union
    wide = build_experiment(
        {"problems": [{"name": UNION_PROBLEM, "options": {"n_var": 13}}]},
        name="w", out=str(tmp_path), algorithms=["random"], seeds=1, budget=100, pop=20,
    )  # fmt: skip
    run_campaign(wide)
    wide_runs = Results(tmp_path / "w").runs
    assert wide_runs[0].config.problem.resolved["n_var"] == 13
    (ref,) = tidy_table(wide_runs, references=[collection])[1].values()
    assert ref.kind == "union" and ref.name == "experiment union"


# --- the union on request, and what the report records --------------------------------------


def test_the_union_is_available_and_named(store: Path, collection: Path, tmp_path: Path) -> None:
    runs = Results(store / "e").runs
    tidy, refs = tidy_table(runs, reference="union", references=[collection])
    ref = refs[UNION_PROBLEM]
    assert (ref.kind, ref.source, ref.name) == ("union", "experiment union", "experiment union")
    assert set(summarise(tidy).reference) == {"experiment union"}
    tidy, refs = tidy_table(runs, references=[collection])
    assert set(summarise(tidy).reference) == {"fixed: test-v1"}
    assert set(summarise(tidy, refs=refs).reference) == {"fixed: test-v1"}
    with pytest.raises(ValueError, match=r"reference='best'.*'auto'.*'union'"):
        reference_set(UNION_PROBLEM, runs, reference="best")
    write_report(tmp_path, tidy, summarise(tidy), refs)
    meta = json.loads((tmp_path / "report" / "reference.json").read_text())[UNION_PROBLEM]
    assert meta["reference"] == "fixed: test-v1" and meta["kind"] == "fixed"
    assert (
        meta["source"] == "test-v1" and meta["sha256"] == refs[UNION_PROBLEM].sha256 != ref.sha256
    )
    entry = references.load_file(collection).entries[
        references.identity_key(runs[0].config.problem)
    ]
    assert meta["hv"] == entry.hv and meta["sha256"] == entry.sha256
    assert pd.read_csv(tmp_path / "report" / "summary.csv").reference.unique().tolist() == [
        "fixed: test-v1"
    ]


def test_a_built_collection_records_its_campaign(store: Path, collection: Path) -> None:
    coll = references.load_file(collection)
    made = coll.made
    assert list(made["algorithms"]) == ["nsga2"] and made["budgets"] == [200]
    assert made["seed_indices"] == [0, 1] and made["runs"] == 2 and len(made["keys"]) == 2
    # the file travels: the experiment by name, the code by commit, no path of this machine
    assert made["experiments"] == ["ref"] and isinstance(made["commits"], list)
    assert made["without_algorithms"] == [] and made["time_budgets"] == []
    assert str(store) not in collection.read_text() and str(Path.home()) not in json.dumps(made)
    (entry,) = coll.entries.values()
    union = references.nondominated_union(r.objectives() for r in Results(store / "ref").runs)
    np.testing.assert_array_equal(entry.points, union)
    assert entry.kind == "union" and references.check_collection(coll) == []


def test_a_collection_joins_experiments_and_can_leave_an_algorithm_out(
    store: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The union of two experiments is the union of all their runs; --without-algo drops one
    algorithm's runs (the leave-one-out sensitivity) and both facts are in the record."""
    both, loo = tmp_path / "both.json", tmp_path / "loo.json"
    src = ["--from", str(store / "ref"), "--from", str(store / "e")]
    assert main(["reference", "build", *src, "--collection", "b", "--out", str(both)]) == 0
    args = ["reference", "build", *src, "--without-algo", "nsga2", "--collection", "l"]
    assert main([*args, "--out", str(loo)]) == 0
    runs = {name: Results(store / name).runs for name in ("ref", "e")}
    (entry,) = references.load_file(both).entries.values()
    union = references.nondominated_union(r.objectives() for r in runs["ref"] + runs["e"])
    np.testing.assert_array_equal(entry.points, union)
    made = references.load_file(loo).made
    assert made["experiments"] == ["ref", "e"] and made["without_algorithms"] == ["nsga2"]
    assert list(made["algorithms"]) == ["random"] and made["runs"] == len(runs["e"])
    assert "--without-algo nsga2" in made["command"] and str(store) not in made["command"]
    (entry,) = references.load_file(loo).entries.values()
    np.testing.assert_array_equal(
        entry.points, references.nondominated_union(r.objectives() for r in runs["e"])
    )
    capsys.readouterr()
    assert main([*args[:-2], "--without-algo", "nsgaII", "--collection", "x",
                 "--out", str(loo)]) == 2  # fmt: skip
    assert "--without-algo nsgaII: no selected run is by it" in capsys.readouterr().err


def test_a_robot_collection_is_built_and_applied_only_to_its_numerics(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The robot path on a tiny store (the problem of tests/test_report.py, whose evaluator
    is compiled there too): `bench reference build` → the report normalises by it."""
    exp = build_experiment(
        {"problems": [{"name": "paper", "options": {"n_steps": 120}}]},
        name="r", out=str(tmp_path), algorithms=["random"], seeds=2, budget=120, pop=40,
    )  # fmt: skip
    run_campaign(exp)
    path = tmp_path / "robot-test.json"
    args = ["reference", "build", "--from", str(tmp_path / "r"), "--problem", "paper"]
    assert main([*args, "--collection", "robot-test", "--out", str(path)]) == 0
    runs = Results(tmp_path / "r").runs
    assert capsys.readouterr().out.startswith(runs[0].config.problem.label)
    (ref,) = tidy_table(runs, references=[path])[1].values()
    (entry,) = references.load_file(path).entries.values()
    assert ref.name == "fixed: robot-test" and ref.hv == entry.hv > 0
    assert (
        entry.kind == "union"
        and entry.points.shape[1] == 3
        and entry.problem == runs[0].config.problem.label
    )
    cfg = runs[0].config.problem
    later = dataclasses.replace(
        cfg, resolved={**cfg.resolved, "numerics": cfg.resolved["numerics"] + 1}
    )
    assert references.find(cfg, [path]) is not None and references.find(later, [path]) is None
    assert main(["reference", "build", "--from", str(tmp_path / "r"), "--problem", "zdt1",
                 "--collection", "x", "--out", str(path)]) == 2  # fmt: skip
    assert "no run of it" in capsys.readouterr().err


def test_a_problem_without_a_feasible_point_is_left_out_and_recorded(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    exp = build_experiment(
        name="f", out=str(tmp_path), problems=[UNION_PROBLEM, "mw5"], algorithms=["random"],
        seeds=1, budget=100, pop=20,
    )  # fmt: skip
    run_campaign(exp)
    runs = Results(tmp_path / "f").runs
    assert {len(r.front) > 0 for r in runs} == {True, False}  # mw5: nothing feasible so soon
    entries, left_out = union_entries(runs)
    assert [e["problem"] for e in entries] == [UNION_PROBLEM] and left_out == ["mw5"]
    path = tmp_path / "f.json"
    args = ["reference", "build", "--from", str(tmp_path / "f"), "--collection", "f"]
    assert main([*args, "--out", str(path)]) == 0
    assert "1 problem(s) left out" in capsys.readouterr().err
    assert references.load_file(path).made["left_out_without_a_feasible_point"] == ["mw5"]


# --- damaged files -----------------------------------------------------------------------------


def _damage(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))


def test_a_damaged_file_is_refused_in_one_line(
    store: Path, collection: Path, capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    entry = json.loads(collection.read_text())["entries"][0]
    first = entry["points"]["f0"][0]
    _damage(collection, f'"f0": [{first!r}', f'"f0": [{first + 1e-9!r}')
    with pytest.raises(references.ReferenceFileError, match=r"points of .* do not match"):
        references.load_file(collection)
    out = Path(shutil.copytree(store, tmp_path / "out"))
    args = ["report", "--out", str(out), "--name", "e"]
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv(references.ENV_VAR, str(collection))
        assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "damaged" in err[0] and str(collection.resolve()) in err[0]
    assert main(["reference", "check", "--file", str(collection)]) == 1
    assert "FAIL" in capsys.readouterr().out


def test_an_edited_entry_or_a_foreign_file_is_refused(collection: Path, tmp_path: Path) -> None:
    hv = json.loads(collection.read_text())["entries"][0]["hv"]
    _damage(collection, f'"hv": {hv!r}', f'"hv": {hv + 0.1!r}')
    with pytest.raises(references.ReferenceFileError, match="entries_sha256"):
        references.load_file(collection)
    foreign = tmp_path / "other.json"
    foreign.write_text('{"suite": "trajectory-v1"}')
    with pytest.raises(references.ReferenceFileError, match="not a trajbench reference"):
        references.load_file(foreign)


def test_a_package_file_must_have_its_pinned_sha256() -> None:
    name, pinned = references.PACKAGE_FILES["analytic-v1"]
    text = references.package_path("analytic-v1").read_bytes()
    assert references.parse(text, name, pinned).name == "analytic-v1"
    middle = len(text) // 2  # one changed byte of the (compressed) file
    edited = text[:middle] + bytes([text[middle] ^ 1]) + text[middle + 1 :]
    with pytest.raises(references.ReferenceFileError, match="pinned"):
        references.parse(edited, name, pinned)
    # the same content, uncompressed, is the same collection; only its pinned hash differs
    plain = gzip.decompress(text)
    a, b = references.parse(plain, name).entries, references.parse(text, name).entries
    assert a.keys() == b.keys() and all(a[k].sha256 == b[k].sha256 for k in a)


# --- the command -------------------------------------------------------------------------------


def test_show_and_check(collection: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["reference", "show", "--file", str(collection), "--collection", "test-v1"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0].startswith("# test-v1 (version 1, 1 sets")
    assert lines[1].split()[:2] == [UNION_PROBLEM, "union"] and "sha256" in lines[1]
    assert main(["reference", "check", "--collection", "analytic-v1"]) == 0
    assert "analytic-v1: 32 reference sets, ok" in capsys.readouterr().out
    assert main(["reference", "show", "--collection", "nope"]) == 2
    assert "no such collection" in capsys.readouterr().err


def test_bench_report_reference_union_names_the_union(
    store: Path, collection: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = Path(shutil.copytree(store, tmp_path / "out"))
    args = ["report", "--out", str(out), "--name", "e", "--references", str(collection)]
    assert main(args) == 0
    assert set(pd.read_csv(out / "e" / "report" / "summary.csv").reference) == {"fixed: test-v1"}
    assert main([*args, "--reference", "union"]) == 0
    assert "experiment union" in capsys.readouterr().out
    summary = pd.read_csv(out / "e" / "report" / "summary.csv")
    assert set(summary.reference) == {"experiment union"}
    meta = json.loads((out / "e" / "report" / "reference.json").read_text())[UNION_PROBLEM]
    assert (meta["kind"], meta["source"]) == ("union", "experiment union")
    with pytest.raises(SystemExit) as exit_:
        main([*args, "--reference", "best"])
    assert exit_.value.code == 2 and "invalid choice: 'best'" in capsys.readouterr().err


def test_the_package_index_names_every_problem_of_each_collection() -> None:
    """``find`` reads only the collections whose index holds the problem's name: the index
    must be exactly the names in each file."""
    for name in references.PACKAGE_FILES:
        held = {e.identity["name"] for e in references.load_package(name).entries.values()}
        assert held == set(references.PACKAGE_PROBLEMS[name]), name


def test_every_shipped_reference_has_a_hypervolume_of_at_most_one_under_cocos_normalisation() -> (
    None
):
    from benchmark import indicators

    for name in references.PACKAGE_FILES:
        coll = references.load_package(name)
        assert not references.check_collection(coll), name  # recorded hv: its own normalisation
        for e in coll.entries.values():
            hv = references.reference_hv(e.points, e.ideal, e.nadir)
            assert 0.0 < hv <= 1.0, (name, e.problem, hv)
            if e.normalisation == references.LEGACY_NORMALISATION:  # made at 1.1: larger
                assert e.hv > hv
            else:
                assert e.normalisation == indicators.NORMALISATION and e.hv == hv
    # published values at the nadir (1, 1): ZDT1's front 2/3, ZDT2's 1/3 (sampled: a little less)
    analytic = {e.problem: e for e in references.load_package("analytic-v1").entries.values()}
    for problem, exact in (("zdt1", 2 / 3), ("zdt2", 1 / 3)):
        e = analytic[problem]
        assert references.reference_hv(e.points, e.ideal, e.nadir) == pytest.approx(exact, abs=1e-3)
    with pytest.raises(ValueError, match="normalisation='v9' is not known"):
        references.reference_hv(np.ones((1, 2)), np.zeros(2), np.ones(2), "v9")


def test_the_v2_robot_collection_is_made_by_every_family_and_names_no_machine_path() -> None:
    """robot-v2 answers the circularity of robot-v1 (three winners of the study it judged):
    one optimiser or more of every family, five seeds, five times the comparison's budget, and
    a provenance that travels."""
    made = references.load_package("robot-v2").made
    every_family = {"nsga2", "agemoea", "smsemoa", "moead", "mopso-hv", "smpso", "ng-de"}
    assert every_family | {"ipopt-ms", "random"} <= set(made["algorithms"])
    assert len(made["algorithms"]) >= 8 and made["budgets"] == [20_000, 100_000]
    assert made["time_budgets"] == [3.0]  # the comparison's equal-time runs, uncapped
    assert set(range(5)) <= set(made["seed_indices"]) and 20261224 in made["master_seeds"]
    assert made["experiments"][0] == "reference-campaign-v2-robot" and made["commits"]
    text = json.dumps(made)
    assert not any(
        root in text for root in ("/work/", "/home/", "/tmp/", "/root/", str(Path.home()))
    )


def test_complete_only_keeps_the_problems_whose_every_cell_is_stored(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A campaign under way: --complete-only makes the sets of the finished problems only (each
    final), and says how many are finished."""
    import shutil

    from benchmark.store import RunStore

    args = ["run", "--problem", "zdt1,zdt2", "--algo", "random,nsga2", "--seeds", "2"]
    assert (
        main([*args, "--budget", "200", "--pop", "20", "--out", str(tmp_path), "--name", "c"]) == 0
    )
    folder = tmp_path / "c"
    (gone,) = [r for r in Results(folder).runs if r.config.problem.label == "zdt2"][:1]
    shutil.rmtree(RunStore(folder).root / "runs" / gone.key)
    out = tmp_path / "part.json"
    build = ["reference", "build", "--from", str(folder), "--collection", "p", "--out", str(out)]
    assert main([*build, "--complete-only"]) == 0
    assert "1 of 2 problem(s) of c have all 4 cells" in capsys.readouterr().err
    part = references.load_file(out)
    assert [e.problem for e in part.entries.values()] == ["zdt1"]
    assert part.made["runs"] == 4 and "--complete-only" in part.made["command"]
    shutil.rmtree(RunStore(folder).root / "runs" / Results(folder).runs[0].key)
    assert main([*build, "--complete-only"]) == 2
    assert "no problem of c has all its cells yet" in capsys.readouterr().err


def test_with_joins_an_earlier_collections_sets_per_problem(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A campaign made in two sittings: the second build joins the first part's sets (--with),
    so each problem's set is the union of both sittings' runs, as one build of all would be."""
    args = ["--algo", "random,nsga2", "--seeds", "1", "--budget", "200", "--pop", "20"]
    assert main(["run", "--problem", "zdt1", *args, "--out", str(tmp_path), "--name", "s1"]) == 0
    assert (
        main(["run", "--problem", "zdt1,zdt2", *args, "--out", str(tmp_path), "--name", "s2"]) == 0
    )
    part, whole, both = tmp_path / "part.json", tmp_path / "whole.json", tmp_path / "both.json"
    base = ["reference", "build", "--collection", "w"]
    assert main([*base, "--from", str(tmp_path / "s1"), "--out", str(part)]) == 0
    assert (
        main([*base, "--from", str(tmp_path / "s2"), "--with", str(part), "--out", str(whole)]) == 0
    )
    src = ["--from", str(tmp_path / "s1"), "--from", str(tmp_path / "s2")]
    assert main([*base, *src, "--out", str(both)]) == 0
    joined, direct = references.load_file(whole), references.load_file(both)
    assert sorted(e.problem for e in joined.entries.values()) == ["zdt1", "zdt2"]
    for key, entry in direct.entries.items():
        np.testing.assert_array_equal(joined.entries[key].points, entry.points)
    assert (
        joined.made["joined"][0]["file"] == "part.json"
        and "--with part.json" in joined.made["command"]
    )
    capsys.readouterr()
    assert (
        main(
            [
                *base,
                "--from",
                str(tmp_path / "s2"),
                "--with",
                str(tmp_path / "no.json"),
                "--out",
                str(whole),
            ]
        )
        == 2
    )
    assert "no.json" in capsys.readouterr().err
