"""Nodal-domain segmentations against the human segmentations of the Princeton benchmark.

Chen, Golovinskiy, Funkhouser 2009: 380 models, each with several human segmentations (one label
per face). A method's score on a model is its distance to each human segmentation, averaged; a
class's score averages its models, the overall score all models.
"""

from __future__ import annotations

import csv
import gzip
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..baselines import kmeans_segmentation
from ..composition import protrusion_composition
from ..errors import MeshError, NodalError
from ..mesh import Mesh
from ..mesh_io import load_mesh
from ..nodal import nodal_domains
from ..segmentation_metrics import rand_index, segmentation_errors
from ._data import cached_eigenpairs, checked_kinds, data_root, read_only, save_figure
from .failures import attempt, format_failures


@dataclass(frozen=True)
class PSBModel:
    """One benchmark model: where its mesh and its human segmentations lie.

    Attributes
    ----------
    model_id : int
    class_name : str
    mesh_path : Path
    segmentation_paths : tuple of Path
        ``segmentations/<id>/<id>_<k>.seg.gz``, in ascending ``k``.
    """

    model_id: int
    class_name: str
    mesh_path: Path
    segmentation_paths: tuple

    def load_mesh(self) -> Mesh:
        """The model's mesh (`ng.load_mesh`)."""
        return load_mesh(self.mesh_path)

    def load_segmentations(self, n_faces: int | None = None) -> list[np.ndarray]:
        """Every human segmentation, one label per face (`read_segmentation`).

        Parameters
        ----------
        n_faces : int, optional
            The mesh's face count, checked against each file when given.

        Returns
        -------
        list of ndarray of int64

        Raises
        ------
        MeshError
            As `read_segmentation`.
        """
        return [read_segmentation(path, n_faces) for path in self.segmentation_paths]


def read_segmentation(path, n_faces: int | None = None) -> np.ndarray:
    """A ``.seg`` or ``.seg.gz`` file: one integer segment label per face, one per line.

    Parameters
    ----------
    path : str or os.PathLike
    n_faces : int, optional
        The mesh's face count, checked when given.

    Returns
    -------
    ndarray of int64, shape (n_faces,)

    Raises
    ------
    MeshError
        A bad `path` or `n_faces`, an unreadable or empty file, a line holding other than one
        integer, or a count different from `n_faces`.
    """
    if isinstance(path, bytes) or not isinstance(path, (str, os.PathLike)):
        raise MeshError(
            f"read_segmentation: path must be a str or os.PathLike, got {type(path).__name__}"
        )
    if n_faces is not None and (
        isinstance(n_faces, (bool, np.bool_))
        or not isinstance(n_faces, (int, np.integer))
        or n_faces < 1
    ):
        raise MeshError(
            f"read_segmentation: n_faces must be None or an integer >= 1, got {n_faces!r}"
        )
    path = Path(path)
    try:
        data = path.read_bytes()
        if path.suffix == ".gz":
            data = gzip.decompress(data)
        lines = [line.split() for line in data.splitlines()]
    except (OSError, EOFError, ValueError) as exc:
        raise MeshError(
            f"read_segmentation: path {path}: not a readable segmentation file ({exc})"
        ) from None
    lines = [tokens for tokens in lines if tokens]
    bad = [i for i, tokens in enumerate(lines) if len(tokens) != 1]
    if bad:
        raise MeshError(
            f"read_segmentation: path {path}: {len(bad)} lines hold other than one label, e.g. "
            f"line {bad[0] + 1}: {b' '.join(lines[bad[0]])[:40]!r}; the file has one integer per "
            "face, one a line"
        )
    try:
        labels = np.array([int(tokens[0]) for tokens in lines], dtype=np.int64)
    except (ValueError, OverflowError) as exc:
        raise MeshError(
            f"read_segmentation: path {path}: a label is not an integer of 64 bits ({exc})"
        ) from None
    if labels.size == 0:
        raise MeshError(f"read_segmentation: path {path}: no labels; the file is empty")
    if n_faces is not None and labels.size != n_faces:
        raise MeshError(
            f"read_segmentation: path {path}: {labels.size} labels for a mesh of {n_faces} faces; "
            "the segmentation belongs to another mesh"
        )
    return labels


def load_psb(root=None, classes=None, limit_per_class: int | None = None) -> list[PSBModel]:
    """The models of the benchmark folder ``psb_segmentation_dev/`` (its ``labels.csv``).

    Parameters
    ----------
    root : str or os.PathLike, optional
        The segmentation folder itself, or the shared data folder holding it (see `data_root`).
    classes : iterable of str, optional
        Keep only these classes.
    limit_per_class : int, optional
        Keep the first models of each class (in id order).

    Returns
    -------
    list of PSBModel
        In ascending id.

    Raises
    ------
    MeshError
        The stage of mesh and segmentation files (`nodalgraph.errors`): no such folder, no
        ``labels.csv``, an unknown class asked for, `classes` a string, a bad
        `limit_per_class`, or a model without segmentations.
    """
    if isinstance(classes, str):
        raise MeshError(
            f"load_psb: classes must be a list of class names, got the string {classes!r}; "
            f"pass [{classes!r}]"
        )
    if limit_per_class is not None and (
        isinstance(limit_per_class, (bool, np.bool_))
        or not isinstance(limit_per_class, (int, np.integer))
        or limit_per_class < 1
    ):
        raise MeshError(
            f"load_psb: limit_per_class must be None or an integer >= 1, got {limit_per_class!r}"
        )
    root = data_root(root)
    folder = root if (root / "labels.csv").is_file() else root / "psb_segmentation_dev"
    table = folder / "labels.csv"
    if not table.is_file():
        raise MeshError(f"load_psb: no labels.csv in {folder}; pass the benchmark folder")
    with table.open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    known = {row["class_name"] for row in rows}
    if classes is not None:
        classes = set(classes)
        if not classes <= known:
            raise MeshError(
                f"load_psb: unknown classes {sorted(classes - known)}; known: {sorted(known)}"
            )
    models, taken = [], {}
    for row in sorted(rows, key=lambda r: int(r["model_id"])):
        name = row["class_name"]
        if classes is not None and name not in classes:
            continue
        if limit_per_class is not None and taken.get(name, 0) >= limit_per_class:
            continue
        model_id = int(row["model_id"])
        paths = sorted(
            (folder / "segmentations" / str(model_id)).glob(f"{model_id}_*.seg*"),
            key=lambda p: int(p.name.split("_")[1].split(".")[0]),
        )
        if not paths:
            raise MeshError(f"load_psb: model {model_id} has no segmentations in {folder}")
        taken[name] = taken.get(name, 0) + 1
        models.append(PSBModel(model_id, name, (folder / row["file"]).resolve(), tuple(paths)))
    return models


MEASURES = ("rand_index", "gce", "lce", "cut_discrepancy")


@dataclass(frozen=True, eq=False)
class Scores:
    """One method's distances to the human segmentations, one entry a model (Chen et al. 2009).

    Attributes
    ----------
    rand_index, gce, lce : ndarray, shape (m,)
        ``1 - RI``, the global and the local consistency error, each averaged over the model's
        human segmentations.
    cut_discrepancy : ndarray, shape (m,), or None
        Averaged over the human segmentations where defined; None for the humans against each
        other (it would need one shortest-path field per pair).
    """

    rand_index: np.ndarray
    gce: np.ndarray
    lce: np.ndarray
    cut_discrepancy: np.ndarray | None = None

    @classmethod
    def of_rows(cls, rows: list, with_cut: bool) -> Scores:
        """From one `SegmentationErrors`-like dict a model."""
        names = MEASURES if with_cut else MEASURES[:3]
        return cls(**{m: read_only([row[m] for row in rows], float) for m in names})

    def to_dict(self) -> dict:
        """Measure name -> list of values, for JSON."""
        names = MEASURES if self.cut_discrepancy is not None else MEASURES[:3]
        return {m: getattr(self, m).tolist() for m in names}


@dataclass(frozen=True, eq=False)
class PSBResult:
    """The benchmark study's per-model results (`psb_study`), and the models that failed.

    Attributes
    ----------
    kind : str
        The operator.
    indices : ndarray, shape (n - 1,)
        Eigenfunction indices 2..n.
    model_ids : ndarray of int, shape (m,)
        The models scored (failed ones are left out and listed in `failures`).
    classes : ndarray of str, shape (m,)
    single : ndarray, shape (m, n - 1)
        ``1 - RI`` of each eigenfunction's nodal domains, averaged over the human segmentations.
    n_segments : ndarray of int, shape (m,)
        Segments of the composition.
    composition, kmeans, human : Scores
        `ng.protrusion_composition`, `ng.kmeans_segmentation` with as many segments, and the
        human segmentations against each other.
    design : ndarray of bool, shape (m,)
        The models the composition's thresholds were chosen on (ids ending in 1, 4, 7).
    failures : tuple of Failure
        Each model that could not be scored, with its file and error.
    """

    kind: str
    indices: np.ndarray
    model_ids: np.ndarray
    classes: np.ndarray
    single: np.ndarray
    n_segments: np.ndarray
    composition: Scores
    kmeans: Scores
    human: Scores
    design: np.ndarray
    failures: tuple = ()

    def to_dict(self) -> dict:
        """Plain values for JSON."""
        return {
            "kind": self.kind,
            "indices": self.indices.tolist(),
            "model_ids": self.model_ids.tolist(),
            "classes": self.classes.tolist(),
            "single": self.single.tolist(),
            "n_segments": self.n_segments.tolist(),
            "composition": self.composition.to_dict(),
            "kmeans": self.kmeans.to_dict(),
            "human": self.human.to_dict(),
            "design": self.design.tolist(),
            "failures": [failure.to_dict() for failure in self.failures],
        }


def _against_humans(labels, humans, mesh=None) -> dict:
    """Each measure averaged over the human segmentations (NaN cut discrepancies skipped)."""
    rows = [segmentation_errors(labels, human, mesh=mesh).to_dict() for human in humans]
    result = {}
    for key in rows[0]:
        values = np.array([row[key] for row in rows])
        finite = values[np.isfinite(values)]
        result[key] = float(finite.mean()) if finite.size else float("nan")
    return result


def _human_consistency(humans) -> dict:
    """Rand index, GCE, LCE of every unordered pair of human segmentations, averaged.

    All three are symmetric, so the unordered pairs give the benchmark's mean over ordered ones.
    A model with a single human segmentation has no pair: NaN.
    """
    rows = [
        segmentation_errors(humans[p], humans[q]).to_dict()
        for p in range(len(humans))
        for q in range(p + 1, len(humans))
    ]
    if not rows:
        return {measure: float("nan") for measure in MEASURES[:3]}
    return {key: float(np.mean([row[key] for row in rows])) for key in rows[0]}


def _score_model(model: PSBModel, kind: str, n: int, cache_dir) -> dict:
    """Every number `psb_study` keeps of one model."""
    mesh = model.load_mesh()
    humans = model.load_segmentations(mesh.n_faces)
    spectrum = cached_eigenpairs(mesh, kind, n, cache_dir)
    single = [
        np.mean([1.0 - rand_index(nodal_domains(spectrum, i).face_labels, h) for h in humans])
        for i in range(2, n + 1)
    ]
    composed = protrusion_composition(spectrum, n)
    kmeans = kmeans_segmentation(mesh, composed.n_segments)
    return {
        "single": single,
        "n_segments": composed.n_segments,
        "composition": _against_humans(composed.face_labels, humans, mesh),
        "kmeans": _against_humans(kmeans, humans, mesh),
        "human": _human_consistency(humans),
    }


def psb_study(
    root=None,
    *,
    kind: str = "fem_linear",
    n: int = 15,
    classes=None,
    limit_per_class: int | None = None,
    cache_dir=None,
    progress: bool = False,
) -> PSBResult:
    """Nodal-domain segmentations and baselines against the benchmark's human segmentations.

    For every model: the human segmentations against each other; the nodal domains of each
    eigenfunction ``i = 2..n`` (Rand index); `ng.protrusion_composition`; and
    `ng.kmeans_segmentation` with as many segments as the composition found (so that the
    baseline gets no information the composition does not have). Distances follow Chen et al.
    2009: each method against every human segmentation of the model, averaged. A model that
    cannot be scored (an unreadable or invalid mesh, a failed solve) is recorded in `failures`
    and the study goes on with the others.

    Parameters
    ----------
    root : str or os.PathLike, optional
        See `load_psb`.
    kind : str
        The operator (`ng.laplacian`).
    n : int
        The highest eigenfunction index; ``n`` eigenpairs are computed.
    classes, limit_per_class
        See `load_psb`.
    cache_dir : str or os.PathLike, optional
        Spectra are cached there (see `cached_eigenpairs`).
    progress : bool
        A tqdm progress bar.

    Returns
    -------
    PSBResult

    Raises
    ------
    NodalError
        `n` below 2.
    OperatorError
        An unknown `kind`.
    MeshError
        As `load_psb`.
    """
    from tqdm import tqdm

    if isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, np.integer)) or n < 2:
        raise NodalError(f"psb_study: n must be an integer >= 2, got {n!r}")
    n = int(n)
    checked_kinds(kind, "psb_study")
    models = load_psb(root, classes, limit_per_class)
    scored, rows, failures = [], [], []
    for model in tqdm(models, disable=not progress, desc="PSB models"):
        row = attempt(
            lambda model=model: _score_model(model, kind, n, cache_dir),
            failures,
            "psb",
            f"model {model.model_id} ({model.class_name})",
            model.mesh_path,
        )
        if row is not None:
            scored.append(model)
            rows.append(row)
    model_ids = read_only([m.model_id for m in scored], np.int64)
    return PSBResult(
        kind=kind,
        indices=read_only(np.arange(2, n + 1)),
        model_ids=model_ids,
        classes=read_only([m.class_name for m in scored], str),
        single=read_only(np.array([r["single"] for r in rows], float).reshape(len(rows), n - 1)),
        n_segments=read_only([r["n_segments"] for r in rows], np.int64),
        composition=Scores.of_rows([r["composition"] for r in rows], True),
        kmeans=Scores.of_rows([r["kmeans"] for r in rows], True),
        human=Scores.of_rows([r["human"] for r in rows], False),
        design=read_only(np.isin(model_ids % 10, (1, 4, 7))),
        failures=tuple(failures),
    )


@dataclass(frozen=True)
class PSBTable:
    """Per-class and overall mean ``1 - RI`` of every method (`psb_table`).

    Attributes
    ----------
    best_index : int or None
        The single eigenfunction index best on average over all models (None without models).
    rows : dict
        Class name (and ``"overall"``, ``"overall (design)"``, ``"overall (held out)"``) ->
        dict of method -> mean ``1 - RI``; methods ``human``, ``best single index``, ``best
        index per model (oracle)``, ``k-means``, ``composition``.
    failures : tuple of Failure
        The models left out.
    """

    best_index: int | None
    rows: dict
    failures: tuple = ()

    def to_dict(self) -> dict:
        """Plain values for JSON."""
        return {
            "best_index": self.best_index,
            "rows": self.rows,
            "failures": [failure.to_dict() for failure in self.failures],
        }


def psb_table(result: PSBResult) -> PSBTable:
    """Per-class and overall mean 1 - RI of every method.

    Parameters
    ----------
    result : PSBResult
        From `psb_study`.

    Returns
    -------
    PSBTable
    """
    if result.model_ids.size == 0:
        return PSBTable(None, {}, result.failures)
    single = result.single
    best = int(np.argmin(single.mean(axis=0)))
    per_model = {
        "human": result.human.rand_index,
        "best single index": single[:, best],
        "best index per model (oracle)": single.min(axis=1),
        "k-means": result.kmeans.rand_index,
        "composition": result.composition.rand_index,
    }
    groups = {name: result.classes == name for name in np.unique(result.classes)}
    groups["overall"] = np.ones(result.classes.size, dtype=bool)
    groups["overall (design)"] = result.design
    groups["overall (held out)"] = ~result.design
    rows = {
        str(name): {method: float(values[mask].mean()) for method, values in per_model.items()}
        for name, mask in groups.items()
        if mask.any()
    }
    return PSBTable(int(result.indices[best]), rows, result.failures)


def format_psb_table(table: PSBTable) -> str:
    """The table of `psb_table` as Markdown text, with the models that failed.

    Parameters
    ----------
    table : PSBTable
        From `psb_table`.

    Returns
    -------
    str
        A Markdown table, one row a class, one column a method, a line naming the best single
        index, and the list of failed models (if any).
    """
    failed = format_failures(table.failures)
    if not table.rows:
        return "No model could be scored." + failed
    methods = list(next(iter(table.rows.values())))
    header = "| class | " + " | ".join(methods) + " |"
    lines = [header, "|" + "---|" * (len(methods) + 1)]
    for name, row in table.rows.items():
        lines.append(f"| {name} | " + " | ".join(f"{row[m]:.3f}" for m in methods) + " |")
    lines.append(f"\n(1 - RI, face pairs; best single index: i = {table.best_index})")
    return "\n".join(lines) + failed


def plot_psb(result: PSBResult, path) -> Path:
    """A bar chart of the per-class 1 - RI of every method, written as a PNG.

    Parameters
    ----------
    result : PSBResult
        From `psb_study`.
    path : str or os.PathLike
        The PNG file.

    Returns
    -------
    Path
    """
    from matplotlib.figure import Figure

    table = psb_table(result)
    names = [name for name in table.rows if not name.startswith("overall (")]
    methods = list(table.rows[names[0]]) if names else []
    fig = Figure(figsize=(max(8, 0.6 * len(names)), 4))
    ax = fig.subplots()
    width = 0.8 / max(len(methods), 1)
    for j, method in enumerate(methods):
        values = [table.rows[name][method] for name in names]
        ax.bar(
            np.arange(len(names)) + (j - len(methods) / 2 + 0.5) * width,
            values,
            width,
            label=method,
        )
    ax.set_xticks(np.arange(len(names)), names, rotation=60, ha="right")
    ax.set_ylabel("1 - Rand index")
    ax.set_title(
        f"Princeton Segmentation Benchmark ({result.kind}, best single i = {table.best_index}"
        + (f", {len(result.failures)} models failed" if result.failures else "")
        + ")"
    )
    if methods:
        ax.legend(fontsize=7)
    return save_figure(fig, path)
