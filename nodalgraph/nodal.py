"""Nodal sets and nodal domains of functions on meshes (Reuter et al. 2009, Section 4.1).

A function given by its DOF values is read as the piecewise-linear (PL) interpolant on a triangle
mesh: the input mesh for P1-type operators (order 1), the refined mesh whose vertices are the DOFs
for P2/P3 (`nodalgraph.refine.dof_mesh`; for P3 the 1 -> 9 split). On that PL function everything
is exact:

- The nodal set is ``f^{-1}(0)``: inside a triangle with values of both strict signs it is one
  straight segment between two edge crossings (or a zero vertex and a crossing); an edge whose two
  ends are exactly zero is a nodal segment; a triangle whose three corners are zero is a 2-D piece
  of the nodal set (its area is reported, its outline counts as nodal line).
- A nodal domain is a connected component of ``{f > 0}`` or ``{f < 0}``. The positive part of a
  triangle is convex and contains the triangle's positive corners, and two positive parts of
  neighbouring triangles meet exactly when the shared edge has a positive end, so the positive
  domains are the connected components of the graph of positive vertices joined by mesh edges with
  two positive ends (and likewise for negative). A vertex where ``f`` is exactly 0 belongs to no
  domain: two regions that touch only at a zero vertex are separate domains, as in the continuous
  definition (they are reported as a point contact).
- Signs are exact (``f > 0``, ``f < 0``, ``f == 0``): no tolerance enters. Computed eigenfunctions
  almost never vanish exactly at a vertex; exact test functions and Dirichlet boundary DOFs do.
- The domains of ``f`` and ``c f`` are the same for every ``c > 0``: the signs are read from the
  values as given, and the crossings from the values divided by their largest magnitude, so that
  no product of two values over- or underflows.

On a generic mesh a crossing of two nodal lines falls inside a triangle, where the PL zero set is
a single segment: two of the four domains that meet at the crossing merge (the pair whose sign the
interpolant gives the triangle's majority). Crossings are kept only when the mesh has a vertex
exactly at the crossing, where the value is exactly zero (a singular point of the nodal set).

Conventions: an eigenfunction is named by its 1-based ``index`` as in the paper, ``index = 1``
being the first column of ``spectrum.eigenvectors`` (the constant on closed meshes and under
Neumann conditions, the first Dirichlet eigenfunction under Dirichlet conditions); ``index = 2``
is then the first non-constant eigenfunction of a closed mesh. A function of one's own is given by
keyword, ``values=``, with an operator (one value per DOF) or a mesh (one value per vertex).
Nodal domains are numbered from 0 (a ``domain`` is always a 0-based id).

Everything is vectorised; nothing loops over faces or vertices in Python. A partition of the
vertices into small connected patches is computed once per mesh and shared by all its functions.
A function then costs a few O(V) sign scans by patch, one O(F) gather for the face labels, and
work proportional to the patches its nodal set crosses: patches of one strict sign are contracted
to single nodes before the connected components are taken (Reuter et al. 2009, Section 4.2:
linear in the number of triangles, and the nodal set linear in the number of crossed edges).
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components, depth_first_order

from .eigen import Spectrum
from .errors import NodalError, describe_value
from .mesh import Mesh
from .sources import resolve_function

__all__ = [
    "CourantReport",
    "NodalDecomposition",
    "NodalError",
    "NodalSet",
    "courant_report",
    "nodal_domains",
    "nodal_set",
]


# ---------------------------------------------------------------------------------------------
# Per-mesh patches, computed once and shared by every function on the mesh.


#: Patches are the connected pieces of the mesh inside cubes of this many mean edge lengths: a
#: few dozen vertices each, so that the cubes a nodal line crosses hold few vertices. 4 to 8
#: cost the same within 10% on a 1M-face mesh (fewer patches against more loose vertices).
PATCH_EDGE_LENGTHS = 6.0


#: Values of an eigenfunction at most this fraction of its largest magnitude are exact zeros
#: (`nodal_set`, `nodal_domains` of a Spectrum): rounding lies far below it (~1e-15 relative),
#: and every value the solver can resolve far above it.
EIGENVECTOR_ZERO = float(np.sqrt(np.finfo(float).eps))


@dataclass(frozen=True, eq=False)
class _Patches:
    """A partition of the vertices into small connected patches, and the edges between them.

    A patch without a zero vertex and without a sign change lies in one nodal domain (it is
    connected), so the domain labelling contracts it to one node; only the patches the nodal set
    crosses are labelled vertex by vertex. The result is the same as labelling the components of
    the full same-sign vertex graph, at a cost proportional to the number of patches plus the
    vertices near the nodal set, instead of all vertices and edges. The per-patch totals (vertex,
    edge and face counts, face areas and moments) let the per-domain sums skip uniform patches.
    """

    patch: np.ndarray  # (V,) patch of each vertex
    n_patches: int
    order: np.ndarray  # (V,) vertices sorted by patch
    starts: np.ndarray  # (P + 1,) where each patch starts in `order`
    min_vertex: np.ndarray  # (P,) lowest vertex of each patch
    intra: np.ndarray  # edges inside patches, grouped by patch
    intra_starts: np.ndarray  # (P + 1,)
    pairs: np.ndarray  # (Q, 2) patches joined by at least one edge, pa < pb
    pair_edges: np.ndarray  # the edges between patches, grouped by pair
    pair_starts: np.ndarray  # (Q + 1,)
    face_patch: np.ndarray  # (F,) patch of each face's corner 0
    face_order: np.ndarray  # (F,) faces grouped by `face_patch`
    face_starts: np.ndarray  # (P + 1,)
    face_area_sums: np.ndarray  # (P,) total area of each group of faces
    face_moments: np.ndarray  # (3, F) area times centroid of each face, by coordinate
    face_moment_sums: np.ndarray  # (3, P) their sums by group of faces
    vertex_counts: np.ndarray  # (P,) vertices of each patch
    intra_counts: np.ndarray  # (P,) edges inside each patch
    pair_counts: np.ndarray  # (Q,) edges between each pair of patches
    face_counts: np.ndarray  # (P,) faces in each group
    identity_faces: np.ndarray  # arange(F), read-only: the parent faces of an order-1 function


def _make_patches(mesh: Mesh) -> _Patches:
    n = mesh.n_vertices
    edges, faces = mesh.edges, mesh.faces
    size = PATCH_EDGE_LENGTHS * mesh.mean_edge_length
    cells = np.floor((mesh.vertices - mesh.vertices.min(axis=0)) / size).astype(np.int64)
    cube = np.ravel_multi_index(cells.T, tuple(cells.max(axis=0) + 1))
    inside = cube[edges[:, 0]] == cube[edges[:, 1]]
    graph = sp.coo_matrix(
        (np.ones(int(inside.sum())), (edges[inside, 0], edges[inside, 1])), shape=(n, n)
    )
    n_patches, patch = connected_components(graph, directed=False)
    patch = patch.astype(np.int64)  # scipy gives int32; pair keys below need 64 bits
    order = np.argsort(patch, kind="stable")
    counts = np.bincount(patch, minlength=n_patches)
    starts = np.concatenate([[0], np.cumsum(counts)])
    pe0, pe1 = patch[edges[:, 0]], patch[edges[:, 1]]
    intra = np.flatnonzero(inside)
    intra = intra[np.argsort(pe0[intra], kind="stable")]
    intra_starts = np.concatenate([[0], np.cumsum(np.bincount(pe0[intra], minlength=n_patches))])
    inter = np.flatnonzero(~inside)
    lo = np.minimum(pe0[inter], pe1[inter])
    hi = np.maximum(pe0[inter], pe1[inter])
    keys, pair_of_edge = np.unique(lo * n_patches + hi, return_inverse=True)
    by_pair = np.argsort(pair_of_edge, kind="stable")
    face_patch = patch[faces[:, 0]]
    face_counts = np.bincount(face_patch, minlength=n_patches)
    centroids = np.take(mesh.vertices, faces, axis=0).mean(axis=1)
    moments = np.ascontiguousarray((mesh.face_areas[:, None] * centroids).T)
    moment_sums = np.stack(
        [np.bincount(face_patch, weights=moments[j], minlength=n_patches) for j in range(3)]
    )
    pair_counts = np.bincount(pair_of_edge, minlength=keys.size)
    intra_counts = np.bincount(pe0[intra], minlength=n_patches)
    identity = np.arange(faces.shape[0])
    identity.setflags(write=False)
    return _Patches(
        patch=patch,
        n_patches=int(n_patches),
        order=order,
        starts=starts,
        min_vertex=order[starts[:-1]],
        intra=intra,
        intra_starts=intra_starts,
        pairs=np.stack([keys // n_patches, keys % n_patches], axis=1),
        pair_edges=inter[by_pair],
        pair_starts=np.concatenate(
            [[0], np.cumsum(np.bincount(pair_of_edge, minlength=keys.size))]
        ),
        face_patch=face_patch,
        face_order=np.argsort(face_patch, kind="stable"),
        face_starts=np.concatenate([[0], np.cumsum(face_counts)]),
        face_area_sums=np.bincount(face_patch, weights=mesh.face_areas, minlength=n_patches),
        face_moments=moments,
        face_moment_sums=moment_sums,
        vertex_counts=counts,
        intra_counts=intra_counts,
        pair_counts=pair_counts,
        face_counts=face_counts,
        identity_faces=identity,
    )


# A memo keyed weakly by the mesh (a value must not keep its key alive): the patches of a mesh
# cost more than one function's nodal domains and are the same for all of them (the DOF mesh of
# a P2/P3 operator is kept likewise by `nodalgraph.sources.pl_mesh`); nothing else is kept
# between calls.
_PATCHES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _patches(mesh: Mesh) -> _Patches:
    patches = _PATCHES.get(mesh)
    if patches is None:
        patches = _PATCHES[mesh] = _make_patches(mesh)
    return patches


# Rows of 2-D arrays are gathered with ``np.take(array, rows, axis=0)``, which NumPy runs several
# times faster than ``array[rows]`` (see benchmarks/README.md); the result is the same.


def _read_only(*arrays: np.ndarray) -> None:
    for array in arrays:
        array.setflags(write=False)


def _ranges(starts: np.ndarray, ends: np.ndarray) -> np.ndarray:
    """The concatenation of ``arange(s, e)`` over the pairs, vectorised."""
    lengths = ends - starts
    before = np.cumsum(lengths) - lengths
    return np.repeat(starts - before, lengths) + np.arange(int(lengths.sum()))


# ---------------------------------------------------------------------------------------------
# Input resolution: (spectrum, index), or (operator or mesh, values=...).


@dataclass(frozen=True, eq=False)
class _Function:
    """A resolved input: where the PL function lives and its values."""

    mesh: Mesh  # the input mesh
    pl_mesh: Mesh  # the mesh of the PL interpolant
    parent: np.ndarray | None  # input face of each PL face, None for order 1
    values: np.ndarray  # (n_dofs,) as given, read-only
    unit: np.ndarray  # values / max |values|: what crossings are computed from
    signs: np.ndarray  # (n_dofs,) int8
    spectrum: Spectrum | None
    index: int | None


def _resolve(where: str, source, index, values) -> _Function:
    function = resolve_function(where, source, index, values)
    array = function.values
    if function.spectrum is not None:
        if not array.any():
            raise NodalError(f"{where}: eigenfunction {function.index} is zero at every DOF")
        # An eigenfunction that vanishes on a set of DOFs (odd under a symmetry of the mesh, or
        # living on another component) is computed there as rounding, ~1e-15 of its largest
        # value, with random signs: sliver domains that change with the numbering. Values that
        # small are below any solver's accuracy, and are taken as the zeros they are.
        array = np.array(array)
        array[np.abs(array) <= EIGENVECTOR_ZERO * np.abs(array).max()] = 0.0
        array.setflags(write=False)
    elif not array.any():
        raise NodalError(
            f"{where}: values are zero at every DOF: the whole surface is its nodal set and it "
            "has no nodal domains; pass a function that is nonzero somewhere"
        )
    # Dividing by the largest magnitude keeps every crossing and area fraction free of over- and
    # underflow for any scale of the function; the signs are taken from the values as given.
    unit = array / np.abs(array).max()
    return _Function(
        mesh=function.mesh,
        pl_mesh=function.pl_mesh,
        parent=function.parent,
        values=array,
        unit=unit,
        signs=np.sign(array).astype(np.int8),
        spectrum=function.spectrum,
        index=function.index,
    )


# ---------------------------------------------------------------------------------------------
# The nodal set.


@dataclass(frozen=True, eq=False)
class NodalSet:
    """The zero set of a piecewise-linear function, as straight segments and polylines.

    Every array is read-only.

    Attributes
    ----------
    mesh : Mesh
        The mesh the PL function lives on (the input mesh for order 1, the DOF mesh otherwise).
    index : int or None
        The 1-based eigenfunction index, None for a function given by values.
    points : ndarray of float64, shape (n_points, 3)
        The nodal points: zero vertices and edge crossings ``p_u + t (p_v - p_u)`` with
        ``t = f_u / (f_u - f_v)`` (the zero of the linear interpolant on the edge ``(u, v)``).
    point_vertex : ndarray of int64, shape (n_points,)
        The mesh vertex of each point where it is a zero vertex, else -1.
    point_edge : ndarray of int64, shape (n_points,)
        The mesh edge (row of ``mesh.edges``) of each crossing point, else -1.
    point_fractions : ndarray of float64, shape (n_points,)
        For a crossing, ``t`` in (0, 1): where it lies along its edge, from ``mesh.edges[e, 0]``
        to ``mesh.edges[e, 1]``; NaN for a zero vertex.
    segments : ndarray of int64, shape (n_segments, 2)
        Point indices of each straight piece: first one per triangle with values of both strict
        signs (`n_face_segments` of them, in face order), then one per zero edge that borders a
        triangle not entirely zero. A face segment ``(p, q)`` runs from the point on the side
        from the triangle's lone-sign corner ``j`` to corner ``j + 1`` to the point on the side
        from corner ``j + 2`` back to corner ``j`` (see `NodalDecomposition.split_corners`).
    segment_faces : ndarray of int64, shape (n_segments,)
        The triangle of each face segment; for a zero edge, a triangle beside it that is not
        entirely zero.
    segment_lengths : ndarray of float64, shape (n_segments,)
        In the mesh's length unit.
    n_face_segments : int
        How many of the segments lie inside a triangle (the rest are zero edges).
    isolated_vertices : ndarray of int64
        Zero vertices on no segment (isolated points of the zero set, e.g. a zero extremum).
    zero_faces : ndarray of int64
        Triangles whose three corners are zero (2-D pieces of the nodal set), sorted.
    length : float
        The total length ``L(Gamma)`` of the 1-D part.
    degrees : ndarray of int64, shape (n_points,)
        Number of segments at each point.
    singular_points : ndarray of int64
        Points where three or more segments meet (where nodal lines cross; Reuter et al. 2009,
        Section 4.1).
    end_points : ndarray of int64
        Points with a single segment (lines ending on the mesh boundary).
    """

    mesh: Mesh
    index: int | None
    points: np.ndarray
    point_vertex: np.ndarray
    point_edge: np.ndarray
    point_fractions: np.ndarray
    segments: np.ndarray
    segment_faces: np.ndarray
    segment_lengths: np.ndarray
    n_face_segments: int
    isolated_vertices: np.ndarray
    zero_faces: np.ndarray

    @property
    def length(self) -> float:
        return float(self.segment_lengths.sum())

    @cached_property
    def degrees(self) -> np.ndarray:
        degrees = np.bincount(self.segments.ravel(), minlength=self.points.shape[0])
        degrees.setflags(write=False)
        return degrees

    @cached_property
    def singular_points(self) -> np.ndarray:
        points = np.flatnonzero(self.degrees >= 3)
        points.setflags(write=False)
        return points

    @cached_property
    def end_points(self) -> np.ndarray:
        points = np.flatnonzero(self.degrees == 1)
        points.setflags(write=False)
        return points

    @cached_property
    def lines(self) -> tuple[np.ndarray, ...]:
        """The segments chained into polylines, as read-only arrays of point indices.

        A line runs between two points whose degree is not 2 (end or singular points), or is a
        closed loop of degree-2 points; a closed line repeats its first point at the end. Lines
        are ordered by their lowest point index, and each starts at its lowest admissible point,
        so the result is deterministic.
        """
        n_points = self.points.shape[0]
        n_segments = self.segments.shape[0]
        if n_segments == 0:
            return ()
        degree = self.degrees
        # Every segment end at a break point (degree != 2) gets its own copy of that point, so
        # that each connected component of the graph is a simple path or a simple cycle.
        ends = self.segments.copy()
        is_break = degree[ends] != 2
        copies = n_points + np.arange(2 * n_segments).reshape(n_segments, 2)
        ends = np.where(is_break, copies, ends)
        n_nodes = n_points + 2 * n_segments
        graph = sp.coo_matrix(
            (np.ones(n_segments), (ends[:, 0], ends[:, 1])), shape=(n_nodes, n_nodes)
        ).tocsr()
        graph = graph + graph.T
        _, labels = connected_components(graph, directed=False)
        original = np.concatenate([np.arange(n_points), self.segments.ravel()])
        used = np.zeros(n_nodes, dtype=bool)
        used[ends.ravel()] = True
        node_degree = np.asarray((graph > 0).sum(axis=1)).ravel()
        nodes = np.flatnonzero(used)
        comp_of = labels[nodes]
        # Start of each component: its lowest-index node among degree-1 nodes (a path), else its
        # lowest-index node (a cycle).
        key = np.where(node_degree[nodes] == 1, 0, 1)
        order = np.lexsort((nodes, original[nodes], key, comp_of))
        first = np.unique(comp_of[order], return_index=True)[1]
        starts = nodes[order[first]]
        # One depth-first walk from an extra root joined to every start: the walk enters each
        # component (a path or a cycle) at its start and runs along it before leaving, so one
        # traversal orders every line (a walk per line would cost O(n_nodes) each).
        root = n_nodes
        hub = sp.coo_matrix(
            (np.ones(starts.size), (np.full(starts.size, root), starts)),
            shape=(n_nodes + 1, n_nodes + 1),
        )
        walk = depth_first_order(
            sp.block_diag([graph, sp.csr_matrix((1, 1))]).tocsr() + hub + hub.T,
            root,
            directed=False,
            return_predecessors=False,
        )[1:]
        cuts = np.flatnonzero(np.isin(walk, starts))
        pieces = np.split(walk, cuts[1:])
        # In the order of `starts` (components by label), so that ties of the sort below keep it.
        by_node = np.argsort(walk[cuts])
        pieces = [pieces[k] for k in by_node[np.searchsorted(walk[cuts][by_node], starts)]]
        lines = [
            original[np.append(piece, piece[0]) if node_degree[piece[0]] == 2 else piece]
            for piece in pieces
        ]
        lines.sort(key=lambda line: int(line.min()))
        _read_only(*lines)
        return tuple(lines)

    def polylines(self) -> list[np.ndarray]:
        """The `lines` as coordinate arrays of shape (n, 3)."""
        return [self.points[line] for line in self.lines]


def nodal_set(source, index=None, *, values=None) -> NodalSet:
    """The nodal set of an eigenfunction, or of any function given by its DOF values.

    Parameters
    ----------
    source : Spectrum, Operator or Mesh
        A spectrum (with `index`), an operator (with `values`, one per DOF) or a mesh (with
        `values`, one per vertex, read as P1).
    index : int, optional
        With a spectrum: the eigenfunction's index, counting from 1 as in the paper (``index=1``
        is the first eigenvector, the constant on closed meshes and under Neumann conditions;
        ``index=2`` the first non-constant one). NumPy integers are accepted.
    values : array_like of shape (n_dofs,), keyword-only
        With an operator or a mesh: the function's finite real values. A masked array is accepted
        only without masked entries.

    Returns
    -------
    NodalSet
        On the PL mesh of the function (see the module notes; for P2/P3 the DOF mesh).

    Raises
    ------
    NodalError
        A `source` of another type, an `index` that is not an integer in ``1..k`` (or given with
        an operator or mesh), `values` missing, of the wrong shape or type, NaN, infinite, masked
        or zero everywhere (or given with a spectrum).

    Notes
    -----
    Reuter et al. 2009, Section 4.1: ``Gamma_i = f_i^{-1}(0)``, nodal lines and singular points;
    the extraction is linear in the number of crossed edges (the faces are scanned once by sign).
    """
    function = _resolve("nodal_set", source, index, values)
    pieces = _nodal_pieces(function)
    return _make_nodal_set(function, pieces)


@dataclass(frozen=True)
class _Sweep:
    """Which patches the nodal set touches, and the only edges that can matter there."""

    uniform: np.ndarray  # (P,) patches of one strict sign
    patch_sign: np.ndarray  # (P,) that sign (meaningful where uniform)
    patch_magnitude: np.ndarray  # (P,) the largest |f| in each patch
    crossed_patches: np.ndarray  # patches that are not uniform
    loose: np.ndarray  # vertices of the crossed patches
    joined_pairs: np.ndarray  # pairs of uniform patches of the same sign
    candidates: np.ndarray  # every edge not inside or between uniform same-sign patches
    candidate_codes: np.ndarray  # 3 c_u + c_v of each candidate edge, c = sign + 1


def _sweep(mesh: Mesh, patches: _Patches, values: np.ndarray, signs: np.ndarray) -> _Sweep:
    """One pass over the vertices by patch: O(V) cheap operations, then only local work.

    Every strict sign change and every zero vertex lies in a crossed patch or on an edge
    between uniform patches of opposite signs, so the candidate edges contain all of them.
    """
    codes = (signs + 1).astype(np.uint8)
    by_patch = np.take(values, patches.order)
    low = np.minimum.reduceat(by_patch, patches.starts[:-1])
    high = np.maximum.reduceat(by_patch, patches.starts[:-1])
    uniform = (low > 0) | (high < 0)
    patch_sign = np.sign(low).astype(np.int8)
    crossed = np.flatnonzero(~uniform)
    loose = patches.order[_ranges(patches.starts[crossed], patches.starts[crossed + 1])]
    pa, pb = patches.pairs[:, 0], patches.pairs[:, 1]
    both_uniform = uniform[pa] & uniform[pb]
    same_sign = patch_sign[pa] == patch_sign[pb]
    mixed = np.flatnonzero(~(both_uniform & same_sign))
    candidates = np.concatenate(
        [
            patches.pair_edges[_ranges(patches.pair_starts[mixed], patches.pair_starts[mixed + 1])],
            patches.intra[
                _ranges(patches.intra_starts[crossed], patches.intra_starts[crossed + 1])
            ],
        ]
    )
    ends = np.take(mesh.edges, candidates, axis=0)
    candidate_codes = codes[ends[:, 0]] * np.uint8(3) + codes[ends[:, 1]]
    return _Sweep(
        uniform=uniform,
        patch_sign=patch_sign,
        patch_magnitude=np.maximum(high, -low),
        crossed_patches=crossed,
        loose=loose,
        joined_pairs=np.flatnonzero(both_uniform & same_sign),
        candidates=candidates,
        candidate_codes=candidate_codes,
    )


@dataclass(frozen=True)
class _Pieces:
    patches: _Patches
    sweep: _Sweep
    crossed: np.ndarray  # faces with both strict signs, sorted
    lone: np.ndarray  # the corner (0, 1, 2) of each crossed face whose sign is alone
    lone_positive: np.ndarray  # whether that corner is positive
    positive_fraction: np.ndarray  # positive area fraction of each crossed face
    lone_fraction: np.ndarray  # area fraction of the lone corner's part
    crossed_positive: np.ndarray  # a positive corner (vertex) of each crossed face
    crossed_negative: np.ndarray  # a negative corner (vertex) of each crossed face
    face_nodes: np.ndarray  # (n_crossed, 2) node ids of the face segment
    zero_edges: np.ndarray  # edges with two zero ends bordering a face not entirely zero
    zero_edge_faces: np.ndarray  # a face beside each such edge that is not entirely zero
    zero_corner_faces: np.ndarray  # faces with at least one zero corner, sorted
    zero_faces: np.ndarray  # faces with three zero corners, sorted


def _faces_of(mesh: Mesh, edges: np.ndarray) -> np.ndarray:
    faces = np.take(mesh.edge_faces, edges, axis=0).ravel()
    return np.unique(faces[faces >= 0])


def _nodal_pieces(function: _Function) -> _Pieces:
    """The crossed faces, their positive area fractions and their nodal segments.

    Node ids: vertex v is v, the crossing on edge e is ``n_vertices + e``. A triangle has values
    of both strict signs iff one of its edges has (a zero corner leaves the other two).
    """
    mesh, signs, unit = function.pl_mesh, function.signs, function.unit
    n_vertices = signs.shape[0]
    patches = _patches(mesh)
    sweep = _sweep(mesh, patches, function.values, signs)
    codes = sweep.candidate_codes
    crossed = _faces_of(mesh, sweep.candidates[(codes == 2) | (codes == 6)])
    corners = np.take(mesh.faces, crossed, axis=0)
    fs = signs[corners]
    fv = unit[corners]
    lone_sign = np.where((fs > 0).sum(axis=1) == 1, 1, -1).astype(np.int8)
    lone = np.argmax(fs == lone_sign[:, None], axis=1)
    rows = np.arange(crossed.size)
    k1, k2 = (lone + 1) % 3, (lone + 2) % 3
    a, b, c = fv[rows, lone], fv[rows, k1], fv[rows, k2]
    # The lone corner's part is the triangle cut off at t = a / (a - b) and a / (a - c) along
    # its two sides: area fraction t_ab t_ac (b or c may be 0). Each t is a ratio of values of
    # at most unit magnitude, so neither factor over- or underflows.
    lone_fraction = (a / (a - b)) * (a / (a - c))
    positive_fraction = np.where(lone_sign > 0, lone_fraction, 1.0 - lone_fraction)
    lone_vertex = corners[rows, lone]
    # Opposite the lone corner, one of b, c has the other strict sign (b, c are not both 0).
    other_vertex = np.where(b != 0, corners[rows, k1], corners[rows, k2])
    side_ab = mesh.face_edges[crossed, lone]
    side_ca = mesh.face_edges[crossed, k2]
    node_ab = np.where(b == 0, corners[rows, k1], n_vertices + side_ab)
    node_ca = np.where(c == 0, corners[rows, k2], n_vertices + side_ca)
    zero_candidates = sweep.candidates[codes == 4]
    opposite = np.take(mesh.edge_opposite_vertices, zero_candidates, axis=0)
    opposite_sign = np.where(opposite >= 0, signs[np.maximum(opposite, 0)], 0)
    bordering = (opposite_sign != 0).any(axis=1)
    zero_edges = zero_candidates[bordering]
    side = np.argmax(opposite_sign[bordering] != 0, axis=1)
    zero_edge_faces = mesh.edge_faces[zero_edges, side]
    zero_corner_faces = _faces_of(mesh, sweep.candidates[(codes // 3 == 1) | (codes % 3 == 1)])
    all_zero = (signs[np.take(mesh.faces, zero_corner_faces, axis=0)] == 0).all(axis=1)
    return _Pieces(
        patches=patches,
        sweep=sweep,
        crossed=crossed,
        lone=lone,
        lone_positive=lone_sign > 0,
        positive_fraction=positive_fraction,
        lone_fraction=lone_fraction,
        crossed_positive=np.where(lone_sign > 0, lone_vertex, other_vertex),
        crossed_negative=np.where(lone_sign > 0, other_vertex, lone_vertex),
        face_nodes=np.stack([node_ab, node_ca], axis=1),
        zero_edges=zero_edges,
        zero_edge_faces=zero_edge_faces,
        zero_corner_faces=zero_corner_faces,
        zero_faces=zero_corner_faces[all_zero],
    )


def _make_nodal_set(function: _Function, pieces: _Pieces) -> NodalSet:
    mesh, signs, unit = function.pl_mesh, function.signs, function.unit
    n_vertices = signs.shape[0]
    segment_nodes = np.concatenate(
        [pieces.face_nodes, np.take(mesh.edges, pieces.zero_edges, axis=0)]
    )
    nodes, inverse = np.unique(segment_nodes, return_inverse=True)
    segments = inverse.reshape(-1, 2)
    is_vertex = nodes < n_vertices
    point_vertex = np.where(is_vertex, nodes, -1)
    point_edge = np.where(is_vertex, -1, nodes - n_vertices)
    edge = np.take(mesh.edges, point_edge[~is_vertex], axis=0)
    fu, fv = unit[edge[:, 0]], unit[edge[:, 1]]
    fractions = np.full(nodes.size, np.nan)
    fractions[~is_vertex] = fu / (fu - fv)
    points = np.empty((nodes.size, 3))
    points[is_vertex] = np.take(mesh.vertices, nodes[is_vertex], axis=0)
    pu = np.take(mesh.vertices, edge[:, 0], axis=0)
    pv = np.take(mesh.vertices, edge[:, 1], axis=0)
    points[~is_vertex] = pu + fractions[~is_vertex, None] * (pv - pu)
    lengths = np.linalg.norm(points[segments[:, 1]] - points[segments[:, 0]], axis=1)
    zero_vertices = np.flatnonzero(signs == 0)
    on_segment = np.isin(zero_vertices, nodes[is_vertex])
    segment_faces = np.concatenate([pieces.crossed, pieces.zero_edge_faces])
    isolated = zero_vertices[~on_segment]
    zero_faces = pieces.zero_faces
    _read_only(
        points, point_vertex, point_edge, fractions, segments, segment_faces, lengths, isolated
    )
    _read_only(zero_faces)
    return NodalSet(
        mesh=mesh,
        index=function.index,
        points=points,
        point_vertex=point_vertex,
        point_edge=point_edge,
        point_fractions=fractions,
        segments=segments,
        segment_faces=segment_faces,
        segment_lengths=lengths,
        n_face_segments=int(pieces.crossed.size),
        isolated_vertices=isolated,
        zero_faces=zero_faces,
    )


# ---------------------------------------------------------------------------------------------
# Nodal domains.


@dataclass(frozen=True, eq=False)
class NodalDecomposition:
    """The nodal domains of a function: labels, signs, exact areas, boundaries and adjacency.

    Domains are numbered ``0..n_domains-1`` (a ``domain`` is always such a 0-based id) in the
    order of their lowest DOF index: deterministic, and unchanged by a sign flip or a positive
    scale of the function. Label -1 means "on the nodal set". Lengths, areas and positions are in
    the mesh's units; every array is read-only.

    Attributes
    ----------
    mesh : Mesh
        The input mesh.
    spectrum : Spectrum or None
        The spectrum the eigenfunction came from; None for a function given by values.
    index : int or None
        The eigenfunction's 1-based index in `spectrum` (see `nodal_domains`); None for a
        function given by values.
    eigenvalue : float or None
        ``spectrum.eigenvalues[index - 1]``; None for a function given by values.
    values : ndarray of float64, shape (n_dofs,)
        The function's DOF values.
    n_domains : int
    signs : ndarray of int8, shape (n_domains,)
        +1 for a component of ``{f > 0}``, -1 for ``{f < 0}``.
    areas : ndarray of float64, shape (n_domains,)
        Exact areas of the PL domains: crossed triangles are split along the zero line (the part
        of the lone-sign corner ``a`` has area fraction ``t_ab t_ac`` with
        ``t_ab = f_a / (f_a - f_b)``).
    centroids : ndarray of float64, shape (n_domains, 3)
        Area-weighted centroid of each domain, exact over the split triangles (each part is a
        triangle or the rest of one); it lies off the surface in general.
    extreme_values : ndarray of float64, shape (n_domains,)
        The value of largest magnitude in each domain, with its sign (the sign of the domain):
        the largest ``|f|`` over its DOFs, where the PL function takes its extremes.
    extreme_dofs : ndarray of int64, shape (n_domains,)
        The DOF where it is taken (the lowest DOF index on ties).
    extreme_positions : ndarray of float64, shape (n_domains, 3)
        Where that DOF lies (``pl_mesh.vertices[extreme_dofs]``).
    euler_characteristics : ndarray of int64, shape (n_domains,)
        The Euler characteristic of each domain as an open surface, ``V - E + F`` of its piece
        of the mesh cut along the nodal set, with a point where the domain touches itself (a
        pinch at a zero vertex) counted once per side and a zero edge inside the domain (a slit)
        once per side. For an orientable domain of genus g with b boundary loops it is
        ``2 - 2 g - b``: 1 for a disc, 0 for an annulus or a band around a torus.
    dof_labels : ndarray of int64, shape (n_dofs,)
        Domain of each DOF, -1 at DOFs where the function is exactly zero.
    face_labels : ndarray of int64, shape (n_faces,)
        Domain of each face of the input mesh: the domain covering most of its area (ties go to
        the lower domain number); -1 for faces that lie entirely in the nodal set.
    boundary_lengths : ndarray of float64, shape (n_domains,)
        Perimeter of each domain: its nodal-line boundary plus the part of the mesh boundary in it.
    nodal_boundary_lengths : ndarray of float64, shape (n_domains,)
        The nodal-line part of the perimeter alone.
    n_boundary_loops : ndarray of int64, shape (n_domains,)
        Number of connected components of each domain's boundary curve (0 for a domain covering
        a whole closed component).
    adjacency : ndarray of int64, shape (n_pairs, 2)
        Pairs ``(d, e)``, ``d < e``, of domains that share a nodal line of positive length,
        sorted.
    adjacency_lengths : ndarray of float64, shape (n_pairs,)
        Length of the shared boundary of each pair.
    point_contacts : ndarray of int64, shape (n_contacts, 2)
        Pairs ``(d, e)``, ``d < e``, of domains that touch only at isolated points (zero
        vertices where nodal lines cross or end on the boundary), not along a line; sorted.
        Disjoint from `adjacency`.
    point_contact_dofs : ndarray of int64, shape (n_contacts,)
        For each such pair, the lowest zero DOF where they touch.
    nodal_set : NodalSet
    nodal_area : float
        Area of the triangles where the function is zero at all three corners.
    pl_mesh : Mesh
        The mesh of the PL interpolant (`mesh` for order 1, the DOF mesh otherwise).
    pl_face_labels : ndarray of int64, shape (pl_mesh.n_faces,)
        Majority-area domain of each PL face (-1 for faces in the nodal set).
    parent_face : ndarray of int64, shape (pl_mesh.n_faces,)
        The input face each PL face lies in.
    split_faces : ndarray of int64, shape (n_split,)
        The PL faces with values of both strict signs, which the nodal line splits in two;
        sorted, and the faces of the first `n_split` segments of `nodal_set`.
    split_corners : ndarray of int64, shape (n_split,)
        The corner ``j`` (0, 1 or 2) of each split face whose sign no other corner has.
    split_points : ndarray of int64, shape (n_split, 2)
        The face's nodal segment as `nodal_set` points ``(p, q)``: ``p`` on the side from corner
        ``j`` to ``j + 1``, ``q`` on the side from corner ``j + 2`` to ``j`` (a zero corner is
        its own point). The part of corner ``j`` is the triangle ``(corner j, p, q)``, the other
        part the rest, ``(p, corner j + 1, corner j + 2, q)``.
    split_domains : ndarray of int64, shape (n_split, 2)
        The domain of the part of corner ``j``, then of the other part.
    split_fractions : ndarray of float64, shape (n_split,)
        The area fraction of the part of corner ``j``.
    """

    mesh: Mesh
    spectrum: Spectrum | None
    index: int | None
    eigenvalue: float | None
    values: np.ndarray
    signs: np.ndarray
    areas: np.ndarray
    centroids: np.ndarray
    extreme_values: np.ndarray
    extreme_dofs: np.ndarray
    extreme_positions: np.ndarray
    euler_characteristics: np.ndarray
    dof_labels: np.ndarray
    face_labels: np.ndarray
    boundary_lengths: np.ndarray
    nodal_boundary_lengths: np.ndarray
    n_boundary_loops: np.ndarray
    adjacency: np.ndarray
    adjacency_lengths: np.ndarray
    point_contacts: np.ndarray
    point_contact_dofs: np.ndarray
    nodal_set: NodalSet
    nodal_area: float
    pl_mesh: Mesh
    pl_face_labels: np.ndarray
    parent_face: np.ndarray
    split_faces: np.ndarray
    split_corners: np.ndarray
    split_points: np.ndarray
    split_domains: np.ndarray
    split_fractions: np.ndarray

    @property
    def n_domains(self) -> int:
        """Number of nodal domains (the length of `signs`)."""
        return int(self.signs.size)

    @property
    def vertex_labels(self) -> np.ndarray:
        """Domain of each vertex of the input mesh (the first ``n_vertices`` DOFs)."""
        return self.dof_labels[: self.mesh.n_vertices]

    @property
    def n_positive(self) -> int:
        return int((self.signs > 0).sum())

    @property
    def n_negative(self) -> int:
        return int((self.signs < 0).sum())

    def domain_at_face(self, face: int) -> int:
        """The domain that covers most of input face `face` (-1 if it lies in the nodal set).

        Parameters
        ----------
        face : int
            A face of the input mesh, ``0..n_faces-1``.

        Returns
        -------
        int

        Raises
        ------
        NodalError
            `face` is not an integer in range.
        """
        if isinstance(face, (bool, np.bool_)) or not isinstance(face, (int, np.integer)):
            raise NodalError(
                f"domain_at_face: face must be an integer face index, got {describe_value(face)}"
            )
        if not 0 <= face < self.mesh.n_faces:
            raise NodalError(
                f"domain_at_face: face must lie in 0..{self.mesh.n_faces - 1}, got {face!r}"
            )
        return int(self.face_labels[face])

    def __repr__(self) -> str:
        return (
            f"NodalDecomposition(index={self.index}, n_domains={self.n_domains} "
            f"(+{self.n_positive}/-{self.n_negative}), nodal_length={self.nodal_set.length:.4g})"
        )


def nodal_domains(source, index=None, *, values=None) -> NodalDecomposition:
    """The nodal domains of an eigenfunction, or of any function given by its DOF values.

    Parameters
    ----------
    source : Spectrum, Operator or Mesh
        A spectrum (with `index`), an operator (with `values`, one per DOF) or a mesh (with
        `values`, one per vertex, read as P1).
    index : int, optional
        With a spectrum: the eigenfunction's index, counting from 1 as in the paper (``index=1``
        is the first eigenvector, the constant on closed meshes and under Neumann conditions;
        ``index=2`` the first non-constant one). NumPy integers are accepted.
    values : array_like of shape (n_dofs,), keyword-only
        With an operator or a mesh: the function's finite real values. A masked array is accepted
        only without masked entries.

    Returns
    -------
    NodalDecomposition

    Raises
    ------
    NodalError
        A `source` of another type, an `index` that is not an integer in ``1..k`` (or given with
        an operator or mesh), `values` missing, of the wrong shape or type, NaN, infinite, masked
        or zero everywhere (or given with a spectrum).

    Notes
    -----
    Reuter et al. 2009, Section 4.1: a nodal domain is a connected component of the complement
    of the nodal set; computed as connected components of the same-sign vertex graph (see the
    module notes), linear in the number of triangles.
    """
    function = _resolve("nodal_domains", source, index, values)
    pieces = _nodal_pieces(function)
    nodal = _make_nodal_set(function, pieces)
    return _decompose(function, pieces, nodal)


def _vertex_domains(mesh: Mesh, pieces: _Pieces, signs: np.ndarray):
    """Domain of each vertex (-1 at zero vertices), number of domains, sign of each domain.

    The connected components of the graph of nonzero vertices joined by edges with two ends of
    one sign, computed on the patch-contracted graph (see `_Patches`); domains are numbered in
    the order of their lowest vertex. Also returns the domain of each uniform patch (-1 for
    crossed patches).
    """
    patches, sweep = pieces.patches, pieces.sweep
    n, n_patches = signs.shape[0], patches.n_patches
    uniform, loose = sweep.uniform, sweep.loose
    node_of = np.empty(n, dtype=np.int64)
    node_of[loose] = n_patches + np.arange(loose.size)
    joined = np.take(patches.pairs, sweep.joined_pairs, axis=0)
    codes = sweep.candidate_codes
    same = np.take(mesh.edges, sweep.candidates[(codes == 0) | (codes == 8)], axis=0)
    u, v = same[:, 0], same[:, 1]
    pu, pv = patches.patch[u], patches.patch[v]
    rows = np.concatenate([joined[:, 0], np.where(uniform[pu], pu, node_of[u])])
    cols = np.concatenate([joined[:, 1], np.where(uniform[pv], pv, node_of[v])])
    n_nodes = n_patches + loose.size
    graph = sp.coo_matrix((np.ones(rows.size), (rows, cols)), shape=(n_nodes, n_nodes))
    n_components, components = connected_components(graph, directed=False)
    node_sign = np.concatenate([np.where(uniform, sweep.patch_sign, 0), signs[loose]])
    node_min = np.concatenate([patches.min_vertex, loose])
    valid = node_sign != 0
    lowest = np.full(n_components, n, dtype=np.int64)
    np.minimum.at(lowest, components[valid], node_min[valid])
    used = np.flatnonzero(lowest < n)
    n_domains = used.size
    domain_of_component = np.full(n_components, -1, dtype=np.int64)
    domain_of_component[used[np.argsort(lowest[used], kind="stable")]] = np.arange(n_domains)
    node_domain = domain_of_component[components]
    labels = np.take(node_domain, patches.patch)
    labels[loose] = node_domain[n_patches:]
    domain_signs = np.zeros(n_domains, dtype=np.int8)
    domain_signs[node_domain[valid]] = node_sign[valid]
    return labels, n_domains, domain_signs, node_domain[:n_patches]


@dataclass(frozen=True)
class _Labelled:
    """The labels of one function and the parts of its split faces, for the per-domain sums."""

    labels: np.ndarray  # (V,) domain of each vertex, -1 at zeros
    n_domains: int
    patch_domain: np.ndarray  # (P,) domain of each uniform patch, -1 for crossed patches
    face_labels: np.ndarray  # (F,) majority domain of each PL face
    positive_domain: np.ndarray  # (n_split,) domain of the positive part of each split face
    negative_domain: np.ndarray  # (n_split,) of its negative part
    lone_domain: np.ndarray  # (n_split,) domain of the lone corner's part
    other_domain: np.ndarray  # (n_split,) of the other part
    loose_faces: np.ndarray  # faces grouped under crossed patches, not in the nodal set
    counted: np.ndarray  # (n_split,) the domain each split face is counted in before its split


def _plain_sums(pieces: _Pieces, lab: _Labelled, patch_totals, face_values) -> np.ndarray:
    """Per-domain sums of a face quantity over whole faces, split faces left out.

    Faces are counted in groups by the patch of their corner 0: a group under a uniform patch
    at once (its precomputed total, `patch_totals`), the groups under crossed patches face by
    face (`face_values`, None for a count); a split face was counted in the domain of its group
    or its own label, and is taken out again.
    """
    n, uniform = lab.n_domains, pieces.sweep.uniform

    def by_domain(domains, weights):
        return np.bincount(domains, weights=weights, minlength=n)

    loose = None if face_values is None else face_values[lab.loose_faces]
    crossed = None if face_values is None else face_values[pieces.crossed]
    return (
        by_domain(lab.patch_domain[uniform], patch_totals[uniform])
        + by_domain(lab.face_labels[lab.loose_faces], loose)
        - by_domain(lab.counted, crossed)
    )


def _decompose(function: _Function, pieces: _Pieces, nodal: NodalSet) -> NodalDecomposition:
    mesh = function.pl_mesh
    signs, unit = function.signs, function.unit
    sweep, patches = pieces.sweep, pieces.patches
    labels, n_domains, domain_signs, patch_domain = _vertex_domains(mesh, pieces, signs)
    n_vertices = signs.shape[0]
    faces = mesh.faces
    areas_pl = mesh.face_areas
    # Faces of one sign: every nonzero corner is in the same domain (corner 0 unless it is 0).
    face_labels = labels[faces[:, 0]]
    zero_corner = pieces.zero_corner_faces
    face_labels[zero_corner] = labels[np.take(faces, zero_corner, axis=0)].max(axis=1)
    crossed = pieces.crossed
    positive_domain = labels[pieces.crossed_positive]
    negative_domain = labels[pieces.crossed_negative]
    fraction = pieces.positive_fraction
    face_labels[crossed] = np.where(
        fraction > 0.5,
        positive_domain,
        np.where(fraction < 0.5, negative_domain, np.minimum(positive_domain, negative_domain)),
    )
    uniform = sweep.uniform
    loose_faces = patches.face_order[
        _ranges(
            patches.face_starts[sweep.crossed_patches],
            patches.face_starts[sweep.crossed_patches + 1],
        )
    ]
    loose_faces = loose_faces[face_labels[loose_faces] >= 0]
    crossed_patch = patches.face_patch[crossed]
    lone_positive = pieces.lone_positive
    lab = _Labelled(
        labels=labels,
        n_domains=n_domains,
        patch_domain=patch_domain,
        face_labels=face_labels,
        positive_domain=positive_domain,
        negative_domain=negative_domain,
        lone_domain=np.where(lone_positive, positive_domain, negative_domain),
        other_domain=np.where(lone_positive, negative_domain, positive_domain),
        loose_faces=loose_faces,
        counted=np.where(uniform[crossed_patch], patch_domain[crossed_patch], face_labels[crossed]),
    )

    def by_domain(domains, weights=None):
        return np.bincount(domains, weights=weights, minlength=n_domains)

    # Areas: the whole faces, then every split face's two exact parts. Parts are summed as the
    # lone corner's part and the rest (not by sign), so that a sign flip of the function gives
    # bit-identical areas.
    crossed_area = areas_pl[crossed]
    lone_area = pieces.lone_fraction * crossed_area
    areas = (
        _plain_sums(pieces, lab, patches.face_area_sums, areas_pl)
        + by_domain(lab.lone_domain, lone_area)
        + by_domain(lab.other_domain, crossed_area - lone_area)
    )
    nodal_area = float(areas_pl[nodal.zero_faces].sum())

    # Centroids: the same sums of area times centroid; the lone corner's part of a split face is
    # the triangle (corner, p, q), the other part the face's moment less it.
    n_split = crossed.size
    split_points = nodal.segments[:n_split]
    lone_corner_vertex = faces[crossed, pieces.lone]
    lone_centroid = (
        np.take(mesh.vertices, lone_corner_vertex, axis=0)
        + np.take(nodal.points, split_points[:, 0], axis=0)
        + np.take(nodal.points, split_points[:, 1], axis=0)
    ) / 3.0
    lone_moment = lone_area[:, None] * lone_centroid
    crossed_moment = np.take(patches.face_moments, crossed, axis=1).T
    moments = np.stack(
        [
            _plain_sums(pieces, lab, patches.face_moment_sums[j], patches.face_moments[j])
            + by_domain(lab.lone_domain, lone_moment[:, j])
            + by_domain(lab.other_domain, crossed_moment[:, j] - lone_moment[:, j])
            for j in range(3)
        ],
        axis=1,
    )

    extreme_dofs = _extreme_dofs(function, pieces, lab)
    extreme_values = function.values[extreme_dofs]
    extreme_positions = np.take(mesh.vertices, extreme_dofs, axis=0)
    positive_area = areas > 0
    centroids = np.where(
        positive_area[:, None],
        moments / np.where(positive_area, areas, 1.0)[:, None],
        extreme_positions,
    )

    # Nodal-line pieces: the face segments, then the zero edges (one side per bordering face).
    face_seg_len = nodal.segment_lengths[:n_split]
    zero_len = nodal.segment_lengths[n_split:]
    opposite = np.take(mesh.edge_opposite_vertices, pieces.zero_edges, axis=0)
    side_domains = np.where(opposite >= 0, labels[np.maximum(opposite, 0)], -1)
    side_ok = side_domains >= 0
    nodal_boundary = (
        by_domain(positive_domain, face_seg_len)
        + by_domain(negative_domain, face_seg_len)
        + by_domain(side_domains[side_ok], np.repeat(zero_len[:, None], 2, axis=1)[side_ok])
    )
    pair_a = np.concatenate([positive_domain, side_domains[:, 0]])
    pair_b = np.concatenate([negative_domain, side_domains[:, 1]])
    pair_len = np.concatenate([face_seg_len, zero_len])
    real = (pair_a >= 0) & (pair_b >= 0) & (pair_a != pair_b)
    adjacency, inverse = _pairs(pair_a[real], pair_b[real], n_domains)
    adjacency_lengths = np.bincount(inverse, weights=pair_len[real], minlength=adjacency.shape[0])

    # Mesh-boundary pieces inside each domain: (domain, node, node, length).
    bd = mesh.boundary_edge_indices
    bu, bv = mesh.edges[bd, 0], mesh.edges[bd, 1]
    su, sv = signs[bu], signs[bv]
    blen = mesh.edge_lengths[bd]
    same_or_zero = (su * sv >= 0) & ((su != 0) | (sv != 0))
    change = su * sv < 0
    t = np.zeros(bd.size)
    t[change] = unit[bu[change]] / (unit[bu[change]] - unit[bv[change]])
    cross_node = n_vertices + bd
    whole_domain = np.maximum(labels[bu], labels[bv])
    b_dom = np.concatenate([whole_domain[same_or_zero], labels[bu[change]], labels[bv[change]]])
    b_a = np.concatenate([bu[same_or_zero], bu[change], cross_node[change]])
    b_b = np.concatenate([bv[same_or_zero], cross_node[change], bv[change]])
    b_len = np.concatenate(
        [blen[same_or_zero], t[change] * blen[change], (1 - t[change]) * blen[change]]
    )
    boundary_lengths = nodal_boundary + by_domain(b_dom, b_len)

    # Boundary loops: connected components of each domain's boundary curve.
    seg_nodes = nodal.point_vertex.copy()
    crossing = seg_nodes < 0
    seg_nodes[crossing] = n_vertices + nodal.point_edge[crossing]
    face_ends = seg_nodes[split_points]
    zero_ends = seg_nodes[nodal.segments[n_split:]]
    loop_dom = np.concatenate(
        [positive_domain, negative_domain, side_domains[:, 0][side_ok[:, 0]]]
        + [side_domains[:, 1][side_ok[:, 1]], b_dom]
    )
    loop_a = np.concatenate(
        [face_ends[:, 0], face_ends[:, 0], zero_ends[side_ok[:, 0], 0], zero_ends[side_ok[:, 1], 0]]
        + [b_a]
    )
    loop_b = np.concatenate(
        [face_ends[:, 1], face_ends[:, 1], zero_ends[side_ok[:, 0], 1], zero_ends[side_ok[:, 1], 1]]
        + [b_b]
    )
    n_boundary_loops = _loops_per_domain(loop_dom, loop_a, loop_b, n_domains)

    euler, corner_vertex, corner_domain = _euler_characteristics(
        mesh, pieces, lab, side_domains[side_ok]
    )
    point_contacts, point_contact_dofs = _point_contacts(
        corner_vertex, corner_domain, adjacency, n_domains
    )

    # Labels on the input mesh's faces.
    parent = function.parent
    if parent is None:
        input_face_labels = face_labels
        parent_face = patches.identity_faces
    else:
        parent_face = parent
        plain = face_labels >= 0
        plain[crossed] = False
        input_face_labels = _majority_labels(
            function.mesh.n_faces,
            np.concatenate([parent[plain], parent[crossed], parent[crossed]]),
            np.concatenate([face_labels[plain], positive_domain, negative_domain]),
            np.concatenate(
                [areas_pl[plain], fraction * crossed_area, (1 - fraction) * crossed_area]
            ),
            n_domains,
        )
    split_domains = np.stack([lab.lone_domain, lab.other_domain], axis=1)
    split_corners = pieces.lone.astype(np.int64)
    split_fractions = pieces.lone_fraction
    _read_only(
        labels,
        domain_signs,
        areas,
        centroids,
        extreme_dofs,
        extreme_values,
        extreme_positions,
        euler,
        input_face_labels,
        boundary_lengths,
        nodal_boundary,
        n_boundary_loops,
        adjacency,
        adjacency_lengths,
        point_contacts,
        point_contact_dofs,
        face_labels,
        crossed,
        split_corners,
        split_domains,
        split_fractions,
    )
    spectrum, index = function.spectrum, function.index
    return NodalDecomposition(
        mesh=function.mesh,
        spectrum=spectrum,
        index=index,
        eigenvalue=None if spectrum is None else float(spectrum.eigenvalues[index - 1]),
        values=function.values,
        signs=domain_signs,
        areas=areas,
        centroids=centroids,
        extreme_values=extreme_values,
        extreme_dofs=extreme_dofs,
        extreme_positions=extreme_positions,
        euler_characteristics=euler,
        dof_labels=labels,
        face_labels=input_face_labels,
        boundary_lengths=boundary_lengths,
        nodal_boundary_lengths=nodal_boundary,
        n_boundary_loops=n_boundary_loops,
        adjacency=adjacency,
        adjacency_lengths=adjacency_lengths,
        point_contacts=point_contacts,
        point_contact_dofs=point_contact_dofs,
        nodal_set=nodal,
        nodal_area=nodal_area,
        pl_mesh=mesh,
        pl_face_labels=face_labels,
        parent_face=parent_face,
        split_faces=crossed,
        split_corners=split_corners,
        split_points=split_points,
        split_domains=split_domains,
        split_fractions=split_fractions,
    )


def _pairs(a: np.ndarray, b: np.ndarray, n_domains: int):
    """The distinct unordered pairs ``(min, max)`` of two domain arrays, sorted, and the pair of
    each input."""
    stride = max(n_domains, 1)
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    keys, inverse = np.unique(lo * stride + hi, return_inverse=True)
    return np.stack([keys // stride, keys % stride], axis=1), inverse


def _extreme_dofs(function: _Function, pieces: _Pieces, lab: _Labelled) -> np.ndarray:
    """The DOF of largest ``|f|`` in each domain, the lowest DOF index on ties.

    A uniform patch lies in one domain: its largest magnitude comes from the sweep's reduction
    over the patches, and only the patches holding a domain's maximum are searched for its
    lowest DOF.
    """
    patches, sweep = pieces.patches, pieces.sweep
    n, values = lab.n_domains, function.values
    patch_max = sweep.patch_magnitude
    uniform = np.flatnonzero(sweep.uniform)
    loose = sweep.loose[lab.labels[sweep.loose] >= 0]
    loose_magnitude = np.abs(values[loose])
    item_domain = np.concatenate([lab.patch_domain[uniform], lab.labels[loose]])
    item_max = np.concatenate([patch_max[uniform], loose_magnitude])
    domain_max = np.full(n, -1.0)
    np.maximum.at(domain_max, item_domain, item_max)
    best = np.full(n, values.size, dtype=np.int64)
    winners = loose[loose_magnitude == domain_max[lab.labels[loose]]]
    np.minimum.at(best, lab.labels[winners], winners)
    top = uniform[patch_max[uniform] == domain_max[lab.patch_domain[uniform]]]
    members = patches.order[_ranges(patches.starts[top], patches.starts[top + 1])]
    member_patch = patches.patch[members]
    members = members[np.abs(values[members]) == patch_max[member_patch]]
    np.minimum.at(best, lab.patch_domain[patches.patch[members]], members)
    return best


def _euler_characteristics(mesh: Mesh, pieces: _Pieces, lab: _Labelled, zero_side_domains):
    """``V - E + F`` of every domain's cut piece, and the (zero vertex, domain) corners.

    The cells of the closure of domain d: its nonzero vertices, the crossing points on its
    edges, its zero vertices counted once per fan of its cells around them; its edges with two
    ends in it or one end in it and one zero end, the halves of crossed edges, the zero edges
    once per bordering face of d, the nodal segments inside split faces; its whole faces and
    the parts of split faces. A crossed edge adds a point and a half-edge to each of its two
    domains, a split face a part and a segment to each: these cancel, and what is left is

        chi_d = V_d + C_d - J_d - E_d - H_d - Z_d + F_d

    with V_d its nonzero vertices, F_d its whole faces, E_d its edges with two nonzero ends,
    H_d its edges from a nonzero vertex to a zero one, Z_d its zero-edge sides, and, at the zero
    vertices, C_d the cells of d having a corner there and J_d the joins between consecutive
    cells across an interior edge to a nonzero vertex (the fans are paths of cells, counted
    once each, or a full cycle around an isolated zero, counted 0: a puncture).
    """
    patches, sweep = pieces.patches, pieces.sweep
    n, labels, uniform = lab.n_domains, lab.labels, sweep.uniform

    def by_domain(domains, weights=None):
        return np.bincount(domains, weights=weights, minlength=n)

    loose = sweep.loose
    loose_domain = labels[loose]
    vertices = by_domain(lab.patch_domain[uniform], patches.vertex_counts[uniform])
    vertices += by_domain(loose_domain[loose_domain >= 0])
    whole_faces = _plain_sums(pieces, lab, patches.face_counts, None)
    joined = sweep.joined_pairs
    codes = sweep.candidate_codes
    ends = np.take(mesh.edges, sweep.candidates, axis=0)
    first, second = ends[:, 0], ends[:, 1]
    same = (codes == 0) | (codes == 8)
    edges = (
        by_domain(lab.patch_domain[uniform], patches.intra_counts[uniform])
        + by_domain(
            lab.patch_domain[np.take(patches.pairs[:, 0], joined)], patches.pair_counts[joined]
        )
        + by_domain(labels[first[same]])
    )
    half = (codes // 3 == 1) != (codes % 3 == 1)
    nonzero_end = np.where(codes[half] // 3 == 1, second[half], first[half])
    half_domain = labels[nonzero_end]
    interior = mesh.edge_face_counts[sweep.candidates[half]] == 2
    half_edges = by_domain(half_domain)
    joins = by_domain(half_domain[interior])
    zero_sides = by_domain(zero_side_domains)

    # Corners at zero vertices: a whole face gives one cell per zero corner, in its domain; a
    # split face with a zero corner (it has exactly one) gives two cells there, one per part.
    faces = pieces.zero_corner_faces
    corners = np.take(mesh.faces, faces, axis=0)
    zero = lab.labels[corners] < 0
    keep = ~zero.all(axis=1)
    faces, corners, zero = faces[keep], corners[keep], zero[keep]
    crossed = pieces.crossed
    where = np.minimum(np.searchsorted(crossed, faces), max(crossed.size - 1, 0))
    split = crossed[where] == faces if crossed.size else np.zeros(faces.size, dtype=bool)
    whole_domain = labels[corners].max(axis=1)
    rows, cols = np.nonzero(zero[~split])
    split_zero = corners[split][zero[split]]
    split_at = where[split]
    corner_vertex = np.concatenate([corners[~split][rows, cols], split_zero, split_zero])
    corner_domain = np.concatenate(
        [whole_domain[~split][rows], lab.positive_domain[split_at], lab.negative_domain[split_at]]
    )
    cells = by_domain(corner_domain)
    euler = vertices + cells - joins - edges - half_edges - zero_sides + whole_faces
    return np.rint(euler).astype(np.int64), corner_vertex, corner_domain


def _point_contacts(corner_vertex, corner_domain, adjacency, n_domains):
    """Pairs of domains with cells at a common zero vertex that share no nodal line."""
    stride = max(n_domains, 1)
    keys = np.unique(corner_vertex * stride + corner_domain)
    vertex, domain = keys // stride, keys % stride
    starts = np.flatnonzero(np.concatenate([[True], vertex[1:] != vertex[:-1]]))
    sizes = np.diff(np.concatenate([starts, [keys.size]]))
    first, second, at = [], [], []
    for size in np.unique(sizes[sizes >= 2]):
        # Every pair of the domains at the zero vertices with `size` domains around them.
        group = starts[sizes == size][:, None] + np.arange(size)
        i, j = np.triu_indices(int(size), 1)
        first.append(domain[group[:, i]].ravel())
        second.append(domain[group[:, j]].ravel())
        at.append(np.repeat(vertex[group[:, 0]], i.size))
    if not first:
        return np.zeros((0, 2), dtype=np.int64), np.zeros(0, dtype=np.int64)
    first, second, at = np.concatenate(first), np.concatenate(second), np.concatenate(at)
    pairs, inverse = _pairs(first, second, n_domains)
    lowest = np.full(pairs.shape[0], np.iinfo(np.int64).max)
    np.minimum.at(lowest, inverse, at)
    touching = ~np.isin(
        pairs[:, 0] * stride + pairs[:, 1], adjacency[:, 0] * stride + adjacency[:, 1]
    )
    return pairs[touching], lowest[touching]


def _loops_per_domain(domain, a, b, n_domains) -> np.ndarray:
    if domain.size == 0:
        return np.zeros(n_domains, dtype=np.int64)
    stride = int(max(a.max(), b.max())) + 1
    keys, inverse = np.unique(
        np.concatenate([domain * stride + a, domain * stride + b]), return_inverse=True
    )
    m = domain.size
    n = keys.size
    graph = sp.coo_matrix((np.ones(m), (inverse[:m], inverse[m:])), shape=(n, n))
    n_components, components = connected_components(graph, directed=False)
    # Each component lies in one domain (its nodes carry the domain in their key).
    component_domain = np.empty(n_components, dtype=np.int64)
    component_domain[components] = keys // stride
    return np.bincount(component_domain, minlength=n_domains)


def _majority_labels(n_faces, face, domain, area, n_domains) -> np.ndarray:
    """For each face the domain with the largest total area (ties: lower domain); -1 if none."""
    keys, inverse = np.unique(face * max(n_domains, 1) + domain, return_inverse=True)
    total = np.bincount(inverse, weights=area)
    key_face, key_domain = keys // max(n_domains, 1), keys % max(n_domains, 1)
    order = np.lexsort((key_domain, -total, key_face))
    first = np.unique(key_face[order], return_index=True)[1]
    labels = np.full(n_faces, -1, dtype=np.int64)
    labels[key_face[order[first]]] = key_domain[order[first]]
    return labels


# ---------------------------------------------------------------------------------------------
# Courant's theorem, per index.


@dataclass(frozen=True, eq=False)
class CourantReport:
    """Nodal-domain counts against the discrete Courant bound, one row per eigenfunction.

    Every array is read-only, of shape (k,).

    Attributes
    ----------
    indices : ndarray of int64
        1-based eigenfunction indices 1..k.
    eigenvalues : ndarray of float64
    counts : ndarray of int64
        Number of nodal domains of each eigenfunction.
    multiplicities : ndarray of int64
        Multiplicity ``r`` of the eigenvalue of each index (its group of numerically equal
        eigenvalues within the computed spectrum; the last group may continue beyond k, so its
        multiplicity and bound may be underestimated).
    bounds : ndarray of int64
        ``i + r - 1`` for the group starting at index ``i`` (Davies, Gladwell, Leydold, Stadler
        2001, Theorem 2), the same for every index of the group.
    holds : ndarray of bool
        ``counts <= bounds``.
    """

    indices: np.ndarray
    eigenvalues: np.ndarray
    counts: np.ndarray
    multiplicities: np.ndarray
    bounds: np.ndarray
    holds: np.ndarray

    @property
    def all_hold(self) -> bool:
        return bool(self.holds.all())

    def __str__(self) -> str:
        lines = ["    i   lambda_i  domains  r  bound  ok"]
        for row in zip(
            self.indices,
            self.eigenvalues,
            self.counts,
            self.multiplicities,
            self.bounds,
            self.holds,
            strict=True,
        ):
            i, lam, count, r, bound, ok = row
            lines.append(
                f"{i:5d} {lam:10.4g} {count:8d} {r:2d} {bound:6d}  {'yes' if ok else 'NO'}"
            )
        return "\n".join(lines)


def courant_report(spectrum: Spectrum, *, rtol: float = 1e-6) -> CourantReport:
    """Count the nodal domains of every eigenfunction and check the discrete Courant bound.

    Parameters
    ----------
    spectrum : Spectrum
    rtol : float
        Eigenvalues ``lambda_j`` and ``lambda_{j+1}`` belong to one multiple eigenvalue when
        ``lambda_{j+1} - lambda_j <= rtol * max(|lambda_{j+1}|, lambda_scale)``, with
        ``lambda_scale`` the largest computed eigenvalue divided by k. The default 1e-6 lies far
        above the solver's rounding of exactly multiple eigenvalues (backward errors ~1e-12 on
        symmetric meshes) and far below genuine gaps between distinct eigenvalues.

    Returns
    -------
    CourantReport

    Raises
    ------
    NodalError
        `spectrum` not a Spectrum, or an `rtol` that is not a finite number >= 0.

    Notes
    -----
    Courant (1923): the i-th eigenfunction (counting from 1) has at most i nodal domains. For
    discrete (graph and FEM) operators with an eigenvalue of multiplicity r starting at index i,
    the bound is i + r - 1 (Davies, Gladwell, Leydold, Stadler 2001).
    """
    if not isinstance(spectrum, Spectrum):
        raise NodalError(
            f"courant_report: spectrum must be a Spectrum, got {type(spectrum).__name__}"
        )
    real = (int, float, np.integer, np.floating)
    if isinstance(rtol, (bool, np.bool_)) or not isinstance(rtol, real):
        raise NodalError(f"courant_report: rtol must be a number >= 0, got {describe_value(rtol)}")
    if not 0 <= float(rtol) < np.inf:
        raise NodalError(f"courant_report: rtol must be a finite number >= 0, got {rtol!r}")
    k = spectrum.k
    counts = np.array([nodal_domains(spectrum, i).n_domains for i in range(1, k + 1)])
    values = np.array(spectrum.eigenvalues, dtype=np.float64)
    scale = max(float(np.abs(values).max()) / k, np.finfo(float).tiny)
    gaps = np.diff(values) > float(rtol) * np.maximum(np.abs(values[1:]), scale)
    group = np.concatenate([[0], np.cumsum(gaps)])
    starts = np.flatnonzero(np.concatenate([[True], gaps]))
    sizes = np.bincount(group)
    multiplicities = sizes[group]
    bounds = starts[group] + 1 + multiplicities - 1
    indices = np.arange(1, k + 1)
    holds = counts <= bounds
    _read_only(indices, values, counts, multiplicities, bounds, holds)
    return CourantReport(
        indices=indices,
        eigenvalues=values,
        counts=counts,
        multiplicities=multiplicities,
        bounds=bounds,
        holds=holds,
    )
