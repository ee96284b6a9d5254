"""The correctness study (Reuter et al. 2009, Section 3): exact solutions, the error, the bounds."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

import nodalgraph as ng
from nodalgraph.validation import (
    Case,
    ExactCylinder,
    ExactRectangle,
    ExactSphere,
    eigenvalue_errors,
    error_rows,
    l2_mass,
    markdown_table,
    projection_errors,
    ranking_rows,
    rectangle_mesh,
    run_study,
    score,
    sphere_mesh,
)
from nodalgraph.validation.meshes import cylinder_mesh

EPS = np.finfo(float).eps

# ---------------------------------------------------------------------------------------------
# Exact solutions
# ---------------------------------------------------------------------------------------------


def _rectangle_quadrature(a, b, n):
    """Tensor Gauss-Legendre rule with n x 2n nodes on [0, a] x [0, b]."""
    x, wx = np.polynomial.legendre.leggauss(n)
    y, wy = np.polynomial.legendre.leggauss(2 * n)
    x, wx = 0.5 * a * (x + 1), 0.5 * a * wx
    y, wy = 0.5 * b * (y + 1), 0.5 * b * wy
    xx, yy = np.meshgrid(x, y, indexing="ij")
    return np.column_stack([xx.ravel(), yy.ravel()]), np.outer(wx, wy).ravel()


@pytest.mark.parametrize("boundary", ["neumann", "dirichlet"])
def test_rectangle_basis_orthonormal_under_quadrature(boundary):
    exact = ExactRectangle(1.0, 2.0, boundary)
    modes = exact.modes(200)
    # 200 modes reach m <= 13, n <= 26; Gauss-Legendre with 64 x 128 nodes integrates the
    # products (trigonometric degree <= 2 * 26 pi / 2 per unit) to rounding error.
    points, weights = _rectangle_quadrature(1.0, 2.0, 64)
    values = exact.eigenfunctions(np.column_stack([points, np.zeros(len(points))]), modes)
    gram = values.T @ (weights[:, None] * values)
    assert np.abs(gram - np.eye(modes.n_modes)).max() < 1e-11


def test_cylinder_basis_orthonormal_on_the_shell():
    exact = ExactCylinder(np.pi, 2.0, "dirichlet")
    modes = exact.modes(120)
    points, weights = _rectangle_quadrature(np.pi, 2.0, 64)
    # The map is an isometry: the area element of the shell is dx dy.
    values = exact.eigenfunctions(exact.embed(points), modes)
    gram = values.T @ (weights[:, None] * values)
    assert np.abs(gram - np.eye(modes.n_modes)).max() < 1e-11


def test_sphere_basis_orthonormal_under_quadrature():
    exact = ExactSphere()
    modes = exact.modes(200)  # degrees l <= 14
    # Gauss-Legendre in z = cos(theta) with 40 nodes is exact for polynomials of degree 79 >= 28
    # in z; the trapezoid rule with 64 angles is exact for trigonometric degree < 64 in phi.
    z, wz = np.polynomial.legendre.leggauss(40)
    phi = 2 * np.pi * np.arange(64) / 64
    zz, pp = np.meshgrid(z, phi, indexing="ij")
    s = np.sqrt(1 - zz**2)
    points = np.column_stack([(s * np.cos(pp)).ravel(), (s * np.sin(pp)).ravel(), zz.ravel()])
    weights = np.outer(wz, np.full(64, 2 * np.pi / 64)).ravel()
    values = exact.eigenfunctions(points, modes)
    gram = values.T @ (weights[:, None] * values)
    assert np.abs(gram - np.eye(modes.n_modes)).max() < 1e-11


def test_sphere_eigenvalues_and_multiplicities():
    modes = ExactSphere().modes(200)
    sizes = [s.stop - s.start for s in modes.eigenspace_slices()]
    assert sizes == [2 * d + 1 for d in range(15)]  # 14^2 = 196 < 200 <= 225 = 15^2
    ls = np.repeat(np.arange(15), 2 * np.arange(15) + 1)
    assert np.array_equal(modes.eigenvalues, ls * (ls + 1.0))
    assert np.array_equal(ExactSphere().eigenvalues(5), [0, 2, 2, 2, 6])


@pytest.mark.parametrize(
    ("a", "b", "boundary"),
    [(1.0, 2.0, "neumann"), (1.0, 2.0, "dirichlet"), (1.0, np.sqrt(2.0), "neumann")],
)
def test_rectangle_enumeration_matches_brute_force(a, b, boundary):
    first = 1 if boundary == "dirichlet" else 0
    m, n = np.meshgrid(np.arange(first, 80), np.arange(first, 80), indexing="ij")
    brute = np.sort((np.pi**2 * ((m / a) ** 2 + (n / b) ** 2)).ravel())
    modes = ExactRectangle(a, b, boundary).modes(300)
    assert np.allclose(modes.eigenvalues, brute[: modes.n_modes], rtol=1e-14)
    # The cut is at the end of an eigenspace: the next eigenvalue is strictly larger.
    assert brute[modes.n_modes] > modes.eigenvalues[-1] * (1 + 1e-9)
    assert modes.n_modes >= 300


def test_rectangle_ties_are_one_eigenspace():
    # a = 1, b = 2: lambda / pi^2 = m^2 + n^2 / 4, so (1, 0) and (0, 2) share lambda = pi^2.
    modes = ExactRectangle(1.0, 2.0).modes(3)
    assert modes.n_modes == 4  # the 3rd eigenvalue pi^2 is double: its copy is kept
    assert modes.labels.tolist() == [[0, 0], [0, 1], [0, 2], [1, 0]]
    assert modes.eigenspace.tolist() == [0, 1, 2, 2]
    dirichlet = ExactRectangle(1.0, 2.0, "dirichlet").modes(1)
    assert dirichlet.labels.tolist() == [[1, 1]]
    assert np.isclose(dirichlet.eigenvalues[0], np.pi**2 * 1.25)


@pytest.mark.parametrize(
    "exact",
    [ExactRectangle(1.0, 2.0), ExactRectangle(1.0, 2.0, "dirichlet"), ExactCylinder()],
    ids=["rectangle-neumann", "rectangle-dirichlet", "cylinder"],
)
def test_rectangle_eigenfunctions_satisfy_the_laplace_equation(exact):
    """-(psi_xx + psi_yy) = lambda psi by central differences in the (x, y) of the rectangle.

    On the cylinder the points are mapped onto the shell by `embed` and back by the solution:
    the map is an isometry, so the shell's Laplace-Beltrami operator is psi_xx + psi_yy there.
    Bound: truncation h^2 / 12 (|psi_xxxx| + |psi_yyyy|) <= h^2 lambda^2 / 12 max|psi| for these
    trigonometric products; rounding 4 eps max|psi| / h^2 per direction, times (1 + |grad psi|
    |x|) for the round trip through the shell; a factor 2 of margin.
    """
    rng = np.random.default_rng(1)
    modes = exact.modes(60)
    xy = rng.uniform([0.1, 0.1], [exact.a - 0.1, exact.b - 0.1], (40, 2))

    def values(points):
        if isinstance(exact, ExactCylinder):
            return exact.eigenfunctions(exact.embed(points), modes)
        return exact.eigenfunctions(np.column_stack([points, np.zeros(len(points))]), modes)

    h = 1e-3
    laplace = -4 * values(xy)
    for step in ([h, 0], [-h, 0], [0, h], [0, -h]):
        laplace += values(xy + np.array(step))
    laplace /= h**2
    psi = values(xy)
    peak = np.abs(psi).max(axis=0)
    lam = modes.eigenvalues
    rounding = 2 * 4 * EPS / h**2 * (1 + np.sqrt(lam) * max(exact.a, exact.b)) * peak
    bound = 2 * (h**2 * lam**2 / 12) * peak + rounding
    assert np.all(np.abs(laplace + lam * psi).max(axis=0) <= bound)


def test_sphere_eigenfunctions_satisfy_the_laplace_equation():
    """-Laplace-Beltrami Y = l (l + 1) Y by central differences in spherical coordinates.

    ``Delta f = f_tt + cot(t) f_t + f_pp / sin(t)^2``. Along a meridian or a parallel a spherical
    harmonic of degree l is a trigonometric polynomial of degree <= l, so by Bernstein's
    inequality its j-th derivative is at most l^j M with M = max|Y| <= sqrt(2 (2l + 1) / (4 pi))
    (the addition theorem). Truncation: h^2 / 12 l^4 M (1 + 1/sin^2) + h^2 / 6 l^3 M |cot|;
    rounding ~ 4 eps M (2 + 1/sin^2) / h^2; a factor 2 of margin.
    """
    exact = ExactSphere()
    modes = exact.modes(100)
    rng = np.random.default_rng(2)
    theta = rng.uniform(0.5, np.pi - 0.5, 40)
    phi = rng.uniform(-np.pi, np.pi, 40)

    def values(t, p):
        points = np.column_stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)])
        return exact.eigenfunctions(points, modes)

    h = 1e-3
    y = values(theta, phi)
    y_tt = (values(theta + h, phi) - 2 * y + values(theta - h, phi)) / h**2
    y_t = (values(theta + h, phi) - values(theta - h, phi)) / (2 * h)
    y_pp = (values(theta, phi + h) - 2 * y + values(theta, phi - h)) / h**2
    sin, cot = np.sin(theta)[:, None], (np.cos(theta) / np.sin(theta))[:, None]
    laplace = y_tt + cot * y_t + y_pp / sin**2
    degree = modes.labels[:, 0][None, :]
    peak = np.sqrt(2 * (2 * degree + 1) / (4 * np.pi))
    bound = 2 * (
        h**2 / 12 * degree**4 * peak * (1 + 1 / sin**2)
        + h**2 / 6 * degree**3 * peak * np.abs(cot)
        + 4 * EPS * peak * (2 + 1 / sin**2) / h**2
    )
    assert np.all(np.abs(laplace + modes.eigenvalues * y) <= bound)
    assert np.all(np.abs(y) <= peak)


# ---------------------------------------------------------------------------------------------
# The error itself
# ---------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def jittered_rectangle():
    return rectangle_mesh("jittered", 1.0, 2.0, 1000)


@pytest.mark.parametrize("kind", ["fem_linear", "fem_cubic"])
def test_exact_eigenfunctions_have_zero_error(jittered_rectangle, kind):
    op = ng.laplacian(jittered_rectangle, kind)
    exact = ExactRectangle(1.0, 2.0)
    modes = exact.modes(120)
    sampled = exact.eigenfunctions(op.dof_positions, modes)
    # Mix each eigenspace with a random rotation, flip signs, rescale: none of it may matter.
    rng = np.random.default_rng(0)
    for space in modes.eigenspace_slices():
        size = space.stop - space.start
        rotation = np.linalg.qr(rng.standard_normal((size, size)))[0]
        sampled[:, space] = sampled[:, space] @ rotation
    sampled *= rng.choice([-3.0, 0.5], modes.n_modes)
    errors = projection_errors(sampled[:, :120], op.dof_positions, l2_mass(op), exact)
    assert errors.max() <= 1e-12


def test_function_in_the_wrong_eigenspace_has_error_one(jittered_rectangle):
    op = ng.laplacian(jittered_rectangle, "fem_linear")
    mass = op.mass
    exact = ExactRectangle(1.0, 2.0)
    modes = exact.modes(40)
    sampled = exact.eigenfunctions(op.dof_positions, modes)
    # Put at each index the next eigenspace's first function, made B-orthogonal to the sampled
    # eigenspace of that index: its projection is then 0 and its error exactly 1.
    vectors = np.empty((op.n_dofs, 40))
    slices = modes.eigenspace_slices()
    for here, there in zip(slices[:-1], slices[1:], strict=False):
        q = sampled[:, here]
        f = sampled[:, there.start]
        f = f - q @ np.linalg.solve(q.T @ (mass @ q), q.T @ (mass @ f))
        vectors[:, here.start : min(here.stop, 40)] = f[:, None]
    errors = projection_errors(vectors[:, : slices[-2].stop], op.dof_positions, mass, exact)
    assert np.abs(errors - 1.0).max() <= 1e-12


def test_best_match_finds_eigenfunctions_in_the_wrong_order(jittered_rectangle):
    op = ng.laplacian(jittered_rectangle, "fem_linear")
    exact = ExactRectangle(1.0, 2.0)
    sampled = exact.eigenfunctions(op.dof_positions, exact.modes(30))[:, :30]
    # Indices 7 and 8 (0-based 6, 7) hold (0, 3) and (1, 3): simple eigenvalues 2.25 and 3.25 pi^2.
    swapped = sampled[:, [0, 1, 2, 3, 4, 5, 7, 6, *range(8, 30)]]
    same_index = projection_errors(swapped, op.dof_positions, op.mass, exact)
    best = ng.validation.best_match_errors(swapped, op.dof_positions, op.mass, exact)
    # Different exact modes are orthogonal up to the P1 quadrature error O(h^2 lambda) ~ 1e-2,
    # so the swapped ones score ~1; the nearest eigenspace is found to the rounding of
    # sqrt(1 - c^T G^-1 c), i.e. sqrt(eps) ~ 1.5e-8 (1e-7 with margin).
    assert np.all(same_index[[6, 7]] > 0.99)
    assert np.delete(same_index, [6, 7]).max() <= 1e-12
    assert best.max() <= 1e-7


def test_error_is_an_integral_of_the_interpolant():
    """On the P1 mass, the error of a sampled function is the L2 distance of its interpolant.

    For g = psi_1 + psi_5 (two exact modes of different eigenspaces), scored at the index of
    psi_1: the projection keeps the psi_1 part up to the quadrature error of P1 inner products,
    so the error is ~ |psi_5| / |g| = 1 / sqrt(2); the P1 mass integrates products of sampled
    smooth functions with relative error O(h^2 lambda) (h ~ 0.05, lambda_5 ~ 12: ~ 0.03).
    """
    mesh = rectangle_mesh("uniform", 1.0, 2.0, 1000)
    op = ng.laplacian(mesh, "fem_linear")
    exact = ExactRectangle(1.0, 2.0)
    sampled = exact.eigenfunctions(op.dof_positions, exact.modes(6))
    g = sampled[:, 1] + sampled[:, 5]
    vectors = np.column_stack([sampled[:, 0], g])
    errors = projection_errors(vectors, op.dof_positions, op.mass, exact)
    assert errors[0] <= 1e-12
    assert abs(errors[1] - 1 / np.sqrt(2)) < 0.03


def test_eigenvalue_errors_are_relative():
    exact = ExactSphere()
    computed = np.array([1e-9, 2.2, 2.0, 1.8])
    assert np.allclose(eigenvalue_errors(computed, exact), [1e-9, 0.1, 0.0, 0.1])


def test_bad_inputs_raise_operator_error(jittered_rectangle):
    op = ng.laplacian(jittered_rectangle, "fem_linear")
    exact = ExactRectangle()
    good = np.ones((op.n_dofs, 1))
    with pytest.raises(ng.OperatorError, match="dof_positions"):
        projection_errors(good, op.dof_positions[:-1], op.mass, exact)
    with pytest.raises(ng.OperatorError, match="mass must be"):
        projection_errors(good, op.dof_positions, sp.eye(3), exact)
    with pytest.raises(ng.OperatorError, match="zero B-norm"):
        projection_errors(np.zeros((op.n_dofs, 1)), op.dof_positions, op.mass, exact)
    with pytest.raises(ng.OperatorError, match="ExactSolution"):
        projection_errors(good, op.dof_positions, op.mass, "rectangle")
    with pytest.raises(ng.OperatorError, match="inner_product"):
        score(ng.eigensolve(op, 2), exact, inner_product="euclid")
    with pytest.raises(ng.OperatorError, match="boundary"):
        ExactRectangle(1.0, 2.0, "robin")
    with pytest.raises(ng.OperatorError, match="positive integer"):
        exact.modes(0)
    with pytest.raises(ng.OperatorError, match=r"\(n, 3\)"):
        exact.eigenfunctions(np.zeros((4, 2)), exact.modes(2))
    with pytest.raises(ng.OperatorError, match="spectrum must be a Spectrum"):
        score(op, exact)
    with pytest.raises(ng.OperatorError, match="sides a, b must be positive"):
        ExactRectangle("1", 2.0)
    case = Case("flat", "rectangle", "uniform", jittered_rectangle, exact, "neumann")
    with pytest.raises(ng.OperatorError, match="k must be a positive integer"):
        run_study([case], ["fem_linear"], k=0, refine=False)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda: rectangle_mesh("uniform", n_vertices="1000"), "n_vertices must be an integer"),
        (lambda: rectangle_mesh("uniform", n_vertices=8), "at least 16"),
        (lambda: rectangle_mesh("uniform", a=-1.0), "side a must be a positive number"),
        (lambda: rectangle_mesh("hexagonal"), "layout must be one of"),
        (lambda: sphere_mesh("1000"), "n_vertices must be an integer"),
    ],
)
def test_bad_mesh_arguments_raise_mesh_error(call, message):
    with pytest.raises(ng.MeshError, match=message):
        call()


# ---------------------------------------------------------------------------------------------
# Test meshes
# ---------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "layout", ["uniform", "jittered", "jittered_grid", "graded", "equilateral"]
)
def test_rectangle_meshes_cover_the_rectangle(layout):
    mesh = rectangle_mesh(layout, 1.0, 2.0, 1000)
    assert 900 <= mesh.n_vertices <= 1150
    assert np.isclose(mesh.face_areas.sum(), 2.0, rtol=1e-12)
    assert len(mesh.boundary_loops) == 1 and mesh.euler_characteristic == 1
    lo, hi = mesh.vertices.min(axis=0), mesh.vertices.max(axis=0)
    assert np.allclose(lo[:2], 0) and np.allclose(hi[:2], [1, 2])


def test_equilateral_layout_has_near_equilateral_triangles():
    mesh = rectangle_mesh("equilateral", 1.0, 2.0, 1000)
    edges = np.linalg.norm(
        mesh.vertices[mesh.faces] - mesh.vertices[np.roll(mesh.faces, 1, axis=1)], axis=2
    )
    ratio = edges.max(axis=1) / edges.min(axis=1)
    interior = np.all(
        (mesh.vertices[mesh.faces][:, :, 0] > 1e-12)
        & (mesh.vertices[mesh.faces][:, :, 0] < 1 - 1e-12),
        axis=1,
    )
    # 1,000 vertices give spacing h = 1/21 along x and 48 rows v = 2/48 apart, against the
    # equilateral sqrt(3) h / 2 (1% off): the slanted sides sqrt(h^2/4 + v^2) exceed h by a
    # factor 1.0078, the largest ratio; the half triangles on the sides x = 0 and x = a are
    # right triangles (left out).
    assert ratio[interior].max() < 1.01


def test_cylinder_mesh_is_isometric_to_the_rectangle():
    flat = rectangle_mesh("graded", np.pi, 2 * np.pi, 500)
    curved = cylinder_mesh("graded", np.pi, 2 * np.pi, 500)
    assert np.array_equal(flat.faces, curved.faces)
    assert np.allclose(np.hypot(curved.vertices[:, 0], curved.vertices[:, 2]), 1.0)
    # Chords are shorter than arcs, so the flat triangles of the shell lose area at O(h^2).
    assert curved.face_areas.sum() < flat.face_areas.sum() < curved.face_areas.sum() * 1.01
    back = ExactCylinder().parameters(curved.vertices)
    assert np.allclose(np.column_stack(back), flat.vertices[:, :2], atol=1e-12)


def test_sphere_mesh_is_geodesic_with_about_1000_vertices():
    mesh = sphere_mesh(1000)
    assert mesh.n_vertices == 1002 and mesh.is_closed and mesh.genus == 0
    assert np.allclose(np.linalg.norm(mesh.vertices, axis=1), 1.0)


# ---------------------------------------------------------------------------------------------
# The paper's findings, as bounds (issue 3): 200 eigenfunctions, median over indices 101-200
# ---------------------------------------------------------------------------------------------

#: Every vertex-based operator; belkin is defined on closed meshes only and joins on the sphere.
LINEAR_ON_BOUNDED = (
    "graph",
    "pinkall_polthier",
    "desbrun",
    "meyer",
    "levy",
    "levy_vallet",
    "fem_linear",
    "fem_linear_lumped",
)


def _median_101_200(result):
    assert result is not None and result.score is not None, result and result.note
    return float(np.median(result.score.eigenfunction_errors[100:200]))


@pytest.fixture(scope="module")
def rectangle_study():
    """The jittered ~1,000-vertex rectangle a=1, b=2, Neumann; linear operators also 9x refined."""
    case = Case(
        "rectangle, jittered",
        "rectangle",
        "jittered",
        rectangle_mesh("jittered", 1.0, 2.0, 1000),
        ExactRectangle(1.0, 2.0),
        "neumann",
    )
    return run_study([case], ["fem_cubic", "fem_cubic_lumped", *LINEAR_ON_BOUNDED], k=200)


@pytest.fixture(scope="module")
def sphere_study():
    case = Case("sphere", "sphere", "geodesic", sphere_mesh(1000), ExactSphere(), "neumann")
    return run_study([case], ["fem_cubic", "belkin", *LINEAR_ON_BOUNDED], k=200, refine=False)


@pytest.mark.slow
def test_rectangle_cubic_fem_below_0_005(rectangle_study):
    assert _median_101_200(rectangle_study.find("rectangle, jittered", "fem_cubic")) < 0.005


@pytest.mark.slow
def test_rectangle_lumped_cubic_fem_below_0_1(rectangle_study):
    assert _median_101_200(rectangle_study.find("rectangle, jittered", "fem_cubic_lumped")) < 0.1


@pytest.mark.slow
def test_rectangle_linear_fem_below_0_8(rectangle_study):
    assert _median_101_200(rectangle_study.find("rectangle, jittered", "fem_linear")) < 0.8


def test_linear_fem_on_right_triangle_grids_is_accurate_but_out_of_order():
    """Why the bound needs an isotropic mesh: on a right-triangle grid, linear FEM's eigenvalue
    error depends on the direction of the wave (15-20% at indices 101-200, against exact gaps
    of ~0.5%), so the i-th computed eigenfunction is a good approximation of another exact
    eigenfunction than the i-th: the paper's error (same index) saturates near 1 while the error
    to the best-matching exact eigenspace stays small (measured 0.046)."""
    case = Case(
        "rectangle, uniform",
        "rectangle",
        "uniform",
        rectangle_mesh("uniform", 1.0, 2.0, 1000),
        ExactRectangle(1.0, 2.0),
        "neumann",
    )
    study = run_study([case], ["fem_linear"], k=200, refine=False)
    result = study.find("rectangle, uniform", "fem_linear")
    assert _median_101_200(result) > 0.8
    assert np.median(result.score.best_match_errors[100:200]) < 0.1


@pytest.mark.slow
def test_rectangle_cubic_fem_beats_every_linear_method_after_refinement(rectangle_study):
    cubic = _median_101_200(rectangle_study.find("rectangle, jittered", "fem_cubic"))
    for kind in LINEAR_ON_BOUNDED:
        refined = rectangle_study.find("rectangle, jittered", kind, refined=True)
        assert (
            refined.score.n_dofs
            == rectangle_study.find("rectangle, jittered", "fem_cubic").score.n_dofs
        )  # the 9x refinement has exactly the P3 DOFs
        assert cubic < _median_101_200(refined), kind


@pytest.mark.slow
def test_sphere_cubic_fem_below_0_002_and_every_linear_method(sphere_study):
    cubic = _median_101_200(sphere_study.find("sphere", "fem_cubic"))
    assert cubic < 0.002
    for kind in ("belkin", *LINEAR_ON_BOUNDED):
        assert cubic < _median_101_200(sphere_study.find("sphere", kind)), kind


@pytest.mark.slow
def test_study_table_and_rankings(rectangle_study):
    rows = error_rows(rectangle_study)
    cubic = next(r for r in rows if r.operator == "fem_cubic")
    errors = rectangle_study.find("rectangle, jittered", "fem_cubic").score.eigenfunction_errors
    assert cubic.medians[2] == np.median(errors[100:200])
    assert cubic.to_dict()["median 101-200"] == cubic.medians[2]
    assert cubic.maxima[0] == errors[:50].max()
    assert sum(r.mesh == "9x refined" for r in rows) == len(LINEAR_ON_BOUNDED)
    rankings = ranking_rows(rectangle_study)
    claims = {r.claim: r for r in rankings}
    refined_claim = claims["fem_cubic < every linear method 9x refined"]
    assert all(verdict.startswith("held") for verdict in refined_claim.verdicts)
    assert refined_claim.to_dict()["101-200"] == refined_claim.verdicts[2]
    table = markdown_table(rows)
    assert table.count("\n") == len(rows) + 2 and "| fem_cubic |" in table
    assert rectangle_study.failures == ()


def test_a_failing_run_does_not_stop_the_study():
    # k = 30 on a 12-vertex mesh: the solve of every linear operator fails; Belkin is not built
    # on a mesh with boundary (skipped by design, not a failure); the other case is scored.
    small = Case(
        "tiny",
        "rectangle",
        "uniform",
        rectangle_mesh("uniform", n_vertices=16),
        ExactRectangle(),
        "neumann",
    )
    good = Case(
        "rectangle",
        "rectangle",
        "uniform",
        rectangle_mesh("uniform", n_vertices=200),
        ExactRectangle(),
        "neumann",
    )
    study = run_study([small, good], ["fem_linear", "belkin"], k=30, refine=False)
    (failure,) = study.failures
    assert failure.item == "fem_linear on the tiny" and failure.error.startswith("SolverError")
    assert study.find("rectangle", "fem_linear").score is not None
    assert not study.find("tiny", "belkin").failed
    rows = {(r.case, r.operator): r for r in error_rows(study)}
    assert rows["tiny", "fem_linear"].note.startswith("failed: SolverError")
    assert "failed: SolverError" in markdown_table(error_rows(study))


@pytest.mark.slow
def test_command_writes_figures_and_table(tmp_path):
    from nodalgraph.validation.__main__ import main

    out = tmp_path / "study"
    assert (
        main(
            [
                "--out",
                str(out),
                "--k",
                "30",
                "--vertices",
                "120",
                "--quiet",
                "--kinds",
                "fem_linear",
                "belkin",
            ]
        )
        == 0
    )
    for name in (
        "figure1_curved_rectangle.png",
        "figure2_eigenfunction_24.png",
        "figure3_rectangle.png",
        "figure4_sphere.png",
        "errors_cylinder_graded.png",
    ):
        assert (out / name).stat().st_size > 10_000, name
    table = (out / "table.md").read_text()
    assert "belkin" in table and "closed meshes only" in table
    # fem_linear on 10 meshes and belkin on the sphere, coarse and 9x refined, 30 errors each.
    assert (out / "errors.csv").read_text().count("\n") == 1 + 30 * 2 * (10 + 1)
