"""Multi-start IPOPT on Tchebycheff scalarisations, with every evaluation charged.

One run:

1. ``pop_size`` starts drawn uniformly in the box from the run's generator
   (``self.random_state``) and evaluated in one batch (1 evaluation each). Their finite
   objectives give the normalisation: the ideal point z (per-objective minimum) and the
   range s (maximum minus minimum, over the feasible starts if any).
2. Per start k, one NLP in (x, t), with the weight w_k of a Das–Dennis lattice over the
   objectives (cycled): minimise t subject to w_k,i (f_i(x) − z_i) / s_i ≤ t for every
   objective, g_j(x) ≤ 0, xl ≤ x ≤ xu, solved by IPOPT with a limited-memory (L-BFGS) Hessian.
3. When every start of a round has been solved, a new round of ``pop_size`` starts is drawn;
   the run ends at the budget.

Every F, G that IPOPT asks for is one evaluation through pymoo's evaluator (so a wrapping
problem, the benchmark's archive, sees it); IPOPT asks for F and G at a point separately, and
for the Jacobian's rows through two functions, so the last point's values are memoised and a
point costs once. A Jacobian costs ``jacobian_cost`` function-evaluation equivalents: it is
added to ``self.evaluator.n_eval`` (the budget termination's count) and passed to the
problem's ``charge_evaluations(n, seconds)`` when it has one. When the budget left cannot pay
a Jacobian (or one evaluation), the solve stops there; the last evaluations of the budget that
no Jacobian can use are spent on uniform random points in one batch, so the run ends exactly
at the budget.

``tuned=False`` is IPOPT as it comes (all constraints, no guard, starts in drawing order);
``tuned=True`` adds what docs/gradient.md measured to help: each weight starts from the
round's unused start best for it (feasible first), a non-finite Jacobian entry becomes 0 and an evaluation at
or above :data:`FAILED` (the robot problems' non-finite penalty) is reported to IPOPT as a
failed evaluation (it shortens the step), a constraint that is exactly 0 at every feasible
start (degenerate: active everywhere with a zero gradient, like a clamped violation) is left
out of the NLP (the archive still judges feasibility by the problem's G), and IPOPT's
``theta_max_fact`` is 0.1 (the filter accepts far less constraint violation).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np
from pymoo.core.algorithm import Algorithm
from pymoo.core.population import Population

from .._adapters import das_dennis, feasible_nondominated, remaining_budget
from ..core.hooks import ChargesEvaluations
from ..core.options import check_int
from ..core.penalty import NONFINITE_PENALTY
from ..population import check_pop_size
from .seam import GRAPH_REQUIRED, has_graph, problem_label

#: A value at or above this (the problems' non-finite penalty) marks a failed evaluation for
#: the tuned variant.
FAILED = NONFINITE_PENALTY


class IpoptMultiStart(Algorithm):
    """Multi-start IPOPT on normalised Tchebycheff scalarisations (see the module docstring).

    ``pop_size`` starts per round (one batch each); ``max_iter`` IPOPT iterations per start;
    ``jacobian_cost`` function-evaluation equivalents charged per Jacobian (a positive
    integer; default 16: on ``paper`` a compiled Jacobian costs 16.3 compiled F, G evaluations, docs/gradient.md); ``tuned`` as in the module
    docstring. ``solves`` lists, per finished solve, a dict: ``weight``, ``start_feasible``,
    ``status`` (IPOPT's return status, or ``"budget"``), ``iterations``, ``end_feasible``
    (the problem's G ≤ 0 at IPOPT's last point), ``evaluations``, ``jacobians``.
    """

    def __init__(
        self,
        pop_size: int = 100,
        max_iter: int = 100,
        jacobian_cost: int = 16,
        tuned: bool = True,
        **kwargs: Any,
    ) -> None:
        super().__init__(**kwargs)
        check_pop_size(pop_size)
        check_int("max_iter", max_iter)
        remedy = (
            "function-evaluation equivalents per Jacobian; 16 measured on paper (docs/gradient.md)"
        )
        check_int("jacobian_cost", jacobian_cost, remedy=remedy)
        if not isinstance(tuned, bool):
            raise ValueError(f"tuned={tuned!r} must be True or False")
        self.pop_size = pop_size
        self.max_iter = max_iter
        self.jacobian_cost = jacobian_cost
        self.tuned = tuned
        self.front = Population.empty()
        self.solves: list[dict[str, Any]] = []
        self.implementation = "ipopt (casadi)"
        # CasADi objects are built in prepare or _initialize_advance: a fresh algorithm pickles
        self._parts: dict[str, Any] | None = None

    # --- set-up ----------------------------------------------------------------------------
    def prepare(self, problem: Any) -> None:
        """Build (compile, or load from the cache) the Jacobian of ``problem`` before the run
        starts, so that a one-off compile (~25 s for ``paper``'s graph, ~2 min for the Panda's
        on 2 cores) is counted as the run's set-up, as the evaluator's compile is, and not
        as optimiser time in its first round. The harness calls it when the algorithm has
        it; without the call the first round builds the Jacobian itself."""
        if has_graph(problem):
            self._parts = _build(problem)

    def _setup(self, problem: Any, **kwargs: Any) -> None:
        if not has_graph(problem):
            raise ValueError(
                f"problem {problem_label(problem)} offers no CasADi graph: {GRAPH_REQUIRED}"
            )
        import casadi as ca

        # IPOPT is the build CasADi ships; its version is CasADi's
        self.implementation = f"ipopt (casadi {ca.__version__})"  # type: ignore[attr-defined]

    def _draw(self, n: int) -> Population:
        xl, xu = self.problem.xl, self.problem.xu
        x = xl + self.random_state.random((n, self.problem.n_var)) * (xu - xl)
        return Population.new(X=x)

    def _round_size(self) -> int:
        left = remaining_budget(self)
        return self.pop_size if left is None else max(1, min(self.pop_size, left))

    def _initialize_infill(self) -> Population:
        return self._draw(self._round_size())

    def _initialize_advance(self, infills: Population | None = None, **kwargs: Any) -> None:
        assert infills is not None
        problem = self.problem
        if self._parts is None:  # not prepared (or unpickled): build it now
            self._parts = _build(problem)
        self._weights = spread_order(das_dennis(problem.n_obj, self.pop_size))
        self._n_solved = 0
        self._round = infills
        self._next_start = 0
        self._used = np.zeros(len(infills), dtype=bool)
        self._absorb(infills)
        F = infills.get("F")
        G = _g(infills, problem.n_ieq_constr)
        finite = np.isfinite(F).all(axis=1) & (np.abs(F) < FAILED).all(axis=1)
        feasible = finite & (G <= 0).all(axis=1)
        if not finite.any():  # nothing to normalise by: raw objectives
            finite[:] = True
            F = np.zeros_like(F)
        ref = F[feasible] if feasible.any() else F[finite]
        self._ideal = ref.min(axis=0)
        span = ref.max(axis=0) - self._ideal
        self._scale = np.where(span > 0, span, 1.0)
        keep = np.ones(problem.n_ieq_constr, dtype=bool)
        if self.tuned and feasible.any():
            keep = ~(G[feasible] == 0).all(axis=0)
        self._keep = keep

    # --- the loop ---------------------------------------------------------------------------
    def _infill(self) -> None:
        return None

    def _advance(self, infills: Population | None = None, **kwargs: Any) -> None:
        left = remaining_budget(self)
        if left is not None and left < 1 + self.jacobian_cost:
            # no Jacobian can be paid any more: the rest of the budget as random points
            rest = self._draw(left)
            self.evaluator.eval(self.problem, rest, algorithm=self)
            self._absorb(rest)
            return
        if self._next_start >= len(self._round):
            self._round = self._draw(self._round_size())
            self.evaluator.eval(self.problem, self._round, algorithm=self)
            self._absorb(self._round)
            self._next_start = 0
            self._used = np.zeros(len(self._round), dtype=bool)
            return
        weight = self._weights[self._n_solved % len(self._weights)]
        k = self._pick(weight)
        self._used[k] = True
        self._next_start += 1
        self._solve(self._round[k], weight)
        self._n_solved += 1

    def _pick(self, weight: np.ndarray) -> int:
        """The round's next start: in order with the defaults; tuned, the unused start best
        for ``weight`` (feasible first, then the least total violation, then the lowest
        scalarised value), since a run affords only a few solves."""
        unused = np.flatnonzero(~self._used)
        if not self.tuned:
            return int(unused[0])
        F = np.asarray(self._round.get("F"), dtype=float)[unused]
        G = _g(self._round, self.problem.n_ieq_constr)[unused]
        violation = np.maximum(G, 0.0).sum(axis=1)
        value = np.max(weight / self._scale * (F - self._ideal), axis=1)
        bad = ~(np.isfinite(value) & (np.abs(F) < FAILED).all(axis=1))
        value[bad] = np.inf
        violation[bad] = np.inf
        order = np.lexsort((np.arange(len(unused)), value, violation))
        return int(unused[order[0]])

    def _solve(self, start: Any, weight: np.ndarray) -> None:
        import casadi as ca

        assert self._parts is not None
        problem = self.problem
        n, m = problem.n_var, problem.n_obj
        session = _Session(self)
        fg = session.callback(self._parts)
        z = ca.MX.sym("z", n + 1)
        x, t = z[:n], z[n]
        values = fg(x)
        scaled = ca.DM(weight / self._scale) * (values[:m] - ca.DM(self._ideal))
        rows = [scaled - t]
        kept = np.flatnonzero(self._keep)
        if len(kept):
            rows.append(values[m + kept])
        opts: dict[str, Any] = {
            "ipopt.hessian_approximation": "limited-memory",
            "ipopt.max_iter": self.max_iter,
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            # IPOPT relaxes the bounds by 1e-8 (relative) by default: every point it
            # evaluates must lie in the box, as for any other optimiser of the benchmark
            "ipopt.bound_relax_factor": 0.0,
            "print_time": False,
            "error_on_fail": False,
        }
        if self.tuned:
            opts["ipopt.theta_max_fact"] = 0.1
        opts["show_eval_warnings"] = False
        opts["iteration_callback"] = session.stop_callback(n + 1, int(ca.vertcat(*rows).numel()))
        solver = ca.nlpsol("ipopt_ms", "ipopt", {"x": z, "f": t, "g": ca.vertcat(*rows)}, opts)
        f0 = np.asarray(start.get("F"), dtype=float)
        g0 = np.asarray(start.get("G") if problem.n_ieq_constr else np.zeros(0), dtype=float)
        t0 = float(np.max(weight / self._scale * (f0 - self._ideal)))
        if not np.isfinite(t0) or abs(t0) >= FAILED:
            t0 = 0.0
        record: dict[str, Any] = {
            "weight": [float(w) for w in weight],
            "start_feasible": bool((g0 <= 0).all()),
        }
        # IPOPT's first request is usually the start itself, evaluated with its round
        session.remember(np.asarray(start.X, dtype=float), f0, g0)
        before = (session.evaluations, session.jacobians)
        sol = solver(
            x0=np.r_[start.X, t0],
            lbx=np.r_[problem.xl, -np.inf],
            ubx=np.r_[problem.xu, np.inf],
            ubg=0.0,
        )
        stats = solver.stats()
        record["status"] = "budget" if session.spent else str(stats.get("return_status"))
        record["iterations"] = int(stats.get("iter_count", 0))
        last = np.asarray(sol["x"], dtype=float).ravel()[:n]
        g_end = session.known_g(last)
        record["end_feasible"] = None if g_end is None else bool((g_end <= 0).all())
        record["evaluations"] = session.evaluations - before[0]
        record["jacobians"] = session.jacobians - before[1]
        self.solves.append(record)

    def run_report(self) -> dict[str, Any]:
        """What the solves of this run did, for the run's record (``details.report``):
        ``solves``, how many started and ended feasible (``start_feasible``,
        ``end_feasible``), IPOPT's return statuses with their counts (``status``; "budget":
        stopped by the evaluation budget) and the median ``iterations``."""
        statuses: dict[str, int] = {}
        for record in self.solves:
            statuses[record["status"]] = statuses.get(record["status"], 0) + 1
        iterations = [record["iterations"] for record in self.solves]
        return {
            "solves": len(self.solves),
            "start_feasible": sum(bool(r["start_feasible"]) for r in self.solves),
            "end_feasible": sum(bool(r["end_feasible"]) for r in self.solves),
            "status": dict(sorted(statuses.items())),
            "iterations": float(np.median(iterations)) if iterations else None,
        }

    # --- bookkeeping ------------------------------------------------------------------------
    def _absorb(self, pop: Population) -> None:
        merged = Population.merge(self.front, pop) if len(self.front) else pop
        self.front = feasible_nondominated(merged)

    def _set_optimum(self) -> None:
        self.opt = self.front

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_parts"] = None  # CasADi functions; rebuilt from the problem in a new process
        return state


def spread_order(weights: np.ndarray) -> np.ndarray:
    """``weights`` (k, m) reordered so that every prefix is spread over the simplex: first
    the one nearest the centroid, then repeatedly the one farthest from those chosen (ties:
    the lowest index). A run affords only a few solves (a solve costs hundreds of
    evaluation equivalents), and the lattice's own order starts with every w_1 = 0."""
    chosen = [int(np.argmin(np.linalg.norm(weights - weights.mean(axis=0), axis=1)))]
    dist = np.linalg.norm(weights - weights[chosen[0]], axis=1)
    while len(chosen) < len(weights):
        nxt = int(np.argmax(dist))
        chosen.append(nxt)
        dist = np.minimum(dist, np.linalg.norm(weights - weights[nxt], axis=1))
    return weights[chosen]


def _g(pop: Population, n_ieq: int) -> np.ndarray:
    if n_ieq == 0:
        return np.zeros((len(pop), 0))
    return np.asarray(pop.get("G"), dtype=float).reshape(len(pop), n_ieq)


def _build(problem: Any) -> dict[str, Any]:
    """The problem's Jacobian function (compiled when it offers one, else differentiated
    from its graph in CasADi's VM)."""
    import casadi as ca

    make_jacobian = getattr(problem, "casadi_jacobian", None)
    if callable(make_jacobian):
        jacobian = make_jacobian()
    else:
        graph = problem.casadi_function()
        x = ca.MX.sym("x", problem.n_var)
        jacobian = ca.Function(
            "graph_jacobian", [x], [ca.jacobian(ca.vertcat(*graph(x)), x)], ["x"], ["J"]
        )
    return {"jacobian": jacobian}


class _Session:
    """The evaluations of one solve: memo of the last point, budget checks, charging."""

    def __init__(self, algorithm: IpoptMultiStart) -> None:
        self.algorithm = algorithm
        self.evaluations = 0
        self.jacobians = 0
        self.spent = False
        self.last_x: np.ndarray | None = None
        self.keep_values: Any = None
        self.keep_stop: Any = None
        self._fg: tuple[bytes, np.ndarray] | None = None
        self._jac: tuple[bytes, np.ndarray] | None = None
        self._seen: dict[bytes, np.ndarray] = {}

    def _can_pay(self, cost: int) -> bool:
        """False (and from then on ``spent``) when the budget left is below ``cost``."""
        left = remaining_budget(self.algorithm)
        if self.spent or (left is not None and left < cost):
            self.spent = True
        return not self.spent

    def remember(self, x: np.ndarray, f: np.ndarray, g: np.ndarray) -> None:
        """Memoise F, G already evaluated at ``x`` (n,) (a start), so IPOPT's request for
        them costs nothing."""
        out = np.r_[f, g].astype(float)
        key = np.ascontiguousarray(x, dtype=float).tobytes()
        self._seen[key] = np.asarray(g, dtype=float)
        self._fg = (key, self._guarded(out))

    def _guarded(self, out: np.ndarray) -> np.ndarray:
        """``out`` as IPOPT gets it: tuned, a failed evaluation (non-finite or ≥ FAILED)
        becomes NaN, on which IPOPT shortens the step."""
        if self.algorithm.tuned and not (np.isfinite(out).all() and (np.abs(out) < FAILED).all()):
            return np.full_like(out, np.nan)
        return out

    def values(self, x: np.ndarray) -> np.ndarray:
        """[F; G] at ``x`` (n,), one evaluation through pymoo's evaluator unless memoised."""
        key = x.tobytes()
        if self._fg is not None and self._fg[0] == key:
            return self._fg[1]
        alg = self.algorithm
        k = alg.problem.n_obj + alg.problem.n_ieq_constr
        if not self._can_pay(1):
            # no exception: CasADi would print it; NaN is a failed evaluation to IPOPT, and
            # the iteration callback ends the solve at the next iteration
            return np.full(k, np.nan)
        pop = Population.new(X=x[None, :].copy())
        alg.evaluator.eval(alg.problem, pop, algorithm=alg)
        alg._absorb(pop)
        self.evaluations += 1
        self.last_x = x.copy()
        f = np.asarray(pop.get("F"), dtype=float).ravel()
        g = _g(pop, alg.problem.n_ieq_constr).ravel()
        out = np.r_[f, g]
        self._seen[key] = g
        out = self._guarded(out)
        self._fg = (key, out)
        return out

    def jacobian(self, x: np.ndarray, parts: dict[str, Any]) -> np.ndarray:
        """d[F; G]/dx at ``x``: ``jacobian_cost`` evaluation equivalents unless memoised."""
        key = x.tobytes()
        if self._jac is not None and self._jac[0] == key:
            return self._jac[1]
        alg = self.algorithm
        if not self._can_pay(alg.jacobian_cost):
            return np.zeros((alg.problem.n_obj + alg.problem.n_ieq_constr, alg.problem.n_var))
        started = time.perf_counter()
        jac = np.array(parts["jacobian"](x), dtype=float)
        seconds = time.perf_counter() - started
        alg.evaluator.n_eval += alg.jacobian_cost
        if isinstance(alg.problem, ChargesEvaluations):
            alg.problem.charge_evaluations(alg.jacobian_cost, seconds)
        self.jacobians += 1
        if alg.tuned:
            jac[~np.isfinite(jac)] = 0.0
        self._jac = (key, jac)
        return jac

    def known_g(self, x: np.ndarray | None) -> np.ndarray | None:
        """G at ``x`` if this solve evaluated it, else None (no evaluation is spent on it)."""
        return None if x is None else self._seen.get(np.asarray(x, dtype=float).tobytes())

    def callback(self, parts: dict[str, Any]) -> Any:
        """The CasADi function ``x (n) -> [F; G]`` of this solve, with its Jacobian."""
        return _callback(self, parts)

    def stop_callback(self, n_x: int, n_g: int) -> Any:
        """An IPOPT iteration callback that ends the solve once the budget is spent."""
        import casadi as ca

        session = self

        class Stop(ca.Callback):
            def __init__(self) -> None:
                ca.Callback.__init__(self)
                self.construct("budget_stop", {})

            def get_n_in(self) -> int:
                return int(ca.nlpsol_n_out())

            def get_n_out(self) -> int:
                return 1

            def get_name_in(self, i: int) -> str:
                return str(ca.nlpsol_out(i))

            def get_name_out(self, i: int) -> str:
                return "ret"

            def get_sparsity_in(self, i: int) -> Any:
                name = ca.nlpsol_out(i)
                size = {"f": 1, "g": n_g, "lam_g": n_g, "p": 0, "lam_p": 0}.get(name, n_x)
                return ca.Sparsity.dense(size, 1)

            def eval(self, args: Sequence[Any]) -> list[Any]:
                return [ca.DM(1.0 if session.spent else 0.0)]

        stop = Stop()
        self.keep_stop = stop
        return stop


def _callback(session: _Session, parts: dict[str, Any]) -> Any:
    """A CasADi callback ``x (n) -> [F; G]`` whose Jacobian is a second callback, both
    answered by ``session`` (IPOPT's calls become evaluations and charged Jacobians)."""
    import casadi as ca

    problem = session.algorithm.problem
    n, k = problem.n_var, problem.n_obj + problem.n_ieq_constr

    class Jacobian(ca.Callback):
        def __init__(self) -> None:
            ca.Callback.__init__(self)
            self.construct("fg_jacobian", {})

        def get_n_in(self) -> int:
            return 2

        def get_n_out(self) -> int:
            return 1

        def get_sparsity_in(self, i: int) -> Any:
            return ca.Sparsity.dense(n, 1) if i == 0 else ca.Sparsity.dense(k, 1)

        def get_sparsity_out(self, i: int) -> Any:
            return ca.Sparsity.dense(k, n)

        def eval(self, args: Sequence[Any]) -> list[Any]:
            x = np.array(args[0], dtype=float).ravel()
            return [ca.DM(session.jacobian(x, parts))]

    class Values(ca.Callback):
        def __init__(self) -> None:
            ca.Callback.__init__(self)
            self.construct("fg", {"enable_fd": False})
            self._jacobian: Jacobian | None = None

        def get_n_in(self) -> int:
            return 1

        def get_n_out(self) -> int:
            return 1

        def get_sparsity_in(self, i: int) -> Any:
            return ca.Sparsity.dense(n, 1)

        def get_sparsity_out(self, i: int) -> Any:
            return ca.Sparsity.dense(k, 1)

        def has_jacobian(self) -> bool:
            return True

        def get_jacobian(self, name: str, inames: Any, onames: Any, opts: Any) -> Any:
            self._jacobian = Jacobian()  # the callback must outlive the solve: keep it
            x, out = ca.MX.sym("x", n), ca.MX.sym("out", k)
            return ca.Function(name, [x, out], [self._jacobian(x, out)], inames, onames)

        def eval(self, args: Sequence[Any]) -> list[Any]:
            x = np.array(args[0], dtype=float).ravel()
            return [ca.DM(session.values(x))]

    values = Values()
    session.keep_values = values  # the solver holds no Python reference to it
    return values
