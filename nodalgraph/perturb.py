"""Perturbed versions of a mesh, and carrying face labels from one version to another.

The robustness studies of Reuter et al. 2009 (Section 4.2, Figures 13 and 14) compare the nodal
domains of a mesh with those of a noisy and of a simplified version of it. The versions are made
here: `add_noise` (isotropic Gaussian displacement of the vertices, same connectivity) and
`simplify` (quadric edge collapse, new connectivity); `transfer_face_labels` carries the labels
of a segmentation of one version onto the faces of another, so that two segmentations of
different triangulations can be compared face by face. The three live together because each is
about versions of one surface; none of them is specific to a study.

Errors follow `nodalgraph.errors`: noise and simplification belong to the mesh stage
(`MeshError`); the label transfer carries segmentations, and raises `NodalError` as the other
segmentation functions do.
"""

from __future__ import annotations

from numbers import Real

import numpy as np

from .errors import MeshError, NodalError
from .mesh import Mesh
from .segmentation_metrics import as_face_labels

__all__ = ["NOISE_FRACTION", "add_noise", "simplify", "transfer_face_labels"]

#: Reuter et al. 2009, Section 4.2 and Figure 13: sigma = 2% of the bounding-sphere radius.
NOISE_FRACTION = 0.02

#: Candidate source faces per target face in `transfer_face_labels`: the faces of the nearest
#: centroids, among which the exact closest point is found. On a triangulation of bounded valence
#: the face holding the closest point is among the faces around the nearest centroid's corners;
#: 16 covers a vertex valence of up to 8 on each of two corners.
TRANSFER_CANDIDATES = 16


def _checked_mesh(mesh, where: str) -> Mesh:
    if not isinstance(mesh, Mesh):
        raise MeshError(f"{where}: mesh must be a nodalgraph.Mesh, got {type(mesh).__name__}")
    return mesh


def _generator(random_state, where: str) -> np.random.Generator:
    """scikit-learn's convention: None (fresh entropy), an int seed >= 0, or a Generator."""
    if random_state is None or isinstance(random_state, np.random.Generator):
        return np.random.default_rng(random_state)
    if (
        isinstance(random_state, (bool, np.bool_))
        or not isinstance(random_state, (int, np.integer))
        or random_state < 0
    ):
        raise MeshError(
            f"{where}: random_state must be None, an integer >= 0 or a numpy Generator, got "
            f"{random_state!r}"
        )
    return np.random.default_rng(int(random_state))


def add_noise(mesh: Mesh, sigma_fraction: float = NOISE_FRACTION, random_state=0) -> Mesh:
    """Displace every vertex by isotropic Gaussian noise of ``sigma = fraction * radius``.

    Each coordinate of each vertex moves by an independent normal draw of standard deviation
    ``sigma = sigma_fraction * mesh.bounding_radius`` (Reuter et al. 2009, Section 4.2: 2% of
    the bounding-sphere radius in Figure 13), so the displacement is isotropic with root mean
    square length ``sqrt(3) sigma``.

    Parameters
    ----------
    mesh : Mesh
    sigma_fraction : float
        The standard deviation as a fraction of ``mesh.bounding_radius``, finite and >= 0.
    random_state : None, int or numpy.random.Generator
        The same seed gives the same noise in every process.

    Returns
    -------
    Mesh
        Same faces, displaced vertices.

    Raises
    ------
    MeshError
        `mesh` not a Mesh, a negative or non-finite `sigma_fraction`, a bad `random_state`, or
        noise so large that a face degenerates (the message says which check failed).
    """
    where = "add_noise"
    mesh = _checked_mesh(mesh, where)
    if (
        isinstance(sigma_fraction, (bool, np.bool_))
        or not isinstance(sigma_fraction, Real)
        or not (np.isfinite(sigma_fraction) and sigma_fraction >= 0)
    ):
        raise MeshError(
            f"{where}: sigma_fraction must be a finite number >= 0, got {sigma_fraction!r}"
        )
    rng = _generator(random_state, where)
    sigma = float(sigma_fraction) * mesh.bounding_radius
    vertices = mesh.vertices + rng.normal(0.0, sigma, size=mesh.vertices.shape)
    try:
        noisy = Mesh(vertices, mesh.faces, name=f"{mesh.name} + noise({sigma_fraction:g} R)")
        with np.errstate(over="ignore", invalid="ignore"):
            finite = np.isfinite(noisy.face_areas).all()
        if not finite:
            raise MeshError("face areas overflow to infinity")
    except MeshError as exc:
        raise MeshError(
            f"{where}: noise of sigma_fraction={sigma_fraction:g} makes {mesh.name} invalid "
            f"({exc}); use a smaller sigma_fraction"
        ) from None
    return noisy


def simplify(mesh: Mesh, n_vertices: int = 1500, aggressiveness: float = 7.0) -> Mesh:
    """A simplified version of a mesh with about `n_vertices` vertices (quadric edge collapse).

    Through fast-simplification (Forstmann's Fast Quadric Mesh Simplification, after Garland &
    Heckbert 1997, *Surface simplification using quadric error metrics*), then validated as a
    `Mesh` and checked to have kept the input's topology.

    Parameters
    ----------
    mesh : Mesh
    n_vertices : int
        The target count, in ``4..mesh.n_vertices - 1``; the result is within a few percent.
    aggressiveness : float
        fast-simplification's ``agg`` (higher: faster, lower quality), finite and > 0.

    Returns
    -------
    Mesh
        Without unreferenced vertices, closed if the input is, of the input's number of
        components and Euler characteristic.

    Raises
    ------
    MeshError
        `mesh` not a Mesh, a target outside ``4..n_vertices - 1``, a bad `aggressiveness`, or a
        decimated mesh that is not a valid mesh of the input's topology (the message says which
        check failed).
    """
    import fast_simplification

    where = "simplify"
    mesh = _checked_mesh(mesh, where)
    if (
        isinstance(n_vertices, (bool, np.bool_))
        or not isinstance(n_vertices, (int, np.integer))
        or not 4 <= n_vertices < mesh.n_vertices
    ):
        raise MeshError(
            f"{where}: n_vertices must be an integer in 4..{mesh.n_vertices - 1} for "
            f"{mesh.name}, got {n_vertices!r}"
        )
    if (
        isinstance(aggressiveness, (bool, np.bool_))
        or not isinstance(aggressiveness, Real)
        or not (np.isfinite(aggressiveness) and aggressiveness > 0)
    ):
        raise MeshError(
            f"{where}: aggressiveness must be a finite number > 0, got {aggressiveness!r}"
        )
    reduction = 1.0 - int(n_vertices) / mesh.n_vertices
    points, triangles = fast_simplification.simplify(
        np.array(mesh.vertices),
        np.array(mesh.faces),
        target_reduction=reduction,
        agg=float(aggressiveness),
    )
    used = np.unique(triangles)
    remap = np.full(points.shape[0], -1, dtype=np.int64)
    remap[used] = np.arange(used.size)
    name = f"{mesh.name} simplified to {used.size} vertices"
    try:
        simplified = Mesh(points[used], remap[triangles], name=name)
    except MeshError as exc:
        raise MeshError(
            f"{where}: the decimated mesh is invalid ({exc}); try a larger n_vertices or a "
            "lower aggressiveness"
        ) from None
    checks = {
        "closed": simplified.is_closed == mesh.is_closed,
        "one piece": simplified.n_components == mesh.n_components,
        "genus": simplified.euler_characteristic == mesh.euler_characteristic,
    }
    failed = [check for check, ok in checks.items() if not ok]
    if failed:
        raise MeshError(
            f"{where}: decimating {mesh.name} to {used.size} vertices changed its topology "
            f"({', '.join(failed)}: Euler characteristic {mesh.euler_characteristic} -> "
            f"{simplified.euler_characteristic}, components {mesh.n_components} -> "
            f"{simplified.n_components}); try a larger n_vertices"
        )
    return simplified


def transfer_face_labels(source: Mesh, labels, target: Mesh) -> np.ndarray:
    """Face labels of `source` carried to `target`: each target face takes the label of the
    source face nearest to its centroid.

    The nearest source face is the one holding the closest point of the source surface to the
    target face's centroid (exact point-triangle distances, `trimesh.triangles.closest_point`),
    among the faces of the `TRANSFER_CANDIDATES` nearest source centroids (a KD-tree). On the
    same mesh this is the identity; on a refinement of the source (every target face inside a
    source face, as `ng.subdivide` makes) each target face takes its parent's label.

    Parameters
    ----------
    source : Mesh
    labels : array_like of int, shape (source.n_faces,)
        Segment labels, one per source face, checked as the segmentation measures check them
        (`nodalgraph.segmentation_metrics.as_face_labels`).
    target : Mesh
        A mesh of the same surface (e.g. a simplified or refined version).

    Returns
    -------
    ndarray, shape (target.n_faces,)
        Read-only. Ties go to the lower source face index.

    Raises
    ------
    NodalError
        `source` or `target` not a Mesh, or `labels` not one integer label per source face.
    """
    from scipy.spatial import cKDTree
    from trimesh.triangles import closest_point

    where = "transfer_face_labels"
    for name, mesh in (("source", source), ("target", target)):
        if not isinstance(mesh, Mesh):
            raise NodalError(
                f"{where}: {name} must be a nodalgraph.Mesh, got {type(mesh).__name__}"
            )
    labels = as_face_labels(labels, "labels")
    if labels.shape != (source.n_faces,):
        raise NodalError(
            f"{where}: labels must have shape ({source.n_faces},) (one per source face), got "
            f"{labels.shape}"
        )
    triangles = source.vertices[source.faces]
    points = target.vertices[target.faces].mean(axis=1)
    k = min(TRANSFER_CANDIDATES, source.n_faces)
    _, candidates = cKDTree(triangles.mean(axis=1)).query(points, k=k)
    candidates = np.sort(candidates.reshape(points.shape[0], k), axis=1)
    nearest = closest_point(triangles[candidates.ravel()], np.repeat(points, k, axis=0))
    distance = np.linalg.norm(nearest - np.repeat(points, k, axis=0), axis=1).reshape(-1, k)
    # argmin takes the first minimum: with the candidates sorted, the lowest face index.
    chosen = candidates[np.arange(points.shape[0]), np.argmin(distance, axis=1)]
    result = labels[chosen]
    result.flags.writeable = False
    return result
