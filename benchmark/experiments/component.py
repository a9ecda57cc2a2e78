"""A problem or an algorithm of an experiment: a registry name with user options
(:class:`Component`), and the forms an experiment accepts for one (:data:`ComponentSpec`)."""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from ..store import as_tuples, format_label, jsonable


@dataclass(frozen=True)
class Component:
    """A problem or algorithm by registry name with user options, kept as canonical JSON so
    that components are hashable whatever the option values (lists, tables)."""

    name: str
    options_json: str = "{}"

    @classmethod
    def of(cls, name: str, options: Mapping[str, Any] | None = None) -> Component:
        return cls(name, json.dumps(jsonable(dict(options or {})), sort_keys=True))

    @property
    def options(self) -> dict[str, Any]:
        """The options as JSON values (lists, not tuples)."""
        return dict(json.loads(self.options_json))

    @property
    def options_dict(self) -> dict[str, Any]:
        """The options as the registries take them (tuples)."""
        return {k: as_tuples(v) for k, v in self.options.items()}

    def label(self) -> str:
        return format_label(self.name, self.options)


#: what an experiment accepts for a problem or an algorithm: a registry name (or
#: ``module:callable``), a ``(name, {options})`` pair, a ``{"name": ..., "options": ...}`` table
#: or a :class:`Component`
ComponentSpec = str | tuple[str, Mapping[str, Any]] | Mapping[str, Any] | Component
