"""Distances between the primitives a scene is made of, as CasADi SX expressions.

:func:`segment_distance` is the core of a capsule–capsule clearance (a capsule is a segment
with a radius: a link, a pole, a shelf or table edge): the clearance of two capsules is the
distance of their axes minus both radii. :func:`point_segment_distance` is the same for a point
(a node sphere, a zero-length link) against a capsule. The rollout's clearance of a link to a
:class:`~problems.planning.settings.CapsuleObstacle` is built from them
(:func:`~problems.planning.point.clearances`).

:func:`segment_box_distance` bounds a link's distance to a
:class:`~problems.planning.settings.Box` from below (a golden-section search along the link on
the box's signed distance, :func:`box_distance`).

Every branch is an ``if_else`` on SX, so the expression can enter the rollout's graph (and
with it every evaluation path) as it is; the divisions of the untaken branches are guarded (their denominator replaced
by 1), so that no branch produces a NaN that an evaluation would have to skip.
"""

from __future__ import annotations

import casadi as ca

#: squared length (m²) below which a segment is treated as a point
DEGENERATE = 1e-18


def _clamp01(x: ca.SX) -> ca.SX:
    return ca.fmin(ca.fmax(x, 0.0), 1.0)


def _safe(den: ca.SX) -> ca.SX:
    """``den``, or 1 where it is zero (the branch that divides by it is then not taken)."""
    return ca.if_else(den == 0.0, 1.0, den)


def closest_parameters(p0: ca.SX, p1: ca.SX, q0: ca.SX, q1: ca.SX) -> tuple[ca.SX, ca.SX]:
    """(s, t) in [0, 1]² such that p0 + s(p1 − p0) and q0 + t(q1 − q0) are closest points of
    the two segments (3×1 each, m). Parallel segments get one of their closest pairs; a
    segment shorter than √DEGENERATE is its start point.

    The classical derivation: minimise ‖r + s·d1 − t·d2‖² (r = p0 − q0) over the square; the
    unconstrained optimum in s is clamped, t follows from it and is clamped, and s is
    recomputed from a clamped t.
    """
    d1, d2, r = p1 - p0, q1 - q0, p0 - q0
    a, e = ca.dot(d1, d1), ca.dot(d2, d2)
    b, c, f = ca.dot(d1, d2), ca.dot(d1, r), ca.dot(d2, r)
    point_p, point_q = a <= DEGENERATE, e <= DEGENERATE
    denom = a * e - b * b
    # both segments proper: s from the unconstrained optimum (0 when parallel), then t
    s_free = ca.if_else(denom > 0.0, _clamp01((b * f - c * e) / _safe(denom)), 0.0)
    t_free = (b * s_free + f) / _safe(e)
    s_low = _clamp01(-c / _safe(a))  # t clamped to 0
    s_high = _clamp01((b - c) / _safe(a))  # t clamped to 1
    s_both = ca.if_else(t_free < 0.0, s_low, ca.if_else(t_free > 1.0, s_high, s_free))
    t_both = _clamp01(t_free)
    # p a point: t is the foot of p0 on q; q a point: s is the foot of q0 on p
    s = ca.if_else(point_p, 0.0, ca.if_else(point_q, s_low, s_both))
    t = ca.if_else(
        point_p, ca.if_else(point_q, 0.0, _clamp01(f / _safe(e))), ca.if_else(point_q, 0.0, t_both)
    )
    return s, t


def point_segment_distance(z: ca.SX, q0: ca.SX, q1: ca.SX) -> ca.SX:
    """Distance (m) of the point ``z`` from the segment q0q1 (3×1 each); a segment shorter than
    √DEGENERATE is its start point."""
    d = q1 - q0
    e = ca.dot(d, d)
    t = ca.if_else(e <= DEGENERATE, 0.0, _clamp01(ca.dot(z - q0, d) / _safe(e)))
    return ca.norm_2(z - (q0 + t * d))


def segment_distance(p0: ca.SX, p1: ca.SX, q0: ca.SX, q1: ca.SX) -> ca.SX:
    """Distance (m) between the segments p0p1 and q0q1 (3×1 each)."""
    s, t = closest_parameters(p0, p1, q0, q1)
    return ca.norm_2((p0 + s * (p1 - p0)) - (q0 + t * (q1 - q0)))


def capsule_clearance(
    p0: ca.SX, p1: ca.SX, radius_p: float | ca.SX, q0: ca.SX, q1: ca.SX, radius_q: float | ca.SX
) -> ca.SX:
    """Clearance (m) of two capsules (axis segment and radius each); ≤ 0 is a collision."""
    return segment_distance(p0, p1, q0, q1) - radius_p - radius_q


#: golden-section steps of :func:`segment_box_distance`: the bracket of the nearest point
#: shrinks to 0.618^12 ≈ 3.1e-3 of the segment, the bound's largest error (1 mm on a 0.3 m
#: link); each step is one more point-box distance per link, box and time step
BOX_ITERATIONS = 12
_GOLDEN = 0.5 * (5.0**0.5 - 1.0)


def box_distance(z: ca.SX, center: ca.SX, rot: ca.SX, half: ca.SX) -> ca.SX:
    """Signed distance (m) of the point ``z`` from the box of centre ``center`` (3×1), axes
    ``rot`` (3×3, the box's axes as columns in the base frame) and half edge lengths ``half``
    (3×1): the distance outside, minus the depth inside. 1-Lipschitz and convex in ``z``."""
    local = ca.fabs(ca.mtimes(rot.T, z - center)) - half
    outside = ca.fmax(local, 0.0)
    inside = ca.fmin(ca.fmax(ca.fmax(local[0], local[1]), local[2]), 0.0)
    # √(x·x + ε²) − ε: the norm with a derivative at 0 (where the point is inside), never above it
    eps = 1e-12
    return ca.sqrt(ca.dot(outside, outside) + eps**2) - eps + inside


def segment_box_distance(
    p0: ca.SX, p1: ca.SX, center: ca.SX, rot: ca.SX, half: ca.SX, iterations: int = BOX_ITERATIONS
) -> ca.SX:
    """A lower bound (m) on the signed distance between the segment p0p1 (3×1 each) and a box
    (:func:`box_distance`'s arguments), within 0.618^``iterations`` × ‖p1 − p0‖ of it.

    Along the segment the box's signed distance f(t) is convex (the signed distance of a
    convex set is) and ‖p1 − p0‖-Lipschitz in t, so a golden-section search keeps its minimiser
    in a bracket of width w = 0.618^k after k steps, and the best value found minus
    ‖p1 − p0‖·w is below the true minimum: the clearance this gives is conservative."""
    d = p1 - p0
    f = lambda t: box_distance(p0 + t * d, center, rot, half)  # noqa: E731
    lo, hi = ca.SX(0.0), ca.SX(1.0)
    c, e = hi - _GOLDEN * (hi - lo), lo + _GOLDEN * (hi - lo)
    fc, fe = f(c), f(e)
    best = ca.fmin(ca.fmin(f(lo), f(hi)), ca.fmin(fc, fe))
    for _ in range(iterations):
        left = fc <= fe  # the minimiser is in [lo, e]; else in [c, hi]
        lo, hi = ca.if_else(left, lo, c), ca.if_else(left, e, hi)
        nc = ca.if_else(left, hi - _GOLDEN * (hi - lo), e)
        ne = ca.if_else(left, c, lo + _GOLDEN * (hi - lo))
        fnew = f(ca.if_else(left, nc, ne))
        fc, fe = ca.if_else(left, fnew, fe), ca.if_else(left, fc, fnew)
        c, e = nc, ne
        best = ca.fmin(best, fnew)
    return best - ca.norm_2(d) * (hi - lo)
