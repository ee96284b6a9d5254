"""A self-contained HTML report of a retrieval evaluation: tables, plots, and every query's results.

What a researcher looks at to see why a class fails: the measures of every kind (overall and per
class), the precision-recall curves and the class-ordered distance matrices (`retrieval.plots`),
then, class by class, each query beside its top-k results under every kind, as thumbnails of the
meshes, the results of another class than the query's marked (a red frame and "✗ <class>").

One file by default (``images="inline"``): every picture is embedded as a base64
``data:image/png`` URI, so the report can be mailed, archived or opened from anywhere without a
folder beside it, and no request leaves the page (no external style sheet, font or script). Each
distinct picture is embedded once: the first ``<img>`` showing it carries the data URI and an
``id``, every later one names that ``id`` in ``data-picture``, and a three-line inline script
gives those the same ``src`` when the page is read (the browser's image cache is keyed by URL:
the repeats share one image). The file grows with the models shown, not with the places they
appear (``q`` queries, ``K`` kinds and ``k`` results show up to
``q (1 + K k)`` thumbnails but at most ``n_models`` distinct ones). Without script, the tables,
the plots and the first picture of each model still show; the repeats show the model's name.

``images="folder"`` writes the pictures as PNG files into a folder beside the page
(``report.html`` and ``report_files/``) and the page refers to them by relative URLs: a small
page, each picture a file, no script; the folder must travel with the page.

Thumbnails are drawn by the project's renderer (`render_thumbnail`, through
`nodalgraph.render_functions`: upright default view, flat shading, back faces culled), only for
the models the report shows, each once. The report takes, per model, a `Mesh`, a mesh file
(any format `nodalgraph.load_mesh` reads) or a PNG file already rendered (used as it is: a
command line can keep its thumbnails beside an index).
"""

from __future__ import annotations

import base64
import html
import os
import tempfile
import urllib.parse
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from nodalgraph.cli import StagedFolder, UsageError
from nodalgraph.errors import NodalGraphError

from .errors import RetrievalError
from .evaluate import Evaluation, checked_evaluation
from .metrics import MEASURE_NAMES
from .output import output_path, written_atomically
from .plots import plot_distance_matrix, plot_precision_recall

__all__ = ["IMAGE_MODES", "THUMBNAIL_COLOR", "render_thumbnail", "write_html_report"]

#: Where `write_html_report` puts the pictures: in the page, or in a folder beside it.
IMAGE_MODES = ("inline", "folder")

#: The colour of the mesh in a thumbnail (a light steel blue: the flat shading stays visible).
THUMBNAIL_COLOR = "#a9bfd6"

_PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

_HEADINGS = ("NN", "FT", "ST", "E", "DCG", "mAP")

_STYLE = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; margin: 24px; color: #222;
       background: #fff; }
h1 { font-size: 1.5em; margin-bottom: 0.2em; }
h2 { font-size: 1.2em; margin-top: 1.6em; border-bottom: 1px solid #ccc; }
h3 { font-size: 1.0em; margin: 1.2em 0 0.3em; }
p.summary, p.legend { color: #555; }
table.measures { border-collapse: collapse; font-variant-numeric: tabular-nums; margin: 0.5em 0; }
table.measures th, table.measures td { padding: 2px 10px; text-align: right; }
table.measures th { border-bottom: 1px solid #888; }
table.measures td.name, table.measures th.name { text-align: left; }
table.measures tr.first td { border-top: 1px solid #ddd; }
table.measures td.best { font-weight: bold; }
img.plot { max-width: 100%; margin: 4px 12px 4px 0; }
div.plots { display: flex; flex-wrap: wrap; align-items: flex-start; }
div.query { display: flex; align-items: flex-start; gap: 10px; padding: 6px 0;
            border-bottom: 1px solid #eee; }
div.kinds { display: flex; flex-direction: column; gap: 4px; }
div.kind-row { display: flex; align-items: flex-start; gap: 4px; }
div.kind-label { width: 120px; font-size: 12px; color: #444; padding-top: 30px; }
figure.thumb { margin: 0; width: 108px; text-align: center; font-size: 11px; line-height: 1.25;
               border: 3px solid transparent; border-radius: 4px; padding: 2px;
               overflow-wrap: anywhere; }
figure.thumb figcaption { min-height: 3.8em; }
figure.thumb img { width: 100px; height: 100px; display: block; margin: 0 auto; }
figure.thumb img:not([src]) { background: #f2f2f2; color: #777; }
figure.thumb div.placeholder { width: 100px; height: 100px; margin: 0 auto; background: #f2f2f2;
                               display: flex; align-items: center; justify-content: center;
                               color: #999; }
figure.query-model { border-color: #555; }
figure.result.right { border-color: #4a9a5a; }
figure.result.wrong { border-color: #d62728; background: #fdeaea; }
span.wrong-mark { color: #d62728; font-weight: bold; }
"""


def render_thumbnail(mesh, path, *, size: float = 1.0, view=None) -> Path:
    """A small picture of a mesh (PNG), drawn by the project's renderer.

    The mesh in one colour (`THUMBNAIL_COLOR`), flat-shaded, from the renderer's default upright
    view: `nodalgraph.render_functions` of a constant function, without nodal lines.

    Parameters
    ----------
    mesh : nodalgraph.Mesh
    path : str or Path
        The PNG file to write.
    size : float
        Inches at 100 dpi (1.0: a 100 x 100 pixel picture).
    view : None or (elevation, azimuth)
        As `nodalgraph.render_functions`.

    Returns
    -------
    Path

    Raises
    ------
    RetrievalError
        `mesh` not a Mesh, a bad `size` or `view`, or a path that is not a writable ``.png``
        file (the renderer's message; nothing is written then).
    """
    import matplotlib.colors

    from nodalgraph import Mesh, render_functions

    where = "render_thumbnail"
    if not isinstance(mesh, Mesh):
        raise RetrievalError(f"{where}: mesh must be a nodalgraph.Mesh, got {type(mesh).__name__}")
    path = output_path(path, [".png"], where)
    one_colour = matplotlib.colors.ListedColormap([THUMBNAIL_COLOR])
    try:
        return render_functions(
            mesh,
            np.zeros(mesh.n_vertices),
            path,
            size=size,
            view=view,
            cmap=one_colour,
            nodal_lines=False,
        )
    except NodalGraphError as exc:
        raise RetrievalError(f"{where}: {exc}") from None


class _Pictures:
    """The ``<img>`` attributes that show each picture, every distinct one stored once.

    ``inline``: the first place a picture appears gets ``id`` and the data URI, later places
    ``data-picture`` naming that id (`_COPY_SOURCES` fills them in). ``folder``: every place gets
    the relative URL (`url_prefix` + name) of the picture's file, kept in `files` to write.
    """

    def __init__(self, images: str, url_prefix: str):
        self.images, self.url_prefix = images, url_prefix
        self.references: dict[bytes, str] = {}
        self.files: dict[str, bytes] = {}  # folder: file name -> PNG, to write
        self.repeated = False

    def attributes(self, png: bytes, name: str) -> str:
        """`png` shown here; `name` (a safe file name stem) names its file or id the first time."""
        reference = self.references.get(png)
        if self.images == "folder":
            if reference is None:
                self.files[f"{name}.png"] = png
                reference = self.references[png] = self.url_prefix + f"{name}.png"
            return f'src="{html.escape(reference)}"'
        if reference is not None:
            self.repeated = True
            return f'data-picture="{reference}"'
        self.references[png] = f"picture-{name}"
        uri = "data:image/png;base64," + base64.b64encode(png).decode("ascii")
        return f'id="picture-{name}" src="{uri}"'


# Run where it stands, at the end of the body, before the page's load event: every image then
# loads as part of the page. A data URI read back from ``src`` is the same URL, decoded once.
_COPY_SOURCES = """<script>
for (const img of document.querySelectorAll("img[data-picture]")) {
  img.src = document.getElementById(img.dataset.picture).src;
}
</script>
"""


def _check_thumbnails(thumbnails, n_models: int, where: str) -> list | None:
    """Each entry a Mesh, an existing mesh file or an existing PNG file; None: no pictures."""
    from nodalgraph import Mesh

    if thumbnails is None:
        return None
    if isinstance(thumbnails, np.ndarray) and thumbnails.ndim == 1:
        thumbnails = thumbnails.tolist()
    if isinstance(thumbnails, (str, bytes, os.PathLike)) or not isinstance(thumbnails, Sequence):
        raise RetrievalError(
            f"{where}: thumbnails must be a list of {n_models} entries (a Mesh, a mesh file or a "
            f"PNG file per model), got {type(thumbnails).__name__}"
        )
    if len(thumbnails) != n_models:
        raise RetrievalError(
            f"{where}: thumbnails has {len(thumbnails)} entries but the evaluation has "
            f"{n_models} models: give one per model, in the order of the distance matrices"
        )
    checked = []
    for i, entry in enumerate(thumbnails):
        if isinstance(entry, Mesh):
            checked.append(entry)
            continue
        if isinstance(entry, bytes) or not isinstance(entry, (str, os.PathLike)):
            raise RetrievalError(
                f"{where}: thumbnails[{i}] must be a nodalgraph.Mesh or the path of a mesh or "
                f"PNG file, got {type(entry).__name__}"
            )
        entry = Path(entry)
        if not entry.is_file():
            raise RetrievalError(
                f"{where}: thumbnails[{i}] {str(entry)!r} is not a file; give an existing mesh "
                "or PNG file"
            )
        checked.append(entry)
    return checked


def _check_names(names, n_models: int, where: str) -> list[str]:
    if names is None:
        return [f"model {i}" for i in range(n_models)]
    if isinstance(names, np.ndarray) and names.ndim == 1 and names.dtype.kind == "U":
        names = names.tolist()
    if (
        isinstance(names, (str, bytes))
        or not isinstance(names, Sequence)
        or len(names) != n_models
        or not all(isinstance(name, str) for name in names)
    ):
        raise RetrievalError(
            f"{where}: names must be a list of {n_models} strings, one per model, got {names!r:.80}"
        )
    return list(names)


def _thumbnail_png(entry, index: int, folder: Path, size: float, where: str) -> bytes:
    """The PNG bytes of one model's thumbnail (rendered, or read from a PNG file)."""
    from nodalgraph import load_mesh

    if isinstance(entry, Path) and entry.suffix.lower() == ".png":
        data = entry.read_bytes()
        if not data.startswith(_PNG_SIGNATURE):
            raise RetrievalError(
                f"{where}: thumbnails[{index}] {str(entry)!r} is not a PNG file (no PNG "
                "signature); give a PNG or a mesh file"
            )
        return data
    if isinstance(entry, Path):
        try:
            entry = load_mesh(entry)
        except NodalGraphError as exc:
            raise RetrievalError(f"{where}: thumbnails[{index}]: {exc}") from None
    target = folder / f"thumbnail_{index}.png"
    render_thumbnail(entry, target, size=size)
    return target.read_bytes()


def _measure_cells(m, best: dict[str, float] | None = None) -> str:
    cells = []
    for name in MEASURE_NAMES:
        value = getattr(m, name)
        mark = ' class="best"' if best is not None and value == best[name] else ""
        cells.append(f"<td{mark}>{value:.3f}</td>")
    return "".join(cells)


def _tables(evaluation: Evaluation, kinds: list[str]) -> str:
    escape = html.escape
    head = "".join(f"<th>{h}</th>" for h in _HEADINGS)
    parts = []
    for title, pick, count in (
        ("All queries (micro average)", "overall", "queries"),
        ("Mean of the classes (macro average)", "class_average", "classes"),
    ):
        chosen = [getattr(evaluation.measures[kind], pick) for kind in kinds]
        best = {name: max(getattr(m, name) for m in chosen) for name in MEASURE_NAMES}
        rows = "".join(
            f'<tr><td class="name">{escape(kind)}</td><td>{m.n_queries}</td>'
            f"{_measure_cells(m, best if len(kinds) > 1 else None)}</tr>"
            for kind, m in zip(kinds, chosen, strict=True)
        )
        parts.append(
            f"<h3>{title}</h3>\n"
            f'<table class="measures {pick}"><tr><th class="name">kind</th><th>{count}</th>'
            f"{head}</tr>{rows}</table>"
        )
    rows = []
    for label in evaluation.classes:
        for i, kind in enumerate(kinds):
            m = evaluation.measures[kind].per_class[label]
            name = escape(str(label)) if i == 0 else ""
            rows.append(
                f'<tr class="{"first" if i == 0 else "next"}"><td class="name">{name}</td>'
                f'<td class="name">{escape(kind)}</td><td>{m.n_queries}</td>'
                f"{_measure_cells(m)}</tr>"
            )
    parts.append(
        "<h3>Per class</h3>\n"
        '<table class="measures per-class"><tr><th class="name">class</th>'
        f'<th class="name">kind</th><th>queries</th>{head}</tr>{"".join(rows)}</table>'
    )
    return "\n".join(parts)


def _figure(image: str | None, name: str, lines: list[str], css: str, data: dict) -> str:
    """One thumbnail (`image`: its ``<img>`` attributes) with its caption (`lines` already
    escaped), `data` as data-* attributes."""
    escape = html.escape
    attributes = "".join(f' data-{key}="{escape(str(value))}"' for key, value in data.items())
    picture = (
        f'<img {image} alt="{escape(name)}" width="100" height="100">'
        if image is not None
        else '<div class="placeholder">no picture</div>'
    )
    caption = "<br>".join(lines)
    return (
        f'<figure class="thumb {css}"{attributes}>{picture}'
        f"<figcaption>{caption}</figcaption></figure>"
    )


def write_html_report(
    path,
    evaluation: Evaluation,
    *,
    thumbnails: Sequence | None = None,
    names: Sequence[str] | None = None,
    top_k: int | None = None,
    kinds: Sequence[str] | None = None,
    queries=None,
    title: str = "Retrieval evaluation",
    thumbnail_size: float = 1.0,
    images: str = "inline",
) -> Path:
    """Write the HTML report of an evaluation: one self-contained file, or a page and its pictures.

    Parameters
    ----------
    path : str or Path
        The file to write (``.html`` or ``.htm``).
    evaluation : Evaluation
    thumbnails : sequence, optional
        One entry per model, in the order of the distance matrices: a `nodalgraph.Mesh`, the
        path of a mesh file (read with `nodalgraph.load_mesh`), or the path of a PNG file (used as
        it is). Only the shown models are drawn or read. None: captions without pictures.
    names : sequence of str, optional
        A name per model for the captions (default ``"model <i>"``).
    top_k : int, optional
        How many results to show per query and kind, 1..n_models - 1 (default: 5, or
        n_models - 1 in a smaller collection).
    kinds : sequence of str, optional
        Which kinds, in this order (default: all).
    queries : array_like of int, optional
        The queries to show, by model index (default: every evaluated query); each must be an
        evaluated query of `evaluation`.
    title : str
    thumbnail_size : float
        Inches at 100 dpi of each rendered thumbnail (`render_thumbnail`).
    images : {"inline", "folder"}
        ``"inline"``: one self-contained file, every distinct picture embedded once as a data URI
        (the module docstring says how). ``"folder"``: the pictures as PNG files in the folder
        ``<name>_files`` beside the page (``report.html``: ``report_files/``; files of the same
        names are replaced, others kept), the page referring to them by relative URLs.

    Returns
    -------
    Path

    Raises
    ------
    RetrievalError
        `evaluation` not an `Evaluation`; `thumbnails` or `names` not one per model, a
        thumbnail that is not a Mesh or an existing file, a mesh file that does not load, a
        ``.png`` entry that is not a PNG; `top_k`, `kinds`, `queries`, `title` or
        `thumbnail_size` out of range; `images` not one of `IMAGE_MODES`, or its folder an
        existing file; a path that is not a writable ``.html`` file. Checked
        before anything is drawn; nothing is written on failure.
    """
    where = "write_html_report"
    checked_evaluation(evaluation, where)
    n_models = evaluation.n_models
    path = output_path(path, [".html", ".htm"], where)
    entries = _check_thumbnails(thumbnails, n_models, where)
    model_names = _check_names(names, n_models, where)
    evaluation = evaluation.select(kinds)
    kinds = list(evaluation.kinds)
    if top_k is None:
        top_k = min(5, n_models - 1)
    if (
        isinstance(top_k, (bool, np.bool_))
        or not isinstance(top_k, (int, np.integer))
        or not 1 <= top_k <= n_models - 1
    ):
        raise RetrievalError(
            f"{where}: top_k must be an integer in 1..{n_models - 1} (the models besides the "
            f"query), got {top_k!r}"
        )
    if not isinstance(title, str):
        raise RetrievalError(f"{where}: title must be a string, got {type(title).__name__}")
    if (
        isinstance(thumbnail_size, (bool, np.bool_))
        or not isinstance(thumbnail_size, (int, float, np.integer, np.floating))
        or not 0 < float(thumbnail_size) <= 10
    ):
        raise RetrievalError(
            f"{where}: thumbnail_size must be a number of inches in (0, 10], got {thumbnail_size!r}"
        )
    if not isinstance(images, str) or images not in IMAGE_MODES:
        raise RetrievalError(
            f"{where}: images must be 'inline' (one file) or 'folder' (the pictures in a "
            f"folder beside the page), got {images!r:.80}"
        )
    files = path.with_name(path.stem + "_files")
    if images == "folder" and files.exists() and not files.is_dir():
        raise RetrievalError(
            f"{where}: images='folder' writes the pictures into {str(files)!r}, which is a file; "
            "remove it or choose another path"
        )
    # The pictures move into an existing folder after the page is written: check it can take them.
    if images == "folder" and files.is_dir() and not os.access(files, os.W_OK | os.X_OK):
        raise RetrievalError(
            f"{where}: images='folder' writes the pictures into {str(files)!r}, which cannot be "
            "written into; change its permissions or choose another path"
        )
    evaluated = evaluation.evaluated_queries
    position = {int(q): i for i, q in enumerate(evaluated)}
    shown = _shown_queries(queries, position, where)

    labels = evaluation.labels
    rankings = {kind: evaluation.top_k(kind, int(top_k)) for kind in kinds}
    needed = sorted(
        set(shown) | {int(j) for kind in kinds for q in shown for j in rankings[kind][position[q]]}
    )
    with tempfile.TemporaryDirectory(prefix="nodalgraph-report-") as scratch:
        folder = Path(scratch)
        pngs = {}
        if entries is not None:
            for index in needed:
                pngs[index] = _thumbnail_png(
                    entries[index], index, folder, float(thumbnail_size), where
                )
        plot_precision_recall(evaluation, folder / "precision_recall.png", kinds=kinds)
        plots = [
            (
                "Precision-recall curves",
                "precision-recall",
                (folder / "precision_recall.png").read_bytes(),
            )
        ]
        for i, kind in enumerate(kinds):
            target = folder / f"distances_{i}.png"
            plot_distance_matrix(
                evaluation.distances[kind],
                labels,
                target,
                title=f"{kind}: distances, {n_models} models by class",
            )
            plots.append((f"Distance matrix of {kind}", f"distances-{i}", target.read_bytes()))

    escape = html.escape
    first = evaluation.measures[kinds[0]]
    summary = (
        f"{n_models} models, {len(evaluation.classes)} classes, "
        f"{first.overall.n_queries} evaluated queries; kinds: "
        f"{', '.join(escape(k) for k in kinds)}."
    )
    if first.excluded_queries.size:
        summary += (
            f" {first.excluded_queries.size} queries of single-model classes are not evaluated."
        )
    pictures = _Pictures(images, urllib.parse.quote(files.name) + "/")

    def thumbnail(index: int) -> str | None:
        png = pngs.get(index)
        return None if png is None else pictures.attributes(png, f"model-{index}")

    plot_html = "".join(
        f'<img class="plot" {pictures.attributes(png, name)} alt="{escape(alt)}">'
        for alt, name, png in plots
    )

    blocks = []
    by_class: dict = {}
    for q in shown:
        by_class.setdefault(_label(labels, q), []).append(q)
    classes = sorted(by_class)
    anchors = {label: f"class-{i}" for i, label in enumerate(classes)}
    # The classes that fail first: by the first kind's first tier, then by name.
    worst = sorted(
        classes, key=lambda c: (evaluation.measures[kinds[0]].per_class[c].first_tier, c)
    )
    navigation = ", ".join(
        f'<a href="#{anchors[c]}">{escape(str(c))}</a> '
        f"{evaluation.measures[kinds[0]].per_class[c].first_tier:.3f}"
        for c in worst
    )
    for label in classes:
        tiers = " · ".join(
            f"{escape(kind)} FT {evaluation.measures[kind].per_class[label].first_tier:.3f}"
            for kind in kinds
        )
        blocks.append(
            f'<h3 id="{anchors[label]}">{escape(str(label))} <small>({tiers})</small></h3>'
        )
        for q in by_class[label]:
            query_figure = _figure(
                thumbnail(q),
                model_names[q],
                [f"<b>{escape(model_names[q])}</b>", escape(str(label))],
                "query-model",
                {"model": q, "class": label},
            )
            rows = []
            for kind in kinds:
                per_query = evaluation.measures[kind].queries
                p = position[q]
                nearest = "✓" if per_query.nearest_neighbor[p] == 1 else "✗"
                results = []
                for rank, j in enumerate(rankings[kind][p], start=1):
                    j = int(j)
                    wrong = labels[j] != labels[q]
                    lines = [
                        f"{rank}. {escape(model_names[j])}",
                        f"d = {evaluation.distances[kind][q, j]:.4g}",
                    ]
                    if wrong:
                        lines.append(f'<span class="wrong-mark">✗ {escape(str(labels[j]))}</span>')
                    results.append(
                        _figure(
                            thumbnail(j),
                            model_names[j],
                            lines,
                            "result wrong" if wrong else "result right",
                            {
                                "kind": kind,
                                "query": q,
                                "rank": rank,
                                "model": j,
                                "class": labels[j],
                                "wrong": "true" if wrong else "false",
                            },
                        )
                    )
                rows.append(
                    f'<div class="kind-row" data-kind="{escape(kind)}"><div class="kind-label">'
                    f"<b>{escape(kind)}</b><br>AP {per_query.average_precision[p]:.3f}<br>"
                    f"NN {nearest} · FT {per_query.first_tier[p]:.2f}</div>{''.join(results)}</div>"
                )
            blocks.append(
                f'<div class="query" id="query-{q}" data-query="{q}">{query_figure}'
                f'<div class="kinds">{"".join(rows)}</div></div>'
            )

    document = f"""<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{escape(title)}</title>
<style>{_STYLE}</style>
</head>
<body>
<h1>{escape(title)}</h1>
<p class="summary">{summary}</p>
<h2>Measures</h2>
<p class="legend">NN nearest neighbour, FT first tier, ST second tier, E E-measure (first 32
results), DCG discounted cumulative gain, mAP mean average precision (Shilane et al. 2004, the
Princeton Shape Benchmark); the best kind of each column in bold.</p>
{_tables(evaluation, kinds)}
<h2>Plots</h2>
<div class="plots">{plot_html}</div>
<h2>Queries and their top {int(top_k)} results</h2>
<p class="legend">Each query (dark frame) with its nearest models under each kind, nearest first;
a green frame: same class as the query; a <span class="wrong-mark">red frame and ✗ class</span>:
another class.</p>
<p class="legend">Classes, worst first (first tier of {escape(kinds[0])}): {navigation}.</p>
{chr(10).join(blocks)}
{_COPY_SOURCES if pictures.repeated else ""}</body>
</html>
"""
    if images == "inline":
        with written_atomically(path, where) as partial:
            partial.write_text(document, encoding="utf-8")
        return path
    try:
        with StagedFolder(files, f"{where}: the pictures' folder") as staged:
            for name, png in pictures.files.items():
                (staged.path / name).write_bytes(png)
            with written_atomically(path, where) as partial:
                partial.write_text(document, encoding="utf-8")
    except UsageError as exc:
        raise RetrievalError(str(exc)) from None
    return path


def _label(labels: np.ndarray, index: int):
    """The class of a model as a plain Python str or int (the keys of ``per_class``)."""
    return labels[index : index + 1].tolist()[0]


def _shown_queries(queries, position: dict[int, int], where: str) -> list[int]:
    if queries is None:
        return list(position)
    try:
        array = np.asarray(queries)
    except (TypeError, ValueError) as exc:
        raise RetrievalError(f"{where}: queries must be model indices ({exc})") from None
    if array.ndim != 1 or array.size == 0 or array.dtype.kind not in "iu":
        raise RetrievalError(
            f"{where}: queries must be a non-empty 1-D list of model indices, got {queries!r:.80}"
        )
    unknown = [int(q) for q in array if int(q) not in position]
    if unknown:
        raise RetrievalError(
            f"{where}: queries {unknown[:5]} are not evaluated queries of the evaluation; "
            f"choose among {sorted(position)[:10]}{' ...' if len(position) > 10 else ''}"
        )
    if len(set(array.tolist())) != array.size:
        raise RetrievalError(f"{where}: queries repeats a model; give each once")
    return [int(q) for q in array]
