"""``nodalgraph-retrieval`` (or ``python -m retrieval``): index, query, evaluate, info, demo.

One command with five subcommands, each with ``--help``:

``index SOURCE INDEX``
    `retrieval.build_index` of a folder of meshes or of a ``labels.csv`` into the SQLite file
    INDEX (in worker processes, ``--jobs``, or on a Dask cluster, ``--scheduler``); prints the
    summary (computed, skipped, failed, removed, time) and the failures.
``query INDEX (MESH_FILE | --id N)``
    `retrieval.query`: the nearest models by one kind or by a fusion made at query time, exact or
    approximate, as a table or JSON.
``evaluate INDEX``
    The distance matrix of every kind asked (default: every kind the index holds) from the
    stored descriptors, `retrieval.evaluate`: the table on standard output, and on request JSON,
    CSV, PNG plots and the HTML report with thumbnails of the indexed mesh files.
``info INDEX``
    What the index holds (`retrieval.Index.info`), as text or JSON.
``demo``
    Index the built-in synthetic collection, evaluate it and write the table, the plots and the
    HTML report; no data needed.

Exit statuses follow `nodalgraph.cli`: 0 done; 2 and one line on standard error for a bad
argument or for any `RetrievalError` the library raises for it (a missing file, a foreign or
corrupt index, a kind the index does not hold, labels that do not match it); 130 on Ctrl-C.
A model that cannot be described (a broken mesh) is recorded in the index and the run goes on;
``index`` and ``demo`` then exit 1, as long as the index holds such failures for the kinds of
its last run: the index is kept, but those models are missing from every query and evaluation
(``--retry-failures`` describes them again). ``evaluate`` leaves out the models that have no
label or lack a descriptor of a kind asked, with a note on standard error naming them.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path

import nodalgraph as ng
from nodalgraph.cli import (
    Parser,
    RunFailed,
    StagedFolder,
    UsageError,
    command,
    folder_path,
    int_at_least,
)
from nodalgraph.descriptors import FUSION_KINDS, MESH_DEFAULTS

from .evaluate import Evaluation, evaluate
from .hubness import mutual_proximity
from .index import BUSY_TIMEOUT, Failure, Index, Model, build_index
from .output import output_path
from .plots import plot_distance_matrix, plot_precision_recall
from .query import query
from .report import IMAGE_MODES, write_html_report

__all__ = ["PROG", "main"]

PROG = "nodalgraph-retrieval"

#: The kinds ``index`` and ``demo`` describe by default: the fusion and its members, which
#: `build_index` takes from one fusion per model (one spectrum), so that they cost what the
#: fusion alone costs and ``evaluate`` can put the paper's graph descriptor beside the spectral
#: ones and their fusion.
DEFAULT_KINDS = ("fusion", *FUSION_KINDS)

#: The demo's collection: 5 models of each of the 12 classes (a first tier of 4 relevant models
#: per query), at the collection's coarsest resolution (500 vertices asked; the families with
#: limbs and handles get finer grids, up to about 2,000): the coarsest the collection allows, as
#: the demo is meant to end within two minutes on a two-core machine, and the decomposition
#: graphs of 100 eigenfunctions per model are most of its work.
DEMO_PER_CLASS = 5
DEMO_RESOLUTION = 500
DEMO_SEED = 0

#: Failures listed after an ``index`` run; the rest are counted (``info`` has them all).
LISTED_FAILURES = 10


# ----------------------------------------------------------------------------------------------
# Argument types


def _max_vertices(text: str) -> int | None:
    """``--max-vertices``: a positive int, or ``none`` (never simplify)."""
    if text.strip().lower() == "none":
        return None
    return int_at_least(1)(text)


def _seconds(text: str) -> float:
    """A finite positive number of seconds."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not math.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"must be a finite number of seconds > 0, got {text}")
    return value


def _existing_file(text: str) -> Path:
    """A file that exists (an index, a labels CSV)."""
    path = Path(text)
    if not path.is_file():
        what = "is a folder, not a file" if path.is_dir() else "does not exist"
        raise argparse.ArgumentTypeError(f"{text} {what}")
    return path


def _output_file(*suffixes: str):
    """An argparse ``type=`` for a file to write, checked (`retrieval.output`), not written."""

    def parse(text: str) -> Path:
        try:
            return output_path(text, suffixes, PROG, argument="the file")
        except ng.NodalGraphError as exc:
            raise argparse.ArgumentTypeError(str(exc).removeprefix(f"{PROG}: ")) from None

    return parse


def _json_target(text: str) -> Path | str:
    """``--json PATH|-``: a JSON file to write, or ``-`` for standard output."""
    return "-" if text == "-" else _output_file(".json")(text)


def _unique(kinds: list[str] | None) -> tuple[str, ...] | None:
    return None if kinds is None else tuple(dict.fromkeys(kinds))


# ----------------------------------------------------------------------------------------------
# The parser


def _parser() -> Parser:
    parser = Parser(
        prog=PROG,
        description=(
            "Shape retrieval with nodalgraph's descriptors: index a collection of meshes into "
            "one SQLite file, query it, evaluate it against class labels, or run the demo on "
            "the built-in synthetic collection."
        ),
        epilog=f"Run '{PROG} COMMAND --help' for the options of each command.",
    )
    # Not required=True: argparse would then report a missing COMMAND before an unknown option
    # (`nodalgraph-retrieval --bogus` would not name --bogus); `main` checks it after parsing.
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=Parser)
    _index_parser(commands)
    _query_parser(commands)
    _evaluate_parser(commands)
    _info_parser(commands)
    _demo_parser(commands)
    return parser


def _add_kinds_option(parser, default_text: str) -> None:
    """``--kinds KIND ...`` (``index``, ``evaluate``, ``demo``)."""
    parser.add_argument(
        "--kinds",
        nargs="+",
        choices=ng.DESCRIPTOR_KINDS,
        metavar="KIND",
        help=f"descriptor kinds, among {', '.join(ng.DESCRIPTOR_KINDS)} ({default_text})",
    )


def _add_index_argument(parser) -> None:
    """``INDEX``, an existing index file (``query``, ``evaluate``, ``info``)."""
    parser.add_argument("index", metavar="INDEX", type=_existing_file, help="the index file")


def _add_jobs_option(parser, default: int, help_text: str) -> None:
    """``--jobs N``, the worker processes that describe meshes (``index``, ``demo``)."""
    parser.add_argument(
        "--jobs", type=int_at_least(1), default=default, metavar="N", help=help_text
    )


def _add_progress_option(parser) -> None:
    """``--progress`` / ``--no-progress`` (``index``, ``demo``)."""
    parser.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="progress bar on standard error (default: when it is a terminal)",
    )


def _index_parser(commands) -> None:
    parser = commands.add_parser(
        "index",
        help="describe a folder or a labels.csv of meshes into an index file",
        description=(
            "Describe every mesh of SOURCE (a folder, searched recursively for OFF/OBJ/PLY/STL "
            "files, also .gz; or a CSV with columns file and class_name, paths relative to it) "
            "into the SQLite file INDEX. Unchanged files are not described again, an interrupted "
            "run resumes. A mesh that cannot be described is recorded and the run goes on; the "
            "exit status is then 1 (the index is kept)."
        ),
    )
    parser.add_argument("source", metavar="SOURCE", help="folder of meshes, or a labels.csv")
    parser.add_argument("index", metavar="INDEX", help="the index file (created when missing)")
    _add_kinds_option(parser, f"default: {' '.join(DEFAULT_KINDS)}, from one spectrum per mesh")
    _add_jobs_option(parser, 1, "worker processes (1: this one)")
    parser.add_argument(
        "--max-vertices",
        type=_max_vertices,
        default=MESH_DEFAULTS["max_vertices"],
        metavar="N|none",
        help="simplify meshes above N vertices before describing them; none: never "
        f"({MESH_DEFAULTS['max_vertices']})",
    )
    parser.add_argument(
        "--retry-failures",
        action="store_true",
        help="describe again the files that failed in an earlier run",
    )
    parser.add_argument(
        "--keep-missing",
        action="store_true",
        help="keep the models whose file is no longer in SOURCE (default: drop them)",
    )
    _add_progress_option(parser)
    parser.add_argument(
        "--timeout",
        type=_seconds,
        default=BUSY_TIMEOUT,
        metavar="S",
        help=f"seconds to wait for another process writing INDEX ({BUSY_TIMEOUT:g})",
    )
    parser.add_argument(
        "--scheduler",
        metavar="tcp://HOST:PORT",
        help="describe on the Dask cluster of this scheduler (started with 'dask scheduler', "
        "workers with 'dask worker ADDRESS'); leave --jobs at 1",
    )
    parser.set_defaults(run=_run_index)


def _weight(text: str) -> tuple[str, float]:
    """``--fuse KIND=WEIGHT``: a kind other than fusion and a weight that is a finite normal
    float > 0 (as `retrieval.Searcher` and `nodalgraph.describe` take)."""
    kind, equals, weight = text.partition("=")
    kinds = [name for name in ng.DESCRIPTOR_KINDS if name != "fusion"]
    if not equals or kind not in kinds:
        raise argparse.ArgumentTypeError(
            f"expected KIND=WEIGHT with KIND among {', '.join(kinds)}, got {text!r}"
        )
    try:
        value = float(weight)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value >= sys.float_info.min):
        raise argparse.ArgumentTypeError(
            f"the weight of {kind} must be a finite number > 0 (a normal float, at least "
            f"{sys.float_info.min!r}), got {text!r}"
        )
    return kind, value


def _query_parser(commands) -> None:
    parser = commands.add_parser(
        "query",
        help="the models of an index nearest to a mesh file or to one of its models",
        description=(
            "The K models of INDEX nearest to MESH_FILE (described on the fly exactly as the "
            "index's last run described its meshes) or to the model --id N (its stored "
            "descriptor; the model itself is left out), by one descriptor kind or by a fusion of "
            "kinds made now (--fuse), nearest first: a table, or JSON."
        ),
    )
    _add_index_argument(parser)
    parser.add_argument(
        "mesh", metavar="MESH_FILE", nargs="?", type=_existing_file, help="a mesh file to query"
    )
    parser.add_argument("--id", type=int_at_least(0), metavar="N", help="query by model id")
    choice = parser.add_mutually_exclusive_group()
    choice.add_argument(
        "--kind",
        choices=ng.DESCRIPTOR_KINDS,
        metavar="KIND",
        help="the descriptor kind (default: fusion, or the index's only kind)",
    )
    choice.add_argument(
        "--fuse",
        nargs="+",
        type=_weight,
        metavar="KIND=WEIGHT",
        help="a fusion of kinds the index holds: the sum of each kind's distance over its "
        "reference median, times its weight",
    )
    parser.add_argument(
        "-k", "--k", type=int_at_least(1), default=10, metavar="K", help="models returned (10)"
    )
    parser.add_argument(
        "--json",
        type=_json_target,
        metavar="PATH|-",
        help="write the result as JSON to PATH, or to standard output instead of the table (-)",
    )
    parser.add_argument(
        "--approximate",
        action="store_true",
        help="search an HNSW graph of the index (faiss; built beside the index on first use) "
        "and re-rank its candidates exactly",
    )
    parser.add_argument(
        "--mutual-proximity",
        action="store_true",
        help="rank by mutual proximity: each distance rescaled by the query's and the model's "
        "spread of distances over the collection (retrieval.mutual_proximity)",
    )
    parser.set_defaults(run=_run_query)


def _add_report_options(parser) -> None:
    """What ``evaluate`` writes on request: JSON, CSV, the plots, the HTML report."""
    parser.add_argument(
        "--json", type=_output_file(".json"), metavar="PATH", help="every measure, as JSON"
    )
    parser.add_argument(
        "--csv", type=_output_file(".csv"), metavar="PATH", help="one row per kind and class"
    )
    parser.add_argument(
        "--plots",
        type=folder_path,
        metavar="DIR",
        help="folder for precision_recall.png and distance_matrix_<kind>.png",
    )
    parser.add_argument(
        "--html",
        type=_output_file(".html", ".htm"),
        metavar="PATH",
        help="a self-contained HTML report: the table, the plots, each query's top results as "
        "thumbnails of the mesh files",
    )
    parser.add_argument(
        "--top-k",
        type=int_at_least(1),
        metavar="K",
        help="results shown per query in the HTML report (5)",
    )
    parser.add_argument(
        "--html-images",
        choices=IMAGE_MODES,
        default="inline",
        help="the HTML report's pictures: inline, in the one file (default), or folder, as PNG "
        "files in <name>_files/ beside it",
    )


def _evaluate_parser(commands) -> None:
    parser = commands.add_parser(
        "evaluate",
        help="the retrieval measures of an index's descriptors against class labels",
        description=(
            "Rank every model of INDEX against all others with each descriptor kind and measure "
            "the rankings against the class labels (NN, first and second tier, E, DCG, mAP, "
            "precision-recall): the table on standard output, JSON, CSV, plots and an HTML "
            "report on request. Models without a label, or without a descriptor of a kind asked "
            "(failed), are left out, with a note on standard error."
        ),
    )
    _add_index_argument(parser)
    _add_kinds_option(parser, "default: every kind the index holds")
    parser.add_argument(
        "--labels",
        type=_existing_file,
        metavar="CSV",
        help="class labels instead of the index's: a CSV with columns file (relative to the "
        "CSV) and class_name, listing exactly the index's models",
    )
    parser.add_argument(
        "--mutual-proximity",
        action="store_true",
        help="also rank by each kind's mutual proximity, rows KIND+mp: every distance rescaled "
        "by both models' spread of distances over the collection, against hubs (Schnitzer et "
        "al. 2012; retrieval.mutual_proximity)",
    )
    _add_report_options(parser)
    parser.set_defaults(run=_run_evaluate)


def _info_parser(commands) -> None:
    parser = commands.add_parser(
        "info",
        help="what an index holds",
        description="The models, classes, parameter sets and failures of INDEX.",
    )
    _add_index_argument(parser)
    parser.add_argument("--json", action="store_true", help="as JSON on standard output")
    parser.set_defaults(run=_run_info)


def _demo_parser(commands) -> None:
    parser = commands.add_parser(
        "demo",
        help="index and evaluate the built-in synthetic collection",
        description=(
            "Build the built-in synthetic collection (seed 0), index it, evaluate every kind "
            "and write into the folder: the collection (collection/meshes, "
            "collection/labels.csv), its index (index.sqlite), the table (table.txt), "
            "evaluation.json, evaluation.csv, the plots and report.html, all at once when the "
            "run succeeds."
        ),
    )
    parser.add_argument("--out", type=folder_path, default="out", help="output folder (out/)")
    _add_jobs_option(parser, 2, "worker processes describing meshes (2)")
    parser.add_argument(
        "--per-class",
        type=int_at_least(2),
        default=DEMO_PER_CLASS,
        metavar="N",
        help=f"models per class, at least 2 ({DEMO_PER_CLASS})",
    )
    parser.add_argument(
        "--classes",
        nargs="+",
        choices=list(ng.synthetic_classes()),
        metavar="CLASS",
        help=f"which families, among {', '.join(ng.synthetic_classes())} (all)",
    )
    _add_kinds_option(parser, f"default: {' '.join(DEFAULT_KINDS)}")
    _add_progress_option(parser)
    parser.set_defaults(run=_run_demo)


@command(PROG)
def main(argv: list[str] | None = None) -> int:
    """Run one subcommand; see ``nodalgraph-retrieval --help``.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status: 0 done, 1 some models could not be described (``index``, ``demo``:
        the index is kept and says which), 2 a bad argument or input (one line on stderr),
        130 interrupted.
    """
    parser = _parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.error("the following arguments are required: COMMAND")
    return args.run(args)


# ----------------------------------------------------------------------------------------------
# index


def _run_index(args) -> int:
    summary = build_index(
        args.source,
        args.index,
        _unique(args.kinds) or DEFAULT_KINDS,
        jobs=args.jobs,
        max_vertices=args.max_vertices,
        prune=not args.keep_missing,
        retry_failures=args.retry_failures,
        progress=args.progress,
        timeout=args.timeout,
        scheduler=args.scheduler,
    )
    print(summary)
    _list_failures(summary.failures)
    _fail_if_incomplete(summary.path, summary.failures)
    return 0


def _failure_line(failure: Failure) -> str:
    message = " ".join(failure.message.split())
    return f"  failed: {failure.path} ({failure.kind}): {failure.error}: {message}"


def _list_failures(failures) -> None:
    for failure in failures[:LISTED_FAILURES]:
        print(_failure_line(failure))
    if len(failures) > LISTED_FAILURES:
        print(f"  ... and {len(failures) - LISTED_FAILURES} more ({PROG} info shows the counts)")


def _fail_if_incomplete(path: Path, new_failures) -> None:
    """`RunFailed` when the index holds failures for the parameter sets of its last run."""
    with Index(path) as index:
        active = [
            (item.kind, dict(item.requested)) for item in index.parameter_sets() if item.active
        ]
        failures = [f for f in index.failures() if (f.kind, dict(f.parameters)) in active]
        n_models = len(index.models())
    if not failures:
        return
    failed_models = len({failure.model_id for failure in failures})
    earlier = len({f.path for f in failures} - {f.path for f in new_failures})
    if earlier > 0:
        print(
            f"  {earlier} models keep the failures of an earlier run (the same bytes and "
            "parameters); --retry-failures describes them again"
        )
    first = failures[0]
    raise RunFailed(
        f"{failed_models} of {n_models} models could not be described and are left out of "
        f"queries and evaluations (first: {first.path}, {first.kind}: {first.error}: "
        f"{first.message}); the index {path} is kept and records them"
    )


# ----------------------------------------------------------------------------------------------
# query


def _run_query(args) -> int:
    if (args.mesh is None) == (args.id is None):
        raise UsageError(
            "give either MESH_FILE or --id N (a model of the index), "
            + ("not both" if args.mesh is not None else "got neither")
        )
    if args.fuse is not None:
        kinds = [kind for kind, _ in args.fuse]
        repeated = sorted({kind for kind in kinds if kinds.count(kind) > 1})
        if repeated:
            raise UsageError(f"argument --fuse: each kind once, repeated: {', '.join(repeated)}")
        kind = dict(args.fuse)
    with Index(args.index) as index:
        if args.fuse is None:
            kind = args.kind or _default_kind(index)
        result = query(
            index,
            args.id if args.mesh is None else args.mesh,
            kind=kind,
            k=args.k,
            approximate=args.approximate,
            mutual_proximity=args.mutual_proximity,
        )
    if args.json == "-":
        print(json.dumps(result.to_dict(), indent=2, allow_nan=False))
        return 0
    print(result.format_table(), end="")
    if args.json is not None:
        print(f"wrote {result.write_json(args.json)}")
    return 0


def _default_kind(index: Index) -> str:
    """``fusion`` when the index holds it, else its only kind."""
    held = list(dict.fromkeys(item.kind for item in index.parameter_sets()))
    if "fusion" in held:
        return "fusion"
    if len(held) == 1:
        return held[0]
    raise UsageError(
        f"argument --kind: {index.path} holds no fusion, so name one of the kinds it holds: "
        f"{', '.join(held) or 'none'} (or --fuse KIND=WEIGHT ...)"
    )


# ----------------------------------------------------------------------------------------------
# evaluate


def _labels_from_csv(csv_path: Path, models: tuple[Model, ...]) -> dict[int, str | None]:
    """The ``class_name`` of each model from a CSV listing exactly the index's model files."""
    where = f"argument --labels: {csv_path}"
    try:
        with csv_path.open(newline="", encoding="utf-8-sig") as handle:
            reader = csv.DictReader(handle)
            rows = list(reader)
            columns = reader.fieldnames or []
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        reason = getattr(exc, "strerror", None) or exc
        raise UsageError(f"{where}: cannot read it as CSV ({reason})") from None
    missing = [name for name in ("file", "class_name") if name not in columns]
    if missing:
        raise UsageError(f"{where}: needs the columns file and class_name; missing {missing}")
    root = csv_path.resolve().parent
    listed: dict[Path, tuple[str | None, int, str]] = {}
    for number, row in enumerate(rows, start=2):
        name = (row.get("file") or "").strip()
        if not name or None in row:
            raise UsageError(f"{where}: line {number} has no file, or more fields than its header")
        file = (root / name).resolve()
        if file in listed:
            raise UsageError(f"{where}: line {number} lists {name} again (line {listed[file][1]})")
        listed[file] = ((row.get("class_name") or "").strip() or None, number, name)
    files = {model.file.resolve(): model for model in models}
    for model in models:
        if model.file.resolve() not in listed:
            raise UsageError(
                f"{where}: the index's model {model.path} ({model.file}) is not listed; give a "
                "label for every model of the index"
            )
    for file, (_, number, name) in listed.items():
        if file not in files:
            raise UsageError(f"{where}: line {number}: {name} is not a model of the index")
    return {model.id: listed[model.file.resolve()][0] for model in models}


def _evaluation(
    index: Index,
    kinds: tuple[str, ...] | None,
    labels: dict | None = None,
    *,
    with_mutual_proximity: bool = False,
) -> tuple[Evaluation, list[Model]]:
    """The evaluation of the index's stored descriptors, and the models evaluated, in order.

    Every kind is ranked over the same models: those with a label and a descriptor of every
    kind; the others are named on standard error. With `with_mutual_proximity`, each kind is
    followed by ``KIND+mp``: its distances through `retrieval.hubness.mutual_proximity`.
    """
    held = list(dict.fromkeys(item.kind for item in index.parameter_sets() if item.n_descriptors))
    if kinds is None:
        if not held:
            raise UsageError(f"{index.path} holds no descriptors yet; run '{PROG} index' first")
        kinds = tuple(held)
    absent = [kind for kind in kinds if kind not in held]
    if absent:
        raise UsageError(
            f"argument --kinds: {index.path} holds no {absent[0]!r} descriptors (it holds "
            f"{', '.join(held) or 'none'}); index it with --kinds {' '.join(absent)}"
        )
    models = index.models()
    label_of = {model.id: model.label for model in models} if labels is None else labels
    described = {}
    for kind in kinds:
        ids, descriptors = index.descriptors(kind)
        described[kind] = dict(zip(ids.tolist(), descriptors, strict=True))
    failures = {(failure.model_id, failure.kind): failure for failure in index.failures()}
    # The notes follow a successful evaluation, so that an error stays one line.
    notes = []
    unlabelled = [model for model in models if label_of[model.id] is None]
    if unlabelled:
        notes.append(
            f"{len(unlabelled)} of {len(models)} models have no label and are left out of the "
            f"evaluation (first: {unlabelled[0].path})"
        )
    for kind in kinds:
        lacking = [model for model in models if model.id not in described[kind]]
        if lacking:
            first = failures.get((lacking[0].id, kind))
            why = (
                f"{first.error}: {' '.join(first.message.split())}"
                if first is not None
                else f"not described yet; run '{PROG} index' again"
            )
            notes.append(
                f"{len(lacking)} of {len(models)} models have no {kind!r} descriptor and are "
                f"left out of the evaluation (first: {lacking[0].path}: {why})"
            )
    kept = [
        model
        for model in models
        if label_of[model.id] is not None and all(model.id in described[k] for k in kinds)
    ]
    if len(kept) < 2:
        raise UsageError(
            f"{index.path}: {len(kept)} models have a label and every descriptor asked; an "
            "evaluation needs at least two (an index of a folder has no labels: give them with "
            "--labels CSV)"
        )
    distances = {}
    for kind in kinds:
        distances[kind] = ng.descriptor_distances([described[kind][model.id] for model in kept])
        if with_mutual_proximity:
            distances[f"{kind}+mp"] = mutual_proximity(distances[kind])
    evaluation = evaluate(distances, [label_of[model.id] for model in kept])
    for note in notes:
        print(f"{PROG}: note: {note}", file=sys.stderr, flush=True)
    return evaluation, kept


def _write_results(
    evaluation: Evaluation,
    models: list[Model],
    *,
    json_path: Path | None = None,
    csv_path: Path | None = None,
    plots: Path | None = None,
    html: Path | None = None,
    top_k: int | None = None,
    images: str = "inline",
) -> list[Path]:
    """Write the files asked; `plots` is a folder (made if missing). Returns the files."""
    if html is not None:
        absent = [model for model in models if not model.file.is_file()]
        if absent:
            raise UsageError(
                f"argument --html: the report's thumbnails need the indexed mesh files, but "
                f"{len(absent)} are not on this machine (first: {absent[0].file})"
            )
        if top_k is not None and top_k > evaluation.n_models - 1:
            raise UsageError(
                f"argument --top-k: {top_k} results asked, but each query has "
                f"{evaluation.n_models - 1} other models; ask for --top-k "
                f"{evaluation.n_models - 1} or fewer"
            )
    written = []
    if json_path is not None:
        written.append(evaluation.write_json(json_path))
    if csv_path is not None:
        written.append(evaluation.write_csv(csv_path))
    pictures = []
    if plots is not None:
        plots.mkdir(parents=True, exist_ok=True)
        pictures.append(plot_precision_recall(evaluation, plots / "precision_recall.png"))
        for kind in evaluation.kinds:
            pictures.append(
                plot_distance_matrix(
                    evaluation.distances[kind],
                    evaluation.labels,
                    plots / f"distance_matrix_{kind}.png",
                    title=f"{kind} distances, by class",
                )
            )
        written += pictures
    if html is not None:
        written.append(
            write_html_report(
                html,
                evaluation,
                thumbnails=[model.file for model in models],
                names=[model.path for model in models],
                top_k=top_k,
                images=images,
            )
        )
    return written


def _run_evaluate(args) -> int:
    with Index(args.index) as index:
        labels = None if args.labels is None else _labels_from_csv(args.labels, index.models())
        evaluation, models = _evaluation(
            index, _unique(args.kinds), labels, with_mutual_proximity=args.mutual_proximity
        )
    print(evaluation.format_table(), end="")
    options = {
        "json_path": args.json,
        "csv_path": args.csv,
        "html": args.html,
        "images": args.html_images,
    }
    if args.plots is None:
        written = _write_results(evaluation, models, **options, top_k=args.top_k)
    else:
        with StagedFolder(args.plots, "--plots") as staged:
            written = _write_results(
                evaluation, models, **options, plots=staged.path, top_k=args.top_k
            )
        written = [staged.final(path) if _inside(path, staged.path) else path for path in written]
    for path in written:
        print(f"wrote {path}")
    return 0


def _inside(path: Path, folder: Path) -> bool:
    return Path(path).resolve().is_relative_to(folder.resolve())


# ----------------------------------------------------------------------------------------------
# info


def _run_info(args) -> int:
    with Index(args.index) as index:
        info = index.info()
    if args.json:
        print(json.dumps(info.to_dict(), indent=2))
    else:
        print(info.format())
    return 0


# ----------------------------------------------------------------------------------------------
# demo


def _run_demo(args) -> int:
    kinds = _unique(args.kinds) or DEFAULT_KINDS
    collection = ng.synthetic_collection(
        args.per_class,
        random_state=DEMO_SEED,
        classes=args.classes,
        resolution=DEMO_RESOLUTION,
    )
    with StagedFolder(args.out) as staged:
        labels = ng.write_collection(collection, staged.path / "collection")
        summary = build_index(
            labels, staged.path / "index.sqlite", kinds, jobs=args.jobs, progress=args.progress
        )
        print(
            f"indexed {summary.models} models with {', '.join(kinds)}: {summary.computed} "
            f"described, {summary.failed} failed, in {summary.seconds:.1f} s"
        )
        _list_failures(summary.failures)
        with Index(staged.path / "index.sqlite") as index:
            evaluation, models = _evaluation(index, kinds)
        table = staged.path / "table.txt"
        table.write_text(evaluation.format_table())
        written = [
            staged.path / "collection",
            staged.path / "index.sqlite",
            table,
            *_write_results(
                evaluation,
                models,
                json_path=staged.path / "evaluation.json",
                csv_path=staged.path / "evaluation.csv",
                plots=staged.path,
                html=staged.path / "report.html",
            ),
        ]
    # The index records its source folder, which was the staged one: one more run over the
    # collection where it now lies finds every file unchanged and records the new folder.
    index_path = staged.final(written[1])
    build_index(staged.final(labels), index_path, kinds, progress=False)
    print(evaluation.format_table(), end="")
    for path in written:
        print(f"wrote {staged.final(path)}")
    example = staged.final(models[0].file)
    print(f"try: {PROG} info {index_path}")
    shown = "nodal_graph" if "nodal_graph" in kinds else kinds[0]
    print(f"     {PROG} query {index_path} {example} --kind {shown} -k 5")
    _fail_if_incomplete(index_path, summary.failures)
    return 0
