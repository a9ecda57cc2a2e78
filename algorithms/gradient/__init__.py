"""A derivative-based baseline for problems that offer their CasADi graph.

``ipopt-ms`` (:class:`IpoptMultiStart`) solves one scalarisation of the objectives per start
with IPOPT (shipped with CasADi), exact first derivatives from the problem's graph and a
limited-memory Hessian. It needs nothing of a robot: a problem qualifies when it has the two
methods of the seam (see :func:`has_graph`)::

    problem.casadi_function()  # casadi.Function x (n_var) -> F (n_obj), G (n_ieq)
    problem.casadi_jacobian()  # casadi.Function x (n_var) -> J (n_obj + n_ieq, n_var)

``casadi_jacobian`` is optional (without it the algorithm differentiates ``casadi_function``
in CasADi's virtual machine). A problem may also offer ``charge_evaluations(n, seconds)``, the
hook through which the derivative evaluations are charged in function-evaluation equivalents
(the benchmark's archiving wrapper does). docs/gradient.md has the design and the measurements.
"""

from __future__ import annotations

from ..core.lazy import lazy_exports
from .seam import GRAPH_REQUIRED, has_graph

__all__ = ["GRAPH_REQUIRED", "IpoptMultiStart", "has_graph"]

# the algorithm imports CasADi; registering the entry and `bench list` must not
__getattr__, __dir__ = lazy_exports(__name__, {"IpoptMultiStart": ".ipopt"}, __all__)
