"""Meshes: validation errors, repairs, loading every format, and the real defective meshes."""

from __future__ import annotations

import gzip
import warnings

import numpy as np
import pytest
import trimesh

import nodalgraph as ng
from nodalgraph.errors import MeshError, MeshWarning

TETRA_V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
TETRA_F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])


def strict_mesh(vertices, faces, **kwargs):
    """Build a Mesh and fail on any warning."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return ng.Mesh(vertices, faces, **kwargs)


def test_tetrahedron_topology():
    mesh = strict_mesh(TETRA_V, TETRA_F)
    assert (mesh.n_vertices, mesh.n_edges, mesh.n_faces) == (4, 6, 4)
    assert mesh.is_closed and mesh.euler_characteristic == 2 and mesh.genus == 0
    assert mesh.misoriented_edges.shape[0] == 0
    # Three right triangles of legs 1 and one equilateral of side sqrt(2).
    assert mesh.area == pytest.approx(1.5 + np.sqrt(3) / 2, rel=1e-15)


def test_arrays_are_read_only_and_copied():
    v = TETRA_V.copy()
    mesh = strict_mesh(v, TETRA_F)
    v[0, 0] = 5.0
    assert mesh.vertices[0, 0] == 0.0
    with pytest.raises(ValueError):
        mesh.vertices[0, 0] = 1.0


@pytest.mark.parametrize(
    ("vertices", "faces", "match"),
    [
        (TETRA_V[:, :2], TETRA_F, r"vertices must have shape \(n_vertices, 3\)"),
        (TETRA_V, TETRA_F[:, :2], r"faces must have shape \(n_faces, 3\)"),
        (TETRA_V, TETRA_F + 0.5, "face indices must be integers"),
        (TETRA_V[:2], TETRA_F[:0], "at least 3 vertices and 1 face"),
        ([["a", "b", "c"]] * 4, TETRA_F, "vertices are not numeric: .* got an array of strings"),
    ],
)
def test_malformed_arrays(vertices, faces, match):
    with pytest.raises(MeshError, match=match):
        ng.Mesh(vertices, faces)


def test_non_finite_coordinates():
    v = TETRA_V.copy()
    v[2, 1] = np.nan
    v[3, 0] = np.inf
    with pytest.raises(
        MeshError, match=r"2 vertices have NaN or infinite coordinates, at vertices \[2, 3\]"
    ):
        ng.Mesh(v, TETRA_F, name="tetra.off")


def test_name_is_quoted():
    f = TETRA_F.copy()
    f[1, 2] = 9
    with pytest.raises(
        MeshError,
        match=r"^tetra\.off: 1 faces have vertex indices outside \[0, 3\], at faces \[1\]",
    ):
        ng.Mesh(TETRA_V, f, name="tetra.off")


def test_negative_index():
    f = TETRA_F.copy()
    f[0, 0] = -1
    with pytest.raises(MeshError, match="outside"):
        ng.Mesh(TETRA_V, f)


def test_face_repeating_a_vertex():
    f = np.vstack([TETRA_F, [[1, 1, 2]]])
    with pytest.raises(MeshError, match=r"1 faces repeat a vertex index, at faces \[4\]"):
        ng.Mesh(TETRA_V, f)


def test_zero_area_face():
    v = np.vstack([TETRA_V, [[0.5, 0.5, 0.0]]])  # on the segment from vertex 1 to vertex 2
    f = np.vstack([TETRA_F, [[1, 2, 4]]])
    with pytest.raises(MeshError, match=r"1 faces have zero area .* at faces \[4\]"):
        ng.Mesh(v, f)


def test_unreferenced_vertex():
    v = np.vstack([TETRA_V, [[5.0, 5.0, 5.0]]])
    with pytest.raises(MeshError, match=r"1 vertices are used by no face, at vertices \[4\]"):
        ng.Mesh(v, TETRA_F)


def test_non_manifold_edge():
    # Three triangles on the edge (0, 1).
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]], dtype=float)
    f = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    with pytest.raises(MeshError, match=r"1 non-manifold edges .* at edges \[\[0, 1\]\]"):
        ng.Mesh(v, f)


def test_non_manifold_vertex_bowtie():
    # Two triangles touching at vertex 0 only.
    v = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [-1, 0, 0], [-1, -1, 0]], dtype=float)
    f = np.array([[0, 1, 2], [0, 3, 4]])
    with pytest.raises(MeshError, match=r"1 non-manifold vertices .* at vertices \[0\]"):
        ng.Mesh(v, f)


def test_two_tetrahedra_sharing_a_vertex_is_non_manifold():
    v = np.vstack([TETRA_V, -TETRA_V[1:]])
    f = np.vstack([TETRA_F, np.where(TETRA_F == 0, 0, TETRA_F + 3)])
    with pytest.raises(MeshError, match=r"1 non-manifold vertices .* \[0\]"):
        ng.Mesh(v, f)


def test_duplicate_positions_warn_and_merge():
    # Two triangles of a square whose shared edge uses distinct vertices: a seam.
    v = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=float)
    f = np.array([[0, 1, 2], [3, 4, 5]])
    with pytest.warns(MeshWarning) as record:
        seam = ng.Mesh(v, f)
    messages = [str(w.message) for w in record]
    assert any("2 vertices repeat the position" in m and "[3, 4]" in m for m in messages)
    assert any("2 connected components" in m for m in messages)
    assert len(seam.boundary_loops) == 2
    v2, f2, report = ng.clean_mesh(v, f)
    assert report.merged_vertices == 2
    square = strict_mesh(v2, f2)
    assert square.n_vertices == 4 and len(square.boundary_loops) == 1
    assert square.boundary_edges.shape[0] == 4


def test_components_warn():
    v = np.vstack([TETRA_V, TETRA_V + 3.0])
    f = np.vstack([TETRA_F, TETRA_F + 4])
    with pytest.warns(MeshWarning, match="2 connected components"):
        mesh = ng.Mesh(v, f)
    assert mesh.n_components == 2
    assert mesh.euler_characteristic == 4 and mesh.genus == 0


def test_boundary_of_rectangle():
    mesh = ng.rectangle(1.0, 2.0, 4, 6)
    assert mesh.boundary_edges.shape[0] == 2 * (4 + 6)
    (loop,) = mesh.boundary_loops
    assert loop.size == 20
    # Walking order: consecutive loop vertices are joined by a boundary edge.
    pairs = np.sort(np.stack([loop, np.roll(loop, -1)], axis=1), axis=1)
    assert {tuple(p) for p in pairs.tolist()} == {tuple(e) for e in mesh.boundary_edges.tolist()}
    assert mesh.euler_characteristic == 1
    # 48 face areas summed: about 48 roundings of 1.1e-16 each at most, below 1e-14.
    assert mesh.area == pytest.approx(2.0, rel=1e-14)


def test_clean_mesh_counts():
    v = np.vstack([TETRA_V, TETRA_V[:1], [[7.0, 7.0, 7.0]]])
    f = np.vstack([TETRA_F, TETRA_F[:1], [[0, 4, 1]]])  # duplicate face; face merged to (0,0,1)
    v2, f2, report = ng.clean_mesh(v, f)
    assert (report.merged_vertices, report.dropped_unreferenced) == (1, 1)
    assert (report.dropped_degenerate_faces, report.dropped_duplicate_faces) == (1, 1)
    strict_mesh(v2, f2)
    assert "merged 1 duplicate vertices" in str(report)


def test_clean_mesh_cannot_fix_nan():
    v = TETRA_V.copy()
    v[0, 0] = np.nan
    with pytest.raises(MeshError, match="no repair exists"):
        ng.clean_mesh(v, TETRA_F)


def test_from_and_to_trimesh():
    tm = trimesh.creation.icosphere(2)
    mesh = ng.Mesh.from_trimesh(tm)
    assert np.array_equal(mesh.faces, tm.faces)
    back = mesh.to_trimesh()
    assert back.is_watertight and np.allclose(back.vertices, tm.vertices)


@pytest.mark.parametrize("suffix", ["off", "obj", "ply", "stl"])
@pytest.mark.parametrize("compress", [False, True])
def test_load_every_format(tmp_path, suffix, compress):
    tm = trimesh.creation.icosphere(2)
    data = tm.export(file_type=suffix)
    data = data.encode() if isinstance(data, str) else data
    path = tmp_path / f"sphere.{suffix}"
    if compress:
        path = path.with_name(path.name + ".gz")
        data = gzip.compress(data)
    path.write_bytes(data)
    if suffix == "stl":
        # STL stores each facet's corners separately: a soup, reported, merged on request.
        with pytest.warns(MeshWarning) as record:
            ng.load_mesh(path)
        assert any("repeat the position" in str(w.message) for w in record)
        with pytest.warns(MeshWarning, match="repaired"):
            mesh = ng.load_mesh(path, repair=True)
    else:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            mesh = ng.load_mesh(path)
    assert mesh.n_vertices == tm.vertices.shape[0] and mesh.n_faces == tm.faces.shape[0]
    assert mesh.is_closed and mesh.genus == 0
    assert mesh.area == pytest.approx(tm.area, rel=1e-6)  # STL stores float32


def test_obj_quads_are_triangulated(tmp_path):
    path = tmp_path / "quad.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n")
    mesh = ng.load_mesh(path)
    assert mesh.n_faces == 2 and mesh.area == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("name", "content", "match"),
    [
        ("missing.off", None, "no such file"),
        ("noformat", b"OFF\n", "without a file suffix"),
        ("garbage.ply", b"this is not a ply file at all", "not a readable PLY"),
        ("bad.off.gz", b"not gzip data", "cannot read the file"),
        ("empty.obj", b"# nothing here\n", "holds no triangles"),
    ],
)
def test_load_errors(tmp_path, name, content, match):
    path = tmp_path / name
    if content is not None:
        path.write_bytes(content)
    with pytest.raises(MeshError, match=match):
        ng.load_mesh(path)


def test_load_off_with_out_of_range_index(tmp_path):
    path = tmp_path / "bad.off"
    path.write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n")
    with pytest.raises(MeshError, match=r"bad\.off: 1 faces have vertex indices outside \[0, 2\]"):
        ng.load_mesh(path)


# The real broken meshes: (file, error or warning without repair, with repair=True).
DEFECTIVE = [
    ("bun_zipper.ply", "1113 vertices are used by no face", None),
    ("bun_zipper_res3.ply", "2 vertices are used by no face", "non-manifold edges"),
    ("truck.obj", "54 non-manifold edges", "54 non-manifold edges"),
    ("teapot.obj", "38 non-manifold vertices", "non-manifold vertices"),
    ("cow.obj", r"1 non-manifold vertices .* \[253\]", r"1 non-manifold vertices .* \[253\]"),
    ("capsule.obj", "200 faces have zero area", None),
    ("eight.open.off", None, None),
    ("horse5.off", None, None),
    ("moebius.obj", None, None),
    ("featuretype.STL", None, None),
]


@pytest.mark.parametrize(("name", "raw_error", "repaired_error"), DEFECTIVE)
def test_defective_meshes(shared, name, raw_error, repaired_error):
    path = shared("models", "defective", name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MeshWarning)
        if raw_error:
            with pytest.raises(MeshError, match=raw_error):
                ng.load_mesh(path)
        else:
            ng.load_mesh(path)
        if repaired_error:
            with pytest.raises(MeshError, match=repaired_error):
                ng.load_mesh(path, repair=True)
        else:
            ng.load_mesh(path, repair=True)


def test_eight_open_reports_its_seams_and_merges_to_genus_two(shared):
    path = shared("models", "defective", "eight.open.off")
    with pytest.warns(MeshWarning, match="48 vertices repeat the position"):
        cut = ng.load_mesh(path)
    assert len(cut.boundary_loops) == 4 and cut.genus == 0
    assert sorted(loop.size for loop in cut.boundary_loops) == [24, 24, 24, 24]
    with pytest.warns(MeshWarning, match="merged 48 duplicate vertices"):
        closed = ng.load_mesh(path, repair=True)
    assert closed.is_closed and closed.genus == 2 and closed.n_vertices == 766


def test_capsule_repair_counts(shared):
    path = shared("models", "defective", "capsule.obj")
    with pytest.warns(MeshWarning, match="merged 250 duplicate vertices.*200 degenerate faces"):
        mesh = ng.load_mesh(path, repair=True)
    assert mesh.is_closed and mesh.genus == 0 and mesh.n_vertices == 5002


def test_bunny_scan_boundary(shared):
    path = shared("models", "defective", "bun_zipper.ply")
    with pytest.warns(MeshWarning, match="dropped 1113 unreferenced"):
        mesh = ng.load_mesh(path, repair=True)
    assert sorted(loop.size for loop in mesh.boundary_loops) == [22, 39, 40, 42, 80]
    assert mesh.boundary_edges.shape[0] == 223 and mesh.genus == 0


def test_orientation_defects_are_reported_not_refused(shared):
    with pytest.warns(MeshWarning, match="36 edges are traversed the same way.* 108 faces"):
        horse = ng.load_mesh(shared("models", "defective", "horse5.off"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        moebius = ng.load_mesh(shared("models", "defective", "moebius.obj"))
    assert horse.misoriented_edges.shape[0] == 36 and horse.is_closed and horse.is_orientable
    assert moebius.misoriented_edges.shape[0] > 0 and len(moebius.boundary_loops) == 1
    assert moebius.euler_characteristic == 0 and not moebius.is_orientable
    # One cross-cap and one boundary loop: chi = 2 - 1 - 1.
    assert moebius.genus == 1


def test_triangle_soup_is_reported(shared):
    path = shared("models", "defective", "featuretype.STL")
    with pytest.warns(MeshWarning) as record:
        soup = ng.load_mesh(path)
    messages = " ".join(str(w.message) for w in record)
    assert "8418 vertices repeat the position" in messages
    assert "3476 connected components" in messages
    assert soup.n_components == 3476


GENUS = {
    "bunny.off": 0,
    "armadillo.obj": 0,
    "spot.ply": 0,
    "homer.obj": 0,
    "kitten.nf20k.off": 1,
    "rocker-arm.obj": 1,
    "double-torus.obj": 2,
    "3holes.off": 3,
    "fertility.off": 4,
}


@pytest.mark.parametrize(("name", "genus"), sorted(GENUS.items()))
def test_closed_models_load_cleanly_with_their_genus(shared, name, genus):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        mesh = ng.load_mesh(shared("models", "closed", name))
    assert mesh.is_closed and mesh.n_components == 1
    assert mesh.genus == genus and mesh.euler_characteristic == 2 - 2 * genus


def test_rectangle_jitter_never_flips_below_a_quarter_and_is_checked_above():
    for seed in range(5):
        mesh = ng.rectangle(1.0, 2.0, 30, 40, jitter=0.249, random_state=seed)
        # Unflipped triangles tile the rectangle exactly: only the rounding of 2,400 face areas
        # (a few 1e-16 relative each, summed pairwise) separates the sum from 2.
        assert mesh.area == pytest.approx(2.0, rel=1e-13)
    with pytest.raises(MeshError, match=r"jitter=0\.45 flipped \d+ triangles"):
        ng.rectangle(1.0, 2.0, 40, 60, jitter=0.45, random_state=0)
    with pytest.raises(MeshError, match=r"jitter must lie in \[0, 0\.5\)"):
        ng.rectangle(jitter=0.5)
