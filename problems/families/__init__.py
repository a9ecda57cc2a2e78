"""Seeded families of trajectory-planning instances for both arms and the frozen suites drawn
from them (docs/suite.md): :mod:`.geometry` places a family's obstacles, :mod:`.instances`
draws and measures an instance, :mod:`.suite` freezes, verifies and registers the suites."""

from __future__ import annotations

from .geometry import ARMS, FAMILIES, TIER_BANDS, TIERS, nominal, signature
from .instances import DRAW_LIMIT, N_SAMPLES, straight_path
from .suite import (
    SUITE_FILES,
    Instance,
    build_problem,
    get_instance,
    instance_ids,
    load_suite,
    register_trajectory_suites,
)

__all__ = [
    "ARMS",
    "DRAW_LIMIT",
    "FAMILIES",
    "N_SAMPLES",
    "SUITE_FILES",
    "TIERS",
    "TIER_BANDS",
    "Instance",
    "build_problem",
    "get_instance",
    "instance_ids",
    "load_suite",
    "nominal",
    "register_trajectory_suites",
    "signature",
    "straight_path",
]
