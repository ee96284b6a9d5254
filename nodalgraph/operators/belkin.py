"""The mesh Laplacian of Belkin, Sun and Wang 2008, built from the heat kernel.

Belkin, Sun, Wang 2008, "Discrete Laplace operator on meshed surfaces" (SoCG 2008), define
the mesh Laplacian ``L = L_K^t`` of a mesh K, for a function ``f`` on its vertices, as

    (L f)(w) = 1 / (4 pi t^2) sum_faces |face| / 3 sum_{p in face} exp(-|p - w|^2 / 4t) df

with ``df = f(p) - f(w)``, which regroups per vertex as ``(L f)(w) = sum_p a_p k_t(p, w) df`` with
``a_p = a(p)/3`` the barycentric area of vertex p (a third of the area of its faces) and
``k_t(p, w) = exp(-|p - w|^2 / 4t) / (4 pi t^2)``. ``-L`` converges to the Laplace-Beltrami
operator as the mesh is refined and ``t`` goes to 0 suitably (their main theorem), and it uses
Euclidean, not geodesic, distances. Reuter et al. 2009, Section 2.1, use it on closed meshes only,
as here.
"""

from __future__ import annotations

import math
from numbers import Real

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from ..errors import OperatorError, first_indices
from ..mesh import Mesh
from .base import Assembly, register, vertex_assembly
from .cotangent import barycentric_vertex_areas

#: Default ``t`` in units of the squared mean edge length: ``t = T_EDGE_FACTOR * mean_edge**2``.
T_EDGE_FACTOR = 1.0 / 3.0

#: Default relative kernel value below which vertex pairs are dropped.
DEFAULT_CUTOFF = 1e-8

#: Most vertex pairs the cut-off neighbourhood may hold (about 24 bytes each while assembling).
MAX_PAIRS = 50_000_000


def _positive_option(name: str, value, upper: float = math.inf, why: str = "") -> float:
    """`value` as a float in (0, upper), or an OperatorError naming the option.

    Python and NumPy reals are accepted (``np.float32(0.1)`` is 0.1 in float32, widened), bools
    are not: ``t=True`` is a mistake, not 1.
    """
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, Real):
        raise OperatorError(f"laplacian: belkin option {name} must be a real number, got {value!r}")
    try:
        value = float(value)
    except OverflowError:  # an int beyond the float range, e.g. 10**400
        value = math.inf if value > 0 else -math.inf
    if not (math.isfinite(value) and value > 0.0):
        raise OperatorError(
            f"laplacian: belkin option {name} must be positive and finite, got {value!r}"
        )
    if value >= upper:
        raise OperatorError(
            f"laplacian: belkin option {name} must be positive and below {upper:g}{why}, got "
            f"{value!r}"
        )
    return value


@register(
    "belkin",
    order=1,
    lumped=True,
    closed_only=True,
    summary="heat-kernel mesh Laplacian over a cut-off neighbourhood (Belkin, Sun, Wang 2008)",
)
def belkin(mesh: Mesh, t: float | None = None, cutoff: float = DEFAULT_CUTOFF) -> Assembly:
    """Belkin, Sun and Wang's mesh Laplacian as a symmetric generalised eigenproblem.

    Multiplying row w of ``-L`` (module docstring) by ``a_w`` gives the symmetric form
    ``K f = lambda D f`` with ``S_pw = a_p a_w k_t(p, w)``, stiffness ``K = diag(S 1) - S`` (a
    graph Laplacian with positive weights: symmetric positive semi-definite, constant in its null
    space) and mass ``D = diag(a_p)``, summing to the mesh area. Since ``D^-1 K = -L`` exactly,
    the eigenpairs are those of Belkin et al.'s operator.

    The kernel is dropped where ``exp(-|p - w|^2 / 4t) < cutoff``, i.e. beyond the radius
    ``sqrt(4 t ln(1/cutoff))`` (pairs found with a k-d tree). In the plane the kernel mass beyond
    that radius is exactly the fraction `cutoff` of the total, which bounds the relative change
    of each row.

    The default ``t = mean_edge_length**2 / 3`` (kernel standard deviation ``sqrt(2t)`` about
    0.8 mean edge lengths, about 90 neighbours a vertex at the default cut-off) balances two
    errors, measured with ``t = c h^2`` for c in 0.1 ... 1:

    * the smoothing bias of the heat kernel, which grows with ``t``: on the unit sphere the
      continuous operator has eigenvalues ``l(l+1) (1 - (l-1)(l+2) t / 2 + O(t^2))`` (expand
      ``P_l`` in the kernel integral), which the measured errors of l = 2..4 follow, and on
      curved shapes it adds a curvature term;
    * the quadrature error of the vertex sums, which grows as ``t / h^2`` falls: on icospheres it
      leaves a floor that refinement does not remove, seen in the l = 1 errors (they carry no
      bias): about 0.15 at c = 0.1 and 2e-2 at c = 0.15 on every sphere of 642 to 10,242
      vertices, and at c = 1/4 a fall of only 8.1e-4 to 4.6e-4 from 10,242 to 40,962 vertices;
      it shrinks like ``exp(-40 c)``, to about 1e-5 at c = 1/3. On real meshes it pulls the
      eigenvalues down.

    On six closed models of ``../shared/data/models/closed`` (bunny, spot, double torus,
    fertility, homer, 3holes), the largest relative deviation from ``fem_linear`` over eigenvalues
    2..21, averaged over the six, is smallest at c = 1/3: 12.8%, against 15.3% at c = 1/4, 15.4%
    at 0.4 and 20.5% at 1/2 (the worst model is homer, 43%, whose limbs lie close to each other
    in space: the kernel is Euclidean). On icospheres of 642, 2,562 and 10,242
    vertices its largest relative error over eigenvalues 2..25 is 7.1e-2, 1.8e-2 and 4.7e-3: order
    2 in h, as for the cotangent operators (Belkin et al.'s convergence theorem lets ``t`` shrink
    more slowly than ``h^2``, which holds on any mesh but converges more slowly on regular ones).
    The mean edge length is a global scale: strongly graded meshes may want an explicit `t`.

    Parameters
    ----------
    mesh : Mesh
        A closed mesh (`laplacian` refuses meshes with boundary for this kind).
    t : float, optional
        The heat-kernel time, in squared length units. Default ``mean_edge_length**2 / 3``.
    cutoff : float
        Relative kernel value below which pairs are dropped, in (0, 1).

    Returns
    -------
    Assembly
        With ``parameters = {"t": t, "cutoff": cutoff, "radius": r}``.

    Raises
    ------
    OperatorError
        `t` not a positive finite number below the squared diagonal of the mesh's bounding box
        (where the kernel is nearly flat over the whole mesh: at least ``exp(-1/4)`` between
        any two vertices, so the operator no longer sees the geometry), `cutoff` not in
        (0, 1), a neighbourhood so wide that
        it would hold more than `MAX_PAIRS` vertex pairs (pass a smaller `t`), or so narrow that
        a vertex has no neighbour in it (pass a larger `t`).
    """
    extent = np.ptp(mesh.vertices, axis=0)
    flat = float(extent @ extent)
    if t is None:
        t = T_EDGE_FACTOR * mesh.mean_edge_length**2
    t = _positive_option(
        "t",
        t,
        upper=flat,
        why=", the squared diagonal of the bounding box (the kernel would be flat over the mesh)",
    )
    cutoff = _positive_option("cutoff", cutoff, upper=1.0)
    radius = math.sqrt(4.0 * t * math.log(1.0 / cutoff))
    tree = cKDTree(mesh.vertices)
    n_pairs = (int(tree.count_neighbors(tree, radius)) - mesh.n_vertices) // 2
    if n_pairs > MAX_PAIRS:
        default = T_EDGE_FACTOR * mesh.mean_edge_length**2
        raise OperatorError(
            f"laplacian: belkin with t={t:g} reaches {n_pairs} vertex pairs within the cut-off "
            f"radius {radius:g} on {mesh.name} (limit {MAX_PAIRS}); pass a smaller t (the "
            f"default is a third of the squared mean edge length, {default:g})"
        )
    pairs = tree.query_pairs(radius, output_type="ndarray")
    first, second = pairs[:, 0], pairs[:, 1]
    difference = mesh.vertices[first] - mesh.vertices[second]
    squared = np.einsum("ij,ij->i", difference, difference)
    del difference
    areas = barycentric_vertex_areas(mesh)
    # a_p a_w / t^2 as (a_p / t)(a_w / t): areas and t both scale as length^2, so each factor is
    # of order one on a mesh of any scale (t**2 overflows for meshes scaled by 1e80).
    relative = areas / t
    weights = relative[first] * relative[second] * np.exp(-squared / (4.0 * t)) / (4.0 * math.pi)
    n = mesh.n_vertices
    upper = sp.coo_matrix((weights, (first, second)), shape=(n, n)).tocsr()
    similarity = (upper + upper.T).tocsr()
    similarity.sort_indices()
    degree = np.asarray(similarity.sum(axis=1)).ravel()
    isolated = np.flatnonzero(degree == 0)
    if isolated.size:
        raise OperatorError(
            f"laplacian: belkin with t={t:g} leaves {isolated.size} vertices of {mesh.name} "
            f"without a neighbour within the cut-off radius {radius:g} (mean edge length "
            f"{mesh.mean_edge_length:g}), e.g. {first_indices(isolated)}: their rows vanish and "
            "each adds a spurious eigenvalue 0; pass a larger t (the default is a third of the "
            "squared mean edge length)"
        )
    return vertex_assembly(
        mesh,
        sp.diags(degree) - similarity,
        sp.diags(areas),
        parameters={"t": t, "cutoff": cutoff, "radius": radius},
    )
