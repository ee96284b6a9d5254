"""Baseline segmentations that use no spectral information, to measure the spectral ones against.

`kmeans_segmentation` clusters the vertex positions (Lloyd's k-means, Lloyd 1982, with the
k-means++ start of Arthur & Vassilvitskii 2007, through scikit-learn) and labels each face by the
cluster of its centroid: a segmentation into compact blobs of the requested number, blind to the
shape's parts. The Princeton benchmark study (`nodalgraph.studies.psb`) gives it as many
segments as `nodalgraph.protrusion_composition` finds, so that it gets no information the
composition does not have.
"""

from __future__ import annotations

import numpy as np

from .errors import NodalError
from .mesh import Mesh

__all__ = ["KMEANS_RESTARTS", "kmeans_segmentation"]

#: Restarts of k-means from different k-means++ starts; the best (lowest inertia) is kept.
KMEANS_RESTARTS = 4


def kmeans_segmentation(mesh: Mesh, n_segments: int, random_state=0) -> np.ndarray:
    """The k-means baseline: cluster vertex positions, label each face by its centroid's cluster.

    Parameters
    ----------
    mesh : Mesh
    n_segments : int
        The number of clusters, in ``1..mesh.n_vertices``.
    random_state : int or numpy.random.RandomState
        scikit-learn's seed of the k-means++ starts; the same seed, the same labels.

    Returns
    -------
    ndarray of int64, shape (n_faces,)
        Cluster labels ``0..n_segments-1`` (a cluster no face centroid falls in leaves its label
        unused). Read-only.

    Raises
    ------
    NodalError
        `mesh` not a Mesh, `n_segments` not an integer in ``1..n_vertices``, or a bad
        `random_state`.
    """
    from sklearn.cluster import KMeans

    where = "kmeans_segmentation"
    if not isinstance(mesh, Mesh):
        raise NodalError(f"{where}: mesh must be a nodalgraph.Mesh, got {type(mesh).__name__}")
    if (
        isinstance(n_segments, (bool, np.bool_))
        or not isinstance(n_segments, (int, np.integer))
        or not 1 <= n_segments <= mesh.n_vertices
    ):
        raise NodalError(
            f"{where}: n_segments must be an integer in 1..{mesh.n_vertices} (the vertex count), "
            f"got {n_segments!r}"
        )
    if not isinstance(random_state, np.random.RandomState) and (
        isinstance(random_state, (bool, np.bool_))
        or not isinstance(random_state, (int, np.integer))
        or not 0 <= random_state < 2**32
    ):
        raise NodalError(
            f"{where}: random_state must be an integer in 0..2**32 - 1 or a "
            f"numpy.random.RandomState, got {random_state!r}"
        )
    model = KMeans(
        n_clusters=int(n_segments),
        n_init=KMEANS_RESTARTS,
        random_state=random_state
        if isinstance(random_state, np.random.RandomState)
        else int(random_state),
    )
    model.fit(mesh.vertices)
    labels = model.predict(mesh.vertices[mesh.faces].mean(axis=1)).astype(np.int64)
    labels.flags.writeable = False
    return labels
