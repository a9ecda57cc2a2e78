"""The scene as run-time parameters of the compiled rollout (problems.planning.scene).

The reference is the rollout whose scene is baked in as SX constants (``build_rollout`` without
a layout: the generated source of before the parameters, hence the same cached libraries): for
the four built-in problems the parametric rollout must give the same bits of F and G on every
evaluation path. A second scene of a known signature must reuse this process's evaluator.
"""

from __future__ import annotations

import pickle
from dataclasses import replace

import numpy as np
import pytest

import problems
from problems.measure.calibration import straight_path
from problems.planning import toolchain
from problems.planning.compiled import BatchEvaluator
from problems.planning.problem import TrajectoryProblem, evaluator_options
from problems.planning.rollout import build_rollout
from problems.planning.scene import SceneLayout
from problems.planning.settings import CapsuleObstacle, Sphere
from tests.test_simd import AVAILABLE

PATHS = ["vm", 1, *AVAILABLE]


def decisions(problem: TrajectoryProblem, n: int = 200, seed: int = 0) -> np.ndarray:
    """``n`` random decision vectors in the bounds and the straight path, (n + 1, 12)."""
    x = np.random.default_rng(seed).uniform(problem.xl, problem.xu, (n, problem.n_var))
    return np.vstack([x, straight_path(problem)])


def evaluate(function, x: np.ndarray, path) -> list[np.ndarray]:
    if path == "vm":
        return BatchEvaluator(function, "vm", 2).evaluate(x)
    return BatchEvaluator(function, "compiled", 2, lanes=path).evaluate(x)


# one scene per arm by default (each compiles two evaluators: ~15 s); the other two are slow
@pytest.mark.parametrize(
    "name",
    [
        "paper",
        pytest.param("paper-tight", marks=pytest.mark.slow),
        "panda",
        pytest.param("panda-shelf", marks=pytest.mark.slow),
    ],
)
def test_parametric_rollout_is_bit_identical_to_the_constant_scene(name: str) -> None:
    problem = problems.get_problem(name)
    layout = SceneLayout.of(problem.settings, problem.robot.n_joints)
    constant = build_rollout(problem.robot, problem.settings).function
    parametric = build_rollout(problem.robot, problem.settings, scene=layout).function
    x = decisions(problem)
    xp = np.hstack([x, np.tile(layout.values(problem.settings), (len(x), 1))])
    for path in PATHS:
        reference = evaluate(constant, x, path)
        for label, a, b in zip("FG", evaluate(parametric, xp, path), reference, strict=True):
            assert a.tobytes() == b.tobytes(), (path, label, np.abs(a - b).max())
    # the problem evaluates the parametric rollout on its default path
    f, g = problem.evaluate(x, return_values_of=["F", "G"])
    raw = evaluate(constant, x, problem.evaluator.lanes)
    finite = np.isfinite(raw[0]).all(axis=1) & np.isfinite(raw[1]).all(axis=1)
    assert f[finite].tobytes() == raw[0][finite].tobytes()
    assert g[finite].tobytes() == raw[1][finite].tobytes()


def moved(problem: TrajectoryProblem, shift: float = 0.05) -> TrajectoryProblem:
    """The same problem with its first obstacle, a sphere, moved ``shift`` m along x."""
    sphere = problem.settings.obstacles[0]
    assert isinstance(sphere, Sphere)
    centre = (sphere.center[0] + shift, *sphere.center[1:])
    settings = replace(problem.settings, obstacles=(replace(sphere, center=centre),))
    return TrajectoryProblem(problem.robot, settings, name=problem.name)


def test_a_new_scene_of_a_known_signature_reuses_the_built_evaluator() -> None:
    first = problems.get_problem("paper", n_steps=40)
    x = decisions(first, 60, seed=3)
    f0 = first.evaluate(x, return_values_of=["F"])
    counts = toolchain.build_counts()
    second = moved(first)
    f1, g1 = second.evaluate(x, return_values_of=["F", "G"])
    assert toolchain.build_counts() == counts  # nothing compiled, nothing even looked up
    assert second.evaluator.shared is first.evaluator.shared
    assert second.evaluator_signature == first.evaluator_signature
    assert second.configuration != first.configuration
    # the parameters take effect: other numbers, and those of the moved scene's own constants
    assert not np.array_equal(f0, f1)
    constant = build_rollout(second.robot, second.settings).function
    ref_f, ref_g = evaluate(constant, x, second.evaluator.lanes)
    ok = np.isfinite(ref_f).all(axis=1) & np.isfinite(ref_g).all(axis=1)
    assert ok.sum() > 50
    assert f1[ok].tobytes() == ref_f[ok].tobytes() and g1[ok].tobytes() == ref_g[ok].tobytes()
    # simulate() runs the parametric trace function, so it sees the moved sphere too
    sim0, sim1 = first.simulate(x[0]), second.simulate(x[0])
    assert sim1.G[0] == pytest.approx(-sim1.clearance.min(), abs=1e-15)
    assert sim1.G[0] != sim0.G[0]
    assert sim1.G[0] == pytest.approx(g1[0, 0], abs=1e-12)
    # a pickled problem rebuilds in the receiving process, here from the memo
    clone = pickle.loads(pickle.dumps(second))
    assert clone._evaluator is None
    assert clone.evaluate(x, return_values_of=["F"]).tobytes() == f1.tobytes()
    assert clone.evaluator.shared is second.evaluator.shared


def test_the_signature_tells_compiled_rollouts_apart() -> None:
    base = problems.get_problem("paper", n_steps=40)
    capsule = CapsuleObstacle((-0.9, 0.1, 1.0), (-0.2, 0.5, 1.6), 0.1)
    other_kinds = TrajectoryProblem(
        base.robot, replace(base.settings, obstacles=(*base.settings.obstacles, capsule))
    )
    other_grid = problems.get_problem("paper", n_steps=41)
    other_arm = problems.get_problem("paper-tight", n_steps=40)
    signatures = {
        p.evaluator_signature for p in (base, moved(base), other_kinds, other_grid, other_arm)
    }
    assert len(signatures) == 4
    assert "sphere+capsule" in other_kinds.evaluator_signature
    assert other_kinds.scene_layout.signature == ("sphere", "capsule")


def test_fixed_pose_coordinates_are_part_of_the_signature() -> None:
    # the Panda keeps roll and pitch: the graph takes their cos/sin as parameters, and a task
    # that turns the hand about x needs another graph
    panda = problems.get_problem("panda", n_steps=40)
    assert panda.scene_layout.fixed == (False, False, False, True, True, False)
    assert "fixed α β" in panda.evaluator_signature
    parts = panda.scene_layout.split(panda.scene_values)
    assert parts["fixed_cos"].tolist() == pytest.approx([-1.0, 1.0], abs=1e-15)
    assert parts["fixed_sin"].tolist() == pytest.approx([0.0, 0.0], abs=1e-15)
    rpy = panda.settings.goal_rpy_deg
    turned = replace(panda.settings, goal_rpy_deg=(rpy[0] - 10.0, *rpy[1:]))
    other = TrajectoryProblem(panda.robot, turned)
    assert other.scene_layout.fixed[3:] == (False, True, False)
    assert other.evaluator_signature != panda.evaluator_signature
    # a moved obstacle keeps the graph
    assert moved(panda).evaluator_signature == panda.evaluator_signature


def test_identity_is_part_of_the_configuration_not_an_evaluator_option() -> None:
    plain = problems.get_problem("paper", n_steps=40)
    named = TrajectoryProblem(
        plain.robot, plain.settings, identity={"suite": "s", "instance": "paper/pole/hard/1"}
    )
    assert named.configuration == plain.configuration | {
        "suite": "s",
        "instance": "paper/pole/hard/1",
    }
    assert "identity" not in evaluator_options()
    assert named.evaluator_signature == plain.evaluator_signature
    with pytest.raises(ValueError, match=r"identity key\(s\) 'n_steps' would hide a setting"):
        TrajectoryProblem(plain.robot, plain.settings, identity={"n_steps": 3})


def test_a_new_signature_is_compiled_and_counted(tmp_path) -> None:
    base = problems.get_problem("paper", n_steps=33, cache_dir=tmp_path, lanes=1)
    before = toolchain.build_counts()
    base.evaluate(decisions(base, 3))
    after = toolchain.build_counts()
    assert after["compiled"] == before["compiled"] + 1 and after["loaded"] == before["loaded"]
    # other evaluator options are another entry of the memo: its evaluator loads the library
    fresh = TrajectoryProblem(base.robot, base.settings, cache_dir=tmp_path, lanes=1, threads=1)
    fresh.evaluate(decisions(base, 3))
    assert toolchain.build_counts()["loaded"] == after["loaded"] + 1


def test_a_scene_must_fit_its_layout() -> None:
    settings = problems.get_problem("paper", n_steps=40).settings
    layout = SceneLayout(("capsule",), 7)
    with pytest.raises(ValueError, match=r"does not fit the layout \('capsule',\)"):
        layout.values(settings)
    with pytest.raises(ValueError, match=r"obstacle signature .* is not allowed"):
        SceneLayout(("cube",), 7)
    values = SceneLayout.of(settings, 7).values(settings)
    parts = SceneLayout.of(settings, 7).split(values)
    assert parts["obstacle0"].tolist() == [-0.5, 0.3, 1.25, 0.2]
    assert parts["delta"].tolist() == (settings.goal_pose - settings.start_pose).tolist()
    assert parts["q_init"].tolist() == [0.0] * 7
