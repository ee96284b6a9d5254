"""The built-in synthetic collection: valid meshes of the right topology, balanced, seeded."""

from __future__ import annotations

import csv
import hashlib
import os
import subprocess
import sys
import warnings

import numpy as np
import pytest

import nodalgraph as ng
from nodalgraph.synthetic import (
    SyntheticCollection,
    synthetic_classes,
    synthetic_collection,
    synthetic_shape,
    write_collection,
)

#: Genus of each family, stated independently of the code: handles counted by construction.
GENUS = {
    "torus": 1,
    "double_torus": 2,
    "triple_torus": 3,
    "cup": 1,
    "ellipsoid": 0,
    "blob": 0,
    "capsule": 0,
    "one_protrusion": 0,
    "two_protrusions": 0,
    "biped": 0,
    "quadruped": 0,
    "starfish": 0,
}

N_PER_CLASS = 4


def _digest(mesh: ng.Mesh) -> str:
    return hashlib.sha256(mesh.vertices.tobytes() + mesh.faces.tobytes()).hexdigest()


@pytest.fixture(scope="module")
def collection() -> SyntheticCollection:
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # building must not warn either
        return synthetic_collection(N_PER_CLASS, random_state=0)


def test_families_are_listed_with_descriptions():
    classes = synthetic_classes()
    assert set(classes) == set(GENUS)
    assert all(isinstance(text, str) and text for text in classes.values())


def test_every_mesh_is_closed_manifold_one_piece_without_warnings(collection):
    assert len(collection) == N_PER_CLASS * len(GENUS)
    for mesh in collection.meshes:
        # Rebuilding from the raw arrays re-runs the whole validation (manifold edges and
        # vertices, no degenerate or unused element); any MeshWarning (seams, several
        # components) becomes an error here.
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            again = ng.Mesh(np.array(mesh.vertices), np.array(mesh.faces), name=mesh.name)
        assert again.is_closed, mesh.name
        assert again.n_components == 1, mesh.name
        assert np.all(again.edge_face_counts == 2), mesh.name
        # chi = V - E + F = 2 - 2g on a closed orientable surface (Euler-Poincare).
        assert again.euler_characteristic % 2 == 0, mesh.name


def test_genus_per_family(collection):
    for mesh, class_name in zip(collection.meshes, collection.model_classes, strict=True):
        assert mesh.genus == GENUS[class_name], (mesh.name, mesh.genus)


def test_orientation_is_consistent_and_outward(collection):
    for mesh in collection.meshes:
        assert mesh.misoriented_edges.shape[0] == 0, mesh.name
        # Divergence theorem: the signed volume sum(p0 . (p1 x p2)) / 6 is the enclosed
        # volume, positive exactly when the normals point outwards.
        p = mesh.vertices[mesh.faces]
        volume = np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6.0
        assert volume > 0, mesh.name


def test_no_needle_triangles(collection):
    for mesh in collection.meshes:
        p = mesh.vertices[mesh.faces]
        angles = []
        for i in range(3):
            a, b = p[:, (i + 1) % 3] - p[:, i], p[:, (i + 2) % 3] - p[:, i]
            cosine = np.einsum("ij,ij->i", a, b) / np.linalg.norm(a, axis=1)
            angles.append(np.arccos(np.clip(cosine / np.linalg.norm(b, axis=1), -1, 1)))
        # Values within h/10 of 0 are pushed to h/10, so every marching-cubes vertex lies at
        # least ~h/16 from a grid node: measured smallest angle 4.8 degrees over 1,200 models;
        # without the push it is below 0.1 degree on every model.
        assert np.degrees(np.min(angles)) > 3.0, mesh.name


def test_classes_are_balanced_and_ids_unique(collection):
    counts = np.bincount(collection.labels, minlength=len(collection.class_names))
    assert np.all(counts == N_PER_CLASS)
    assert collection.class_names == tuple(synthetic_classes())
    assert len(set(collection.model_ids)) == len(collection)
    assert collection.model_ids == tuple(m.name for m in collection.meshes)
    for model_id, class_name in zip(collection.model_ids, collection.model_classes, strict=True):
        assert model_id.rsplit("_", 1)[0] == class_name


def test_vertex_counts_in_the_aimed_range(collection):
    counts = np.array([m.n_vertices for m in collection.meshes])
    # Targets are drawn in [0.65, 1.35] x 2000 = [1300, 2700]; the area estimate behind the
    # grid spacing is a node count, good to ~20%, and thin families are refined further.
    assert counts.min() >= 900 and counts.max() <= 4000, (counts.min(), counts.max())


def test_within_class_variation_is_real(collection):
    for label, class_name in enumerate(collection.class_names):
        meshes = [
            m for m, k in zip(collection.meshes, collection.labels, strict=True) if k == label
        ]
        vertex_counts = {m.n_vertices for m in meshes}
        assert len(vertex_counts) == len(meshes), class_name  # a different tessellation each
        # Proportions and scale vary: areas differ by more than discretisation noise (a few %).
        areas = np.array([m.area for m in meshes])
        assert areas.max() / areas.min() > 1.1, (class_name, areas)
        # Pose varies: the principal axes of inertia point in different directions.
        axes = []
        for m in meshes:
            centred = m.vertices - m.vertices.mean(axis=0)
            axes.append(np.linalg.eigh(centred.T @ centred)[1][:, -1])
        cosines = np.abs(np.array(axes) @ np.array(axes).T)[np.triu_indices(len(meshes), 1)]
        assert cosines.min() < 0.95, class_name


def test_same_seed_same_bytes_and_shape_equals_collection_member(collection):
    for class_name in ("double_torus", "biped", "cup"):
        index = 2
        position = collection.model_ids.index(f"{class_name}_{index:03d}")
        mesh = synthetic_shape(class_name, 0, index=index)
        assert _digest(mesh) == _digest(collection.meshes[position])
        assert mesh.vertices.dtype == np.float64 and mesh.faces.dtype == np.int64


def test_a_model_does_not_depend_on_the_other_classes(collection):
    alone = synthetic_collection(1, random_state=0, classes=["starfish", "torus"])
    assert alone.class_names == ("starfish", "torus")
    for mesh in alone.meshes:
        assert _digest(mesh) == _digest(collection.meshes[collection.model_ids.index(mesh.name)])


def test_same_seed_same_bytes_in_another_process(collection):
    names = ["triple_torus_001", "quadruped_003", "blob_000"]
    code = (
        "import hashlib\n"
        "from nodalgraph.synthetic import synthetic_shape\n"
        f"for name in {names!r}:\n"
        "    c, i = name.rsplit('_', 1)\n"
        "    m = synthetic_shape(c, 0, index=int(i))\n"
        "    print(hashlib.sha256(m.vertices.tobytes() + m.faces.tobytes()).hexdigest())\n"
    )
    # Another thread count too: nothing may depend on how BLAS splits its work.
    env = dict(os.environ, OMP_NUM_THREADS="2", OPENBLAS_NUM_THREADS="2")
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, env=env
    ).stdout.split()
    expected = [_digest(collection.meshes[collection.model_ids.index(n)]) for n in names]
    assert out == expected


def test_different_seed_different_meshes(collection):
    other = synthetic_shape("torus", 1, index=0)
    same_class = collection.meshes[collection.model_ids.index("torus_000")]
    assert _digest(other) != _digest(same_class)
    assert other.n_vertices != same_class.n_vertices or not np.array_equal(
        other.vertices, same_class.vertices
    )
    # Neighbouring indices of one seed differ too (no seed arithmetic overlap: seed 1 index 0
    # is not seed 0 index 1).
    assert _digest(other) != _digest(collection.meshes[collection.model_ids.index("torus_001")])


def test_seed_is_recorded_when_drawn():
    col = synthetic_collection(1, random_state=None, classes=["ellipsoid"])
    again = synthetic_collection(1, random_state=col.random_state, classes=["ellipsoid"])
    assert _digest(col.meshes[0]) == _digest(again.meshes[0])
    # A Generator is consumed for one seed, recorded likewise.
    col = synthetic_collection(1, random_state=np.random.default_rng(3), classes=["ellipsoid"])
    again = synthetic_collection(1, random_state=col.random_state, classes=["ellipsoid"])
    assert _digest(col.meshes[0]) == _digest(again.meshes[0])


def test_resolution_changes_vertex_counts():
    coarse = synthetic_shape("ellipsoid", 3, resolution=800)
    fine = synthetic_shape("ellipsoid", 3, resolution=6000)
    # Targets: [0.65, 1.35] x resolution, so at most 1080 against at least 3900 (same draw: the
    # ratio of targets is 7.5, the vertex counts follow within the area estimate's error).
    assert fine.n_vertices > 4 * coarse.n_vertices
    assert fine.genus == coarse.genus == 0


@pytest.mark.parametrize("file_format", ["off", "ply"])
def test_write_collection_round_trips(tmp_path, file_format):
    col = synthetic_collection(2, random_state=5, classes=["cup", "capsule"])
    labels = write_collection(col, tmp_path / "synthetic", file_format=file_format)
    assert labels == tmp_path / "synthetic" / "labels.csv"
    with labels.open(newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert [r["model_id"] for r in rows] == list(col.model_ids)
    assert [r["class_name"] for r in rows] == list(col.model_classes)
    assert list(rows[0]) == ["model_id", "file", "class_name"]
    for row, mesh in zip(rows, col.meshes, strict=True):
        assert row["file"] == f"meshes/{row['model_id']}.{file_format}"
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            loaded = ng.load_mesh(labels.parent / row["file"])
        np.testing.assert_array_equal(loaded.faces, mesh.faces)
        # trimesh writes binary PLY in float32 (round to nearest: relative error <= 2**-24) and
        # OFF with 10 decimals (absolute error <= 5e-11).
        rtol, atol = (2.0**-24, 0.0) if file_format == "ply" else (0.0, 5e-11)
        np.testing.assert_allclose(loaded.vertices, mesh.vertices, rtol=rtol, atol=atol)
        assert loaded.genus == mesh.genus
    # Writing again gives the same bytes (content hashes of an index built on it stay valid).
    before = {p.name: p.read_bytes() for p in (labels.parent / "meshes").iterdir()}
    write_collection(col, tmp_path / "synthetic", file_format=file_format)
    assert {p.name: p.read_bytes() for p in (labels.parent / "meshes").iterdir()} == before


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: synthetic_shape("dodecahedron"), "unknown synthetic class 'dodecahedron'"),
        (lambda: synthetic_collection(classes=["torus", "bogus"]), "unknown synthetic class"),
        (lambda: synthetic_collection(classes="torus"), "sequence of class names"),
        (lambda: synthetic_collection(classes=[]), "empty"),
        (lambda: synthetic_collection(classes=["torus", "torus"]), "repeated"),
        (lambda: synthetic_collection(0), "n_per_class: expected an int >= 1, got 0"),
        (lambda: synthetic_collection(2.5), "n_per_class"),
        (lambda: synthetic_shape("torus", -1), "random_state: must be >= 0"),
        (lambda: synthetic_shape("torus", "0"), "random_state"),
        (lambda: synthetic_shape("torus", index=-2), "index"),
        (lambda: synthetic_shape("torus", resolution=100), "resolution: must be >= 500"),
        (lambda: write_collection([], "/tmp/never"), "expected a SyntheticCollection"),
        (lambda: synthetic_shape("torus", resolution=10**9), "resolution: must be <= 100000"),
        (lambda: synthetic_shape("torus", resolution=np.int64(10**18)), "must be <= 100000"),
        (lambda: synthetic_shape("torus", resolution=np.uint8(200)), "must be >= 500 .* got 200"),
        (lambda: synthetic_shape("torus", index=np.bool_(True)), "index: expected an int"),
        (lambda: synthetic_shape("torus", resolution=True), "resolution: expected an int"),
        (
            lambda: synthetic_collection(10**9),
            r"n_per_class: 1000000000 models of 12 classes .* \(limit 50000000\)",
        ),
        (lambda: synthetic_collection(np.int8(-3)), "n_per_class: expected an int >= 1, got -3"),
    ],
)
def test_bad_arguments_raise_clear_errors(call, message):
    with pytest.raises(ng.MeshError, match=message):
        call()


def test_bad_file_format(tmp_path, collection):
    for file_format in ("stl", ["off"], None):
        with pytest.raises(ng.MeshError, match="file_format"):
            write_collection(collection, tmp_path, file_format=file_format)
    assert not (tmp_path / "meshes").exists()


def test_bad_folder(tmp_path, collection):
    with pytest.raises(ng.MeshError, match="folder: expected a str or os.PathLike .* got NoneType"):
        write_collection(collection, None)
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    with pytest.raises(ng.MeshError, match="folder: cannot write the collection into .*a_file"):
        write_collection(collection, a_file / "collection")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file"]


def test_numpy_integers_are_their_values():
    plain = synthetic_shape("capsule", 3, index=1, resolution=600)
    numpy = synthetic_shape("capsule", np.uint64(3), index=np.int8(1), resolution=np.int32(600))
    assert numpy.name == plain.name == "capsule_001"
    assert np.array_equal(numpy.vertices, plain.vertices)
    assert np.array_equal(numpy.faces, plain.faces)


def test_picture_of_one_model_per_class(tmp_path, collection):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pictures = []
    for label, class_name in enumerate(collection.class_names):
        mesh = collection.meshes[int(np.flatnonzero(collection.labels == label)[0])]
        # Undo the random pose for the picture: principal axes to x, y, z (longest first), so
        # that the view from above shows a torus's holes and a figure's limbs.
        centred = mesh.vertices - mesh.vertices.mean(axis=0)
        axes = np.linalg.eigh(centred.T @ centred)[1][:, ::-1]
        upright = ng.Mesh(centred @ axes, mesh.faces, name=mesh.name)
        height = upright.vertices[:, 2]
        path = ng.render_functions(
            upright,
            height,
            tmp_path / f"{class_name}.png",
            titles=[f"{class_name} ({mesh.n_vertices} vertices)"],
            view=(55, -60),
            size=2.5,
        )
        pictures.append(plt.imread(path))
    columns = 4
    rows = -(-len(pictures) // columns)
    fig, axes = plt.subplots(rows, columns, figsize=(2.5 * columns, 2.5 * rows))
    for ax in axes.ravel():
        ax.set_axis_off()
    for ax, picture in zip(axes.ravel(), pictures, strict=False):
        ax.imshow(picture)
    grid = tmp_path / "synthetic_classes.png"
    fig.savefig(grid, dpi=80)
    plt.close(fig)
    image = plt.imread(grid)
    assert image.shape[0] > 300 and image.shape[1] > 600
    # Not blank: the shapes cover a fair part of the picture with coloured pixels.
    assert np.mean(np.abs(image[..., :3] - 1.0).sum(axis=-1) > 0.1) > 0.05
