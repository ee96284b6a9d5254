"""The automatic composition of nodal domains and its cut ratio; the k-means baseline."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import shared_path

import nodalgraph as ng
from nodalgraph.studies import psb


@pytest.fixture(scope="module")
def sphere_spectrum():
    return ng.eigensolve(ng.laplacian(ng.icosphere(4), "fem_linear"), 10)


def test_cut_ratio_of_sphere_halves_is_one_and_the_sphere_has_no_protrusion(sphere_spectrum):
    halves = ng.nodal_domains(sphere_spectrum, 2)
    # The nodal line of Y_1 is a great circle, the cut of the sphere's isoperimetric profile at
    # a = 1/2: ratio 1 up to the inscribed polyhedron's O(h^2) length and area errors (~1%).
    assert np.allclose(ng.cut_ratio(halves), 1.0, atol=0.02)
    composed = ng.protrusion_composition(sphere_spectrum, 10)
    assert composed.n_segments == 1 and np.all(composed.face_labels == 0)


def test_cut_ratio_of_a_thin_cylinder_cap_is_small():
    # A limb: a domain of length L and radius r, cut off at a neck of girth 2 pi r, on a shape of
    # area A >> 2 pi r L: ratio ~ 2 pi r / sqrt(4 pi 2 pi r L) = sqrt(pi r / (2 L)).
    mesh = ng.synthetic_shape("one_protrusion", random_state=0)
    spectrum = ng.eigensolve(ng.laplacian(mesh, "fem_linear"), 8)
    ratios = np.concatenate([ng.cut_ratio(ng.nodal_domains(spectrum, i)) for i in range(2, 9)])
    assert ratios.min() < ng.composition.CAP_CUT_RATIO  # the protrusion qualifies


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda s: ng.protrusion_composition(s.operator.mesh, 10), "spectrum must be a Spectrum"),
        (lambda s: ng.protrusion_composition(s, 11), r"n must lie in 2\.\.10"),
        (lambda s: ng.protrusion_composition(s, 1), r"n must lie in 2\.\.10"),
        (lambda s: ng.protrusion_composition(s, 5.0), r"n must lie in 2\.\.10"),
        (lambda s: ng.protrusion_composition(s, 5, cap_ratio=np.nan), "cap_ratio must be"),
        (lambda s: ng.protrusion_composition(s, 5, min_fraction=2.0), "min_fraction must be"),
        (lambda s: ng.cut_ratio(s), "decomposition must be a NodalDecomposition"),
    ],
)
def test_composition_bad_arguments_raise_nodal_error(sphere_spectrum, call, match):
    with pytest.raises(ng.NodalError, match=match):
        call(sphere_spectrum)


@pytest.mark.slow
def test_composition_finds_the_limbs_of_a_human_and_beats_one_segment():
    (model,) = psb.load_psb(shared_path(), classes=["human"], limit_per_class=1)
    mesh = model.load_mesh()
    spectrum = ng.eigensolve(ng.laplacian(mesh, "fem_linear"), 15)
    composed = ng.protrusion_composition(spectrum, 15)
    again = ng.protrusion_composition(spectrum, np.int64(15))
    assert np.array_equal(composed.face_labels, again.face_labels)  # deterministic
    # Every face is labelled (the rest is split into its components), labels 0..n-1.
    assert composed.face_labels.min() == 0
    assert np.array_equal(np.unique(composed.face_labels), np.arange(composed.n_segments))
    # Head, two arms, two legs and a torso at least.
    assert composed.n_segments >= 6
    humans = model.load_segmentations(mesh.n_faces)
    errors = [1 - ng.rand_index(composed.face_labels, h) for h in humans]
    trivial = [1 - ng.rand_index(np.zeros_like(h), h) for h in humans]
    assert np.mean(errors) < 0.5 * np.mean(trivial)
    labels = ng.kmeans_segmentation(mesh, composed.n_segments)
    assert labels.shape == (mesh.n_faces,) and np.unique(labels).size == composed.n_segments


def test_kmeans_is_deterministic_and_splits_a_long_shape_across_its_axis():
    sphere = ng.icosphere(3)
    # An ellipsoid four times longer along x: the optimal 2-means split of a shape symmetric
    # about x = 0 and elongated along x is the plane x = 0 (splitting across the long axis
    # halves the within-cluster variance along it; any other plane leaves more).
    mesh = ng.Mesh(sphere.vertices * [4.0, 1.0, 1.0], sphere.faces)
    labels = ng.kmeans_segmentation(mesh, 2, random_state=1)
    assert np.array_equal(labels, ng.kmeans_segmentation(mesh, 2, random_state=np.int32(1)))
    x = mesh.vertices[mesh.faces].mean(axis=1)[:, 0]
    far = np.abs(x) > 0.5  # an eighth of the half-length: well away from the cut
    side = labels[far] == labels[np.argmax(x)]
    assert np.array_equal(side, x[far] > 0)
    assert np.all(ng.kmeans_segmentation(mesh, 1) == 0)
    with pytest.raises(ValueError, match="read-only"):
        labels[0] = 1


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (("3",), "n_segments must be an integer in 1..42"),
        ((0,), "n_segments must be an integer in 1..42"),
        ((43,), "n_segments must be an integer in 1..42"),
        ((True,), "n_segments must be an integer in 1..42"),
        ((3, -1), "random_state must be an integer"),
        ((3, 2.5), "random_state must be an integer"),
    ],
)
def test_kmeans_bad_arguments_raise_nodal_error(args, match):
    with pytest.raises(ng.NodalError, match=match):
        ng.kmeans_segmentation(ng.icosphere(1), *args)
    with pytest.raises(ng.NodalError, match="mesh must be a nodalgraph.Mesh"):
        ng.kmeans_segmentation(None, 3)
