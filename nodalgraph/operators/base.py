"""The `Operator` value and the `laplacian` function that builds any operator by name.

Every discrete Laplace-Beltrami operator is a pair of sparse symmetric matrices (stiffness ``A``,
mass ``B``) of a generalised eigenproblem ``A f = lambda B f`` over some degrees of freedom (DOFs),
plus where those DOFs sit and which of them belong to each triangle. Builders of the individual
operators live in the sibling modules and register themselves here by name.
"""

from __future__ import annotations

import inspect
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, NamedTuple

import numpy as np
import scipy.sparse as sp

from ..errors import MeshWarning, OperatorError
from ..mesh import Mesh

BOUNDARY_CONDITIONS = ("neumann", "dirichlet")


class Assembly(NamedTuple):
    """What an operator builder returns; `laplacian` turns it into an `Operator`."""

    stiffness: sp.spmatrix
    mass: sp.spmatrix
    dof_positions: np.ndarray
    element_dofs: np.ndarray
    boundary_dofs: np.ndarray
    eigenvector_scaling: np.ndarray | None = None
    parameters: dict | None = None


def vertex_assembly(mesh: Mesh, stiffness, mass, **extra) -> Assembly:
    """The `Assembly` of an operator whose DOFs are the mesh vertices (every P1-type kind).

    Parameters
    ----------
    mesh : Mesh
    stiffness, mass : scipy.sparse matrix, shape (n_vertices, n_vertices)
    **extra
        ``eigenvector_scaling`` or ``parameters``.

    Returns
    -------
    Assembly
        DOF positions the vertices, elements the faces, boundary DOFs the boundary vertices.
    """
    return Assembly(
        stiffness=stiffness,
        mass=mass,
        dof_positions=mesh.vertices,
        element_dofs=mesh.faces,
        boundary_dofs=mesh.boundary_vertices,
        **extra,
    )


@dataclass(frozen=True)
class _Kind:
    name: str
    builder: Callable[..., Assembly]
    order: int
    lumped: bool
    closed_only: bool
    summary: str
    semidefinite: bool


_KINDS: dict[str, _Kind] = {}


def register(
    name: str,
    *,
    order: int,
    lumped: bool,
    summary: str,
    closed_only: bool = False,
    semidefinite: bool = True,
) -> Callable:
    """A decorator that adds an operator builder to `laplacian` under `name`.

    Parameters
    ----------
    name : str
        The kind `laplacian` will accept.
    order : int
        Polynomial degree of the element (`Operator.order`).
    lumped : bool
        Whether the builder's mass is diagonal.
    summary : str
        One line for `operator_kinds`.
    closed_only : bool
        Refuse meshes with a boundary (before the builder runs).
    semidefinite : bool
        Whether the stiffness is positive semi-definite on every mesh (then the eigensolver's
        default shift lies below the spectrum).

    Returns
    -------
    callable
        The decorator; it returns the builder unchanged.
    """

    def decorate(builder):
        _KINDS[name] = _Kind(name, builder, order, lumped, closed_only, summary, semidefinite)
        return builder

    return decorate


def operator_kinds() -> dict[str, str]:
    """Every operator name `laplacian` accepts, with a one-line summary.

    Returns
    -------
    dict of str to str
        Kind to summary, in registration order.
    """
    return {name: kind.summary for name, kind in _KINDS.items()}


@dataclass(frozen=True, eq=False)
class Operator:
    """A discrete Laplace-Beltrami operator: the generalised eigenproblem ``A f = lambda B f``.

    Attributes
    ----------
    kind : str
        The name it was built under (see `operator_kinds`).
    mesh : Mesh
        The mesh it was built from.
    boundary : {"neumann", "dirichlet", "none"}
        The boundary condition; "none" for a closed mesh.
    stiffness : scipy.sparse.csr_matrix, shape (n_dofs, n_dofs)
        Symmetric ``A`` over all DOFs, boundary ones included (Dirichlet conditions are imposed
        by the solver on `free_dofs`, so the matrices stay aligned with `dof_positions`).
        Positive semi-definite for every kind but ``levy``: the symmetric part of ``D^-1 A`` is
        indefinite unless all vertex masses are equal (see `geometric.levy`).
    mass : scipy.sparse.csr_matrix, shape (n_dofs, n_dofs)
        Symmetric positive definite ``B``; diagonal when `lumped`.
    dof_positions : ndarray, shape (n_dofs, 3)
        Where each DOF sits (vertices first, in mesh order, for every operator).
    element_dofs : ndarray, shape (n_faces, n_local)
        The DOFs of each triangle in the local order of its element (3 for P1, 6 for P2, 10 for P3).
    order : int
        Polynomial degree of the interpolation the DOF values define on each triangle.
    lumped : bool
        Whether `mass` is diagonal.
    boundary_dofs : ndarray
        Sorted DOFs on the mesh boundary.
    semidefinite : bool
        Whether the stiffness is positive semi-definite by construction (all kinds but
        ``levy``); `eigensolve` looks for a shift below the spectrum first when it is not.
    eigenvector_scaling : ndarray or None
        For operators solved in a symmetrised form (Levy-Vallet), the eigenvectors ``y`` of
        ``(A, B)`` are mapped back to function values by ``f = eigenvector_scaling * y``.
    parameters : mapping
        Options the builder used (e.g. Belkin's ``t``), defaults filled in; read-only.

    Notes
    -----
    An operator is a value: every array it holds is read-only, the ``data``, ``indices`` and
    ``indptr`` of its sparse matrices included, so that no later step can change it into another
    operator by writing into it. Arithmetic on the matrices makes new ones as usual; to edit one,
    copy it first (``op.stiffness.copy()``).
    """

    kind: str
    mesh: Mesh
    boundary: str
    stiffness: sp.csr_matrix
    mass: sp.csr_matrix
    dof_positions: np.ndarray
    element_dofs: np.ndarray
    order: int
    lumped: bool
    boundary_dofs: np.ndarray
    semidefinite: bool = True
    eigenvector_scaling: np.ndarray | None = None
    parameters: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))

    @property
    def n_dofs(self) -> int:
        return int(self.dof_positions.shape[0])

    @property
    def free_dofs(self) -> np.ndarray:
        """DOFs the eigenproblem is solved on: all but the boundary ones under Dirichlet."""
        if self.boundary != "dirichlet":
            free = np.arange(self.n_dofs)
        else:
            mask = np.ones(self.n_dofs, dtype=bool)
            mask[self.boundary_dofs] = False
            free = np.flatnonzero(mask)
        free.setflags(write=False)
        return free

    @property
    def function_mass(self) -> sp.csr_matrix:
        """Gram matrix of function values: ``<f, g> = f^T function_mass g``.

        Equal to `mass`, except where eigenvectors are rescaled (``f = s * y``): then
        ``diag(1/s) mass diag(1/s)``, so that the eigenvectors `eigensolve` returns are
        orthonormal in it in every case.
        """
        if self.eigenvector_scaling is None:
            return self.mass
        inverse = sp.diags(1.0 / self.eigenvector_scaling)
        return _read_only_matrix((inverse @ self.mass @ inverse).tocsr())

    def __repr__(self) -> str:
        return (
            f"Operator({self.kind!r}, boundary={self.boundary!r}, n_dofs={self.n_dofs}, "
            f"order={self.order}, mesh={self.mesh.name!r})"
        )


def laplacian(
    mesh: Mesh, kind: str = "fem_linear", boundary: str = "neumann", **options
) -> Operator:
    """Build a discrete Laplace-Beltrami operator of `mesh` by name.

    Parameters
    ----------
    mesh : Mesh
    kind : str
        One of `operator_kinds()`: ``graph``, ``pinkall_polthier``, ``desbrun``, ``meyer``,
        ``levy``, ``levy_vallet``, ``belkin``, ``fem_linear``, ``fem_linear_lumped``,
        ``fem_quadratic``, ``fem_cubic``, ``fem_cubic_lumped``.
    boundary : {"neumann", "dirichlet"}
        Boundary condition on meshes with a boundary; ignored (recorded as "none") on closed
        meshes, with a `MeshWarning` when "dirichlet" was asked for. Neumann is the natural
        condition of every operator; Dirichlet fixes the boundary DOFs to zero.
    **options
        Operator-specific options (e.g. ``t`` for ``belkin``).

    Returns
    -------
    Operator

    Raises
    ------
    OperatorError
        Unknown kind, unknown boundary condition or option, or a mesh the operator cannot handle
        (among them meshes whose coordinates are so large or small that areas overflow or
        vanish in double precision).

    Warns
    -----
    MeshWarning
        ``boundary="dirichlet"`` on a closed mesh.
    """
    if not isinstance(mesh, Mesh):
        raise OperatorError(
            f"laplacian: mesh must be a nodalgraph.Mesh (use ng.load_mesh or ng.Mesh), got "
            f"{type(mesh).__name__}"
        )
    if not isinstance(kind, str) or kind not in _KINDS:
        raise OperatorError(
            f"laplacian: unknown operator kind {kind!r}; choose one of {sorted(_KINDS)}"
        )
    if not isinstance(boundary, str) or boundary not in BOUNDARY_CONDITIONS:
        raise OperatorError(
            f"laplacian: boundary must be one of {BOUNDARY_CONDITIONS}, got {boundary!r}"
        )
    kind, boundary = str(kind), str(boundary)  # a numpy str_ is stored as a plain str
    spec = _KINDS[kind]
    if not np.isfinite(mesh.face_areas).all():
        raise OperatorError(
            f"laplacian: face areas of {mesh.name} overflow double precision (coordinates up to "
            f"{np.abs(mesh.vertices).max():.3g}); rescale the mesh first (eigenvalues scale as "
            "1/s**2 when the mesh is scaled by s)"
        )
    known = _options(spec.builder)
    unknown = sorted(set(options) - set(known))
    if unknown:
        raise OperatorError(
            f"laplacian: {kind!r} got an unknown option {unknown}; its options are "
            f"{known or 'none'} (see operator_kinds() and the builder's docstring)"
        )
    if spec.closed_only and not mesh.is_closed:
        raise OperatorError(
            f"laplacian: {kind!r} is defined on closed meshes only, and {mesh.name} has "
            f"{mesh.boundary_edges.shape[0]} boundary edges in {len(mesh.boundary_loops)} "
            "loops; fill the holes or choose another operator (e.g. 'fem_linear')"
        )
    assembly = spec.builder(mesh, **options)
    condition = "none" if mesh.is_closed else boundary
    if mesh.is_closed and boundary == "dirichlet":
        warnings.warn(
            f"laplacian: {mesh.name} is closed, so boundary='dirichlet' has no boundary to act "
            "on and the operator is that of a closed surface (eigenvalue 0 included); drop the "
            "option or use a mesh with a boundary",
            MeshWarning,
            stacklevel=2,
        )
    stiffness = sp.csr_matrix(assembly.stiffness)
    mass = sp.csr_matrix(assembly.mass)
    for name, matrix in (("stiffness", stiffness), ("mass", mass)):
        matrix.sum_duplicates()
        matrix.sort_indices()
        _read_only_matrix(matrix)
        if not np.isfinite(matrix.data).all():
            raise OperatorError(
                f"laplacian: the {name} of {kind!r} on {mesh.name} has NaN or infinite entries "
                "(the coordinates are too large or too small for double precision); rescale the "
                "mesh first"
            )
    if not (mass.diagonal() > 0).all():
        raise OperatorError(
            f"laplacian: the mass of {kind!r} on {mesh.name} has "
            f"{np.count_nonzero(~(mass.diagonal() > 0))} diagonal entries that are not positive "
            "(vanishing areas at the scale of the coordinates); rescale the mesh first"
        )
    dof_positions = np.ascontiguousarray(assembly.dof_positions, dtype=np.float64)
    element_dofs = np.ascontiguousarray(assembly.element_dofs, dtype=np.int64)
    boundary_dofs = np.unique(np.asarray(assembly.boundary_dofs, dtype=np.int64))
    scaling = assembly.eigenvector_scaling
    if scaling is not None:
        scaling = np.array(scaling, dtype=np.float64)
    for array in (dof_positions, element_dofs, boundary_dofs, scaling):
        if array is not None:
            array.setflags(write=False)
    if condition == "dirichlet" and boundary_dofs.size == dof_positions.shape[0]:
        raise OperatorError(
            f"laplacian: every DOF of {mesh.name} lies on the boundary; Dirichlet conditions "
            "leave nothing to solve for (refine the mesh or use boundary='neumann')"
        )
    return Operator(
        kind=kind,
        mesh=mesh,
        boundary=condition,
        stiffness=stiffness,
        mass=mass,
        dof_positions=dof_positions,
        element_dofs=element_dofs,
        order=spec.order,
        lumped=spec.lumped,
        boundary_dofs=boundary_dofs,
        semidefinite=spec.semidefinite,
        eigenvector_scaling=scaling,
        parameters=MappingProxyType(dict(assembly.parameters or {})),
    )


def _options(builder: Callable) -> list[str]:
    """The keyword options of an operator builder: its parameters after the mesh."""
    return list(inspect.signature(builder).parameters)[1:]


def _read_only_matrix(matrix: sp.csr_matrix) -> sp.csr_matrix:
    """`matrix` with its data, indices and indptr arrays made read-only (in place)."""
    for array in (matrix.data, matrix.indices, matrix.indptr):
        array.setflags(write=False)
    return matrix
