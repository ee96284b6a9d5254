"""Critical points against nodal domains along the spectrum (Figure 17).

Reuter et al. 2009, Section 5, prefer the decomposition graphs G_i (one node a nodal domain) to
descriptors built on critical points (Morse-Smale complexes, Reeb graphs, contour trees) because
"the number of nodal domains increases less rapidly than the number of critical points"
(Figure 17, the bitorus). This study counts both for i = 2..n on every closed model: the nodal
domains with `ng.nodal_domains`, the minima, maxima and saddles with `ng.critical_counts`
(Banchoff's PL critical points, ties by vertex index; on a closed surface their alternating sum
is the Euler characteristic, which the study records).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..critical import critical_counts
from ..errors import NodalError, RenderError
from ..mesh import Mesh
from ..nodal import nodal_domains
from ._data import cached_eigenpairs, checked_kinds, read_only, save_figure
from .nodal_counts import CollectionStudy, study_collection

#: Every model of ``models/closed/`` (genus 0 to 4), by file stem.
CRITICAL_MODELS = (
    "double-torus",
    "3holes",
    "fertility",
    "kitten.nf20k",
    "rocker-arm",
    "bunny",
    "spot",
    "homer",
    "armadillo",
)
#: The paper's Figures 13 and 14 (the bitorus beside Figure 17) use linear FEM.
CRITICAL_KIND = "fem_linear"


@dataclass(frozen=True, eq=False)
class CriticalAndNodalCounts:
    """Critical points and nodal domains of the eigenfunctions of one mesh.

    Attributes
    ----------
    indices : ndarray of int
        Eigenfunction indices 2..n.
    eigenvalues : ndarray
    n_domains : ndarray of int
        Nodal domains of each eigenfunction.
    n_minima, n_maxima, n_saddles : ndarray of int
        Its critical points (saddles with multiplicity).
    euler_characteristic : int
        ``n_maxima - n_saddles + n_minima`` of every eigenfunction (Banchoff's theorem).
    genus : int
        Of the mesh.
    kind : str
        The operator.
    """

    indices: np.ndarray
    eigenvalues: np.ndarray
    n_domains: np.ndarray
    n_minima: np.ndarray
    n_maxima: np.ndarray
    n_saddles: np.ndarray
    euler_characteristic: int
    genus: int
    kind: str

    @property
    def n_critical(self) -> np.ndarray:
        """``n_minima + n_maxima + n_saddles``."""
        total = self.n_minima + self.n_maxima + self.n_saddles
        total.flags.writeable = False
        return total

    def to_dict(self) -> dict:
        """Plain values for JSON."""
        names = ("indices", "eigenvalues", "n_domains", "n_minima", "n_maxima", "n_saddles")
        out = {name: getattr(self, name).tolist() for name in names}
        out["euler_characteristic"] = self.euler_characteristic
        out["genus"] = self.genus
        out["kind"] = self.kind
        return out


def _counts(mesh: Mesh, kind: str, n: int, cache_dir) -> CriticalAndNodalCounts:
    spectrum = cached_eigenpairs(mesh, kind, n, cache_dir)
    critical = critical_counts(spectrum)
    domains = [nodal_domains(spectrum, int(i)).n_domains for i in critical.indices]
    return CriticalAndNodalCounts(
        indices=critical.indices,
        eigenvalues=critical.eigenvalues,
        n_domains=read_only(domains, np.int64),
        n_minima=critical.n_minima,
        n_maxima=critical.n_maxima,
        n_saddles=critical.n_saddles,
        euler_characteristic=critical.euler_characteristic,
        genus=mesh.genus,
        kind=kind,
    )


def critical_count_study(
    meshes: dict, kind: str = CRITICAL_KIND, n: int = 50, cache_dir=None
) -> CollectionStudy:
    """Figure 17: critical points and nodal domains of the eigenfunctions ``i = 2..n``.

    A mesh whose spectrum cannot be computed is recorded in ``failures``; the others are
    counted.

    Parameters
    ----------
    meshes : dict
        Name -> Mesh.
    kind : str
        The operator (`ng.laplacian`).
    n : int
        The last eigenfunction index.
    cache_dir : optional
        See `nodalgraph.studies._data.cached_eigenpairs`.

    Returns
    -------
    CollectionStudy
        Name -> `CriticalAndNodalCounts`.

    Raises
    ------
    MeshError
        `meshes` not a dict of meshes.
    OperatorError
        An unknown operator kind.
    NodalError
        `n` not an integer >= 2 (an `n` beyond what a mesh's spectrum holds is that mesh's
        failure, recorded).
    """
    checked_kinds(kind, "critical_count_study")
    if isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, np.integer)) or n < 2:
        raise NodalError(
            f"critical_count_study: n must be an integer >= 2 (the last eigenfunction index), "
            f"got {n!r}"
        )
    n = int(n)
    return study_collection(
        meshes, "critical_count_study", "critical", lambda mesh: _counts(mesh, kind, n, cache_dir)
    )


def plot_critical_counts(result: CollectionStudy, path) -> Path:
    """Figure 17 as a PNG: one panel a model, critical points and nodal domains against i.

    Parameters
    ----------
    result : CollectionStudy
        From `critical_count_study`.
    path : str or os.PathLike
        The PNG file.

    Returns
    -------
    Path

    Raises
    ------
    RenderError
        `result` not a `CollectionStudy` of `CriticalAndNodalCounts`, or a bad `path`.
    """
    from matplotlib.figure import Figure

    if not isinstance(result, CollectionStudy) or not all(
        isinstance(row, CriticalAndNodalCounts) for row in result.models.values()
    ):
        raise RenderError(
            "plot_critical_counts: result must be the CollectionStudy of critical_count_study, "
            f"got {type(result).__name__}"
        )

    panels = max(len(result.models), 1)
    columns = min(panels, 3)
    rows = -(-panels // columns)
    fig = Figure(figsize=(4.2 * columns, 3.3 * rows + 0.5))
    axes = fig.subplots(rows, columns, squeeze=False).ravel()
    for ax in axes[len(result.models) :]:
        ax.set_axis_off()
    for ax, (name, row) in zip(axes, result.models.items(), strict=False):
        i = row.indices
        ax.plot(i, row.n_critical, "-", color="black", lw=1.8, label="critical points")
        ax.plot(i, row.n_saddles, "--", color="tab:red", lw=1.1, label="saddles")
        ax.plot(i, row.n_minima + row.n_maxima, ":", color="tab:orange", lw=1.4, label="extrema")
        ax.plot(i, row.n_domains, "-", color="tab:blue", lw=1.8, label="nodal domains")
        ax.set_title(f"{name} (genus {row.genus}, χ = {row.euler_characteristic})", fontsize=10)
        ax.set_xlim(i.min() if i.size else 0, i.max() if i.size else 1)
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
    for ax in axes[(rows - 1) * columns :]:
        ax.set_xlabel("eigenfunction i")
    for ax in axes[::columns]:
        ax.set_ylabel("count")
    if result.models:
        axes[0].legend(loc="upper left", fontsize=8)
        kinds = sorted({row.kind for row in result.models.values()})
        fig.suptitle(
            f"Critical points grow faster than nodal domains (Figure 17; {', '.join(kinds)})",
            fontsize=11,
        )
    return save_figure(fig, path)
