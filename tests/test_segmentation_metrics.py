"""The Princeton benchmark measures (Chen et al. 2009) on segmentations with known answers."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from sklearn.metrics import rand_score

import nodalgraph as ng
from nodalgraph.segmentation_metrics import (
    consistency_errors,
    cut_discrepancy,
    cut_edges,
    rand_index,
    segmentation_errors,
)


def _random_pair(seed, n=600):
    rng = np.random.default_rng(seed)
    return rng.integers(0, 6, n), rng.integers(0, 4, n)


@pytest.fixture(scope="module")
def sphere():
    return ng.icosphere(4)


def _height_labels(mesh, *cuts):
    """Faces labelled by the slab of the z coordinate of their centroid."""
    z = mesh.vertices[mesh.faces].mean(axis=1)[:, 2]
    return np.searchsorted(np.asarray(cuts), z)


def test_identical_and_relabelled_segmentations_are_at_distance_zero(sphere):
    labels = _height_labels(sphere, -0.5, 0.0, 0.6)
    relabelled = np.array([7, 3, 11, 5])[labels]
    for other in (labels, relabelled):
        errors = segmentation_errors(labels, other, mesh=sphere)
        # Exact: every measure is a function of the contingency table, which is a permutation.
        assert errors == ng.SegmentationErrors(0.0, 0.0, 0.0, 0.0)
        assert errors.to_dict() == {
            "rand_index": 0.0,
            "gce": 0.0,
            "lce": 0.0,
            "cut_discrepancy": 0.0,
        }
    assert "cut_discrepancy" not in segmentation_errors(labels, relabelled).to_dict()


def test_rand_index_of_a_known_split_is_the_closed_form():
    # One segment against a split into p and n - p faces: the p (n - p) cross pairs disagree.
    n, p = 1000, 300
    whole = np.zeros(n, dtype=int)
    split = (np.arange(n) >= p).astype(int)
    expected = 1.0 - p * (n - p) / (n * (n - 1) / 2)
    assert rand_index(whole, split) == pytest.approx(expected, rel=1e-14)


@pytest.mark.parametrize("seed", range(4))
def test_rand_index_equals_sklearn_rand_score_and_is_symmetric(seed):
    a, b = _random_pair(seed)
    # Both count unordered pairs of distinct faces: the definitions coincide; rounding only.
    assert rand_index(a, b) == pytest.approx(rand_score(a, b), abs=1e-13)
    assert rand_index(a, b) == pytest.approx(rand_index(b, a), abs=1e-15)


def test_constant_weights_change_nothing_and_weights_matter():
    a, b = _random_pair(7)
    assert rand_index(a, b, weights=np.full(a.size, 2.5)) == pytest.approx(
        rand_index(a, b), rel=1e-13
    )
    assert consistency_errors(a, b, weights=np.full(a.size, 0.3)) == pytest.approx(
        consistency_errors(a, b), rel=1e-13
    )
    # Weight only the faces where both agree on segment 0: the Rand index must change.
    weights = np.where((a == 0) & (b == 0), 100.0, 1.0)
    assert abs(rand_index(a, b, weights=weights) - rand_index(a, b)) > 1e-3


def test_consistency_errors_vanish_on_refinements_and_match_closed_forms():
    n = 400
    halves = (np.arange(n) >= n // 2).astype(int)
    quarters = np.arange(n) * 4 // n
    # quarters refines halves: every E in one direction is zero (Martin et al. 2001).
    assert consistency_errors(halves, quarters) == (0.0, 0.0)
    assert consistency_errors(np.zeros(n, int), quarters) == (0.0, 0.0)
    # Halves against halves shifted by a quarter: every cell holds n/4 faces of segments of n/2,
    # so E = 1/2 at every face in both directions, hence GCE = LCE = 1/2 exactly.
    shifted = ((np.arange(n) + n // 4) % n >= n // 2).astype(int)
    assert consistency_errors(halves, shifted) == pytest.approx((0.5, 0.5), abs=1e-15)


@pytest.mark.parametrize("seed", range(6))
def test_local_consistency_error_is_at_most_the_global_one(seed):
    a, b = _random_pair(seed)
    gce, lce = consistency_errors(a, b)
    # A sum of minima is at most the minimum of the sums: 0 <= LCE <= GCE <= 1.
    assert 0.0 <= lce <= gce <= 1.0
    assert consistency_errors(b, a) == pytest.approx((gce, lce), abs=1e-15)


def test_local_refinements_in_opposite_directions_separate_lce_from_gce():
    # First half: a is finer (two quarters inside b's half); second half: b is finer. Every face
    # lies in a local refinement, so LCE = 0; globally neither refines the other: each direction
    # sums E = 1/2 over n/2 faces, so GCE = 1/4 (the example of Martin et al. 2001, Section 3).
    n = 400
    quarter = np.arange(n) * 4 // n
    a = np.where(quarter < 2, quarter, 2)
    b = np.where(quarter < 2, 0, quarter - 1)
    assert consistency_errors(a, b) == pytest.approx((0.25, 0.0), abs=1e-15)


def test_cut_edges_are_the_edges_between_labels(sphere):
    labels = _height_labels(sphere, 0.0)
    cuts = cut_edges(sphere, labels)
    z = sphere.vertices[:, 2]
    # Each cut edge has a face whose centroid is above z = 0 and one whose centroid is below; an
    # endpoint lies within 2/3 of the longest edge of each face from its centroid (the centroid
    # is 2/3 of a median from a corner), so |z| <= 2/3 of the longest edge of the mesh.
    e = sphere.vertices[sphere.edges]
    longest = np.linalg.norm(e[:, 1] - e[:, 0], axis=1).max()
    assert cuts.size > 0
    assert np.all(np.abs(z[sphere.edges[cuts]]) <= 2.0 / 3.0 * longest)
    assert cut_edges(sphere, np.zeros(sphere.n_faces, int)).size == 0


def test_cut_discrepancy_of_parallel_circles_is_their_distance(sphere):
    # Cuts at heights 0 and h on the unit sphere: geodesically about h apart (asin(h) ~ h), both
    # ways, over the average radius (~1). Tolerance: the face-edge cuts are jagged by up to one
    # edge length each way, and edge paths overestimate geodesics by < 15% (Dijkstra on a regular
    # triangulation, Mitchell et al. 1987's bound for 6-neighbour grids is 2/sqrt(3) - 1).
    h = 0.3
    cd = cut_discrepancy(_height_labels(sphere, 0.0), _height_labels(sphere, h), mesh=sphere)
    expected = 2 * np.arcsin(h)
    tolerance = 2 * (sphere.mean_edge_length + 0.155 * np.arcsin(h))
    assert abs(cd - expected) < tolerance
    assert cd == pytest.approx(
        cut_discrepancy(_height_labels(sphere, h), _height_labels(sphere, 0.0), mesh=sphere),
        rel=1e-12,
    )


def test_cut_discrepancy_without_cuts(sphere):
    whole = np.zeros(sphere.n_faces, dtype=int)
    assert cut_discrepancy(whole, whole, mesh=sphere) == 0.0
    assert np.isnan(cut_discrepancy(whole, _height_labels(sphere, 0.0), mesh=sphere))


def test_bad_input_raises_nodal_error(sphere):
    # Labels are segmentation input, as in ng.compose_segmentation: the nodal family's error.
    with pytest.raises(ng.NodalError, match="different numbers of faces"):
        rand_index([0, 1, 1], [0, 1])
    with pytest.raises(ng.NodalError, match="integer labels"):
        consistency_errors([0.5, 1.0], [0, 1])
    with pytest.raises(ng.NodalError, match="one label per face"):
        cut_discrepancy([0, 1], [0, 1], mesh=sphere)
    with pytest.raises(ng.NodalError, match="weights"):
        rand_index([0, 1], [0, 1], weights=[1.0, -1.0])
    with pytest.raises(ng.NodalError, match="weights"):
        segmentation_errors([0, 1], [0, 1], weights=[1.0, 1.0, 1.0])
    with pytest.raises(ng.NodalError, match=r"first must be a non-empty 1-D array.*\(2, 2\)"):
        rand_index([[0, 1], [1, 0]], [0, 1, 1, 0])
    with pytest.raises(ng.NodalError, match="mesh must be a nodalgraph Mesh"):
        cut_discrepancy([0, 1], [0, 1], mesh=None)
    with pytest.raises(TypeError):
        cut_discrepancy(sphere, [0, 1], [0, 1])  # the old order: mesh is keyword-only now


@pytest.mark.parametrize(
    ("labels", "match"),
    [
        (np.array([0.0, np.inf, 1.0]), r"1 of 3 are not integers.*\[inf\] at faces \[1\]"),
        (np.array([0.0, 1e300, 1.0]), "not integers within"),
        (np.array([0.0, np.nan, 1.0]), "not integers within"),
        (np.array([0.0, 0.5, 1.0]), "not integers within"),
        (np.array(["a", "b", "c"]), "must hold integer labels, got dtype <U1"),
        (np.array([0, 1, 2], dtype=complex), "must hold integer labels, got dtype complex"),
        (np.array([0, 1, None], dtype=object), "must hold integer labels, got dtype object"),
        (np.ma.masked_array([0, 1, 2], mask=[0, 1, 0]), "masked array with masked entries"),
        (np.array([], dtype=int), "non-empty 1-D array"),
    ],
)
def test_labels_that_are_not_integers_are_refused(labels, match):
    other = np.zeros(max(labels.size, 1), dtype=int)
    for measure in (rand_index, consistency_errors, segmentation_errors):
        with pytest.raises(ng.NodalError, match=match):
            measure(labels, other)
        with pytest.raises(ng.NodalError, match=match.replace("first", "second")):
            measure(other, labels)


def test_integral_float_and_boolean_labels_name_the_same_segments():
    a = np.array([0, 0, 1, 1, 2, 2])
    b = np.array([0, 1, 1, 1, 2, 0])
    assert rand_index(a.astype(float), b) == rand_index(a, b)
    assert rand_index(a == 1, b == 1) == rand_index((a == 1).astype(int), (b == 1).astype(int))
    # Integers beyond int64 and unsigned ones are names like any other.
    big = np.array([2**64 - 1, 2**64 - 1, 0, 0, 5, 5], dtype=np.uint64)
    assert rand_index(big, b) == rand_index(a, b)


@pytest.mark.parametrize(
    "names",
    [
        np.array([-128, 0, 127], dtype=np.int8),  # the whole range of the type
        np.array([2**63 + 1, 2**64 - 3, 2**64 - 1], dtype=np.uint64),  # beyond int64
        np.array([-(2**63), 0, 2**63 - 1], dtype=np.int64),  # far apart
        np.array([7, 12, 40], dtype=np.uint8),
        np.array([False, True]),
    ],
)
def test_labels_anywhere_in_their_integer_type_are_only_names(names):
    # Names in increasing order: the segments keep their order, so the measures are equal to
    # the bit (a relabelling in another order may sum in another order, equal to rounding).
    a = np.array([0, 0, 1, 1, 2, 2, 0, 1]) % names.size
    b = np.array([0, 1, 1, 1, 2, 0, 2, 2]) % names.size
    expected = segmentation_errors(a, b)
    assert segmentation_errors(names[a], names[b]) == expected
    assert segmentation_errors(names[a], b) == expected


@pytest.mark.parametrize("scale", [1e-300, 1e-5, 1e200, 1e300])
def test_weights_of_any_scale_give_the_same_measures(scale):
    a, b = _random_pair(3)
    w = np.random.default_rng(3).uniform(0.5, 2.0, a.size)
    # Each measure is a ratio of homogeneous sums of the weights: invariant under w -> c w.
    # Rounding: the scaled weights differ from w / max(w) by one rounding each.
    reference = segmentation_errors(a, b, weights=w)
    scaled = segmentation_errors(a, b, weights=w * scale)
    assert np.isfinite(scaled.rand_index) and np.isfinite(scaled.gce)
    for name in ("rand_index", "gce", "lce"):
        assert getattr(scaled, name) == pytest.approx(getattr(reference, name), rel=1e-12)


@pytest.mark.parametrize(
    ("weights", "match"),
    [
        ([1.0, np.nan, 1.0], "1 are negative, NaN or infinite"),
        ([1.0, np.inf, 1.0], "1 are negative, NaN or infinite"),
        ([0.0, 0.0, 0.0], "all are zero"),
        (["a", "b", "c"], "weights must be 3 finite"),
        ([1 + 1j, 1, 1], "weights must be 3 finite"),
        ([1.0, 1.0], r"got shape \(2,\)"),
    ],
)
def test_bad_weights_are_refused(weights, match):
    with pytest.raises(ng.NodalError, match=match):
        rand_index([0, 1, 1], [0, 0, 1], weights=weights)


def test_match_labels_undoes_a_relabelling():
    rng = np.random.default_rng(0)
    reference = rng.integers(0, 5, 300)
    permuted = np.array([3, 0, 4, 1, 2])[reference]
    matched, agreement = ng.match_labels(reference, permuted)
    assert np.array_equal(matched, reference) and agreement == 1.0
    # Two more labels than the reference: they are unmatched and named apart.
    extra = np.where(np.arange(300) < 10, 5 + np.arange(300) % 2, permuted)
    matched, agreement = ng.match_labels(reference, extra)
    assert agreement == pytest.approx(1 - 10 / 300)
    assert set(np.unique(matched[:10])) <= {5, 6}
    with pytest.raises(ng.NodalError, match="different numbers of faces"):
        ng.match_labels(reference, permuted[:-1])
    with pytest.raises(ng.NodalError, match="weights"):
        ng.match_labels(reference, permuted, weights=np.ones(3))


# ---------------------------------------------------------------------------------------------
# Properties of the measures over generated arguments (hypothesis).

label_dtypes = st.sampled_from(
    [np.int8, np.int16, np.int32, np.int64, np.uint8, np.uint32, np.uint64, np.float64]
)


@st.composite
def segmentations(draw, n=None):
    """Two label arrays of one length, of any integer dtype (or integral floats)."""
    n = draw(st.integers(1, 60)) if n is None else n
    first = draw(hnp.arrays(label_dtypes, n, elements=st.integers(0, 7)))
    second = draw(hnp.arrays(label_dtypes, n, elements=st.integers(0, 7)))
    return first, second


@given(segmentations())
def test_rand_index_is_symmetric_in_zero_one_and_one_on_a_relabelling(pair):
    first, second = pair
    value = rand_index(first, second)
    assert 0.0 <= value <= 1.0
    # Integer counts: both orders sum the same integers exactly.
    assert value == rand_index(second, first)
    assert rand_index(first, first) == 1.0
    names = np.unique(first)
    relabel = dict(
        zip(
            names.tolist(),
            np.random.default_rng(names.size).permutation(100)[: names.size],
            strict=True,
        )
    )
    assert rand_index(first, np.array([relabel[x] for x in first.tolist()])) == 1.0
    assert rand_index(first, second) == pytest.approx(rand_score(first, second), abs=1e-12)


@given(segmentations(), st.data())
def test_consistency_errors_are_symmetric_and_ordered(pair, data):
    first, second = pair
    weights = data.draw(
        hnp.arrays(np.float64, first.size, elements=st.floats(0.0, 1e250, allow_subnormal=False))
        | st.none()
    )
    if weights is not None and not weights.any():
        with pytest.raises(ng.NodalError, match="all are zero"):
            consistency_errors(first, second, weights=weights)
        return
    gce, lce = consistency_errors(first, second, weights=weights)
    assert 0.0 <= lce <= gce + 1e-15 and gce <= 1.0 + 1e-15
    again = consistency_errors(second, first, weights=weights)
    assert again == pytest.approx((gce, lce), abs=1e-12)
    value = rand_index(first, second, weights=weights)
    assert np.isfinite(value) and -1e-12 <= value <= 1.0 + 1e-12


@given(
    st.one_of(
        st.integers(),
        st.floats(),
        st.text(max_size=3),
        st.lists(st.floats(), max_size=4),
        st.lists(st.integers(-(2**70), 2**70), max_size=4),
        st.sampled_from([np.float32(1.5), np.int8(3), np.uint64(2**63), np.bool_(True), None]),
    )
)
def test_any_label_argument_gives_a_number_or_a_nodal_error(labels):
    other = np.zeros(np.asarray(labels, dtype=object).size, dtype=int)
    try:
        value = rand_index(labels, other)
    except ng.NodalError as exc:
        assert "first" in str(exc) or "labels" in str(exc) or "faces" in str(exc)
    else:
        assert 0.0 <= value <= 1.0


def test_masked_weights_are_refused():
    weights = np.ma.masked_array([1.0, 2.0, 3.0], mask=[0, 1, 0])
    with pytest.raises(ng.NodalError, match="masked array with masked entries"):
        rand_index([0, 1, 1], [0, 0, 1], weights=weights)


def test_cut_discrepancy_does_not_change_with_the_scale(sphere):
    # A ratio of lengths: the same for the mesh scaled by 2**-200 .. 2**480 (powers of two scale
    # every coordinate exactly, so the result is the same to the bit), and finite for 1e80,
    # whose face areas (1e160 squared) overflow in the mesh's own float64 arithmetic.
    first, second = _height_labels(sphere, 0.0), _height_labels(sphere, 0.3)
    reference = cut_discrepancy(first, second, mesh=sphere)
    for exponent in (-200, -40, 40, 480):
        scaled = ng.Mesh(np.ldexp(sphere.vertices, exponent), sphere.faces)
        assert cut_discrepancy(first, second, mesh=scaled) == reference
    large = ng.Mesh(sphere.vertices * 1e80, sphere.faces)
    assert cut_discrepancy(first, second, mesh=large) == pytest.approx(reference, rel=1e-13)
