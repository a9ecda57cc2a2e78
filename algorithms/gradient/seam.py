"""What a problem must offer a derivative-based optimiser (import-light: no CasADi here)."""

from __future__ import annotations

from typing import Any

#: The sentence every refusal of a problem without a graph ends with (the benchmark's
#: validation adds which registered problems qualify).
GRAPH_REQUIRED = (
    "ipopt-ms needs a problem that offers its CasADi graph (a method casadi_function() "
    "returning x (n_var) -> F (n_obj), G (n_ieq)); problems tagged 'graph' in `bench list` do"
)


def has_graph(problem: Any) -> bool:
    """True when ``problem`` offers ``casadi_function()`` (the seam of this package)."""
    return callable(getattr(problem, "casadi_function", None))


def problem_label(problem: Any) -> str:
    """The problem's ``name`` attribute if it has one, else its class name."""
    name = getattr(problem, "name", None)
    return repr(name) if isinstance(name, str) else type(problem).__name__
