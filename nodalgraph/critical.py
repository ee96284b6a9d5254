"""Critical points of piecewise-linear functions on meshes (Banchoff's PL Morse theory).

A function given by its values at the vertices (or the DOFs of an operator) is read as its
piecewise-linear (PL) interpolant, on the input mesh for order-1 operators and on the mesh of the
DOFs for P2/P3 (`nodalgraph.refine.dof_mesh`), as the nodal stage reads it. Its critical points
are vertices, classified by the *lower link*: the neighbours of v below v, among the cyclic ring
of neighbours around v (`Mesh.vertex_neighbors`).

- Around an interior vertex, f(u) - f(v) changes sign 2 c times along the ring. ``c = 0`` makes
  v an extremum (a minimum when every neighbour is higher, a maximum when every one is lower),
  ``c = 1`` a regular vertex, ``c >= 2`` a saddle of multiplicity ``c - 1`` (``c = 3`` is a
  monkey saddle, counted twice). Banchoff's index of v is ``1 - c`` for ``c >= 1`` and 1 at an
  extremum; it is ``1 - chi(lower link)`` in every case (Banchoff 1967, 1970).
- Equal values are ordered by vertex index (simulation of simplicity, Edelsbrunner and Muecke
  1990): ``u`` is above ``v`` iff ``(f(u), u) > (f(v), v)`` lexicographically. Every function,
  constant ones included, then has a strict order on its vertices, every triangle a strict
  lowest, middle and highest corner, and the counts below are exact identities, not
  approximations. Re-indexing the vertices can only change the result where values tie.

Banchoff's critical point theorem: the indices of all vertices sum to ``chi = V - E + F``, so
that on a closed surface ``n_maxima - n_saddles + n_minima = chi`` exactly (each edge is counted
at its upper end, each triangle at its highest corner). Two rules are offered at boundary
vertices (the ring of a boundary vertex is a path from one boundary neighbour to the other):

``boundary="sublevel"`` (the default)
    Banchoff's index ``1 - chi(lower link)`` at every vertex, whose sum is ``chi(M)`` on every
    triangulated surface, with or without boundary (Banchoff 1967, the critical point theorem
    for polyhedra). On the path around a boundary vertex the lower link is r runs of lower
    neighbours: ``r = 0`` is a minimum, ``r = 1`` a regular vertex, ``r >= 2`` a saddle of
    multiplicity ``r - 1``. A boundary vertex whose neighbours are all lower is *not* a
    maximum: as in Morse theory on manifolds with boundary, the sublevel sets change topology
    only where f increases into the surface. The identity is ``n_maxima - n_saddles +
    n_minima = chi(M)`` on every mesh; the rule is not symmetric in f and -f at the boundary.
``boundary="double"``
    The counts of the even extension of f to the double D of the surface (two copies glued
    along the boundary, Neumann eigenfunctions of M being the even eigenfunctions of D). Around
    a boundary vertex, the ring of D is the path followed by its mirror image, so the c sign
    changes along the path count as 2c on D: ``c = 0`` is a minimum or maximum, ``c >= 2`` a
    saddle of multiplicity ``c - 1``. Each interior critical point appears twice on D and each
    boundary one once, and ``chi(D) = 2 chi(M) - chi(boundary) = 2 chi(M)`` (the boundary is a
    union of circles): ``2 (interior n_max - n_sad + n_min) + (boundary n_max - n_sad + n_min)
    = 2 chi(M)``. Symmetric in f and -f (away from ties).

On closed meshes the two rules agree. `Mesh` refuses non-manifold vertices and edges, so every
ring is a single closed cycle or a single path and both rules are defined at every vertex.

References
----------
T. F. Banchoff, "Critical points and curvature for embedded polyhedra", J. Differential
Geometry 1 (1967), 245-256. T. F. Banchoff, "Critical points and curvature for embedded
polyhedral surfaces", Amer. Math. Monthly 77 (1970), 475-485. H. Edelsbrunner and E. P. Muecke,
"Simulation of simplicity", ACM Trans. Graphics 9 (1990), 66-104.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .eigen import Spectrum
from .errors import NodalError, describe_value
from .mesh import Mesh
from .sources import eigenfunction_index, eigenfunction_values, pl_mesh, resolve_function

__all__ = [
    "BOUNDARY_RULES",
    "CriticalCounts",
    "CriticalPoints",
    "critical_counts",
    "critical_points",
]

#: The rules at boundary vertices (see the module notes).
BOUNDARY_RULES = ("sublevel", "double")


@dataclass(frozen=True, eq=False)
class CriticalPoints:
    """The critical vertices of a PL function (`critical_points`).

    Attributes
    ----------
    mesh : Mesh
        The mesh of the PL interpolant, whose vertices the indices below name: the input mesh,
        or for an operator of order 2 or 3 the mesh of its DOFs (vertex i is DOF i).
    minima, maxima : ndarray of int64
        Sorted vertex indices of the local minima and maxima.
    saddles : ndarray of int64
        Sorted vertex indices of the saddles, each listed once.
    saddle_multiplicities : ndarray of int64
        Aligned with `saddles`: 1 for an ordinary saddle, ``m`` for a vertex around which the
        function changes sign ``2 (m + 1)`` times (2 for a monkey saddle).
    boundary : str
        The rule used at boundary vertices (``"sublevel"`` or ``"double"``, module notes).
    index : int or None
        The eigenfunction's 1-based index when the function came from a `Spectrum`.
    euler_characteristic : int
        What the counts imply: ``n_maxima - n_saddles + n_minima`` under ``"sublevel"``; under
        ``"double"`` half the same sum with interior points counted twice (module notes). Equal
        to ``mesh.euler_characteristic`` for every function (Banchoff's theorem).

    All arrays are read-only.
    """

    mesh: Mesh
    minima: np.ndarray
    maxima: np.ndarray
    saddles: np.ndarray
    saddle_multiplicities: np.ndarray
    boundary: str
    index: int | None
    euler_characteristic: int

    @property
    def n_minima(self) -> int:
        """Number of local minima."""
        return int(self.minima.size)

    @property
    def n_maxima(self) -> int:
        """Number of local maxima."""
        return int(self.maxima.size)

    @property
    def n_saddles(self) -> int:
        """Saddles counted with multiplicity (a monkey saddle counts 2)."""
        return int(self.saddle_multiplicities.sum())

    @property
    def n_critical(self) -> int:
        """``n_minima + n_maxima + n_saddles``."""
        return self.n_minima + self.n_maxima + self.n_saddles

    def __repr__(self) -> str:
        return (
            f"CriticalPoints(n_minima={self.n_minima}, n_maxima={self.n_maxima}, "
            f"n_saddles={self.n_saddles}, euler_characteristic={self.euler_characteristic}, "
            f"boundary={self.boundary!r}, mesh={self.mesh.name!r})"
        )


@dataclass(frozen=True, eq=False)
class CriticalCounts:
    """Critical-point counts of several eigenfunctions of one spectrum (`critical_counts`).

    Attributes
    ----------
    indices : ndarray of int64
        The 1-based eigenfunction indices.
    eigenvalues : ndarray
        Their eigenvalues.
    n_minima, n_maxima, n_saddles : ndarray of int64
        Aligned with `indices`; saddles with multiplicity.
    euler_characteristic : int
        Of the mesh the functions live on (every eigenfunction's counts imply it).
    boundary : str
        The rule at boundary vertices.

    All arrays are read-only.
    """

    indices: np.ndarray
    eigenvalues: np.ndarray
    n_minima: np.ndarray
    n_maxima: np.ndarray
    n_saddles: np.ndarray
    euler_characteristic: int
    boundary: str

    @property
    def n_critical(self) -> np.ndarray:
        """``n_minima + n_maxima + n_saddles`` for each index."""
        return _read_only(self.n_minima + self.n_maxima + self.n_saddles)

    def to_dict(self) -> dict:
        """Plain values for JSON."""
        out = {
            name: getattr(self, name).tolist()
            for name in ("indices", "eigenvalues", "n_minima", "n_maxima", "n_saddles")
        }
        out["euler_characteristic"] = self.euler_characteristic
        out["boundary"] = self.boundary
        return out


def critical_points(
    source, values=None, *, index=None, boundary: str = "sublevel"
) -> CriticalPoints:
    """The minima, maxima and saddles of a PL function, by Banchoff's lower links.

    Parameters
    ----------
    source : Mesh, Operator or Spectrum
        Where the function lives: a mesh (one value per vertex, read as P1), an operator (one
        value per DOF; P2/P3 read as the PL interpolant on the DOF mesh, `ng.dof_mesh`), or a
        spectrum (then `values` is an eigenfunction's index).
    values : array_like of shape (n,) or int
        With a mesh or an operator: the function's finite real values, one per vertex or DOF
        (integers are compared exactly; a masked array only without masked entries). Constant
        and zero functions are accepted: ties are ordered by index. With a spectrum: the
        eigenfunction's 1-based index, as in `ng.nodal_domains` (``1`` is the first eigenvector,
        the constant on closed meshes; ``2`` the first non-constant one).
    index : int, keyword-only
        With a spectrum, the index may be given by keyword instead, as `ng.nodal_domains` takes
        it (``critical_points(spectrum, index=5)``); likewise ``values=`` with a mesh.
    boundary : {"sublevel", "double"}, keyword-only
        The rule at boundary vertices (module notes); irrelevant on closed meshes.

    Returns
    -------
    CriticalPoints

    Raises
    ------
    NodalError
        A `source` of another type; `values` of the wrong shape or type, NaN, infinite, sparse,
        complex or masked; an index that is not an integer in ``1..k``; an unknown `boundary`.
    OperatorError
        An operator of order 2 or 3 whose DOFs do not form Lagrange elements (`ng.dof_mesh`).

    Notes
    -----
    Banchoff 1967, 1970 (the index ``1 - chi(lower link)``, whose sum over the vertices is the
    Euler characteristic); ties by simulation of simplicity (Edelsbrunner and Muecke 1990).
    Vectorised over the packed rings: O(E) array operations, no loop over vertices.
    """
    where = "critical_points"
    rule = _rule(where, boundary)
    if isinstance(source, Spectrum):
        # The index may come positionally, in the place of the values (the signature).
        if (values is None) == (index is None):
            raise NodalError(
                f"{where}: with a Spectrum give the eigenfunction's 1-based index once, "
                f"critical_points(spectrum, i) or critical_points(spectrum, index=i), got "
                f"{'neither' if index is None else 'both'}"
            )
        index, values = (values if index is None else index), None
    function = resolve_function(where, source, index, values, exact_integers=True)
    return _critical(_Rings.of(function.pl_mesh), function.values, rule, function.index)


def critical_counts(spectrum, indices=None, *, boundary: str = "sublevel") -> CriticalCounts:
    """The numbers of minima, maxima and saddles of several eigenfunctions of a spectrum.

    Parameters
    ----------
    spectrum : Spectrum
    indices : sequence of int, optional
        1-based eigenfunction indices; default every non-constant eigenfunction, ``c + 1..k``
        with ``c`` the number of mesh components without a Dirichlet condition, as in
        `nodalgraph.graph_sequence` (`nodalgraph.graphs.default_indices`): the paper's
        ``i = 2..n`` on a connected closed surface; ``1..k`` under Dirichlet conditions, whose
        first eigenfunction is not constant; ``3..k`` on two closed components, whose first
        two eigenvectors are locally constant and whose critical points would be those of
        rounding noise.
    boundary : {"sublevel", "double"}, keyword-only
        The rule at boundary vertices (module notes).

    Returns
    -------
    CriticalCounts

    Raises
    ------
    NodalError
        `spectrum` not a Spectrum, an index that is not an integer in ``1..k``, an eigenvector
        that is not finite, an unknown `boundary`; under the default indices, a spectrum of
        the constants alone.

    Notes
    -----
    `critical_points` of each eigenfunction, the per-mesh ring arrays built once.
    """
    where = "critical_counts"
    rule = _rule(where, boundary)
    if not isinstance(spectrum, Spectrum):
        raise NodalError(
            f"{where}: spectrum must be a Spectrum (ng.eigensolve), got {type(spectrum).__name__}"
        )
    if indices is None:
        from .graphs import default_indices  # graphs imports the nodal stage, not this module

        chosen = default_indices(spectrum).tolist()
    else:
        if isinstance(indices, (str, bytes)) or np.ndim(indices) != 1:
            raise NodalError(
                f"{where}: indices must be a sequence of 1-based eigenfunction indices, got "
                f"{describe_value(indices)}"
            )
        chosen = [eigenfunction_index(where, spectrum, i) for i in indices]
    mesh, _ = pl_mesh(where, spectrum.operator)
    rings = _Rings.of(mesh)
    counts = np.zeros((3, len(chosen)), dtype=np.int64)
    chi = mesh.euler_characteristic
    for column, i in enumerate(chosen):
        found = _critical(rings, eigenfunction_values(where, spectrum, i), rule, i)
        counts[:, column] = found.n_minima, found.n_maxima, found.n_saddles
        chi = found.euler_characteristic
    ids = np.array(chosen, dtype=np.int64)
    return CriticalCounts(
        indices=_read_only(ids),
        eigenvalues=_read_only(np.array(spectrum.eigenvalues[ids - 1], dtype=np.float64)),
        n_minima=_read_only(counts[0]),
        n_maxima=_read_only(counts[1]),
        n_saddles=_read_only(counts[2]),
        euler_characteristic=int(chi),
        boundary=rule,
    )


# ---------------------------------------------------------------------------------------------
# The classification, over the packed rings.


@dataclass(frozen=True, eq=False)
class _Rings:
    """The ring arrays of a mesh, in the form the classification walks them."""

    mesh: Mesh
    owner: np.ndarray  # the vertex whose ring holds each slot
    neighbor: np.ndarray  # the neighbour in each slot
    successor: np.ndarray  # the next slot of the same ring (wrapping on closed rings)
    has_successor: np.ndarray  # False after the last neighbour of an open ring
    first: np.ndarray  # the first slot of each ring
    last: np.ndarray  # the last slot of each ring
    sizes: np.ndarray  # vertex degrees
    closed: np.ndarray  # interior vertices

    @classmethod
    def of(cls, mesh: Mesh) -> _Rings:
        rings = mesh.vertex_neighbors
        first, last = rings.offsets[:-1], rings.offsets[1:] - 1
        successor = np.arange(1, rings.neighbors.size + 1)
        successor[last] = first
        has_successor = np.ones(rings.neighbors.size, dtype=bool)
        has_successor[last] = rings.closed
        owner = np.repeat(np.arange(mesh.n_vertices), rings.sizes)
        return cls(
            mesh, owner, rings.neighbors, successor, has_successor, first, last, rings.sizes,
            rings.closed,
        )  # fmt: skip


def _critical(rings: _Rings, values: np.ndarray, rule: str, index: int | None) -> CriticalPoints:
    n = rings.mesh.n_vertices
    above, below = values[rings.neighbor], values[rings.owner]
    lower = (above < below) | ((above == below) & (rings.neighbor < rings.owner))
    change = rings.has_successor & (lower != lower[rings.successor])
    changes = np.bincount(rings.owner[change], minlength=n)
    n_lower = np.bincount(rings.owner[lower], minlength=n)
    # arcs: the components of the lower link that are arcs. On a closed ring with 2c changes
    # there are c of them (none when the ring is all lower or all higher); on a path, the runs of
    # lower neighbours, (changes + [first lower] + [last lower]) / 2, under "sublevel"; under
    # "double" the arcs of the link of the double, c for c changes along the path.
    open_ring = ~rings.closed
    arcs = changes // 2
    if rule == "sublevel":
        runs = (changes + lower[rings.first] + lower[rings.last]) // 2
    else:
        runs = changes
    arcs[open_ring] = runs[open_ring]
    minima = np.flatnonzero(n_lower == 0)
    maxima = np.flatnonzero((arcs == 0) & (n_lower == rings.sizes))
    saddles = np.flatnonzero(arcs >= 2)
    multiplicities = arcs[saddles] - 1
    # Banchoff's index: 1 at an extremum, 1 - arcs otherwise; summed with weight 2 inside and 1
    # on the boundary under "double" (the double counts interior points twice).
    index_of = 1 - arcs
    index_of[minima] = 1
    index_of[maxima] = 1
    if rule == "double":
        chi = (2 * index_of.sum() - index_of[open_ring].sum()) // 2
    else:
        chi = index_of.sum()
    return CriticalPoints(
        mesh=rings.mesh,
        minima=_read_only(minima.astype(np.int64)),
        maxima=_read_only(maxima.astype(np.int64)),
        saddles=_read_only(saddles.astype(np.int64)),
        saddle_multiplicities=_read_only(multiplicities.astype(np.int64)),
        boundary=rule,
        index=index,
        euler_characteristic=int(chi),
    )


# ---------------------------------------------------------------------------------------------
# Input resolution.


def _read_only(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


def _rule(where: str, boundary) -> str:
    if not isinstance(boundary, str) or boundary not in BOUNDARY_RULES:
        raise NodalError(
            f"{where}: boundary must be one of {BOUNDARY_RULES} (the rule at boundary vertices), "
            f"got {describe_value(boundary)}"
        )
    return boundary
