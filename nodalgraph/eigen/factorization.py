"""The sparse factorization of ``A - sigma B`` that every shift-invert iteration solves with."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import SolverError

FACTORIZATIONS = ("auto", "cholespy", "superlu")


class Indefinite(Exception):
    """``A - sigma B`` is not positive definite: the shift lies inside the spectrum."""


def import_cholespy():
    """cholespy, or None when it is not installed (it is optional: SuperLU replaces it)."""
    try:
        import cholespy
    except ImportError:
        return None
    return cholespy


def factorize(matrix: sp.csr_matrix, factorization: str, shift: float):
    """A function solving ``matrix X = R`` for an (n,) or (n, m) `R`, and the method's name.

    cholespy's sparse Cholesky (Nicolet et al. 2021, on CHOLMOD's supernodal algorithm, Chen et
    al. 2008) solves a block of right-hand sides in one call; SuperLU (`scipy.sparse.linalg.splu`,
    Li 2005) is the fallback that every SciPy has.

    Raises
    ------
    Indefinite
        The factorization failed: Cholesky fails exactly when ``matrix`` is not positive
        definite, LU when it is singular.
    SolverError
        ``factorization="cholespy"`` without cholespy installed.
    """
    cholespy = import_cholespy() if factorization in ("auto", "cholespy") else None
    if factorization == "cholespy" and cholespy is None:
        raise SolverError(
            "eigensolve: factorization='cholespy' but cholespy is not installed "
            "(pip install cholespy), or use factorization='superlu'"
        )
    try:
        if cholespy is not None:
            coo = matrix.tocoo()
            factor = cholespy.CholeskySolverD(
                matrix.shape[0],
                coo.row.astype(np.int32),
                coo.col.astype(np.int32),
                coo.data.astype(np.float64),
                cholespy.MatrixType.COO,
            )

            def solve(rhs):
                rhs = np.ascontiguousarray(rhs, dtype=np.float64)
                out = np.empty_like(rhs)
                factor.solve(rhs, out)
                return out

            return solve, "cholespy"
        lu = spla.splu(matrix.tocsc())
    except (RuntimeError, ValueError) as exc:
        raise Indefinite(
            f"cannot factorize A - sigma B with sigma={shift:g} ({exc}): the shift must lie "
            "below the lowest eigenvalue"
        ) from None
    return lu.solve, "superlu"
