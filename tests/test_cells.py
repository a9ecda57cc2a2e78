"""Cell files (problems.cells): an arm, a task and obstacles in TOML, run as a problem by name,
with their canonical content in the run keys and one-line refusals of bad files."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from benchmark.cli import main
from problems.cells import CellError, read_cell

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "cells" / "xarm7_rail.toml"


@pytest.fixture(scope="module")
def ran(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The example cell, run as the issue asks (nsga2, 2 seeds, 2000 evaluations)."""
    out = tmp_path_factory.mktemp("cells")
    shutil.copy(EXAMPLE, out / "cell.toml")
    args = ["run", "--problem", str(out / "cell.toml"), "--algo", "nsga2", "--seeds", "2"]
    assert main([*args, "--budget", "2000", "--out", str(out), "--name", "c", "--quiet"]) == 0
    return out


def test_a_cell_file_runs_finds_feasible_solutions_and_writes_its_trajectory(
    ran: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from benchmark.api import open_results

    results = open_results(ran, "c")
    assert len(results.runs) == 2 and all(len(r.front) for r in results.runs)
    capsys.readouterr()
    assert main(["trajectory", "--out", str(ran), "--name", "c", "--frames", "4"]) == 0
    printed = capsys.readouterr().out
    assert "(feasible)" in printed
    folder = Path(printed.splitlines()[1]).parent
    assert {p.name for p in folder.iterdir()} >= {
        "trajectory.csv", "trajectory.json", "solution.json", "animation.gif"
    }  # fmt: skip
    assert json.loads((folder / "solution.json").read_text())["feasible"] is True


def test_the_run_key_follows_the_content_not_the_layout(ran: Path) -> None:
    from benchmark import plugins
    from benchmark.api import open_results
    from benchmark.experiments.cells import plan
    from benchmark.experiments.config import Experiment

    def key(path: Path) -> str:
        exp = Experiment(
            name="k", out=ran, problems=[str(path)], algorithms=["nsga2"], seed_list=[0],
            budget=2000,
        )  # fmt: skip
        return plan(exp)[0].key

    cell = ran / "cell.toml"
    stored = {r.key for r in open_results(ran, "c").runs}
    assert key(cell) in stored  # the same key in this process as in bench run's
    cell.write_text("# a comment and a blank line change nothing\n\n" + cell.read_text())
    assert key(cell) in stored
    cell.write_text(cell.read_text().replace("radius = 0.04", "radius = 0.05"))
    assert key(cell) not in stored  # an edited obstacle is another problem
    assert plugins.provenance("problems", str(cell))["cell_file"] == str(cell)


def test_the_goal_may_be_joint_angles_and_the_limits_chosen(tmp_path: Path) -> None:
    text = EXAMPLE.read_text()
    text = text.replace("goal_position = [0.35, 0.35, 0.30]\ngoal_rpy_deg = [180, 0, 0]",
                        "goal_q_deg = [40, -10, 0, 50, 0, 60, 40]")  # fmt: skip
    text = text.replace('limits = ["speed", "torque"]', "limits = []")
    path = tmp_path / "q.toml"
    path.write_text(text)
    cell = read_cell(path)
    from problems.robot import registry
    from problems.robot.kinematics import kinematics_function

    _, pos, _ = kinematics_function(registry.arm("xarm7"))(np.deg2rad([40, -10, 0, 50, 0, 60, 40]))
    np.testing.assert_allclose(cell.settings.goal_position, np.array(pos)[:, -1], atol=1e-12)
    assert not cell.robot.has_actuator_limits
    assert cell.settings.kp == pytest.approx(3.0 * 40 / 2.0)  # the paper's gain, scaled


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (("[task]", "[task]\nspeed = 3"), "[task] has no key 'speed'; allowed: start_q_deg"),
        (('kind = "sphere"', 'kind = "box"'), "box obstacles are not supported yet"),
        (("radius = 0.04", "radius = -1"), "radius = -1; give a radius in m, > 0"),
        (("t_final = 2.0", "t_final = 0"), "t_final = 0; give the motion time in s, > 0"),
        (('name = "xarm7"', 'name = "ur6"'), "unknown arm 'ur6'"),
        (
            ("start_q_deg = [0, -30, 0, 60, 0, 90, 0]", "start_q_deg = [0, 0]"),
            "give 7 finite numbers",
        ),
    ],
)
def test_a_bad_cell_file_is_refused_in_one_line_and_nothing_is_written(
    tmp_path: Path, edit: tuple[str, str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(EXAMPLE.read_text().replace(*edit, 1))
    with pytest.raises(CellError, match=None):
        read_cell(path)
    args = ["run", "--problem", str(path), "--algo", "random", "--seeds", "1", "--budget", "100"]
    assert main([*args, "--out", str(tmp_path), "--name", "bad"]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "bad").exists()


def test_bench_scenes_draws_a_cell_files_scene(
    ran: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cell = str(ran / "cell.toml")
    assert main(["scenes", "--problem", cell, "--out", str(tmp_path)]) == 0
    written = sorted(p.suffix for p in tmp_path.glob("scene_*"))
    assert written == [".pdf", ".png"]
    capsys.readouterr()
    assert main(["scenes", "--problem", "zdt1", "--out", str(tmp_path)]) == 2
    assert "'zdt1' is not a robot problem" in capsys.readouterr().err
