"""`eigensolve`: the arguments checked once, the pencil scaled, one of three paths chosen."""

from __future__ import annotations

import numbers

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import reverse_cuthill_mckee

from ..errors import SolverError
from ..operators.base import Operator
from .arpack import START_SEED, arpack_eigenpairs
from .block import ClusterTooLarge, NotAccepted, block_lanczos
from .dense import BLOCK_SIZE, dense_eigenpairs, dense_is_faster
from .factorization import FACTORIZATIONS, Indefinite, factorize
from .ritz import normalize_signs
from .spectrum import Spectrum

SOLVERS = ("auto", "block", "arpack", "cholespy", "superlu", "dense")

#: Largest normwise backward error of an accepted eigenpair of the block method when ``tol=0``.
#: A backward error ``eta`` bounds the relative eigenvalue error by about ``eta * kappa`` to
#: first order and by its square over the relative gap for a converged cluster (Parlett 1998,
#: Theorems 11.5.1 and 11.7.1); 1e-12 keeps the eigenvalues at 1e-10 relative on meshes of
#: 10^6 DOFs.
BACKWARD_ERROR = 1e-12

#: Fewest free DOFs for which ``solver="auto"`` takes the block method; below, ARPACK with the
#: same factorization. On the 200 SHREC'07 dev meshes (benchmarks/README.md, k = 50 and 100) the
#: block method is clearly faster from 5,000 vertices on, and not below: there a convergence
#: check of the block method (a dense eigensolve of its projected matrix, whose cost does not
#: fall with n) weighs as much as a block step, and ARPACK is as fast or faster.
BLOCK_MIN_DOFS = 5000


def eigensolve(
    operator: Operator,
    k: int = 50,
    *,
    sigma: float | None = None,
    tol: float = 0.0,
    solver: str = "auto",
    factorization: str = "auto",
    block_size: int | None = None,
    maxiter: int | None = None,
) -> Spectrum:
    """The `k` lowest eigenpairs of ``A f = lambda B f``.

    Every iterative path works on the shift-inverted pencil: with a sparse factorization of
    ``A - sigma B`` for a shift ``sigma`` below the spectrum (``A`` is singular on closed meshes
    and under Neumann conditions), the eigenvalues nearest ``sigma`` are the largest of
    ``(A - sigma B)^-1 B`` (Ericsson and Ruhe 1980; Reuter et al. 2009, Section 2.1). The pencil
    is first scaled by powers of two, exactly, so that ``|A|_1`` and ``|B|_1`` are near 1: the
    eigenvalues of a mesh scaled by ``s`` are those of the unscaled mesh times ``s^-2``
    (for any ``s`` whose operator is finite), and no threshold inside depends on the units.

    Parameters
    ----------
    operator : Operator
    k : int
        How many eigenpairs, counting the constant (lambda = 0) on closed and Neumann problems;
        1 <= k <= the number of free DOFs.
    sigma : float, optional
        The shift of shift-invert, below the lowest wanted eigenvalue and no farther from zero
        than ``|A|_1 / |B|_1`` (the scale of the pencil's spectrum: a shift farther away makes
        shift-invert no faster than no shift, and one far enough gives no information at all).
        Default: ``-tr(A) / (tr(B) n)``, a small negative number on the scale of the lowest
        eigenvalues; for an operator not known to be semi-definite, a shift below an estimate
        of its lowest eigenvalue.
    tol : float
        Accuracy, ``0 <= tol < 1``: the largest normwise backward error the block method
        accepts, and ARPACK's relative accuracy; 0 means `BACKWARD_ERROR` for the block method
        and machine precision for ARPACK. Loose tolerances may drop copies of repeated
        eigenvalues, so the default is the strict one.
    solver : {"auto", "block", "arpack", "cholespy", "superlu", "dense"}
        "block": block shift-invert Lanczos; "arpack": ARPACK's shift-invert Lanczos;
        "cholespy" and "superlu": ARPACK with that factorization; "dense": LAPACK on the full
        matrices; "auto": dense where that is faster (at most `DENSE_LIMIT` free DOFs and
        fewer than ``10 (k + 8)``), else the block method from `BLOCK_MIN_DOFS` free DOFs on
        and ARPACK below, the block method falling back to ARPACK when it cannot vouch for its
        result; ARPACK for operators not known to be semi-definite (``levy``), whose spectra
        the block method converges on slowly.
    factorization : {"auto", "cholespy", "superlu"}
        The factorization of ``A - sigma B`` ("auto": cholespy when installed, else SuperLU).
    block_size : int, optional
        Block size of the block method, 1 <= block_size <= n. Default ``max(8, c + 4)`` for a
        mesh of ``c`` connected components (lambda = 0 has multiplicity ``c``); it is doubled
        and the solve repeated when a cluster of the computed eigenvalues is as large as the
        block.
    maxiter : int, optional
        Most block steps of the block method (default: until the basis holds about
        ``8 (k + block_size)`` vectors, and at least 32 steps), or most ARPACK restarts
        (default ``max(1000, 10 n)``); at least 1.

    Returns
    -------
    Spectrum

    Raises
    ------
    SolverError
        A bad argument (the message names it), an operator whose matrices are not finite, a
        shift that makes ``A - sigma B`` indefinite, or no convergence.
    """
    if not isinstance(operator, Operator):
        raise SolverError(
            f"eigensolve: operator must be a nodalgraph Operator (ng.laplacian), got "
            f"{type(operator).__name__}"
        )
    free = operator.free_dofs
    n = int(free.size)
    if n == 0:
        raise SolverError("eigensolve: the operator has no free DOFs (every DOF is Dirichlet)")
    k = _integer(
        "k",
        k,
        1,
        n,
        f"the problem has only {n} free DOFs: ask for fewer eigenpairs or refine the mesh",
    )
    if block_size is not None:
        block_size = _integer("block_size", block_size, 1, n, f"the problem has only {n} free DOFs")
    if maxiter is not None:
        # ARPACK counts in 32-bit Fortran integers.
        maxiter = _integer("maxiter", maxiter, 1, 2**31 - 1, "")
    solver = _choice("solver", solver, SOLVERS)
    factorization = _choice("factorization", factorization, FACTORIZATIONS)
    if solver in ("cholespy", "superlu"):
        solver, factorization = "arpack", solver
    tol = _real("tol", tol)
    if not 0.0 <= tol < 1.0:
        raise SolverError(
            f"eigensolve: tol must be a number with 0 <= tol < 1 (a backward error), got {tol!r}"
        )
    if sigma is not None:
        sigma = _real("sigma", sigma)

    a, b = operator.stiffness, operator.mass
    if n < operator.n_dofs:
        a, b = a[free][:, free], b[free][:, free]
    a, b = sp.csr_matrix(a, dtype=np.float64), sp.csr_matrix(b, dtype=np.float64)
    for name, matrix in (("stiffness", a), ("mass", b)):
        if not np.isfinite(matrix.data).all():
            raise SolverError(
                f"eigensolve: the operator's {name} has non-finite entries (a mesh whose "
                "coordinates are too large or too small for floating point?); rescale the mesh"
            )
    norm_a, norm_b = spla.norm(a, 1), spla.norm(b, 1)
    if not norm_b > 0:
        raise SolverError("eigensolve: the operator's mass is zero (a mesh of zero area?)")
    if sigma is not None and abs(sigma) > norm_a / norm_b:
        raise SolverError(
            f"eigensolve: sigma={sigma!r} is farther from zero than the scale of the spectrum, "
            f"|A|_1 / |B|_1 = {norm_a / norm_b:.3g}; pass a shift just below the lowest wanted "
            "eigenvalue, or none"
        )
    # Exact scalings by powers of two: the eigenvalues of (alpha A, beta B) are alpha / beta
    # times those of (A, B), and its B-unit vectors are 1 / sqrt(beta) times those of (A, B).
    alpha = _power_of_two_near_inverse(norm_a, even=False)
    beta = _power_of_two_near_inverse(norm_b, even=True)
    a, b = a * alpha, b * beta
    to_user = beta / alpha  # eigenvalues and shifts of the scaled pencil -> the operator's
    if sigma is not None:
        sigma = sigma / to_user

    info: dict = {}
    if solver == "dense" or (solver == "auto" and dense_is_faster(n, k)):
        values, vectors, residuals = dense_eigenpairs(a, b, k)
        method, shift = "dense (LAPACK)", 0.0
    else:
        use_block = solver == "block" or (
            solver == "auto" and operator.semidefinite and n >= BLOCK_MIN_DOFS
        )
        if block_size is None:
            block_size = max(BLOCK_SIZE, operator.mesh.n_components + 4)
        values, vectors, residuals, info, method, shift = _shift_invert(
            a,
            b,
            k,
            sigma,
            tol,
            use_block,
            solver == "block",
            factorization,
            block_size,
            maxiter,
            operator.semidefinite,
        )
    full = np.zeros((operator.n_dofs, k))
    full[free] = vectors * np.sqrt(beta)
    if operator.eigenvector_scaling is not None:
        full *= operator.eigenvector_scaling[:, None]
    normalize_signs(full)
    return Spectrum(operator, values * to_user, full, residuals, method, shift * to_user, info)


def _shift_invert(
    a, b, k, sigma, tol, use_block, block_only, factorization, block_size, maxiter, semidefinite
):
    """The iterative paths on the DOFs in reverse Cuthill-McKee order, at the first shift that
    lies below the spectrum; the vectors come back in the operator's order."""
    order = _locality_order(a, b)
    a, b = a[order][:, order].tocsr(), b[order][:, order].tocsr()
    if sigma is not None:
        shifts = [sigma]
    else:
        default = -float(a.diagonal().sum() / b.diagonal().sum()) / a.shape[0]
        shifts = _shifts_below_spectrum(a, b, default, semidefinite)
    failure, attempts = "no shift to try", 0
    for shift in shifts:
        attempts += 1
        try:
            shifted = (a - shift * b).tocsr()
            solve, name = factorize(shifted, factorization, shift)
            if use_block:
                try:
                    values, vectors, residuals, info = _block_with_enlargement(
                        a, b, shifted, solve, k, shift, tol or BACKWARD_ERROR, block_size, maxiter
                    )
                    method = f"block shift-invert Lanczos ({name})"
                    break
                except NotAccepted as exc:
                    if block_only:
                        raise SolverError(f"eigensolve: {exc}") from None
                    fallback = str(exc)
            values, vectors, residuals, info = arpack_eigenpairs(
                a, b, solve, k, shift, tol, maxiter
            )
            if use_block:
                info["fallback"] = fallback
            method = f"shift-invert Lanczos (ARPACK + {name})"
            break
        except Indefinite as exc:
            if sigma is not None:
                raise SolverError(f"eigensolve: {exc}; pass a more negative sigma") from None
            failure = str(exc)
    else:
        raise SolverError(
            f"eigensolve: no shift below the spectrum found ({failure}); pass sigma below "
            "the lowest eigenvalue"
        )
    if attempts > 1:
        info["shift_attempts"] = attempts
    return values, vectors[np.argsort(order)], residuals, info, method, shift


def _block_with_enlargement(a, b, shifted, solve, k, shift, target, block_size, maxiter):
    """The block method, repeated with a block twice the cluster when a cluster of computed
    eigenvalues is as large as the block (copies of a multiple eigenvalue may be missing)."""
    n_solves, first_block = 0, None
    while True:
        try:
            values, vectors, errors, info = block_lanczos(
                a, b, shifted, solve, k, shift, target, block_size, maxiter
            )
        except ClusterTooLarge as exc:
            if 2 * exc.size > a.shape[0] // 4:
                raise
            n_solves += exc.n_solves
            first_block = first_block or block_size
            block_size = 2 * exc.size
            continue
        info["n_solves"] += n_solves
        if first_block is not None:
            info["first_block_size"] = first_block
        return values, vectors, errors, info


def _locality_order(a, b) -> np.ndarray:
    """A reordering of the DOFs that keeps the neighbours of each DOF near it in memory.

    Reverse Cuthill-McKee (Cuthill and McKee 1969; George 1971) on the pattern of ``A + B``.
    Mesh files and subdivision number vertices in no local order (new vertices of a subdivided
    icosphere come after all the old ones): the sparse products of every Lanczos step would
    gather rows from across the whole array (2.7 times slower at 163,842 vertices, see
    benchmarks/README.md). The eigenvalues of the reordered pencil are the same, and the
    factorization chooses its own fill-reducing order either way.
    """
    pattern = (abs(a) + abs(b)).tocsr()
    return np.asarray(reverse_cuthill_mckee(pattern, symmetric_mode=True), dtype=np.intp)


def _shifts_below_spectrum(a, b, default: float, semidefinite: bool):
    """Shifts to try, in order, when none is given: the default, then ones below the spectrum.

    The default ``-tr(A) / (tr(B) n)`` lies below the spectrum of every positive semi-definite
    stiffness, and comes first for those. For an indefinite one (Levy's symmetrized ``D^-1 A``,
    registered as not semi-definite, or a default that fails) the next shift is 5 % (of the
    default's scale at least) below the lowest eigenvalue as a Lanczos run estimates it
    (ARPACK, ``which="SA"``); then, for a diagonal ``B``, Gershgorin's bound on
    ``B^-1/2 A B^-1/2`` (Golub and Van Loan 2013, Theorem 7.2.1), rigorous but far. Whether a
    shift really lies below the spectrum is checked where it is used (the Cholesky
    factorization fails, or a computed eigenvalue falls below the shift); for an operator not
    known to be semi-definite the default is not tried, since an LU factorization of an
    indefinite ``A - sigma B`` succeeds and the block method would miss what lies below.
    """
    if semidefinite:
        yield default
    scale = abs(default)
    try:
        start = np.random.default_rng(START_SEED).standard_normal(a.shape[0])
        lowest = float(spla.eigsh(a, k=1, M=b, which="SA", tol=1e-8, v0=start)[0][0])
        yield lowest - 0.05 * max(abs(lowest), scale)
    except (spla.ArpackNoConvergence, spla.ArpackError):
        pass
    diagonal = b.diagonal()
    if b.nnz == np.count_nonzero(diagonal):
        d = sp.diags(1.0 / np.sqrt(diagonal))
        scaled = (d @ a @ d).tocsr()
        radius = np.asarray(abs(scaled).sum(axis=1)).ravel() - np.abs(scaled.diagonal())
        yield float((scaled.diagonal() - radius).min()) * 1.01 - scale


def _power_of_two_near_inverse(norm: float, even: bool) -> float:
    """``2^-j`` with ``2^j`` near `norm` (j even when `even`, so that its square root is exact);
    1 for a zero norm. Multiplying by a power of two is exact in floating point."""
    if not norm > 0:
        return 1.0
    exponent = int(np.round(np.log2(norm) / (2 if even else 1))) * (2 if even else 1)
    return float(np.ldexp(1.0, -exponent))


def _integer(name: str, value, low: int, high: int | None, hint: str) -> int:
    """`value` as a Python int within ``[low, high]``, or a `SolverError` naming `name`.

    NumPy integer scalars are accepted and converted (a small type such as ``uint8`` would
    overflow inside ARPACK's workspace arithmetic); bools, floats and strings are refused.
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
        raise SolverError(
            f"eigensolve: {name} must be an integer, got {value!r} ({type(value).__name__})"
        )
    value = int(value)
    if value < low or (high is not None and value > high):
        bounds = f"{low} <= {name} <= {high}" if high is not None else f"{name} >= {low}"
        advice = f"; {hint}" if hint and high is not None and value > high else ""
        raise SolverError(f"eigensolve: {name} must satisfy {bounds}, got {value}{advice}")
    return value


def _real(name: str, value) -> float:
    """`value` as a finite Python float, or a `SolverError` naming `name`."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise SolverError(
            f"eigensolve: {name} must be a real number, got {value!r} ({type(value).__name__})"
        )
    value = float(value)
    if not np.isfinite(value):
        raise SolverError(f"eigensolve: {name} must be finite, got {value!r}")
    return value


def _choice(name: str, value, choices: tuple[str, ...]) -> str:
    """`value` if it is one of the strings `choices`, else a `SolverError` naming `name`."""
    if not isinstance(value, str) or value not in choices:
        raise SolverError(f"eigensolve: {name} must be one of {choices}, got {value!r}")
    return str(value)
