"""A function on a source: the arguments of the stages that read a piecewise-linear function.

The nodal stage (`nodalgraph.nodal`) and the critical points (`nodalgraph.critical`) take the same
three forms of a function, and check them the same way:

- a `Spectrum` and an eigenfunction's 1-based index (``1`` is the first eigenvector, the constant
  on closed meshes, as in Reuter et al. 2009);
- an `Operator` and one value per DOF, read as the PL interpolant on the mesh of its DOFs
  (`nodalgraph.refine.dof_mesh` for order 2 and 3);
- a `Mesh` and one value per vertex, read as P1.

`resolve_function` turns any of them into a `SourceFunction` (where the function lives, its PL
mesh and its checked values), raising `NodalError` with a message that names the calling
function, the argument and what to change. The DOF mesh of a P2/P3 operator is built once per
operator and shared by every function on it (and by both stages).
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from .eigen import Spectrum
from .errors import NodalError, describe_value, first_indices
from .mesh import Mesh
from .operators.base import Operator

__all__ = [
    "SourceFunction",
    "eigenfunction_index",
    "eigenfunction_values",
    "function_values",
    "pl_mesh",
    "resolve_function",
]


@dataclass(frozen=True, eq=False)
class SourceFunction:
    """A resolved function: where it lives and its checked values (`resolve_function`).

    Attributes
    ----------
    mesh : Mesh
        The input mesh (of the operator or spectrum, or the mesh given).
    pl_mesh : Mesh
        The mesh of the PL interpolant, whose vertex i carries ``values[i]``: `mesh` for order 1,
        the mesh of the DOFs for P2/P3.
    parent : ndarray of int64 or None
        The input face of each face of `pl_mesh`; None when `pl_mesh` is `mesh`.
    values : ndarray
        One value per vertex of `pl_mesh`, read-only: float64, or with ``exact_integers`` the
        integers as given (booleans as int8).
    spectrum : Spectrum or None
        The spectrum the function came from.
    index : int or None
        Its 1-based eigenfunction index.
    """

    mesh: Mesh
    pl_mesh: Mesh
    parent: np.ndarray | None
    values: np.ndarray
    spectrum: Spectrum | None
    index: int | None


def resolve_function(
    where: str, source, index=None, values=None, *, exact_integers: bool = False
) -> SourceFunction:
    """A function given as (spectrum, index), (operator, values) or (mesh, values), checked.

    Parameters
    ----------
    where : str
        The calling function's name, for the messages.
    source : Spectrum, Operator or Mesh
    index : int, optional
        With a spectrum: the eigenfunction's 1-based index (`eigenfunction_index`).
    values : array_like, optional
        With an operator or a mesh: one finite real value per DOF or vertex (`function_values`).
    exact_integers : bool, keyword-only
        Keep integer values as integers (a caller that only compares values, where float64
        would merge integers beyond 2**53 into ties); float64 otherwise.

    Returns
    -------
    SourceFunction

    Raises
    ------
    NodalError
        A `source` of another type; `index` with an operator or mesh, `values` with a spectrum,
        either missing; a bad index or bad values (as `eigenfunction_index`,
        `eigenfunction_values`, `function_values`); an order-1 operator whose DOFs are not the
        vertices.
    OperatorError
        An operator of order 2 or 3 whose DOFs do not form Lagrange elements (`dof_mesh`).
    """
    spectrum = None
    if isinstance(source, Spectrum):
        if values is not None:
            raise NodalError(
                f"{where}: values=... is for an Operator or a Mesh; a Spectrum takes the "
                f"eigenfunction's index (1..{source.k}); for other values on its DOFs pass "
                "spectrum.operator with values=..."
            )
        spectrum = source
        index = eigenfunction_index(where, source, index)
        operator = source.operator
        array = eigenfunction_values(where, source, index)
    elif isinstance(source, (Operator, Mesh)):
        kind = "an Operator" if isinstance(source, Operator) else "a Mesh"
        if index is not None:
            raise NodalError(
                f"{where}: index is the eigenfunction index of a Spectrum; with {kind} give the "
                "function's values by keyword, values=... (one per vertex or DOF), got index="
                f"{describe_value(index)}"
            )
        if values is None:
            raise NodalError(
                f"{where}: values is missing: with {kind} give the function's values by keyword, "
                "values=... (one per vertex or DOF)"
            )
        if isinstance(source, Mesh):
            operator = None
            n, what = source.n_vertices, "mesh.n_vertices"
        else:
            operator = source
            n, what = operator.n_dofs, "operator.n_dofs"
        array = function_values(where, values, n, what, exact_integers=exact_integers)
    else:
        raise NodalError(
            f"{where}: source must be a Spectrum (with a 1-based eigenfunction index), an "
            "Operator (with values=..., one per DOF) or a Mesh (with values=..., one per vertex), "
            f"got {type(source).__name__}"
        )
    array.setflags(write=False)
    if operator is None:
        mesh, mesh_of_values, parent = source, source, None
    else:
        mesh = operator.mesh
        mesh_of_values, parent = pl_mesh(where, operator)
    return SourceFunction(
        mesh=mesh,
        pl_mesh=mesh_of_values,
        parent=parent,
        values=array,
        spectrum=spectrum,
        index=index,
    )


def eigenfunction_index(where: str, spectrum: Spectrum, index) -> int:
    """`index` checked as a 1-based eigenfunction index of `spectrum`.

    Raises
    ------
    NodalError
        `index` not an integer (bools and floats included), or outside ``1..k``.
    """
    if isinstance(index, (bool, np.bool_)) or not isinstance(index, (int, np.integer)):
        hint = ""
        if isinstance(index, (np.ndarray, list, tuple)):
            hint = "; for a function's values pass spectrum.operator with values=..."
        raise NodalError(
            f"{where}: index must be an integer (the 1-based eigenfunction index: index=1 is the "
            f"first eigenvector, the constant on closed meshes), got {describe_value(index)}{hint}"
        )
    i = int(index)
    if not 1 <= i <= spectrum.k:
        raise NodalError(
            f"{where}: index={i} is outside 1..{spectrum.k} (eigenfunction indices count from 1 "
            f"as in the paper; the spectrum holds k={spectrum.k} eigenpairs)"
        )
    return i


def eigenfunction_values(where: str, spectrum: Spectrum, index: int) -> np.ndarray:
    """A fresh float64 copy of eigenfunction `index` (1-based, checked), refused unless finite.

    Raises
    ------
    NodalError
        The eigenvector is NaN or infinite somewhere.
    """
    array = np.array(spectrum.eigenvectors[:, index - 1], dtype=np.float64)
    bad = np.flatnonzero(~np.isfinite(array))
    if bad.size:
        raise NodalError(
            f"{where}: eigenfunction {index} is NaN or infinite at {bad.size} DOFs, e.g. "
            f"{first_indices(bad)}"
        )
    return array


def function_values(
    where: str, values, n: int, what: str, *, exact_integers: bool = False
) -> np.ndarray:
    """`values` as a fresh finite array of shape (n,).

    Parameters
    ----------
    where : str
        The calling function's name, for the messages.
    values : array_like
        Real numbers; a masked array only without masked entries.
    n : int
        The number of vertices or DOFs.
    what : str
        Where `n` comes from (``"mesh.n_vertices"``), for the messages.
    exact_integers : bool, keyword-only
        Return integers (and booleans, as int8) as integers, so that large ones compare
        exactly; float64 otherwise.

    Raises
    ------
    NodalError
        Sparse, masked with masked entries, a bare integer (an eigenfunction index given with an
        operator or mesh), not real numbers, of another shape, NaN or infinite.
    """
    message = f"{where}: values must be a real numeric array of shape ({n},) ({what}), got "
    if sp.issparse(values):
        raise NodalError(message + f"a sparse {type(values).__name__}; pass values.toarray()")
    if np.ma.isMaskedArray(values):
        masked = np.flatnonzero(np.ma.getmaskarray(values))
        if masked.size:
            raise NodalError(
                f"{where}: values is a masked array with {masked.size} masked entries, at "
                f"{first_indices(masked)}; the function needs a value at every vertex or DOF: "
                "fill them (values.filled(...)) or pass a plain array"
            )
        values = np.ma.getdata(values)
    if isinstance(values, (int, np.integer)) and not isinstance(values, (bool, np.bool_)):
        raise NodalError(
            message + f"the integer {values!r}; an eigenfunction index goes with a Spectrum"
        )
    try:
        array = np.asarray(values)
    except (TypeError, ValueError):
        raise NodalError(message + type(values).__name__) from None
    if np.iscomplexobj(array):
        raise NodalError(message + "complex values; pass the real part if that is meant")
    if array.dtype.kind not in "biuf":
        got = type(values).__name__ if array.ndim == 0 else f"dtype {array.dtype}"
        raise NodalError(message + got)
    if array.shape != (n,):
        raise NodalError(
            f"{where}: values must have shape ({n},) (one value per vertex or DOF, {what}), got "
            f"shape {array.shape}"
        )
    if exact_integers and array.dtype.kind == "b":
        return np.array(array, dtype=np.int8)
    if exact_integers and array.dtype.kind in "iu":
        return np.array(array)
    with np.errstate(over="ignore"):  # a long double beyond float64's range becomes inf: refused
        array = np.array(array, dtype=np.float64)
    bad = np.flatnonzero(~np.isfinite(array))
    if bad.size:
        raise NodalError(
            f"{where}: values are NaN or infinite at {bad.size} DOFs, e.g. {first_indices(bad)}"
        )
    return array


# The DOF mesh of each P2/P3 operator (it costs more than one function's nodal domains or
# critical points, and is the same for all of them); weak, so that an operator's goes with it.
_DOF_MESHES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def pl_mesh(where: str, operator: Operator) -> tuple[Mesh, np.ndarray | None]:
    """The mesh whose vertices are the operator's DOFs, and the input face of each of its faces.

    Returns
    -------
    mesh : Mesh
        ``operator.mesh`` for order 1; for order 2 and 3 the DOF mesh (`dof_mesh`), built once
        per operator.
    parent : read-only ndarray of int64, or None for order 1

    Raises
    ------
    NodalError
        An order-1 operator whose DOFs are not the vertices.
    OperatorError
        An operator of order 2 or 3 whose DOFs do not form Lagrange elements (`dof_mesh`).
    """
    if operator.order == 1:
        if operator.n_dofs != operator.mesh.n_vertices:
            raise NodalError(
                f"{where}: operator {operator.kind!r} has order 1 but {operator.n_dofs} DOFs for "
                f"{operator.mesh.n_vertices} vertices; order-1 DOFs must be the vertices"
            )
        return operator.mesh, None
    cached = _DOF_MESHES.get(operator)
    if cached is None:
        from .refine import dof_mesh

        mesh, parent = dof_mesh(operator)
        parent = np.array(parent, dtype=np.int64)
        parent.setflags(write=False)
        cached = _DOF_MESHES[operator] = (mesh, parent)
    return cached
