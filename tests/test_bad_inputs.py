"""Bad input through the public API, as a hostile user would give it.

Every case must raise one of the package's exceptions (or a TypeError/ValueError/OSError naming
the argument) with a message that says what to change; never an IndexError or AttributeError
from inside NumPy, SciPy, trimesh or networkx, and never a silent wrong answer.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import scipy.sparse as sp

import nodalgraph as ng
from nodalgraph.errors import MeshError, NodalError, OperatorError, RenderError

ONE_TRIANGLE = (np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]]), np.array([[0, 1, 2]]))


@pytest.fixture(scope="module")
def sphere():
    return ng.icosphere(1)


@pytest.fixture(scope="module")
def spectrum(sphere):
    return ng.eigensolve(ng.laplacian(sphere, "fem_linear"), 6)


@pytest.fixture(scope="module")
def decomposition(spectrum):
    return ng.nodal_domains(spectrum, 2)


# ---------------------------------------------------------------------------------------------
# Meshes from arrays


@pytest.mark.parametrize(
    ("vertices", "faces", "match"),
    [
        (
            None,
            None,
            r"vertices are not numeric: expected real numbers of shape \(n_vertices, 3\), ",
        ),
        ("abc", ONE_TRIANGLE[1], "vertices are not numeric"),
        (ONE_TRIANGLE[0], "faces", r"faces are not numeric: .* shape \(n_faces, 3\), got a str"),
        (ONE_TRIANGLE[0], ONE_TRIANGLE[1] + 0.5, "face indices must be integers"),
        (ONE_TRIANGLE[0], np.array([[0.0, 1.0, np.nan]]), "face indices must be integers"),
        (ONE_TRIANGLE[0], sp.csr_matrix(ONE_TRIANGLE[1]), r"faces is a scipy sparse matrix"),
        (sp.csr_matrix(ONE_TRIANGLE[0]), ONE_TRIANGLE[1], "vertices is a scipy sparse matrix"),
        (ONE_TRIANGLE[0] + 1j, ONE_TRIANGLE[1], "real coordinates, got complex"),
        (ONE_TRIANGLE[0][:, :2], ONE_TRIANGLE[1], r"got \(3, 2\)"),
        (np.empty((0, 3)), np.empty((0, 3), dtype=int), "at least 3 vertices and 1 face"),
        ([[0, 0, 0], [1, 0], [0, 1, 0]], ONE_TRIANGLE[1], "vertices are not numeric"),
        (ONE_TRIANGLE[0], np.array([[0, 1, 2**63 + 5]], dtype=np.uint64), r"outside \[0, 2\]"),
        (ONE_TRIANGLE[0], np.array([[0, 1, 1e30]]), r"outside \[0, 2\]"),
        (ONE_TRIANGLE[0], np.array([[0, 1, -1]]), r"outside \[0, 2\]"),
        (np.array([[0.0, 0, 0], [1, 0, 0], [0, np.inf, 0]]), ONE_TRIANGLE[1], "infinite"),
    ],
)
def test_mesh_from_bad_arrays(vertices, faces, match):
    with pytest.raises(MeshError, match=match):
        ng.Mesh(vertices, faces)


def test_one_triangle_is_a_mesh():
    mesh = ng.Mesh(*ONE_TRIANGLE)
    assert mesh.n_faces == 1 and len(mesh.boundary_loops) == 1 and mesh.genus == 0


def test_from_trimesh_of_something_else():
    with pytest.raises(MeshError, match="must be a trimesh.Trimesh .* got NoneType"):
        ng.Mesh.from_trimesh(None)


# ---------------------------------------------------------------------------------------------
# Files


def _write(tmp_path, name, data):
    path = tmp_path / name
    path.write_bytes(data if isinstance(data, bytes) else data.encode())
    return path


TRIANGLE_PLY_HEADER = (
    "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
    "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
)


@pytest.mark.parametrize(
    ("name", "data", "match"),
    [
        ("empty.off", "", "the file is empty"),
        ("empty.ply", "\n\n", "the file is empty"),
        ("empty.stl", "", "the file is empty"),
        ("huge.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 99999999999\n", r"outside \[0, 2\]"),
        ("count.off", "OFF\n30000000000 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "promises 30000000"),
        ("negative.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 -1\n", r"outside \[0, 2\]"),
        ("zero.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "line 4 .* vertex index 0"),
        ("zero2.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1 2/1 0/1\n", "line 4 .* vertex index 0"),
        ("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n", "not a readable OBJ"),
        ("garbage.stl", bytes(range(256)) * 4, r"announces \d+ triangles, i.e. \d+ bytes"),
        ("short.stl", b"\x01" * 40, "shorter than the 84-byte binary header"),
        (
            "truncated.stl",
            b"\0" * 80 + (5).to_bytes(4, "little") + b"\0" * 50,
            r"announces 5 triangles, i.e. 334 bytes, but the file has 134",
        ),
        ("ascii.stl", "solid x\nfacet normal 0 0\nendsolid\n", "not a readable ASCII STL"),
        ("points.xyz", "0 0 0\n1 0 0\n", "XYZ is not a triangle-mesh format"),
        ("text.off", "hello world\n", "not an OFF file"),
        ("nan.off", "OFF\n3 1 0\nnan 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "NaN or infinite"),
    ],
)
def test_load_bad_files(tmp_path, name, data, match):
    path = _write(tmp_path, name, data)
    with pytest.raises(MeshError, match=match) as info:
        ng.load_mesh(path)
    assert name in str(info.value)


def test_load_a_folder(tmp_path):
    folder = tmp_path / "models.off"
    folder.mkdir()
    for path in (tmp_path, folder):
        with pytest.raises(MeshError, match="is a folder, not a mesh file"):
            ng.load_mesh(path)


@pytest.mark.parametrize("path", [None, 3, ["a.off"]])
def test_load_path_of_wrong_type(path):
    with pytest.raises(MeshError, match="load_mesh: path must be a str or os.PathLike"):
        ng.load_mesh(path)


def test_load_repair_not_bool(tmp_path):
    path = _write(tmp_path, "ok.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    with pytest.raises(MeshError, match="repair must be True or False, got 'no'"):
        ng.load_mesh(path, repair="no")


def test_obj_negative_indices_count_back_from_the_last_vertex(tmp_path):
    path = _write(tmp_path, "rel.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf -3 -1 -2\n")
    mesh = ng.load_mesh(path)
    # -3, -1, -2 after four vertices are vertices 2, 4, 3 (1-based).
    assert mesh.faces.tolist() == [[0, 1, 2], [1, 3, 2]]
    assert mesh.area == pytest.approx(1.0, rel=1e-15)


@pytest.mark.parametrize(
    ("name", "data"),
    [
        ("quad.ply", TRIANGLE_PLY_HEADER + "0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n"),
        ("quad.off", "OFF\n4 1 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n4 0 1 2 3\n"),
    ],
)
def test_quads_are_split_into_triangle_fans(tmp_path, name, data):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        mesh = ng.load_mesh(_write(tmp_path, name, data))
    # The unit square as two triangles: area exact in float32 coordinates.
    assert mesh.n_faces == 2 and mesh.area == pytest.approx(1.0, rel=1e-15)
    assert len(mesh.boundary_loops) == 1 and mesh.boundary_loops[0].size == 4


# ---------------------------------------------------------------------------------------------
# Built-in shapes


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"subdivisions": -1}, "subdivisions must be an integer >= 0, got -1"),
        ({"subdivisions": 2.5}, "subdivisions must be an integer >= 0, got 2.5"),
        ({"subdivisions": "2"}, "subdivisions must be an integer >= 0, got '2'"),
        ({"subdivisions": None}, "subdivisions must be an integer >= 0, got None"),
        ({"subdivisions": True}, "subdivisions must be an integer >= 0, got True"),
        ({"radius": 0}, "radius must be positive and finite, got 0"),
        ({"radius": -1.0}, "radius must be positive and finite"),
        ({"radius": np.nan}, "radius must be positive and finite"),
        ({"radius": "a"}, "radius must be a positive number, got 'a'"),
    ],
)
def test_icosphere_bad_arguments(options, match):
    with pytest.raises(MeshError, match=match):
        ng.icosphere(**options)


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"a": 0}, "a must be positive and finite, got 0"),
        ({"b": -2.0}, "b must be positive and finite"),
        ({"a": np.inf}, "a must be positive and finite"),
        ({"b": "x"}, "b must be a positive number, got 'x'"),
        ({"nx": 0}, "nx must be an integer >= 1, got 0"),
        ({"nx": 2.5}, "nx must be an integer >= 1, got 2.5"),
        ({"ny": "3"}, "ny must be an integer >= 1, got '3'"),
        ({"ny": None}, "ny must be an integer >= 1, got None"),
        ({"nx": True}, "nx must be an integer >= 1, got True"),
        ({"jitter": "a"}, "jitter must be a number, got 'a'"),
        ({"jitter": np.nan}, r"jitter must lie in \[0, 0.5\)"),
        ({"grading": 1.0}, r"grading must lie in \[0, 1\)"),
        ({"diagonals": None}, "diagonals must be 'alternate' or 'right', got None"),
    ],
)
def test_rectangle_bad_arguments(options, match):
    with pytest.raises(MeshError, match=match):
        ng.rectangle(**options)


# ---------------------------------------------------------------------------------------------
# Operators


@pytest.mark.parametrize(
    ("args", "options", "match"),
    [
        (("fem_linear",), {"foo": 1}, "'fem_linear' got an unknown option"),
        ((None,), {}, "unknown operator kind None; choose one of"),
        ((["fem_linear"],), {}, r"unknown operator kind \['fem_linear'\]"),
        (("fem_linear", None), {}, "boundary must be one of .* got None"),
        (("fem_linear", ["neumann"]), {}, "boundary must be one of"),
        (("belkin",), {"t": -1}, "belkin option t must be positive and finite"),
        (("belkin",), {"t": "a"}, "belkin option t must be a real number"),
        (("belkin",), {"cutoff": 2}, "belkin option cutoff must be positive and below 1"),
    ],
)
def test_laplacian_bad_options(sphere, args, options, match):
    with pytest.raises(OperatorError, match=match):
        ng.laplacian(sphere, *args, **options)


def test_laplacian_of_arrays():
    with pytest.raises(OperatorError, match="mesh must be a nodalgraph.Mesh .* got tuple"):
        ng.laplacian(ONE_TRIANGLE)


@pytest.mark.parametrize("boundary", ["neumann", "dirichlet"])
def test_belkin_refuses_a_mesh_with_boundary(boundary):
    mesh = ng.Mesh(*ONE_TRIANGLE)
    with pytest.raises(OperatorError, match=r"closed meshes only, .* 3 boundary edges in 1 loops"):
        ng.laplacian(mesh, "belkin", boundary=boundary)


def test_dirichlet_on_a_closed_mesh_warns_and_keeps_the_null_space(sphere):
    with pytest.warns(ng.MeshWarning, match="is closed, so boundary='dirichlet' has no boundary"):
        op = ng.laplacian(sphere, "fem_linear", boundary="dirichlet")
    assert op.boundary == "none" and op.free_dofs.size == sphere.n_vertices


@pytest.mark.parametrize("kind", sorted(set(ng.operator_kinds()) - {"belkin"}))
def test_one_triangle(kind):
    mesh = ng.Mesh(*ONE_TRIANGLE)
    # Neumann on one triangle: the constant is the first eigenfunction, lambda_1 = 0.
    spectrum = ng.eigensolve(ng.laplacian(mesh, kind), 2)
    assert abs(spectrum.eigenvalues[0]) < 1e-8 * abs(spectrum.eigenvalues[1])
    if kind.startswith("fem_cubic"):
        # P3 has one interior DOF (the centroid): Dirichlet leaves one function to solve for.
        assert ng.laplacian(mesh, kind, "dirichlet").free_dofs.size == 1
    else:
        with pytest.raises(OperatorError, match="every DOF of mesh lies on the boundary"):
            ng.laplacian(mesh, kind, "dirichlet")


# ---------------------------------------------------------------------------------------------
# Nodal sets and domains


@pytest.mark.parametrize(
    ("which", "match"),
    [
        (0, r"index=0 is outside 1..6 \(eigenfunction indices count from 1"),
        (7, r"index=7 is outside 1..6"),
        (-1, r"index=-1 is outside 1..6"),
        (2.5, "index must be an integer .* got 2.5"),
        (2.0, "index must be an integer .* got 2.0"),
        ("2", "index must be an integer .* got '2'"),
        (None, "index must be an integer .* got None"),
        (True, "index must be an integer .* got True"),
        ([2], r"index must be an integer .* got \[2\]"),
    ],
)
@pytest.mark.parametrize("function", ["nodal_set", "nodal_domains"])
def test_bad_eigenfunction_index(spectrum, function, which, match):
    with pytest.raises(NodalError, match=match):
        getattr(ng, function)(spectrum, which)


def test_numpy_integer_index_is_an_index(spectrum):
    assert ng.nodal_domains(spectrum, np.int64(2)).n_domains == 2


N_VERTICES = 42  # icosphere(1)


@pytest.mark.parametrize(
    ("values", "match"),
    [
        (np.ones(N_VERTICES - 1), r"shape \(42,\) .* got shape \(41,\)"),
        (np.ones(N_VERTICES + 1), r"shape \(42,\) .* got shape \(43,\)"),
        (np.ones((N_VERTICES, 1)), r"got shape \(42, 1\)"),
        ([], r"got shape \(0,\)"),
        (1.0, r"got shape \(\)"),
        (None, "values is missing: .* values=..."),
        ("abc", "real numeric array of shape .* got str"),
        (np.r_[np.nan, np.ones(N_VERTICES - 1)], r"NaN or infinite at 1 DOFs, e\.g\. \[0\]"),
        (np.r_[np.ones(N_VERTICES - 1), -np.inf], r"NaN or infinite at 1 DOFs, e\.g\. \[41\]"),
        (np.ones(N_VERTICES) + 1j, "complex values"),
        (sp.csr_matrix(np.ones(N_VERTICES)), "a sparse csr_matrix; pass values.toarray()"),
        (np.zeros(N_VERTICES), "zero at every DOF: .* no nodal domains"),
    ],
)
@pytest.mark.parametrize("function", ["nodal_set", "nodal_domains"])
def test_bad_function_values(sphere, spectrum, function, values, match):
    for source in (sphere, spectrum.operator):
        with pytest.raises(NodalError, match=match):
            getattr(ng, function)(source, values=values)


def test_cubic_values_of_the_vertex_count(sphere):
    op = ng.laplacian(ng.icosphere(0), "fem_cubic")
    with pytest.raises(NodalError, match=rf"shape \({op.n_dofs},\) .* operator.n_dofs.*\(12,\)"):
        ng.nodal_domains(op, values=np.ones(12))


def test_nodal_domains_of_something_else():
    with pytest.raises(NodalError, match="must be a Spectrum .* got NoneType"):
        ng.nodal_domains(None, 1)


@pytest.mark.parametrize(
    ("face", "match"),
    [
        (-1, r"face must lie in 0..79, got -1"),
        (80, r"face must lie in 0..79, got 80"),
        (2.5, "face must be an integer face index, got 2.5"),
        ("0", "face must be an integer face index, got '0'"),
        (None, "face must be an integer face index, got None"),
        (True, "face must be an integer face index, got True"),
    ],
)
def test_domain_at_bad_face(decomposition, face, match):
    with pytest.raises(NodalError, match=match):
        decomposition.domain_at_face(face)


@pytest.mark.parametrize(
    ("spectrum_of", "rtol", "match"),
    [
        ("operator", 1e-6, "spectrum must be a Spectrum"),
        ("spectrum", -1.0, "rtol must be a finite number >= 0, got -1.0"),
        ("spectrum", np.nan, "rtol must be a finite number >= 0, got nan"),
        ("spectrum", np.inf, "rtol must be a finite number >= 0, got inf"),
        ("spectrum", "a", "rtol must be a number >= 0, got 'a'"),
    ],
)
def test_courant_report_bad_input(spectrum, spectrum_of, rtol, match):
    source = spectrum.operator if spectrum_of == "operator" else spectrum
    with pytest.raises(NodalError, match=match):
        ng.courant_report(source, rtol=rtol)


# ---------------------------------------------------------------------------------------------
# Segmentations


@pytest.mark.parametrize(
    ("picks", "options", "match"),
    [
        ([(2, 5)], {}, r"pick 0: domain 5 is outside 0..1 \(eigenfunction 2 has 2 domains\)"),
        ([(2, -1)], {}, r"pick 0: domain -1 is outside 0..1"),
        ([(9, 0)], {}, "pick 0: index=9 is outside 1..6"),
        ([(0, 0)], {}, "pick 0: index=0 is outside 1..6"),
        ([(2.0, 0)], {}, "pick 0: the index must be an integer"),
        ([(2, 0.5)], {}, "pick 0: the domain must be an integer, got 0.5"),
        ([(2,)], {}, r"pick 0 must be a pair \(index, domain\), got \(2,\)"),
        ([2], {}, r"pick 0 must be a pair \(index, domain\), got 2"),
        ([(2, 0), (3, 9)], {}, r"pick 1: domain 9 is outside 0..\d \(eigenfunction 3"),
        (None, {}, "picks must be a sequence of pairs .* got None"),
        ("ab", {}, "picks must be a sequence of pairs .* got 'ab'"),
        ([(2, -1)], {"by": "face"}, "pick 0: face -1 is outside 0..79"),
        ([(2, 80)], {"by": "face"}, "pick 0: face 80 is outside 0..79"),
        ([(2, 0)], {"by": "vertex"}, "by must be 'domain' or 'face', got 'vertex'"),
        ([(2, 0)], {"rest": "all"}, "rest must be 'components', 'single' or 'none'"),
    ],
)
def test_compose_bad_picks(spectrum, picks, options, match):
    with pytest.raises(NodalError, match=match):
        ng.compose_segmentation(spectrum, picks, **options)


def test_compose_of_an_operator(spectrum):
    with pytest.raises(NodalError, match="spectrum must be a Spectrum"):
        ng.compose_segmentation(spectrum.operator, [(2, 0)])


def test_compose_without_picks_leaves_the_mesh_to_rest(spectrum):
    assert ng.compose_segmentation(spectrum, []).n_segments == 1  # icosphere: one component
    assert (ng.compose_segmentation(spectrum, [], rest="none").face_labels == -1).all()


def test_overlay_bad_input(decomposition):
    rectangle = ng.rectangle(1, 2, 4, 8)
    other = ng.Segmentation(rectangle, np.zeros(rectangle.n_faces, dtype=np.int64))
    cases = [
        (([],), {}, "give at least one segmentation"),
        ((None,), {}, "must be a list of Segmentation, .* got NoneType"),
        (([1],), {}, r"segmentations\[0\] is a int, not a Segmentation"),
        (([decomposition, other],), {}, r"segmentations\[1\] is on rectangle.* \(64 faces\)"),
        (([decomposition],), {"connected": "no"}, "connected must be True or False, got 'no'"),
    ]
    for args, options, match in cases:
        with pytest.raises(NodalError, match=match):
            ng.overlay_segmentations(*args, **options)


@pytest.mark.parametrize(
    ("mesh", "labels", "signs", "match"),
    [
        (None, np.zeros(80, dtype=np.int64), None, "mesh must be a nodalgraph.Mesh"),
        ("sphere", np.zeros(3, dtype=np.int64), None, r"integers of shape \(80,\)"),
        ("sphere", np.zeros(80), None, r"integers of shape \(80,\), got float64"),
        ("sphere", np.full(80, -2), None, "labels must be >= -1, got -2"),
        ("sphere", np.arange(80) % 3, np.zeros(2, np.int8), r"one a segment \(3 segments\)"),
        ("sphere", np.arange(80) % 3, np.array([1, 2, -1]), "signs must be -1, 0 or \\+1"),
    ],
)
def test_segmentation_bad_fields(sphere, mesh, labels, signs, match):
    with pytest.raises(NodalError, match=match):
        ng.Segmentation(sphere if mesh == "sphere" else mesh, labels, signs)


def test_nodal_segmentation_without_index(spectrum):
    with pytest.raises(NodalError, match="index must be an integer .* got None"):
        ng.nodal_segmentation(spectrum)


def test_cut_of_something_else():
    with pytest.raises(NodalError, match="decomposition must be a NodalDecomposition, got None"):
        ng.cut_along_nodal_lines(None)


# ---------------------------------------------------------------------------------------------
# Output files


def _blocked_paths(tmp_path, suffix):
    """(path, error type, message) of places no file can be written."""
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    return [
        (tmp_path, RenderError, "is a folder; give a file name in it ending in"),
        (a_file / f"x{suffix}", RenderError, "a_file' is a file, not a folder"),
        (tmp_path / "picture", RenderError, "must end in one of .* got 'no suffix'"),
        (tmp_path / "picture.stl", RenderError, "must end in one of .* got '.stl'"),
        (None, RenderError, "path must be a str or os.PathLike .* got NoneType"),
    ]


def test_write_ply_bad_paths(tmp_path, decomposition):
    for path, error, match in _blocked_paths(tmp_path, ".ply"):
        with pytest.raises(error, match=match):
            ng.write_ply(decomposition, path)
    with pytest.raises(NodalError, match="colors must be 'domain' or 'sign', got 'x'"):
        ng.write_ply(decomposition, tmp_path / "x.ply", colors="x")
    with pytest.raises(NodalError, match="expected a Segmentation, .* got NoneType"):
        ng.write_ply(None, tmp_path / "x.ply")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]  # nothing written


def test_write_ply_under_a_file_deeper_down(tmp_path, decomposition):
    # No one, root included, can make a folder inside a regular file.
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    with pytest.raises(RenderError, match="write_ply: cannot write .*a_file' is a file, not a"):
        ng.write_ply(decomposition, a_file / "sub" / "deeper" / "x.ply")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


def test_write_ply_unwritable_name(tmp_path, decomposition):
    # A name longer than a file system allows (255 bytes) passes the checks and fails at the
    # write, as root too: the folder made for it goes again.
    path = tmp_path / "new" / ("x" * 300 + ".ply")
    with pytest.raises(RenderError, match="write_ply: cannot write .* choose a writable location"):
        ng.write_ply(decomposition, path)
    assert not any(tmp_path.iterdir())


def test_render_bad_paths(tmp_path, spectrum, decomposition, sphere):
    renderers = [
        lambda path: ng.render_nodal_domains(spectrum, path),
        lambda path: ng.render_eigenfunctions(spectrum, path),
        lambda path: ng.render_segmentations([decomposition], path),
        lambda path: ng.render_functions(sphere, spectrum.eigenvectors[:, 1], path),
    ]
    for render in renderers:
        for path, error, match in _blocked_paths(tmp_path, ".png"):
            with pytest.raises(error, match=match):
                render(path)
    # matplotlib would have appended ".png" to a path without suffix: nothing may be written.
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


@pytest.mark.parametrize(
    ("call", "error", "match"),
    [
        (lambda s, p: ng.render_nodal_domains(s.operator, p), RenderError, "must be a Spectrum"),
        (lambda s, p: ng.render_eigenfunctions(None, p), RenderError, "must be a Spectrum"),
        (lambda s, p: ng.render_nodal_domains(s, p, indices=[0]), RenderError, "in 1..6.*got 0"),
        (lambda s, p: ng.render_nodal_domains(s, p, indices=[2.5]), RenderError, "got 2.5"),
        (lambda s, p: ng.render_eigenfunctions(s, p, indices=[7]), RenderError, "in 1..6.*got 7"),
        (lambda s, p: ng.render_eigenfunctions(s, p, indices=[2.5]), RenderError, "got 2.5"),
        (lambda s, p: ng.render_eigenfunctions(s, p, indices=3), RenderError, "must be a sequence"),
        (lambda s, p: ng.render_nodal_domains(s, p, indices=[]), RenderError, "indices is empty"),
        (lambda s, p: ng.render_eigenfunctions(s, p, indices=[]), RenderError, "nothing to draw"),
        (lambda s, p: ng.render_nodal_domains(s, p, foo=1), TypeError, "unexpected keyword"),
        (lambda s, p: ng.render_eigenfunctions(s, p, foo=1), TypeError, "unexpected keyword"),
        (lambda s, p: ng.render_nodal_domains(s, p, colors="x"), RenderError, "colors must be"),
        (lambda s, p: ng.render_eigenfunctions(s, p, cmap="nope"), RenderError, "cmap must be"),
        (lambda s, p: ng.render_eigenfunctions(s, p, columns=0), RenderError, "columns must be"),
        (lambda s, p: ng.render_nodal_domains(s, p, view=3), RenderError, "view must be None"),
        (lambda s, p: ng.render_nodal_domains(s, p, size=-1), RenderError, "size must be"),
        (lambda s, p: ng.render_segmentations([], p), RenderError, "segmentations is empty"),
        (lambda s, p: ng.render_segmentations(None, p), RenderError, "must be a list of"),
        (lambda s, p: ng.render_segmentations([None], p), RenderError, r"segmentations\[0\]"),
    ],
)
def test_render_spectrum_bad_input(tmp_path, spectrum, call, error, match):
    with pytest.raises(error, match=match):
        call(spectrum, tmp_path / "x.png")
    assert not (tmp_path / "x.png").exists()


@pytest.mark.parametrize(
    ("functions", "options", "match"),
    [
        (np.ones(5), {}, r"shape \(42,\) or \(42, m\), one value a vertex, got shape \(5, 1\)"),
        (np.full(N_VERTICES, np.nan), {}, "NaN or infinite at 42 vertices"),
        ("abc", {}, "must be real numbers"),
        (np.ones(N_VERTICES) + 1j, {}, "must be real numbers"),
        (np.ones((N_VERTICES, 0)), {}, "functions is empty: nothing to draw"),
        (np.ones((N_VERTICES, 2)), {"titles": ["a"]}, "titles must be a list of 2 strings"),
        (np.ones(N_VERTICES), {"titles": "a"}, "titles must be a list of 1 strings"),
        (np.ones(N_VERTICES), {"columns": "a"}, "columns must be an integer >= 1, got 'a'"),
        (np.ones(N_VERTICES), {"view": (np.nan, 0)}, "view angles must be finite"),
        (np.ones(N_VERTICES), {"cmap": 3}, "cmap must be a matplotlib colormap"),
    ],
)
def test_render_functions_bad_input(tmp_path, sphere, functions, options, match):
    with pytest.raises(RenderError, match=match):
        ng.render_functions(sphere, functions, tmp_path / "x.png", **options)
    with pytest.raises(RenderError, match="mesh must be a nodalgraph.Mesh"):
        ng.render_functions(None, np.ones(3), tmp_path / "x.png")
    assert not (tmp_path / "x.png").exists()


def test_render_a_zero_function(tmp_path, sphere):
    import matplotlib.pyplot as plt

    path = ng.render_functions(sphere, np.zeros(N_VERTICES), tmp_path / "zero.png")
    assert path == tmp_path / "zero.png"
    pixels = plt.imread(path)[..., :3].reshape(-1, 3)
    drawn = pixels[(pixels < 0.99).any(axis=1)]
    # The sphere is drawn (a good part of the picture is not background), in the colourless
    # middle of the diverging map: red and blue agree to a few 8-bit steps everywhere.
    assert drawn.shape[0] > 0.2 * pixels.shape[0]
    assert np.abs(drawn[:, 0] - drawn[:, 2]).max() < 4 / 255


# ---------------------------------------------------------------------------------------------
# Refinement and the eigensolver's front door


def test_subdivide_and_dof_mesh_bad_input(sphere):
    for n, match in [(0, "got 0"), (2.5, "got 2.5"), (True, "got True"), ("3", "got '3'")]:
        with pytest.raises(MeshError, match=f"n must be an integer >= 1 .*{match}"):
            ng.subdivide(sphere, n)
    with pytest.raises(MeshError, match="mesh must be a nodalgraph.Mesh, got NoneType"):
        ng.subdivide(None, 2)
    with pytest.raises(OperatorError, match="operator must be a nodalgraph Operator"):
        ng.dof_mesh(sphere)


def test_clean_mesh_bad_input():
    vertices, faces = ONE_TRIANGLE
    with pytest.raises(MeshError, match="merge_duplicates must be True or False, got 'no'"):
        ng.clean_mesh(vertices, faces, merge_duplicates="no")
    with pytest.raises(MeshError, match="clean_mesh: vertices are not numeric"):
        ng.clean_mesh(None, None)
    with pytest.raises(
        MeshError, match=r"clean_mesh: 1 faces have vertex indices outside .*; no repair"
    ):
        ng.clean_mesh(vertices, faces + 1)
    with pytest.raises(MeshError, match="clean_mesh: vertices have NaN or infinite"):
        ng.clean_mesh(np.where(vertices == 1, np.nan, vertices), faces)


def test_belkin_t_too_small_for_any_neighbour(sphere):
    # icosphere(1) has edges of about 0.6; at t = 1e-6 the cut-off radius sqrt(4 t ln 1e8) is
    # about 0.009: no vertex has a neighbour and every row of the operator would vanish.
    with pytest.raises(OperatorError, match="leaves 42 vertices .* without a neighbour"):
        ng.laplacian(sphere, "belkin", t=1e-6)


class _TensorLike:
    """What torch and JAX arrays offer NumPy: ``__array__`` and nothing else it knows."""

    def __init__(self, array):
        self._array = np.asarray(array)

    def __array__(self, dtype=None, copy=None):
        return self._array if dtype is None else self._array.astype(dtype)


class _Opaque:
    """An object NumPy cannot read as numbers."""


def test_array_likes_are_read_as_their_arrays(sphere):
    mesh = ng.Mesh(_TensorLike(sphere.vertices), _TensorLike(sphere.faces))
    assert np.array_equal(mesh.faces, sphere.faces) and mesh.faces.dtype == np.int64
    values = sphere.vertices[:, 2] + 0.1
    expected = ng.nodal_domains(sphere, values=values)
    got = ng.nodal_domains(sphere, values=_TensorLike(values))
    assert got.n_domains == expected.n_domains == 2
    assert np.array_equal(got.face_labels, expected.face_labels)


def test_opaque_objects_are_refused(sphere):
    with pytest.raises(MeshError, match="vertices are not numeric|vertices must have shape"):
        ng.Mesh(_Opaque(), sphere.faces)
    with pytest.raises(NodalError, match="real numeric array of shape .* got _Opaque"):
        ng.nodal_domains(sphere, values=_Opaque())


def test_nan_in_a_spectrum(spectrum):
    import dataclasses

    vectors = np.array(spectrum.eigenvectors)
    vectors[3, 1] = np.nan
    broken = dataclasses.replace(spectrum, eigenvectors=vectors)
    with pytest.raises(
        NodalError, match=r"eigenfunction 2 is NaN or infinite at 1 DOFs, e\.g\. \[3\]"
    ):
        ng.nodal_domains(broken, 2)
    assert ng.nodal_domains(broken, 3).n_domains == 2  # the other columns are fine


def test_demo_output_folder_that_is_a_file(tmp_path, capsys):
    from nodalgraph.demo import main

    a_file = tmp_path / "out"
    a_file.write_text("")
    # argparse's usage status, before any eigensolve, and one line.
    assert main(["--out", str(a_file), "--shape", "sphere"]) == 2
    assert capsys.readouterr().err.endswith(
        f"argument --out: {a_file} is a file, not a folder (see nodalgraph-demo --help)\n"
    )
