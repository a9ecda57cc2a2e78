"""The trajectory-planning MOP as a pymoo ``Problem`` (docs/spec.md §1–§6), and its decoder.

Decision vector ξ (12) = [T_1..T_6 (s), φ_1..φ_6 (rad)], one (period, phase) pair per pose
coordinate (x, y, z, α, β, γ). Three minimised objectives and three inequality constraints
(G ≤ 0 feasible) in the spec's order: g1 collision, g2 joint limits, g3 final pose, plus g4
joint speed and g5 joint torque for a robot with actuator limits (the Panda); their exact
definitions are in :mod:`problems.planning.rollout`.
"""

from __future__ import annotations

import hashlib
import inspect
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from pymoo.core.problem import Problem

from algorithms.core.options import declared
from algorithms.core.penalty import NONFINITE_PENALTY

from ..robot.model import RobotModel
from .settings import PlanningSettings

if TYPE_CHECKING:
    import casadi as ca

    from .compiled import Backend, BoundEvaluator

# The numerical core (CasADi, the rollout graph, the evaluators) is imported where an instance
# is built or evaluated, not with the module: registering the problems reads only the options
# below (the settings' declaration and this class's signature), so `bench list` needs none of it.

#: The settings fields that are the scene, run-time parameters of the compiled rollout
#: (:class:`~problems.planning.scene.SceneLayout`), not constants of its source.
SCENE_FIELDS = frozenset(
    ("obstacles", "start_position", "start_rpy_deg", "goal_position", "goal_rpy_deg", "q_init_deg")
)

#: Axis labels of the objectives (docs/spec.md §6), minimised, with their units.
ROBOT_OBJECTIVES = (
    "f1: mean Σ|q̇| + obstacle term (rad/s)",
    "f2: mean Σ|q⃛| (rad/s³)",
    "f3: Σ∫(q̇τ)² dt (W² s)",
)

VARIABLE_NAMES: tuple[str, ...] = tuple(
    [f"T_{c}" for c in ("x", "y", "z", "alpha", "beta", "gamma")]
    + [f"phi_{c}" for c in ("x", "y", "z", "alpha", "beta", "gamma")]
)


@dataclass(frozen=True)
class Simulation:
    """One decoded rollout on the time grid (N + 1 samples). Units: s, rad, m, N·m.

    ``q, qd, qdd, qddd, tau`` are (N+1, n) for n joints; ``ee_position, ee_rpy, target_position,
    target_rpy`` are (N+1, 3) (achieved and commanded tool pose; RPY with R = Rz(γ)Ry(β)Rx(α));
    ``link_clearance`` is (N+1, n_links) in the robot's capsule order and ``clearance`` its row
    minimum; ``F`` (3,) and ``G`` (m,) (m = 3, or 5 with actuator limits) are what ``evaluate`` returns for the same ξ.
    """

    x: np.ndarray
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    qddd: np.ndarray
    tau: np.ndarray
    ee_position: np.ndarray
    ee_rpy: np.ndarray
    target_position: np.ndarray
    target_rpy: np.ndarray
    link_clearance: np.ndarray
    clearance: np.ndarray
    link_names: tuple[str, ...]
    F: np.ndarray
    G: np.ndarray

    @property
    def feasible(self) -> bool:
        return bool(np.all(self.G <= 0))


class TrajectoryProblem(Problem):
    """Obstacle-avoiding Cartesian trajectory planning for a redundant arm (Liu et al. 2022).

    Parameters
    ----------
    robot:
        The arm as data (:class:`~problems.robot.model.RobotModel`).
    settings:
        Task, IK gains, grid and tolerances (:class:`PlanningSettings`).
    backend:
        ``"auto"`` (compile to C, fall back to CasADi's VM with a warning if no compiler),
        ``"compiled"`` (fail without a compiler) or ``"vm"``.
    threads:
        Worker threads for mapping the rollout over a population (default: all usable cores).
    lanes:
        SIMD width of the compiled evaluator: ``None`` (default) the widest this CPU runs (8 with
        AVX-512, 4 with AVX2), 1 the scalar C path, or 4/8 forced (an error if the CPU lacks
        them). Every path gives bit-identical F and G, so, like ``threads``, this changes how,
        never what, is computed.
    cache_dir:
        Where compiled libraries are cached (default :func:`~problems.planning.toolchain.default_cache_dir`).
    identity:
        Items merged into :attr:`configuration` (and so into run keys) that name where the
        instance comes from, e.g. a suite and an instance id with its hash; not an evaluator
        option. A key that is also a settings field is refused.

    The scene (obstacles, start and goal pose, q_init) is a run-time parameter of the compiled
    rollout (:class:`~problems.planning.scene.SceneLayout`): every problem of this process with
    the same robot, the same other settings and the same obstacle signature
    (:attr:`evaluator_signature`) and evaluator options shares one built evaluator, and across
    processes one compiled library.

    Attributes ``n_evaluated`` and ``n_nonfinite`` count rollouts since construction.
    """

    def __init__(
        self,
        robot: RobotModel,
        settings: PlanningSettings,
        backend: Backend = "auto",
        threads: int | None = None,
        cache_dir: str | Path | None = None,
        name: str = "paper",
        lanes: int | None = None,
        identity: Mapping[str, Any] | None = None,
    ) -> None:
        from .compiled import BACKENDS, check_threads
        from .rollout import N_OBJ, N_VAR, constraint_names
        from .simd import check_lanes

        if settings.joint_limits_deg is not None:
            lo, hi = np.deg2rad(settings.joint_limits_deg)
            robot = robot.with_limits(np.full(robot.n_joints, lo), np.full(robot.n_joints, hi))
        if len(settings.q_init_deg) != robot.n_joints:
            raise ValueError(
                f"q_init_deg has {len(settings.q_init_deg)} values; the robot has "
                f"{robot.n_joints} joints"
            )
        if backend not in BACKENDS:
            raise ValueError(f"backend={backend!r} is not one of {', '.join(BACKENDS)}")
        check_threads(threads)
        check_lanes(lanes)
        identity = dict(identity or {})
        clash = sorted(set(identity) & set(settings.as_dict()) | ({"robot_source"} & set(identity)))
        if clash:
            raise ValueError(
                f"identity key(s) {', '.join(map(repr, clash))} would hide a setting of the "
                "problem's configuration; name the instance with other keys (e.g. 'instance')"
            )
        _check_start_pose(robot, settings)
        (t_lo, t_hi), (p_lo, p_hi) = settings.period_bounds, settings.phase_bounds
        super().__init__(
            n_var=N_VAR,
            n_obj=N_OBJ,
            n_ieq_constr=len(constraint_names(robot)),
            xl=np.r_[np.full(6, t_lo), np.full(6, p_lo)],
            xu=np.r_[np.full(6, t_hi), np.full(6, p_hi)],
            vtype=float,
        )
        self.name = name
        self.robot = robot
        self.settings = settings
        self.backend_requested: Backend = backend
        self.threads = threads
        self.lanes = lanes
        self.cache_dir = Path(cache_dir) if cache_dir is not None else None
        self.identity = identity
        self.n_evaluated = 0
        self.n_nonfinite = 0
        self._evaluator: BoundEvaluator | None = None
        self._trace: ca.Function | None = None
        from .scene import SceneLayout

        self.scene_layout = SceneLayout.of(settings, robot.n_joints)
        #: the scene parameters p appended to every row of the compiled rollout's input
        self.scene_values = self.scene_layout.values(settings)

    @property
    def configuration(self) -> dict[str, Any]:
        """What defines this instance, as plain data: every settings field, plus the robot's
        ``source`` (its description file's name and SHA-256) for an arm read from a file, so
        a changed URDF never passes for the same problem. Benchmarks hash this into run keys."""
        out = self.settings.as_dict()
        if self.robot.source:
            out["robot_source"] = self.robot.source
        return out | self.identity

    # --- pymoo ---------------------------------------------------------------------------------
    @property
    def n_steps(self) -> int:
        """Number of IK steps N of the time grid (N + 1 samples)."""
        return self.settings.n_steps

    def _graph_key(self) -> tuple[Any, ...]:
        """Everything that determines the generated source of the rollout except the scene's
        values: the robot's data, every other setting, the obstacle signature, the joint count."""
        settings = {k: v for k, v in self.settings.as_dict().items() if k not in SCENE_FIELDS}
        return (self.robot.digest(), repr(sorted(settings.items())), self.scene_layout.key)

    @property
    def evaluator_signature(self) -> str:
        """Which compiled rollout this problem uses, in words: equal for two problems that
        share one (same arm, same settings but the scene's numbers, same obstacle kinds in
        order, same fixed pose coordinates), e.g.
        ``"paper/7 joints, obstacles sphere, fixed none, graph 3f9a02c1d4e5"``."""
        digest = hashlib.sha256(repr(self._graph_key()).encode()).hexdigest()
        return (
            f"{self.robot.name}/{self.robot.n_joints} joints, {self.scene_layout.describe()}, "
            f"graph {digest[:12]}"
        )

    def _built(self, trace: bool) -> Any:
        """The evaluator (or, with ``trace``, the trace function) of this problem's graph,
        from this process's memo when a problem of the same graph built it before."""
        from . import builds

        options = (self.backend_requested, self.threads, self.cache_dir, self.lanes)
        key = (*self._graph_key(), trace, *(() if trace else options))
        return builds.memo(
            key,
            lambda: builds.evaluator(self.robot, self.settings, self.scene_layout, trace, *options),
        )

    def casadi_function(self) -> ca.Function:
        """This problem's rollout as a CasADi graph: ``x (12×1) -> F (3×1), G (m×1)`` with the
        scene bound as constants (the same operations as :attr:`evaluator`, in CasADi's
        virtual machine; the graph is built once per process and graph signature).

        The seam a derivative-based optimiser uses (``algorithms.gradient``): ``F`` and
        ``G`` are raw (a blown-up rollout gives non-finite numbers here, where
        :meth:`evaluate` returns :data:`NONFINITE_PENALTY`)."""
        import casadi as ca

        from .rollout import N_VAR

        x = ca.MX.sym("x", N_VAR)
        f, g = self._graph()(ca.vertcat(x, ca.DM(self.scene_values)))
        return ca.Function("graph", [x], [f, g], ["x"], ["F", "G"])

    def casadi_jacobian(self) -> ca.Function:
        """The Jacobian of ``[F; G]`` with respect to ``x``: ``x (12×1) -> J ((3+m)×12)``,
        rows in the order of F then G, in reverse mode (one sweep per row: 6 sweeps instead
        of 12 forward ones), compiled to C and cached like the evaluator (the scene is a
        run-time parameter, so every scene of one signature shares one library); in CasADi's
        virtual machine, with one warning, when there is no C compiler (``backend="vm"``:
        always). Compiling takes ~25 s the first time on a 2-core machine."""
        import casadi as ca

        from .rollout import N_VAR

        jacobian = self._built_jacobian()
        x = ca.MX.sym("x", N_VAR)
        return ca.Function(
            "graph_jacobian", [x], [jacobian(ca.vertcat(x, ca.DM(self.scene_values)))], ["x"], ["J"]
        )

    def _graph(self) -> ca.Function:
        """The rollout ``xp (12 + n_p) -> F, G`` of this problem's graph (process memo)."""
        from . import builds

        return builds.memo(
            (*self._graph_key(), "graph"),
            lambda: builds.graph(self.robot, self.settings, self.scene_layout),
        )

    def _built_jacobian(self) -> ca.Function:
        """``xp (12 + n_p) -> J ((3+m)×12)``: compiled (cached on disk) or the VM's."""
        from . import builds

        key = (*self._graph_key(), "jacobian", self.backend_requested, self.cache_dir)
        return builds.memo(
            key,
            lambda: builds.jacobian(
                self._graph(), self.scene_values.size, self.backend_requested, self.cache_dir
            ),
        )

    def evaluator_facts(self) -> dict[str, Any]:
        """Which compiled evaluator this problem uses (:class:`algorithms.core.hooks.
        EvaluatorFacts`): its ``signature`` and, once built, its ``backend`` and ``path``."""
        built = self._evaluator
        return {
            "signature": self.evaluator_signature,
            "backend": None if built is None else built.backend,
            "path": None if built is None else built.path,
        }

    @property
    def evaluator(self) -> BoundEvaluator:
        """The batch evaluator ``X (P, 12) -> F, G``, built (and compiled, if needed) on first
        use: the shared evaluator of this problem's graph, bound to its :attr:`scene_values`."""
        if self._evaluator is None:
            from .compiled import BoundEvaluator

            self._evaluator = BoundEvaluator(self._built(trace=False), self.scene_values)
        return self._evaluator

    def evaluate(self, X: Any, *args: Any, **kwargs: Any) -> Any:
        """pymoo's ``evaluate`` after checking ``X`` with :meth:`check_decisions` (pymoo itself
        only asserts the width, which ``python -O`` disables)."""
        if isinstance(X, np.ndarray) and X.dtype != object:
            self.check_decisions(X.reshape(1, -1) if X.ndim == 1 else X)
        return super().evaluate(X, *args, **kwargs)

    def _evaluate(self, x: np.ndarray, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        x = self.check_decisions(x)
        f, g = self.evaluator.evaluate(x)
        out["F"], out["G"] = self._sanitise(f, g)

    def _sanitise(self, f: np.ndarray, g: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        bad = ~(np.isfinite(f).all(axis=1) & np.isfinite(g).all(axis=1))
        self.n_evaluated += len(f)
        if bad.any():
            self.n_nonfinite += int(bad.sum())
            f = f.copy()
            g = g.copy()
            f[bad] = NONFINITE_PENALTY
            g[bad] = NONFINITE_PENALTY
        return f, g

    def check_decisions(self, x: np.ndarray) -> np.ndarray:
        """Validate a population ``x`` (P, 12); returns it as float (P, 12).

        Raises ``ValueError`` naming the offending column for a wrong shape, a non-finite value
        or a period T_j ≤ 0. Other values outside the nominal bounds are evaluated as given.
        """
        from .rollout import N_VAR

        arr = np.asarray(x, dtype=float)
        if arr.ndim != 2 or arr.shape[1] != N_VAR:
            raise ValueError(
                f"X has shape {arr.shape}; expected (n_individuals, {N_VAR}) with columns "
                f"{', '.join(VARIABLE_NAMES)}"
            )
        finite = np.isfinite(arr)
        if not finite.all():
            col = int(np.argwhere(~finite)[0, 1])
            raise ValueError(
                f"X column {col} ({VARIABLE_NAMES[col]}) contains a non-finite value; "
                "every decision variable must be a finite number"
            )
        periods = arr[:, :6]
        if (periods <= 0).any():
            row, col = (int(v) for v in np.argwhere(periods <= 0)[0])
            raise ValueError(
                f"X column {col} ({VARIABLE_NAMES[col]}) has period {float(periods[row, col])!r} s in "
                f"row {row}; periods must be > 0 (nominal range {self.xl[col]:g}..{self.xu[col]:g} s)"
            )
        return arr

    # --- analysis ------------------------------------------------------------------------------
    def simulate(self, x: np.ndarray) -> Simulation:
        """Decode one decision vector ``x`` (12,) into time histories (CasADi VM path, the
        scene as parameters like the evaluator's)."""
        from .rollout import N_OBJ, TRACE_OUTPUTS

        xi = self.check_decisions(np.asarray(x, dtype=float).reshape(1, -1))[0]
        if self._trace is None:
            self._trace = self._built(trace=True)
        out = self._trace(np.r_[xi, self.scene_values])
        f = np.array(out[0], dtype=float).ravel()
        g = np.array(out[1], dtype=float).ravel()
        bad = not (np.isfinite(f).all() and np.isfinite(g).all())
        if bad:
            f = np.full(N_OBJ, NONFINITE_PENALTY)
            g = np.full(self.n_ieq_constr, NONFINITE_PENALTY)
        arrays = {
            name: np.array(val, dtype=float).T
            for name, val in zip(TRACE_OUTPUTS, out[2:], strict=True)
        }
        link = arrays["link_clearance"]
        return Simulation(
            x=xi,
            t=self.settings.times,
            clearance=link.min(axis=1),
            link_names=self.robot.link_names,
            F=f,
            G=g,
            **arrays,
        )

    # --- pickling: CasADi objects are rebuilt (or found in its memo) in the receiving process --
    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_evaluator"] = None
        state["_trace"] = None
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)


def _check_start_pose(robot: RobotModel, settings: PlanningSettings) -> None:
    """The trajectory starts at X_ini, which must be where the arm is at q_init
    (docs/spec.md §2)."""
    import casadi as ca

    from ..robot.kinematics import kinematics_function, matrix_to_rpy, rpy_to_matrix

    rot, pos, _ = kinematics_function(robot)(settings.q_init)
    p = np.array(pos)[:, -1]
    r = np.array(rot)[:, -3:]
    start = settings.start_pose
    r_start = np.array(rpy_to_matrix(ca.DM(start[3:])))
    pos_err = float(np.linalg.norm(p - start[:3]))
    ang_err = float(np.linalg.norm(r_start @ r.T - np.eye(3)))
    if pos_err > 1e-6 or ang_err > 1e-6:
        rpy = np.rad2deg(np.array(matrix_to_rpy(ca.DM(r))).ravel())
        raise ValueError(
            f"start pose {start[:3].tolist()} m / {list(settings.start_rpy_deg)} deg is not the "
            f"arm's pose at q_init ({p.round(6).tolist()} m / {rpy.round(6).tolist()} deg); "
            "set start_position/start_rpy_deg to it or change q_init_deg"
        )


def default_options(base: PlanningSettings | None = None) -> dict[str, Any]:
    """Problem options with their defaults (the declared options of ``base``, default the
    paper's settings, plus the evaluator options)."""
    defaults = PlanningSettings() if base is None else base
    opts: dict[str, Any] = {f.name: getattr(defaults, f.name) for f in declared(PlanningSettings)}
    return opts | evaluator_options()


def evaluator_options() -> dict[str, Any]:
    """The evaluator options of :class:`TrajectoryProblem` with their defaults, read from its
    signature (every keyword argument but ``name`` and ``identity``): they change how, never what, is computed,
    so they stay out of the problem's configuration and its run keys."""
    params = inspect.signature(TrajectoryProblem.__init__).parameters.values()
    return {
        p.name: p.default
        for p in params
        if p.default is not inspect.Parameter.empty and p.name not in ("name", "identity")
    }
