"""Arms from URDF: a serial chain of a robot description turned into a :class:`RobotModel`.

The file is parsed by `yourdfpy <https://github.com/clemense/yourdfpy>`_ (which never loads the
meshes: a fit reads them with trimesh); everything after parsing is ours, so the kinematics and dynamics stay the CasADi code
of :mod:`problems.robot.kinematics` and :mod:`problems.robot.dynamics`, and the tests can check
them against Pinocchio's own URDF parser on the same file.

What :func:`load_urdf` does with a description (units of the URDF: m, rad, kg, kg m², N·m):

* **Chain.** The joints on the path from ``base_link`` to ``tip_link``. Revolute joints become
  the model's joints, in order, and so do continuous joints, with no position limits (±inf:
  the planning problem's joint-limit term and constraint skip them); fixed joints are composed
  into the next joint's placement (or into the tool frame, after the last one). A prismatic
  joint on the chain is refused.
* **Locked joints.** Every movable joint off the chain (a gripper's fingers) is held at a
  constant value: ``locked[name]`` if given, else 0 clipped into its limits, which for the
  Panda's fingers is *closed*. A joint with ``<mimic>`` follows its leader as
  ``multiplier · value + offset``. A locked joint is a fixed joint at that displacement.
* **Bodies.** Every link rigidly attached to joint frame ``i`` (through fixed or locked joints)
  is lumped into body ``i``: masses add, the centre of mass is the mass-weighted mean and the
  inertias are moved to it by the parallel-axis theorem, all in frame ``i``. Links attached to
  the base do not move and carry no torque, so they are dropped.
* **Limits.** ``lower``/``upper`` become q_min/q_max, ``velocity`` the speed limit (rad/s) and
  ``effort`` the torque limit (N·m); a missing or zero velocity/effort means none.
* **Collision geometry**, ``collision="primitives"``: only primitives are read. A cylinder whose
  two end-cap centres each coincide with the centre of a sphere of the same radius on the same
  link, within ``capsule_tolerance`` (m; the published Panda file rounds its angles, which puts
  them up to 6.0e-5 m apart), is a capsule whose segment joins the two sphere centres. A sphere
  not used by a capsule is a sphere (a zero-length capsule). Any other shape, a bare cylinder,
  a box or a mesh, is refused with the link's name: the clearance of docs/spec.md §5 is
  defined for capsules and spheres.
* ``collision="fit"``: capsules and spheres are read as above, and every other element (a
  mesh, a box, a bare cylinder) is covered by conservative capsules fitted to it
  (:mod:`problems.robot.capsule_fit`: one or more per element, every point of its surface
  inside them). Mesh files are found from their URI: ``package://PKG/PATH`` under each folder
  of ``package_dirs``, of ``$TRAJBENCH_PACKAGE_PATH`` (``os.pathsep``-separated), of the
  URDF's own ancestors and of example-robot-data's ``share`` folder; ``file://`` and relative
  paths from the URDF's folder. The SHA-256 of every fitted mesh file and the fit's
  parameters join the arm's ``source`` (and so its identity and run keys).
* ``collision="auto"`` (the default): ``"primitives"`` when every collision element of the
  chain's links is a sphere or a cylinder, else ``"fit"``.

Capsules are named after their link (``panda_link5``, ``panda_link5_2`` for a second one) and
their end nodes ``<capsule>/a`` and ``<capsule>/b``.
"""

from __future__ import annotations

import hashlib
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import capsule_fit
from .model import Body, Capsule, Joint, Node, Placement, RobotModel, _mat3, _vec3

#: Default distance (m) within which a cylinder's end-cap centre and a sphere centre coincide.
CAPSULE_TOLERANCE = 1e-4


#: the joint types that become the model's joints (a continuous joint is revolute without limits)
_ROTARY = ("revolute", "continuous")
#: how :func:`load_urdf` reads collision geometry (see the module docstring)
COLLISION_MODES = ("auto", "primitives", "fit")


class URDFError(ValueError):
    """A URDF that cannot become a :class:`RobotModel`; the message says what to change."""


@dataclass(frozen=True)
class ElementFit:
    """The capsules fitted to one collision element of ``link``: element ``element`` of the
    link, ``kind`` (mesh, box, cylinder), the mesh file (``""`` for a primitive) and its
    SHA-256, and the :class:`~problems.robot.capsule_fit.Fit` (in the element's own frame)."""

    link: str
    element: int
    kind: str
    file: str
    sha256: str
    fit: capsule_fit.Fit


@dataclass(frozen=True)
class _Collision:
    """How collision elements are read: the mode and what a fit needs."""

    mode: str
    tolerance: float
    urdf_path: Path
    package_dirs: tuple[Path, ...]
    max_ratio: float
    max_pieces: int


@dataclass(frozen=True)
class _Attachment:
    """Where a link sits: joint frame ``frame`` (0 = base) and its pose there (4×4)."""

    frame: int
    pose: np.ndarray


def _parse(path: Path) -> Any:
    """The parsed description (a ``yourdfpy.URDF``). yourdfpy is imported here, not with the
    module: it brings trimesh, networkx and SciPy, which registering the robot problems (and
    ``bench list``) does not need."""
    if not path.is_file():
        raise URDFError(f"URDF file {str(path)!r} does not exist")
    import yourdfpy

    try:
        return yourdfpy.URDF.load(
            str(path),
            build_scene_graph=False,
            build_collision_scene_graph=False,
            load_meshes=False,
            load_collision_meshes=False,
        )
    except Exception as exc:  # yourdfpy raises several types for malformed XML
        raise URDFError(f"{path}: not a readable URDF ({type(exc).__name__}: {exc})") from None


def _origin(element: Any) -> np.ndarray:
    origin = getattr(element, "origin", None)
    return np.eye(4) if origin is None else np.asarray(origin, dtype=float)


def _translation(vec: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, 3] = vec
    return out


def _axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    k = axis / np.linalg.norm(axis)
    skew = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    out = np.eye(4)
    out[:3, :3] = np.eye(3) + math.sin(angle) * skew + (1 - math.cos(angle)) * skew @ skew
    return out


def _placement(pose: np.ndarray) -> Placement:
    return Placement(_mat3(pose[:3, :3]), _vec3(pose[:3, 3]))


def _limit(value: float | None) -> float:
    return math.inf if value is None or value <= 0 else float(value)


def _locked_values(urdf: Any, chain: set[str], locked: Mapping[str, float]) -> dict[str, float]:
    """The constant value of every movable joint off the chain (m or rad)."""
    movable = {j.name: j for j in urdf.robot.joints if j.type != "fixed"}
    unknown = sorted(set(locked) - set(movable))
    if unknown:
        raise URDFError(
            f"locked={dict(locked)!r}: no movable joint named {', '.join(map(repr, unknown))}; "
            f"movable joints: {', '.join(sorted(movable))}"
        )
    on_chain = sorted(set(locked) & chain)
    if on_chain:
        raise URDFError(
            f"locked joint(s) {', '.join(map(repr, on_chain))} lie on the chain; choose another "
            "tip_link to exclude them"
        )
    values: dict[str, float] = {}
    for name, joint in movable.items():
        if name in chain or joint.mimic is not None:
            continue
        if name in locked:
            values[name] = float(locked[name])
        else:
            lo = joint.limit.lower if joint.limit is not None else None
            hi = joint.limit.upper if joint.limit is not None else None
            values[name] = float(
                np.clip(0.0, -np.inf if lo is None else lo, np.inf if hi is None else hi)
            )
    for name, joint in movable.items():
        if joint.mimic is None or name in chain:
            continue
        leader = joint.mimic.joint
        if leader in chain:
            raise URDFError(
                f"joint {name!r} mimics {leader!r}, a joint of the chain; coupled chain joints "
                "are not supported"
            )
        if leader not in values:
            raise URDFError(f"joint {name!r} mimics {leader!r}, which is not a movable joint")
        mult = 1.0 if joint.mimic.multiplier is None else float(joint.mimic.multiplier)
        off = 0.0 if joint.mimic.offset is None else float(joint.mimic.offset)
        values[name] = mult * values[leader] + off
    return values


def _joint_motion(joint: Any, value: float) -> np.ndarray:
    axis = np.asarray(joint.axis if joint.axis is not None else (1.0, 0.0, 0.0), dtype=float)
    if joint.type == "prismatic":
        return _translation(axis / np.linalg.norm(axis) * value)
    return _axis_angle(axis, value)


def _chain(urdf: Any, base: str, tip: str) -> list[Any]:
    parent_joint = {j.child: j for j in urdf.robot.joints}
    if tip not in urdf.link_map:
        raise URDFError(
            f"tip_link={tip!r} is not a link; links: {', '.join(sorted(urdf.link_map))}"
        )
    if base not in urdf.link_map:
        raise URDFError(
            f"base_link={base!r} is not a link; links: {', '.join(sorted(urdf.link_map))}"
        )
    chain: list[Any] = []
    link = tip
    while link != base:
        if link not in parent_joint:
            raise URDFError(f"tip_link={tip!r} does not descend from base_link={base!r}")
        joint = parent_joint[link]
        chain.append(joint)
        link = joint.parent
    return chain[::-1]


def _root(urdf: Any) -> str:
    children = {j.child for j in urdf.robot.joints}
    roots = sorted(set(urdf.link_map) - children)
    if len(roots) != 1:
        raise URDFError(f"the URDF has {len(roots)} root links ({roots}); give base_link")
    return roots[0]


def _attachments(
    urdf: Any, base: str, chain: list[Any], locked: dict[str, float]
) -> dict[str, _Attachment]:
    """Frame and pose of every link reachable from ``base`` (chain joints at q = 0)."""
    index = {j.name: i + 1 for i, j in enumerate(j for j in chain if j.type in _ROTARY)}
    children: dict[str, list[Any]] = {}
    for joint in urdf.robot.joints:
        children.setdefault(joint.parent, []).append(joint)
    out = {base: _Attachment(0, np.eye(4))}
    stack = [base]
    while stack:
        link = stack.pop()
        here = out[link]
        for joint in children.get(link, []):
            if joint.name in index:
                att = _Attachment(index[joint.name], np.eye(4))
            elif joint.type == "fixed":
                att = _Attachment(here.frame, here.pose @ _origin(joint))
            else:
                motion = _joint_motion(joint, locked[joint.name])
                att = _Attachment(here.frame, here.pose @ _origin(joint) @ motion)
            out[joint.child] = att
            stack.append(joint.child)
    return out


def _body(urdf: Any, links: list[tuple[str, np.ndarray]]) -> Body:
    """Lump the inertials of ``links`` (name, pose in the joint frame) into one body."""
    masses, coms, inertias = [], [], []
    for name, pose in links:
        inertial = urdf.link_map[name].inertial
        if inertial is None or not inertial.mass:
            continue
        frame = pose @ _origin(inertial)
        rot = frame[:3, :3]
        masses.append(float(inertial.mass))
        coms.append(frame[:3, 3])
        inertias.append(rot @ np.asarray(inertial.inertia, dtype=float) @ rot.T)
    if not masses:
        return Body(0.0, (0.0, 0.0, 0.0), _mat3(np.zeros((3, 3))))
    mass = sum(masses)
    com = sum(m * c for m, c in zip(masses, coms, strict=True)) / mass
    total = np.zeros((3, 3))
    for m, c, inertia in zip(masses, coms, inertias, strict=True):
        d = c - com
        total += inertia + m * (float(d @ d) * np.eye(3) - np.outer(d, d))
    cx, cy, cz = (
        float(v) for v in np.asarray(com, dtype=float)
    )  # not snapped: a lumped centre of mass is data
    return Body(mass, (cx, cy, cz), _mat3(total))


def _link_capsules(
    urdf: Any, name: str, pose: np.ndarray, how: _Collision, fits: list[ElementFit]
) -> list[tuple[np.ndarray, np.ndarray, float]]:
    """(end a, end b, radius) in the joint frame for each capsule or sphere of link ``name``;
    with ``how.mode == "fit"`` the capsules fitted to its other elements too (each recorded
    in ``fits``)."""
    cylinders, spheres = [], []
    fitted: list[tuple[np.ndarray, np.ndarray, float]] = []
    for k, coll in enumerate(urdf.link_map[name].collisions):
        geom = coll.geometry
        frame = pose @ _origin(coll)
        if geom.cylinder is not None:
            cylinders.append((k, frame, float(geom.cylinder.radius), float(geom.cylinder.length)))
        elif geom.sphere is not None:
            spheres.append((frame[:3, 3], float(geom.sphere.radius)))
        elif how.mode == "fit":
            element = _fit_element(geom, name, k, how)
            fits.append(element)
            fitted += [_placed(frame, c) for c in element.fit.capsules]
        else:
            kind = "mesh" if geom.mesh is not None else "box" if geom.box is not None else "shape"
            raise URDFError(
                f"link {name!r}: collision element {k} is a {kind}; with collision="
                f"'primitives' this loader reads capsules (a cylinder plus a sphere of its radius "
                "at each end) and spheres only. Load it with collision='fit' to cover it by "
                "fitted capsules, or replace it by capsules"
            )
    tolerance = how.tolerance
    used: set[int] = set()
    out = []
    for k, frame, radius, length in cylinders:
        ends = [frame[:3, 3] + s * 0.5 * length * frame[:3, 2] for s in (-1.0, 1.0)]
        taken: list[int] = []
        for end in ends:
            best = [
                i
                for i, (centre, r) in enumerate(spheres)
                if i not in used
                and i not in taken
                and abs(r - radius) <= tolerance
                and np.linalg.norm(centre - end) <= tolerance
            ]
            if best:
                taken.append(best[0])
                continue
            if how.mode == "fit":
                break
            gap = min((float(np.linalg.norm(c - end)) for c, _ in spheres), default=math.inf)
            raise URDFError(
                f"link {name!r}: cylinder (collision element {k}, radius {radius} m) has no "
                f"sphere of its radius at its end {end.round(6).tolist()} (nearest sphere "
                f"centre {gap:.2e} m away, tolerance {tolerance:g} m); a bare cylinder is "
                "not a capsule. Raise capsule_tolerance if the file rounds its angles, or load "
                "it with collision='fit'"
            )
        if len(taken) == 2:
            used.update(taken)
            out.append((spheres[taken[0]][0], spheres[taken[1]][0], radius))
            continue
        # a bare cylinder (collision="fit"): covered by fitted capsules; the spheres stay spheres
        element = _fit_element(urdf.link_map[name].collisions[k].geometry, name, k, how)
        fits.append(element)
        out += [_placed(frame, c) for c in element.fit.capsules]
    for i, (centre, radius) in enumerate(spheres):
        if i not in used:
            out.append((centre, centre, radius))
    return out + fitted


def _placed(
    frame: np.ndarray, c: capsule_fit.FittedCapsule
) -> tuple[np.ndarray, np.ndarray, float]:
    """A capsule fitted in an element's frame, in the joint frame (``frame``: 4×4)."""
    rot, shift = frame[:3, :3], frame[:3, 3]
    return rot @ np.asarray(c.a) + shift, rot @ np.asarray(c.b) + shift, c.radius


def _fit_element(geom: Any, link: str, k: int, how: _Collision) -> ElementFit:
    """Fit capsules to collision element ``k`` of ``link`` (a mesh file, a box or a bare
    cylinder), in the element's own frame."""
    import trimesh

    try:
        if geom.mesh is not None:
            path = mesh_path(geom.mesh.filename, how.urdf_path, how.package_dirs, link, k)
            scale = geom.mesh.scale
            factors = (1.0, 1.0, 1.0) if scale is None else tuple(np.broadcast_to(scale, 3))
            fit, digest = capsule_fit.fit_file(path, factors, how.max_ratio, how.max_pieces)
            return ElementFit(link, k, "mesh", str(geom.mesh.filename), digest, fit)
        if geom.box is not None:
            shape = trimesh.creation.box(extents=np.asarray(geom.box.size, dtype=float))
            kind = "box"
        elif geom.cylinder is not None:
            shape = trimesh.creation.cylinder(
                radius=float(geom.cylinder.radius), height=float(geom.cylinder.length), sections=64
            )
            kind = "cylinder"
        else:
            raise URDFError(
                f"link {link!r}: collision element {k} has no geometry this loader reads"
            )
    except ValueError as exc:
        if isinstance(exc, URDFError):
            raise
        raise URDFError(f"link {link!r}: collision element {k}: {exc}") from None
    return ElementFit(
        link, k, kind, "", "", capsule_fit.fit_mesh(shape, how.max_ratio, how.max_pieces)
    )


def package_dirs_searched(urdf_path: Path, package_dirs: tuple[Path, ...] = ()) -> list[Path]:
    """The folders a ``package://PKG/...`` URI is looked for under, in order."""
    env = [Path(p) for p in os.environ.get("TRAJBENCH_PACKAGE_PATH", "").split(os.pathsep) if p]
    return [*package_dirs, *env, *urdf_path.resolve().parents, *_example_robot_data_share()]


def mesh_path(uri: str, urdf_path: Path, package_dirs: tuple[Path, ...], link: str, k: int) -> Path:
    """The file a collision mesh's ``uri`` names (see the module docstring)."""
    if uri.startswith("package://"):
        rest = uri[len("package://") :]
        searched = package_dirs_searched(urdf_path, package_dirs)
        for folder in searched:
            if (folder / rest).is_file():
                return folder / rest
        pkg, _, tail = rest.partition("/")
        for folder in searched:  # the URDF inside its own package: .../PKG/urdf/arm.urdf
            if folder.name == pkg and (folder / tail).is_file():
                return folder / tail
        raise URDFError(
            f"link {link!r}: collision element {k}: mesh {uri!r} is not under any of "
            f"{', '.join(str(f) for f in searched[:6])}{' …' if len(searched) > 6 else ''}; "
            "give package_dirs (or set TRAJBENCH_PACKAGE_PATH) to the folder holding "
            f"{pkg!r}"
        )
    path = Path(uri[len("file://") :]) if uri.startswith("file://") else urdf_path.parent / uri
    if not path.is_file():
        raise URDFError(
            f"link {link!r}: collision element {k}: mesh file {str(path)!r} does not exist"
        )
    return path


def _example_robot_data_share() -> list[Path]:
    """example-robot-data's ``share`` folder (holding ``example-robot-data/robots``), if installed."""
    import importlib.metadata

    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return []
    for entry in dist.files or ():
        text = str(entry).replace("\\", "/")
        if "share/example-robot-data/robots/" in text:
            located = Path(str(dist.locate_file(entry)))
            return [located.parents[len(Path(text.split("share/", 1)[1]).parts) - 1]]
    return []


def load_urdf(path: str | Path, tip_link: str, **options: Any) -> RobotModel:
    """The serial chain ``base_link`` → ``tip_link`` of the URDF at ``path`` as a RobotModel:
    :func:`load_urdf_with_fits` without the fits (``options`` are its keyword arguments)."""
    return load_urdf_with_fits(path, tip_link, **options)[0]


def load_urdf_with_fits(
    path: str | Path,
    tip_link: str,
    *,
    base_link: str | None = None,
    locked: Mapping[str, float] | None = None,
    name: str | None = None,
    capsule_tolerance: float = CAPSULE_TOLERANCE,
    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81),
    collision: str = "auto",
    package_dirs: tuple[str | Path, ...] = (),
    fit_ratio: float = capsule_fit.MAX_RATIO,
    fit_pieces: int = capsule_fit.MAX_PIECES,
) -> tuple[RobotModel, tuple[ElementFit, ...]]:
    """The serial chain ``base_link`` → ``tip_link`` of the URDF at ``path`` as a RobotModel,
    and the capsules fitted to each collision element that was fitted.

    ``tip_link`` becomes the tool frame; ``base_link`` (default: the URDF's root link) is the
    world frame. ``locked`` maps movable joints off the chain to their constant value (m or
    rad; default 0 within limits). ``collision`` (``auto``, ``primitives``, ``fit``) says how
    collision geometry is read, ``package_dirs`` where ``package://`` meshes are looked for,
    ``fit_ratio`` and ``fit_pieces`` bound a mesh's fit (:func:`capsule_fit.fit_mesh`).
    Raises :class:`URDFError` (a ``ValueError``) naming the joint, link or collision element
    that cannot be represented. See the module docstring.
    """
    path = Path(path)
    if not capsule_tolerance >= 0:
        raise URDFError(f"capsule_tolerance={capsule_tolerance!r} must be >= 0 (m)")
    if collision not in COLLISION_MODES:
        raise URDFError(f"collision={collision!r}; use one of {', '.join(COLLISION_MODES)}")
    if not fit_ratio > 1 or not (isinstance(fit_pieces, int) and fit_pieces >= 1):
        raise URDFError(
            f"fit_ratio={fit_ratio!r} must be > 1 and fit_pieces={fit_pieces!r} an integer >= 1"
        )
    urdf = _parse(path)
    base = _root(urdf) if base_link is None else base_link
    chain = _serial_chain(urdf, base, tip_link)
    values = _locked_values(urdf, {j.name for j in chain}, dict(locked or {}))
    links = _attachments(urdf, base, chain, values)
    joints = _joints(chain)
    bodies = _bodies(urdf, links, len(joints))
    if collision == "auto":
        collision = "primitives" if _only_primitives(urdf, links) else "fit"
    how = _Collision(
        collision,
        capsule_tolerance,
        path,
        tuple(Path(p) for p in package_dirs),
        float(fit_ratio),
        int(fit_pieces),
    )
    fits: list[ElementFit] = []
    nodes, capsules = _collision_skeleton(urdf, links, how, fits)
    source = f"{path.name} sha256:{hashlib.sha256(path.read_bytes()).hexdigest()}"
    if fits:  # what the capsules were fitted to, and how, is part of the arm
        parts = sorted(f"{f.link}/{f.element} {f.kind} {f.sha256}" for f in fits)
        digest = hashlib.sha256("\n".join(parts).encode()).hexdigest()
        source += (
            f" fit v{capsule_fit.FIT_VERSION} ratio {fit_ratio:g} pieces {fit_pieces} "
            f"elements sha256:{digest}"
        )
    model = RobotModel(
        name=name or urdf.robot.name,
        joints=joints,
        bodies=bodies,
        tool=_placement(links[tip_link].pose),
        nodes=nodes,
        capsules=capsules,
        gravity=gravity,
        description=f"{urdf.robot.name} from {path.name}: {base} -> {tip_link}",
        source=source,
    )
    return model, tuple(fits)


def _only_primitives(urdf: Any, links: dict[str, _Attachment]) -> bool:
    """Whether every collision element of the reachable links is a sphere or a cylinder."""
    return all(
        c.geometry.sphere is not None or c.geometry.cylinder is not None
        for name in links
        for c in urdf.link_map[name].collisions
    )


def _serial_chain(urdf: Any, base: str, tip: str) -> list[Any]:
    """The joints from ``base`` to ``tip`` (base first), checked to be revolute, continuous or
    fixed, with no mimic and at least one that turns."""
    chain = _chain(urdf, base, tip)
    for joint in chain:
        if joint.type not in (*_ROTARY, "fixed"):
            raise URDFError(
                f"joint {joint.name!r} on the chain {base!r} -> {tip!r} is {joint.type}; "
                "only revolute, continuous and fixed joints are supported on the chain"
            )
        if joint.mimic is not None:
            raise URDFError(f"joint {joint.name!r} on the chain mimics {joint.mimic.joint!r}")
    if not any(j.type in _ROTARY for j in chain):
        raise URDFError(f"the chain {base!r} -> {tip!r} has no revolute or continuous joint")
    return chain


def _joints(chain: list[Any]) -> tuple[Joint, ...]:
    """The revolute joints of ``chain`` in order, each placed in the previous joint's frame
    with the fixed joints before it composed in, and with its limits (rad, rad/s, N·m)."""
    joints = []
    pending = np.eye(4)
    for joint in chain:
        if joint.type == "fixed":
            pending = pending @ _origin(joint)
            continue
        joints.append(_joint(joint, pending @ _origin(joint)))
        pending = np.eye(4)
    return tuple(joints)


def _joint(joint: Any, placement: np.ndarray) -> Joint:
    """One revolute or continuous URDF joint at ``placement`` (4×4, in the previous joint
    frame); a continuous joint has no position limits (±inf)."""
    limit = joint.limit
    if joint.type == "continuous":
        lower, upper = -math.inf, math.inf
    elif limit is None or limit.lower is None or limit.upper is None:
        raise URDFError(f"revolute joint {joint.name!r} has no position limits")
    else:
        lower, upper = float(limit.lower), float(limit.upper)
    axis = np.asarray(joint.axis if joint.axis is not None else (1.0, 0.0, 0.0), dtype=float)
    return Joint(
        name=joint.name,
        placement=_placement(placement),
        axis=_vec3(axis / np.linalg.norm(axis)),
        q_min=lower,
        q_max=upper,
        velocity_max=_limit(None if limit is None else limit.velocity),
        effort_max=_limit(None if limit is None else limit.effort),
    )


def _bodies(urdf: Any, links: dict[str, _Attachment], n: int) -> tuple[Body, ...]:
    """One lumped body per joint frame 1..n; its links are summed in name order, so the float
    sums do not depend on the order the tree was walked in."""
    bodies = []
    for frame in range(1, n + 1):
        members = [(k, a.pose) for k, a in links.items() if a.frame == frame]
        bodies.append(_body(urdf, sorted(members, key=lambda m: m[0])))
    return tuple(bodies)


def _collision_skeleton(
    urdf: Any, links: dict[str, _Attachment], how: _Collision, fits: list[ElementFit]
) -> tuple[tuple[Node, ...], tuple[Capsule, ...]]:
    """Nodes and capsules of every reachable link, in the URDF's order of declaration; a
    sphere is a capsule whose two ends are one node."""
    nodes: list[Node] = []
    capsules: list[Capsule] = []
    for link_name in _link_order(urdf, links):
        att = links[link_name]
        pieces = _link_capsules(urdf, link_name, att.pose, how, fits)
        for k, (a, b, radius) in enumerate(pieces):
            cap = link_name if k == 0 else f"{link_name}_{k + 1}"
            start = Node(f"{cap}/a", att.frame, _vec3(a))
            nodes.append(start)
            if np.array_equal(a, b):
                capsules.append(Capsule(cap, start.name, start.name, radius))
                continue
            nodes.append(Node(f"{cap}/b", att.frame, _vec3(b)))
            capsules.append(Capsule(cap, start.name, f"{cap}/b", radius))
    return tuple(nodes), tuple(capsules)


def _link_order(urdf: Any, links: dict[str, _Attachment]) -> list[str]:
    """Links in the URDF's order of declaration, reachable ones only (a stable capsule order)."""
    return [link.name for link in urdf.robot.links if link.name in links]
