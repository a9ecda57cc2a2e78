"""The stored runs of one experiment as data: tables (pandas) and figures (matplotlib).

:class:`Results` is what :func:`benchmark.run_experiment` returns and
:func:`benchmark.open_results` opens. Everything is computed from the store, never from live
objects, so a notebook, ``bench report`` and ``bench plot`` see the same numbers. Tables are
long ("tidy") frames with predictable columns; figures are returned, never shown or saved
behind your back (:meth:`Results.save_plots` writes the set ``bench plot`` writes).
"""

from __future__ import annotations

import functools
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from .analysis import aggregates, attainment, selection
from .analysis.anytime import anytime_frames
from .analysis.report import (
    ReferenceSet,
    algorithm_label,
    check_reference_mode,
    current_keys,
    problem_label,
    reference_sets,
    summarise,
    tidy_table,
    write_report,
)
from .analysis.runtimes import (
    GapTrace,
    ReferenceScale,
    TraceJob,
    gap_trace,
    prepared_traces,
    run_length,
    runtimes_table,
)
from .analysis.statistics import ALPHA, median_table
from .analysis.targets import TARGETS
from .experiments.campaign import CampaignSummary
from .experiments.cells import distinct_labels
from .figures import attainment as eaf_plots
from .figures import objectives, output, robot, table
from .figures.table import NotDrawn, PlotOptions
from .store import RunCheck, RunConfig, RunStore, StoredRun, StoreError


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
        stored = set(self._store.keys())
        wanted = (
            None if all_runs else (list(keys) if keys is not None else current_keys(self.directory))
        )
        self.keys: list[str] = (
            sorted(stored) if wanted is None else [k for k in wanted if k in stored]
        )
        # never mix damaged and good data: refuse, or leave the damaged runs out and say so
        checks = [self._store.check(k, parse=False) for k in self.keys]
        self._checks = {c.key: c for c in checks if not c.damaged}
        self.damaged: list[RunCheck] = [c for c in checks if c.damaged]
        self.unverified: list[str] = [c.key for c in checks if c.status == "unverified"]
        if self.damaged and not skip_damaged:
            lines = "\n  ".join(c.line() for c in self.damaged)
            raise StoreError(
                f"{len(self.damaged)} damaged run(s) under {str(self.directory)!r}:\n  {lines}\n"
                "run `bench verify --repair` (moves them to quarantine/; the next `bench run` "
                "computes them again), or report without them with --skip-damaged"
            )
        bad = {c.key for c in self.damaged}
        self.keys = [k for k in self.keys if k not in bad]
        stored -= bad
        # runs that raised: no front, but they count (as the worst value) in every statistic
        missing = (
            [e["key"] for e in self._store.errors()]
            if wanted is None
            else [k for k in wanted if k not in stored]
        )
        self.failed: list[RunConfig] = []
        for key in missing:
            record = self._store.error(key)
            if record is not None and key not in stored:
                self.failed.append(RunConfig.from_json(record["config"]))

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
        """The tidy ``hv`` rows from the traces, which computed each run's final
        hypervolume where they were made (in worker processes for many runs) by the report's
        own arithmetic; ``None`` when some trace did not, or ``hv`` is not the built-in."""
        from algorithms.core.registry import BUILTIN

        from . import indicators

        if indicators.describe("hv").origin != BUILTIN:
            return None
        traces = self._traces
        if any(traces[r.key].final_hv is None for r in self.runs):
            return None
        rows = [
            (
                problem_label(r),
                algorithm_label(r),
                r.config.seed_index,
                "hv",
                traces[r.key].final_hv,
            )
            for r in self.runs
        ]
        rows += [
            (c.problem.label, c.algorithm.label, c.seed_index, "hv", np.nan) for c in self.failed
        ]
        return pd.DataFrame(rows, columns=["problem", "algorithm", "seed", "indicator", "value"])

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
        parts = []
        for run in self.runs:
            frame = run.front.copy()
            cols = sorted(frame.columns, key=lambda c: ("fgx".index(c[0]), int(c[1:])))
            frame = frame[cols]
            frame.insert(0, "key", run.key)
            frame.insert(0, "seed", run.config.seed_index)
            frame.insert(0, "algorithm", algorithm_label(run))
            frame.insert(0, "problem", problem_label(run))
            parts.append(frame)
        return pd.concat(parts, ignore_index=True)

    def records(self) -> pd.DataFrame:
        """One row per run: key, problem, algorithm, seed, budget, then the flattened
        configuration (``config.*``), counts (``counts.*``), timings (``timings.*``), details
        and versions (``environment.*``)."""
        rows = []
        for run in self.runs:
            rec = run.record
            rows.append(
                {
                    "key": run.key,
                    "problem": problem_label(run),
                    "algorithm": algorithm_label(run),
                    "seed": run.config.seed_index,
                    "budget": run.config.budget,
                    **{k: rec.get(k) for k in ("config", "counts", "timings", "details")},
                    "environment": rec.get("environment"),
                    "started": rec.get("started"),
                    "finished": rec.get("finished"),
                }
            )
        return pd.json_normalize(rows, max_level=3)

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
        import problems as problem_registry

        experiment = self.directory / "experiment.json"
        listed: Any = None
        if experiment.is_file():
            try:
                listed = json.loads(experiment.read_text()).get("instances")
            except (OSError, ValueError, AttributeError):
                listed = None
        labels = self.problems()
        rows: dict[str, dict[str, str]] = {}
        for item in listed if isinstance(listed, list) else []:
            if isinstance(item, dict) and str(item.get("label", "")) in labels:
                rows[str(item["label"])] = {
                    "suite": str(item.get("suite") or ""),
                    "member": str(item.get("member") or ""),
                }
        tags: dict[tuple[str, str], dict[str, str]] = {}
        for suite in sorted({r["suite"] for r in rows.values() if r["suite"]}):
            try:
                members = problem_registry.suite_members(suite)
            except ValueError:  # a plug-in suite not installed here: no tags
                continue
            for m in members:
                tags[(suite, m.label)] = dict(m.tags)
        names = sorted({k for t in tags.values() for k in t})
        table = []
        for label in labels:
            row = rows.get(label, {"suite": "", "member": ""})
            own = tags.get((row["suite"], row["member"]), {})
            table.append(
                {"problem": label, "suite": row["suite"], **{n: own.get(n, "") for n in names}}
            )
        return pd.DataFrame(table, columns=["problem", "suite", *names])

    @functools.cached_property
    def _traces(self) -> dict[str, GapTrace]:
        scales = {k: ReferenceScale.of(r) for k, r in self.reference_sets().items()}
        stored = [r for r in self.runs if r.folder is not None]
        if len(stored) < len(self.runs):  # runs held in memory: traced here
            return {run.key: gap_trace(run, scales[problem_label(run)]) for run in self.runs}
        # many runs: traced in worker processes, each answering the targets and the default
        # budgets there, so only events and hypervolumes come back
        budgets = tuple(self.default_budgets())
        jobs = [
            TraceJob(r.key, r.record, str(r.folder), scales[problem_label(r)], TARGETS, budgets)
            for r in stored
        ]
        return dict(zip((r.key for r in stored), prepared_traces(jobs), strict=True))

    def trace(self, key: str) -> GapTrace:
        """The hypervolume-gap trace of the run ``key`` (:class:`~benchmark.analysis.
        runtimes.GapTrace`: ``gap(evaluations)``, ``first_reaching(targets)``, ``curve()``,
        ``resolution``), against its problem's reference set; kept for the next call."""
        if key not in self._traces:
            raise ValueError(
                f"no finished run {key!r} in these results; one of {', '.join(self.keys[:5])}…"
            )
        return self._traces[key]

    def _ident(self, run: StoredRun) -> dict[str, Any]:
        return {
            "problem": problem_label(run),
            "algorithm": algorithm_label(run),
            "seed": run.config.seed_index,
            "key": run.key,
            "budget": int(run.config.budget),
        }

    def _failed_here(self) -> list[RunConfig]:
        """The runs that raised, on problems with a reference set (a problem none of whose
        runs finished has no reference, so no gap)."""
        refs = self.reference_sets()
        return [cfg for cfg in self.failed if cfg.problem.label in refs]

    def runtimes(self, targets: Sequence[float] | None = None) -> pd.DataFrame:
        """One row per (run, target): ``problem``, ``algorithm``, ``seed``, ``key``,
        ``budget`` (configured), ``target`` (a gap precision; default COCO's 58
        :data:`~benchmark.analysis.targets.TARGETS`), ``evaluations`` (the first evaluation
        whose archive reaches it; ``inf``: never), ``seconds`` (since the optimiser started,
        at the end of that evaluation's batch; ``inf``: never; NaN: not recorded, older
        runs), ``length`` (evaluations the run made) and ``resolution`` ("log": exact from
        the archive log; "checkpoints": older runs, the first checkpoint reaching it;
        "failed": a run that raised, reaching nothing) and ``first_generation`` (the
        evaluations of its first generation, its optimiser's population: where the area
        under the ECDF starts)."""
        if targets is None:
            return self._runtimes.copy()
        return self._runtime_rows(np.asarray(targets, dtype=float))

    @functools.cached_property
    def _runtimes(self) -> pd.DataFrame:
        return self._runtime_rows(TARGETS)

    def _runtime_rows(self, targets: np.ndarray) -> pd.DataFrame:
        traces = self._traces
        table = runtimes_table([(self._ident(r), traces[r.key]) for r in self.runs], targets)
        failed = [
            {
                "problem": cfg.problem.label,
                "algorithm": cfg.algorithm.label,
                "seed": cfg.seed_index,
                "key": "",
                "budget": int(cfg.budget),
                "target": t,
                "evaluations": np.inf,
                "seconds": np.inf,
                "length": int(cfg.budget),
                "resolution": "failed",
                "first_generation": _first_generation(cfg.algorithm.resolved, None),
            }
            for cfg in self._failed_here()
            for t in targets
        ]
        first = {
            r.key: _first_generation(
                r.config.algorithm.resolved,
                (r.record.get("details") or {}).get("effective_pop_size"),
            )
            for r in self.runs
        }
        table["first_generation"] = table["key"].map(first).astype(float)
        if failed:
            table = pd.concat([table, pd.DataFrame(failed)], ignore_index=True)
        return table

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

    def default_budgets(self) -> list[int]:
        """The budgets of :meth:`fixed_budget` by default: the budget and its tenth,
        hundredth and thousandth (those of at least one evaluation)."""
        b = self.budget()
        return sorted({max(1, round(b / 10**k)) for k in range(4) if b / 10**k >= 1})

    def fixed_budget(self, budgets: Sequence[int] | None = None) -> pd.DataFrame:
        """The gap at fixed budgets: per ``problem``, ``algorithm`` and ``budget`` (default
        :meth:`default_budgets`) the ``median``, ``q25``, ``q75`` and ``iqr`` of the runs'
        gaps after that many evaluations (``n`` runs; a run that raised has the gap of an
        empty archive), and the ``resolution`` ("log" exact, "checkpoints": the last
        checkpoint at or before the budget)."""
        chosen = self.default_budgets() if budgets is None else [int(b) for b in budgets]
        if not chosen or min(chosen) < 1:
            raise ValueError(f"budgets={budgets!r}; give evaluation counts of at least 1")
        rows = []
        for run in self.runs:
            trace = self._traces[run.key]
            gaps = trace.gap(np.asarray(chosen, dtype=float))
            ident = self._ident(run)
            rows += [
                (ident["problem"], ident["algorithm"], ident["seed"], b, g, trace.resolution)
                for b, g in zip(chosen, gaps, strict=True)
            ]
        refs = self.reference_sets()
        for cfg in self._failed_here():
            hv = ReferenceScale.of(refs[cfg.problem.label]).hv
            rows += [
                (cfg.problem.label, cfg.algorithm.label, cfg.seed_index, b, hv, "failed")
                for b in chosen
            ]
        gaps_frame = pd.DataFrame(
            rows, columns=["problem", "algorithm", "seed", "budget", "gap", "resolution"]
        )
        return aggregates.fixed_budget_table(gaps_frame)

    def fixed_time(self, seconds: Sequence[float] | Mapping[str, float]) -> pd.DataFrame:
        """The gap at fixed wall times: per ``problem``, ``algorithm`` and ``seconds`` since
        the optimiser started, as :meth:`fixed_budget`, plus ``evaluations`` (the median
        count the runs had finished by then); the per-run rows are :meth:`at_time`'s."""
        runs = self.at_time(seconds).drop(columns="hv")
        return aggregates.fixed_time_table(runs)

    def at_time(self, seconds: Sequence[float] | Mapping[str, float]) -> pd.DataFrame:
        """Every run read at fixed wall times: one row per (run, time) with ``problem``,
        ``algorithm``, ``seed``, ``seconds`` (since the optimiser started), ``gap`` and
        ``hv`` (the reference set's hypervolume minus the gap: the normalised hypervolume of
        the archive after the batches that ended by then), ``evaluations`` (how many that
        was) and ``resolution``. ``seconds`` is a list applied to every problem or a mapping
        problem -> one time (e.g. the median wall time of one optimiser's runs there, for a
        comparison at equal time). A run stops at its end: past its last batch it keeps its
        final archive (a run that finished its budget early is not given more evaluations);
        a run that raised has an empty archive (``hv`` 0, ``resolution`` "failed"). Exact
        for runs with a batch log ("log"); older runs without batch times raise
        ``ValueError``."""
        if isinstance(seconds, Mapping):
            chosen = {str(p): [float(t)] for p, t in seconds.items()}
        else:
            times = [float(t) for t in seconds]
            chosen = {r.config.problem.label: times for r in self.runs}
        if not chosen or any(not t or min(t) < 0 for t in chosen.values()):
            raise ValueError(f"seconds={seconds!r}; give non-negative wall times in seconds")
        rows = []
        for run in self.runs:
            ident = self._ident(run)
            if ident["problem"] not in chosen:
                continue
            times = chosen[ident["problem"]]
            trace = self._traces[run.key]
            done = trace.evaluations_by(np.asarray(times))
            if np.isnan(done).any():
                raise ValueError(
                    f"run {run.key} ({ident['algorithm']} on {ident['problem']}) recorded no "
                    "batch times (stored before format 3); re-run it for wall-time tables"
                )
            gaps = trace.gap(done)
            rows += [
                (ident["problem"], ident["algorithm"], ident["seed"], t, g,
                 trace.reference_hv - g, e, trace.resolution)
                for t, g, e in zip(times, gaps, done, strict=True)
            ]  # fmt: skip
        refs = self.reference_sets()
        for cfg in self._failed_here():
            hv = ReferenceScale.of(refs[cfg.problem.label]).hv
            rows += [
                (cfg.problem.label, cfg.algorithm.label, cfg.seed_index, t, hv, 0.0, 0.0, "failed")
                for t in chosen.get(cfg.problem.label, [])
            ]
        columns = ["problem", "algorithm", "seed", "seconds", "gap", "hv", "evaluations"]
        return pd.DataFrame(rows, columns=[*columns, "resolution"])

    def first_feasible(self) -> pd.DataFrame:
        """One row per run: ``problem``, ``algorithm``, ``seed``, ``first_feasible`` (the
        evaluation of its first feasible point; ``inf``: none; the first checkpoint with one
        for older runs), ``seconds`` (at the end of its batch) and ``resolution``."""
        rows = []
        for run in self.runs:
            trace = self._traces[run.key]
            first = trace.first_feasible
            ident = self._ident(run)
            seconds = float(trace.seconds(np.asarray([first]))[0])
            rows.append(
                (
                    ident["problem"],
                    ident["algorithm"],
                    ident["seed"],
                    first,
                    seconds,
                    trace.resolution,
                )
            )
        for cfg in self._failed_here():
            rows.append(
                (cfg.problem.label, cfg.algorithm.label, cfg.seed_index, np.inf, np.inf, "failed")
            )
        return pd.DataFrame(
            rows,
            columns=["problem", "algorithm", "seed", "first_feasible", "seconds", "resolution"],
        )

    def feasibility(self, by: str | None = None) -> pd.DataFrame:
        """The feasibility curve of every algorithm (whole experiment, or per group ``by``):
        [``by``], ``algorithm``, ``x`` (an evaluation count), ``fraction`` (of its runs with
        a feasible point by ``x``), ``runs``; an algorithm none of whose runs is ever
        feasible has one row with ``x`` NaN and fraction 0."""
        return aggregates.feasibility_table(self.first_feasible(), self._groups, by)

    def plot_ecdf(self, by: str | None = None, axis: str = "evaluations") -> Figure:
        """The runtime ECDFs of :meth:`ecdf`, one panel per group."""
        from .figures.ecdf import ecdf_figure

        table = self.ecdf(by, axis)
        if axis != "evaluations":
            return ecdf_figure(table, by=by, axis=axis)
        return ecdf_figure(
            table, by=by, axis=axis, budget=self.budget(), start=self.first_generation()
        )

    def first_generation(self) -> float:
        """The smallest first generation of the runs (their optimisers' population; 1 for
        none): where the evaluation axis of the ECDFs and the area under them start."""
        values = self._runtimes["first_generation"].dropna()
        return max(1.0, float(values.min())) if len(values) else 1.0

    def plot_feasibility(self, by: str | None = None) -> Figure:
        """The feasibility curves of :meth:`feasibility`, one panel per group."""
        from .figures.ecdf import feasibility_figure

        return feasibility_figure(self.feasibility(by), by=by, budget=self.budget())

    def errors(self) -> list[dict[str, Any]]:
        """Records of runs that raised (with their tracebacks); the next run retries them."""
        return self._store.errors()

    # --- figures -------------------------------------------------------------------------------
    def _problem(self, problem: str | None) -> str:
        labels = self.problems()
        if problem is None:
            if len(labels) == 1:
                return labels[0]
            raise ValueError(f"choose a problem: one of {', '.join(labels)}")
        if problem not in labels:
            raise ValueError(
                f"problem {problem!r} is not in these results; one of {', '.join(labels)}"
            )
        return problem

    def _members(self, label: str) -> list[StoredRun]:
        return [r for r in self.runs if problem_label(r) == label]

    def _labels(self, label: str) -> list[str]:
        ref = self.reference_sets()[label]
        return objectives.objective_labels(self._members(label)[0], ref.points.shape[1])

    def ranked_algorithms(self, problem: str | None = None) -> list[str]:
        """The problem's algorithms by median hypervolume, best first."""
        label = self._problem(problem)
        summary = self.summary()
        hv = summary[(summary.problem == label) & (summary.indicator == "hv")]
        return [str(a) for a in hv.sort_values("median", ascending=False).algorithm]

    def best_median_runs(self, problem: str | None = None) -> dict[str, StoredRun]:
        """Per algorithm, the run whose hv is the median (lower median for even counts)."""
        label = self._problem(problem)
        return selection.best_median_runs(self._members(label), self._tables[0], label)

    def plot_fronts(self, problem: str | None = None, *, runs: str = "best") -> Figure:
        """The feasible fronts of every algorithm: its best-median run, or ``runs="all"``."""
        if runs not in ("best", "all"):
            raise ValueError(f"runs={runs!r}; use 'best' or 'all'")
        label = self._problem(problem)
        chosen = self._members(label) if runs == "all" else self.best_median_runs(label).values()
        fronts: dict[str, list[np.ndarray]] = {}
        for r in chosen:
            fronts.setdefault(algorithm_label(r), []).append(r.objectives())
        return objectives.fronts_figure(
            fronts, self._labels(label), f"{label}: feasible non-dominated fronts"
        )

    def plot_anytime(self, problem: str | None = None) -> Figure:
        """Normalised hypervolume against evaluations, median and IQR over seeds."""
        label = self._problem(problem)
        frame = self._anytime
        return objectives.anytime_figure(
            frame[frame.problem == label], f"{label}: median and IQR over seeds"
        )

    def plot_min_objectives(self, problem: str | None = None) -> Figure:
        """The minimum of each objective in the archive against evaluations (Fig. 6)."""
        label = self._problem(problem)
        frame = self._anytime
        return objectives.min_objectives_figure(
            frame[frame.problem == label],
            self._labels(label),
            f"{label}: minimum objective values in the archive (median over seeds)",
        )

    def ranking(self, indicator: str = "hv", alpha: float = ALPHA) -> pd.DataFrame:
        """The optimisers ranked across every problem of the experiment by ``indicator``
        (Friedman over problems on the per-problem medians, then pairwise Wilcoxon signed-rank
        tests with Holm's correction: :mod:`benchmark.analysis.ranking`): one row per
        optimiser, best first, with ``mean_rank`` and the ones ``not_separated_from`` it at
        ``alpha``; ``attrs`` hold Friedman's statistic and p, the pairwise test's name, alpha
        and the number of problems."""
        return self._ranking(indicator, alpha).table()

    def plot_cd(self, indicator: str = "hv", alpha: float = ALPHA) -> Figure:
        """The critical-difference diagram of :meth:`ranking`."""
        from .analysis.ranking import plot_cd

        return plot_cd(self._ranking(indicator, alpha))

    def _ranking(self, indicator: str, alpha: float) -> Any:
        from . import indicators
        from .analysis.ranking import rank_across_problems

        # kept per arguments: the page asks for the table and the diagram of one ranking
        cache: dict[tuple[str, float], Any] = self.__dict__.setdefault("_rankings", {})
        if (indicator, alpha) not in cache:
            higher = indicators.describe(indicator).higher_is_better
            # the medians only (NaN the worst, as in the summary): no other indicator is computed
            medians = median_table(self._indicator_tidy(indicator), {indicator: higher})
            cache[indicator, alpha] = rank_across_problems(medians, indicator, higher, alpha)
        return cache[indicator, alpha]

    def plot_boxes(self, problem: str | None = None) -> Figure:
        """Every indicator over seeds, per algorithm."""
        return objectives.boxes_figure(self._tables[0], self._problem(problem))

    def eaf_runs(self, problem: str | None = None) -> dict[str, list[np.ndarray]]:
        """Per algorithm, each run's feasible objectives (n_i, m) in raw units, in seed order;
        a run without a feasible point, or one that raised, is an empty (0, m) array: it
        attains nothing but counts as a run in every attainment level (the EAF's runs)."""
        label = self._problem(problem)
        m = self._n_objectives(label)
        keyed: dict[str, list[tuple[int, np.ndarray]]] = {}
        for r in self._members(label):
            f = r.objectives() if len(r.front) else np.empty((0, m))
            keyed.setdefault(algorithm_label(r), []).append((r.config.seed_index, f))
        for cfg in self.failed:
            if cfg.problem.label == label:
                keyed.setdefault(cfg.algorithm.label, []).append((cfg.seed_index, np.empty((0, m))))
        return {
            alg: [f for _, f in sorted(runs, key=lambda t: t[0])]
            for alg, runs in sorted(keyed.items())
        }

    def plot_eaf(
        self,
        problem: str | None = None,
        *,
        bounds: tuple[Sequence[float], Sequence[float]] | None = None,
    ) -> Figure:
        """The best, median and worst attainment surfaces of every algorithm over its runs
        (one row per pair of objectives for three), in raw objective units; ``bounds``
        (lower, upper), each (m,), fixes the axes. Levels: see
        :mod:`benchmark.analysis.attainment`."""
        label = self._problem(problem)
        m = self._n_objectives(label)
        surfaces = {alg: attainment.pairwise_surfaces(runs, m=m) for alg, runs in self._eaf(label)}
        return eaf_plots.attainment_figure(
            surfaces,
            self._labels(label),
            f"{label}: attainment surfaces over runs (best, median, worst)",
            bounds=bounds,
        )

    def plot_eaf_diff(
        self,
        problem: str | None = None,
        a: str | None = None,
        b: str | None = None,
        *,
        bounds: tuple[Sequence[float], Sequence[float]] | None = None,
    ) -> Figure:
        """Where algorithm ``a`` attains more often than ``b`` (left) and the reverse (right),
        per pair of objectives; default: the first two algorithms by label (``b`` defaults to
        the first one other than ``a``)."""
        label = self._problem(problem)
        groups = dict(self._eaf(label))
        algs = sorted(groups)
        if len(algs) < 2:
            raise ValueError(
                f"an EAF difference compares two algorithms; {label} has runs of "
                f"{', '.join(algs)} only"
            )
        for name in (a, b):
            if name is not None and name not in groups:
                raise ValueError(
                    f"algorithm {name!r} has no runs on {label}; one of {', '.join(algs)}"
                )
        a = algs[0] if a is None else a
        b = next(x for x in algs if x != a) if b is None else b
        if a == b:
            raise ValueError(f"a={a!r} and b={b!r}: choose two different algorithms")
        return eaf_plots.eafdiff_figure(
            attainment.pairwise_differences(groups[a], groups[b], m=self._n_objectives(label)),
            self._labels(label),
            (a, b),
            f"{label}: EAF differences, {a} vs {b}",
            bounds=bounds,
        )

    def _n_objectives(self, label: str) -> int:
        return int(self.reference_sets()[label].points.shape[1])

    def _eaf(self, label: str) -> list[tuple[str, list[np.ndarray]]]:
        """:meth:`eaf_runs` of ``label`` with at least one feasible point among them."""
        groups = self.eaf_runs(label)
        if not any(len(f) for runs in groups.values() for f in runs):
            raise NotDrawn(f"no run on {label} has a feasible point: no attainment to draw")
        return list(groups.items())

    def solution(
        self,
        problem: str | None = None,
        algorithm: str | None = None,
        *,
        seed: int | None = None,
        pick: str = "knee",
    ) -> tuple[StoredRun, np.ndarray]:
        """(run, decision vector) of the ``pick`` (knee, min-f1, min-f2, min-f3) in the front
        of ``algorithm``'s run with ``seed`` (default: its best-median run)."""
        label = self._problem(problem)
        if pick not in table.PICKS:
            raise ValueError(f"pick={pick!r}; use one of {', '.join(table.PICKS)}")
        candidates = [r for r in self._members(label) if algorithm in (None, algorithm_label(r))]
        algs = sorted({algorithm_label(r) for r in candidates})
        if len(algs) != 1:
            valid = sorted({algorithm_label(r) for r in self._members(label)})
            raise ValueError(f"choose an algorithm: one of {', '.join(valid)}")
        if seed is None:
            run = self.best_median_runs(label)[algs[0]]
        else:
            found = [r for r in candidates if r.config.seed_index == seed]
            if not found:
                raise ValueError(f"no run of {algs[0]} with seed {seed} for {label}")
            run = found[0]
        if not len(run.front):  # NotDrawn: the figures built on it become a note, not a crash
            raise NotDrawn(
                f"run {run.key} ({algs[0]}, seed {run.config.seed_index}) has no feasible point"
            )
        ref = self.reference_sets()[label]
        return run, selection.pick_solution(run, pick, ref.ideal, ref.nadir)

    def plot_trajectory(
        self,
        problem: str | None = None,
        algorithm: str | None = None,
        *,
        seed: int | None = None,
        pick: str = "knee",
    ) -> Figure:
        """Joint angles, rates, jerks, end-effector pose and clearances over time of a chosen
        solution (robot problems, whose problem object can simulate), see :meth:`solution`."""
        return self._solution_figure(robot.trajectory_figure, problem, algorithm, seed, pick)

    def plot_arm(
        self,
        problem: str | None = None,
        algorithm: str | None = None,
        *,
        seed: int | None = None,
        pick: str = "knee",
    ) -> Figure:
        """Snapshots of the arm along a chosen solution's motion, with the obstacles."""
        return self._solution_figure(robot.arm_figure, problem, algorithm, seed, pick)

    def _solution_figure(
        self,
        draw: Any,
        problem: str | None,
        algorithm: str | None,
        seed: int | None,
        pick: str,
    ) -> Figure:
        run, x = self.solution(problem, algorithm, seed=seed, pick=pick)
        title = f"{problem_label(run)} {algorithm_label(run)} seed {run.config.seed_index} {pick}"
        figure: Figure = draw(robot.problem_of(run), x, title)
        return figure

    def group_columns(self) -> list[str]:
        """The columns of :meth:`problem_groups` worth splitting by: ``suite`` and every tag
        with more than one value."""
        groups = self._groups
        return [c for c in groups.columns[1:] if groups[c].nunique() > 1]

    def auc_by_groups(
        self, *, n_boot: int = aggregates.N_BOOT, seed: int = aggregates.BOOT_SEED
    ) -> pd.DataFrame:
        """:meth:`auc` for the whole experiment (``group`` = ``all``) and for every value of
        each :meth:`group_columns` column (``group`` = ``name = value``), stacked."""
        parts = [self.auc(n_boot=n_boot, seed=seed).assign(group="all")]
        for column in self.group_columns():
            table = self.auc(column, n_boot=n_boot, seed=seed)
            parts.append(
                table.assign(group=[f"{column} = {v or '(none)'}" for v in table[column]]).drop(
                    columns=column
                )
            )
        table = pd.concat(parts, ignore_index=True)
        return table[["group", *[c for c in table.columns if c != "group"]]]

    def write_suite_tables(self) -> list[Path]:
        """Write the suite-level tables of ``bench report --suite-tables`` under
        ``directory/report/suite``: ``auc``, ``ert``, ``fixed_budget``, ``feasibility`` and
        (when the experiment can be ranked) ``ranking`` (:meth:`ranking` of hv), each as CSV
        (every value; ``ert`` and ``fixed_budget`` name each problem's ``reference``
        normalisation), Markdown and LaTeX (booktabs, escaped; the captions name the
        normalisations); return the paths (:mod:`benchmark.analysis.suite_tables`)."""
        from .analysis import suite_tables as st

        # every gap is relative to a reference set: the tables name the normalisation
        names = {k: str(getattr(r, "name", r.kind)) for k, r in self.reference_sets().items()}
        used = ", ".join(sorted(set(names.values())))
        auc = self.auc_by_groups()
        ert = self.ert().assign(reference=lambda t: t.problem.map(names))
        fixed = self.fixed_budget().assign(reference=lambda t: t.problem.map(names))
        feasible = aggregates.feasibility_at(self.first_feasible(), self.default_budgets())
        n = len(TARGETS)
        tables = [
            ("auc", auc, st.auc_display(auc),
             f"Area under the runtime ECDF ({n} hypervolume-gap targets, log evaluations 1 to "
             f"the budget) with its {auc.confidence.iloc[0]:.0%} bootstrap interval over "
             f"instances ({auc.n_boot.iloc[0]} draws, seed {auc.seed.iloc[0]}); reference "
             f"sets: {used}"),
            ("ert", ert, st.ert_display(ert),
             "ERT (expected evaluations with simulated restarts) to each hypervolume-gap "
             f"target, with successful/all runs; reference sets: {used}"),
            ("fixed_budget", fixed, st.fixed_budget_display(fixed),
             f"Hypervolume gap after e evaluations: median (IQR) over seeds; reference sets: {used}"),
            ("feasibility", feasible, st.feasibility_display(feasible),
             "Fraction of runs with a feasible point within e evaluations"),
        ]  # fmt: skip
        try:
            ranking = self.ranking()
        except ValueError:  # fewer problems or optimisers than a ranking needs: no table
            ranking = None
        if ranking is not None:
            a = ranking.attrs
            shown = ranking.assign(mean_rank=[f"{v:.2f}" for v in ranking.mean_rank])
            caption = (
                f"Mean rank by median hv over {a['n_problems']} problems (Friedman p = "
                f"{a['friedman_p']:.2g}; not separated: by {a['pairwise_test']} at "
                f"α = {a['alpha']:g})"
            )
            tables.append(("ranking", ranking, shown, caption))
        return st.write_tables(self.directory / "report" / "suite", tables)

    def save_suite_plots(
        self, figures: Sequence[str] | None = None, not_drawn: list[str] | None = None
    ) -> list[Path]:
        """Save the experiment-level figures under ``directory/plots`` and return the paths:
        ``ecdf_evaluations``, ``ecdf_seconds`` (when any run recorded seconds),
        ``ecdf_<group>`` per :meth:`group_columns` column, ``feasibility`` and ``cd_hv``
        (the critical-difference diagram, when the experiment can be ranked). ``figures``
        keeps those whose stem starts with one of the names; a figure so asked for that the
        data cannot give is appended to ``not_drawn`` as ``"stem: why"``."""
        from .analysis.ranking import plot_cd
        from .figures.ecdf import ecdf_figure, feasibility_figure

        wanted = None if figures is None else tuple(figures)

        def keep(stem: str) -> bool:
            return wanted is None or stem.startswith(wanted)

        # (stem, drawing function, its arguments): drawn and saved in worker processes when
        # there are several, since each is independent of the others
        specs: list[output.FigureSpec] = []
        budget, start = self.budget(), self.first_generation()
        if keep("ecdf_evaluations"):
            specs.append(
                (
                    "ecdf_evaluations",
                    ecdf_figure,
                    (self.ecdf(),),
                    {"budget": budget, "start": start},
                )
            )
        asked = [] if not_drawn is None or wanted is None else not_drawn
        if keep("ecdf_seconds"):
            if np.isfinite(self._runtimes["seconds"]).any():
                table = self.ecdf(axis="seconds")
                specs.append(("ecdf_seconds", ecdf_figure, (table,), {"axis": "seconds"}))
            else:
                asked.append("ecdf_seconds: no run recorded its seconds")
        for column in self.group_columns():
            if keep(f"ecdf_{column}"):
                table = self.ecdf(column)
                options = {"by": column, "budget": budget, "start": start}
                specs.append((f"ecdf_{column}", ecdf_figure, (table,), options))
        if keep("feasibility"):
            table = self.feasibility()
            specs.append(("feasibility", feasibility_figure, (table,), {"budget": budget}))
        if keep("cd_hv"):
            try:
                specs.append(("cd_hv", plot_cd, (self._ranking("hv", ALPHA),), {}))
            except ValueError as exc:  # fewer problems or optimisers than a ranking needs
                asked.append(f"cd_hv: {exc}")
        return output.save_figures(specs, self.directory / "plots")

    # --- files ---------------------------------------------------------------------------------
    def write_report(self) -> Path:
        """Write the tables of ``bench report`` under ``directory/report`` and return it."""
        return write_report(
            self.directory,
            self.tidy(),
            self.summary(),
            self.reference_sets(),
            skipped_damaged=[c.key for c in self.damaged],
        )

    def save_plots(
        self,
        runs: str = "best",
        picks: Sequence[str] = table.DEFAULT_PICKS,
        *,
        figures: Sequence[str] | None = None,
    ) -> list[Path]:
        """Save every figure of the figure table (:mod:`benchmark.figures`) that applies to
        each problem, as PNG and PDF under ``directory/plots`` — what ``bench plot`` writes —
        and return the paths. Built in: per problem the fronts (``runs``: each algorithm's
        best-median run or all), anytime and minimum-objective curves, box plots, the
        attainment surfaces and EAF differences (every pair; with more than four algorithms
        the best by median hypervolume against its three runners-up) and, for problems
        tagged ``robot``, the trajectory and arm figures of each of the ``picks`` of every
        algorithm's best-median run. ``figures`` draws only the figures of those names. A
        figure with nothing to draw (e.g. no feasible point for an attainment function) is
        left out. The experiment-level figures ``bench plot`` adds (runtime ECDFs,
        feasibility, CD diagram) are :meth:`save_suite_plots`'s."""
        options = PlotOptions(runs=runs, picks=tuple(picks))
        folder = self.directory / "plots"
        paths: list[Path] = []
        for item in table.draw_all(self, options, only=figures):
            if item.figure is not None:
                paths += output.save_figure(item.figure, folder, item.stem)
        return paths


def _first_generation(resolved: Any, effective: Any) -> float:
    """The evaluations of a run's first generation: the population its optimiser used (its
    record's ``effective_pop_size``), else its configured ``pop_size``, else 1 (an optimiser
    without generations: every evaluation is its own)."""
    for value in (effective, (resolved or {}).get("pop_size")):
        if isinstance(value, int | float) and not isinstance(value, bool) and value >= 1:
            return float(value)
    return 1.0
