"""The WFG, MW, DAS-CMOP and (D)C-DTLZ problems pymoo ships, with only local fronts
(registered by :mod:`problems.suites`, whose factories import this module when they build one).

Every class here subclasses pymoo's own, so ``_evaluate`` is pymoo's vectorised code unchanged:
``problem.evaluate(X)`` maps an ``(n, n_var)`` array inside ``[xl, xu]`` to ``F`` of shape
``(n, n_obj)`` (minimised) and, for the constrained ones, ``G`` of shape ``(n, n_ieq_constr)``
(feasible where ``G <= 0``).

What differs is ``pareto_front()``. pymoo downloads some fronts at run time (MW5, MW7, MW9,
MW10, MW11, MW13, MW14 and every DAS-CMOP); here those return ``None`` and the report uses the
non-dominated union of the runs instead. The others are computed locally, without any file or
network access, and cached per argument set (as in :mod:`problems._suite_problems`):

* WFG4-WFG9: the concave front ``sum((f_i / S_i)**2) = 1``, ``S_i = 2 i`` (Huband et al. 2006),
  on Das-Dennis directions for any number of objectives;
* WFG1-WFG3: pymoo's own ``_evaluate`` on optimal normalised decision vectors (a fixed-seed
  sample of position parameters as pymoo draws them, plus the corners of the position cube,
  with every distance variable at its optimum 0.35), 20 times the front size, kept where
  non-dominated and thinned to the front size: a sample, whose points may be dominated by
  the true front by about 1e-4 of its range near the ends of WFG2's pieces (WFG1's position sample is biased as pymoo's is, so its points crowd
  towards one end);
* MW1, MW2, MW3, MW4, MW6, MW8, MW12 and C1-DTLZ1, C1-DTLZ3, C2-DTLZ2, C3-DTLZ4: pymoo's own
  formula, given a Das-Dennis lattice of the default front size (pymoo's has 100 or 136
  points and none beyond 3 objectives), kept where non-dominated;
* C3-DTLZ1 and the DC-DTLZ problems have none: pymoo would return the unconstrained DTLZ front,
  which is not theirs.

:data:`problems.suites.HAS_FRONT` says which names have one.
"""

from __future__ import annotations

import copy
import itertools
from typing import Any

import moocore
import numpy as np
from pymoo.problems.many import cdtlz as _cdtlz
from pymoo.problems.many import dcdtlz as _dcdtlz
from pymoo.problems.many import wfg as _wfg
from pymoo.problems.multi import dascmop as _dascmop
from pymoo.problems.multi import mw as _mw

from ._suite_problems import FloatArray, _front_size, _LocalFront, _simplex_points

# Seed of the position sample for the WFG1-3 fronts and the largest k whose 2**k corners of
# the position cube are added to it.
_WFG_SEED = 20_060_101
_WFG_MAX_CORNER_K = 12
# Position samples per front point for WFG1-3 (then thinned to the front size).
_WFG_OVERSAMPLE = 20


class _ColumnG:
    """pymoo's C1/C2-DTLZ and DC1-DTLZ set their one constraint as an ``(n,)`` vector and leave
    the reshaping to ``Problem.evaluate``; ``_evaluate`` here hands on ``(n, 1)`` (the same
    values), as the problem contract asks of ``_evaluate`` itself."""

    def _evaluate(self, x: Any, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
        super()._evaluate(x, out, *args, **kwargs)  # type: ignore[misc]
        g = out.get("G")
        if g is not None and np.ndim(g) == 1:
            out["G"] = np.reshape(g, (-1, 1))


class _NoLocalFront:
    """Problems whose only front pymoo has is a download: ``pareto_front()`` is ``None``."""

    def pareto_front(self, *args: Any, **kwargs: Any) -> None:
        return None


class _PymooFormulaFront(_LocalFront):
    """pymoo's own front formula (the next ``_calc_pareto_front`` in the MRO) on a Das-Dennis
    lattice of about ``n_pareto_points`` directions (pymoo's own lattice has 100 or 136 points
    and none beyond 3 objectives), filtered to its non-dominated points."""

    n_obj: int

    def _calc_pareto_front(self, n_pareto_points: int | None = None) -> FloatArray:
        formula = super(_LocalFront, self)._calc_pareto_front  # type: ignore[misc]
        w = _simplex_points(self.n_obj, _front_size(n_pareto_points, self.n_obj))
        with np.errstate(divide="ignore", invalid="ignore"):  # MW6: arctan(f2 / 0) at an end
            front = np.asarray(formula(ref_dirs=w), dtype=float)
        return front[moocore.is_nondominated(front)]


# --------------------------------------------------------------------------------------------
# WFG


class _WFGSphereFront(_LocalFront):
    """WFG4-9: ``f = S * w / |w|`` for Das-Dennis directions ``w`` (the concave front)."""

    S: FloatArray

    def _calc_pareto_front(self, n_pareto_points: int | None = None) -> FloatArray:
        w = _simplex_points(self.n_obj, _front_size(n_pareto_points, self.n_obj))
        return w / np.linalg.norm(w, axis=1, keepdims=True) * self.S


class _WFGSampledFront(_LocalFront):
    """WFG1-3: pymoo's optimal decision vectors evaluated, non-dominated points kept."""

    k: int

    def _calc_pareto_front(self, n_pareto_points: int | None = None) -> FloatArray:
        n = _front_size(n_pareto_points, self.n_obj)
        rng = np.random.default_rng(_WFG_SEED)
        # oversampled, so that few dominated points (WFG2's pieces' ends) survive the filter
        draw = self._rand_optimal_position  # type: ignore[attr-defined]
        positions = draw(_WFG_OVERSAMPLE * n, random_state=rng)
        if self.k <= _WFG_MAX_CORNER_K:
            corners = np.array(list(itertools.product((0.0, 1.0), repeat=self.k)))
            positions = np.vstack([corners, positions])
        # pymoo's _evaluate divides x by xu first: with xu = 1 the optimal distance value 0.35
        # arrives exactly. Through 0.35 * xu_i / xu_i it can miss by an ulp, which WFG1's
        # polynomial bias (y ** 0.02) turns into about 0.46: every "optimal" point would sit
        # 0.07 off the front in each objective.
        unit = copy.copy(self)
        unit.xu = np.ones(self.n_var)  # type: ignore[attr-defined]
        x = np.column_stack([positions, np.full((len(positions), self.n_var - self.k), 0.35)])  # type: ignore[attr-defined]
        out: dict[str, Any] = {}
        unit._evaluate(x, out)  # type: ignore[attr-defined]
        f = np.unique(np.asarray(out["F"], dtype=float), axis=0)
        f = f[moocore.is_nondominated(f)]
        if len(f) > n:  # a fixed-seed subset of the requested size
            f = f[np.sort(rng.choice(len(f), size=n, replace=False))]
        return f


class WFG1(_WFGSampledFront, _wfg.WFG1):
    """pymoo's WFG1 (convex, mixed last objective, flat and polynomial bias)."""


class WFG2(_WFGSampledFront, _wfg.WFG2):
    """pymoo's WFG2 (convex, disconnected last objective, non-separable)."""


class WFG3(_WFGSampledFront, _wfg.WFG3):
    """pymoo's WFG3 (linear, degenerate, non-separable)."""


class WFG4(_WFGSphereFront, _wfg.WFG4):
    """pymoo's WFG4 (concave, multimodal)."""


class WFG5(_WFGSphereFront, _wfg.WFG5):
    """pymoo's WFG5 (concave, deceptive)."""


class WFG6(_WFGSphereFront, _wfg.WFG6):
    """pymoo's WFG6 (concave, non-separable)."""


class WFG7(_WFGSphereFront, _wfg.WFG7):
    """pymoo's WFG7 (concave, parameter-dependent bias)."""


class WFG8(_WFGSphereFront, _wfg.WFG8):
    """pymoo's WFG8 (concave, parameter-dependent, non-separable)."""


class WFG9(_WFGSphereFront, _wfg.WFG9):
    """pymoo's WFG9 (concave, deceptive, multimodal, non-separable)."""


# --------------------------------------------------------------------------------------------
# MW


class MW1(_PymooFormulaFront, _mw.MW1):
    """pymoo's MW1 (2 objectives, 1 constraint)."""


class MW2(_PymooFormulaFront, _mw.MW2):
    """pymoo's MW2 (2 objectives, 1 constraint)."""


class MW3(_PymooFormulaFront, _mw.MW3):
    """pymoo's MW3 (2 objectives, 2 constraints)."""


class MW4(_PymooFormulaFront, _mw.MW4):
    """pymoo's MW4 (scalable objectives, 1 constraint)."""


class MW5(_NoLocalFront, _mw.MW5):
    """pymoo's MW5 (2 objectives, 3 constraints); no local front."""


class MW6(_PymooFormulaFront, _mw.MW6):
    """pymoo's MW6 (2 objectives, 1 constraint)."""


class MW7(_NoLocalFront, _mw.MW7):
    """pymoo's MW7 (2 objectives, 2 constraints); no local front."""


class MW8(_PymooFormulaFront, _mw.MW8):
    """pymoo's MW8 (scalable objectives, 1 constraint)."""


class MW9(_NoLocalFront, _mw.MW9):
    """pymoo's MW9 (2 objectives, 1 constraint); no local front."""


class MW10(_NoLocalFront, _mw.MW10):
    """pymoo's MW10 (2 objectives, 3 constraints); no local front."""


class MW11(_NoLocalFront, _mw.MW11):
    """pymoo's MW11 (2 objectives, 4 constraints); no local front."""


class MW12(_PymooFormulaFront, _mw.MW12):
    """pymoo's MW12 (2 objectives, 2 constraints)."""


class MW13(_NoLocalFront, _mw.MW13):
    """pymoo's MW13 (2 objectives, 2 constraints); no local front."""


class MW14(_NoLocalFront, _mw.MW14):
    """pymoo's MW14 (scalable objectives, 1 constraint); no local front."""


# --------------------------------------------------------------------------------------------
# DAS-CMOP (30 variables; difficulty triple (eta, zeta, gamma))


class DASCMOP1(_NoLocalFront, _dascmop.DASCMOP1):
    """pymoo's DAS-CMOP1 (2 objectives, 11 constraints); no local front."""


class DASCMOP2(_NoLocalFront, _dascmop.DASCMOP2):
    """pymoo's DAS-CMOP2 (2 objectives, 11 constraints); no local front."""


class DASCMOP3(_NoLocalFront, _dascmop.DASCMOP3):
    """pymoo's DAS-CMOP3 (2 objectives, 11 constraints); no local front."""


class DASCMOP4(_NoLocalFront, _dascmop.DASCMOP4):
    """pymoo's DAS-CMOP4 (2 objectives, 11 constraints); no local front."""


class DASCMOP5(_NoLocalFront, _dascmop.DASCMOP5):
    """pymoo's DAS-CMOP5 (2 objectives, 11 constraints); no local front."""


class DASCMOP6(_NoLocalFront, _dascmop.DASCMOP6):
    """pymoo's DAS-CMOP6 (2 objectives, 11 constraints); no local front."""


class DASCMOP7(_NoLocalFront, _dascmop.DASCMOP7):
    """pymoo's DAS-CMOP7 (3 objectives, 7 constraints); no local front."""


class DASCMOP8(_NoLocalFront, _dascmop.DASCMOP8):
    """pymoo's DAS-CMOP8 (3 objectives, 7 constraints); no local front."""


class DASCMOP9(_NoLocalFront, _dascmop.DASCMOP9):
    """pymoo's DAS-CMOP9 (3 objectives, 7 constraints); no local front."""


# --------------------------------------------------------------------------------------------
# constrained DTLZ


class C1DTLZ1(_ColumnG, _PymooFormulaFront, _cdtlz.C1DTLZ1):
    """pymoo's C1-DTLZ1 (1 linear constraint); front: the simplex ``sum(f) = 0.5``."""


class C1DTLZ3(_ColumnG, _PymooFormulaFront, _cdtlz.C1DTLZ3):
    """pymoo's C1-DTLZ3 (1 spherical band constraint); front: the unit sphere."""


class C2DTLZ2(_ColumnG, _PymooFormulaFront, _cdtlz.C2DTLZ2):
    """pymoo's C2-DTLZ2 (1 constraint); front: the feasible parts of the unit sphere."""


class C3DTLZ1(_NoLocalFront, _cdtlz.C3DTLZ1):
    """pymoo's C3-DTLZ1 (n_obj linear constraints); no local front."""


class C3DTLZ4(_PymooFormulaFront, _cdtlz.C3DTLZ4):
    """pymoo's C3-DTLZ4 (n_obj quadratic constraints); front on the constraint boundary."""


class DC1DTLZ1(_ColumnG, _NoLocalFront, _dcdtlz.DC1DTLZ1):
    """pymoo's DC1-DTLZ1 (1 constraint on x_1); no local front."""


class DC1DTLZ3(_ColumnG, _NoLocalFront, _dcdtlz.DC1DTLZ3):
    """pymoo's DC1-DTLZ3 (1 constraint on x_1); no local front."""


class DC2DTLZ1(_NoLocalFront, _dcdtlz.DC2DTLZ1):
    """pymoo's DC2-DTLZ1 (2 constraints on g); no local front."""


class DC2DTLZ3(_NoLocalFront, _dcdtlz.DC2DTLZ3):
    """pymoo's DC2-DTLZ3 (2 constraints on g); no local front."""


class DC3DTLZ1(_NoLocalFront, _dcdtlz.DC3DTLZ1):
    """pymoo's DC3-DTLZ1 (n_obj constraints); no local front."""


class DC3DTLZ3(_NoLocalFront, _dcdtlz.DC3DTLZ3):
    """pymoo's DC3-DTLZ3 (n_obj constraints); no local front."""
