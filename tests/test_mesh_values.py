"""Mesh as a value: read-only arrays, copies, orientation and genus, hostile arrays, scale."""

from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest

import nodalgraph as ng
from nodalgraph.errors import MeshError, MeshWarning

TETRA_V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
TETRA_F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])


def quiet(vertices, faces):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MeshWarning)
        return ng.Mesh(vertices, faces)


def public_arrays(mesh: ng.Mesh) -> dict[str, np.ndarray]:
    """Every array a Mesh exposes: attributes, list items and the fields of returned values."""
    found = {}
    for name in dir(mesh):
        if name.startswith("_"):
            continue
        value = getattr(mesh, name)
        if isinstance(value, np.ndarray):
            found[name] = value
        elif isinstance(value, list):
            found.update({f"{name}[{i}]": a for i, a in enumerate(value) if hasattr(a, "flags")})
        elif dataclasses.is_dataclass(value) and not isinstance(value, type):
            for field in dataclasses.fields(value):
                item = getattr(value, field.name)
                if isinstance(item, np.ndarray):
                    found[f"{name}.{field.name}"] = item
    return found


@pytest.mark.parametrize(
    "make",
    [lambda: ng.icosphere(1), lambda: ng.rectangle(1.0, 1.0, 3, 2)],
    ids=["icosphere", "rectangle"],
)
def test_every_array_attribute_is_read_only(make):
    mesh = make()
    arrays = public_arrays(mesh)
    expected = {
        "vertices", "faces", "face_areas", "face_normals", "edges", "face_edges",
        "edge_face_counts", "edge_faces", "edge_opposite_vertices", "edge_lengths",
        "boundary_edges", "boundary_edge_indices", "boundary_vertices", "misoriented_edges",
        "vertex_components", "vertex_neighbors.offsets", "vertex_neighbors.neighbors",
        "vertex_neighbors.faces", "vertex_neighbors.closed",
    }  # fmt: skip
    assert expected <= set(arrays)
    for name, array in arrays.items():
        assert not array.flags.writeable, name
        if array.size:
            with pytest.raises(ValueError, match="read-only"):
                array.ravel()[:1] = array.ravel()[:1]
        with pytest.raises(ValueError):
            array.setflags(write=True)


def test_the_callers_arrays_are_copied():
    v, f = TETRA_V.copy(), TETRA_F.copy()
    mesh = ng.Mesh(v, f)
    v[:] = 7.0
    f[0] = [3, 2, 1]
    assert np.array_equal(mesh.vertices, TETRA_V) and np.array_equal(mesh.faces, TETRA_F)
    v64 = np.ascontiguousarray(TETRA_V)
    assert not np.shares_memory(ng.Mesh(v64, TETRA_F).vertices, v64)


# ---------------------------------------------------------------------------------------------
# Orientation and genus


def moebius_strip(n: int = 12):
    """A triangulated Moebius strip: n quads along the circle, the last one glued twisted."""
    t = 2 * np.pi * np.arange(n) / n
    rows = []
    for s in (-0.3, 0.3):
        rows.append(
            np.column_stack(
                [
                    (1 + s * np.cos(t / 2)) * np.cos(t),
                    (1 + s * np.cos(t / 2)) * np.sin(t),
                    s * np.sin(t / 2),
                ]
            )
        )
    vertices = np.vstack(rows)
    i = np.arange(n)
    a, b = i, n + i
    c = np.where(i + 1 < n, i + 1, n)  # the twist: the bottom edge meets the top one
    d = np.where(i + 1 < n, n + i + 1, 0)
    faces = np.concatenate([np.column_stack([a, c, b]), np.column_stack([b, c, d])])
    return vertices, faces


def test_moebius_strip_is_non_orientable_with_one_cross_cap():
    mesh = quiet(*moebius_strip())
    assert not mesh.is_orientable and not mesh.is_consistently_oriented
    assert mesh.euler_characteristic == 0 and len(mesh.boundary_loops) == 1
    assert mesh.genus == 1 and "orientable=False" in repr(mesh)
    # No repair exists: clean_mesh leaves the faces alone.
    v, f, report = ng.clean_mesh(*moebius_strip())
    assert report.flipped_faces == 0 and np.array_equal(f, moebius_strip()[1])


def test_moebius_strip_is_not_warned_about_orientation():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ng.Mesh(*moebius_strip())
    assert not [w for w in caught if "oriented" in str(w.message)]


def klein_bottle(n: int = 16, m: int = 8):
    """A Klein bottle as a grid on the square with the two sides glued, one of them reversed."""
    u, w = np.meshgrid(np.arange(n), np.arange(m), indexing="ij")
    index = u * m + w
    # An immersion in R^4 projected to R^3 would self-intersect; positions only need to give
    # non-degenerate triangles, so use a generic embedding of the grid's vertices.
    rng = np.random.default_rng(0)
    vertices = rng.normal(size=(n * m, 3))

    def vid(a, b):
        wrapped = a // n
        a, b = a % n, np.where(wrapped % 2 == 1, (m - b) % m, b % m)
        return index[a, b]

    a, b = u.ravel(), w.ravel()
    v00, v10, v01, v11 = vid(a, b), vid(a + 1, b), vid(a, b + 1), vid(a + 1, b + 1)
    faces = np.concatenate([np.column_stack([v00, v10, v11]), np.column_stack([v00, v11, v01])])
    return vertices, faces


def test_klein_bottle_has_two_cross_caps():
    mesh = quiet(*klein_bottle())
    assert mesh.is_closed and not mesh.is_orientable
    assert mesh.euler_characteristic == 0 and mesh.genus == 2


def test_a_flipped_face_on_a_sphere_is_warned_and_repaired():
    sphere = ng.icosphere(2)
    faces = np.array(sphere.faces)
    faces[17] = faces[17, ::-1]
    with pytest.warns(
        MeshWarning, match=r"3 edges are traversed the same way.* 1 faces \(at faces \[17\]\)"
    ):
        mesh = ng.Mesh(sphere.vertices, faces)
    assert mesh.is_orientable and not mesh.is_consistently_oriented and mesh.genus == 0
    assert mesh.misoriented_edges.shape[0] == 3
    v, f, report = ng.clean_mesh(sphere.vertices, faces)
    assert report.flipped_faces == 1 and "flipped 1 faces" in str(report)
    assert np.array_equal(f, sphere.faces) and np.array_equal(v, sphere.vertices)


def test_the_larger_area_keeps_its_winding():
    sphere = ng.icosphere(2)
    flipped = np.array(sphere.faces)[:, ::-1]
    flipped[5] = sphere.faces[5]  # one face keeps the outward winding, the rest point inward
    _, f, report = ng.clean_mesh(sphere.vertices, flipped)
    assert report.flipped_faces == 1 and np.array_equal(f, sphere.faces[:, ::-1])


def test_each_component_is_oriented_on_its_own():
    v = np.vstack([TETRA_V, TETRA_V + 3.0])
    f = np.vstack([TETRA_F, TETRA_F[:, ::-1] + 4])
    f[0] = f[0, ::-1]
    f[6] = f[6, ::-1]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MeshWarning)
        _, fixed, report = ng.clean_mesh(v, f)
        mesh = ng.Mesh(v, fixed)
    assert report.flipped_faces == 2 and mesh.is_consistently_oriented
    assert np.array_equal(fixed[:4], TETRA_F) and np.array_equal(fixed[4:], TETRA_F[:, ::-1] + 4)


def test_repair_orients_horse5(shared):
    with pytest.warns(MeshWarning, match="flipped 108 faces"):
        horse = ng.load_mesh(shared("models", "defective", "horse5.off"), repair=True)
    assert horse.is_consistently_oriented and horse.genus == 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MeshWarning)
        raw = ng.load_mesh(shared("models", "defective", "horse5.off"))
    changed = np.flatnonzero((raw.faces != horse.faces).any(axis=1))
    assert changed.size == 108
    assert np.array_equal(horse.faces[changed], raw.faces[changed][:, ::-1])
    # The signed volume is positive: the outward majority kept its winding.
    p = horse.vertices[horse.faces]
    assert np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() > 0


@pytest.mark.parametrize(
    ("name", "orientable", "genus"),
    [("moebius.obj", False, 1), ("eight.open.off", True, 0), ("featuretype.STL", True, 0)],
)
def test_defective_models_orientation(shared, name, orientable, genus):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", MeshWarning)
        mesh = ng.load_mesh(shared("models", "defective", name))
    assert mesh.is_orientable == orientable and mesh.genus == genus


# ---------------------------------------------------------------------------------------------
# Hostile arrays


@pytest.mark.parametrize(
    ("vertices", "faces", "match"),
    [
        (TETRA_V.astype(str), TETRA_F, r"vertices are not numeric: .* got an array of strings"),
        (TETRA_V, TETRA_F.astype(str), r"faces are not numeric: .* got an array of strings"),
        (TETRA_V.astype(object), TETRA_F, r"vertices are not numeric: .* Python objects"),
        (TETRA_V, TETRA_F.astype(object), r"faces are not numeric: .* Python objects"),
        (TETRA_V, [[0, 2, 1], [0, 1], [0, 3, 2]], r"faces are not numeric: .* rectangular"),
        (TETRA_V + 0j, TETRA_F, "vertices must be real coordinates, got complex"),
        (TETRA_V, TETRA_F + 0j, "faces must be real indices, got complex"),
        (TETRA_V > 0, TETRA_F, r"vertices are not numeric: .* booleans"),
        (TETRA_V, TETRA_F > 0, r"faces are not numeric: .* booleans"),
        (TETRA_V, np.array(TETRA_F, dtype="datetime64[s]"), "faces are not numeric"),
        (TETRA_V.tolist(), TETRA_F.tolist() + [[0, 1, 2.5]], r"integers, got \[0\.0, 1\.0, 2\.5\]"),
        (TETRA_V, TETRA_F.astype(np.uint64) + np.uint64(2**63), r"outside \[0, 3\]"),
        (TETRA_V, TETRA_F.astype(float) * 1e300, r"outside \[0, 3\]"),
        (TETRA_V, np.where(TETRA_F == 3, np.inf, TETRA_F), "face indices must be integers"),
        (np.ma.masked_array(TETRA_V, TETRA_V > 0.5), TETRA_F, "vertices is a masked array with 3"),
        (TETRA_V, np.ma.masked_array(TETRA_F, TETRA_F == 3), "faces is a masked array with 3"),
    ],
)  # fmt: skip
def test_hostile_arrays_name_the_argument(vertices, faces, match):
    with pytest.raises(MeshError, match=match):
        ng.Mesh(vertices, faces, name="tetra")


def test_masked_arrays_without_masked_entries_are_their_data():
    mesh = ng.Mesh(np.ma.masked_array(TETRA_V), np.ma.masked_array(TETRA_F, mask=False))
    assert type(mesh.vertices) is np.ndarray and np.array_equal(mesh.vertices, TETRA_V)


@pytest.mark.parametrize("dtype", [np.int8, np.uint8, np.int16, np.uint32, np.float32, np.float16])
def test_small_numeric_dtypes_are_converted(dtype):
    mesh = ng.Mesh(
        TETRA_V.astype(dtype) if dtype in (np.float32, np.float16) else TETRA_V,
        TETRA_F.astype(dtype),
    )
    assert mesh.vertices.dtype == np.float64 and mesh.faces.dtype == np.int64
    assert np.array_equal(mesh.faces, TETRA_F)


def test_name_must_be_a_string():
    with pytest.raises(MeshError, match="name must be a str"):
        ng.Mesh(TETRA_V, TETRA_F, name=3)


@pytest.mark.parametrize("flip", [False, True])
def test_duplicate_faces_are_an_error_and_repair_drops_them(flip):
    copy = TETRA_F[2, ::-1] if flip else TETRA_F[2]
    faces = np.vstack([TETRA_F, copy])
    with pytest.raises(
        MeshError,
        match=r"1 faces repeat the corners of an earlier face .* \[4\] \(face 4 repeats face 2",
    ):
        ng.Mesh(TETRA_V, faces)
    _, f, report = ng.clean_mesh(TETRA_V, faces)
    assert report.dropped_duplicate_faces == 1 and np.array_equal(f, TETRA_F)


def test_two_triangles_back_to_back_are_not_a_sphere():
    with pytest.raises(MeshError, match="repeat the corners of an earlier face"):
        ng.Mesh(TETRA_V[:3], [[0, 1, 2], [0, 2, 1]])


# ---------------------------------------------------------------------------------------------
# Scale


@pytest.mark.parametrize("scale", [1e80, 1e-60, 1e150, 1e-140])
def test_extreme_but_representable_scales_are_accepted(scale):
    mesh = ng.Mesh(ng.icosphere(1).vertices * scale, ng.icosphere(1).faces)
    unit = ng.icosphere(1)
    # Areas scale exactly as s^2 up to one rounding of the product.
    assert np.allclose(mesh.face_areas / scale**2, unit.face_areas, rtol=1e-14)
    assert mesh.genus == 0 and mesh.is_consistently_oriented


@pytest.mark.parametrize(
    ("scale", "match"),
    [(1e160, "face areas overflow double precision"), (1e-160, "face areas underflow")],
)
def test_scales_whose_areas_leave_double_precision_are_refused(scale, match):
    with pytest.raises(MeshError, match=match + r".*rescale the vertices"):
        ng.Mesh(ng.icosphere(1).vertices * scale, ng.icosphere(1).faces, name="sphere")
