"""The scene of a trajectory problem as the rollout's graph sees it: obstacles, start and goal
pose, initial joint angles (docs/spec.md §2, §5).

:class:`ObstacleTerms` is one obstacle in the graph: its kind (``"sphere"`` or ``"capsule"``),
its points (3×1 each: the centre, or the axis' start and end, m) and its radius (m), either as
constants of the settings (:func:`constant_obstacles`, the graph of a scene baked into its
source) or as slices of a run-time parameter vector.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from .settings import CapsuleObstacle, PlanningSettings, Sphere

#: The obstacle kinds of a scene, by class.
KINDS: dict[type, str] = {Sphere: "sphere", CapsuleObstacle: "capsule"}


@dataclass(frozen=True)
class ObstacleTerms:
    """One obstacle in the graph: ``kind``, ``points`` (``(center,)`` or ``(start, end)``, each
    a 3×1 SX, m) and ``radius`` (m, a float or a 1×1 SX)."""

    kind: str
    points: tuple[Any, ...]
    radius: Any


def obstacle_signature(settings: PlanningSettings) -> tuple[str, ...]:
    """The kinds of the obstacles in order, e.g. ``("sphere", "capsule")``."""
    return tuple(KINDS[type(obs)] for obs in settings.obstacles)


def constant_obstacles(settings: PlanningSettings) -> list[ObstacleTerms]:
    """The obstacles of ``settings`` as SX constants (their numbers in the generated source)."""
    out = []
    for obs in settings.obstacles:
        if isinstance(obs, Sphere):
            points: tuple[Any, ...] = (ca.SX(np.asarray(obs.center, dtype=float)),)
        else:
            points = (
                ca.SX(np.asarray(obs.start, dtype=float)),
                ca.SX(np.asarray(obs.end, dtype=float)),
            )
        out.append(ObstacleTerms(KINDS[type(obs)], points, obs.radius))
    return out
