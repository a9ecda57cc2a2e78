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
        (('kind = "sphere"', 'kind = "cone"'), "kind = 'cone'; use one of sphere, capsule, box"),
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


SHELF = EXAMPLE.parent / "xarm7_shelf.toml"


def _box_sdf(
    points: np.ndarray, centre: np.ndarray, axes: np.ndarray, half: np.ndarray
) -> np.ndarray:
    """The box's signed distance at ``points`` (k, 3), written out independently in NumPy."""
    local = np.abs((points - centre) @ axes) - half
    outside = np.linalg.norm(np.maximum(local, 0.0), axis=1)
    return outside + np.minimum(local.max(axis=1), 0.0)


def test_the_link_box_distance_is_a_tight_lower_bound_against_brute_force() -> None:
    import casadi as ca
    from scipy.spatial.transform import Rotation

    from problems.planning.geometry import BOX_ITERATIONS, box_distance, segment_box_distance

    p0, p1, c, h = (ca.SX.sym(n, 3) for n in ("p0", "p1", "c", "h"))
    rot = ca.SX.sym("R", 3, 3)
    bound = ca.Function("b", [p0, p1, c, rot, h], [segment_box_distance(p0, p1, c, rot, h)])
    point = ca.Function("p", [p0, c, rot, h], [box_distance(p0, c, rot, h)])
    rng = np.random.default_rng(7)
    slack = 0.618034**BOX_ITERATIONS
    inside = 0
    for k in range(200):
        a, b = rng.normal(size=3) * 0.4, rng.normal(size=3) * 0.4
        centre, half = rng.normal(size=3) * 0.2, rng.uniform(0.01, 0.3, 3)
        axes = Rotation.random(random_state=k).as_matrix()
        t = np.linspace(0.0, 1.0, 20001)[:, None]
        brute = _box_sdf(a + t * (b - a), centre, axes, half).min()
        ours = float(bound(a, b, centre, axes, half))
        assert ours <= brute + 1e-12  # never more clearance than there is
        assert ours >= brute - (slack + 0.5 / 20000) * np.linalg.norm(b - a) - 1e-9
        inside += brute < 0
        z = rng.normal(size=3) * 0.4
        assert float(point(z, centre, axes, half)) == pytest.approx(
            _box_sdf(z[None], centre, axes, half)[0], abs=1e-9
        )
    assert 10 < inside < 190  # both sides of the surface were tried


def test_a_cell_with_a_sphere_a_capsule_and_a_box_finds_feasible_solutions(tmp_path: Path) -> None:
    """The issue's cell, on CasADi's VM and a coarser grid, so that no compiler runs here (the
    same command on the compiled paths is the slow test below)."""
    from benchmark.api import open_results, run_experiment
    from benchmark.experiments.config import Experiment

    cell = read_cell(SHELF)
    assert [type(o).__name__ for o in cell.settings.obstacles] == [
        "Sphere",
        "CapsuleObstacle",
        "Box",
    ]
    exp = Experiment(
        name="shelf", out=tmp_path, problems=[(str(SHELF), {"backend": "vm", "n_steps": 100})],
        algorithms=["nsga2"], seeds=2, budget=1000,
    )  # fmt: skip
    run_experiment(exp)
    runs = open_results(tmp_path, "shelf").runs
    assert len(runs) == 2 and all(len(r.front) for r in runs)


@pytest.mark.slow
def test_the_issues_box_cell_command_runs_as_written(tmp_path: Path) -> None:
    args = ["run", "--problem", str(SHELF), "--algo", "nsga2", "--seeds", "2", "--budget", "2000"]
    assert main([*args, "--out", str(tmp_path), "--name", "s", "--quiet"]) == 0
    assert main(["trajectory", "--out", str(tmp_path), "--name", "s", "--frames", "4"]) == 0


def test_an_experiment_file_gives_a_box_as_a_table() -> None:
    from problems.planning.settings import Box
    from problems.planning.settings_io import settings_from_options

    table = {"center": [0.4, 0.0, 0.2], "size": [0.5, 0.6, 0.02], "rpy_deg": [0, 0, 30]}
    (box,) = settings_from_options({"obstacles": [table]}).obstacles
    assert box == Box((0.4, 0.0, 0.2), (0.5, 0.6, 0.02), (0.0, 0.0, 30.0), 0.0)
    with pytest.raises(ValueError, match=r"obstacles\[0\].size=.* edge lengths > 0"):
        settings_from_options({"obstacles": [{"center": [0, 0, 0], "size": [0.1, 0, 0.1]}]})


def test_the_rollouts_clearance_to_a_box_is_the_brute_force_one_from_below() -> None:
    """Every link's clearance in a rollout with a box, against dense sampling of the link axes
    (placed by the rollout's own kinematics) in NumPy."""
    from dataclasses import replace

    import problems
    from benchmark.figures.robot import arm_node_positions
    from problems.planning.geometry import BOX_ITERATIONS
    from problems.planning.problem import TrajectoryProblem
    from problems.planning.scene import box_axes
    from problems.planning.settings import Box

    base = problems.get_problem("paper", n_steps=40)
    box = Box((-0.4, 0.3, 1.9), (0.6, 0.3, 0.05), (10.0, 0.0, 30.0))
    problem = TrajectoryProblem(
        base.robot, replace(base.settings, obstacles=(box,)), backend="vm", name="boxed"
    )
    rng = np.random.default_rng(3)
    slack = 0.618034**BOX_ITERATIONS
    checked = 0
    for x in rng.uniform(problem.xl, problem.xu, (6, problem.n_var)):
        sim = problem.simulate(x)
        nodes = arm_node_positions(problem, sim.q)
        for k, cap in enumerate(problem.robot.capsules):
            a, b = nodes[cap.start], nodes[cap.end]  # (N + 1, 3) each
            t = np.linspace(0.0, 1.0, 2001)
            for n in range(0, len(sim.t), 8):
                pts = a[n] + t[:, None] * (b[n] - a[n])
                half = 0.5 * np.asarray(box.size)
                brute = (
                    _box_sdf(pts, np.asarray(box.center), box_axes(box), half).min() - cap.radius
                )
                ours = sim.link_clearance[n, k]
                length = np.linalg.norm(b[n] - a[n])
                # the sampled minimum is itself above the true one by up to half a spacing
                assert brute - (slack + 0.5 / 2000) * length - 1e-9 <= ours <= brute + 1e-9
                checked += 1
    assert checked > 100
