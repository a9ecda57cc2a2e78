"""The stored runs of one experiment as data: tables (pandas).

:class:`Results` is what :func:`benchmark.run_experiment` returns and
:func:`benchmark.open_results` opens. Everything is computed from the store, never from live
objects, so a notebook, ``bench report`` and ``bench plot`` see the same numbers. Tables are
long ("tidy") frames with predictable columns. The views beside them are functions of a
``Results``: the figures (:mod:`benchmark.figures.views`), the runs and solutions they show
(:mod:`benchmark.analysis.selection`) and the files ``bench report`` and ``bench plot`` write
(:mod:`benchmark.reporting`); opening and summarising an experiment imports neither
matplotlib nor CasADi.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from . import _moved
from .analysis import aggregates, run_tables
from .analysis.anytime import anytime_frames
from .analysis.ranking import Ranking, rank_across_problems
from .analysis.report import (
    ReferenceSet,
    check_reference_mode,
    problem_label,
    reference_sets,
    summarise,
    tidy_table,
)
from .analysis.runtimes import GapTrace, run_length
from .analysis.statistics import ALPHA, median_table
from .analysis.targets import TARGETS
from .experiments.campaign import CampaignSummary
from .experiments.cells import distinct_labels
from .store import RunCheck, RunConfig, RunStore, StoredRun
from .store.chosen import choose


class Results:
    """The runs of the experiment folder ``directory`` (``out/name``).

    Tables and figures raise ``ValueError`` when no run finished. By default the runs of the
    experiment's last configuration (the cells recorded in
    ``experiment.json`` by the last run); ``keys`` selects others, ``keys=()`` with
    ``all_runs=True`` every stored run. ``campaign`` is the summary of the campaign that
    produced them when they come from :func:`benchmark.run_experiment`.
    """

    def __init__(
        self,
        directory: Path | str,
        *,
        keys: Sequence[str] | None = None,
        all_runs: bool = False,
        campaign: CampaignSummary | None = None,
        skip_damaged: bool = False,
        reference: str = "auto",
        references: Sequence[Path | str] = (),
    ) -> None:
        check_reference_mode(reference)
        #: the normalisation (docs/references.md): "auto" (fixed, else analytic, else the
        #: experiment union) or "union"; ``references``: extra collection files, searched first
        self.reference = reference
        self.references = tuple(references)
        self.directory = Path(directory)
        self.campaign = campaign
        self._store = RunStore(self.directory)
        chosen = choose(
            self._store, self.directory, keys, all_runs=all_runs, skip_damaged=skip_damaged
        )
        self.keys: list[str] = chosen.keys
        self._checks = chosen.checks
        self.damaged: list[RunCheck] = chosen.damaged
        self.unverified: list[str] = chosen.unverified
        self.failed: list[RunConfig] = chosen.failed

    def require_runs(self) -> Results:
        """``self``, or ``ValueError`` if no run finished (e.g. every run of a campaign
        raised: see :meth:`errors`)."""
        if not self.keys:
            raise ValueError(
                f"no finished runs under {str(self.directory)!r}; run `bench run` first (or "
                "check --out/--name)"
            )
        return self

    def __repr__(self) -> str:
        return f"Results({str(self.directory)!r}, {len(self.keys)} runs)"

    # --- data ----------------------------------------------------------------------------------
    @functools.cached_property
    def runs(self) -> list[StoredRun]:
        """The stored runs, in key order (``ValueError`` if there are none). Two algorithm
        configurations stored under one label (runs made before labels were made distinct
        for every grid) get distinct labels here, as a new campaign would give them."""
        runs = [self._store.stored(self._checks[k]) for k in self.require_runs().keys]
        for run, config in zip(runs, distinct_labels([r.config for r in runs]), strict=True):
            if config is not run.config:
                run.__dict__["config"] = config  # StoredRun.config is a cached property
        return runs

    @functools.cached_property
    def _refs(self) -> dict[str, ReferenceSet]:
        return reference_sets(self.runs, reference=self.reference, references=self.references)

    @functools.cached_property
    def _tables(self) -> tuple[pd.DataFrame, dict[str, ReferenceSet]]:
        return tidy_table(self.runs, self.failed, refs=self._refs)

    def _indicator_tidy(self, name: str) -> pd.DataFrame:
        """The tidy rows of one indicator: from the whole table when it is already computed,
        else of that indicator alone (the suite-level ranking needs only hv)."""
        if "_tables" in self.__dict__:
            tidy = self._tables[0]
            return tidy[tidy.indicator == name]
        cache: dict[str, pd.DataFrame] = self.__dict__.setdefault("_one_indicator", {})
        if name not in cache:
            cache[name] = self._hv_of_traces() if name == "hv" else None
            if cache[name] is None:
                cache[name] = tidy_table(self.runs, self.failed, refs=self._refs, names=[name])[0]
        return cache[name]

    def _hv_of_traces(self) -> pd.DataFrame | None:
        """The tidy ``hv`` rows the traces computed (``None`` when some trace did not, or
        ``hv`` is not the built-in one)."""
        from algorithms.core.registry import BUILTIN

        from . import indicators

        if indicators.describe("hv").origin != BUILTIN:
            return None
        return run_tables.hv_of_traces(self.runs, self._traces, self.failed)

    def tidy(self) -> pd.DataFrame:
        """One row per (problem, algorithm, seed, indicator): columns problem, algorithm,
        seed, indicator, value — the table ``bench report --format csv`` prints (a run that
        raised has NaN values)."""
        return self._tables[0].copy()

    def summary(self) -> pd.DataFrame:
        """Per problem, indicator and algorithm: n, n_undefined, n_failed, median, iqr, mean,
        std, best, p_holm, a12, friedman_rank — the table ``bench report`` prints. Runs that
        raised are in ``n`` and count as the worst value (``n_failed`` of them)."""
        return self._summary.copy()

    @functools.cached_property
    def _summary(self) -> pd.DataFrame:
        # computed once: the figures ask for each problem's ranking, the page for the verdict
        return summarise(self._tables[0], self.failed)

    def reference_sets(self) -> dict[str, ReferenceSet]:
        """Per problem label: the reference set (fixed, analytic front or experiment union:
        docs/references.md)."""
        return dict(self._refs)

    def problems(self) -> list[str]:
        """The problem labels of the runs."""
        return sorted({problem_label(r) for r in self.runs})

    def fronts(self) -> pd.DataFrame:
        """Every stored front point: problem, algorithm, seed, key, then the objective
        (``f0..``), constraint (``g0..``) and decision-variable (``x0..``) columns."""
        return run_tables.fronts_table(self.runs)

    def records(self) -> pd.DataFrame:
        """One row per run: key, problem, algorithm, seed, budget, then the flattened
        configuration (``config.*``), counts (``counts.*``), timings (``timings.*``), details
        and versions (``environment.*``)."""
        return run_tables.records_table(self.runs)

    @functools.cached_property
    def _anytime(self) -> pd.DataFrame:
        parts = []
        for label, ref in sorted(self.reference_sets().items()):
            members = [r for r in self.runs if problem_label(r) == label]
            parts.append(anytime_frames(members, ref.ideal, ref.nadir))
        return pd.concat(parts, ignore_index=True)

    def anytime(self) -> pd.DataFrame:
        """The checkpoint curves: problem, algorithm, seed, n_eval, hv (normalised as in the
        report) and the minimum of each objective in the archive (``min_f0..``)."""
        return self._anytime.copy()

    # --- runtimes and aggregates across problems (docs/runtimes.md) ----------------------------
    def problem_groups(self) -> pd.DataFrame:
        """One row per problem label (in the experiment's order): ``problem``, ``suite`` (the
        suite it came from, ``""`` when listed itself or unknown) and one column per tag of
        the suites' members (for ``trajectory-v1``: ``arm``, ``family``, ``tier``; ``""``
        where a problem has no such tag) — the groups :meth:`ecdf`, :meth:`auc` and
        :meth:`feasibility` split ``by``."""
        return self._groups.copy()

    @functools.cached_property
    def _groups(self) -> pd.DataFrame:
        return run_tables.problem_groups(self.directory, self.problems())

    @functools.cached_property
    def _traces(self) -> dict[str, GapTrace]:
        budgets = aggregates.default_budgets(self.budget())
        return run_tables.traces(self.runs, self.reference_sets(), budgets)

    def trace(self, key: str) -> GapTrace:
        """The hypervolume-gap trace of the run ``key`` (:class:`~benchmark.analysis.
        runtimes.GapTrace`: ``gap(evaluations)``, ``first_reaching(targets)``, ``curve()``,
        ``resolution``), against its problem's reference set; kept for the next call."""
        if key not in self._traces:
            raise ValueError(
                f"no finished run {key!r} in these results; one of {', '.join(self.keys[:5])}…"
            )
        return self._traces[key]

    def runtimes(self, targets: Sequence[float] | None = None) -> pd.DataFrame:
        """One row per (run, target) (default COCO's 58
        :data:`~benchmark.analysis.targets.TARGETS`): ``problem``, ``algorithm``, ``seed``,
        ``key``, ``budget``, ``target``, ``evaluations`` and ``seconds`` to reach it (``inf``:
        never), ``length``, ``resolution`` and ``first_generation``
        (:func:`benchmark.analysis.run_tables.runtime_rows`)."""
        if targets is None:
            return self._runtimes.copy()
        return self._runtime_rows(np.asarray(targets, dtype=float))

    @functools.cached_property
    def _runtimes(self) -> pd.DataFrame:
        return self._runtime_rows(TARGETS)

    def _runtime_rows(self, targets: np.ndarray) -> pd.DataFrame:
        refs = self.reference_sets()
        return run_tables.runtime_rows(self.runs, self._traces, self.failed, refs, targets)

    def ecdf(self, by: str | None = None, axis: str = "evaluations") -> pd.DataFrame:
        """The runtime ECDF of every algorithm over (instance × target × seed), on ``axis``
        ("evaluations" or "seconds"), for the whole experiment (``by=None``) or per group
        (``"problem"`` or a column of :meth:`problem_groups`): [``by``], ``algorithm``,
        ``x`` (a runtime where the ECDF steps), ``fraction`` (reached by ``x``) and
        ``triples`` (:func:`benchmark.analysis.aggregates.ecdf_table`)."""
        return aggregates.ecdf_table(self._runtimes, self._groups, by, axis)

    def ert(self) -> pd.DataFrame:
        """COCO's expected running time (simulated restarts) per problem, algorithm and
        target: ``problem``, ``algorithm``, ``target``, ``ert`` (``inf``: never reached),
        ``successes``, ``runs`` (:func:`benchmark.analysis.aggregates.ert_table`)."""
        return aggregates.ert_table(self._runtimes)

    def auc(
        self,
        by: str | None = None,
        *,
        n_boot: int = aggregates.N_BOOT,
        seed: int = aggregates.BOOT_SEED,
    ) -> pd.DataFrame:
        """The normalised area under each evaluations-ECDF (over log10 evaluations from 1 to
        the budget, in [0, 1]) with its bootstrap interval over instances (``n_boot`` draws
        of ``numpy.random.default_rng(seed)``, both recorded in the table):
        [``by``], ``algorithm``, ``auc``, ``low``, ``high``, ``instances``, ``triples``,
        ``budget``, ``n_boot``, ``seed``, ``confidence``
        (:func:`benchmark.analysis.aggregates.auc_table`)."""
        # kept per arguments: the page and the suite tables ask for it more than once
        cache: dict[Any, pd.DataFrame] = self.__dict__.setdefault("_auc", {})
        if (by, n_boot, seed) not in cache:
            cache[by, n_boot, seed] = aggregates.auc_table(
                self._runtimes, self._groups, by, n_boot=n_boot, seed=seed
            )
        return cache[by, n_boot, seed].copy()

    def auc_differences(
        self,
        strata: Sequence[str] = ("family", "tier"),
        *,
        n_boot: int = aggregates.N_BOOT,
        seed: int = aggregates.BOOT_SEED,
    ) -> pd.DataFrame:
        """The difference of the areas under the evaluations-ECDFs of every pair of
        optimisers with a bootstrap interval of the difference, the instances resampled
        within the strata of :meth:`problem_groups` columns ``strata`` (those that exist):
        ``algorithm``, ``other``, ``difference``, ``low``, ``high``, ``separated``,
        ``instances``, ``strata``, ``n_boot``, ``seed``, ``confidence``
        (:func:`benchmark.analysis.aggregates.auc_difference_table`)."""
        return aggregates.auc_difference_table(
            self._runtimes, self._groups, strata, n_boot=n_boot, seed=seed
        )

    def budget(self) -> int:
        """The largest configured budget of the runs (the end of every runtime axis); for a
        run with a time budget, the evaluations it made (its budget is only a cap)."""
        return max(
            run_length(r) if r.config.time_budget is not None else int(r.config.budget)
            for r in self.runs
        )

    def fixed_budget(self, budgets: Sequence[int] | None = None) -> pd.DataFrame:
        """The gap at fixed budgets: per ``problem``, ``algorithm`` and ``budget`` (default
        :meth:`default_budgets`) the ``median``, ``q25``, ``q75`` and ``iqr`` of the runs'
        gaps after that many evaluations (``n`` runs; a run that raised has the gap of an
        empty archive), and the ``resolution`` ("log" exact, "checkpoints": the last
        checkpoint at or before the budget)."""
        chosen = (
            aggregates.default_budgets(self.budget())
            if budgets is None
            else [int(b) for b in budgets]
        )
        if not chosen or min(chosen) < 1:
            raise ValueError(f"budgets={budgets!r}; give evaluation counts of at least 1")
        gaps = run_tables.fixed_budget_gaps(
            self.runs, self._traces, self.failed, self.reference_sets(), chosen
        )
        return aggregates.fixed_budget_table(gaps)

    def fixed_time(self, seconds: Sequence[float] | Mapping[str, float]) -> pd.DataFrame:
        """The gap at fixed wall times: per ``problem``, ``algorithm`` and ``seconds`` since
        the optimiser started, as :meth:`fixed_budget`, plus ``evaluations`` (the median
        count the runs had finished by then); the per-run rows are :meth:`at_time`'s."""
        runs = self.at_time(seconds).drop(columns="hv")
        return aggregates.fixed_time_table(runs)

    def at_time(self, seconds: Sequence[float] | Mapping[str, float]) -> pd.DataFrame:
        """Every run read at fixed wall times (``seconds``: a list for every problem, or a
        mapping problem -> one time): one row per (run, time) with ``problem``,
        ``algorithm``, ``seed``, ``seconds``, ``gap``, ``hv``, ``evaluations`` and
        ``resolution`` (:func:`benchmark.analysis.run_tables.at_time_rows`)."""
        refs = self.reference_sets()
        return run_tables.at_time_rows(self.runs, self._traces, self.failed, refs, seconds)

    def first_feasible(self) -> pd.DataFrame:
        """One row per run: ``problem``, ``algorithm``, ``seed``, ``first_feasible`` (the
        evaluation of its first feasible point; ``inf``: none; the first checkpoint with one
        for older runs), ``seconds`` (at the end of its batch) and ``resolution``."""
        refs = self.reference_sets()
        return run_tables.first_feasible_rows(self.runs, self._traces, self.failed, refs)

    def feasibility(self, by: str | None = None) -> pd.DataFrame:
        """The feasibility curve of every algorithm (whole experiment, or per group ``by``):
        [``by``], ``algorithm``, ``x`` (an evaluation count), ``fraction`` (of its runs with
        a feasible point by ``x``), ``runs``; an algorithm none of whose runs is ever
        feasible has one row with ``x`` NaN and fraction 0."""
        return aggregates.feasibility_table(self.first_feasible(), self._groups, by)

    def errors(self) -> list[dict[str, Any]]:
        """Records of runs that raised (with their tracebacks); the next run retries them."""
        return self._store.errors()

    def ranking(self, indicator: str = "hv", alpha: float = ALPHA) -> pd.DataFrame:
        """The optimisers ranked across every problem of the experiment by ``indicator``
        (Friedman over problems on the per-problem medians, then pairwise Wilcoxon signed-rank
        tests with Holm's correction: :mod:`benchmark.analysis.ranking`): one row per
        optimiser, best first, with ``mean_rank`` and the ones ``not_separated_from`` it at
        ``alpha``; ``attrs`` hold Friedman's statistic and p, the pairwise test's name, alpha
        and the number of problems."""
        return self.ranked(indicator, alpha).table()

    def ranked(self, indicator: str = "hv", alpha: float = ALPHA) -> Ranking:
        """The ranking of :meth:`ranking` itself
        (:class:`~benchmark.analysis.ranking.Ranking`: mean ranks, the pairwise decisions
        the critical-difference diagram draws, Friedman's test)."""
        from . import indicators

        # kept per arguments: the page asks for the table and the diagram of one ranking
        cache: dict[tuple[str, float], Ranking] = self.__dict__.setdefault("_rankings", {})
        if (indicator, alpha) not in cache:
            higher = indicators.describe(indicator).higher_is_better
            # the medians only (NaN the worst, as in the summary): no other indicator is computed
            medians = median_table(self._indicator_tidy(indicator), {indicator: higher})
            cache[indicator, alpha] = rank_across_problems(medians, indicator, higher, alpha)
        return cache[indicator, alpha]

    def __getattr__(self, name: str) -> Any:
        """The names that moved out of :class:`Results` (figures, selections, writers),
        forwarded with a ``DeprecationWarning`` for one release."""
        return _moved.forward(self, name)
