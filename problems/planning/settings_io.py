"""Planning settings from options as an experiment file gives them (TOML values: lists for
tuples, tables for obstacles, integral floats for counts), converted by each option's
declared type and then validated by the declaration's rules."""

from __future__ import annotations

from dataclasses import replace
from functools import cache
from types import UnionType
from typing import Any, get_args, get_origin, get_type_hints

from algorithms.core.options import declared

from .settings import Box, CapsuleObstacle, PlanningSettings, Sphere


def settings_from_options(
    options: dict[str, Any], base: PlanningSettings | None = None
) -> PlanningSettings:
    """:class:`PlanningSettings` from user options over ``base`` (default: the settings'
    defaults, i.e. the paper's task). Each option is converted by its declared type, as an
    experiment file gives it: an integral float for an ``int`` option, a list for a tuple
    option, ``(centre, radius)`` pairs or ``{"center": ..., "radius": ...}`` tables for the
    obstacles; the declaration's rules then validate the result."""
    opts = {name: _convert(name, value) for name, value in options.items()}
    try:
        return replace(PlanningSettings() if base is None else base, **opts)
    except TypeError as exc:  # e.g. a string where a number belongs
        raise ValueError(f"invalid problem option: {exc}") from None


@cache
def _kinds() -> dict[str, str]:
    """How each declared option converts, from its declared type: ``"int"``, ``"floats"`` (a
    tuple of floats, possibly ``None``), ``"obstacles"`` or ``"as-is"``."""
    hints = get_type_hints(PlanningSettings)
    kinds = {}
    for f in declared(PlanningSettings):
        hint = hints[f.name]
        args = [a for a in get_args(hint) if a is not type(None)]
        if isinstance(hint, UnionType) and len(args) == 1:
            hint = args[0]  # X | None converts as X
        inner = get_args(hint) if get_origin(hint) is tuple else ()
        if hint is int:
            kinds[f.name] = "int"
        elif inner and all(a in (float, Ellipsis) for a in inner):
            kinds[f.name] = "floats"
        elif inner and get_args(inner[0]) and Sphere in get_args(inner[0]):
            kinds[f.name] = "obstacles"
        else:
            kinds[f.name] = "as-is"
    return kinds


def _convert(name: str, value: Any) -> Any:
    """``value`` of option ``name`` in its declared type (unknown names pass unchanged, for
    :func:`dataclasses.replace` to refuse)."""
    kind = _kinds().get(name, "as-is")
    if value is None or kind == "as-is":
        return value
    if kind == "int":
        if isinstance(value, float) and value.is_integer():
            return int(value)
        return value
    if kind == "obstacles":
        return tuple(_obstacle(i, obs) for i, obs in enumerate(value))
    try:
        return tuple(float(v) for v in value)
    except (TypeError, ValueError):
        raise ValueError(
            f"{name}={value!r} is not allowed; it must be a sequence of numbers "
            f"({PlanningSettings.__dataclass_fields__[name].metadata['help']})"
        ) from None


def _obstacle(i: int, obs: Any) -> Sphere | CapsuleObstacle | Box:
    """An obstacle from its Python or experiment-file form: a :class:`Sphere`,
    :class:`CapsuleObstacle` or :class:`Box`, a ``{"center", "radius"}``, ``{"start", "end",
    "radius"}`` or ``{"center", "size"[, "rpy_deg", "radius"]}`` table, or a ``((x, y, z), r)``
    pair (a sphere)."""
    if isinstance(obs, Sphere | CapsuleObstacle | Box):
        return obs
    try:
        if isinstance(obs, dict) and {"center", "size"} <= set(obs) <= {
            "center",
            "size",
            "rpy_deg",
            "radius",
        }:
            return Box(
                tuple(float(c) for c in obs["center"]),  # type: ignore[arg-type]
                tuple(float(c) for c in obs["size"]),  # type: ignore[arg-type]
                tuple(float(c) for c in obs.get("rpy_deg", (0.0, 0.0, 0.0))),  # type: ignore[arg-type]
                float(obs.get("radius", 0.0)),
            )
        if isinstance(obs, dict) and set(obs) == {"start", "end", "radius"}:
            start = tuple(float(c) for c in obs["start"])
            end = tuple(float(c) for c in obs["end"])
            return CapsuleObstacle(start, end, float(obs["radius"]))  # type: ignore[arg-type]
        if isinstance(obs, dict) and set(obs) == {"center", "radius"}:
            center, radius = obs["center"], obs["radius"]
        else:
            center, radius = obs
        center = tuple(float(c) for c in center)
        return Sphere(center, float(radius))
    except (TypeError, ValueError):
        raise ValueError(
            f"obstacles[{i}]={obs!r} is not allowed; give a sphere as Sphere(center, radius), "
            "{'center': (x, y, z), 'radius': r} or ((x, y, z), r), or a capsule as "
            "CapsuleObstacle(start, end, radius) or {'start': (x, y, z), 'end': (x, y, z), "
            "'radius': r}, or a box as {'center': (x, y, z), 'size': (lx, ly, lz), 'rpy_deg': "
            "(α, β, γ)}, in metres"
        ) from None
