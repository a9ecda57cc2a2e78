"""Suites for any arm (problems.families.own): the measured obstacle side, the generator's
calibrated instances, the suite file's refusals, and ``bench run --suite-file``."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from benchmark.cli import main
from problems.families import own
from problems.families.geometry import ARMS, TIER_BANDS

ROOT = Path(__file__).resolve().parent.parent
CELL = ROOT / "examples" / "cells" / "xarm7_rail.toml"
COMMITTED = ROOT / "examples" / "suites" / "xarm7-v1.json"


@pytest.fixture(scope="module")
def suite_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The xArm7 cell's suite under the committed suite's name, one instance per tier."""
    to = tmp_path_factory.mktemp("suite") / "x.json"
    args = ["suite", "generate", "--arm", str(CELL), "--name", "xarm7-v1", "--to", str(to)]
    assert main([*args, "--per-tier", "1"]) == 0
    return to


@pytest.mark.parametrize("arm", sorted(ARMS))
def test_the_measured_side_is_the_one_set_by_hand_for_the_built_in_arms(arm: str) -> None:
    task = ARMS[arm]
    side = own.measure_side(task.build(), task.settings)
    assert side["side_deg"] == task.side_deg
    chosen, other = ("extent_up_m", "extent_down_m")[:: 1 if task.side_deg > 0 else -1]
    assert side[chosen] < side[other]


def test_every_instance_is_in_its_tiers_band_and_reproduces_the_committed_suite(
    suite_file: Path,
) -> None:
    suite = own.read_suite_file(suite_file)
    assert list(suite.instances) == own.instance_ids("xarm7", 1)
    for ident, row in suite.instances.items():
        lo, hi = TIER_BANDS[ident.split("/")[2]]
        figures = row["figures"]
        assert lo <= figures["free_fraction"] <= hi
        assert figures["straight_d_min"] < 0 and figures["feasible_count"] >= 5
        assert own.OFFSET_BRACKET[0] <= figures["offset"] <= own.OFFSET_BRACKET[1]
    # the stream is seeded by suite name and instance path: index 0 is the committed file's
    committed = own.read_suite_file(COMMITTED)
    for ident, row in suite.instances.items():
        assert committed.instances[ident]["sha256"] == row["sha256"]
    assert suite.document["side"] == committed.document["side"]


def _rewrite(path: Path, edit: object, reseal: bool) -> Path:
    doc = json.loads(path.read_text())
    edit(doc)  # type: ignore[operator]
    if reseal:
        import hashlib

        from problems.families.suite import canonical

        doc.pop("sha256")
        doc["sha256"] = hashlib.sha256(canonical(doc)).hexdigest()
    out = path.with_name(f"edited-{reseal}.json")
    out.write_text(json.dumps(doc))
    return out


def test_an_edited_or_damaged_suite_file_or_a_changed_arm_is_refused(
    suite_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    def figure(doc: dict) -> None:
        doc["instances"][0]["figures"]["free_fraction"] = 0.5

    def scene(doc: dict) -> None:
        doc["instances"][0]["spec"]["settings"]["t_final"] = 3.0

    def arm(doc: dict) -> None:
        doc["arm"]["source"] = "xarm7.urdf sha256:0000"

    with pytest.raises(own.SuiteFileError, match="damaged or edited"):
        own.read_suite_file(_rewrite(suite_file, figure, reseal=False))
    with pytest.raises(own.SuiteFileError, match="instance xarm7/sphere/easy/0 has spec"):
        own.read_suite_file(_rewrite(suite_file, scene, reseal=True))
    changed = own.read_suite_file(_rewrite(suite_file, arm, reseal=True))
    with pytest.raises(own.SuiteFileError, match="its arm changed"):
        changed.robot()
    capsys.readouterr()
    assert main(["suite", "show", str(_rewrite(suite_file, figure, reseal=False))]) == 2
    assert "damaged or edited" in capsys.readouterr().err


def test_bench_run_suite_file_runs_every_instance_keyed_by_its_hash(
    suite_file: Path, tmp_path: Path
) -> None:
    from benchmark.api import open_results

    name = str(suite_file)
    args = ["run", "--suite-file", name, "--algo", "random", "--budget", "100", "--seeds", "1"]
    assert main([*args, "--out", str(tmp_path), "--name", "s", "--quiet"]) == 0
    results = open_results(tmp_path, "s")
    suite = own.read_suite_file(suite_file)
    assert len(results.runs) == len(suite.instances)
    for run in results.runs:
        resolved = run.config.problem.resolved
        ident = resolved["instance"]
        assert resolved["instance_sha256"] == suite.instances[ident]["sha256"]
        assert resolved["robot_source"] == suite.arm.source


def test_an_experiment_file_names_a_suite_file(suite_file: Path, tmp_path: Path) -> None:
    from benchmark.experiments.config import ConfigError, load_toml

    toml = tmp_path / "e.toml"
    toml.write_text(f'suite_file = "{suite_file}"\nalgorithms = ["random"]\n')
    assert load_toml(toml)["suites"] == [str(suite_file)]
    toml.write_text(f'suite_file = "{suite_file}"\nsuite = "zdt"\n')
    with pytest.raises(ConfigError, match="not several"):
        load_toml(toml)


def test_bad_generate_input_is_refused_in_one_line_and_nothing_is_written(
    suite_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    to = tmp_path / "new.json"
    for args, says in (
        (["--arm", "xarm7", "--to", str(to)], "has no nominal task"),
        (["--arm", str(CELL), "--to", str(suite_file)], "is never overwritten"),
        (["--arm", str(CELL), "--to", str(tmp_path / "new.txt")], "ends in .json"),
        (["--arm", str(CELL), "--to", str(to), "--per-tier", "21"], "from 1 to 20"),
    ):
        capsys.readouterr()
        assert main(["suite", "generate", "--name", "n", *args]) == 2
        assert says in capsys.readouterr().err
    assert not to.exists()


def test_bench_perf_measures_a_suite_files_arm_beside_paper(
    suite_file: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    capsys.readouterr()
    args = ["perf", "--problem", "paper", "--suite", str(suite_file), "--pop", "20"]
    assert main([*args, "--repeats", "1"]) == 0
    rows = [line for line in capsys.readouterr().out.splitlines() if line.startswith("| ")]
    assert [row.split(" | ")[0][2:] for row in rows[1:]] == [
        "paper", "xarm7/sphere/easy/0", "xarm7/cluster/easy/0", "xarm7/bar/easy/0",
        "xarm7/gap/easy/0",
    ]  # fmt: skip


def test_a_cell_files_urdf_is_recorded_relative_to_the_suite_file(tmp_path: Path) -> None:
    from problems.families.suite import canonical
    from problems.robot.arms import example_robot_data_file

    urdf = example_robot_data_file("robots/xarm_description/urdf/xarm7.urdf")
    cell = tmp_path / "cells" / "mine.toml"
    cell.parent.mkdir()
    text = CELL.read_text().replace('name = "xarm7"', f'urdf = "{urdf}"\ntip = "link_eef"')
    cell.write_text(text)
    to = tmp_path / "suites" / "deep" / "s.json"
    to.parent.mkdir(parents=True)
    source, robot, _ = own.arm_for(str(cell), to)
    assert not Path(source.table["urdf"]).is_absolute()
    assert (to.parent / source.table["urdf"]).resolve() == urdf.resolve()
    rebuilt = own._robot(to.resolve(), canonical(source.as_data()))
    assert rebuilt.source == robot.source and rebuilt.n_joints == 7
