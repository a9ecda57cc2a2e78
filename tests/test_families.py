"""The frozen trajectory suite (docs/suite.md): the generator reproduces the file, a damaged
file is refused, bad instance ids are named, the recorded figures re-measure exactly and every
instance passes its acceptance checks."""

from __future__ import annotations

import hashlib
import json

import numpy as np
import pytest

from problems.families import ARMS, FAMILIES, TIER_BANDS, TIERS, instances, suite
from problems.families.geometry import signature
from problems.planning.problem import TrajectoryProblem
from problems.planning.settings import CapsuleObstacle, Sphere

SUITE = "trajectory-v1"


@pytest.fixture(scope="module")
def frozen() -> dict[str, suite.Instance]:
    return suite.load_suite(SUITE)


def _file_bytes() -> bytes:
    return suite.suite_path(SUITE).read_bytes()


def test_the_suite_holds_every_arm_family_tier_and_index(frozen):
    assert len(frozen) >= 48
    assert sorted(frozen) == sorted(
        f"{a}/{f}/{t}/{i}" for a in ARMS for f in FAMILIES for t in TIERS for i in range(2)
    )
    for ident, inst in frozen.items():
        arm, family, tier, index = ident.split("/")
        spec = inst.spec
        assert (spec["arm"], spec["family"], spec["tier"], spec["index"]) == (
            arm,
            family,
            tier,
            int(index),
        )
        # every settings field is in the file as data, so the file alone defines the scene
        assert set(spec["settings"]) == set(inst.settings.as_dict())
        # the stored hash is the SHA-256 of the canonical JSON, computed here independently
        text = json.dumps(spec, sort_keys=True, separators=(",", ":"))
        assert hashlib.sha256(text.encode()).hexdigest() == inst.sha256


def test_the_file_hash_is_pinned():
    assert hashlib.sha256(_file_bytes()).hexdigest() == suite.SUITE_FILES[SUITE][1]


def test_every_family_keeps_one_obstacle_signature_and_start_pose(frozen):
    for ident, inst in frozen.items():
        arm, family = ident.split("/")[:2]
        s = inst.settings
        assert signature(s.obstacles) == FAMILIES[family].kinds, ident
        nominal = ARMS[arm].settings
        # the start is the arm's FK(q_init), as the problem checks (it raises otherwise)
        assert (s.start_position, s.start_rpy_deg, s.q_init_deg) == (
            nominal.start_position,
            nominal.start_rpy_deg,
            nominal.q_init_deg,
        )
        offset = np.abs(np.subtract(s.goal_position, nominal.goal_position))
        assert offset.max() <= ARMS[arm].goal_offset + 1e-9, ident


def test_every_accepted_attempt_replays_to_the_stored_scene(frozen):
    # cheap for all instances: the stream is replayed without evaluating; the scene must be
    # bit for bit the stored one
    for ident, inst in frozen.items():
        arm, family, tier, index = ident.split("/")
        attempt = instances.replay(SUITE, arm, family, tier, int(index), inst.figures["draws"])
        assert attempt.settings == inst.settings, ident
        spec = suite.spec_of(SUITE, arm, family, tier, int(index), attempt.settings)
        assert suite.spec_sha256(spec) == inst.sha256, ident


@pytest.mark.slow
def test_the_generator_reproduces_the_whole_file():
    # every attempt of every instance drawn and measured again: the same bytes, so every hash
    # and every figure (about 10 s with the 8 signatures' libraries cached, 75 s when the
    # session compiles them, hence slow)
    assert suite.generate(SUITE).encode() == _file_bytes()


@pytest.mark.parametrize("ident", ["paper/bar/hard/0", "panda/gap/medium/0"])
def test_the_generator_draws_the_frozen_instance_on_the_vm(frozen, ident):
    # from scratch, on CasADi's VM (a second evaluation path, bit-identical by the numerics
    # rule): the same specification hash and the same figures
    arm, family, tier, index = ident.split("/")
    settings, figures = instances.draw(SUITE, arm, family, tier, int(index), backend="vm")
    spec = suite.spec_of(SUITE, arm, family, tier, int(index), settings)
    assert suite.spec_sha256(spec) == frozen[ident].sha256
    assert figures == frozen[ident].figures


def test_acceptance_checks_hold_for_every_instance(frozen):
    for ident, inst in frozen.items():
        fig, tier = inst.figures, ident.split("/")[2]
        lo, hi = TIER_BANDS[tier]
        assert instances.rejection(dict(fig), tier) is None, ident
        assert fig["straight_d_min"] < 0, ident  # the straight path collides
        assert fig["straight_g2"] <= 0 and fig["straight_g3"] <= 0, ident
        assert lo <= fig["free_fraction"] <= hi, ident
        assert fig["feasible_count"] >= instances.MIN_FEASIBLE, ident
        assert fig["feasible_fraction"] <= fig["free_fraction"], ident
        assert 1 <= fig["draws"] <= instances.DRAW_LIMIT, ident


@pytest.mark.parametrize(
    "ident", ["paper/bar/hard/0", "panda/gap/easy/1", "panda/cluster/medium/0"]
)
def test_recorded_figures_remeasure_exactly(frozen, ident):
    inst = frozen[ident]
    again = instances.remeasure(SUITE, ident, inst.settings, inst.figures["draws"])
    assert again == inst.figures
    # and through the suite's own problem (built from the file, not the generator)
    problem = suite.build_problem(SUITE, ident)
    arm, family, tier, index = ident.split("/")
    x = instances.replay(SUITE, arm, family, tier, int(index), inst.figures["draws"]).x
    g = problem.evaluate(x, return_values_of=["G"])
    assert np.mean(g[:, 0] <= 0) == inst.figures["free_fraction"]
    assert np.mean((g <= 0).all(axis=1)) == inst.figures["feasible_fraction"]


def test_the_straight_path_collides_by_brute_force(frozen):
    # independent of the evaluator's clearance: the traced links sampled against the obstacles
    from benchmark.figures.robot import arm_node_positions

    inst = frozen["paper/sphere/medium/0"]
    problem = TrajectoryProblem(ARMS["paper"].build(), inst.settings, backend="vm")
    sim = problem.simulate(instances.straight_path(problem))
    nodes = arm_node_positions(problem, sim.q)
    t = np.linspace(0, 1, 41)[:, None, None]
    worst = np.inf
    for cap in problem.robot.capsules:
        pts = nodes[cap.start][None] + t * (nodes[cap.end] - nodes[cap.start])[None]
        for obs in inst.settings.obstacles:
            assert isinstance(obs, Sphere)
            d = np.linalg.norm(pts - np.asarray(obs.center), axis=-1) - obs.radius - cap.radius
            worst = min(worst, float(d.min()))
    assert worst < 0
    assert worst == pytest.approx(inst.figures["straight_d_min"], abs=2e-3)


def _damage(text: str, old: str, new: str) -> bytes:
    assert old in text
    return text.replace(old, new, 1).encode()


def test_a_changed_number_is_refused():
    text = _file_bytes().decode()
    row = json.loads(text)["instances"][0]
    radius = row["spec"]["settings"]["obstacles"][0]["radius"]
    damaged = _damage(text, f'"radius": {json.dumps(radius)}', f'"radius": {radius + 0.001!r}')
    with pytest.raises(ValueError, match=r"damaged or edited.*reinstall"):
        suite.parse(damaged, SUITE, suite.SUITE_FILES[SUITE][1])
    # past the file hash (as if it were re-pinned), the instance's own hash still refuses it
    with pytest.raises(ValueError, match=f"instance {row['id']} has specification SHA-256"):
        suite.parse(damaged, SUITE, hashlib.sha256(damaged).hexdigest())


def test_a_changed_hash_is_refused():
    text = _file_bytes().decode()
    sha = json.loads(text)["instances"][5]["sha256"]
    damaged = _damage(text, sha, sha[::-1])
    with pytest.raises(ValueError, match="damaged or edited"):
        suite.parse(damaged, SUITE, suite.SUITE_FILES[SUITE][1])
    with pytest.raises(ValueError, match="not its recorded"):
        suite.parse(damaged, SUITE, hashlib.sha256(damaged).hexdigest())


@pytest.mark.parametrize(
    ("ident", "message"),
    [
        (
            "paper/pole/hard/1",
            "unknown family 'pole'; the families of trajectory-v1 are sphere, cluster",
        ),
        ("paper/sphere/extreme/0", "unknown tier 'extreme'.*easy, medium, hard"),
        ("paper/sphere/easy/2", "index '2' is not one of 0..1"),
        ("paper/sphere/easy/-1", "index '-1' is not one of 0..1"),
        ("ur5/sphere/easy/0", "unknown arm 'ur5'.*paper, panda"),
        ("paper/sphere/easy", "give '<arm>/<family>/<tier>/<index>'"),
        (None, "give '<arm>/<family>/<tier>/<index>'"),
    ],
)
def test_bad_instance_ids_are_named(ident, message):
    with pytest.raises(ValueError, match=message):
        suite.get_instance(SUITE, ident)


def test_unknown_suite_is_named():
    with pytest.raises(
        ValueError, match=r"unknown trajectory suite 'trajectory-v9'.*trajectory-v1"
    ):
        suite.load_suite("trajectory-v9")


def test_the_draw_limit_names_the_instance(monkeypatch):
    monkeypatch.setattr(instances, "DRAW_LIMIT", 2)
    monkeypatch.setitem(instances.TIER_BANDS, "easy", (0.99, 1.0))
    with pytest.raises(RuntimeError, match=r"paper/sphere/easy/0 .*draw limit of 2"):
        instances.draw(SUITE, "paper", "sphere", "easy", 0)


def test_seeds_are_stable_and_distinct():
    seeds = {
        instances.seed_of(SUITE, a, f, t, i)
        for a in ARMS
        for f in FAMILIES
        for t in TIERS
        for i in range(2)
    }
    assert len(seeds) == 48
    # a new version draws a new stream
    assert instances.seed_of("trajectory-v2", "paper", "sphere", "easy", 0) != instances.seed_of(
        SUITE, "paper", "sphere", "easy", 0
    )


def test_register_trajectory_suites_builds_the_instance_problem(frozen):
    problems_seen: dict[str, dict] = {}
    suites_seen: dict[str, object] = {}
    suite.register_trajectory_suites(
        lambda name, factory, **kw: problems_seen.setdefault(name, {"factory": factory, **kw}),
        lambda name, members, **kw: suites_seen.setdefault(name, members),
    )
    entry = problems_seen[SUITE]
    assert entry["options"]["instance"] is None
    assert {"backend", "threads", "cache_dir", "lanes"} <= set(entry["execution_options"])
    problem = entry["factory"](instance="panda/bar/medium/1", backend="vm")
    inst = frozen["panda/bar/medium/1"]
    assert problem.settings == inst.settings
    assert problem.robot.name == "panda"
    with pytest.raises(ValueError, match="unknown tier"):
        entry["factory"](instance="panda/bar/impossible/1")
    cfg = problem.configuration
    assert cfg["suite"] == SUITE
    assert cfg["instance"] == "panda/bar/medium/1"
    assert cfg["instance_sha256"] == inst.sha256
    members = suites_seen[SUITE]()  # type: ignore[operator]
    assert [m.label for m in members] == list(frozen)
    assert all(m.problem == SUITE and m.options == {"instance": m.label} for m in members)


def test_capsule_families_are_capsules(frozen):
    for ident, inst in frozen.items():
        if ident.split("/")[1] in ("bar", "gap"):
            assert all(isinstance(o, CapsuleObstacle) for o in inst.settings.obstacles)


def test_bench_calibrate_suite_prints_the_recorded_table(frozen, capsys):
    from benchmark.cli import main

    assert main(["calibrate", "--suite", SUITE]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 2 + len(frozen)
    row = next(line for line in lines if line.startswith("| panda/bar/hard/0 |"))
    fig = frozen["panda/bar/hard/0"].figures
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[1:5] == [
        str(fig["draws"]),
        f"{fig['free_fraction']:.1%}",
        f"{fig['feasible_fraction']:.1%}",
        f"{fig['straight_d_min']:+.4f}",
    ]
    assert (
        main(["calibrate", "--suite", SUITE, "--instance", "paper/gap/hard/1", "--remeasure"]) == 0
    )
    out = capsys.readouterr().out
    assert "| paper/gap/hard/1 |" in out and out.rstrip().endswith("1 equal, 0 differ")


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["calibrate", "--suite", "trajectory-v9"], "unknown trajectory suite 'trajectory-v9'"),
        (
            ["calibrate", "--suite", SUITE, "--instance", "paper/pole/easy/0"],
            "unknown family 'pole'",
        ),
        (["calibrate", "--remeasure"], "--instance and --remeasure need --suite"),
        (["scenes", "--suite", "trajectory-v9"], "unknown trajectory suite"),
    ],
)
def test_bench_bad_suite_input_is_one_line_exit_2(argv, message, capsys, tmp_path):
    from benchmark.cli import main

    assert main([*argv, *(["--out", str(tmp_path / "s")] if argv[0] == "scenes" else [])]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]
    assert not (tmp_path / "s").exists()


def test_the_scene_figure_draws_every_obstacle_kind(frozen):
    from benchmark.figures.scenes import family_figure

    fig = family_figure("panda", "gap", [frozen["panda/gap/hard/0"]])
    axes = fig.get_axes()
    assert len(axes) == 2
    for ax in axes:
        # true scale: the box's sides are proportional to the axis spans
        spans = np.array([np.ptp(ax.get_xlim()), np.ptp(ax.get_ylim()), np.ptp(ax.get_zlim())])
        aspect = np.asarray(ax.get_box_aspect())
        np.testing.assert_allclose(aspect / aspect[0], spans / spans[0], rtol=1e-9)
        # two capsules: each two end caps and a tube (the other collection: the goal's mark)
        from mpl_toolkits.mplot3d.art3d import Poly3DCollection

        assert sum(isinstance(c, Poly3DCollection) for c in ax.collections) == 6


def test_the_generator_command_reports_the_draw_limit_in_one_line(monkeypatch, tmp_path, capsys):
    from problems.families.__main__ import main

    monkeypatch.setattr(instances, "DRAW_LIMIT", 1)
    monkeypatch.setitem(instances.TIER_BANDS, "easy", (0.99, 1.0))
    out = tmp_path / "v1.json"
    assert main(["--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("python -m problems.families: error: trajectory-v1: no attempt at ")
    assert "paper/sphere/easy/0" in err[-1] and "draw limit of 1" in err[-1]
    assert not out.exists()
    assert main(["--out", str(suite.suite_path(SUITE))]) == 2  # the frozen file: refused


@pytest.mark.slow
@pytest.mark.parametrize("arm", ARMS)
@pytest.mark.parametrize("family", FAMILIES)
def test_every_family_gives_the_same_bits_on_every_evaluation_path(frozen, arm, family):
    """F and G of the VM, scalar C and every SIMD width this CPU runs agree bit for bit on the
    family's first instance (its grid shortened: the graph of one step is the family's)."""
    from dataclasses import replace

    from problems.planning import simd
    from tests.test_simd import same_bits

    ident = f"{arm}/{family}/medium/0"
    settings = replace(frozen[ident].settings, n_steps=24)
    robot = suite.build_problem(SUITE, ident, backend="vm").robot
    bounds = TrajectoryProblem(robot, settings, backend="vm")
    x = np.random.default_rng(5).uniform(bounds.xl, bounds.xu, (19, 12))
    paths = [("vm", 1), ("compiled", 1), *(("compiled", w) for w in simd.cpu_lane_widths())]
    results = []
    for backend, lanes in paths:
        problem = TrajectoryProblem(robot, settings, backend=backend, lanes=lanes)
        assert problem.evaluator.lanes == lanes and problem.evaluator.backend == backend
        results.append(problem.evaluator.evaluate(x))
    for other in results[1:]:
        for a, b in zip(results[0], other, strict=True):
            assert same_bits(a, b).all()
