"""The calibration figures of a scene (docs/spec.md §9 for the paper's arm, docs/panda.md for
the Panda), measured on uniform random decision vectors: ``bench calibrate``; the slow tests
check them against the spec and the docs."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.stats import spearmanr

import problems
from problems.families import straight_path
from problems.planning.problem import TrajectoryProblem

#: docs/spec.md §9 calibration table (400 uniform ξ, seed 0, dt = 0.1 s, numpy reference).
SPEC_CALIBRATION: dict[str, dict[str, object]] = {
    "paper": {
        "collision_free": 0.615,
        "joint_limit_violation": 0.040,
        "d_min_quantiles": (-0.055, -0.052, 0.017, 0.045, 0.097),
        "home_clearance": 0.251,
        "straight_d_min": 0.021,
        "s2_d_min": 0.015,
        "s3_d_min": 0.010,
    },
    "paper-tight": {
        "collision_free": 0.330,
        "joint_limit_violation": 0.043,
        "d_min_quantiles": (-0.055, -0.050, -0.043, 0.018, 0.074),
        "home_clearance": 0.248,
        "straight_d_min": -0.033,
        "s2_d_min": -0.035,
        "s3_d_min": -0.042,
    },
}
#: docs/panda.md calibration table (400 uniform ξ, seed 0, N = 400), measured by this module.
PANDA_CALIBRATION: dict[str, dict[str, object]] = {
    "panda": {
        "collision_free": 0.3275,
        "joint_limit_violation": 0.0175,
        "speed_active": 0.1375,
        "torque_active": 0.0175,
        "straight_d_min": -0.0045,
    },
    "panda-shelf": {
        "collision_free": 0.1125,
        "joint_limit_violation": 0.0175,
        "speed_active": 0.1375,
        "torque_active": 0.0175,
        "straight_d_min": -0.0179,
    },
}
QUANTILES = (0.05, 0.25, 0.50, 0.75, 0.95)
#: The paper's Table 2 decision vectors.
PAPER_S2 = np.r_[
    np.array([3.58, 5.42, 5.87, 3.55, 8.01, 5.78]) * 1e3, [-1.59, -0.51, -1.58, 1.26, 0.64, -1.56]
]
PAPER_S3 = np.r_[
    np.array([3.29, 5.12, 6.80, 2.90, 8.05, 6.25]) * 1e3, [-1.39, -0.27, -1.57, 1.51, 0.86, -1.58]
]


def uniform_sample(problem: TrajectoryProblem, n: int, seed: int) -> np.ndarray:
    """n decision vectors uniform in the bounds from ``default_rng(seed)``, (n, 12)."""
    return np.random.default_rng(seed).uniform(problem.xl, problem.xu, (n, problem.n_var))


@dataclass
class Calibration:
    """Measured calibration figures of one variant, with bootstrap intervals."""

    variant: str
    n: int
    seed: int
    collision_free: float
    joint_limit_violation: float
    feasible: float
    nonfinite: int
    d_min_quantiles: tuple[float, ...]
    d_min_quantile_ci: tuple[tuple[float, float], ...]
    max_final_position_error_within_limits: float
    closest_link_counts: dict[str, int]
    home_clearance: float
    straight_d_min: float
    s2_d_min: float | None
    s3_d_min: float | None
    feasible_ranges: tuple[tuple[float, float], ...]
    speed_active: float | None = None
    torque_active: float | None = None
    rank_correlations: tuple[float, float, float] | None = None
    spec: dict[str, object] = field(default_factory=dict)

    def lines(self) -> list[str]:
        s = self.spec
        se = lambda p: np.sqrt(p * (1 - p) / self.n)  # noqa: E731
        q_spec = s.get("d_min_quantiles", ())
        source = "spec" if self.variant in SPEC_CALIBRATION else "docs"

        def ref(key: str, fmt: str) -> str:
            return f"{source} {format(s[key], fmt)}" if key in s else ""

        rows = [
            f"variant {self.variant}: {self.n} uniform ξ, seed {self.seed}, measured vs "
            + ("docs/spec.md §9" if self.variant in SPEC_CALIBRATION else "docs/panda.md"),
            f"  collision-free (d_min > 0)   {self.collision_free:6.1%}  {ref('collision_free', '6.1%')}  (±1 s.e. {se(self.collision_free):.1%})",
            f"  joint-limit violation        {self.joint_limit_violation:6.1%}  {ref('joint_limit_violation', '6.1%')}  (±1 s.e. {se(self.joint_limit_violation):.1%})",
            f"  feasible (all G <= 0)        {self.feasible:6.1%}   non-finite rollouts: {self.nonfinite}",
        ]
        for k, p in enumerate(QUANTILES):
            lo, hi = self.d_min_quantile_ci[k]
            ref_q = f"{source} {q_spec[k]:+.3f}" if k < len(q_spec) else ""  # type: ignore[arg-type,index]
            rows.append(
                f"  d_min {int(p * 100):2d}% quantile (m)      {self.d_min_quantiles[k]:+.3f}  {ref_q}  (95% bootstrap CI {lo:+.3f} .. {hi:+.3f})"
            )
        rows += [
            f"  closest link (count)         {self.closest_link_counts}",
            f"  max final position error, within limits: {self.max_final_position_error_within_limits * 1e3:.3f} mm (spec <= 0.35 mm)",
            f"  home clearance (m)           {self.home_clearance:+.3f}  {ref('home_clearance', '+.3f')}",
            f"  straight path d_min (m)      {self.straight_d_min:+.4f} {ref('straight_d_min', '+.3f')}",
        ]
        if self.s2_d_min is not None and self.s3_d_min is not None:
            rows.append(
                f"  paper S2, S3 d_min (m)       {self.s2_d_min:+.4f}, {self.s3_d_min:+.4f}  {ref('s2_d_min', '+.3f')}, {ref('s3_d_min', '+.3f')}"
            )
        if self.speed_active is not None and self.torque_active is not None:
            rows.append(
                f"  speed limit exceeded (g4 > 0) {self.speed_active:6.1%}   torque limit exceeded (g5 > 0) {self.torque_active:6.1%}"
            )
        rows.append(
            "  feasible f1 / f2 / f3 ranges "
            + " / ".join(f"{lo:.3g}–{hi:.3g}" for lo, hi in self.feasible_ranges)
        )
        if self.rank_correlations is not None:
            r12, r13, r23 = self.rank_correlations
            rows.append(
                f"  Spearman ρ on the feasible ξ  f1-f2 {r12:+.2f}  f1-f3 {r13:+.2f}  f2-f3 {r23:+.2f}"
            )
        return rows


def calibrate(
    variant: str = "paper", n: int = 400, seed: int = 0, n_steps: int | None = None
) -> Calibration:
    """Measure the calibration figures of robot problem ``variant`` on ``n`` uniform random ξ
    (docs/spec.md §9; the paper's S2 and S3 only on the paper's arm, g4/g5 only with actuator
    limits)."""
    steps = {} if n_steps is None else {"n_steps": n_steps}  # None: the problem's own grid
    problem = problems.get_problem(variant, **steps)
    assert isinstance(problem, TrajectoryProblem)
    x = uniform_sample(problem, n, seed)
    f, g = problem.evaluate(x, return_values_of=["F", "G"])
    d_min = -g[:, 0]
    within = g[:, 1] <= 0
    feasible = (g <= 0).all(axis=1)
    rng = np.random.default_rng(seed + 1)
    boot = np.quantile(d_min[rng.integers(0, n, (2000, n))], QUANTILES, axis=1)
    ci = tuple((float(lo), float(hi)) for lo, hi in np.quantile(boot, [0.025, 0.975], axis=1).T)
    # closest link and final position error need the traces of a subset
    counts: dict[str, int] = dict.fromkeys(problem.robot.link_names, 0)
    max_pos_err = 0.0
    goal = problem.settings.goal_pose[:3]
    for xi in x[: min(n, 100)]:
        sim = problem.simulate(xi)
        n_min = int(np.argmin(sim.clearance))
        counts[sim.link_names[int(np.argmin(sim.link_clearance[n_min]))]] += 1
        if sim.G[1] <= 0:
            max_pos_err = max(max_pos_err, float(np.linalg.norm(sim.ee_position[-1] - goal)))
    straight = straight_path(problem)
    home = problem.simulate(straight).link_clearance[0].min()
    paper = variant in SPEC_CALIBRATION
    rows = [straight, PAPER_S2, PAPER_S3] if paper else [straight]
    special = problem.evaluate(np.vstack(rows), return_values_of=["G"])
    ranges = (
        tuple((float(f[feasible, k].min()), float(f[feasible, k].max())) for k in range(3))
        if feasible.any()
        else ()
    )
    actuator = problem.robot.has_actuator_limits
    rho = None
    if feasible.sum() > 3:
        corr = spearmanr(f[feasible]).statistic
        rho = (float(corr[0, 1]), float(corr[0, 2]), float(corr[1, 2]))
    return Calibration(
        variant=variant,
        n=n,
        seed=seed,
        collision_free=float((d_min > 0).mean()),
        joint_limit_violation=float((~within).mean()),
        feasible=float(feasible.mean()),
        nonfinite=problem.n_nonfinite,
        d_min_quantiles=tuple(float(v) for v in np.quantile(d_min, QUANTILES)),
        d_min_quantile_ci=ci,
        max_final_position_error_within_limits=max_pos_err,
        closest_link_counts={k: v for k, v in counts.items() if v},
        home_clearance=float(home),
        straight_d_min=float(-special[0, 0]),
        s2_d_min=float(-special[1, 0]) if paper else None,
        s3_d_min=float(-special[2, 0]) if paper else None,
        feasible_ranges=ranges,
        speed_active=float((g[:, 3] > 0).mean()) if actuator else None,
        torque_active=float((g[:, 4] > 0).mean()) if actuator else None,
        rank_correlations=rho,
        spec={**SPEC_CALIBRATION, **PANDA_CALIBRATION}.get(variant, {}),
    )


#: the columns of the suite calibration table: (heading, recorded figure, format)
_SUITE_COLUMNS = (
    ("draws", "draws", "d"),
    ("free", "free_fraction", ".1%"),
    ("feasible", "feasible_fraction", ".1%"),
    ("straight d_min (m)", "straight_d_min", "+.4f"),
)


def suite_table(
    suite: str = "trajectory-v1", remeasure: bool = False, instances: list[str] | None = None
) -> tuple[list[str], int]:
    """The per-instance calibration table of a frozen suite as markdown lines, and the number
    of instances whose re-measured figures differ from the recorded ones (``remeasure``: each
    instance's accepted attempt replayed and evaluated again; a column "re-measured" says
    ``equal`` or lists the figures that differ)."""
    from problems.families import instances as draw
    from problems.families.suite import get_instance, instance_ids

    ids = instances or instance_ids(suite)
    head = ["instance", *(h for h, _, _ in _SUITE_COLUMNS), "ρ f1-f2", "ρ f1-f3", "ρ f2-f3"]
    head += ["SHA-256"] + (["re-measured"] if remeasure else [])
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    differ = 0
    for ident in ids:
        inst = get_instance(suite, ident)
        fig = inst.figures
        rho = fig["rank_correlations"]
        cells = [ident, *(format(fig[key], fmt) for _, key, fmt in _SUITE_COLUMNS)]
        cells += [f"{rho[k]:+.2f}" for k in ("f1_f2", "f1_f3", "f2_f3")] + [inst.sha256[:12]]
        if remeasure:
            again = draw.remeasure(suite, ident, inst.settings, fig["draws"])
            bad = sorted(k for k in fig if again.get(k) != fig[k])
            differ += bool(bad)
            cells.append("equal" if not bad else "differ: " + ", ".join(bad))
        lines.append("| " + " | ".join(cells) + " |")
    return lines, differ
