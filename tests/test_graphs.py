"""Decomposition graphs G_i and their sequence (Reuter et al. 2009, Section 5).

Tolerances: the graph copies the decomposition's numbers, so an equality between two sums of
the same m terms in another order holds to ``m eps`` times the sum of magnitudes (Higham 2002,
Section 4.2); exact areas of PL domains bounded by mesh edges are sums of triangle areas, equal
to the closed form to the same bound.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import networkx as nx
import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

import nodalgraph as ng
from nodalgraph.errors import NodalError, RenderError
from tests.conftest import bumpy_sphere, shared_path

EPS = np.finfo(float).eps


def sum_tolerance(count: int, magnitude: float) -> float:
    """Bound on the difference of two floating-point sums of `count` terms of total magnitude."""
    return 2 * count * EPS * magnitude


@pytest.fixture(scope="module")
def sphere_spectrum():
    return ng.eigensolve(ng.laplacian(ng.icosphere(2), "fem_linear"), k=16)


@pytest.fixture(scope="module")
def bumpy_spectrum():
    return ng.eigensolve(ng.laplacian(bumpy_sphere(), "fem_linear"), k=16)


def two_spheres():
    """A unit sphere and one of radius 2 beside it: two closed components."""
    small, big = ng.icosphere(2), ng.icosphere(2, radius=2.0)
    vertices = np.vstack([small.vertices, big.vertices + [5.0, 0.0, 0.0]])
    faces = np.vstack([small.faces, big.faces + small.n_vertices])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ng.MeshWarning)  # the multiplicity of lambda = 0
        return ng.Mesh(vertices, faces, name="two spheres"), small.area, big.area


def slit_pairs(decomposition) -> set:
    """Pairs of distinct domains on the two sides of a mesh edge where the function is zero."""
    mesh, labels = decomposition.mesh, decomposition.vertex_labels
    zero = (labels[mesh.edges] < 0).all(axis=1)
    opposite = mesh.edge_opposite_vertices[zero]
    sides = np.where(opposite >= 0, labels[np.maximum(opposite, 0)], -1)
    sides = sides[(sides >= 0).all(axis=1) & (sides[:, 0] != sides[:, 1])]
    return {(int(min(d, e)), int(max(d, e))) for d, e in sides}


def check_graph(graph: nx.Graph, decomposition=None) -> None:
    """What every decomposition graph satisfies, against its decomposition when given."""
    n = graph.number_of_nodes()
    assert list(graph.nodes) == list(range(n))
    # Bipartite by sign: two domains of one sign can share only a mesh edge where the function
    # is exactly zero, and that pair is a same-sign contact, not an edge.
    assert all(graph.nodes[d]["sign"] != graph.nodes[e]["sign"] for d, e in graph.edges)
    assert nx.is_bipartite(graph)
    same_sign = graph.graph["same_sign_contacts"]
    assert same_sign == sorted(same_sign) and len({(d, e) for d, e, _ in same_sign}) == len(
        same_sign
    )
    for d, e, length in same_sign:
        assert d < e and length > 0 and not graph.has_edge(d, e)
        assert graph.nodes[d]["sign"] == graph.nodes[e]["sign"]
    if decomposition is None or not (decomposition.values == 0).any():
        assert not same_sign
    else:
        assert {(d, e) for d, e, _ in same_sign} <= slit_pairs(decomposition)
    for d, e in graph.edges:
        assert graph.edges[d, e]["length"] > 0
    for d, e in graph.graph["point_contacts"]:
        assert d < e and not graph.has_edge(d, e)
    area = graph.graph["area"]
    areas = [a for _, a in graph.nodes(data="area")]
    assert abs(sum(areas) + graph.graph["nodal_area"] - area) <= 1e-9 * area
    for _, attributes in graph.nodes(data=True):
        assert attributes["area_fraction"] == attributes["area"] / area
        assert np.sign(attributes["extreme_value"]) == attributes["sign"]
    # Plain Python values: the graph is JSON as it is.
    json.dumps(nx.node_link_data(graph, edges="edges"), allow_nan=False)
    with pytest.raises(nx.NetworkXError):
        graph.add_node(n)
    if decomposition is not None:
        assert n == decomposition.n_domains
        np.testing.assert_array_equal(np.array(areas), decomposition.areas)
        # The decomposition's adjacency, split by sign into the edges and the same-sign contacts.
        signs = decomposition.signs
        pairs = decomposition.adjacency
        opposite = signs[pairs[:, 0]] != signs[pairs[:, 1]]
        np.testing.assert_array_equal(np.array(list(graph.edges)).reshape(-1, 2), pairs[opposite])
        assert [(d, e) for d, e, _ in same_sign] == [tuple(p) for p in pairs[~opposite].tolist()]
        lengths = [graph.edges[d, e]["length"] for d, e in graph.edges]
        assert lengths == decomposition.adjacency_lengths[opposite].tolist()
        assert [x for _, _, x in same_sign] == decomposition.adjacency_lengths[~opposite].tolist()


# ---------------------------------------------------------------------------------------------
# The graph of one decomposition.


def test_graph_attributes_are_the_decomposition_numbers(bumpy_spectrum):
    decomposition = ng.nodal_domains(bumpy_spectrum, 7)
    graph = ng.decomposition_graph(decomposition)
    check_graph(graph, decomposition)
    assert graph.graph["index"] == 7
    assert graph.graph["eigenvalue"] == bumpy_spectrum.eigenvalues[6]
    assert graph.graph["area"] == decomposition.mesh.area
    for d, attributes in graph.nodes(data=True):
        assert attributes["sign"] == decomposition.signs[d]
        assert type(attributes["sign"]) is int and type(attributes["area"]) is float
        assert attributes["centroid"] == tuple(decomposition.centroids[d])
        assert attributes["extreme_position"] == tuple(decomposition.extreme_positions[d])
        assert attributes["extreme_dof"] == decomposition.extreme_dofs[d]
        assert attributes["euler_characteristic"] == decomposition.euler_characteristics[d]
        assert attributes["n_boundary_loops"] == decomposition.n_boundary_loops[d]
    lengths = [graph.edges[d, e]["length"] for d, e in decomposition.adjacency]
    np.testing.assert_array_equal(lengths, decomposition.adjacency_lengths)


def test_edge_lengths_sum_to_the_nodal_length(bumpy_spectrum):
    # A computed eigenfunction vanishes at no vertex: its nodal set is one segment per crossed
    # triangle, each between two domains of opposite sign. Every segment then lies on exactly
    # one edge of G_i, so the edge lengths sum to the nodal length, and on the boundary of
    # exactly two domains, so each node's weighted degree is its nodal boundary length.
    for i in range(2, bumpy_spectrum.k + 1):
        decomposition = ng.nodal_domains(bumpy_spectrum, i)
        assert not (decomposition.values == 0).any()
        graph = ng.decomposition_graph(decomposition)
        nodal = decomposition.nodal_set
        count = nodal.segment_lengths.size
        total = graph.size(weight="length")
        assert abs(total - graph.graph["nodal_length"]) <= sum_tolerance(count, nodal.length)
        for d, degree in graph.degree(weight="length"):
            expected = graph.nodes[d]["nodal_boundary_length"]
            assert abs(degree - expected) <= sum_tolerance(count, expected)


def test_second_eigenfunction_of_closed_models_is_two_domains_and_one_edge():
    # Courant: G_2 has at most 2 nodes; orthogonality to the constants forces both signs, and
    # on a closed connected surface the two domains share the nodal line between them.
    for name in ("double-torus.obj", "spot.ply"):
        mesh = ng.load_mesh(shared_path("models", "closed", name))
        assert mesh.is_closed and mesh.n_components == 1
        spectrum = ng.eigensolve(ng.laplacian(mesh, "fem_linear"), k=8)
        sequence = ng.graph_sequence(spectrum)
        assert sequence.indices.tolist() == list(range(2, 9))
        second = sequence.graph(2)
        assert list(second.nodes) == [0, 1] and list(second.edges) == [(0, 1)]
        assert sorted(s for _, s in second.nodes(data="sign")) == [-1, 1]
        for graph in sequence:
            check_graph(graph)
            assert graph.graph["nodal_area"] == 0
            assert graph.number_of_nodes() <= graph.graph["index"] + 7  # Courant with r <= 8
            assert nx.is_connected(graph)  # a closed connected surface: no domain floats apart


SMALL_MESHES = {"sphere": ng.icosphere(1), "square": ng.rectangle(1.0, 1.0, 4, 4)}


@given(
    name=st.sampled_from(sorted(SMALL_MESHES)),
    levels=st.lists(st.integers(-2, 2), min_size=42, max_size=42),
)
def test_graphs_of_functions_with_exact_zeros(name, levels):
    # Values in {-2, ..., 2}: zero vertices, zero edges, zero triangles, crossings at vertices
    # (point contacts) and slits all occur. The graph stays bipartite, its areas sum to the
    # surface less the zero triangles, and each nodal segment joins at most one pair of domains
    # and bounds at most two: the edge lengths sum to at most the nodal length, and a node's
    # weighted degree is at most its nodal boundary length.
    mesh = SMALL_MESHES[name]
    values = np.array(levels[: mesh.n_vertices], dtype=float)
    assume(values.any())
    decomposition = ng.nodal_domains(mesh, values=values)
    graph = ng.decomposition_graph(decomposition)
    check_graph(graph, decomposition)
    nodal = decomposition.nodal_set
    slack = sum_tolerance(nodal.segment_lengths.size, nodal.length)
    assert graph.size(weight="length") <= graph.graph["nodal_length"] + slack
    for d, degree in graph.degree(weight="length"):
        assert degree <= graph.nodes[d]["nodal_boundary_length"] + slack
    contacts = graph.graph["point_contacts"]
    assert contacts == sorted(contacts) and len(set(contacts)) == len(contacts)


def check_topology(graph: nx.Graph, mesh: ng.Mesh) -> None:
    """The topology of a generic nodal set on a closed connected surface of genus g.

    Without zero vertices the nodal set is a disjoint union of L closed curves; cutting along
    them, chi(M) = sum of chi(D) (a curve has chi 0), each curve bounds two domains (sum of
    b_D = 2 L), and with chi(D) = 2 - 2 g_D - b_D: L - V + 1 = g - sum g_D. One graph edge
    joins the two sides of one or more curves, so the cycle rank E - V + 1 is at most g: on a
    sphere every G_i is a tree. The surface is connected, so is G_i.
    """
    chi = [c for _, c in graph.nodes(data="euler_characteristic")]
    assert sum(chi) == mesh.euler_characteristic
    loops = sum(b for _, b in graph.nodes(data="n_boundary_loops"))
    assert loops % 2 == 0 and loops // 2 >= graph.number_of_edges()
    assert nx.is_connected(graph)
    assert graph.number_of_edges() - graph.number_of_nodes() + 1 <= mesh.genus
    assert not graph.graph["point_contacts"]


def test_a_function_of_ones_own_has_no_index(bumpy_spectrum):
    mesh = bumpy_spectrum.operator.mesh
    graph = ng.decomposition_graph(ng.nodal_domains(mesh, values=mesh.vertices[:, 2] - 0.1))
    assert graph.graph["index"] is None and graph.graph["eigenvalue"] is None
    check_graph(graph)
    assert graph.number_of_nodes() == 2 and graph.number_of_edges() == 1


def grid_mode(m: int, n: int, a: float, b: float):
    """cos(m pi x / a) cos(n pi y / b), a Neumann eigenfunction of [0, a] x [0, b], on a grid
    whose lines hold its nodal lines, where it is set to exactly 0 (the cosine of an odd multiple
    of pi / 2 is ~1e-17 in floating point, which would move the crossings into triangles)."""
    columns, rows = 4 * max(m, 1), 4 * max(n, 1)
    mesh = ng.rectangle(a, b, columns, rows)
    x, y = mesh.vertices[:, 0], mesh.vertices[:, 1]
    values = np.cos(m * np.pi * x / a) * np.cos(n * np.pi * y / b)
    # The zeros x = a (2j + 1) / 2m lie on the grid columns 4j + 2 (likewise in y).
    column = np.rint(x / a * columns).astype(int)
    row = np.rint(y / b * rows).astype(int)
    values[((column % 4 == 2) & (m > 0)) | ((row % 4 == 2) & (n > 0))] = 0.0
    return mesh, values


@pytest.mark.parametrize(("m", "n"), [(1, 0), (0, 2), (2, 3), (3, 1)])
def test_graph_of_a_product_mode_of_the_rectangle_is_a_grid(m, n):
    a, b = 1.0, 1.7
    mesh, values = grid_mode(m, n, a, b)
    decomposition = ng.nodal_domains(mesh, values=values)
    graph = ng.decomposition_graph(decomposition)
    check_graph(graph, decomposition)
    assert graph.graph["nodal_area"] == 0

    # The cells of the nodal grid: widths a/2m at the two ends, a/m between (likewise in y).
    def cells(count, side):
        if count == 0:
            return np.array([0.0, side])
        inner = side * (2 * np.arange(count) + 1) / (2 * count)
        return np.concatenate([[0.0], inner, [side]])

    xs, ys = cells(m, a), cells(n, b)
    place = {}
    for d, (cx, cy, _) in graph.nodes(data="centroid"):
        i, j = int(np.searchsorted(xs, cx)) - 1, int(np.searchsorted(ys, cy)) - 1
        place[d] = (i, j)
        width, height = xs[i + 1] - xs[i], ys[j + 1] - ys[j]
        node = graph.nodes[d]
        tolerance = sum_tolerance(mesh.n_faces, a * b)
        assert abs(node["area"] - width * height) <= tolerance
        assert node["sign"] == (-1) ** (i + j)  # cos cos is +1 at the origin
        assert node["euler_characteristic"] == 1 and node["n_boundary_loops"] == 1
        assert abs(node["boundary_length"] - 2 * (width + height)) <= tolerance
        outer = width * ((j == 0) + (j == n)) + height * ((i == 0) + (i == m))
        assert abs(node["nodal_boundary_length"] - (2 * (width + height) - outer)) <= tolerance
    assert sorted(place.values()) == sorted(nx.grid_2d_graph(m + 1, n + 1).nodes)
    grid = nx.relabel_nodes(nx.Graph(graph), place)
    assert nx.utils.edges_equal(grid.edges, nx.grid_2d_graph(m + 1, n + 1).edges)
    for (i, j), (k, q) in grid.edges:
        shared = ys[j + 1] - ys[j] if j == q else xs[i + 1] - xs[i]
        assert abs(grid.edges[(i, j), (k, q)]["length"] - shared) <= sum_tolerance(
            mesh.n_edges, a + b
        )
    # Each crossing of nodal lines is a vertex where the diagonal domains touch at a point.
    contacts = {tuple(sorted((place[d], place[e]))) for d, e in graph.graph["point_contacts"]}
    diagonals = {
        pair
        for i in range(m)
        for j in range(n)
        for pair in (((i, j), (i + 1, j + 1)), ((i, j + 1), (i + 1, j)))
    }
    assert contacts == diagonals
    assert abs(graph.size(weight="length") - (m * b + n * a)) <= sum_tolerance(mesh.n_edges, a + b)


def test_sign_flip_swaps_the_signs_and_nothing_else(bumpy_spectrum):
    mesh = bumpy_spectrum.operator.mesh
    values = np.asarray(bumpy_spectrum.eigenvectors[:, 8])
    graph = ng.decomposition_graph(ng.nodal_domains(mesh, values=values))
    flipped = ng.decomposition_graph(ng.nodal_domains(mesh, values=-values))
    assert list(graph.edges(data=True)) == list(flipped.edges(data=True))
    for (d, a), (e, b) in zip(graph.nodes(data=True), flipped.nodes(data=True), strict=True):
        assert d == e and a["sign"] == -b["sign"] and a["extreme_value"] == -b["extreme_value"]
        others = set(a) - {"sign", "extreme_value"}
        assert {k: a[k] for k in others} == {k: b[k] for k in others}


def reindexed(mesh: ng.Mesh, seed: int):
    """The mesh with its vertices and faces shuffled, and the old index of each new vertex."""
    rng = np.random.default_rng(seed)
    order = rng.permutation(mesh.n_vertices)
    new_of_old = np.argsort(order)
    faces = new_of_old[mesh.faces][rng.permutation(mesh.n_faces)]
    return ng.Mesh(mesh.vertices[order], faces), order


def attributes_match(tolerance):
    def match(a, b):
        return a.keys() == b.keys() and all(
            np.allclose(a[k], b[k], rtol=tolerance, atol=tolerance) for k in a if k != "extreme_dof"
        )

    return match


def test_graph_is_invariant_under_vertex_reindexing(bumpy_spectrum):
    mesh = bumpy_spectrum.operator.mesh
    shuffled, order = reindexed(mesh, 3)
    # Same sums in another order (a few hundred terms of magnitude ~1, the unit sphere's scale):
    # rounding far below 1e-12.
    match = attributes_match(1e-12)
    for column in range(1, bumpy_spectrum.k):
        values = np.asarray(bumpy_spectrum.eigenvectors[:, column])
        graph = ng.decomposition_graph(ng.nodal_domains(mesh, values=values))
        other = ng.decomposition_graph(ng.nodal_domains(shuffled, values=values[order]))
        assert nx.is_isomorphic(graph, other, node_match=match, edge_match=match)
        # The extreme DOF of each domain is the same vertex under its new number.
        old = sorted(dof for _, dof in graph.nodes(data="extreme_dof"))
        assert sorted(int(order[dof]) for _, dof in other.nodes(data="extreme_dof")) == old


def test_graph_sequence_is_invariant_under_vertex_reindexing(bumpy_spectrum):
    # The permuted eigenvectors are the eigenvectors of the permuted operator: the same
    # spectrum, with nothing re-solved, isolates what the graph stage does.
    mesh = bumpy_spectrum.operator.mesh
    shuffled, order = reindexed(mesh, 5)
    permuted = ng.Spectrum(
        operator=ng.laplacian(shuffled, "fem_linear"),
        eigenvalues=bumpy_spectrum.eigenvalues,
        eigenvectors=np.asarray(bumpy_spectrum.eigenvectors)[order],
        residuals=bumpy_spectrum.residuals,
        method="permuted",
    )
    first, second = ng.graph_sequence(bumpy_spectrum), ng.graph_sequence(permuted)
    np.testing.assert_array_equal(first.indices, second.indices)
    match = attributes_match(1e-12)
    for a, b in zip(first, second, strict=True):
        assert nx.is_isomorphic(a, b, node_match=match, edge_match=match)


# ---------------------------------------------------------------------------------------------
# The sequence.


def test_sequence_of_a_closed_connected_sphere(sphere_spectrum):
    sequence = ng.graph_sequence(sphere_spectrum)
    assert len(sequence) == 15 and sequence.indices.tolist() == list(range(2, 17))
    np.testing.assert_array_equal(sequence.eigenvalues, sphere_spectrum.eigenvalues[1:])
    assert sequence.operator_kind == "fem_linear"
    assert sequence.area == sphere_spectrum.operator.mesh.area
    assert list(sequence) == list(sequence.graphs)
    for i, graph in zip(sequence.indices, sequence, strict=True):
        decomposition = ng.nodal_domains(sphere_spectrum, int(i))
        check_graph(graph, decomposition)
        # Exact zeros are allowed: an eigenfunction odd under a symmetry plane of the icosphere
        # vanishes on its vertices (nodal.EIGENVECTOR_ZERO), and the graph is still a tree.
        check_topology(graph, sphere_spectrum.operator.mesh)  # a tree
        assert nx.is_tree(graph)
        assert sequence.graph(int(i)) is graph
    assert sequence.n_domains.tolist() == [g.number_of_nodes() for g in sequence]
    assert sequence.n_edges.tolist() == [g.number_of_edges() for g in sequence]
    np.testing.assert_array_equal(sequence.n_positive + sequence.n_negative, sequence.n_domains)
    for array in (sequence.indices, sequence.eigenvalues, sequence.n_domains, sequence.n_edges):
        assert not array.flags.writeable
    with pytest.raises(AttributeError):
        sequence.area = 1.0


def test_chosen_indices_are_kept_in_order(sphere_spectrum):
    sequence = ng.graph_sequence(sphere_spectrum, indices=np.array([9, 1, 4]))
    assert sequence.indices.tolist() == [9, 1, 4]
    assert [g.graph["index"] for g in sequence] == [9, 1, 4]
    assert sequence.n_domains[1] == 1  # the constant: one domain over the whole sphere
    assert sequence.graph(1).nodes[0]["n_boundary_loops"] == 0


def test_sequence_is_deterministic(bumpy_spectrum):
    first = ng.graph_sequence(bumpy_spectrum).to_json()
    again = ng.graph_sequence(ng.eigensolve(ng.laplacian(bumpy_sphere(), "fem_linear"), k=16))
    assert again.to_json() == first


@pytest.mark.slow  # a fresh interpreter imports the package and solves again: about 5 s
def test_sequence_is_the_same_in_another_process(tmp_path, bumpy_spectrum):
    import subprocess
    import sys

    script = (
        "import nodalgraph as ng\n"
        "from tests.conftest import bumpy_sphere\n"
        "spectrum = ng.eigensolve(ng.laplacian(bumpy_sphere(), 'fem_linear'), k=16)\n"
        f"ng.graph_sequence(spectrum).write_json({str(tmp_path / 'other.json')!r})\n"
    )
    root = str(Path(__file__).resolve().parents[1])
    subprocess.run([sys.executable, "-c", script], check=True, cwd=root)
    other = (tmp_path / "other.json").read_text()
    assert other == ng.graph_sequence(bumpy_spectrum).to_json()


@pytest.mark.parametrize("kind", list(ng.operator_kinds()))
def test_every_operator_kind_on_a_small_sphere(kind):
    mesh = ng.icosphere(1 if kind.startswith("fem_cubic") else 2)
    spectrum = ng.eigensolve(ng.laplacian(mesh, kind), k=10)
    sequence = ng.graph_sequence(spectrum)
    assert sequence.operator_kind == kind
    # levy's lowest eigenvalue is negative, not 0: its near-constant mode still comes first.
    assert sequence.indices.tolist() == list(range(2, 11))
    second = sequence.graph(2)
    assert second.number_of_nodes() == 2 and second.number_of_edges() == 1
    for i, graph in zip(sequence.indices, sequence, strict=True):
        check_graph(graph, ng.nodal_domains(spectrum, int(i)))


@pytest.mark.parametrize("kind", ["fem_linear", "fem_cubic"])
def test_strip_modes_of_the_neumann_rectangle_are_paths(kind):
    # On [0, 1] x [0, 1.7] the Neumann eigenvalues pi^2 (m^2 + n^2 / 1.7^2) are simple; in
    # ascending order indices 2, 3, 5 and 7 are the strips (0, 1), (1, 0), (0, 2) and (0, 3) of
    # cos(m pi x) cos(n pi y / 1.7), without crossings of nodal lines: G_i is a path of n + 1
    # (or m + 1) domains of alternating sign, in order along the strip's axis.
    a, b = 1.0, 1.7
    mesh = ng.rectangle(a, b, 6, 10)
    spectrum = ng.eigensolve(ng.laplacian(mesh, kind), k=8)
    sequence = ng.graph_sequence(spectrum)
    assert sequence.indices.tolist() == list(range(2, 9))  # Neumann: only the constant skipped
    operator = spectrum.operator
    cells = {0: 6, 1: 10}
    for index, axis, count, side in ((2, 1, 1, b), (3, 0, 1, a), (5, 1, 2, b), (7, 1, 3, b)):
        graph = sequence.graph(index)
        check_graph(graph)
        assert graph.number_of_nodes() == count + 1
        along = sorted(graph.nodes, key=lambda d: graph.nodes[d]["centroid"][axis])
        assert nx.utils.edges_equal(graph.edges, nx.path_graph(along).edges)
        # The nodal lines lie near side (2j + 1) / 2n, moved by the discrete eigenfunction's
        # error and by its PL interpolation. With f = c cos(k t), k = n pi / side, e the largest
        # error at the DOFs and h the DOF spacing along the axis, a crossing moves by at most
        # delta = (e + c k^3 h^3 / 8) / (c k (1 - k^2 h^2 / 2)): |f'| >= c k cos(k h) on a DOF
        # edge at the line, and the interpolation error h^2 |f''| / 8 there has
        # |f''| <= c k^3 h. A domain between two lines changes its width by at most 2 delta.
        k = count * np.pi / side
        exact = np.cos(k * operator.dof_positions[:, axis])
        computed = np.asarray(spectrum.eigenvectors[:, index - 1])
        c = computed @ exact / (exact @ exact)
        error = np.abs(computed - c * exact).max()
        h = side / (cells[axis] * operator.order)
        delta = (error + abs(c) * k**3 * h**3 / 8) / (abs(c) * k * (1 - k**2 * h**2 / 2))
        widths = np.array([graph.nodes[d]["area"] for d in along]) / (a * b / side)
        expected = np.full(count + 1, side / count)
        expected[[0, -1]] /= 2
        assert np.abs(widths - expected).max() <= 2 * delta + sum_tolerance(mesh.n_faces, side)


def test_dirichlet_rectangle_keeps_the_first_eigenfunction():
    mesh = ng.rectangle(1.0, 1.7, 6, 10)
    spectrum = ng.eigensolve(ng.laplacian(mesh, "fem_linear", boundary="dirichlet"), k=5)
    sequence = ng.graph_sequence(spectrum)
    # Under Dirichlet conditions no constant is admissible: every eigenfunction is a mode, and
    # the first one is positive inside (one domain, bounded by the whole boundary).
    assert sequence.indices.tolist() == [1, 2, 3, 4, 5]
    first = sequence.graph(1)
    assert first.number_of_nodes() == 1 and first.nodes[0]["sign"] == 1
    assert sequence.n_domains[1] == 2  # sin(pi x) sin(2 pi y / 1.7)
    for graph in sequence:
        check_graph(graph)


def test_zero_grid_diagonal_of_a_double_eigenvalue_is_a_same_sign_contact_not_an_edge(tmp_path):
    # The Dirichlet 6 x 6 unit square: lambda_7 = lambda_8 is double (the modes (1, 3) and
    # (3, 1)), and the computed basis vanishes at interior vertices, two of them joined by a grid
    # diagonal with the same sign on both sides. Such a pair is not adjacent (f does not change
    # sign there): the graphs stay bipartite and the pair is kept with its length, the diagonal.
    mesh = ng.rectangle(1.0, 1.0, 6, 6)
    spectrum = ng.eigensolve(ng.laplacian(mesh, "fem_linear", boundary="dirichlet"), k=8)
    sequence = ng.graph_sequence(spectrum, indices=[7, 8])
    assert spectrum.eigenvalues[7] - spectrum.eigenvalues[6] <= 1e-9 * spectrum.eigenvalues[7]
    contacts = 0
    for i, graph in zip(sequence.indices, sequence.graphs, strict=True):
        check_graph(graph, ng.nodal_domains(spectrum, int(i)))
        for _, _, length in graph.graph["same_sign_contacts"]:
            assert length == pytest.approx(np.sqrt(2) / 6, rel=1e-12)
            contacts += 1
    assert contacts > 0
    back = ng.GraphSequence.from_json(sequence.to_json())
    for a, b in zip(sequence, back, strict=True):
        assert a.graph == b.graph and nx.utils.graphs_equal(a, b)
    # Version 1 of the JSON form kept those pairs as edges: read back, they are contacts again.
    document = json.loads(sequence.to_json())
    document["version"] = 1
    for data in document["graphs"]:
        for d, e, length in data["graph"].pop("same_sign_contacts"):
            data["edges"].append({"source": d, "target": e, "length": length})
    old = ng.GraphSequence.from_json(json.dumps(document))
    for a, b in zip(sequence, old, strict=True):
        assert a.graph == b.graph and nx.utils.graphs_equal(a, b)


@pytest.fixture(scope="module")
def square_contacts_document() -> dict:
    """The JSON document of G_7 of the Dirichlet 6 x 6 square: two same-sign contacts,
    (0, 5) and (1, 3), and the point contacts (0, 3) and (1, 5)."""
    mesh = ng.rectangle(1.0, 1.0, 6, 6)
    spectrum = ng.eigensolve(ng.laplacian(mesh, "fem_linear", boundary="dirichlet"), k=8)
    document = json.loads(ng.graph_sequence(spectrum, indices=[7]).to_json())
    assert [c[:2] for c in document["graphs"][0]["graph"]["same_sign_contacts"]] == [[0, 5], [1, 3]]
    assert document["graphs"][0]["graph"]["point_contacts"] == [[0, 3], [1, 5]]
    return document


def _as_version_1(document: dict) -> None:
    document["version"] = 1
    for data in document["graphs"]:
        for d, e, length in data["graph"].pop("same_sign_contacts"):
            data["edges"].append({"source": e, "target": d, "length": length})


def _graph_of(document: dict) -> dict:
    return document["graphs"][0]["graph"]


@pytest.mark.parametrize(
    ("change", "match"),
    [
        # A pair is a point contact or shares a zero line, not both.
        (
            lambda d: _graph_of(d).update(point_contacts=[[0, 3], [0, 5], [1, 5]]),
            r"point_contacts holds \[0, 5\], which is also a same-sign contact",
        ),
        (
            lambda d: (_as_version_1(d), _graph_of(d).update(point_contacts=[[0, 3], [0, 5]])),
            r"point_contacts holds \[0, 5\], which is also a same-sign contact",
        ),
        # Version 1 had no same_sign_contacts: such a list was silently ignored.
        (
            lambda d: (d.update(version=1), _graph_of(d).update(same_sign_contacts="garbage")),
            r"unknown attributes \['same_sign_contacts'\] \(version 1 has none",
        ),
        # Each nodal segment joins one pair at most: the lengths sum to nodal_length at most.
        (
            lambda d: _graph_of(d)["same_sign_contacts"][0].__setitem__(2, 1e308),
            "the lengths of the edges and same_sign_contacts sum to 1e[+]308, more than "
            "nodal_length",
        ),
        (
            lambda d: d["graphs"][0]["edges"][0].update(length=_graph_of(d)["nodal_length"]),
            "sum to .*, more than nodal_length",
        ),
    ],
)
def test_json_same_sign_contacts_that_no_decomposition_gives_are_refused(
    square_contacts_document, change, match
):
    document = json.loads(json.dumps(square_contacts_document))
    change(document)
    with pytest.raises(ng.NodalError, match=match):
        ng.GraphSequence.from_json(json.dumps(document))


def test_json_version_1_with_reversed_same_sign_edges_reads_as_version_2(square_contacts_document):
    document = json.loads(json.dumps(square_contacts_document))
    _as_version_1(document)
    old = ng.GraphSequence.from_json(json.dumps(document))
    assert (
        old.to_json() == ng.GraphSequence.from_json(json.dumps(square_contacts_document)).to_json()
    )


def test_two_components_skip_both_constants_and_keep_each_mode_on_its_own():
    mesh, small_area, big_area = two_spheres()
    spectrum = ng.eigensolve(ng.laplacian(mesh, "fem_linear"), k=12)
    sequence = ng.graph_sequence(spectrum)
    # lambda = 0 twice (the constants of each sphere), then the big sphere's three l = 1 modes
    # (lambda ~ 2 / 2^2) and five l = 2 modes (6 / 4), then the small sphere's l = 1 (2 / 1).
    assert sequence.indices.tolist() == list(range(3, 13))
    assert sequence.n_domains[:3].tolist() == [2, 2, 2]
    for graph in sequence:
        check_graph(graph)
        # Each eigenvalue belongs to one sphere: the other one holds no domain (rounding there
        # would make spurious ones) and counts as nodal area.
        covered = graph.graph["area"] - graph.graph["nodal_area"]
        expected = big_area if graph.graph["eigenvalue"] < 1.8 else small_area
        assert abs(covered - expected) <= 1e-9 * graph.graph["area"]
        centres = np.array([c for _, c in graph.nodes(data="centroid")])
        assert (np.abs(centres[:, 0] - (5.0 if expected == big_area else 0.0)) < 2.0).all()


def test_components_of_a_shared_eigenvalue_keep_their_domains():
    # Two equal spheres: each eigenvalue is shared, its eigenspace mixes both components, and a
    # mode that lives on both keeps its domains on both.
    sphere = ng.icosphere(2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ng.MeshWarning)
        mesh = ng.Mesh(
            np.vstack([sphere.vertices, sphere.vertices + [3.0, 0.0, 0.0]]),
            np.vstack([sphere.faces, sphere.faces + sphere.n_vertices]),
        )
    spectrum = ng.eigensolve(ng.laplacian(mesh, "graph"), k=8)
    sequence = ng.graph_sequence(spectrum)
    assert sequence.indices[0] == 3
    for graph in sequence:
        check_graph(graph)


def test_default_indices_skip_one_constant_per_component_without_dirichlet_condition():
    # A closed sphere beside an open rectangle under Dirichlet conditions: the constants of the
    # sphere (lambda = 0) are admissible, the rectangle has none; every other mode counts.
    sphere, square = ng.icosphere(2), ng.rectangle(2.0, 2.0, 8, 8)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ng.MeshWarning)
        mesh = ng.Mesh(
            np.vstack([sphere.vertices, square.vertices + [3.0, 0.0, 0.0]]),
            np.vstack([sphere.faces, square.faces + sphere.n_vertices]),
        )
    spectrum = ng.eigensolve(ng.laplacian(mesh, "fem_linear", boundary="dirichlet"), k=6)
    assert abs(spectrum.eigenvalues[0]) < 1e-9 < spectrum.eigenvalues[1]
    indices = ng.graphs.default_indices(spectrum)
    assert indices.tolist() == [2, 3, 4, 5, 6] and not indices.flags.writeable
    sequence = ng.graph_sequence(spectrum)
    np.testing.assert_array_equal(sequence.indices, indices)
    domains = ng.graphs.eigenfunction_domains(spectrum)
    assert list(domains) == indices.tolist()
    for graph, decomposition in zip(sequence, domains.values(), strict=True):
        check_graph(graph, decomposition)
    # The first Dirichlet mode of the square (pi^2 / 2 ~ 4.9) lies between the sphere's l = 1
    # modes (~2) and its l = 2 ones (~6), and lives on the square alone: one positive domain,
    # centred on the square by its symmetry.
    square_mode = sequence.graph(5)
    assert 4 < square_mode.graph["eigenvalue"] < 5.5
    assert square_mode.number_of_nodes() == 1 and square_mode.nodes[0]["sign"] == 1
    np.testing.assert_allclose(square_mode.nodes[0]["centroid"], [4.0, 1.0, 0.0], atol=1e-9)


def test_default_needs_more_than_the_constants():
    mesh, _, _ = two_spheres()
    spectrum = ng.eigensolve(ng.laplacian(mesh, "fem_linear"), k=2)
    with pytest.raises(
        NodalError, match=r"k=2 eigenpairs, all of them the constants of the mesh's 2 components"
    ):
        ng.graph_sequence(spectrum)
    assert ng.graph_sequence(spectrum, indices=[2]).n_domains.tolist() == [2]


# ---------------------------------------------------------------------------------------------
# JSON.


def test_json_round_trip_is_exact(tmp_path, bumpy_spectrum):
    sequence = ng.graph_sequence(bumpy_spectrum)
    text = sequence.to_json()
    back = ng.GraphSequence.from_json(text)
    assert back.to_json() == text
    np.testing.assert_array_equal(back.indices, sequence.indices)
    assert back.eigenvalues.tobytes() == sequence.eigenvalues.tobytes()
    assert back.area == sequence.area and back.operator_kind == sequence.operator_kind
    for a, b in zip(sequence, back, strict=True):
        assert nx.utils.graphs_equal(a, b)  # attributes included, bit for bit
        assert list(a.edges) == list(b.edges)
        assert a.graph == b.graph
        assert all(type(c) is tuple for _, c in b.nodes(data="centroid"))
        with pytest.raises(nx.NetworkXError):
            b.add_edge(0, 1)
    path = sequence.write_json(tmp_path / "out" / "graphs.json")
    assert path == tmp_path / "out" / "graphs.json"
    assert ng.GraphSequence.read_json(path).to_json() == text
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["graphs.json"]
    document = json.loads(path.read_text())
    assert document["format"] == "nodalgraph.GraphSequence" and document["version"] == 2
    assert json.loads(sequence.to_json(indent=2)) == document


def document_of(sequence) -> dict:
    return json.loads(sequence.to_json())


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (lambda d: d.pop("graphs"), "graphs is missing"),
        (lambda d: d.update(format="other"), "format must be 'nodalgraph.GraphSequence'"),
        (lambda d: d.update(version=3), "version 3 is not supported"),
        (lambda d: d.update(area="big"), 'area must be a finite number, got "big"'),
        (lambda d: d["indices"].append(99), "one entry per eigenfunction, got 3, 2 and 2"),
        (lambda d: d["indices"].__setitem__(0, 2.5), r"indices\[0\] must be an integer"),
        (lambda d: d["graphs"][1]["graph"].update(index=7), r"graphs\[1\].graph.index is 7"),
        (lambda d: d["graphs"][0]["nodes"][1].pop("area"), r"graphs\[0\].nodes\[1\].area is"),
        (
            lambda d: d["graphs"][0]["nodes"][0].update(centroid=[1, 2]),
            r"graphs\[0\].nodes\[0\].centroid must be an array of 3 numbers",
        ),
        (lambda d: d["graphs"][0]["nodes"][0].update(sign=0), "sign must be 1 or -1, got 0"),
        (
            lambda d: d["graphs"][0]["edges"][0].update(target=9),
            r"graphs\[0\].edges\[0\].target must be a node id in 0..1, got 9",
        ),
        (lambda d: d["graphs"][0].update(directed=True), "undirected simple graph"),
        (lambda d: d["graphs"][0]["nodes"].reverse(), r"nodes\[0\].id must be 0"),
        (lambda d: d["graphs"][0]["nodes"][0].update(colour=1), "unknown attributes"),
        (lambda d: d.update(graphs={}), "graphs must be a JSON array"),
    ],
)
def test_malformed_json_names_the_field(sphere_spectrum, change, match):
    document = document_of(ng.graph_sequence(sphere_spectrum, indices=[2, 3]))
    change(document)
    with pytest.raises(NodalError, match=match):
        ng.GraphSequence.from_json(json.dumps(document))


def _scale_area(d, node, factor):
    """Change a node's area and its area_fraction together (so only the partition is off)."""
    data = d["graphs"][0]["nodes"][node]
    data["area"] *= factor
    data["area_fraction"] = data["area"] / d["area"]


# Hand edits that keep the document well-formed JSON of the right types but describe no
# decomposition (benchmarks/audit_inputs.py, 2026-12-21 audit2 run): each was read silently.
@pytest.mark.parametrize(
    ("change", "match"),
    [
        (lambda d: d["graphs"][0]["nodes"][0].update(area=-1.0), r"nodes\[0\].area must be > 0"),
        (lambda d: d["graphs"][0]["nodes"][0].update(area=0.0), r"nodes\[0\].area must be > 0"),
        (lambda d: _scale_area(d, 0, 1e3), r"graphs\[0\]: the node areas and nodal_area sum"),
        (lambda d: _scale_area(d, 1, 1 - 1e-6), "partition the surface"),
        (
            lambda d: d["graphs"][0]["nodes"][0].update(area_fraction=7.0),
            r"nodes\[0\].area_fraction is 7.0, but area / the surface area",
        ),
        (
            lambda d: d["graphs"][0]["nodes"][0].update(boundary_length=-1.0),
            "boundary_length must be >= 0",
        ),
        (
            lambda d: d["graphs"][0]["nodes"][0].update(n_boundary_loops=-1),
            "must be an integer >= 0",
        ),
        (lambda d: d["graphs"][0]["nodes"][0].update(extreme_dof=2**80), "extreme_dof must be an"),
        (
            lambda d: d["graphs"][0]["nodes"][0].update(
                extreme_value=-d["graphs"][0]["nodes"][0]["extreme_value"]
            ),
            "does not have the domain's sign",
        ),
        (
            lambda d: d["graphs"][0]["edges"][0].update(length=-2.0),
            r"edges\[0\].length must be > 0",
        ),
        (lambda d: d["graphs"][0]["graph"].update(nodal_length=-1.0), "nodal_length must be >= 0"),
        (
            lambda d: d["graphs"][0]["graph"].update(area=99.0),
            "graph.area is 99.0, but the document",
        ),
        (lambda d: d["graphs"][0]["graph"].update(point_contacts=[[0, 0]]), "with d < e"),
        (lambda d: d["graphs"][0]["graph"].update(point_contacts=[[0, 1]]), "also an edge"),
        (
            lambda d: d["graphs"][0]["graph"].update(same_sign_contacts=[[0, 1, 1.0]]),
            "which is an edge or joins domains of opposite signs",
        ),
        (
            lambda d: d["graphs"][0]["graph"].update(same_sign_contacts=[[1, 0, 1.0]]),
            "with d < e",
        ),
        (
            lambda d: d["graphs"][0]["graph"].update(same_sign_contacts=[[0, 1]]),
            r"same_sign_contacts\[0\] must be a triple",
        ),
        (
            lambda d: d["graphs"][0]["nodes"][1].update(
                sign=d["graphs"][0]["nodes"][0]["sign"],
                extreme_value=d["graphs"][0]["nodes"][0]["extreme_value"],
            ),
            "domains of the same sign",
        ),
        (lambda d: d.update(operator_kind="nope"), 'operator_kind must be one of .*got "nope"'),
        (lambda d: d.update(version=True), "version true is not supported"),
        (lambda d: d.update(area=10**400), "area must be a finite number"),
        (
            lambda d: (d["indices"].__setitem__(0, -3), d["graphs"][0]["graph"].update(index=-3)),
            r"indices\[0\] must be an integer >= 1, got -3",
        ),
        (
            lambda d: (
                d["indices"].__setitem__(0, 2**70),
                d["graphs"][0]["graph"].update(index=2**70),
            ),
            r"indices\[0\] must be an integer >= 1",
        ),
    ],
)
def test_json_that_describes_no_decomposition_is_refused(sphere_spectrum, change, match):
    document = document_of(ng.graph_sequence(sphere_spectrum, indices=[2, 3]))
    change(document)
    with pytest.raises(NodalError, match=match):
        ng.GraphSequence.from_json(json.dumps(document))


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("[" * 100_000 + "]" * 100_000, "nests too deeply"),
        ('{"a":' * 100_000 + "1" + "}" * 100_000, "nests too deeply"),
        ('{"format": "nodalgraph.GraphSequence", "version": ' + "1" * 5000 + "}", "digits"),
    ],
)
def test_hostile_json_text_is_refused(text, match):
    with pytest.raises(NodalError, match=match):
        ng.GraphSequence.from_json(text)


def test_sequence_fields_out_of_range_are_refused(sphere_spectrum):
    graph = ng.graph_sequence(sphere_spectrum, indices=[2]).graphs[0]
    fields = dict(eigenvalues=[1.0], graphs=[graph], area=4.0, operator_kind="fem_linear")
    for indices in ([0], [-1], np.array([2**63], dtype=np.uint64)):
        with pytest.raises(NodalError, match="indices must be 1-based"):
            ng.GraphSequence(indices=indices, **fields)
    with pytest.raises(NodalError, match="eigenvalues must be finite"):
        ng.GraphSequence(indices=[2], **{**fields, "eigenvalues": [np.nan]})
    with pytest.raises(NodalError, match="operator_kind must be one of"):
        ng.GraphSequence(indices=[2], **{**fields, "operator_kind": "nope"})


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("{", r"not JSON: Expecting property name .* at line 1, column 2"),
        ("[]", "the document must be a JSON object"),
        (b"\xff", "not UTF-8"),
        (42, "text must be a str"),
    ],
)
def test_text_that_is_not_a_sequence(text, match):
    with pytest.raises(NodalError, match=match):
        ng.GraphSequence.from_json(text)


def test_json_files_bad_paths(tmp_path, sphere_spectrum):
    sequence = ng.graph_sequence(sphere_spectrum, indices=[2])
    with pytest.raises(RenderError, match=r"must end in one of \['.json'\]"):
        sequence.write_json(tmp_path / "graphs.txt")
    with pytest.raises(NodalError, match="cannot read .*missing.json"):
        ng.GraphSequence.read_json(tmp_path / "missing.json")
    (tmp_path / "bad.json").write_text("[1]")
    with pytest.raises(NodalError, match="bad.json'.*must be a JSON object"):
        ng.GraphSequence.read_json(tmp_path / "bad.json")
    with pytest.raises(NodalError, match="path must be a str"):
        ng.GraphSequence.read_json(3)


# ---------------------------------------------------------------------------------------------
# Bad input.


def test_decomposition_graph_of_something_else(sphere_spectrum):
    with pytest.raises(NodalError, match="decomposition must be a NodalDecomposition"):
        ng.decomposition_graph(sphere_spectrum)


@pytest.mark.parametrize(
    ("indices", "match"),
    [
        ([], "indices is empty"),
        ([2, 17], r"indices must lie in 1..16 .* got 17"),
        ([0], r"must lie in 1..16"),
        ([2, True], "indices must be integers .* got True"),
        ([2.0], "indices must be integers"),
        ("2", "indices must be a sequence"),
        (3, "indices must be a sequence"),
        ([3, 4, 3], r"indices must not repeat, got \[3\]"),
    ],
)
def test_graph_sequence_bad_indices(sphere_spectrum, indices, match):
    with pytest.raises(NodalError, match=match):
        ng.graph_sequence(sphere_spectrum, indices=indices)


def test_graph_sequence_of_something_else(sphere_spectrum):
    with pytest.raises(NodalError, match="spectrum must be a Spectrum"):
        ng.graph_sequence(sphere_spectrum.operator)


def test_graph_by_an_index_not_in_the_sequence(sphere_spectrum):
    sequence = ng.graph_sequence(sphere_spectrum, indices=[2, 3])
    for index in (1, "2", True):
        with pytest.raises(NodalError, match=r"one of the sequence's indices 2..3"):
            sequence.graph(index)


def test_sequence_fields_must_agree(sphere_spectrum):
    sequence = ng.graph_sequence(sphere_spectrum, indices=[2, 3])
    with pytest.raises(NodalError, match="one entry per eigenfunction, got 2, 2 and 1"):
        ng.GraphSequence(
            indices=sequence.indices,
            eigenvalues=sequence.eigenvalues,
            graphs=sequence.graphs[:1],
            area=sequence.area,
            operator_kind="fem_linear",
        )
    with pytest.raises(NodalError, match=r"graphs\[0\] must be an undirected networkx.Graph"):
        ng.GraphSequence(
            indices=[2],
            eigenvalues=[1.0],
            graphs=[nx.DiGraph()],
            area=1.0,
            operator_kind="fem_linear",
        )


# ---------------------------------------------------------------------------------------------
# Figure 16: the graphs drawn over the shape.


def node_discs(path):
    """The saturated red and blue discs of a picture: (pixel count, centre) of each."""
    import matplotlib.image
    from scipy import ndimage

    image = matplotlib.image.imread(path)[..., :3]
    r, g, b = image[..., 0], image[..., 1], image[..., 2]
    discs = {}
    for name, mask in (
        ("red", (r > 0.7) & (g < 0.3) & (b < 0.3)),
        ("blue", (b > 0.6) & (r < 0.3) & (g < 0.45)),
    ):
        labels, count = ndimage.label(mask)
        sizes = ndimage.sum(mask, labels, range(1, count + 1))
        centres = ndimage.center_of_mass(mask, labels, range(1, count + 1))
        discs[name] = [(s, c) for s, c in zip(sizes, centres, strict=True) if s > 20]
    return discs


def test_render_draws_each_domain_as_a_disc_of_its_area_and_sign(tmp_path):
    # The strip mode cos(2 pi y / b) of the rectangle (index 5, see the path test): a negative
    # middle domain of area fraction 1/2 between two positive ones of 1/4, seen from above.
    mesh = ng.rectangle(1.0, 1.7, 6, 10)
    spectrum = ng.eigensolve(ng.laplacian(mesh, "fem_linear"), k=6)
    path = ng.render_graph_sequence(spectrum, tmp_path / "g.png", indices=[5], view=(90, -90))
    discs = node_discs(path)
    assert len(discs["red"]) == 2 and len(discs["blue"]) == 1
    (middle, centre), ends = discs["blue"][0], discs["red"]
    # Marker areas are proportional to the domain areas: the middle disc has twice the pixels
    # of each end one, less the black outline (0.8 pt) that takes a larger share of the small
    # discs (radii of ~18 and ~26 pixels: 5% more than twice).
    for size, _ in ends:
        assert 1.8 <= middle / size <= 2.25
    # x to the right, y up: the discs stand in a column, the negative one between the others.
    rows = sorted([c[0] for _, c in ends] + [centre[0]])
    assert rows[1] == centre[0]
    assert max(abs(c[1] - centre[1]) for _, c in ends) < 2.0


def test_render_of_a_sequence_read_back_is_the_same_picture(tmp_path, sphere_spectrum):
    import matplotlib.image

    sequence = ng.graph_sequence(sphere_spectrum, indices=[2, 5, 9])
    back = ng.GraphSequence.from_json(sequence.to_json())
    first = ng.render_graph_sequence(sphere_spectrum, tmp_path / "a.png", sequence=sequence)
    second = ng.render_graph_sequence(sphere_spectrum, tmp_path / "b.png", sequence=back)
    computed = ng.render_graph_sequence(sphere_spectrum, tmp_path / "c.png", indices=[2, 5, 9])
    reference = matplotlib.image.imread(first)
    assert reference.shape[:2] == (300, 900)  # three pictures of 3 inches at 100 dpi
    np.testing.assert_array_equal(matplotlib.image.imread(second), reference)
    np.testing.assert_array_equal(matplotlib.image.imread(computed), reference)
    default = ng.render_graph_sequence(sphere_spectrum, tmp_path / "d.png")
    assert matplotlib.image.imread(default).shape[:2] == (900, 900)  # nine, as in Figure 16


def test_render_two_components(tmp_path):
    mesh, _, _ = two_spheres()
    spectrum = ng.eigensolve(ng.laplacian(mesh, "fem_linear"), k=6)
    path = ng.render_graph_sequence(spectrum, tmp_path / "two.png", columns=4)
    assert path.stat().st_size > 0
    discs = node_discs(path)
    # One disc a domain, on the big sphere alone (the small one, where these modes vanish, is
    # drawn grey): l = 1 modes of two domains, then an l = 2 mode of three.
    assert ng.graph_sequence(spectrum).n_domains.tolist() == [2, 2, 2, 3]
    assert len(discs["red"]) + len(discs["blue"]) == 9


def test_render_a_cubic_spectrum_of_an_open_surface(tmp_path):
    # P3: the domains come from the DOF mesh, the faces drawn are the input mesh's.
    mesh = ng.rectangle(1.0, 1.7, 4, 6)
    spectrum = ng.eigensolve(ng.laplacian(mesh, "fem_cubic"), k=8)
    path = ng.render_graph_sequence(spectrum, tmp_path / "p3.png", indices=[2, 5], view=(90, -90))
    discs = node_discs(path)
    # The strips (0, 1) and (0, 2), seen from above: discs apart, one a domain.
    assert len(discs["red"]) + len(discs["blue"]) == 2 + 3


def test_render_bad_input(tmp_path, sphere_spectrum, bumpy_spectrum):
    sequence = ng.graph_sequence(sphere_spectrum, indices=[2, 3])
    other = ng.graph_sequence(bumpy_spectrum, indices=[2, 3])
    cases = [
        ((sphere_spectrum.operator,), {}, "spectrum must be a Spectrum"),
        ((sphere_spectrum,), {"sequence": [1]}, "sequence must be a GraphSequence"),
        ((sphere_spectrum,), {"sequence": other}, "pass the spectrum the sequence came from"),
        ((sphere_spectrum,), {"sequence": sequence, "indices": [4]}, "index 4 is not in the"),
        ((sphere_spectrum,), {"indices": [2, 2]}, "indices must not repeat"),
        ((sphere_spectrum,), {"indices": [0]}, r"indices in 1..16"),
        ((sphere_spectrum,), {"columns": 0}, "columns must be an integer"),
        ((sphere_spectrum,), {"nodal_lines": "no"}, "nodal_lines must be True or False"),
    ]
    for args, options, match in cases:
        with pytest.raises(RenderError, match=match):
            ng.render_graph_sequence(*args, tmp_path / "x.png", **options)
    with pytest.raises(RenderError, match="must end in one of"):
        ng.render_graph_sequence(sphere_spectrum, tmp_path / "x.json")
    assert list(tmp_path.iterdir()) == []


def test_sequence_freezes_a_copy_of_a_graph_it_is_given():
    graph = nx.Graph(index=2, eigenvalue=1.0)
    graph.add_node(0, sign=1)
    sequence = ng.GraphSequence(
        indices=[2], eigenvalues=[1.0], graphs=[graph], area=1.0, operator_kind="fem_linear"
    )
    assert nx.is_frozen(sequence.graphs[0]) and not nx.is_frozen(graph)
    graph.add_node(1)  # the caller's graph is still theirs
    assert sequence.graphs[0].number_of_nodes() == 1
    for area, match in ((0.0, "finite and > 0"), (float("nan"), "finite and > 0"), ("1", "number")):
        with pytest.raises(NodalError, match=f"area must be (a )?{match}"):
            ng.GraphSequence(
                indices=[2],
                eigenvalues=[1.0],
                graphs=[graph],
                area=area,
                operator_kind="fem_linear",
            )


@pytest.mark.slow
def test_graphs_of_every_closed_model_up_to_fifty(closed_model_spectrum):
    # Genus 0 to 4; the topology of every G_i, i = 2..50, against the model's genus.
    folder = shared_path("models", "closed")
    names = sorted(p.name for p in folder.iterdir())
    assert len(names) == 9
    genera = set()
    for name in names:
        spectrum = closed_model_spectrum(name)  # load_mesh, fem_linear, k=50
        mesh = spectrum.operator.mesh
        genera.add(mesh.genus)
        sequence = ng.graph_sequence(spectrum)
        assert sequence.indices.tolist() == list(range(2, 51))
        assert sequence.n_domains[0] == 2 and sequence.n_edges[0] == 1
        for graph in sequence:
            check_graph(graph)
            check_topology(graph, mesh)
    assert genera == {0, 1, 2, 3, 4}


def test_union_is_the_disjoint_union_of_the_graphs(sphere_spectrum):
    sequence = ng.graph_sequence(sphere_spectrum, indices=[3, 2, 7])
    union = sequence.union()
    assert union.number_of_nodes() == sequence.n_domains.sum()
    assert union.number_of_edges() == sequence.n_edges.sum()
    assert nx.number_connected_components(union) == 3  # each G_i of the sphere is connected
    for i, graph in zip(sequence.indices.tolist(), sequence, strict=True):
        for d, data in graph.nodes(data=True):
            assert union.nodes[i, d] == {**data, "index": i}
        for d, e, data in graph.edges(data=True):
            assert union.edges[(i, d), (i, e)] == data
    assert union.graph == {"area": sequence.area, "operator_kind": "fem_linear"}
    with pytest.raises(nx.NetworkXError):
        union.add_node("x")


def test_sequence_refuses_repeated_indices_and_values_json_cannot_write():
    graph = nx.Graph(index=2)
    with pytest.raises(NodalError, match=r"indices must not repeat, got \[2\]"):
        ng.GraphSequence(
            indices=[2, 2],
            eigenvalues=[1.0, 1.0],
            graphs=[graph, graph],
            area=1.0,
            operator_kind="fem_linear",
        )
    with pytest.raises(NodalError, match="eigenvalues must be numbers"):
        ng.GraphSequence(
            indices=[2], eigenvalues=["a"], graphs=[graph], area=1.0, operator_kind="fem_linear"
        )
    graph.add_node(0, sign={1})
    sequence = ng.GraphSequence(
        indices=[2], eigenvalues=[1.0], graphs=[graph], area=1.0, operator_kind="fem_linear"
    )
    with pytest.raises(NodalError, match="a value JSON cannot write"):
        sequence.to_json()


def test_two_symmetric_components_renumbered_give_the_same_graphs():
    # Two ellipsoids of distinct axes: every eigenvalue is simple, and the eigenfunctions odd
    # under a symmetry plane vanish on it, where they are computed as rounding of random sign.
    # The live component takes those values as the zeros they are, as the quiet one does: the
    # graphs do not depend on the numbering of the vertices and faces.
    ico = ng.icosphere(2)
    vertices = np.vstack([ico.vertices * (1.0, 1.3, 0.8), ico.vertices * (2.0, 1.5, 1.1) + 5.0])
    faces = np.vstack([ico.faces, ico.faces + ico.n_vertices])
    rng = np.random.default_rng(1)
    order = rng.permutation(len(vertices))
    inverse = np.argsort(order)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ng.MeshWarning)  # the multiplicity of lambda = 0
        first = ng.Mesh(vertices, faces)
        second = ng.Mesh(vertices[order], inverse[faces][rng.permutation(len(faces))])
    sequences = [
        ng.graph_sequence(ng.eigensolve(ng.laplacian(m, "fem_linear"), 30)) for m in (first, second)
    ]
    assert sequences[0].n_domains.tolist() == sequences[1].n_domains.tolist()
    assert sequences[0].n_edges.tolist() == sequences[1].n_edges.tolist()
    for a, b in zip(sequences[0].graphs, sequences[1].graphs, strict=True):
        areas = sorted(area for _, area in a.nodes(data="area"))
        assert np.allclose(areas, sorted(area for _, area in b.nodes(data="area")), rtol=1e-9)


def test_render_draws_same_sign_contacts(tmp_path):
    import matplotlib.image

    mesh = ng.rectangle(1.0, 1.0, 6, 6)
    spectrum = ng.eigensolve(ng.laplacian(mesh, "fem_linear", boundary="dirichlet"), k=8)
    sequence = ng.graph_sequence(spectrum, indices=[7])
    assert sequence.graphs[0].graph["same_sign_contacts"]
    bare = nx.Graph(sequence.graphs[0])
    bare.graph["same_sign_contacts"] = []
    without = ng.GraphSequence(
        indices=sequence.indices,
        eigenvalues=sequence.eigenvalues,
        graphs=(bare,),
        area=sequence.area,
        operator_kind=sequence.operator_kind,
    )
    drawn = []
    for name, chosen in (("with", sequence), ("without", without)):
        path = ng.render_graph_sequence(
            spectrum, tmp_path / f"{name}.png", sequence=chosen, view=(90, -90)
        )
        drawn.append(matplotlib.image.imread(path))
    # The dotted grey lines are the only difference: some pixels change, most do not.
    changed = np.any(drawn[0] != drawn[1], axis=-1)
    assert 0 < changed.mean() < 0.05
