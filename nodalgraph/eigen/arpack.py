"""ARPACK's implicitly restarted shift-invert Lanczos, with a final Rayleigh-Ritz step."""

from __future__ import annotations

import numpy as np
import scipy.sparse.linalg as spla

from ..errors import SolverError
from .factorization import Indefinite
from .ritz import rayleigh_ritz

#: Seed of the start vectors: the same problem gives the same eigenvectors in every process.
START_SEED = 20090301


def arpack_eigenpairs(a, b, solve, k: int, shift: float, tol: float, maxiter: int | None):
    """The k eigenpairs of ``A x = lambda B x`` nearest `shift`, by ARPACK in shift-invert mode.

    `scipy.sparse.linalg.eigsh` (Lehoucq, Sorensen and Yang 1998, mode 3) on
    ``(A - sigma B)^-1 B`` with the given `solve`; a Rayleigh-Ritz step on ``(A, B)`` then makes
    the vectors B-orthonormal to rounding error and gives the backward errors.

    Returns the ascending eigenvalues, the vectors, their backward errors and ``{"basis_size"}``.

    Raises
    ------
    Indefinite
        An eigenvalue lies below the shift: the shift is inside the spectrum (an LU
        factorization of an indefinite ``A - sigma B`` does not see that).
    SolverError
        No convergence, or k too large for ARPACK.
    """
    n = a.shape[0]
    if k >= n - 1:
        raise SolverError(
            f"eigensolve: ARPACK computes at most n - 2 = {n - 2} eigenpairs, k={k} asked; "
            "use solver='dense'"
        )
    inverse = spla.LinearOperator((n, n), matvec=solve, dtype=np.float64)
    start = np.random.default_rng(START_SEED).standard_normal(n)
    basis_size = min(n, max(2 * k + 1, k + 32))
    try:
        _, vectors = spla.eigsh(
            a,
            k=k,
            M=b,
            sigma=shift,
            which="LM",
            OPinv=inverse,
            v0=start,
            ncv=basis_size,
            tol=tol,
            maxiter=maxiter if maxiter is not None else max(1000, 10 * n),
        )
    except spla.ArpackNoConvergence as exc:
        raise SolverError(
            f"eigensolve: ARPACK did not converge for k={k} ({len(exc.eigenvalues)} converged); "
            "raise maxiter, ask for fewer eigenpairs or pass a shift sigma nearer the wanted "
            "eigenvalues"
        ) from None
    except spla.ArpackError as exc:
        raise SolverError(
            f"eigensolve: ARPACK failed for k={k} with sigma={shift:g} ({exc}); pass a shift "
            "sigma nearer the wanted eigenvalues or use solver='block'"
        ) from None
    values, vectors, errors = rayleigh_ritz(a, b, vectors)
    if values[0] < shift:
        raise Indefinite(f"an eigenvalue {values[0]:.4g} lies below the shift {shift:.4g}")
    return values, vectors, errors, {"basis_size": basis_size}
