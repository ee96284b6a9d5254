"""The dense path: LAPACK on the full matrices, exact for every k on small problems."""

from __future__ import annotations

import scipy.linalg

from .ritz import backward_errors

#: Problems with at most this many free DOFs may be solved densely: LAPACK's generalized
#: symmetric eigensolver costs O(n^3) time and n^2 floats of memory (11.5 MB at this size),
#: where a Krylov method costs O(n k) a step; see `dense_is_faster` for when it wins.
DENSE_LIMIT = 1200

#: Smallest default block size of the block method, which `dense_is_faster` weighs.
BLOCK_SIZE = 8


def dense_is_faster(n: int, k: int) -> bool:
    """Whether ``solver="auto"`` solves a problem of n free DOFs densely.

    Up to `DENSE_LIMIT` DOFs, and only where a Krylov basis for k eigenpairs (the block
    method's is about ``5 (k + 8)`` vectors in blocks of `BLOCK_SIZE`) would fill more than
    half the space.
    """
    return n <= DENSE_LIMIT and n < 10 * (k + BLOCK_SIZE)


def dense_eigenpairs(a, b, k: int):
    """The k lowest eigenpairs of ``A x = lambda B x`` and their backward errors.

    `scipy.linalg.eigh` with ``subset_by_index`` (LAPACK's ``dsygvx``: reduction to a standard
    problem by the Cholesky factor of ``B``, then only the wanted eigenpairs), B-orthonormal.
    """
    values, vectors = scipy.linalg.eigh(a.toarray(), b.toarray(), subset_by_index=(0, k - 1))
    return values, vectors, backward_errors(a, b, values, vectors)
