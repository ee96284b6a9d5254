"""Regular refinement of triangle meshes, and the mesh of the DOFs of a higher-order operator.

Every triangle is split by the lattice of barycentric points ``(l0, l1, l2) / n`` with integer
``l0 + l1 + l2 = n`` into ``n**2`` triangles similar to it (edge n-section). The lattice points
get the global numbering of the Lagrange nodes of degree n (Ciarlet 1978, Section 2.2; Reuter,
Wolter, Peinecke 2006, Section 4): the mesh vertices first, in mesh order; then ``n - 1`` points on
each edge, in `Mesh.edges` order, walking from the lower vertex index of the edge; then the
``(n - 1)(n - 2) / 2`` interior points of each face, in face order. `subdivide` with ``n = 2`` or
``n = 3`` therefore has its vertices exactly at the DOFs of ``fem_quadratic`` or ``fem_cubic``, and
`dof_mesh` turns the DOFs of such an operator into a mesh on which a piecewise-linear interpolant
of its eigenfunctions lives.

The local order of the lattice points of one face (the columns of `lattice_nodes` and of
`Operator.element_dofs` for the Lagrange operators): the three corners; then, for each side i
joining corner i and corner i+1 (mod 3), its ``n - 1`` points walking from corner i; then the
interior points, ordered by ``(l1, l2)`` lexicographically.
"""

from __future__ import annotations

import numpy as np

from .errors import MeshError, OperatorError
from .mesh import Mesh
from .operators.base import Operator

#: Most faces `subdivide` and `lattice_nodes` make (``n**2`` per face): 20 million, whose arrays
#: and cached topology take several gigabytes; beyond it a run would exhaust memory first.
MAX_FACES = 20_000_000


def local_lattice(n: int) -> np.ndarray:
    """Integer barycentric coordinates of the lattice points of degree `n`, in the local order.

    Parameters
    ----------
    n : int
        Degree (number of segments per side), ``n >= 1``.

    Returns
    -------
    ndarray, shape ((n + 1)(n + 2) / 2, 3)
        Row r holds ``(l0, l1, l2)`` with ``l0 + l1 + l2 = n``: the point
        ``(l0 p0 + l1 p1 + l2 p2) / n`` of a triangle with corners ``p0, p1, p2``. Corners, then
        the points of side i (corner i to corner i+1) walking from corner i, then the interior
        points by ``(l1, l2)`` lexicographically.
    """
    points = [tuple(n * np.eye(3, dtype=np.int64)[i]) for i in range(3)]
    for side in range(3):
        for step in range(1, n):
            point = [0, 0, 0]
            point[side] = n - step
            point[(side + 1) % 3] = step
            points.append(tuple(point))
    for l1 in range(1, n - 1):
        for l2 in range(1, n - l1):
            points.append((n - l1 - l2, l1, l2))
    return np.asarray(points, dtype=np.int64).reshape(-1, 3)


def _local_triangles(n: int) -> np.ndarray:
    """The ``n**2`` sub-triangles of the lattice of degree `n`, as local point indices.

    Oriented like the parent triangle: the "upward" triangles ``(l1, l2), (l1+1, l2), (l1, l2+1)``
    and the "downward" ones ``(l1+1, l2), (l1+1, l2+1), (l1, l2+1)`` in the coordinates
    ``(l1, l2)``, both with the orientation of ``(0, 0), (n, 0), (0, n)``.
    """
    lattice = local_lattice(n)
    index = {(int(l1), int(l2)): r for r, (_, l1, l2) in enumerate(lattice)}
    triangles = []
    for l1 in range(n):
        for l2 in range(n - l1):
            triangles.append((index[l1, l2], index[l1 + 1, l2], index[l1, l2 + 1]))
            if l1 + l2 <= n - 2:
                triangles.append((index[l1 + 1, l2], index[l1 + 1, l2 + 1], index[l1, l2 + 1]))
    return np.asarray(triangles, dtype=np.int64)


def lattice_nodes(mesh: Mesh, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Positions and global numbering of the lattice points of degree `n` of every face.

    The numbering of the module docstring: vertices, then ``n - 1`` points per edge (the point
    ``j`` of edge ``e = (a, b)``, ``a < b``, lies at ``(j + 1) / n`` of the way from ``a`` and has
    number ``n_vertices + e (n - 1) + j``), then the interior points of each face. Points on an
    edge are computed from the edge, not from a face, so both faces of an edge share them exactly.

    Parameters
    ----------
    mesh : Mesh
    n : int
        Degree, ``n >= 1``.

    Returns
    -------
    positions : ndarray, shape (n_vertices + n_edges (n - 1) + n_faces (n - 1)(n - 2) / 2, 3)
    element_nodes : ndarray, shape (n_faces, (n + 1)(n + 2) / 2)
        Global number of each local lattice point of each face, in the order of `local_lattice`.

    Raises
    ------
    MeshError
        `mesh` is not a Mesh, `n` is not an integer >= 1, or ``n**2 n_faces`` exceeds
        `MAX_FACES`.
    """
    n = _check_degree(mesh, n, "lattice_nodes")
    faces, edges = mesh.faces, mesh.edges
    n_v, n_e, n_f = mesh.n_vertices, mesh.n_edges, mesh.n_faces
    per_edge = n - 1
    lattice = local_lattice(n)
    n_local = lattice.shape[0]
    n_interior = n_local - 3 - 3 * per_edge

    element_nodes = np.empty((n_f, n_local), dtype=np.int64)
    element_nodes[:, :3] = faces
    steps = np.arange(1, n)
    for side in range(3):
        start, end = faces[:, side], faces[:, (side + 1) % 3]
        edge = mesh.face_edges[:, side]
        # Step s from corner `side` is the point s - 1 of the edge when the side runs from the
        # lower vertex index (the edge's own direction), else the point n - s - 1.
        along = np.where((start < end)[:, None], steps - 1, n - steps - 1)
        columns = slice(3 + side * per_edge, 3 + (side + 1) * per_edge)
        element_nodes[:, columns] = n_v + edge[:, None] * per_edge + along
    element_nodes[:, 3 + 3 * per_edge :] = (
        n_v + n_e * per_edge + np.arange(n_f)[:, None] * n_interior + np.arange(n_interior)
    )

    vertices = mesh.vertices
    fraction = steps / n
    edge_points = (
        vertices[edges[:, 0]][:, None, :] * (1.0 - fraction)[None, :, None]
        + vertices[edges[:, 1]][:, None, :] * fraction[None, :, None]
    ).reshape(-1, 3)
    weights = lattice[3 + 3 * per_edge :] / n
    interior_points = np.einsum("lc,fcx->flx", weights, vertices[faces]).reshape(-1, 3)
    positions = np.concatenate([vertices, edge_points, interior_points])
    return positions, element_nodes


def subdivide(mesh: Mesh, n: int = 3) -> Mesh:
    """Split every triangle into ``n**2`` similar triangles (edge n-section).

    New vertices on an edge are shared by the two faces of the edge, so the topology (Euler
    characteristic, boundary loops, closedness, components) is kept and the area is preserved
    exactly in exact arithmetic (every sub-triangle has area ``|T| / n**2``). The vertices are
    numbered like the Lagrange nodes of degree n (see `lattice_nodes`): for ``n = 2`` and ``n = 3``
    they are the DOF positions of ``fem_quadratic`` and ``fem_cubic``.

    Parameters
    ----------
    mesh : Mesh
    n : int, default 3
        Segments per edge; 1 returns `mesh` itself.

    Returns
    -------
    Mesh
        ``n_vertices + n_edges (n - 1) + n_faces (n - 1)(n - 2) / 2`` vertices and
        ``n**2 n_faces`` faces; the sub-triangles of face f are faces
        ``f n**2 ... (f + 1) n**2 - 1``, oriented like face f.

    Raises
    ------
    MeshError
        `mesh` is not a Mesh, `n` is not an integer >= 1, or the result would have more than
        `MAX_FACES` faces.
    """
    n = _check_degree(mesh, n, "subdivide")
    if n == 1:
        return mesh
    positions, element_nodes = lattice_nodes(mesh, n)
    faces = element_nodes[:, _local_triangles(n)].reshape(-1, 3)
    return Mesh(positions, faces, name=f"{mesh.name} subdivided {n}")


def dof_mesh(operator: Operator) -> tuple[Mesh, np.ndarray]:
    """The mesh whose vertices are the DOFs of `operator`, each element split into p² triangles.

    For a Lagrange operator of order p, vertex i of the result is DOF i
    (``operator.dof_positions[i]``), and each triangle of ``operator.mesh`` is split by its
    ``(p + 1)(p + 2) / 2`` nodes into ``p**2`` similar sub-triangles. The piecewise-linear
    interpolant of a DOF vector on this mesh is the object nodal sets and nodal domains of a P2
    or P3 eigenfunction are computed on (it shares the nodal values of the higher-order function
    and converges to it at order 2 in h).

    Parameters
    ----------
    operator : Operator
        Any operator; those of order 1 return their own mesh.

    Returns
    -------
    mesh : Mesh
        For order 1, ``operator.mesh`` itself.
    parent_face : ndarray, shape (n_sub_faces,)
        The face of ``operator.mesh`` each triangle of `mesh` lies in.

    Raises
    ------
    OperatorError
        `operator` is not an Operator, or its `element_dofs` do not hold the
        ``(p + 1)(p + 2) / 2`` nodes per face of a Lagrange element of order p.
    """
    if not isinstance(operator, Operator):
        raise OperatorError(
            f"dof_mesh: operator must be a nodalgraph Operator (ng.laplacian), got "
            f"{type(operator).__name__}"
        )
    p = int(operator.order)
    base = operator.mesh
    if p == 1:
        return base, np.arange(base.n_faces)
    n_local = (p + 1) * (p + 2) // 2
    if operator.element_dofs.shape != (base.n_faces, n_local):
        raise OperatorError(
            f"dof_mesh: an operator of order {p} needs element_dofs of shape "
            f"({base.n_faces}, {n_local}) (Lagrange nodes), but {operator.kind!r} has "
            f"{operator.element_dofs.shape}"
        )
    triangles = _local_triangles(p)
    faces = operator.element_dofs[:, triangles].reshape(-1, 3)
    parent_face = np.repeat(np.arange(base.n_faces), triangles.shape[0])
    mesh = Mesh(operator.dof_positions, faces, name=f"{base.name} DOFs of {operator.kind}")
    return mesh, parent_face


def _check_degree(mesh, n, where: str) -> int:
    """`n` as a Python int >= 1 whose refinement of `mesh` stays within `MAX_FACES`."""
    if not isinstance(mesh, Mesh):
        raise MeshError(f"{where}: mesh must be a nodalgraph.Mesh, got {type(mesh).__name__}")
    if isinstance(n, (bool, np.bool_)) or not isinstance(n, (int, np.integer)) or n < 1:
        raise MeshError(f"{where}: n must be an integer >= 1 (segments per edge), got {n!r}")
    n = int(n)
    if n * n * mesh.n_faces > MAX_FACES:
        largest = int(np.sqrt(MAX_FACES / mesh.n_faces))
        raise MeshError(
            f"{where}: n={n} would split the {mesh.n_faces} faces of {mesh.name} into "
            f"{n * n * mesh.n_faces} (limit {MAX_FACES}); use n <= {largest}"
        )
    return n
