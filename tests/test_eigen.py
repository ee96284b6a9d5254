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


@pytest.fixture(scope="module")
def sphere5():
    operator = ng.laplacian(ng.icosphere(5), "fem_linear")
    assert operator.n_dofs >= eigen.BLOCK_MIN_DOFS
    return operator


def test_auto_takes_arpack_below_the_block_threshold_and_the_block_method_above(
    sphere4, sphere5, spectra
):
    assert eigen.DENSE_LIMIT < sphere4.n_dofs < eigen.BLOCK_MIN_DOFS
    assert spectra["auto"].method == "shift-invert Lanczos (ARPACK + cholespy)"
    spec = ng.eigensolve(sphere5, 6)
    assert spec.method == "block shift-invert Lanczos (cholespy)"
    assert "fallback" not in spec.info


@pytest.mark.parametrize(
    "options",
    [
        {"solver": "block"},
        {"solver": "block", "factorization": "superlu"},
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
        assert spec.method.startswith("block")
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


@pytest.mark.slow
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


@pytest.mark.slow
def test_k_cutting_a_multiplet_returns_its_best_converged_copies():
    # icosphere(5), k = 50 cuts the fifteen copies of l = 7 (49 to 63): which copies count
    # among the 50 lowest is decided by rounding, and the copy the Rayleigh quotients put 50th
    # may lag in convergence. The result must still meet the accuracy contract, and no
    # eigenvalue below the 50th may be missing (Sylvester's inertia below the cut).
    op = ng.laplacian(ng.icosphere(5), "fem_linear")
    spec = ng.eigensolve(op, 50, solver="block")
    np.testing.assert_allclose(spec.eigenvalues[48:], [42, 56], rtol=0.01)
    assert spec.residuals.max() <= 10 * eigen.BACKWARD_ERROR
    assert _count_below(op, 0.5 * (spec.eigenvalues[48] + spec.eigenvalues[49])) == 49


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


@pytest.mark.parametrize(
    ("k", "match"),
    [
        (0, "k must satisfy 1 <= k <= 2562, got 0$"),
        (-3, "k must satisfy 1 <= k <= 2562, got -3$"),
        (2.5, r"k must be an integer, got 2.5 \(float\)"),
        (True, r"k must be an integer, got True \(bool\)"),
        ("3", r"k must be an integer, got '3' \(str\)"),
    ],
)
def test_bad_k(sphere4, k, match):
    with pytest.raises(SolverError, match=match):
        ng.eigensolve(sphere4, k)


def test_k_above_free_dofs():
    op = ng.laplacian(ng.rectangle(1.0, 1.0, 4, 4), "fem_linear", boundary="dirichlet")
    # 25 vertices, 16 on the boundary: 9 free DOFs.
    with pytest.raises(
        SolverError, match=r"1 <= k <= 9, got 10; .* only 9 free DOFs: ask for fewer"
    ):
        ng.eigensolve(op, 10)


def test_bad_solver_and_factorization_names(sphere4):
    with pytest.raises(SolverError, match="solver must be one of.*got 'lobpcg'"):
        ng.eigensolve(sphere4, 5, solver="lobpcg")
    with pytest.raises(SolverError, match="factorization must be one of.*got 'mumps'"):
        ng.eigensolve(sphere4, 5, factorization="mumps")
    with pytest.raises(SolverError, match="block_size must satisfy 1 <= block_size <= 2562"):
        ng.eigensolve(sphere4, 5, block_size=0)
    with pytest.raises(SolverError, match="tol must be a number with 0 <= tol < 1"):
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


def test_auto_falls_back_to_arpack_when_the_block_method_fails(sphere4, sphere5):
    # Blocks of 4,000 on 10,242 DOFs (a quarter of n at most: 2,560) leave no room for k + 2
    # blocks in the n - block_size basis vectors the block method may use: it refuses, and
    # "auto" says why and answers with ARPACK.
    spec = ng.eigensolve(sphere5, 6, block_size=4000)
    assert spec.method.startswith("shift-invert Lanczos (ARPACK")
    assert "needs a basis of more than" in spec.info["fallback"]
    reference = ng.eigensolve(sphere5, 6, solver="arpack")
    np.testing.assert_array_equal(spec.eigenvalues, reference.eigenvalues)
    with pytest.raises(SolverError, match="needs a basis of more than"):
        ng.eigensolve(sphere4, 25, solver="block", block_size=1000)


def test_superlu_when_cholespy_is_missing(sphere4, spectra, monkeypatch):
    monkeypatch.setitem(sys.modules, "cholespy", None)  # makes `import cholespy` fail
    spec = ng.eigensolve(sphere4, 25, solver="block")
    assert spec.method == "block shift-invert Lanczos (superlu)"
    reference = spectra["block"]
    mu = _p1_mass_lower_bound(sphere4)
    radius = _eigenvalue_radius(spec, mu) + _eigenvalue_radius(reference, mu)
    np.testing.assert_array_less(np.abs(spec.eigenvalues - reference.eigenvalues[:25]), radius)
    with pytest.raises(SolverError, match="cholespy is not installed.*factorization='superlu'"):
        ng.eigensolve(sphere4, 5, factorization="cholespy")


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


@pytest.mark.slow
@pytest.mark.parametrize("factorization", ["cholespy", "superlu"])
def test_indefinite_operator_gets_a_shift_below_its_spectrum(levy4, factorization):
    operator, dense = levy4
    assert dense.eigenvalues[0] < -0.1  # the spurious negative eigenvalue is there to find
    spectrum = ng.eigensolve(operator, 12, factorization=factorization)
    assert spectrum.sigma < spectrum.eigenvalues[0]
    # Both accurate to backward errors ~1e-15 against eigenvalue gaps ~1: agreement to 1e-9.
    assert np.allclose(spectrum.eigenvalues, dense.eigenvalues, rtol=0, atol=1e-9)
    # "auto" takes ARPACK for an operator not known to be semi-definite; the block method,
    # asked for, finds the same eigenpairs from the same shift.
    assert spectrum.method.startswith("shift-invert Lanczos (ARPACK")
    assert "fallback" not in spectrum.info
    block = ng.eigensolve(operator, 12, solver="block", factorization=factorization)
    assert block.method.startswith("block") and block.sigma == spectrum.sigma
    assert np.allclose(block.eigenvalues, dense.eigenvalues, rtol=0, atol=1e-9)


@pytest.mark.slow
def test_default_shift_that_fails_to_factorize_is_replaced():
    # Declared semi-definite (wrongly), the default shift (-2.3 here) comes first; Cholesky
    # refuses it, as Levy's lowest eigenvalue on this jittered grid is about -294, and the next
    # shift, below a Lanczos estimate of the lowest eigenvalue, is taken.
    import dataclasses

    operator = ng.laplacian(ng.rectangle(1.0, 2.0, 30, 60, jitter=0.2), "levy")
    dense = ng.eigensolve(operator, 12, solver="dense")
    mislabelled = dataclasses.replace(operator, semidefinite=True)
    spectrum = ng.eigensolve(mislabelled, 12, factorization="cholespy")
    assert spectrum.info["shift_attempts"] == 2
    assert np.allclose(spectrum.eigenvalues, dense.eigenvalues, rtol=0, atol=1e-9)


def test_auto_solves_densely_only_where_a_krylov_basis_would_not_fit():
    # icosphere(3), 642 DOFs: a Krylov basis for k = 20 fits in half the space, one for k = 60
    # does not.
    op = ng.laplacian(ng.icosphere(3), "fem_linear")
    assert not ng.eigensolve(op, k=20).method.startswith("dense")
    assert ng.eigensolve(op, k=60).method == "dense (LAPACK)"


def test_small_k_gets_enough_block_steps():
    # k = 3 on "3holes" converges in 12 block steps, one more than 8 (k + p) / p would allow:
    # the block method, asked for, must not give up on small k.
    mesh = ng.load_mesh(shared_path("models", "closed", "3holes.off"))
    spec = ng.eigensolve(ng.laplacian(mesh, "fem_linear"), 3, solver="block")
    assert spec.method.startswith("block") and "fallback" not in spec.info
    assert spec.residuals.max() <= 10 * eigen.BACKWARD_ERROR


def test_spectrum_is_read_only(spectra):
    import dataclasses

    spec = spectra["block"]
    for name in ("eigenvalues", "eigenvectors", "residuals"):
        array = getattr(spec, name)
        with pytest.raises(ValueError, match="read-only"):
            array[...] = 0.0
    with pytest.raises(TypeError):
        spec.info["n_solves"] = 0
    with pytest.raises(dataclasses.FrozenInstanceError):
        spec.eigenvalues = np.zeros(spec.k)


def test_spectrum_built_from_writable_arrays_leaves_them_writable(spectra):
    # A Spectrum made by hand (a cache, a reordering) holds read-only views; the caller's own
    # arrays keep their flags.
    spec = spectra["block"]
    values = spec.eigenvalues.copy()
    rebuilt = ng.Spectrum(spec.operator, values, spec.eigenvectors, spec.residuals, spec.method)
    assert values.flags.writeable and not rebuilt.eigenvalues.flags.writeable
    np.testing.assert_array_equal(rebuilt.eigenvalues, spec.eigenvalues)
    assert dict(rebuilt.info) == {} and rebuilt.sigma == 0.0
