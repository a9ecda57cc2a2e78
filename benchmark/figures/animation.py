"""The arm moving through its scene: an animation of one decoded rollout (``bench trajectory``).

Each frame draws the capsule axes of every link at one sample of the motion, the tool path up
to that time and the obstacles, in metres at true scale (:func:`~.robot.true_scale`), with the
nodes placed by the rollout's own kinematics (:func:`~.robot.arm_node_positions`). GIF needs
only Pillow (a dependency of matplotlib); MP4 needs ``ffmpeg`` on the PATH.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from problems.planning.problem import Simulation, TrajectoryProblem

from .robot import arm_node_positions, draw_obstacles, obstacle_points, true_scale

#: the file kinds an animation can be written as, by suffix
FORMATS = ("gif", "mp4")


def write_animation(
    problem: TrajectoryProblem,
    sim: Simulation,
    path: Path,
    *,
    frames: int = 60,
    fps: int = 15,
    title: str = "",
    size: float = 6.0,
) -> Path:
    """Write the motion of ``sim`` (a rollout of ``problem``) to ``path`` (``.gif`` or
    ``.mp4``): ``frames`` samples evenly spread over ``[0, t_final]`` (the last one is the
    end pose), played at ``fps`` frames per second. Returns ``path``."""
    kind = path.suffix.lstrip(".").lower()
    if kind not in FORMATS:
        raise ValueError(f"animation {path.name!r}: the suffix must be one of .gif, .mp4")
    if frames < 2 or fps < 1:
        raise ValueError(f"frames={frames}, fps={fps}: need frames >= 2 and fps >= 1")
    if kind == "mp4" and shutil.which("ffmpeg") is None:
        raise ValueError(
            "an MP4 animation needs ffmpeg on the PATH (Debian: apt-get install ffmpeg); "
            "or write a GIF (--animation gif)"
        )
    robot = problem.robot
    idx = np.unique(np.linspace(0, len(sim.t) - 1, frames).round().astype(int))
    nodes = arm_node_positions(problem, sim.q[idx])
    fig = Figure(figsize=(size, size), dpi=100)
    FigureCanvasAgg(fig)
    ax: Any = fig.add_subplot(projection="3d")
    draw_obstacles(ax, problem.settings.obstacles)
    radius = max([c.radius for c in robot.capsules] + [s.radius for s in robot.spheres] + [0.0])
    cloud = [*nodes.values(), sim.ee_position, obstacle_points(problem.settings.obstacles)]
    true_scale(ax, np.vstack(cloud), radius)
    links = [ax.plot([], [], [], color="tab:blue", lw=3)[0] for _ in robot.capsules]
    (path_line,) = ax.plot([], [], [], color="k", lw=1, ls="--")
    ax.plot(*sim.ee_position[-1], marker="*", color="k", ms=8, ls="none")
    label = ax.set_title("")

    def draw(frame: int) -> list[Any]:
        n = idx[frame]
        for line, cap in zip(links, robot.capsules, strict=True):
            a, b = nodes[cap.start][frame], nodes[cap.end][frame]
            line.set_data_3d(*zip(a, b, strict=True))
        path_line.set_data_3d(*sim.ee_position[: n + 1].T)
        label.set_text(f"{title}  t = {sim.t[n]:.2f} s, clearance {sim.clearance[n]:.3f} m")
        return [*links, path_line, label]

    movie = FuncAnimation(fig, draw, frames=len(idx), blit=False)
    writer = PillowWriter(fps=fps) if kind == "gif" else FFMpegWriter(fps=fps)
    movie.save(str(path), writer=writer)
    return path
