"""What an experiment can be given, declared once, importable without the optimisers.

This module imports only the standard library, so the ``bench`` command line can show the
options of ``bench run`` (and catch :class:`ConfigError`) without importing the registries,
CasADi or pandas; :mod:`.config` validates against the registries.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .component import ComponentSpec


class ConfigError(ValueError):
    """Invalid experiment configuration (the message names the value and the fix)."""


#: the presets by name; their values come from the optimisers' registry when an experiment is
#: built (:func:`benchmark.experiments.config.preset_values`), so this module stays light
PRESET_NAMES = ("paper",)

#: what ``budget`` and ``seeds`` are when neither the file, the flags nor the preset say
DEFAULT_BUDGET, DEFAULT_SEEDS = 20_000, 10
#: the optimiser run (and timed by ``bench overhead``) when none is named: the paper's MOPSO
DEFAULT_ALGORITHM = "mopso"

#: the evaluation cap of a time-budgeted run when no budget is given: none in practice
UNCAPPED_BUDGET = 10**9

_NAMES = "name, module:callable, repeatable or a comma list"


@dataclass(frozen=True)
class ExperimentOptions:
    """The options of an experiment, each declared once (:mod:`algorithms.core.options`):
    the fields of :class:`~benchmark.experiments.config.Experiment`, which validates them, the
    keys of an experiment file and the flags of ``bench run``. Build an ``Experiment``, not
    this class, which checks nothing."""

    name: str = field(
        default="default",
        metadata={
            "help": "experiment name = subfolder of --out",
            "metavar": "EXPERIMENT",
            "remedy": "use 1-64 letters, digits, '.', '_' or '-'",
        },
    )
    out: Path | str | None = field(
        default=None,
        metadata={
            "help": "results folder; relative paths are taken from the current folder",
            "default_text": "$TRAJBENCH_RESULTS, else the checkout's results/, else $XDG_DATA_HOME/trajbench/results",
            "metavar": "DIR",
        },
    )
    budget: int | None = field(
        default=None,
        metadata={
            "help": "evaluations per run, the same for every algorithm",
            "int": (1, 10**12),
            "none": True,
            "default_text": f"{DEFAULT_BUDGET}, or the preset's",
            "metavar": "EVALS",
        },
    )
    time_budget: float | None = field(
        default=None,
        metadata={
            "help": "seconds of each run's own clock (optimiser and evaluations; set-up "
            "excluded): a run stops at its first generation boundary past it, and the "
            "evaluation budget only caps it",
            "above": 0,
            "number": (None, 10**7),
            "none": True,
            "default_text": "none: the evaluation budget ends each run",
            "metavar": "SECONDS",
        },
    )
    pop: int | None = field(
        default=None,
        metadata={
            "help": "pop_size of every algorithm",
            "default_text": "each algorithm's own: 100, but mopso-paper 1000 and ipopt-ms 300 starts",
            "metavar": "SIZE",
        },
    )
    seeds: int | None = field(
        default=None,
        metadata={
            "help": "seed indices 0..N-1",
            "int": (1, 100_000),
            "none": True,
            "default_text": str(DEFAULT_SEEDS),
            "metavar": "N",
        },
    )
    seed_list: Sequence[int] | str | None = field(
        default=None,
        metadata={
            "help": "explicit seed indices, e.g. 0,3,7 (instead of seeds)",
            "default_text": "none",
            "flag": "--seed-list",
            "metavar": "I,J,..",
        },
    )
    master_seed: int = field(
        default=0,
        metadata={"help": "master seed of the SeedSequence", "int": (0, 2**63 - 1)},
    )
    checkpoints: int = field(
        default=20,
        metadata={
            "help": "archive snapshots per run for anytime curves",
            "int": (1, 10_000),
        },
    )
    preset: str | None = field(
        default=None,
        metadata={
            "help": "'paper': the scale of the mopso-paper entry (its swarm and repository; "
            "bench list -v) for 100 flights",
            "choices": PRESET_NAMES,
            "none": True,
            "default_text": "none",
        },
    )
    problems: Sequence[ComponentSpec] | None = field(
        default=None,
        metadata={
            "help": f"problem ({_NAMES})",
            "default_text": "paper, none with --suite",
            "flag": "--problem",
            "metavar": "NAME",
            "repeat": True,
        },
    )
    suites: Sequence[str] | str | None = field(
        default=None,
        metadata={
            "help": "suite of problems, each member run as a problem (repeatable or a comma "
            "list; see `bench list`); a name ending in .json is a suite file of `bench suite "
            "generate` (also --suite-file FILE)",
            "default_text": "none",
            "flag": "--suite",
            "aliases": ("--suite-file",),
            "metavar": "SUITE",
            "repeat": True,
        },
    )
    algorithms: Sequence[ComponentSpec] = field(
        default=(DEFAULT_ALGORITHM,),
        metadata={
            "help": f"algorithm ({_NAMES})",
            "default_text": DEFAULT_ALGORITHM,
            "flag": "--algo",
            "metavar": "NAME",
            "repeat": True,
        },
    )
    problem_suites: Sequence[str] | None = field(
        default=None,
        metadata={
            "help": "per problem, the suite it came from ('' when listed itself); set by "
            "validation",
            "cli": False,
            "file": False,
        },
    )
    source: str = field(
        default="Python",
        compare=False,
        metadata={"help": "where the configuration came from", "cli": False, "file": False},
    )


#: the keys of an experiment file: the declared options but the derived ones (``source``,
#: ``problem_suites``); ``suite = "NAME"`` and ``suite_file = "FILE"`` are accepted as one entry
#: of ``suites``
TOML_KEYS = tuple(f.name for f in fields(ExperimentOptions) if f.metadata.get("file", True))
