"""The eigensolver: multiplicities, orthonormality, agreement of every path, determinism, errors.

Eigenvalue tolerances come from the residuals: for B-orthonormal ``x_1..x_k`` with residual matrix
``R = A X - B X diag(lambda)``, there are k eigenvalues within ``|R|_{B^-1} <= |R|_F / sqrt(mu)``
of the computed ones, ``mu`` the smallest eigenvalue of ``B`` (Kahan's theorem for the pencil,
Parlett 1998, Theorem 11.5.1 and Section 15.9). For the P1 mass, each element matrix
``|t|/12 [[2,1,1],[1,2,1],[1,1,2]]`` has eigenvalues ``|t|/12 (1, 1, 4)``, so
``mu >= min_i (area of the triangles at i) / 12``.
"""

from __future__ import annotations

import subprocess
import sys
import warnings

import numpy as np
import pytest
import scipy.sparse as sp
from conftest import shared_path

import nodalgraph as ng
from nodalgraph import eigen
from nodalgraph.errors import SolverError


@pytest.fixture(scope="module")
def sphere4():
    return ng.laplacian(ng.icosphere(4), "fem_linear")


@pytest.fixture(scope="module")
def sphere3():
    return ng.laplacian(ng.icosphere(3), "fem_linear")


@pytest.fixture(scope="module")
def dense50(sphere3):
    return ng.eigensolve(sphere3, 50, solver="dense")


@pytest.fixture(scope="module")
def spectra(sphere4):
    """k = 30 on icosphere(4) by each iterative solver, computed once."""
    return {s: ng.eigensolve(sphere4, 30, solver=s) for s in ("auto", "block", "arpack")}


def _p1_mass_lower_bound(op) -> float:
    """min over free vertices of (area of the incident triangles) / 12, a bound on lambda_min(B)."""
    incident = np.zeros(op.mesh.n_vertices)
    np.add.at(incident, op.mesh.faces.ravel(), np.repeat(op.mesh.face_areas, 3))
    return float(incident[op.free_dofs].min() / 12.0)


def _eigenvalue_radius(spec, mass_bound) -> float:
    """|R|_F / sqrt(mu): every computed eigenvalue lies this close to a distinct true one."""
    op = spec.operator
    free = op.free_dofs
    a = op.stiffness[free][:, free]
    b = op.mass[free][:, free]
    y = spec.eigenvectors[free]
    residual = a @ y - (b @ y) * spec.eigenvalues
    return float(np.linalg.norm(residual) / np.sqrt(mass_bound))


def _clusters(values, relative_gap):
    """Sizes of the runs of eigenvalues whose consecutive relative gaps stay below the cut."""
    scale = np.maximum(np.abs(values[1:]), 1.0)
    breaks = np.flatnonzero(np.diff(values) / scale > relative_gap)
    return np.diff(np.concatenate([[0], breaks + 1, [values.size]])).tolist()


# Unit sphere: lambda = l(l+1) with multiplicity 2l+1, so consecutive distinct eigenvalues differ
# by 2/l >= 0.5 relative for l <= 4, while P1 on icosphere(4) (h ~ 0.08) splits and shifts each
# multiplet by O(h^2) ~ 1e-2 relative at most (it is 2e-3 at l = 4). A cut at 0.1 lies a factor
# 5 from both, so the clusters it finds are the multiplets.
SPHERE_GAP = 0.1


@pytest.mark.parametrize("solver", ["auto", "block", "arpack"])
def test_sphere_multiplicities(spectra, solver):
    values = spectra[solver].eigenvalues[:25]
    assert _clusters(values, SPHERE_GAP) == [1, 3, 5, 7, 9]
    degrees = np.repeat(np.arange(5), [1, 3, 5, 7, 9])
    # P1 eigenvalues converge at order h^2: within 2% of l(l+1) on this mesh (measured 0.4%).
    np.testing.assert_allclose(values[1:], (degrees * (degrees + 1))[1:], rtol=0.02)
    assert abs(values[0]) < 1e-10


def test_block_path_is_the_default_above_the_dense_limit(sphere4, spectra):
    spec = spectra["auto"]
    assert sphere4.n_dofs > eigen.DENSE_LIMIT
    assert spec.method.startswith("block shift-invert Lanczos")
    assert "fallback" not in spec.info


@pytest.mark.parametrize(
    "options",
    [
        {"solver": "block"},
        {"solver": "block", "factorisation": "superlu"},
        {"solver": "arpack"},
        {"solver": "superlu"},
        {"solver": "cholespy"},
    ],
)
def test_paths_agree_with_dense_within_residual_bounds(sphere3, dense50, options):
    # icosphere(3), 642 vertices, small enough for LAPACK: k = 50 ends inside the l = 7
    # multiplet, split by the icosahedral symmetry: the copies on each side of the cut must all
    # be found for the values to agree.
    spec = ng.eigensolve(sphere3, 50, **options)
    mu = _p1_mass_lower_bound(sphere3)
    radius = _eigenvalue_radius(spec, mu) + _eigenvalue_radius(dense50, mu)
    assert radius < 1e-6  # the bound is tight enough to catch a missing copy (gaps ~1e-4..1)
    np.testing.assert_array_less(np.abs(spec.eigenvalues - dense50.eigenvalues), radius)


@pytest.mark.parametrize("solver", ["block", "arpack", "dense"])
def test_eigenvectors_b_orthonormal(sphere4, sphere3, spectra, dense50, solver):
    spec = dense50 if solver == "dense" else spectra[solver]
    k = spec.k
    gram = spec.eigenvectors.T @ (spec.operator.mass @ spec.eigenvectors)
    np.testing.assert_allclose(gram, np.eye(k), atol=1e-10)
    # The acceptance test of the block method is 10 x BACKWARD_ERROR.
    assert spec.residuals.max() <= 10 * eigen.BACKWARD_ERROR


@pytest.mark.parametrize("kind", ["fem_linear", "meyer", "fem_cubic", "belkin"])
def test_block_method_is_equivariant_under_extreme_scales(kind):
    # Scaling a surface by s leaves the stiffness unchanged and scales the mass by s^2, so
    # lambda -> lambda / s^2 and the B-unit eigenvectors -> f / s. For s a power of two every
    # floating-point operation of the operator and of the solver scales exactly, unless some
    # threshold is absolute rather than relative: then the results are bit-for-bit those of the
    # unit sphere times the powers of s, at 2^-20 and 2^20 alike.
    mesh = ng.icosphere(3)
    unit = ng.eigensolve(ng.laplacian(mesh, kind), 30, solver="block")
    for s in (2.0**-20, 2.0**20):
        op = ng.laplacian(ng.Mesh(mesh.vertices * s, mesh.faces), kind)
        spec = ng.eigensolve(op, 30, solver="block")
        assert spec.method.startswith("block") and "first_attempt" not in spec.info
        np.testing.assert_array_equal(spec.eigenvalues * s**2, unit.eigenvalues)
        np.testing.assert_array_equal(spec.eigenvectors * s, unit.eigenvectors)


def test_decimal_extreme_scales_keep_the_eigenvalues_within_their_residual_bounds():
    # For s = 1e-6 and 1e6 the coordinates are rounded, so the operators differ by rounding;
    # the eigenvalues must still agree within the certified radii of both computations (scaled).
    mesh = ng.icosphere(3)
    unit_op = ng.laplacian(mesh, "fem_linear")
    unit = ng.eigensolve(unit_op, 30, solver="block")
    unit_radius = _eigenvalue_radius(unit, _p1_mass_lower_bound(unit_op))
    for s in (1e-6, 1e6):
        op = ng.laplacian(ng.Mesh(mesh.vertices * s, mesh.faces), "fem_linear")
        spec = ng.eigensolve(op, 30, solver="block")
        radius = _eigenvalue_radius(spec, _p1_mass_lower_bound(op)) * s**2 + unit_radius
        assert radius < 1e-6  # tight enough to catch a missing copy (distinct values: gaps >= 1e-3)
        np.testing.assert_array_less(np.abs(spec.eigenvalues * s**2 - unit.eigenvalues), radius)


@pytest.mark.parametrize("solver", ["block", "arpack", "dense"])
def test_sign_convention(spectra, dense50, solver):
    # Documented rule: the first entry within a relative 1e-8 of the largest magnitude is
    # positive (a tolerance, so that rounding between near-equal antipodal values cannot flip it).
    vectors = (dense50 if solver == "dense" else spectra[solver]).eigenvectors
    magnitude = np.abs(vectors)
    first = np.argmax(magnitude >= magnitude.max(axis=0) * (1 - 1e-8), axis=0)
    assert np.all(vectors[first, np.arange(vectors.shape[1])] > 0)


def test_same_eigenvectors_bit_for_bit_in_two_processes():
    code = (
        "import hashlib, nodalgraph as ng;"
        "s = ng.eigensolve(ng.laplacian(ng.icosphere(3), 'fem_linear'), 30, solver='block');"
        "print(s.method, hashlib.sha256(s.eigenvectors.tobytes()).hexdigest(),"
        " hashlib.sha256(s.eigenvalues.tobytes()).hexdigest())"
    )
    runs = [
        subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
        for _ in range(2)
    ]
    assert runs[0].stdout.startswith("block")
    assert runs[0].stdout == runs[1].stdout


def test_dirichlet_vectors_full_length_and_zero_on_boundary():
    mesh = ng.rectangle(1.0, 2.0, 30, 60)
    op = ng.laplacian(mesh, "fem_linear", boundary="dirichlet")
    spec = ng.eigensolve(op, 12)
    assert spec.eigenvectors.shape == (mesh.n_vertices, 12)
    assert np.all(spec.eigenvectors[op.boundary_dofs] == 0.0)
    gram = spec.eigenvectors.T @ (op.mass @ spec.eigenvectors)
    np.testing.assert_allclose(gram, np.eye(12), atol=1e-10)
    # pi^2 (m^2 + n^2 / 4) with m, n >= 1; P1 on h = 1/30 is within 1% (order h^2).
    exact = np.sort([np.pi**2 * (m**2 + n**2 / 4) for m in range(1, 6) for n in range(1, 12)])
    np.testing.assert_allclose(spec.eigenvalues, exact[:12], rtol=0.01)


def _count_below(op, mu) -> int:
    """How many eigenvalues of (A, B) lie below `mu`: the negative pivots of an LDL^T of
    A - mu B (Sylvester's law of inertia, Parlett 1998, Section 3.1). SuperLU without row
    pivoting and with a symmetric ordering computes P (A - mu B) P^T = L D U, U = D L^T."""
    import scipy.sparse.linalg as spla

    free = op.free_dofs
    shifted = (op.stiffness - mu * op.mass)[free][:, free].tocsc()
    lu = spla.splu(
        shifted, permc_spec="COLAMD", diag_pivot_thresh=0.0, options={"SymmetricMode": True}
    )
    assert np.array_equal(lu.perm_r, lu.perm_c)  # a congruence, so the inertia is kept
    return int(np.sum(lu.U.diagonal() < 0))


@pytest.mark.parametrize("solver", ["block", "arpack"])
def test_no_eigenvalue_below_the_last_is_missed(sphere4, spectra, solver):
    # Between the l = 4 multiplet (lambda ~ 20, indices 16..24) and l = 5 (~30): exactly 25.
    values = spectra[solver].eigenvalues
    assert _count_below(sphere4, 0.5 * (values[24] + values[25])) == 25
    # The icosahedral group splits l = 5 into irreducible parts of dimensions 5, 3 and 3: the
    # computed 25..29 are the exact fivefold one, and the next eigenvalue lies above it. All
    # five copies must be there: 30 eigenvalues below a shift just past the fifth.
    assert values[29] - values[25] < 1e-9 * values[25]
    shift = values[29] * (1 + 1e-6)
    assert _count_below(sphere4, shift) == 30


def test_deferred_measures_are_verified_in_the_next_read(sphere4, spectra):
    # The block after a reorthogonalised one is measured a step late; every such measure is
    # recorded, and the run goes on deferring only while one more loss like the last keeps
    # their sum within 10 ORTHOGONALITY (so the last one can overshoot by its own size).
    info = spectra["block"].info
    assert info["deferred_measures"] >= 1
    assert info["reorthogonalised_steps"] >= info["deferred_measures"]
    assert 0.0 < info["largest_deferred_loss"] < 1e-9
    assert info["largest_deferred_loss"] <= info["total_deferred_loss"]
    assert info["total_deferred_loss"] <= 10 * eigen.ORTHOGONALITY + info["largest_deferred_loss"]


def test_deferred_losses_within_budget_need_no_second_solve():
    # icosphere(5), k = 50: fifteen deferred blocks of 1.4e-12 to 7.4e-12 each (each below
    # 10 ORTHOGONALITY) left backward errors of 3.4e-11, and the solve was repeated without
    # deferring (544 solves). Budgeting their sum keeps one solve. k = 50 also cuts the fifteen
    # copies of l = 7 (49 to 63): the copy the Rayleigh quotients put 50th (they differ by
    # rounding) lagged at 1.8e-11 on one machine, and the block method gave up for ARPACK; the
    # best converged copies fill the cut (`_best_copies_first`).
    spec = ng.eigensolve(ng.laplacian(ng.icosphere(5), "fem_linear"), 50, solver="block")
    np.testing.assert_allclose(spec.eigenvalues[48:], [42, 56], rtol=0.01)
    assert "first_attempt" not in spec.info
    assert spec.info["n_solves"] == spec.info["basis_size"]
    assert spec.info["deferred_measures"] >= 1
    limit = 10 * eigen.ORTHOGONALITY + spec.info["largest_deferred_loss"]
    assert spec.info["total_deferred_loss"] <= limit
    assert spec.residuals.max() <= 10 * eigen.BACKWARD_ERROR


def test_backward_errors_above_the_bound_repeat_the_solve_without_deferring(
    sphere4, spectra, monkeypatch
):
    # The final Rayleigh-Ritz step of the first run is made to report backward errors a
    # thousand times the ones it found: the block method must solve again without deferred
    # measures, say so, count both runs' solves, and return the same eigenpairs.
    calls = []
    ritz_pairs = eigen._ritz_pairs

    def inflated_once(*args, **kwargs):
        values, vectors, errors, columns = ritz_pairs(*args, **kwargs)
        calls.append(errors.max())
        return values, vectors, errors * (1e3 if len(calls) == 1 else 1.0), columns

    monkeypatch.setattr(eigen, "_ritz_pairs", inflated_once)
    spec = ng.eigensolve(sphere4, 30, solver="block")
    reference = spectra["block"]
    assert len(calls) == 2
    assert reference.info["deferred_measures"] > 0
    assert spec.info["first_attempt"].startswith("backward errors up to")
    assert spec.info["deferred_measures"] == 0
    assert spec.info["n_solves"] > spec.info["basis_size"]
    mu = _p1_mass_lower_bound(sphere4)
    radius = _eigenvalue_radius(spec, mu) + _eigenvalue_radius(reference, mu)
    np.testing.assert_array_less(np.abs(spec.eigenvalues - reference.eigenvalues), radius)
    assert spec.residuals.max() <= 10 * eigen.BACKWARD_ERROR


def test_deferral_ends_when_a_deferred_block_lost_orthogonality(sphere4, spectra, monkeypatch):
    # Below every loss a solve leaves (~1e-15 relative), the threshold makes each measured
    # step reorthogonalise and the first deferred block fail its check: one deferral, then a
    # measure at every step, and the same eigenvalues within the residual bounds.
    monkeypatch.setattr(eigen, "ORTHOGONALITY", 1e-18)
    spec = ng.eigensolve(sphere4, 30, solver="block")
    assert spec.info["deferred_measures"] == 1
    assert spec.info["largest_deferred_loss"] > 10 * eigen.ORTHOGONALITY
    reference = spectra["arpack"]
    mu = _p1_mass_lower_bound(sphere4)
    radius = _eigenvalue_radius(spec, mu) + _eigenvalue_radius(reference, mu)
    np.testing.assert_array_less(np.abs(spec.eigenvalues - reference.eigenvalues), radius)


def test_ritz_pairs_match_a_rayleigh_ritz_step(sphere4, spectra, monkeypatch):
    # The Ritz vectors are returned as they are when B-orthonormal to RITZ_ORTHONORMALITY;
    # forcing the Rayleigh-Ritz step changes the eigenvalues only within the residual bounds.
    bound = eigen.RITZ_ORTHONORMALITY
    monkeypatch.setattr(eigen, "RITZ_ORTHONORMALITY", -1.0)
    forced = ng.eigensolve(sphere4, 30, solver="block")
    plain = spectra["block"]
    mu = _p1_mass_lower_bound(sphere4)
    radius = _eigenvalue_radius(forced, mu) + _eigenvalue_radius(plain, mu)
    np.testing.assert_array_less(np.abs(forced.eigenvalues - plain.eigenvalues), radius)
    gram = plain.eigenvectors.T @ (sphere4.mass @ plain.eigenvectors)
    assert np.abs(gram - np.eye(plain.k)).max() <= bound


def test_multiplicity_larger_than_the_block_is_caught(sphere4):
    # l = 2 is an exact fivefold eigenvalue of the icosphere (an irreducible representation of
    # the icosahedral group): with blocks of 4 the guard must enlarge the block and find all 5.
    spec = ng.eigensolve(sphere4, 25, solver="block", block_size=4)
    assert spec.info["block_size"] > 4
    assert _clusters(spec.eigenvalues, SPHERE_GAP) == [1, 3, 5, 7, 9]


def test_two_components_double_every_multiplicity():
    sphere = ng.icosphere(3)
    vertices = np.vstack([sphere.vertices, sphere.vertices + [3.0, 0.0, 0.0]])
    faces = np.vstack([sphere.faces, sphere.faces + sphere.n_vertices])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ng.MeshWarning)
        mesh = ng.Mesh(vertices, faces)
    spec = ng.eigensolve(ng.laplacian(mesh, "fem_linear"), 18, solver="block")
    assert _clusters(spec.eigenvalues, SPHERE_GAP) == [2, 6, 10]


def test_block_and_arpack_agree_on_cubic_elements():
    # P3 on icosphere(2): 162 + 2 * 480 + 320 = 1442 DOFs, above the dense limit, with the
    # denser rows (about 17 entries) of cubic elements; mu = lambda_min(B) computed exactly.
    op = ng.laplacian(ng.icosphere(2), "fem_cubic")
    block = ng.eigensolve(op, 16, solver="block")
    arpack = ng.eigensolve(op, 16, solver="arpack")
    mu = float(np.linalg.eigvalsh(op.mass.toarray())[0])
    radius = _eigenvalue_radius(block, mu) + _eigenvalue_radius(arpack, mu)
    assert radius < 1e-6
    np.testing.assert_array_less(np.abs(block.eigenvalues - arpack.eigenvalues), radius)
    assert _clusters(block.eigenvalues, SPHERE_GAP) == [1, 3, 5, 7]


def test_not_an_operator():
    with pytest.raises(SolverError, match="operator must be a nodalgraph Operator.*got ndarray"):
        ng.eigensolve(np.eye(3), 2)


@pytest.mark.parametrize("k", [0, -3, 2.5, True])
def test_bad_k(sphere4, k):
    with pytest.raises(SolverError, match="k must be a positive integer"):
        ng.eigensolve(sphere4, k)


def test_k_above_free_dofs():
    op = ng.laplacian(ng.rectangle(1.0, 1.0, 4, 4), "fem_linear", boundary="dirichlet")
    # 25 vertices, 16 on the boundary: 9 free DOFs.
    with pytest.raises(SolverError, match=r"k=10 eigenpairs asked.*only 9 free DOFs.*k <= 9"):
        ng.eigensolve(op, 10)


def test_bad_solver_and_factorisation_names(sphere4):
    with pytest.raises(SolverError, match="solver must be one of.*got 'lobpcg'"):
        ng.eigensolve(sphere4, 5, solver="lobpcg")
    with pytest.raises(SolverError, match="factorisation must be one of.*got 'mumps'"):
        ng.eigensolve(sphere4, 5, factorisation="mumps")
    with pytest.raises(SolverError, match="block_size must be a positive integer"):
        ng.eigensolve(sphere4, 5, block_size=0)
    with pytest.raises(SolverError, match="tol must be a finite number"):
        ng.eigensolve(sphere4, 5, tol=-1.0)


def test_shift_above_the_spectrum_bottom_is_refused(sphere4):
    with pytest.raises(SolverError, match="pass a more negative sigma"):
        ng.eigensolve(sphere4, 5, sigma=5.0)


def test_block_non_convergence_names_what_to_change(sphere4):
    with pytest.raises(SolverError, match="did not converge in .* block steps.*raise maxiter"):
        # 7 block steps of 8: room for the first convergence check, not for convergence.
        ng.eigensolve(sphere4, 25, solver="block", maxiter=7)


def test_arpack_non_convergence_names_what_to_change(sphere4):
    with pytest.raises(SolverError, match="ARPACK did not converge.*raise maxiter"):
        ng.eigensolve(sphere4, 25, solver="arpack", maxiter=1)


def test_auto_falls_back_to_arpack_when_the_block_method_fails(sphere4, spectra, monkeypatch):
    def refuse(*args, **kwargs):
        raise eigen._NotAccepted("refused on purpose")

    monkeypatch.setattr(eigen, "_block_lanczos", refuse)
    spec = ng.eigensolve(sphere4, 25)
    assert spec.method.startswith("shift-invert Lanczos (ARPACK")
    assert spec.info["fallback"] == "refused on purpose"
    reference = spectra["arpack"]
    mu = _p1_mass_lower_bound(sphere4)
    radius = _eigenvalue_radius(spec, mu) + _eigenvalue_radius(reference, mu)
    np.testing.assert_array_less(np.abs(spec.eigenvalues - reference.eigenvalues[:25]), radius)


def test_superlu_when_cholespy_is_missing(sphere4, spectra, monkeypatch):
    monkeypatch.setitem(sys.modules, "cholespy", None)  # makes `import cholespy` fail
    spec = ng.eigensolve(sphere4, 25)
    assert spec.method == "block shift-invert Lanczos (superlu)"
    reference = spectra["block"]
    mu = _p1_mass_lower_bound(sphere4)
    radius = _eigenvalue_radius(spec, mu) + _eigenvalue_radius(reference, mu)
    np.testing.assert_array_less(np.abs(spec.eigenvalues - reference.eigenvalues[:25]), radius)
    with pytest.raises(SolverError, match="cholespy is not installed.*factorisation='superlu'"):
        ng.eigensolve(sphere4, 5, factorisation="cholespy")


def test_small_problems_are_solved_densely():
    op = ng.laplacian(ng.icosphere(2), "fem_linear")
    spec = ng.eigensolve(op, 10)
    assert spec.method == "dense (LAPACK)"
    assert spec.eigenvectors.shape == (op.n_dofs, 10)
    assert sp.issparse(op.mass)


@pytest.fixture(scope="module")
def levy4():
    """Levy's operator on icosphere(4): indefinite (lowest eigenvalue about -0.21, see
    operators.geometric.levy), 2,562 DOFs, above the dense limit."""
    operator = ng.laplacian(ng.icosphere(4), "levy")
    assert not operator.semidefinite
    return operator, ng.eigensolve(operator, 12, solver="dense")


@pytest.mark.parametrize("factorisation", ["cholespy", "superlu"])
def test_indefinite_operator_gets_a_shift_below_its_spectrum(levy4, factorisation):
    operator, dense = levy4
    assert dense.eigenvalues[0] < -0.1  # the spurious negative eigenvalue is there to find
    spectrum = ng.eigensolve(operator, 12, factorisation=factorisation)
    assert spectrum.sigma < spectrum.eigenvalues[0]
    # Both accurate to backward errors ~1e-15 against eigenvalue gaps ~1: agreement to 1e-9.
    assert np.allclose(spectrum.eigenvalues, dense.eigenvalues, rtol=0, atol=1e-9)
    # "auto" takes ARPACK for an operator not known to be semi-definite; the block method,
    # asked for, finds the same eigenpairs from the same shift.
    assert spectrum.method.startswith("shift-invert Lanczos (ARPACK")
    assert "fallback" not in spectrum.info
    block = ng.eigensolve(operator, 12, solver="block", factorisation=factorisation)
    assert block.method.startswith("block") and block.sigma == spectrum.sigma
    assert np.allclose(block.eigenvalues, dense.eigenvalues, rtol=0, atol=1e-9)


def test_default_shift_that_fails_to_factorise_is_replaced():
    # Declared semi-definite (wrongly), the default shift (-2.3 here) comes first; Cholesky
    # refuses it, as Levy's lowest eigenvalue on this jittered grid is about -294, and the next
    # shift, below a Lanczos estimate of the lowest eigenvalue, is taken.
    import dataclasses

    operator = ng.laplacian(ng.rectangle(1.0, 2.0, 30, 60, jitter=0.2), "levy")
    dense = ng.eigensolve(operator, 12, solver="dense")
    mislabelled = dataclasses.replace(operator, semidefinite=True)
    spectrum = ng.eigensolve(mislabelled, 12, factorisation="cholespy")
    assert spectrum.info["shift_attempts"] == 2
    assert np.allclose(spectrum.eigenvalues, dense.eigenvalues, rtol=0, atol=1e-9)


@pytest.mark.parametrize("shape", [(0, 5), (3, 5), (1, 1), (7, 1531), (600, 7000)])
def test_basis_array_is_a_writable_c_ordered_float64_array(shape):
    """The block method's basis (4 KiB pages on Linux above SMALL_BASIS_BYTES, as the last
    shape is) behaves as `np.empty` would."""
    assert (shape[0] * shape[1] * 8 >= eigen.SMALL_BASIS_BYTES) == (shape == (600, 7000))
    array, prefault, release = eigen._unhinted_array(*shape)
    assert array.shape == shape and array.dtype == np.float64
    assert array.flags.c_contiguous and array.flags.writeable
    half = shape[0] // 2
    array[:half] = np.arange(half * shape[1], dtype=np.float64).reshape(half, shape[1])
    # Pre-faulting rows (from a start that is not on a page boundary) keeps what is written.
    prefault(half // 2, shape[0])
    prefault(0, 0)
    array[half:] = np.arange(half * shape[1], array.size, dtype=np.float64).reshape(-1, shape[1])
    # Rows are where a C-ordered array puts them: the block loop writes whole rows.
    np.testing.assert_array_equal(array.ravel(), np.arange(array.size))
    # Releasing rows zeroes at most the pages wholly inside them, and keeps every other value.
    release(1, half)
    release(half, half)
    flat = array.ravel()
    kept = np.flatnonzero(flat == np.arange(array.size))
    zeroed = np.setdiff1d(np.arange(array.size), kept)
    assert np.all(flat[zeroed] == 0)
    assert zeroed.size == 0 or (zeroed.min() >= shape[1] and zeroed.max() < half * shape[1])
    if shape == (600, 7000):  # pages of 4 KiB (512 floats) or more: rows 1 to 299 span many
        assert zeroed.size > 0


@pytest.mark.parametrize("rows, size", [(20, 9), (12, 9), (11, 9), (600, 290)])
def test_ritz_vectors_are_the_basis_times_the_coefficients(rows, size):
    """In the basis's spare rows (and its own memory released after) or, without room, fresh."""
    n, w = (7000, 6) if rows == 600 else (1531, 3)
    basis, prefault, release = eigen._unhinted_array(rows, n)
    basis[:] = np.random.default_rng(1).standard_normal(basis.shape)
    coefficients = np.random.default_rng(2).standard_normal((size, w))
    expected = basis[:size].T @ coefficients
    vectors = eigen._ritz_vectors(basis, size, coefficients, prefault, release)
    assert vectors.shape == (n, w) and vectors.flags.c_contiguous
    np.testing.assert_allclose(vectors, expected, rtol=1e-13, atol=1e-12)
    assert np.shares_memory(vectors, basis) == (rows - size >= w)
    if rows == 600:  # a mapped basis: the memory of its rows went back to the system
        assert not basis[1 : size - 1].any()


def test_ritz_vectors_keep_the_first_rows_for_the_caller():
    basis, prefault, release = eigen._unhinted_array(600, 7000)
    basis[:] = np.random.default_rng(1).standard_normal(basis.shape)
    kept = basis[:12].copy()
    coefficients = np.random.default_rng(2).standard_normal((290, 6))
    eigen._ritz_vectors(basis, 290, coefficients, prefault, release, keep=12)
    np.testing.assert_array_equal(basis[:12], kept)  # not released: still backed, unchanged
    assert not basis[13:289].any()  # released (whole pages past the kept rows)


@pytest.mark.parametrize("n, columns", [(5, 3), (20_000, 58), (20_001, 1)])
def test_sparse_product_into_is_scipys_product(n, columns):
    # Blocks of RITZ_CHUNK_BYTES of rows: three, the last one partial, at 20,000 x 58.
    rng = np.random.default_rng(3)
    entries = 8 * n
    matrix = sp.csr_matrix(
        (rng.standard_normal(entries), (np.repeat(np.arange(n), 8), rng.integers(0, n, entries))),
        shape=(n, n),
    )
    dense = rng.standard_normal((n, columns))
    out = np.full((n, columns), np.nan)
    assert eigen._sparse_product_into(matrix, dense, out) is out
    np.testing.assert_array_equal(out, matrix @ dense)  # the same kernel on each row: bitwise


def test_ritz_pairs_are_the_same_with_a_workspace(sphere4):
    # The products go into the given arrays, blockwise: the same pairs to the last bit.
    a, b = sphere4.stiffness.tocsr(), sphere4.mass.tocsr()
    vectors = ng.eigensolve(sphere4, 12, solver="block").eigenvectors.copy()
    workspace = (np.empty_like(vectors), np.empty_like(vectors))
    plain = eigen._ritz_pairs(a, b, vectors.copy())
    into = eigen._ritz_pairs(a, b, vectors.copy(), None, workspace)
    for first, second in zip(plain, into, strict=True):
        np.testing.assert_array_equal(first, second)
    # The workspace held A X and B X, and ends with the residual and B X times the quotients.
    values, _, _, columns = into
    quotients = np.empty_like(values)
    quotients[columns] = values
    np.testing.assert_array_equal(workspace[1], (b @ vectors) * quotients)
    np.testing.assert_array_equal(workspace[0], a @ vectors - workspace[1])


@pytest.mark.parametrize("permuted", [False, True])
@pytest.mark.parametrize("n", [7, 90_001])
def test_gathered_rows_and_columns(n, permuted):
    # 90,001 x 50 floats (36 MB): a mapped, pre-faulted result, gathered in blocks of rows.
    rng = np.random.default_rng(5)
    vectors = rng.standard_normal((n, 58 if n > 7 else 4))
    k = 50 if n > 7 else 3
    columns = rng.permutation(k) if permuted else np.arange(k)
    rows = rng.permutation(n)
    result = eigen._gathered(vectors, rows, columns)
    assert result.shape == (n, k) and result.flags.c_contiguous and result.flags.writeable
    np.testing.assert_array_equal(result, vectors[rows[:, None], columns])


def test_check_schedule_follows_the_rate_and_the_cost_of_a_check():
    # A rate of 0.1 a step from 1e-4 predicts 8 steps to 1e-12.
    p, target = 8, 1e-12
    last = (200, 1e-4 / 0.1)
    # Checks cheap against a step (a large mesh): half the predicted steps, at most three.
    assert eigen._check_cost(208, p, 163_842) < 0.1
    assert eigen._steps_to_target(1e-4, last, 208, p, target, 163_842) == 3
    assert eigen._steps_to_target(1e-11, (200, 1e-10), 208, p, target, 163_842) == 1
    # Checks dearer than a step (a small mesh): the predicted steps, at most twice the cost.
    cost = eigen._check_cost(208, p, 1_000)
    assert cost > 1.0
    predicted = np.log(target / 1e-4) / np.log(0.1)
    expected = min(int(np.ceil(predicted)), max(3, int(np.ceil(2 * cost))))
    assert eigen._steps_to_target(1e-4, last, 208, p, target, 1_000) == expected > 3
    # In between, the share of the prediction rises with the cost: (1 + cost) / 2 of it. The
    # last checks of "kitten" (10,000 vertices, k = 50): from 1.4e-7 at m = 200 to 8.1e-10 at
    # m = 224 predicts 3.9 more steps; at a cost of 0.68 that is 3 steps, where half would be 1.
    middle = eigen._check_cost(224, p, 10_000)
    assert 0.6 < middle < 0.7
    predicted = np.log(target / 8.1e-10) / np.log((8.1e-10 / 1.4e-7) ** (p / 24))
    assert 3.8 < predicted < 4.0
    assert eigen._steps_to_target(8.1e-10, (200, 1.4e-7), 224, p, target, 10_000) == 3
    # No rate yet (first check, or a rising estimate): one step, or a check's cost in steps.
    assert eigen._steps_to_target(1e-4, None, 208, p, target, 163_842) == 1
    assert eigen._steps_to_target(1e-4, (200, 1e-5), 208, p, target, 1_000) == int(np.ceil(cost))
    # Converged: the next step is checked at once.
    assert eigen._steps_to_target(1e-13, last, 208, p, target, 1_000) == 1
    # The cost grows with the basis and falls with the mesh.
    assert eigen._check_cost(300, p, 1_000) > cost > eigen._check_cost(208, p, 10_000)


def test_auto_solves_densely_only_where_the_block_basis_would_not_fit():
    # The block method needs about 5 (k + 8) basis vectors and may use n/2.
    assert eigen._dense_is_faster(500, 50)
    assert not eigen._dense_is_faster(642, 50)
    assert not eigen._dense_is_faster(642, 10)
    assert eigen._dense_is_faster(1000, 150)
    assert not eigen._dense_is_faster(eigen.DENSE_LIMIT + 1, 500)
    spec = ng.eigensolve(ng.laplacian(ng.icosphere(3), "fem_linear"), k=20)
    assert spec.method.startswith("block shift-invert Lanczos")
    assert ng.eigensolve(ng.laplacian(ng.icosphere(3), "fem_linear"), k=60).method.startswith(
        "dense"
    )


@pytest.mark.parametrize(
    ("size", "count", "repeated"),
    [
        (40, 8, False),
        (40, 7, True),
        (200, 58, False),
        (300, 58, True),
        (60, 60, False),
        (2, 1, False),
    ],
)
def test_projected_eigenpairs_are_the_largest_with_their_last_rows(size, count, repeated):
    # The tridiagonal route (dsytrd, dstevd, dormqr on the wanted columns only) must give the
    # `count` largest eigenpairs, descending, orthonormal, and `last_rows` the last rows of the
    # very vectors `vectors` returns; also for exactly repeated eigenvalues (an icosphere's
    # projected matrix has them) and on the 2 x 2 fallback (numpy's eigh).
    rng = np.random.default_rng(size + count)
    if repeated:
        basis = np.linalg.qr(rng.standard_normal((size, size)))[0]
        spectrum = np.repeat(rng.standard_normal(size // 5 + 1), 5)[:size]
        matrix = (basis * spectrum) @ basis.T
    else:
        matrix = rng.standard_normal((size, size))
    matrix = matrix + matrix.T
    pairs = eigen._projected_eigenpairs(matrix, count)
    values, vectors = pairs.values, pairs.vectors()
    expected = np.linalg.eigvalsh(matrix)[::-1][:count]
    scale = np.abs(expected).max()
    assert values.shape == (count,) and vectors.shape == (size, count)
    np.testing.assert_allclose(values, expected, rtol=0, atol=1e-12 * scale * size)
    assert np.all(np.diff(values) <= 0)
    residual = matrix @ vectors - vectors * values
    assert np.abs(residual).max() < 1e-12 * scale * size
    np.testing.assert_allclose(vectors.T @ vectors, np.eye(count), rtol=0, atol=1e-12 * size)
    rows = min(8, size - 1)
    np.testing.assert_allclose(pairs.last_rows(rows), vectors[-rows:], rtol=0, atol=1e-13 * size)
    assert (pairs.reflectors is None) == (size < 3)


def test_best_copies_first_fills_the_cut_cluster_with_its_best_converged_copies():
    # k = 4 cuts the unresolved run at positions 2..5 (values within their bounds of each
    # other): the two slots below the cut take its two smallest errors, each side ascending;
    # the resolved values outside the run keep their places.
    values = np.array([1.0, 2.0, 5.0, 5.0 + 1e-14, 5.0 + 2e-14, 5.0 + 3e-14, 7.0])
    errors = np.array([1e-14, 1e-14, 3e-11, 2e-13, 4e-11, 1e-13, 1e-14])
    bounds = np.full(values.size, 1e-12)
    order = eigen._best_copies_first(values, errors, bounds, 4)
    np.testing.assert_array_equal(order, [0, 1, 3, 5, 2, 4, 6])
    # A cut between resolved values, or past the last value, leaves the order alone.
    np.testing.assert_array_equal(eigen._best_copies_first(values, errors, bounds, 2), np.arange(7))
    np.testing.assert_array_equal(eigen._best_copies_first(values, errors, bounds, 7), np.arange(7))
    # A run reaching the first and the last position.
    flat = np.full(4, 3.0)
    order = eigen._best_copies_first(flat, np.array([4e-12, 3e-12, 2e-12, 1e-12]), bounds[:4], 1)
    np.testing.assert_array_equal(order, [3, 0, 1, 2])


def test_small_k_gets_enough_block_steps():
    # k = 3 on "3holes" converged in 12 block steps, one more than 8 (k + p) / p allows (by how
    # much its rounding decides): the default allows MIN_BLOCK_STEPS, and the block method (not
    # ARPACK) answers under "auto", which would fall back to ARPACK if it gave up.
    mesh = ng.load_mesh(shared_path("models", "closed", "3holes.off"))
    spec = ng.eigensolve(ng.laplacian(mesh, "fem_linear"), 3)
    assert spec.method.startswith("block") and "fallback" not in spec.info
    assert spec.info["basis_size"] // spec.info["block_size"] <= eigen.MIN_BLOCK_STEPS + 1
    assert spec.residuals.max() <= 10 * eigen.BACKWARD_ERROR


@pytest.mark.skipif(eigen._set_madvise_hugepage is None, reason="NumPy without the switch")
def test_small_pages_turns_numpys_huge_page_advice_off_and_restores_it():
    def current():
        value = eigen._set_madvise_hugepage(True)
        eigen._set_madvise_hugepage(value)
        return value

    initial = current()
    for before in (True, False):
        eigen._set_madvise_hugepage(before)
        try:
            with eigen._small_pages():
                assert current() is False
                with eigen._small_pages():  # nested (or a concurrent caller): still off
                    assert current() is False
                assert current() is False
            assert current() is before
            with pytest.raises(RuntimeError), eigen._small_pages():
                raise RuntimeError  # restored on the way out of an exception too
            assert current() is before
        finally:
            eigen._set_madvise_hugepage(initial)
