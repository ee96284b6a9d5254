"""Every argument of `eigensolve`, valid or not, as a careless or hostile caller passes it.

The property for each: either a valid spectrum, equal to a reference solve within the eigenvalue
radius its residuals certify (Kahan's theorem for the pencil, see tests/test_eigen.py), or an
`ng.SolverError` whose message names the argument; never another exception or a crash. NumPy
scalar types are drawn alongside Python's (``np.uint8(3)`` once corrupted ARPACK's workspace).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_eigen import _eigenvalue_radius, _p1_mass_lower_bound

import nodalgraph as ng

INTEGER_TYPES = (
    int,
    np.int8,
    np.int16,
    np.int32,
    np.int64,
    np.uint8,
    np.uint16,
    np.uint32,
    np.uint64,
    np.intp,
)
FLOAT_TYPES = (float, np.float16, np.float32, np.float64, np.longdouble)


@pytest.fixture(scope="module")
def small():
    """icosphere(3): 642 DOFs, and every eigenvalue by LAPACK."""
    operator = ng.laplacian(ng.icosphere(3), "fem_linear")
    return operator, ng.eigensolve(operator, operator.n_dofs, solver="dense")


def _integers(low: int, high: int):
    """Integers in [low, high] as Python ints and as every NumPy integer type that holds them."""

    def cast(pair):
        kind, value = pair
        info = np.iinfo(kind) if kind is not int else None
        if info is not None and not info.min <= value <= info.max:
            return value
        return kind(value)

    return st.tuples(st.sampled_from(INTEGER_TYPES), st.integers(low, high)).map(cast)


def _not_integers():
    return st.one_of(
        st.booleans(),
        st.sampled_from([np.True_, np.False_]),
        st.floats(allow_nan=True, allow_infinity=True),
        st.sampled_from([np.float32(3.0), np.float64(2.0), 3.0 + 0j]),
        st.text(max_size=4),
        st.sampled_from([[3], (3,), b"3", object()]),
    )


def _not_reals():
    return st.one_of(
        st.booleans(),
        st.text(max_size=4),
        st.sampled_from([[0.0], (0.0,), b"0", object(), 1j, np.complex128(1.0)]),
    )


def _reals(low: float, high: float):
    return st.tuples(
        st.sampled_from(FLOAT_TYPES), st.floats(low, high, allow_nan=False, allow_infinity=False)
    ).map(lambda pair: pair[0](pair[1]))


def _check_valid(spectrum, reference, k):
    """The spectrum meets the contract and agrees with the dense reference."""
    assert spectrum.eigenvalues.shape == (k,)
    assert spectrum.eigenvectors.shape == (reference.operator.n_dofs, k)
    mass = reference.operator.mass
    gram = spectrum.eigenvectors.T @ (mass @ spectrum.eigenvectors)
    np.testing.assert_allclose(gram, np.eye(k), atol=1e-10)
    mu = _p1_mass_lower_bound(reference.operator)
    radius = _eigenvalue_radius(spectrum, mu) + _eigenvalue_radius(reference, mu)
    np.testing.assert_array_less(
        np.abs(spectrum.eigenvalues - reference.eigenvalues[:k]), radius + 1e-300
    )


def _solve_or_error(name, **arguments):
    """The spectrum, or None after an `ng.SolverError` that names `name`."""
    try:
        return ng.eigensolve(**arguments)
    except ng.SolverError as exc:
        assert name in str(exc), str(exc)
        return None


@settings(suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(k=st.one_of(_integers(-700, 700), _not_integers()))
def test_k(small, k):
    operator, reference = small
    spectrum = _solve_or_error("k", operator=operator, k=k)
    if spectrum is not None:
        assert not isinstance(k, (bool, np.bool_, float, np.floating, str))
        _check_valid(spectrum, reference, int(k))
    else:
        assert not (isinstance(k, (int, np.integer)) and not isinstance(k, bool) and 1 <= k <= 642)


@settings(suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    name=st.sampled_from(["block_size", "maxiter"]),
    value=st.one_of(st.none(), _integers(-20, 700), _not_integers()),
    solver=st.sampled_from(["auto", "block", "arpack"]),
)
def test_block_size_and_maxiter(small, name, value, solver):
    operator, reference = small
    # k = 5 on 642 DOFs: the iterative paths, where these arguments count.
    try:
        spectrum = ng.eigensolve(operator, 5, solver=solver, **{name: value})
    except ng.SolverError as exc:
        message = str(exc)
        # A valid value may still leave a path without room or convergence: it says so.
        assert name in message or "did not converge" in message or "basis" in message, message
        return
    assert value is None or not isinstance(value, (bool, np.bool_, float, np.floating, str))
    _check_valid(spectrum, reference, 5)


@settings(suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    sigma=st.one_of(
        st.none(),
        _reals(-1e4, 1.0),
        st.floats(allow_nan=True, allow_infinity=True),
        _integers(-1000, 10),
        _not_reals(),
    ),
    solver=st.sampled_from(["auto", "block", "arpack"]),
)
def test_sigma(small, sigma, solver):
    operator, reference = small
    spectrum = _solve_or_error("sigma", operator=operator, k=5, sigma=sigma, solver=solver)
    if spectrum is not None:
        _check_valid(spectrum, reference, 5)
        assert sigma is None or spectrum.sigma == float(sigma)
        assert spectrum.sigma < spectrum.eigenvalues[0]


@settings(suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    tol=st.one_of(
        st.just(0),
        _reals(0.0, 1e-10),
        st.floats(allow_nan=True, allow_infinity=True),
        _not_reals(),
    ),
    solver=st.sampled_from(["auto", "block", "arpack"]),
)
def test_tol(small, tol, solver):
    operator, reference = small
    spectrum = _solve_or_error("tol", operator=operator, k=5, tol=tol, solver=solver)
    if spectrum is not None:
        assert 0 <= float(tol) < 1
        _check_valid(spectrum, reference, 5)


@settings(suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(tol=_reals(1e-10, 0.999), solver=st.sampled_from(["block", "arpack"]))
def test_loose_tol_reports_its_backward_errors(small, tol, solver):
    # A loose tolerance may give inaccurate pairs, but never hides how inaccurate: the
    # residuals are the true backward errors of what is returned.
    operator, _ = small
    try:
        spectrum = ng.eigensolve(operator, 5, tol=tol, solver=solver)
    except ng.SolverError as exc:
        assert "converge" in str(exc) or "backward error" in str(exc), str(exc)
        return
    a, b, y = operator.stiffness, operator.mass, spectrum.eigenvectors
    residual = a @ y - (b @ y) * spectrum.eigenvalues
    norms = np.abs(a).sum(axis=0).max() + np.abs(spectrum.eigenvalues) * np.abs(b).sum(axis=0).max()
    errors = np.linalg.norm(residual, axis=0) / (norms * np.linalg.norm(y, axis=0))
    np.testing.assert_allclose(spectrum.residuals, errors, rtol=1e-6, atol=1e-15)


@settings(suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    name=st.sampled_from(["solver", "factorization"]),
    value=st.one_of(
        st.sampled_from(["auto", "block", "arpack", "cholespy", "superlu", "dense"]),
        st.text(max_size=8),
        st.sampled_from([None, 1, b"auto", ["auto"], np.str_("auto")]),
    ),
)
def test_solver_and_factorization(small, name, value):
    operator, reference = small
    spectrum = _solve_or_error(name, operator=operator, k=5, **{name: value})
    if spectrum is not None:
        _check_valid(spectrum, reference, 5)


@pytest.mark.parametrize(
    "operator",
    [None, np.eye(3), "fem_linear", ng.icosphere(1), 3],
    ids=["None", "array", "str", "Mesh", "int"],
)
def test_not_an_operator(operator):
    with pytest.raises(ng.SolverError, match="operator must be a nodalgraph Operator"):
        ng.eigensolve(operator, 3)


def test_numpy_small_integer_types_give_the_python_int_result(small):
    # The audit's cases: np.uint8(3) aborted Python inside ARPACK, np.int8(3) gave "negative
    # dimensions". Now each is the same solve as k=3, to the bit.
    operator, _ = small
    expected = ng.eigensolve(operator, 3, solver="arpack")
    for kind in (np.uint8, np.int8, np.uint16, np.int16):
        spectrum = ng.eigensolve(operator, kind(3), solver="arpack")
        np.testing.assert_array_equal(spectrum.eigenvalues, expected.eigenvalues)
        np.testing.assert_array_equal(spectrum.eigenvectors, expected.eigenvectors)


@pytest.mark.parametrize(
    ("sigma", "match"),
    [
        ("x", r"sigma must be a real number, got 'x' \(str\)"),
        (-1e300, r"sigma=-1e\+300 is farther from zero than the scale of the spectrum"),
        (float("nan"), "sigma must be finite, got nan"),
        (float("inf"), "sigma must be finite, got inf"),
    ],
)
def test_audit_sigma_cases(small, sigma, match):
    with pytest.raises(ng.SolverError, match=match):
        ng.eigensolve(small[0], 5, sigma=sigma)


@pytest.mark.parametrize(
    ("tol", "match"),
    [
        ("x", r"tol must be a real number, got 'x' \(str\)"),
        (float("nan"), "tol must be finite"),
        (-1e-3, "tol must be a number with 0 <= tol < 1"),
        (1.0, "tol must be a number with 0 <= tol < 1"),
    ],
)
def test_audit_tol_cases(small, tol, match):
    with pytest.raises(ng.SolverError, match=match):
        ng.eigensolve(small[0], 5, tol=tol)


def test_audit_maxiter_beyond_arpacks_integers_is_refused(small):
    with pytest.raises(ng.SolverError, match=r"maxiter must satisfy 1 <= maxiter <= 2147483647"):
        ng.eigensolve(small[0], 6, solver="arpack", maxiter=10**12)


def test_non_finite_operator_is_refused(small):
    import dataclasses

    operator = small[0]
    stiffness = operator.stiffness.copy()
    stiffness.data[0] = np.inf
    broken = dataclasses.replace(operator, stiffness=stiffness)
    with pytest.raises(ng.SolverError, match="stiffness has non-finite entries"):
        ng.eigensolve(broken, 5)


@pytest.mark.parametrize("scale", [1e80, 1e-60, 1e150, 1e-150])
@pytest.mark.parametrize("solver", ["dense", "block", "arpack"])
def test_extremely_scaled_pencils_are_solved(small, scale, solver):
    # A mesh scaled by s leaves the P1 stiffness alone and scales the mass by s^2: the
    # eigenvalues scale by s^-2 and the B-unit eigenvectors by 1/s. The mass is scaled here
    # directly (up to 1e300 and down to 1e-300), so that the solver's own scaling is tested.
    import dataclasses

    operator, _ = small
    scaled = dataclasses.replace(operator, mass=operator.mass * scale**2)
    unit = ng.eigensolve(operator, 10, solver=solver)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no overflow or underflow on the way
        spectrum = ng.eigensolve(scaled, 10, solver=solver)
    radius = _eigenvalue_radius(unit, _p1_mass_lower_bound(operator))
    np.testing.assert_array_less(np.abs(spectrum.eigenvalues * scale**2 - unit.eigenvalues), radius)
    # B-orthonormal for the scaled mass (the vectors of a multiplet are any basis of it, so
    # they are not compared one by one), and backward errors at the unscaled level.
    vectors = spectrum.eigenvectors * scale
    np.testing.assert_allclose(vectors.T @ (operator.mass @ vectors), np.eye(10), atol=1e-10)
    assert spectrum.residuals.max() <= 10 * max(unit.residuals.max(), ng.eigen.BACKWARD_ERROR)


@pytest.mark.parametrize("scale", [1e80, 1e-60])
def test_extremely_scaled_meshes_are_solved_or_refused_clearly(scale):
    # ng.Mesh(vertices * s, faces): the operator is built by another stage; where its matrices
    # are finite the spectrum is the unit one times s^-2, else the solver names the defect.
    mesh = ng.icosphere(2)
    unit = ng.eigensolve(ng.laplacian(mesh, "fem_linear"), 10)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            operator = ng.laplacian(ng.Mesh(mesh.vertices * scale, mesh.faces), "fem_linear")
        except ng.NodalGraphError:
            return  # refused before the solver
    finite = all(np.isfinite(m.data).all() for m in (operator.stiffness, operator.mass))
    if not finite:
        with pytest.raises(ng.SolverError, match="non-finite entries"):
            ng.eigensolve(operator, 10)
        return
    spectrum = ng.eigensolve(operator, 10)
    np.testing.assert_allclose(spectrum.eigenvalues[1:] * scale**2, unit.eigenvalues[1:], rtol=1e-8)
