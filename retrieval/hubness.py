"""Mutual proximity: distances rescaled by each model's own spread, against hubs.

In a high-dimensional descriptor space some models ("hubs") come out near to many others, and
the distance scale differs from one region of the collection to another: a model in a dense
class and one in a loose class see different distances to their true neighbours. Mutual
proximity (Schnitzer, Flexer, Schedl and Widmer, *Local and global scaling reduce hubs in
space*, JMLR 13, 2012, Section 4) replaces the distance ``d_xy`` by the probability that a
model drawn at random is farther from **both** ``x`` and ``y`` than they are from each other,
with each model's distances to the collection taken as a Gaussian (their "MP with Gaussian
assumption", independence of the two sides):

    MP(x, y) = SF_x(d_xy) * SF_y(d_xy),    SF_x = the survival function of N(mu_x, sigma_x^2),

``mu_x`` and ``sigma_x`` the mean and standard deviation of ``x``'s distances to the other
models. Two models close by the standards of both neighbourhoods are similar; a hub (small
distances to everything) is not, unless it is close by the other model's standard too. It has no
parameter: it reads the spread of the collection itself, so it needs no labels and is fitted to
nothing.

This module returns the distance ``-log MP(x, y) = -log SF_x(d_xy) - log SF_y(d_xy)``: an
increasing function of the paper's ``1 - MP``, so it ranks alike, but computed by
`scipy.stats.norm.logsf` it does not round to 1 for distant pairs the way ``1 - MP`` does in
floating point, which would leave the end of every ranking in ties.

Measured on the SHREC'07 dev set it raises the first tier of every descriptor kind
(`benchmarks/README.md`, "Descriptors").
"""

from __future__ import annotations

import math
import sys

import numpy as np
import scipy.sparse
from scipy.stats import norm

from .errors import RetrievalError

__all__ = ["Z_LIMIT", "moments", "mutual_proximity", "mutual_proximity_distances", "spread"]

#: The z-score at which a side's term stops growing: ``-log SF(z)`` is about ``z**2 / 2``, here
#: an eighth of float's largest, so that the two sides sum to a finite float (beyond about
#: 1.3e154 `scipy.stats.norm.logsf` is ``-inf``). Within a matrix ``|z| <= sqrt(n)``
#: (Samuelson's inequality): only a query far outside a model's spread comes near it, and such
#: models tie.
Z_LIMIT = math.sqrt(sys.float_info.max) / 2

#: Entries of a block of rows: the temporaries of `mutual_proximity` are a few blocks of this
#: size beside the input and the result, not matrices of the collection's size.
_BLOCK = 1 << 20


def moments(values) -> tuple[np.ndarray, np.ndarray]:
    """The mean and population standard deviation of each row (the last axis) of `values`.

    Each row is scaled by the power of two that brings its largest value into [0.5, 1) and the
    results are scaled back: NumPy's ``mean`` and ``std`` to the bit wherever those neither
    overflow nor underflow (a power of two scales every step exactly), and right where they
    would (the squares of distances of 1e200 overflow, of 1e-200 vanish). A row of equal
    values has the mean of that value and no spread, exactly.

    Parameters
    ----------
    values : ndarray of float64, shape (..., m)
        Finite and non-negative (distances), ``m >= 1``.

    Returns
    -------
    means, stds : ndarray of float64, shape (...)
    """
    values = np.asarray(values, dtype=np.float64)
    largest = values.max(axis=-1, keepdims=True)
    _, exponent = np.frexp(largest)
    scaled = np.ldexp(values, -exponent)
    exponent = exponent[..., 0]
    means, stds = np.ldexp(scaled.mean(axis=-1), exponent), np.ldexp(scaled.std(axis=-1), exponent)
    # Equal values have no spread; their rounded mean (seven of 0.1 sum to 0.7000000000000001)
    # would make one of about 1e-17 of them, and every z-score +-1.
    equal = (values.min(axis=-1, keepdims=True) == largest)[..., 0]
    return np.where(equal, largest[..., 0], means), np.where(equal, 0.0, stds)


def spread(distances) -> tuple[np.ndarray, np.ndarray]:
    """The mean and standard deviation of each row of a distance matrix, its diagonal left out.

    Parameters
    ----------
    distances : array_like, shape (n, n)
        Distances among ``n`` models (``d[i, i]`` is a model's distance to itself, not used),
        finite and non-negative.

    Returns
    -------
    means, stds : ndarray of float64, shape (n,)
        Of each model's ``n - 1`` distances to the others (`moments`: the population standard
        deviation; both 0 for ``n = 1``).

    Raises
    ------
    RetrievalError
        As `mutual_proximity` (but the matrix need not be symmetric).
    """
    return _spread(_square(distances, symmetric=False))


def _spread(matrix: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    n = matrix.shape[0]
    means, stds = np.zeros(n), np.zeros(n)
    if n < 2:
        return means, stds
    for rows in _row_blocks(n):
        others = np.ones((len(rows), n), dtype=bool)
        others[np.arange(len(rows)), rows] = False
        means[rows], stds[rows] = moments(matrix[rows][others].reshape(len(rows), n - 1))
    return means, stds


def _row_blocks(n: int):
    step = max(1, _BLOCK // max(n, 1))
    for start in range(0, n, step):
        yield np.arange(start, min(n, start + step))


def mutual_proximity_distances(distances, means_x, stds_x, means_y, stds_y) -> np.ndarray:
    """``-log SF_x(d) - log SF_y(d)`` for given distances and both sides' spreads.

    The query-time form of `mutual_proximity`: ``distances[i, j]`` from query ``i`` (spread
    ``means_x[i]``, ``stds_x[i]`` over the collection) to model ``j`` (``means_y[j]``,
    ``stds_y[j]``). A side of zero spread (all its distances equal, e.g. in a collection of two)
    says nothing about the scale: its term is 0. A z-score beyond `Z_LIMIT` counts as
    `Z_LIMIT`.

    Parameters
    ----------
    distances : array_like, shape (m, n)
    means_x, stds_x : array_like, shape (m,)
    means_y, stds_y : array_like, shape (n,)
        All finite and non-negative (the spreads e.g. from `spread` or `moments`).

    Returns
    -------
    ndarray of float64, shape (m, n)
        Non-negative and finite (no ``-0.0``).

    Raises
    ------
    RetrievalError
        Arrays of other shapes, or values that are not finite non-negative numbers.
    """
    d = _numbers(distances, "distances", 2, "a matrix")
    m, n = d.shape
    given = {"means_x": means_x, "stds_x": stds_x, "means_y": means_y, "stds_y": stds_y}
    sides = {}
    for name, value in given.items():
        sides[name] = _numbers(value, name, 1, "a 1-D array")
        expected = m if name.endswith("_x") else n
        if sides[name].shape != (expected,):
            axis = "row" if name.endswith("_x") else "column"
            raise RetrievalError(
                f"{name}: expected {expected} values (one per {axis} of distances, shape "
                f"{d.shape}), got shape {sides[name].shape}"
            )
    return _rescaled(
        d,
        sides["means_x"][:, None],
        sides["stds_x"][:, None],
        sides["means_y"][None, :],
        sides["stds_y"][None, :],
    )


def _rescaled(d, mean_x, std_x, mean_y, std_y) -> np.ndarray:
    # The two terms add in either order to the same float: `mutual_proximity` is symmetric to
    # the bit. 0.0 - logsf: an uninformative side is +0.0, not -0.0.
    return (0.0 - _log_survival(d, mean_x, std_x)) - _log_survival(d, mean_y, std_y)


def _log_survival(d: np.ndarray, mean: np.ndarray, std: np.ndarray) -> np.ndarray:
    informative = std > 0
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        # d - mean of two non-negative floats cannot overflow; the quotient can, far out.
        z = np.where(informative, (d - mean) / np.where(informative, std, 1.0), -np.inf)
    # logsf(-inf) = 0: an uninformative side adds nothing.
    return norm.logsf(np.minimum(z, Z_LIMIT))


def mutual_proximity(distances) -> np.ndarray:
    """The mutual-proximity distances of a collection (Schnitzer et al. 2012, MP with Gaussians).

    Parameters
    ----------
    distances : array_like, shape (n, n)
        Symmetric distances among ``n`` models (e.g. `nodalgraph.descriptor_distances`): real
        numbers (integers or floats), finite and non-negative; the diagonal is not used.

    Returns
    -------
    ndarray of float64, shape (n, n)
        ``-log SF_i(d_ij) - log SF_j(d_ij)`` (see the module's notes), symmetric to the bit, 0 on
        the diagonal, finite, for `retrieval.evaluate` or `retrieval.retrieval_measures` like
        any distance matrix. Unchanged by a common factor of the distances.

    Raises
    ------
    RetrievalError
        `distances` is not a square matrix of real numbers (booleans, complex numbers,
        strings, objects, a sparse matrix, masked entries), holds NaN, infinite, negative
        values or values beyond float64's range, or is not symmetric; the message names the
        first offending entry.

    Notes
    -----
    The spread of model ``i`` is over its distances to the other ``n - 1`` models of the
    matrix, so the result depends on the collection (as the ranking itself does); a query from
    outside it is compared the same way by `retrieval.Searcher` with ``mutual_proximity=True``.
    A matrix of small distances is first scaled by a power of two so that its largest is in
    [0.5, 1), exactly: subnormal distances keep their ratios. The temporaries are blocks of
    rows: the memory is the input's, the result's and a few megabytes.
    """
    matrix = _square(distances, symmetric=True)
    n = matrix.shape[0]
    result = np.zeros((n, n))
    if n < 2:
        return result
    largest = float(matrix.max())
    if 0.0 < largest < 0.5:
        matrix = np.ldexp(matrix, -int(np.frexp(largest)[1]))
    means, stds = _spread(matrix)
    for rows in _row_blocks(n):
        result[rows] = _rescaled(
            matrix[rows], means[rows, None], stds[rows, None], means[None, :], stds[None, :]
        )
        result[rows, rows] = 0.0
    return result


def _numbers(value, name: str, ndim: int, what: str) -> np.ndarray:
    """`value` as a float64 array of `ndim` dimensions (`what`, for the messages) of finite
    non-negative real numbers."""
    if scipy.sparse.issparse(value):
        raise RetrievalError(
            f"{name} is a sparse matrix: every pair needs its distance; pass a dense array "
            f"({name}.toarray())"
        )
    if isinstance(value, np.ma.MaskedArray):
        if np.ma.is_masked(value):
            raise RetrievalError(
                f"{name} is a masked array with {int(np.ma.count_masked(value))} masked "
                "entries: every pair needs its distance; fill them or drop those models"
            )
        value = np.ma.getdata(value)
    try:
        array = np.asarray(value)
    except (TypeError, ValueError) as exc:
        raise RetrievalError(
            f"{name} must be {what} of numbers, got a {type(value).__name__} that is not a "
            f"rectangular array ({exc})"
        ) from None
    if array.ndim != ndim:
        raise RetrievalError(f"{name} must be {what}, got shape {array.shape}")
    if array.dtype.kind not in "iuf":
        got = {
            "b": "booleans",
            "c": "complex numbers",
            "U": "strings",
            "S": "bytes",
            "O": "Python objects (a ragged or mixed sequence, or integers beyond 64 bits?)",
        }.get(array.dtype.kind, f"dtype {array.dtype}")
        raise RetrievalError(
            f"{name} must be {what} of numbers (integers or floats), got {got}; convert them "
            "to distances first"
        )
    for rows in _row_blocks(len(array)):
        block = array[rows]
        for defect, bad in (("NaN or infinite", ~np.isfinite(block)), ("negative", block < 0)):
            if bad.any():
                at = tuple(int(i) for i in np.argwhere(bad)[0])
                at = (int(rows[0]) + at[0], *at[1:])
                raise RetrievalError(
                    f"{name} must hold finite non-negative numbers, but holds {defect} values, "
                    f"first at {at if ndim == 2 else at[0]}"
                )
    with np.errstate(over="ignore"):
        matrix = array.astype(np.float64, copy=False)
    if array.dtype.itemsize > 8 and not np.isfinite(matrix).all():
        raise RetrievalError(
            f"{name} holds values beyond float64's range (1.8e308); divide them by a common "
            "factor (mutual proximity does not change)"
        )
    return matrix


def _square(distances, *, symmetric: bool) -> np.ndarray:
    matrix = _numbers(distances, "distances", 2, "a square matrix")
    if matrix.shape[0] != matrix.shape[1]:
        raise RetrievalError(f"distances must be a square matrix, got shape {matrix.shape}")
    if symmetric:
        for rows in _row_blocks(len(matrix)):
            unequal = matrix[rows] != matrix[:, rows].T
            if unequal.any():
                i, j = np.argwhere(unequal)[0]
                i = int(rows[0] + i)
                raise RetrievalError(
                    f"distances must be symmetric for mutual proximity, but d[{i}, {j}] = "
                    f"{float(matrix[i, j])!r} and d[{j}, {i}] = {float(matrix[j, i])!r}: give "
                    "the distances among the models of one collection, or (d + d.T) / 2"
                )
    return matrix
