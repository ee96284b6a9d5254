"""Nodal-line lengths and nodal-domain counts along the spectrum (Figures 5 and 6).

Reuter et al. 2009, Section 4.1: the length of the i-th nodal set grows between
``C1 sqrt(lambda_i)`` and ``C2 lambda_i^(3/4)`` (Brüning 1978; Donnelly & Fefferman 1988), with
constants set by the geometry, so ``L(Gamma_i) / sqrt(lambda_i)`` settles to a shape-dependent
level (Figure 5); and the number of nodal domains of the i-th eigenfunction stays well below
Courant's bound i, for the lumped linear, linear and cubic FEM operators alike (Figure 6).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import MeshError
from ..mesh import Mesh
from ..mesh_io import load_mesh
from ..nodal import courant_report, nodal_set
from ..perturb import simplify
from ._data import (
    cached_eigenpairs,
    checked_kinds,
    checked_meshes,
    data_root,
    read_only,
    save_figure,
)
from .failures import attempt

#: Models of ``models/closed/`` for Figure 5 (two pairs of similar shapes: genus-2 and genus-3
#: tori, and the animals).
LENGTH_MODELS = ("double-torus", "3holes", "bunny", "kitten.nf20k", "spot", "fertility")
#: The paper's Figure 6 shows four models; these are the closest among the shared ones.
COUNT_MODELS = ("double-torus", "fertility", "bunny", "armadillo")
COUNT_KINDS = ("fem_linear_lumped", "fem_linear", "fem_cubic")
#: The mean nodal length per unit area of Berry's random monochromatic waves of wavenumber
#: sqrt(lambda) is sqrt(lambda) / (2 sqrt 2) (Berry 2002, J. Phys. A 35, 3025): the
#: level ``L / (sqrt(lambda) A)`` that high eigenfunctions of generic shapes approach.
RANDOM_WAVE_RATIO = 1.0 / (2.0 * np.sqrt(2.0))


def closed_model(name: str, root=None, *, n_vertices: int | None = None) -> Mesh:
    """A mesh of ``models/closed/`` by its file stem (``"bunny"``, ``"double-torus"``, ...).

    Parameters
    ----------
    name : str
        The file name without its suffixes (``"kitten.nf20k"`` for ``kitten.nf20k.off``).
    root : str or os.PathLike, optional
        The shared data folder (see `data_root`).
    n_vertices : int, optional
        Simplify a larger model to about this many vertices (`ng.simplify`), for quick
        runs; smaller models come as stored.

    Returns
    -------
    Mesh

    Raises
    ------
    MeshError
        No model of that name (the message lists the available ones), or a decimation that
        fails `ng.simplify`'s checks.
    """
    folder = data_root(root) / "models" / "closed"
    matches = sorted(p for p in folder.iterdir() if p.name.split(".")[0] == name.split(".")[0])
    matches = [p for p in matches if p.name.startswith(name)]
    if not matches:
        names = sorted(p.name.rsplit(".", 1)[0] for p in folder.iterdir() if p.suffix != ".md")
        raise MeshError(f"closed_model: no model {name!r} in {folder}; available: {names}")
    mesh = load_mesh(matches[0])
    if n_vertices is not None and mesh.n_vertices > n_vertices:
        mesh = simplify(mesh, n_vertices)
    return mesh


@dataclass(frozen=True, eq=False)
class NodalLengths:
    """The nodal-set lengths of one mesh along its spectrum (`nodal_length_study`).

    Attributes
    ----------
    indices : ndarray of int
        Eigenfunction indices 2..n.
    eigenvalues : ndarray
    lengths : ndarray
        ``L(Gamma_i)``.
    ratio : ndarray
        ``L / (sqrt(lambda) A)``: divided by the area ``A`` as well, which makes it independent
        of the mesh's scale (``L`` scales like s, ``sqrt(lambda)`` like 1/s).
    """

    indices: np.ndarray
    eigenvalues: np.ndarray
    lengths: np.ndarray
    ratio: np.ndarray

    def to_dict(self) -> dict:
        """Plain values for JSON."""
        return {
            k: getattr(self, k).tolist() for k in ("indices", "eigenvalues", "lengths", "ratio")
        }


@dataclass(frozen=True, eq=False)
class DomainCounts:
    """The nodal-domain counts of one operator on one mesh (`domain_count_study`).

    Attributes
    ----------
    indices : ndarray of int
        1..n.
    counts : ndarray of int
    courant : ndarray of int
        The discrete bound with the allowance for multiple eigenvalues (`ng.courant_report`).
    holds : bool
        Every count within its bound.
    """

    indices: np.ndarray
    counts: np.ndarray
    courant: np.ndarray
    holds: bool

    def to_dict(self) -> dict:
        """Plain values for JSON."""
        out = {k: getattr(self, k).tolist() for k in ("indices", "counts", "courant")}
        out["holds"] = self.holds
        return out


@dataclass(frozen=True, eq=False)
class CollectionStudy:
    """A study's value for each mesh of a collection, and the meshes that failed.

    Attributes
    ----------
    models : dict
        Mesh name -> its value (`NodalLengths`, or operator kind -> `DomainCounts`).
    failures : tuple of Failure
    """

    models: dict
    failures: tuple = ()

    def to_dict(self) -> dict:
        """Plain values for JSON."""
        models = {
            name: value.to_dict()
            if hasattr(value, "to_dict")
            else {kind: v.to_dict() for kind, v in value.items()}
            for name, value in self.models.items()
        }
        return {"models": models, "failures": [f.to_dict() for f in self.failures]}


def study_collection(meshes: dict, where: str, study: str, work) -> CollectionStudy:
    """``work(mesh)`` for each mesh of a checked dict, a failing one recorded (`attempt`).

    Parameters
    ----------
    meshes : dict
        Name -> Mesh (`checked_meshes`).
    where : str
        The study function's name, for the messages.
    study : str
        The study's name in its `Failure` records.
    work : callable
        Mesh -> the value kept for it.

    Returns
    -------
    CollectionStudy
    """
    models, failures = {}, []
    for name, mesh in checked_meshes(meshes, where).items():
        value = attempt(lambda mesh=mesh: work(mesh), failures, study, name)
        if value is not None:
            models[name] = value
    return CollectionStudy(models, tuple(failures))


def _lengths(mesh: Mesh, kind: str, n: int, cache_dir) -> NodalLengths:
    spectrum = cached_eigenpairs(mesh, kind, n, cache_dir)
    indices = np.arange(2, n + 1)
    lengths = np.array([nodal_set(spectrum, int(i)).length for i in indices])
    values = spectrum.eigenvalues[indices - 1]
    return NodalLengths(
        read_only(indices),
        read_only(values),
        read_only(lengths),
        read_only(lengths / (np.sqrt(values) * mesh.area)),
    )


def nodal_length_study(
    meshes: dict, kind: str = "fem_cubic", n: int = 50, cache_dir=None
) -> CollectionStudy:
    """Figure 5: ``L(Gamma_i) / sqrt(lambda_i)`` for ``i = 2..n`` on each mesh.

    A mesh whose spectrum or nodal sets cannot be computed is recorded in ``failures``; the
    others are measured.

    Parameters
    ----------
    meshes : dict
        Name -> Mesh.
    kind : str
        The operator (the paper uses cubic FEM in Section 4).
    n : int
        The last eigenfunction index.
    cache_dir : optional
        See `cached_eigenpairs`.

    Returns
    -------
    CollectionStudy
        Name -> `NodalLengths`.

    Raises
    ------
    MeshError
        `meshes` not a dict of meshes.
    OperatorError
        An unknown operator kind.
    """
    checked_kinds(kind, "nodal_length_study")
    return study_collection(
        meshes, "nodal_length_study", "lengths", lambda mesh: _lengths(mesh, kind, n, cache_dir)
    )


def _counts(mesh: Mesh, kind: str, n: int, cache_dir) -> DomainCounts:
    report = courant_report(cached_eigenpairs(mesh, kind, n, cache_dir))
    return DomainCounts(
        read_only(report.indices),
        read_only(report.counts),
        read_only(report.bounds),
        bool(report.all_hold),
    )


def domain_count_study(
    meshes: dict, kinds=COUNT_KINDS, n: int = 50, cache_dir=None
) -> CollectionStudy:
    """Figure 6: the number of nodal domains of eigenfunctions ``1..n`` for several operators.

    An operator that fails on a mesh is recorded in ``failures``; the rest are counted.

    Parameters
    ----------
    meshes : dict
        Name -> Mesh.
    kinds : sequence of str
        Operator kinds (`ng.laplacian`).
    n : int
        The last eigenfunction index.
    cache_dir : optional
        See `cached_eigenpairs`.

    Returns
    -------
    CollectionStudy
        Name -> kind -> `DomainCounts`.

    Raises
    ------
    MeshError
        `meshes` not a dict of meshes.
    OperatorError
        An unknown operator kind.
    """
    kinds = checked_kinds(kinds, "domain_count_study")
    models, failures = {}, []
    for name, mesh in checked_meshes(meshes, "domain_count_study").items():
        by_kind = {}
        for kind in kinds:
            value = attempt(
                lambda mesh=mesh, kind=kind: _counts(mesh, kind, n, cache_dir),
                failures,
                "counts",
                f"{name} ({kind})",
            )
            if value is not None:
                by_kind[kind] = value
        if by_kind:
            models[name] = by_kind
    return CollectionStudy(models, tuple(failures))


def plot_nodal_lengths(result: CollectionStudy, path) -> Path:
    """Figure 5 as a PNG: the normalized nodal length of each model against i.

    Parameters
    ----------
    result : CollectionStudy
        From `nodal_length_study`.
    path : str or os.PathLike
        The PNG file.

    Returns
    -------
    Path
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6, 4))
    ax = fig.subplots()
    for name, row in result.models.items():
        ax.plot(row.indices, row.ratio, ".-", label=name)
    ax.axhline(RANDOM_WAVE_RATIO, color="black", ls=":", label=r"random waves $1/(2\sqrt{2})$")
    ax.set_xlabel("eigenfunction i")
    ax.set_ylabel(r"$L(\Gamma_i)\,/\,(\sqrt{\lambda_i}\,A)$")
    ax.set_title("Nodal-set length against frequency (Figure 5)")
    ax.legend(fontsize=8)
    return save_figure(fig, path)


def plot_domain_counts(result: CollectionStudy, path) -> Path:
    """Figure 6 as a PNG: one panel a model, one curve an operator, Courant's bound dotted.

    Parameters
    ----------
    result : CollectionStudy
        From `domain_count_study`.
    path : str or os.PathLike
        The PNG file.

    Returns
    -------
    Path
    """
    from matplotlib.figure import Figure

    panels = max(len(result.models), 1)
    fig = Figure(figsize=(3.6 * panels, 3.4))
    axes = fig.subplots(1, panels, squeeze=False)
    for ax, (name, by_kind) in zip(axes[0], result.models.items(), strict=False):
        for kind, row in by_kind.items():
            ax.plot(row.indices, row.counts, ".-", label=kind)
        first = next(iter(by_kind.values()))
        ax.plot(first.indices, first.indices, ":", color="grey", label="i (Courant)")
        ax.set_title(name)
        ax.set_xlabel("eigenfunction i")
    axes[0, 0].set_ylabel("nodal domains")
    axes[0, 0].legend(fontsize=7)
    return save_figure(fig, path)
