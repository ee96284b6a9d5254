"""Mesh topology: edges, edge-face incidence, opposite corners, one-rings and boundary loops."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import trimesh

import nodalgraph as ng


def quiet_mesh(vertices, faces):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ng.MeshWarning)
        return ng.Mesh(vertices, faces)


def fan(n: int, flipped=(), order=None):
    """A flat regular fan of n triangles around vertex 0 at the origin, counter-clockwise."""
    angles = 2 * np.pi * np.arange(n) / n
    vertices = np.column_stack([np.cos(angles), np.sin(angles), np.zeros(n)])
    vertices = np.vstack([[0.0, 0.0, 0.0], vertices])
    rim = np.arange(1, n + 1)
    faces = np.column_stack([np.zeros(n, dtype=int), rim, np.roll(rim, -1)])
    for f in flipped:
        faces[f] = faces[f, ::-1]
    if order is not None:
        faces = faces[order]
    return quiet_mesh(vertices, faces)


def annulus(n: int = 32, inner: float = 0.5):
    """A flat annulus between radii `inner` and 1, n sectors, faces counter-clockwise (+z)."""
    angles = 2 * np.pi * np.arange(n) / n
    circle = np.column_stack([np.cos(angles), np.sin(angles), np.zeros(n)])
    vertices = np.vstack([circle, inner * circle])
    i = np.arange(n)
    j = (i + 1) % n
    faces = np.concatenate([np.column_stack([i, j, n + j]), np.column_stack([i, n + j, n + i])])
    return ng.Mesh(vertices, faces)


def turning(center, ring, normal):
    """Signed angles from each neighbour to the next around `center`, about `normal`."""
    d = ring - center
    d = d - np.outer(d @ normal, normal)
    a, b = d, np.roll(d, -1, axis=0)
    return np.arctan2(np.cross(a, b) @ normal, np.einsum("ij,ij->i", a, b))


MESHES = {
    "tetrahedron": lambda: ng.Mesh(
        [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]
    ),
    "icosphere": lambda: ng.icosphere(2),
    "torus": lambda: ng.Mesh.from_trimesh(trimesh.creation.torus(1.0, 0.4, 24, 12)),
    "rectangle": lambda: ng.rectangle(1.0, 2.0, 5, 7),
    "annulus": annulus,
}


@pytest.fixture(params=sorted(MESHES))
def mesh(request):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ng.MeshWarning)
        return MESHES[request.param]()


def test_edges_match_trimesh_and_are_sorted(mesh):
    edges = mesh.edges
    assert edges.dtype == np.int64 and np.all(edges[:, 0] < edges[:, 1])
    assert np.all(np.diff(edges[:, 0] * mesh.n_vertices + edges[:, 1]) > 0)
    expected = np.unique(np.sort(mesh.to_trimesh().edges, axis=1), axis=0)
    assert np.array_equal(edges, expected)


def test_face_edges_are_the_sides(mesh):
    sides = np.sort(np.stack([mesh.faces, np.roll(mesh.faces, -1, axis=1)], axis=2), axis=2)
    assert np.array_equal(mesh.edges[mesh.face_edges], sides)


def test_edge_faces_and_opposite_corners(mesh):
    ef, opposite = mesh.edge_faces, mesh.edge_opposite_vertices
    counts = mesh.edge_face_counts
    assert np.array_equal((ef >= 0).sum(axis=1), counts)
    assert np.array_equal(ef < 0, opposite < 0)
    two = counts == 2
    assert np.all(ef[two, 0] < ef[two, 1])
    for j in range(2):
        rows = np.flatnonzero(ef[:, j] >= 0)
        corners = mesh.faces[ef[rows, j]]
        edge = mesh.edges[rows]
        # The face holds both ends of the edge, and the opposite vertex is its third corner.
        assert np.all((corners == edge[:, :1]).any(axis=1) & (corners == edge[:, 1:]).any(axis=1))
        third = corners.sum(axis=1) - edge.sum(axis=1)
        assert np.array_equal(opposite[rows, j], third)
    # Every face is listed at its three edges.
    listed = np.zeros(mesh.n_faces, dtype=int)
    np.add.at(listed, ef[ef >= 0], 1)
    assert np.all(listed == 3)
    assert np.array_equal(mesh.boundary_edges, mesh.edges[counts == 1])
    assert np.array_equal(mesh.boundary_edge_indices, np.flatnonzero(counts == 1))


def test_edge_lengths(mesh):
    p = mesh.vertices[mesh.edges]
    assert np.array_equal(mesh.edge_lengths, np.linalg.norm(p[:, 0] - p[:, 1], axis=1))
    assert mesh.mean_edge_length == pytest.approx(mesh.edge_lengths.mean(), rel=1e-15)


def test_euler_characteristic_and_ring_sizes(mesh):
    rings = mesh.vertex_neighbors
    # Every edge appears in the rings of both its ends: the ring sizes sum to 2E.
    assert rings.sizes.sum() == 2 * mesh.n_edges
    assert len(rings) == mesh.n_vertices
    degree = np.bincount(mesh.edges.ravel(), minlength=mesh.n_vertices)
    assert np.array_equal(rings.sizes, degree)
    # V - E + F = 2 - 2g - b on a connected orientable surface.
    expected = 2 - 2 * mesh.genus - len(mesh.boundary_loops)
    assert mesh.euler_characteristic == expected
    assert np.array_equal(
        ~rings.closed, np.isin(np.arange(mesh.n_vertices), mesh.boundary_vertices)
    )


def test_rings_walk_from_face_to_face(mesh):
    rings = mesh.vertex_neighbors
    faces = {tuple(sorted(f)) for f in mesh.faces.tolist()}
    for v in range(mesh.n_vertices):
        ring = rings[v]
        ring_faces = rings.faces[rings.offsets[v] : rings.offsets[v + 1]]
        assert np.unique(ring).size == ring.size
        after = np.roll(ring, -1) if rings.closed[v] else ring[1:]
        pairs = zip(ring[: after.size], after, strict=True)
        spanned = [tuple(sorted((v, int(a), int(b)))) for a, b in pairs]
        assert set(spanned) <= faces
        listed = ring_faces if rings.closed[v] else ring_faces[:-1]
        assert [tuple(sorted(mesh.faces[f])) for f in listed] == spanned
        if not rings.closed[v]:
            assert ring_faces[-1] == -1
            boundary = {tuple(e) for e in mesh.boundary_edges.tolist()}
            assert tuple(sorted((v, int(ring[0])))) in boundary
            assert tuple(sorted((v, int(ring[-1])))) in boundary


@pytest.mark.parametrize("n", [3, 5, 8, 13])
def test_flat_fan_ring_is_counter_clockwise_whatever_the_face_order(n):
    order = np.random.default_rng(n).permutation(n)
    mesh = fan(n, order=order)
    ring = mesh.vertex_neighbors[0]
    assert mesh.vertex_neighbors.closed[0]
    steps = turning(mesh.vertices[0], mesh.vertices[ring], np.array([0.0, 0.0, 1.0]))
    # A regular fan: each step turns by exactly 2 pi / n, counter-clockwise.
    assert np.allclose(steps, 2 * np.pi / n, atol=1e-12)
    # It starts with the next corner of the lowest face at vertex 0.
    f0 = mesh.faces[0]
    i = int(np.flatnonzero(f0 == 0)[0])
    assert ring[0] == f0[(i + 1) % 3]


def test_ring_follows_the_lowest_face_when_faces_disagree():
    mesh = fan(6, flipped=[0, 3])  # face 0 turns clockwise, so does its vertex 0 ring
    ring = mesh.vertex_neighbors[0]
    steps = turning(mesh.vertices[0], mesh.vertices[ring], np.array([0.0, 0.0, 1.0]))
    assert np.allclose(steps, -2 * np.pi / 6, atol=1e-12)
    mesh = fan(6, flipped=[2, 4])
    steps = turning(
        mesh.vertices[0], mesh.vertices[mesh.vertex_neighbors[0]], np.array([0.0, 0.0, 1.0])
    )
    assert np.allclose(steps, 2 * np.pi / 6, atol=1e-12)


def test_open_fan_ring_runs_between_its_boundary_neighbours():
    whole = fan(6)
    mesh = quiet_mesh(whole.vertices[:6], whole.faces[:4])  # four of six wedges: an open fan
    ring = mesh.vertex_neighbors[0]
    assert not mesh.vertex_neighbors.closed[0]
    assert ring.tolist() == [1, 2, 3, 4, 5]
    flipped = quiet_mesh(mesh.vertices, mesh.faces[::-1, ::-1].copy())
    assert flipped.vertex_neighbors[0].tolist() == [5, 4, 3, 2, 1]


def test_icosphere_rings_turn_once_counter_clockwise_about_the_outer_normal():
    mesh = ng.icosphere(3)
    rings = mesh.vertex_neighbors
    for v in range(mesh.n_vertices):
        normal = mesh.vertices[v] / np.linalg.norm(mesh.vertices[v])
        steps = turning(mesh.vertices[v], mesh.vertices[rings[v]], normal)
        # Every step turns forward by less than pi, and the ring winds once around the normal.
        assert np.all(steps > 0) and np.all(steps < np.pi)
        assert steps.sum() == pytest.approx(2 * np.pi, abs=1e-9)


def test_rectangle_boundary_rings_are_open_and_turn_counter_clockwise():
    mesh = ng.rectangle(1.0, 2.0, 4, 6)
    rings = mesh.vertex_neighbors
    up = np.array([0.0, 0.0, 1.0])
    for v in mesh.boundary_vertices:
        ring = rings[v]
        steps = turning(mesh.vertices[v], mesh.vertices[ring], up)[:-1]
        assert np.all(steps > 0)
        # Side vertices open by pi, corners by pi / 2.
        x, y = mesh.vertices[v, :2]
        corner = x in (0.0, 1.0) and y in (0.0, 2.0)
        assert steps.sum() == pytest.approx(np.pi / 2 if corner else np.pi, abs=1e-12)


def shoelace(points):
    x, y = points[:, 0], points[:, 1]
    return 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y)


def test_boundary_loops_keep_the_surface_on_their_left():
    mesh = ng.rectangle(1.0, 2.0, 4, 6)
    (loop,) = mesh.boundary_loops
    assert loop[0] == 0 and shoelace(mesh.vertices[loop]) == pytest.approx(2.0, rel=1e-14)
    ring = annulus(32)
    loops = ring.boundary_loops
    areas = sorted(shoelace(ring.vertices[loop]) for loop in loops)
    # The outer circle runs counter-clockwise, the hole clockwise (regular 32-gons).
    polygon = 0.5 * 32 * np.sin(2 * np.pi / 32)
    assert areas == pytest.approx([-polygon * 0.25, polygon], rel=1e-12)
    assert [loop[0] for loop in loops] == sorted(loop.min() for loop in loops)


def test_boundary_loops_cover_every_boundary_edge_once(mesh):
    edges = [
        np.sort(np.stack([loop, np.roll(loop, -1)], axis=1), axis=1) for loop in mesh.boundary_loops
    ]
    walked = np.concatenate(edges) if edges else np.empty((0, 2), dtype=np.int64)
    assert walked.shape[0] == mesh.boundary_edges.shape[0]
    assert {tuple(e) for e in walked.tolist()} == {tuple(e) for e in mesh.boundary_edges.tolist()}


def test_moebius_strip_has_one_boundary_loop_and_consistent_rings(shared):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ng.MeshWarning)
        mesh = ng.load_mesh(shared("models", "defective", "moebius.obj"))
    (loop,) = mesh.boundary_loops
    assert loop.size == 112
    rings = mesh.vertex_neighbors
    assert rings.sizes.sum() == 2 * mesh.n_edges
    assert rings.closed.sum() == mesh.n_vertices - 112


def test_topology_arrays_are_read_only(mesh):
    rings = mesh.vertex_neighbors
    arrays = {
        "edges": mesh.edges,
        "face_edges": mesh.face_edges,
        "edge_face_counts": mesh.edge_face_counts,
        "edge_faces": mesh.edge_faces,
        "edge_opposite_vertices": mesh.edge_opposite_vertices,
        "edge_lengths": mesh.edge_lengths,
        "boundary_edges": mesh.boundary_edges,
        "boundary_edge_indices": mesh.boundary_edge_indices,
        "boundary_vertices": mesh.boundary_vertices,
        "rings.offsets": rings.offsets,
        "rings.neighbors": rings.neighbors,
        "rings.faces": rings.faces,
        "rings.closed": rings.closed,
        "ring": rings[0],
    }
    arrays.update({f"loop {i}": loop for i, loop in enumerate(mesh.boundary_loops)})
    for name, array in arrays.items():
        assert not array.flags.writeable, name
        with pytest.raises(ValueError):
            array.ravel()[:1] = 0
