"""How stable nodal-domain segmentations are under noise, resampling and pose (Figures 13, 14, 11).

Reuter et al. 2009, Section 4.2: the nodal domains of a smooth and a noisy version of a shape
(isotropic Gaussian displacement, sigma = 2% of the bounding-sphere radius; Figure 13), of a mesh
and a simplified version of it (13K -> 1.5K vertices; Figure 14), and of near-isometric poses of
one shape (Figure 11). For each eigenfunction i = 2..15 the studies report the domain counts of
both versions and the agreement of the two segmentations: 1 - Rand index over face pairs
(invariant under relabelling) and the fraction of the area whose label agrees after the best
one-to-one matching of labels (Hungarian matching on the contingency table; Kuhn 1955).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..eigen import Spectrum
from ..errors import MeshError, NodalError
from ..mesh import Mesh
from ..mesh_io import load_mesh
from ..nodal import nodal_domains
from ..perturb import NOISE_FRACTION, add_noise, simplify, transfer_face_labels
from ..render import render_segmentations
from ..segmentation_metrics import match_labels, rand_index
from ._data import cached_eigenpairs, checked_kinds, data_root, read_only, save_figure
from .failures import attempt


@dataclass(frozen=True, eq=False)
class Comparison:
    """The nodal segmentations of two versions of a shape, index by index.

    Attributes
    ----------
    indices : ndarray of int, shape (p,)
        Eigenfunction indices (1-based).
    counts_reference, counts_other : ndarray of int, shape (p,)
        Nodal domains of each version.
    rand_error : ndarray, shape (p,)
        ``1 - RI`` between the segmentations of the reference mesh's faces.
    matched_agreement : ndarray, shape (p,)
        Area fraction whose labels agree after Hungarian matching (`ng.match_labels`).
    neighbor_rand_error : ndarray, shape (p,)
        The least ``1 - RI`` between eigenfunction i of the reference and eigenfunctions i - 1,
        i, i + 1 of the other: it separates segmentations that changed from eigenvalues that
        merely swapped order (close eigenvalues swap under small perturbations; Reuter et al.
        2009, Section 4.2).
    name : str
        The shape ("" when not given).
    sigma : float or None
        The noise's absolute standard deviation (`noise_study`).
    n_vertices : tuple of int or None
        The vertex counts of the two versions (`simplification_study`).
    """

    indices: np.ndarray
    counts_reference: np.ndarray
    counts_other: np.ndarray
    rand_error: np.ndarray
    matched_agreement: np.ndarray
    neighbor_rand_error: np.ndarray
    name: str = ""
    sigma: float | None = None
    n_vertices: tuple | None = None

    def to_dict(self) -> dict:
        """Plain values for JSON."""
        out = {
            key: getattr(self, key).tolist()
            for key in (
                "indices",
                "counts_reference",
                "counts_other",
                "rand_error",
                "matched_agreement",
                "neighbor_rand_error",
            )
        }
        out.update(name=self.name, sigma=self.sigma, n_vertices=self.n_vertices)
        return out


@dataclass(frozen=True, eq=False)
class PoseComparison:
    """Every pose of a family against its reference pose (`pose_study`).

    Attributes
    ----------
    names : tuple of str
        The reference, then the poses compared (failed poses are left out).
    indices : ndarray of int, shape (p,)
    counts : ndarray of int, shape (n_poses + 1, p)
        Nodal domains, the reference first.
    rand_error, matched_agreement, neighbor_rand_error : ndarray, shape (n_poses, p)
        As in `Comparison`, one row a pose.
    failures : tuple of Failure
        The poses that could not be compared, with their files and errors.
    """

    names: tuple
    indices: np.ndarray
    counts: np.ndarray
    rand_error: np.ndarray
    matched_agreement: np.ndarray
    neighbor_rand_error: np.ndarray
    failures: tuple = ()

    def to_dict(self) -> dict:
        """Plain values for JSON."""
        out = {"names": list(self.names)}
        for key in ("indices", "counts", "rand_error", "matched_agreement", "neighbor_rand_error"):
            out[key] = getattr(self, key).tolist()
        out["failures"] = [failure.to_dict() for failure in self.failures]
        return out


def compare_segmentations(
    reference, other, indices=range(2, 16), transfer: bool = False
) -> Comparison:
    """Domain counts and agreement of the nodal segmentations of two versions of a shape.

    Parameters
    ----------
    reference, other : Spectrum
        Eigenpairs of the two versions (at least ``max(indices)`` of each).
    indices : iterable of int
        Eigenfunction indices (1-based, as in `ng.nodal_domains`), in ``1..min(k)``.
    transfer : bool
        The meshes differ in connectivity: carry the other's face labels to the reference mesh by
        `ng.transfer_face_labels`. Otherwise faces must correspond one to one.

    Returns
    -------
    Comparison

    Raises
    ------
    NodalError
        `reference` or `other` not a Spectrum, or indices outside ``1..min(k)``.
    MeshError
        Without `transfer`, meshes with different faces.
    """
    for name, spectrum in (("reference", reference), ("other", other)):
        if not isinstance(spectrum, Spectrum):
            raise NodalError(
                f"compare_segmentations: {name} must be a Spectrum (from ng.eigensolve), got "
                f"{type(spectrum).__name__}"
            )
    mesh, other_mesh = reference.operator.mesh, other.operator.mesh
    if not transfer and not np.array_equal(mesh.faces, other_mesh.faces):
        raise MeshError(
            "compare_segmentations: the two meshes have different faces; pass transfer=True "
            "to carry labels by closest point"
        )
    indices = list(indices)
    top = min(reference.k, other.k)
    if not indices or not all(
        isinstance(i, (int, np.integer)) and not isinstance(i, (bool, np.bool_)) and 1 <= i <= top
        for i in indices
    ):
        raise NodalError(
            f"compare_segmentations: indices must be eigenfunction indices in 1..{top} (the "
            f"smaller k), at least one, got {indices!r}"
        )
    # Each decomposition of `other` serves as index i and as a neighbor of i - 1 and i + 1.
    other_domains = {}

    def domains_of_other(j):
        if j not in other_domains:
            decomposition = nodal_domains(other, j)
            labels = decomposition.face_labels
            if transfer:
                labels = transfer_face_labels(other_mesh, labels, mesh)
            other_domains[j] = (decomposition.n_domains, labels)
        return other_domains[j]

    rows = []
    for i in (int(i) for i in indices):
        first = nodal_domains(reference, i)
        count, labels = domains_of_other(i)
        neighbors = [j for j in (i - 1, i, i + 1) if 2 <= j <= other.k] or [i]
        rows.append(
            (
                first.n_domains,
                count,
                1.0 - rand_index(first.face_labels, labels),
                match_labels(first.face_labels, labels, weights=mesh.face_areas)[1],
                min(1.0 - rand_index(first.face_labels, domains_of_other(j)[1]) for j in neighbors),
            )
        )
    columns = list(zip(*rows, strict=True))
    return Comparison(
        indices=read_only(indices, np.int64),
        counts_reference=read_only(columns[0], np.int64),
        counts_other=read_only(columns[1], np.int64),
        rand_error=read_only(columns[2], float),
        matched_agreement=read_only(columns[3], float),
        neighbor_rand_error=read_only(columns[4], float),
    )


def noise_study(
    mesh: Mesh,
    kind: str = "fem_linear",
    n: int = 15,
    sigma_fraction: float = NOISE_FRACTION,
    random_state=0,
    cache_dir=None,
) -> Comparison:
    """Figure 13: a mesh against its noisy version (`ng.add_noise`), `compare_segmentations`.

    Parameters
    ----------
    mesh : Mesh
    kind : str
        The operator (`ng.laplacian`).
    n : int
        Eigenfunctions ``2..n`` are compared.
    sigma_fraction, random_state
        As in `ng.add_noise`.
    cache_dir : str or os.PathLike, optional
        See `cached_eigenpairs`.

    Returns
    -------
    Comparison
        With ``name`` and ``sigma`` (absolute).

    Raises
    ------
    MeshError
        As `ng.add_noise`.
    """
    noisy = add_noise(mesh, sigma_fraction, random_state)
    result = compare_segmentations(
        cached_eigenpairs(mesh, kind, n, cache_dir),
        cached_eigenpairs(noisy, kind, n, cache_dir),
        range(2, n + 1),
    )
    return dataclasses.replace(
        result, name=mesh.name, sigma=float(sigma_fraction * mesh.bounding_radius)
    )


def simplification_study(
    mesh: Mesh, n_vertices: int = 1500, kind: str = "fem_linear", n: int = 15, cache_dir=None
) -> Comparison:
    """Figure 14: a mesh against a simplified version (`ng.simplify`), labels moved across.

    Parameters
    ----------
    mesh : Mesh
    n_vertices : int
        The simplified mesh's target size (`ng.simplify`).
    kind, n, cache_dir
        As in `noise_study`.

    Returns
    -------
    Comparison
        With ``name`` and the two vertex counts.

    Raises
    ------
    MeshError
        As `ng.simplify`.
    """
    coarse = simplify(mesh, n_vertices)
    result = compare_segmentations(
        cached_eigenpairs(mesh, kind, n, cache_dir),
        cached_eigenpairs(coarse, kind, n, cache_dir),
        range(2, n + 1),
        transfer=True,
    )
    return dataclasses.replace(
        result, name=mesh.name, n_vertices=(mesh.n_vertices, coarse.n_vertices)
    )


def pose_family(folder) -> list[Path]:
    """The mesh files of a pose family folder, the reference pose first.

    The reference is the file named ``*-reference*`` (Sumner's families) or else the lowest
    numbered one (TOSCA's ``horse0``); the rest follow in natural order.

    Parameters
    ----------
    folder : str or os.PathLike
        A family folder of ``poses/``.

    Returns
    -------
    list of Path
        The ``.obj`` and ``.off`` files (maybe ``.gz``), the reference first.
    """
    files = [p for p in Path(folder).iterdir() if ".obj" in p.name or ".off" in p.name]

    def key(path: Path):
        digits = "".join(c for c in path.name if c.isdigit())
        return ("reference" not in path.name, int(digits) if digits else -1, path.name)

    return sorted(files, key=key)


def pose_study(
    folder, kind: str = "fem_linear", n: int = 15, cache_dir=None, max_poses: int | None = None
) -> PoseComparison:
    """Figure 11: every pose of a family against the reference pose (shared connectivity).

    A pose that cannot be loaded, solved or compared (e.g. faces that differ from the
    reference's) is recorded in ``failures``; the others are compared.

    Parameters
    ----------
    folder : str or os.PathLike
        A family in ``poses/`` (e.g. ``tosca_horse``), or its name under the shared data root.
    kind, n, cache_dir
        As in `noise_study`.
    max_poses : int, optional
        Compare only the first poses after the reference.

    Returns
    -------
    PoseComparison

    Raises
    ------
    MeshError
        Fewer than two poses, or a reference pose that cannot be loaded (nothing to compare
        against).
    """
    folder = Path(folder)
    if not folder.is_dir():
        folder = data_root() / "poses" / folder
    paths = pose_family(folder)
    if max_poses is not None:
        paths = paths[: 1 + max_poses]
    if len(paths) < 2:
        raise MeshError(f"pose_study: {folder} holds fewer than two poses")
    checked_kinds(kind, "pose_study")
    reference = cached_eigenpairs(load_mesh(paths[0]), kind, n, cache_dir)
    names, rows, failures = [paths[0].name.split(".")[0]], [], []
    for path in paths[1:]:
        row = attempt(
            lambda path=path: compare_segmentations(
                reference, cached_eigenpairs(load_mesh(path), kind, n, cache_dir), range(2, n + 1)
            ),
            failures,
            "poses",
            f"{folder.name}/{path.name.split('.')[0]}",
            path,
        )
        if row is not None:
            names.append(path.name.split(".")[0])
            rows.append(row)
    indices = np.arange(2, n + 1)
    p = indices.size

    def stacked(key):
        return read_only(np.array([getattr(r, key) for r in rows], float).reshape(len(rows), p))

    counts_reference = [nodal_domains(reference, int(i)).n_domains for i in indices]
    counts = [counts_reference] + [list(r.counts_other) for r in rows]
    return PoseComparison(
        names=tuple(names),
        indices=read_only(indices),
        counts=read_only(np.array(counts, np.int64).reshape(len(rows) + 1, p)),
        rand_error=stacked("rand_error"),
        matched_agreement=stacked("matched_agreement"),
        neighbor_rand_error=stacked("neighbor_rand_error"),
        failures=tuple(failures),
    )


def plot_nodal_pairs(
    mesh: Mesh,
    other: Mesh,
    indices,
    path,
    *,
    kind: str = "fem_linear",
    n: int = 15,
    cache_dir=None,
) -> Path:
    """Pictures of the nodal domains of two versions of a shape: `mesh` above, `other` below.

    Parameters
    ----------
    mesh, other : Mesh
        E.g. a mesh and its noisy (`ng.add_noise`) or simplified (`ng.simplify`) version.
    indices : iterable of int
        Eigenfunction indices, one column each; those above `n` are left out.
    path : str or os.PathLike
        The PNG file (`ng.render_segmentations`).
    kind, n, cache_dir
        As in `noise_study`: with the same `cache_dir`, the study's spectra are read back.

    Returns
    -------
    Path
    """
    indices = [int(i) for i in indices if i <= n]
    rows = []
    for version in (mesh, other):
        spectrum = cached_eigenpairs(version, kind, n, cache_dir)
        rows += [nodal_domains(spectrum, i) for i in indices]
    return render_segmentations(rows, path, columns=len(indices))


def plot_comparison(results: dict, path, title: str) -> Path:
    """Domain counts and agreement against i for several comparisons, one PNG.

    Parameters
    ----------
    results : dict
        Label -> a `Comparison` (`noise_study`, `simplification_study`) or a `PoseComparison`
        (`pose_study`).
    path : str or Path
        The PNG file.
    title : str

    Returns
    -------
    Path
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(11, 4))
    counts_ax, agree_ax = fig.subplots(1, 2)
    for label, result in results.items():
        i = result.indices
        if isinstance(result, PoseComparison):
            line = counts_ax.plot(i, result.counts[0], "o-", label=f"{label}: reference")[0]
            for row in result.counts[1:]:
                counts_ax.plot(i, row, ".--", color=line.get_color(), alpha=0.5)
            if not result.rand_error.shape[0]:
                continue  # every pose failed: nothing to compare
            line = agree_ax.plot(i, result.rand_error.mean(axis=0), "o-", label=f"{label}")[0]
            agree_ax.plot(
                i,
                result.neighbor_rand_error.mean(axis=0),
                ":",
                color=line.get_color(),
                label=f"{label}: best of i-1, i, i+1",
            )
        else:
            line = counts_ax.plot(i, result.counts_reference, "o-", label=f"{label}: original")[0]
            counts_ax.plot(
                i, result.counts_other, "s--", color=line.get_color(), label=f"{label}: perturbed"
            )
            line = agree_ax.plot(i, result.rand_error, "o-", label=label)[0]
            agree_ax.plot(
                i,
                result.neighbor_rand_error,
                ":",
                color=line.get_color(),
                label=f"{label}: best of i-1, i, i+1",
            )
    counts_ax.set_xlabel("eigenfunction i")
    counts_ax.set_ylabel("nodal domains")
    agree_ax.set_xlabel("eigenfunction i")
    agree_ax.set_ylabel("1 - Rand index (face pairs)")
    counts_ax.legend(fontsize=7)
    agree_ax.legend(fontsize=7)
    fig.suptitle(title)
    return save_figure(fig, path)
