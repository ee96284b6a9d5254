"""The eigensolver: the lowest eigenpairs of an `Operator`, as a `Spectrum`.

Three paths, each in its own module:

- `dense`: LAPACK on the full matrices, for small problems;
- `block`: block shift-invert Lanczos with full reorthogonalization, which solves a block of
  right-hand sides per call to the factorization;
- `arpack`: ARPACK's implicitly restarted shift-invert Lanczos.

`factorization` holds the sparse Cholesky (cholespy) or LU (SuperLU) of ``A - sigma B`` that the
iterative paths solve with, `ritz` what every path does with approximate eigenvectors
(Rayleigh-Ritz, backward errors, signs), and `solve` the function `eigensolve`, which checks
the arguments, scales the pencil and picks a path. Timings are in benchmarks/README.md.
"""

from .dense import DENSE_LIMIT
from .factorization import FACTORIZATIONS
from .solve import BACKWARD_ERROR, BLOCK_MIN_DOFS, SOLVERS, eigensolve
from .spectrum import Spectrum

__all__ = [
    "BACKWARD_ERROR",
    "BLOCK_MIN_DOFS",
    "DENSE_LIMIT",
    "FACTORIZATIONS",
    "SOLVERS",
    "Spectrum",
    "eigensolve",
]
