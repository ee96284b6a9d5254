"""Block shift-invert Lanczos with full reorthogonalization.

With the factorization of ``A - sigma B``, the eigenvalues ``lambda`` of ``A x = lambda B x``
nearest ``sigma`` are the largest eigenvalues ``theta = 1 / (lambda - sigma)`` of
``T = (A - sigma B)^-1 B``, self-adjoint in the B inner product (Ericsson and Ruhe 1980). The
block method builds a B-orthonormal basis of a block Krylov space of ``T`` (Golub and Underwood
1977; Grimes, Lewis and Simon 1994): each step solves a block of right-hand sides with one call
to the factorization, and every orthogonalization is a matrix-matrix product, where ARPACK
works one vector at a time. A block of start vectors finds up to a block's worth of copies of a
repeated eigenvalue in exact arithmetic; the caller enlarges the block when a cluster of the
computed eigenvalues is as large as the block (`ClusterTooLarge`).
"""

from __future__ import annotations

import numpy as np

from .arpack import START_SEED
from .factorization import Indefinite
from .ritz import best_copies_first, error_bounds, largest_cluster, one_norms, ritz_pairs

#: Fewest block steps the block method takes by default before it gives up. The steps to
#: convergence follow the gaps around the k-th eigenvalue, not k: for k = 3 on the
#: 3,596-vertex "3holes" model the method needs 12 steps, where ``8 (k + p) / p`` allows 11.
MIN_BLOCK_STEPS = 32

#: Loss of B-orthogonality the basis may keep: a reorthogonalization coefficient below this
#: (relative to the vector) is not applied. Far below the semi-orthogonality level
#: sqrt(eps) ~ 1.5e-8 under which the projected matrix is exact to rounding and no spurious
#: copies appear (Simon 1984, Theorem 4), and at the level of the solves' own rounding errors.
ORTHOGONALITY = 1e-12

#: Largest number of block steps between two convergence checks.
MAX_STEPS_BETWEEN_CHECKS = 6


class NotAccepted(Exception):
    """The block method stopped without a result it can vouch for; the message says why."""


class ClusterTooLarge(NotAccepted):
    """A run of eigenvalues not certified distinct is as long as the block: copies may be
    missing. `size` is the run's length, `n_solves` the right-hand sides the run solved."""

    def __init__(self, message: str, size: int, n_solves: int):
        super().__init__(message)
        self.size = size
        self.n_solves = n_solves


def block_lanczos(a, b, shifted, solve, k, shift, target, block_size, max_steps):
    """The k eigenpairs of ``A x = lambda B x`` nearest `shift`, with B-orthonormal vectors.

    The basis ``V`` (the rows of `basis`) is B-orthonormal and ``T V_j = V H_j + Z R E_j^T`` with
    ``H_j = V^T B T V`` symmetric, so a Ritz pair ``(theta, V y)`` of ``H_j`` has residual
    ``T x - theta x = Z R y_last`` and, multiplied by ``(A - sigma B) / theta``, the residual
    ``A x - lambda B x = -(A - sigma B) Z R y_last / theta`` for ``lambda = sigma + 1 / theta``
    (Ericsson and Ruhe 1980, eq. 3.4): a convergence check costs the eigenpairs of ``H_j`` and a
    p x p Gram matrix, without forming the Ritz vectors. The run keeps ``p`` guard vectors
    beyond the k wanted and stops when every wanted backward-error estimate is at most `target`;
    a final Rayleigh-Ritz step (`ritz_pairs`) measures the true backward errors.

    Parameters
    ----------
    a, b : scipy.sparse.csr_matrix
        The pencil.
    shifted : scipy.sparse.csr_matrix
        ``A - shift B``.
    solve : callable
        Solves ``(A - shift B) X = R`` for a block ``R``.
    k : int
    shift : float
    target : float
        Largest backward error accepted (10 times this after the final step).
    block_size : int
    max_steps : int or None
        Most block steps (default: until the basis holds about ``8 (k + block_size)`` vectors,
        and at least `MIN_BLOCK_STEPS` steps).

    Returns
    -------
    values, vectors, errors, info
        Ascending eigenvalues, B-orthonormal eigenvectors, backward errors, counts of the run.

    Raises
    ------
    NotAccepted
        No convergence within the basis allowed, or backward errors above ``10 target``.
    ClusterTooLarge
        A cluster as large as the block (the caller repeats with a larger block).
    Indefinite
        ``A - shift B`` is not positive definite.
    """
    n = a.shape[0]
    p = min(block_size, n // 4)
    want = min(k + p, n - 2 * p)
    steps = max_steps if max_steps is not None else max(8 * (k + p) // p, MIN_BLOCK_STEPS)
    # Up to all but a block of the space: past it, fresh directions B-orthogonal to the basis
    # (for an invariant subspace, `orthonormalize_within`) would be too few to exist.
    capacity = min(n - p, (steps + 1) * p)
    if want < k + 1 or want + 2 * p > capacity:
        raise NotAccepted(
            f"block method: k={k} with block_size={p} needs a basis of more than "
            f"{capacity} vectors (at most n - block_size = {n - p}); ask for fewer eigenpairs "
            "(k), raise maxiter, or use solver='arpack' or 'dense'"
        )
    norms = one_norms(a, b)
    norm_a, norm_b = norms
    basis = np.empty((capacity, n))
    projected = np.zeros((capacity, capacity))
    rng = np.random.default_rng(START_SEED)
    block, b_block = b_orthonormalize(rng.standard_normal((n, p)), basis[:0], b, rng)
    basis[:p] = block.T
    recent_b = (b_block,)  # B times the last one or two blocks: the short recurrence's terms
    size = n_reorthogonalized = 0
    next_check, last_check = want + p, None
    estimate = np.inf
    while size + 2 * p <= capacity and estimate > target:
        size += p  # the last block is in the basis (each step writes the next one there)
        image = solve(b_block)
        block, b_block, coefficients, coupling, reorthogonalized = lanczos_step(
            image, basis[:size], recent_b, b, rng
        )
        basis[size : size + p] = block.T
        n_reorthogonalized += reorthogonalized
        recent_b = (recent_b[-1], b_block)
        projected[:size, size - p : size] = coefficients
        projected[size - p : size, :size] = coefficients.T
        if size < next_check:
            continue
        theta, y = np.linalg.eigh(projected[:size, :size])
        theta, y = theta[size - want :], y[:, size - want :]
        if theta[0] <= 0:
            raise Indefinite(
                f"block method: a Ritz value of T is {theta[0]:.3g} <= 0, so A - sigma B is "
                f"not positive definite for sigma={shift:g}; pass a more negative sigma"
            )
        values = shift + 1.0 / theta
        image_shifted = shifted @ block
        weights = coupling @ y[-p:]
        gram = image_shifted.T @ image_shifted
        residual = np.sqrt(np.maximum(np.sum(weights * (gram @ weights), axis=0), 0.0)) / theta
        # |x|_2 >= 1 / sqrt(|B|_1) for a B-unit x, so this bounds the backward error from above.
        wanted = (residual * np.sqrt(norm_b) / (norm_a + np.abs(values) * norm_b))[-k:]
        estimate = float(wanted.max())
        next_check = size + p * steps_to_next_check(estimate, last_check, size, p, target)
        last_check = (size, estimate)
    info = {
        "n_solves": size,
        "basis_size": size,
        "block_size": p,
        "reorthogonalized_steps": n_reorthogonalized,
    }
    if estimate > target:
        raise NotAccepted(
            f"block method did not converge in {size // p} block steps (basis of {size} "
            f"vectors, largest backward error {estimate:.1e} > {target:.0e}); raise maxiter, "
            "ask for fewer eigenpairs (k), loosen tol, pass a shift sigma nearer the wanted "
            "eigenvalues, or use solver='arpack'"
        )
    vectors = basis[:size].T @ y
    del basis
    values, vectors, errors = ritz_pairs(a, b, vectors, norms)
    bounds = error_bounds(values, vectors, errors, norms)
    order = best_copies_first(values, errors, bounds, k)
    values, vectors, errors, bounds = values[order], vectors[:, order], errors[order], bounds[order]
    if errors[:k].max() > 10 * target:
        raise NotAccepted(
            f"block method: backward errors up to {errors[:k].max():.1e} after the final "
            f"Rayleigh-Ritz step, above {10 * target:.0e}; use solver='arpack'"
        )
    # The guard vectors past the first one that has not converged say nothing.
    settled = k + int(np.argmin(np.append(errors[k:] <= 10 * target, False)))
    cluster = largest_cluster(values[:settled], bounds[:settled])
    if cluster >= p:
        raise ClusterTooLarge(
            f"block method: a cluster of {cluster} eigenvalues is as large as the block "
            f"({p}), so copies may be missing; use solver='arpack' or 'dense'",
            cluster,
            size,
        )
    return values[:k], vectors[:, :k], errors[:k], info


def steps_to_next_check(current, last_check, size, p, target) -> int:
    """Block steps to take before the next convergence check.

    Residuals of Krylov methods fall about geometrically once the wanted Ritz values have
    settled (Saad 2011, Section 6.6), and faster later (Parlett 1998, Section 12.4): half the
    steps the rate since the last check predicts, at least one and at most
    `MAX_STEPS_BETWEEN_CHECKS`, keeps the checks few without overshooting when the rate
    speeds up. Without a rate yet (the first check, or a rising estimate), the next step.
    """
    if current <= target or last_check is None:
        return 1
    last_size, last_value = last_check
    rate = (current / last_value) ** (p / (size - last_size))
    if not 0.0 < rate < 1.0:
        return 1
    predicted = np.log(target / current) / np.log(rate)
    return int(np.clip(np.ceil(0.5 * predicted), 1, MAX_STEPS_BETWEEN_CHECKS))


def lanczos_step(image, basis, recent_b, b, rng):
    """B-orthonormalize the image ``T Z_j`` of the last block: one block Lanczos step.

    The three-term block recurrence against the last one or two blocks (whose B-products
    `recent_b` the previous steps kept) removes every component but rounding errors; a full
    reorthogonalization against the whole basis follows (Parlett 1998, Section 13.8), applied
    only where a coefficient exceeds `ORTHOGONALITY` relative to the block, so that the basis
    stays B-orthogonal to that level.

    Returns ``Q`` (n, p), ``B Q``, the coefficients ``basis B image`` (m, p), ``R`` (p, p) with
    ``image = basis^T coefficients + Q R``, and whether the reorthogonalization was applied.
    """
    m, p = basis.shape[0], image.shape[1]
    local = basis[m - p * len(recent_b) :]
    projection = np.vstack([b_recent.T @ image for b_recent in recent_b])
    block = image - local.T @ projection
    coefficients = np.zeros((m, p))
    coefficients[m - local.shape[0] :] = projection
    b_block = b @ block
    norms = np.sqrt(np.maximum(np.einsum("ij,ij->j", block, b_block), 0.0))
    correction = basis @ b_block
    reorthogonalized = bool(np.max(np.abs(correction) / norms) > ORTHOGONALITY)
    if reorthogonalized:
        block -= (correction.T @ basis).T
        coefficients += correction
        b_block = b @ block
    # |image|_B^2 = |projection|^2 + |block|_B^2 by Pythagoras in the B inner product.
    scale = np.sqrt(np.max(np.sum(projection**2, axis=0) + norms**2))
    q, b_q, coupling = orthonormalize_within(block, b_block, basis, b, rng, scale)
    return q, b_q, coefficients, coupling, reorthogonalized


def b_orthonormalize(block, basis, b, rng):
    """B-orthonormalize `block` against the rows of `basis` and within itself: ``Q`` and ``B Q``.

    Block classical Gram-Schmidt twice ("twice is enough", Giraud et al. 2005), then
    `orthonormalize_within`.
    """
    b_block = b @ block
    scale = np.sqrt(np.max(np.sum(block * b_block, axis=0)))
    if basis.shape[0]:
        for _ in range(2):
            block = block - basis.T @ (basis @ b_block)
            b_block = b @ block
    q, b_q, _ = orthonormalize_within(block, b_block, basis, b, rng, scale)
    return q, b_q


def orthonormalize_within(block, b_block, basis, b, rng, scale):
    """``block = Q R`` with ``Q`` B-orthonormal, from the Gram matrix's eigendecomposition.

    The orthogonality error of one sweep is about ``eps cond(gram)`` (Yamamoto et al. 2015,
    Theorem 3.3), so a second sweep runs when ``cond(gram) > 1e3``; it uses
    ``B (Z M) = (B Z) M`` rather than a sparse product. Directions whose B-norm fell below
    1e-10 of `scale` (the norm before the projections) are numerically inside the span of
    `basis` (an invariant subspace); they are replaced by random directions B-orthogonal to it,
    with zero rows in ``R``. Returns ``Q``, ``B Q`` and ``R``.
    """
    p = block.shape[1]
    coupling = np.eye(p)
    for sweep in range(2):
        gram = block.T @ b_block
        s, q = np.linalg.eigh(0.5 * (gram + gram.T))  # ascending: s[0] is the smallest
        if sweep == 0 and s[0] <= (1e-10 * scale) ** 2:
            lost = s <= (1e-10 * scale) ** 2
            fresh, b_fresh = b_orthonormalize(
                rng.standard_normal((block.shape[0], int(lost.sum()))), basis, b, rng
            )
            transform = q[:, ~lost] / np.sqrt(s[~lost])
            block = np.hstack([block @ transform, fresh])
            b_block = np.hstack([b_block @ transform, b_fresh])
            coupling = np.vstack(
                [np.sqrt(s[~lost])[:, None] * q[:, ~lost].T, np.zeros((lost.sum(), p))]
            )
            continue
        root = np.sqrt(s)
        transform = q / root
        block = block @ transform
        b_block = b_block @ transform
        coupling = (root[:, None] * q.T) @ coupling
        if sweep == 1 or s[0] >= 1e-3 * s[-1]:
            break
    return block, b_block, coupling
