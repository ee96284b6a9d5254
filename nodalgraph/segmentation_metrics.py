"""How far apart two segmentations of one mesh are: the Princeton Segmentation Benchmark measures.

Chen, Golovinskiy, Funkhouser 2009 (*A Benchmark for 3D Mesh Segmentation*, Section 4): the Rand
index (reported as 1 - RI, a distance), the global and local consistency errors (Martin et al.
2001, adapted to meshes), and the cut discrepancy. A segmentation is one integer label per face;
labels are arbitrary names, so every measure is invariant under relabelling.

All measures but the cut discrepancy depend only on the contingency table ``n_ij`` (the number,
or total weight, of faces with label ``i`` in the first segmentation and ``j`` in the second),
built once as a sparse matrix: linear in the number of faces. Faces count equally by default, as
in the benchmark's own evaluation code; pass ``weights`` (e.g. ``mesh.face_areas``) to weight
them.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph

from .errors import NodalError
from .mesh import Mesh

__all__ = [
    "SegmentationErrors",
    "as_face_labels",
    "consistency_errors",
    "cut_discrepancy",
    "cut_edges",
    "match_labels",
    "rand_index",
    "segmentation_errors",
]

#: The largest magnitude of a float label taken as an integer: beyond 2**53 neighbouring
#: integers share one float64, so a float label there no longer names one segment.
EXACT_FLOAT_INTEGER = 2.0**53


def as_face_labels(labels, name: str = "labels") -> np.ndarray:
    """`labels` checked as one segment label per face, as every measure here checks them.

    Integer and boolean labels are taken as they are, float labels only where they are integers
    within +-2**53 (what a float64 names exactly): a float label like 0.5, 1e300, inf or NaN is
    an error, not a segment, so a cast can never merge or invent segments.

    Parameters
    ----------
    labels : array_like, shape (n_faces,)
    name : str
        The argument's name, for the messages.

    Returns
    -------
    ndarray, shape (n_faces,)
        The labels, of their own dtype (integer, boolean or integral float).

    Raises
    ------
    NodalError
        Not a non-empty 1-D array of integer labels (NaN, infinite, fractional or too large
        floats; strings, objects, complex numbers; a masked array with masked entries).
    """
    if isinstance(labels, np.ma.MaskedArray) and np.ma.is_masked(labels):
        raise NodalError(
            f"{name} is a masked array with masked entries; a segmentation labels every face: "
            "fill the masked faces with a label of their own (e.g. labels.filled(-1))"
        )
    try:
        array = np.asarray(labels)
    except (TypeError, ValueError) as exc:
        raise NodalError(
            f"{name} must be a 1-D array of integer labels, one per face ({exc})"
        ) from None
    if array.ndim != 1 or array.size == 0:
        raise NodalError(
            f"{name} must be a non-empty 1-D array of one label per face, got shape {array.shape}"
        )
    if array.dtype.kind == "f":
        bad = ~np.isfinite(array) | (np.abs(array) > EXACT_FLOAT_INTEGER)
        bad[~bad] = array[~bad] != np.round(array[~bad])
        if bad.any():
            first = np.flatnonzero(bad)
            raise NodalError(
                f"{name} must hold integer labels; {first.size} of {array.size} are not integers "
                f"within +-2**53 (NaN, infinite, fractional or too large), e.g. "
                f"{array[first[:3]].tolist()} at faces {first[:3].tolist()}"
            )
    elif array.dtype.kind not in "iub":
        raise NodalError(f"{name} must hold integer labels, got dtype {array.dtype}")
    return array


def _codes(labels, name: str) -> np.ndarray:
    """Segment codes 0..m-1 of one label per face (labels are names: only equality matters).

    The codes are the ranks of the labels among the distinct ones, as ``np.unique``'s inverse
    gives them. Labels are usually a few integers spread over a range not much larger than the
    number of faces: there a table of the labels present gives the ranks in O(n), without the
    sort (segmentation measures run over every human segmentation of every model).
    """
    array = as_face_labels(labels, name)
    if array.dtype.kind in "iub":
        values = array.astype(np.int8) if array.dtype.kind == "b" else array
        low = values.min()
        span = int(values.max()) - int(low)
        if span < 4 * values.size:
            # In int64 arithmetic (wrapping for uint64 beyond 2**63 alike on both sides), the
            # offsets are the exact differences, which are below `span`.
            offset = values.astype(np.int64) - np.asarray(low).astype(np.int64)
            present = np.zeros(span + 1, dtype=bool)
            present[offset] = True
            return (np.cumsum(present) - 1)[offset]
    return np.unique(array, return_inverse=True)[1].ravel()


def _weights(weights, n: int) -> np.ndarray:
    """Face weights checked, scaled so that the largest is 1 (every measure is invariant under
    scaling the weights; the scaling keeps squares of weights like 1e200 finite)."""
    if weights is None:
        return np.ones(n)
    message = f"weights must be {n} finite non-negative numbers, not all zero (one per face)"
    if isinstance(weights, np.ma.MaskedArray) and np.ma.is_masked(weights):
        raise NodalError(f"{message}; got a masked array with masked entries: fill them")
    try:
        w = np.asarray(weights)
        if w.dtype.kind not in "biuf":
            raise TypeError(f"dtype {w.dtype}")
        w = w.astype(np.float64)
    except (TypeError, ValueError) as exc:
        raise NodalError(f"{message}, got {type(weights).__name__} ({exc})") from None
    if w.shape != (n,):
        raise NodalError(f"{message}, got shape {w.shape}")
    bad = np.flatnonzero(~np.isfinite(w) | (w < 0))
    if bad.size:
        raise NodalError(
            f"{message}; {bad.size} are negative, NaN or infinite, e.g. at faces {bad[:3].tolist()}"
        )
    largest = w.max()
    if largest == 0:
        raise NodalError(f"{message}; all are zero")
    return w / largest


def _pair(first, second, weights):
    a = _codes(first, "first")
    b = _codes(second, "second")
    if a.size != b.size:
        raise NodalError(
            f"the two segmentations label different numbers of faces: first has {a.size}, "
            f"second has {b.size}; both must label the faces of the same mesh"
        )
    return a, b, _weights(weights, a.size)


def _contingency(a: np.ndarray, b: np.ndarray, w: np.ndarray):
    """The sparse contingency table and its row and column sums (weights of the segments)."""
    table = sp.coo_matrix((w, (a, b))).tocsr()  # tocsr sums the duplicate cells
    # Faces of weight 0 would leave explicit zero cells, and segments of weight 0 then divide
    # 0 by 0 in the consistency errors: a face of no weight takes no part in any measure.
    table.eliminate_zeros()
    return table, np.asarray(table.sum(axis=1)).ravel(), np.asarray(table.sum(axis=0)).ravel()


def rand_index(first, second, *, weights=None) -> float:
    """The Rand index: the fraction of face pairs on which two segmentations agree.

    A pair agrees when both segmentations put its faces in one segment, or both in different
    segments (Rand 1971; Chen et al. 2009, Section 4.2, Eq. 1). The benchmark reports ``1 - RI``.

    Parameters
    ----------
    first, second : array_like of int, shape (n_faces,)
        Segment labels per face: names, of which only equality matters (integers, booleans, or
        floats holding integers; see Raises).
    weights : array_like, shape (n_faces,), optional
        Face weights; the pair ``(f, g)``, ``f != g``, weighs ``w_f w_g``. Default: all 1 (the
        plain count of pairs, which equals ``sklearn.metrics.rand_score``). Only their ratios
        matter; a face of weight 0 takes no part (the limit of the measure as its weight goes to
        0), so a segment all of whose faces weigh 0 is as if it were not there.

    Returns
    -------
    float
        In [0, 1]; 1 when the segmentations are equal up to relabelling. Symmetric in `first`
        and `second`.

    Raises
    ------
    NodalError
        Labels that are not a non-empty 1-D array of integers (a float label that is NaN,
        infinite, fractional or beyond 2**53; a masked entry; strings), of different lengths,
        or weights that are not finite, non-negative and not all zero, one per face.

    Notes
    -----
    With segment weights ``a_i``, ``b_j`` and table ``n_ij``, the disagreeing pairs weigh
    ``(sum a_i^2 + sum b_j^2 - 2 sum n_ij^2) / 2`` and all pairs ``(W^2 - sum w_f^2) / 2``
    (Hubert & Arabie 1985, Eq. 2, written with weights); a single face gives RI = 1.
    """
    a, b, w = _pair(first, second, weights)
    return _rand_index(_contingency(a, b, w), w)


def _rand_index(contingency, w: np.ndarray) -> float:
    table, rows, cols = contingency
    total = w.sum() ** 2 - np.dot(w, w)
    if total <= 0:
        return 1.0
    disagree = rows @ rows + cols @ cols - 2.0 * table.multiply(table).sum()
    return float(1.0 - max(disagree, 0.0) / total)


def consistency_errors(first, second, *, weights=None) -> tuple[float, float]:
    """The global and local consistency errors (GCE, LCE) of two segmentations.

    With ``R(S, f)`` the segment of ``S`` holding face ``f``, the local refinement error is
    ``E(S1, S2, f) = |R(S1, f) minus R(S2, f)| / |R(S1, f)|``, zero when S1's segment at ``f``
    lies inside S2's. Then (Martin et al. 2001, Eqs. 2-3; Chen et al. 2009, Section 4.3)::

        GCE = min(sum_f E(S1, S2, f), sum_f E(S2, S1, f)) / n
        LCE = sum_f min(E(S1, S2, f), E(S2, S1, f)) / n

    Both lie in [0, 1], are 0 when one segmentation refines the other, and ``LCE <= GCE`` (a sum
    of minima is at most the minimum of the sums).

    Parameters
    ----------
    first, second : array_like of int, shape (n_faces,)
        As in `rand_index`.
    weights : array_like, shape (n_faces,), optional
        Face weights (sizes ``|.|`` and the average over faces become weighted). Default: 1.

    Returns
    -------
    (gce, lce) : tuple of float

    Raises
    ------
    NodalError
        As `rand_index`.

    Notes
    -----
    For a face in cell ``(i, j)``, ``E(S1, S2, f) = (a_i - n_ij) / a_i``, so
    ``sum_f E(S1, S2, f) = W - sum_ij n_ij^2 / a_i``: one pass over the non-zero cells.
    """
    a, b, w = _pair(first, second, weights)
    return _consistency_errors(_contingency(a, b, w), w)


def _consistency_errors(contingency, w: np.ndarray) -> tuple[float, float]:
    table, row_sums, col_sums = contingency
    table = table.tocoo()
    rows = row_sums[table.row]
    cols = col_sums[table.col]
    n = table.data
    total = w.sum()
    error_12 = (rows - n) / rows
    error_21 = (cols - n) / cols
    gce = min(n @ error_12, n @ error_21) / total
    lce = (n @ np.minimum(error_12, error_21)) / total
    return float(gce), float(lce)


def _checked_mesh(mesh, where: str) -> Mesh:
    if not isinstance(mesh, Mesh):
        raise NodalError(f"{where}: mesh must be a nodalgraph Mesh, got {type(mesh).__name__}")
    return mesh


def _face_codes(mesh: Mesh, labels, name: str, where: str) -> np.ndarray:
    codes = _codes(labels, name)
    if codes.size != mesh.n_faces:
        raise NodalError(
            f"{where}: {name} has {codes.size} labels for a mesh of {mesh.n_faces} faces "
            f"({mesh.name}); pass one label per face"
        )
    return codes


def cut_edges(mesh: Mesh, labels) -> np.ndarray:
    """The interior edges whose two faces carry different labels: the cuts of a segmentation.

    Parameters
    ----------
    mesh : Mesh
    labels : array_like of int, shape (n_faces,)
        As in `rand_index`.

    Returns
    -------
    ndarray of int
        Indices into ``mesh.edges``, ascending.

    Raises
    ------
    NodalError
        `mesh` not a Mesh, or labels not one integer per face of `mesh`.
    """
    mesh = _checked_mesh(mesh, "cut_edges")
    return _cut_edges(mesh, _face_codes(mesh, labels, "labels", "cut_edges"))


def _cut_edges(mesh: Mesh, codes: np.ndarray) -> np.ndarray:
    edge_of_side = mesh.face_edges.ravel()
    label_of_side = np.repeat(codes, 3)
    low = np.full(mesh.n_edges, np.iinfo(np.int64).max)
    high = np.full(mesh.n_edges, np.iinfo(np.int64).min)
    np.minimum.at(low, edge_of_side, label_of_side)
    np.maximum.at(high, edge_of_side, label_of_side)
    return np.flatnonzero(low != high)


def _unit_vertices(mesh: Mesh) -> np.ndarray:
    """The vertices scaled by a power of two to coordinates of magnitude in [1/2, 1).

    The cut discrepancy is a ratio of lengths (a distance over the average radius), so it does
    not change with the mesh's scale; computing it on coordinates of magnitude at most 1 keeps
    the squares and products of lengths finite for meshes scaled by 1e150 or 1e-150 alike. A
    power of two scales every float exactly, so on ordinary meshes the result is the same to
    the bit as on the stored coordinates.
    """
    largest = np.abs(mesh.vertices).max()
    if largest == 0:
        return mesh.vertices
    return np.ldexp(mesh.vertices, -int(np.frexp(largest)[1]))


def _edge_graph(mesh: Mesh, vertices: np.ndarray) -> tuple[sp.csr_matrix, np.ndarray]:
    """The mesh's edge graph weighted by edge length, and the lengths of ``mesh.edges``."""
    lengths = np.linalg.norm(vertices[mesh.edges[:, 1]] - vertices[mesh.edges[:, 0]], axis=1)
    n = mesh.n_vertices
    graph = sp.coo_matrix((lengths, (mesh.edges[:, 0], mesh.edges[:, 1])), shape=(n, n))
    return graph.tocsr(), lengths


def _average_radius(mesh: Mesh, vertices: np.ndarray) -> float:
    """Area-weighted mean distance from the surface to its area centroid (Chen et al. 2009)."""
    corners = vertices[mesh.faces]
    areas = 0.5 * np.linalg.norm(
        np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1
    )
    centroids = corners.mean(axis=1)
    center = areas @ centroids / areas.sum()
    return float(areas @ np.linalg.norm(centroids - center, axis=1) / areas.sum())


def cut_discrepancy(first, second, *, mesh: Mesh) -> float:
    """The cut discrepancy: how far the cuts of two segmentations lie from each other.

    Chen et al. 2009, Section 4.1: with ``C1``, ``C2`` the cut curves and ``d_G`` the geodesic
    distance on the surface, ``DCD(S1 => S2)`` is the mean over the points of ``C1`` of their
    distance to ``C2``, and ``CD = (DCD(S1 => S2) + DCD(S2 => S1)) / avgRadius``, ``avgRadius``
    the mean distance from the surface to its centroid.

    Parameters
    ----------
    first, second : array_like of int, shape (n_faces,)
        As in `rand_index`.
    mesh : Mesh
        The mesh whose faces both segmentations label (keyword-only, as for every measure the
        labels come first).

    Returns
    -------
    float
        0 when the cuts coincide, or when neither segmentation has a cut; NaN when exactly one
        has none (the distance to an empty set is undefined). Symmetric in `first` and `second`.

    Raises
    ------
    NodalError
        `mesh` not a Mesh, or labels not one integer per face of `mesh`.

    Notes
    -----
    Approximations, documented because the benchmark's curves are polylines on the surface:
    the cuts are the mesh edges between faces of different labels (exact for face labels); the
    geodesic distance is the shortest path along mesh edges (Dijkstra from every vertex of the
    other cut at once), which overestimates the surface geodesic by a few percent on regular
    triangulations and is exact where cuts share vertices; a cut edge's distance is the mean of
    its endpoints' distances, and the mean over a cut weighs each edge by its length. On a mesh
    of several components a cut in a component the other segmentation does not cut is infinitely
    far, and the result is infinite.
    """
    mesh = _checked_mesh(mesh, "cut_discrepancy")
    codes = [
        _face_codes(mesh, labels, name, "cut_discrepancy")
        for name, labels in (("first", first), ("second", second))
    ]
    return _cut_discrepancy(mesh, *codes)


def _cut_discrepancy(mesh: Mesh, first: np.ndarray, second: np.ndarray) -> float:
    cuts = [_cut_edges(mesh, first), _cut_edges(mesh, second)]
    empty = [c.size == 0 for c in cuts]
    if all(empty):
        return 0.0
    if any(empty):
        return float("nan")
    vertices = _unit_vertices(mesh)
    graph, lengths = _edge_graph(mesh, vertices)
    directed = []
    for source, target in ((cuts[1], cuts[0]), (cuts[0], cuts[1])):
        sources = np.unique(mesh.edges[source])
        distance = csgraph.dijkstra(graph, directed=False, indices=sources, min_only=True)
        edge_distance = distance[mesh.edges[target]].mean(axis=1)
        directed.append(lengths[target] @ edge_distance / lengths[target].sum())
    return float(sum(directed) / _average_radius(mesh, vertices))


@dataclass(frozen=True)
class SegmentationErrors:
    """Every benchmark measure between two segmentations, as distances (0 = identical).

    Attributes
    ----------
    rand_index : float
        ``1 - RI`` (`rand_index`).
    gce, lce : float
        The global and local consistency errors (`consistency_errors`).
    cut_discrepancy : float or None
        `cut_discrepancy`; None when no mesh was given.
    """

    rand_index: float
    gce: float
    lce: float
    cut_discrepancy: float | None = None

    def to_dict(self) -> dict:
        """The measures by name (without the cut discrepancy when there is none)."""
        out = asdict(self)
        if self.cut_discrepancy is None:
            del out["cut_discrepancy"]
        return out


def segmentation_errors(first, second, *, mesh: Mesh | None = None, weights=None):
    """Every benchmark measure between two segmentations, as distances (0 = identical).

    Parameters
    ----------
    first, second : array_like of int, shape (n_faces,)
        As in `rand_index`.
    mesh : Mesh, optional
        Needed for the cut discrepancy (None without it).
    weights : array_like, optional
        Face weights for the Rand index and the consistency errors (see `rand_index`).

    Returns
    -------
    SegmentationErrors

    Raises
    ------
    NodalError
        As `rand_index` and `cut_discrepancy`.
    """
    a, b, w = _pair(first, second, weights)
    contingency = _contingency(a, b, w)
    gce, lce = _consistency_errors(contingency, w)
    cut = None
    if mesh is not None:
        mesh = _checked_mesh(mesh, "segmentation_errors")
        if a.size != mesh.n_faces:
            raise NodalError(
                f"segmentation_errors: {a.size} labels for a mesh of {mesh.n_faces} faces "
                f"({mesh.name}); pass one label per face"
            )
        cut = _cut_discrepancy(mesh, a, b)
    return SegmentationErrors(1.0 - _rand_index(contingency, w), gce, lce, cut)


def match_labels(first, second, *, weights=None) -> tuple[np.ndarray, float]:
    """Rename the labels of `second` to agree best with `first`, and the agreement reached.

    The renaming maximises the total weight of faces whose labels agree over one-to-one
    matchings of the labels: an assignment problem on the contingency table, solved exactly
    (Hungarian method, Kuhn 1955; `scipy.optimize.linear_sum_assignment`).

    Parameters
    ----------
    first, second : array_like of int, shape (n_faces,)
        As in `rand_index`; `first` is the reference.
    weights : array_like, optional
        Face weights (e.g. areas); default 1.

    Returns
    -------
    matched : ndarray of int64
        `second` renamed: a label matched to a label of `first` takes its name; unmatched labels
        (when `second` has more) get new names above the largest of `first`. Read-only.
    agreement : float
        Weighted fraction of faces whose matched label equals the label of `first`, in [0, 1].

    Raises
    ------
    NodalError
        As `rand_index`.
    """
    from scipy.optimize import linear_sum_assignment

    reference, _, w = _pair(first, second, weights)
    names = np.unique(np.asarray(first))
    codes = _codes(second, "second")
    overlap = _contingency(codes, reference, w)[0].toarray()
    rows, cols = linear_sum_assignment(overlap, maximize=True)
    # Labels of `first` are integers (or integral floats within 2**53): int64 names them.
    ref_names = names.astype(np.int64)
    new_names = np.empty(overlap.shape[0], dtype=np.int64)
    unmatched = np.setdiff1d(np.arange(overlap.shape[0]), rows)
    new_names[rows] = ref_names[cols]
    new_names[unmatched] = ref_names.max() + 1 + np.arange(unmatched.size)
    agreement = min(overlap[rows, cols].sum() / w.sum(), 1.0)
    matched = new_names[codes]
    matched.flags.writeable = False
    return matched, float(agreement)
