"""The built-in problems (registered once, when ``problems`` is imported)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ._registry import REGISTRY, register
from ._suite_registry import REGISTRY as SUITES
from ._suite_registry import SuiteMember, register_suite
from .planning.problem import (
    ROBOT_OBJECTIVES,
    TrajectoryProblem,
    default_options,
    evaluator_options,
)
from .planning.settings_io import settings_from_options
from .scenes import SCENES, Scene
from .suites import HAS_FRONT, suite_definitions, suite_entries

#: the tag of a problem that offers its CasADi graph (casadi_function, casadi_jacobian):
#: what a derivative-based optimiser (algorithms.gradient) needs
GRAPH = "graph"

#: options of the compiled evaluator: they change how, never what, is computed
EVALUATOR_OPTIONS = tuple(evaluator_options())


def _planning_factory(scene: Scene) -> Callable[..., TrajectoryProblem]:
    def factory(**options: Any) -> TrajectoryProblem:
        evaluator = {k: options.pop(k) for k in EVALUATOR_OPTIONS if k in options}
        settings = settings_from_options(options, scene.settings)
        return TrajectoryProblem(scene.arm(), settings, name=scene.name, **evaluator)

    return factory


def register_builtins() -> None:
    """Register the robot problems of :mod:`problems.scenes`, pymoo's test problems and
    their suites (:mod:`problems.suites`), and the frozen suites of robot instances
    (:mod:`problems.families`, e.g. ``trajectory-v1``)."""
    for scene in SCENES:
        register(
            scene.name,
            _planning_factory(scene),
            description=scene.description,
            options=default_options(scene.settings),
            objectives=ROBOT_OBJECTIVES,
            execution_options=EVALUATOR_OPTIONS,
            tags=("robot", GRAPH),
        )
    for name, factory, description, options in suite_entries():
        register(
            name,
            factory,
            description=description,
            options=options,
            analytic_front=name in HAS_FRONT,
            tags=("test-suite",),
        )
    for suite, description, members in suite_definitions():
        register_suite(suite, [SuiteMember(m, {}) for m in members], description=description)
    from .families import register_trajectory_suites  # the frozen suites of robot instances

    register_trajectory_suites(_with_graph_tag, register_suite)


def _with_graph_tag(name: str, factory: Callable[..., Any], **facts: Any) -> Any:
    """``register`` that adds the ``graph`` tag to a robot problem (every robot problem is a
    :class:`TrajectoryProblem`, which offers its graph)."""
    tags = tuple(facts.pop("tags", ()))
    if "robot" in tags and GRAPH not in tags:
        tags += (GRAPH,)
    return register(name, factory, tags=tags, **facts)


_loaded = False


def _register_builtins_once() -> None:
    """:func:`register_builtins`, once per process, whichever registry is read first."""
    global _loaded
    if not _loaded:
        _loaded = True
        register_builtins()


# registered when a registry is first read, not on import: importing ``problems`` registers
# nothing
REGISTRY.register_later(_register_builtins_once)
SUITES.register_later(_register_builtins_once)
