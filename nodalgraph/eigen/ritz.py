"""What every path does with approximate eigenvectors: Rayleigh-Ritz, backward errors, signs.

Also the two decisions about repeated eigenvalues that only the computed error bounds can make:
whether a run of eigenvalues is resolved (`largest_cluster`) and which copies of a multiple
eigenvalue cut by ``k`` are returned (`best_copies_first`).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg
import scipy.sparse.linalg as spla

#: Largest deviation of the Ritz vectors' Gram matrix ``X^T B X`` from the identity for which
#: they are returned with their Rayleigh quotients as they are: a tenth of the
#: B-orthonormality (1e-10) that a `Spectrum` promises.
RITZ_ORTHONORMALITY = 1e-11


def one_norms(a, b) -> tuple[float, float]:
    """``(|A|_1, |B|_1)``, the scales of the normwise backward error."""
    return float(spla.norm(a, 1)), float(spla.norm(b, 1))


def scaled_errors(values, vectors, residual, norms) -> np.ndarray:
    """``|A x - lambda B x| / ((|A|_1 + |lambda| |B|_1) |x|)`` column by column.

    The normwise backward error of an approximate eigenpair of the pencil (Higham and Higham
    1998, Theorem 3.1), from the residual ``A x - lambda B x`` and ``norms = (|A|_1, |B|_1)``.
    """
    norm_a, norm_b = norms
    scale = (norm_a + np.abs(values) * norm_b) * np.linalg.norm(vectors, axis=0)
    return np.linalg.norm(residual, axis=0) / scale


def backward_errors(a, b, values, vectors, norms=None) -> np.ndarray:
    """The normwise backward errors (`scaled_errors`) of the pairs ``(values, vectors)``."""
    norms = norms if norms is not None else one_norms(a, b)
    return scaled_errors(values, vectors, a @ vectors - (b @ vectors) * values, norms)


def rayleigh_ritz(a, b, basis, norms=None):
    """Eigenpairs of the pencil projected on the columns of `basis`, and their backward errors.

    The projected pencil ``(X^T A X, X^T B X)`` is solved densely (LAPACK's ``dsygvd`` through
    `scipy.linalg.eigh`), so the vectors ``X C`` are B-orthonormal to rounding error whatever the
    orthogonality of `basis` (Parlett 1998, Section 11.4). Returns the ascending eigenvalues, the
    vectors and their backward errors.
    """
    a_basis, b_basis = a @ basis, b @ basis
    projected_a = basis.T @ a_basis
    projected_b = basis.T @ b_basis
    values, coefficients = scipy.linalg.eigh(
        0.5 * (projected_a + projected_a.T), 0.5 * (projected_b + projected_b.T)
    )
    vectors = basis @ coefficients
    residual = a_basis @ coefficients - (b_basis @ coefficients) * values
    norms = norms if norms is not None else one_norms(a, b)
    return values, vectors, scaled_errors(values, vectors, residual, norms)


def ritz_pairs(a, b, vectors, norms):
    """The Ritz pairs of a nearly B-orthonormal set of vectors, ascending, and backward errors.

    Ritz vectors of a basis kept B-orthogonal to rounding are B-orthonormal to about that level:
    when their Gram matrix is within `RITZ_ORTHONORMALITY` of the identity they are returned
    with their Rayleigh quotients (as accurate as the Rayleigh-Ritz values: both err by the
    square of the residual over the gap, Parlett 1998, Theorem 11.7.1), else `rayleigh_ritz`
    makes them orthonormal to rounding.
    """
    a_vectors, b_vectors = a @ vectors, b @ vectors
    gram = vectors.T @ b_vectors
    if np.max(np.abs(gram - np.eye(gram.shape[0]))) > RITZ_ORTHONORMALITY:
        return rayleigh_ritz(a, b, vectors, norms)
    values = np.einsum("ij,ij->j", vectors, a_vectors) / np.diag(gram)
    order = np.argsort(values, kind="stable")
    values, vectors = values[order], vectors[:, order]
    residual = a_vectors[:, order] - b_vectors[:, order] * values
    return values, vectors, scaled_errors(values, vectors, residual, norms)


def error_bounds(values, vectors, errors, norms) -> np.ndarray:
    """First-order bounds on the eigenvalue errors: backward error times condition number.

    The condition number of a simple eigenvalue of the pencil is
    ``(|A| + |lambda| |B|) |x|^2 / (x^T B x)`` (Higham and Higham 1998, eq. 3.4); the vectors
    are B-unit, so ``x^T B x = 1``.
    """
    norm_a, norm_b = norms
    squared = np.einsum("ij,ij->j", vectors, vectors)
    return errors * (norm_a + np.abs(values) * norm_b) * squared


def unresolved(values, bounds) -> np.ndarray:
    """``close[i]``: values i and i + 1 lie within the sum of their error bounds of each other.

    Neighbours that close may be copies of one eigenvalue (`largest_cluster`,
    `best_copies_first`).
    """
    return np.diff(values) <= bounds[:-1] + bounds[1:]


def largest_cluster(values, bounds) -> int:
    """Size of the largest run of eigenvalues not certified to be distinct.

    A block Krylov method finds at most a block's worth of copies of a multiple eigenvalue in
    exact arithmetic (Golub and Underwood 1977): a run as long as the block may miss copies.
    """
    close = unresolved(values, bounds)
    sizes = np.diff(np.flatnonzero(np.concatenate([[True], ~close, [True]])))
    return int(sizes.max())


def best_copies_first(values, errors, bounds, k) -> np.ndarray:
    """An order of the pairs that puts the best converged copies of the k-th eigenvalue first.

    Where the k-th and the (k+1)-th computed eigenvalues are not certified distinct
    (`unresolved`), k cuts one multiple eigenvalue, or a cluster the computation cannot resolve,
    and which of its copies count among the k lowest is not defined by the values: their
    Rayleigh quotients differ by rounding. The convergence test vouches for the copies nearest
    convergence, while the others of the cluster may lag by a factor of 30 (icosphere(5),
    k = 50 cuts the 15 copies of l = 7). So the run of mutually unresolved values around the
    cut is ordered by backward error, the slots below the cut take the best of them, and each
    side of the cut is then ascending. Elsewhere the order stays ascending.

    Returns the permutation of the positions of `values` (ascending).
    """
    order = np.arange(values.size)
    if k >= values.size:
        return order
    close = unresolved(values, bounds)
    if not close[k - 1]:
        return order
    low = k - 1
    while low > 0 and close[low - 1]:
        low -= 1
    high = k
    while high < close.size and close[high]:
        high += 1
    run = np.arange(low, high + 1)
    best = run[np.argsort(errors[run], kind="stable")]
    below, above = np.sort(best[: k - low]), np.sort(best[k - low :])
    order[low : high + 1] = np.concatenate([below, above])
    return order


def normalize_signs(vectors: np.ndarray) -> None:
    """Flip each column, in place, so that its entry of largest magnitude is positive.

    The first index within a relative 1e-8 of the peak decides, so that rounding between
    near-equal antipodal values cannot flip a sign from one run or machine to another.
    """
    peak = np.maximum(vectors.max(axis=0), -vectors.min(axis=0))
    threshold = peak * (1.0 - 1e-8)
    index = np.argmax((vectors >= threshold) | (vectors <= -threshold), axis=0)
    signs = np.sign(vectors[index, np.arange(vectors.shape[1])])
    signs[signs == 0] = 1.0
    vectors *= signs
