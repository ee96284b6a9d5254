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

import numpy as np
from scipy.stats import norm

from .errors import RetrievalError

__all__ = ["mutual_proximity", "mutual_proximity_distances", "spread"]


def spread(distances) -> tuple[np.ndarray, np.ndarray]:
    """The mean and standard deviation of each row of a distance matrix, its diagonal left out.

    Parameters
    ----------
    distances : array_like, shape (n, n)
        Distances among ``n`` models (``d[i, i]`` is a model's distance to itself, not used).

    Returns
    -------
    means, stds : ndarray of float64, shape (n,)
        Of each model's ``n - 1`` distances to the others (population standard deviation; both
        0 for ``n = 1``).
    """
    matrix = _square(distances, "distances")
    n = matrix.shape[0]
    if n < 2:
        return np.zeros(n), np.zeros(n)
    others = matrix[~np.eye(n, dtype=bool)].reshape(n, n - 1)
    return others.mean(axis=1), others.std(axis=1)


def mutual_proximity_distances(distances, means_x, stds_x, means_y, stds_y) -> np.ndarray:
    """``-log SF_x(d) - log SF_y(d)`` for given distances and both sides' spreads.

    The query-time form of `mutual_proximity`: ``distances[i, j]`` from query ``i`` (spread
    ``means_x[i]``, ``stds_x[i]`` over the collection) to model ``j`` (``means_y[j]``,
    ``stds_y[j]``). A side of zero spread (all its distances equal, e.g. in a collection of two)
    says nothing about the scale: its term is 0.

    Parameters
    ----------
    distances : ndarray, shape (m, n)
    means_x, stds_x : ndarray, shape (m,)
    means_y, stds_y : ndarray, shape (n,)

    Returns
    -------
    ndarray of float64, shape (m, n)
        Non-negative, finite.
    """
    d = np.asarray(distances, dtype=np.float64)
    return _side(d, means_x[:, None], stds_x[:, None]) + _side(d, means_y[None, :], stds_y[None, :])


def _side(d: np.ndarray, mean: np.ndarray, std: np.ndarray) -> np.ndarray:
    informative = std > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(informative, (d - mean) / np.where(informative, std, 1.0), -np.inf)
    # logsf(-inf) = 0: an uninformative side adds nothing. logsf is finite for finite z (it
    # falls as -z**2 / 2), so the sum is finite.
    return -norm.logsf(z)


def mutual_proximity(distances) -> np.ndarray:
    """The mutual-proximity distances of a collection (Schnitzer et al. 2012, MP with Gaussians).

    Parameters
    ----------
    distances : array_like, shape (n, n)
        Symmetric distances among ``n`` models (e.g. `nodalgraph.descriptor_distances`), finite
        and non-negative.

    Returns
    -------
    ndarray of float64, shape (n, n)
        ``-log SF_i(d_ij) - log SF_j(d_ij)`` (see the module's notes), symmetric, 0 on the
        diagonal, for `retrieval.evaluate` or `retrieval.retrieval_measures` like any distance
        matrix.

    Raises
    ------
    RetrievalError
        `distances` is not a square matrix of finite non-negative numbers, or not symmetric.

    Notes
    -----
    The spread of model ``i`` is over its distances to the other ``n - 1`` models of the
    matrix, so the result depends on the collection (as the ranking itself does); a query from
    outside it is compared the same way by `retrieval.Searcher` with ``mutual_proximity=True``.
    """
    matrix = _square(distances, "distances")
    if not np.array_equal(matrix, matrix.T):
        raise RetrievalError(
            "distances must be symmetric (d[i, j] == d[j, i]) for mutual proximity: give the "
            "matrix of distances among the models of one collection"
        )
    means, stds = spread(matrix)
    result = mutual_proximity_distances(matrix, means, stds, means, stds)
    # The two terms add in either order to the same float: symmetric to the bit.
    np.fill_diagonal(result, 0.0)
    return result


def _square(distances, name: str) -> np.ndarray:
    try:
        matrix = np.asarray(distances, dtype=np.float64)
    except (TypeError, ValueError):
        raise RetrievalError(f"{name} must be a square matrix of numbers") from None
    if matrix.ndim != 2 or matrix.shape[0] != matrix.shape[1]:
        raise RetrievalError(f"{name} must be a square matrix, got shape {matrix.shape}")
    if not np.isfinite(matrix).all() or (matrix < 0).any():
        raise RetrievalError(f"{name} must hold finite non-negative distances")
    return matrix
