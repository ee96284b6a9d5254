"""Queries of a retrieval index: the models nearest to a model, a mesh file, a mesh or a
descriptor.

A `Searcher` reads one descriptor kind of an `retrieval.Index` into memory once, as stacked
matrices in the units of the kind's distance (`nodalgraph.distance_features`), and answers
repeated queries against them; `query` is the one-shot form. The kind is one the index holds
(``"fusion"`` included: the stored fusion with its recorded weights), or a mapping ``{kind:
weight}``: a fusion made at query time of kinds the index holds, each distance divided by its
reference median as `nodalgraph.descriptor_distances` does for a ``fusion`` descriptor.

Exact search compares the query with every model (`nodalgraph.feature_distances`, the very
functions `nodalgraph.descriptor_distances` is made of, so the distances are that function's).
Approximate search (``approximate=True``, with faiss) asks an HNSW graph for candidates and
re-ranks them with the exact distance, see `Searcher`. Results are frozen `QueryResult` values:
ascending distance, ties by model id, as a terminal table or JSON.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import re
import sys
import tempfile
import threading
import warnings
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from numbers import Integral, Real
from pathlib import Path
from types import MappingProxyType

import numpy as np

import nodalgraph as ng
from nodalgraph.descriptors import REFERENCE_MEDIANS

from .errors import RetrievalError
from .hubness import moments, mutual_proximity_distances
from .index import Index
from .output import output_path, written_atomically
from .parameters import plain_value

__all__ = [
    "ANN_CANDIDATES",
    "ANN_EF_CONSTRUCTION",
    "ANN_EF_SEARCH",
    "ANN_KEPT",
    "ANN_M",
    "Hit",
    "QueryResult",
    "Searcher",
    "query",
]

#: Candidates the approximate search takes from the HNSW graph and re-ranks exactly (at least
#: ``k``): the smallest of those measured at which recall@10 against the exact search is 1 for
#: every kind on the SHREC'07 dev index and on 100,000 noisy copies of its descriptors
#: (`benchmarks/bench_query.py`, `benchmarks/README.md`, "Queries").
ANN_CANDIDATES = 100

#: Neighbours per node of the HNSW graph (faiss's ``M``). This and the two breadths below are
#: common choices, not tuned: with them the graph returned the candidates a brute-force search
#: of the embedding returns in every case measured; what limits the recall is the embedding.
ANN_M = 32

#: Breadth of the HNSW search (faiss's ``efSearch``); it is raised to the number of candidates
#: when that is larger.
ANN_EF_SEARCH = 128

#: Breadth of the HNSW construction (faiss's ``efConstruction``).
ANN_EF_CONSTRUCTION = 80

#: Graphs the folder ``<index file>.ann/`` keeps: the most recently written (by modification
#: time); writing another removes the oldest beyond these. A graph is made for each kind,
#: parameter set and weights a searcher asks for (a session trying weightings writes one per
#: try), and each is about as large as the index's features.
ANN_KEPT = 8

#: The version of the approximate index files' layout and embedding: part of their key.
#: The models whose distances give each model's spread for ``mutual_proximity=True``: all of
#: them up to ``MP_REFERENCES + 1`` models (then the result equals `retrieval.mutual_proximity`
#: of the whole matrix), beyond that this many, evenly spaced in model-id order. A mean and a
#: standard deviation over 500 distances are within about 5 % and 3 % of the spread (their
#: standard errors); the spreads cost as many distances as that many queries, once, when the
#: searcher is made (`benchmarks/README.md`, "Queries").
MP_REFERENCES = 500

_ANN_FORMAT = 3

_KINDS = tuple(kind for kind in ng.DESCRIPTOR_KINDS if kind != "fusion")


def _printable(text: str) -> str:
    """`text` with its control characters escaped (a line break in a label or a file name, both
    legal, would otherwise start a line of the table that is no row)."""
    return "".join(char if char.isprintable() else repr(char)[1:-1] for char in text)


def _read_only(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array


# ----------------------------------------------------------------------------------------------
# Results


@dataclass(frozen=True)
class Hit:
    """One model of a query's result.

    Attributes
    ----------
    rank : int
        1 for the nearest.
    model_id : int
    path : str or None
        The model's file relative to the index's source folder (None for a searcher made from
        descriptors without paths).
    label : str or None
        Its class, None when unlabelled.
    distance : float
        The exact distance to the query (its mutual proximity, when the search ranks by it).
    """

    rank: int
    model_id: int
    path: str | None
    label: str | None
    distance: float


@dataclass(frozen=True)
class QueryResult:
    """The nearest models of one query, nearest first (ties by model id).

    Attributes
    ----------
    target : str
        What was asked: ``"model 12 (path)"``, the mesh file, ``"mesh"`` or ``"descriptor"``.
    kind : str or Mapping
        The descriptor kind, or the weights ``{kind: weight}`` of a fusion made at query time
        (read-only).
    k : int
        The number of models asked for (`hits` has fewer when the collection is smaller).
    approximate : bool
        Whether the candidates came from the approximate index (the distances are exact
        either way).
    hits : tuple of Hit
    mutual_proximity : bool
        Whether the distances are the kind's mutual proximity (`Searcher`).
    """

    target: str
    kind: str | Mapping
    k: int
    approximate: bool
    hits: tuple
    mutual_proximity: bool = False

    def __post_init__(self) -> None:
        if isinstance(self.kind, Mapping):
            object.__setattr__(self, "kind", MappingProxyType(dict(self.kind)))
        object.__setattr__(self, "hits", tuple(self.hits))

    @property
    def model_ids(self) -> np.ndarray:
        """The hits' model ids, read-only int64."""
        return _read_only(np.array([hit.model_id for hit in self.hits], dtype=np.int64))

    @property
    def distances(self) -> np.ndarray:
        """The hits' distances, read-only float64."""
        return _read_only(np.array([hit.distance for hit in self.hits], dtype=np.float64))

    def _kind_text(self) -> str:
        if isinstance(self.kind, str):
            text = self.kind
        else:
            text = "fusion " + " + ".join(f"{w:g} {kind}" for kind, w in self.kind.items())
        return text + (", mutual proximity" if self.mutual_proximity else "")

    def format_table(self) -> str:
        """A terminal table: a heading line, then rank, distance, model id, label and path
        (control characters escaped, so that each hit is one line).

        Lines end with ``"\\n"``.
        """
        search = "approximate" if self.approximate else "exact"
        rows = [
            (
                str(hit.rank),
                f"{hit.distance:.6g}",
                str(hit.model_id),
                _printable(hit.label or ""),
                _printable(hit.path) if hit.path is not None else None,
            )
            for hit in self.hits
        ]
        header = ("rank", "distance", "model", "label", "path")
        widths = [max(len(row[i]) for row in [header, *[r[:4] for r in rows]]) for i in range(4)]
        right = (True, True, True, False)

        def line(cells) -> str:
            parts = [
                cell.rjust(width) if flush else cell.ljust(width)
                for cell, width, flush in zip(cells[:4], widths, right, strict=True)
            ]
            return "  ".join([*parts, cells[4] or ""]).rstrip() + "\n"

        text = (
            f"{_printable(self.target)}: {len(self.hits)} nearest by {self._kind_text()} "
            f"({search})\n"
        )
        text += line(header)
        return text + "".join(line(row) for row in rows)

    def to_dict(self) -> dict:
        """JSON-ready plain values: the fields, `hits` as a list of dicts."""
        return {
            "target": self.target,
            "kind": self.kind if isinstance(self.kind, str) else dict(self.kind),
            "k": self.k,
            "approximate": self.approximate,
            "mutual_proximity": self.mutual_proximity,
            "hits": [
                {
                    "rank": hit.rank,
                    "model_id": hit.model_id,
                    "path": hit.path,
                    "label": hit.label,
                    "distance": hit.distance,
                }
                for hit in self.hits
            ],
        }

    def write_json(self, path) -> Path:
        """Write `to_dict` as a JSON file (indented), whole or not at all.

        Floats are written with Python's shortest round-trip repr: reading the file gives the
        distances back exactly.

        Raises
        ------
        RetrievalError
            `path` does not end in ``.json`` or cannot be written (nothing is written then).
        """
        path = output_path(path, [".json"], "QueryResult.write_json")
        text = json.dumps(self.to_dict(), indent=2, allow_nan=False) + "\n"
        with written_atomically(path, "QueryResult.write_json") as partial:
            partial.write_text(text, encoding="utf-8")
        return path


# ----------------------------------------------------------------------------------------------
# What a searcher holds


@dataclass(frozen=True)
class _Member:
    """One kind of a searcher: its recorded parameters, its weight in a fusion (None for a
    single kind), every model's features (`nodalgraph.distance_features`), and the kind of the
    index's descriptors they were read from (``"fusion"`` for a stored fusion's member; None
    for a searcher over descriptors)."""

    kind: str
    parameters: Mapping
    weight: float | None
    features: np.ndarray
    source: str | None = None


def _check_weights(kind: Mapping) -> dict:
    if not kind:
        raise RetrievalError("kind: a fusion's weights {kind: weight} must name at least one kind")
    weights = {}
    for name, weight in kind.items():
        if not isinstance(name, str) or name not in _KINDS:
            raise RetrievalError(
                f"kind: a fusion's weights name kinds among {', '.join(_KINDS)}, got {name!r}"
            )
        try:
            value = float(weight) if isinstance(weight, Real) else math.nan
        except OverflowError:  # an int beyond float's range
            value = math.inf
        # A subnormal weight is refused as `nodalgraph.describe` refuses it: its products
        # underflow (5e-324 made every distance 0, ranked by id).
        normal = math.isfinite(value) and value >= sys.float_info.min
        if isinstance(weight, bool | np.bool_) or not normal:
            raise RetrievalError(
                f"kind: the weight of {name!r} must be a finite number > 0 (a normal float, at "
                f"least {sys.float_info.min!r}), got {weight!r}"
            )
        weights[name] = value
    return weights


def _kind_parameters(kind, parameters) -> dict:
    """The `parameters` argument as {kind: mapping or None} for the kinds of a weights mapping."""
    if parameters is None:
        return dict.fromkeys(kind)
    if not isinstance(parameters, Mapping) or not all(
        value is None or isinstance(value, Mapping) for value in parameters.values()
    ):
        raise RetrievalError(
            "parameters: for a fusion made at query time, give None or a mapping {kind: "
            f"parameters}} for some of its kinds, got {parameters!r}"
        )
    unknown = sorted(set(parameters) - set(kind), key=str)
    if unknown:
        raise RetrievalError(
            f"parameters: {unknown} are not kinds of the fusion {sorted(kind)}; give parameters "
            "for its kinds only"
        )
    return {name: parameters.get(name) for name in kind}


def _index_members(index: Index, kind, parameters) -> tuple:
    """The model ids, the members of `kind` read from `index`, and a stored fusion's own
    parameters (None for other kinds)."""
    if isinstance(kind, Mapping):
        weights = _check_weights(kind)
        chosen = _kind_parameters(weights, parameters)
        read = []
        for name, weight in weights.items():
            ids, member = _stored_member(index, name, chosen[name], weight)
            read.append((ids, member))
        # A model enters a fusion when it has every member kind (a failure of one leaves it out).
        common = read[0][0]
        for ids, _ in read[1:]:
            common = np.intersect1d(common, ids)
        members = []
        for ids, member in read:
            rows = np.searchsorted(ids, common)
            features = member.features if len(rows) == len(ids) else member.features[rows]
            members.append(dataclasses.replace(member, features=features))
        return common, members, None
    if not isinstance(kind, str):
        raise RetrievalError(
            f"kind: expected a descriptor kind or a mapping {{kind: weight}}, got "
            f"{type(kind).__name__}"
        )
    if kind not in ng.DESCRIPTOR_KINDS:
        raise RetrievalError(
            f"kind: unknown descriptor kind {kind!r}; one of {', '.join(ng.DESCRIPTOR_KINDS)}"
        )
    if kind != "fusion":
        ids, member = _stored_member(index, kind, parameters, None)
        return ids, [member], None
    ids, descriptors = index.descriptors("fusion", parameters)
    if not descriptors:
        raise RetrievalError(
            f"kind: index {str(index.path)!r} has no 'fusion' descriptor (every model failed: "
            "see Index.failures())"
        )
    first, _, stacked = _stacked(descriptors)
    return ids, _members(first, stacked), plain_value(dict(first.parameters))


def _stored_member(index: Index, kind: str, parameters, weight) -> tuple[np.ndarray, _Member]:
    """(model ids, member) of `kind`: the index's own descriptors of the kind, or, when it has
    none, the members of that kind of its stored fusion."""
    if not index.parameter_sets(kind):
        return _fusion_member(index, kind, parameters, weight)
    item = index.parameter_set(kind, parameters)
    ids, matrix = index.matrix(kind, ng.DISTANCE_ARRAYS[kind], parameters)
    if item.parameters is None or not len(ids):
        raise RetrievalError(
            f"kind: index {str(index.path)!r} has no {kind!r} descriptor (every model failed: "
            "see Index.failures())"
        )
    features = _features(kind, item.parameters, matrix, f"index {str(index.path)!r}")
    return ids, _Member(kind, MappingProxyType(dict(item.parameters)), weight, features, kind)


def _fusion_member(index: Index, kind: str, parameters, weight) -> tuple[np.ndarray, _Member]:
    """`kind` read from the members of the index's fusion descriptors (the set `parameters`
    picks, as `Index.descriptors` does), which hold their members' arrays."""
    where = f"index {str(index.path)!r}"
    if not index.parameter_sets("fusion"):
        index.parameter_set(kind, parameters)  # raises: the index has no descriptors of `kind`
    ids, descriptors = index.descriptors("fusion", parameters)
    if not descriptors:
        raise RetrievalError(
            f"kind: {where} has no {kind!r} descriptors of its own, and no 'fusion' descriptor "
            "to read them from (every model failed: see Index.failures())"
        )
    held = [member.kind for member in descriptors[0].members]
    if kind not in held:
        raise RetrievalError(
            f"kind: {where} holds {kind!r} neither on its own nor as a member of its fusion (of "
            f"{', '.join(held)}); build it with {kind!r} among its kinds"
        )
    position = held.index(kind)
    name = ng.DISTANCE_ARRAYS[kind]
    matrix = np.array([d.members[position].arrays[name].ravel() for d in descriptors])
    parameters = MappingProxyType(dict(descriptors[0].members[position].parameters))
    features = _features(kind, parameters, matrix, where)
    return ids, _Member(kind, parameters, weight, features, "fusion")


def _features(kind: str, parameters, matrix, where: str) -> np.ndarray:
    try:
        return _read_only(ng.distance_features(kind, parameters, matrix))
    except ng.DescriptorError as error:
        raise RetrievalError(f"{where}: its {kind!r} descriptors are unusable ({error})") from None


def _stacked(descriptors: Iterable) -> tuple:
    """(the first descriptor, their number, per member kind the stacked distance arrays) of
    descriptors of one kind and parameter set, read in one pass (a generator is not held)."""
    first, rows, n = None, [], 0
    for position, descriptor in enumerate(descriptors):
        if not isinstance(descriptor, ng.Descriptor):
            raise RetrievalError(
                f"descriptors[{position}]: expected a nodalgraph.Descriptor, got "
                f"{type(descriptor).__name__}"
            )
        if first is None:
            first, given = descriptor, dict(descriptor.parameters)
            wanted = plain_value(given)
            parts = descriptor.members if descriptor.kind == "fusion" else (descriptor,)
            names = [ng.DISTANCE_ARRAYS[part.kind] for part in parts]
            rows = [[] for _ in parts]
        elif descriptor.kind != first.kind or (
            # Equal mappings first (the common case, cheap), JSON's view when they differ.
            descriptor.parameters != given and plain_value(dict(descriptor.parameters)) != wanted
        ):
            raise RetrievalError(
                f"descriptors[{position}]: a {descriptor.kind!r} descriptor with other "
                f"parameters than descriptors[0] ({first.kind!r}); give descriptors of one kind "
                "and parameter set"
            )
        parts = descriptor.members if descriptor.kind == "fusion" else (descriptor,)
        for row, part, name in zip(rows, parts, names, strict=True):
            row.append(part.arrays[name].ravel())
        n += 1
    if first is None:
        raise RetrievalError("descriptors: give at least one descriptor")
    return first, n, [np.array(row) for row in rows]


def _members(first: ng.Descriptor, stacked: list) -> list[_Member]:
    """The members of a searcher over descriptors like `first`, from `_stacked` arrays."""
    if first.kind != "fusion":
        features = _features(first.kind, first.parameters, stacked[0], "descriptors")
        return [_Member(first.kind, MappingProxyType(dict(first.parameters)), None, features)]
    members = []
    for member, weight, matrix in zip(
        first.members, first.parameters["weights"], stacked, strict=True
    ):
        features = _features(member.kind, member.parameters, matrix, "descriptors")
        members.append(
            _Member(member.kind, MappingProxyType(dict(member.parameters)), float(weight), features)
        )
    return members


# ----------------------------------------------------------------------------------------------
# The searcher


class Searcher:
    """The descriptors of one kind of an index, in memory, for repeated queries.

    Parameters
    ----------
    index : Index, str or os.PathLike
        An open `retrieval.Index` (left open), or an index file (opened here; `close` or
        ``with`` closes it).
    kind : str or Mapping
        A kind the index holds (``"fusion"``: the stored fusion with its recorded weights), or
        ``{kind: weight}``: a fusion made now of kinds the index holds, the distance ``sum_m w_m
        d_m / median_m`` as `nodalgraph.descriptor_distances` computes for a ``fusion``
        descriptor of these kinds and weights (`nodalgraph.descriptors.REFERENCE_MEDIANS`);
        models lacking one of the kinds are left out. A kind the index holds only as a member
        of its stored fusion is read from the fusion's descriptors, which hold their members'
        arrays.
    parameters : Mapping, optional
        Picks the parameter set as `Index.descriptors` does (default: the last run's). For a
        weights mapping: ``{kind: parameters}`` for some of its kinds. For a kind read from the
        stored fusion, they pick the fusion's set.
    approximate : bool
        Search an HNSW graph (faiss, ``pip install nodalgraph[ann]``) for `candidates` models and
        re-rank them with the exact distance. The graph is built over an embedding whose
        metric follows the kind's distance: ``shape_dna`` as it is under L2; the L1 kinds
        (``nodal_counts``, ``critical_counts``, ``nodal_graph`` in its units) under L1; ``hks``
        and ``wks`` as the square roots of their histogram shares under L2 (the Hellinger
        distance: its square ``sum (sqrt x - sqrt y)**2`` lies between the chi-squared
        distance and twice it, as ``(x - y)**2 / (x + y) = (sqrt x - sqrt y)**2 (sqrt x + sqrt
        y)**2 / (x + y)`` and the last factor is in [1, 2]); a fusion as its members'
        embeddings side by side under L1, each scaled by its weight over its median and by the
        median ratio of its exact to its embedded distances over sample pairs (the L1 sum of
        the blocks is then the fusion's sum of terms, exactly for its L1 members).
        It is persisted in the folder ``<index file>.ann/`` under a key of everything it is
        made of (kind, parameters, model ids, features and the graph's settings), checked with
        the file's SHA-256 before it is read, and rebuilt whenever it is stale; the folder keeps
        the `ANN_KEPT` graphs written last (one per kind, parameters and weights searched). A
        searcher made from descriptors keeps it in memory.
    candidates : int, optional
        How many candidates the approximate search re-ranks (default `ANN_CANDIDATES`; at
        least ``k`` are taken; the search is exact when they cover the collection). The
        default was chosen from recall@10 against the exact search on the SHREC'07 dev index
        and a 100,000-descriptor synthetic one (`benchmarks/bench_query.py`,
        `benchmarks/README.md`, "Queries"), as were the embeddings above.
    mutual_proximity : bool
        Rank by the kind's mutual proximity (`retrieval.mutual_proximity`, Schnitzer et al.
        2012) instead of its distance: ``-log SF_q(d) - log SF_y(d)``, each side's normal fitted
        to that model's distances to the collection (to `MP_REFERENCES` models of it, evenly
        spaced by id, in a larger one; a model's own distance left out). Each model's spread is
        computed when the searcher is made; a query's from its own distances. A query by model
        id ranks as that model's row of `retrieval.mutual_proximity` of the collection's
        matrix. With ``approximate=True`` the candidates are the nearest by the plain distance,
        re-ranked by mutual proximity.

    Attributes
    ----------
    kind : str or Mapping
    parameters : Mapping
        The recorded parameters of each member kind, ``{kind: parameters}``.
    model_ids : ndarray of int64
        The models searched (those with the kind's descriptors), read-only, ascending.
    approximate : bool
    candidates : int
    mutual_proximity : bool

    Raises
    ------
    RetrievalError
        An unknown kind or one the index does not hold, weights that are not finite normal
        floats > 0, parameters that pick no set, faiss missing for ``approximate=True``.

    Examples
    --------
    >>> with retrieval.Searcher("shrec.sqlite", "fusion") as searcher:   # doctest: +SKIP
    ...     print(searcher.search(12, k=5).format_table())
    """

    def __init__(
        self,
        index,
        kind="fusion",
        *,
        parameters: Mapping | None = None,
        approximate: bool = False,
        candidates: int | None = None,
        mutual_proximity: bool = False,
    ):
        approximate, candidates = _check_ann_options(approximate, candidates)
        mutual_proximity = _check_flag(mutual_proximity, "mutual_proximity")
        owns = not isinstance(index, Index)
        if owns:
            if not isinstance(index, str | os.PathLike):
                raise RetrievalError(
                    f"index: expected a retrieval.Index or an index file, got "
                    f"{type(index).__name__}"
                )
            index = Index(index)
        try:
            ids, members, fusion = _index_members(index, kind, parameters)
            models = {model.id: (model.path, model.label) for model in index.models()}
            folder = Path(str(index.path) + ".ann")
            self._setup(kind, ids, members, fusion, models, approximate, candidates, folder)
            self._mutual = _Spreads(self) if mutual_proximity else None
        except BaseException:
            if owns:
                index.close()
            raise
        self._index, self._owns = index, owns

    @classmethod
    def from_descriptors(
        cls,
        descriptors: Iterable,
        model_ids=None,
        *,
        paths=None,
        labels=None,
        approximate: bool = False,
        candidates: int | None = None,
        mutual_proximity: bool = False,
    ) -> Searcher:
        """A searcher over descriptors held in memory rather than in an index.

        Parameters
        ----------
        descriptors : iterable of nodalgraph.Descriptor
            All of one kind and parameter set (a ``fusion`` searches its weights); read once,
            so that a generator of many descriptors is not held in memory.
        model_ids : sequence of int, optional
            Distinct ids, one per descriptor (default 0, 1, ...).
        paths, labels : sequence of str or None, optional
            Shown in the hits.
        approximate, candidates, mutual_proximity
            As for `Searcher`; the approximate index is kept in memory.

        Raises
        ------
        RetrievalError
            Something that is not a descriptor, descriptors of different kinds or parameters,
            ids that are not distinct integers, sequences of another length.
        """
        approximate, candidates = _check_ann_options(approximate, candidates)
        mutual_proximity = _check_flag(mutual_proximity, "mutual_proximity")
        if isinstance(descriptors, ng.Descriptor) or not isinstance(descriptors, Iterable):
            raise RetrievalError("descriptors: expected a sequence of nodalgraph.Descriptor")
        first, n, stacked = _stacked(descriptors)
        ids = _given_ids(model_ids, n)
        paths = _given_texts(paths, n, "paths")
        labels = _given_texts(labels, n, "labels")
        members = _members(first, stacked)
        fusion = plain_value(dict(first.parameters)) if first.kind == "fusion" else None
        order = np.argsort(ids, kind="stable")
        if not np.array_equal(order, np.arange(n)):
            members = [
                dataclasses.replace(m, features=_read_only(m.features[order])) for m in members
            ]
        models = {int(i): (path, label) for i, path, label in zip(ids, paths, labels, strict=True)}
        searcher = cls.__new__(cls)
        searcher._setup(
            first.kind, ids[order], members, fusion, models, approximate, candidates, None
        )
        searcher._mutual = _Spreads(searcher) if mutual_proximity else None
        searcher._index, searcher._owns = None, False
        return searcher

    def _setup(self, kind, ids, members, fusion, models, approximate, candidates, folder) -> None:
        if isinstance(kind, Mapping):
            self.kind = MappingProxyType({m.kind: m.weight for m in members})
        else:
            self.kind = kind
        self.model_ids = _read_only(np.array(ids, dtype=np.int64))
        self.parameters = MappingProxyType({m.kind: m.parameters for m in members})
        self.approximate = approximate
        self.candidates = candidates
        self._members = tuple(members)
        self._models = models
        self._fusion_parameters = fusion
        self._ann = None
        if approximate and len(self.model_ids):
            self._ann = _AnnIndex(self, folder)

    def close(self) -> None:
        """Close the index if this searcher opened it; queries by model id and by descriptor
        go on working, queries by mesh need the index."""
        if self._owns and self._index is not None:
            self._index.close()
            self._index = None

    def __enter__(self) -> Searcher:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __len__(self) -> int:
        return len(self.model_ids)

    def __repr__(self) -> str:
        search = "approximate" if self.approximate else "exact"
        if self.mutual_proximity:
            search += ", mutual proximity"
        return (
            f"Searcher({dict(self.kind) if isinstance(self.kind, Mapping) else self.kind!r}, "
            f"{len(self)} models, {search})"
        )

    @property
    def mutual_proximity(self) -> bool:
        return self._mutual is not None

    # ------------------------------------------------------------------------------------------

    def search(
        self,
        target,
        k: int = 10,
        *,
        include_query: bool = False,
        candidates: int | None = None,
    ) -> QueryResult:
        """The `k` models nearest to `target`, nearest first, ties by model id.

        Parameters
        ----------
        target : int, str, os.PathLike, nodalgraph.Mesh, nodalgraph.Descriptor or Mapping
            A model id of the index (its stored descriptor); a mesh file or a mesh (described
            with `Index.describe`, i.e. exactly with the index's parameters, in the kinds this
            searcher reads only); a descriptor of the searcher's kind and parameters (or a
            ``fusion`` holding the kinds needed as members); or the mapping ``{kind:
            Descriptor}`` that `Index.describe` returns.
        k : int
            At least 1; a `k` beyond the collection returns every model.
        include_query : bool
            For a model id: keep the model itself among the results (by default it is left
            out; other models with the same file content stay).
        candidates : int, optional
            For an approximate searcher: the candidates of this query (default the searcher's
            `candidates`).

        Returns
        -------
        QueryResult

        Raises
        ------
        RetrievalError
            A bad `k` or `include_query`, an id the searcher does not hold, a mesh that cannot be
            loaded or described, a descriptor of another kind or other parameters.
        """
        if isinstance(k, bool | np.bool_) or not isinstance(k, Integral) or k < 1:
            raise RetrievalError(f"k: expected an integer >= 1, got {k!r}")
        if not isinstance(include_query, bool | np.bool_):
            raise RetrievalError(f"include_query: expected True or False, got {include_query!r}")
        k = int(k)
        candidates = (
            self.candidates if candidates is None else _check_ann_options(False, candidates)[1]
        )
        text, features, query_id = self._target(target)
        excluded = None if include_query or query_id is None else query_id
        if self._ann is not None:
            wanted = k + (excluded is not None)
            rows = self._ann.candidates(features, max(candidates, wanted))
        else:
            rows = None
        with np.errstate(over="ignore"):  # an overflow is refused just below
            distances = self._distances(features, rows)
        if not np.isfinite(distances).all():
            raise self._overflow()
        ids = self.model_ids if rows is None else self.model_ids[rows]
        if self._mutual is not None:
            distances = self._mutual.rescaled(features, distances, rows, query_id)
        if excluded is not None:
            keep = ids != excluded
            ids, distances = ids[keep], distances[keep]
        chosen = _nearest(distances, ids, k)
        hits = []
        for rank, position in enumerate(chosen, start=1):
            model_id = int(ids[position])
            path, label = self._models.get(model_id, (None, None))
            hits.append(Hit(rank, model_id, path, label, float(distances[position])))
        kind = dict(self.kind) if isinstance(self.kind, Mapping) else self.kind
        return QueryResult(
            text, kind, k, self._ann is not None, tuple(hits), self._mutual is not None
        )

    def _overflow(self) -> RetrievalError:
        # Both feature matrices are finite: only finite weights whose products overflow make an
        # infinite distance.
        return RetrievalError(
            f"kind: the weights {self._kind_name()} make distances overflow float64; give "
            "smaller weights (only their ratios change the ranking)"
        )

    def _distances(self, features, rows=None) -> np.ndarray:
        """The exact distances of the query to every model (or to the models `rows`)."""
        return self._distance_matrix(features, rows)[0]

    def _distance_matrix(self, features, rows=None) -> np.ndarray:
        """The exact distances of one or more queries (features: one row each, per member) to
        every model (or to the models `rows`), summed over a fusion's members in the order and
        with the operations of `nodalgraph.descriptor_distances`, so that the numbers are its
        own."""
        total = 0
        for member, query_features in zip(self._members, features, strict=True):
            stored = member.features if rows is None else member.features[rows]
            # Both matrices were checked finite when made (`_features`).
            distance = ng.feature_distances(member.kind, query_features, stored, check_finite=False)
            if member.weight is None:
                return distance
            total = total + member.weight * distance / REFERENCE_MEDIANS[member.kind]
        return total

    def _target(self, target):
        """(text, [query features per member], model id or None)."""
        if isinstance(target, bool | np.bool_):
            raise RetrievalError(
                f"target: expected a model id, a mesh file, a mesh or a descriptor, got {target!r}"
            )
        if isinstance(target, Integral):
            return self._model_target(int(target))
        if isinstance(target, str | os.PathLike):
            return str(target), self._describe(target), None
        if isinstance(target, ng.Mesh):
            return "mesh", self._describe(target), None
        if isinstance(target, ng.Descriptor):
            return "descriptor", self._descriptor_features({target.kind: target}), None
        if isinstance(target, Mapping) and all(
            isinstance(value, ng.Descriptor) for value in target.values()
        ):
            return "descriptors", self._descriptor_features(dict(target)), None
        raise RetrievalError(
            "target: expected a model id (int), a mesh file, a nodalgraph.Mesh or a "
            f"nodalgraph.Descriptor, got {type(target).__name__}"
        )

    def _model_target(self, model_id: int):
        position = int(np.searchsorted(self.model_ids, model_id))
        if position == len(self.model_ids) or self.model_ids[position] != model_id:
            if model_id in self._models:
                raise RetrievalError(
                    f"target: model {model_id} has no {self._kind_name()} descriptor (it could "
                    "not be described: see Index.failures()); query another model or its file"
                )
            raise RetrievalError(
                f"target: no model of id {model_id} in this searcher's collection "
                f"({len(self)} models, ids {self.model_ids[:1].tolist()}..."
                f"{self.model_ids[-1:].tolist()})"
            )
        features = [m.features[position : position + 1] for m in self._members]
        path = self._models.get(model_id, (None, None))[0]
        text = f"model {model_id}" + (f" ({path})" if path is not None else "")
        return text, features, model_id

    def _kind_name(self) -> str:
        return repr(self.kind) if isinstance(self.kind, str) else f"fusion {dict(self.kind)}"

    def _describe(self, mesh) -> list:
        if self._index is None:
            raise RetrievalError(
                "target: this searcher has no open index to describe a mesh with (made from "
                "descriptors, or closed); give the mesh's descriptor, or make a searcher of "
                "the index"
            )
        kinds = self._described_kinds()
        try:
            described = self._index.describe(mesh, kinds) if kinds else {}
        except RetrievalError as error:
            message = str(error).removeprefix("mesh: ")
            raise RetrievalError(f"target: {message}") from None
        return self._descriptor_features(described, made_by_index=True)

    def _described_kinds(self) -> set:
        """The kinds of the index's last run a query mesh is described with: the searcher's
        own (a stored fusion, or each member kind), and the last run's fusion for a member kind
        it did not ask for on its own (`_descriptor_features` looks among a fusion's members)."""
        active = {item.kind for item in self._index.parameter_sets() if item.active}
        if self._fusion_parameters is not None:
            needed = {"fusion"}
        else:
            needed = {member.source for member in self._members}
        kinds = needed & active
        if needed - active and "fusion" in active:
            kinds.add("fusion")
        return kinds

    def _descriptor_features(self, given: dict, *, made_by_index: bool = False) -> list:
        """The query's features per member from descriptors by kind, checked against the
        searcher's kinds and parameters: a stored fusion's members come from a ``fusion``
        descriptor of its parameters; another kind from a descriptor of that kind or a fusion's
        member, whichever has the searcher's parameters."""
        if self._fusion_parameters is not None:
            fusion = given.get("fusion")
            if fusion is None or plain_value(dict(fusion.parameters)) != self._fusion_parameters:
                raise self._mismatch("fusion", fusion, made_by_index)
            offered = [[member] for member in fusion.members]
        else:
            offered = []
            for member in self._members:
                found = [d for d in given.values() if d.kind == member.kind]
                found += [
                    m
                    for d in given.values()
                    if d.kind == "fusion"
                    for m in d.members
                    if m.kind == member.kind
                ]
                offered.append(found)
        features = []
        for member, found in zip(self._members, offered, strict=True):
            wanted = plain_value(dict(member.parameters))
            matching = [d for d in found if plain_value(dict(d.parameters)) == wanted]
            if not matching:
                raise self._mismatch(member.kind, found[0] if found else None, made_by_index)
            array = matching[0].arrays[ng.DISTANCE_ARRAYS[member.kind]].reshape(1, -1)
            features.append(_features(member.kind, member.parameters, array, "target"))
        return features

    def _mismatch(self, kind: str, descriptor, made_by_index: bool) -> RetrievalError:
        if kind == "fusion":
            wanted = self._fusion_parameters
        else:
            wanted = plain_value(dict(self.parameters[kind]))
        if descriptor is None:
            found = f"no {kind!r} descriptor"
        else:
            given = plain_value(dict(descriptor.parameters))
            differ = sorted(
                key for key in set(given) | set(wanted) if given.get(key) != wanted.get(key)
            )
            found = f"a {kind!r} descriptor of other parameters ({', '.join(differ)})"
        if made_by_index:
            return RetrievalError(
                f"target: the index's last run describes a mesh with {found} than this "
                "searcher's parameter set; query by model id or by descriptor, or make the "
                "searcher with the last run's parameters (parameters=None)"
            )
        return RetrievalError(
            f"target: this searcher needs a {kind!r} descriptor with parameters {wanted}; got "
            f"{found}: describe the mesh with these parameters (or query by mesh file)"
        )


def _check_flag(value, name: str) -> bool:
    if not isinstance(value, bool | np.bool_):
        raise RetrievalError(f"{name}: expected True or False, got {value!r}")
    return bool(value)


_SPREAD_BLOCK = 256


class _Spreads:
    """Each model's spread of distances to the reference models, for mutual proximity."""

    def __init__(self, searcher: Searcher):
        n = len(searcher.model_ids)
        self._searcher = searcher
        if n <= MP_REFERENCES + 1:
            self.references = np.arange(n)
        else:
            self.references = np.unique(np.linspace(0, n - 1, MP_REFERENCES).round().astype(int))
        means, stds = np.zeros(n), np.zeros(n)
        # In blocks of rows: the distances of each block to the references at once, with the
        # operations of `Searcher._distances`, so that every number is a query's own; the
        # moments as `retrieval.mutual_proximity` takes them (`hubness.moments`).
        for start in range(0, n, _SPREAD_BLOCK):
            rows = np.arange(start, min(n, start + _SPREAD_BLOCK))
            with np.errstate(over="ignore"):  # an overflow is refused just below
                block = self._block_distances(rows)
            if not np.isfinite(block).all():
                raise searcher._overflow()
            for position, row in enumerate(rows):
                values = block[position][self.references != row]
                if values.size:
                    means[row], stds[row] = moments(values)
        self.means, self.stds = means, stds

    def _block_distances(self, rows) -> np.ndarray:
        features = [member.features[rows] for member in self._searcher._members]
        return self._searcher._distance_matrix(features, self.references)

    def _spread(self, features, distances, own_row) -> tuple[float, float]:
        """Mean and population standard deviation of one query's distances to the references,
        its own row left out; `distances` are to every model when given."""
        references = self.references
        if distances is not None and len(references) == len(self._searcher.model_ids):
            values = distances
        else:
            with np.errstate(over="ignore"):
                values = self._searcher._distances(features, references)
            if not np.isfinite(values).all():
                raise self._searcher._overflow()
        if own_row is not None:
            values = values[references != own_row]
        if values.size == 0:
            return 0.0, 0.0
        mean, std = moments(values)
        return float(mean), float(std)

    def rescaled(self, features, distances, rows, query_id) -> np.ndarray:
        """The query's mutual-proximity distances to the models `rows` (all when None)."""
        own = None
        if query_id is not None:
            own = int(np.searchsorted(self._searcher.model_ids, query_id))
        mean, std = self._spread(features, distances if rows is None else None, own)
        chosen = np.arange(len(self.means)) if rows is None else np.asarray(rows)
        rescaled = mutual_proximity_distances(
            distances[None, :],
            np.array([mean]),
            np.array([std]),
            self.means[chosen],
            self.stds[chosen],
        )[0]
        # A model's distance to itself stays 0, as on the diagonal of `mutual_proximity`.
        rescaled[chosen == own] = 0.0
        return rescaled


def _nearest(distances: np.ndarray, ids: np.ndarray, k: int) -> np.ndarray:
    """Positions of the `k` smallest distances, ascending, ties by id: a partition first, so
    that a large collection is not sorted whole; every distance equal to the k-th is kept
    before the final sort, so the ties are broken by id alone."""
    if k < len(distances):
        kth = np.partition(distances, k - 1)[k - 1]
        chosen = np.flatnonzero(distances <= kth)
    else:
        chosen = np.arange(len(distances))
    return chosen[np.lexsort((ids[chosen], distances[chosen]))][:k]


def _given_ids(model_ids, n: int) -> np.ndarray:
    if model_ids is None:
        return np.arange(n, dtype=np.int64)
    if isinstance(model_ids, str | bytes) or not isinstance(model_ids, Iterable):
        raise RetrievalError("model_ids: expected a sequence of distinct integers")
    model_ids = list(model_ids)
    if len(model_ids) != n or not all(
        isinstance(i, Integral) and not isinstance(i, bool | np.bool_) for i in model_ids
    ):
        raise RetrievalError(
            f"model_ids: expected {n} integers (one per descriptor), got {len(model_ids)} items"
        )
    if any(not -(2**63) <= int(i) < 2**63 for i in model_ids):
        raise RetrievalError("model_ids: ids must fit in 64 bits")
    ids = np.array([int(i) for i in model_ids], dtype=np.int64)
    if len(np.unique(ids)) != n:
        raise RetrievalError("model_ids: the ids must be distinct")
    return ids


def _given_texts(values, n: int, name: str) -> list:
    if values is None:
        return [None] * n
    if isinstance(values, str | bytes) or not isinstance(values, Iterable):
        raise RetrievalError(f"{name}: expected a sequence of strings or None")
    values = list(values)
    if len(values) != n or not all(value is None or isinstance(value, str) for value in values):
        raise RetrievalError(f"{name}: expected {n} strings or None (one per descriptor)")
    return values


def query(
    index,
    target,
    *,
    kind="fusion",
    k: int = 10,
    parameters: Mapping | None = None,
    approximate: bool = False,
    include_query: bool = False,
    mutual_proximity: bool = False,
) -> QueryResult:
    """The `k` models of `index` nearest to `target`: a `Searcher` and one `Searcher.search`.

    Parameters
    ----------
    index : Index, str or os.PathLike
    target : int, str, os.PathLike, nodalgraph.Mesh or nodalgraph.Descriptor
    kind, parameters, approximate, mutual_proximity
        As for `Searcher`.
    k, include_query
        As for `Searcher.search`.

    Returns
    -------
    QueryResult

    Raises
    ------
    RetrievalError
        As `Searcher` and `Searcher.search`.
    """
    with Searcher(
        index,
        kind,
        parameters=parameters,
        approximate=approximate,
        mutual_proximity=mutual_proximity,
    ) as searcher:
        return searcher.search(target, k, include_query=include_query)


# ----------------------------------------------------------------------------------------------
# Approximate search


def _check_ann_options(approximate, candidates) -> tuple[bool, int]:
    if not isinstance(approximate, bool | np.bool_):
        raise RetrievalError(f"approximate: expected True or False, got {approximate!r}")
    if candidates is None:
        candidates = ANN_CANDIDATES
    if isinstance(candidates, bool | np.bool_) or not isinstance(candidates, Integral):
        raise RetrievalError(f"candidates: expected an integer >= 1, got {candidates!r}")
    if candidates < 1:
        raise RetrievalError(f"candidates: expected an integer >= 1, got {candidates!r}")
    return bool(approximate), int(candidates)


def _faiss():
    try:
        import faiss
    except ImportError:
        raise RetrievalError(
            "approximate: the approximate search needs faiss; install it with "
            "`pip install nodalgraph[ann]` (faiss-cpu), or search exactly (approximate=False)"
        ) from None
    return faiss


#: Models whose pairwise distances set a fusion's block scales (evenly spaced rows).
_CALIBRATION_ROWS = 64

#: Serialises the building of graphs within a process (faiss's thread setting below is the
#: calling thread's; one build at a time also keeps the memory peak to one graph).
_BUILD_LOCK = threading.Lock()


def _replace(path: Path, data: bytes) -> None:
    """Write `path` through a temporary file in its folder and `os.replace`: a reader or a
    concurrent writer sees the old file or the new one, never a part."""
    handle, partial = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".", suffix=".part")
    try:
        with os.fdopen(handle, "wb") as file:
            file.write(data)
        os.replace(partial, path)
    except BaseException:
        Path(partial).unlink(missing_ok=True)
        raise


def _prune(folder: Path, written: str) -> None:
    """Remove the graphs of `folder` (and their sidecars) beyond the `ANN_KEPT` most recently
    written, `written` (just written) among those kept. Only files named as this module names
    them are touched; one another process removes first, or cannot remove, is left."""
    graphs = []
    for file in folder.glob("*.faiss"):
        if file.stem == written or not re.fullmatch("[0-9a-f]{24}", file.stem):
            continue
        try:
            graphs.append((file.stat().st_mtime_ns, file.name, file))
        except OSError:  # removed meanwhile
            continue
    graphs.sort(reverse=True)
    for _, _, file in graphs[ANN_KEPT - 1 :]:
        try:
            file.unlink(missing_ok=True)
            file.with_suffix(".json").unlink(missing_ok=True)
        except OSError:
            continue


class _AnnIndex:
    """The HNSW graph of a searcher's embedding (see `Searcher`), persisted in `folder` or kept
    in memory (`folder` None)."""

    def __init__(self, searcher: Searcher, folder: Path | None):
        self.faiss = _faiss()
        self.members = searcher._members
        features = [member.features for member in self.members]
        single = len(self.members) == 1 and self.members[0].weight is None
        euclidean = single and ng.DISTANCE_METRICS[self.members[0].kind] != "cityblock"
        self.metric = "l2" if euclidean else "l1"
        self.scales = None if single else self._block_scales(features)
        embedding = self._embed(features)
        self.n = len(embedding)
        key = self._key(searcher, embedding)
        self.graph = None if folder is None else self._read(folder, key, embedding)
        if self.graph is None:
            self.graph = self._build(embedding)
            if folder is not None:
                self._write(folder, key)

    def _blocks(self, features) -> list:
        return [
            np.sqrt(np.maximum(rows, 0.0))
            if ng.DISTANCE_METRICS[member.kind] == "chi_squared"
            else rows
            for member, rows in zip(self.members, features, strict=True)
        ]

    def _block_scales(self, features) -> list:
        """A fusion member's factor in the embedding: its weight over its median, times the
        median ratio of its exact distance to the L1 distance of its block over the pairs of
        `_CALIBRATION_ROWS` models (1 for the L1 kinds), so that each block's L1 distance
        approximates its term of the fusion."""
        import scipy.spatial.distance

        n = len(features[0])
        rows = np.unique(np.linspace(0, n - 1, min(n, _CALIBRATION_ROWS)).astype(int))
        upper = np.triu_indices(len(rows), 1)
        scales = []
        for member, block, exact_features in zip(
            self.members, self._blocks(features), features, strict=True
        ):
            exact = ng.feature_distances(member.kind, exact_features[rows], exact_features[rows])
            embedded = scipy.spatial.distance.cdist(block[rows], block[rows], "cityblock")
            ratio = 1.0
            if len(rows) > 1 and np.median(embedded[upper]) > 0:
                ratio = float(np.median(exact[upper]) / np.median(embedded[upper]))
            scales.append(member.weight / REFERENCE_MEDIANS[member.kind] * ratio)
        return scales

    def _embed(self, features) -> np.ndarray:
        blocks = self._blocks(features)
        if self.scales is not None:
            blocks = [block * scale for block, scale in zip(blocks, self.scales, strict=True)]
        return np.ascontiguousarray(np.hstack(blocks), dtype=np.float32)

    def _key(self, searcher: Searcher, embedding: np.ndarray) -> dict:
        spec = {
            "format": _ANN_FORMAT,
            "faiss": self.faiss.__version__,
            "members": [[m.kind, plain_value(dict(m.parameters)), m.weight] for m in self.members],
            "metric": self.metric,
            "M": ANN_M,
            "ef_construction": ANN_EF_CONSTRUCTION,
        }
        name = hashlib.sha256(json.dumps(spec, sort_keys=True).encode()).hexdigest()[:24]
        data = hashlib.sha256(searcher.model_ids.tobytes() + embedding.tobytes()).hexdigest()
        return {"name": name, "spec": spec, "data": data, "n": self.n}

    def _build(self, embedding: np.ndarray):
        faiss = self.faiss
        metric = faiss.METRIC_L1 if self.metric == "l1" else faiss.METRIC_L2
        graph = faiss.IndexHNSWFlat(embedding.shape[1], ANN_M, metric)
        graph.hnsw.efConstruction = ANN_EF_CONSTRUCTION
        # One thread makes the graph the same on every run (several threads insert in an order
        # that varies). OpenMP's thread count is the calling thread's setting, restored after.
        with _BUILD_LOCK:
            threads = faiss.omp_get_max_threads()
            faiss.omp_set_num_threads(1)
            try:
                graph.add(embedding)
            finally:
                faiss.omp_set_num_threads(threads)
        return graph

    def _read(self, folder: Path, key: dict, embedding: np.ndarray):
        """The stored graph if its sidecar records this very key and the SHA-256 of the bytes
        read, and the graph is an HNSW graph of this metric over this very embedding; None
        otherwise (missing, stale or tampered: it is rebuilt). The SHA-256 only catches damage:
        whoever can write the folder can write a matching pair, so the graph's type, metric and
        stored vectors are checked too (faiss validates the neighbour lists as it reads them);
        then a graph read from the folder can only change which candidates are re-ranked."""
        try:
            recorded = json.loads((folder / f"{key['name']}.json").read_text(encoding="utf-8"))
            data = (folder / f"{key['name']}.faiss").read_bytes()
        except (OSError, ValueError, RecursionError):
            return None
        if not isinstance(recorded, dict) or recorded.get("key") != key:
            return None
        if recorded.get("sha256") != hashlib.sha256(data).hexdigest():
            return None
        try:
            graph = self.faiss.deserialize_index(np.frombuffer(data, dtype=np.uint8))
        except RuntimeError:
            return None
        metric = self.faiss.METRIC_L1 if self.metric == "l1" else self.faiss.METRIC_L2
        if (
            type(graph) is not self.faiss.IndexHNSWFlat
            or graph.metric_type != metric
            or graph.d != embedding.shape[1]
            or graph.ntotal != self.n
            or not np.array_equal(graph.storage.reconstruct_n(0, self.n), embedding)
        ):
            return None
        return graph

    def _write(self, folder: Path, key: dict) -> None:
        data = self.faiss.serialize_index(self.graph).tobytes()
        sidecar = {"key": key, "sha256": hashlib.sha256(data).hexdigest()}
        try:
            folder.mkdir(exist_ok=True)
            _replace(folder / f"{key['name']}.faiss", data)
            _replace(folder / f"{key['name']}.json", json.dumps(sidecar, indent=1).encode())
        except OSError as error:
            warnings.warn(
                f"approximate: cannot keep the approximate index in {str(folder)!r} "
                f"({error.strerror or error}); each searcher builds it again",
                RuntimeWarning,
                stacklevel=4,
            )
            return
        _prune(folder, key["name"])

    def candidates(self, features, count: int) -> np.ndarray | None:
        """The rows of the `count` models nearest to the query in the graph, ascending; None
        when `count` covers the collection (every model is then compared exactly)."""
        if count >= self.n:
            return None
        parameters = self.faiss.SearchParametersHNSW()
        parameters.efSearch = max(ANN_EF_SEARCH, count)
        _, rows = self.graph.search(self._embed(features), count, params=parameters)
        rows = rows[0]
        return np.sort(rows[rows >= 0])
