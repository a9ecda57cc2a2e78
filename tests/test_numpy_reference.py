"""Cross-checks of the independent NumPy rollout :mod:`tests.numpy_rollout`.

* F and G against the CasADi product path (:func:`problems.planning.rollout.build_rollout`,
  evaluated by CasADi's VM) on random decision vectors plus the "straight" path, both arms.
* Its recursive Newton–Euler against Pinocchio's (model built by :mod:`tests.pin_oracle`:
  one ``JointModelRZ`` per joint at its placement, its body appended in the joint frame).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import pytest

from problems.planning.rollout import build_rollout
from problems.planning.settings import PlanningSettings
from problems.robot.arms import paper_arm
from problems.robot.model import RobotModel
from tests.numpy_rollout import inverse_dynamics, numpy_rollout
from tests.pin_oracle import pinocchio_model

VARIANTS = ("paper", "paper-tight")
#: A coarser grid than the default 400 steps keeps the module fast; the conventions are the same.
N_STEPS = 100
N_RANDOM = 40
SEED = 20_240_611
RTOL = 1e-9
#: Absolute floor for G (m, rad): g2 is exactly 0 inside the limits and g3 = ‖Δp‖ − 1e-3 m
#: cancels to ~1e-6 m, where rounding alone is ~1e-15 m.
G_ATOL = 1e-12
#: f3 (W² s) beyond this marks an IK that ran away (near-singular cosine denominator,
#: docs/spec.md §9).
DIVERGED_F3 = 1e12
#: Row 1 diverges by construction; of the random rows ~3.5 % are expected to (docs/spec.md §9).
MAX_EXCLUDED = 1 + N_RANDOM // 10


def decision_vectors(settings: PlanningSettings, n_random: int, seed: int) -> np.ndarray:
    """(2 + n_random, 12): the straight path (all T = 5e3 s, φ = −π/2); the same with
    φ_x = −π t_f/T_x, whose cosine denominator is exactly 0, so the ε guard acts and the IK
    diverges; then ξ uniform in the bounds."""
    rng = np.random.default_rng(seed)
    periods = rng.uniform(*settings.period_bounds, size=(n_random, 6))
    phases = rng.uniform(*settings.phase_bounds, size=(n_random, 6))
    straight = np.r_[np.full(6, 5e3), np.full(6, -np.pi / 2)]
    guarded = straight.copy()
    guarded[6] = -np.pi * settings.t_final / guarded[0]
    return np.vstack([straight, guarded, np.hstack([periods, phases])])


def diverged(F: np.ndarray, G: np.ndarray) -> np.ndarray:
    """(P,) bool: the rollout produced a non-finite number or a runaway energy f3."""
    finite = np.isfinite(F).all(axis=1) & np.isfinite(G).all(axis=1)
    return ~finite | ~(F[:, 2] <= DIVERGED_F3)


def tolerance_ratio(a: np.ndarray, b: np.ndarray, atol: float) -> np.ndarray:
    """|a − b| / (RTOL·max(|a|, |b|) + atol), elementwise; ≤ 1 means agreement."""
    return np.abs(a - b) / (RTOL * np.maximum(np.abs(a), np.abs(b)) + atol)


def relative_difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """|a − b| / max(|a|, |b|), elementwise, 0 where both are 0 (for failure messages)."""
    scale = np.maximum(np.abs(a), np.abs(b))
    return np.divide(np.abs(a - b), scale, out=np.zeros_like(scale), where=scale > 0)


@dataclass(frozen=True)
class Comparison:
    """Both evaluations of one arm: X (P, 12); F, G (P, 3) each from CasADi (``_ref``) and NumPy."""

    model: RobotModel
    settings: PlanningSettings
    X: np.ndarray
    F_ref: np.ndarray
    G_ref: np.ndarray
    F: np.ndarray
    G: np.ndarray

    @property
    def kept(self) -> np.ndarray:
        """(P,) bool: rows where neither side diverged."""
        return ~diverged(self.F_ref, self.G_ref) & ~diverged(self.F, self.G)


@pytest.fixture(scope="module", params=VARIANTS)
def comparison(request: pytest.FixtureRequest) -> Comparison:
    model = paper_arm(request.param)
    settings = PlanningSettings(n_steps=N_STEPS)
    X = decision_vectors(settings, N_RANDOM, SEED)
    rollout = build_rollout(model, settings).function
    F_ref, G_ref = (np.asarray(out).T for out in rollout.map(X.shape[0])(X.T))
    F, G = numpy_rollout(model, settings, X)
    return Comparison(model, settings, X, F_ref, G_ref, F, G)


def test_numpy_matches_casadi(comparison: Comparison) -> None:
    kept = comparison.kept
    for name, ref, mine, atol in (
        ("F", comparison.F_ref, comparison.F, 0.0),
        ("G", comparison.G_ref, comparison.G, G_ATOL),
    ):
        ratio = tolerance_ratio(ref[kept], mine[kept], atol)
        row, col = np.unravel_index(np.argmax(ratio), ratio.shape)
        rel = relative_difference(ref[kept], mine[kept]).max(axis=0)
        assert ratio[row, col] <= 1.0, (
            f"{name}[{col}] of kept row {row}: CasADi {ref[kept][row, col]!r} vs NumPy "
            f"{mine[kept][row, col]!r}; max relative difference per column {rel}"
        )


def test_only_few_diverged_rows_are_excluded(comparison: Comparison) -> None:
    """The excluded rows diverge on *both* sides, violate the joint limits and are rare."""
    kept = comparison.kept
    assert kept[0], "the straight path must be compared"
    assert not kept[1], "a zero denominator must make the rollout diverge"
    assert (~kept).sum() <= MAX_EXCLUDED
    ref_bad = diverged(comparison.F_ref, comparison.G_ref)
    np.testing.assert_array_equal(ref_bad, diverged(comparison.F, comparison.G))
    g2 = comparison.G_ref[ref_bad, 1]
    assert np.all(~np.isfinite(g2) | (g2 > 0))


def test_direct_phase_evaluation_is_close(comparison: Comparison) -> None:
    """cos θ evaluated afresh instead of by the rotation recurrence: the ~1e-14 phase
    difference is amplified by 1/den, so only a loose agreement is expected."""
    F, G = numpy_rollout(comparison.model, comparison.settings, comparison.X, phase="direct")
    kept = comparison.kept & ~diverged(F, G)
    assert kept.sum() >= kept.size - MAX_EXCLUDED
    np.testing.assert_allclose(F[kept], comparison.F[kept], rtol=1e-6)
    np.testing.assert_allclose(G[kept], comparison.G[kept], rtol=1e-6, atol=1e-9)


def test_rejects_wrong_shape() -> None:
    with pytest.raises(ValueError, match=r"\(P, 12\)"):
        numpy_rollout(paper_arm("paper"), PlanningSettings(n_steps=N_STEPS), np.zeros((2, 11)))


@pytest.mark.parametrize("variant", VARIANTS)
def test_rnea_matches_pinocchio(variant: str) -> None:
    model = paper_arm(variant)
    pm, _ = pinocchio_model(model)
    data = pm.createData()
    rng = np.random.default_rng(SEED)
    n_states, n = 20, model.n_joints
    q = rng.uniform(model.q_min, model.q_max, size=(n_states, n))
    qd = rng.uniform(-2.0, 2.0, size=(n_states, n))
    qdd = rng.uniform(-5.0, 5.0, size=(n_states, n))
    ref = np.array([pin.rnea(pm, data, q[k], qd[k], qdd[k]) for k in range(n_states)])
    # Batched call with a leading shape, as the rollout uses it (time × population).
    tau = inverse_dynamics(model, q.reshape(4, 5, n), qd.reshape(4, 5, n), qdd.reshape(4, 5, n))
    # Relative to each state's largest torque: a joint whose torque happens to be ~0 is no
    # harder to get right than the others.
    rel = np.abs(tau.reshape(n_states, n) - ref) / np.abs(ref).max(axis=1, keepdims=True)
    assert rel.max() <= 1e-9, f"max relative difference {rel.max():.3e}"
