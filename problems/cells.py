"""A cell file: an arm, a task and its obstacles in TOML, run as a problem without Python.

``bench run --problem my_cell.toml`` (and the same name in an experiment file or in
``Experiment(problems=[...])``) runs the trajectory problem a cell file describes::

    name = "xarm-bench"                 # optional: the problem's name (default: the file's stem)
    description = "xArm7 over a table"  # optional

    [arm]
    name = "xarm7"                      # a registered arm (bench arm list), or:
    # urdf = "arm/my_arm.urdf"          # relative to this file
    # tip = "tool0"                     # with urdf: the tool link (and base, locked, collision)

    [task]
    start_q_deg = [0, -30, 0, 60, 0, 90, 0]   # the start pose is the tool's pose there
    goal_position = [0.45, 0.25, 0.35]        # m, with goal_rpy_deg; or goal_q_deg = [...]
    goal_rpy_deg = [180, 0, 0]
    t_final = 2.0                             # s
    limits = ["speed", "torque"]              # actuator limits that apply (joint limits always)

    [[obstacles]]
    kind = "sphere"
    center = [0.5, 0.1, 0.4]
    radius = 0.05

    [[obstacles]]
    kind = "capsule"
    start = [0.3, -0.2, 0.2]
    end = [0.3, 0.2, 0.2]
    radius = 0.03

    [[obstacles]]
    kind = "box"                        # a table top, a wall, a shelf board
    center = [0.4, 0.55, 0.3]
    size = [0.6, 0.02, 0.6]             # edge lengths along the box's own axes (m)
    rpy_deg = [0, 0, 0]                 # optional: its orientation (and radius: a rounding)

What the file leaves out is chosen as for the Panda (docs/panda.md): the paper's gains scaled
by 40 s / ``t_final`` (``kp`` = 3·40/t_f, ``k_null`` = −0.1·40/t_f: the IK's error decay and the
null-space drift are then the same over the motion; ``[task]`` may set ``kp`` and ``k_null``),
the period bounds 25 to 250 times ``t_final`` (as the paper's 10³–10⁴ s for 40 s), the URDF's
own joint limits, and ``limits`` = every actuator limit the arm's data has. ``n_steps`` may be
set in ``[task]``; the other planning settings keep their defaults and any of them can be
overridden as a problem option, as for the built-in problems.

The problem's identity (its run keys) holds every resolved setting, and the file's canonical
content (the parsed values, not its layout or comments) together with the arm's source (the
URDF's and its meshes' SHA-256) is the plug-in source hash. A bad file raises
:class:`CellError` naming the key, the value and what is allowed.
"""

from __future__ import annotations

import hashlib
import json
import math
import tomllib
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from .planning.settings import Box, CapsuleObstacle, PlanningSettings, Sphere
from .robot.model import RobotModel

#: a problem name that ends so is a cell file
SUFFIX = ".toml"
#: the keys of each table of a cell file
TOP_KEYS = ("name", "description", "arm", "task", "obstacles")
ARM_KEYS = ("name", "urdf", "tip", "base", "locked", "collision")
TASK_KEYS = ("start_q_deg", "goal_position", "goal_rpy_deg", "goal_q_deg", "t_final", "limits",
             "n_steps", "kp", "k_null")  # fmt: skip
OBSTACLE_KEYS = {
    "sphere": ("kind", "center", "radius"),
    "capsule": ("kind", "start", "end", "radius"),
    "box": ("kind", "center", "size", "rpy_deg", "radius"),
}
LIMITS = ("speed", "torque")
#: the paper's gains, tuned for its 40 s motion, scaled to the cell's motion time
PAPER_T_FINAL, PAPER_KP, PAPER_K_NULL = 40.0, 3.0, -0.1


class CellError(ValueError):
    """A cell file that cannot become a problem; the message names the file, key and fix."""


@dataclass(frozen=True)
class Cell:
    """A read cell file: its problem ``name`` and ``description``, the arm, the planning
    settings, ``sha256``, the hash of its canonical content and the arm's source, and
    ``data``, the parsed file (what :mod:`problems.families.own` records of the arm)."""

    path: Path
    name: str
    description: str
    robot: RobotModel
    settings: PlanningSettings
    sha256: str
    data: dict[str, Any]


def is_cell_file(name: object) -> bool:
    """Whether a problem name is a cell file's path."""
    return isinstance(name, str) and name.endswith(SUFFIX)


def read_cell(path: str | Path) -> Cell:
    """The cell file at ``path``; :class:`CellError` for a missing or bad file."""
    path = Path(path)
    where = str(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise CellError(f"cell file {where!r} cannot be read ({exc.strerror})") from None
    except tomllib.TOMLDecodeError as exc:
        raise CellError(f"cell file {where!r} is not valid TOML: {exc}") from None
    _only(where, "the file", data, TOP_KEYS)
    arm = _table(where, data, "arm")
    task = _table(where, data, "task")
    robot = _robot(where, path.parent, arm)
    settings = _settings(where, robot, task, data.get("obstacles", []))
    robot = _with_limits(where, robot, task.get("limits", list(LIMITS)))
    name = data.get("name", path.stem)
    if not isinstance(name, str) or not name:
        raise CellError(f"{where}: name = {name!r}; give a non-empty string")
    description = str(data.get("description", f"cell file {path.name}: {robot.name}"))
    canonical = json.dumps({"cell": data, "arm": robot.source or robot.name}, sort_keys=True)
    digest = hashlib.sha256(canonical.encode()).hexdigest()
    return Cell(path, name, description, robot, settings, digest, data)


def cell_arm(where: str, folder: Path, arm: dict[str, Any], limits: Any) -> RobotModel:
    """The arm an ``[arm]`` table describes (a ``urdf`` relative to ``folder``) with only the
    actuator ``limits`` it names; :class:`CellError` naming ``where`` for a bad table."""
    return _with_limits(where, _robot(where, folder, arm), limits)


def problem_entry(cell: Cell) -> tuple[Any, dict[str, Any]]:
    """The factory and registry facts of the cell's problem, as a built-in robot problem's:
    its planning settings are the defaults of its options."""
    from ._builtins import EVALUATOR_OPTIONS, GRAPH, _planning_factory
    from .planning.problem import ROBOT_OBJECTIVES, default_options
    from .scenes import Scene

    scene = Scene(cell.name, cell.description, lambda: cell.robot, cell.settings)
    facts = {
        "description": cell.description,
        "options": default_options(cell.settings),
        "objectives": ROBOT_OBJECTIVES,
        "execution_options": EVALUATOR_OPTIONS,
        "tags": ("robot", GRAPH),
    }
    return _planning_factory(scene), facts


def _only(where: str, what: str, table: dict[str, Any], allowed: tuple[str, ...]) -> None:
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise CellError(
            f"{where}: {what} has no key {', '.join(map(repr, unknown))}; "
            f"allowed: {', '.join(allowed)}"
        )


def _table(where: str, data: dict[str, Any], key: str) -> dict[str, Any]:
    table = data.get(key)
    if not isinstance(table, dict):
        raise CellError(f"{where}: a [{key}] table is required")
    return table


def _robot(where: str, folder: Path, arm: dict[str, Any]) -> RobotModel:
    _only(where, "[arm]", arm, ARM_KEYS)
    if ("name" in arm) == ("urdf" in arm):
        raise CellError(
            f"{where}: [arm] needs name (a registered arm) or urdf (with tip), not both"
        )
    try:
        if "name" in arm:
            from .robot import registry

            extra = sorted(set(arm) - {"name"})
            if extra:
                raise CellError(f"{where}: [arm] {', '.join(extra)} belong to urdf, not to name")
            return registry.arm(str(arm["name"]))
        from .robot.urdf import load_urdf

        if "tip" not in arm:
            raise CellError(f'{where}: [arm] urdf needs tip = "<the tool link>"')
        locked = arm.get("locked", {})
        if not isinstance(locked, dict):
            raise CellError(f"{where}: [arm] locked = {locked!r}; give a table joint = value")
        return load_urdf(
            folder / str(arm["urdf"]),
            str(arm["tip"]),
            base_link=arm.get("base"),
            locked={str(k): float(v) for k, v in locked.items()},
            collision=str(arm.get("collision", "auto")),
        )
    except CellError:
        raise
    except ValueError as exc:  # an unknown arm, a URDF the loader refuses
        raise CellError(f"{where}: [arm]: {exc}") from None


def _vector(where: str, key: str, value: Any, n: int) -> tuple[float, ...]:
    if (
        not isinstance(value, list)
        or len(value) != n
        or not all(isinstance(v, int | float) and math.isfinite(v) for v in value)
    ):
        raise CellError(f"{where}: {key} = {value!r}; give {n} finite numbers")
    return tuple(float(v) for v in value)


def _pose(
    robot: RobotModel, q_deg: tuple[float, ...]
) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The tool's position (m) and RPY (deg) at joint angles ``q_deg``."""
    import casadi as ca
    import numpy as np

    from .robot.kinematics import kinematics_function, matrix_to_rpy

    rot, pos, _ = kinematics_function(robot)(np.deg2rad(q_deg))
    position = tuple(float(v) for v in np.array(pos)[:, -1])
    rpy = np.rad2deg(np.array(matrix_to_rpy(ca.DM(np.array(rot)[:, -3:]))).ravel())
    return position, tuple(float(v) for v in rpy)


def _settings(
    where: str, robot: RobotModel, task: dict[str, Any], obstacles: Any
) -> PlanningSettings:
    _only(where, "[task]", task, TASK_KEYS)
    n = robot.n_joints
    if "start_q_deg" not in task:
        raise CellError(
            f"{where}: [task] start_q_deg (the {n} joint angles at the start, deg) is required"
        )
    start_q = _vector(where, "[task] start_q_deg", task["start_q_deg"], n)
    if "goal_q_deg" in task:
        if "goal_position" in task or "goal_rpy_deg" in task:
            raise CellError(
                f"{where}: [task] give goal_q_deg or goal_position + goal_rpy_deg, not both"
            )
        goal_position, goal_rpy = _pose(
            robot, _vector(where, "[task] goal_q_deg", task["goal_q_deg"], n)
        )
    elif "goal_position" in task and "goal_rpy_deg" in task:
        goal_position = _vector(where, "[task] goal_position", task["goal_position"], 3)
        goal_rpy = _vector(where, "[task] goal_rpy_deg", task["goal_rpy_deg"], 3)
    else:
        raise CellError(f"{where}: [task] needs goal_q_deg, or goal_position (m) and goal_rpy_deg")
    t_final = task.get("t_final")
    if not (isinstance(t_final, int | float) and math.isfinite(t_final) and t_final > 0):
        raise CellError(f"{where}: [task] t_final = {t_final!r}; give the motion time in s, > 0")
    scale = PAPER_T_FINAL / float(t_final)
    start_position, start_rpy = _pose(robot, start_q)
    values: dict[str, Any] = {
        "t_final": float(t_final),
        "kp": float(task.get("kp", PAPER_KP * scale)),
        "k_null": float(task.get("k_null", PAPER_K_NULL * scale)),
        "start_position": start_position,
        "start_rpy_deg": start_rpy,
        "goal_position": goal_position,
        "goal_rpy_deg": goal_rpy,
        "q_init_deg": start_q,
        "joint_limits_deg": None,
        "period_bounds": (25.0 * float(t_final), 250.0 * float(t_final)),
        "obstacles": _obstacles(where, obstacles),
    }
    if "n_steps" in task:
        values["n_steps"] = task["n_steps"]
    try:
        return replace(PlanningSettings(), **values)
    except (TypeError, ValueError) as exc:  # the declared settings' own rules
        raise CellError(f"{where}: [task]: {exc}") from None


def _obstacles(where: str, items: Any) -> tuple[Sphere | CapsuleObstacle | Box, ...]:
    if not isinstance(items, list):
        raise CellError(f"{where}: obstacles must be [[obstacles]] tables")
    out: list[Sphere | CapsuleObstacle | Box] = []
    for k, item in enumerate(items):
        at = f"[[obstacles]] {k + 1}"
        kind = item.get("kind") if isinstance(item, dict) else None
        if kind not in OBSTACLE_KEYS:
            raise CellError(
                f"{where}: {at}: kind = {kind!r}; use one of {', '.join(OBSTACLE_KEYS)}"
            )
        _only(where, at, item, OBSTACLE_KEYS[kind])
        if kind == "box":  # edge lengths, an orientation, and a rounding radius that may be 0
            radius = item.get("radius", 0.0)
            if not (isinstance(radius, int | float) and math.isfinite(radius) and radius >= 0):
                raise CellError(f"{where}: {at}: radius = {radius!r}; give a rounding in m, >= 0")
            size = _vector(where, f"{at} size", item.get("size"), 3)
            if min(size) <= 0:
                raise CellError(f"{where}: {at}: size = {list(size)}; edge lengths must be > 0 (m)")
            rpy = _vector(where, f"{at} rpy_deg", item.get("rpy_deg", [0, 0, 0]), 3)
            centre = _vector(where, f"{at} center", item.get("center"), 3)
            out.append(Box(centre, size, rpy, float(radius)))  # type: ignore[arg-type]
            continue
        radius = item.get("radius")
        if not (isinstance(radius, int | float) and math.isfinite(radius) and radius > 0):
            raise CellError(f"{where}: {at}: radius = {radius!r}; give a radius in m, > 0")
        if kind == "sphere":
            out.append(Sphere(_vector(where, f"{at} center", item.get("center"), 3), float(radius)))  # type: ignore[arg-type]
        else:
            a = _vector(where, f"{at} start", item.get("start"), 3)
            b = _vector(where, f"{at} end", item.get("end"), 3)
            out.append(CapsuleObstacle(a, b, float(radius)))  # type: ignore[arg-type]
    return tuple(out)


def _with_limits(where: str, robot: RobotModel, limits: Any) -> RobotModel:
    """The arm with only the actuator limits ``limits`` names (the others lifted)."""
    if not isinstance(limits, list) or not set(limits) <= set(LIMITS):
        raise CellError(f"{where}: [task] limits = {limits!r}; a list of {', '.join(LIMITS)}")
    joints = tuple(
        replace(
            j,
            velocity_max=j.velocity_max if "speed" in limits else math.inf,
            effort_max=j.effort_max if "torque" in limits else math.inf,
        )
        for j in robot.joints
    )
    return replace(robot, joints=joints)
