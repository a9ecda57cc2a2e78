"""Runtimes, ECDF, ERT, AUC, fixed-budget and feasibility tables (docs/runtimes.md), each
checked against an independent computation: a brute-force archive at every evaluation of a
small synthetic run, COCO's own ERT (cocopp), a direct count and a numerical integration of
the ECDF, and on a real experiment the stored checkpoints."""

from __future__ import annotations

import math
import types
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from benchmark import indicators, reporting
from benchmark.analysis import aggregates
from benchmark.analysis.runtimes import ReferenceScale, gap_trace
from benchmark.analysis.targets import TARGETS, reference_hypervolume, target_label
from benchmark.figures import views
from benchmark.figures.table import NotDrawn

# --- a synthetic run: a sequence of evaluations, its archive log built here ----------------


def _archive_log(f: np.ndarray, feasible: np.ndarray) -> pd.DataFrame:
    """The archive log of the evaluation sequence ``f`` (n, m) in the store's format
    (interface A of the archive log): sequential semantics, the first of exact duplicates
    kept, ``dominated`` the evaluation that first dominated a point (-1: never)."""
    rows: list[np.ndarray] = []
    entered: list[int] = []
    dominated: list[int] = []
    alive: list[int] = []
    for i, x in enumerate(f):
        if not feasible[i]:
            continue
        if alive:
            members = np.asarray([rows[j] for j in alive])
            if (members <= x).all(axis=1).any():  # weakly dominated or a duplicate: out
                continue
            beaten = (x <= members).all(axis=1)
            for j in np.asarray(alive)[beaten]:
                dominated[j] = i + 1
            alive = [j for j, b in zip(alive, beaten, strict=True) if not b]
        rows.append(x)
        entered.append(i + 1)
        dominated.append(-1)
        alive.append(len(rows) - 1)
    log = pd.DataFrame({"entered": entered, "dominated": dominated}, dtype=np.int64)
    for k in range(f.shape[1]):
        log[f"f{k}"] = np.asarray(rows).reshape(-1, f.shape[1])[:, k]
    return log


def _sequence(n: int = 240, seed: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """A ZDT1-like run converging on the front: (n, 2) objectives, with the first 15
    evaluations infeasible, then one in seven, and exact duplicates."""
    rng = np.random.default_rng(seed)
    f1 = rng.random(n)
    g = 1 + 2.5 * np.exp(-np.arange(n) / (n / 10)) * rng.random(n)
    f = np.column_stack([f1, g * (1 - np.sqrt(f1 / g))])
    f[100:110] = f[90:100]  # exact duplicates of earlier evaluations
    feasible = np.ones(n, dtype=bool)
    feasible[:15] = False
    feasible[rng.random(n) < 1 / 7] = False
    return f, feasible


def _run(f: np.ndarray, feasible: np.ndarray, batch: int = 10) -> types.SimpleNamespace:
    n = len(f)
    ends = np.arange(batch, n + 1, batch)
    batches = pd.DataFrame(
        {"n_eval": ends, "eval_seconds": ends * 1e-3, "elapsed_seconds": ends * 0.01 + 0.5}
    )
    return types.SimpleNamespace(
        archive_log=_archive_log(f, feasible),
        batches=batches,
        record={"counts": {"evaluations": n}},
    )


def _reference() -> tuple[np.ndarray, ReferenceScale]:
    """A reference front a little worse than ZDT1's (so a good archive beats it: negative
    gaps), normalised by its own ideal and nadir."""
    x = np.linspace(0, 1, 12)
    points = np.column_stack([x, 1 - np.sqrt(x)]) + 0.01
    ideal, nadir = points.min(axis=0), points.max(axis=0)
    return points, ReferenceScale(ideal, nadir, reference_hypervolume(points, ideal, nadir))


def _brute_gaps(f: np.ndarray, feasible: np.ndarray, scale: ReferenceScale) -> np.ndarray:
    """gap after every evaluation 1..n, recomputing the non-dominated feasible prefix
    from scratch each time (no log involved)."""
    gaps = []
    for e in range(1, len(f) + 1):
        prefix = f[:e][feasible[:e]]
        if not len(prefix):
            gaps.append(scale.hv)
            continue
        keep = [
            i
            for i, x in enumerate(prefix)
            if not ((prefix <= x).all(axis=1) & (prefix < x).any(axis=1)).any()
        ]
        front = np.unique(prefix[keep], axis=0)  # duplicates add no volume
        norm = indicators.normalize(front, scale.ideal, scale.nadir)
        gaps.append(scale.hv - indicators.normalised_hypervolume(norm))
    return np.asarray(gaps)


@pytest.fixture(scope="module")
def synthetic() -> tuple[types.SimpleNamespace, np.ndarray, np.ndarray, ReferenceScale]:
    f, feasible = _sequence()
    _, scale = _reference()
    return _run(f, feasible), feasible, _brute_gaps(f, feasible, scale), scale


# --- targets -------------------------------------------------------------------------------


def test_targets_are_cocos_58_precisions() -> None:
    assert len(TARGETS) == 58 and (np.diff(TARGETS) < 0).all()
    np.testing.assert_allclose(TARGETS[:51], [10 ** (-k / 10) for k in range(51)], rtol=1e-12)
    assert TARGETS[0] == 1.0 and TARGETS[50] == pytest.approx(1e-5) and TARGETS[51] == 0.0
    negative = [-(10**-5), -(10**-4.8), -(10**-4.6), -(10**-4.4), -(10**-4.2), -(10**-4)]
    np.testing.assert_allclose(TARGETS[52:], negative, rtol=1e-12)
    assert [target_label(t) for t in TARGETS[[0, 23, 51, 52, 57]]] == [
        "1e0", "1e-2.3", "0", "-1e-5", "-1e-4",
    ]  # fmt: skip


# --- the trace against brute force ----------------------------------------------------------


def test_gap_at_every_evaluation_equals_brute_force(synthetic) -> None:  # type: ignore[no-untyped-def]
    run, _, brute, scale = synthetic
    trace = gap_trace(run, scale)
    assert trace.resolution == "log"
    n = len(brute)
    np.testing.assert_allclose(trace.gap(np.arange(1, n + 1)), brute, rtol=0, atol=1e-12)
    curve = trace.curve()
    np.testing.assert_allclose(curve.gap, brute[curve.evaluations - 1], rtol=0, atol=1e-12)
    assert brute.min() < 0, "the synthetic run should beat the reference (negative gaps)"


def test_progress_before_the_first_point_inside_the_box_is_measured() -> None:
    """A run that starts far from the front: until a point dominates the nadir its gap is
    hv(reference) plus its distance to the box, shrinking as it approaches, and the easy
    targets are reached before the first point inside."""
    f, feasible = _sequence()
    f = f + np.linspace(2.0, 0.0, len(f))[:, None] ** 2  # arrives from far outside
    _, scale = _reference()
    brute = _brute_gaps(f, feasible, scale)
    trace = gap_trace(_run(f, feasible), scale)
    np.testing.assert_allclose(trace.gap(np.arange(1, len(f) + 1)), brute, rtol=0, atol=1e-12)
    inside = (indicators.normalize(f, scale.ideal, scale.nadir) < 1).all(axis=1) & feasible
    first_inside = int(np.argmax(inside)) + 1
    early = brute[int(trace.first_feasible) - 1 : first_inside - 1]
    assert len(early) > 10 and (early > scale.hv).all()  # outside: above hv(reference)
    assert np.all(np.diff(early) <= 0) and early[-1] < early[0]  # and shrinking
    hits = trace.first_reaching(TARGETS)
    before = TARGETS[hits < first_inside]
    assert len(before) and (before > scale.hv).all()  # reached outside: easier than hv(ref)
    assert scale.hv <= 1.0


def test_runtimes_equal_brute_force_first_hits(synthetic) -> None:  # type: ignore[no-untyped-def]
    run, feasible, brute, scale = synthetic
    first_feasible = int(np.argmax(feasible)) + 1
    # COCO's targets, plus gaps the run takes (a hair above, for the ≤ at the boundary: two
    # exact hypervolume codes may differ in the last bits) and beyond its best
    taken = brute[[20, 60, 130, -1]] + 1e-13
    targets = np.concatenate([TARGETS, taken, [brute.min() - 1e-9, 5.0]])
    trace = gap_trace(run, scale)
    hits = trace.first_reaching(targets)
    for t, hit in zip(targets, hits, strict=True):
        e = np.arange(1, len(brute) + 1)
        ok = (brute <= t) & (e >= first_feasible)
        expected = float(e[ok][0]) if ok.any() else math.inf
        assert hit == expected, f"target {t}: {hit} != {expected}"
    assert trace.first_feasible == first_feasible
    assert np.isfinite(hits).sum() > 20 and np.isinf(hits[-2])
    # a handful of hypervolumes, not one per change of the archive
    assert trace.evaluations_of_hv < len(trace.events)


def test_three_objective_gaps_and_runtimes_equal_brute_force() -> None:
    f = _pooled_front_run(150, 4)
    feasible = np.random.default_rng(2).random(150) > 0.2
    f[60:70] = f[40:50]  # exact duplicates
    d = np.abs(np.random.default_rng(1).normal(size=(30, 3)))
    ref = d / np.linalg.norm(d, axis=1, keepdims=True) + 0.01
    ideal, nadir = ref.min(axis=0), ref.max(axis=0)
    scale = ReferenceScale(ideal, nadir, reference_hypervolume(ref, ideal, nadir))
    brute = _brute_gaps(f, feasible, scale)
    trace = gap_trace(_run(f, feasible), scale)
    np.testing.assert_allclose(trace.gap(np.arange(1, 151)), brute, rtol=0, atol=1e-12)
    e = np.arange(1, 151)
    hits = trace.first_reaching(TARGETS)
    assert 10 < np.isfinite(hits).sum() < len(TARGETS)
    for t, hit in zip(TARGETS, hits, strict=True):
        ok = (brute <= t) & (e >= trace.first_feasible)
        assert hit == (float(e[ok][0]) if ok.any() else math.inf)


def test_seconds_come_from_the_batch_holding_the_evaluation(synthetic) -> None:  # type: ignore[no-untyped-def]
    run, _, _, scale = synthetic
    trace = gap_trace(run, scale)
    e = np.asarray([1.0, 10.0, 11.0, 240.0, math.inf])
    np.testing.assert_allclose(trace.seconds(e), [0.6, 0.6, 0.7, 2.9, math.inf])


def test_checkpoints_give_upper_bounds_marked_coarser(synthetic) -> None:  # type: ignore[no-untyped-def]
    run, _, brute, scale = synthetic
    log = run.archive_log
    rows = []
    for c, n_eval in enumerate([16, 40, 80, 160, 240]):
        alive = log[(log.entered <= n_eval) & ((log.dominated == -1) | (log.dominated > n_eval))]
        for _, r in alive.iterrows():
            rows.append({"checkpoint": c, "n_eval": n_eval, "f0": r.f0, "f1": r.f1})
    old = types.SimpleNamespace(
        checkpoints=pd.DataFrame(rows), record={"counts": {"evaluations": 240}}
    )
    coarse = gap_trace(old, scale)
    assert coarse.resolution == "checkpoints"
    exact = gap_trace(run, scale).first_reaching(TARGETS)
    rough = coarse.first_reaching(TARGETS)
    assert (rough >= exact).all()
    assert set(rough[np.isfinite(rough)]) <= {16, 40, 80, 160, 240}
    np.testing.assert_allclose(coarse.gap([40, 160, 240]), brute[[39, 159, 239]], atol=1e-12)
    assert np.isnan(coarse.seconds(np.asarray([40.0]))).all()


def test_a_run_without_feasible_point_reaches_nothing() -> None:
    f, _ = _sequence(40)
    run = _run(f, np.zeros(40, dtype=bool))
    _, scale = _reference()
    trace = gap_trace(run, scale)
    assert np.isinf(trace.first_reaching(TARGETS)).all() and math.isinf(trace.first_feasible)
    assert (trace.gap([1, 40]) == scale.hv).all()


# --- aggregates against independent computations -----------------------------------------


def _random_runtimes(seed: int = 5) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    rows = []
    for p in range(6):
        for alg in ("a", "b"):
            for s in range(5):
                for t in TARGETS[::7]:
                    r = float(rng.integers(1, 1500)) if rng.random() < 0.6 else math.inf
                    rows.append((f"p{p}", alg, s, t, r, r / 100, 1000 + 100 * s, 1500))
    frame = pd.DataFrame(
        rows,
        columns=[
            "problem",
            "algorithm",
            "seed",
            "target",
            "evaluations",
            "seconds",
            "length",
            "budget",
        ],
    )
    # a success past the run's length is impossible: clip the draws
    frame.loc[frame.evaluations > frame.length, ["evaluations", "seconds"]] = math.inf
    return frame


def test_ert_equals_coco_sp() -> None:
    import matplotlib as mpl

    # cocopp looks for its online archives when imported (warnings offline) and sets
    # matplotlib's PDF font type: keep both away from the other tests
    with warnings.catch_warnings(), mpl.rc_context():
        warnings.simplefilter("ignore")
        import cocopp.toolsstats as toolsstats  # a dev dependency: missing is a failure
    frame = _random_runtimes()
    ours = aggregates.ert_table(frame).set_index(["problem", "algorithm", "target"])
    for (p, a, t), block in frame.groupby(["problem", "algorithm", "target"]):
        ok = np.isfinite(block.evaluations.to_numpy())
        data = np.where(ok, block.evaluations, block.length)
        sp, _, successes = toolsstats.sp(list(data), issuccessful=list(ok))
        row = ours.loc[(p, a, t)]
        assert row.successes == successes and row.runs == len(block)
        if math.isinf(sp):
            assert math.isinf(row.ert)
        else:
            assert row.ert == pytest.approx(sp, rel=1e-12)


def test_simulated_restarts_average_to_ert() -> None:
    runtimes = np.asarray([120.0, math.inf, 300.0, math.inf, math.inf])
    lengths = np.asarray([1000.0, 1000.0, 1000.0, 800.0, 1200.0])
    ert = (120 + 300 + 1000 + 800 + 1200) / 2
    sim = aggregates.simulated_runtimes(runtimes, lengths, 200_000, np.random.default_rng(1))
    assert sim.mean() == pytest.approx(ert, rel=0.02)
    assert set(np.unique(sim[sim < 800])) == {120.0, 300.0}  # no restart: a run's own time
    assert np.isinf(
        aggregates.simulated_runtimes(
            np.full(3, math.inf), lengths[:3], 4, np.random.default_rng(0)
        )
    ).all()


def test_ecdf_equals_a_direct_count() -> None:
    frame = _random_runtimes()
    groups = pd.DataFrame({"problem": [f"p{p}" for p in range(6)], "kind": list("xxyyyz")})
    for by in (None, "kind", "problem"):
        for axis in aggregates.AXES:
            table = aggregates.ecdf_table(frame, groups, by, axis)
            keyed = aggregates.grouped(frame, groups, by)
            keys = ([by] if by else []) + ["algorithm"]
            for key, block in keyed.groupby(keys):
                key = key if isinstance(key, tuple) else (key,)
                mask = np.logical_and.reduce(
                    [table[k] == v for k, v in zip(keys, key, strict=True)]
                )
                steps = table[mask]
                for x in (
                    (1, 7.5, 90, 500, 1499, 1e6) if axis == "evaluations" else (0.05, 3, 14.99)
                ):
                    direct = float((block[axis] <= x).sum()) / len(block)
                    below = steps[steps.x <= x]
                    read = float(below.fraction.iloc[-1]) if len(below) else 0.0
                    assert read == pytest.approx(direct, abs=1e-15)
                assert (steps.triples == len(block)).all()


def test_auc_equals_a_numerical_integral_of_the_ecdf() -> None:
    frame = _random_runtimes()
    table = aggregates.auc_table(frame, n_boot=50)
    budget = 1500
    u = (np.arange(400_000) + 0.5) / 400_000 * math.log10(budget)  # midpoints in log10 e
    for alg, block in frame.groupby("algorithm"):
        r = np.sort(block.evaluations.to_numpy())
        ecdf = np.searchsorted(r, 10**u, side="right") / len(r)
        row = table[table.algorithm == alg].iloc[0]
        assert row.auc == pytest.approx(ecdf.mean(), abs=1e-5)
        assert 0 <= row.low <= row.auc <= row.high <= 1 and row.budget == budget


def test_the_auc_starts_at_the_first_generation() -> None:
    """The area is over log10 evaluations from the smallest first generation of the group's
    runs to the budget; a target reached inside the first generation counts at its end."""
    frame = _random_runtimes()
    pops = {a: p for a, p in zip(sorted(frame.algorithm.unique()), (20, 50, 100), strict=False)}
    frame = frame.assign(first_generation=frame.algorithm.map(pops).fillna(20).astype(float))
    table = aggregates.auc_table(frame, n_boot=50)
    budget, start = 1500, float(frame.first_generation.min())
    lo, hi = math.log10(start), math.log10(budget)
    u = lo + (np.arange(400_000) + 0.5) / 400_000 * (hi - lo)
    for alg, block in frame.groupby("algorithm"):
        r = np.sort(block.evaluations.to_numpy())
        ecdf = np.searchsorted(r, 10**u, side="right") / len(r)
        row = table[table.algorithm == alg].iloc[0]
        assert row.start == start and row.auc == pytest.approx(ecdf.mean(), abs=1e-5)
    plain = aggregates.auc_table(frame.drop(columns="first_generation"), n_boot=50)
    assert (plain.start == 1.0).all() and not np.allclose(plain.auc, table.auc)


def test_auc_differences_resample_instances_within_their_strata() -> None:
    frame = _random_runtimes()  # problems p0..p5, algorithms a and b, no first generation
    table = aggregates.auc_table(frame, n_boot=50)
    areas = dict(zip(table.algorithm, table.auc, strict=True))
    groups = pd.DataFrame({"problem": [f"p{i}" for i in range(6)],
                           "family": ["x", "x", "x", "y", "y", "y"],
                           "tier": [str(i) for i in range(6)]})  # fmt: skip
    diff = aggregates.auc_difference_table(frame, groups, ("family",), n_boot=400, seed=3)
    (row,) = diff.itertuples()
    lead, other = sorted(areas, key=lambda a: -areas[a])
    assert (row.algorithm, row.other) == (lead, other) and row.strata == 2
    assert row.difference == pytest.approx(areas[lead] - areas[other], abs=1e-12)
    assert row.low < row.difference < row.high and row.instances == 6
    again = aggregates.auc_difference_table(frame, groups, ("family",), n_boot=400, seed=3)
    pd.testing.assert_frame_equal(diff, again)  # the same draws from the same seed
    # one instance per stratum: resampling within strata changes nothing, no spread at all
    alone = aggregates.auc_difference_table(frame, groups, ("family", "tier"), n_boot=50)
    assert alone.strata.iloc[0] == 6
    assert alone.low.iloc[0] == pytest.approx(alone.difference.iloc[0], abs=1e-12)
    assert alone.high.iloc[0] == pytest.approx(alone.difference.iloc[0], abs=1e-12)
    with pytest.raises(ValueError, match="did not run every problem"):
        aggregates.auc_difference_table(
            frame[~((frame.algorithm == "b") & (frame.problem == "p2"))]
        )


def test_auc_bootstrap_is_reproducible_with_its_seed() -> None:
    frame = _random_runtimes()
    a = aggregates.auc_table(frame, n_boot=300, seed=11)
    b = aggregates.auc_table(frame, n_boot=300, seed=11)
    c = aggregates.auc_table(frame, n_boot=300, seed=12)
    pd.testing.assert_frame_equal(a, b)
    assert not np.allclose(a[["low", "high"]], c[["low", "high"]])
    assert (a.seed == 11).all() and (a.n_boot == 300).all()
    one = aggregates.auc_table(frame[frame.problem == "p0"], n_boot=20)
    assert (one.low == one.auc).all() and (one.high == one.auc).all()  # one instance: no spread
    with pytest.raises(ValueError, match="confidence"):
        aggregates.auc_table(frame, confidence=1.5)


def test_feasibility_and_fixed_budget_tables() -> None:
    first = pd.DataFrame(
        {
            "problem": ["p"] * 4,
            "algorithm": ["a", "a", "a", "b"],
            "seed": [0, 1, 2, 0],
            "first_feasible": [5.0, 50.0, math.inf, math.inf],
        }
    )
    curve = aggregates.feasibility_table(first)
    a = curve[curve.algorithm == "a"]
    assert list(a.x) == [5.0, 50.0] and list(a.fraction) == pytest.approx([1 / 3, 2 / 3])
    b = curve[curve.algorithm == "b"]
    assert len(b) == 1 and b.fraction.iloc[0] == 0 and math.isnan(b.x.iloc[0])
    at = aggregates.feasibility_at(first, [4, 5, 100])
    assert list(at[at.algorithm == "a"].fraction) == pytest.approx([0, 1 / 3, 2 / 3])
    gaps = pd.DataFrame(
        {"problem": "p", "algorithm": "a", "seed": range(5), "budget": 10,
         "gap": [0.1, 0.2, 0.3, 0.4, 0.5], "resolution": "log"}
    )  # fmt: skip
    fb = aggregates.fixed_budget_table(gaps).iloc[0]
    assert (fb["median"], fb.q25, fb.q75, fb.n) == (0.3, 0.2, 0.4, 5)


def test_grouping_by_an_unknown_column_names_the_valid_ones() -> None:
    groups = pd.DataFrame({"problem": ["p0"], "suite": [""], "tier": ["easy"]})
    with pytest.raises(ValueError, match="problem, suite, tier"):
        aggregates.ecdf_table(_random_runtimes(), groups, by="arm")


# --- groups of a suite ---------------------------------------------------------------------


def test_trajectory_suite_members_carry_arm_family_tier_tags() -> None:
    import problems

    members = problems.suite_members("trajectory-v1")
    first = members[0]
    arm, family, tier, _ = first.label.split("/")
    assert first.tags == {"arm": arm, "family": family, "tier": tier}
    plain = problems.SuiteMember(first.problem, first.options, first.label)
    assert plain == first and hash(plain) == hash(first)  # tags are no part of identity
    with pytest.raises(ValueError, match="tags"):
        problems.SuiteMember("zdt1", tags={"tier": 1})  # type: ignore[dict-item]


# --- a real experiment ----------------------------------------------------------------------


@pytest.fixture(scope="module")
def results(tmp_path_factory: pytest.TempPathFactory):  # type: ignore[no-untyped-def]
    import problems
    from benchmark import Experiment, run_experiment

    # a suite whose members carry tags, as trajectory-v1's do (arm, family, tier)
    members = [
        problems.SuiteMember("zdt1", tags={"family": "zdt", "tier": "easy"}),
        problems.SuiteMember(
            "dtlz2", {"n_obj": 3}, "dtlz2-3", tags={"family": "dtlz", "tier": "easy"}
        ),
    ]
    # not a built-in: the package's analytic collection is made from built-in suites only
    problems.register_suite("test-runtimes", members, replace=True, origin="tests")
    out = tmp_path_factory.mktemp("runtimes")
    exp = Experiment(
        name="rt",
        out=out,
        suites=["test-runtimes"],
        algorithms=["nsga2", "random"],
        seeds=2,
        budget=400,
        pop=20,
    )
    return run_experiment(exp)


def test_log_hypervolume_at_each_checkpoint_equals_the_stored_checkpoint(results) -> None:  # type: ignore[no-untyped-def]
    for run in results.runs:
        scale = ReferenceScale.of(results.reference_sets()[run.config.problem.label])
        trace = gap_trace(run, scale)
        assert trace.resolution == "log"
        old = types.SimpleNamespace(checkpoints=run.checkpoints, record=run.record)
        coarse = gap_trace(old, scale)
        at = np.unique(run.checkpoints.n_eval.to_numpy())
        np.testing.assert_allclose(trace.gap(at), coarse.gap(at), rtol=0, atol=1e-12)


def test_results_tables_have_their_documented_columns(results) -> None:  # type: ignore[no-untyped-def]
    rt = results.runtimes()
    key = results.keys[0]
    assert results.trace(key).resolution == "log" and len(results.trace(key).curve())
    with pytest.raises(ValueError, match="no finished run"):
        results.trace("nope")
    assert list(rt.columns) == [
        "problem", "algorithm", "seed", "key", "budget", "target", "evaluations", "seconds",
        "length", "resolution", "first_generation",
    ]  # fmt: skip
    assert len(rt) == 8 * 58 and set(rt.problem) == {"zdt1", "dtlz2"}
    assert list(results.ecdf().columns) == ["algorithm", "x", "fraction", "triples"]
    assert results.ecdf(by="problem").columns[0] == "problem"
    ert = results.ert()
    assert list(ert.columns) == ["problem", "algorithm", "target", "ert", "successes", "runs"]
    auc = results.auc(n_boot=50)
    assert set(auc.algorithm) == {"nsga2", "random"} and auc.auc.between(0, 1).all()
    fb = results.fixed_budget()
    assert sorted(set(fb.budget)) == aggregates.default_budgets(results.budget()) == [4, 40, 400]
    assert set(results.feasibility().columns) == {"algorithm", "x", "fraction", "runs"}
    groups = results.problem_groups().set_index("problem")
    assert list(groups.columns) == ["suite", "family", "tier"]
    assert groups.loc["dtlz2"].tolist() == ["test-runtimes", "dtlz", "easy"]
    assert aggregates.group_columns(results.problem_groups()) == [
        "family"
    ]  # one tier only: nothing to split
    by_family = results.auc("family", n_boot=20)
    assert set(by_family.family) == {"zdt", "dtlz"} and (by_family.instances == 1).all()
    stacked = reporting.auc_by_groups(results, n_boot=20)
    assert set(stacked.group) == {"all", "family = zdt", "family = dtlz"}
    for fig in (views.ecdf(results), views.ecdf(results, "problem"), views.feasibility(results)):
        assert fig.axes
    # the evaluation axis starts at the first generation, where the area under it starts
    pops = {r.record["details"]["effective_pop_size"] for r in results.runs}
    assert aggregates.first_generation(results.runtimes()) == min(pops) > 1
    (line, *_) = views.ecdf(results).axes[0].get_lines()
    assert line.get_xdata()[0] == aggregates.first_generation(results.runtimes())
    if np.isfinite(results.runtimes().seconds).any():
        assert views.ecdf(results, "problem", axis="seconds").axes
    else:
        with pytest.raises(NotDrawn, match="seconds"):
            views.ecdf(results, axis="seconds")


def test_suite_tables_and_figures_are_written(results, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    written = reporting.write_suite_tables(results)
    names = {p.name for p in written}
    for stem in ("auc", "ert", "fixed_budget", "feasibility"):
        assert {f"{stem}.csv", f"{stem}.md", f"{stem}.tex"} <= names
    assert "ranking.csv" not in names  # two problems, two optimisers: no ranking
    ranked = pd.DataFrame(
        {
            "algorithm": ["nsga2", "random"],
            "mean_rank": [1.25, 1.75],
            "not_separated_from": ["random", "nsga2"],
        }
    )
    ranked.attrs.update(n_problems=4, friedman_p=0.3, pairwise_test="some test", alpha=0.05)
    monkeypatch.setattr(type(results), "ranking", lambda self, *a, **k: ranked)
    assert "ranking.tex" in {p.name for p in reporting.write_suite_tables(results)}
    md = (results.directory / "report" / "suite" / "ranking.md").read_text()
    assert "| nsga2 | 1.25 | random |" in md and "by some test at α = 0.05" in md
    tex = (results.directory / "report" / "suite" / "auc.tex").read_text()
    assert "\\toprule" in tex and "\\bottomrule" in tex
    paths = reporting.save_suite_plots(results)
    stems = {p.stem for p in paths}
    assert {"ecdf_evaluations", "feasibility"} <= stems
    timed = getattr(results.runs[0], "batches", None) is not None
    assert ("ecdf_seconds" in stems) == timed


def test_bench_report_suite_tables_and_bench_plot_ecdf(results, capsys) -> None:  # type: ignore[no-untyped-def]
    from benchmark.cli import main

    store = ["--out", str(results.directory.parent), "--name", results.directory.name]
    assert main(["report", *store, "--format", "markdown", "--suite-tables"]) == 0
    suite = results.directory / "report" / "suite"
    assert (suite / "ert.tex").is_file() and (suite / "fixed_budget.md").is_file()
    assert "suite tables" in capsys.readouterr().err
    assert main(["plot", *store, "--figure", "ecdf", "--figure", "box"]) == 0
    printed = capsys.readouterr().out.split()
    assert any(p.endswith("ecdf_evaluations.png") for p in printed)
    assert any("box_" in p for p in printed) and not any("feasibility" in p for p in printed)


def test_suite_tables_latex_compiles_with_awkward_labels(tmp_path: Path) -> None:
    from benchmark.analysis import suite_tables
    from tests.latex import compile_body, pdflatex

    pdflatex()  # skipped (or failed under CI) before anything else
    label = "my_mod:make[a=1%, b=2&3, #4, $5, ~^{}\\]"
    ert = pd.DataFrame(
        {"problem": label, "algorithm": ["x_y", "x_y"], "target": [1e-1, 0.0],
         "ert": [12.5, math.inf], "successes": [2, 0], "runs": [2, 2]}
    )  # fmt: skip
    auc = pd.DataFrame(
        {"group": ["all", "tier = hard_1"], "algorithm": label, "auc": [0.5, math.nan],
         "low": [0.4, math.nan], "high": [0.6, math.nan], "instances": [3, 0]}
    )  # fmt: skip
    body = suite_tables.latex(
        suite_tables.ert_display(ert), "ERT of p_holm & co"
    ) + suite_tables.latex(suite_tables.auc_display(auc), "AUC 100% #1")
    assert "∞" not in body and "–" not in body
    compile_body(body, tmp_path)


# --- speed (measured for docs/runtimes.md: `python -m pytest tests/test_runtimes.py -m slow -s`)


def _pooled_front_run(n: int, seed: int) -> np.ndarray:
    """3 objectives, 10,000 evaluations converging on a sphere along 400 directions (a
    final archive of a few hundred points, as NSGA-II's on DTLZ2)."""
    rng = np.random.default_rng(seed)
    d = np.abs(rng.normal(size=(400, 3)))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    radius = 1 + 2.0 * np.exp(-np.arange(n) / (n / 6)) + 0.05 * rng.random(n)
    return d[rng.integers(0, 400, n)] * radius[:, None]


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["3-objective sphere", "2-objective ZDT1-like"])
def test_trace_speed_per_run(kind: str) -> None:
    import time

    if kind.startswith("3"):
        f, n = _pooled_front_run(10_000, 0), 10_000
        d = np.abs(np.random.default_rng(1).normal(size=(2000, 3)))
        ref = d / np.linalg.norm(d, axis=1, keepdims=True)
    else:
        f, _ = _sequence(20_000, 0)
        n = 20_000
        x = np.linspace(0, 1, 1000)
        ref = np.column_stack([x, 1 - np.sqrt(x)])
    run = _run(f, np.ones(n, dtype=bool), batch=100)
    scale = ReferenceScale(ref.min(axis=0), ref.max(axis=0), 0.0)
    scale = ReferenceScale(
        scale.ideal, scale.nadir, reference_hypervolume(ref, scale.ideal, scale.nadir)
    )
    times = []
    for _ in range(5):
        start = time.process_time()
        trace = gap_trace(run, scale)
        hits = trace.first_reaching(TARGETS)
        trace.gap([10, 100, 1000, n])
        times.append(time.process_time() - start)
    log = run.archive_log
    print(
        f"\n{kind}: {min(times) * 1e3:.1f} ms/run (CPU, best of 5); {len(log)} log rows, final "
        f"archive {(log.dominated == -1).sum()}, {np.isfinite(hits).sum()} targets reached, "
        f"{trace.evaluations_of_hv} hypervolumes"
    )
    assert min(times) < 0.2


def test_old_format_runs_report_from_their_checkpoints_marked_coarser(
    results, tmp_path: Path
) -> None:  # type: ignore[no-untyped-def]
    import json
    import shutil

    from benchmark import open_results
    from benchmark.store.integrity import seal, write_record

    copy = tmp_path / "old"
    shutil.copytree(results.directory, copy / results.directory.name)
    for path in sorted((copy / results.directory.name / "runs").glob("*/record.json")):
        for name in ("archive_log.parquet", "batches.parquet"):
            (path.parent / name).unlink()
        record = json.loads(path.read_text())
        record["format"] = 2
        record["details"].pop("archive_log", None)
        names = [n for n in record.pop("files") if (path.parent / n).is_file()]
        record.pop("record_sha256")
        write_record(path.parent, seal(record, path.parent, names))
    old = open_results(copy, results.directory.name)
    coarse, exact = old.runtimes(), results.runtimes()
    assert set(coarse.resolution) == {"checkpoints"} and set(exact.resolution) == {"log"}
    assert (coarse.evaluations.to_numpy() >= exact.evaluations.to_numpy()).all()
    reached = np.isfinite(coarse.evaluations)
    assert reached.any() and coarse.seconds[reached].isna().all()
    assert set(old.fixed_budget().resolution) == {"checkpoints"}
    assert {p.name for p in reporting.write_suite_tables(old)} >= {"auc.csv", "ert.tex"}


def test_fixed_time_is_the_gap_after_the_batches_finished_by_then(results) -> None:  # type: ignore[no-untyped-def]
    """Recomputed from the stored batch log and the fixed-budget gaps: at time t a run counts
    the evaluations of the batches ended by t, and its gap there is the fixed-budget gap."""
    t = {}
    for run in results.runs:
        n_eval, elapsed = run.batch_times()
        t.setdefault(run.config.problem.label, []).append(float(np.median(elapsed)))
    at = {p: float(np.median(v)) for p, v in t.items()}
    table = results.fixed_time(at).set_index(["problem", "algorithm"])
    assert set(table.seconds) == set(at.values()) and (table.n == 2).all()
    for (problem, algorithm), row in table.iterrows():
        done, gaps = [], []
        for run in results.runs:
            ident = (run.config.problem.label, run.config.algorithm.label)
            if ident != (problem, algorithm):
                continue
            n_eval, elapsed = run.batch_times()
            k = int(np.searchsorted(elapsed, at[problem], side="right"))
            done.append(float(n_eval[k - 1]) if k else 0.0)
            gaps.append(float(results.trace(run.key).gap([done[-1]])[0]))
        assert row.evaluations == pytest.approx(np.median(done))
        assert row["median"] == pytest.approx(np.median(gaps), abs=1e-12)
    # a time before anything finished leaves every run at the empty archive's gap
    zero = results.fixed_time([0.0])
    assert (zero.evaluations == 0).all()
    empty = {run.config.problem.label: results.trace(run.key).reference_hv for run in results.runs}
    assert (zero["median"] == zero["problem"].map(empty)).all()
    # every time past the end gives the final archive: the fixed budget's gap at the budget
    late = results.fixed_time([1e9]).set_index(["problem", "algorithm"])["median"]
    full = results.fixed_budget([400]).set_index(["problem", "algorithm"])["median"]
    pd.testing.assert_series_equal(late, full, check_names=False)
    with pytest.raises(ValueError, match="non-negative wall times"):
        results.fixed_time([-1.0])


def test_another_optimiser_leaves_the_runtimes_of_the_others_unchanged(results) -> None:  # type: ignore[no-untyped-def]
    from benchmark.results import Results

    refs = results.reference_sets()
    # an experiment-union reference would move with the participants: these have fixed ones
    assert all(r.kind == "fixed" for r in refs.values()), {k: r.kind for k, r in refs.items()}
    alone = Results(
        results.directory, keys=[r.key for r in results.runs if r.config.algorithm.label == "nsga2"]
    )
    both = results.runtimes()
    mine = both[both.algorithm == "nsga2"].reset_index(drop=True)
    pd.testing.assert_frame_equal(alone.runtimes(), mine)
    ert = results.ert()
    pd.testing.assert_frame_equal(alone.ert(), ert[ert.algorithm == "nsga2"].reset_index(drop=True))


def test_traces_made_in_worker_processes_answer_as_traces_made_here(results, monkeypatch) -> None:  # type: ignore[no-untyped-def]
    """Many runs are traced in a pool of processes that send back only events and
    hypervolumes; every table is the same as when each trace is built in this process, and a
    hypervolume the workers did not compute is rebuilt from the stored run."""
    from benchmark.analysis import runtimes as rt
    from benchmark.results import Results

    monkeypatch.setattr(rt, "PARALLEL_MIN_RUNS", 10**9)
    serial = Results(results.directory)
    serial_runtimes = serial.runtimes()  # traces are made when first needed: now, here
    monkeypatch.setattr(rt, "PARALLEL_MIN_RUNS", 1)
    here = Results(results.directory)
    pd.testing.assert_frame_equal(here.runtimes(), serial_runtimes)
    assert not isinstance(serial.trace(serial.keys[0])._volume, rt._Rebuild)
    pd.testing.assert_frame_equal(here.fixed_budget(), serial.fixed_budget())
    pd.testing.assert_frame_equal(here.fixed_budget([7, 123]), serial.fixed_budget([7, 123]))
    key = here.keys[0]
    assert isinstance(here.trace(key)._volume, rt._Rebuild)
    pd.testing.assert_frame_equal(here.trace(key).curve(), serial.trace(key).curve())
