"""pymoo's SBX and polynomial mutation with fewer temporaries: the same random draws and the
same floating-point operations on every element, so the offspring are bit-identical to
pymoo's ``cross_sbx`` and ``mut_pm`` (tested), at about half their cost.

What is saved is pymoo's bookkeeping around the arithmetic: bounds and parameters repeated to
full (n, n_var) matrices before being masked, two boolean masks per branch, the clamping
through index arrays. The arithmetic itself is written term for term as pymoo writes it (same
operand order, same parenthesisation), because floating-point results depend on it.
"""

from __future__ import annotations

import numpy as np
from pymoo.core.crossover import Crossover
from pymoo.core.mutation import Mutation
from pymoo.core.problem import Problem
from pymoo.core.variable import get
from pymoo.operators.crossover.sbx import SBX, SimulatedBinaryCrossover
from pymoo.operators.mutation.pm import PM, PolynomialMutation

#: classes whose ``_do`` these kernels reproduce (a subclass may override ``_do``: not used)
SBX_CLASSES = (SBX, SimulatedBinaryCrossover)
PM_CLASSES = (PM, PolynomialMutation)


def _clamp(x: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """pymoo's ``repair_clamp``/``set_to_bounds_if_outside``: below ``low`` → ``low``, then
    above ``high`` → ``high`` (NaN and −0.0 kept as they are)."""
    x = np.where(x < low, low, x)
    return np.where(x > high, high, x)


def _betaq(beta: np.ndarray, rand: np.ndarray, eta: np.ndarray) -> np.ndarray:
    alpha = 2.0 - np.power(beta, -(eta + 1.0))
    inv = 1.0 / alpha
    low = np.power((rand * alpha), (1.0 / (eta + 1.0)))
    high = np.power((1.0 / (2.0 - rand * alpha)), (1.0 / (eta + 1.0)))
    # pymoo leaves 0 where neither rand <= 1/alpha nor rand > 1/alpha holds (1/alpha NaN)
    return np.where(rand <= inv, low, np.where(rand > inv, high, 0.0))


def sbx(
    crossover: Crossover, problem: Problem, x: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """``SimulatedBinaryCrossover._do`` on parents ``x`` (2, n_matings, n_var): offspring
    (n_offsprings, n_matings, n_var).

    The crossed variables are addressed by flat index, and pymoo's two spread factors (one
    towards each bound) are computed in one pass over both halves: element by element the
    same operations as pymoo's."""
    _, n_matings, n_var = x.shape
    eta, prob_var, prob_exch, prob_bin = get(
        crossover.eta, crossover.prob_var, crossover.prob_exch, crossover.prob_bin,
        size=(n_matings, 1),
    )  # fmt: skip
    rand = rng.random((len(prob_bin), 1))
    prob_bin[rand > prob_exch] = 0.0
    x = np.array(x, dtype=float)  # a copy: the offspring are written into it
    x0, x1 = x[0].reshape(-1), x[1].reshape(-1)
    xl, xu = problem.xl, problem.xu
    eps = 1.0e-14
    cross = rng.random((n_matings, n_var)) < prob_var
    cross[np.abs(x[0] - x[1]) <= eps] = False
    cross[:, xl == xu] = False
    flat = np.flatnonzero(cross)
    rows, cols = np.divmod(flat, n_var)
    p1, p2 = x0[flat], x1[flat]
    sm = p1 < p2
    y1 = np.where(sm, p1, p2)
    y2 = np.where(sm, p2, p1)
    k = len(flat)
    eta_c = eta[rows, 0]
    pbin = prob_bin[rows, 0]
    rand = rng.random(k)
    delta = y2 - y1
    both = np.concatenate([2.0 * (y1 - xl[cols]) / delta, 2.0 * (xu[cols] - y2) / delta])
    betaq = _betaq(1.0 + both, np.concatenate([rand, rand]), np.concatenate([eta_c, eta_c]))
    total = y1 + y2
    c1 = 0.5 * (total - betaq[:k] * delta)
    c2 = 0.5 * (total + betaq[k:] * delta)
    child1 = np.where(sm, c1, c2)
    child2 = np.where(sm, c2, c1)
    swap = np.bitwise_xor(rng.random(len(pbin)) < pbin, p1 > p2)
    x0[flat] = np.where(swap, child2, child1)
    x1[flat] = np.where(swap, child1, child2)
    q = _clamp(x, xl, xu)
    if crossover.n_offsprings == 1:
        pick = rng.random(size=n_matings) < 0.5
        q[0, pick] = q[1, pick]
        q = q[[0]]
    return q


def pm(mutation: Mutation, problem: Problem, x: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """``PolynomialMutation._do`` on positions ``x`` (n, n_var): the mutated copy."""
    assert isinstance(mutation, PolynomialMutation)
    x = x.astype(float)
    n, n_var = x.shape
    eta = get(mutation.eta, size=n)
    prob = np.ones(n) * mutation.get_prob_var(problem, size=n)
    xl, xu = problem.xl, problem.xu
    hit = rng.random((n, n_var)) < prob[:, None]
    if mutation.at_least_once:
        from pymoo.operators.crossover.binx import row_at_least_once_true

        hit = row_at_least_once_true(hit, random_state=rng)
    hit[:, xl == xu] = False
    rows, cols = np.nonzero(hit)
    low, high = xl[cols], xu[cols]
    v = x[hit]
    eta_h = eta[rows]
    delta1 = (v - low) / (high - low)
    delta2 = (high - v) / (high - low)
    mut_pow = 1.0 / (eta_h + 1.0)
    rand = rng.random(v.shape)
    with np.errstate(invalid="ignore"):
        xy = 1.0 - delta1
        val = 2.0 * rand + (1.0 - 2.0 * rand) * np.power(xy, eta_h + 1.0)
        d_low = np.power(val, mut_pow) - 1.0
        xy = 1.0 - delta2
        val = 2.0 * (1.0 - rand) + 2.0 * (rand - 0.5) * np.power(xy, eta_h + 1.0)
        d_high = 1.0 - np.power(val, mut_pow)
    deltaq = np.where(rand <= 0.5, d_low, d_high)
    y = _clamp(v + deltaq * (high - low), low, high)
    out = np.copy(x)
    out[hit] = y
    return _clamp(out, xl, xu)
