"""`bench trajectory`: a chosen solution's joint trajectory as CSV, ROS JointTrajectory JSON and
an animation. Checked against Pinocchio (the exported joint angles put the tool where the
rollout put it), against the limits the problem enforces, and for the resampling's contract."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from benchmark.cli import main
from problems.planning import export
from tests.pin_oracle import pinocchio_model


@pytest.fixture(scope="module")
def experiments(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("trajectory")
    for name, problem in (("paper", "paper"), ("panda", "panda")):
        args = ["run", "--problem", problem, "--algo", "nsga2,random", "--seeds", "2"]
        assert main([*args, "--budget", "1000", "--out", str(out), "--name", name]) == 0
    return out


def _read(folder: Path) -> tuple[list[str], np.ndarray, dict, dict]:
    with (folder / "trajectory.csv").open() as f:
        rows = list(csv.reader(f))
    data = np.array(rows[1:], dtype=float)
    message = json.loads((folder / "trajectory.json").read_text())
    solution = json.loads((folder / "solution.json").read_text())
    return rows[0], data, message, solution


def _problem_of(out: Path, name: str, solution: dict):
    from benchmark.api import open_results
    from benchmark.figures.robot import problem_of

    results = open_results(out, name)
    (run,) = [r for r in results.runs if r.key == solution["run"]]
    return problem_of(run)


@pytest.mark.parametrize("name", ["paper", "panda"])
def test_the_exported_trajectory_is_the_rollout_and_respects_the_limits(
    experiments: Path, name: str, capsys: pytest.CaptureFixture[str]
) -> None:
    to = experiments / f"{name}-files"
    assert main(["trajectory", "--out", str(experiments), "--name", name, "--to", str(to)]) == 0
    printed = capsys.readouterr().out
    assert "knee solution (feasible)" in printed and str(to / "animation.gif") in printed
    header, data, message, solution = _read(to)
    problem = _problem_of(experiments, name, solution)
    robot, n = problem.robot, problem.robot.n_joints
    assert header == export.columns(n) and header[:2] == ["t", "q1"] and header[-1] == "d_min"
    assert data.shape == (problem.settings.n_steps + 1, 2 + 4 * n)
    q, qd, tau, d_min = (
        data[:, 1 : 1 + n],
        data[:, 1 + n : 1 + 2 * n],
        data[:, 1 + 3 * n : -1],
        data[:, -1],
    )

    # Pinocchio, built independently from the same arm, puts the tool where the rollout did
    sim = problem.simulate(np.array(solution["x"]))
    np.testing.assert_array_equal(q, sim.q)
    model, tool = pinocchio_model(robot)
    pdata = model.createData()
    for k in range(0, len(q), 20):
        pin.framesForwardKinematics(model, pdata, q[k])
        err = np.linalg.norm(pdata.oMf[tool].translation - sim.ee_position[k])
        assert err <= 1e-9 * max(1.0, np.linalg.norm(sim.ee_position[k]))

    # a feasible solution's exported samples meet every limit the problem enforces
    assert solution["feasible"] and np.all(np.array(solution["G"]) <= 0)
    lo = np.array([j.q_min for j in robot.joints])
    hi = np.array([j.q_max for j in robot.joints])
    assert np.all(q >= lo - 1e-12) and np.all(q <= hi + 1e-12)
    assert np.all(d_min >= 0)
    if robot.has_actuator_limits:
        assert np.all(np.abs(qd) <= np.array([j.velocity_max for j in robot.joints]) + 1e-12)
        assert np.all(np.abs(tau) <= np.array([j.effort_max for j in robot.joints]) + 1e-12)

    # the JSON is the same samples in JointTrajectory's layout
    assert message["joint_names"] == [j.name for j in robot.joints]
    points = message["points"]
    assert len(points) == len(data)
    assert set(points[1]) == {
        "positions",
        "velocities",
        "accelerations",
        "effort",
        "time_from_start",
    }
    np.testing.assert_array_equal([p["positions"] for p in points], q)
    stamps = [p["time_from_start"]["sec"] + p["time_from_start"]["nanosec"] * 1e-9 for p in points]
    np.testing.assert_allclose(stamps, data[:, 0], atol=1e-9)

    from PIL import Image

    with Image.open(to / "animation.gif") as gif:
        assert gif.n_frames == 60


def test_resampling_keeps_the_rollout_on_its_own_samples(experiments: Path) -> None:
    to = experiments / "rate"
    args = ["trajectory", "--out", str(experiments), "--name", "paper", "--to", str(to)]
    assert main([*args, "--rate", "30", "--pick", "min-f2", "--animation", "none"]) == 0
    assert not (to / "animation.gif").exists()
    _, data, _, solution = _read(to)
    assert solution["pick"] == "min-f2" and solution["rate_hz"] == 30
    sim = _problem_of(experiments, "paper", solution).simulate(np.array(solution["x"]))
    t_final = sim.t[-1]
    expected = export.sample_times(t_final, 30.0)
    np.testing.assert_allclose(data[:, 0], expected)
    assert expected[-1] == t_final and np.allclose(np.diff(expected[:-1]), 1 / 30)
    # where a resampled time falls on the rollout's grid, every column is the rollout's value
    on_grid = [(i, k) for i, t in enumerate(expected) for k in np.flatnonzero(np.isclose(sim.t, t))]
    assert len(on_grid) > 10
    n = sim.q.shape[1]
    for i, k in on_grid:
        np.testing.assert_allclose(data[i, 1 : 1 + n], sim.q[k], rtol=0, atol=1e-12)
        np.testing.assert_allclose(data[i, 1 + n : 1 + 2 * n], sim.qd[k], rtol=0, atol=1e-12)
        assert data[i, -1] == pytest.approx(sim.clearance[k], abs=1e-12)


def test_sample_times_end_at_t_final() -> None:
    np.testing.assert_allclose(export.sample_times(1.0, 4), [0, 0.25, 0.5, 0.75, 1.0])
    np.testing.assert_allclose(export.sample_times(1.0, 3.0), [0, 1 / 3, 2 / 3, 1.0])
    np.testing.assert_allclose(export.sample_times(0.5, 3.0), [0, 1 / 3, 0.5])
    with pytest.raises(ValueError, match="positive number of samples per second"):
        export.sample_times(1.0, 0)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (
            ["--pick", "middle"],
            "pick='middle'; use one of knee, min-f1, min-f2, min-f3 or a row number",
        ),
        (["--pick", "100000"], "has"),
        (["--rate", "0"], "'0' must be a finite number > 0"),
        (["--algo", "moead"], "choose an algorithm: one of nsga2, random"),
        (["--frames", "1"], "at least 2 frames"),
        (["--name", "nothing-here"], "no finished runs"),
    ],
)
def test_bad_input_is_refused_with_one_line_and_nothing_written(
    experiments: Path, argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    to = experiments / "refused"
    args = ["trajectory", "--out", str(experiments), "--name", "paper", "--to", str(to)]
    try:
        code = main([*args, *argv])
    except SystemExit as exc:  # argparse's own refusals
        code = exc.code
    assert code == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1
    assert not to.exists()


def test_a_problem_without_a_trajectory_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    args = ["--problem", "zdt1", "--algo", "random", "--seeds", "1", "--budget", "200"]
    assert main(["run", *args, "--out", str(tmp_path), "--name", "z"]) == 0
    assert main(["trajectory", "--out", str(tmp_path), "--name", "z"]) == 2
    assert "not a trajectory problem" in capsys.readouterr().err
