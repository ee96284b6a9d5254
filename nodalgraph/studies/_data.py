"""Where the studies find the shared data, a disk cache of spectra, and their PNG writer."""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np

from ..eigen import Spectrum, eigensolve
from ..errors import MeshError, OperatorError
from ..mesh import Mesh
from ..operators import laplacian, operator_kinds
from ..output import output_path, written_atomically


def data_root(root=None) -> Path:
    """The shared data folder (the one holding ``models/``, ``poses/``, ``psb_segmentation_dev/``).

    Parameters
    ----------
    root : str or os.PathLike, optional
        Taken as is when given. Otherwise ``$NODALGRAPH_SHARED/data``, else ``../shared/data``
        beside the working directory or beside the checkout.

    Returns
    -------
    Path

    Raises
    ------
    MeshError
        No such folder (finding mesh files is the meshes stage's, `nodalgraph.errors`).
    """
    if root is not None:
        candidates = [Path(root)]
    elif "NODALGRAPH_SHARED" in os.environ:
        candidates = [Path(os.environ["NODALGRAPH_SHARED"]) / "data"]
    else:
        candidates = [
            Path.cwd().parent / "shared" / "data",
            Path(__file__).resolve().parents[3] / "shared" / "data",
        ]
    for candidate in candidates:
        if candidate.is_dir():
            return candidate
    raise MeshError(
        f"data root: none of {[str(c) for c in candidates]} is a folder; pass the shared data "
        "folder explicitly (--data DIR) or set NODALGRAPH_SHARED"
    )


def read_only(values, dtype=None) -> np.ndarray:
    """A fresh read-only array of `values` (the studies' results hold only read-only arrays)."""
    array = np.array(values, dtype=dtype)
    array.flags.writeable = False
    return array


def checked_meshes(meshes, where: str) -> dict:
    """`meshes` checked as a dict of name -> Mesh, before a study's first model.

    Raises
    ------
    MeshError
        Anything else, naming what the dict holds.
    """
    if not isinstance(meshes, dict) or not all(isinstance(m, Mesh) for m in meshes.values()):
        held = ""
        if isinstance(meshes, dict):
            held = f" holding {sorted({type(m).__name__ for m in meshes.values()})}"
        raise MeshError(
            f"{where}: meshes must be a dict of name -> Mesh, got {type(meshes).__name__}{held}"
        )
    return meshes


def checked_kinds(kinds, where: str) -> list[str]:
    """Operator kinds checked before a study starts (a typo must not fail every model in turn).

    Parameters
    ----------
    kinds : str or iterable of str
    where : str
        The study's name, for the message.

    Returns
    -------
    list of str

    Raises
    ------
    OperatorError
        A kind that `ng.laplacian` does not know, or none at all.
    """
    kinds = [kinds] if isinstance(kinds, str) else list(kinds)
    unknown = [kind for kind in kinds if not isinstance(kind, str) or kind not in operator_kinds()]
    if unknown or not kinds:
        raise OperatorError(
            f"{where}: unknown operator kinds {unknown} (or none given); see ng.operator_kinds(): "
            f"{sorted(operator_kinds())}"
        )
    return kinds


def cached_eigenpairs(mesh: Mesh, kind: str, k: int, cache_dir=None):
    """The `k` lowest eigenpairs of ``ng.laplacian(mesh, kind)``, read from or written to a cache.

    The key hashes the mesh's arrays, the operator kind and `k`, so a changed mesh never reads a
    stale entry.

    Parameters
    ----------
    mesh : Mesh
    kind : str
    k : int
    cache_dir : str or os.PathLike, optional
        Folder of ``.npz`` files; without it nothing is cached.

    Returns
    -------
    Spectrum
    """
    operator = laplacian(mesh, kind)
    path = None
    if cache_dir is not None:
        digest = hashlib.sha1()
        digest.update(np.ascontiguousarray(mesh.vertices).tobytes())
        digest.update(np.ascontiguousarray(mesh.faces).tobytes())
        digest.update(f"{kind}:{k}".encode())
        path = Path(cache_dir) / f"{digest.hexdigest()[:20]}.npz"
        if path.is_file():
            with np.load(path) as stored:
                return Spectrum(
                    operator,
                    stored["eigenvalues"],
                    stored["eigenvectors"],
                    stored["residuals"],
                    str(stored["method"]),
                    float(stored["sigma"]),
                )
    spectrum = eigensolve(operator, k)
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
        partial = path.with_suffix(".part.npz")
        np.savez(
            partial,
            eigenvalues=spectrum.eigenvalues,
            eigenvectors=spectrum.eigenvectors,
            residuals=spectrum.residuals,
            method=spectrum.method,
            sigma=spectrum.sigma,
        )
        partial.replace(path)
    return spectrum


def save_figure(fig, path) -> Path:
    """Lay out a figure of the studies and write it as a PNG (110 dpi), whole or not at all.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    path : str or os.PathLike

    Returns
    -------
    Path

    Raises
    ------
    RenderError
        A path that cannot be written (see `nodalgraph.output.output_path`).
    """
    path = output_path(path, [".png"], "save_figure")
    fig.tight_layout()
    with written_atomically(path, "save_figure") as partial:
        fig.savefig(partial, dpi=110, format="png")
    return path
