"""The MOPSO's parts against hand-computed cases (docs/spec.md §7)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from algorithms.mopso import MOPSOConfig, Repository, constrained_dominates, constriction_factor
from algorithms.mopso.repository import (
    crowding_distance,
    cube_ids,
    grid_coordinates,
    trim_to_capacity,
)


def test_constriction_factor_values() -> None:
    # φ = 4.1: χ = 2 / |2 − 4.1 − √(4.1·0.1)| = 2 / (2.1 + 0.6403124) = 0.7298438
    assert constriction_factor(2.05, 2.05) == pytest.approx(0.7298437881283576, rel=1e-15)
    # φ = 5: χ = 2 / |2 − 5 − √5| = 2 / (3 + 2.2360680) = 0.3819660
    assert constriction_factor(2.5, 2.5) == pytest.approx(2 / (3 + np.sqrt(5)), rel=1e-15)
    assert MOPSOConfig().chi == pytest.approx(0.7298437881283576)


def test_config_rejects_bad_values_with_the_rule() -> None:
    with pytest.raises(ValueError, match=r"c1 \+ c2 = 4 must exceed 4"):
        MOPSOConfig(c1=2.0, c2=2.0)
    with pytest.raises(ValueError, match=r"pop_size=0 .*integer in \[2, "):
        MOPSOConfig(pop_size=0)
    with pytest.raises(ValueError, match="bound_velocity='bounce'"):
        MOPSOConfig(bound_velocity="bounce")
    with pytest.raises(ValueError, match="grid_update"):
        MOPSOConfig(grid_update="never")


def test_grid_coordinates_by_hand() -> None:
    lower, upper = np.array([0.0, 10.0]), np.array([1.0, 20.0])
    f = np.array([[0.0, 10.0], [0.5, 15.0], [1.0, 20.0], [0.34, 19.99], [-1.0, 25.0]])
    coords = grid_coordinates(f, lower, upper, divisions=3)
    # cells of width 1/3 and 10/3; the upper bound and points outside go to the edge cells
    np.testing.assert_array_equal(coords, [[0, 0], [1, 1], [2, 2], [1, 2], [0, 2]])
    np.testing.assert_array_equal(cube_ids(coords, 3), [0, 4, 8, 7, 6])
    flat = grid_coordinates(
        np.array([[2.0, 1.0], [2.0, 3.0]]), np.array([2.0, 1.0]), np.array([2.0, 3.0]), 4
    )
    np.testing.assert_array_equal(flat, [[0, 0], [0, 3]])


def test_constrained_dominance_by_hand() -> None:
    f_a = np.array([[1.0, 1.0], [5.0, 5.0], [5.0, 5.0], [1.0, 2.0], [1.0, 1.0]])
    f_b = np.array([[2.0, 2.0], [1.0, 1.0], [1.0, 1.0], [2.0, 1.0], [1.0, 1.0]])
    cv_a = np.array([0.0, 0.0, 0.5, 0.0, 0.0])
    cv_b = np.array([0.0, 0.1, 0.7, 0.0, 0.0])
    # Pareto; feasible beats infeasible; less violation wins; incomparable; equal
    np.testing.assert_array_equal(
        constrained_dominates(f_a, cv_a, f_b, cv_b), [True, True, True, False, False]
    )


def test_trim_removes_from_the_most_crowded_cube_first() -> None:
    rng = np.random.default_rng(0)
    ids = np.array([7, 7, 7, 7, 7, 3, 3, 3, 9, 1])  # cube sizes 5, 3, 1, 1
    keep = trim_to_capacity(
        ids, 7, rng
    )  # remove 3: all from cube 7 (5 -> 2)? no: 5->3 then tie 3/3
    kept = np.bincount(ids[keep], minlength=10)
    # sequential rule: 5,3,1,1 -> 4,3 -> 3,3 -> one of the two 3s loses one
    assert sorted(kept[[7, 3]].tolist()) == [2, 3]
    assert kept[9] == 1 and kept[1] == 1 and len(keep) == 7


def test_trim_matches_sequential_removal_in_distribution() -> None:
    ids = np.repeat(np.arange(6), [6, 6, 4, 2, 1, 1])
    seen = []
    for seed in range(400):
        keep = trim_to_capacity(ids, 12, np.random.default_rng(seed))
        counts = np.bincount(ids[keep], minlength=6)
        seen.append(tuple(counts))
        # 20 -> 12: cubes at 6,6,4 are levelled to 3,3,2 or 2,3,3 etc.: levels L = 3 with 2 of
        # the three cubes at level 3 losing one more
        assert counts.sum() == 12 and counts[3] == 2 and counts[4] == 1 and counts[5] == 1
        assert sorted(counts[:3].tolist()) == [2, 3, 3]
    first = np.array([s[0] for s in seen])
    assert 0.25 < np.mean(first == 2) < 0.42  # each of the three cubes equally likely (1/3)


def test_trim_with_priority_keeps_the_best_of_a_cube() -> None:
    ids = np.array([0, 0, 0, 0, 1])
    priority = np.array([0.1, np.inf, 0.5, 0.2, 0.0])
    keep = trim_to_capacity(ids, 3, np.random.default_rng(0), priority)
    np.testing.assert_array_equal(np.sort(keep), [1, 2, 4])


def test_crowding_distance_by_hand() -> None:
    f = np.array([[0.0, 1.0], [0.25, 0.75], [0.5, 0.5], [1.0, 0.0]])
    cd = crowding_distance(f)
    assert np.isinf(cd[0]) and np.isinf(cd[3])
    assert cd[1] == pytest.approx(0.5 + 0.5)  # (0.5 − 0)/1 + (1 − 0.5)/1
    assert cd[2] == pytest.approx(0.75 + 0.75)


def test_repository_insertion_rules() -> None:
    rng = np.random.default_rng(1)
    repo = Repository(capacity=10, divisions=30)
    x = np.arange(4.0).reshape(-1, 1)
    f = np.array([[1.0, 3.0], [2.0, 2.0], [3.0, 1.0], [3.0, 3.0]])  # last is dominated
    repo.update(x, f, np.zeros((4, 1)), np.zeros(4), rng)
    np.testing.assert_array_equal(repo.x.ravel(), [0, 1, 2])
    # a candidate dominated by a member is rejected; a dominating one evicts members
    repo.update(
        np.array([[9.0], [8.0]]),
        np.array([[2.5, 2.5], [1.5, 1.5]]),
        np.zeros((2, 1)),
        np.zeros(2),
        rng,
    )
    np.testing.assert_array_equal(np.sort(repo.x.ravel()), [0, 2, 8])
    # infeasible candidates never enter a feasible repository
    repo.update(np.array([[7.0]]), np.array([[0.0, 0.0]]), np.ones((1, 1)), np.ones(1), rng)
    assert 7.0 not in repo.x
    # an exact duplicate of a member is not added twice
    repo.update(np.array([[5.0]]), np.array([[1.5, 1.5]]), np.zeros((1, 1)), np.zeros(1), rng)
    assert len(repo) == 3


def test_repository_keeps_the_least_violating_until_feasible() -> None:
    rng = np.random.default_rng(2)
    repo = Repository(capacity=5, divisions=30)
    repo.update(
        np.array([[0.0], [1.0]]),
        np.array([[0.0, 0.0], [5.0, 5.0]]),
        np.ones((2, 1)),
        np.array([0.3, 0.1]),
        rng,
    )
    np.testing.assert_array_equal(repo.x.ravel(), [1.0])
    assert not repo.feasible
    repo.update(np.array([[2.0]]), np.array([[9.0, 9.0]]), np.zeros((1, 1)), np.zeros(1), rng)
    np.testing.assert_array_equal(repo.x.ravel(), [2.0])
    assert repo.feasible


def test_repository_capacity_is_enforced() -> None:
    rng = np.random.default_rng(3)
    repo = Repository(capacity=20, divisions=30)
    t = rng.random(200)
    f = np.c_[t, 1 - np.sqrt(t)]
    repo.update(t[:, None], f, np.zeros((200, 0)), np.zeros(200), rng)
    assert len(repo) == 20
    assert repo.f[:, 0].min() == t.min() and repo.f[:, 0].max() == t.max()  # extremes kept


def test_leader_selection_probabilities() -> None:
    rng = np.random.default_rng(4)
    repo = Repository(capacity=100, divisions=2)
    # a 2x2 grid: cube A holds 3 members, cube B holds 1 -> P(cube) ∝ 10/3 : 10/1 = 1 : 3
    f = np.array([[0.0, 1.0], [0.1, 0.9], [0.2, 0.8], [1.0, 0.0]])
    repo.update(np.arange(4.0)[:, None], f, np.zeros((4, 0)), np.zeros(4), rng)
    p = repo.leader_probabilities()
    np.testing.assert_allclose(p, [1 / 12, 1 / 12, 1 / 12, 3 / 4])
    picks = repo.select_leaders(40_000, rng)
    counts = np.bincount(picks, minlength=4)
    chi2 = stats.chisquare(counts, 40_000 * p)
    assert chi2.pvalue > 1e-4, (counts, chi2)


def test_payload_stays_aligned_through_truncation() -> None:
    rng = np.random.default_rng(5)
    repo = Repository(capacity=15, divisions=30)
    t = rng.random(300)
    f = np.c_[t, 1 - t]
    payload = np.empty(300, dtype=object)
    payload[:] = [("row", i) for i in range(300)]
    repo.update(
        np.arange(300.0)[:, None], f, np.zeros((300, 0)), np.zeros(300), rng, payload=payload
    )
    assert len(repo) == 15
    for x_row, obj in zip(repo.x[:, 0], repo.payload, strict=True):
        assert obj == ("row", int(x_row))


def test_trim_by_contribution_removes_the_least_contributor() -> None:
    from algorithms.mopso.repository import normalised_contributions, trim_by_contribution

    # (0.5, 0.52) adds almost nothing next to (0.45, 0.5) and (0.5, 0.45)
    f = np.array([[0.0, 1.0], [0.45, 0.5], [0.5, 0.45], [0.5, 0.52], [1.0, 0.0]])
    contrib = normalised_contributions(f)
    assert np.argmin(contrib) == 3
    keep = trim_by_contribution(f, 4)
    np.testing.assert_array_equal(np.sort(keep), [0, 1, 2, 4])
    # removing two: after the first removal the contributions are recomputed
    assert len(trim_by_contribution(f, 3)) == 3


def test_leaders_by_contribution_follow_the_contributions() -> None:
    rng = np.random.default_rng(6)
    repo = Repository(capacity=10, divisions=30, truncation="hypervolume")
    f = np.array([[0.0, 1.0], [0.2, 0.5], [0.6, 0.3], [1.0, 0.0]])
    repo.update(np.arange(4.0)[:, None], f, np.zeros((4, 0)), np.zeros(4), rng)
    from algorithms.mopso.repository import normalised_contributions

    p = normalised_contributions(repo.f)
    p = p / p.sum()
    counts = np.bincount(repo.select_leaders_by_contribution(30_000, rng), minlength=4)
    assert stats.chisquare(counts, 30_000 * p).pvalue > 1e-4


def test_array_evaluator_path_gives_the_same_runs_as_reading_individuals() -> None:
    """The swarm iterates on arrays; with pymoo's own Evaluator it runs pymoo's flow through
    Population objects, which must give bit-identical fronts and last populations."""
    import hashlib

    from pymoo.core.evaluator import Evaluator
    from pymoo.optimize import minimize
    from pymoo.problems import get_problem

    import algorithms

    def digest(alg) -> str:  # type: ignore[no-untyped-def]
        res = minimize(get_problem(name), alg, ("n_eval", 1500), seed=9)
        parts = [res.F, res.X, res.pop.get("X"), res.pop.get("F"), res.pop.get("CV")]
        return hashlib.sha256(
            b"".join(np.ascontiguousarray(p).tobytes() for p in parts)
        ).hexdigest()

    for name in ("tnk", "dtlz2", "zdt1"):
        fast = algorithms.create("mopso", pop_size=30)
        slow = algorithms.create("mopso", pop_size=30)
        slow.evaluator = Evaluator()
        assert digest(fast) == digest(slow), name


def test_vectorised_constraint_violation_equals_pymoos() -> None:
    from pymoo.core.individual import calc_cv

    from algorithms.native.evaluator import constraint_violation

    rng = np.random.default_rng(1)
    g = rng.normal(size=(200, 3))
    g[0] = [np.inf, -1.0, 0.0]
    g[1] = [-0.0, -0.0, -1e-300]
    g[2] = [np.nan, 1.0, -1.0]
    g[3] = [1e308, 1e308, -np.inf]
    with np.errstate(over="ignore"):  # 1e308 + 1e308 overflows to inf in both
        ours = constraint_violation(g)
        theirs = np.array([calc_cv(G=row) for row in g], dtype=float).reshape(-1)
    np.testing.assert_array_equal(ours, theirs)
    assert np.signbit(ours).sum() == np.signbit(theirs).sum() == 0
