"""Conservative capsules around collision meshes: what the clearance of a real arm is made of.

The rollout's clearance (docs/spec.md §5) is defined for capsules, and real URDFs describe their
links by meshes. :func:`fit_mesh` covers one mesh by one or more capsules:

1. **One capsule around a point set along a direction.** For the unit axis ``e``, the
   capsule's axis line passes through the centre of the smallest circle enclosing the points
   projected on the plane normal to ``e`` (so the radius ``r``, the largest distance of a
   point from that line, is the smallest any line along ``e`` allows); its segment is the
   shortest along the line for which every point is within ``r`` of it: with ``s_i`` a
   point's coordinate along ``e`` and ``ρ_i`` its distance from the line, the segment runs
   from ``min(s_i + √(r² − ρ_i²))`` to ``max(s_i − √(r² − ρ_i²))`` (a sphere when these
   cross). The direction is the principal axis of the points (the largest singular vector of
   the centred hull vertices).
2. **Split while it is too fat.** While the capsules' total volume exceeds ``max_ratio``
   times the mesh's convex-hull volume and fewer than ``max_pieces`` capsules are used, the
   piece with the largest volume is cut by the plane through the middle of its extent along
   its principal axis into two closed halves (:func:`trimesh.intersections.slice_mesh_plane`, which adds the
   cut's vertices), each covered again.

**Conservative.** A capsule is convex, so a capsule that holds every vertex of a piece holds
the piece's convex hull and so every point of its surface; the halves of a cut together are
the whole surface. Every radius is enlarged by :data:`SLACK` (1 µm) against rounding (every point
of a piece lies at least that far inside), and the
tests check that every vertex of every fitted arm's meshes lies in its link's capsules.

:class:`Fit` reports, per mesh, the capsules, the ratio of their volume to the hull's (an
upper bound where capsules overlap) and the largest outward margin: the greatest distance from
a capsule's surface to the mesh's convex hull, over points sampled on the capsule surfaces.
Fits are kept in memory and on disk by the mesh file's SHA-256 and the fit's parameters.
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..cache import default_cache_dir

#: what each radius is enlarged by (m), so that rounding never puts a vertex outside
SLACK = 1e-6
#: the default limit of the capsules' volume over the convex hull's before a piece is split
MAX_RATIO = 2.0
#: the default largest number of capsules for one mesh
MAX_PIECES = 4
#: changes whenever the fit's result for the same mesh and parameters would change (cache key)
FIT_VERSION = 2


@dataclass(frozen=True)
class FittedCapsule:
    """Segment ``a``–``b`` (each (3,), m, in the mesh's frame) swept by a sphere of ``radius``."""

    a: tuple[float, float, float]
    b: tuple[float, float, float]
    radius: float

    @property
    def volume(self) -> float:
        """m³: the cylinder and the two half-spheres."""
        length = float(np.linalg.norm(np.subtract(self.b, self.a)))
        return math.pi * self.radius**2 * (length + 4.0 * self.radius / 3.0)

    def distance(self, points: np.ndarray) -> np.ndarray:
        """Distance (m) of each of ``points`` (k, 3) from the segment, (k,)."""
        a, b = np.asarray(self.a), np.asarray(self.b)
        ab = b - a
        denom = float(ab @ ab)
        t = np.zeros(len(points)) if denom == 0 else np.clip((points - a) @ ab / denom, 0, 1)
        return np.asarray(np.linalg.norm(points - (a + t[:, None] * ab), axis=1))


@dataclass(frozen=True)
class Fit:
    """The capsules of one mesh and how tight they are: ``hull_volume`` and the capsules'
    total ``volume`` (m³), their ``ratio``, and ``margin`` (m), the largest outward margin."""

    capsules: tuple[FittedCapsule, ...]
    hull_volume: float
    volume: float
    margin: float

    @property
    def ratio(self) -> float:
        return self.volume / self.hull_volume if self.hull_volume > 0 else math.inf


def enclosing_circle(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Centre (2,) and radius of the smallest circle holding ``points`` (k, 2): Welzl's
    algorithm, iterative, on the points in a fixed shuffled order (the circle is unique)."""
    pts = np.asarray(points, dtype=float)
    pts = pts[np.random.default_rng(0).permutation(len(pts))]
    centre, r2 = pts[0].copy(), 0.0

    def inside(p: np.ndarray) -> bool:
        return float((p - centre) @ (p - centre)) <= r2 * (1 + 1e-12) + 1e-30

    for i in range(1, len(pts)):
        if inside(pts[i]):
            continue
        centre, r2 = pts[i].copy(), 0.0
        for j in range(i):
            if inside(pts[j]):
                continue
            centre = 0.5 * (pts[i] + pts[j])
            r2 = float((pts[i] - centre) @ (pts[i] - centre))
            for k in range(j):
                if not inside(pts[k]):
                    centre, r2 = _circumcircle(pts[i], pts[j], pts[k])
    return centre, math.sqrt(r2)


def _circumcircle(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, float]:
    d = 2 * (a[0] * (b[1] - c[1]) + b[0] * (c[1] - a[1]) + c[0] * (a[1] - b[1]))
    if abs(d) < 1e-300:  # collinear: the circle on the two farthest points
        pairs = [(a, b), (a, c), (b, c)]
        p, q = max(pairs, key=lambda pq: float(np.sum((pq[0] - pq[1]) ** 2)))
        centre = 0.5 * (p + q)
        return centre, float((p - centre) @ (p - centre))
    sq = [float(v @ v) for v in (a, b, c)]
    ux = (sq[0] * (b[1] - c[1]) + sq[1] * (c[1] - a[1]) + sq[2] * (a[1] - b[1])) / d
    uy = (sq[0] * (c[0] - b[0]) + sq[1] * (a[0] - c[0]) + sq[2] * (b[0] - a[0])) / d
    centre = np.array([ux, uy])
    return centre, max(float((v - centre) @ (v - centre)) for v in (a, b, c))


def principal_axis(points: np.ndarray) -> np.ndarray:
    """Unit vector (3,) of the points' largest spread (sign fixed: largest component > 0)."""
    centred = points - points.mean(axis=0)
    axis = np.linalg.svd(centred, full_matrices=False)[2][0]
    return axis if axis[np.argmax(np.abs(axis))] > 0 else -axis


def capsule_around(points: np.ndarray, axis: np.ndarray) -> FittedCapsule:
    """The capsule along unit ``axis`` (3,) holding ``points`` (k, 3), as the module says."""
    e = axis / np.linalg.norm(axis)
    helper = np.eye(3)[int(np.argmin(np.abs(e)))]
    u = np.cross(e, helper)
    u /= np.linalg.norm(u)
    v = np.cross(e, u)
    plane = np.column_stack([points @ u, points @ v])
    centre2, _ = enclosing_circle(plane)
    rho = np.linalg.norm(plane - centre2, axis=1)
    tight = float(rho.max())
    s = points @ e
    reach = np.sqrt(np.maximum(tight**2 - rho**2, 0.0))
    lo, hi = float(np.min(s + reach)), float(np.max(s - reach))
    if lo > hi:  # short: any point between the two holds them all, the middle is chosen
        lo = hi = 0.5 * (lo + hi)
    base = centre2[0] * u + centre2[1] * v
    a, b = base + lo * e, base + hi * e
    # the tight capsule touches its extreme points; the slack puts them strictly inside
    return FittedCapsule(_vec(a), _vec(b), tight + SLACK)


def fit_mesh(mesh: Any, max_ratio: float = MAX_RATIO, max_pieces: int = MAX_PIECES) -> Fit:
    """The capsules of ``mesh`` (a ``trimesh.Trimesh``, m); see the module docstring."""
    import trimesh

    if not max_ratio > 1 or max_pieces < 1:
        raise ValueError(f"max_ratio={max_ratio!r} must be > 1 and max_pieces={max_pieces!r} >= 1")
    if len(mesh.vertices) == 0:
        raise ValueError("the mesh has no vertices")
    hull_volume = _hull_volume(np.asarray(mesh.vertices))
    pieces = [(mesh, _cover(np.asarray(mesh.vertices)))]
    while len(pieces) < max_pieces and sum(c.volume for _, c in pieces) > max_ratio * hull_volume:
        worst = max(range(len(pieces)), key=lambda i: pieces[i][1].volume)
        part, _ = pieces[worst]
        verts = np.asarray(part.vertices)
        axis = principal_axis(_hull_points(verts))
        along = verts @ axis
        cut = 0.5 * (along.min() + along.max()) * axis  # the middle of its extent
        halves = [
            trimesh.intersections.slice_mesh_plane(part, sign * axis, cut, cap=False)
            for sign in (1.0, -1.0)
        ]
        if any(h is None or len(h.vertices) < 4 for h in halves):
            break  # nothing left to cut along this axis
        pieces[worst : worst + 1] = [(h, _cover(np.asarray(h.vertices))) for h in halves]
    capsules = tuple(c for _, c in pieces)
    volume = sum(c.volume for c in capsules)
    return Fit(capsules, hull_volume, volume, outward_margin(capsules, np.asarray(mesh.vertices)))


def _cover(points: np.ndarray) -> FittedCapsule:
    hull = _hull_points(points)
    return capsule_around(hull, principal_axis(hull))


def _hull_points(points: np.ndarray) -> np.ndarray:
    """The vertices of the convex hull of ``points`` (all of them when it is flat)."""
    from scipy.spatial import ConvexHull, QhullError

    try:
        return np.asarray(points[ConvexHull(points).vertices])
    except (QhullError, ValueError):
        return np.asarray(points)


def _hull_volume(points: np.ndarray) -> float:
    from scipy.spatial import ConvexHull, QhullError

    try:
        return float(ConvexHull(points).volume)
    except (QhullError, ValueError):
        return 0.0


def outward_margin(capsules: tuple[FittedCapsule, ...], vertices: np.ndarray) -> float:
    """The largest distance (m) from points sampled on the capsules' surfaces (and not inside
    another capsule) to the convex hull of ``vertices`` (k, 3); 0 when none is outside it."""
    import trimesh

    hull = trimesh.convex.convex_hull(_hull_points(vertices))
    samples = np.vstack([_surface_points(c) for c in capsules])
    if len(capsules) > 1:  # a point inside another capsule is not on the union's surface
        depth = np.min([c.distance(samples) - c.radius for c in capsules], axis=0)
        samples = samples[depth >= -1e-9]
    outside = samples[~hull.contains(samples)] if hull.is_volume else samples
    if not len(outside):
        return 0.0
    _, distance, _ = trimesh.proximity.closest_point(hull, outside)
    return float(np.max(distance))


def _surface_points(c: FittedCapsule, n: int = 16) -> np.ndarray:
    """Points on the capsule's surface: rings along the segment and on the two caps."""
    a, b = np.asarray(c.a), np.asarray(c.b)
    axis = b - a
    e = axis / np.linalg.norm(axis) if np.linalg.norm(axis) > 0 else np.array([0.0, 0.0, 1.0])
    u = np.cross(e, np.eye(3)[int(np.argmin(np.abs(e)))])
    u /= np.linalg.norm(u)
    v = np.cross(e, u)
    phi = np.linspace(0, 2 * np.pi, n, endpoint=False)
    ring = np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v
    out = [a + t * axis + c.radius * ring for t in np.linspace(0, 1, 5)]
    for end, sign in ((a, -1.0), (b, 1.0)):
        for theta in np.linspace(0, np.pi / 2, 5)[1:]:
            out.append(end + c.radius * (np.cos(theta) * ring + sign * np.sin(theta) * e))
    return np.vstack(out)


def _vec(p: np.ndarray) -> tuple[float, float, float]:
    return (float(p[0]), float(p[1]), float(p[2]))


# --- the cache: by the mesh file's bytes, its scale and the fit's parameters -------------------
def file_sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def fit_file(
    path: Path,
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0),
    max_ratio: float = MAX_RATIO,
    max_pieces: int = MAX_PIECES,
    cache_dir: Path | None = None,
) -> tuple[Fit, str]:
    """(fit, the file's SHA-256) of the mesh file ``path`` scaled by ``scale``: from memory,
    else from ``cache_dir`` (default ``$TRAJBENCH_CACHE_DIR/capsule-fits``), else fitted."""
    digest = file_sha256(path)
    return _fit_cached(
        str(path), digest, tuple(map(float, scale)), max_ratio, max_pieces, cache_dir
    ), digest


@functools.lru_cache(maxsize=256)
def _fit_cached(
    path: str,
    digest: str,
    scale: tuple[float, ...],
    max_ratio: float,
    max_pieces: int,
    cache_dir: Path | None,
) -> Fit:
    key = hashlib.sha256(
        json.dumps([FIT_VERSION, digest, scale, max_ratio, max_pieces]).encode()
    ).hexdigest()[:32]
    folder = cache_dir if cache_dir is not None else default_cache_dir() / "capsule-fits"
    cached = folder / f"{key}.json"
    if cached.is_file():
        try:
            return _from_json(json.loads(cached.read_text()))
        except (ValueError, KeyError, TypeError):
            pass  # a damaged entry is fitted again and replaced
    fit = fit_mesh(load_mesh(Path(path), scale), max_ratio, max_pieces)
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{key}.", suffix=".json")
        with os.fdopen(fd, "w") as fh:
            json.dump(_to_json(fit), fh)
        os.replace(tmp, cached)
    except OSError:
        pass  # a read-only cache only costs the fit's time
    return fit


def load_mesh(path: Path, scale: tuple[float, ...] = (1.0, 1.0, 1.0)) -> Any:
    """The mesh file ``path`` (STL, OBJ, DAE, …) as one ``trimesh.Trimesh``, scaled."""
    import trimesh

    try:
        loaded = trimesh.load(str(path), force="mesh", process=False)
    except Exception as exc:  # trimesh raises many kinds for files it cannot read
        raise ValueError(f"mesh {str(path)!r} cannot be read: {exc}") from exc
    if not isinstance(loaded, trimesh.Trimesh) or len(loaded.vertices) == 0:
        raise ValueError(f"mesh {str(path)!r} holds no triangles")
    loaded.apply_scale(np.asarray(scale, dtype=float))
    return loaded


def _to_json(fit: Fit) -> dict[str, Any]:
    return {
        "capsules": [[list(c.a), list(c.b), c.radius] for c in fit.capsules],
        "hull_volume": fit.hull_volume,
        "volume": fit.volume,
        "margin": fit.margin,
    }


def _from_json(data: dict[str, Any]) -> Fit:
    capsules = tuple(
        FittedCapsule(_vec(np.array(a)), _vec(np.array(b)), float(r))
        for a, b, r in data["capsules"]
    )
    return Fit(capsules, float(data["hull_volume"]), float(data["volume"]), float(data["margin"]))
