"""Suites for any arm: ``bench suite generate`` draws the ``trajectory-v1`` families for an arm
of the user's, freezes them in a suite file, and ``bench run --suite-file FILE`` runs it
(docs/guide-own-arm.md, "A suite for your arm").

The arm and its nominal task come from a cell file (:mod:`problems.cells`; its obstacles are
left out: the families place their own) or are a built-in arm's (``paper``, ``panda``). The
generator is trajectory-v1's (:mod:`.instances`): the same families, tiers, acceptance checks and
redraws, lengths in units of the arm's scale (its nominal start–goal distance), with two things
the built-in arms had set by hand and a new arm needs found:

- **the obstacle side** (the direction across the path the obstacles sit on) is measured:
  the straight path is rolled out, and the volume the arm's collision capsules sweep is probed
  along rays from the path's middle part in the fans of directions within ±60° of straight up
  and of straight down (where the families place obstacles). Each side's extent is the
  farthest probe point inside the swept volume; obstacles go on the side of the smaller
  extent, so that they block the tool's way rather than the arm's own body. The rule
  reproduces the sides set by hand for the built-in arms (above the path for the paper's arm,
  whose forearm comes up to the tool from below; below for the Panda, whose hand hangs above
  its tool point; ``tests/test_suite_files.py``), and the measurement is recorded in the file;
- **the offsets** (how far the obstacles' surfaces stay from the straight tool path) are
  calibrated per attempt instead of drawn from measured ranges: the attempt's collision-free
  fraction is a steep function of the offset whose shape depends on the arm (on the xArm7,
  whose tool point is its flange inside the wrist, it climbs from 0 to 80 % within 5 % of the
  scale), so a fixed range rarely lands in a tier's band. The attempt's own uniform picks a
  target fraction in the tier's band, and bisection over the offset (at most
  CALIBRATION_STEPS measurements on the attempt's random ξ) meets it within a quarter of the
  band's width; the acceptance checks then decide as for trajectory-v1. The built-in arms keep
  their measured ranges.

The goal is drawn within ±5 % of the scale per coordinate (about the built-in arms' 0.10 m of
2.2 m and 0.03 m of 0.56 m) and its yaw within ±10°.

A suite file is JSON: the arm (its ``[arm]`` table, actuator limits and source hash), the
nominal task, the side measurement, the instances as trajectory-v1 stores them (specification,
its SHA-256, measured figures), the generation time, and the SHA-256 of all of that
(``sha256``). It is refused when that hash, an instance's hash or the arm's source hash (its
URDF and meshes) no longer match: an edited file or a changed arm is a new suite, never the old
one. A problem or suite name ending in ``.json`` is a suite file's path.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from ..planning.settings import PlanningSettings, Sphere
from ..robot.model import RobotModel
from .geometry import ARMS, FAMILIES, TIERS, ArmTask
from .suite import canonical, checked_rows, settings_of, spec_of, spec_sha256

#: a problem or suite name that ends so is a suite file
SUFFIX = ".json"
#: the ``format`` a suite file declares
FORMAT = "trajbench suite file 1"
#: the families' generator it was drawn with
GENERATOR = "trajectory-v1"
#: the goal's draw half-width per coordinate (fraction of the scale) and its yaw's (deg)
GOAL_OFFSET, YAW_OFFSET_DEG = 0.05, 10.0
#: how far the side measurement's rays reach from the path (a fraction of the scale)
RAY = 0.5
#: the one obstacle of the side measurement's scene: none the arm can reach
FAR_AWAY = Sphere((1e3, 1e3, 1e3), 0.01)
#: the offsets (fractions of the scale) a new arm's obstacles are calibrated within, and the
#: bisection's measurements at most
OFFSET_BRACKET, CALIBRATION_STEPS = (-0.2, 0.4), 12
#: the limit on instances per arm, family and tier (a suite file stays readable)
MAX_PER_TIER = 20


class SuiteFileError(ValueError):
    """A suite file that cannot be read, or is damaged; the message names the file and fix."""


@dataclass(frozen=True)
class ArmSource:
    """Where a suite's arm comes from: ``label`` (its instances' arm name), ``table`` (a
    cell file's ``[arm]`` table, a ``urdf`` in it relative to the suite file, or ``{"builtin":
    name}``), the actuator ``limits`` that apply and the arm's ``source`` (URDF and meshes'
    SHA-256, ``""`` for an arm built in code)."""

    label: str
    table: dict[str, Any]
    limits: tuple[str, ...]
    source: str

    def as_data(self) -> dict[str, Any]:
        return {
            "label": self.label,
            "table": self.table,
            "limits": list(self.limits),
            "source": self.source,
        }


def measure_side(robot: RobotModel, settings: PlanningSettings, **evaluator: Any) -> dict[str, Any]:
    """The obstacle side of an arm's task, by measurement (module docstring). The straight path
    is rolled out and the volume the arm's collision capsules sweep is probed along rays that
    leave the path's middle part (where the families put their obstacles, 30–70 % of it) in
    the fan of directions within ±60° of straight up, and of straight down: a side's ``extent`` is the farthest point of those rays
    inside the swept volume (m; the wrist around the tool point at the least). Obstacles go
    on the side of the smaller extent, so that they block the tool's way and not the arm's
    body alone. Returns ``side_deg`` (+90 above the
    path, −90 below), ``body_extent_m`` (that side's extent) and ``extent_up_m``,
    ``extent_down_m``."""
    from ..planning.problem import TrajectoryProblem
    from ..robot.kinematics import kinematics_function
    from .geometry import PathFrame
    from .instances import straight_path

    clear = replace(settings, obstacles=(FAR_AWAY,))
    sim = TrajectoryProblem(robot, clear, name="side", **evaluator).simulate(straight_path(clear))
    start, goal = np.asarray(settings.start_position), np.asarray(settings.goal_position)
    scale = float(np.linalg.norm(goal - start))
    frame = PathFrame(start, goal, scale, 90.0)
    kinematics = kinematics_function(robot)
    index = {node.name: k for k, node in enumerate(robot.nodes)}
    ends = np.array([(index[c.start], index[c.end]) for c in robot.capsules])
    radii = np.array([c.radius for c in robot.capsules])
    reach = np.linspace(0.0, RAY * scale, 121)
    poses = []  # the capsules' segment ends at each sampled grid point, computed once
    for q in sim.q[:: max(1, len(sim.q) // 80)]:
        rot, pos, _ = (np.array(v, dtype=float) for v in kinematics(q))
        nodes = np.array(
            [
                pos[:, n.frame] + rot[:, 3 * n.frame : 3 * n.frame + 3] @ np.asarray(n.offset)
                for n in robot.nodes
            ]
        )
        poses.append((nodes[ends[:, 0]], nodes[ends[:, 1]]))
    extents = {}
    for name, side_deg in (("up", 90.0), ("down", -90.0)):
        fan = [frame.across(np.radians(side_deg + a)) for a in np.linspace(-60.0, 60.0, 5)]
        rays = np.array(
            [frame.point(f) + t * n for f in np.linspace(0.3, 0.7, 9) for n in fan for t in reach]
        )  # (9 · 5 · 121, 3): the probe points
        inside = np.zeros(len(rays), dtype=bool)
        for a, b in poses:
            inside |= (_capsule_distance(rays, a, b) <= radii).any(axis=1)
        depth = np.tile(reach, 9 * len(fan))
        extents[name] = float(depth[inside].max()) if inside.any() else 0.0
    side = 90.0 if extents["up"] <= extents["down"] else -90.0
    return {
        "side_deg": side,
        "body_extent_m": extents["up" if side > 0 else "down"],
        "extent_up_m": extents["up"],
        "extent_down_m": extents["down"],
    }


def _capsule_distance(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance (m) of each point (M, 3) to each segment a–b (C, 3): shape (M, C)."""
    ab = b - a
    length2 = np.maximum((ab * ab).sum(axis=1), 1e-300)
    rel = points[:, None, :] - a[None, :, :]
    w = np.clip((rel * ab[None]).sum(axis=2) / length2, 0.0, 1.0)
    return np.linalg.norm(rel - w[..., None] * ab[None], axis=2)


def task_of(
    label: str,
    build: Callable[[], RobotModel],
    settings: PlanningSettings,
    side_deg: float,
    builtin: bool,
) -> ArmTask:
    """The :class:`ArmTask` a suite is drawn on: a built-in arm's own offset and goal ranges,
    or for any other arm the generic goal ranges and the calibration bracket (module
    docstring)."""
    if builtin:
        return replace(ARMS[label], side_deg=side_deg)
    scale = math.dist(settings.goal_position, settings.start_position)
    return ArmTask(
        label,
        build,
        settings,
        GOAL_OFFSET * scale,
        YAW_OFFSET_DEG,
        side_deg,
        offsets=bracket(),
    )


def bracket() -> dict[str, dict[str, tuple[float, float]]]:
    """The offsets an arm without measured ranges is calibrated within, every family and tier
    (fractions of its scale: from reaching across the path to well clear of it)."""
    return {family: {tier: OFFSET_BRACKET for tier in TIERS} for family in FAMILIES}


def calibrated(task: ArmTask, family: str, tier: str) -> Any:
    """The ``settle`` of :func:`~.instances.draw` for an arm without measured offset ranges:
    the attempt's obstacles' offset is found by bisection (at most CALIBRATION_STEPS
    measurements of its random ξ) so that the collision-free fraction meets a target drawn
    uniformly in the tier's band (from the attempt's ``offset_u``), within a quarter of the
    band's width; the acceptance checks then decide. The figures record the ``offset`` and the
    ``calibration_steps``."""
    from ..planning.problem import TrajectoryProblem
    from .geometry import TIER_BANDS, scene_at
    from .instances import Attempt, measure

    band_lo, band_hi = TIER_BANDS[tier]

    def settle(
        attempt: Attempt, robot: RobotModel, evaluator: dict[str, Any]
    ) -> tuple[PlanningSettings, dict[str, Any]]:
        def at(offset: float) -> tuple[PlanningSettings, dict[str, Any]]:
            settings = scene_at(task, family, attempt.u, offset)
            problem = TrajectoryProblem(robot, settings, name="draw", **evaluator)
            return settings, measure(problem, attempt.x)

        target = band_lo + (band_hi - band_lo) * attempt.offset_u
        lo, hi = OFFSET_BRACKET
        offset, steps = hi, 0
        settings, figures = at(offset)  # the farthest first: too few free, no offset helps
        hopeless = figures["free_fraction"] < band_lo
        while (
            not hopeless
            and steps < CALIBRATION_STEPS
            and abs(figures["free_fraction"] - target) > 0.25 * (band_hi - band_lo)
        ):
            steps += 1
            offset = 0.5 * (lo + hi)
            settings, figures = at(offset)
            if figures["free_fraction"] < target:
                lo = offset
            else:
                hi = offset
        return settings, figures | {"offset": round(offset, 6), "calibration_steps": steps}

    return settle


def instance_ids(label: str, per_tier: int) -> list[str]:
    """Every instance id of a suite on arm ``label``, in order (family, tier, index)."""
    return [
        f"{label}/{family}/{tier}/{index}"
        for family in FAMILIES
        for tier in TIERS
        for index in range(per_tier)
    ]


def check_per_tier(per_tier: Any) -> int:
    if (
        isinstance(per_tier, bool)
        or not isinstance(per_tier, int)
        or not (1 <= per_tier <= MAX_PER_TIER)
    ):
        raise ValueError(
            f"per_tier={per_tier!r} is not allowed; give an integer from 1 to {MAX_PER_TIER} "
            "(instances per family and tier)"
        )
    return per_tier


def arm_for(arm: str, to: Path) -> tuple[ArmSource, RobotModel, PlanningSettings]:
    """The arm of ``bench suite generate --arm ARM``: a built-in arm with a nominal task
    (``paper``, ``panda``) or a cell file (its obstacles dropped), with a ``urdf`` path
    rewritten relative to the suite file ``to``'s folder."""
    from ..cells import LIMITS, is_cell_file, read_cell

    if not is_cell_file(arm):
        if arm not in ARMS:
            raise ValueError(
                f"arm {arm!r} has no nominal task; the built-in ones are {', '.join(ARMS)}. For "
                "another arm write a cell file whose [task] is its nominal move "
                "(docs/guide-own-arm.md) and give --arm CELL.toml"
            )
        robot = ARMS[arm].build()
        return ArmSource(arm, {"builtin": arm}, (), robot.source), robot, ARMS[arm].settings
    cell = read_cell(arm)
    table = dict(cell.data["arm"])
    if "urdf" in table:
        urdf = (cell.path.parent / str(table["urdf"])).resolve()
        table["urdf"] = os.path.relpath(urdf, to.resolve().parent)
    label = str(table.get("name") or cell.robot.name).replace("/", "-")
    limits = tuple(cell.data["task"].get("limits", list(LIMITS)))
    settings = cell.settings  # its obstacles are replaced by each family's
    return ArmSource(label, table, limits, cell.robot.source), cell.robot, settings


def generate(
    name: str,
    arm: str,
    to: Path,
    per_tier: int = 2,
    progress: Callable[[str], None] | None = None,
    **evaluator: Any,
) -> str:
    """The text of a suite file named ``name`` for ``arm`` (see :func:`arm_for`), ``per_tier``
    instances per family and tier, to be written at ``to``. ``RuntimeError`` when an instance
    exhausts its draw limit."""
    from .instances import draw

    check_per_tier(per_tier)
    began = time.perf_counter()
    source, robot, settings = arm_for(arm, to)
    side = measure_side(robot, settings, **evaluator)
    if progress is not None:
        progress(
            f"{source.label}: obstacles {'above' if side['side_deg'] > 0 else 'below'} the path "
            f"(the arm's swept body reaches {side['extent_up_m']:.3f} m above it, "
            f"{side['extent_down_m']:.3f} m below)"
        )
    builtin = "builtin" in source.table
    task = task_of(source.label, lambda: robot, settings, side["side_deg"], builtin)
    instances = []
    for ident in instance_ids(source.label, per_tier):
        label, family, tier, index = ident.split("/")
        if builtin:
            drawn, figures = draw(name, label, family, tier, int(index), task, **evaluator)
        else:
            settle = calibrated(task, family, tier)
            remedy = "try another task for the arm (a longer move, another start) or suite name"
            drawn, figures = draw(
                name, label, family, tier, int(index), task, settle, remedy, **evaluator
            )
        spec = spec_of(name, label, family, tier, int(index), drawn)
        row = {"id": ident, "sha256": spec_sha256(spec), "spec": spec, "figures": figures}
        instances.append(row)
        if progress is not None:
            progress(f"{ident}: {figures['draws']} draw(s), free {figures['free_fraction']:.1%}")
    document: dict[str, Any] = {
        "format": FORMAT,
        "generator": GENERATOR,
        "suite": name,
        "arm": source.as_data(),
        "task": json.loads(json.dumps(settings.as_dict())),
        "side": side,
        "per_tier": per_tier,
        "instances": instances,
        "generation_seconds": round(time.perf_counter() - began, 1),
    }
    document["sha256"] = hashlib.sha256(canonical(document)).hexdigest()
    return json.dumps(document, indent=1, sort_keys=True, allow_nan=False) + "\n"


@dataclass(frozen=True)
class SuiteFile:
    """A verified suite file: its ``path``, ``name``, ``sha256``, the arm's source, the
    instances by id (specification and figures) and the document."""

    path: Path
    name: str
    sha256: str
    arm: ArmSource
    instances: dict[str, dict[str, Any]]
    document: dict[str, Any]

    @property
    def content_sha256(self) -> str:
        """The SHA-256 of what the suite's problems are (the arm and every instance's hash,
        not the generation time): a plug-in source hash, stable when the same suite is
        generated again."""
        rows = [(ident, row["sha256"]) for ident, row in self.instances.items()]
        return hashlib.sha256(canonical({"arm": self.arm.as_data(), "instances": rows})).hexdigest()

    def robot(self) -> RobotModel:
        """The suite's arm, rebuilt from its source and checked against its recorded hash."""
        return _robot(self.path.resolve(), canonical(self.arm.as_data()))

    def settings(self, ident: str) -> PlanningSettings:
        return settings_of(self.instances[ident]["spec"])


def is_suite_file(name: object) -> bool:
    """Whether a problem or suite name is a suite file's path."""
    return isinstance(name, str) and name.endswith(SUFFIX)


def read_suite_file(path: str | Path) -> SuiteFile:
    """The suite file at ``path``, verified (module docstring); :class:`SuiteFileError`."""
    path = Path(path)
    where = f"suite file {str(path)!r}"
    try:
        document = json.loads(path.read_bytes())
    except OSError as exc:
        raise SuiteFileError(f"{where} cannot be read ({exc.strerror})") from None
    except ValueError as exc:
        raise SuiteFileError(f"{where} is not JSON ({exc}); generate it again") from None
    if not isinstance(document, dict) or document.get("format") != FORMAT:
        raise SuiteFileError(
            f"{where} is not a suite file (format {FORMAT!r}); write one with `bench suite "
            "generate`"
        )
    recorded = document.pop("sha256", None)
    got = hashlib.sha256(canonical(document)).hexdigest()
    if got != recorded:
        raise SuiteFileError(
            f"{where} is damaged or edited: its content's SHA-256 is {got[:16]}…, the "
            f"recorded one {str(recorded)[:16]}…; a changed suite is a new suite: generate it "
            "again under a new name"
        )
    try:
        arm = document["arm"]
        source = ArmSource(arm["label"], dict(arm["table"]), tuple(arm["limits"]), arm["source"])
        per_tier = check_per_tier(document["per_tier"])
        rows = document["instances"]
        name = str(document["suite"])
    except (KeyError, TypeError, ValueError) as exc:
        raise SuiteFileError(f"{where} lacks a part ({exc}); generate it again") from None
    remedy = "generate the suite again"
    instances = {row["id"]: row for row in checked_rows(rows, where, remedy, SuiteFileError)}
    if list(instances) != instance_ids(source.label, per_tier):
        raise SuiteFileError(f"{where} does not hold its {per_tier}-per-tier instances")
    return SuiteFile(path, name, str(recorded), source, instances, {**document, "sha256": recorded})


@cache
def _robot(path: Path, arm_json: bytes) -> RobotModel:
    from ..cells import CellError, cell_arm

    arm = json.loads(arm_json)
    where = f"suite file {str(path)!r}"
    try:
        if "builtin" in arm["table"]:
            robot = ARMS[arm["table"]["builtin"]].build()
        else:
            robot = cell_arm(where, path.parent, arm["table"], list(arm["limits"]))
    except (CellError, KeyError) as exc:
        raise SuiteFileError(f"{where}: its arm cannot be built ({exc})") from None
    if robot.source != arm["source"]:
        raise SuiteFileError(
            f"{where}: its arm changed since the suite was generated (source {robot.source!r}, "
            f"recorded {arm['source']!r}); generate the suite again for the changed arm"
        )
    return robot


def build_problem(suite: SuiteFile, ident: Any, **evaluator: Any) -> Any:
    """The :class:`~problems.planning.problem.TrajectoryProblem` of one instance; its
    configuration names the suite, the instance and its SHA-256 (and the arm's source)."""
    from ..planning.problem import TrajectoryProblem

    if ident not in suite.instances:
        some = ", ".join(list(suite.instances)[:3])
        raise ValueError(
            f"instance={ident!r} is not an instance of suite file {str(suite.path)!r}; give one "
            f"of its {len(suite.instances)} ids, e.g. {some}"
        )
    row = suite.instances[ident]
    identity = {"suite": suite.name, "instance": ident, "instance_sha256": row["sha256"]}
    return TrajectoryProblem(
        suite.robot(), suite.settings(ident), name=suite.name, identity=identity, **evaluator
    )


def registry_entries(
    path: str,
) -> tuple[SuiteFile, Callable[..., Any], dict[str, Any], Callable[[], tuple[Any, ...]]]:
    """What registering the suite file ``path`` needs: the file, the problem's factory and
    registry facts (option ``instance`` and the evaluator options), and its members callable
    (one member per instance, tagged by arm, family and tier)."""
    from ..planning.problem import ROBOT_OBJECTIVES, evaluator_options

    suite = read_suite_file(path)

    def factory(instance: Any = None, **evaluator: Any) -> Any:
        return build_problem(suite, instance, **evaluator)

    facts = {
        "description": f"suite file {Path(path).name}: {len(suite.instances)} instances of "
        f"{suite.name} on arm {suite.arm.label}",
        "options": {"instance": None, **evaluator_options()},
        "objectives": ROBOT_OBJECTIVES,
        "execution_options": tuple(evaluator_options()),
        "tags": ("robot",),
    }

    def members() -> tuple[Any, ...]:
        from .._suite_registry import SuiteMember

        out = []
        for ident in suite.instances:
            arm, family, tier, _ = ident.split("/")
            tags = {"arm": arm, "family": family, "tier": tier}
            out.append(SuiteMember(path, {"instance": ident}, ident, tags=tags))
        return tuple(out)

    return suite, factory, facts, members
