"""Mutual proximity (retrieval.mutual_proximity): the formula, its properties, hubs, the CLI."""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse

import nodalgraph as ng
import retrieval
from retrieval import RetrievalError, mutual_proximity
from retrieval.cli import main
from retrieval.hubness import mutual_proximity_distances, spread


def minus_log_survival(d: float, values: list[float]) -> float:
    """-log P(X > d) for X ~ N(mean, std^2) of the values (population std), by erfc."""
    mean = sum(values) / len(values)
    std = math.sqrt(sum((v - mean) ** 2 for v in values) / len(values))
    return -math.log(0.5 * math.erfc((d - mean) / (std * math.sqrt(2))))


def test_four_points_worked_by_hand():
    # Points 0, 1, 3 and 7 on a line: model i's spread is over its 3 distances to the others.
    x = [0.0, 1.0, 3.0, 7.0]
    d = np.abs(np.subtract.outer(x, x))
    result = mutual_proximity(d)
    for i in range(4):
        assert result[i, i] == 0.0
        for j in range(4):
            if i != j:
                row_i = [d[i, k] for k in range(4) if k != i]
                row_j = [d[j, k] for k in range(4) if k != j]
                expected = minus_log_survival(d[i, j], row_i) + minus_log_survival(d[i, j], row_j)
                assert result[i, j] == pytest.approx(expected, rel=1e-13)
    means, stds = spread(d)
    np.testing.assert_allclose(means, [11 / 3, 3.0, 3.0, 17 / 3], rtol=1e-15)
    assert stds[3] == pytest.approx(np.std([7.0, 6.0, 4.0]), rel=1e-15)


def random_distances(seed: int, n: int = 120, dim: int = 60) -> np.ndarray:
    points = np.random.default_rng(seed).standard_normal((n, dim))
    return np.sqrt(((points[:, None, :] - points[None, :, :]) ** 2).sum(axis=-1))


def test_symmetric_to_the_bit_zero_diagonal_non_negative_finite():
    d = random_distances(0)
    result = mutual_proximity(d)
    assert np.array_equal(result, result.T)
    assert (np.diag(result) == 0).all()
    assert np.isfinite(result).all() and (result >= 0).all()


def test_unchanged_by_a_common_scale_and_by_renumbering():
    d = random_distances(1)
    result = mutual_proximity(d)
    # z-scores do not see a common factor: equal to rounding (a few ulps of the z-scores).
    np.testing.assert_allclose(mutual_proximity(3.7 * d), result, rtol=1e-12, atol=1e-12)
    # Renumbered, each model's mean and spread sum its distances in another order: to rounding.
    order = np.random.default_rng(2).permutation(len(d))
    np.testing.assert_allclose(
        mutual_proximity(d[np.ix_(order, order)]), result[np.ix_(order, order)], rtol=1e-12
    )


def test_ranks_as_one_minus_the_joint_survival_and_keeps_far_pairs_apart():
    # -log(SF_x SF_y) is increasing in 1 - SF_x SF_y (Schnitzer et al.'s distance), so wherever
    # the latter does not round to 1 each row ranks alike; where it does (far pairs), the log
    # form still orders them.
    d = random_distances(3)
    means, stds = spread(d)
    from scipy.stats import norm

    joint = norm.sf(d, means[:, None], stds[:, None]) * norm.sf(d, means[None, :], stds[None, :])
    result = mutual_proximity(d)
    for i in range(len(d)):
        keep = (np.arange(len(d)) != i) & (joint[i] > 1e-12)
        assert np.array_equal(
            np.argsort(result[i, keep], kind="stable"), np.argsort(-joint[i, keep], kind="stable")
        )
    far = np.zeros((5, 5))
    far[0, 1:] = far[1:, 0] = [1.0, 2.0, 3.0, 1000.0]
    far[1:, 1:] = 1.0 - np.eye(4)
    row = mutual_proximity(far)[0]
    assert row[1] < row[2] < row[3] < row[4] and np.isfinite(row[4])


def k_occurrence(d: np.ndarray, k: int) -> np.ndarray:
    """How often each model is among the k nearest of the others (Radovanovic et al. 2010)."""
    masked = d + np.diag(np.full(len(d), np.inf))
    nearest = np.argsort(masked, axis=1, kind="stable")[:, :k]
    return np.bincount(nearest.ravel(), minlength=len(d))


def skewness(x: np.ndarray) -> float:
    x = x.astype(float)
    return float(((x - x.mean()) ** 3).mean() / x.std() ** 3)


def test_reduces_hubs_of_high_dimensional_data():
    # Gaussian points in 60 dimensions: the models near the centre are hubs, among the 5 nearest
    # of many others (a right-skewed k-occurrence). Schnitzer et al. (2012, Section 5) show
    # mutual proximity flattens it; here the skewness falls by half or more, and the largest
    # hub appears in fewer lists.
    for seed in (4, 5, 6):
        d = random_distances(seed, n=300)
        before, after = k_occurrence(d, 5), k_occurrence(mutual_proximity(d), 5)
        assert before.sum() == after.sum() == 5 * 300
        assert skewness(before) > 1.0
        assert skewness(after) < 0.5 * skewness(before)
        assert after.max() < before.max()


def test_small_collections():
    assert mutual_proximity(np.zeros((1, 1))).tolist() == [[0.0]]
    # Two models: each has one distance, no spread, nothing to rescale by: 0 apart.
    assert mutual_proximity([[0.0, 2.0], [2.0, 0.0]]).tolist() == [[0.0, 0.0], [0.0, 0.0]]
    # One side without spread adds nothing; the other side still ranks.
    d = np.array([[0.0, 1.0, 1.0, 1.0], [1.0, 0.0, 2.0, 3.0], [1.0, 2.0, 0.0, 4.0]])
    d = np.vstack([d, [1.0, 3.0, 4.0, 0.0]])
    result = mutual_proximity(d)
    means, stds = spread(d)
    assert stds[0] == 0.0
    expected = mutual_proximity_distances(d[:1], means[:1], stds[:1], means, stds)[0]
    assert result[0, 1:].tolist() == expected[1:].tolist()


def line_distances(scale: float = 1.0) -> np.ndarray:
    x = np.array([0.0, 1.0, 3.0, 7.0, 8.0])
    return np.abs(np.subtract.outer(x, x)) * scale


@pytest.mark.parametrize("scale", [1e300, 1e-300, 5e-324, 1e-320, 1e308 / 8])
def test_extreme_magnitudes_give_the_result_of_the_unscaled_matrix(scale):
    # z-scores do not see a common factor; the squares of the spreads would overflow (1e300)
    # or vanish (1e-300: every spread 0, every distance 0) without each row's scaling. The
    # integer distances times a subnormal are exact multiples of it.
    expected = mutual_proximity(line_distances())
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = mutual_proximity(line_distances(scale))
        means, stds = spread(line_distances(scale))
    np.testing.assert_allclose(result, expected, rtol=1e-13, atol=1e-15)
    assert np.array_equal(result, result.T) and (np.diag(result) == 0).all()
    if scale >= 1e-300:
        unscaled = spread(line_distances())
        np.testing.assert_allclose(means, unscaled[0] * scale, rtol=1e-14)
        np.testing.assert_allclose(stds, unscaled[1] * scale, rtol=1e-14)


def test_rows_of_very_different_scales_keep_their_own_spreads():
    # Row 0's two distances are 1e-300 and 2e-300, the others' reach 1e300: each row's spread
    # is its own, by hand.
    d = np.array([[0.0, 1e-300, 2e-300], [1e-300, 0.0, 1e300], [2e-300, 1e300, 0.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = mutual_proximity(d)
    # Each row has two distances: their z-scores are -1 and +1.
    low, high = (
        -math.log(0.5 * math.erfc(-1 / math.sqrt(2))),
        -math.log(0.5 * math.erfc(1 / math.sqrt(2))),
    )
    np.testing.assert_allclose(
        result, [[0, 2 * low, low + high], [2 * low, 0, 2 * high], [low + high, 2 * high, 0]]
    )


def test_equal_distances_are_positive_zeros():
    # Every side uninformative: 0.0, not -0.0 (which a table prints as "-0" and JSON as -0.0).
    result = mutual_proximity(1.0 - np.eye(4))
    assert (result == 0).all() and not np.signbit(result).any()
    # Seven distances of 0.1 have a rounded mean and so a spread of rounding (1.4e-17), which
    # made every z-score +1: equal distances have none.
    assert (mutual_proximity(0.1 * (1.0 - np.eye(8))) == 0).all()
    assert spread(0.1 * (1.0 - np.eye(8)))[1].tolist() == [0.0] * 8
    far = mutual_proximity_distances(np.array([[5.0]]), [1.0], [0.0], [1.0], [0.0])
    assert far.tolist() == [[0.0]] and not np.signbit(far).any()


def test_integer_read_only_masked_and_nested_inputs_are_the_float_matrix():
    d = line_distances()
    expected = mutual_proximity(d)
    frozen = d.copy()
    frozen.flags.writeable = False
    for given in (
        d.astype(np.int64),
        d.astype(np.uint8),
        d.astype(np.float32),
        d.tolist(),
        frozen,
        np.ma.masked_array(d, mask=False),
    ):
        assert np.array_equal(mutual_proximity(given), expected)
    assert mutual_proximity(np.zeros((0, 0))).shape == (0, 0)
    assert mutual_proximity([[5.0]]).tolist() == [[0.0]]


def test_far_queries_stay_finite():
    # A query far outside a model's spread: z = 1e300 / 1e-300 would overflow, and -log SF
    # beyond z = 1.3e154 is infinite; such a side counts as Z_LIMIT, finite, and ranks last.
    result = mutual_proximity_distances(
        np.array([[1e300, 1e-300, 1.0]]), [0.0], [1e-300], [0.0, 0.0, 0.0], [1.0, 1.0, 1.0]
    )
    assert np.isfinite(result).all() and result[0, 0] > result[0, 2] > result[0, 1]


def test_memory_is_the_input_the_result_and_blocks(monkeypatch):
    # No temporary of the matrix's size: the spreads and the rescaling go by blocks of rows.
    import tracemalloc

    import retrieval.hubness

    monkeypatch.setattr(retrieval.hubness, "_BLOCK", 1 << 14)
    d = random_distances(7, n=800, dim=5)
    tracemalloc.start()
    try:
        result = mutual_proximity(d)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert np.array_equal(result, result.T)
    # The result, n**2 floats, and a few blocks of 2**14 entries beside it.
    assert peak < 1.5 * d.nbytes


@pytest.mark.parametrize(
    ("arguments", "match"),
    [
        (([[1.0, np.nan]], [0.0], [1.0], [0.0, 0.0], [1.0, 1.0]), "distances must hold finite"),
        (([[1.0, 2.0]], [0.0], [1.0], [0.0], [1.0]), r"means_y: expected 2 values"),
        (([[1.0]], [0.0], [-1.0], [0.0], [1.0]), "stds_x must hold finite non-negative"),
        (([1.0], [0.0], [1.0], [0.0], [1.0]), "distances must be a matrix, got shape"),
        (([[1.0]], [[0.0]], [1.0], [0.0], [1.0]), "means_x must be a 1-D array"),
        (([[1.0]], ["a"], [1.0], [0.0], [1.0]), "means_x must be a 1-D array of numbers"),
    ],
)
def test_bad_spreads_are_refused(arguments, match):
    with pytest.raises(RetrievalError, match=match):
        mutual_proximity_distances(*arguments)


@pytest.mark.parametrize(
    ("distances", "match"),
    [
        ([[0.0, 1.0]], "square matrix, got shape"),
        ([[0.0, -1.0], [-1.0, 0.0]], "finite non-negative"),
        ([[0.0, np.nan], [np.nan, 0.0]], "finite non-negative"),
        ([[0.0, 1.0, 2.0], [1.0, 0.0, 1.0], [2.5, 1.0, 0.0]], "symmetric"),
        ([["a", "b"], ["c", "d"]], "square matrix of numbers"),
        ("nope", "square matrix"),
        # Not distances, whatever NumPy would convert them to.
        ([[False, True], [True, False]], "got booleans"),
        ([[0, 1 + 1j], [1 - 1j, 0]], "got complex numbers"),
        ([["0", "1"], ["1", "0"]], "got strings"),
        ([[0, None], [None, 0]], "got Python objects"),
        ([[0, 10**400], [10**400, 0]], "got Python objects"),
        (np.ma.masked_array(np.zeros((2, 2)), mask=np.eye(2)), "2 masked entries"),
        (scipy.sparse.csr_matrix(np.ones((2, 2))), "sparse matrix"),
        (np.full((2, 2), np.longdouble("1e400")) * (1 - np.eye(2)), "beyond float64's range"),
        # The first offending entry and the remedy are named.
        (
            [[0.0, 1.0, 2.0], [1.0, 0.0, -3.0], [2.0, -3.0, 0.0]],
            r"negative values, first at \(1, 2\)",
        ),
        (
            [[0.0, 1.0], [np.nextafter(1.0, 2.0), 0.0]],
            r"d\[0, 1\] = 1.0 and d\[1, 0\] = 1.0000000000000002.*\(d \+ d.T\) / 2",
        ),
    ],
)
def test_bad_matrices_are_refused(distances, match):
    with pytest.raises(RetrievalError, match=match):
        mutual_proximity(distances)


def test_evaluate_command_adds_the_mutual_proximity_rows(small_collection, tmp_path, capsys):
    index_path = tmp_path / "index.sqlite"
    retrieval.build_index(small_collection, index_path, ["shape_dna", "hks"], progress=False)
    assert main(["evaluate", str(index_path), "--mutual-proximity"]) == 0
    out = capsys.readouterr().out
    with retrieval.Index(index_path) as index:
        models = index.models()
        labels = [model.label for model in models]
        distances = {}
        for kind in ("shape_dna", "hks"):
            ids, descriptors = index.descriptors(kind)
            assert ids.tolist() == [model.id for model in models]
            distances[kind] = ng.descriptor_distances(descriptors)
            distances[f"{kind}+mp"] = mutual_proximity(distances[kind])
    assert out == retrieval.evaluate(distances, labels).format_table()
    assert "shape_dna+mp" in out and "hks+mp" in out


# ---------------------------------------------------------------------------------------------
# Queries ranked by mutual proximity (retrieval.Searcher).


@pytest.fixture(scope="module")
def small_index(small_collection, tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("hubness") / "index.sqlite"
    retrieval.build_index(small_collection, path, ["shape_dna", "hks"], progress=False)
    return path


def stored(index_path, kind):
    with retrieval.Index(index_path) as index:
        ids, descriptors = index.descriptors(kind)
    return ids, descriptors, ng.descriptor_distances(descriptors)


@pytest.mark.parametrize("kind", ["hks", {"shape_dna": 1.0, "hks": 2.0}])
def test_a_query_by_id_ranks_as_its_row_of_the_collection_matrix(small_index, kind):
    if isinstance(kind, str):
        ids, _, d = stored(small_index, kind)
    else:
        ids, _, d_dna = stored(small_index, "shape_dna")
        _, _, d_hks = stored(small_index, "hks")
        medians = ng.descriptors.REFERENCE_MEDIANS
        d = 1.0 * d_dna / medians["shape_dna"] + 2.0 * d_hks / medians["hks"]
    expected = mutual_proximity(d)
    with retrieval.Searcher(small_index, kind, mutual_proximity=True) as searcher:
        assert searcher.mutual_proximity
        for row, model_id in enumerate(ids.tolist()):
            result = searcher.search(model_id, k=len(ids))
            others = [j for j in range(len(ids)) if j != row]
            order = sorted(others, key=lambda j: (expected[row, j], ids[j]))
            assert result.model_ids.tolist() == ids[order].tolist()
            np.testing.assert_allclose(result.distances, expected[row, order], rtol=1e-12)
            assert result.mutual_proximity and result.to_dict()["mutual_proximity"] is True
            assert "mutual proximity" in result.format_table().splitlines()[0]
            kept = searcher.search(model_id, k=len(ids), include_query=True)
            assert kept.hits[0].model_id == model_id and kept.hits[0].distance == 0.0


def test_an_outside_query_uses_its_own_spread(small_index):
    ids, descriptors, d = stored(small_index, "hks")
    means, stds = spread(d)
    row = d[2]  # the descriptor of model 2 asked as an outside query: its 0 to itself counts
    expected = mutual_proximity_distances(
        row[None, :], np.array([row.mean()]), np.array([row.std()]), means, stds
    )[0]
    result = retrieval.query(small_index, descriptors[2], kind="hks", k=6, mutual_proximity=True)
    order = sorted(range(6), key=lambda j: (expected[j], ids[j]))
    assert result.model_ids.tolist() == ids[order].tolist()
    np.testing.assert_allclose(result.distances, expected[order], rtol=1e-12)


def test_a_large_collection_takes_its_spreads_from_evenly_spaced_references(
    small_index, monkeypatch
):
    import importlib

    module = importlib.import_module("retrieval.query")
    monkeypatch.setattr(module, "MP_REFERENCES", 3)
    ids, descriptors, d = stored(small_index, "hks")
    searcher = retrieval.Searcher.from_descriptors(descriptors, ids.tolist(), mutual_proximity=True)
    references = [0, 2, 5]  # linspace(0, 5, 3) rounded
    means = [np.mean([d[i, r] for r in references if r != i]) for i in range(6)]
    stds = [np.std([d[i, r] for r in references if r != i]) for i in range(6)]
    result = searcher.search(int(ids[1]), k=5)
    expected = mutual_proximity_distances(
        d[1][None, :], np.array([means[1]]), np.array([stds[1]]), np.array(means), np.array(stds)
    )[0]
    order = sorted([0, 2, 3, 4, 5], key=lambda j: (expected[j], ids[j]))
    assert result.model_ids.tolist() == ids[order].tolist()
    np.testing.assert_allclose(result.distances, expected[order], rtol=1e-12)


def test_approximate_candidates_covering_the_collection_rank_as_the_exact_search(small_index):
    pytest.importorskip("faiss")
    ids, descriptors, _ = stored(small_index, "hks")
    exact = retrieval.Searcher.from_descriptors(descriptors, ids.tolist(), mutual_proximity=True)
    approximate = retrieval.Searcher.from_descriptors(
        descriptors, ids.tolist(), mutual_proximity=True, approximate=True, candidates=6
    )
    for model_id in ids.tolist():
        a, b = exact.search(model_id, k=5), approximate.search(model_id, k=5)
        assert a.model_ids.tolist() == b.model_ids.tolist()
        np.testing.assert_allclose(a.distances, b.distances, rtol=1e-12)


def test_mutual_proximity_must_be_a_flag(small_index):
    with pytest.raises(RetrievalError, match="mutual_proximity: expected True or False"):
        retrieval.Searcher(small_index, "hks", mutual_proximity="yes")
    _, descriptors, _ = stored(small_index, "hks")
    with pytest.raises(RetrievalError, match="mutual_proximity: expected True or False"):
        retrieval.Searcher.from_descriptors(descriptors, mutual_proximity=1)


def test_query_command_ranks_by_mutual_proximity(small_index, capsys):
    ids, _, _ = stored(small_index, "hks")
    argv = ["query", str(small_index), "--id", str(ids[0]), "--kind", "hks", "-k", "3"]
    assert main([*argv, "--mutual-proximity"]) == 0
    expected = retrieval.query(small_index, int(ids[0]), kind="hks", k=3, mutual_proximity=True)
    assert capsys.readouterr().out == expected.format_table()


@pytest.mark.parametrize(
    ("weights", "equivalent"),
    [
        ({"shape_dna": 1e300, "hks": 1.0}, (1.0, 1e-300)),
        ({"shape_dna": 1e-300, "hks": 1e-300}, (1.0, 1.0)),
        ({"shape_dna": 1e200, "hks": 2e200}, (1.0, 2.0)),
    ],
)
def test_extreme_weights_rank_as_their_ratios(small_index, weights, equivalent):
    # Mutual proximity does not see a common factor: weights of 1e300 or 1e-300 rank as their
    # ratios (their spreads' squares overflowed or vanished: every distance tied, by id).
    ids, _, d_dna = stored(small_index, "shape_dna")
    _, _, d_hks = stored(small_index, "hks")
    medians = ng.descriptors.REFERENCE_MEDIANS
    d = equivalent[0] * d_dna / medians["shape_dna"] + equivalent[1] * d_hks / medians["hks"]
    expected = mutual_proximity(d)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with retrieval.Searcher(small_index, weights, mutual_proximity=True) as searcher:
            result = searcher.search(int(ids[0]), k=len(ids))
    order = sorted(range(1, len(ids)), key=lambda j: (expected[0, j], ids[j]))
    assert result.model_ids.tolist() == ids[order].tolist()
    np.testing.assert_allclose(result.distances, expected[0, order], rtol=1e-9)


def test_weights_that_overflow_are_refused_when_the_spreads_are_made(small_index):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(RetrievalError, match="make distances overflow float64"):
            retrieval.Searcher(
                small_index, {"shape_dna": 1e308, "hks": 1e308}, mutual_proximity=True
            )


def test_identical_descriptors_are_at_positive_zero(small_index):
    _, descriptors, _ = stored(small_index, "hks")
    searcher = retrieval.Searcher.from_descriptors([descriptors[0]] * 3, mutual_proximity=True)
    for target in (0, descriptors[0], descriptors[1]):
        result = searcher.search(target, k=3)
        assert result.distances.tolist() == [0.0] * len(result.hits)
        assert not np.signbit(result.distances).any()
        assert "-0" not in result.format_table()
