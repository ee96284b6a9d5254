"""The retrieval measures of several descriptor kinds side by side: tables, JSON and CSV.

`evaluate` ranks the collection once per descriptor kind (each kind's distance matrix through
`retrieval.retrieval_measures`, the Princeton Shape Benchmark measures, Shilane et al. 2004) and
keeps the matrices, so that the plots (`retrieval.plots`) and the HTML report
(`retrieval.report`) show what the numbers come from. The result is a frozen `Evaluation`:

- `Evaluation.format_table`: the terminal table, overall (micro and macro) one row per kind, then
  per class the kinds on adjacent rows (a row per class and kind keeps the table as wide as
  `RetrievalMeasures.format_table`'s for any number of kinds).
- `Evaluation.to_dict` / `write_json`: every measure, overall and per class, JSON-ready.
- `Evaluation.write_csv`: one row per kind and class, then the kind's micro and macro rows.

Files are written through `retrieval.output`: the path is checked before anything is written,
and the file is written whole or not at all.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from .errors import RetrievalError
from .metrics import MEASURE_NAMES, RECALL_LEVELS, Measures, RetrievalMeasures, retrieval_measures
from .output import output_path, written_atomically

__all__ = ["CSV_COLUMNS", "Evaluation", "checked_evaluation", "evaluate"]

_HEADINGS = ("NN", "FT", "ST", "E", "DCG", "mAP")

#: The columns of `Evaluation.write_csv`: the kind, the scope of the row (``class``, ``micro``
#: for all queries, ``macro`` for the mean of the classes), the class (empty on the two overall
#: rows), the number of queries averaged (of classes on the macro row), the six measures, and the
#: interpolated precision at each of the eleven recall levels.
CSV_COLUMNS = (
    ("kind", "scope", "class", "n_queries")
    + MEASURE_NAMES
    + tuple(f"precision_at_recall_{r:.1f}" for r in RECALL_LEVELS)
)


def _read_only(array: np.ndarray) -> np.ndarray:
    array.flags.writeable = False
    return array


@dataclass(frozen=True, eq=False)
class Evaluation:
    """The retrieval measures of one collection under several descriptor kinds.

    Attributes
    ----------
    kinds : tuple of str
        The descriptor kinds, in the order given.
    measures : Mapping
        Kind -> `RetrievalMeasures` (overall, per class, per query). Read-only.
    distances : Mapping
        Kind -> its (n_models, n_models) distance matrix as evaluated (float, read-only).
    labels : ndarray, shape (n_models,)
        The class of each model (read-only).
    queries : ndarray of int
        The models asked for as queries, in the order given (all by default). The evaluated ones
        (classes of two models or more) are ``measures[kind].queries.indices``, the same for
        every kind.
    n_models : int
    """

    kinds: tuple[str, ...]
    measures: Mapping[str, RetrievalMeasures]
    distances: Mapping[str, np.ndarray]
    labels: np.ndarray
    queries: np.ndarray
    n_models: int

    @property
    def classes(self) -> tuple:
        """The evaluated classes in sorted order (the keys of every ``per_class``)."""
        return tuple(self.measures[self.kinds[0]].per_class)

    @property
    def evaluated_queries(self) -> np.ndarray:
        """The queries that have a relevant model, in the order given (read-only)."""
        return self.measures[self.kinds[0]].queries.indices

    def top_k(self, kind: str, k: int) -> np.ndarray:
        """The `k` nearest models of each evaluated query under `kind`, nearest first.

        Ranked as `retrieval_measures` ranks: the query itself left out, equal distances in
        model order (a stable sort).

        Parameters
        ----------
        kind : str
            One of `kinds`.
        k : int
            1 <= k <= n_models - 1.

        Returns
        -------
        ndarray of int, shape (n_evaluated_queries, k)
            Row q: the models ranked first for ``evaluated_queries[q]`` (read-only).

        Raises
        ------
        RetrievalError
            Unknown `kind`, or `k` not an integer in range.
        """
        self._check_kind(kind, "kind")
        if isinstance(k, (bool, np.bool_)) or not isinstance(k, (int, np.integer)):
            raise RetrievalError(f"k must be an integer, got {type(k).__name__} {k!r}")
        if not 1 <= k <= self.n_models - 1:
            raise RetrievalError(
                f"k must be in 1..{self.n_models - 1} (the models besides the query), got {k}"
            )
        queries = self.evaluated_queries
        rows = np.array(self.distances[kind][queries], dtype=float)
        # The query is taken out of its own ranking, whatever its diagonal entry.
        order = np.argsort(rows, axis=1, kind="stable")
        keep = order != queries[:, None]
        ranked = order[keep].reshape(queries.size, self.n_models - 1)
        return _read_only(np.ascontiguousarray(ranked[:, :k]))

    def select(self, kinds) -> Evaluation:
        """The evaluation of some of the kinds only, in the order given.

        Parameters
        ----------
        kinds : sequence of str or None
            Evaluated kinds, each once; None: all, as they are.

        Returns
        -------
        Evaluation

        Raises
        ------
        RetrievalError
            `kinds` empty, a string, not evaluated or repeated.
        """
        if kinds is None:
            return self
        if isinstance(kinds, str) or not isinstance(kinds, Sequence) or not kinds:
            raise RetrievalError(
                f"kinds must be a non-empty list of evaluated kinds {list(self.kinds)}, got "
                f"{kinds!r}"
            )
        unknown = [k for k in kinds if not isinstance(k, str) or k not in self.measures]
        if unknown:
            raise RetrievalError(
                f"kinds {unknown!r} were not evaluated; choose among {list(self.kinds)}"
            )
        if len(set(kinds)) != len(kinds):
            raise RetrievalError(f"kinds repeats a kind: {list(kinds)!r}; give each once")
        return replace(
            self,
            kinds=tuple(kinds),
            measures=MappingProxyType({k: self.measures[k] for k in kinds}),
            distances=MappingProxyType({k: self.distances[k] for k in kinds}),
        )

    def _check_kind(self, kind, argument: str) -> None:
        if not isinstance(kind, str) or kind not in self.measures:
            raise RetrievalError(
                f"{argument} must be one of the evaluated kinds {list(self.kinds)}, got {kind!r}"
            )

    def format_table(self, digits: int = 3) -> str:
        """The terminal table: overall per kind, then per class with the kinds on adjacent rows.

        Parameters
        ----------
        digits : int
            Decimals of each measure (0..10).

        Returns
        -------
        str
            Three blocks: all queries (micro average) one row per kind, the mean of the
            classes (macro) one row per kind, and one row per class and kind; columns NN, FT, ST,
            E, DCG, mAP. Lines end with ``"\\n"``.

        Raises
        ------
        RetrievalError
            `digits` not an integer in 0..10.
        """
        if (
            isinstance(digits, (bool, np.bool_))
            or not isinstance(digits, (int, np.integer))
            or not 0 <= digits <= 10
        ):
            raise RetrievalError(f"digits must be an integer in 0..10, got {digits!r}")
        classes = [str(c) for c in self.classes]
        width_first = max(len(name) for name in classes + ["class"])
        width_kind = max(len(kind) for kind in self.kinds + ("kind",))
        width = max(digits + 2, 4)

        def line(cells: list[str], values) -> str:
            return "  ".join(cells + [value.rjust(width) for value in values]).rstrip() + "\n"

        def numbers(m: Measures) -> list[str]:
            return [f"{getattr(m, name):.{digits}f}" for name in MEASURE_NAMES]

        def rule(text: str) -> str:
            return "-" * max(len(row) for row in text.splitlines()) + "\n"

        first = self.measures[self.kinds[0]]
        blocks = []
        for title, pick, count in (
            (f"All queries (micro average over {first.overall.n_queries})", "overall", "queries"),
            (
                f"Class mean (macro average over {first.class_average.n_queries} classes)",
                "class_average",
                "classes",
            ),
        ):
            header = line([" " * 2 + "kind".ljust(width_kind), count.rjust(7)], _HEADINGS)
            body = "".join(
                line(
                    [" " * 2 + kind.ljust(width_kind), str(getattr(m, pick).n_queries).rjust(7)],
                    numbers(getattr(m, pick)),
                )
                for kind, m in self.measures.items()
            )
            blocks.append(f"{title}\n{header}{rule(header + body)}{body}")

        header = line(
            ["  " + "class".ljust(width_first), "kind".ljust(width_kind), "queries"], _HEADINGS
        )
        body = ""
        for label, name in zip(self.classes, classes, strict=True):
            for i, (kind, m) in enumerate(self.measures.items()):
                per_class = m.per_class[label]
                cells = [
                    "  " + (name if i == 0 else "").ljust(width_first),
                    kind.ljust(width_kind),
                    str(per_class.n_queries).rjust(7),
                ]
                body += line(cells, numbers(per_class))
        blocks.append(f"Per class\n{header}{rule(header + body)}{body}")
        text = "\n".join(blocks)
        if first.excluded_queries.size:
            text += (
                f"({first.excluded_queries.size} queries of single-model classes not evaluated: "
                f"{', '.join(str(c) for c in first.singleton_classes)})\n"
            )
        return text

    def to_dict(self) -> dict[str, Any]:
        """Every measure, overall and per class, of every kind, as plain JSON values.

        Returns
        -------
        dict
            ``kinds``, ``n_models``, ``queries`` (asked), ``evaluated_queries``, ``classes``
            (the labels, strings or integers), ``recall_levels`` and ``measures``: kind ->
            `RetrievalMeasures.to_dict` with the ``per_class`` keys as strings (what JSON
            keeps), in the order of ``classes``. ``json.loads(json.dumps(d)) == d``.
        """
        measures = {}
        for kind, m in self.measures.items():
            values = m.to_dict()
            values["per_class"] = {str(label): v for label, v in values["per_class"].items()}
            values.pop("recall_levels")
            values.pop("n_models")
            measures[kind] = values
        return {
            "kinds": list(self.kinds),
            "n_models": int(self.n_models),
            "queries": [int(i) for i in self.queries],
            "evaluated_queries": [int(i) for i in self.evaluated_queries],
            "classes": [_plain_label(c) for c in self.classes],
            "recall_levels": [float(r) for r in RECALL_LEVELS],
            "measures": measures,
        }

    def csv_rows(self) -> list[dict[str, Any]]:
        """The rows of `write_csv`: per kind, one per class, then ``micro`` and ``macro``.

        Returns
        -------
        list of dict
            Keyed by `CSV_COLUMNS`; numbers as Python floats and ints, the class as its
            label (empty string on the overall rows).
        """
        rows = []
        for kind, m in self.measures.items():
            scoped = [("class", label, measures) for label, measures in m.per_class.items()]
            scoped += [("micro", "", m.overall), ("macro", "", m.class_average)]
            for scope, label, measures in scoped:
                row: dict[str, Any] = {
                    "kind": kind,
                    "scope": scope,
                    "class": _plain_label(label),
                    "n_queries": int(measures.n_queries),
                }
                row.update({name: float(getattr(measures, name)) for name in MEASURE_NAMES})
                curve = [float(p) for p in measures.precision_recall]
                row.update(zip(CSV_COLUMNS[-RECALL_LEVELS.size :], curve, strict=True))
                rows.append(row)
        return rows

    def write_json(self, path) -> Path:
        """Write `to_dict` as a JSON file (indented), whole or not at all.

        Raises
        ------
        RetrievalError
            `path` does not end in ``.json`` or cannot be written (nothing is written then).
        """
        path = output_path(path, [".json"], "Evaluation.write_json")
        text = json.dumps(self.to_dict(), indent=2, allow_nan=False) + "\n"
        with written_atomically(path, "Evaluation.write_json") as partial:
            partial.write_text(text, encoding="utf-8")
        return path

    def write_csv(self, path) -> Path:
        """Write `csv_rows` as a CSV file with the header `CSV_COLUMNS`, whole or not at all.

        Floats are written with Python's shortest round-trip repr: ``float(cell)`` gives back
        the value exactly.

        Raises
        ------
        RetrievalError
            `path` does not end in ``.csv`` or cannot be written (nothing is written then).
        """
        path = output_path(path, [".csv"], "Evaluation.write_csv")
        buffer = io.StringIO()
        writer = csv.DictWriter(buffer, fieldnames=CSV_COLUMNS, lineterminator="\n")
        writer.writeheader()
        writer.writerows(self.csv_rows())
        with written_atomically(path, "Evaluation.write_csv") as partial:
            partial.write_text(buffer.getvalue(), encoding="utf-8")
        return path


def checked_evaluation(evaluation, where: str) -> Evaluation:
    """`evaluation` checked as an `Evaluation`, for the functions that draw or report one.

    Raises
    ------
    RetrievalError
        Anything else, naming `where` and what was received.
    """
    if not isinstance(evaluation, Evaluation):
        raise RetrievalError(
            f"{where}: evaluation must be an Evaluation (from retrieval.evaluate), got "
            f"{type(evaluation).__name__}"
        )
    return evaluation


def _plain_label(label):
    """A class label as a plain Python str or int (labels are one or the other)."""
    if isinstance(label, str):
        return label
    return int(label) if isinstance(label, (int, np.integer)) else str(label)


def evaluate(distances_by_kind: Mapping[str, Any], labels, queries=None) -> Evaluation:
    """The retrieval measures of each descriptor kind's distance matrix, side by side.

    Parameters
    ----------
    distances_by_kind : Mapping of str to array_like
        Descriptor kind (any non-empty name, e.g. ``"shape_dna"``) -> its distance matrix,
        ``d[i, j]`` from query ``i`` to model ``j`` (as `retrieval_measures` takes it). Every
        matrix is over the same models in the same order. The order of the mapping is the order
        of the tables and plots.
    labels : array_like, shape (n_models,)
        The class of each model (strings or integers).
    queries : None, boolean mask or integer indices, optional
        The models evaluated as queries (all by default), each ranked against the whole
        collection (see `retrieval_measures`).

    Returns
    -------
    Evaluation

    Raises
    ------
    RetrievalError
        `distances_by_kind` not a non-empty mapping with string keys, matrices of different
        shapes, or any defect `retrieval_measures` refuses (the message then names the kind).
    """
    if not isinstance(distances_by_kind, Mapping):
        raise RetrievalError(
            "distances_by_kind must be a mapping of descriptor kind -> distance matrix, e.g. "
            f"{{'shape_dna': d}}, got {type(distances_by_kind).__name__}"
        )
    if not distances_by_kind:
        raise RetrievalError(
            "distances_by_kind is empty: give at least one descriptor kind and its matrix"
        )
    bad = [kind for kind in distances_by_kind if not isinstance(kind, str) or not kind.strip()]
    if bad:
        raise RetrievalError(
            f"distances_by_kind keys must be non-empty strings naming the kinds, got {bad[:5]!r}"
        )
    measures = {}
    matrices = {}
    shape = None
    for kind, distances in distances_by_kind.items():
        try:
            given = np.shape(distances)
        except (TypeError, ValueError):  # ragged: retrieval_measures says what is wrong
            given = None
        if shape is not None and given is not None and given != shape:
            first = next(iter(distances_by_kind))
            raise RetrievalError(
                f"distances_by_kind[{kind!r}] has shape {given} but distances_by_kind[{first!r}] "
                f"has shape {shape}: every kind's matrix is over the same models, in one order"
            )
        try:
            measures[kind] = retrieval_measures(distances, labels, queries)
        except RetrievalError as exc:
            message = str(exc)
            if message.startswith("distances"):
                raise RetrievalError(f"distances_by_kind[{kind!r}]: {message}") from None
            raise
        # retrieval_measures has checked it: a real square matrix.
        matrix = np.array(distances, dtype=float)
        shape = matrix.shape
        matrices[kind] = _read_only(matrix)
    label_array = np.array(labels)
    # The queries as retrieval_measures read them (it has checked them).
    if queries is None:
        asked = np.arange(shape[0])
    else:
        given = np.asarray(queries)
        asked = np.flatnonzero(given) if given.dtype.kind == "b" else given.astype(np.int64)
    return Evaluation(
        kinds=tuple(measures),
        measures=MappingProxyType(measures),
        distances=MappingProxyType(matrices),
        labels=_read_only(label_array),
        queries=_read_only(np.array(asked, dtype=np.int64)),
        n_models=int(shape[0]),
    )
