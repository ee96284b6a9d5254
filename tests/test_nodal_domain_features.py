"""What a decomposition tells about each domain: Euler characteristic, centroid, extreme value,
point contacts, and the split faces the cut is read from."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from hypothesis import given
from hypothesis import strategies as st
from scipy.special import eval_legendre

import nodalgraph as ng
from tests.conftest import shared_path


def _torus(major=32, minor=16):
    mesh = trimesh.creation.torus(1.0, 0.4, major_sections=major, minor_sections=minor)
    return ng.Mesh(mesh.vertices, mesh.faces, name="torus")


def _fan():
    """A square split into four triangles around a centre vertex 4."""
    vertices = [[1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0], [0, 0, 0]]
    faces = [[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]]
    return ng.Mesh(vertices, faces)


def _nodal_set_euler(mesh: ng.Mesh, values: np.ndarray) -> int:
    """V - E + F of the zero set of the PL function, counted on the mesh from the signs alone.

    Points: the zero vertices and one crossing per edge with ends of strict opposite signs;
    segments: one per triangle with values of both strict signs, and every edge with two zero
    ends; 2-cells: the triangles with three zero corners.
    """
    signs = np.sign(values)
    zero = signs == 0
    ends = signs[mesh.edges]
    face_signs = signs[mesh.faces]
    split = (face_signs > 0).any(axis=1) & (face_signs < 0).any(axis=1)
    points = zero.sum() + (ends[:, 0] * ends[:, 1] < 0).sum()
    segments = split.sum() + (ends == 0).all(axis=1).sum()
    return int(points - segments + (face_signs == 0).all(axis=1).sum())


# ---------------------------------------------------------------------------------------------
# Euler characteristics.


def test_first_sphere_eigenfunction_gives_two_discs():
    spectrum = ng.eigensolve(ng.laplacian(ng.icosphere(3)), k=4)
    decomposition = ng.nodal_domains(spectrum, 2)
    assert decomposition.n_domains == 2
    assert decomposition.euler_characteristics.tolist() == [1, 1]
    # The eigenvalue and where it came from travel with the decomposition.
    assert decomposition.index == 2 and decomposition.spectrum is spectrum
    assert decomposition.eigenvalue == spectrum.eigenvalues[1]


@pytest.mark.parametrize("degree", [1, 2, 3, 4])
def test_zonal_harmonics_give_caps_and_bands(degree):
    mesh = ng.icosphere(4)
    decomposition = ng.nodal_domains(mesh, values=eval_legendre(degree, mesh.vertices[:, 2]))
    # Two caps (discs) and degree - 1 bands (annuli) between the l parallel circles.
    assert sorted(decomposition.euler_characteristics.tolist()) == [0] * (degree - 1) + [1, 1]
    # A planar domain of the sphere (genus 0) has chi = 2 - b.
    assert np.array_equal(decomposition.euler_characteristics, 2 - decomposition.n_boundary_loops)


def test_bands_around_a_torus_have_euler_characteristic_zero():
    torus = _torus()
    # x = 0 cuts the ring in two meridian circles: two bands (cylinders), chi = 0.
    decomposition = ng.nodal_domains(torus, values=torus.vertices[:, 0] + 1e-3)
    assert decomposition.n_domains == 2
    assert decomposition.euler_characteristics.tolist() == [0, 0]
    assert decomposition.n_boundary_loops.tolist() == [2, 2]
    # A small cap on the outer equator is a disc; its complement a torus with a hole (chi = -1).
    x = torus.vertices[:, 0]
    cap = ng.nodal_domains(torus, values=x - 1.3)
    assert sorted(cap.euler_characteristics.tolist()) == [-1, 1]
    assert cap.euler_characteristics.sum() == torus.euler_characteristic


def test_isolated_zero_is_a_puncture_and_a_pinch_splits_nothing():
    # A zero extremum inside: the domain is the square less a point, an annulus up to homotopy.
    assert ng.nodal_domains(_fan(), values=[1.0, 1.0, 1.0, 1.0, 0.0]).euler_characteristics == [0]
    # Four sectors meeting at a zero vertex: four discs.
    sectors = ng.nodal_domains(_fan(), values=[1.0, -1.0, 1.0, -1.0, 0.0])
    assert sectors.euler_characteristics.tolist() == [1, 1, 1, 1]


def test_a_slit_inside_a_domain_makes_it_an_annulus():
    # A positive square with a zero edge in its middle: the domain is the square less a
    # segment, an annulus up to homotopy (the slit counts once per side).
    mesh = ng.rectangle(1, 1, 4, 4)
    x, y = mesh.vertices[:, 0], mesh.vertices[:, 1]
    values = np.ones(mesh.n_vertices)
    values[(np.abs(y - 0.5) < 1e-12) & (np.abs(x - 0.5) < 0.3)] = 0.0  # two zero vertices
    decomposition = ng.nodal_domains(mesh, values=values)
    assert decomposition.n_domains == 1
    assert decomposition.euler_characteristics.tolist() == [0]


closed_meshes = {
    "icosphere": ng.icosphere(1),
    "torus": _torus(12, 6),
}


@given(
    name=st.sampled_from(sorted(closed_meshes)),
    seed=st.integers(0, 2**32 - 1),
    zero_fraction=st.sampled_from([0.0, 0.1, 0.3, 0.6]),
)
def test_domains_and_nodal_set_add_up_to_the_surface(name, seed, zero_fraction):
    # chi(M) = sum over domains of chi(domain) + chi(nodal set) for a closed surface M: the
    # domains are open surfaces and the nodal set a compact complex (additivity of the Euler
    # characteristic with compact supports; chi_c = chi for open surfaces by duality). Many
    # exact zeros make pinches, slits, punctures and 2-D zero patches.
    mesh = closed_meshes[name]
    rng = np.random.default_rng(seed)
    values = rng.standard_normal(mesh.n_vertices)
    values[rng.random(mesh.n_vertices) < zero_fraction] = 0.0
    if not values.any():
        values[0] = 1.0
    decomposition = ng.nodal_domains(mesh, values=values)
    total = decomposition.euler_characteristics.sum() + _nodal_set_euler(mesh, values)
    assert total == mesh.euler_characteristic


@pytest.mark.parametrize("name", ["double-torus.obj", "3holes.off"])
def test_generic_eigenfunctions_of_closed_models_add_up(name):
    # Computed eigenfunctions have no zero vertex: the nodal set is disjoint circles (chi = 0).
    mesh = ng.load_mesh(shared_path("models", "closed", name))
    spectrum = ng.eigensolve(ng.laplacian(mesh, "fem_linear"), k=12)
    for index in range(2, 13):
        decomposition = ng.nodal_domains(spectrum, index)
        assert decomposition.euler_characteristics.sum() == mesh.euler_characteristic
        # chi = 2 - 2 g - b with g >= 0 for the orientable domains of these models.
        assert np.all(decomposition.euler_characteristics <= 2 - decomposition.n_boundary_loops)


# ---------------------------------------------------------------------------------------------
# Centroids and extremes.


@pytest.mark.parametrize("jitter", [0.0, 0.2])
def test_centroids_of_a_straight_cut_are_exact(jitter):
    # A linear function is its own PL interpolant: its zero set is the line x = 0.3 exactly,
    # so the domains are the rectangles [0, 0.3] x [0, 2] and [0.3, 1] x [0, 2].
    mesh = ng.rectangle(1, 2, 20, 40, jitter=jitter, random_state=4)
    decomposition = ng.nodal_domains(mesh, values=mesh.vertices[:, 0] - 0.3)
    negative = int(np.flatnonzero(decomposition.signs < 0)[0])
    positive = 1 - negative
    assert decomposition.areas[negative] == pytest.approx(0.6, rel=1e-12)
    np.testing.assert_allclose(decomposition.centroids[negative], [0.15, 1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(decomposition.centroids[positive], [0.65, 1.0, 0.0], atol=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_centroids_and_extremes_against_the_definition(seed):
    mesh = ng.icosphere(3)
    rng = np.random.default_rng(seed)
    values = np.sin(mesh.vertices @ rng.normal(size=(3, 3)) * 2).sum(axis=1)
    values[rng.choice(mesh.n_vertices, 20, replace=False)] = 0.0
    # A tie between two neighbours (so in one domain): the lower DOF wins.
    neighbour = int(mesh.edges[mesh.edges[:, 0] == 5, 1].max())
    values[5] = values[neighbour] = 2 * np.abs(values).max()
    decomposition = ng.nodal_domains(mesh, values=values)
    # The area-weighted centroids put together give the centroid of the whole surface, less
    # the triangles the function is zero on.
    faces = mesh.vertices[mesh.faces]
    total = (mesh.face_areas[:, None] * faces.mean(axis=1)).sum(axis=0)
    zero = decomposition.nodal_set.zero_faces
    zero_moment = (mesh.face_areas[zero, None] * faces[zero].mean(axis=1)).sum(axis=0)
    moment = (decomposition.areas[:, None] * decomposition.centroids).sum(axis=0)
    np.testing.assert_allclose(moment, total - zero_moment, atol=1e-12 * mesh.area)
    labels = decomposition.dof_labels
    for domain in range(decomposition.n_domains):
        members = np.flatnonzero(labels == domain)
        largest = np.abs(values[members]).max()
        first = members[np.abs(values[members]) == largest][0]
        assert decomposition.extreme_dofs[domain] == first
        assert decomposition.extreme_values[domain] == values[first]
        assert np.sign(decomposition.extreme_values[domain]) == decomposition.signs[domain]
        assert np.array_equal(decomposition.extreme_positions[domain], mesh.vertices[first])
    assert 5 in decomposition.extreme_dofs and neighbour not in decomposition.extreme_dofs


def test_p3_extremes_are_dofs():
    spectrum = ng.eigensolve(ng.laplacian(ng.icosphere(1), "fem_cubic"), k=4)
    decomposition = ng.nodal_domains(spectrum, 3)
    values = decomposition.values
    for domain in range(decomposition.n_domains):
        members = decomposition.dof_labels == domain
        assert abs(decomposition.extreme_values[domain]) == np.abs(values[members]).max()
    dofs = spectrum.operator.dof_positions[decomposition.extreme_dofs]
    assert np.array_equal(decomposition.extreme_positions, dofs)


# ---------------------------------------------------------------------------------------------
# Point contacts.


def test_sectors_touching_at_a_zero_vertex_are_point_contacts():
    decomposition = ng.nodal_domains(_fan(), values=[1.0, -1.0, 1.0, -1.0, 0.0])
    labels = decomposition.dof_labels
    # Vertex 0 and 2 (positive) and 1 and 3 (negative) are opposite sectors: they touch at the
    # centre only; neighbouring sectors share a half-diagonal.
    opposite = sorted(tuple(sorted((labels[a], labels[b]))) for a, b in [(0, 2), (1, 3)])
    assert [tuple(p) for p in decomposition.point_contacts.tolist()] == opposite
    assert decomposition.point_contact_dofs.tolist() == [4, 4]
    assert decomposition.adjacency.shape[0] == 4


@pytest.mark.parametrize(("m", "n"), [(1, 1), (2, 1), (2, 3)])
def test_diagonal_rectangles_of_an_aligned_product_touch_at_the_crossings(m, n):
    mesh = ng.rectangle(1, 2, 12 * m, 12 * n)
    x, y = mesh.vertices[:, 0], mesh.vertices[:, 1]
    values = np.cos(m * np.pi * x) * np.cos(n * np.pi * y / 2)
    values[np.abs(values) < 1e-12] = 0.0
    decomposition = ng.nodal_domains(mesh, values=values)
    # (m + 1) x (n + 1) rectangles; each of the m n crossings joins two diagonal pairs.
    assert decomposition.point_contacts.shape == (2 * m * n, 2)
    contacts = {tuple(p) for p in decomposition.point_contacts.tolist()}
    assert not contacts & {tuple(p) for p in decomposition.adjacency.tolist()}
    centroids = decomposition.centroids
    for a, b in contacts:
        step = np.abs(centroids[a] - centroids[b])[:2]
        assert step[0] > 0 and step[1] > 0  # diagonal neighbours, not side by side
    assert np.all(decomposition.euler_characteristics == 1)


def test_generic_functions_have_no_point_contacts():
    mesh = ng.icosphere(3)
    values = np.sin(3 * mesh.vertices[:, 0]) + np.cos(2 * mesh.vertices[:, 1])
    assert ng.nodal_domains(mesh, values=values).point_contacts.shape == (0, 2)


# ---------------------------------------------------------------------------------------------
# The split faces.


@pytest.mark.parametrize("seed", [0, 1])
def test_split_faces_describe_the_two_parts_exactly(seed):
    mesh = ng.rectangle(1, 2, 10, 20, jitter=0.2, random_state=seed)
    rng = np.random.default_rng(seed)
    values = np.sin(mesh.vertices @ rng.normal(size=(3, 2)) * 4).sum(axis=1)
    values[rng.choice(mesh.n_vertices, 10, replace=False)] = 0.0
    decomposition = ng.nodal_domains(mesh, values=values)
    nodal = decomposition.nodal_set
    split = decomposition.split_faces
    assert np.array_equal(split, nodal.segment_faces[: nodal.n_face_segments])
    assert np.array_equal(decomposition.split_points, nodal.segments[: nodal.n_face_segments])
    corners = mesh.faces[split]
    j = decomposition.split_corners
    rows = np.arange(split.size)
    lone = corners[rows, j]
    others = np.stack([corners[rows, (j + 1) % 3], corners[rows, (j + 2) % 3]], axis=1)
    # The lone corner's sign is the one the other two corners do not both have.
    assert np.all(np.sign(values[lone])[:, None] * np.sign(values[others]) <= 0)
    # Its part is the triangle (lone corner, p, q): area fraction from the points themselves.
    a = mesh.vertices[lone]
    p, q = (nodal.points[decomposition.split_points[:, k]] for k in range(2))
    part = 0.5 * np.linalg.norm(np.cross(p - a, q - a), axis=1)
    np.testing.assert_allclose(part / mesh.face_areas[split], decomposition.split_fractions)
    assert np.array_equal(decomposition.split_domains[:, 0], decomposition.dof_labels[lone])
    # Crossing points lie where their fraction says along their edge.
    crossing = nodal.point_edge >= 0
    ends = mesh.vertices[mesh.edges[nodal.point_edge[crossing]]]
    t = nodal.point_fractions[crossing, None]
    np.testing.assert_allclose(nodal.points[crossing], ends[:, 0] + t * (ends[:, 1] - ends[:, 0]))
    assert np.all(np.isnan(nodal.point_fractions[~crossing]))
