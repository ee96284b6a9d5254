"""Regular refinement (`subdivide`) and the mesh of the DOFs of an operator (`dof_mesh`)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import scipy.sparse as sp

import nodalgraph as ng
from nodalgraph.errors import MeshError, MeshWarning, OperatorError
from nodalgraph.operators.base import Operator
from nodalgraph.refine import dof_mesh, lattice_nodes, local_lattice, subdivide

# Relative rounding of sums of areas over ~1e4 faces: a few hundred ulps at most.
AREA_RTOL = 1e-12


def _holed_rectangle() -> ng.Mesh:
    """A 6 x 6 grid on [0, 1] x [0, 2] with the 2 x 2 middle cells removed: two boundary loops."""
    grid = ng.rectangle(1.0, 2.0, 6, 6)
    centroids = grid.vertices[grid.faces].mean(axis=1)
    hole = (np.abs(centroids[:, 0] - 0.5) < 1 / 6) & (np.abs(centroids[:, 1] - 1.0) < 2 / 6)
    vertices, faces, _ = ng.clean_mesh(grid.vertices, grid.faces[~hole])
    return ng.Mesh(vertices, faces, name="holed rectangle")


MESHES = {
    "sphere": lambda: ng.icosphere(2),
    "rectangle": lambda: ng.rectangle(1.0, 2.0, 3, 5, jitter=0.2),
    "holed": _holed_rectangle,
}


@pytest.fixture(params=sorted(MESHES))
def mesh(request):
    return MESHES[request.param]()


@pytest.mark.parametrize("n", [1, 2, 3, 4])
def test_counts_area_topology(mesh, n):
    with warnings.catch_warnings():
        # Shared edge points: a seam (duplicate positions) would warn.
        warnings.simplefilter("error", MeshWarning)
        fine = subdivide(mesh, n)
    expected = mesh.n_vertices + mesh.n_edges * (n - 1) + mesh.n_faces * (n - 1) * (n - 2) // 2
    assert fine.n_vertices == expected
    assert fine.n_faces == n * n * mesh.n_faces
    assert fine.n_edges == n * mesh.n_edges + 3 * mesh.n_faces * n * (n - 1) // 2
    assert fine.area == pytest.approx(mesh.area, rel=AREA_RTOL)
    assert fine.euler_characteristic == mesh.euler_characteristic
    assert fine.is_closed == mesh.is_closed
    assert fine.n_components == mesh.n_components
    assert fine.misoriented_edges.shape[0] == mesh.misoriented_edges.shape[0] == 0


@pytest.mark.parametrize("n", [2, 3])
def test_boundary_loops_keep_the_original_vertices_in_order(n):
    mesh = _holed_rectangle()
    fine = subdivide(mesh, n)
    assert len(fine.boundary_loops) == len(mesh.boundary_loops) == 2
    for coarse_loop, fine_loop in zip(mesh.boundary_loops, fine.boundary_loops, strict=True):
        assert fine_loop.size == n * coarse_loop.size
        kept = fine_loop[fine_loop < mesh.n_vertices]
        # Same cycle up to rotation and direction; the n - 1 new points sit between each pair.
        start = int(np.flatnonzero(kept == coarse_loop[0])[0])
        kept = np.roll(kept, -start)
        if kept[1] != coarse_loop[1]:
            kept = np.roll(kept[::-1], 1)
        np.testing.assert_array_equal(kept, coarse_loop)
        gaps = np.diff(np.flatnonzero(fine_loop < mesh.n_vertices))
        assert np.all(gaps == n)


@pytest.mark.parametrize("n", [2, 3, 4])
def test_sub_triangles_are_similar_to_their_parent(mesh, n):
    fine = subdivide(mesh, n)
    parent = np.repeat(np.arange(mesh.n_faces), n * n)

    def sides(m, faces):
        p = m.vertices[faces]
        return np.sort(np.linalg.norm(p - np.roll(p, -1, axis=1), axis=2), axis=1)

    # Sides of a sub-triangle are 1/n of the parent's, up to rounding of the interpolation.
    np.testing.assert_allclose(
        sides(fine, fine.faces), sides(mesh, mesh.faces)[parent] / n, rtol=1e-12
    )
    # Orientation of the parent (flat faces: the same unit normal).
    np.testing.assert_allclose(fine.face_normals, mesh.face_normals[parent], atol=1e-12)


def test_vertex_numbering_is_the_lagrange_numbering():
    mesh = ng.icosphere(1)
    n = 3
    fine = subdivide(mesh, n)
    v, e = mesh.n_vertices, mesh.n_edges
    np.testing.assert_array_equal(fine.vertices[:v], mesh.vertices)
    a, b = mesh.vertices[mesh.edges[:, 0]], mesh.vertices[mesh.edges[:, 1]]
    for j in range(n - 1):
        t = (j + 1) / n
        np.testing.assert_allclose(fine.vertices[v + np.arange(e) * (n - 1) + j], a + t * (b - a))
    np.testing.assert_allclose(fine.vertices[v + e * (n - 1) :], mesh.vertices[mesh.faces].mean(1))


def test_lattice_nodes_agree_with_local_lattice_on_every_face():
    mesh = ng.rectangle(1.0, 2.0, 3, 4, jitter=0.3)
    for n in (2, 3, 4):
        positions, nodes = lattice_nodes(mesh, n)
        lattice = local_lattice(n)
        assert lattice.shape == ((n + 1) * (n + 2) // 2, 3)
        assert np.all(lattice.sum(axis=1) == n)
        assert np.unique(lattice, axis=0).shape[0] == lattice.shape[0]
        expected = np.einsum("lc,fcx->flx", lattice / n, mesh.vertices[mesh.faces])
        # Edge points are computed from the edge, possibly from the other end: rounding only.
        np.testing.assert_allclose(positions[nodes], expected, atol=1e-14)
        assert np.unique(nodes).size == positions.shape[0]


def test_subdivide_once_is_identity():
    mesh = ng.icosphere(1)
    assert subdivide(mesh, 1) is mesh


@pytest.mark.parametrize("n", [0, -1, 1.5, True, "3", np.bool_(True), np.float64(2.0), np.int8(-1)])
def test_bad_n(n):
    with pytest.raises(MeshError, match="n must be an integer >= 1"):
        subdivide(ng.icosphere(0), n)


def test_bad_mesh():
    with pytest.raises(MeshError, match="mesh must be a nodalgraph.Mesh"):
        subdivide(np.zeros((3, 3)), 2)


@pytest.mark.parametrize("n", [np.int64(3), np.uint8(3), np.int8(3)])
def test_numpy_integers_are_their_values(n):
    mesh = ng.icosphere(1)
    expected = subdivide(mesh, 3)
    refined = subdivide(mesh, n)
    assert np.array_equal(refined.vertices, expected.vertices)
    assert np.array_equal(refined.faces, expected.faces)
    positions, nodes = lattice_nodes(mesh, n)
    assert positions.shape == (expected.n_vertices, 3) and nodes.shape == (mesh.n_faces, 10)


@pytest.mark.parametrize("n", [10**4, np.uint64(2**63), 2**70])
def test_absurd_n_is_refused_before_allocating(n):
    # icosphere(1) has 80 faces: n = 500 makes 20 million, the limit.
    mesh = ng.icosphere(1)
    with pytest.raises(MeshError, match=r"into \d+ \(limit 20000000\); use n <= 500"):
        subdivide(mesh, n)
    with pytest.raises(MeshError, match=r"limit 20000000"):
        lattice_nodes(mesh, n)


def _lagrange_like(mesh: ng.Mesh, p: int) -> Operator:
    positions, nodes = lattice_nodes(mesh, p)
    identity = sp.identity(positions.shape[0], format="csr")
    return Operator(
        kind=f"lattice{p}",
        mesh=mesh,
        boundary="neumann",
        stiffness=identity,
        mass=identity,
        dof_positions=positions,
        element_dofs=nodes,
        order=p,
        lumped=True,
        boundary_dofs=np.empty(0, dtype=np.int64),
    )


def test_dof_mesh_of_a_linear_operator_is_the_mesh():
    mesh = ng.rectangle(1.0, 2.0, 3, 4)
    op = ng.laplacian(mesh, "fem_linear")
    sub, parent = dof_mesh(op)
    assert sub is mesh
    np.testing.assert_array_equal(parent, np.arange(mesh.n_faces))


@pytest.mark.parametrize("p", [2, 3])
def test_dof_mesh_vertices_are_dofs_and_parents_hold_their_children(mesh, p):
    op = _lagrange_like(mesh, p)
    sub, parent = dof_mesh(op)
    np.testing.assert_array_equal(sub.vertices, op.dof_positions)
    assert parent.shape == (sub.n_faces,) == (p * p * mesh.n_faces,)
    np.testing.assert_array_equal(sub.faces, subdivide(mesh, p).faces)
    # Every sub-triangle lies in its parent: its centroid has barycentric coordinates in (0, 1)
    # with respect to the parent's corners, and its area is |T| / p^2.
    corners = mesh.vertices[mesh.faces[parent]]
    centroid = sub.vertices[sub.faces].mean(axis=1)
    basis = np.stack([corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]], axis=2)
    gram = np.einsum("fxi,fxj->fij", basis, basis)
    rhs = np.einsum("fxi,fx->fi", basis, centroid - corners[:, 0])
    coords = np.linalg.solve(gram, rhs[:, :, None])[:, :, 0]
    assert np.all(coords > 0) and np.all(coords.sum(axis=1) < 1)
    np.testing.assert_allclose(sub.face_areas, mesh.face_areas[parent] / p**2, rtol=1e-12)


def test_dof_mesh_bad_input():
    with pytest.raises(OperatorError, match="operator must be a nodalgraph Operator"):
        dof_mesh(ng.icosphere(0))
    mesh = ng.icosphere(0)
    op = _lagrange_like(mesh, 3)
    wrong = Operator(**{**op.__dict__, "element_dofs": op.element_dofs[:, :6]})
    with pytest.raises(OperatorError, match="element_dofs of shape"):
        dof_mesh(wrong)
