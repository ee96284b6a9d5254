"""Perturbed versions of a mesh: Gaussian noise, quadric simplification, label transfer."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import shared_path

import nodalgraph as ng


@pytest.fixture(scope="module")
def bunny():
    return ng.load_mesh(shared_path("models", "closed", "bunny.off"))


def test_noise_is_deterministic_for_a_seed_and_of_the_asked_sigma(bunny):
    first = ng.add_noise(bunny, 0.02, random_state=3)
    again = ng.add_noise(bunny, 0.02, random_state=np.int64(3))
    other = ng.add_noise(bunny, 0.02, random_state=4)
    assert np.array_equal(first.vertices, again.vertices)
    assert not np.array_equal(first.vertices, other.vertices)
    assert np.array_equal(first.faces, bunny.faces)
    displacement = first.vertices - bunny.vertices
    sigma = 0.02 * bunny.bounding_radius
    m = bunny.n_vertices
    # Per axis: the sample std of m normal draws has relative sd 1/sqrt(2m), the mean has sd
    # sigma/sqrt(m); 5 standard deviations make a false alarm negligible (< 1e-6).
    assert np.all(np.abs(displacement.std(axis=0) / sigma - 1) < 5 / np.sqrt(2 * m))
    assert np.all(np.abs(displacement.mean(axis=0)) < 5 * sigma / np.sqrt(m))
    # Isotropic: the RMS length of the displacement is sqrt(3) sigma; its square is a mean of m
    # chi-square(3) / 3 draws (relative sd sqrt(2/3m)), hence the bound on the RMS: half that.
    rms = np.sqrt(np.mean(np.sum(displacement**2, axis=1)))
    assert abs(rms / (np.sqrt(3) * sigma) - 1) < 5 * 0.5 * np.sqrt(2 / (3 * m))
    assert np.array_equal(ng.add_noise(bunny, 0.0).vertices, bunny.vertices)


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"sigma_fraction": -1.0}, "sigma_fraction must be a finite number >= 0"),
        ({"sigma_fraction": "2%"}, "sigma_fraction must be a finite number >= 0"),
        ({"sigma_fraction": np.nan}, "sigma_fraction must be a finite number >= 0"),
        ({"sigma_fraction": True}, "sigma_fraction must be a finite number >= 0"),
        ({"random_state": -1}, "random_state must be None, an integer >= 0"),
        ({"random_state": "seed"}, "random_state must be None, an integer >= 0"),
        ({"sigma_fraction": 1e308}, "makes .* invalid"),  # coordinates overflow to inf
        ({"sigma_fraction": 1e300}, "makes .* invalid"),  # face areas overflow to inf
    ],
)
def test_noise_bad_arguments_raise_mesh_error(options, match):
    with pytest.raises(ng.MeshError, match=match):
        ng.add_noise(ng.icosphere(2), **options)


def test_simplify_reaches_the_target_and_keeps_a_closed_manifold_of_the_same_genus(bunny):
    coarse = ng.simplify(bunny, 500)
    assert isinstance(coarse, ng.Mesh)
    assert coarse.is_closed and coarse.n_components == 1
    assert coarse.euler_characteristic == bunny.euler_characteristic
    assert abs(coarse.n_vertices - 500) <= 25  # quadric collapse stops within a few percent
    # Every vertex is used and no face is degenerate (the Mesh checks), and the surface stays
    # the same shape: its area within 5% (a coarse polyhedron inscribed in the fine one).
    assert np.unique(coarse.faces).size == coarse.n_vertices
    assert abs(coarse.area / bunny.area - 1) < 0.05
    again = ng.simplify(bunny, 500)
    assert np.array_equal(again.vertices, coarse.vertices)  # deterministic


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"n_vertices": 10**9}, "n_vertices must be an integer in 4.."),
        ({"n_vertices": "500"}, "n_vertices must be an integer in 4.."),
        ({"n_vertices": 3}, "n_vertices must be an integer in 4.."),
        ({"n_vertices": True}, "n_vertices must be an integer in 4.."),
        ({"n_vertices": 100, "aggressiveness": 0}, "aggressiveness must be a finite number > 0"),
        (
            {"n_vertices": 100, "aggressiveness": np.inf},
            "aggressiveness must be a finite number > 0",
        ),
    ],
)
def test_simplify_bad_arguments_raise_mesh_error(options, match):
    with pytest.raises(ng.MeshError, match=match):
        ng.simplify(ng.icosphere(3), **options)
    with pytest.raises(ng.MeshError, match="mesh must be a nodalgraph.Mesh"):
        ng.simplify("bunny.off", 100)


def test_simplify_reports_a_decimation_that_fails_validation():
    # A flat 2x subdivision has collinear vertices along every old edge: the quadric collapse
    # leaves zero-area faces there, which Mesh rejects; simplify must say so, not pass it on.
    mesh = ng.subdivide(ng.load_mesh(shared_path("models", "closed", "double-torus.obj")), 2)
    with pytest.raises(ng.MeshError, match="decimated mesh is invalid"):
        ng.simplify(mesh, 1500)


def test_label_transfer_is_the_identity_on_the_same_mesh():
    mesh = ng.icosphere(3)
    labels = np.arange(mesh.n_faces)[::-1].copy()
    moved = ng.transfer_face_labels(mesh, labels, mesh)
    assert np.array_equal(moved, labels)
    with pytest.raises(ValueError, match="read-only"):
        moved[0] = 1


def test_label_transfer_to_a_refinement_gives_each_face_its_parents_label():
    # ng.subdivide(mesh, n) splits every face into n^2 faces, face f's children numbered
    # f n^2 .. (f + 1) n^2 - 1; each child's centroid lies inside its parent, so the closest
    # point of the coarse surface is on the parent: the transfer is exact, in every face.
    coarse = ng.synthetic_shape("biped", random_state=1)
    fine = ng.subdivide(coarse, 2)
    labels = np.arange(coarse.n_faces)
    moved = ng.transfer_face_labels(coarse, labels, fine)
    assert np.array_equal(moved, np.repeat(labels, 4))


def test_label_transfer_between_two_samplings_of_a_sphere_agrees_away_from_the_cut():
    fine, coarse = ng.icosphere(4), ng.icosphere(3)
    fine_z = fine.vertices[fine.faces].mean(axis=1)[:, 2]
    coarse_z = coarse.vertices[coarse.faces].mean(axis=1)[:, 2]
    moved = ng.transfer_face_labels(fine, (fine_z > 0).astype(int), coarse)
    assert moved.shape == (coarse.n_faces,)
    # The closest fine point to a coarse centroid lies within one fine edge of a fine centroid
    # on the same side, so faces farther than that from the cut keep their side; the area
    # agreeing is then at least the area outside that band.
    far = np.abs(coarse_z) > fine.mean_edge_length + coarse.mean_edge_length
    assert np.array_equal(moved[far], (coarse_z[far] > 0).astype(int))
    agree = coarse.face_areas[moved == (coarse_z > 0)].sum() / coarse.area
    assert agree >= coarse.face_areas[far].sum() / coarse.area


def test_label_transfer_bad_input():
    fine, coarse = ng.icosphere(2), ng.icosphere(1)
    with pytest.raises(ng.NodalError, match="one per source face"):
        ng.transfer_face_labels(fine, np.arange(coarse.n_faces), coarse)
    with pytest.raises(ng.NodalError, match="labels must hold integer labels; 1 of"):
        ng.transfer_face_labels(fine, np.r_[0.5, np.zeros(fine.n_faces - 1)], fine)
    with pytest.raises(ng.NodalError, match="target must be a nodalgraph.Mesh"):
        ng.transfer_face_labels(fine, np.arange(fine.n_faces), None)
