"""The frozen trajectory suites: their data files, the checks that refuse a damaged one, and
the registry entries (docs/suite.md, "The frozen suite").

A suite file holds every instance's full specification (arm, family, tier, index and every
:class:`~problems.planning.settings.PlanningSettings` field as data), the SHA-256 of the
specification's canonical JSON and its measured figures (not hashed). The file's own SHA-256 is
pinned below: a changed generator writes a new version (``trajectory-v2``, its own seed
prefix, file and hash), and an edited v1 file fails loudly instead of passing for v1.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

from ..planning.settings import PlanningSettings
from .geometry import ARMS, FAMILIES, TIERS

#: the suites, each with its file in this package and the file's pinned SHA-256
SUITE_FILES: dict[str, tuple[str, str]] = {
    "trajectory-v1": (
        "trajectory-v1.json",
        "b2b71864300810594d9442b042c8f38fe6c44629e91f2e64a4fd8c73e3ed8516",
    ),
}
#: instances per arm × family × tier
PER_TIER: dict[str, int] = {"trajectory-v1": 2}


def canonical(spec: Mapping[str, Any]) -> bytes:
    """The canonical JSON of a specification: sorted keys, no spaces, ASCII, no NaN."""
    return json.dumps(spec, sort_keys=True, separators=(",", ":"), allow_nan=False).encode()


def spec_sha256(spec: Mapping[str, Any]) -> str:
    return hashlib.sha256(canonical(spec)).hexdigest()


def spec_of(
    suite: str, arm: str, family: str, tier: str, index: int, settings: PlanningSettings
) -> dict[str, Any]:
    """An instance's specification as plain JSON data."""
    data = json.loads(json.dumps(settings.as_dict()))  # tuples → lists, as the file holds them
    return {
        "suite": suite,
        "arm": arm,
        "family": family,
        "tier": tier,
        "index": index,
        "settings": data,
    }


def settings_of(spec: Mapping[str, Any]) -> PlanningSettings:
    """The :class:`PlanningSettings` of a specification (every field given)."""
    from ..planning.settings_io import settings_from_options

    return settings_from_options(dict(spec["settings"]))


@dataclass(frozen=True)
class Instance:
    """One frozen instance: ``id`` is ``"<arm>/<family>/<tier>/<index>"``."""

    suite: str
    id: str
    spec: Mapping[str, Any]
    sha256: str
    figures: Mapping[str, Any]

    @property
    def settings(self) -> PlanningSettings:
        return settings_of(self.spec)


def instance_ids(suite: str) -> list[str]:
    """Every instance id of ``suite`` in the suite's order (arm, family, tier, index)."""
    return [
        f"{arm}/{family}/{tier}/{index}"
        for arm in ARMS
        for family in FAMILIES
        for tier in TIERS
        for index in range(PER_TIER[suite])
    ]


def generate(suite: str, progress: Callable[[str], None] | None = None, **evaluator: Any) -> str:
    """The text of ``suite``'s data file, drawn and measured from scratch."""
    from .instances import draw

    instances = []
    for ident in instance_ids(suite):
        arm, family, tier, index = ident.split("/")
        settings, figures = draw(suite, arm, family, tier, int(index), **evaluator)
        spec = spec_of(suite, arm, family, tier, int(index), settings)
        instances.append(
            {"id": ident, "sha256": spec_sha256(spec), "spec": spec, "figures": figures}
        )
        if progress is not None:
            progress(f"{ident}: {figures['draws']} draw(s), free {figures['free_fraction']:.1%}")
    document = {"suite": suite, "instances": instances}
    return json.dumps(document, indent=1, sort_keys=True, allow_nan=False) + "\n"


def check_suite_name(suite: str) -> None:
    if suite not in SUITE_FILES:
        raise ValueError(
            f"unknown trajectory suite {suite!r}; the frozen suites are {', '.join(SUITE_FILES)}"
        )


def parse(text: bytes, suite: str, expected_sha256: str | None) -> dict[str, Instance]:
    """The instances of a suite file's bytes, after checking the file's SHA-256 (unless
    ``expected_sha256`` is None) and every instance's specification hash."""
    name = SUITE_FILES[suite][0]
    digest = hashlib.sha256(text).hexdigest()
    if expected_sha256 is not None and digest != expected_sha256:
        raise ValueError(
            f"suite file {name} is damaged or edited: its SHA-256 is {digest[:16]}…, the pinned "
            f"{suite} file's is {expected_sha256[:16]}…; reinstall trajbench (a changed suite "
            "is a new version, never an edited v1)"
        )
    try:
        document = json.loads(text)
        rows = document["instances"]
    except (ValueError, KeyError, TypeError):
        raise ValueError(
            f"suite file {name} is not a {suite} suite file; reinstall trajbench"
        ) from None
    out: dict[str, Instance] = {}
    for row in checked_rows(rows, f"suite file {name}", "the file is damaged, reinstall trajbench"):
        out[row["id"]] = Instance(suite, row["id"], row["spec"], row["sha256"], row["figures"])
    if list(out) != instance_ids(suite):
        raise ValueError(
            f"suite file {name} does not hold the instances of {suite}; reinstall trajbench"
        )
    return out


def checked_rows(
    rows: Any, where: str, remedy: str, error: type[ValueError] = ValueError
) -> list[dict[str, Any]]:
    """A suite file's instance rows, after checking each specification against its recorded
    SHA-256; ``error`` names ``where``, the instance and ``remedy`` for one that differs."""
    for row in rows:
        got = spec_sha256(row["spec"])
        if got != row["sha256"]:
            raise error(
                f"{where}: instance {row['id']} has specification SHA-256 {got[:16]}…, not its "
                f"recorded {row['sha256'][:16]}…; {remedy}"
            )
    return list(rows)


def suite_path(suite: str) -> Path:
    """Where ``suite``'s data file is installed."""
    check_suite_name(suite)
    return Path(str(resources.files(__package__).joinpath(SUITE_FILES[suite][0])))


@cache
def load_suite(suite: str = "trajectory-v1") -> dict[str, Instance]:
    """The verified instances of ``suite`` by id (read and checked once per process)."""
    check_suite_name(suite)
    return parse(suite_path(suite).read_bytes(), suite, SUITE_FILES[suite][1])


def parse_id(suite: str, ident: Any) -> tuple[str, str, str, int]:
    """(arm, family, tier, index) of an instance id; anything else raises ``ValueError``
    naming the bad part, the valid values and what to do."""
    if not isinstance(ident, str) or ident.count("/") != 3:
        raise ValueError(
            f"instance={ident!r} is not an instance id of {suite}; give "
            "'<arm>/<family>/<tier>/<index>', e.g. 'paper/sphere/easy/0' (`bench calibrate "
            f"--suite {suite}` lists them)"
        )
    arm, family, tier, index = ident.split("/")
    for what, plural, value, valid in (
        ("arm", "arms", arm, list(ARMS)),
        ("family", "families", family, list(FAMILIES)),
        ("tier", "tiers", tier, list(TIERS)),
    ):
        if value not in valid:
            raise ValueError(
                f"instance={ident!r}: unknown {what} {value!r}; the {plural} of {suite} are "
                f"{', '.join(valid)}"
            )
    n = PER_TIER[suite]
    if not (index.isdigit() and int(index) < n):
        raise ValueError(
            f"instance={ident!r}: index {index!r} is not one of 0..{n - 1} ({suite} has {n} "
            "instances per arm, family and tier)"
        )
    return arm, family, tier, int(index)


def get_instance(suite: str, ident: Any) -> Instance:
    """The verified instance ``ident`` of ``suite``."""
    check_suite_name(suite)
    parse_id(suite, ident)
    return load_suite(suite)[ident]


def build_problem(suite: str, ident: Any, **evaluator: Any) -> Any:
    """The :class:`~problems.planning.problem.TrajectoryProblem` of an instance; its
    ``configuration`` carries ``suite``, ``instance`` and ``instance_sha256`` where the
    problem accepts an ``identity``."""
    import inspect

    from ..planning.problem import TrajectoryProblem

    inst = get_instance(suite, ident)
    identity = {"suite": suite, "instance": inst.id, "instance_sha256": inst.sha256}
    if "identity" in inspect.signature(TrajectoryProblem.__init__).parameters:
        evaluator = {**evaluator, "identity": identity}
    robot = ARMS[inst.spec["arm"]].build()
    return TrajectoryProblem(robot, inst.settings, name=suite, **evaluator)


def register_trajectory_suites(
    register_problem: Callable[..., Any], register_suite: Callable[..., Any]
) -> None:
    """Register every frozen suite: a problem entry named after it (option ``instance`` plus
    the evaluator options) and a suite of the same name whose members are its instances (read
    lazily, so registering needs no file access)."""
    from ..planning.problem import ROBOT_OBJECTIVES, evaluator_options

    for suite in SUITE_FILES:
        n = len(instance_ids(suite))

        def factory(instance: Any = None, _suite: str = suite, **evaluator: Any) -> Any:
            return build_problem(_suite, instance, **evaluator)

        register_problem(
            suite,
            factory,
            description=f"the frozen suite of {n} trajectory-planning instances: "
            f"{', '.join(ARMS)} × {', '.join(FAMILIES)} × {', '.join(TIERS)} (docs/suite.md)",
            options={"instance": None, **evaluator_options()},
            objectives=ROBOT_OBJECTIVES,
            execution_options=tuple(evaluator_options()),
            tags=("robot",),
        )
        register_suite(
            suite,
            _members(suite),
            description=f"{n} frozen trajectory-planning instances (docs/suite.md)",
        )


def _members(suite: str) -> Callable[[], tuple[Any, ...]]:
    def members() -> tuple[Any, ...]:
        from .._suite_registry import SuiteMember

        load_suite(suite)  # a damaged file is refused before anything runs
        members = []
        for ident in instance_ids(suite):
            arm, family, tier, _ = ident.split("/")
            tags = {"arm": arm, "family": family, "tier": tier}
            members.append(SuiteMember(suite, {"instance": ident}, ident, tags=tags))
        return tuple(members)

    return members
