"""How much a study's verdicts depend on who made its reference sets (docs/references.md).

A union reference set is made of runs; an optimiser that contributed many of its points may be
favoured by it (its front *is* the reference) or the others may look better without it (the
nadir moves). :func:`leave_one_out` measures this: for every algorithm that contributed runs,
the reference sets are rebuilt from all runs but that algorithm's, every study is re-scored
against them, and its verdicts are compared with those under the full reference:

* per problem, the **best** optimiser by median hypervolume and the **top group** (the best
  and every optimiser its paired test does not separate from it at ``alpha``);
* across the problems, the **leader** by mean Friedman rank and the **separated pairs** of the
  pairwise Wilcoxon–Holm tests (:mod:`benchmark.analysis.ranking`).

The rebuilt references are ordinary collection files (``bench reference build --without-algo``
makes the same ones) written to a folder the caller names.

Run from a checkout's root (the command prints the table):

The leave-one-out sensitivity of the studies' verdicts to their reference sets
(docs/references.md): every algorithm of the reference union left out in turn.

    python -m studies.sensitivity --campaign reference-campaign-v2-robot \
        --campaign reference-campaign-v2-suite --study comparison --study suite-comparison \
        --study suite-study [--out DIR] [--csv FILE]

Prints, in Markdown, one row per study and left-out algorithm: on how many problems the best
optimiser or the top group changed, whether the leader across problems changed, how many
pairwise decisions flipped, and which. ``--csv`` also writes the table as printed (docs/data/comparison/sensitivity.csv).
"""

from __future__ import annotations

import argparse
import itertools
import tempfile
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from benchmark.analysis import references
from benchmark.analysis.ranking import rank_across_problems
from benchmark.analysis.reference_build import campaign_record, union_entries
from benchmark.analysis.report import indicator_summary, plain_markdown
from benchmark.analysis.statistics import ALPHA
from benchmark.paths import results_dir
from benchmark.results import Results
from benchmark.store import StoredRun

__all__ = ["Verdicts", "leave_one_out", "reference_file", "verdicts"]

#: the indicator whose verdicts are compared (higher is better)
INDICATOR = "hv"


@dataclass(frozen=True)
class Verdicts:
    """A study's verdicts: per problem label the best optimiser and the top group; across the
    problems the leader and the separated pairs (each pair sorted), or None and an empty set
    when the study has too few problems or optimisers for a ranking."""

    best: Mapping[str, str]
    top: Mapping[str, frozenset[str]]
    leader: str | None
    separated: frozenset[tuple[str, str]]


def verdicts(results: Results, alpha: float = ALPHA, references: Sequence[Path] = ()) -> Verdicts:
    """The :class:`Verdicts` of ``results`` by hypervolume at ``alpha``, normalised by the
    collection files ``references`` first (then as every report chooses). Only the final
    fronts' hypervolumes are computed: no other indicator, no runtime trace."""
    rows = indicator_summary(results.runs, results.failed, [INDICATOR], references=references)
    best: dict[str, str] = {}
    top: dict[str, frozenset[str]] = {}
    for problem, part in rows.groupby("problem", sort=True):
        winner = str(part.best.iloc[0])
        best[str(problem)] = winner
        kept = part[(part.algorithm == winner) | (part.p_holm >= alpha)]
        top[str(problem)] = frozenset(kept.algorithm.astype(str))
    try:
        ranking = rank_across_problems(rows, INDICATOR, True, alpha)
    except ValueError:  # fewer than 2 problems or 3 optimisers: no ranking to compare
        return Verdicts(best, top, None, frozenset())
    separated = {
        (a, b)
        for a, b in itertools.combinations(sorted(map(str, ranking.ranks.index)), 2)
        if ranking.pairwise.at[a, b] < alpha
    }
    return Verdicts(best, top, str(ranking.ranks.index[0]), frozenset(separated))


def reference_file(
    runs: Sequence[StoredRun], sources: Sequence[str], path: Path, without: Sequence[str] = ()
) -> Path:
    """Write the union collection of ``runs`` (from the experiments named ``sources``) minus
    those of the labels ``without`` to ``path`` (uncompressed) and return it. ``ValueError``
    when a problem is left without a feasible point: its verdicts would fall back to another
    reference, not be measured against this one."""
    kept = [r for r in runs if r.config.algorithm.label not in without]
    entries, left_out = union_entries(kept)
    if left_out:
        raise ValueError(
            f"without {', '.join(without) or 'nothing'} no run of {', '.join(left_out)} has a "
            "feasible point: there is no reference set to re-judge it against"
        )
    made = campaign_record(kept, sources, without=without)
    path.write_text(references.render(path.stem, 1, made, entries))
    return path


def leave_one_out(
    studies: Mapping[str, Path],
    campaigns: Sequence[Path],
    workdir: Path,
    alpha: float = ALPHA,
    progress: Callable[[str], None] | None = None,
) -> pd.DataFrame:
    """One row per (study, left-out algorithm): how the verdicts of each study (name →
    experiment folder) change when the reference is the union of the runs of ``campaigns``
    (experiment folders) and of the studies without that algorithm's runs, against the union
    of all of them. Columns: ``study``,
    ``left_out``, ``problems``; ``best_changed`` and ``top_changed`` (problems whose best or
    top group differs), ``leader_changed`` (bool), ``pairs_flipped`` (pairs separated under
    one reference only), ``changes`` (the problems and how: ``label: a → b``). ``workdir``
    receives the collection files."""
    workdir.mkdir(parents=True, exist_ok=True)
    opened = {name: Results(folder).require_runs() for name, folder in studies.items()}
    every = [r for f in campaigns for r in Results(f).require_runs().runs]
    every += [r for results in opened.values() for r in results.runs]
    unique = list({r.key: r for r in every}.values())
    sources = [f.name for f in [*campaigns, *studies.values()]]
    labels = sorted({r.config.algorithm.label for r in unique})
    full = reference_file(unique, sources, workdir / "loo-all.json")
    baseline = {name: verdicts(r, alpha, [full]) for name, r in opened.items()}
    rows = []
    for label in labels:
        path = reference_file(unique, sources, workdir / f"loo-{label}.json", without=[label])
        for name, results in opened.items():
            if progress is not None:
                progress(f"{name} without {label}")
            rows.append(_compare(name, label, baseline[name], verdicts(results, alpha, [path])))
    return pd.DataFrame(rows)


def _compare(study: str, label: str, old: Verdicts, new: Verdicts) -> dict[str, object]:
    changes = [
        f"{p}: best {old.best[p]} → {new.best.get(p)}"
        for p in old.best
        if new.best.get(p) != old.best[p]
    ]
    top_changed = [p for p in old.top if new.top.get(p) != old.top[p]]
    changes += [
        f"{p}: top {_group(old.top[p])} → {_group(new.top.get(p, frozenset()))}"
        for p in top_changed
        if new.best.get(p) == old.best[p]
    ]
    if new.leader != old.leader:
        changes.append(f"leader {old.leader} → {new.leader}")
    return {
        "study": study,
        "left_out": label,
        "problems": len(old.best),
        "best_changed": sum(new.best.get(p) != old.best[p] for p in old.best),
        "top_changed": len(top_changed),
        "leader_changed": new.leader != old.leader,
        "pairs_flipped": len(old.separated ^ new.separated),
        "changes": "; ".join(changes),
    }


def _group(names: frozenset[str]) -> str:
    return "{" + ", ".join(sorted(names)) + "}"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=None, help="results folder")
    parser.add_argument("--campaign", action="append", required=True, help="a reference campaign")
    parser.add_argument("--study", action="append", required=True, help="a study to re-judge")
    parser.add_argument("--csv", type=Path, default=None, help="also write the table here")
    args = parser.parse_args(argv)
    out = args.out if args.out is not None else results_dir()
    with tempfile.TemporaryDirectory() as work:
        table = leave_one_out(
            {name: out / name for name in args.study},
            [out / name for name in args.campaign],
            Path(work),
            progress=lambda msg: print(f"  {msg}", flush=True),
        )
    printed = printed_table(table)
    print(plain_markdown(printed))
    if args.csv is not None:
        printed.to_csv(args.csv, index=False)


def printed_table(table: pd.DataFrame) -> pd.DataFrame:
    """The table as docs/comparison.md shows it (docs/data/comparison/sensitivity.csv)."""
    return pd.DataFrame(
        {
            "study": table.study,
            "reference without": table.left_out,
            "best changed": table.best_changed.astype(str),
            "top group changed": table.top_changed.astype(str),
            "leader changed": table.leader_changed.map({True: "yes", False: "no"}),
            "pairs flipped": table.pairs_flipped.astype(str),
            "what changed": table.changes.replace("", "–"),
        }
    )


if __name__ == "__main__":
    main()
