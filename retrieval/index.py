"""A retrieval index: the descriptors of a collection of meshes, in one SQLite file.

`build_index(source, path, kinds)` describes every mesh of a folder or of a ``labels.csv`` with
every descriptor kind asked for and stores the results in the SQLite database `path`;
`Index(path)` reads it back. SQLite (Python's `sqlite3`) is the store because an index is then
one ordinary file that any machine opens without a server, with transactions that survive a
killed process.

What the file holds
-------------------
``meta``
    The schema version (also in SQLite's ``user_version``), the nodalgraph version of the last
    run, and the source folder the model paths are relative to. SQLite's ``application_id`` is
    set to `APPLICATION_ID`, so that another application's database is told apart at once.
``models``
    One row a model: its path (relative to the source folder, POSIX), the SHA-256 of the file's
    bytes, its vertex and face counts (once loaded), its class label and its other CSV columns
    as a JSON object.
``parameter_sets``
    One row per descriptor kind and parameter set: the parameters as asked (the key, canonical
    JSON) and as the descriptors record them (`nodalgraph.Descriptor.parameters`, defaults
    included), and whether the last run asked for it.
``descriptors``
    One row per file content (SHA-256) and parameter set: a JSON header (the descriptor's kind,
    parameters, version, its arrays' names and shapes, its members) and the arrays themselves as
    one little-endian float64 blob. Two files with equal bytes share their descriptors.
``failures``
    One row per file content and parameter set that could not be described: the error's type
    and message.

Nothing is ever pickled: an index from elsewhere is safe to open. The schema of a file is
compared with this module's before anything is read (a table too many, a trigger, a view is
refused), SQLite's ``trusted_schema`` is off, and every value read is checked before use: a
corrupt or foreign file raises one `RetrievalError` naming it.

Incremental, resumable, concurrent
----------------------------------
A run first hashes every file and registers the models in one transaction, then describes each
file content that lacks a descriptor (or a recorded failure) for an asked parameter set, and
commits each one in its own transaction (WAL journal, ``synchronous=FULL``). A file whose bytes
did not change is not described again (unless its descriptors were made by another nodalgraph
version); a new parameter set is computed for every model; an interrupted run (Ctrl-C, ``kill
-9``) keeps every model it committed and the next run resumes with the others. Two processes
building one index wait for each other's transactions (the busy timeout) and skip what the
other has committed; if the wait is too long they stop with a `RetrievalError`, never with a
half-written row. Worker processes (``jobs > 1``) only describe; they exit when the process that
started them is killed.

On a Dask cluster
-----------------
Given a scheduler (``build_index(..., scheduler="tcp://HOST:8786")``), the cluster's workers
describe the files instead of local processes: each task is the function a local worker runs,
sent with the file's bytes (the workers need nodalgraph, not the files), and this process still
registers, skips and writes exactly as above, so the file is the same to the bit. ``dask
scheduler`` starts a scheduler, ``dask worker tcp://HOST:8786 --nthreads 1 --nworkers N`` its
workers (one thread each: describing a mesh is one core's work).
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
import multiprocessing
import os
import sqlite3
import sys
import tempfile
import threading
import time
from collections.abc import Iterable, Mapping
from concurrent.futures import FIRST_COMPLETED, CancelledError, ProcessPoolExecutor, wait
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

import numpy as np
from tqdm import tqdm

import nodalgraph as ng
from nodalgraph.descriptors import FUSION_KINDS, MESH_DEFAULTS

from .errors import RetrievalError
from .parameters import plain_value

__all__ = [
    "APPLICATION_ID",
    "MESH_SUFFIXES",
    "SCHEMA_VERSION",
    "Failure",
    "Index",
    "IndexInfo",
    "IndexSummary",
    "Model",
    "ParameterSet",
    "build_index",
    "mesh_files",
]

#: The version of the database layout below; an index of another version is refused.
SCHEMA_VERSION = 1

#: SQLite's ``application_id`` of a nodalgraph index ("NGIX" in ASCII).
APPLICATION_ID = 0x4E474958

#: The mesh suffixes a folder is searched for, each also gzip-compressed (``.off.gz``).
MESH_SUFFIXES = (".off", ".obj", ".ply", ".stl")

#: Seconds a writer waits for another process's transaction before giving up.
BUSY_TIMEOUT = 60.0

#: The most worker processes `build_index` starts: far beyond the cores of one machine (more
#: work than that is for a cluster, ``scheduler=``); a larger number is a mistake, refused before
#: the operating system refuses the processes.
MAX_JOBS = 1024

_SCHEMA = (
    "CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)",
    """CREATE TABLE models (
    id INTEGER PRIMARY KEY,
    path TEXT NOT NULL UNIQUE,
    sha256 TEXT NOT NULL,
    n_vertices INTEGER,
    n_faces INTEGER,
    label TEXT,
    metadata TEXT NOT NULL
)""",
    "CREATE INDEX models_sha256 ON models (sha256)",
    """CREATE TABLE parameter_sets (
    id INTEGER PRIMARY KEY,
    kind TEXT NOT NULL,
    request TEXT NOT NULL,
    parameters TEXT,
    active INTEGER NOT NULL,
    UNIQUE (kind, request)
)""",
    """CREATE TABLE descriptors (
    sha256 TEXT NOT NULL,
    set_id INTEGER NOT NULL REFERENCES parameter_sets (id),
    version TEXT NOT NULL,
    header TEXT NOT NULL,
    data BLOB NOT NULL,
    PRIMARY KEY (sha256, set_id)
)""",
    """CREATE TABLE failures (
    sha256 TEXT NOT NULL,
    set_id INTEGER NOT NULL REFERENCES parameter_sets (id),
    version TEXT NOT NULL,
    error TEXT NOT NULL,
    message TEXT NOT NULL,
    PRIMARY KEY (sha256, set_id)
)""",
)


# ----------------------------------------------------------------------------------------------
# Values


@dataclass(frozen=True)
class Model:
    """One model of an index.

    Attributes
    ----------
    id : int
        Its id in the index (stable across runs; new files get new ids).
    path : str
        The file, relative to the index's source folder (POSIX separators).
    file : Path
        The file on this machine: the source folder joined with `path`.
    sha256 : str
        The SHA-256 of the file's bytes when it was indexed.
    n_vertices, n_faces : int or None
        The counts of the loaded mesh; None until it was loaded, or when it could not be.
    label : str or None
        The class (``class_name`` of the CSV); None for a folder.
    metadata : Mapping
        The CSV's other columns, as strings; read-only.
    """

    id: int
    path: str
    file: Path
    sha256: str
    n_vertices: int | None
    n_faces: int | None
    label: str | None
    metadata: Mapping = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "metadata", MappingProxyType(dict(self.metadata)))


@dataclass(frozen=True)
class Failure:
    """A model that could not be described with one parameter set.

    Attributes
    ----------
    model_id : int or None
        The model (None in a build summary, which reports files).
    path : str
        Its file, relative to the source folder.
    kind : str
        The descriptor kind.
    parameters : Mapping
        The parameters as asked.
    error : str
        The exception's type (``MeshError``, ``DescriptorError``, ...).
    message : str
        Its message.
    """

    model_id: int | None
    path: str
    kind: str
    parameters: Mapping
    error: str
    message: str

    def __post_init__(self) -> None:
        object.__setattr__(self, "parameters", MappingProxyType(dict(self.parameters)))


@dataclass(frozen=True)
class ParameterSet:
    """A descriptor kind with one set of parameters, as an index holds it.

    Attributes
    ----------
    kind : str
    requested : Mapping
        The parameters as asked (with ``operator`` and ``max_vertices`` filled in): the set's
        key.
    parameters : Mapping or None
        The parameters the descriptors record (every default included), or None while none
        has been computed.
    active : bool
        Whether the last `build_index` run asked for it.
    n_descriptors, n_failures : int
        How many models have a descriptor of this set, and how many failed.
    """

    kind: str
    requested: Mapping
    parameters: Mapping | None
    active: bool
    n_descriptors: int
    n_failures: int

    def __post_init__(self) -> None:
        object.__setattr__(self, "requested", MappingProxyType(dict(self.requested)))
        if self.parameters is not None:
            object.__setattr__(self, "parameters", MappingProxyType(dict(self.parameters)))


@dataclass(frozen=True)
class IndexInfo:
    """What an index holds (`Index.info`).

    Attributes
    ----------
    path : Path
        The database file.
    schema_version : int
    library_version : str
        The nodalgraph version of the last run that wrote it.
    root : Path
        The folder the model paths are relative to.
    n_models : int
    classes : Mapping of str to int
        The number of models of each label (unlabelled models are not counted).
    parameter_sets : tuple of ParameterSet
    n_failures : int
        Failed (model, parameter set) pairs.
    """

    path: Path
    schema_version: int
    library_version: str
    root: Path
    n_models: int
    classes: Mapping
    parameter_sets: tuple
    n_failures: int

    def __post_init__(self) -> None:
        object.__setattr__(self, "classes", MappingProxyType(dict(self.classes)))

    def format(self) -> str:
        """A few lines for a terminal."""
        lines = [
            f"index {self.path} (schema {self.schema_version}, nodalgraph {self.library_version})",
            f"  {self.n_models} models under {self.root}, {len(self.classes)} classes, "
            f"{self.n_failures} failures",
        ]
        for item in self.parameter_sets:
            shown = dict(item.parameters if item.parameters is not None else item.requested)
            lines.append(
                f"  {'*' if item.active else ' '} {item.kind}: {item.n_descriptors} descriptors, "
                f"{item.n_failures} failures, {json.dumps(shown, sort_keys=True)}"
            )
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """Every attribute as plain JSON values (paths as strings, a dict per parameter set)."""
        return {
            "path": str(self.path),
            "schema_version": self.schema_version,
            "library_version": self.library_version,
            "root": str(self.root),
            "n_models": self.n_models,
            "classes": dict(self.classes),
            "n_failures": self.n_failures,
            "parameter_sets": [
                {
                    "kind": item.kind,
                    "requested": dict(item.requested),
                    "parameters": None if item.parameters is None else dict(item.parameters),
                    "active": item.active,
                    "n_descriptors": item.n_descriptors,
                    "n_failures": item.n_failures,
                }
                for item in self.parameter_sets
            ],
        }


@dataclass(frozen=True)
class IndexSummary:
    """What one `build_index` run did.

    Attributes
    ----------
    path : Path
        The database file.
    models : int
        Models of the source.
    computed : int
        Models described in this run without a failure.
    failed : int
        Models with at least one failure recorded in this run.
    skipped : int
        Models with nothing left to do (their file's descriptors, or failures, already stored;
        also those another process committed meanwhile). ``computed + failed + skipped ==
        models``.
    removed : int
        Models dropped because their file is no longer in the source.
    seconds : float
        Wall time of the run.
    failures : tuple of Failure
        The failures recorded in this run.
    """

    path: Path
    models: int
    computed: int
    failed: int
    skipped: int
    removed: int
    seconds: float
    failures: tuple = ()

    def __str__(self) -> str:
        return (
            f"{self.path}: {self.models} models, {self.computed} computed, {self.skipped} "
            f"skipped, {self.failed} failed, {self.removed} removed in {self.seconds:.1f} s"
        )


# ----------------------------------------------------------------------------------------------
# Sources


@dataclass(frozen=True)
class _Entry:
    path: str  # relative to the root, POSIX
    file: Path
    label: str | None
    metadata: dict


def mesh_files(folder: str | os.PathLike) -> tuple[Path, ...]:
    """The mesh files under `folder`, recursively, sorted by their relative path.

    A file is a mesh when its name ends with one of `MESH_SUFFIXES`, in any case, optionally
    followed by ``.gz``.

    Raises
    ------
    RetrievalError
        If `folder` is not a folder.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise RetrievalError(f"source: {str(folder)!r} is not a folder")
    found = []
    for file in folder.rglob("*"):
        name = file.name.lower()
        name = name[:-3] if name.endswith(".gz") else name
        if name.endswith(MESH_SUFFIXES) and file.is_file():
            found.append(file)
    return tuple(sorted(found, key=lambda f: f.relative_to(folder).as_posix()))


def _read_source(source) -> tuple[Path, list[_Entry]]:
    try:
        source = Path(os.fspath(source))
    except TypeError:
        raise RetrievalError(
            f"source: expected a folder or a CSV file path, got {type(source).__name__}"
        ) from None
    if source.is_dir():
        root = source.resolve()
        entries = [
            _Entry(file.relative_to(root).as_posix(), file, None, {}) for file in mesh_files(root)
        ]
        return root, entries
    if source.is_file() and source.suffix.lower() == ".csv":
        return source.resolve().parent, _read_csv(source)
    raise RetrievalError(
        f"source: {str(source)!r} is neither a folder nor a .csv file (columns file, "
        "class_name); give the folder of the meshes or their labels.csv"
    )


def _read_csv(source: Path) -> list[_Entry]:
    root = source.resolve().parent
    try:
        with source.open(newline="", encoding="utf-8-sig") as handle:
            rows = list(csv.DictReader(handle))
            columns = list(rows[0]) if rows else []
    except (OSError, UnicodeDecodeError, csv.Error) as error:
        raise RetrievalError(f"source: cannot read {str(source)!r} as CSV ({error})") from None
    missing = [name for name in ("file", "class_name") if name not in columns]
    if not rows or missing:
        raise RetrievalError(
            f"source: {str(source)!r} needs a header with columns file and class_name and at "
            f"least one row; missing {', '.join(missing) or 'rows'}"
        )
    entries, seen, absent = [], {}, []
    for number, row in enumerate(rows, start=2):
        if None in row or any(value is None for value in row.values()):
            raise RetrievalError(
                f"source: {str(source)!r} line {number} has another number of fields than "
                "its header"
            )
        name = row["file"].strip()
        if not name:
            raise RetrievalError(f"source: {str(source)!r} line {number} has an empty file")
        file = root / name
        path = Path(name).as_posix() if not Path(name).is_absolute() else file.as_posix()
        if path in seen:
            raise RetrievalError(
                f"source: {str(source)!r} lists {path!r} twice (lines {seen[path]} and {number})"
            )
        seen[path] = number
        if not file.is_file():
            absent.append(f"{path!r} (line {number})")
        label = row["class_name"].strip() or None
        metadata = {k: v for k, v in row.items() if k not in ("file", "class_name")}
        entries.append(_Entry(path, file, label, metadata))
    if absent:
        raise RetrievalError(
            f"source: {len(absent)} file(s) of {str(source)!r} do not exist: "
            f"{', '.join(absent[:5])}{', ...' if len(absent) > 5 else ''}"
        )
    return entries


def _sha256(file: Path) -> str:
    digest = hashlib.sha256()
    try:
        with file.open("rb") as handle:
            for chunk in iter(lambda: handle.read(1 << 20), b""):
                digest.update(chunk)
    except OSError as error:
        raise RetrievalError(
            f"source: cannot read {str(file)!r} ({error.strerror or error}); check its permissions"
        ) from None
    return digest.hexdigest()


# ----------------------------------------------------------------------------------------------
# Parameter sets


def _canonical(value) -> str:
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False)


def _requests(kinds, max_vertices) -> list[tuple[str, dict]]:
    """The asked (kind, parameters) pairs, with the mesh stage's parameters filled in."""
    if isinstance(kinds, str):
        kinds = (kinds,)
    if isinstance(kinds, Mapping):
        pairs = list(kinds.items())
    elif isinstance(kinds, Iterable):
        pairs = [(kind, {}) for kind in kinds]
    else:
        raise RetrievalError(
            f"kinds: expected a kind name, a sequence of them or a mapping kind -> parameters, "
            f"got {type(kinds).__name__}"
        )
    if not pairs:
        raise RetrievalError("kinds: give at least one descriptor kind")
    requests = []
    for kind, parameters in pairs:
        if kind not in ng.DESCRIPTOR_KINDS:
            raise RetrievalError(
                f"kinds: unknown descriptor kind {kind!r}; one of {', '.join(ng.DESCRIPTOR_KINDS)}"
            )
        if parameters is None:
            parameters = {}
        if not isinstance(parameters, Mapping):
            raise RetrievalError(
                f"kinds: the parameters of {kind!r} must be a mapping, got "
                f"{type(parameters).__name__}"
            )
        asked = {**MESH_DEFAULTS, "max_vertices": max_vertices, **dict(parameters)}
        try:
            asked = plain_value(asked)
            _canonical(asked)
        except (TypeError, ValueError):
            raise RetrievalError(
                f"kinds: the parameters of {kind!r} must be numbers, strings and sequences "
                f"of them, got {parameters!r}"
            ) from None
        _check_parameters(kind, asked)
        if (kind, _canonical(asked)) in {(k, _canonical(p)) for k, p in requests}:
            raise RetrievalError(f"kinds: {kind!r} is asked twice with the same parameters")
        requests.append((kind, asked))
    return requests


def _check_parameters(kind: str, asked: dict) -> None:
    """Refuse parameters `nodalgraph.describe` refuses, before any file is touched.

    `describe` checks its kind's parameters and the mesh stage's (operator, max_vertices)
    before it computes anything, and raises `DescriptorError` for them alone; the other errors
    are of the stages after. Describing the 12-vertex icosahedron therefore validates the
    parameters in a millisecond (its errors for being too small are ignored) — with the very
    rules that will apply, where descriptors.py offers no separate validator.
    """
    try:
        ng.describe(_PROBE, kind, **_arguments(asked))
    except ng.DescriptorError as error:
        raise RetrievalError(f"kinds: the parameters of {kind!r} are refused: {error}") from None
    except Exception:  # the probe is too small for these parameters: they are valid
        return


_PROBE = ng.icosphere(0)


# ----------------------------------------------------------------------------------------------
# Describing one file (in the parent with jobs=1, in a worker process otherwise)


def _describe_requests(mesh, requests, wanted=None) -> dict:
    """Every asked descriptor of `mesh` (or of the set ids `wanted`): {set_id: Descriptor or
    exception}.

    Kinds asked with their default parameters and the same mesh stage share one spectrum:
    they are taken from the members of one ``fusion`` (an asked fusion that has them all as
    members, or one made of them). Every other request, and each of those kinds when that
    fusion fails (a mesh too small for one member), is one `nodalgraph.describe` call. The
    groups are those of all `requests` whichever are `wanted`, so that a wanted kind comes from
    the very spectrum it comes from when all are described.
    """
    results = {}
    groups: dict[str, list] = {}
    for request in requests:
        stage = {name: request[2][name] for name in MESH_DEFAULTS}
        groups.setdefault(_canonical(stage), []).append(request)
    for group in groups.values():
        plain = {
            set_id: kind
            for set_id, kind, parameters in group
            if kind != "fusion" and set(parameters) == set(MESH_DEFAULTS)
        }
        carrier = _carrier(group, plain)
        if carrier is not None and (
            wanted is None or carrier[0] in wanted or not wanted.isdisjoint(plain)
        ):
            set_id, kind, parameters = carrier
            made = _describe_one(mesh, kind, parameters)
            if set_id is not None:
                results[set_id] = made
            if not isinstance(made, BaseException):
                members = {member.kind: member for member in made.members}
                results.update({plain_id: members[name] for plain_id, name in plain.items()})
        for set_id, kind, parameters in group:
            if set_id not in results and (wanted is None or set_id in wanted):
                results[set_id] = _describe_one(mesh, kind, parameters)
    return results


def _carrier(group, plain):
    """The fusion request whose members give the `plain` kinds, or None."""
    if not plain:
        return None
    for set_id, kind, parameters in group:
        if kind == "fusion" and set(plain.values()) <= set(parameters.get("kinds", FUSION_KINDS)):
            return set_id, kind, parameters
    if len(plain) < 2:
        return None
    stage = {name: group[0][2][name] for name in MESH_DEFAULTS}
    return None, "fusion", {**stage, "kinds": list(plain.values())}


def _arguments(parameters: dict) -> dict:
    """`describe`'s keyword arguments from stored (JSON) parameters: lists back to tuples."""
    return {
        name: tuple(value) if isinstance(value, list) else value
        for name, value in parameters.items()
    }


def _describe_one(mesh, kind, parameters):
    try:
        return ng.describe(mesh, kind, **_arguments(parameters))
    except Exception as error:  # a failure of one model is recorded, the run goes on
        return error


def _describe_file(file: str, sha256: str, requests, data: bytes | None = None) -> dict:
    """Load `file` and describe it: the task of a worker process or a Dask worker. Returns plain
    data (picklable).

    A Dask worker may not see the file: it is given the file's bytes, `data`, checks them
    against `sha256` and reads a private copy under the same name (the suffix gives the format);
    messages name `file`, so that a failure is recorded as a local run records it.
    """
    outcome = {
        "sha256": sha256,
        "version": ng.__version__,
        "n_vertices": None,
        "n_faces": None,
        "results": {},
    }
    with _readable(file, data) as readable:

        def failure(error):
            return ("failure", type(error).__name__, str(error).replace(readable, file))

        try:
            if _sha256(Path(readable)) != sha256:
                raise RetrievalError(f"{file}: the file changed during the run; run it again")
            mesh = ng.load_mesh(readable)
        except Exception as error:  # a broken file is recorded, the run goes on
            outcome["results"] = {set_id: failure(error) for set_id, _, _ in requests}
            return outcome
        outcome["n_vertices"], outcome["n_faces"] = int(mesh.n_vertices), int(mesh.n_faces)
        for set_id, made in _describe_requests(mesh, requests).items():
            if isinstance(made, BaseException):
                outcome["results"][set_id] = failure(made)
            else:
                outcome["results"][set_id] = ("descriptor", *_encode(made))
    return outcome


@contextmanager
def _readable(file: str, data: bytes | None):
    """The path to read `file` from: itself, or a private copy of its bytes `data`."""
    if data is None:
        yield file
        return
    with tempfile.TemporaryDirectory(prefix="nodalgraph-index-") as folder:
        copy = Path(folder) / Path(file).name
        copy.write_bytes(data)
        yield str(copy)


# ----------------------------------------------------------------------------------------------
# Descriptors as a JSON header and a float64 blob


def _encode(descriptor: ng.Descriptor) -> tuple[str, bytes, str]:
    chunks = []

    def header(item):
        arrays = {}
        for name, array in item.arrays.items():
            arrays[name] = list(array.shape)
            chunks.append(np.ascontiguousarray(array, dtype="<f8").tobytes())
        return {
            "kind": item.kind,
            "parameters": plain_value(dict(item.parameters)),
            "version": item.version,
            "arrays": arrays,
            "members": [header(member) for member in item.members],
        }

    made = header(descriptor)
    return json.dumps(made, sort_keys=True, allow_nan=False), b"".join(chunks), descriptor.version


def _decode(header: str, data: bytes, where: str) -> ng.Descriptor:
    try:
        tree = json.loads(header)
    except (TypeError, ValueError):
        raise RetrievalError(f"{where}: the descriptor header is not JSON") from None
    if not isinstance(data, bytes):
        raise RetrievalError(f"{where}: the descriptor data is not a blob")
    if len(data) % 8:
        raise RetrievalError(
            f"{where}: the descriptor data has {len(data)} bytes, not a whole number of float64"
        )
    values = np.frombuffer(data, dtype="<f8")
    offset = 0

    def rebuild(node, depth):
        nonlocal offset
        if (
            depth > 2
            or not isinstance(node, dict)
            or not isinstance(node.get("arrays"), dict)
            or not isinstance(node.get("members", []), list)
        ):
            raise RetrievalError(f"{where}: the descriptor header is malformed")
        arrays = {}
        for name, shape in node["arrays"].items():
            if not isinstance(shape, list) or not all(
                isinstance(n, int) and not isinstance(n, bool) and 0 <= n < 2**31 for n in shape
            ):
                raise RetrievalError(f"{where}: array {name!r} has a malformed shape {shape!r}")
            size = math.prod(shape)
            if offset + size > values.size:
                raise RetrievalError(
                    f"{where}: the descriptor data is truncated ({values.size} float64 for "
                    f"arrays needing more); rebuild the index"
                )
            arrays[name] = values[offset : offset + size].reshape(shape)
            offset += size
        members = [rebuild(member, depth + 1) for member in node.get("members", [])]
        return {**node, "arrays": arrays, "members": members}

    tree = rebuild(tree, 0)
    if offset != values.size:
        raise RetrievalError(
            f"{where}: the descriptor data holds {values.size} float64 where its arrays need "
            f"{offset}; rebuild the index"
        )
    try:
        return ng.Descriptor.from_dict(tree)
    except (ng.DescriptorError, TypeError, ValueError, AttributeError) as error:
        raise RetrievalError(f"{where}: the stored descriptor is invalid ({error})") from None


# ----------------------------------------------------------------------------------------------
# The database file


def _expected_schema() -> set:
    memory = sqlite3.connect(":memory:")
    try:
        for statement in _SCHEMA:
            memory.execute(statement)
        return set(memory.execute("SELECT type, name, tbl_name, sql FROM sqlite_master"))
    finally:
        memory.close()


_EXPECTED_SCHEMA = _expected_schema()


def _check_timeout(timeout) -> float:
    if (
        isinstance(timeout, bool)
        or not isinstance(timeout, int | float)
        or not math.isfinite(timeout)
        or timeout < 0
    ):
        raise RetrievalError(f"timeout: expected a finite number of seconds >= 0, got {timeout!r}")
    return float(timeout)


def _file_name(path) -> Path:
    try:
        return Path(os.fspath(path))
    except TypeError:
        raise RetrievalError(
            f"path: expected a str or os.PathLike naming the index file, got {type(path).__name__}"
        ) from None


class _Store:
    """One connection to an index file, checked to be a nodalgraph index of this schema."""

    def __init__(self, path: Path, *, create: bool, timeout: float = BUSY_TIMEOUT):
        self.path = path
        self.name = str(path)
        if path.exists() and not path.is_file():
            raise RetrievalError(f"index: {self.name!r} is not a file")
        if not create and not path.is_file():
            raise RetrievalError(
                f"index: {self.name!r} does not exist; build one with retrieval.build_index"
            )
        try:
            self.connection = sqlite3.connect(self.name, timeout=timeout, isolation_level=None)
        except sqlite3.Error as error:
            raise RetrievalError(f"index: cannot open {self.name!r} ({error})") from None
        try:
            with self.guard():
                self.connection.execute("PRAGMA trusted_schema = OFF")
                self.connection.execute("PRAGMA foreign_keys = ON")
                if not self._check(create):
                    self._create()
                if create:
                    self.connection.execute("PRAGMA journal_mode = WAL")
                    self.connection.execute("PRAGMA synchronous = FULL")
        except BaseException:
            self.connection.close()
            raise

    @contextmanager
    def guard(self, doing: str = "read"):
        """Turn every SQLite error into one RetrievalError naming the file."""
        try:
            yield
        except sqlite3.OperationalError as error:
            if "locked" in str(error) or "busy" in str(error):
                raise RetrievalError(
                    f"index: {self.name!r} is locked by another process (waited for it); run "
                    "again when it is done"
                ) from None
            raise RetrievalError(f"index: cannot {doing} {self.name!r} ({error})") from None
        except sqlite3.Error as error:
            raise RetrievalError(
                f"index: cannot {doing} {self.name!r} ({error}); it is not a nodalgraph index, "
                "or it is corrupt: rebuild it"
            ) from None

    @contextmanager
    def transaction(self):
        """A write transaction, the write lock taken at once (no upgrade from a reader, which
        in WAL mode can fail instead of waiting)."""
        with self.guard("write"):
            self.connection.execute("BEGIN IMMEDIATE")
            try:
                yield self.connection
            except BaseException:
                self.connection.execute("ROLLBACK")
                raise
            self.connection.execute("COMMIT")

    def _check(self, create: bool) -> bool:
        """True when the file is an index of this schema, False when it is empty (and may be
        created); a RetrievalError otherwise."""
        connection = self.connection
        application = connection.execute("PRAGMA application_id").fetchone()[0]
        version = connection.execute("PRAGMA user_version").fetchone()[0]
        objects = set(connection.execute("SELECT type, name, tbl_name, sql FROM sqlite_master"))
        if application == 0 and version == 0 and not objects:
            if create:
                return False
            raise RetrievalError(f"index: {self.name!r} is an empty database, not an index")
        if application != APPLICATION_ID:
            raise RetrievalError(
                f"index: {self.name!r} is another application's SQLite database (application id "
                f"{application:#x}), not a nodalgraph index; choose another file"
            )
        if version != SCHEMA_VERSION:
            raise RetrievalError(
                f"index: {self.name!r} has schema version {version}; this nodalgraph reads "
                f"version {SCHEMA_VERSION}: rebuild the index into a new file"
            )
        if objects != _EXPECTED_SCHEMA:
            odd = sorted(f"{kind} {name}" for kind, name, _, _ in objects ^ _EXPECTED_SCHEMA)
            raise RetrievalError(
                f"index: {self.name!r} does not have the tables of a nodalgraph index "
                f"(unexpected or altered: {', '.join(odd[:5])}); refusing to read it"
            )
        meta = dict(connection.execute("SELECT key, value FROM meta"))
        if meta.get("schema_version") != str(SCHEMA_VERSION) or "source" not in meta:
            raise RetrievalError(f"index: {self.name!r} has a malformed meta table")
        return True

    def _create(self) -> None:
        with self.transaction() as connection:
            # Another process may have created it while we waited for the lock.
            if self._check(create=True):
                return
            for statement in _SCHEMA:
                connection.execute(statement)
            connection.execute(f"PRAGMA application_id = {APPLICATION_ID:d}")
            connection.execute(f"PRAGMA user_version = {SCHEMA_VERSION:d}")
            connection.executemany(
                "INSERT INTO meta (key, value) VALUES (?, ?)",
                [
                    ("schema_version", str(SCHEMA_VERSION)),
                    ("library_version", ng.__version__),
                    ("source", ""),
                ],
            )

    def meta(self) -> dict:
        with self.guard():
            return dict(self.connection.execute("SELECT key, value FROM meta"))

    def close(self) -> None:
        self.connection.close()


def _json_object(text, where: str) -> dict:
    try:
        value = json.loads(text)
    except (TypeError, ValueError):
        value = None
    if not isinstance(value, dict):
        raise RetrievalError(f"{where}: a stored JSON object is malformed")
    return value


# ----------------------------------------------------------------------------------------------
# Building


def build_index(
    source,
    path,
    kinds=("fusion",),
    *,
    jobs: int = 1,
    max_vertices: int | None = MESH_DEFAULTS["max_vertices"],
    prune: bool = True,
    retry_failures: bool = False,
    progress: bool | None = None,
    timeout: float = BUSY_TIMEOUT,
    scheduler=None,
) -> IndexSummary:
    """Describe every mesh of `source` and store the descriptors in the index file `path`.

    The file is created when missing, and brought up to date otherwise: models whose file bytes
    are unchanged keep their descriptors, a new parameter set is computed for every model, an
    interrupted run is resumed. Each file content is committed in its own transaction.

    Parameters
    ----------
    source : str or os.PathLike
        A folder (searched recursively for `MESH_SUFFIXES`, also ``.gz``; no labels), or a CSV
        file with columns ``file`` (relative to the CSV) and ``class_name`` (the label); its
        other columns are kept as each model's metadata. The ``labels.csv`` that
        ``datasets_scripts/`` and `nodalgraph.write_collection` write is such a file.
    path : str or os.PathLike
        The index file (SQLite). Refused when it is another application's database.
    kinds : str, sequence of str, or mapping of str to mapping
        The descriptor kinds (`nodalgraph.DESCRIPTOR_KINDS`), each with its defaults, or a
        mapping from kind to its `nodalgraph.describe` parameters, e.g. ``{"shape_dna":
        {"n_eigenvalues": 10}, "nodal_graph": {"k": 20, "bands": 4}}``. Kinds asked with their
        defaults share one spectrum (as the members of one fusion).
    jobs : int
        Worker processes describing meshes (1: in this process; at most `MAX_JOBS`). Only
        this process writes the file. The workers are spawned (`multiprocessing`'s "spawn"
        start method, the same on every platform), so a script calling this with ``jobs > 1``
        needs the usual ``if __name__ == "__main__":`` guard. With a `scheduler` the cluster's
        workers describe, and `jobs` must stay 1 (start more Dask workers for more
        parallelism).
    max_vertices : int or None
        Simplify meshes above this many vertices before describing them (`nodalgraph.describe`),
        for every kind that does not set its own; `describe`'s default by default, None never.
    prune : bool
        Drop models whose file is no longer in `source` (default), so that the index is the
        collection.
    retry_failures : bool
        Describe again the files that failed in an earlier run (by default a failure is kept,
        as the file and the parameters did not change).
    progress : bool or None
        Show a tqdm progress bar with an ETA on standard error; None (default): when standard
        error is a terminal.
    timeout : float
        Seconds to wait for another process writing the same index before giving up.
    scheduler : str, distributed.Client or None
        Describe the meshes on a Dask cluster (`dask.distributed`, the ``cluster`` extra:
        ``pip install "nodalgraph[cluster]"``) instead of this machine: the address of its
        scheduler, e.g. ``"tcp://HOST:8786"`` (started with ``dask scheduler``; workers with
        ``dask worker tcp://HOST:8786 --nthreads 1``), or a `distributed.Client` already
        connected (a `distributed.LocalCluster`'s, say), which is left open. None (default):
        this machine, as `jobs` says. Each task carries the file's bytes, so the workers need
        no shared file system, only nodalgraph of this version (a worker running another
        version is refused: its descriptors would differ). The workers run the very function
        the local processes run, so the index is the one a local run makes, to the bit. At most
        twice as many tasks as the cluster has threads are out at a time, and this process
        alone writes the file, each model in its own transaction: a lost scheduler or worker
        stops the run with a `RetrievalError` and loses only the models in flight; run again
        to resume. The connection waits for the scheduler as long as Dask's
        ``distributed.comm.timeouts.connect`` says (30 s by default); the tasks wait for
        workers, so a scheduler may be given before its workers have joined.

    Returns
    -------
    IndexSummary
        Models computed, skipped and failed, and the time taken.

    Raises
    ------
    RetrievalError
        A source that is neither a folder nor a CSV with the needed columns, a listed file that
        does not exist or cannot be read, unknown kinds, parameters that `nodalgraph.describe`
        refuses (at the first model, before anything is written), bad `jobs` or `scheduler`, a
        scheduler that cannot be reached (before anything is written) or is lost during the run,
        a Dask worker that died or runs another nodalgraph version, an index file
        that is not a nodalgraph index of this schema, an index locked by another process for
        longer than `timeout`. A mesh that cannot be loaded or described is not an error: it
        is recorded (`Index.failures`) and the run goes on.
    """
    started = time.perf_counter()
    path = _file_name(path)
    if isinstance(jobs, bool) or not isinstance(jobs, int) or not 1 <= jobs <= MAX_JOBS:
        raise RetrievalError(
            f"jobs: expected an int from 1 to {MAX_JOBS} (worker processes), got {jobs!r}"
        )
    if max_vertices is not None and (
        isinstance(max_vertices, bool) or not isinstance(max_vertices, int) or max_vertices < 1
    ):
        raise RetrievalError(f"max_vertices: expected None or a positive int, got {max_vertices!r}")
    for name, value in (("prune", prune), ("retry_failures", retry_failures)):
        if not isinstance(value, bool):
            raise RetrievalError(f"{name}: expected True or False, got {value!r}")
    if progress is not None and not isinstance(progress, bool):
        raise RetrievalError(f"progress: expected None, True or False, got {progress!r}")
    timeout = _check_timeout(timeout)
    if scheduler is not None and jobs != 1:
        raise RetrievalError(
            f"jobs: {jobs!r} with a scheduler: the Dask workers describe the meshes, so leave "
            "jobs at 1 and start more workers (dask worker ... --nworkers N) for more at once"
        )
    requests = _requests(kinds, max_vertices)
    root, entries = _read_source(source)
    hashes = [_sha256(entry.file) for entry in entries]
    client, own_client = _dask_client(scheduler)
    try:
        store = _Store(path, create=True, timeout=timeout)
    except BaseException:
        if own_client:
            client.close()
        raise
    try:
        set_ids, removed = _register(store, root, entries, hashes, requests, prune)
        counts = _describe_all(
            store,
            entries,
            hashes,
            set_ids,
            jobs=jobs,
            client=client,
            retry_failures=retry_failures,
            progress=sys.stderr.isatty() if progress is None else bool(progress),
        )
    except _Refused as refused:
        with store.transaction() as connection:  # a refused set holds nothing: forget it
            connection.execute(
                "DELETE FROM parameter_sets WHERE id = ? AND id NOT IN "
                "(SELECT set_id FROM descriptors) AND id NOT IN (SELECT set_id FROM failures)",
                (refused.set_id,),
            )
        raise RetrievalError(str(refused)) from None
    finally:
        store.close()
        if own_client:
            client.close()
    computed, failed, failures = counts
    return IndexSummary(
        path=path,
        models=len(entries),
        computed=computed,
        failed=failed,
        skipped=len(entries) - computed - failed,
        removed=removed,
        seconds=time.perf_counter() - started,
        failures=tuple(failures),
    )


def _register(store: _Store, root, entries, hashes, requests, prune) -> tuple[dict, int]:
    """Bring the models and parameter sets in line with the source, in one transaction."""
    with store.transaction() as connection:
        known = {
            path: (model_id, sha256, label, metadata)
            for model_id, path, sha256, label, metadata in connection.execute(
                "SELECT id, path, sha256, label, metadata FROM models"
            )
        }
        for entry, sha256 in zip(entries, hashes, strict=True):
            metadata = _canonical(entry.metadata)
            old = known.get(entry.path)
            if old is None:
                connection.execute(
                    "INSERT INTO models (path, sha256, label, metadata) VALUES (?, ?, ?, ?)",
                    (entry.path, sha256, entry.label, metadata),
                )
            elif old[1] != sha256:
                connection.execute(
                    "UPDATE models SET sha256 = ?, n_vertices = NULL, n_faces = NULL, "
                    "label = ?, metadata = ? WHERE id = ?",
                    (sha256, entry.label, metadata, old[0]),
                )
            elif old[2:] != (entry.label, metadata):
                connection.execute(
                    "UPDATE models SET label = ?, metadata = ? WHERE id = ?",
                    (entry.label, metadata, old[0]),
                )
        removed = 0
        if prune:
            current = {entry.path for entry in entries}
            gone = [(model_id,) for path, (model_id, *_) in known.items() if path not in current]
            connection.executemany("DELETE FROM models WHERE id = ?", gone)
            removed = len(gone)
        for table in ("descriptors", "failures"):
            connection.execute(
                f"DELETE FROM {table} WHERE sha256 NOT IN (SELECT sha256 FROM models)"
            )
        connection.execute("UPDATE parameter_sets SET active = 0")
        set_ids = {}
        for kind, asked in requests:
            request = _canonical(asked)
            connection.execute(
                "INSERT OR IGNORE INTO parameter_sets (kind, request, active) VALUES (?, ?, 0)",
                (kind, request),
            )
            connection.execute(
                "UPDATE parameter_sets SET active = 1 WHERE kind = ? AND request = ?",
                (kind, request),
            )
            (set_id,) = connection.execute(
                "SELECT id FROM parameter_sets WHERE kind = ? AND request = ?", (kind, request)
            ).fetchone()
            set_ids[set_id] = (kind, asked)
        connection.executemany(
            "UPDATE meta SET value = ? WHERE key = ?",
            [(ng.__version__, "library_version"), (str(root), "source")],
        )
    return set_ids, removed


def _describe_all(
    store: _Store, entries, hashes, set_ids, *, jobs, client, retry_failures, progress
):
    """Describe every file content with a missing descriptor; returns (computed, failed,
    failures) counted in models."""
    version = ng.__version__
    models_of: dict[str, list] = {}
    for entry, sha256 in zip(entries, hashes, strict=True):
        models_of.setdefault(sha256, []).append(entry)
    tables = ("descriptors",) if retry_failures else ("descriptors", "failures")

    def done_sets(sha256=None) -> set:
        pairs = set()
        with store.guard():
            for table in tables:
                if sha256 is None:
                    rows = store.connection.execute(
                        f"SELECT sha256, set_id FROM {table} WHERE version = ?",
                        (version,),
                    )
                else:
                    rows = store.connection.execute(
                        f"SELECT sha256, set_id FROM {table} WHERE version = ? AND sha256 = ?",
                        (version, sha256),
                    )
                pairs.update(rows)
        return pairs

    done = done_sets()
    todo = [
        sha256 for sha256 in models_of if any((sha256, set_id) not in done for set_id in set_ids)
    ]
    bar = tqdm(total=len(todo), unit="model", desc="index", disable=not progress, smoothing=0.1)
    counts = {"computed": 0, "failed": 0}
    failures = []

    def tasks():
        for sha256 in todo:
            # Another process writing this index may have done it since the run started.
            finished = done_sets(sha256)
            missing = [set_id for set_id in set_ids if (sha256, set_id) not in finished]
            if not missing:
                bar.update()
                continue
            asked = [(set_id, *set_ids[set_id]) for set_id in missing]
            yield str(models_of[sha256][0].file), sha256, asked

    def record(outcome):
        sha256 = outcome["sha256"]
        if outcome["version"] != version:
            raise RetrievalError(
                f"index: {str(models_of[sha256][0].file)!r} was described by nodalgraph "
                f"{outcome['version']}, this process runs {version}: install nodalgraph "
                f"{version} on the Dask workers; what was committed is kept"
            )
        for set_id, result in outcome["results"].items():
            # describe checks its parameters before it looks at the mesh: a DescriptorError
            # is the call's, not the model's, and would fail every model alike.
            if result[:2] == ("failure", "DescriptorError"):
                kind, asked = set_ids[set_id]
                raise _Refused(
                    set_id,
                    f"kinds: nodalgraph.describe refuses the parameters of {kind!r} "
                    f"{json.dumps(asked, sort_keys=True)}: {result[2]}",
                )
        failed = _write(store, outcome)
        entry = models_of[sha256][0]
        for set_id, error, message in failed:
            kind, asked = set_ids[set_id]
            failures.append(Failure(None, entry.path, kind, asked, error, message))
        counts["failed" if failed else "computed"] += len(models_of[sha256])
        bar.update()

    try:
        if client is not None:
            _run_dask(tasks(), record, client)
        elif jobs == 1:
            for task in tasks():
                record(_describe_file(*task))
        else:
            _run_pool(tasks(), record, jobs)
    finally:
        bar.close()
    return counts["computed"], counts["failed"], failures


class _Refused(RetrievalError):
    """Parameters that `nodalgraph.describe` refuses (a parameter set's fault, not a model's)."""

    def __init__(self, set_id: int, message: str):
        super().__init__(message)
        self.set_id = set_id


def _run_pool(tasks, record, jobs: int) -> None:
    """Run the tasks on `jobs` spawned processes, a few at a time (so that a concurrent writer's
    work is seen before submitting), recording each result in this process."""
    from concurrent.futures.process import BrokenProcessPool

    executor = ProcessPoolExecutor(
        max_workers=jobs,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=_watch_parent,
        initargs=(os.getpid(),),
    )
    try:
        running = {}

        def fill():
            while len(running) < 2 * jobs:
                task = next(tasks, None)
                if task is None:
                    return
                running[executor.submit(_describe_file, *task)] = task

        fill()
        while running:
            finished, _ = wait(running, return_when=FIRST_COMPLETED)
            for future in finished:
                task = running.pop(future)
                try:
                    outcome = future.result()
                except BrokenProcessPool:
                    raise RetrievalError(
                        f"index: a worker process died while describing {task[0]!r}: out of "
                        "memory (use fewer jobs or max_vertices), or the calling script lacks "
                        "`if __name__ == '__main__':` (spawned workers import it); what was "
                        "committed is kept, run again to resume"
                    ) from None
                record(outcome)
            fill()
    except BaseException:
        executor.shutdown(wait=False, cancel_futures=True)
        raise
    executor.shutdown()


def _dask_client(scheduler):
    """(client, whether this run made it and closes it) for `scheduler`; (None, False) for
    None. The `distributed` package is imported only here, when a cluster is asked for."""
    if scheduler is None:
        return None, False
    try:
        import distributed
    except ImportError:
        raise RetrievalError(
            "scheduler: running on a Dask cluster needs the distributed package: pip install "
            '"nodalgraph[cluster]"'
        ) from None
    if isinstance(scheduler, distributed.Client):
        if scheduler.asynchronous or scheduler.status != "running":
            raise RetrievalError(
                "scheduler: the distributed.Client given is "
                f"{'asynchronous' if scheduler.asynchronous else scheduler.status}; give a "
                "running, synchronous client or the scheduler's address"
            )
        return scheduler, False
    if not isinstance(scheduler, str):
        raise RetrievalError(
            "scheduler: expected None, a Dask scheduler address 'tcp://HOST:PORT' or a "
            f"distributed.Client, got {type(scheduler).__name__}"
        )
    problem = None
    try:
        # The address is checked before a Client is made: a Client whose constructor fails
        # on a malformed address is left half-made, and its finaliser then holds the process
        # 60 s at exit (and a second such Client fails on an AssertionError of Dask's).
        distributed.comm.registry.get_backend(distributed.comm.parse_address(scheduler)[0])
        distributed.comm.get_address_host_port(scheduler)
    except ValueError as error:
        problem = f"{scheduler!r} is not a scheduler address ({error}): give tcp://HOST:PORT"
    if problem is not None:
        raise RetrievalError(f"scheduler: {problem}")
    try:
        client = distributed.Client(scheduler, set_as_default=False)
    except ValueError as error:  # a malformed address
        problem = f"{scheduler!r} is not a scheduler address ({error}): give tcp://HOST:PORT"
    except OSError as error:  # refused, or no answer within the connect timeout
        problem = (
            f"cannot reach the Dask scheduler at {scheduler} ({error}): start one with "
            f"`dask scheduler` and workers with `dask worker {scheduler} --nthreads 1`"
        )
    # Raised outside the handler, so that the failed client is not kept alive by the
    # exception's context (its finaliser would then try to reach the scheduler again).
    if problem is not None:
        raise RetrievalError(f"scheduler: {problem}")
    return client, True


def _run_dask(tasks, record, client) -> None:
    """Run the tasks on the Dask cluster of `client`, each with its file's bytes, at most twice
    as many at a time as the cluster has threads (so that an interruption loses little and a
    concurrent writer's work is seen before submitting), recording each result in this
    process."""
    import distributed

    address = client.scheduler.address
    resume = "what was committed is kept, run again to resume"
    completed = distributed.as_completed(loop=client.loop)
    running: dict = {}

    def lost(error, doing: str) -> RetrievalError:
        detail = (str(error).splitlines() or [""])[0]
        return RetrievalError(
            f"index: lost the Dask scheduler at {address} while {doing} "
            f"({type(error).__name__}: {detail}); start it and its workers again (dask "
            f"scheduler, dask worker {address}), {resume}"
        )

    def fill():
        try:
            limit = 2 * max(1, sum(client.nthreads().values()))
        except Exception as error:  # a closed or lost connection, whatever distributed raises
            raise lost(error, "asking for its workers") from None
        while len(running) < limit:
            task = next(tasks, None)
            if task is None:
                return
            try:
                data = Path(task[0]).read_bytes()
            except OSError:  # unreadable here: recorded here, as a local run records it
                record(_describe_file(*task))
                continue
            try:
                future = client.submit(_describe_file, *task, data, pure=False)
            except Exception as error:  # a closed or lost connection
                raise lost(error, f"sending {task[0]!r}") from None
            running[future] = task
            completed.add(future)

    try:
        fill()
        for future in completed:
            task = running.pop(future)
            try:
                outcome = future.result()
            except distributed.KilledWorker:
                raise RetrievalError(
                    f"index: Dask workers of {address} died while describing {task[0]!r}: out "
                    f"of memory (give them more, or use max_vertices), or killed; {resume}"
                ) from None
            except (OSError, TimeoutError, CancelledError) as error:
                raise lost(error, f"describing {task[0]!r}") from None
            except Exception as error:  # the task itself never raises: the worker could not run it
                raise RetrievalError(
                    f"index: a Dask worker of {address} could not describe {task[0]!r} "
                    f"({type(error).__name__}: {error}): the workers need nodalgraph "
                    f"{ng.__version__} installed; {resume}"
                ) from None
            record(outcome)
            fill()
    except BaseException:
        _cancel(client, running)
        raise


def _cancel(client, futures) -> None:
    """Cancel the tasks still out, if the scheduler can still be told (else it drops them with
    this client's connection)."""
    try:
        client.cancel(list(futures))
    except Exception:  # the connection is gone: nothing left to cancel
        pass


#: Seconds between a worker's checks that the process that started it is still alive.
PARENT_CHECK_INTERVAL = 1.0


def _watch_parent(parent: int) -> None:
    """In a worker: exit when the parent is gone (killed with SIGKILL, it cannot stop its
    workers, which would otherwise wait for tasks forever)."""

    def watch():
        while os.getppid() == parent:
            time.sleep(PARENT_CHECK_INTERVAL)
        os._exit(1)

    threading.Thread(target=watch, name="nodalgraph-parent-watch", daemon=True).start()


def _write(store: _Store, outcome) -> list:
    """Commit one file content's descriptors and failures in one transaction."""
    sha256, failed = outcome["sha256"], []
    with store.transaction() as connection:
        if outcome["n_vertices"] is not None:
            connection.execute(
                "UPDATE models SET n_vertices = ?, n_faces = ? WHERE sha256 = ?",
                (outcome["n_vertices"], outcome["n_faces"], sha256),
            )
        for set_id, result in sorted(outcome["results"].items()):
            if result[0] == "descriptor":
                header, data, version = result[1:]
                connection.execute(
                    "INSERT OR REPLACE INTO descriptors (sha256, set_id, version, header, data) "
                    "VALUES (?, ?, ?, ?, ?)",
                    (sha256, set_id, version, header, data),
                )
                connection.execute(
                    "DELETE FROM failures WHERE sha256 = ? AND set_id = ?", (sha256, set_id)
                )
                parameters = _canonical(json.loads(header)["parameters"])
                connection.execute(
                    "UPDATE parameter_sets SET parameters = ? WHERE id = ? AND parameters IS NULL",
                    (parameters, set_id),
                )
            else:
                error, message = result[1:]
                connection.execute(
                    "INSERT OR REPLACE INTO failures (sha256, set_id, version, error, message) "
                    "VALUES (?, ?, ?, ?, ?)",
                    (sha256, set_id, ng.__version__, error, message),
                )
                connection.execute(
                    "DELETE FROM descriptors WHERE sha256 = ? AND set_id = ?", (sha256, set_id)
                )
                failed.append((set_id, error, message))
    return failed


# ----------------------------------------------------------------------------------------------
# Reading


def _layout(descriptor: ng.Descriptor, kind: str, name: str, where: str) -> tuple[int, int, int]:
    """Where array `name` lies in the blob of `descriptor`: (start, count, total) in float64."""
    if descriptor.kind != kind:
        raise RetrievalError(f"{where}: the stored descriptor is of {descriptor.kind!r}")
    if name not in descriptor.arrays:
        raise RetrievalError(
            f"name: {kind!r} descriptors have no array {name!r}; they have "
            f"{', '.join(descriptor.arrays)}"
        )
    start = 0
    for other, array in descriptor.arrays.items():
        if other == name:
            count = array.size
            break
        start += array.size
    total = sum(array.size for array in descriptor.arrays.values())
    return start, count, total


def _text(value, where: str, *, optional: bool = False):
    if value is None and optional:
        return None
    if not isinstance(value, str):
        raise RetrievalError(f"{where}: expected text, the file holds {type(value).__name__}")
    return value


def _count(value, where: str):
    if value is None:
        return None
    if not isinstance(value, int) or value < 0:
        raise RetrievalError(f"{where}: expected a count, the file holds {value!r}")
    return value


def _model_id(value, name: str) -> int:
    """A model id as a Python int."""
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise RetrievalError(f"{name}: expected int model ids, got {type(value).__name__}")
    return int(value)


class Index:
    """An index file, opened for reading.

    It holds the open connection (close it with `close`, or use ``with Index(path) as
    index:``); every method reads the file's current content, so a run of `build_index` in
    another process is seen as it commits.

    Parameters
    ----------
    path : str or os.PathLike
        A file written by `build_index`.
    timeout : float
        Seconds to wait for a writer's transaction.

    Raises
    ------
    RetrievalError
        If the file does not exist, is not an SQLite database, is another application's, has
        another schema version or unexpected tables (triggers, views), or is corrupt.

    Examples
    --------
    >>> index = retrieval.Index("shrec.sqlite")                       # doctest: +SKIP
    >>> ids, descriptors = index.descriptors("shape_dna")             # doctest: +SKIP
    >>> labels = index.labels(ids)                                    # doctest: +SKIP
    """

    def __init__(self, path, *, timeout: float = BUSY_TIMEOUT):
        self.path = _file_name(path)
        self._store = _Store(self.path, create=False, timeout=_check_timeout(timeout))
        meta = self._store.meta()
        self.root = Path(_text(meta["source"], f"index {str(self.path)!r}: meta source"))
        self.library_version = _text(
            meta.get("library_version"), f"index {str(self.path)!r}: meta library_version"
        )

    def close(self) -> None:
        """Close the connection."""
        self._store.close()

    def __enter__(self) -> Index:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"Index({str(self.path)!r})"

    def _rows(self, sql: str, parameters=()) -> list:
        with self._store.guard():
            return self._store.connection.execute(sql, parameters).fetchall()

    def _where(self, what: str) -> str:
        return f"index {str(self.path)!r}: {what}"

    def models(self) -> tuple[Model, ...]:
        """Every model, by id."""
        rows = self._rows(
            "SELECT id, path, sha256, n_vertices, n_faces, label, metadata FROM models ORDER BY id"
        )
        return tuple(self._model(row) for row in rows)

    def model(self, model_id: int) -> Model:
        """The model of id `model_id`.

        Raises
        ------
        RetrievalError
            If the index has no such model.
        """
        model_id = _model_id(model_id, "model_id")
        # Ids are SQLite integers (64-bit): a larger number is no model's id.
        rows = (
            self._rows(
                "SELECT id, path, sha256, n_vertices, n_faces, label, metadata FROM models "
                "WHERE id = ?",
                (model_id,),
            )
            if -(2**63) <= model_id < 2**63
            else []
        )
        if not rows:
            raise RetrievalError(f"model_id: {self._where(f'no model of id {model_id}')}")
        return self._model(rows[0])

    def _model(self, row) -> Model:
        model_id, path, sha256, n_vertices, n_faces, label, metadata = row
        where = self._where(f"model {model_id!r}")
        path = _text(path, where)
        metadata = _json_object(metadata, where)
        return Model(
            id=model_id,
            path=path,
            file=self.root / path,
            sha256=_text(sha256, where),
            n_vertices=_count(n_vertices, where),
            n_faces=_count(n_faces, where),
            label=_text(label, where, optional=True),
            metadata={str(key): value for key, value in metadata.items()},
        )

    def labels(self, model_ids=None) -> tuple:
        """The labels of `model_ids` (default: every model by id), in their order; None for an
        unlabelled model.

        Raises
        ------
        RetrievalError
            If an id is not in the index.
        """
        labels = {model.id: model.label for model in self.models()}
        if model_ids is None:
            return tuple(labels.values())
        if isinstance(model_ids, str | bytes) or not isinstance(model_ids, Iterable):
            raise RetrievalError(
                f"model_ids: expected a sequence of model ids, got {type(model_ids).__name__}"
            )
        ids = [_model_id(model_id, "model_ids") for model_id in model_ids]
        missing = [model_id for model_id in ids if model_id not in labels]
        if missing:
            raise RetrievalError(f"model_ids: {self._where(f'no models of ids {missing[:5]}')}")
        return tuple(labels[model_id] for model_id in ids)

    def parameter_sets(self, kind: str | None = None) -> tuple[ParameterSet, ...]:
        """The parameter sets the index holds (of `kind`, or all), in the order first asked."""
        return tuple(item for _, item in self._sets(kind))

    def _sets(self, kind):
        counts = {}
        for table in ("descriptors", "failures"):
            for set_id, n in self._rows(
                f"SELECT t.set_id, COUNT(*) FROM models m JOIN {table} t "
                "ON t.sha256 = m.sha256 GROUP BY t.set_id"
            ):
                counts[table, set_id] = n
        found = []
        for set_id, set_kind, request, parameters, active in self._rows(
            "SELECT id, kind, request, parameters, active FROM parameter_sets ORDER BY id"
        ):
            if kind is not None and set_kind != kind:
                continue
            where = self._where(f"parameter set {set_id!r}")
            item = ParameterSet(
                kind=_text(set_kind, where),
                requested=_json_object(request, where),
                parameters=None if parameters is None else _json_object(parameters, where),
                active=bool(active),
                n_descriptors=counts.get(("descriptors", set_id), 0),
                n_failures=counts.get(("failures", set_id), 0),
            )
            found.append((set_id, item))
        return found

    def _choose(self, kind: str, parameters):
        if kind not in ng.DESCRIPTOR_KINDS:
            raise RetrievalError(
                f"kind: unknown descriptor kind {kind!r}; one of {', '.join(ng.DESCRIPTOR_KINDS)}"
            )
        sets = self._sets(kind)
        if not sets:
            held = sorted({item.kind for item in self.parameter_sets()})
            raise RetrievalError(
                f"kind: {self._where(f'no {kind!r} descriptors')}; it holds "
                f"{', '.join(held) or 'none'}: build it with this kind"
            )
        if parameters is None:
            chosen = [item for item in sets if item[1].active] or sets
        else:
            if not isinstance(parameters, Mapping):
                raise RetrievalError(
                    f"parameters: expected a mapping or None, got {type(parameters).__name__}"
                )
            wanted = plain_value(dict(parameters))

            def matches(item):
                for known in (item.requested, item.parameters):
                    if known is not None and all(
                        key in known and known[key] == value for key, value in wanted.items()
                    ):
                        return True
                return False

            chosen = [item for item in sets if matches(item[1])]
        if len(chosen) != 1:
            held = "; ".join(
                json.dumps(dict(item.parameters or item.requested), sort_keys=True)
                for _, item in sets
            )
            raise RetrievalError(
                f"parameters: {self._where(f'{len(chosen)} {kind!r} parameter sets match')} "
                f"{dict(parameters) if parameters is not None else '(none given)'}; it holds "
                f"{held}: give parameters that pick one"
            )
        return chosen[0]

    def parameter_set(self, kind: str, parameters: Mapping | None = None) -> ParameterSet:
        """The parameter set of `kind` that `descriptors` and `matrix` read for `parameters`.

        Raises
        ------
        RetrievalError
            As `descriptors`: an unknown kind, or parameters matching no set or several.
        """
        return self._choose(kind, parameters)[1]

    def descriptors(self, kind: str, parameters: Mapping | None = None):
        """Every stored descriptor of one kind and parameter set, in model-id order.

        Parameters
        ----------
        kind : str
        parameters : mapping, optional
            Parameters that pick the set (compared with the parameters as asked and as the
            descriptors record them; a subset suffices). Default: the set of `kind` the last
            `build_index` asked for, or the only one.

        Returns
        -------
        model_ids : ndarray of int64
            Read-only; the models that have the descriptor (failed ones are left out).
        descriptors : list of nodalgraph.Descriptor
            In the same order. Models with equal file bytes share one descriptor object.

        Raises
        ------
        RetrievalError
            An unknown kind, parameters matching no set or several, or stored descriptors that
            are malformed (a truncated blob, a header that is not a descriptor's).
        """
        set_id, _ = self._choose(kind, parameters)
        rows = self._rows(
            "SELECT m.id, d.sha256, d.header, d.data FROM models m JOIN descriptors d "
            "ON d.sha256 = m.sha256 WHERE d.set_id = ? ORDER BY m.id",
            (set_id,),
        )
        decoded, ids, descriptors = {}, [], []
        for model_id, sha256, header, data in rows:
            if sha256 not in decoded:
                where = self._where(f"model {model_id!r}, {kind!r} descriptor")
                descriptor = _decode(header, data, where)
                if descriptor.kind != kind:
                    raise RetrievalError(
                        f"{where}: the stored descriptor is of {descriptor.kind!r}"
                    )
                decoded[sha256] = descriptor
            ids.append(model_id)
            descriptors.append(decoded[sha256])
        model_ids = np.array(ids, dtype=np.int64)
        model_ids.flags.writeable = False
        return model_ids, descriptors

    def describe(self, mesh, kinds=None) -> dict:
        """The descriptors of a mesh outside the index, made exactly as `build_index` made the
        index's: the parameter sets the last run asked for, kinds grouped the same way (so a
        file of the index gets its stored numbers back, to the bit).

        Parameters
        ----------
        mesh : nodalgraph.Mesh, str or os.PathLike
            A mesh, or a mesh file (`nodalgraph.load_mesh`).
        kinds : str or iterable of str, optional
            Only these kinds of the last run (default: all of them); the others are not
            computed. A kind the last run took from the members of a ``fusion`` (kinds asked
            with their default parameters share one spectrum) still comes from that whole
            fusion: its numbers are the stored ones only from the same spectrum.

        Returns
        -------
        dict of str to nodalgraph.Descriptor
            One per kind of the last run (of `kinds`).

        Raises
        ------
        RetrievalError
            If the index holds no parameter set, `kinds` names a kind the last run did not ask
            for, or the mesh cannot be loaded or described (the message is the stage's).
        """
        sets = [(set_id, item) for set_id, item in self._sets(None) if item.active]
        if not sets:
            raise RetrievalError(f"{self._where('no parameter set')}: build it first")
        requests = [(set_id, item.kind, dict(item.requested)) for set_id, item in sets]
        if kinds is not None:
            sets = self._of_kinds(sets, kinds)
        if not isinstance(mesh, ng.Mesh):
            try:
                mesh = ng.load_mesh(_file_name(mesh))
            except ng.NodalGraphError as error:
                raise RetrievalError(f"mesh: {error}") from None
        made = _describe_requests(mesh, requests, {set_id for set_id, _ in sets})
        descriptors = {}
        for set_id, item in sets:
            if isinstance(made[set_id], BaseException):
                error = made[set_id]
                raise RetrievalError(
                    f"mesh: cannot describe it with {item.kind!r} ({type(error).__name__}: {error})"
                )
            descriptors[item.kind] = made[set_id]
        return descriptors

    def _of_kinds(self, sets: list, kinds) -> list:
        """The active `sets` of `kinds`, which must all be kinds of the last run."""
        if isinstance(kinds, str):
            kinds = (kinds,)
        if not isinstance(kinds, Iterable) or not all(isinstance(k, str) for k in kinds):
            raise RetrievalError(f"kinds: expected kind names, got {kinds!r}")
        kinds = set(kinds)
        if not kinds:
            raise RetrievalError("kinds: give at least one kind, or None for all")
        asked = list(dict.fromkeys(item.kind for _, item in sets))
        absent = sorted(kinds - set(asked))
        if absent:
            raise RetrievalError(
                f"kinds: {self._where(f'its last run did not ask for {absent[0]!r}')} (it asked "
                f"for {', '.join(asked)}); build it with that kind to describe meshes with it"
            )
        return [(set_id, item) for set_id, item in sets if item.kind in kinds]

    def matrix(self, kind: str, name: str, parameters: Mapping | None = None):
        """One array of every stored descriptor of a kind, stacked: the fast path for queries.

        Reads the blobs directly, without making a `nodalgraph.Descriptor` per model: each
        distinct header is checked once through a full descriptor, every row's blob length
        against it, and the result for finiteness.

        Parameters
        ----------
        kind : str
            A kind other than ``fusion`` (whose arrays are its members'; use `descriptors`).
        name : str
            The array (``"values"`` of ``shape_dna``, ``"histograms"`` of ``hks`` and ``wks``,
            ``"bands"`` of the nodal kinds).
        parameters : mapping, optional
            As for `descriptors`.

        Returns
        -------
        model_ids : ndarray of int64
            Read-only, in model-id order, as `descriptors`.
        matrix : ndarray of float64, shape (len(model_ids), size of the array)
            Read-only; row ``i`` is ``descriptors[i].arrays[name].ravel()``.

        Raises
        ------
        RetrievalError
            As `descriptors`; also for ``fusion``, an unknown array name, or stored values that
            are malformed or not finite.
        """
        if kind == "fusion":
            raise RetrievalError(
                "kind: a fusion's arrays are its members'; use descriptors('fusion') or the "
                "matrix of each member kind"
            )
        set_id, _ = self._choose(kind, parameters)
        rows = self._rows(
            "SELECT m.id, d.header, d.data FROM models m JOIN descriptors d "
            "ON d.sha256 = m.sha256 WHERE d.set_id = ? ORDER BY m.id",
            (set_id,),
        )
        layouts: dict = {}
        ids, chunks, size = [], [], None
        for model_id, header, data in rows:
            where = self._where(f"model {model_id!r}, {kind!r} descriptor")
            if header not in layouts:
                layouts[header] = _layout(_decode(header, data, where), kind, name, where)
            start, count, total = layouts[header]
            if size is not None and count != size:
                raise RetrievalError(f"{where}: array {name!r} has another size than the others")
            if not isinstance(data, bytes) or len(data) != 8 * total:
                raise RetrievalError(f"{where}: the descriptor data does not match its header")
            size = count
            ids.append(model_id)
            chunks.append(np.frombuffer(data, dtype="<f8", count=count, offset=8 * start))
        matrix = np.array(chunks, dtype=np.float64).reshape(len(chunks), size or 0)
        if not np.isfinite(matrix).all():
            bad = ids[int(np.flatnonzero(~np.isfinite(matrix).all(axis=1))[0])]
            raise RetrievalError(self._where(f"model {bad}'s {kind!r} {name!r} is not finite"))
        model_ids = np.array(ids, dtype=np.int64)
        model_ids.flags.writeable = False
        matrix.flags.writeable = False
        return model_ids, matrix

    def failures(self) -> tuple[Failure, ...]:
        """Every (model, parameter set) that could not be described, by model id."""
        rows = self._rows(
            "SELECT m.id, m.path, p.kind, p.request, f.error, f.message FROM failures f "
            "JOIN models m ON m.sha256 = f.sha256 JOIN parameter_sets p ON p.id = f.set_id "
            "ORDER BY m.id, p.id"
        )
        found = []
        for model_id, path, kind, request, error, message in rows:
            where = self._where(f"failure of model {model_id!r}")
            found.append(
                Failure(
                    model_id,
                    _text(path, where),
                    _text(kind, where),
                    _json_object(request, where),
                    _text(error, where),
                    _text(message, where),
                )
            )
        return tuple(found)

    def info(self) -> IndexInfo:
        """What the index holds: models, classes, parameter sets, failures, versions."""
        models = self.models()
        classes: dict[str, int] = {}
        for model in models:
            if model.label is not None:
                classes[model.label] = classes.get(model.label, 0) + 1
        sets = self.parameter_sets()
        return IndexInfo(
            path=self.path,
            schema_version=SCHEMA_VERSION,
            library_version=self.library_version,
            root=self.root,
            n_models=len(models),
            classes=dict(sorted(classes.items())),
            parameter_sets=sets,
            n_failures=sum(item.n_failures for item in sets),
        )
