"""Segmentations: per-face labels, composition, overlay, the exact cut, coloured PLY files."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import nodalgraph as ng
from nodalgraph.segmentation import NEGATIVE_RGB, POSITIVE_RGB, SNAP_FRACTION, segment_colors


@pytest.fixture(scope="module")
def sphere_spectrum():
    return ng.eigensolve(ng.laplacian(ng.icosphere(3)), k=12)


def _rectangle_function(m, n, jitter=0.2):
    mesh = ng.rectangle(1, 2, 20, 40, jitter=jitter, random_state=1)
    x, y = mesh.vertices[:, 0], mesh.vertices[:, 1]
    return mesh, np.cos(m * np.pi * x) * np.cos(n * np.pi * y / 2)


def test_nodal_segmentation_is_the_decomposition_face_labels(sphere_spectrum):
    decomposition = ng.nodal_domains(sphere_spectrum, 6)
    segmentation = ng.nodal_segmentation(sphere_spectrum, 6)
    assert np.array_equal(segmentation.face_labels, decomposition.face_labels)
    assert np.array_equal(segmentation.signs, decomposition.signs)
    assert segmentation.n_segments == decomposition.n_domains
    # Face areas by majority differ from exact areas by at most the crossed faces' area.
    crossed = np.unique(decomposition.nodal_set.segment_faces)
    slack = sphere_spectrum.operator.mesh.face_areas[crossed].sum()
    assert np.abs(segmentation.segment_areas - decomposition.areas).sum() <= slack


@pytest.mark.parametrize(("m", "n"), [(1, 0), (2, 1), (3, 2)])
def test_cut_mesh_areas_equal_exact_domain_areas(m, n):
    mesh, values = _rectangle_function(m, n)
    decomposition = ng.nodal_domains(mesh, values=values)
    cut = ng.cut_along_nodal_lines(decomposition)
    labels = cut.face_labels
    assert labels.min() >= 0
    areas = np.bincount(labels, weights=cut.mesh.face_areas, minlength=decomposition.n_domains)
    # The split is exact: the two pieces of a crossed triangle are triangles with corners at the
    # crossings, so only rounding separates the sums (1e-16 per face).
    assert np.allclose(areas, decomposition.areas, rtol=1e-12)
    # No face of the cut mesh has values of both signs: every nodal segment is an edge now.
    face_signs = np.sign(cut.values[cut.mesh.faces])
    assert not np.any((face_signs > 0).any(axis=1) & (face_signs < 0).any(axis=1))
    # The cut is conforming: a closed surface stays closed, a disc keeps one boundary loop.
    assert len(cut.mesh.boundary_loops) == 1
    # Every piece lies in its parent face.
    per_parent = np.bincount(cut.parent_face, weights=cut.mesh.face_areas, minlength=mesh.n_faces)
    assert np.allclose(per_parent, mesh.face_areas, rtol=1e-12)
    # The nodal set becomes a set of edges of the cut mesh with the same total length.
    on_line = cut.values[cut.mesh.edges] == 0
    edge_vectors = np.diff(cut.mesh.vertices[cut.mesh.edges], axis=1)[:, 0]
    length = np.linalg.norm(edge_vectors[on_line.all(axis=1)], axis=1).sum()
    assert length == pytest.approx(decomposition.nodal_set.length, rel=1e-12)


def test_cut_snaps_crossings_next_to_vertices():
    mesh = ng.rectangle(1, 1, 4, 4)
    x = mesh.vertices[:, 0]
    # The zero x = 0.25 + 1e-9 lies within SNAP_FRACTION of the vertex column x = 0.25.
    values = x - (0.25 + 0.25 * SNAP_FRACTION / 10)
    decomposition = ng.nodal_domains(mesh, values=values)
    cut = ng.cut_along_nodal_lines(decomposition)
    assert set(cut.snapped.tolist()) == set(np.flatnonzero(np.isclose(x, 0.25)).tolist())
    assert cut.mesh.n_faces == mesh.n_faces  # nothing to split once the column is zero
    assert np.bincount(cut.face_labels).size == 2


def test_cut_on_a_p3_decomposition_maps_to_input_faces():
    mesh = ng.icosphere(1)
    spectrum = ng.eigensolve(ng.laplacian(mesh, "fem_cubic"), k=5)
    decomposition = ng.nodal_domains(spectrum, 3)
    cut = ng.cut_along_nodal_lines(decomposition)
    assert cut.parent_face.max() == mesh.n_faces - 1
    areas = np.bincount(cut.face_labels, weights=cut.mesh.face_areas)
    assert np.allclose(areas, decomposition.areas, rtol=1e-12)


def test_compose_by_domain_and_by_face_agree(sphere_spectrum):
    d5, d9 = ng.nodal_domains(sphere_spectrum, 5), ng.nodal_domains(sphere_spectrum, 9)
    face_in_5 = int(np.flatnonzero(d5.face_labels == 1)[0])
    face_in_9 = int(np.flatnonzero(d9.face_labels == 0)[0])
    by_domain = ng.compose_segmentation(sphere_spectrum, [(5, 1), (9, 0)])
    by_face = ng.compose_segmentation(sphere_spectrum, [(5, face_in_5), (9, face_in_9)], by="face")
    assert np.array_equal(by_domain.face_labels, by_face.face_labels)
    labels = by_domain.face_labels
    # Later picks paint over earlier ones.
    assert np.all(labels[d9.face_labels == 0] == 1)
    assert np.all(labels[(d5.face_labels == 1) & (d9.face_labels != 0)] == 0)
    assert by_domain.signs[:2].tolist() == [d5.signs[1], d9.signs[0]]
    # The rest: components of the uncovered faces, each connected.
    rest = ng.compose_segmentation(sphere_spectrum, [(5, 1), (9, 0)], rest="single")
    assert rest.n_segments == 3
    left = ng.compose_segmentation(sphere_spectrum, [(5, 1)], rest="none")
    assert np.array_equal(left.face_labels >= 0, d5.face_labels == 1)


@pytest.mark.parametrize(
    ("pick", "by", "match"),
    [((2, 99), "domain", "domains"), ((99, 0), "domain", "index"), ((2, -1), "face", "face")],
)
def test_compose_rejects_bad_picks(sphere_spectrum, pick, by, match):
    with pytest.raises(ng.NodalError, match=match):
        ng.compose_segmentation(sphere_spectrum, [pick], by=by)


def test_overlay_is_the_common_refinement():
    mesh, fx = _rectangle_function(1, 0, jitter=0.0)
    _, fy = _rectangle_function(0, 1, jitter=0.0)
    a, b = ng.nodal_domains(mesh, values=fx), ng.nodal_domains(mesh, values=fy)
    overlay = ng.overlay_segmentations([a, b])
    assert overlay.n_segments == 4
    # Same segment iff same segment in both inputs.
    pairs = np.unique(np.stack([a.face_labels, b.face_labels, overlay.face_labels], 1), axis=0)
    assert pairs.shape[0] == 4
    itself = ng.overlay_segmentations([a, a])
    assert np.array_equal(itself.face_labels, a.face_labels)


def test_overlay_connected_splits_disconnected_cells():
    mesh, values = _rectangle_function(2, 0, jitter=0.0)
    by_sign = ng.Segmentation(mesh, (values[mesh.faces].mean(axis=1) > 0).astype(np.int64))
    assert ng.overlay_segmentations([by_sign], connected=False).n_segments == 2
    assert ng.overlay_segmentations([by_sign]).n_segments == 3


def test_overlay_rejects_other_meshes():
    a = ng.nodal_segmentation(ng.icosphere(1), values=ng.icosphere(1).vertices[:, 0])
    b = ng.nodal_segmentation(ng.icosphere(2), values=ng.icosphere(2).vertices[:, 0])
    with pytest.raises(ng.NodalError, match="faces"):
        ng.overlay_segmentations([a, b])
    with pytest.raises(ng.NodalError, match="at least one"):
        ng.overlay_segmentations([])


def test_ply_round_trip_keeps_geometry_and_sign_colours(tmp_path, sphere_spectrum):
    import trimesh

    decomposition = ng.nodal_domains(sphere_spectrum, 4)
    cut = ng.cut_along_nodal_lines(decomposition)
    path = ng.write_ply(cut, tmp_path / "cut.ply", colors="sign")
    loaded = trimesh.load(path, process=False)
    assert np.allclose(loaded.vertices, cut.mesh.vertices)
    assert np.array_equal(loaded.faces, cut.mesh.faces)
    colours = np.asarray(loaded.visual.face_colors)[:, :3]
    expected = np.where((cut.signs[cut.face_labels] > 0)[:, None], POSITIVE_RGB, NEGATIVE_RGB)
    assert np.array_equal(colours, expected)
    path = ng.write_ply(decomposition, tmp_path / "domains.ply", colors="domain")
    loaded = trimesh.load(path, process=False)
    # One colour per domain (fewer than 20 domains: tab20 gives distinct colours).
    colours = np.asarray(loaded.visual.face_colors)[:, :3]
    assert np.unique(colours, axis=0).shape[0] == decomposition.n_domains


def test_sign_colours_need_signs():
    mesh, values = _rectangle_function(1, 0)
    overlay = ng.overlay_segmentations([ng.nodal_domains(mesh, values=values)])
    with pytest.raises(ng.NodalError, match="no signs"):
        segment_colors(overlay, "sign")
    with pytest.raises(ng.NodalError, match="colors"):
        segment_colors(overlay, "rainbow")


@given(
    seed=st.integers(0, 2**32 - 1),
    near=st.sampled_from([0.0, 0.1, 0.3]),
    zeros=st.sampled_from([0.0, 0.1]),
)
@settings(max_examples=30)
def test_cut_is_a_valid_conforming_mesh_with_near_and_exact_zeros(seed, near, zeros):
    # Values of 1e-9 next to values of order 1 put crossings within SNAP_FRACTION of a vertex:
    # they are moved onto it, and every part that collapses must go, or the cut mesh would hold
    # slivers (refused by Mesh) or T-junctions (holes in a closed surface).
    mesh = ng.icosphere(2)
    rng = np.random.default_rng(seed)
    values = np.sin(mesh.vertices @ rng.normal(size=(3, 3)) * 3).sum(axis=1)
    tiny = rng.random(mesh.n_vertices) < near
    values[tiny] = 1e-9 * rng.choice([-1.0, 1.0], tiny.sum())
    values[rng.random(mesh.n_vertices) < zeros] = 0.0
    if not values.any():
        values[0] = 1.0
    decomposition = ng.nodal_domains(mesh, values=values)
    cut = ng.cut_along_nodal_lines(decomposition)
    assert cut.mesh.is_closed
    face_signs = np.sign(cut.values[cut.mesh.faces])
    assert not np.any((face_signs > 0).any(axis=1) & (face_signs < 0).any(axis=1))
    per_parent = np.bincount(cut.parent_face, weights=cut.mesh.face_areas, minlength=mesh.n_faces)
    np.testing.assert_allclose(per_parent, mesh.face_areas, rtol=1e-12)
    # A snap moves a crossing by at most SNAP_FRACTION of its edge: each split face's parts
    # change by at most twice that fraction of its area.
    labels = cut.face_labels
    areas = np.bincount(
        labels[labels >= 0], weights=cut.mesh.face_areas[labels >= 0],
        minlength=decomposition.n_domains,
    )  # fmt: skip
    slack = 2 * SNAP_FRACTION * mesh.face_areas[decomposition.split_faces].sum()
    assert np.abs(areas - decomposition.areas).sum() <= slack + 1e-12 * mesh.area
    if cut.snapped.size == 0:
        np.testing.assert_allclose(areas, decomposition.areas, rtol=1e-12)
    assert np.all(cut.values[cut.snapped] == 0)
