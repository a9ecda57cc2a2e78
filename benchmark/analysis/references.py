"""Fixed reference sets: per problem identity, a reference front stored as data, versioned and
checksummed, so that normalised indicators do not depend on who else is in an experiment
(docs/references.md).

A *collection* is one JSON file (``benchmark/references/<name>.json`` for the package's own,
whose SHA-256 is pinned in :data:`PACKAGE_FILES`; or any file you point to with
``references=`` or :data:`ENV_VAR`). It holds a header (``collection``, ``version``, ``made``:
how it was made, e.g. the reference campaign's algorithms, budgets, seeds and run keys) and
one entry per problem identity:

* ``problem``: the problem's label when the reference was made (for people; never matched);
* ``identity``: the problem's :meth:`~benchmark.store.ComponentConfig.identity` (name,
  resolved settings, a plug-in's version and source hash) and ``identity_key``, its
  :func:`~benchmark.store.config_key` — the only thing a run is matched by, so a reference
  made for another configuration (another numerics version, another ``n_var``) never applies;
* ``kind``: ``"analytic"`` (a sampled analytic front) or ``"union"`` (the non-dominated union
  of a reference campaign's feasible fronts);
* ``points``: ``{"f0": [...], "f1": [...], ...}`` (minimised objectives, raw units), with
  ``n_points``, ``ideal`` and ``nadir`` (their per-objective minimum and maximum), ``hv`` (the
  normalised hypervolume of the points under ``normalisation``), ``normalisation`` (the
  :data:`~benchmark.indicators.NORMALISATION` it was recorded under; absent in the files made
  before it existed, whose ``hv`` is :data:`LEGACY_NORMALISATION`'s, at 1.1) and ``sha256``
  (:func:`points_sha256`).

The recorded ``hv`` is checked, never used: every score is computed under the current
normalisation from the points, ideal and nadir (which every normalisation shares), so a file
made under an earlier one still serves, its bytes and pinned checksum unchanged.

The header's ``entries_sha256`` hashes every entry but its points (which their own
``sha256`` covers), so an edited entry of any file is refused; a package file must also have
its pinned SHA-256. Every refusal is one :class:`ReferenceFileError` line naming the file.
Files are read when first needed and kept for the process.
"""

from __future__ import annotations

import functools
import gzip
import hashlib
import json
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from moocore import is_nondominated

from .. import indicators
from ..store import ComponentConfig, StoreError, config_key

#: the normalisation of an entry that records none: the hypervolume at 1.1 in every
#: normalised objective, 0 for a set with no point inside (the files made before coco-v2)
LEGACY_NORMALISATION = "v1"
#: the hypervolume reference point of :data:`LEGACY_NORMALISATION`
LEGACY_REF_POINT = 1.1

#: the package's collections: name → (file in benchmark/references/, its pinned SHA-256)
PACKAGE_FILES: dict[str, tuple[str, str]] = {
    "analytic-v1": (
        "analytic-v1.json.gz",
        "d142f06127a96dce7cf5cebd5ca8ad43a638ecb34ec29abea495969e3adb18ec",
    ),
    # robot-v1 (three optimisers' union) retired: robot-v2 holds the same identities
    "robot-v2": (
        "robot-v2.json.gz",
        "5d4cd1be6cd71ba526b9a35997d040c54a77152125c17aaf19593f5849c72161",
    ),
    "trajectory-v1-ref": (
        "trajectory-v1-ref.json.gz",
        "d348b5c3767b1c360d1a62d86b0432b5c1f3754fc534c5bf6e9177078b1d8b4e",
    ),
}
#: the registry names of the problems each package collection holds (checked against the
#: files by the tests), so that a report reads only the collections that can match: the
#: 48 instances' file is not decoded for a ZDT report
PACKAGE_PROBLEMS: dict[str, frozenset[str]] = {
    "analytic-v1": frozenset(
        ["c1dtlz1", "c1dtlz3", "c2dtlz2", "c3dtlz4"]
        + [f"dtlz{i}" for i in range(1, 8)]
        + [f"mw{i}" for i in (1, 2, 3, 4, 6, 8, 12)]
        + [f"wfg{i}" for i in range(1, 10)]
        + [f"zdt{i}" for i in (1, 2, 3, 4, 6)]
    ),
    "robot-v2": frozenset(["paper", "paper-tight", "panda", "panda-shelf"]),
    "trajectory-v1-ref": frozenset(["trajectory-v1"]),
}
#: extra collection files, separated by ``os.pathsep``; searched before the package's
ENV_VAR = "TRAJBENCH_REFERENCES"
#: the first bytes of a gzip file: a collection file ``*.json.gz`` is gzip-compressed JSON
GZIP_MAGIC = b"\x1f\x8b"
#: what the ``format`` field of every collection file says
FORMAT = "trajbench-reference-sets"
#: the entry kinds a collection may hold
ENTRY_KINDS = ("analytic", "union")


class ReferenceFileError(StoreError):
    """A reference collection file is damaged, edited or not one (one line: which and why)."""


@dataclass(frozen=True)
class FixedReference:
    """One entry of a collection: ``points`` (n, m) raw minimised objectives, ``ideal`` and
    ``nadir`` (m,), ``hv`` the normalised hypervolume of the points as recorded under
    ``normalisation``, ``sha256`` of the points (:func:`points_sha256`)."""

    collection: str
    version: int
    problem: str
    identity_key: str
    identity: Mapping[str, Any]
    kind: str
    points: np.ndarray
    ideal: np.ndarray
    nadir: np.ndarray
    hv: float
    sha256: str
    normalisation: str = LEGACY_NORMALISATION


@dataclass(frozen=True)
class Collection:
    """A verified collection file: its header and its entries by identity key."""

    name: str
    version: int
    made: Mapping[str, Any]
    path: Path
    file_sha256: str
    entries: Mapping[str, FixedReference]


def identity_key(problem: ComponentConfig) -> str:
    """The key a run's problem is matched by: :func:`config_key` of its identity."""
    return config_key(problem.identity())


def points_sha256(points: np.ndarray) -> str:
    """SHA-256 of an (n, m) point set: its shape as ``"n,m;"`` then the values as
    little-endian float64 in row order (independent of how a file spells the numbers)."""
    p = np.ascontiguousarray(np.asarray(points, dtype="<f8"))
    if p.ndim != 2:
        raise ValueError(f"points must be an (n, m) array, got shape {p.shape}")
    return hashlib.sha256(f"{p.shape[0]},{p.shape[1]};".encode() + p.tobytes()).hexdigest()


def reference_hv(
    points: np.ndarray,
    ideal: np.ndarray,
    nadir: np.ndarray,
    normalisation: str = indicators.NORMALISATION,
) -> float:
    """The normalised hypervolume of a reference set itself under ``normalisation`` (the
    current one, :data:`~benchmark.indicators.NORMALISATION`, or
    :data:`LEGACY_NORMALISATION`); 0 for an empty one."""
    if not len(points):
        return 0.0
    normalised = indicators.normalize(points, ideal, nadir)
    if normalisation == LEGACY_NORMALISATION:
        ref = np.full(normalised.shape[1], LEGACY_REF_POINT)
        return float(indicators.hypervolume(normalised, ref))
    if normalisation != indicators.NORMALISATION:
        raise ValueError(
            f"normalisation={normalisation!r} is not known; it is "
            f"{indicators.NORMALISATION!r} or {LEGACY_NORMALISATION!r}"
        )
    return float(indicators.normalised_hypervolume(normalised))


def nondominated_union(parts: Iterable[np.ndarray]) -> np.ndarray:
    """The non-dominated points of the union of (n_i, m) sets, exact duplicates removed, in
    lexicographic order (as the report's experiment union)."""
    arrays = [np.asarray(p, dtype=float) for p in parts if len(p)]
    if not arrays:
        raise ValueError("no point to make a reference set of: every front is empty")
    allf = np.unique(np.vstack(arrays), axis=0)
    return allf[is_nondominated(allf)]


def make_entry(
    problem: str, identity: Mapping[str, Any], kind: str, points: np.ndarray
) -> dict[str, Any]:
    """The JSON entry of a reference set (see the module docstring) from its (n, m) points."""
    if kind not in ENTRY_KINDS:
        raise ValueError(f"kind={kind!r}; a collection entry is one of {', '.join(ENTRY_KINDS)}")
    p = np.atleast_2d(np.asarray(points, dtype=float))
    if not len(p) or not np.isfinite(p).all():
        raise ValueError(f"{problem}: a reference set needs at least one point, all finite")
    ideal, nadir = p.min(axis=0), p.max(axis=0)
    ident = json.loads(json.dumps(identity, sort_keys=True, default=str))
    return {
        "problem": problem,
        "identity": ident,
        "identity_key": config_key(ident),
        "kind": kind,
        "n_points": len(p),
        "points": {f"f{j}": p[:, j].tolist() for j in range(p.shape[1])},
        "ideal": ideal.tolist(),
        "nadir": nadir.tolist(),
        "hv": reference_hv(p, ideal, nadir),
        "normalisation": indicators.NORMALISATION,
        "sha256": points_sha256(p),
    }


def _entries_sha256(entries: Sequence[Mapping[str, Any]]) -> str:
    heads = [{k: v for k, v in e.items() if k != "points"} for e in entries]
    blob = json.dumps(heads, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(blob.encode()).hexdigest()


def render(
    collection: str, version: int, made: Mapping[str, Any], entries: Sequence[Mapping[str, Any]]
) -> str:
    """The text of a collection file: the header, then one entry per line (in the given
    order; two entries of one identity are refused)."""
    keys = [e["identity_key"] for e in entries]
    twice = sorted({k for k in keys if keys.count(k) > 1})
    if twice:
        raise ValueError(f"collection {collection}: identity key(s) {', '.join(twice)} repeat")
    header = {
        "format": FORMAT,
        "collection": collection,
        "version": int(version),
        "made": made,
        "entries_sha256": _entries_sha256(entries),
    }
    head = ",\n".join(
        f" {json.dumps(k)}: {json.dumps(v, sort_keys=True, allow_nan=False)}"
        for k, v in header.items()
    )
    body = ",\n".join("  " + json.dumps(e, sort_keys=True, allow_nan=False) for e in entries)
    return "{\n" + head + ',\n "entries": [\n' + body + "\n ]\n}\n"


def parse(text: bytes, where: str, expected_sha256: str | None = None) -> Collection:
    """The verified collection of a file's bytes (``where`` names it in errors): its SHA-256
    when ``expected_sha256`` is given, its format, the entries' checksum and every entry's
    points against their ``sha256``. Raises :class:`ReferenceFileError`."""
    digest = hashlib.sha256(text).hexdigest()
    if expected_sha256 is not None and digest != expected_sha256:
        raise ReferenceFileError(
            f"reference file {where} is damaged or edited: its SHA-256 is {digest[:16]}…, the "
            f"pinned one is {expected_sha256[:16]}…; reinstall trajbench (a changed collection "
            "is a new version with its own file, never an edited one)"
        )
    try:
        if text[:2] == GZIP_MAGIC:  # the package's large collections ship compressed
            text = gzip.decompress(text)
        doc = json.loads(text)
        if doc.get("format") != FORMAT:
            raise ValueError
        name, version, rows = str(doc["collection"]), int(doc["version"]), list(doc["entries"])
        made = dict(doc.get("made", {}))
        recorded = str(doc["entries_sha256"])
    except (ValueError, KeyError, TypeError, AttributeError):
        raise ReferenceFileError(
            f"reference file {where} is not a trajbench reference collection (format "
            f"{FORMAT!r}); rebuild it with `bench reference build` or remove it"
        ) from None
    if _entries_sha256(rows) != recorded:
        raise ReferenceFileError(
            f"reference file {where} is damaged or edited: its entries do not match their "
            "recorded checksum (entries_sha256); rebuild it with `bench reference build`"
        )
    entries: dict[str, FixedReference] = {}
    for row in rows:
        entry = _entry(row, name, version, where)
        entries[entry.identity_key] = entry
    return Collection(name, version, made, Path(where), digest, entries)


def _entry(row: Mapping[str, Any], name: str, version: int, where: str) -> FixedReference:
    label = row.get("problem", "?")
    try:
        cols = row["points"]
        points = np.column_stack([np.asarray(cols[f"f{j}"], dtype=float) for j in range(len(cols))])
        entry = FixedReference(
            collection=name,
            version=version,
            problem=str(label),
            identity_key=str(row["identity_key"]),
            identity=dict(row["identity"]),
            kind=str(row["kind"]),
            points=points,
            ideal=np.asarray(row["ideal"], dtype=float),
            nadir=np.asarray(row["nadir"], dtype=float),
            hv=float(row["hv"]),
            sha256=str(row["sha256"]),
            normalisation=str(row.get("normalisation", LEGACY_NORMALISATION)),
        )
    except (ValueError, KeyError, TypeError):
        entry = None
    if entry is None or points_sha256(entry.points) != entry.sha256:
        raise ReferenceFileError(
            f"reference file {where}: the points of {label} do not match their recorded "
            "SHA-256; the file is damaged, rebuild it with `bench reference build`"
        )
    if config_key(entry.identity) != entry.identity_key or entry.kind not in ENTRY_KINDS:
        raise ReferenceFileError(
            f"reference file {where}: the entry of {label} is damaged (identity key or kind); "
            "rebuild it with `bench reference build`"
        )
    return entry


def package_path(name: str) -> Path:
    """Where the package collection ``name`` is installed (``ValueError`` for an unknown one)."""
    if name not in PACKAGE_FILES:
        raise ValueError(
            f"unknown reference collection {name!r}; the package's are {', '.join(PACKAGE_FILES)}"
        )
    folder = resources.files(__package__.rpartition(".")[0]).joinpath("references")
    return Path(str(folder.joinpath(PACKAGE_FILES[name][0])))


@functools.cache
def load_package(name: str) -> Collection:
    """The verified package collection ``name`` (read once per process)."""
    path = package_path(name)
    try:
        text = path.read_bytes()
    except OSError as exc:
        raise ReferenceFileError(
            f"reference file {path.name} cannot be read ({exc.strerror}); reinstall trajbench"
        ) from None
    return parse(text, path.name, PACKAGE_FILES[name][1])


@functools.cache
def _load_file(resolved: str, mtime_ns: int) -> Collection:
    try:
        text = Path(resolved).read_bytes()
    except OSError as exc:
        raise ReferenceFileError(
            f"reference file {resolved!r} cannot be read ({exc.strerror}); fix the path in "
            f"references= or ${ENV_VAR}"
        ) from None
    return parse(text, resolved)


def load_file(path: Path | str) -> Collection:
    """The verified collection of an extra file (read once per process and version of it)."""
    p = Path(path).resolve()
    try:
        mtime = p.stat().st_mtime_ns
    except OSError:
        mtime = -1
    return _load_file(str(p), mtime)


def extra_files(references: Sequence[Path | str] = ()) -> list[Path]:
    """The extra collection files: ``references`` then those of :data:`ENV_VAR`."""
    from_env = [s for s in os.environ.get(ENV_VAR, "").split(os.pathsep) if s.strip()]
    return [Path(p) for p in [*references, *from_env]]


def collections(references: Sequence[Path | str] = ()) -> list[Collection]:
    """Every collection searched, in order: the extra files (:func:`extra_files`), then the
    package's (:data:`PACKAGE_FILES` order)."""
    return [load_file(p) for p in extra_files(references)] + [
        load_package(n) for n in PACKAGE_FILES
    ]


def find(problem: ComponentConfig, references: Sequence[Path | str] = ()) -> FixedReference | None:
    """The first fixed reference of ``problem``'s identity in :func:`collections`, or None."""
    key = identity_key(problem)
    for path in extra_files(references):
        coll = load_file(path)
        if key in coll.entries:
            return coll.entries[key]
    for name in PACKAGE_FILES:
        if problem.name in PACKAGE_PROBLEMS.get(name, frozenset([problem.name])):
            coll = load_package(name)
            if key in coll.entries:
                return coll.entries[key]
    return None


def check_collection(coll: Collection) -> list[str]:
    """What is wrong with a loaded collection beyond its checksums (empty when nothing): per
    entry, ideal and nadir must be the points' minimum and maximum, ``hv`` their normalised
    hypervolume under the entry's normalisation, and a union entry's points mutually
    non-dominated."""
    problems = []
    for e in coll.entries.values():
        where = f"{coll.name}: {e.problem}"
        if not (
            np.array_equal(e.ideal, e.points.min(axis=0))
            and np.array_equal(e.nadir, e.points.max(axis=0))
        ):
            problems.append(f"{where}: ideal/nadir are not the points' minimum/maximum")
        try:
            hv = reference_hv(e.points, e.ideal, e.nadir, e.normalisation)
        except ValueError as exc:
            problems.append(f"{where}: {exc}")
            continue
        if not np.isclose(hv, e.hv, rtol=1e-12, atol=0.0):
            problems.append(f"{where}: hv {e.hv!r} recorded, {hv!r} computed")
        if e.kind == "union" and not is_nondominated(e.points).all():
            problems.append(f"{where}: a union entry holds dominated points")
    return problems
