"""The registry entry of the gradient baseline (import-light: the factory imports CasADi's
IPOPT wrapper only when called)."""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._registry import register
from ..population import check_pop_size

if TYPE_CHECKING:
    from .ipopt import IpoptMultiStart

#: the tag of an algorithm that runs only on problems offering their CasADi graph (the
#: benchmark's validation refuses other problems before any run, exit 2)
NEEDS_GRAPH = "needs-graph"


#: starts per round of the tuned ``ipopt-ms``, chosen on seeds no study reports
#: (examples/gradient_tuning.toml, docs/gradient.md#tuning); the untuned variant keeps the
#: population every other optimiser has
TUNED_STARTS = 300


def ipopt_ms(
    *,
    pop_size: int = TUNED_STARTS,
    max_iter: int = 100,
    jacobian_cost: int = 16,
    tuned: bool = True,
) -> IpoptMultiStart:
    """Multi-start IPOPT on Tchebycheff scalarisations (``pop_size`` starts per round)."""
    size = check_pop_size(pop_size)
    from .ipopt import IpoptMultiStart

    return IpoptMultiStart(
        pop_size=size, max_iter=max_iter, jacobian_cost=jacobian_cost, tuned=tuned
    )


def register_entries() -> None:
    """Register ``ipopt-ms`` (tuned) and ``ipopt-ms-defaults`` (IPOPT as it comes)."""
    import functools

    constraints = (
        "g(x) <= 0 as NLP inequality constraints (IPOPT's filter line search); tuned leaves out "
        "a constraint that is exactly 0 at every feasible start and checks it in the archive"
    )
    register(
        "ipopt-ms",
        ipopt_ms,
        description="multi-start IPOPT (L-BFGS Hessian, exact Jacobians from the CasADi graph, "
        "each charged jacobian_cost evaluations) on Tchebycheff weights; tuned: NaN guard, "
        "degenerate constraints left out, theta_max_fact 0.1 (docs/gradient.md)",
        constraints=constraints,
        tags=(NEEDS_GRAPH, "gradient"),
    )
    register(
        "ipopt-ms-defaults",
        functools.partial(ipopt_ms, pop_size=100, tuned=False),
        description="ipopt-ms with IPOPT's defaults and every constraint (the untuned baseline)",
        constraints="g(x) <= 0 as NLP inequality constraints (IPOPT's filter line search)",
        tags=(NEEDS_GRAPH, "gradient"),
    )
