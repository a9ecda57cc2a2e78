"""``bench trajectory``: the joint trajectory of a chosen solution, as files a controller and a
person can use.

For one problem of an experiment, the solution :func:`~benchmark.analysis.selection.solution`
picks (by default the knee of the best-median run of the best algorithm by median
hypervolume) is decoded by the problem's own rollout and written into one folder:

* ``trajectory.csv`` — columns ``t, q1..qn, qd1..qdn, qdd1..qddn, tau1..taun, d_min`` at the
  rollout's grid, or resampled at a rate (:mod:`problems.planning.export`);
* ``trajectory.json`` — the same samples in the layout of ROS's
  ``trajectory_msgs/JointTrajectory``;
* ``solution.json`` — which run and solution it is: run key, problem, algorithm, seed, pick,
  the decision vector, its objectives and constraints, feasibility, joint names, units;
* ``animation.gif`` (or ``.mp4``) — the arm moving through the scene
  (:mod:`benchmark.figures.animation`).

Every file is written atomically; the default folder is
``OUT/NAME/trajectory/<problem>/<algorithm>-seed<k>-<pick>/``, so two choices never share one.
"""

from __future__ import annotations

import csv
import io
import json
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from . import atomic
from .analysis import selection
from .analysis.report import algorithm_label, problem_label
from .figures.output import slug

if TYPE_CHECKING:
    from problems.planning.export import Samples

    from .results import Results

#: what ``animation`` may be: a file kind, or none
ANIMATIONS = ("gif", "mp4", "none")


@dataclass(frozen=True)
class TrajectoryFiles:
    """What :func:`write_trajectory` chose and wrote: the run, the pick, the folder and files,
    the number of samples, and whether the solution is feasible."""

    key: str
    problem: str
    algorithm: str
    seed: int
    pick: str
    folder: Path
    paths: tuple[Path, ...]
    samples: int
    feasible: bool


def write_trajectory(
    results: Results,
    problem: str | None = None,
    algorithm: str | None = None,
    *,
    seed: int | None = None,
    pick: str = "knee",
    rate: float | None = None,
    to: Path | str | None = None,
    animation: str = "gif",
    frames: int = 60,
) -> TrajectoryFiles:
    """Decode the chosen solution and write its files (see the module docstring).

    ``problem``: a problem label of the experiment (required when it has several);
    ``algorithm``: default the best by median hypervolume on that problem; ``seed``: default
    the algorithm's best-median run; ``pick``: ``knee``, ``min-f1``..``min-f3`` or a row
    number of the run's front; ``rate`` (Hz): resample, default the rollout's grid; ``to``: the
    folder; ``animation``: ``gif``, ``mp4`` or ``none``; ``frames``: frames of the animation.
    ``ValueError`` for a problem that cannot simulate (not a robot problem) or bad input."""
    from problems.planning import export

    if animation not in ANIMATIONS:
        raise ValueError(f"animation={animation!r}; use one of {', '.join(ANIMATIONS)}")
    if rate is not None:
        export.check_rate(rate)  # before any work
    chosen = choose(results, problem, algorithm, seed=seed, pick=pick)
    run, built, sim, name, seed_index = (
        chosen.run, chosen.problem, chosen.sim, chosen.algorithm, chosen.seed
    )  # fmt: skip
    samples = export.samples(sim, rate)
    folder = (
        Path(to)
        if to is not None
        else default_folder(results, chosen.label, name, seed_index, pick)
    )
    joints = tuple(j.name for j in built.robot.joints)
    paths = [
        atomic.write_text(folder / "trajectory.csv", _csv(samples)),
        atomic.write_text(
            folder / "trajectory.json",
            json.dumps(export.joint_trajectory(samples, joints), indent=1) + "\n",
        ),
        atomic.write_text(
            folder / "solution.json",
            json.dumps(
                {
                    "run": run.key,
                    "problem": problem_label(run),
                    "algorithm": name,
                    "seed": seed_index,
                    "pick": pick,
                    "x": sim.x.tolist(),
                    "F": sim.F.tolist(),
                    "G": sim.G.tolist(),
                    "feasible": sim.feasible,
                    "joint_names": list(joints),
                    "samples": len(samples.t),
                    "rate_hz": rate,
                    "units": {"t": "s", "q": "rad", "qd": "rad/s", "qdd": "rad/s^2",
                              "tau": "N m", "d_min": "m"},
                },
                indent=1,
            )
            + "\n",
        ),
    ]  # fmt: skip
    if animation != "none":
        from .figures.animation import write_animation

        target = folder / f"animation.{animation}"
        with atomic.atomic_path(target) as tmp:
            write_animation(
                built,
                sim,
                tmp,
                frames=frames,
                title=f"{chosen.label} {name} seed {seed_index} {pick}",
            )
        paths.append(target)
    return TrajectoryFiles(
        key=run.key,
        problem=problem_label(run),
        algorithm=name,
        seed=seed_index,
        pick=pick,
        folder=folder,
        paths=tuple(paths),
        samples=len(samples.t),
        feasible=sim.feasible,
    )


@dataclass(frozen=True)
class Choice:
    """A decoded solution: its run, the problem object, the rollout, the problem label, the
    algorithm label, the seed index and the pick."""

    run: Any
    problem: Any
    sim: Any
    label: str
    algorithm: str
    seed: int
    pick: str


def choose(
    results: Results,
    problem: str | None = None,
    algorithm: str | None = None,
    *,
    seed: int | None = None,
    pick: str = "knee",
) -> Choice:
    """The solution ``bench trajectory`` writes, decoded (see :func:`write_trajectory` for the
    defaults); ``ValueError`` for a problem that is not a trajectory problem."""
    from problems.planning.problem import TrajectoryProblem

    from .figures.robot import problem_of, simulation

    label = selection.choose_problem(results, problem)
    if algorithm is None:
        algorithm = selection.ranked_algorithms(results, label)[0]
    run, x = selection.solution(results, label, algorithm, seed=seed, pick=pick)
    built = problem_of(run)
    if not isinstance(built, TrajectoryProblem):
        raise ValueError(
            f"problem {label!r} is not a trajectory problem: it has no joint trajectory to write"
        )
    seed_index = int(run.config.seed_index)
    return Choice(run, built, simulation(built, x), label, algorithm_label(run), seed_index, pick)


def animation_gif(results: Results, problem: str, frames: int = 36) -> tuple[bytes, str]:
    """The animation of ``problem``'s default choice as GIF bytes, and its caption (the page
    embeds it)."""
    import tempfile

    from .figures.animation import write_animation

    chosen = choose(results, problem)
    title = f"{chosen.algorithm} seed {chosen.seed} {chosen.pick}"
    with tempfile.TemporaryDirectory(prefix="trajbench-animation-") as tmp:
        path = Path(tmp) / "animation.gif"
        write_animation(chosen.problem, chosen.sim, path, frames=frames, title=title, size=4.5)
        data = path.read_bytes()
    return data, f"{problem}: the arm along the {chosen.pick} solution of {title}"


def default_folder(results: Results, problem: str, algorithm: str, seed: int, pick: str) -> Path:
    """``<experiment>/trajectory/<problem>/<algorithm>-seed<seed>-<pick>``."""
    return results.directory / "trajectory" / slug(problem) / slug(f"{algorithm}-seed{seed}-{pick}")


def _csv(samples: Samples) -> str:
    from problems.planning import export

    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(export.columns(samples.n_joints))
    writer.writerows([repr(float(v)) for v in row] for row in np.asarray(export.table(samples)))
    return buffer.getvalue()
