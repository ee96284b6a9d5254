"""Triangle meshes: a thin, validated value, and loading from files.

`Mesh` holds the vertex and face arrays and derives everything else lazily, once, as read-only
arrays: the topology every later stage walks (edges, edge-face incidence, opposite corners,
one-rings in cyclic order, boundary loops, components) and the geometry (areas, normals, edge
lengths). It is validated once, on construction: a mesh that exists is usable by every
operator. Reading files is `mesh_io`'s job
(`load_mesh`).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from .errors import MeshError, MeshWarning, first_indices

#: A face is degenerate when its area is below this fraction of its longest edge squared: the
#: smallest angle is then below about 2e-12 rad, where cotangents overflow any useful precision.
ZERO_AREA_RELATIVE = 1e-12


@dataclass(frozen=True, eq=False)
class Mesh:
    """A validated triangle mesh: manifold, finite, every vertex used, no degenerate face.

    Parameters
    ----------
    vertices : array_like, shape (n_vertices, 3)
        Vertex coordinates (converted to float64).
    faces : array_like, shape (n_faces, 3)
        Vertex indices of each triangle (converted to int64).
    name : str, optional
        Where the mesh came from (a file name), quoted in error messages.

    Raises
    ------
    MeshError
        Non-finite coordinates, indices out of range, faces repeating a vertex, zero-area faces,
        edges shared by more than two faces, vertices where several fans of faces meet, and
        vertices no face uses (pass them through `clean_mesh` to drop them).

    Warns
    -----
    MeshWarning
        Distinct vertices at exactly the same position (seams: the mesh is valid, but the seam is a
        boundary; `clean_mesh` merges them) and several connected components (the eigenvalue 0
        then has the number of components as multiplicity).

    Notes
    -----
    Face orientation is not required to be consistent: every operator of the package is built
    from unsigned angles and areas, so a Moebius strip or a mesh with flipped faces has a
    well-defined Laplacian. `misoriented_edges` reports it.
    """

    vertices: np.ndarray
    faces: np.ndarray
    name: str = field(default="mesh", compare=False)

    def __post_init__(self):
        vertices, faces = _as_arrays(self.vertices, self.faces, self.name)
        object.__setattr__(self, "vertices", _read_only(vertices))
        object.__setattr__(self, "faces", _read_only(faces))
        _validate(self)

    @classmethod
    def from_trimesh(cls, mesh, name: str | None = None) -> Mesh:
        """Build from a `trimesh.Trimesh` (its raw arrays; nothing is merged).

        Parameters
        ----------
        mesh : trimesh.Trimesh
        name : str, optional
            Quoted in error messages; default "trimesh".

        Returns
        -------
        Mesh

        Raises
        ------
        MeshError
            `mesh` has no vertex and face arrays, or they fail validation.
        """
        if not (hasattr(mesh, "vertices") and hasattr(mesh, "faces")):
            raise MeshError(
                f"Mesh.from_trimesh: mesh must be a trimesh.Trimesh (with vertices and faces), "
                f"got {type(mesh).__name__}; use ng.Mesh(vertices, faces) for plain arrays"
            )
        return cls(np.asarray(mesh.vertices), np.asarray(mesh.faces), name=name or "trimesh")

    def to_trimesh(self):
        """A `trimesh.Trimesh` of copies of the arrays (``process=False``), free to edit."""
        import trimesh

        return trimesh.Trimesh(np.array(self.vertices), np.array(self.faces), process=False)

    @property
    def n_vertices(self) -> int:
        return int(self.vertices.shape[0])

    @property
    def n_faces(self) -> int:
        return int(self.faces.shape[0])

    # -- topology --------------------------------------------------------------------------------
    # Every array below is computed once, on first use, and read-only: the operators, the nodal
    # stage and the critical-point counter share them instead of recomputing their own copies.

    @cached_property
    def _half_edges(self) -> np.ndarray:
        """(start, end) of every face side, shape (3 n_faces, 2): side i of face f is row 3f+i."""
        return _read_only(
            np.stack([self.faces, np.roll(self.faces, -1, axis=1)], axis=-1).reshape(-1, 2)
        )

    @cached_property
    def _edge_data(self):
        import trimesh

        sides = np.sort(self._half_edges, axis=1)
        # trimesh packs each integer row into one key; with the columns swapped the keys sort
        # like the rows, (lower vertex, higher vertex), so the unique edges come out sorted.
        first, inverse = trimesh.grouping.unique_rows(sides[:, ::-1])
        edges = sides[first]
        counts = np.bincount(inverse, minlength=first.size)
        return (
            _read_only(edges),
            _read_only(inverse.astype(np.int64).reshape(-1, 3)),
            _read_only(counts.astype(np.int64)),
        )

    @property
    def edges(self) -> np.ndarray:
        """Unique undirected edges, shape (n_edges, 2), int64: each row sorted, rows sorted."""
        return self._edge_data[0]

    @property
    def face_edges(self) -> np.ndarray:
        """Edge of each face side, shape (n_faces, 3): side i joins corners i and (i + 1) % 3.

        ``edges[face_edges[f, i]]`` is ``sorted((faces[f, i], faces[f, (i + 1) % 3]))``; the
        corner opposite side i is corner ``(i + 2) % 3``.
        """
        return self._edge_data[1]

    @property
    def edge_face_counts(self) -> np.ndarray:
        """Number of faces at each edge, shape (n_edges,): 1 on the boundary, 2 inside."""
        return self._edge_data[2]

    @property
    def n_edges(self) -> int:
        return int(self.edges.shape[0])

    @cached_property
    def _edge_sides(self) -> np.ndarray:
        """The face sides (rows of `_half_edges`) on each edge, shape (n_edges, 2), -1 if none."""
        sides = self.face_edges.ravel()
        order = np.argsort(sides, kind="stable")
        counts = self.edge_face_counts
        starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
        out = np.full((self.n_edges, 2), -1, dtype=np.int64)
        out[:, 0] = order[starts]
        two = counts == 2
        out[two, 1] = order[starts[two] + 1]
        return out

    @cached_property
    def edge_faces(self) -> np.ndarray:
        """The faces at each edge, shape (n_edges, 2), int64.

        Row e holds the one or two faces having `edges[e]` as a side, the lower face index first;
        a boundary edge has -1 in the second column. (The mesh is manifold: no edge has more.)
        """
        sides = self._edge_sides
        return _read_only(np.where(sides >= 0, sides // 3, -1))

    @cached_property
    def edge_opposite_vertices(self) -> np.ndarray:
        """The vertex opposite each edge in each of its faces, shape (n_edges, 2), int64.

        Aligned with `edge_faces`: ``edge_opposite_vertices[e, j]`` is the corner of face
        ``edge_faces[e, j]`` that is not on edge e, and -1 where that face is -1. These are the
        corners whose angles enter the cotangent weight of the edge.
        """
        sides = self._edge_sides
        # The corner opposite side i of face f is corner (i + 2) % 3, i.e. row 3f + (i + 2) % 3.
        opposite = (sides // 3) * 3 + (sides % 3 + 2) % 3
        return _read_only(np.where(sides >= 0, self.faces.ravel()[opposite], -1))

    @cached_property
    def edge_lengths(self) -> np.ndarray:
        """Euclidean length of each edge, shape (n_edges,)."""
        p = self.vertices[self.edges]
        return _read_only(np.linalg.norm(p[:, 1] - p[:, 0], axis=1))

    @cached_property
    def boundary_edge_indices(self) -> np.ndarray:
        """Indices (into `edges`) of the edges with exactly one face, sorted, shape (k,)."""
        return _read_only(np.flatnonzero(self.edge_face_counts == 1))

    @cached_property
    def boundary_edges(self) -> np.ndarray:
        """Edges with exactly one face, shape (n_boundary_edges, 2), rows as in `edges`."""
        return _read_only(self.edges[self.boundary_edge_indices])

    @property
    def is_closed(self) -> bool:
        """True when no edge lies on the boundary."""
        return self.boundary_edges.shape[0] == 0

    @cached_property
    def boundary_vertices(self) -> np.ndarray:
        """Sorted indices of the vertices on the boundary."""
        return _read_only(np.unique(self.boundary_edges))

    @cached_property
    def vertex_neighbors(self) -> VertexRings:
        """The one-ring of every vertex, in cyclic order around it.

        Returns
        -------
        VertexRings
            ``rings[v]`` lists the neighbours of v so that consecutive ones span a face with v.
            Around an interior vertex the ring is closed (its last and first neighbours also
            span a face); around a boundary vertex it is open and runs from one boundary
            neighbour to the other. Orientation: the ring turns like the winding of the
            lowest-index face at v, i.e. it starts ``faces[f, i + 1], faces[f, i + 2]`` where
            ``faces[f, i] == v`` for that face; on a consistently oriented mesh every ring is
            counter-clockwise seen from the side the face normals point to. Ring sizes are the
            vertex degrees and sum to ``2 n_edges``.
        """
        return _vertex_rings(self)

    @cached_property
    def boundary_loops(self) -> list[np.ndarray]:
        """The boundary as closed loops of vertex indices, each in walking order.

        On a manifold mesh every boundary vertex has exactly two boundary edges, so the boundary
        is a union of disjoint cycles. Each loop starts at its lowest vertex and walks along the
        side of the boundary face there, in its winding: on a consistently oriented mesh the
        surface lies to the left of every loop, seen from the side the normals point to. Loops
        are ordered by their first vertex; each is a read-only int64 array.
        """
        return _boundary_loops(self)

    @cached_property
    def _components(self):
        n = self.n_vertices
        rows, cols = self.edges[:, 0], self.edges[:, 1]
        graph = sp.coo_matrix((np.ones(rows.size), (rows, cols)), shape=(n, n))
        count, labels = connected_components(graph, directed=False)
        return count, _read_only(labels.astype(np.int64))

    @property
    def n_components(self) -> int:
        """Number of edge-connected components."""
        return int(self._components[0])

    @property
    def vertex_components(self) -> np.ndarray:
        """Component label of each vertex, shape (n_vertices,)."""
        return self._components[1]

    @property
    def euler_characteristic(self) -> int:
        """V - E + F."""
        return self.n_vertices - self.n_edges + self.n_faces

    @property
    def genus(self) -> int:
        """The genus of the surface: its handles when orientable, its cross-caps when not.

        With c components, b boundary loops and Euler characteristic chi, a closed or bounded
        surface has chi = 2 c - 2 g - b when orientable (g handles) and chi = 2 c - k - b when
        not (k cross-caps: the non-orientable genus; a Moebius strip has k = 1, a Klein bottle
        k = 2). Orientable meshes report g = (2 c - chi - b) / 2; non-orientable ones report
        k = 2 c - chi - b, in which an orientable component of genus g counts as 2 g (the
        classification's identity: a handle and a cross-cap make three cross-caps). See
        `is_orientable`. (Massey, *Algebraic Topology: An Introduction*, 1967, ch. 1.)
        """
        deficit = 2 * self.n_components - self.euler_characteristic - len(self.boundary_loops)
        return deficit // 2 if self.is_orientable else deficit

    @cached_property
    def _orientation_classes(self) -> np.ndarray:
        """Label of each face and of its flip, shape (2, n_faces), in the orientation cover.

        Node f is face f as wound, node n_faces + f the same face flipped; two faces on an edge
        join as wound when they traverse the edge in opposite directions, each with the other's
        flip when they traverse it the same way. A component of faces is orientable iff no face
        ends up joined to its own flip (the orientation double cover is disconnected there).
        """
        n = self.n_faces
        sides = self._edge_sides[self.edge_face_counts == 2]
        a, b = sides[:, 0] // 3, sides[:, 1] // 3
        same_way = self._half_edges[sides[:, 0], 0] == self._half_edges[sides[:, 1], 0]
        rows = np.concatenate([a, a + n])
        cols = np.concatenate([np.where(same_way, b + n, b), np.where(same_way, b, b + n)])
        graph = sp.coo_matrix((np.ones(rows.size), (rows, cols)), shape=(2 * n, 2 * n))
        labels = connected_components(graph, directed=False)[1]
        return _read_only(labels.astype(np.int64).reshape(2, n))

    @cached_property
    def is_orientable(self) -> bool:
        """Whether every component can have its faces wound consistently (not a Moebius strip)."""
        labels = self._orientation_classes
        return bool(np.all(labels[0] != labels[1]))

    @cached_property
    def is_consistently_oriented(self) -> bool:
        """Whether the two faces at every interior edge traverse it in opposite directions."""
        return self.misoriented_edges.shape[0] == 0

    @cached_property
    def _faces_to_flip(self) -> np.ndarray:
        """Faces whose flip orients every orientable component consistently, sorted.

        Of the two consistent orientations of a component, the one keeping the larger area as
        wound (ties: keeping the lowest face) flips the fewest faces that are probably wrong.
        Non-orientable components have no consistent orientation and are left as they are.
        """
        labels = self._orientation_classes
        kept, flipped = labels[0], labels[1]
        area = np.bincount(kept, weights=self.face_areas, minlength=2 * self.n_faces)
        lowest = np.full(2 * self.n_faces, self.n_faces)
        np.minimum.at(lowest, kept, np.arange(self.n_faces))
        minority = (area[kept] < area[flipped]) | (
            (area[kept] == area[flipped]) & (lowest[kept] > lowest[flipped])
        )
        return _read_only(np.flatnonzero(minority & (kept != flipped)))

    @cached_property
    def face_areas(self) -> np.ndarray:
        """Area of each face, shape (n_faces,)."""
        # hypot, not a sum of squares: the squares of a 1e80-sized mesh's cross products overflow.
        c = self._face_cross
        return _read_only(0.5 * np.hypot(np.hypot(c[:, 0], c[:, 1]), c[:, 2]))

    @cached_property
    def _face_cross(self) -> np.ndarray:
        p = self.vertices[self.faces]
        with np.errstate(over="ignore", invalid="ignore"):  # refused by _check_scale
            return _read_only(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]))

    @property
    def area(self) -> float:
        """Total surface area."""
        return float(self.face_areas.sum())

    @cached_property
    def face_normals(self) -> np.ndarray:
        """Unit normal of each face (by its winding), shape (n_faces, 3)."""
        return _read_only(self._face_cross / (2.0 * self.face_areas[:, None]))

    @cached_property
    def mean_edge_length(self) -> float:
        """Mean length of the unique edges."""
        return float(self.edge_lengths.mean())

    @cached_property
    def misoriented_edges(self) -> np.ndarray:
        """Interior edges whose two faces traverse them in the same direction, shape (k, 2)."""
        half = self._half_edges
        forward = half[:, 0] < half[:, 1]
        ids = self.face_edges.ravel()
        n_forward = np.bincount(ids[forward], minlength=self.n_edges)
        bad = (self.edge_face_counts == 2) & (n_forward != 1)
        return _read_only(self.edges[bad])

    @property
    def bounding_radius(self) -> float:
        """Radius of the sphere around the bounding-box centre that encloses the mesh."""
        centre = 0.5 * (self.vertices.min(axis=0) + self.vertices.max(axis=0))
        return float(np.linalg.norm(self.vertices - centre, axis=1).max())

    def __repr__(self) -> str:
        return (
            f"Mesh({self.name!r}, n_vertices={self.n_vertices}, n_faces={self.n_faces}, "
            f"components={self.n_components}, boundary_loops={len(self.boundary_loops)}, "
            f"genus={self.genus}, orientable={self.is_orientable})"
        )


@dataclass(frozen=True, eq=False)
class VertexRings:
    """The one-rings of all vertices, packed: ring v is ``neighbors[offsets[v]:offsets[v + 1]]``.

    Attributes
    ----------
    offsets : ndarray, shape (n_vertices + 1,)
        Where each ring starts in `neighbors`; ``np.diff(offsets)`` are the vertex degrees.
    neighbors : ndarray, shape (2 n_edges,)
        The neighbours of every vertex in cyclic order (see `Mesh.vertex_neighbors`).
    faces : ndarray, shape (2 n_edges,)
        Aligned with `neighbors`: the face spanned by the vertex, this neighbour and the next one
        of the ring (the first, for the last neighbour of a closed ring); -1 after the last
        neighbour of an open ring.
    closed : ndarray, shape (n_vertices,), bool
        Whether the ring is closed (an interior vertex) or open (a boundary vertex).

    All arrays are int64 (`closed` bool) and read-only. ``rings[v]`` is the ring of vertex v.
    """

    offsets: np.ndarray
    neighbors: np.ndarray
    faces: np.ndarray
    closed: np.ndarray

    def __len__(self) -> int:
        return int(self.closed.shape[0])

    def __getitem__(self, vertex) -> np.ndarray:
        return self.neighbors[self.offsets[vertex] : self.offsets[vertex + 1]]

    @property
    def sizes(self) -> np.ndarray:
        """Degree of every vertex, shape (n_vertices,)."""
        return np.diff(self.offsets)


def _read_only(array: np.ndarray) -> np.ndarray:
    """A read-only view of a read-only `array`: its flag cannot be turned back on either."""
    if not array.flags.owndata:
        array = array.copy()  # a view's base could otherwise still be written, or unlocked
    array.setflags(write=False)
    view = array.view()
    view.setflags(write=False)
    return view


def _distances_to_tail(successor: np.ndarray) -> np.ndarray:
    """Steps from each node to the end of its list, for disjoint lists given by `successor`.

    `successor` holds the next node of each node, -1 at a tail. Pointer jumping (Wyllie, 1979):
    every round doubles the distance each pointer spans, so ceil(log2(longest list)) rounds of
    vectorised work rank all lists at once.
    """
    distance = (successor >= 0).astype(np.int64)
    jump = successor.copy()
    active = np.flatnonzero(jump >= 0)
    while active.size:
        target = jump[active]
        distance[active] += distance[target]
        jump[active] = jump[target]
        active = active[jump[active] >= 0]
    return distance


def _walk_order(successor: np.ndarray, label: np.ndarray, heads: np.ndarray) -> np.ndarray:
    """Position of every node along its cycle, counted from the cycle's node in `heads`.

    `successor` is a permutation made of disjoint cycles, `label` the cycle of each node, and
    `heads` a boolean mask with one node a cycle.
    """
    cut = successor.copy()
    cut[heads[successor]] = -1
    length = np.bincount(label)
    return length[label] - 1 - _distances_to_tail(cut)


def _cycle_labels(successor: np.ndarray) -> np.ndarray:
    """Connected component of every node of the functional graph `successor` (-1: no edge)."""
    n = successor.size
    has = successor >= 0
    graph = sp.coo_matrix(
        (np.ones(int(has.sum())), (np.flatnonzero(has), successor[has])), shape=(n, n)
    )
    return connected_components(graph, directed=True, connection="weak")[1]


def _vertex_rings(mesh: Mesh) -> VertexRings:
    """One-rings by walking, at every vertex at once, from face to face across shared edges.

    Each corner c of a face (vertex v, next corner a, previous corner b) gives two directed
    steps of v's ring, a -> b (node 2c, the face's winding) and b -> a (node 2c + 1). The step
    after a -> b continues from b in the other face at the edge (v, b). These successors form,
    per vertex, two walks (one each way round, whatever the faces' orientations); the ring takes
    the one through node 2 c0 of the lowest corner c0 at v. A closed walk is cut before that
    node, an open one starts at its boundary end.
    """
    faces = mesh.faces
    n_corners = faces.size
    corner = np.arange(n_corners)
    face_of = corner // 3
    vertex = faces.ravel()
    following = np.roll(faces, -1, axis=1).ravel()
    preceding = np.roll(faces, 1, axis=1).ravel()
    start = np.stack([following, preceding], axis=1).ravel()
    end = np.stack([preceding, following], axis=1).ravel()
    # Step a -> b of corner i crosses side (i + 2) % 3 (from b to v); b -> a crosses side i.
    side_edges = mesh.face_edges.ravel()
    across = np.stack([side_edges[face_of * 3 + (corner % 3 + 2) % 3], side_edges], axis=1)
    step_face = np.repeat(face_of, 2)
    step_vertex = np.repeat(vertex, 2)
    pair = mesh.edge_faces[across.ravel()]
    other = np.where(pair[:, 0] == step_face, pair[:, 1], pair[:, 0])
    successor = np.full(2 * n_corners, -1, dtype=np.int64)
    inside = np.flatnonzero(other >= 0)
    other_faces = faces[other[inside]]
    k = np.argmax(other_faces == step_vertex[inside, None], axis=1)
    other_corner = other[inside] * 3 + k
    reversed_step = following[other_corner] != end[inside]
    successor[inside] = 2 * other_corner + reversed_step

    label = _cycle_labels(successor)
    n_vertices = mesh.n_vertices
    _, lowest_corner = np.unique(vertex, return_index=True)
    kept = np.flatnonzero(label == label[2 * lowest_corner][step_vertex])
    compact = np.full(2 * n_corners, -1, dtype=np.int64)
    compact[kept] = np.arange(kept.size)
    kept_successor = np.where(successor[kept] >= 0, compact[np.maximum(successor[kept], 0)], -1)
    kept_vertex = step_vertex[kept]
    closed = np.ones(n_vertices, dtype=bool)
    closed[mesh.boundary_vertices] = False
    # Closed rings are cut just before their lowest corner's step; open ones end at the boundary.
    head = np.zeros(kept.size, dtype=bool)
    head[compact[2 * lowest_corner[closed]]] = True
    cut = kept_successor.copy()
    cut[(cut >= 0) & head[np.maximum(cut, 0)]] = -1
    distance = _distances_to_tail(cut)
    steps = np.bincount(kept_vertex, minlength=n_vertices)
    position = steps[kept_vertex] - 1 - distance

    sizes = steps + ~closed
    offsets = np.concatenate([[0], np.cumsum(sizes)])
    slot = offsets[kept_vertex] + position
    neighbors = np.empty(offsets[-1], dtype=np.int64)
    ring_faces = np.full(offsets[-1], -1, dtype=np.int64)
    neighbors[slot] = start[kept]
    ring_faces[slot] = step_face[kept]
    tail = (distance == 0) & ~closed[kept_vertex]
    neighbors[slot[tail] + 1] = end[kept[tail]]
    return VertexRings(
        offsets=_read_only(offsets),
        neighbors=_read_only(neighbors),
        faces=_read_only(ring_faces),
        closed=_read_only(closed),
    )


def _boundary_loops(mesh: Mesh) -> list[np.ndarray]:
    """Boundary loops by walking all boundary edges at once (see `Mesh.boundary_loops`).

    Each boundary edge gives two directed steps: node 2k along its face's winding, node 2k + 1
    against it. The step into vertex b continues along b's other boundary edge, away from b;
    each loop is then two cycles of steps, one each way round.
    """
    edge_ids = mesh.boundary_edge_indices
    if edge_ids.size == 0:
        return []
    half = mesh._half_edges[mesh._edge_sides[edge_ids, 0]]
    n = edge_ids.size
    start = np.stack([half[:, 0], half[:, 1]], axis=1).ravel()
    end = np.stack([half[:, 1], half[:, 0]], axis=1).ravel()
    # The two boundary edges at each boundary vertex (exactly two on a manifold mesh).
    ends = np.concatenate([half[:, 0], half[:, 1]])
    owner = np.concatenate([np.arange(n), np.arange(n)])
    order = np.argsort(ends, kind="stable")
    pairs = owner[order].reshape(-1, 2)
    pair_vertex = ends[order][::2]
    slot = np.searchsorted(pair_vertex, end)
    this_edge = np.repeat(np.arange(n), 2)
    next_edge = np.where(pairs[slot, 0] == this_edge, pairs[slot, 1], pairs[slot, 0])
    successor = 2 * next_edge + (half[next_edge, 0] != end)

    # Each loop is two cycles, one each way round, meeting every vertex once. A cycle's first
    # step leaves the loop's lowest vertex; of the two, keep the one along its face's winding
    # (even node), or when both or neither are, the one on the lower boundary edge.
    label = _cycle_labels(successor)
    n_cycles = int(label.max()) + 1
    lowest = np.full(n_cycles, np.iinfo(np.int64).max)
    np.minimum.at(lowest, label, start)
    node = np.arange(2 * n)
    first = np.empty(n_cycles, dtype=np.int64)
    leaving = np.flatnonzero(start == lowest[label])
    first[label[leaving]] = leaving
    key = (first % 2) * n + first // 2
    keep = key < key[label[first ^ 1]]
    head = np.zeros(2 * n, dtype=bool)
    head[first] = True
    position = _walk_order(successor, label, head)
    members = node[keep[label]]
    members = members[np.lexsort((position[members], lowest[label[members]]))]
    sizes = np.bincount(label[members], minlength=n_cycles)[keep]
    sizes = sizes[np.argsort(lowest[keep], kind="stable")]
    return [_read_only(loop) for loop in np.split(start[members], np.cumsum(sizes)[:-1])]


def _numeric_array(value, name: str, what: str, shape: str) -> np.ndarray:
    """`value` as a plain real numeric ndarray (a copy), or a MeshError naming `what`.

    Masked arrays are accepted only without masked entries (a mask is never ignored), booleans,
    strings, objects, complex numbers and ragged nestings are refused: none of them is a
    coordinate or an index, and a silent conversion would hide the caller's mistake.
    """
    if np.ma.isMaskedArray(value):
        masked = int(np.count_nonzero(np.ma.getmaskarray(value)))
        if masked:
            raise MeshError(
                f"{name}: {what} is a masked array with {masked} masked entries; fill or drop "
                f"them first (a mesh has no missing {what})"
            )
        value = np.ma.getdata(value)
    if sp.issparse(value):
        raise MeshError(
            f"{name}: {what} is a scipy sparse matrix; pass a dense array of shape {shape} "
            "(.toarray())"
        )
    try:
        array = np.array(value)
    except (TypeError, ValueError) as exc:
        raise MeshError(
            f"{name}: {what} are not numeric: expected real numbers of shape {shape}, got a "
            f"{type(value).__name__} that is not a rectangular array ({exc})"
        ) from None
    kind = array.dtype.kind
    if kind == "c":
        role = "coordinates" if what == "vertices" else "indices"
        raise MeshError(f"{name}: {what} must be real {role}, got complex values")
    if kind not in "iuf":
        described = {
            "b": "booleans",
            "O": "Python objects (a ragged or mixed sequence?)",
            "U": "strings",
            "S": "bytes",
        }.get(kind, f"dtype {array.dtype}")
        got = f"a {type(value).__name__}" if array.ndim == 0 else f"an array of {described}"
        raise MeshError(
            f"{name}: {what} are not numeric: expected real numbers of shape {shape}, got {got}"
        )
    return array


def _as_arrays(vertices, faces, name, hint=""):
    """Validated copies of the vertex and face arrays, as float64 and int64.

    `hint` ends the message of an index out of range.
    """
    if not isinstance(name, str):
        raise MeshError(f"Mesh: name must be a str (quoted in messages), got {type(name).__name__}")
    vertices = _numeric_array(vertices, name, "vertices", "(n_vertices, 3)")
    faces_in = _numeric_array(faces, name, "faces", "(n_faces, 3)")
    if vertices.ndim != 2 or vertices.shape[1] != 3:
        raise MeshError(f"{name}: vertices must have shape (n_vertices, 3), got {vertices.shape}")
    if faces_in.ndim != 2 or faces_in.shape[1] != 3:
        raise MeshError(
            f"{name}: faces must have shape (n_faces, 3) (triangles), got {faces_in.shape}"
        )
    vertices = vertices.astype(np.float64)
    if faces_in.dtype.kind == "f":
        finite = np.isfinite(faces_in)
        fractional = ~finite | (np.mod(np.where(finite, faces_in, 0), 1) != 0)
        bad = np.flatnonzero(fractional.any(axis=1))
        if bad.size:
            raise MeshError(
                f"{name}: face indices must be integers, got {faces_in[bad[0]].tolist()} at faces "
                f"{first_indices(bad)}"
            )
    n = vertices.shape[0]
    if faces_in.size and (faces_in.max() >= n or faces_in.min() < 0):
        bad = np.flatnonzero(((faces_in < 0) | (faces_in >= n)).any(axis=1))
        raise MeshError(
            f"{name}: {bad.size} faces have vertex indices outside [0, {n - 1}], at faces "
            f"{first_indices(bad)} (first: {faces_in[bad[0]].tolist()}){hint}"
        )
    faces = faces_in.astype(np.int64)
    if vertices.shape[0] < 3 or faces.shape[0] < 1:
        raise MeshError(
            f"{name}: a mesh needs at least 3 vertices and 1 face, got "
            f"{vertices.shape[0]} vertices and {faces.shape[0]} faces"
        )
    return vertices, faces


def _validate(mesh: Mesh) -> None:
    name, v, f = mesh.name, mesh.vertices, mesh.faces
    n = v.shape[0]

    bad = np.flatnonzero(~np.isfinite(v).all(axis=1))
    if bad.size:
        raise MeshError(
            f"{name}: {bad.size} vertices have NaN or infinite coordinates, at vertices "
            f"{first_indices(bad)}"
        )
    bad = np.flatnonzero((f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 2] == f[:, 0]))
    if bad.size:
        raise MeshError(
            f"{name}: {bad.size} faces repeat a vertex index, at faces {first_indices(bad)} "
            f"(first: {f[bad[0]].tolist()}); clean_mesh(..., drop_degenerate=True) drops them"
        )
    longest = _check_scale(mesh)
    bad = np.flatnonzero(mesh.face_areas <= ZERO_AREA_RELATIVE * longest)
    if bad.size:
        raise MeshError(
            f"{name}: {bad.size} faces have zero area (collinear or coincident corners), at "
            f"faces {first_indices(bad)}; clean_mesh merges coincident vertices and drops them"
        )
    used = np.zeros(n, dtype=bool)
    used[f.ravel()] = True
    bad = np.flatnonzero(~used)
    if bad.size:
        raise MeshError(
            f"{name}: {bad.size} vertices are used by no face, at vertices "
            f"{first_indices(bad)}; pass repair=True to load_mesh or call clean_mesh to drop them"
        )
    bad, original = _duplicate_faces(f)
    if bad.size:
        raise MeshError(
            f"{name}: {bad.size} faces repeat the corners of an earlier face (in either "
            f"orientation), at faces {first_indices(bad)} (face {bad[0]} repeats face "
            f"{original[0]}: {f[bad[0]].tolist()}); a surface has each triangle once: "
            "load_mesh(..., repair=True) or clean_mesh drops the copies"
        )
    counts = mesh.edge_face_counts
    bad = np.flatnonzero(counts > 2)
    if bad.size:
        raise MeshError(
            f"{name}: {bad.size} non-manifold edges (shared by more than two faces), at "
            f"edges {mesh.edges[bad[:3]].tolist()}{' ...' if bad.size > 3 else ''} "
            f"(up to {counts.max()} faces at one edge); the Laplacian needs a manifold surface"
        )
    bad = _non_manifold_vertices(mesh)
    if bad.size:
        raise MeshError(
            f"{name}: {bad.size} non-manifold vertices (several fans of faces meet at one "
            f"vertex), at vertices {first_indices(bad)}; split them or remove the pinched faces"
        )

    duplicates = _duplicate_positions(v)
    if duplicates.size:
        warnings.warn(
            f"{name}: {duplicates.size} vertices repeat the position of an earlier vertex, at "
            f"vertices {first_indices(duplicates)}: the mesh is cut open along these seams; "
            "load_mesh(..., repair=True) or clean_mesh merges them",
            MeshWarning,
            stacklevel=4,
        )
    if mesh.n_components > 1:
        warnings.warn(
            f"{name}: {mesh.n_components} connected components; the eigenvalue 0 has "
            f"multiplicity {mesh.n_components}",
            MeshWarning,
            stacklevel=4,
        )
    if mesh.is_orientable and not mesh.is_consistently_oriented:
        flips = mesh._faces_to_flip
        warnings.warn(
            f"{name}: the faces are inconsistently oriented although the surface is orientable: "
            f"{mesh.misoriented_edges.shape[0]} edges are traversed the same way by both their "
            f"faces, and {flips.size} faces (at faces {first_indices(flips)}) are wound against "
            "the rest of their component; the operators do not mind, but face normals and "
            "back-face culling do: load_mesh(..., repair=True) or clean_mesh flips them",
            MeshWarning,
            stacklevel=4,
        )


def _check_scale(mesh: Mesh) -> np.ndarray:
    """Refuse coordinates whose face areas leave the range of normal double-precision numbers.

    Areas scale as the square of the coordinates: beyond about 1e154 the squared edge lengths
    overflow to inf, and below about 1e-148 they fall under ``tiny / ZERO_AREA_RELATIVE``, where
    a zero-area face can no longer be told from a small one. Between, every size is accepted:
    the spectrum scales as s**-2 and the solver rescales internally. Returns the longest squared
    edge of every face, for the zero-area test.
    """
    p = mesh.vertices[mesh.faces]
    with np.errstate(over="ignore", invalid="ignore"):
        longest = np.sum((p - np.roll(p, -1, axis=1)) ** 2, axis=2).max(axis=1)
    extent = float(np.abs(mesh.vertices).max())
    bad = np.flatnonzero(~np.isfinite(mesh.face_areas) | ~np.isfinite(longest))
    if bad.size:
        raise MeshError(
            f"{mesh.name}: coordinates up to {extent:.3g} make {bad.size} face areas overflow "
            f"double precision (at faces {first_indices(bad)}); rescale the vertices (for "
            "example to unit size) first"
        )
    floor = np.finfo(np.float64).tiny / ZERO_AREA_RELATIVE
    bad = np.flatnonzero(longest < floor)
    if bad.size:
        raise MeshError(
            f"{mesh.name}: {bad.size} faces have all edges shorter than {np.sqrt(floor):.3g} "
            f"(at faces {first_indices(bad)}), where face areas underflow double precision; "
            "rescale the vertices (for example to unit size) first"
        )
    return longest


def _duplicate_faces(faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Faces whose vertex set equals that of a lower-indexed face, and that face."""
    import trimesh

    first, inverse = trimesh.grouping.unique_rows(np.sort(faces, axis=1))
    copies = np.flatnonzero(first[inverse] != np.arange(faces.shape[0]))
    return copies, first[inverse[copies]]


def _zero_area(vertices: np.ndarray, faces: np.ndarray, area: np.ndarray) -> np.ndarray:
    """Faces whose `area` is at most `ZERO_AREA_RELATIVE` times their longest edge squared."""
    p = vertices[faces]
    longest = np.sum((p - np.roll(p, -1, axis=1)) ** 2, axis=2).max(axis=1)
    return area <= ZERO_AREA_RELATIVE * longest


def _non_manifold_vertices(mesh: Mesh) -> np.ndarray:
    """Vertices whose incident faces form more than one edge-connected fan.

    Corners (face, vertex) of one vertex are joined when their faces share an edge through that
    vertex; a manifold vertex has exactly one group of corners.
    """
    f = mesh.faces
    n_faces = f.shape[0]
    corner_vertex = f.ravel()
    edge_of_side = mesh.face_edges.ravel()
    side_start = np.arange(3 * n_faces)
    side_end = (side_start // 3) * 3 + (side_start + 1) % 3
    # For every edge, chain the sides that lie on it; join their corners at both endpoints.
    order = np.argsort(edge_of_side, kind="stable")
    same_edge = edge_of_side[order[1:]] == edge_of_side[order[:-1]]
    a, b = order[:-1][same_edge], order[1:][same_edge]
    a_start, a_end, b_start, b_end = side_start[a], side_end[a], side_start[b], side_end[b]
    # Sides traversed in opposite directions pair start with end; same direction, start with start.
    aligned = corner_vertex[a_start] == corner_vertex[b_start]
    rows = np.concatenate([a_start, a_end])
    cols = np.concatenate([np.where(aligned, b_start, b_end), np.where(aligned, b_end, b_start)])
    m = 3 * n_faces
    graph = sp.coo_matrix((np.ones(rows.size), (rows, cols)), shape=(m, m))
    _, labels = connected_components(graph, directed=False)
    import trimesh

    first = trimesh.grouping.unique_rows(np.stack([corner_vertex, labels], axis=1))[0]
    fans = np.bincount(corner_vertex[first], minlength=mesh.n_vertices)
    return np.flatnonzero(fans > 1)


def _group_rows(rows: np.ndarray):
    """Group exactly equal rows of a float array, like ``np.unique(rows, axis=0)`` but faster.

    Returns the distinct rows in lexicographic order, the index of the first occurrence of each,
    the group of every row and the size of every group. (trimesh's ``unique_rows`` quantises
    floats to ``tol.merge`` digits, which would merge distinct vertices closer than 1e-8; and
    ``np.unique`` with ``axis=0`` sorts a structured view, about 5x slower than this lexsort.)
    """
    order = np.lexsort(rows.T[::-1])
    ordered = rows[order]
    starts_group = np.ones(rows.shape[0], dtype=bool)
    starts_group[1:] = (ordered[1:] != ordered[:-1]).any(axis=1)
    inverse = np.empty(rows.shape[0], dtype=np.int64)
    inverse[order] = np.cumsum(starts_group) - 1
    starts = np.flatnonzero(starts_group)
    counts = np.diff(np.append(starts, rows.shape[0]))
    first = np.minimum.reduceat(order, starts) if starts.size else starts
    return ordered[starts], first, inverse, counts


def _duplicate_positions(vertices: np.ndarray) -> np.ndarray:
    """Indices of vertices whose position equals that of a lower-indexed vertex."""
    first = _group_rows(vertices)[1]
    keep = np.zeros(vertices.shape[0], dtype=bool)
    keep[first] = True
    return np.flatnonzero(~keep)


@dataclass(frozen=True)
class CleanReport:
    """What `clean_mesh` changed, in counts."""

    merged_vertices: int
    dropped_unreferenced: int
    dropped_degenerate_faces: int
    dropped_duplicate_faces: int
    flipped_faces: int = 0

    def __str__(self) -> str:
        return (
            f"merged {self.merged_vertices} duplicate vertices, dropped "
            f"{self.dropped_unreferenced} unreferenced vertices, "
            f"{self.dropped_degenerate_faces} degenerate faces and "
            f"{self.dropped_duplicate_faces} duplicate faces, flipped {self.flipped_faces} faces "
            "to a consistent orientation"
        )


def clean_mesh(
    vertices,
    faces,
    *,
    merge_duplicates: bool = True,
    drop_unreferenced: bool = True,
    drop_degenerate: bool = True,
    drop_duplicate_faces: bool = True,
    orient: bool = True,
) -> tuple[np.ndarray, np.ndarray, CleanReport]:
    """Repair the defects that have one right answer, and say what was done.

    Merges vertices at exactly the same position, then drops faces that repeat a vertex or have
    zero area, faces that repeat another face's vertex set, and vertices no face uses; last,
    flips the faces wound against the rest of their component where the surface is orientable
    (see `Mesh.is_orientable`; the larger area keeps its winding). Nothing else is touched:
    non-manifold edges and vertices have no canonical repair and stay errors (the orientation
    is then left as it is), and a non-orientable component keeps its faces.

    Parameters
    ----------
    vertices : array_like, shape (n_vertices, 3)
    faces : array_like, shape (n_faces, 3)
    merge_duplicates, drop_unreferenced, drop_degenerate, drop_duplicate_faces, orient : bool
        Which repairs to apply.

    Returns
    -------
    vertices : ndarray, shape (n, 3)
    faces : ndarray, shape (m, 3)
    report : CleanReport
        Counts of what was changed.

    Raises
    ------
    MeshError
        Arrays of the wrong shape or type, NaN or infinite coordinates, indices out of range, or
        an option that is not a bool.
    """
    options = {
        "merge_duplicates": merge_duplicates,
        "drop_unreferenced": drop_unreferenced,
        "drop_degenerate": drop_degenerate,
        "drop_duplicate_faces": drop_duplicate_faces,
        "orient": orient,
    }
    for option, value in options.items():
        if not isinstance(value, (bool, np.bool_)):
            raise MeshError(f"clean_mesh: {option} must be True or False, got {value!r}")
    v, f = _as_arrays(vertices, faces, "clean_mesh", hint="; no repair exists")
    if not np.isfinite(v).all():
        raise MeshError("clean_mesh: vertices have NaN or infinite coordinates; no repair exists")
    merged = 0
    if merge_duplicates:
        unique, first, inverse, _ = _group_rows(v)
        merged = v.shape[0] - unique.shape[0]
        # Keep the surviving vertices in their original order (the first occurrence of each).
        order = np.argsort(first)
        rank = np.empty_like(order)
        rank[order] = np.arange(order.size)
        v = v[first[order]]
        f = rank[inverse.ravel()][f]
    n_degenerate = 0
    if drop_degenerate:
        p = v[f]
        area = 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)
        repeated = (f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 2] == f[:, 0])
        bad = repeated | _zero_area(v, f, area)
        n_degenerate = int(bad.sum())
        f = f[~bad]
    n_duplicate_faces = 0
    if drop_duplicate_faces and f.shape[0]:
        copies = _duplicate_faces(f)[0]
        n_duplicate_faces = int(copies.size)
        f = np.delete(f, copies, axis=0)
    n_unreferenced = 0
    if drop_unreferenced:
        import trimesh

        soup = trimesh.Trimesh(v, f, process=False, validate=False)
        soup.remove_unreferenced_vertices()  # keeps the survivors in their order
        n_unreferenced = v.shape[0] - len(soup.vertices)
        v = np.array(soup.vertices, dtype=np.float64)
        f = np.array(soup.faces, dtype=np.int64)
    n_flipped = 0
    if orient and f.shape[0]:
        # trimesh.repair.fix_winding would do this by a Python breadth-first walk from an
        # arbitrary face (flipping the majority when that face is the odd one), and silently
        # half-"fixes" a Moebius strip; the orientation cover of `Mesh` decides per component.
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", MeshWarning)
                flips = Mesh(v, f, name="clean_mesh")._faces_to_flip
        except MeshError:
            flips = np.empty(0, dtype=np.int64)
        n_flipped = int(flips.size)
        f[flips] = f[flips, ::-1]
    report = CleanReport(merged, n_unreferenced, n_degenerate, n_duplicate_faces, n_flipped)
    return v, f, report
