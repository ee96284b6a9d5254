"""The eigensolver: the lowest eigenpairs of an `Operator`, as a `Spectrum`.

Every iterative path works on the shift-inverted pencil: with a sparse factorisation of
``A - sigma B`` for a small negative shift ``sigma`` (``A`` is singular on closed meshes and under
Neumann conditions), the eigenvalues ``lambda`` of ``A f = lambda B f`` closest to ``sigma`` are the
largest eigenvalues ``theta = 1 / (lambda - sigma)`` of ``T = (A - sigma B)^{-1} B``, which is
self-adjoint in the B inner product (Ericsson and Ruhe 1980; Reuter et al. 2009, Section 2.1).

Two Krylov methods solve it:

- block shift-invert Lanczos (the default): a block Krylov space of ``T`` with full B-orthogonal
  reorthogonalisation, so that each step solves a block of right-hand sides with one call to the
  factorisation and every orthogonalisation is a matrix-matrix product (Golub and Underwood 1977;
  Grimes, Lewis and Simon 1994). Residuals of the Ritz pairs are known from the block recurrence
  without forming the vectors; a block of start vectors finds up to ``block_size`` copies of a
  repeated eigenvalue in exact arithmetic, where single-vector Lanczos finds one;
- ARPACK's implicitly restarted Lanczos (`scipy.sparse.linalg.eigsh`, Lehoucq, Sorensen and Yang
  1998), the verified fallback.

The factorisation is a sparse Cholesky (cholespy) when it is installed, SuperLU otherwise. Both
Krylov methods run on the DOFs in reverse Cuthill-McKee order, for the locality of the sparse
products, and return the eigenvectors in the operator's order. The block method's Ritz vectors
are returned with their Rayleigh quotients when they are B-orthonormal to `RITZ_ORTHONORMALITY`,
else (and for ARPACK) a Rayleigh-Ritz step on ``(A, B)`` makes them B-orthonormal to rounding
error. The block method returns a result only when every normwise backward error is at most
``10 tol`` and no cluster of eigenvalues (neighbours closer than their certified error bounds)
is as large as the block; otherwise it repeats with a block twice the cluster, and
``solver="auto"`` falls back to ARPACK when it cannot vouch for a result (and starts with ARPACK
for operators not known to be semi-definite, Levy's, whose spectra the block method converges
on slowly). Where k cuts a multiple eigenvalue, the best converged of its copies are returned
(`_best_copies_first`).

Why a block method: at 163,842 vertices and k = 50, ARPACK spends about two thirds of its time
in its own bookkeeping (one vector at a time against a basis of 2k + 1, a memory-bound
matrix-vector product each), and one solve per step. The block method streams the basis once or
twice per block of 8, and solves 8 right-hand sides per call, about 2.5 times cheaper per
right-hand side with cholespy; it needs more solves (about 290 against ARPACK's 215) but less time.
The loss of orthogonality it keeps in check grows by a factor of about 100 a step (the spread of
``T``'s spectrum over the coupling of the blocks, amplified by the solves' rounding), so a full
reorthogonalisation is due every other step; the block after one is measured a step late, in
the same read of the basis as the next (see `_lanczos_step`).
"""

from __future__ import annotations

import mmap
import threading
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import reverse_cuthill_mckee

from .errors import SolverError
from .operators.base import Operator

#: Problems with at most this many free DOFs may be solved densely (LAPACK), exact for every k;
#: see `_dense_is_faster` for when they are.
DENSE_LIMIT = 1200

#: Smallest default block size of the block method (a mesh of c components gets ``c + 4`` when
#: that is larger: lambda = 0 then has multiplicity c).
BLOCK_SIZE = 8

#: Seed of the start vectors: the same problem gives the same eigenvectors in every process.
START_SEED = 20090301

#: Fewest block steps the block method takes by default before it gives up for ARPACK. The
#: steps to convergence follow the gaps around the k-th eigenvalue, not k: for k = 3 on the
#: 3,596-vertex "3holes" model the block method needed 12 steps, where ``8 (k + p) / p`` allows
#: 11, and the fallback to ARPACK cost a third more time. The basis's memory is only touched
#: as it grows, so the allowance costs nothing where fewer steps converge.
MIN_BLOCK_STEPS = 32

#: Largest normwise backward error of an accepted eigenpair when ``tol=0``. A backward error
#: ``eta`` bounds the relative eigenvalue error by about ``eta * kappa`` to first order and by its
#: square over the relative gap for a converged cluster (Parlett 1998, Theorems 11.5.1 and 11.7.1);
#: 1e-12 keeps the eigenvalues at 1e-10 relative on meshes of 10^6 DOFs.
BACKWARD_ERROR = 1e-12

#: Loss of B-orthogonality the block Lanczos basis may keep: a reorthogonalisation coefficient
#: below this (relative to the vector) is not applied. Far below the semi-orthogonality level
#: sqrt(eps) ~ 1.5e-8 of Simon 1984, and at the level of the solves' own rounding errors.
ORTHOGONALITY = 1e-12

SOLVERS = ("auto", "block", "arpack", "cholespy", "superlu", "dense")
FACTORISATIONS = ("auto", "cholespy", "superlu")


@dataclass(frozen=True, eq=False)
class Spectrum:
    """The lowest eigenpairs of an operator.

    Attributes
    ----------
    operator : Operator
        What was solved.
    eigenvalues : ndarray, shape (k,)
        Ascending.
    eigenvectors : ndarray, shape (n_dofs, k)
        Function values at every DOF (zero at Dirichlet DOFs), orthonormal in
        ``operator.function_mass``; each column's sign makes its entry of largest magnitude
        positive (the lowest such index on ties).
    residuals : ndarray, shape (k,)
        Normwise backward errors ``|A y - lambda B y| / ((|A|_1 + |lambda| |B|_1) |y|)``
        (Higham and Higham 1998, Theorem 3.1).
    method : str
        Which solver and factorisation produced it.
    sigma : float
        The shift used (0 for the dense path).
    info : dict
        Counts of the run: for the block method ``n_solves`` (right-hand sides solved with the
        factorisation), ``basis_size``, ``block_size``, ``reorthogonalised_steps`` (block steps
        whose full reorthogonalisation was applied) and ``first_block_size`` when a cluster made
        it enlarge the block, ``deferred_measures`` (blocks whose loss of orthogonality was
        measured a step late), ``largest_deferred_loss`` and ``total_deferred_loss`` (their
        largest and summed losses), ``first_attempt`` when a run with deferred measures missed
        the accuracy and was repeated without them; for ARPACK
        ``basis_size`` and, after a failed block attempt, ``fallback`` (why).
    """

    operator: Operator
    eigenvalues: np.ndarray
    eigenvectors: np.ndarray
    residuals: np.ndarray
    method: str
    sigma: float = 0.0
    info: dict = field(default_factory=dict)

    @property
    def k(self) -> int:
        return int(self.eigenvalues.size)

    def __repr__(self) -> str:
        return (
            f"Spectrum(k={self.k}, kind={self.operator.kind!r}, method={self.method!r}, "
            f"max_residual={self.residuals.max():.1e})"
        )


class _NotAccepted(Exception):
    """The block method stopped without a result it can vouch for; the message says why."""


class _Indefinite(_NotAccepted):
    """``A - sigma B`` is not positive definite: the shift lies inside the spectrum."""


def eigensolve(
    operator: Operator,
    k: int = 50,
    *,
    sigma: float | None = None,
    tol: float = 0.0,
    solver: str = "auto",
    factorisation: str = "auto",
    block_size: int | None = None,
    maxiter: int | None = None,
) -> Spectrum:
    """The `k` lowest eigenpairs of ``A f = lambda B f``.

    Parameters
    ----------
    operator : Operator
    k : int
        How many eigenpairs, counting the constant (lambda = 0) on closed and Neumann problems.
    sigma : float, optional
        The shift of shift-invert. Default: ``-tr(A) / (tr(B) n)``, a small negative number on
        the scale of the lowest eigenvalues, so that ``A - sigma B`` is positive definite.
    tol : float
        Accuracy: the largest normwise backward error the block method accepts, and ARPACK's
        relative accuracy; 0 means `BACKWARD_ERROR` for the block method and machine precision
        for ARPACK. Loose tolerances drop copies of repeated eigenvalues, so the default is the
        strict one.
    solver : {"auto", "block", "arpack", "cholespy", "superlu", "dense"}
        "block": block shift-invert Lanczos; "arpack": ARPACK's shift-invert Lanczos;
        "cholespy" and "superlu": ARPACK with that factorisation; "dense": LAPACK on the full
        matrices; "auto": dense for at most `DENSE_LIMIT` free DOFs and fewer than
        ``10 (k + 8)``, else the block method, falling back to ARPACK when the block method
        cannot vouch for its result; ARPACK for operators not known to be semi-definite
        (``levy``), whose spectra the block method converges on slowly.
    factorisation : {"auto", "cholespy", "superlu"}
        The factorisation of ``A - sigma B`` ("auto": cholespy when installed, else SuperLU).
    block_size : int, optional
        Block size of the block method. Default ``max(8, c + 4)`` for a mesh of ``c``
        connected components (lambda = 0 has multiplicity ``c``); it is doubled and the solve
        repeated when a cluster of the computed eigenvalues is as large as the block.
    maxiter : int, optional
        Most block steps of the block method (default: until the basis holds about
        ``8 (k + block_size)`` vectors, and at least `MIN_BLOCK_STEPS` steps), or most ARPACK
        restarts (default ``max(1000, 10 n)``).

    Returns
    -------
    Spectrum

    Raises
    ------
    SolverError
        A bad argument, `k` out of range, a shift that makes ``A - sigma B`` indefinite, or no
        convergence.
    """
    if not isinstance(operator, Operator):
        raise SolverError(
            f"eigensolve: operator must be a nodalgraph Operator (ng.laplacian), got "
            f"{type(operator).__name__}"
        )
    free = operator.free_dofs
    n = free.size
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 1:
        raise SolverError(f"eigensolve: k must be a positive integer, got {k!r}")
    if k > n:
        raise SolverError(
            f"eigensolve: k={k} eigenpairs asked, but the problem has only {n} free DOFs; "
            f"ask for k <= {n} or refine the mesh"
        )
    if solver not in SOLVERS:
        raise SolverError(f"eigensolve: solver must be one of {SOLVERS}, got {solver!r}")
    if factorisation not in FACTORISATIONS:
        raise SolverError(
            f"eigensolve: factorisation must be one of {FACTORISATIONS}, got {factorisation!r}"
        )
    if solver in ("cholespy", "superlu"):
        solver, factorisation = "arpack", solver
    if not (np.isfinite(tol) and tol >= 0):
        raise SolverError(f"eigensolve: tol must be a finite number >= 0, got {tol!r}")
    for name, value in (("block_size", block_size), ("maxiter", maxiter)):
        if value is not None and (
            isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1
        ):
            raise SolverError(f"eigensolve: {name} must be a positive integer, got {value!r}")
    if sigma is not None and not np.isfinite(sigma):
        raise SolverError(f"eigensolve: sigma must be a finite number, got {sigma!r}")

    if n == operator.n_dofs:
        a, b = operator.stiffness.tocsr(), operator.mass.tocsr()
    else:
        a = operator.stiffness[free][:, free].tocsr()
        b = operator.mass[free][:, free].tocsr()
    info: dict = {}
    if solver == "dense" or (solver == "auto" and _dense_is_faster(n, k)):
        values, vectors = scipy.linalg.eigh(a.toarray(), b.toarray(), subset_by_index=(0, k - 1))
        method, shift = "dense (LAPACK)", 0.0
        residuals = _backward_errors(a, b, values, vectors)
    else:
        order = _locality_order(a, b)
        a, b = a[order][:, order].tocsr(), b[order][:, order].tocsr()
        default = -float(a.diagonal().sum() / b.diagonal().sum()) / n
        if sigma is not None:
            shifts = [float(sigma)]
        else:
            shifts = _shifts_below_spectrum(a, b, default, operator.semidefinite)
        tried = 0
        for shift in shifts:
            tried += 1
            try:
                values, vectors, residuals, info, method = _iterative(
                    operator,
                    a,
                    b,
                    k,
                    shift,
                    tol,
                    solver,
                    factorisation,
                    block_size,
                    maxiter,
                    np.argsort(order),
                )
                break
            except _Indefinite as exc:
                if sigma is not None:
                    raise SolverError(f"eigensolve: {exc}; pass a more negative sigma") from None
                failure = str(exc)
        else:
            raise SolverError(
                f"eigensolve: no shift below the spectrum found ({failure}); pass sigma below "
                "the lowest eigenvalue"
            )
        if tried > 1:
            info["shift_attempts"] = tried
    if n == operator.n_dofs and vectors.flags.c_contiguous and vectors.flags.writeable:
        full = vectors  # a fresh array of the solver's: no second copy of (n, k) floats
    else:
        full = np.zeros((operator.n_dofs, k))
        full[free] = vectors
    if operator.eigenvector_scaling is not None:
        full *= operator.eigenvector_scaling[:, None]
    _normalise_signs(full)
    values = np.array(values, dtype=np.float64)
    values.setflags(write=False)
    full.setflags(write=False)
    residuals.setflags(write=False)
    return Spectrum(operator, values, full, residuals, method, shift, info)


def _dense_is_faster(n: int, k: int) -> bool:
    """Whether ``solver="auto"`` solves a problem of n free DOFs densely.

    Up to `DENSE_LIMIT` DOFs, and only where the block method's basis, about ``5 (k + 8)``
    vectors for k eigenpairs in blocks of `BLOCK_SIZE` = 8, would not fit in the n/2 it may
    use: above that the block method is the faster (LAPACK's generalised eigensolver costs
    about ``4e-10 n^3`` s on the benchmark machine, 0.19 s at 771 vertices, where the block
    method took 0.08 s for k = 50 and LaPy 0.08 s).
    """
    return n <= DENSE_LIMIT and n < 10 * (k + BLOCK_SIZE)


def _locality_order(a, b) -> np.ndarray:
    """A reordering of the DOFs that keeps the neighbours of each DOF near it in memory.

    Reverse Cuthill-McKee (Cuthill and McKee 1969; George 1971, through
    `scipy.sparse.csgraph.reverse_cuthill_mckee`) on the pattern of ``A + B``. The iterative
    solvers run on the reordered pencil, which has the same eigenvalues, and the eigenvectors
    are reordered back. Mesh files and subdivision number vertices in no local order (new
    vertices of a subdivided icosphere come after all the old ones): the sparse products of
    every Lanczos step gather rows of the block from across the whole array, and at 163,842
    vertices ``B Z`` for a block of 8 took 2.7 times as long in the icosphere's order as in
    this one. The factorisation chooses its own fill-reducing order either way.
    """
    pattern = (abs(a) + abs(b)).tocsr()
    return np.asarray(reverse_cuthill_mckee(pattern, symmetric_mode=True), dtype=np.intp)


def _iterative(
    operator, a, b, k, shift, tol, solver, factorisation, block_size, maxiter, rows=None
):
    """Shift-invert at `shift`: the block method, or ARPACK (also as its fallback).

    The eigenvectors come back with their rows in the order `rows` (all rows when None).
    """
    shifted = (a - shift * b).tocsr()
    solve, name = _factorise(shifted, factorisation, shift)
    info: dict = {}
    # An operator not known to be semi-definite (Levy's symmetrised D^-1 A) has its lowest
    # eigenvalues far below zero and spread apart: the shift-inverted spectrum converges slowly
    # there, and the block method's basis, which it does not restart, outgrows its allowance
    # (45 to 195 block steps on "spot" and "kitten", k = 10 to 50, where 32 to 58 are allowed),
    # while ARPACK restarts with a basis of about 2k vectors: 0.08 against 0.17 s (spot, k = 10),
    # 2.3 against 5.3 s (kitten, k = 50). "auto" goes to ARPACK for them.
    if solver == "block" or (solver == "auto" and operator.semidefinite):
        if block_size is None:
            block_size = max(BLOCK_SIZE, operator.mesh.n_components + 4)
        try:
            values, vectors, residuals, info = _block_lanczos(
                a,
                b,
                shifted,
                solve,
                k,
                shift,
                tol or BACKWARD_ERROR,
                int(block_size),
                maxiter,
                rows=rows,
            )
            return values, vectors, residuals, info, f"block shift-invert Lanczos ({name})"
        except _Indefinite:
            raise
        except _NotAccepted as exc:
            if solver == "block":
                raise SolverError(f"eigensolve: {exc}") from None
            info = {"fallback": str(exc)}
    values, vectors, arpack_info = _arpack(a, b, solve, k, shift, tol, maxiter)
    values, vectors, residuals = _rayleigh_ritz(a, b, vectors)
    if rows is not None:
        vectors = vectors[rows]
    if values[0] < shift:
        # Shift-invert finds the eigenvalues nearest the shift: one below it means the shift is
        # inside the spectrum (A - sigma B indefinite, which an LU factorisation does not see).
        raise _Indefinite(f"an eigenvalue {values[0]:.4g} lies below the shift {shift:.4g}")
    info.update(arpack_info)
    return values, vectors, residuals, info, f"shift-invert Lanczos (ARPACK + {name})"


def _shifts_below_spectrum(a, b, default: float, semidefinite: bool):
    """Shifts to try, in order, when none is given: the default, then ones below the spectrum.

    The default ``-tr(A) / (tr(B) n)`` lies below the spectrum of every positive semi-definite
    stiffness, and comes first for those. For an indefinite one (Levy's symmetrised ``D^-1 A``,
    registered as not semi-definite, or a default that fails) the next shift is 5 % (of
    the default's scale at least) below the lowest eigenvalue as a Lanczos run estimates it
    (ARPACK, ``which="SA"``); then, for a diagonal ``B``, Gershgorin's bound on
    ``B^-1/2 A B^-1/2`` (Golub and Van Loan 2013, Theorem 7.2.1), rigorous but far, so slower to
    converge from. Whether a shift really lies below the spectrum is checked where it is used
    (the Cholesky factorisation fails, or a computed eigenvalue falls below the shift); for an
    operator not known to be semi-definite the default is not tried, since an LU factorisation
    of an indefinite ``A - sigma B`` succeeds and the block method would miss what lies below.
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
    if sp.issparse(b) and b.nnz == np.count_nonzero(diagonal):
        d = sp.diags(1.0 / np.sqrt(diagonal))
        scaled = (d @ a @ d).tocsr()
        radius = np.asarray(abs(scaled).sum(axis=1)).ravel() - np.abs(scaled.diagonal())
        yield float((scaled.diagonal() - radius).min()) * 1.01 - scale


def _import_cholespy():
    """cholespy, or None when it is not installed (it is optional: SuperLU replaces it)."""
    try:
        import cholespy
    except ImportError:
        return None
    return cholespy


def _factorise(matrix: sp.csr_matrix, factorisation: str, shift: float):
    """A function solving ``matrix X = R`` for an (n,) or (n, m) `R`, and the method's name."""
    cholespy = _import_cholespy() if factorisation in ("auto", "cholespy") else None
    if factorisation == "cholespy" and cholespy is None:
        raise SolverError(
            "eigensolve: factorisation='cholespy' but cholespy is not installed "
            "(pip install cholespy), or use factorisation='superlu'"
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

            def solve(rhs, out=None):
                rhs = np.ascontiguousarray(rhs, dtype=np.float64)
                if out is None or out.shape != rhs.shape:
                    out = np.empty_like(rhs)
                factor.solve(rhs, out)
                return out

            return solve, "cholespy"
        lu = spla.splu(matrix.tocsc())
    except (RuntimeError, ValueError) as exc:
        # Cholesky fails exactly when A - sigma B is not positive definite; LU when singular.
        raise _Indefinite(
            f"cannot factorise A - sigma B with sigma={shift:g} ({exc}): the shift must lie "
            "below the lowest eigenvalue"
        ) from None

    def solve_lu(rhs, out=None):
        return lu.solve(rhs)

    return solve_lu, "superlu"


def _block_lanczos(
    a, b, shifted, solve, k, shift, target, block_size, max_steps, defer=True, rows=None
):
    """Block shift-invert Lanczos with full reorthogonalisation and one block of guard vectors.

    The basis ``V`` (rows of `basis`) is B-orthonormal; ``T V_j = V H_j + Z R E_j^T`` with
    ``H_j = V^T B T V`` symmetric, so a Ritz pair ``(theta, V y)`` of ``H_j`` has
    ``T x - theta x = Z R y_last`` and, multiplying by ``(A - sigma B) / theta``, the residual
    ``A x - lambda B x = -(A - sigma B) Z R y_last / theta`` for ``lambda = sigma + 1/theta``
    (Ericsson and Ruhe 1980, eq. 3.4): the residual norms cost a p x p Gram matrix a step.

    Returns the eigenvalues, the B-orthonormal eigenvectors, their backward errors and the
    run's counts, or raises `_NotAccepted` with the reason.
    """
    n = a.shape[0]
    p = min(block_size, n // 4)
    want = min(k + p, n // 2)
    steps = max_steps if max_steps is not None else max(8 * (k + p) // p, MIN_BLOCK_STEPS)
    capacity = min(n // 2, (steps + 1) * p)
    if want < k + 1 or want + 2 * p > capacity:
        raise _NotAccepted(
            f"block method: k={k} with block_size={p} needs a basis of more than "
            f"{capacity} vectors (at most n/2 = {n // 2}); ask for fewer eigenpairs, raise "
            "maxiter, or use solver='arpack' or 'dense'"
        )
    norm_a = spla.norm(a, 1)
    norm_b = spla.norm(b, 1)
    basis, prefault, release = _unhinted_array(capacity, n)
    faulted = 0  # rows of the basis backed by memory
    projected = np.zeros((capacity, capacity))
    rng = np.random.default_rng(START_SEED)
    block, b_block, _, _ = _b_orthonormalise(rng.standard_normal((n, p)), basis[:0], b, rng)
    basis[:p] = block.T
    size = n_solves = n_reorthogonalised = n_unmeasured = 0
    # After a full reorthogonalisation the next block's loss is at the level of the solves'
    # rounding (below ORTHOGONALITY in every run seen, while the block after it exceeds it): its
    # measure is deferred to the next step, which reads the basis once for both blocks.
    measure, pending, late_loss, late_total = True, False, 0.0, 0.0
    deferring = defer
    next_check, last_check = want + p, None
    estimate = np.full(want, np.inf)
    recent_b = (b_block,)
    # The solves write into one buffer: a fresh 10 MB array a step costs its page faults.
    image = None
    while size + 2 * p <= capacity and estimate[:k].max() > target:
        size += p  # the last block is in the basis (each step writes the next one there)
        if size + p > faulted:
            prefault(faulted, min(capacity, size + 2 * p))
            faulted = min(capacity, size + 2 * p)
        image = solve(b_block, image)
        n_solves += p
        block, b_block, coefficients, coupling, reorthogonalised, loss = _lanczos_step(
            image, basis[:size], recent_b, b, rng, measure, pending, basis[size : size + p]
        )
        n_reorthogonalised += reorthogonalised
        n_unmeasured += not measure
        if pending:
            late_loss, late_total = max(late_loss, loss), late_total + loss
        # The accepted backward error, 10 ORTHOGONALITY, follows the basis's loss of
        # orthogonality, and the losses of the deferred blocks add up (at 10,242 vertices, k = 50,
        # fifteen of 1.4e-12 to 7.4e-12 left backward errors of 3.4e-11, and the whole solve was
        # repeated without deferring): the deferral ends for the rest of the run where one more
        # block with the last one's loss would take their sum past that budget.
        deferring = deferring and late_total + loss <= 10 * ORTHOGONALITY
        pending = not measure
        measure = not (reorthogonalised and deferring)
        recent_b = (recent_b[-1], b_block)
        projected[:size, size - p : size] = coefficients
        projected[size - p : size, :size] = coefficients.T
        if size < next_check:
            continue
        pairs = _projected_eigenpairs(projected[:size, :size], want)
        theta = pairs.values
        if theta[-1] <= 0:
            raise _Indefinite(
                f"block method: a Ritz value of T is {theta[-1]:.3g} <= 0, so A - sigma B is "
                f"not positive definite for sigma={shift:g}; pass a more negative sigma"
            )
        values = shift + 1.0 / theta
        image_shifted = shifted @ block
        gram = image_shifted.T @ image_shifted
        weights = coupling @ pairs.last_rows(p)
        residual = np.sqrt(np.maximum(np.sum(weights * (gram @ weights), axis=0), 0.0)) / theta
        # |x|_2 >= 1/sqrt(|B|_1) for a B-unit x, so this bounds the backward error from above.
        estimate = residual * np.sqrt(norm_b) / (norm_a + np.abs(values) * norm_b)
        skip = _steps_to_target(estimate[:k].max(), last_check, size, p, target, n)
        next_check = size + p * skip
        last_check = (size, estimate[:k].max())
    info = {
        "n_solves": n_solves,
        "basis_size": size,
        "block_size": p,
        "reorthogonalised_steps": n_reorthogonalised,
        "deferred_measures": n_unmeasured,
        "largest_deferred_loss": late_loss,
        "total_deferred_loss": late_total,
    }
    if estimate[:k].max() > target:
        raise _NotAccepted(
            f"block method did not converge in {size // p} block steps (basis of {size} "
            f"vectors, largest backward error {estimate[:k].max():.1e} > {target:.0e}); raise "
            "maxiter, loosen tol, or use solver='arpack'"
        )
    with _small_pages():
        coefficients = pairs.vectors()
        w = coefficients.shape[1]
        # The products A X and B X of the final step go into basis rows that are backed by
        # memory already (`_ritz_pairs`): fresh (n, w) arrays would cost their page faults.
        keep = 2 * w if 2 * w <= size else 0
        vectors = _ritz_vectors(basis, size, coefficients, prefault, release, keep=keep)
        workspace = (basis[:w].reshape(n, w), basis[w:keep].reshape(n, w)) if keep else None
        values, vectors, errors, columns = _ritz_pairs(a, b, vectors, (norm_a, norm_b), workspace)
        release(0, keep)
        # The largest array by far goes: its rows are released but where the vectors are (the
        # last block is a view of it, and the pre-faulting functions hold its mapping).
        del basis, prefault, release, block, workspace
    squared_norms = np.einsum("ij,ij->j", vectors, vectors)[columns]
    bounds = errors * (norm_a + np.abs(values) * norm_b) * squared_norms
    order = _best_copies_first(values, errors, bounds, k)
    values, errors, columns, bounds = values[order], errors[order], columns[order], bounds[order]
    if errors[:k].max() > 10 * target and n_unmeasured:
        # The deferred measures are the one liberty taken with the basis: without them.
        del vectors  # and the memory of the basis it may hold (`_ritz_vectors`)
        result = _block_lanczos(
            a, b, shifted, solve, k, shift, target, block_size, max_steps, False, rows
        )
        result[3]["n_solves"] += n_solves
        result[3]["first_attempt"] = f"backward errors up to {errors[:k].max():.1e}"
        return result
    if errors[:k].max() > 10 * target:
        raise _NotAccepted(
            f"block method: backward errors up to {errors[:k].max():.1e} after the final "
            f"Rayleigh-Ritz step, above {10 * target:.0e}; use solver='arpack'"
        )
    # The guard vectors past the first one that has not converged say nothing.
    settled = k + int(np.argmin(np.append(errors[k:] <= 10 * target, False)))
    cluster = _largest_cluster(values[:settled], bounds[:settled])
    if cluster >= p:
        if 2 * cluster > n // 4:
            raise _NotAccepted(
                f"block method: a cluster of {cluster} eigenvalues is as large as the block "
                f"({p}), so copies may be missing; use solver='arpack' or 'dense'"
            )
        del vectors
        result = _block_lanczos(
            a, b, shifted, solve, k, shift, target, 2 * cluster, max_steps, defer, rows
        )
        result[3]["n_solves"] += n_solves
        result[3]["first_block_size"] = p
        return result
    # One gather makes the k wanted columns, in order and with their rows in the order asked
    # for, a C-ordered array of their own.
    rows = np.arange(n) if rows is None else rows
    return values[:k], _gathered(vectors, rows, columns[:k]), errors[:k], info


def _gathered(vectors, rows, columns):
    """``vectors[rows][:, columns]``, a C-ordered array of its own, made a block of rows at a time.

    The result is the one fresh array of the final steps that outlives them: in 4 KiB pages
    (`_unhinted_array`), backed at once rather than page by page, and written by gathering
    blocks of `RITZ_CHUNK_BYTES` of rows, whose columns are then picked while in cache. At
    163,842 vertices, 58 vectors and k = 50 (2026-12-20): 29 to 34 ms for the gather into
    backed memory (62 to 86 ms with the columns permuted), against 114 ms for
    ``vectors[rows, :k]`` and 132 ms for ``vectors[rows[:, None], columns]`` into fresh
    memory under `_small_pages` (its first touch alone: 67 ms).
    """
    n, k = rows.size, columns.size
    out, prefault, _ = _unhinted_array(n, k)
    prefault(0, n)
    identity = np.array_equal(columns, np.arange(k))
    chunk = max(1, RITZ_CHUNK_BYTES // (8 * vectors.shape[1]))
    part = np.empty((min(chunk, n), vectors.shape[1]))
    for start in range(0, n, chunk):
        stop = min(n, start + chunk)
        # mode="clip": the indices are valid, and "raise" would buffer the output.
        block = np.take(vectors, rows[start:stop], axis=0, out=part[: stop - start], mode="clip")
        if identity:
            out[start:stop] = block[:, :k]
        else:
            np.take(block, columns, axis=1, out=out[start:stop], mode="clip")
    return out


@dataclass(frozen=True)
class _ProjectedEigenpairs:
    """The largest eigenpairs of the projected matrix ``H``, with the vectors kept implicit.

    ``H = Q S Q^T`` with ``S`` tridiagonal and ``Q`` a product of Householder reflectors (LAPACK's
    ``dsytrd``, lower form: ``Q = diag(1, Q')`` with ``Q'`` the Q of a QR factorisation stored in
    `reflectors` and `tau`); ``S z = theta z`` (`tridiagonal`, the columns for `values`). The
    eigenvectors of ``H`` are ``Q z``: a convergence check needs only their last p rows,
    ``(Q^T E)^T z`` for the last p columns ``E`` of the identity, and only the final check needs
    the vectors themselves. `reflectors` is None when ``tridiagonal`` holds the eigenvectors of
    ``H`` already (the fallback of `_projected_eigenpairs`).
    """

    values: np.ndarray
    tridiagonal: np.ndarray
    reflectors: np.ndarray | None
    tau: np.ndarray | None

    def last_rows(self, p: int) -> np.ndarray:
        """The last p (< m) rows of the eigenvectors, (p, count)."""
        z = self.tridiagonal
        if self.reflectors is None:
            return z[-p:]
        unit = np.zeros((z.shape[0] - 1, p), order="F")
        unit[-p:] = np.eye(p)
        return _apply_reflectors(self.reflectors, self.tau, unit, "T").T @ z[1:]

    def vectors(self) -> np.ndarray:
        """The eigenvectors ``Q z``, (m, count)."""
        z = self.tridiagonal
        if self.reflectors is None:
            return z
        vectors = np.empty(z.shape, order="F")
        vectors[0] = z[0]
        vectors[1:] = _apply_reflectors(self.reflectors, self.tau, z[1:], "N")
        return vectors


def _apply_reflectors(reflectors, tau, matrix, trans):
    """``Q' matrix`` (trans "N") or ``Q'^T matrix`` ("T"), LAPACK's ``dormqr``."""
    count = matrix.shape[1]
    result, _, info = scipy.linalg.lapack.dormqr(
        "L", trans, reflectors, tau, matrix, lwork=max(1, 64 * count)
    )
    if info != 0:
        raise SolverError(f"eigensolve: LAPACK dormqr failed (info={info})")
    return result


def _projected_eigenpairs(matrix, count):
    """The `count` largest eigenvalues of a symmetric matrix, descending, and their eigenvectors.

    The steps of LAPACK's ``dsyevd`` (what `numpy.linalg.eigh` calls), with the last one cut
    short: the reduction to tridiagonal form (``dsytrd``, blocked with its optimal workspace),
    every eigenpair of the tridiagonal matrix by divide and conquer (``dstevd``, Cuppen 1981;
    Gu and Eisenstat 1995), and the back transformation (``dormqr``) of only the wanted vectors,
    and only of the rows asked for (`_ProjectedEigenpairs`), where ``dsyevd`` transforms all of
    them. On the benchmark machine of 2026-12-17 (one BLAS thread), for the 58 largest of m:
    the values and last 8 rows in 4.3 ms (m = 264) and 10.5 ms (m = 400), the vectors in 4.8 and
    11.8 ms, against 5.1 and 14.7 ms for `numpy.linalg.eigh`. (MRRR, ``dstemr``, took 3.8 ms for
    the tridiagonal step alone at m = 264, bisection with inverse iteration longer.) Where a
    LAPACK call reports a failure, `numpy.linalg.eigh` answers.
    """
    m = matrix.shape[0]
    lapack = scipy.linalg.lapack
    if m >= 3:
        work = int(lapack.dsytrd_lwork(m, lower=1)[0])
        reflectors, diagonal, off, tau, info = lapack.dsytrd(matrix, lower=1, lwork=work)
        if info == 0:
            values, z, info = lapack.dstevd(diagonal, off, overwrite_d=1, overwrite_e=1)
        if info == 0:
            return _ProjectedEigenpairs(
                values[m - count :][::-1].copy(),
                np.asfortranarray(z[:, m - count :][:, ::-1]),
                np.asfortranarray(reflectors[1:, : m - 1]),
                tau[: m - 1],
            )
    values, vectors = np.linalg.eigh(matrix)
    return _ProjectedEigenpairs(
        values[::-1][:count].copy(), vectors[:, ::-1][:, :count], None, None
    )


#: ``madvise(2)``'s MADV_POPULATE_WRITE (Linux 5.14), which Python's `mmap` does not name.
_MADV_POPULATE_WRITE = 23


#: glibc's largest dynamic mmap threshold on 64-bit systems (``DEFAULT_MMAP_THRESHOLD_MAX``):
#: below it, a freed array's memory stays in the heap and serves the next one of its size.
SMALL_BASIS_BYTES = 32 * 2**20


def _unhinted_array(rows: int, columns: int):
    """An uninitialised float64 array in ordinary 4 KiB pages, and functions backing rows or not.

    Bases under `SMALL_BASIS_BYTES` are plain `np.empty` arrays (and pre-faulting does
    nothing): transparent huge pages are not at stake for them in the way they are for the
    large ones below, glibc serves repeated solves from memory it already holds, and the mapping
    and its page faults cost more than the solve's other set-up. On the benchmark machine of
    2026-12-17, writing a 2.8 MB basis (120 rows of 2,930) took 0.14 ms as `np.empty` against
    2.15 ms mapped and pre-faulted, 28.7 MB (256 rows of 14,000) 3.1 against 22.9 ms.

    NumPy advises the kernel to back large arrays with huge pages; with transparent huge pages
    in ``madvise`` mode and ``defrag=madvise`` (the usual Linux default) every first touch of
    such a page may compact memory synchronously. The basis is written once per block step and
    then streamed, so 4 KiB pages read as fast; writing the 370 MB basis of a 163,842-vertex
    mesh first took 0.14 s in them against 0.07 to 1.1 s in huge pages (their availability
    decides), on the benchmark machine.

    ``prefault(start, stop)`` asks the kernel to back rows ``start:stop`` at once
    (MADV_POPULATE_WRITE): one call in place of a page fault per 4 KiB page, 0.31 s against
    0.44 s for writing 296 rows of 163,842 floats into fresh memory on the benchmark machine.
    It does nothing where the advice is unknown (other systems, Linux before 5.14).
    ``release(start, stop)`` gives the memory of the pages wholly inside rows ``start:stop``
    back to the system (MADV_DONTNEED): they read as zeros afterwards, and the rest of the array
    keeps its values. Both do nothing for the small bases.
    """
    advice = getattr(mmap, "MADV_NOHUGEPAGE", None)
    small = rows * columns * 8 < SMALL_BASIS_BYTES
    if small or advice is None or not hasattr(mmap, "MAP_ANONYMOUS"):
        return np.empty((rows, columns)), _do_nothing, _do_nothing
    memory = mmap.mmap(-1, max(rows * columns, 1) * 8, flags=mmap.MAP_PRIVATE | mmap.MAP_ANONYMOUS)
    memory.madvise(advice)
    supported = True

    def prefault(start: int, stop: int) -> None:
        nonlocal supported
        first = start * columns * 8 // mmap.PAGESIZE * mmap.PAGESIZE
        if supported and stop > start:
            try:
                memory.madvise(_MADV_POPULATE_WRITE, first, stop * columns * 8 - first)
            except OSError:  # EINVAL: a kernel without the advice; the writes fault as usual
                supported = False

    def release(start: int, stop: int) -> None:
        page = mmap.PAGESIZE
        first = -(-start * columns * 8 // page) * page
        last = stop * columns * 8 // page * page
        if last > first and hasattr(mmap, "MADV_DONTNEED"):
            memory.madvise(mmap.MADV_DONTNEED, first, last - first)

    array = np.frombuffer(memory, dtype=np.float64, count=rows * columns)
    return array.reshape(rows, columns), prefault, release


def _do_nothing(start: int, stop: int) -> None:
    """The pre-faulting and releasing functions of a basis that is a plain `np.empty` array."""


#: Bytes of basis rows that `_ritz_vectors` multiplies at a time: a few times the L2 cache.
RITZ_CHUNK_BYTES = 2**22


def _ritz_vectors(basis, size, coefficients, prefault, release, keep=0):
    """The Ritz vectors ``basis[:size]^T coefficients``, (n, w) and C-ordered.

    Where the basis array has ``w`` unused rows past `size`, the vectors are written there,
    in chunks of `RITZ_CHUNK_BYTES` of basis columns (each chunk's small (w, c) product is
    transposed while it is in cache), and the memory of the basis rows is then released
    (`_unhinted_array`), but for the first `keep` rows, which the caller may use as workspace:
    no fresh memory for the vectors, whose first touch would cost its page faults, nor for a
    transposed copy, and the peak memory is that of the basis with the vectors. On the
    benchmark machine of 2026-12-20, 272 rows of 163,842 and 58 vectors: 0.21 to 0.24 s
    against 0.33 to 0.37 s for ``(coefficients^T @ basis)`` and its transposed copy into fresh
    memory (0.39 against 0.63 s inside whole solves; 264 rows of 3,485: 4.7 against 7.0 ms).
    Elsewhere the vectors are fresh arrays; ``(w, m) @ (m, n)`` reads the basis rows in order,
    0.37 against 0.56 s for ``(n, m) @ (m, w)`` at 163,842 vertices (288 rows, 58 columns;
    2026-12-16). The vectors may be a view of `basis`.
    """
    n, w = basis.shape[1], coefficients.shape[1]
    transposed = np.ascontiguousarray(coefficients.T)
    if basis.shape[0] - size < w:
        return np.ascontiguousarray((transposed @ basis[:size]).T)
    prefault(size, size + w)
    vectors = basis[size : size + w].reshape(n, w)
    chunk = max(1, RITZ_CHUNK_BYTES // (8 * size))
    part = np.empty((w, chunk))
    for start in range(0, n, chunk):
        stop = min(n, start + chunk)
        if stop - start < chunk:
            part = np.empty((w, stop - start))
        vectors[start:stop] = np.matmul(transposed, basis[:size, start:stop], out=part).T
    release(keep, size)
    release(size + w, basis.shape[0])
    return vectors


try:  # NumPy's switch for its huge-page advice (documented under "global state")
    from numpy._core.multiarray import _set_madvise_hugepage
except ImportError:  # NumPy 1.x
    try:
        from numpy.core.multiarray import _set_madvise_hugepage
    except ImportError:
        _set_madvise_hugepage = None

_page_advice_lock = threading.Lock()
_page_advice = {"users": 0, "saved": True}


@contextmanager
def _small_pages():
    """NumPy's huge-page advice off for the arrays made inside, in every thread.

    The final steps of the block method may make fresh (n, k) arrays (where the basis has no
    room for their products, see `_ritz_vectors` and `_ritz_pairs`, and in a Rayleigh-Ritz
    step), each written once and read a few times; with huge-page advice their first touch may
    compact memory (see `_unhinted_array`). On the benchmark machine, 163,842 vertices and
    k = 50, in a fresh process: 0.41 against 0.65 s for the final steps (the sparse product
    with ``B`` alone 0.07 against 0.20 s), and 7.52 against 7.83 s for the whole solve (medians
    of four fresh processes each, alternating). The switch is NumPy's own
    (``NUMPY_MADVISE_HUGEPAGE``'s), process-wide: the first of concurrent callers turns the
    advice off, the last one restores it.
    """
    if _set_madvise_hugepage is None:
        yield
        return
    with _page_advice_lock:
        if _page_advice["users"] == 0:
            _page_advice["saved"] = _set_madvise_hugepage(False)
        _page_advice["users"] += 1
    try:
        yield
    finally:
        with _page_advice_lock:
            _page_advice["users"] -= 1
            if _page_advice["users"] == 0:
                _set_madvise_hugepage(_page_advice["saved"])


def _steps_to_target(current, last_check, size, p, target, n):
    """Block steps to take before the next convergence check.

    Residuals of Krylov methods fall about geometrically once the wanted Ritz values have
    settled (Saad 2011, Section 6.6); a share of the steps that the rate seen since the last
    check predicts keeps the checks few without overshooting much when the rate changes (it
    speeds up once the Ritz values settle, Parlett 1998, Section 12.4): half of them where a
    check costs nothing against a step, rising with a check's cost ``c`` (in steps,
    `_check_cost`) as ``(1 + c) / 2``; at most three steps. On small meshes a check's dense
    eigensolve costs more than a step: then the predicted steps themselves (overshooting by one
    at worst while the rate holds), at most about twice a check's cost, and that cost when there
    is no rate yet. (With half the prediction up to c = 1, the 10,000-vertex "kitten", k = 50,
    checked after each of its last four steps at c = 0.7 to 0.9, 12 checks in all, where the
    share checks 10 times for the same 256 solves; in a sweep of 285 solves of real meshes and
    icospheres, 2026-12-20, every one took the same steps as with half.)
    """
    cost = _check_cost(size, p, n)
    cap = max(3, int(np.ceil(2 * cost)))
    if current <= target:
        return 1
    if last_check is not None:
        last_size, last_value = last_check
        rate = (current / last_value) ** (p / (size - last_size))
        if 0.0 < rate < 1.0:
            predicted = np.log(target / current) / np.log(rate)
            if cost < 1.0:
                # From half the prediction where checks cost nothing to all of it where a
                # check costs a step, so that the rule joins the one below.
                return int(np.clip((0.5 + 0.5 * cost) * predicted, 1, cap))
            # A check dearer than a step: go for the predicted step, and overshoot by one
            # step at worst where the rate holds, rather than check on the way.
            return int(np.clip(np.ceil(predicted), 1, cap))
    return int(np.clip(np.ceil(cost), 1, cap))


def _check_cost(m, p, n):
    """A convergence check's cost in block steps, from operation counts (deterministic).

    A check is a dense symmetric eigensolve of the m x m projected matrix, about ``m^3``; a step
    streams the basis and solves p right-hand sides, about ``0.72 n p (m + 64)``, the constants
    fitted to timings on the benchmark machine (3.9 steps for m = 200, n = 1,343; 0.03 for
    n = 163,842). Measured again with `_projected_eigenpairs` (2026-12-17, icospheres of 642 to
    10,242 vertices, k = 50): within 15 % for m >= 150; below that a check's fixed cost of
    about 0.3 ms makes it up to twice as dear as the model says (m = 72, n = 642: 1.4 steps
    against 0.74).
    """
    return m**3 / (0.72 * n * p * (m + 64))


def _lanczos_step(image, basis, recent_b, b, rng, measure=True, pending=False, out=None):
    """Orthonormalise the image ``T Z_j`` of the last block: one block Lanczos step.

    The three-term block recurrence against the last one or two blocks (whose B-products
    `recent_b` the previous steps kept) removes every component but rounding errors; a full
    reorthogonalisation pass against the whole basis follows (Parlett 1998, Section 13.8). Its
    update, a second read of the basis, is skipped when every coefficient is below
    `ORTHOGONALITY` relative to the block: the basis then stays orthogonal to that level, far
    inside the semi-orthogonality ``sqrt(eps)`` under which the projected matrix is exact to
    rounding and no spurious copies appear (Simon 1984, Theorem 4).

    With `measure` false the pass is not made (the caller defers the measure of this block to
    the next step); with `pending` true the last block of `basis` was such a block, and its
    loss of orthogonality against the rest, ``max |V^T B Z_j|``, is measured in the same read
    of the basis as the new block's coefficients (a product with 2p columns costs about as
    much as one with p: the read of the basis dominates).

    Returns ``Q`` (n, p; written transposed into `out` when given, and then a view of it),
    ``B Q``, the coefficients ``basis B image`` (m, p), ``R`` (p, p) with
    ``image = basis^T coefficients + Q R``, whether the full pass was applied, and the measured
    loss of the pending block (0 without one).
    """
    m, p = basis.shape[0], image.shape[1]
    local = basis[m - p * len(recent_b) :]
    coefficients = np.zeros((m, p))
    projection = np.vstack([b_recent.T @ image for b_recent in recent_b])
    # The product with the last one or two blocks is short: (n, 2p) @ (2p, p), subtracted in
    # place, is twice as fast as the transposed orientation with its strided subtraction.
    block = np.matmul(local.T, projection)
    np.subtract(image, block, out=block)
    coefficients[m - local.shape[0] :] = projection
    b_block = b @ block
    # The Gram matrix gives the norms, and serves the orthonormalisation when no
    # reorthogonalisation changes the block (one pass over the block where two made both).
    gram = block.T @ b_block
    norms = np.sqrt(np.maximum(np.diag(gram), 0.0))
    reorthogonalise, loss = False, 0.0
    if measure:
        # (m, n) @ (n, p) reads the basis rows in order: 1.6 times as fast as (p, n) @ (n, m)
        # for the measure, while (p, m) @ (m, n) is the fast orientation for the update.
        if pending:
            products = basis @ np.hstack([b_block, recent_b[-1]])
            correction = products[:, :p]
            loss = float(np.max(np.abs(products[: m - p, p:]), initial=0.0))
        else:
            correction = basis @ b_block
        reorthogonalise = bool(np.max(np.abs(correction) / norms) > ORTHOGONALITY)
    if reorthogonalise:
        block -= (correction.T @ basis).T
        coefficients += correction
        b_block = b @ block
        gram = None
    # |image|_B^2 = |projection|^2 + |block|_B^2 by Pythagoras in the B inner product.
    scale = np.sqrt(np.max(np.sum(projection**2, axis=0) + norms**2))
    q, b_q, coupling = _orthonormalise_within(block, b_block, basis, b, rng, scale, out, gram)
    return q, b_q, coefficients, coupling, reorthogonalise, loss


def _b_orthonormalise(block, basis, b, rng):
    """B-orthonormalise `block` against the rows of `basis` and within itself.

    Block classical Gram-Schmidt twice ("twice is enough", Giraud et al. 2005), then
    `_orthonormalise_within`. Returns ``Q`` (n, p), ``B Q``, the coefficients
    ``basis B block`` (m, p) and ``R`` (p, p) with ``block = basis^T coefficients + Q R``.
    """
    m, p = basis.shape[0], block.shape[1]
    coefficients = np.zeros((m, p))
    b_block = b @ block
    scale = np.sqrt(np.max(np.sum(block * b_block, axis=0)))
    for _ in range(2):
        if m:
            projection = b_block.T @ basis.T
            block = block - (projection @ basis).T
            coefficients += projection.T
            b_block = b @ block
    q, b_q, coupling = _orthonormalise_within(block, b_block, basis, b, rng, scale)
    return q, b_q, coefficients, coupling


def _orthonormalise_within(block, b_block, basis, b, rng, scale, out=None, gram=None):
    """``block = Q R`` with ``Q`` B-orthonormal, from the Gram matrix's eigendecomposition.

    The orthogonality error of one sweep is about ``eps cond(gram)`` (Yamamoto et al. 2015,
    Theorem 3.3), so a second sweep runs when ``cond(gram) > 1e3``; it reuses
    ``B (Z M) = (B Z) M`` rather than a sparse product.
    Directions whose B-norm fell below 1e-10 of `scale` (the norm before the projections) are
    numerically inside the span of `basis` (an invariant subspace); they are replaced by random
    directions orthogonal to it, with zero rows in ``R``. Returns ``Q``, ``B Q`` and ``R``;
    with `out` (p, n), ``Q^T`` is written there by the last product and ``Q`` is a view of it
    (one pass over the block where a product and a transposed copy make two). `gram` is
    ``block^T b_block`` when the caller has it.
    """
    p = block.shape[1]
    coupling = None  # the identity
    for sweep in range(2):
        if sweep or gram is None:
            gram = block.T @ b_block
        gram = 0.5 * (gram + gram.T)
        s, q = np.linalg.eigh(gram)  # ascending: s[0] is the smallest
        if sweep == 0 and s[0] <= (1e-10 * scale) ** 2:
            lost = s <= (1e-10 * scale) ** 2
            fresh, b_fresh, _, _ = _b_orthonormalise(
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
        last = sweep == 1 or s[0] >= 1e-3 * s[-1]
        if last and out is not None:
            block = np.matmul(transform.T, block.T, out=out).T
        else:
            block = block @ transform  # C-ordered, as the products of C-ordered blocks are
        b_block = b_block @ transform
        step = root[:, None] * q.T
        coupling = step if coupling is None else step @ coupling
        if last:
            break
    return block, b_block, coupling


def _unresolved(values, bounds):
    """``close[i]``: values i and i + 1 lie within the sum of their error bounds of each other.

    Neighbours that close may be copies of one eigenvalue (`_largest_cluster`,
    `_best_copies_first`).
    """
    return np.diff(values) <= bounds[:-1] + bounds[1:]


def _best_copies_first(values, errors, bounds, k):
    """An order of the Ritz pairs that puts the best converged copies of the k-th eigenvalue first.

    Where the k-th and the (k+1)-th computed eigenvalues are not certified distinct (their
    distance is within the sum of their error `bounds`, `_unresolved`), k cuts one
    multiple eigenvalue, or a cluster that the computation cannot resolve, and which of its
    copies count among the k lowest is not defined by the values: their Rayleigh quotients
    differ by rounding, and sorting them picks copies at random. The convergence checks vouch
    for the k largest Ritz values of the shift-inverted operator, which are the copies nearest
    convergence, while the others of the cluster may lag by a factor of 30 (icosphere(5),
    k = 50 cuts the 15 copies of l = 7: backward errors 8.5e-13 against 2.9e-11 for the
    next copy). So the run of mutually unresolved values around the cut is ordered by backward
    error, the slots below the cut take the best of them, and each side of the cut is then
    ascending. Elsewhere the order stays ascending.

    Returns the permutation of the positions of `values` (ascending) and its companions.
    """
    order = np.arange(values.size)
    if k >= values.size:
        return order
    close = _unresolved(values, bounds)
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


def _largest_cluster(values, bounds):
    """Size of the largest run of eigenvalues not certified to be distinct.

    ``bounds[i]`` bounds the error of ``values[i]`` to first order: the backward error times the
    condition number ``(|A| + |lambda| |B|) |x|^2 / (x^T B x)`` of the eigenvalue (Higham and
    Higham 1998, Theorem 3.1 and eq. 3.4). Neighbours closer than the sum of their bounds may
    be one multiple eigenvalue, of which a block Krylov method finds at most a block's worth of
    copies in exact arithmetic.
    """
    close = _unresolved(values, bounds)
    sizes = np.diff(np.flatnonzero(np.concatenate([[True], ~close, [True]])))
    return int(sizes.max())


def _arpack(a, b, solve, k, shift, tol, maxiter):
    n = a.shape[0]
    if k >= n - 1:
        raise SolverError(
            f"eigensolve: ARPACK computes at most n - 2 = {n - 2} eigenpairs, k={k} asked; "
            "use solver='dense'"
        )
    op_inv = spla.LinearOperator((n, n), matvec=solve, dtype=np.float64)
    v0 = np.random.default_rng(START_SEED).standard_normal(n)
    ncv = min(n, max(2 * k + 1, k + 32))
    try:
        values, vectors = spla.eigsh(
            a,
            k=k,
            M=b,
            sigma=shift,
            which="LM",
            OPinv=op_inv,
            v0=v0,
            ncv=ncv,
            tol=tol,
            maxiter=maxiter if maxiter is not None else max(1000, 10 * n),
        )
    except spla.ArpackNoConvergence as exc:
        raise SolverError(
            f"eigensolve: ARPACK did not converge for k={k} ({len(exc.eigenvalues)} converged); "
            "raise maxiter, ask for fewer eigenpairs or pass a shift sigma nearer the wanted "
            "eigenvalues"
        ) from None
    return values, vectors, {"basis_size": ncv}


#: Largest deviation of the Ritz vectors' Gram matrix ``X^T B X`` from the identity for which
#: they are returned as they are: a tenth of the B-orthonormality the `Spectrum` promises.
RITZ_ORTHONORMALITY = 1e-11


def _sparse_product_into(matrix, dense, out):
    """``matrix @ dense`` written into `out`, a block of rows of the CSR `matrix` at a time.

    SciPy's sparse product has no output argument, and the fresh (n, w) array it makes costs
    its page faults: at 163,842 vertices and w = 58, inside `_small_pages` (2026-12-20),
    137 ms for ``A @ X`` against 29 to 34 ms for the same products of blocks of 512 to 8,192
    rows written into memory already backed (SciPy's own kernel on each block; the blocks'
    products are small arrays that the allocator serves again). The blocks share the
    matrix's arrays (no copy).
    """
    rows = max(1, RITZ_CHUNK_BYTES // (8 * dense.shape[1]))
    indptr, indices, data = matrix.indptr, matrix.indices, matrix.data
    for start in range(0, matrix.shape[0], rows):
        stop = min(matrix.shape[0], start + rows)
        first, last = indptr[start], indptr[stop]
        block = sp.csr_matrix(
            (data[first:last], indices[first:last], indptr[start : stop + 1] - first),
            shape=(stop - start, matrix.shape[1]),
        )
        out[start:stop] = block @ dense
    return out


def _ritz_pairs(a, b, vectors, norms=None, workspace=None):
    """The block method's Ritz pairs, their Rayleigh quotients and backward errors.

    Ritz vectors of a basis kept B-orthogonal to `ORTHOGONALITY` are B-orthonormal to about
    that level; when their Gram matrix is within `RITZ_ORTHONORMALITY` of the identity they are
    returned with their Rayleigh quotients (as accurate as the Rayleigh-Ritz values: both err
    by the square of the residual over the gap, Parlett 1998, Theorem 11.7.1), else a
    Rayleigh-Ritz step on ``(A, B)`` makes them orthonormal to rounding. `vectors` may be
    overwritten.

    Returns the ascending eigenvalues, the vectors, the backward errors (in the order of the
    eigenvalues) and ``columns``: ``vectors[:, columns]`` is in that order too (the Rayleigh
    quotients of a tight cluster may come in another order than the Ritz values), so that the
    caller gathers only the columns it keeps. `norms` are ``(|A|_1, |B|_1)`` when the caller
    has them; `workspace`, two arrays of the shape of `vectors`, receives ``A X`` and ``B X``
    (`_sparse_product_into`) when given.
    """
    if workspace is None:
        a_vectors = a @ vectors
        b_vectors = b @ vectors
    else:
        a_vectors = _sparse_product_into(a, vectors, workspace[0])
        b_vectors = _sparse_product_into(b, vectors, workspace[1])
    gram = vectors.T @ b_vectors
    if np.max(np.abs(gram - np.eye(gram.shape[0]))) > RITZ_ORTHONORMALITY:
        del a_vectors, b_vectors
        values, vectors, errors = _rayleigh_ritz(a, b, vectors, norms)
        return values, vectors, errors, np.arange(values.size)
    values = np.einsum("ij,ij->j", vectors, a_vectors) / np.diag(gram)
    b_vectors *= values
    a_vectors -= b_vectors
    errors = _scaled_errors(a, b, values, vectors, a_vectors, norms)
    columns = np.argsort(values, kind="stable")
    return values[columns], vectors, errors[columns], columns


def _rayleigh_ritz(a, b, basis, norms=None):
    """Eigenpairs of the projected pencil, B-orthonormal to rounding, and their backward errors.

    Returns the ascending eigenvalues, the vectors ``X = basis C`` and the normwise backward
    errors of `_backward_errors`. ``A X`` and ``B X`` are the products ``A basis`` and
    ``B basis`` needed for the projection, rotated by ``C``: dense products in place of the two
    sparse ones a separate residual computation would repeat, written into arrays this function
    already holds (fresh memory costs its page faults): `basis` itself is overwritten.
    """
    basis = np.ascontiguousarray(basis)  # CSR times a C-ordered block is the fast product
    a_basis = a @ basis
    b_basis = b @ basis
    projected_a = basis.T @ a_basis
    projected_b = basis.T @ b_basis
    projected_a = 0.5 * (projected_a + projected_a.T)
    projected_b = 0.5 * (projected_b + projected_b.T)
    values, coefficients = scipy.linalg.eigh(projected_a, projected_b)
    vectors = basis @ coefficients
    residual = np.matmul(a_basis, coefficients, out=basis)
    b_vectors = np.matmul(b_basis, coefficients, out=a_basis)
    b_vectors *= values
    residual -= b_vectors
    return values, vectors, _scaled_errors(a, b, values, vectors, residual, norms)


def _normalise_signs(vectors: np.ndarray) -> None:
    """Flip each column, in place, so that its entry of largest magnitude is positive."""
    peak = np.maximum(vectors.max(axis=0), -vectors.min(axis=0))
    # The first index within a relative 1e-8 of the peak: stable against rounding ties.
    threshold = peak * (1.0 - 1e-8)
    index = np.argmax((vectors >= threshold) | (vectors <= -threshold), axis=0)
    signs = np.sign(vectors[index, np.arange(vectors.shape[1])])
    signs[signs == 0] = 1.0
    vectors *= signs


def _backward_errors(a, b, values, vectors) -> np.ndarray:
    return _scaled_errors(a, b, values, vectors, a @ vectors - (b @ vectors) * values)


def _scaled_errors(a, b, values, vectors, residual, norms=None) -> np.ndarray:
    """``|A x - lambda B x| / ((|A|_1 + |lambda| |B|_1) |x|)`` column by column.

    `norms` are ``(|A|_1, |B|_1)`` when the caller has them (20 ms each at 163,842 vertices).
    """
    norm_a, norm_b = norms if norms is not None else (spla.norm(a, 1), spla.norm(b, 1))
    # einsum for the column norms: four times as fast as np.linalg.norm(axis=0) on (n, k).
    scale = (norm_a + np.abs(values) * norm_b) * np.sqrt(np.einsum("ij,ij->j", vectors, vectors))
    return np.sqrt(np.einsum("ij,ij->j", residual, residual)) / scale
