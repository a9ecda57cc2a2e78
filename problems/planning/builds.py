"""What a trajectory problem builds, once per process and graph: the batch evaluator (or the
trace function), the rollout graph and its compiled Jacobian. A problem asks :func:`memo`
with its graph key (the robot's data, every setting but the scene's numbers, the obstacle
signature), so a new scene of a known signature costs no build."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

if TYPE_CHECKING:
    import casadi as ca

    from ..robot.model import RobotModel
    from .scene import SceneLayout
    from .settings import PlanningSettings

T = TypeVar("T")

#: this process's built evaluators, trace functions, graphs and Jacobians, by key
_BUILT: dict[tuple[Any, ...], Any] = {}


def memo(key: tuple[Any, ...], make: Callable[[], T]) -> T:
    """The object built for ``key`` in this process, made by ``make()`` the first time."""
    if key not in _BUILT:
        _BUILT[key] = make()
    built: T = _BUILT[key]
    return built


def evaluator(
    robot: RobotModel,
    settings: PlanningSettings,
    scene: SceneLayout,
    trace: bool,
    backend: Any,
    threads: int | None,
    cache_dir: Path | None,
    lanes: int | None,
) -> Any:
    """The batch evaluator of the rollout (``trace=False``), or the trace function itself."""
    from .compiled import BatchEvaluator
    from .rollout import build_rollout

    function = build_rollout(robot, settings, trace=trace, scene=scene).function
    return function if trace else BatchEvaluator(function, backend, threads, cache_dir, lanes)


def graph(robot: RobotModel, settings: PlanningSettings, scene: SceneLayout) -> ca.Function:
    """The rollout ``xp (12 + n_p) -> F, G`` as a CasADi function."""
    from .rollout import build_rollout

    function: ca.Function = build_rollout(robot, settings, scene=scene).function
    return function


def jacobian(rollout: ca.Function, n_p: int, backend: Any, cache_dir: Path | None) -> ca.Function:
    """``xp (12 + n_p) -> J ((3+m)×12)`` of ``rollout``, in reverse mode, compiled to C and
    cached on disk like the evaluator (in CasADi's virtual machine for ``backend="vm"``, or
    with one warning when there is no C compiler)."""
    import casadi as ca

    from .rollout import N_VAR
    from .toolchain import CompilerUnavailable, compile_function, warn_once

    x, p = ca.MX.sym("x", N_VAR), ca.MX.sym("p", n_p)
    # ad_weight 1: reverse mode, measured 13.6x one F,G in the VM against 21x forward
    inner = ca.Function(
        "fg", [x, p], [ca.vertcat(*rollout(ca.vertcat(x, p)))],
        {"ad_weight": 1, "ad_weight_sp": 1},
    )  # fmt: skip
    xp = ca.MX.sym("xp", N_VAR + n_p)
    xs, ps = ca.vertsplit(xp, [0, N_VAR, N_VAR + n_p])
    x2, p2 = ca.MX.sym("x", N_VAR), ca.MX.sym("p", n_p)
    jac = ca.Function("jac_inner", [x2, p2], [ca.jacobian(inner(x2, p2), x2)])
    built = ca.Function("rollout_jacobian", [xp], [jac(xs, ps)])
    if backend != "vm":
        try:
            library = compile_function(built, cache_dir)
            built = ca.external(built.name(), str(library.path))
        except CompilerUnavailable as exc:
            if backend == "compiled":
                raise
            warn_once(
                "no C compiler (jacobian)",
                f"{exc}; evaluating the Jacobian with CasADi's virtual machine instead "
                "(same numbers, slower). Install gcc or set $CC to compile.",
            )
    return built
