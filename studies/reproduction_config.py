"""What ``python -m studies reproduce`` runs, declared once (:mod:`algorithms.core.options`): the
dataclass, the command's flags with their defaults in ``--help`` and the command line the page
echoes all come from these fields. Light (standard library only), so ``python -m studies reproduce
--help`` imports none of the study."""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any

from benchmark.experiments.options import ExperimentOptions

if TYPE_CHECKING:
    from benchmark.experiments.config import Experiment

_COUNT = (1, 10_000_000)
#: the rules of an experiment's options, which the study's seeds and budget are
_EXPERIMENT = {f.name: f.metadata for f in fields(ExperimentOptions)}


@dataclass(frozen=True)
class ReproductionConfig:
    """What ``python -m studies reproduce`` runs; the defaults are the paper's study."""

    seeds: int = field(default=10, metadata={"help": "seeds", "int": _EXPERIMENT["seeds"]["int"]})
    budget: int = field(
        default=101_000,
        metadata={"help": "evaluations per run", "int": _EXPERIMENT["budget"]["int"]},
    )
    # checked by the one pop_size rule (algorithms.population) in __post_init__
    pop: int = field(default=1000, metadata={"help": "MOPSO swarm n_P"})
    archive: int = field(default=1500, metadata={"help": "MOPSO repository n_R", "int": _COUNT})
    nsga2_pops: tuple[int, ...] = field(
        default=(100, 1000),
        metadata={
            "help": "NSGA-II populations to compare at the same budget",
            "default_text": "100,1000",
            "flag": "--nsga2-pop",
            "metavar": "P[,P...]",
        },
    )
    # checked by the problem's own n_steps rule when the experiment is built (before any run)
    n_steps: int = field(default=400, metadata={"help": "time steps N", "flag": "--steps"})
    out: Path | None = field(default=None, metadata={"help": "results folder", "cli": False})
    name: str = field(default="reproduction", metadata={"help": "experiment name", "cli": False})
    #: None: the checkout's docs/ (see benchmark.paths.docs_dir)
    docs: Path | None = field(default=None, metadata={"help": "where the page goes", "cli": False})
    jobs: int = field(default=1, metadata={"help": "worker processes", "int": (1, 10_000)})

    def __post_init__(self) -> None:
        from algorithms.core.options import check
        from algorithms.population import check_pop_size

        check(self)
        check_pop_size(self.pop, "pop")
        if not self.nsga2_pops or any(
            isinstance(p, bool) or not isinstance(p, int) or p < 1 for p in self.nsga2_pops
        ):
            raise ValueError(f"nsga2_pops={self.nsga2_pops!r}: populations must be integers >= 1")

    def experiment(self) -> Experiment:
        from benchmark.experiments.config import Experiment

        problem = "paper" if self.n_steps == 400 else ("paper", {"n_steps": self.n_steps})
        algs: list[Any] = [("mopso", {"archive_size": self.archive, "c1": 2.05, "c2": 2.05})]
        algs += [("nsga2", {"pop_size": p}) for p in self.nsga2_pops]
        return Experiment(
            name=self.name,
            out=self.out,
            problems=[problem],
            algorithms=algs,
            seeds=self.seeds,
            budget=self.budget,
            pop=self.pop,
            checkpoints=max(2, self.budget // self.pop),
        )
