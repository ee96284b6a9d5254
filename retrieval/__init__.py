"""Shape retrieval on top of nodalgraph's descriptors: an index, the retrieval measures
and their evaluation (tables, plots, an HTML report).

Modules
-------
index
    `build_index` describes a folder or a ``labels.csv`` of meshes into one SQLite file
    (incremental, resumable, parallel); `Index` reads its models, labels and descriptors.
query
    `Searcher` holds one descriptor kind of an index in memory and answers nearest-neighbour
    queries (by model id, mesh file, mesh or descriptor; exact, or approximate with faiss);
    `query` is the one-shot form; results are `QueryResult` values (table, JSON).
metrics
    The Princeton Shape Benchmark measures of a distance matrix against class labels
    (`retrieval_measures`).
hubness
    `mutual_proximity`: distances rescaled by each model's spread over the collection, which
    reduces hubs (Schnitzer et al. 2012); evaluated beside the plain distances.
evaluate
    The measures of several descriptor kinds side by side (`evaluate` -> `Evaluation`): the
    terminal table, JSON and CSV.
plots
    PNG pictures: precision-recall curves of several kinds, a distance matrix ordered by class.
report
    A self-contained HTML report (`write_html_report`): the table, the plots, and every query's
    top-k results as thumbnails of the meshes (`render_thumbnail`), wrong classes marked.
parameters
    `parameters.plain_value`: JSON's view of parameters, in which the index stores them and
    queries compare them.
output
    Output paths checked before any work and files written atomically (`nodalgraph.output`
    with `RetrievalError`).
errors
    `RetrievalError`, raised for every bad input of the package.
cli
    The command line ``nodalgraph-retrieval`` (``python -m retrieval``): ``index``, ``query``,
    ``evaluate``, ``info``, ``demo``.
"""

from __future__ import annotations

from .errors import RetrievalError
from .evaluate import Evaluation, evaluate
from .hubness import mutual_proximity
from .index import (
    Failure,
    Index,
    IndexInfo,
    IndexSummary,
    Model,
    ParameterSet,
    build_index,
    mesh_files,
)
from .metrics import (
    RECALL_LEVELS,
    Measures,
    QueryMeasures,
    RetrievalMeasures,
    retrieval_measures,
)
from .plots import plot_distance_matrix, plot_precision_recall
from .query import Hit, QueryResult, Searcher, query
from .report import render_thumbnail, write_html_report

__all__ = [
    "Evaluation",
    "Failure",
    "Hit",
    "Index",
    "IndexInfo",
    "IndexSummary",
    "Model",
    "ParameterSet",
    "RECALL_LEVELS",
    "Measures",
    "QueryMeasures",
    "QueryResult",
    "RetrievalError",
    "RetrievalMeasures",
    "Searcher",
    "build_index",
    "evaluate",
    "mesh_files",
    "mutual_proximity",
    "plot_distance_matrix",
    "plot_precision_recall",
    "query",
    "render_thumbnail",
    "retrieval_measures",
    "write_html_report",
]
