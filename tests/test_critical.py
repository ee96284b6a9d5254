"""Critical points of PL functions (nodalgraph.critical): Banchoff's theorem and hand-made cases.

Banchoff's critical point theorem makes ``n_maxima - n_saddles + n_minima`` equal to the Euler
characteristic V - E + F exactly, for every function once ties are ordered by vertex index, so
the identity is asserted with equality, on every eigenfunction of the shared closed models, on
functions with ties everywhere, and on open surfaces under both boundary rules. The hand-made
cases pin down the classification itself (which vertex, which kind, which multiplicity).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

import nodalgraph as ng
from nodalgraph.errors import NodalError
from tests.conftest import shared_path

CLOSED_MODELS = (
    "3holes.off",
    "armadillo.obj",
    "bunny.off",
    "double-torus.obj",
    "fertility.off",
    "homer.obj",
    "kitten.nf20k.off",
    "rocker-arm.obj",
    "spot.ply",
)


def implied_chi(found) -> int:
    return found.n_maxima - found.n_saddles + found.n_minima


def doubled_chi(found) -> int:
    """``2 (interior n_max - n_sad + n_min) + (the same on the boundary)``: chi of the double."""
    on_boundary = np.zeros(found.mesh.n_vertices, dtype=bool)
    on_boundary[found.mesh.boundary_vertices] = True

    def signed(weight):
        return (
            weight[found.maxima].sum()
            - (weight[found.saddles] * found.saddle_multiplicities).sum()
            + weight[found.minima].sum()
        )

    return int(signed(np.where(on_boundary, 1, 2)))


def torus(n_major=40, n_minor=20, major=2.0, minor=0.6, jitter=0.0, seed=0) -> ng.Mesh:
    """A torus of revolution about z, as an n_major x n_minor grid of quads split in two."""
    rng = np.random.default_rng(seed)
    u = 2 * np.pi * np.arange(n_major) / n_major
    v = 2 * np.pi * np.arange(n_minor) / n_minor
    uu, vv = np.meshgrid(u, v, indexing="ij")
    radius = major + minor * np.cos(vv)
    points = np.stack([radius * np.cos(uu), radius * np.sin(uu), minor * np.sin(vv)], axis=-1)
    points = points.reshape(-1, 3) + jitter * rng.standard_normal((n_major * n_minor, 3))
    i, j = np.meshgrid(np.arange(n_major), np.arange(n_minor), indexing="ij")
    a = i * n_minor + j
    b = ((i + 1) % n_major) * n_minor + j
    c = ((i + 1) % n_major) * n_minor + (j + 1) % n_minor
    d = i * n_minor + (j + 1) % n_minor
    faces = np.concatenate([np.stack([a, b, c], -1), np.stack([a, c, d], -1)]).reshape(-1, 3)
    return ng.Mesh(points, faces, name="torus")


def disc(n_rings=4, n_around=12, turn=0.1) -> ng.Mesh:
    """A disc of concentric rings of `n_around` vertices around a centre vertex 0 at the origin."""
    angles = turn + 2 * np.pi * np.arange(n_around) / n_around
    points = [np.zeros(3)]
    for r in range(1, n_rings + 1):
        points += [np.array([r * np.cos(t), r * np.sin(t), 0.0]) for t in angles]
    k = np.arange(n_around)
    faces = [np.stack([np.zeros(n_around, int), 1 + k, 1 + (k + 1) % n_around], -1)]
    for r in range(1, n_rings):
        inner, outer = 1 + (r - 1) * n_around, 1 + r * n_around
        a, b = inner + k, inner + (k + 1) % n_around
        c, d = outer + (k + 1) % n_around, outer + k
        faces += [np.stack([a, d, c], -1), np.stack([a, c, b], -1)]
    return ng.Mesh(np.array(points), np.concatenate(faces), name="disc")


def sphere_with_holes(n_holes=3, seed=0) -> ng.Mesh:
    """An icosphere(3) with the one-rings of `n_holes` spread vertices removed (chi = 2 - holes)."""
    sphere = ng.icosphere(3)
    rng = np.random.default_rng(seed)
    centres = sphere.vertices[rng.choice(sphere.n_vertices, n_holes, replace=False)]
    keep = np.ones(sphere.n_faces, dtype=bool)
    for centre in centres:
        nearest = np.argmin(np.linalg.norm(sphere.vertices - centre, axis=1))
        keep &= ~np.any(sphere.faces == nearest, axis=1)
    faces = sphere.faces[keep]
    used = np.unique(faces)
    renumber = np.full(sphere.n_vertices, -1)
    renumber[used] = np.arange(used.size)
    return ng.Mesh(sphere.vertices[used], renumber[faces], name="sphere with holes")


# ---------------------------------------------------------------------------------------------
# Banchoff's theorem on every eigenfunction of the shared closed models


@pytest.mark.parametrize(
    "name",
    [pytest.param(n, marks=pytest.mark.slow) if n == "armadillo.obj" else n for n in CLOSED_MODELS],
)
def test_euler_characteristic_of_every_eigenfunction_of_the_closed_models(
    name, closed_model_spectrum
):
    spectrum = closed_model_spectrum(name)  # load_mesh, fem_linear, k=50
    mesh = spectrum.operator.mesh
    assert mesh.is_closed
    counts = ng.critical_counts(spectrum)
    np.testing.assert_array_equal(counts.indices, np.arange(2, 51))
    chi = mesh.n_vertices - mesh.n_edges + mesh.n_faces
    np.testing.assert_array_equal(counts.n_maxima - counts.n_saddles + counts.n_minima, chi)
    assert counts.euler_characteristic == chi
    # a non-constant function on a closed surface has a minimum and a maximum
    assert np.all(counts.n_minima >= 1) and np.all(counts.n_maxima >= 1)
    for i in (2, 17, 50):
        found = ng.critical_points(spectrum, i)
        assert (found.n_minima, found.n_maxima, found.n_saddles) == (
            counts.n_minima[i - 2],
            counts.n_maxima[i - 2],
            counts.n_saddles[i - 2],
        )
        assert found.index == i
        # every nodal domain holds an extremum: its vertex of largest |f| (neighbours outside
        # the domain have the other sign or are zero)
        assert ng.nodal_domains(spectrum, i).n_domains <= found.n_minima + found.n_maxima
        # the same values given on the operator and on the mesh give the same points
        on_mesh = ng.critical_points(mesh, spectrum.eigenvectors[:, i - 1])
        np.testing.assert_array_equal(on_mesh.saddles, found.saddles)
        np.testing.assert_array_equal(on_mesh.minima, found.minima)


# ---------------------------------------------------------------------------------------------
# Ties: simulation of simplicity by vertex index


def test_a_constant_function_is_read_as_the_vertex_order():
    mesh = ng.load_mesh(shared_path("models", "closed", "double-torus.obj"))
    by_index = ng.critical_points(mesh, np.arange(mesh.n_vertices))
    for constant in (np.zeros(mesh.n_vertices), np.full(mesh.n_vertices, -3.5)):
        found = ng.critical_points(mesh, constant)
        assert implied_chi(found) == mesh.euler_characteristic == -2
        for name in ("minima", "maxima", "saddles", "saddle_multiplicities"):
            np.testing.assert_array_equal(getattr(found, name), getattr(by_index, name))
    # the lowest vertex is a minimum and the highest a maximum (among other local ones)
    assert 0 in by_index.minima and mesh.n_vertices - 1 in by_index.maxima


@pytest.mark.parametrize("levels", [2, 3, 7])
def test_quantised_eigenfunctions_equal_their_tie_broken_ranks(levels):
    """Values with plateaus give the points of their ranks in the order (value, vertex index)."""
    mesh = ng.load_mesh(shared_path("models", "closed", "3holes.off"))
    spectrum = ng.eigensolve(ng.laplacian(mesh, "fem_linear"), 12)
    for i in range(2, 13):
        f = spectrum.eigenvectors[:, i - 1]
        quantised = np.round(f / np.abs(f).max() * (levels - 1) / 2)
        assert np.unique(quantised).size <= levels
        ranks = np.empty(mesh.n_vertices, dtype=np.int64)
        ranks[np.lexsort((np.arange(mesh.n_vertices), quantised))] = np.arange(mesh.n_vertices)
        found = ng.critical_points(mesh, quantised)
        expected = ng.critical_points(mesh, ranks)
        assert implied_chi(found) == mesh.euler_characteristic == -4
        for name in ("minima", "maxima", "saddles", "saddle_multiplicities"):
            np.testing.assert_array_equal(getattr(found, name), getattr(expected, name))


@pytest.mark.parametrize("dtype", [np.int8, np.int64, np.uint64, bool, np.float32])
def test_integer_and_boolean_functions(dtype):
    mesh = torus(jitter=0.01)
    rng = np.random.default_rng(3)
    values = rng.integers(0, 3, mesh.n_vertices).astype(dtype)
    found = ng.critical_points(mesh, values)
    assert implied_chi(found) == 0 == mesh.euler_characteristic
    as_float = ng.critical_points(mesh, values.astype(np.float64))
    np.testing.assert_array_equal(found.saddles, as_float.saddles)


def test_large_integers_are_compared_exactly():
    """2**62 + 1 and 2**62 differ; as float64 they would tie and the lower index would win."""
    mesh = ng.icosphere(1)
    values = np.full(mesh.n_vertices, 2**62, dtype=np.int64)
    values[0] += 1  # above all: a maximum; as float64 it would tie and, lowest, be a minimum
    found = ng.critical_points(mesh, values)
    assert 0 in found.maxima and 0 not in found.minima
    rounded = ng.critical_points(mesh, values.astype(np.float64))
    assert 0 in rounded.minima


# ---------------------------------------------------------------------------------------------
# Hand-made cases


@pytest.mark.parametrize("seed", range(5))
def test_height_on_an_icosphere_has_one_minimum_and_one_maximum(seed):
    sphere = ng.icosphere(3)
    direction = np.random.default_rng(seed).standard_normal(3)
    height = sphere.vertices @ direction
    found = ng.critical_points(sphere, height)
    assert found.minima.tolist() == [int(np.argmin(height))]
    assert found.maxima.tolist() == [int(np.argmax(height))]
    assert found.n_saddles == 0 and found.saddles.size == 0


def test_a_monkey_saddle_has_multiplicity_two():
    patch = disc()
    z = patch.vertices[:, 0] + 1j * patch.vertices[:, 1]
    found = ng.critical_points(patch, (z**3).real)
    assert 0 in found.saddles
    assert found.saddle_multiplicities[found.saddles.tolist().index(0)] == 2
    assert implied_chi(found) == 1 == patch.euler_characteristic
    # an ordinary saddle Re(z^2) at the same vertex has multiplicity 1, a regular point none
    ordinary = ng.critical_points(patch, (z**2).real)
    assert ordinary.saddle_multiplicities[ordinary.saddles.tolist().index(0)] == 1
    regular = ng.critical_points(patch, patch.vertices[:, 0] + 0.3 * patch.vertices[:, 1])
    assert 0 not in regular.saddles and 0 not in regular.minima and 0 not in regular.maxima


def test_height_on_a_standing_torus_has_four_critical_points():
    ring = torus()
    height = ring.vertices @ np.array([1.0, 0.013, 0.007])
    found = ng.critical_points(ring, height)
    assert (found.n_minima, found.n_maxima, found.n_saddles) == (1, 1, 2)
    assert found.saddle_multiplicities.tolist() == [1, 1]
    # the saddles are on the inner equator, near x = -(R - r) and x = R - r
    x = ring.vertices[found.saddles, 0]
    np.testing.assert_allclose(np.sort(np.abs(x)), 1.4, atol=0.35)
    assert found.minima.tolist() == [int(np.argmin(height))]
    assert found.maxima.tolist() == [int(np.argmax(height))]


def test_reindexing_the_vertices_moves_the_points_with_them():
    mesh = ng.load_mesh(shared_path("models", "closed", "fertility.off"))
    spectrum = ng.eigensolve(ng.laplacian(mesh, "fem_linear"), 8)
    rng = np.random.default_rng(5)
    order = rng.permutation(mesh.n_vertices)  # new vertex j is old vertex order[j]
    inverse = np.argsort(order)
    shuffled = ng.Mesh(mesh.vertices[order], inverse[mesh.faces][rng.permutation(mesh.n_faces)])
    for i in range(2, 9):
        f = spectrum.eigenvectors[:, i - 1]
        assert np.unique(f).size == f.size  # no ties: the result cannot depend on the order
        before = ng.critical_points(mesh, f)
        after = ng.critical_points(shuffled, f[order])
        for name in ("minima", "maxima", "saddles"):
            moved = np.sort(order[getattr(after, name)])
            np.testing.assert_array_equal(moved, getattr(before, name))
        np.testing.assert_array_equal(
            before.saddle_multiplicities,
            after.saddle_multiplicities[np.argsort(order[after.saddles])],
        )


def test_negation_swaps_minima_and_maxima_on_closed_meshes():
    mesh = ng.load_mesh(shared_path("models", "closed", "spot.ply"))
    f = np.random.default_rng(2).standard_normal(mesh.n_vertices)
    up, down = ng.critical_points(mesh, f), ng.critical_points(mesh, -f)
    np.testing.assert_array_equal(up.minima, down.maxima)
    np.testing.assert_array_equal(up.maxima, down.minima)
    np.testing.assert_array_equal(up.saddles, down.saddles)


# ---------------------------------------------------------------------------------------------
# Higher-order operators: the PL interpolant on the DOF mesh


@pytest.mark.parametrize("kind", ["fem_quadratic", "fem_cubic", "fem_cubic_lumped"])
@pytest.mark.parametrize("surface", ["closed", "open"])
def test_higher_order_eigenfunctions_on_the_dof_mesh(kind, surface):
    mesh = ng.icosphere(2) if surface == "closed" else ng.rectangle(1.0, 2.0, 6, 10, jitter=0.2)
    operator = ng.laplacian(mesh, kind)
    spectrum = ng.eigensolve(operator, 20)
    counts = ng.critical_counts(spectrum)
    np.testing.assert_array_equal(
        counts.n_maxima - counts.n_saddles + counts.n_minima, mesh.euler_characteristic
    )
    found = ng.critical_points(spectrum, 7)
    assert found.mesh.n_vertices == operator.n_dofs
    np.testing.assert_array_equal(found.mesh.vertices, operator.dof_positions)
    given_values = ng.critical_points(operator, spectrum.eigenvectors[:, 6])
    np.testing.assert_array_equal(given_values.saddles, found.saddles)
    assert ng.critical_points(spectrum, 7).mesh is found.mesh  # the DOF mesh is built once
    for boundary in ng.critical.BOUNDARY_RULES:
        assert ng.critical_points(spectrum, 7, boundary=boundary).euler_characteristic == (
            mesh.euler_characteristic
        )


# ---------------------------------------------------------------------------------------------
# Open surfaces: both boundary rules


def open_meshes() -> list[ng.Mesh]:
    import trimesh

    folder = ("models", "defective")
    with pytest.warns(ng.MeshWarning, match="repeat the position"):
        eight = ng.load_mesh(shared_path(*folder, "eight.open.off"))  # 4 seams: chi = -2
    raw = trimesh.load(shared_path(*folder, "bun_zipper.ply"), process=False)
    vertices, faces, _ = ng.clean_mesh(raw.vertices, raw.faces)
    return [
        ng.rectangle(1.0, 2.0, 12, 20, jitter=0.2),
        sphere_with_holes(3),
        disc(),
        eight,
        ng.load_mesh(shared_path(*folder, "moebius.obj")),  # non-orientable, chi = 0
        ng.Mesh(vertices, faces, name="bun_zipper"),  # 5 holes: chi = -3
    ]


@pytest.mark.slow
def test_both_boundary_rules_on_open_meshes():
    rng = np.random.default_rng(7)
    for mesh in open_meshes():
        assert not mesh.is_closed
        chi = mesh.n_vertices - mesh.n_edges + mesh.n_faces
        spectrum = ng.eigensolve(ng.laplacian(mesh, "fem_linear"), 12)
        functions = [spectrum.eigenvectors[:, i] for i in range(1, 12)]
        functions += [rng.standard_normal(mesh.n_vertices), rng.integers(0, 2, mesh.n_vertices)]
        functions += [mesh.vertices @ rng.standard_normal(3)]
        for f in functions:
            sublevel = ng.critical_points(mesh, f)
            assert implied_chi(sublevel) == chi == sublevel.euler_characteristic, mesh.name
            double = ng.critical_points(mesh, f, boundary="double")
            assert doubled_chi(double) == 2 * chi, mesh.name
            assert double.euler_characteristic == chi
            # the rules differ only at the boundary
            inside = np.setdiff1d(np.arange(mesh.n_vertices), mesh.boundary_vertices)
            for name in ("minima", "maxima", "saddles"):
                np.testing.assert_array_equal(
                    np.intersect1d(getattr(sublevel, name), inside),
                    np.intersect1d(getattr(double, name), inside),
                )


def vertex_indices(found) -> np.ndarray:
    """Banchoff's index of every vertex from the result: 1 at extrema, -m at saddles, else 0."""
    index = np.zeros(found.mesh.n_vertices, dtype=np.int64)
    index[found.minima] += 1
    index[found.maxima] += 1
    index[found.saddles] -= found.saddle_multiplicities
    return index


@pytest.mark.parametrize("which", ["rectangle", "sphere with holes", "moebius", "torus"])
@pytest.mark.parametrize("values", ["normal", "integers"])
def test_sublevel_indices_are_the_steps_of_the_sublevel_euler_characteristic(which, values):
    """Morse theory, checked vertex by vertex: the k lowest vertices span the complex of the
    edges and faces all of whose corners are among them, and its Euler characteristic grows by
    the index of the k-th vertex (Banchoff 1967), on open and closed meshes alike."""
    mesh = {
        "rectangle": lambda: ng.rectangle(1.0, 2.0, 9, 14, jitter=0.2),
        "sphere with holes": lambda: sphere_with_holes(4, seed=1),
        "moebius": lambda: ng.load_mesh(shared_path("models", "defective", "moebius.obj")),
        "torus": lambda: torus(12, 7, jitter=0.02),
    }[which]()
    rng = np.random.default_rng(4)
    f = (
        rng.standard_normal(mesh.n_vertices)
        if values == "normal"
        else rng.integers(0, 3, mesh.n_vertices)
    )
    rank = np.empty(mesh.n_vertices, dtype=np.int64)
    rank[np.lexsort((np.arange(mesh.n_vertices), f))] = np.arange(mesh.n_vertices)
    steps = np.ones(mesh.n_vertices, dtype=np.int64)  # each vertex enters with its rank
    np.subtract.at(steps, rank[mesh.edges].max(axis=1), 1)  # an edge with its higher end
    np.add.at(steps, rank[mesh.faces].max(axis=1), 1)  # a face with its highest corner
    found = ng.critical_points(mesh, f)
    np.testing.assert_array_equal(vertex_indices(found)[np.argsort(rank)], steps)
    assert steps.sum() == mesh.euler_characteristic


def doubled(mesh: ng.Mesh) -> tuple[ng.Mesh, np.ndarray]:
    """The double of an open mesh (a mirrored copy glued along the boundary), and for each of
    its vertices the vertex of `mesh` it copies; the copy is lifted off along a fixed vector."""
    inside = np.setdiff1d(np.arange(mesh.n_vertices), mesh.boundary_vertices)
    copy_of = np.arange(mesh.n_vertices)
    copy_of[inside] = mesh.n_vertices + np.arange(inside.size)
    lift = np.array([0.31, -0.17, 0.93]) * mesh.mean_edge_length
    vertices = np.concatenate([mesh.vertices, mesh.vertices[inside] + lift])
    faces = np.concatenate([mesh.faces, copy_of[mesh.faces][:, ::-1]])
    original = np.concatenate([np.arange(mesh.n_vertices), inside])
    return ng.Mesh(vertices, faces, name=f"double of {mesh.name}"), original


def cylinder(n_around=16, n_along=6) -> ng.Mesh:
    """An open tube: two boundary loops, no edge between boundary vertices across it."""
    t = 2 * np.pi * np.arange(n_around) / n_around
    points = [
        [np.cos(a), np.sin(a), 0.4 * j + 0.05 * np.sin(3 * a)] for j in range(n_along) for a in t
    ]
    i, j = np.meshgrid(np.arange(n_around), np.arange(n_along - 1), indexing="ij")
    a, b = j * n_around + i, j * n_around + (i + 1) % n_around
    c, d = b + n_around, a + n_around
    faces = np.concatenate([np.stack([a, b, c], -1), np.stack([a, c, d], -1)]).reshape(-1, 3)
    return ng.Mesh(np.array(points), faces, name="cylinder")


# The double of a mesh with a face whose three corners are on the boundary (a rectangle's corner)
# is no simplicial surface (that face and its copy coincide): these meshes have none.
@pytest.mark.parametrize("which", ["cylinder", "sphere with holes", "disc"])
def test_the_double_rule_counts_the_even_extension_on_the_double(which):
    mesh = {
        "cylinder": cylinder,
        "sphere with holes": lambda: sphere_with_holes(3, seed=2),
        "disc": disc,
    }[which]()
    double, original = doubled(mesh)
    assert double.is_closed and double.euler_characteristic == 2 * mesh.euler_characteristic
    f = np.random.default_rng(6).standard_normal(mesh.n_vertices)  # no ties
    on_double = ng.critical_points(double, f[original])
    found = ng.critical_points(mesh, f, boundary="double")
    # each critical point of the double maps to one of `mesh` of the same kind: the interior
    # ones twice (a point and its mirror image), the boundary ones once
    for name in ("minima", "maxima", "saddles"):
        copies = np.bincount(original[getattr(on_double, name)], minlength=mesh.n_vertices)
        expected = np.zeros(mesh.n_vertices, dtype=np.int64)
        expected[getattr(found, name)] = 1
        expected[np.setdiff1d(np.arange(mesh.n_vertices), mesh.boundary_vertices)] *= 2
        np.testing.assert_array_equal(copies, expected, err_msg=name)
    multiplicity = dict(
        zip(found.saddles.tolist(), found.saddle_multiplicities.tolist(), strict=True)
    )
    for vertex, m in zip(on_double.saddles, on_double.saddle_multiplicities, strict=True):
        assert multiplicity[int(original[vertex])] == m


def test_separate_triangles_of_a_triangle_soup():
    """Every vertex is a boundary vertex of its own triangle: chi = number of triangles."""
    with pytest.warns(ng.MeshWarning) as warned:
        mesh = ng.load_mesh(shared_path("models", "defective", "featuretype.STL"))
    assert {"connected components", "repeat the position"} <= {
        key
        for key in ("connected components", "repeat the position")
        for w in warned
        if key in str(w.message)
    }
    f = np.random.default_rng(1).standard_normal(mesh.n_vertices)
    found = ng.critical_points(mesh, f)
    assert implied_chi(found) == mesh.n_faces == mesh.euler_characteristic
    # under "sublevel" each triangle has exactly its lowest corner as a minimum, nothing else
    assert found.n_minima == mesh.n_faces and found.n_maxima == 0 and found.n_saddles == 0
    # on the double (two triangles glued: a sphere) each has a minimum and a maximum
    double = ng.critical_points(mesh, f, boundary="double")
    assert double.n_minima == double.n_maxima == mesh.n_faces and double.n_saddles == 0


def test_boundary_rules_on_a_neumann_like_function_of_a_rectangle():
    """cos(pi y / b) + a small slope: on the double (a pillow) one maximum and one minimum."""
    rect = ng.rectangle(1.0, 2.0, 10, 20)
    x, y = rect.vertices[:, 0], rect.vertices[:, 1]
    f = np.cos(np.pi * y / 2.0) + 1e-3 * x
    double = ng.critical_points(rect, f, boundary="double")
    assert double.maxima.tolist() == [int(np.argmax(f))]
    assert double.minima.tolist() == [int(np.argmin(f))]
    assert double.n_saddles == 0
    # the sublevel sets of f change topology only at the minimum: the maximum is on the
    # boundary, where f decreases into the surface
    sublevel = ng.critical_points(rect, f)
    assert (sublevel.n_minima, sublevel.n_maxima, sublevel.n_saddles) == (1, 0, 0)
    # the double is symmetric in f and -f; the sublevel rule is not
    flipped = ng.critical_points(rect, -f, boundary="double")
    assert (flipped.maxima.tolist(), flipped.minima.tolist()) == (
        double.minima.tolist(),
        double.maxima.tolist(),
    )


# ---------------------------------------------------------------------------------------------
# Random closed meshes and functions


@st.composite
def closed_meshes(draw):
    """A convex hull of random points on a sphere (genus 0) or a jittered torus (genus 1)."""
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    if draw(st.booleans()):
        points = rng.standard_normal((draw(st.integers(8, 300)), 3))
        points /= np.linalg.norm(points, axis=1, keepdims=True)
        vertices, faces, _ = ng.clean_mesh(points, ConvexHull(points).simplices)  # orients
        return ng.Mesh(vertices, faces)
    return torus(draw(st.integers(6, 30)), draw(st.integers(4, 15)), jitter=0.02, seed=rng)


@settings(deadline=None)
@given(
    mesh=closed_meshes(),
    kind=st.sampled_from(["normal", "integers", "constant"]),
    seed=st.integers(0, 2**32 - 1),
)
def test_random_functions_on_random_closed_meshes(mesh, kind, seed):
    rng = np.random.default_rng(seed)
    values = {
        "normal": rng.standard_normal(mesh.n_vertices),
        "integers": rng.integers(-2, 3, mesh.n_vertices),
        "constant": np.zeros(mesh.n_vertices),
    }[kind]
    for boundary in ng.critical.BOUNDARY_RULES:
        found = ng.critical_points(mesh, values, boundary=boundary)
        assert implied_chi(found) == mesh.euler_characteristic
        assert found.n_minima >= 1 and found.n_maxima >= 1
        # each vertex is at most one kind of critical point
        kinds = np.concatenate([found.minima, found.maxima, found.saddles])
        assert np.unique(kinds).size == kinds.size
        assert np.all(found.saddle_multiplicities >= 1)


# ---------------------------------------------------------------------------------------------
# The value, and bad input


def test_the_value_is_frozen_and_read_only():
    sphere = ng.icosphere(2)
    found = ng.critical_points(sphere, sphere.vertices[:, 0] + 0.1 * sphere.vertices[:, 1])
    for name in ("minima", "maxima", "saddles", "saddle_multiplicities"):
        array = getattr(found, name)
        assert array.dtype == np.int64 and not array.flags.writeable
        with pytest.raises(ValueError):
            array[...] = 0
    with pytest.raises(AttributeError):
        found.minima = np.array([1])
    counts = ng.critical_counts(ng.eigensolve(ng.laplacian(sphere, "fem_linear"), 5))
    assert not counts.n_saddles.flags.writeable and not counts.n_critical.flags.writeable
    assert counts.to_dict()["indices"] == [2, 3, 4, 5]


@pytest.fixture(scope="module")
def small():
    sphere = ng.icosphere(1)
    operator = ng.laplacian(sphere, "fem_linear")
    return sphere, operator, ng.eigensolve(operator, 6)


@pytest.mark.parametrize(
    ("which", "second", "match"),
    [
        ("mesh", np.zeros(5), r"shape \(42,\) .*mesh.n_vertices.* got shape \(5,\)"),
        ("mesh", np.zeros((42, 1)), r"got shape \(42, 1\)"),
        ("mesh", np.r_[np.zeros(41), np.nan], r"NaN or infinite at 1 DOFs, e.g. \[41\]"),
        ("mesh", np.r_[np.inf, np.zeros(41)], r"NaN or infinite .* \[0\]"),
        ("mesh", np.full(42, "a"), "real numeric array .* got dtype <U1"),
        ("mesh", None, "values is missing: with a Mesh give the function's values"),
        ("mesh", [1.0] * 41 + [None], "real numeric array .* got dtype object"),
        ("mesh", 3, "the integer 3; an eigenfunction index goes with a Spectrum"),
        ("mesh", np.zeros(42) + 1j, "complex values"),
        ("mesh", sp.csr_matrix(np.ones((1, 42))), "sparse csr_matrix; pass values.toarray()"),
        ("mesh", np.ma.masked_array(np.zeros(42), mask=np.eye(1, 42)), "1 masked entries, at"),
        ("mesh", np.full(42, np.float128(1e4000)), "NaN or infinite at 42"),
        ("operator", np.zeros(41), r"shape \(42,\) .*operator.n_dofs"),
        ("spectrum", 0, r"index=0 is outside 1..6"),
        ("spectrum", 7, r"index=7 is outside 1..6"),
        ("spectrum", True, "must be an integer .* got True"),
        ("spectrum", 2.0, "must be an integer .* got 2.0"),
        ("spectrum", np.zeros(42), "must be an integer .* pass spectrum.operator"),
        ("triangles", np.zeros(42), "source must be a Spectrum .* got ndarray"),
        ("path", np.zeros(42), "source must be a Spectrum .* got PosixPath"),
    ],
)
def test_bad_input_is_one_nodal_error(small, which, second, match):
    sphere, operator, spectrum = small
    source = {
        "mesh": sphere,
        "operator": operator,
        "spectrum": spectrum,
        "triangles": sphere.faces,
        "path": Path("sphere.off"),
    }[which]
    with pytest.raises(NodalError, match=match):
        ng.critical_points(source, second)


def test_the_second_argument_by_keyword_as_in_nodal_domains(small):
    sphere, operator, spectrum = small
    by_position = ng.critical_points(spectrum, 4)
    np.testing.assert_array_equal(
        ng.critical_points(spectrum, index=4).saddles, by_position.saddles
    )
    f = spectrum.eigenvectors[:, 3]
    np.testing.assert_array_equal(ng.critical_points(sphere, values=f).saddles, by_position.saddles)
    np.testing.assert_array_equal(ng.critical_points(operator, values=f).maxima, by_position.maxima)
    with pytest.raises(NodalError, match="index once, .* got both"):
        ng.critical_points(spectrum, 4, index=4)
    with pytest.raises(NodalError, match="index once, .* got neither"):
        ng.critical_points(spectrum)
    with pytest.raises(
        NodalError, match="index is the eigenfunction index of a Spectrum; with a Mesh"
    ):
        ng.critical_points(sphere, f, index=4)
    with pytest.raises(NodalError, match="values is missing: with an Operator"):
        ng.critical_points(operator)


def test_bad_rules_and_indices(small):
    sphere, _, spectrum = small
    with pytest.raises(NodalError, match=r"boundary must be one of \('sublevel', 'double'\)"):
        ng.critical_points(sphere, np.zeros(42), boundary="mirror")
    with pytest.raises(NodalError, match="boundary must be one of .* got None"):
        ng.critical_counts(spectrum, boundary=None)
    with pytest.raises(NodalError, match="spectrum must be a Spectrum .* got Mesh"):
        ng.critical_counts(sphere)
    with pytest.raises(NodalError, match=r"index=9 is outside 1..6"):
        ng.critical_counts(spectrum, [2, 9])
    with pytest.raises(NodalError, match="indices must be a sequence .* got '23'"):
        ng.critical_counts(spectrum, "23")
    assert ng.critical_counts(spectrum, [1, np.int64(3)]).indices.tolist() == [1, 3]
    assert ng.critical_counts(spectrum, []).indices.size == 0


def test_default_indices_skip_exactly_the_constants():
    # Defaulting to 2..k (the 2026-12-21 audit) skipped the first Dirichlet eigenfunction and,
    # on two components, counted the critical points of index 2: a locally constant vector,
    # rounding noise. The default is graph_sequence's, c + 1..k.
    rectangle = ng.rectangle(1.0, 2.0, 6, 10, jitter=0.2)
    dirichlet = ng.eigensolve(ng.laplacian(rectangle, "fem_linear", boundary="dirichlet"), 6)
    assert ng.critical_counts(dirichlet).indices.tolist() == [1, 2, 3, 4, 5, 6]
    sphere = ng.icosphere(1)
    with pytest.warns(ng.MeshWarning, match="2 connected components"):
        two = ng.Mesh(
            np.vstack([sphere.vertices, 0.7 * sphere.vertices + [5.0, 0.0, 0.0]]),
            np.vstack([sphere.faces, sphere.faces + sphere.n_vertices]),
        )
    spectrum = ng.eigensolve(ng.laplacian(two, "fem_linear"), 8)
    counts = ng.critical_counts(spectrum)
    assert (
        counts.indices.tolist()
        == ng.graphs.default_indices(spectrum).tolist()
        == [3, 4, 5, 6, 7, 8]
    )
    np.testing.assert_array_equal(counts.n_maxima - counts.n_saddles + counts.n_minima, 4)
    with pytest.raises(NodalError, match="all of them the constants"):
        ng.critical_counts(ng.eigensolve(ng.laplacian(two, "fem_linear"), 2))
