"""Pictures of a retrieval evaluation: precision-recall curves and class-ordered distances.

Both are PNG files drawn on `matplotlib.figure.Figure` objects with the Agg canvas, without
pyplot: no backend is switched and no global figure registry is touched. Each file is written
through `retrieval.output`: the path checked before drawing, the file written whole or not at all.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .errors import RetrievalError
from .evaluate import Evaluation, checked_evaluation
from .metrics import RECALL_LEVELS
from .output import output_path, written_atomically

__all__ = ["plot_distance_matrix", "plot_precision_recall"]

#: Resolution of the pictures (dots per inch).
DPI = 100

#: The distance matrix's colour scale ends at this percentile of the distances between
#: different models (larger ones get the top colour, the colour bar's arrow).
CLIP_PERCENTILE = 95.0


def _save(fig, path: Path, where: str) -> Path:
    with written_atomically(path, where) as partial:
        fig.savefig(partial, dpi=DPI, format="png")
    return path


def _check_title(title, where: str) -> None:
    if title is not None and not isinstance(title, str):
        raise RetrievalError(f"{where}: title must be a string or None, got {type(title).__name__}")


def plot_precision_recall(
    evaluation: Evaluation,
    path,
    *,
    kinds: Sequence[str] | None = None,
    average: str = "micro",
    title: str | None = None,
) -> Path:
    """The 11-point precision-recall curves of several descriptor kinds on one plot (PNG).

    Each curve is the mean interpolated precision at the recall levels 0, 0.1, ..., 1
    (`retrieval.metrics`, TREC's 11-point curve; Manning et al. 2008, Section 8.4); the legend
    gives each kind's mean average precision.

    Parameters
    ----------
    evaluation : Evaluation
    path : str or Path
        The PNG file to write.
    kinds : sequence of str, optional
        Which kinds, in this order (default: all, in the evaluation's order).
    average : {"micro", "macro"}
        Curves over all queries (each weighs the same) or the mean of the classes' curves.
    title : str, optional

    Returns
    -------
    Path

    Raises
    ------
    RetrievalError
        `evaluation` not an `Evaluation`, unknown or repeated kinds, bad `average` or `title`,
        or a path that is not a writable ``.png`` file (nothing is written then).
    """
    where = "plot_precision_recall"
    checked_evaluation(evaluation, where)
    evaluation = evaluation.select(kinds)
    if average not in ("micro", "macro"):
        raise RetrievalError(f"{where}: average must be 'micro' or 'macro', got {average!r}")
    _check_title(title, where)
    path = output_path(path, [".png"], where)

    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.8), layout="constrained")
    ax = fig.add_subplot()
    markers = "osD^v<>ph*"
    for i, (kind, m) in enumerate(evaluation.measures.items()):
        measures = m.overall if average == "micro" else m.class_average
        ax.plot(
            RECALL_LEVELS,
            measures.precision_recall,
            marker=markers[i % len(markers)],
            markersize=4,
            linewidth=1.5,
            label=f"{kind}  (mAP {measures.mean_average_precision:.3f})",
        )
    first = evaluation.measures[evaluation.kinds[0]]
    counted = (
        f"{first.overall.n_queries} queries"
        if average == "micro"
        else f"mean of {first.class_average.n_queries} classes"
    )
    ax.set_title(title if title is not None else f"Precision-recall ({counted})", fontsize=11)
    ax.set_xlabel("recall")
    ax.set_ylabel("interpolated precision")
    ax.set_xlim(0.0, 1.0)
    ax.set_ylim(0.0, 1.03)
    ax.set_xticks(RECALL_LEVELS[::2])
    ax.grid(True, color="0.88", linewidth=0.8)
    ax.legend(loc="lower left", fontsize=9, framealpha=0.9)
    return _save(fig, path, where)


def _class_order(labels, n_models: int, where: str) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """Models sorted by class (stable), each class's first position, and the class names."""
    try:
        if not isinstance(labels, np.ndarray) and np.ndim(labels) == 1:
            # Python values one by one, as retrieval_measures reads them: numpy would turn
            # ['1', 1] into the strings '1', '1' and [1, True] into 1, 1, merging classes.
            items = list(labels)
            types = {
                "bool"
                if isinstance(x, (bool, np.bool_))
                else "str"
                if isinstance(x, str)
                else "int"
                if isinstance(x, (int, np.integer))
                else type(x).__name__
                for x in items
            }
            if len(types) > 1 or "bool" in types:
                raise RetrievalError(
                    f"{where}: labels must be all strings or all integers, got "
                    f"{', '.join(sorted(types))}"
                )
            array = np.empty(len(items), dtype=object)
            array[:] = items
        else:
            array = np.asarray(labels)
    except (TypeError, ValueError) as exc:
        raise RetrievalError(f"{where}: labels must be a 1-D sequence of classes ({exc})") from None
    if array.ndim != 1 or array.shape[0] != n_models:
        raise RetrievalError(
            f"{where}: labels must give one class per row of distances ({n_models}), got shape "
            f"{array.shape}"
        )
    if array.dtype.kind not in "iuUO":
        raise RetrievalError(
            f"{where}: labels must be class names (strings) or integers, got dtype {array.dtype}"
        )
    try:
        classes, codes = np.unique(array, return_inverse=True)
    except TypeError:
        raise RetrievalError(
            f"{where}: labels must be all strings or all integers, got a mix"
        ) from None
    codes = codes.reshape(-1)
    order = np.argsort(codes, kind="stable")
    starts = np.searchsorted(codes[order], np.arange(classes.size))
    return order, starts, [str(c) for c in classes]


def plot_distance_matrix(distances, labels, path, *, title: str | None = None) -> Path:
    """A distance matrix as an image, models ordered by class, class boundaries and names marked.

    A descriptor that separates the classes shows dark blocks on the diagonal (small distances
    within a class) on a light background. Within a class the models keep their order. The
    colour scale runs from 0 to the `CLIP_PERCENTILE` of the distances between different models
    (so that a few outliers do not darken everything else); larger distances take its top
    colour, marked by the colour bar's arrow.

    Parameters
    ----------
    distances : array_like, shape (n_models, n_models)
        Real, non-negative; ``+inf`` and NaN (no distance: `retrieval_measures` reads only the
        queries' rows) are drawn grey.
    labels : array_like, shape (n_models,)
        The class of each model (strings or integers).
    path : str or Path
        The PNG file to write.
    title : str, optional

    Returns
    -------
    Path

    Raises
    ------
    RetrievalError
        `distances` not a real square matrix of at least 2 x 2, or with negative entries;
        `labels` not one class per row; a bad `title`; a path that is not a writable ``.png``
        file (nothing is written then).
    """
    where = "plot_distance_matrix"
    try:
        matrix = np.asarray(distances)
    except (TypeError, ValueError) as exc:
        raise RetrievalError(f"{where}: distances must be a square matrix ({exc})") from None
    if matrix.ndim != 2 or matrix.shape[0] != matrix.shape[1] or matrix.shape[0] < 2:
        raise RetrievalError(
            f"{where}: distances must be a square matrix of at least 2 x 2, got shape "
            f"{matrix.shape}"
        )
    if matrix.dtype.kind not in "iuf":
        raise RetrievalError(f"{where}: distances must be real numbers, got dtype {matrix.dtype}")
    matrix = matrix.astype(float)
    negative = matrix < 0
    if negative.any():
        first = np.argwhere(negative)[0]
        raise RetrievalError(
            f"{where}: distances holds {int(negative.sum())} negative entries, first at "
            f"({first[0]}, {first[1]}); distances are >= 0 (smaller is nearer)"
        )
    n_models = matrix.shape[0]
    order, starts, names = _class_order(labels, n_models, where)
    _check_title(title, where)
    path = output_path(path, [".png"], where)

    from matplotlib import colormaps
    from matplotlib.figure import Figure

    ordered = np.ma.masked_invalid(matrix[np.ix_(order, order)])
    cmap = colormaps["viridis"].with_extremes(bad="0.6")
    fig = Figure(figsize=(7.0, 6.0), layout="constrained")
    ax = fig.add_subplot()
    # The colour scale ends at the 95th percentile of the distances between different models: a
    # few outliers (one class far from all others) would otherwise squeeze every other distance
    # into the dark end, and the blocks of the classes would no longer show.
    off_diagonal = ~np.eye(n_models, dtype=bool)[np.ix_(order, order)]
    finite = ordered.filled(np.nan)[off_diagonal]
    finite = finite[np.isfinite(finite)]
    top = float(np.percentile(finite, CLIP_PERCENTILE)) if finite.size else 0.0
    top = top if top > 0 else (float(finite.max()) if finite.size and finite.max() > 0 else 1.0)
    image = ax.imshow(ordered, cmap=cmap, interpolation="nearest", vmin=0.0, vmax=top)
    extend = "max" if finite.size and finite.max() > top else "neither"
    colorbar = fig.colorbar(image, ax=ax, shrink=0.85, extend=extend)
    colorbar.set_label("distance")
    ends = np.append(starts[1:], n_models)
    for boundary in starts[1:]:
        ax.axhline(boundary - 0.5, color="white", linewidth=1.0)
        ax.axvline(boundary - 0.5, color="white", linewidth=1.0)
    centres = (starts + ends - 1) / 2
    fontsize = 9 if len(names) <= 12 else max(4, int(9 - (len(names) - 12) / 4))
    ax.set_xticks(
        centres, names, rotation=60, ha="right", rotation_mode="anchor", fontsize=fontsize
    )
    ax.set_yticks(centres, names, fontsize=fontsize)
    ax.tick_params(length=0)
    ax.set_title(
        title if title is not None else f"Distances, {n_models} models by class", fontsize=11
    )
    return _save(fig, path, where)
