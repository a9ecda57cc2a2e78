"""The studies behind the robot problem's defaults (slow: run with ``pytest -m slow``)."""

from __future__ import annotations

import numpy as np
import pytest

from problems.measure.calibration import (
    PANDA_CALIBRATION,
    SPEC_CALIBRATION,
    calibrate,
)
from studies.convergence import convergence


@pytest.mark.slow
@pytest.mark.parametrize("variant", ["paper", "paper-tight"])
def test_calibration_matches_the_spec_within_sampling_error(variant: str) -> None:
    cal = calibrate(variant, n=400, seed=0)
    spec = SPEC_CALIBRATION[variant]
    for key in ("collision_free", "joint_limit_violation"):
        p = float(spec[key])  # type: ignore[arg-type]
        se = np.sqrt(p * (1 - p) / cal.n)
        assert abs(getattr(cal, key) - p) <= 3 * se, (key, getattr(cal, key), p)
    for (lo, hi), q in zip(cal.d_min_quantile_ci, spec["d_min_quantiles"], strict=True):  # type: ignore[call-overload]
        assert lo - 0.005 <= q <= hi + 0.005  # the spec's quantile lies in our 95 % bootstrap CI
    assert cal.max_final_position_error_within_limits <= 0.35e-3 * 1.2
    assert set(cal.closest_link_counts) == {"boom1"}
    for key in ("home_clearance", "straight_d_min", "s2_d_min", "s3_d_min"):
        assert getattr(cal, key) == pytest.approx(spec[key], abs=1.5e-3), key


@pytest.mark.slow
def test_default_grid_is_justified_by_the_convergence_study() -> None:
    rows = {r.n_steps: r for r in convergence("paper", grids=(200, 400), n=300, seed=0)}
    default = rows[400]
    # docs/spec.md §4: f1, f3 within 1 % and f2 within 2 % of a 10x finer grid for >= 95 % of ξ; the
    # diverged IK paths (outside the joint limits on either grid) never converge and are
    # infeasible on both grids, so the criterion is applied to the others.
    assert default.within_all_regular >= 0.95
    assert default.within_f1 >= 0.95 and default.within_f3 >= 0.95
    assert default.verdict_flips <= 0.01 * default.n
    assert rows[200].within_all_regular < 0.95  # a coarser grid is not good enough


@pytest.mark.slow
@pytest.mark.parametrize("variant", ["panda", "panda-shelf"])
def test_panda_calibration_reproduces_the_documented_figures(variant: str) -> None:
    """docs/panda.md's figures (seed 0, 400 ξ) and the issue's calibration targets."""
    cal = calibrate(variant, n=400, seed=0)
    documented = PANDA_CALIBRATION[variant]
    for key in ("collision_free", "joint_limit_violation", "speed_active", "torque_active"):
        assert getattr(cal, key) == pytest.approx(documented[key], abs=0.5 / cal.n), key
    assert cal.straight_d_min == pytest.approx(documented["straight_d_min"], abs=1e-4)
    assert cal.straight_d_min < 0  # the straight path collides
    low, high = (0.30, 0.70) if variant == "panda" else (0.10, 0.30)
    assert low <= cal.collision_free <= high
    assert cal.joint_limit_violation <= 0.15
    assert 0 < cal.speed_active < 0.5  # type: ignore[operator]
    assert cal.s2_d_min is None and cal.rank_correlations is not None


@pytest.mark.slow
def test_panda_grid_is_justified_by_the_convergence_study() -> None:
    rows = {r.n_steps: r for r in convergence("panda", grids=(400,), n=300, seed=0)}
    assert rows[400].within_all_regular >= 0.95
    assert rows[400].verdict_flips <= 0.01 * rows[400].n
