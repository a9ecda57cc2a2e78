"""Drawing and measuring the instances of a family (docs/suite.md, "Instances and tiers").

An instance is the first attempt of its own random stream that passes the acceptance checks.
The stream is ``numpy.random.Generator(PCG64(seed))`` with the seed a SHA-256 of
``"<suite>/<arm>/<family>/<tier>/<index>"`` (never Python's salted ``hash``), and every attempt
takes the same numbers from it: the scene's uniforms, the size's uniform, then the random
decision vectors it is measured on, so any attempt can be replayed without evaluating the
ones before it.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..planning.problem import NONFINITE_PENALTY, TrajectoryProblem
from ..planning.settings import PlanningSettings
from ..robot.model import RobotModel
from .geometry import ARMS, FAMILIES, TIER_BANDS, ArmTask, scene

#: random decision vectors each instance is measured on
N_SAMPLES = 400
#: attempts per instance before the generator gives up
DRAW_LIMIT = 60
#: feasible random ξ an instance needs (enough for the rank correlations to mean something)
MIN_FEASIBLE = 5


def straight_path(problem: TrajectoryProblem | PlanningSettings) -> np.ndarray:
    """The decision vector of the (nearly) straight Cartesian path: every coordinate with the
    same period 125·t_f (the paper's 5000 s for t_f = 40 s) and phase −π/2, so all six share one
    time law that is linear to first order in ω·t_f. Shape (12,)."""
    settings = problem if isinstance(problem, PlanningSettings) else problem.settings
    return np.r_[np.full(6, 125.0 * settings.t_final), np.full(6, -np.pi / 2)]


def seed_of(suite: str, arm: str, family: str, tier: str, index: int) -> int:
    """The instance's stream seed: the first 16 bytes of SHA-256 of its path, as an integer."""
    text = f"{suite}/{arm}/{family}/{tier}/{index}".encode()
    return int.from_bytes(hashlib.sha256(text).digest()[:16], "big")


@dataclass(frozen=True)
class Attempt:
    """One attempt of an instance's stream: its settings, the random ξ (N_SAMPLES, 12) and
    the uniforms the scene was made of (``u`` and ``offset_u``, :func:`~.geometry.scene`)."""

    number: int
    settings: PlanningSettings
    x: np.ndarray
    u: np.ndarray
    offset_u: float


def attempts(
    suite: str, arm: str, family: str, tier: str, index: int, task: ArmTask | None = None
) -> Iterator[Attempt]:
    """The instance's attempts 1, 2, … (endless; the caller stops). ``task`` is the arm's task
    (default: the built-in arm ``arm``'s); ``arm`` names it in the stream's seed."""
    task = ARMS[arm] if task is None else task
    rng = np.random.Generator(np.random.PCG64(seed_of(suite, arm, family, tier, index)))
    n_params = 4 + FAMILIES[family].n_params
    base = task.settings
    (t_lo, t_hi), (p_lo, p_hi) = base.period_bounds, base.phase_bounds
    xl = np.r_[np.full(6, t_lo), np.full(6, p_lo)]
    xu = np.r_[np.full(6, t_hi), np.full(6, p_hi)]
    number = 0
    while True:
        number += 1
        u = rng.random(n_params)
        offset_u = float(rng.random())
        x = rng.uniform(xl, xu, (N_SAMPLES, 12))
        yield Attempt(number, scene(task, family, u, offset_u, tier), x, u, offset_u)


def measure(problem: TrajectoryProblem, x: np.ndarray) -> dict[str, Any]:
    """The recorded figures of a scene on the random ξ ``x`` (n, 12): collision-free fraction
    (d_min > 0 as the problem judges it: G[:, 0] <= 0), feasible
    fraction (all G <= 0), the straight path's d_min (m), g2 (joint limits) and g3 (final pose),
    and the
    Spearman rank correlations of f1, f2, f3 over the feasible ξ (None with fewer than
    MIN_FEASIBLE)."""
    from scipy.stats import spearmanr

    f, g = problem.evaluate(np.vstack([x, straight_path(problem)]), return_values_of=["F", "G"])
    f, g, g_straight = f[:-1], g[:-1], g[-1]
    feasible = (g <= 0).all(axis=1)
    rho = None
    if feasible.sum() >= MIN_FEASIBLE:
        corr = spearmanr(f[feasible]).statistic
        rho = {"f1_f2": float(corr[0, 1]), "f1_f3": float(corr[0, 2]), "f2_f3": float(corr[1, 2])}
    return {
        "free_fraction": float((g[:, 0] <= 0).mean()),
        "feasible_fraction": float(feasible.mean()),
        "feasible_count": int(feasible.sum()),
        "straight_d_min": float(-g_straight[0]),
        "straight_g2": float(g_straight[1]),
        "straight_g3": float(g_straight[2]),
        "rank_correlations": rho,
        "samples": len(x),
    }


def rejection(figures: dict[str, Any], tier: str) -> str | None:
    """Why an attempt fails the acceptance checks (docs/suite.md), or None if it passes."""
    lo, hi = TIER_BANDS[tier]
    straight = [figures[k] for k in ("straight_d_min", "straight_g2", "straight_g3")]
    if not all(np.isfinite(v) and abs(v) < NONFINITE_PENALTY for v in straight):
        return "the straight path's rollout is not finite (IK divergence)"
    if figures["straight_d_min"] >= 0:
        return f"the straight path does not collide (d_min {figures['straight_d_min']:+.4f} m)"
    if figures["straight_g2"] > 0 or figures["straight_g3"] > 0:
        return (
            f"the straight path leaves the joint limits (g2 {figures['straight_g2']:+.3g}) or "
            f"misses the goal (g3 {figures['straight_g3']:+.3g})"
        )
    if figures["feasible_count"] < MIN_FEASIBLE:
        return f"only {figures['feasible_count']} of {figures['samples']} random ξ are feasible"
    rho = figures["rank_correlations"]
    if rho is None or not all(np.isfinite(v) for v in rho.values()):
        return "the rank correlations are undefined"
    if not lo <= figures["free_fraction"] <= hi:
        return f"collision-free fraction {figures['free_fraction']:.1%} is outside {tier}'s {lo:.0%}–{hi:.0%}"
    return None


def recorded(figures: dict[str, Any], draws: int) -> dict[str, Any]:
    """The figures stored with an instance (those the checks need are kept too)."""
    return {**figures, "draws": draws}


#: how an attempt becomes a scene and its figures: (attempt, the arm, the evaluator options)
Settle = Callable[[Attempt, RobotModel, dict[str, Any]], tuple[PlanningSettings, dict[str, Any]]]


def measured(
    attempt: Attempt, robot: RobotModel, evaluator: dict[str, Any]
) -> tuple[PlanningSettings, dict[str, Any]]:
    """trajectory-v1's way: the attempt's own scene, measured on its random ξ."""
    problem = TrajectoryProblem(robot, attempt.settings, name="draw", **evaluator)
    return attempt.settings, measure(problem, attempt.x)


def draw(
    suite: str,
    arm: str,
    family: str,
    tier: str,
    index: int,
    task: ArmTask | None = None,
    settle: Settle = measured,
    remedy: str = "change the family's size range for this tier in a new suite version",
    **evaluator: Any,
) -> tuple[PlanningSettings, dict[str, Any]]:
    """The instance: its settings and recorded figures (``task`` as for :func:`attempts`;
    ``settle`` turns each attempt into its scene and figures, by default :func:`measured`).
    Raises ``RuntimeError`` naming the instance, the limit and ``remedy`` when no attempt of
    DRAW_LIMIT passes."""
    task = ARMS[arm] if task is None else task
    robot = task.build()
    last = ""
    for attempt in attempts(suite, arm, family, tier, index, task):
        if attempt.number > DRAW_LIMIT:
            raise RuntimeError(
                f"{suite}: no attempt at {arm}/{family}/{tier}/{index} passed the acceptance "
                f"checks within the draw limit of {DRAW_LIMIT} (last: {last}); {remedy}"
            )
        settings, figures = settle(attempt, robot, evaluator)
        reason = rejection(figures, tier)
        if reason is None:
            return settings, recorded(figures, attempt.number)
        last = reason
    raise AssertionError("unreachable")  # pragma: no cover


def replay(suite: str, arm: str, family: str, tier: str, index: int, number: int) -> Attempt:
    """Attempt ``number`` of the instance's stream, without evaluating the ones before."""
    for attempt in attempts(suite, arm, family, tier, index):
        if attempt.number == number:
            return attempt
    raise AssertionError("unreachable")  # pragma: no cover


def remeasure(
    suite: str, ident: str, spec_settings: PlanningSettings, draws: int, **evaluator: Any
) -> dict[str, Any]:
    """The figures of a frozen instance measured again: its accepted attempt replayed from the
    stream (whose scene must be the stored one, else ``ValueError``) and evaluated."""
    arm, family, tier, index = ident.split("/")
    attempt = replay(suite, arm, family, tier, int(index), draws)
    if attempt.settings != spec_settings:
        raise ValueError(
            f"{suite} {ident}: the generator's attempt {draws} is not the stored scene; the "
            "generator changed, which needs a new suite version"
        )
    problem = TrajectoryProblem(ARMS[arm].build(), attempt.settings, name=suite, **evaluator)
    return recorded(measure(problem, attempt.x), draws)
