"""The scene families: a nominal task per arm and the rule that places a family's obstacles
relative to the straight tool path of an instance (docs/suite.md, "Families").

Every family is defined for both arms by the same rule in the frame of the instance's straight
tool path start → goal: ``d`` the unit direction of the path, ``h`` the horizontal unit vector
across it (``ez × d``) and ``u = d × h`` the "up" normal. The random tool paths of the decision
vector stay, to first order, in the axis-aligned box between start and goal, so an obstacle on
the segment blocks a share of them that grows as its surface comes closer to the path: the
tiers differ in that offset.
Lengths are in units of the arm's reach scale (its nominal start–goal distance), so one rule
serves the 2 m moves of the paper's arm and the 0.56 m moves of the Panda. Units: m, deg.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np

from ..planning.settings import CapsuleObstacle, PlanningSettings, Sphere
from ..robot.arms import panda_arm, paper_arm
from ..robot.model import RobotModel
from ..scenes import PANDA_SETTINGS

Obstacle = Sphere | CapsuleObstacle

#: tiers and the collision-free fraction band (lower, upper) each must measure. Lower than
#: the issue's first guess (40–70, 15–40, 3–15 %) because the measurements force it: the random
#: tool paths stay close to the straight one, so an obstacle that the straight path touches
#: at all already blocks over 40 % of them (at most 57 % of 400 stayed free on the paper's arm,
#: 44 % on the Panda, docs/suite.md "Tiers")
TIER_BANDS: dict[str, tuple[float, float]] = {
    "easy": (0.25, 0.60),
    "medium": (0.10, 0.25),
    "hard": (0.03, 0.10),
}
TIERS: tuple[str, ...] = tuple(TIER_BANDS)

#: decimals kept of a drawn length (m) and angle (deg): 0.1 mm and 0.01°, so the frozen
#: specification is short, readable and exact in any language's float parser
_M_DECIMALS = 4
_DEG_DECIMALS = 2


@dataclass(frozen=True)
class ArmTask:
    """An arm and its nominal task: start = FK(q_init) (fixed, as the problem checks), the
    goal drawn around ``settings.goal_position`` within ±``goal_offset`` (m, per coordinate)
    and its yaw within ±``yaw_offset_deg``; obstacles sit within ±60° of the direction ``side_deg`` across the path (from ``h`` towards ``u``), the
    side away from the arm's own links, so that the obstacle blocks the tool's way and not
    the arm's body alone."""

    name: str
    build: Callable[[], RobotModel]
    settings: PlanningSettings
    goal_offset: float
    yaw_offset_deg: float
    side_deg: float
    #: the offset ranges by family and tier, for an arm whose ranges the families do not
    #: hold (``bench suite generate``'s, :mod:`.own`); None: the family's own for this arm
    offsets: Mapping[str, Mapping[str, tuple[float, float]]] | None = None

    @property
    def scale(self) -> float:
        """The nominal start–goal distance (m): the unit of the families' lengths."""
        s = self.settings
        return float(np.linalg.norm(np.subtract(s.goal_position, s.start_position)))


def _paper_arm() -> RobotModel:
    return paper_arm("paper")


ARMS: dict[str, ArmTask] = {
    # the paper's task (docs/spec.md §9); its forearm comes
    # up to the tool from below, so spheres go above the path
    "paper": ArmTask("paper", _paper_arm, PlanningSettings(), 0.10, 10.0, 90.0),
    # the Panda's pick-and-place (docs/panda.md); the hand is above the tool point, so spheres go below the path (objects on the table)
    "panda": ArmTask("panda", panda_arm, PANDA_SETTINGS, 0.03, 10.0, -90.0),
}


@dataclass(frozen=True)
class Family:
    """A family: ``kinds`` is its obstacle signature; ``n_params`` uniforms in [0, 1) drawn per
    attempt become the obstacles by ``place(frame, u, offset)``, with ``offset`` (how far the
    obstacle's surface stays from the straight tool path, a fraction of the arm's scale,
    negative: it reaches across the path) drawn from ``offsets[arm][tier]``. The ranges were
    found by measuring the collision-free fraction against the offset (docs/suite.md); the
    tier's band check, not the range, decides."""

    name: str
    description: str
    kinds: tuple[str, ...]
    n_params: int
    place: Callable[[PathFrame, np.ndarray, float], tuple[Obstacle, ...]]
    offsets: dict[str, dict[str, tuple[float, float]]]


@dataclass(frozen=True)
class PathFrame:
    """The straight tool path start → goal (m) and its frame (unit vectors d, h, u)."""

    start: np.ndarray
    goal: np.ndarray
    scale: float
    side_deg: float

    @property
    def d(self) -> np.ndarray:
        v = self.goal - self.start
        return v / np.linalg.norm(v)

    @property
    def h(self) -> np.ndarray:
        v = np.cross([0.0, 0.0, 1.0], self.d)
        return v / np.linalg.norm(v)

    @property
    def u(self) -> np.ndarray:
        return np.cross(self.d, self.h)

    def point(self, s: float) -> np.ndarray:
        """The point at fraction ``s`` of the path (m)."""
        return self.start + s * (self.goal - self.start)

    def across(self, angle: float) -> np.ndarray:
        """Unit vector across the path at ``angle`` (rad) from ``h`` towards ``u``."""
        return math.cos(angle) * self.h + math.sin(angle) * self.u

    def side(self, v: float) -> np.ndarray:
        """Unit vector across the path within ±60° of the arm's obstacle side, ``v`` in [0, 1)."""
        return self.across(math.radians(self.side_deg + 120.0 * (v - 0.5)))


def _m(v: Sequence[float] | np.ndarray) -> tuple[float, float, float]:
    return tuple(round(float(c), _M_DECIMALS) for c in v)  # type: ignore[return-value]


def _sphere(center: np.ndarray, radius: float) -> Sphere:
    return Sphere(_m(center), round(radius, _M_DECIMALS))


def _capsule(a: np.ndarray, b: np.ndarray, radius: float) -> CapsuleObstacle:
    return CapsuleObstacle(_m(a), _m(b), round(radius, _M_DECIMALS))


def _place_sphere(f: PathFrame, u: np.ndarray, offset: float) -> tuple[Obstacle, ...]:
    # one sphere of radius 0.10–0.20 scale beside the path's middle part, its surface
    # ``offset`` scale from the tool path, on the arm's obstacle side (ArmTask.side_deg)
    r = (0.10 + 0.10 * u[0]) * f.scale
    center = f.point(0.3 + 0.4 * u[1]) + (r + offset * f.scale) * f.side(u[2])
    return (_sphere(center, r),)


def _place_cluster(f: PathFrame, u: np.ndarray, offset: float) -> tuple[Obstacle, ...]:
    # three spheres of radius 0.05–0.10 scale spread along the path (at about 30, 50 and 70 %),
    # each in its own direction on the arm's obstacle side and its surface ``offset`` to 1.5 × ``offset``
    # scale from the tool path: the arm must weave between them
    out = []
    for k in range(3):
        a, b, c, e = u[4 * k : 4 * k + 4]
        r = (0.05 + 0.05 * a) * f.scale
        s = 0.3 + 0.2 * k + 0.1 * (b - 0.5)
        dist = r + offset * (1.0 + 0.5 * c) * f.scale
        out.append(_sphere(f.point(s) + dist * f.side(e), r))
    return tuple(out)


def _place_bar(f: PathFrame, u: np.ndarray, offset: float) -> tuple[Obstacle, ...]:
    # a bar of radius 0.03–0.06 scale and length 0.4–0.8 scale across the path's middle part
    # (a shelf or table edge), on the arm's obstacle side, its surface ``offset`` scale from
    # the tool path, turned up to ±30° from square to the path
    r = (0.03 + 0.03 * u[0]) * f.scale
    n = f.side(u[1])
    axis = np.cross(f.d, n)
    turn = math.radians(60.0 * (u[2] - 0.5))
    axis = math.cos(turn) * axis + math.sin(turn) * f.d
    half = (0.2 + 0.2 * u[3]) * f.scale
    center = f.point(0.3 + 0.4 * u[4]) + (r + offset * f.scale) * n
    return (_capsule(center - half * axis, center + half * axis, r),)


def _place_gap(f: PathFrame, u: np.ndarray, offset: float) -> tuple[Obstacle, ...]:
    # two posts of radius 0.03–0.05 scale pointing away from the path on the arm's obstacle
    # side, 0.3–0.5 scale long, a gap of 0.05–0.15 scale between their surfaces straddling
    # the path, their tips' surfaces ``offset`` scale from it along the side direction: a path
    # that bulges that way must thread the gap
    r = (0.03 + 0.02 * u[0]) * f.scale
    gap = (0.05 + 0.10 * u[1]) * f.scale
    n = f.side(u[2])
    m = np.cross(f.d, n)
    length = (0.3 + 0.2 * u[3]) * f.scale
    base = f.point(0.3 + 0.4 * u[4]) + (r + offset * f.scale) * n
    out = []
    for sign in (-1.0, 1.0):
        tip = base + sign * (0.5 * gap + r) * m
        out.append(_capsule(tip, tip + length * n, r))
    return tuple(out)


def _offsets(
    paper: tuple[tuple[float, float], ...], panda: tuple[tuple[float, float], ...]
) -> dict[str, dict[str, tuple[float, float]]]:
    return {
        "paper": dict(zip(TIERS, paper, strict=True)),
        "panda": dict(zip(TIERS, panda, strict=True)),
    }


FAMILIES: dict[str, Family] = {
    f.name: f
    for f in (
        Family(
            "sphere",
            "one sphere on the straight tool path",
            ("sphere",),
            3,
            _place_sphere,
            _offsets(
                ((0.035, 0.055), (0.005, 0.030), (-0.060, -0.010)),
                ((0.025, 0.035), (0.015, 0.025), (-0.040, 0.010)),
            ),
        ),
        Family(
            "cluster",
            "three spheres spread along the straight tool path",
            ("sphere", "sphere", "sphere"),
            12,
            _place_cluster,
            _offsets(
                ((0.035, 0.050), (0.010, 0.035), (-0.060, 0.000)),
                ((0.025, 0.040), (0.010, 0.025), (-0.040, 0.000)),
            ),
        ),
        Family(
            "bar",
            "a bar (shelf or table edge) across the straight tool path",
            ("capsule",),
            5,
            _place_bar,
            _offsets(
                ((0.040, 0.055), (0.010, 0.035), (-0.060, 0.000)),
                ((0.020, 0.035), (0.000, 0.030), (-0.030, 0.000)),
            ),
        ),
        Family(
            "gap",
            "two posts with a narrow gap between them beside the straight tool path",
            ("capsule", "capsule"),
            5,
            _place_gap,
            _offsets(
                ((0.010, 0.050), (-0.030, 0.010), (-0.060, -0.020)),
                ((0.000, 0.020), (-0.010, 0.010), (-0.050, -0.010)),
            ),
        ),
    )
}


def signature(obstacles: Sequence[Obstacle]) -> tuple[str, ...]:
    """The obstacle signature: the kinds in order."""
    return tuple("sphere" if isinstance(o, Sphere) else "capsule" for o in obstacles)


def scene(
    arm: str | ArmTask, family: str, u: np.ndarray, offset_u: float, tier: str
) -> PlanningSettings:
    """The settings of one drawn scene on ``arm`` (a built-in arm's name or any task): ``u``
    (3 + 1 + family.n_params uniforms in [0, 1): goal offset x, y, z, yaw, then the family's)
    and ``offset_u`` (a uniform mapped into the tier's offset range)."""
    task = ARMS[arm] if isinstance(arm, str) else arm
    ranges = FAMILIES[family].offsets[task.name] if task.offsets is None else task.offsets[family]
    lo, hi = ranges[tier]
    return scene_at(task, family, u, lo + (hi - lo) * offset_u)


def scene_at(task: ArmTask, family: str, u: np.ndarray, offset: float) -> PlanningSettings:
    """The scene of uniforms ``u`` (as :func:`scene`) with the obstacles' surfaces ``offset``
    (a fraction of the arm's scale) from the straight tool path."""
    s = task.settings
    goal = np.asarray(s.goal_position) + task.goal_offset * (2 * u[:3] - 1)
    roll, pitch, yaw = s.goal_rpy_deg
    yaw = yaw + task.yaw_offset_deg * (2 * u[3] - 1)
    goal_position = _m(goal)
    frame = PathFrame(
        np.asarray(s.start_position), np.asarray(goal_position), task.scale, task.side_deg
    )
    obstacles = FAMILIES[family].place(frame, u[4:], offset)
    return replace(
        s,
        goal_position=goal_position,
        goal_rpy_deg=(roll, pitch, round(yaw, _DEG_DECIMALS)),
        obstacles=obstacles,
    )


def nominal(arm: str | ArmTask, family: str) -> PlanningSettings:
    """The family's nominal scene on ``arm``: the nominal goal, every uniform at ½, the medium
    tier's middle offset."""
    n = 4 + FAMILIES[family].n_params
    return scene(arm, family, np.full(n, 0.5), 0.5, "medium")
