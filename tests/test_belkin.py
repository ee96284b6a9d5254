"""Belkin, Sun and Wang 2008 heat-kernel mesh Laplacian.

Tolerances: dense symmetric eigenvalues are exact to ``n eps ||M||`` (backward stability), sums of
m terms to ``m eps`` times the sum of magnitudes; the cut-off drops pairs whose kernel is below
the fraction `cutoff` (1e-8) of its peak, which bounds how much moving a pair across the cut-off
radius can change a row.
"""

import math

import numpy as np
import pytest
import scipy.linalg
import scipy.sparse as sp
from conftest import bumpy_sphere as _bumpy_sphere
from conftest import eigen_tolerance as _eigen_tolerance
from conftest import one_norm as _one_norm
from conftest import shared_path
from scipy.integrate import quad
from scipy.spatial.transform import Rotation
from scipy.special import eval_legendre

import nodalgraph as ng
from nodalgraph.operators import belkin as belkin_module
from nodalgraph.operators.cotangent import barycentric_vertex_areas

EPS = np.finfo(float).eps
SPHERE_DEGREES = np.repeat(np.arange(5), 2 * np.arange(5) + 1)
SPHERE_EXACT = SPHERE_DEGREES * (SPHERE_DEGREES + 1.0)


def _kernel_eigenvalue(degree: int, t: float) -> float:
    """Eigenvalue of the continuous heat-kernel operator -L_t on the unit sphere for Y_l.

    Funk-Hecke: the integral of g(p . w) Y_l(p) over the sphere is 2 pi int g(x) P_l(x) dx Y_l(w),
    and |p - w|^2 = 2 - 2x, so mu_l = (1 / 2t^2) int_{-1}^{1} exp(-(1 - x) / 2t) (1 - P_l(x)) dx.
    """

    def integrand(x):
        return math.exp(-(1.0 - x) / (2.0 * t)) * (1.0 - eval_legendre(degree, x))

    # The integrand lives within ~40 t of x = 1: split there so that quad resolves it.
    split = max(-1.0, 1.0 - 80.0 * t)
    head = quad(integrand, split, 1.0, epsabs=0.0, epsrel=1e-12, limit=200)[0]
    tail = quad(integrand, -1.0, split, epsabs=0.0, epsrel=1e-12, limit=200)[0]
    return (head + tail) / (2.0 * t * t)


def _belkin_by_definition(mesh: ng.Mesh, t: float, f: np.ndarray) -> np.ndarray:
    """Belkin et al.'s (L f)(w), summed face by face and corner by corner over all pairs."""
    kernel_sum = np.zeros(mesh.n_vertices)
    for corner in range(3):
        p = mesh.vertices[mesh.faces[:, corner]]
        squared = ((mesh.vertices[:, None, :] - p[None, :, :]) ** 2).sum(axis=2)
        weights = np.exp(-squared / (4 * t)) * mesh.face_areas[None, :] / 3.0
        difference = f[mesh.faces[:, corner]][None, :] - f[:, None]
        kernel_sum += (weights * difference).sum(axis=1)
    return kernel_sum / (4 * math.pi * t**2)


# --- the matrices --------------------------------------------------------------------------------


def test_matrices_symmetric_psd_constant_null_mass_area():
    mesh = _bumpy_sphere()
    op = ng.laplacian(mesh, "belkin")
    k, d = op.stiffness, op.mass
    assert op.kind == "belkin" and op.boundary == "none" and op.lumped
    assert abs(k - k.T).max() == 0.0
    assert (d - sp.diags(d.diagonal())).count_nonzero() == 0
    assert np.allclose(d.diagonal(), barycentric_vertex_areas(mesh), rtol=0, atol=0)
    assert abs(d.diagonal().sum() - mesh.area) <= 3 * mesh.n_faces * EPS * mesh.area
    norm = _one_norm(k)
    lowest = scipy.linalg.eigvalsh(k.toarray(), subset_by_index=(0, 0))[0]
    assert lowest >= -mesh.n_vertices * EPS * norm
    degree = np.diff(k.indptr).max()
    assert np.abs(k @ np.ones(mesh.n_vertices)).max() <= degree * EPS * norm
    # Off-diagonal entries are minus positive weights.
    off = k - sp.diags(k.diagonal())
    assert off.max() <= 0.0


def test_generalised_form_reproduces_belkins_definition():
    # D^-1 K f = -L f, with L summed over faces and corners as Belkin et al. write it (no cut-off
    # there: the cut-off drops at most the fraction 1e-8 of each row's kernel mass).
    mesh = _bumpy_sphere()
    op = ng.laplacian(mesh, "belkin")
    t = op.parameters["t"]
    f = np.random.default_rng(5).standard_normal(mesh.n_vertices)
    ours = -(op.stiffness @ f) / op.mass.diagonal()
    reference = _belkin_by_definition(mesh, t, f)
    scale = np.abs(reference).max()
    assert np.abs(ours - reference).max() <= 10 * op.parameters["cutoff"] * scale + 1e-12 * scale


def test_parameters_default_and_recorded():
    mesh = ng.icosphere(2)
    op = ng.laplacian(mesh, "belkin")
    t = mesh.mean_edge_length**2 / 3.0
    assert op.parameters["t"] == pytest.approx(t, rel=4 * EPS)
    assert op.parameters["cutoff"] == 1e-8
    assert op.parameters["radius"] == pytest.approx(math.sqrt(4 * t * math.log(1e8)), rel=1e-15)
    explicit = ng.laplacian(mesh, "belkin", t=0.01, cutoff=1e-6)
    assert explicit.parameters["t"] == 0.01 and explicit.parameters["cutoff"] == 1e-6
    # Every pair within the radius is kept, no pair beyond it (distances between distinct
    # vertices of icosphere(2) are not within rounding of the radius).
    radius = explicit.parameters["radius"]
    off = sp.triu(explicit.stiffness, k=1).tocoo()
    distances = np.linalg.norm(mesh.vertices[off.row] - mesh.vertices[off.col], axis=1)
    assert distances.max() <= radius
    all_distances = np.linalg.norm(mesh.vertices[:, None] - mesh.vertices[None], axis=2)
    assert off.nnz == (np.triu(all_distances <= radius, k=1)).sum()


def test_deterministic():
    mesh = _bumpy_sphere()
    first = ng.laplacian(mesh, "belkin").stiffness
    second = ng.laplacian(mesh, "belkin").stiffness
    assert np.array_equal(first.indptr, second.indptr)
    assert np.array_equal(first.indices, second.indices)
    assert np.array_equal(first.data, second.data)


# --- the sphere ----------------------------------------------------------------------------------


def test_sphere_multiplicities():
    op = ng.laplacian(ng.icosphere(3), "belkin")
    values = ng.eigensolve(op, 25).eigenvalues
    cuts = np.sort(np.argsort(np.diff(values))[-4:]) + 1
    assert cuts.tolist() == [1, 4, 9, 16]
    tolerance = _eigen_tolerance(op)
    # l = 1, 2 are irreducible under the icosahedral symmetry of the mesh: exact multiplicity.
    assert np.ptp(values[1:4]) <= tolerance
    assert np.ptp(values[4:9]) <= tolerance


def test_sphere_errors_are_the_kernel_bias_and_converge_at_order_two():
    errors, sizes = [], []
    for subdivisions in (3, 4):
        mesh = ng.icosphere(subdivisions)
        op = ng.laplacian(mesh, "belkin")
        t = op.parameters["t"]
        values = ng.eigensolve(op, 25).eigenvalues
        assert abs(values[0]) <= _eigen_tolerance(op)
        relative = np.abs(values[1:] - SPHERE_EXACT[1:]) / SPHERE_EXACT[1:]
        errors.append(relative.max())
        sizes.append(mesh.mean_edge_length)
        # The continuous heat-kernel operator's eigenvalues mu_l(t) lie below l(l+1) by
        # (l-1)(l+2) t / 2 relative, up to O(t^2 l^4) (3.5% of it at l = 4 on 642 vertices).
        # For l >= 2 the discrete eigenvalues are much nearer mu_l(t) than l(l+1): measured at
        # most 0.27 of the distance to l(l+1) on either mesh.
        mu = np.array([_kernel_eigenvalue(int(degree), t) for degree in SPHERE_DEGREES[4:]])
        bias = np.abs(values[4:] - SPHERE_EXACT[4:])
        mesh_error = np.abs(values[4:] - mu)
        assert np.all(mesh_error < 0.5 * bias)
        predicted = (SPHERE_DEGREES[4:] - 1) * (SPHERE_DEGREES[4:] + 2) * t / 2
        assert np.allclose(1 - mu / SPHERE_EXACT[4:], predicted, rtol=0.1)
    # Both errors are O(h^2) with t proportional to h^2; measured 7.1e-2 and 1.8e-2 (order 1.95).
    # The O(h^4) remainder (relative ~e = 7e-2 at the coarse level) moves the two-level estimate
    # of the order by about log2((1 + e) / (1 + e / 4)) = 0.07; 0.2 allows for the rest.
    assert errors[0] < 0.08
    order = np.log(errors[0] / errors[1]) / np.log(sizes[0] / sizes[1])
    assert abs(order - 2.0) < 0.2


def test_smaller_t_reduces_the_bias_at_higher_degree():
    # The bias grows linearly in t: doubling t doubles the l = 4 error, up to the mesh error (8%
    # of it) and the O(t^2) term (4%): measured ratio 1.85.
    mesh = ng.icosphere(3)
    t = mesh.mean_edge_length**2 / 3.0
    errors = []
    for scale in (1.0, 2.0):
        values = ng.eigensolve(ng.laplacian(mesh, "belkin", t=scale * t), 25).eigenvalues
        errors.append(np.abs(values[16:] - 20.0).mean() / 20.0)
    assert 1.7 < errors[1] / errors[0] < 2.3


# --- invariances ---------------------------------------------------------------------------------


def test_invariant_under_rotation_and_translation():
    mesh = _bumpy_sphere()
    rotation = Rotation.random(random_state=3).as_matrix()
    moved = ng.Mesh(mesh.vertices @ rotation.T + np.array([3.0, -2.0, 5.0]), mesh.faces)
    a, b = ng.laplacian(mesh, "belkin"), ng.laplacian(moved, "belkin")
    assert a.parameters["t"] == pytest.approx(b.parameters["t"], rel=1e-13)
    # Distances change by rounding (~10 eps); a pair that crosses the cut-off radius carries a
    # weight of at most cutoff times the largest one.
    cutoff = a.parameters["cutoff"]
    difference = abs(a.stiffness - b.stiffness).max()
    assert difference <= (1e3 * EPS + cutoff) * abs(a.stiffness).max()
    assert abs(a.mass - b.mass).max() <= 1e3 * EPS * a.mass.diagonal().max()


def test_eigenvalues_scale_as_inverse_square():
    # The default t scales with the squared edge length, so the kernel sees the same vertices
    # and eigenvalues scale like 1/s^2.
    mesh = _bumpy_sphere()
    s = 2.5
    scaled = ng.Mesh(mesh.vertices * s, mesh.faces)
    op = ng.laplacian(mesh, "belkin")
    scaled_op = ng.laplacian(scaled, "belkin")
    assert scaled_op.parameters["t"] == pytest.approx(s**2 * op.parameters["t"], rel=1e-13)
    original = ng.eigensolve(op, 10).eigenvalues
    values = ng.eigensolve(scaled_op, 10).eigenvalues
    assert np.allclose(values * s**2, original, rtol=0, atol=_eigen_tolerance(op))


# --- errors --------------------------------------------------------------------------------------


@pytest.mark.parametrize("boundary", ["neumann", "dirichlet"])
def test_mesh_with_boundary_is_refused(boundary):
    with pytest.raises(ng.OperatorError, match="'belkin' is defined on closed meshes only"):
        ng.laplacian(ng.rectangle(1.0, 2.0, 4, 8), "belkin", boundary=boundary)


@pytest.mark.parametrize("t", [0.0, -1.0, math.inf, math.nan])
def test_bad_t_value(t):
    with pytest.raises(ng.OperatorError, match="belkin option t must be positive and finite"):
        ng.laplacian(ng.icosphere(1), "belkin", t=t)


@pytest.mark.parametrize("t", ["0.1", True, [0.1]])
def test_bad_t_type(t):
    with pytest.raises(ng.OperatorError, match="belkin option t must be a real number"):
        ng.laplacian(ng.icosphere(1), "belkin", t=t)


@pytest.mark.parametrize(
    ("cutoff", "match"),
    [(0.0, "finite, got 0.0"), (-1e-8, "finite"), (1.0, "below 1, got 1.0"), (2.0, "below 1")],
)
def test_bad_cutoff(cutoff, match):
    with pytest.raises(
        ng.OperatorError, match=f"belkin option cutoff must be positive and {match}"
    ):
        ng.laplacian(ng.icosphere(1), "belkin", cutoff=cutoff)


@pytest.mark.parametrize("t", [12.0, 1e300])
def test_t_beyond_the_flat_kernel(t):
    # icosphere(1) spans [-1, 1]^3 up to rounding: squared diagonal 12. There the kernel is at
    # least exp(-1/4) between any two vertices: it no longer sees the shape.
    with pytest.raises(ng.OperatorError, match=r"t must be positive and below 12(\.\d+)?, the squ"):
        ng.laplacian(ng.icosphere(1), "belkin", t=t)


@pytest.mark.parametrize("scale", [1e-60, 1e80])
def test_extreme_scales_give_the_scaled_operator(scale):
    # S_pw = a_p a_w exp(-d^2 / 4t) / (4 pi t^2) is scale free (areas and t scale as s^2), so
    # the stiffness is unchanged and the mass scales by s^2; at s = 1e80 t^2 alone would
    # overflow a float.
    mesh = _bumpy_sphere()
    scaled = ng.Mesh(mesh.vertices * scale, mesh.faces)
    op, scaled_op = ng.laplacian(mesh, "belkin"), ng.laplacian(scaled, "belkin")
    assert scaled_op.parameters["t"] == pytest.approx(scale**2 * op.parameters["t"], rel=1e-13)
    # Rounding of the scaled coordinates and areas (a few eps each, through exp of O(1) values)
    # and pairs crossing the cut-off radius (at most cutoff times the largest weight).
    bound = (1e3 * EPS + op.parameters["cutoff"]) * abs(op.stiffness).max()
    assert abs(scaled_op.stiffness - op.stiffness).max() <= bound
    assert np.allclose(scaled_op.mass.diagonal() / scale**2, op.mass.diagonal(), rtol=1e3 * EPS)


def test_unknown_option():
    with pytest.raises(ng.OperatorError, match="'belkin' got an unknown option"):
        ng.laplacian(ng.icosphere(1), "belkin", h=0.1)


def test_too_wide_neighbourhood(monkeypatch):
    monkeypatch.setattr(belkin_module, "MAX_PAIRS", 1000)
    with pytest.raises(ng.OperatorError, match="pass a smaller t"):
        ng.laplacian(ng.icosphere(2), "belkin", t=1.0)


# --- a real mesh ---------------------------------------------------------------------------------


def test_real_mesh_close_to_fem():
    mesh = ng.load_mesh(shared_path("models", "closed", "double-torus.obj"))
    spectrum = ng.eigensolve(ng.laplacian(mesh, "belkin"), 12)
    fem = ng.eigensolve(ng.laplacian(mesh, "fem_linear"), 12).eigenvalues
    assert spectrum.residuals.max() < 1e-10
    assert abs(spectrum.eigenvalues[0]) <= 1e-10 * spectrum.eigenvalues[1]
    # Measured: within 1.7% of P1 FEM over eigenvalues 2..12 at the default t (the kernel bias
    # and the FEM error are each of that order on this 3,070-vertex model).
    assert np.allclose(spectrum.eigenvalues[1:], fem[1:], rtol=0.03)
